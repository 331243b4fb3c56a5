"""Solvers: direct sparse factorisation (later: frequency sweeps and reduced-order models)."""

from .direct import (
    BACKENDS,
    Factorization,
    MumpsFactorization,
    SuperLUFactorization,
    available_backends,
    default_backend,
    factorize,
)
from .harmonic import HarmonicProblem, HarmonicSolution

__all__ = [
    "BACKENDS",
    "Factorization",
    "MumpsFactorization",
    "SuperLUFactorization",
    "available_backends",
    "default_backend",
    "factorize",
    "HarmonicProblem",
    "HarmonicSolution",
]
