"""Weak forms, as small scikit-fem forms (cf. ``skfem.models``): elasticity so far."""

from .elasticity import (
    body_force,
    divergence_form,
    mass_form,
    shear_form,
    strain_energy_form,
    surface_traction,
)

__all__ = [
    "body_force",
    "divergence_form",
    "mass_form",
    "shear_form",
    "strain_energy_form",
    "surface_traction",
]
