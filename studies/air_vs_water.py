"""Air vs water: wing acceleration and radiated sound power with air and water as the
surrounding fluid (beyond the paper).

Panels per drive (narrowband and 1/3-octave), columns ``<configuration>_<medium>``. Runs
:class:`vibroacoustic.models.glider.GliderSweep` for the media air and water; see
``studies/_glider.py`` for the model, the frequency grid and the snapshots.

Air's wavelength is 4.4 times shorter than water's. Air is swept in up to three bands
(:mod:`vibroacoustic.models.band_split`): below ``0.12 c / L`` (274 Hz) on the sphere of
the water mesh's size (``studies._glider.medium_sizing``: spherical PML, outgoing-wave
power); above it on a box of fluid with a Cartesian PML that hugs the glider, its fluid
elements sized for air (0.04 m; wet-surface power); and where that box stops resolving air
(1324 Hz on ``coarse``), on a finer box (0.026 m, a 0.06 m layer) up to 2 kHz. Each band
stops where its mesh resolves air (3 quadratic elements per wavelength on the longest
fluid or PML edge); a frequency no band resolves is ``nan`` (blank in the plots, empty in
the CSV). The captions name the models and where each was cut, and ``metadata.json``
records each band (``bands``) and ``resolved_frequency_hz`` per medium.
"""

from __future__ import annotations

from ._glider import acceleration_panels, glider_study, insertion_loss_panels, power_panels

__all__ = ["NAME", "DESCRIPTION", "MEDIA", "run"]

NAME = "air_vs_water"
DESCRIPTION = "wing acceleration and radiated sound power with air and water as the surrounding fluid (beyond the paper)"
MEDIA = ("air", "water")


def _panels(dataset, lumped):
    return (
        *acceleration_panels("air_vs_water_acceleration", "Wing acceleration, air vs water",
                             dataset),
        *power_panels("air_vs_water_power", "Sound power level, air vs water", dataset),
        *insertion_loss_panels("air_vs_water_insertion_loss", "Insertion loss, air vs water",
                               dataset),
    )


run = glider_study(NAME, MEDIA, _panels)
