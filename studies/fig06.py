"""Fig. 6: force transmission of single- and two-stage isolation, without (a) and with (b)
structure stiffness, for the paper's case (m = 100, 80, 60 kg; kA = kB = kC = 5e8 N/m;
k1 = k2 = 1e7 N/m)."""

from __future__ import annotations

import numpy as np

from vibroacoustic.lumped import PAPER_CASE, IsolationParameters
from vibroacoustic.results import StudyResult

from ._lumped import FREQ_HZ, metadata, stage_model, transmission_panel

NAME = "fig06"
DESCRIPTION = "lumped model: single vs two stage, rigid vs elastic structure (Fig. 6)"


def run(params: IsolationParameters = PAPER_CASE, freq_hz: np.ndarray = FREQ_HZ) -> StudyResult:
    """Curves ``single_stage_rigid``, ``two_stage_rigid`` (panel a) and
    ``single_stage_elastic``, ``two_stage_elastic`` (panel b), in dB."""
    models = {
        "fig06a": {f"{s}_rigid": stage_model(params, s, structure_stiffness=False)
                   for s in ("single_stage", "two_stage")},
        "fig06b": {f"{s}_elastic": stage_model(params, s) for s in ("single_stage", "two_stage")},
    }
    panels = (
        transmission_panel("fig06a", "Fig. 6a: without structure stiffness", models["fig06a"],
                           freq_hz),
        transmission_panel("fig06b", "Fig. 6b: with structure stiffness", models["fig06b"],
                           freq_hz),
    )
    return StudyResult(NAME, panels, metadata(params, freq_hz, models))
