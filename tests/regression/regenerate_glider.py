"""Regenerate ``tests/regression/glider_coarse.json``: the coarse glider's regression values.

Run ``python3 tests/regression/regenerate_glider.py`` from the repository root. It builds
the ``coarse`` glider in vacuo and in water (all three isolation configurations), solves at
:data:`FREQUENCIES_HZ` and writes, atomically, the wing acceleration level (dB re
1e-6 m/s^2), the sound power level in water (dB re 1e-12 W), the DOF counts, the mesh
preset it used, the date, the package versions and the solver (back-end, options,
versions). ``tests/test_glider_regression.py`` compares a fresh run with this file.

Regenerate it, and say why in the commit, whenever the ``coarse`` preset
(``geometry/sizing.py``), the glider geometry, the materials, the mesh builder
(``geometry/glider_mesh.py``, ``geometry.cache.CACHE_FORMAT``) or gmsh change: each of
these changes the mesh, and the regression test is meant to fail until the stored values
are renewed. A change of solver back-end or BLAS must *not* need a regeneration (round-off is
far inside the test's tolerance); if it does, something else changed.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import sys
from pathlib import Path
from typing import Any

__all__ = ["FREQUENCIES_HZ", "MEDIA", "REGRESSION_FILE", "measure", "main"]

#: Frequencies of the regression values, Hz (the same in both media). 300 Hz lies between
#: the isolator resonances (100-200 Hz) and the two-stage resonance near 400 Hz, 1000 Hz in
#: the isolated band; neither is on a resonance, where round-off would be amplified. In
#: water both give a positive radiated power on the coarse mesh.
FREQUENCIES_HZ = (300.0, 1000.0)
MEDIA = ("vacuum", "water")
SIZING = "coarse"
REGRESSION_FILE = Path(__file__).with_name("glider_coarse.json")


def measure(frequencies_hz=FREQUENCIES_HZ, media=MEDIA, sizing: str = SIZING) -> dict[str, Any]:
    """Run the sweeps and return the values the regression file stores.

    Returns
    -------
    dict
        ``{"frequencies_hz", "sizing", "media": {medium: {"dofs", "acceleration_level_db":
        {configuration: [...]}, "sound_power_level_db": {...}}}, "solver"}``.
    """
    from geometry.sizing import sizing_preset
    from vibroacoustic.models.glider import CONFIGURATIONS, GliderSweep

    out: dict[str, Any] = {"frequencies_hz": [float(f) for f in frequencies_hz],
                           "sizing_name": sizing,
                           "sizing": dataclasses.asdict(sizing_preset(sizing)), "media": {}}
    for medium in media:
        result = GliderSweep(CONFIGURATIONS, medium=medium, sizing=sizing).run(
            frequencies_hz, progress=False)
        entry: dict[str, Any] = {
            "dofs": result.metadata["dofs"],
            "acceleration_level_db": {c: result.acceleration_level_db(c).tolist()
                                      for c in CONFIGURATIONS},
        }
        if result.power:
            entry["sound_power_level_db"] = {c: result.sound_power_level_db(c).tolist()
                                             for c in CONFIGURATIONS}
        out["media"][medium] = entry
        solver = result.metadata["solver"]
        out["solver"] = {k: solver[k] for k in ("backend", "options", "versions")}
    return out


def main() -> int:
    """Measure and rewrite :data:`REGRESSION_FILE` atomically."""
    from vibroacoustic.results import package_versions, write_json

    data = measure()
    data = {"written_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "script": "tests/regression/regenerate_glider.py",
            "versions": package_versions(), **data}
    write_json(data, REGRESSION_FILE)
    print(REGRESSION_FILE)
    return 0


if __name__ == "__main__":
    sys.exit(main())
