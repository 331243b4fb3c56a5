r"""Preconditioners on shifted operators, from arrays: elasticity, Helmholtz, coupled u-p.

Every preconditioner here is one V-cycle of an AMG hierarchy (:class:`.AMGPreconditioner`)
built on a *shifted* matrix

.. math:: P = A(\omega) + (1 - s)\,\omega^2 M
          \quad(= K - s\,\omega^2 M \ \text{for}\ A = K - \omega^2 M),

with ``M`` the matrix multiplying ``-omega^2`` in ``A`` and ``s`` the shift:

* elasticity (:func:`elasticity_preconditioner`): ``s <= 0`` real, so that ``P`` is
  positive definite (``s = 0`` is the stiffness alone, singular for a free structure;
  ``s = -1`` is ``K + omega^2 M``), optionally only its real part, with the rigid-body
  modes as near-null space and 3 x 3 BSR blocks (the P2 vector numbering interleaves x,
  y, z). Pressure unknowns of a mixed P2/P1 solid, numbered after the displacements, get
  a block-triangular step with a Schur complement approximation, factorised exactly (it
  is small).
* Helmholtz (:func:`shifted_laplacian_preconditioner`): the complex shifted Laplacian
  ``s = 1 - 0.5 i`` (Erlangga, Oosterlee & Vuik, SIAM J. Sci. Comput. 27, 2006) on the
  whole acoustic operator (PML and absorbing terms included), complex AMG. With
  ``exp(+i omega t)`` an absorbing boundary adds ``+i (omega/c) B`` to ``A``; the shift
  adds ``+0.5 i omega^2 M``, of the same sign, so the imaginary parts do not cancel.
* coupled u-p of Eq. (21) (:func:`coupled_block_preconditioner`): block Gauss-Seidel,
  structure first,

  .. math:: z_u = P_u^{-1} r_u, \qquad z_p = P_p^{-1} (r_p - A_{pu} z_u).

The inputs are arrays: the matrix, the mass matrices, the rigid-body mode vectors, the
number of displacement unknowns and the structure/fluid split. :mod:`.factories` takes
them from the system models.
"""

from __future__ import annotations

import logging
import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ... import _validate as check
from ._matrices import as_square, check_same_shape
from .preconditioners import (
    AMGPreconditioner,
    BlockTriangularPreconditioner,
    Preconditioner,
    SparseLUPreconditioner,
)

if TYPE_CHECKING:
    from ..._types import MatrixLike

__all__ = [
    "ELASTICITY_AMG_OPTIONS",
    "coupled_block_preconditioner",
    "elasticity_preconditioner",
    "shifted_laplacian_preconditioner",
]

logger = logging.getLogger(__name__)


#: pyamg options :func:`elasticity_preconditioner` uses unless told otherwise. With
#: pyamg's defaults (strength threshold 0, Jacobi-smoothed prolongation) GMRES on the
#: coarse glider structure in vacuo (26 k unknowns, aluminium shells and mixed rubber
#: rings) stalled at residual 3e-2 after 1500 iterations at 100 Hz; dropping connections
#: weaker than 0.1 (aggregates stop at the aluminium-rubber interfaces, a stiffness jump
#: of 1e4) and energy-minimising prolongation reached 1e-8 in 228 iterations.
ELASTICITY_AMG_OPTIONS: dict[str, Any] = {
    "strength": ("symmetric", {"theta": 0.1}),
    "smooth": ("energy", {"degree": 2}),
    "max_coarse": 500,
}


def _shifted(matrix: sp.csr_matrix, mass: sp.spmatrix | None, omega: float,
             shift: complex) -> sp.csr_matrix:
    """``A + (1 - shift) omega^2 M`` (``A`` itself without a mass)."""
    if mass is None or omega == 0.0 or shift == 1.0:
        return matrix.copy()
    out = matrix + (1.0 - shift) * omega * omega * mass
    return sp.csr_matrix(out)


def _shift_value(name: str, shift: Any) -> complex:
    if isinstance(shift, bool) or not isinstance(shift, (int, float, complex, np.number)):
        raise ValueError(f"{name}={shift!r} is not allowed: must be a finite real or complex "
                         "number")
    value = complex(shift)
    if not (math.isfinite(value.real) and math.isfinite(value.imag)):
        raise ValueError(f"{name}={shift!r} is not allowed: must be finite")
    return value



