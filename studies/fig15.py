"""Fig. 15: wing acceleration of the glider, in vacuo (the paper's 'in air') and in water.

Columns are ``<configuration>_<medium>``. Runs :class:`vibroacoustic.glider_sweep.GliderSweep`
for the media vacuum, water; see ``studies/_glider.py`` for the frequency grid and the
coarse mesh's resolution limit.
"""

from __future__ import annotations

from collections.abc import Sequence

from vibroacoustic.results import StudyResult

from ._glider import FREQ_HZ, acceleration_panel, metadata, run_media

NAME = "fig15"
DESCRIPTION = "wing acceleration of the glider, in vacuo (the paper's 'in air') and in water (Fig. 15)"
MEDIA = ("vacuum", "water")


def run(mesh: str = "coarse", freq_hz: Sequence[float] = FREQ_HZ) -> StudyResult:
    """Sweep the glider in vacuum, water and return the panels."""
    results = run_media(MEDIA, mesh, freq_hz)
    panels = (
        acceleration_panel("fig15a", "Fig. 15a: in vacuo", {"vacuum": results["vacuum"]}),
        acceleration_panel("fig15b", "Fig. 15b: in water", {"water": results["water"]}),
    )
    return StudyResult(NAME, panels, metadata(results, mesh))
