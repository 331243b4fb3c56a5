"""Shared pieces of the glider studies (Figs. 15-17 and air vs water, Sec. 4.3-4.4).

Each study runs :class:`vibroacoustic.glider_sweep.GliderSweep` for the media it needs
(three isolation configurations each, one assembly per medium) and turns the results into
panels whose columns are named ``<configuration>_<medium>``, e.g. ``two_stage_water``.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from vibroacoustic.glider_sweep import GliderSweep, GliderSweepResult
from vibroacoustic.results import Panel

logger = logging.getLogger(__name__)

#: 10 Hz, then 50-2000 Hz in 50 Hz steps (41 frequencies): the paper's band. The coarse
#: mesh resolves the water's wavelength up to about 500 Hz (geometry.sizing presets);
#: ``--mesh reference`` is sized for 2 kHz.
FREQ_HZ = np.concatenate([[10.0], np.arange(50.0, 2000.0 + 1e-9, 50.0)])

CONFIGURATIONS = ("none", "single_stage", "two_stage")
ISOLATED = ("single_stage", "two_stage")


def run_media(media: Sequence[str], mesh: str, freq_hz: Sequence[float]
              ) -> dict[str, GliderSweepResult]:
    """One sweep per medium, all three configurations each."""
    freq = np.asarray(freq_hz, dtype=float)
    out = {}
    for medium in media:
        logger.info("glider sweep: %s, %s mesh, %d frequencies", medium, mesh, freq.size)
        out[medium] = GliderSweep(CONFIGURATIONS, medium=medium, sizing=mesh).run(freq)
    return out


def acceleration_panel(name: str, title: str, results: dict[str, GliderSweepResult],
                       configurations: Sequence[str] = CONFIGURATIONS) -> Panel:
    """Wing acceleration level (dB re 1e-6 m/s^2) per configuration and medium."""
    freq = next(iter(results.values())).freq_hz
    curves = {f"{c}_{m}": r.acceleration_level_db(c) for m, r in results.items()
              for c in configurations}
    return Panel(name, title, freq, curves, "Wing acceleration level (dB re 1e-6 m/s²)")


def power_panel(name: str, title: str, results: dict[str, GliderSweepResult],
                configurations: Sequence[str] = CONFIGURATIONS) -> Panel:
    """Radiated sound power level (dB re 1e-12 W); ``nan`` where the computed power is not
    positive (the near-field error of a coarse mesh at low ka)."""
    freq = next(iter(results.values())).freq_hz
    curves = {f"{c}_{m}": r.sound_power_level_db(c) for m, r in results.items()
              for c in configurations}
    return Panel(name, title, freq, curves, "Sound power level (dB re 1e-12 W)")


def insertion_loss_panel(name: str, title: str, results: dict[str, GliderSweepResult]
                         ) -> Panel:
    """Insertion loss of the wing acceleration against no isolation, Eq. (24), dB."""
    freq = next(iter(results.values())).freq_hz
    curves = {f"{c}_{m}": r.insertion_loss_db(c) for m, r in results.items()
              for c in ISOLATED}
    return Panel(name, title, freq, curves, "Insertion loss (dB)")


def metadata(results: dict[str, GliderSweepResult], mesh: str) -> dict:
    """Per-medium sweep metadata (mesh, DOFs, solver, timings)."""
    return {"mesh": mesh, "sweeps": {m: r.metadata for m, r in results.items()}}
