"""Weak forms, as small scikit-fem forms (cf. ``skfem.models``): elasticity, acoustics
(Helmholtz, PML, absorbing boundaries) and the wet-surface coupling."""

from .acoustics import (
    PMLProfile,
    bayliss_turkel_residual,
    boundary_mass_form,
    boundary_source_form,
    helmholtz_mass_form,
    helmholtz_stiffness_form,
    pml_stretch,
    radial_stiffness_form,
    surface_gradient_form,
    tangential_stiffness_form,
    weighted_mass_form,
)
from .coupling import pressure_traction_form, wet_surface_coupling_form
from .elasticity import (
    body_force,
    divergence_form,
    mass_form,
    shear_form,
    surface_traction,
)

__all__ = [
    "PMLProfile",
    "bayliss_turkel_residual",
    "boundary_mass_form",
    "boundary_source_form",
    "helmholtz_mass_form",
    "helmholtz_stiffness_form",
    "pml_stretch",
    "pressure_traction_form",
    "radial_stiffness_form",
    "surface_gradient_form",
    "tangential_stiffness_form",
    "weighted_mass_form",
    "wet_surface_coupling_form",
    "body_force",
    "divergence_form",
    "mass_form",
    "shear_form",
    "surface_traction",
]
