"""Reduced-order frequency sweeps: moment matching at greedily chosen expansion points (and,
for many designs of one operator, at greedily chosen (design, frequency) samples)."""

from .designs import DesignSweepResult, design_sweep, design_sweep_fingerprint
from .krylov import MomentBasis, moment_basis
from .sketch import sparse_sign_embedding
from .sweep import ReducedSweepResult, reduced_sweep, reduced_sweep_bytes, \
    reduced_sweep_fingerprint
from .taylor import taylor_coefficients

__all__ = [
    "DesignSweepResult",
    "MomentBasis",
    "ReducedSweepResult",
    "design_sweep",
    "design_sweep_fingerprint",
    "moment_basis",
    "reduced_sweep",
    "reduced_sweep_bytes",
    "reduced_sweep_fingerprint",
    "sparse_sign_embedding",
    "taylor_coefficients",
]
