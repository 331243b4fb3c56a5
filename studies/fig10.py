"""Fig. 10: two-stage force transmission with the structure stiffness of the power
system kA (a), the battery kB (b) and the wing kC (c) varied."""

from __future__ import annotations

import numpy as np

from vibroacoustic.lumped import PAPER_CASE, IsolationParameters
from vibroacoustic.results import StudyResult

from ._lumped import FREQ_HZ, STRUCTURE_STIFFNESSES
from ._structure_sweep import structure_stiffness_study

NAME = "fig10"
DESCRIPTION = "lumped model: two stage, structure stiffnesses kA, kB, kC varied (Fig. 10)"


def run(params: IsolationParameters = PAPER_CASE, freq_hz: np.ndarray = FREQ_HZ,
        stiffness_values: tuple[float, ...] = STRUCTURE_STIFFNESSES) -> StudyResult:
    """Curves ``two_stage_elastic_k_a=<value>`` (a), ``..._k_b=...`` (b), ``..._k_c=...`` (c)."""
    return structure_stiffness_study(NAME, "two_stage", params, freq_hz, stiffness_values)
