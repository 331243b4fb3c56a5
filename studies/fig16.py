"""Fig. 16: radiated sound power level of the glider in water.

Columns are ``<configuration>_<medium>``. Runs :class:`vibroacoustic.glider_sweep.GliderSweep`
for the media water; see ``studies/_glider.py`` for the frequency grid and the
coarse mesh's resolution limit.
"""

from __future__ import annotations

from collections.abc import Sequence

from vibroacoustic.results import StudyResult

from ._glider import FREQ_HZ, power_panel, metadata, run_media

NAME = "fig16"
DESCRIPTION = "radiated sound power level of the glider in water (Fig. 16)"
MEDIA = ("water",)


def run(mesh: str = "coarse", freq_hz: Sequence[float] = FREQ_HZ) -> StudyResult:
    """Sweep the glider in water and return the panels."""
    results = run_media(MEDIA, mesh, freq_hz)
    panels = (power_panel("fig16", "Fig. 16: sound power level in water", results),)
    return StudyResult(NAME, panels, metadata(results, mesh))
