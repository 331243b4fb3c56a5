"""PNG plots of study panels (matplotlib, off-screen Agg back-end)."""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

import numpy as np

from .results import Panel, atomic_write

__all__ = ["plot_panel"]


def plot_panel(panel: Panel, path: str | os.PathLike[str], *, dpi: int = 130) -> Path:
    """Plot the panel's curves against frequency and write a PNG, atomically.

    Complex curves are plotted as magnitudes. The panel's ``caption`` (what the numbers
    hold for) is printed under the title; above ``valid_up_to_hz`` the band is shaded and
    marked "not resolved by the mesh".
    """
    from matplotlib.figure import Figure  # no pyplot: no GUI back-end, no global state

    fig = Figure(figsize=(6.4, 4.6 if panel.caption else 4.2), layout="constrained")
    ax = fig.add_subplot()
    single = np.size(panel.freq_hz) == 1  # one frequency: a marker, not a line of no length
    for key, values in panel.curves.items():
        ax.plot(panel.freq_hz, np.abs(values) if np.iscomplexobj(values) else values,
                label=key, linewidth=1.2, marker="o" if single else None)
    ax.set_xscale(panel.xscale)
    ax.set_xlabel(panel.xlabel)
    ax.set_ylabel(panel.ylabel)
    if panel.caption:  # the title above, what the numbers hold for under it
        fig.suptitle(panel.title, fontsize="medium")
        ax.set_title(textwrap.fill(panel.caption, 105), fontsize="x-small", loc="left")
    else:
        ax.set_title(panel.title, fontsize="medium")
    low, high = float(panel.freq_hz[0]), float(panel.freq_hz[-1])
    if single:
        low, high = low / 1.1, high * 1.1
    ax.set_xlim(low, high)
    limit = panel.valid_up_to_hz
    if limit is not None and limit < high:
        ax.axvspan(max(limit, low), high, color="0.85", alpha=0.5, linewidth=0)
        ax.axvline(limit, color="0.4", linestyle="--", linewidth=0.8)
        ax.text(limit, 1.0, f" mesh resolves to {limit:.0f} Hz",
                transform=ax.get_xaxis_transform(), fontsize="x-small", va="top", ha="left",
                color="0.3")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    with atomic_write(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=dpi)
    return Path(path)