def elasticity_preconditioner(matrix: MatrixLike, *, mass: MatrixLike | None = None,
                              omega: float = 0.0, shift: complex = -1.0,
                              near_null_space: ArrayLike | None = None,
                              blocksize: int | None = None, real: bool = True,
                              n_displacement: int | None = None,
                              pressure_schur: MatrixLike | None = None, **options: Any
                              ) -> Preconditioner:
    r"""Smoothed-aggregation AMG for a (possibly mixed) elastodynamic matrix.

    On the displacement block the hierarchy is built on

    .. math:: P_{uu} = A_{uu} + (1 - s)\,\omega^2 M_{uu}
              \quad(= K_{uu} - s\,\omega^2 M_{uu}),

    (its real part with ``real=True``) with ``near_null_space`` (the rigid-body modes) as
    candidates and ``blocksize`` x ``blocksize`` BSR blocks. ``s = -1`` (default) keeps
    ``P`` positive definite for a free structure, where ``K`` alone is singular.

    Parameters
    ----------
    matrix : sparse matrix, (n, n)
        ``A(omega) = K - omega^2 M`` (N/m), displacement unknowns first.
    mass : sparse matrix, (n, n), optional
        ``M`` (kg); needed for a shift other than 1.
    omega : float, optional
        Angular frequency of ``matrix``, rad/s (>= 0).
    shift : complex, optional
        ``s`` above: ``1`` is ``A`` itself, ``0`` the stiffness, ``-1`` (default) ``K +
        omega^2 M``; complex values (e.g. ``1 - 0.5j``) give a complex-shifted operator
        (use ``real=False`` then).
    near_null_space : array, (n, k), optional
        The rigid-body modes restricted to the unknowns (e.g. those of
        :meth:`~vibroacoustic.system.structure.StructuralModel.rigid_body_modes`); only
        its displacement rows are used. Default: the constant vector per unknown (scalar
        AMG).
    blocksize : int, optional
        Default 3 when ``near_null_space`` is given and the displacement count is a
        multiple of 3 (P2 vector DOFs interleave x, y, z), else 1.
    real : bool, optional
        AMG on the real part (default; with light damping it is close to ``P``).
    n_displacement : int, optional
        Number of displacement unknowns (default ``n``: no pressure unknowns). With fewer,
        the trailing unknowns (mixed P2/P1 pressure) get a block-triangular step.
    pressure_schur : sparse matrix, (n - n_displacement,) * 2, optional
        Approximation of the pressure Schur complement ``A_qq - A_qu A_uu^{-1} A_uq``,
        solved exactly. Default ``A_qq - A_qu diag(P_uu)^{-1} A_uq``, a generic fallback;
        the mass-based one of :func:`~.factories.structure_preconditioner` is the
        standard choice for nearly incompressible solids (spectrally equivalent to the
        true Schur complement).
    **options
        Passed to :class:`AMGPreconditioner`, over :data:`ELASTICITY_AMG_OPTIONS`.

    Returns
    -------
    Preconditioner
        :class:`AMGPreconditioner`, or :class:`BlockTriangularPreconditioner` (u, then
        pressure) for a mixed matrix.
    """
    a = as_square(matrix)
    n = a.shape[0]
    omega = check.non_negative("omega", omega)
    s = _shift_value("shift", shift)
    m = None if mass is None else check_same_shape("mass", mass, a.shape)
    if m is None and s != 1.0 and omega > 0.0:
        raise ValueError(f"mass=None is not allowed with shift={shift!r} and omega={omega!r}: "
                         "the shift needs the mass matrix")
    n_u = n if n_displacement is None else n_displacement
    if isinstance(n_u, bool) or not isinstance(n_u, (int, np.integer)) or not 0 < n_u <= n:
        raise ValueError(f"n_displacement={n_displacement!r} is not allowed: must be an "
                         f"integer in (0, {n}]")
    b = None
    if near_null_space is not None:
        b = np.asarray(near_null_space)
        if b.ndim != 2 or b.shape[0] not in (n, n_u):
            raise ValueError(f"near_null_space.shape={b.shape} is not allowed: must be "
                             f"({n}, k) or ({n_u}, k)")
        b = b[:n_u]
    if blocksize is None:
        blocksize = 3 if (b is not None and n_u % 3 == 0) else 1
    auu = a[:n_u, :n_u].tocsr()
    muu = None if m is None else m[:n_u, :n_u].tocsr()
    puu = _shifted(auu, muu, omega, s)
    start = time.perf_counter()
    amg = AMGPreconditioner(puu, near_null_space=b, blocksize=blocksize, real=real,
                            **{**ELASTICITY_AMG_OPTIONS, **options})
    amg.kind = "amg-sa-elasticity"
    amg.options.update({"shift": repr(s), "omega": omega})
    if n_u == n:
        return amg
    aqu, auq, aqq = a[n_u:, :n_u], a[:n_u, n_u:], a[n_u:, n_u:]
    if pressure_schur is None:
        d = puu.diagonal()
        d = np.where(np.abs(d) > 0, d, 1.0)
        schur = aqq - aqu @ sp.diags(1.0 / d) @ auq
        schur_kind = "A_qq - A_qu diag(P_uu)^-1 A_uq"
    else:
        schur = check_same_shape("pressure_schur", pressure_schur, (n - n_u, n - n_u))
        schur_kind = "given"
    lu = SparseLUPreconditioner(schur)
    lu.kind = f"sparse-lu ({schur_kind})"
    block = BlockTriangularPreconditioner(a, int(n_u), amg, lu, lower=True)
    block.kind = "block-triangular (displacement AMG, pressure Schur)"
    block.setup_time_s = time.perf_counter() - start
    return block


