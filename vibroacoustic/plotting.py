"""PNG plots of study panels (matplotlib, off-screen Agg back-end)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .results import Panel, atomic_write

__all__ = ["plot_panel"]


def plot_panel(panel: Panel, path: str | os.PathLike[str], *, dpi: int = 130) -> Path:
    """Plot the panel's curves against frequency and write a PNG, atomically.

    Complex curves are plotted as magnitudes.
    """
    from matplotlib.figure import Figure  # no pyplot: no GUI back-end, no global state

    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for key, values in panel.curves.items():
        ax.plot(panel.freq_hz, np.abs(values) if np.iscomplexobj(values) else values,
                label=key, linewidth=1.2)
    ax.set_xscale(panel.xscale)
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel(panel.ylabel)
    ax.set_title(panel.title)
    ax.set_xlim(panel.freq_hz[0], panel.freq_hz[-1])
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    with atomic_write(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=dpi)
    return Path(path)
