"""Fig. 16: radiated sound power level of the glider in water.

Columns are ``<configuration>_<medium>``. Runs :class:`vibroacoustic.glider_sweep.GliderSweep`
for the medium water; see ``studies/_glider.py`` for the frequency grid, the snapshots and
the resolution limit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from vibroacoustic.results import StudyResult

from ._glider import FREQ_HZ, SNAPSHOTS_HZ, metadata, power_panel, run_media

__all__ = ["NAME", "DESCRIPTION", "MEDIA", "run"]

NAME = "fig16"
DESCRIPTION = "radiated sound power level of the glider in water (Fig. 16)"
MEDIA = ("water",)


def run(mesh: str = "coarse", freq_hz: Sequence[float] = FREQ_HZ,
        fields_dir: str | Path | None = None,
        snapshots_hz: Sequence[float] = SNAPSHOTS_HZ,
        sweep_options: Mapping[str, Any] | None = None) -> StudyResult:
    """Sweep the glider in water and return the panel.

    Parameters
    ----------
    mesh : str
        Mesh preset (``coarse``, ``reference``, ``fine``).
    freq_hz : sequence of float
        Frequencies, Hz.
    fields_dir : path-like, optional
        Folder for VTU field snapshots (none written if ``None``).
    snapshots_hz : sequence of float
        Snapshot frequencies, Hz (the nearest sweep frequency is used).
    sweep_options : mapping, optional
        Passed to :meth:`vibroacoustic.glider_sweep.GliderSweep.run` (``checkpoint_dir``,
        ``scheduler``, ``n_workers``, ``method``, ``tol``).
    """
    results = run_media(MEDIA, mesh, freq_hz, fields_dir=fields_dir, snapshots_hz=snapshots_hz,
                        sweep_options=sweep_options)
    panels = (power_panel("fig16", "Fig. 16: sound power level in water", results),)
    return StudyResult(NAME, panels, metadata(results, mesh, fields_dir=fields_dir))
