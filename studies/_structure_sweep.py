"""Figs. 9 and 10: force transmission with the structure stiffness kA, kB or kC varied."""

from __future__ import annotations

import numpy as np

from vibroacoustic.lumped import IsolationParameters
from vibroacoustic.results import StudyResult

from ._lumped import STRUCTURE_STIFFNESSES, metadata, parameter_sweep, transmission_panel

PARTS = (("a", "k_a", "power system"), ("b", "k_b", "battery"), ("c", "k_c", "wing"))


def structure_stiffness_study(study: str, stage: str, params: IsolationParameters,
                              freq_hz: np.ndarray,
                              values: tuple[float, ...] = STRUCTURE_STIFFNESSES) -> StudyResult:
    """Panels ``<study>a/b/c``: ``stage`` with kA, kB and kC varied over ``values``."""
    stage_text = stage.replace("_", " ")
    models = {f"{study}{p}": parameter_sweep(stage, key, values, params) for p, key, _ in PARTS}
    panels = tuple(
        transmission_panel(f"{study}{p}", f"Fig. {int(study[3:])}{p}: {stage_text}, {part} "
                           f"stiffness {key} varied", models[f"{study}{p}"], freq_hz)
        for p, key, part in PARTS
    )
    return StudyResult(study, panels, metadata(params, freq_hz, models))
