"""Systems assembled once and affine in frequency: ``A(omega) = sum_j f_j(omega) A_j``."""

from .affine import I_OMEGA, MINUS_OMEGA_SQUARED, ONE, AffineOperator, Coefficient
from .structure import WHOLE_MESH, StructuralModel, SubdomainMatrices

__all__ = [
    "AffineOperator",
    "Coefficient",
    "I_OMEGA",
    "MINUS_OMEGA_SQUARED",
    "ONE",
    "StructuralModel",
    "SubdomainMatrices",
    "WHOLE_MESH",
]