def shifted_laplacian_preconditioner(matrix: MatrixLike, mass: MatrixLike, omega: float, *,
                                     shift: complex = 1 - 0.5j, **options: Any
                                     ) -> AMGPreconditioner:
    r"""Complex smoothed-aggregation AMG on the shifted Laplacian of a Helmholtz operator.

    .. math:: P = A(\omega) + (1 - s)\,\omega^2 M = K - s\,\omega^2 M
              + (\text{PML/absorbing terms of } A),

    for ``A = K - omega^2 M + ...`` with ``M`` the mass over ``c^2`` (so ``omega^2 M =
    k^2 M_1``), or ``A = K - k^2 M_1`` with ``omega = k`` and the unit mass ``M_1``.

    Parameters
    ----------
    matrix : sparse matrix, (n, n)
        ``A(omega)``.
    mass : sparse matrix, (n, n)
        The matrix multiplying ``-omega^2`` in ``A``.
    omega : float
        Angular frequency (or wavenumber, see above), > 0.
    shift : complex, optional
        ``s``; default ``1 - 0.5i``. ``shared/SOLVERS.md`` measured ``1 - 1i`` (264
        iterations) and ``1 - 0.5i`` (357) on a 149 k-DOF P1 problem at 2 kHz in air.
    **options
        Passed to :class:`AMGPreconditioner`.
    """
    a = as_square(matrix)
    m = check_same_shape("mass", mass, a.shape)
    omega = check.positive("omega", omega)
    s = _shift_value("shift", shift)
    if s.imag == 0.0:
        logger.warning("shift=%r has no imaginary part: the shifted Laplacian is then as "
                       "indefinite as the operator", shift)
    p = _shifted(a.astype(complex), m, omega, s)
    amg = AMGPreconditioner(p, real=False, **options)
    amg.kind = "amg-sa-shifted-laplacian"
    amg.options.update({"shift": repr(s), "omega": omega})
    return amg


def coupled_block_preconditioner(matrix: MatrixLike, split: int, omega: float, *,
                                 structure_mass: MatrixLike, fluid_mass: MatrixLike,
                                 near_null_space: ArrayLike | None = None,
                                 n_displacement: int | None = None,
                                 pressure_schur: MatrixLike | None = None,
                                 structure_shift: complex = -1.0,
                                 fluid_shift: complex = 1 - 0.5j, real: bool = True,
                                 structure_options: dict | None = None,
                                 fluid_options: dict | None = None
                                 ) -> BlockTriangularPreconditioner:
    r"""Block Gauss-Seidel preconditioner for the coupled u-p matrix of Eq. (21).

    With the structural unknowns first (``split`` of them) and the fluid's after,

    .. math:: z_u = P_u^{-1} r_u, \qquad z_p = P_p^{-1}(r_p - A_{pu} z_u),

    ``P_u`` the :func:`elasticity_preconditioner` of the structural block, ``P_p`` the
    :func:`shifted_laplacian_preconditioner` of the fluid block (PML terms included) and
    ``A_pu`` the block of ``matrix`` that drives the fluid by the wall acceleration.

    Parameters
    ----------
    matrix : sparse matrix, (n, n)
        ``A(omega)``, structural unknowns first.
    split : int
        Structural unknowns (``0 < split < n``).
    omega : float
        rad/s (> 0).
    structure_mass : sparse matrix, (split, split)
        Mass of the structural block, kg (the ``M`` of its shift).
    fluid_mass : sparse matrix, (n - split, n - split)
        The matrix multiplying ``-omega^2`` in the fluid block.
    near_null_space, n_displacement, pressure_schur : optional
        Of the structural block, as in :func:`elasticity_preconditioner`: its rigid-body
        modes ``(split, k)``, its displacement unknowns (the rest are mixed-solid
        pressures) and their Schur complement approximation.
    structure_shift, fluid_shift : complex, optional
        ``s`` of each block (see the module docstring).
    real : bool, optional
        Real AMG for the structural block.
    structure_options, fluid_options : dict, optional
        Passed to the two AMG hierarchies.

    Returns
    -------
    BlockTriangularPreconditioner
    """
    a = as_square(matrix)
    n = a.shape[0]
    omega = check.positive("omega", omega)
    if isinstance(split, bool) or not isinstance(split, (int, np.integer)) \
            or not 0 < split < n:
        raise ValueError(f"split={split!r} is not allowed: must be an integer in (0, {n}): "
                         "the coupled preconditioner needs structural and fluid unknowns")
    ps = elasticity_preconditioner(a[:split, :split], mass=structure_mass, omega=omega,
                                   shift=structure_shift, near_null_space=near_null_space,
                                   real=real, n_displacement=n_displacement,
                                   pressure_schur=pressure_schur,
                                   **(structure_options or {}))
    pp = shifted_laplacian_preconditioner(a[split:, split:], fluid_mass, omega,
                                          shift=fluid_shift, **(fluid_options or {}))
    block = BlockTriangularPreconditioner(a, split, ps, pp, lower=True)
    block.kind = "block-triangular (structure AMG, fluid shifted Laplacian)"
    return block
