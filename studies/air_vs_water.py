"""Air vs water: wing acceleration and radiated sound power with air and water as the
surrounding fluid (beyond the paper).

Columns are ``<configuration>_<medium>``. Runs :class:`vibroacoustic.glider_sweep.GliderSweep`
for the media air and water; see ``studies/_glider.py`` for the frequency grid and the
snapshots.

Air's wavelength is 4.4 times shorter than water's, and the coarse mesh resolves it only
to 488 Hz (:attr:`~vibroacoustic.glider_sweep.GliderSweep.resolved_frequency_hz`):
above that the air curves are ``nan`` (blank in the plots, empty in the CSV), the panel
titles say where they were cut, and ``metadata.json`` records ``resolved_frequency_hz``
per medium. The ``reference`` preset sizes the fluid from each medium's own wavelength
(``c / (f_max n_f)``: 3.4 cm in air against 15 cm in water at 2 kHz), so it resolves air
over the band, with a far larger air model than the water one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from vibroacoustic.results import StudyResult

from ._glider import FREQ_HZ, SNAPSHOTS_HZ, acceleration_panel, insertion_loss_panel, \
    metadata, power_panel, run_media

__all__ = ["NAME", "DESCRIPTION", "MEDIA", "run"]

NAME = "air_vs_water"
DESCRIPTION = "wing acceleration and radiated sound power with air and water as the surrounding fluid (beyond the paper)"
MEDIA = ("air", "water")


def run(mesh: str = "coarse", freq_hz: Sequence[float] = FREQ_HZ,
        fields_dir: str | Path | None = None,
        snapshots_hz: Sequence[float] = SNAPSHOTS_HZ,
        sweep_options: Mapping[str, Any] | None = None) -> StudyResult:
    """Sweep the glider in air and water and return the panels.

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
    panels = (
        acceleration_panel("air_vs_water_acceleration", "Wing acceleration, air vs water",
                           results),
        power_panel("air_vs_water_power", "Sound power level, air vs water", results),
        insertion_loss_panel("air_vs_water_insertion_loss", "Insertion loss, air vs water",
                             results),
    )
    return StudyResult(NAME, panels, metadata(results, mesh, fields_dir=fields_dir))
