"""Fig. 17: insertion loss of single- and two-stage isolation, in vacuo and in water.

Columns are ``<configuration>_<medium>``; panel ``fig17a`` (in vacuo) also carries the
lumped 3-DOF model's insertion loss (``<configuration>_lumped``,
:mod:`studies._lumped_glider`). Runs :class:`vibroacoustic.glider_sweep.GliderSweep` for
the media vacuum and water; see ``studies/_glider.py`` for the frequency grid, the
snapshots and the resolution limit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from vibroacoustic.results import StudyResult

from ._glider import FREQ_HZ, SNAPSHOTS_HZ, insertion_loss_panel, lumped_insertion_loss_curves, \
    metadata, run_media
from ._lumped_glider import lumped_glider

__all__ = ["NAME", "DESCRIPTION", "MEDIA", "run"]

NAME = "fig17"
DESCRIPTION = "insertion loss of single- and two-stage isolation, in vacuo and in water (Fig. 17)"
MEDIA = ("vacuum", "water")


def run(mesh: str = "coarse", freq_hz: Sequence[float] = FREQ_HZ,
        fields_dir: str | Path | None = None,
        snapshots_hz: Sequence[float] = SNAPSHOTS_HZ,
        sweep_options: Mapping[str, Any] | None = None) -> StudyResult:
    """Sweep the glider in vacuum and water and return the panels.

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
    lumped = lumped_glider()
    freq = results["vacuum"].freq_hz
    panels = (
        insertion_loss_panel("fig17a", "Fig. 17a: in vacuo", {"vacuum": results["vacuum"]},
                             extra=lumped_insertion_loss_curves(lumped, freq)),
        insertion_loss_panel("fig17b", "Fig. 17b: in water", {"water": results["water"]}),
    )
    return StudyResult(NAME, panels, metadata(results, mesh, lumped, fields_dir))
