"""Solvers: direct sparse factorisation, and the sweep engine that solves a frequency
problem at many frequencies (direct or reduced-order, checkpointed, in parallel).

The engine's entry point is :func:`vibroacoustic.solve.frequency.sweep` (the name
``vibroacoustic.solve.sweep`` is the module of :func:`direct_sweep`)."""

from .direct import (
    BACKENDS,
    Factorization,
    MumpsFactorization,
    SuperLUFactorization,
    available_backends,
    default_backend,
    factorize,
)
from .frequency import (
    Checkpoints,
    Direct,
    Executor,
    FrequencyProblem,
    Output,
    Reduced,
    SweepResult,
    sweep_many,
)
from .harmonic import HarmonicProblem, HarmonicSolution
from .sweep import DirectSweepResult, direct_sweep

__all__ = [
    "BACKENDS",
    "Factorization",
    "MumpsFactorization",
    "SuperLUFactorization",
    "available_backends",
    "default_backend",
    "factorize",
    "Checkpoints",
    "Direct",
    "Executor",
    "FrequencyProblem",
    "Output",
    "Reduced",
    "SweepResult",
    "sweep_many",
    "HarmonicProblem",
    "HarmonicSolution",
    "DirectSweepResult",
    "direct_sweep",
]
