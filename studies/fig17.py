"""Fig. 17: insertion loss of single- and two-stage isolation, in vacuo and in water.

Columns are ``<configuration>_<medium>``. Runs :class:`vibroacoustic.glider_sweep.GliderSweep`
for the media vacuum, water; see ``studies/_glider.py`` for the frequency grid and the
coarse mesh's resolution limit.
"""

from __future__ import annotations

from collections.abc import Sequence

from vibroacoustic.results import StudyResult

from ._glider import FREQ_HZ, insertion_loss_panel, metadata, run_media

NAME = "fig17"
DESCRIPTION = "insertion loss of single- and two-stage isolation, in vacuo and in water (Fig. 17)"
MEDIA = ("vacuum", "water")


def run(mesh: str = "coarse", freq_hz: Sequence[float] = FREQ_HZ) -> StudyResult:
    """Sweep the glider in vacuum, water and return the panels."""
    results = run_media(MEDIA, mesh, freq_hz)
    panels = (
        insertion_loss_panel("fig17a", "Fig. 17a: in vacuo", {"vacuum": results["vacuum"]}),
        insertion_loss_panel("fig17b", "Fig. 17b: in water", {"water": results["water"]}),
    )
    return StudyResult(NAME, panels, metadata(results, mesh))
