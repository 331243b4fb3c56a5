r"""Preconditioners for the system models: take the arrays from a model, then build.

:func:`structure_preconditioner` (a
:class:`~vibroacoustic.system.structure.StructuralModel`) and :func:`coupled_preconditioner`
(a :class:`~vibroacoustic.system.coupled.CoupledModel`, Eq. (21)) read from the model what
the array-level builders of :mod:`.shifted` need, restricted to the solved unknowns:

* the operator ``A(omega)`` and the mass ``M`` of the structure, its rigid-body modes, the
  number of displacement unknowns (the mixed P2/P1 rubber adds pressure unknowns after
  them) and, for mixed subdomains, the pressure Schur complement approximation

  .. math:: S \approx -\sum_s \Big(\frac{1}{\lambda_s^*} + \frac{1}{\mu_s^*}\Big) M_{p,s};

* for the coupled model, the structure/fluid split and the fluid matrix multiplying
  ``-omega^2`` (the mass over ``c^2``).

This is the only module of the iterative path that knows the system models.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ... import _validate as check
from ...system import MINUS_OMEGA_SQUARED, CoupledModel, StructuralModel
from ._matrices import check_same_shape
from .preconditioners import BlockTriangularPreconditioner, Preconditioner
from .shifted import coupled_block_preconditioner, elasticity_preconditioner

if TYPE_CHECKING:
    from ..._types import MatrixLike
    from ...materials import SolidMaterial

__all__ = ["coupled_preconditioner", "structure_preconditioner"]


def _active(active: ArrayLike | None, n: int) -> np.ndarray:
    if active is None:
        return np.arange(n)
    idx = np.unique(np.asarray(active, dtype=np.int64))
    if idx.size == 0 or idx[0] < 0 or idx[-1] >= n:
        raise ValueError(f"active must be a non-empty set of indices in [0, {n}), got "
                         f"{idx.size} indices")
    return idx


def _check_model(name: str, model: Any, kind: type) -> None:
    if not isinstance(model, kind):
        raise ValueError(f"{name} of type {type(model).__name__} is not allowed: must be a "
                         f"{kind.__name__}")


def _mass_term(terms: Any) -> sp.csr_matrix:
    """Sum of the matrices whose coefficient is ``-omega^2`` in ``(coefficient, matrix)``
    terms."""
    found = [m for c, m in terms
             if c is MINUS_OMEGA_SQUARED or c.name == MINUS_OMEGA_SQUARED.name]
    if not found:
        raise ValueError("the operator has no '-omega^2' term: no mass to shift")
    return sp.csr_matrix(sum(found))


def _mixed_schur(model: StructuralModel, materials: Any) -> sp.csr_matrix:
    """``-sum_s (1/lambda_s + 1/mu_s) M_{p,s}`` on the model's pressure numbering."""
    n_p = model.n_dofs - model.basis.N
    total = sp.csr_matrix((n_p, n_p), dtype=complex)
    for name, block in model.blocks.items():
        if block.pressure_mass is None:
            continue
        material = (materials or {}).get(name, model.materials[name])
        lam, mu = material.lame_parameters
        total = total - (1.0 / lam + 1.0 / mu) * block.pressure_mass
    return total.tocsr()


def _structure_arrays(model: StructuralModel, materials: Mapping | None, act: np.ndarray
                      ) -> dict[str, Any]:
    """Mass, rigid-body modes, displacement count and pressure Schur complement
    approximation of ``model`` on the unknowns ``act``: the structural keyword arguments
    of :func:`~.shifted.elasticity_preconditioner`."""
    mass = model.mass(materials)[act][:, act]
    modes = model.rigid_body_modes()[act]
    n_u = int(np.count_nonzero(act < model.basis.N))
    schur = None
    if n_u < act.size:
        pressure = act[n_u:] - model.basis.N
        schur = _mixed_schur(model, materials)[pressure][:, pressure]
    # The active displacement DOFs are whole nodes (every element holds all 3
    # components), so the 3 x 3 blocks stay aligned after the restriction.
    return {"mass": mass, "near_null_space": modes, "n_displacement": n_u,
            "pressure_schur": schur}


