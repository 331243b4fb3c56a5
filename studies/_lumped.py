"""Shared pieces of the lumped-model studies (Figs. 6-10): frequency grid, sweeps, panels."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from vibroacoustic.lumped import PAPER_CASE, IsolationParameters, SpringMassChain
from vibroacoustic.results import Panel, format_value

#: 1-1000 Hz in 0.25 Hz steps: every natural frequency of the paper's cases and of the
#: stiffness variations below lies in it, and the undamped peaks are resolved to 0.25 Hz.
FREQ_HZ = np.arange(1.0, 1000.0 + 1e-9, 0.25)

#: Isolator stiffnesses of Figs. 7-8: half, equal to and twice the paper's 1e7 N/m.
ISOLATOR_STIFFNESSES = (5e6, 1e7, 2e7)
#: Structure stiffnesses of Figs. 9-10: half, equal to and twice the paper's 5e8 N/m.
STRUCTURE_STIFFNESSES = (2.5e8, 5e8, 1e9)

YLABEL = "Force transmission ratio η (dB)"


def stage_model(params: IsolationParameters, stage: str, *, structure_stiffness: bool = True
                ) -> SpringMassChain:
    """``params.single_stage()`` or ``params.two_stage()`` by name."""
    if stage == "single_stage":
        return params.single_stage(structure_stiffness=structure_stiffness)
    if stage == "two_stage":
        return params.two_stage(structure_stiffness=structure_stiffness)
    raise ValueError(f"stage={stage!r} is not allowed: must be 'single_stage' or 'two_stage'")


def parameter_sweep(stage: str, parameter: str, values: Sequence[float],
                    base: IsolationParameters = PAPER_CASE) -> dict[str, SpringMassChain]:
    """Elastic models of ``stage`` with ``parameter`` set to each of ``values``.

    Curve names read like ``two_stage_elastic_k1=5e6``.
    """
    return {
        f"{stage}_elastic_{parameter}={format_value(v)}":
            stage_model(base.replace(**{parameter: v}), stage)
        for v in values
    }


def transmission_panel(name: str, title: str, models: Mapping[str, SpringMassChain],
                       freq_hz: np.ndarray = FREQ_HZ) -> Panel:
    """A panel of ``20 lg H`` for each model."""
    curves = {key: m.force_transmission_db(freq_hz) for key, m in models.items()}
    return Panel(name, title, freq_hz, curves, YLABEL)


def natural_frequencies(models: Mapping[str, SpringMassChain]) -> dict[str, list[float]]:
    """Undamped natural frequencies (Hz, rounded to 0.01) of each model, for metadata."""
    return {key: [round(float(f), 2) for f in m.natural_frequencies()]
            for key, m in models.items()}


def metadata(params: IsolationParameters, freq_hz: np.ndarray,
             panels_models: Mapping[str, Mapping[str, SpringMassChain]]) -> dict:
    """Metadata shared by the lumped studies."""
    return {
        "model": "lumped spring-mass chain, Liu et al. 2022 Eqs. (1)-(10)",
        "solver": "numpy.linalg.solve on the dense dynamic stiffness, batched over frequency",
        "parameters": {k: getattr(params, k) for k in params.__dataclass_fields__},
        "frequency_hz": {"min": float(freq_hz[0]), "max": float(freq_hz[-1]),
                         "count": int(freq_hz.size)},
        "natural_frequencies_hz": {
            panel: natural_frequencies(models) for panel, models in panels_models.items()
        },
    }
