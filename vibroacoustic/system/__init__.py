"""Systems assembled once and affine in frequency: ``A(omega) = sum_j f_j(omega) A_j``."""

from .acoustic import AcousticModel, AffineLoad, robust_mapping
from .affine import I_OMEGA, MINUS_OMEGA_SQUARED, ONE, AffineOperator, Coefficient
from .coupled import CoupledModel
from .design import DesignOperator
from .structure import WHOLE_MESH, StructuralModel, SubdomainMatrices

__all__ = [
    "AcousticModel",
    "AffineLoad",
    "CoupledModel",
    "DesignOperator",
    "robust_mapping",
    "AffineOperator",
    "Coefficient",
    "I_OMEGA",
    "MINUS_OMEGA_SQUARED",
    "ONE",
    "StructuralModel",
    "SubdomainMatrices",
    "WHOLE_MESH",
]
