"""Fig. 8: two-stage force transmission for several isolator stiffnesses, k1 (a) and k2 (b)."""

from __future__ import annotations

import numpy as np

from vibroacoustic.lumped import PAPER_CASE, IsolationParameters
from vibroacoustic.results import StudyResult

from ._lumped import FREQ_HZ, ISOLATOR_STIFFNESSES, metadata, parameter_sweep, transmission_panel

NAME = "fig08"
DESCRIPTION = "lumped model: two stage, isolator stiffnesses k1 and k2 varied (Fig. 8)"


def run(params: IsolationParameters = PAPER_CASE, freq_hz: np.ndarray = FREQ_HZ,
        stiffness_values: tuple[float, ...] = ISOLATOR_STIFFNESSES) -> StudyResult:
    """Curves ``two_stage_elastic_k1=<value>`` (a) and ``two_stage_elastic_k2=<value>`` (b)."""
    models = {f"fig08{panel}": parameter_sweep("two_stage", key, stiffness_values, params)
              for panel, key in (("a", "k1"), ("b", "k2"))}
    panels = tuple(
        transmission_panel(name, f"Fig. 8{name[-1]}: two stage, {key} varied", models[name],
                           freq_hz)
        for name, key in (("fig08a", "k1"), ("fig08b", "k2"))
    )
    return StudyResult(NAME, panels, metadata(params, freq_hz, models))
