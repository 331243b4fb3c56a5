"""Air vs water: wing acceleration and radiated sound power with air and water as the surrounding fluid.

Columns are ``<configuration>_<medium>``. Runs :class:`vibroacoustic.glider_sweep.GliderSweep`
for the media air, water; see ``studies/_glider.py`` for the frequency grid and the
coarse mesh's resolution limit.
"""

from __future__ import annotations

from collections.abc import Sequence

from vibroacoustic.results import StudyResult

from ._glider import FREQ_HZ, acceleration_panel, insertion_loss_panel, power_panel, metadata, run_media

NAME = "air_vs_water"
DESCRIPTION = "wing acceleration and radiated sound power with air and water as the surrounding fluid (beyond the paper)"
MEDIA = ("air", "water")


def run(mesh: str = "coarse", freq_hz: Sequence[float] = FREQ_HZ) -> StudyResult:
    """Sweep the glider in air, water and return the panels."""
    results = run_media(MEDIA, mesh, freq_hz)
    panels = (
        acceleration_panel("air_vs_water_acceleration", "Wing acceleration, air vs water",
                           results),
        power_panel("air_vs_water_power", "Sound power level, air vs water", results),
        insertion_loss_panel("air_vs_water_insertion_loss", "Insertion loss, air vs water",
                             results),
    )
    return StudyResult(NAME, panels, metadata(results, mesh))