def structure_preconditioner(model: StructuralModel, omega: float, *,
                             materials: Mapping[str, SolidMaterial] | None = None,
                             active: ArrayLike | None = None,
                             matrix: MatrixLike | None = None, shift: complex = -1.0,
                             real: bool = True, **options: Any) -> Preconditioner:
    r""":func:`~.shifted.elasticity_preconditioner` for a
    :class:`~vibroacoustic.system.structure.StructuralModel`.

    Takes the mass, the rigid-body modes and, for mixed (rubber) subdomains, the Schur
    complement approximation

    .. math:: S \approx -\sum_s \Big(\frac{1}{\lambda_s^*} + \frac{1}{\mu_s^*}\Big) M_{p,s}

    (``C = -sum M_p / lambda`` plus the pressure mass over the shear modulus, which
    approximates ``-B K_uu^{-1} B^T`` in a nearly incompressible solid) from the model.

    Parameters
    ----------
    model : StructuralModel
    omega : float
        rad/s.
    materials : mapping, optional
        Material overrides, as in :meth:`StructuralModel.operator`.
    active : array of int, optional
        The unknowns of the solved system (e.g. ``model.dofs``), default all.
    matrix : sparse matrix, optional
        ``A(omega)`` on ``active`` (default built from the model).
    shift, real, **options
        As in :func:`~.shifted.elasticity_preconditioner`.
    """
    _check_model("model", model, StructuralModel)
    omega = check.non_negative("omega", omega)
    act = _active(active, model.n_dofs)
    if matrix is None:
        a = model.operator(materials)(omega)[act][:, act]
    else:
        a = check_same_shape("matrix", matrix, (act.size, act.size))
    return elasticity_preconditioner(a, omega=omega, shift=shift, real=real,
                                     **_structure_arrays(model, materials, act), **options)


def coupled_preconditioner(model: CoupledModel, omega: float, *,
                           materials: Mapping[str, SolidMaterial] | None = None,
                           active: ArrayLike | None = None, matrix: MatrixLike | None = None,
                           structure_shift: complex = -1.0, fluid_shift: complex = 1 - 0.5j,
                           real: bool = True, structure_options: dict | None = None,
                           fluid_options: dict | None = None
                           ) -> BlockTriangularPreconditioner:
    r"""Block Gauss-Seidel preconditioner for Eq. (21), structure first:

    .. math:: z_u = P_u^{-1} r_u, \qquad z_p = P_p^{-1}(r_p - A_{pu} z_u),

    ``P_u`` as in :func:`structure_preconditioner`, ``P_p`` the shifted Laplacian of the
    fluid block (:func:`~.shifted.shifted_laplacian_preconditioner`, PML terms included),
    ``A_pu = omega^2 rho K_as^T`` the fluid's drive by the wall acceleration
    (:func:`~.shifted.coupled_block_preconditioner` with the model's arrays).

    Parameters
    ----------
    model : CoupledModel
    omega : float
        rad/s (> 0).
    materials : mapping, optional
        Structural material overrides.
    active : array of int, optional
        Joint unknowns of the solved system (e.g. ``model.dofs``), default all.
    matrix : sparse matrix, optional
        ``A(omega)`` on ``active`` (default built from the model).
    structure_shift, fluid_shift : complex, optional
        ``s`` of each block (see :mod:`.shifted`).
    real : bool, optional
        Real AMG for the structure block.
    structure_options, fluid_options : dict, optional
        Passed to the two AMG hierarchies.
    """
    _check_model("model", model, CoupledModel)
    omega = check.positive("omega", omega)
    act = _active(active, model.n_dofs)
    a = model.operator(materials)(omega)[act][:, act] if matrix is None \
        else check_same_shape("matrix", matrix, (act.size, act.size))
    split = int(np.count_nonzero(act < model.n_u))
    if not 0 < split < act.size:
        raise ValueError(f"active has {split} structural and {act.size - split} fluid "
                         "unknowns: the coupled preconditioner needs both")
    structure = _structure_arrays(model.structure, materials, act[:split])
    fluid_act = act[split:] - model.n_u
    fluid_mass = _mass_term(model.acoustic.terms)[fluid_act][:, fluid_act]
    return coupled_block_preconditioner(
        a, split, omega, structure_mass=structure["mass"], fluid_mass=fluid_mass,
        near_null_space=structure["near_null_space"],
        n_displacement=structure["n_displacement"],
        pressure_schur=structure["pressure_schur"], structure_shift=structure_shift,
        fluid_shift=fluid_shift, real=real, structure_options=structure_options,
        fluid_options=fluid_options)
