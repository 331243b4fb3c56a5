"""Fig. 7: single-stage force transmission for several first-stage isolator stiffnesses k1."""

from __future__ import annotations

import numpy as np

from vibroacoustic.lumped import PAPER_CASE, IsolationParameters
from vibroacoustic.results import StudyResult

from ._lumped import FREQ_HZ, ISOLATOR_STIFFNESSES, metadata, parameter_sweep, transmission_panel

NAME = "fig07"
DESCRIPTION = "lumped model: single stage, isolator stiffness k1 varied (Fig. 7)"


def run(params: IsolationParameters = PAPER_CASE, freq_hz: np.ndarray = FREQ_HZ,
        k1_values: tuple[float, ...] = ISOLATOR_STIFFNESSES) -> StudyResult:
    """Curves ``single_stage_elastic_k1=<value>`` in dB."""
    models = {"fig07": parameter_sweep("single_stage", "k1", k1_values, params)}
    panels = (transmission_panel("fig07", "Fig. 7: single stage, k1 varied", models["fig07"],
                                 freq_hz),)
    return StudyResult(NAME, panels, metadata(params, freq_hz, models))
