r"""Outputs of a reduced-order sweep evaluated from the reduced coordinates.

A reduced sweep gives ``x(omega) = V y(omega)`` with ``V`` an ``n x k`` basis. The glider's
outputs only need the solution on two surfaces, and they are linear (the acceleration
field) or sesquilinear (the power) in ``x``; so the surface interpolation is applied to
the ``k`` basis columns once, and each frequency then costs ``O(k q)`` or ``O(k^2)``, with
no ``n``-sized vector:

* wing acceleration: ``a(x_q) = -omega^2 sum_j y_j U_j(x_q)``, ``U_j`` the interpolated
  column ``j`` at the surface's quadrature points (:class:`ReducedSurfaceAcceleration`,
  the same area averages as :class:`~vibroacoustic.post.acceleration.SurfaceAcceleration`);
* radiated power ``W = 1/2 Re \int p \overline{i omega u.n} dS = (omega / 2) Im(y^T R
  \bar y)`` with ``R_{jl} = \int P_j \overline{U_l . n} dS`` (:class:`ReducedWetSurfacePower`,
  the same quantity as :func:`~vibroacoustic.post.power.wet_surface_power`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from skfem import FacetBasis

from ..system.acoustic import robust_mapping
from .acceleration import SurfaceAcceleration

if TYPE_CHECKING:
    from ..system.coupled import CoupledModel

__all__ = ["ReducedSurfaceAcceleration", "ReducedWetSurfacePower"]


def _interpolate_columns(basis: FacetBasis, columns: np.ndarray) -> np.ndarray:
    """``basis.interpolate`` of each column of ``columns`` (the first ``basis.N`` rows)."""
    return np.stack([np.asarray(basis.interpolate(columns[: basis.N, j]))
                     for j in range(columns.shape[1])])


class ReducedSurfaceAcceleration:
    """Area averages of ``a = -omega^2 u`` on a surface, from reduced coordinates.

    Parameters
    ----------
    response : SurfaceAcceleration
        The full-order response (its facet basis and area are reused).
    displacement_basis : ndarray, shape (N_u, k)
        Displacement rows of the reduced basis in the structure's numbering.
    """

    def __init__(self, response: SurfaceAcceleration, displacement_basis: np.ndarray) -> None:
        self.area = response.area
        self.dx = response.basis.dx
        self.columns = _interpolate_columns(response.basis, displacement_basis)  # (k, 3, f, q)

    def __call__(self, y: np.ndarray, omega: float) -> tuple[np.ndarray, float]:
        """``(mean complex acceleration vector (3,), mean |a|)`` in m/s^2."""
        a = -omega ** 2 * np.tensordot(np.asarray(y), self.columns, axes=1)
        vector = np.sum(a * self.dx, axis=(1, 2)) / self.area
        magnitude = np.sqrt(np.sum(np.abs(a) ** 2, axis=0))
        return vector, float(np.sum(magnitude * self.dx) / self.area)


class ReducedWetSurfacePower:
    """Radiated power through the wet surface, from reduced coordinates.

    Parameters
    ----------
    model : CoupledModel
        The coupled model (its wet surface and bases).
    basis : ndarray, shape (n_dofs, k)
        The reduced basis in the joint ``[u; p]`` numbering.
    """

    def __init__(self, model: CoupledModel, basis: np.ndarray) -> None:
        u_rows, p_rows = model.split(np.asarray(basis))
        ub = model.wet_surface_basis()
        pb = FacetBasis(model.structure.mesh, model.acoustic.element, facets=model.wet_facets,
                        intorder=model.acoustic.intorder,
                        mapping=robust_mapping(model.structure.mesh))
        un = np.einsum("kijq,ijq->kjq", _interpolate_columns(ub, u_rows), ub.normals)
        ph = _interpolate_columns(pb, p_rows)
        self.matrix = np.einsum("jfq,lfq,fq->jl", ph, np.conj(un), ub.dx)  # R

    def __call__(self, y: np.ndarray, omega: float) -> float:
        """``W`` in watts."""
        y = np.asarray(y)
        return 0.5 * omega * float(np.imag(y @ self.matrix @ np.conj(y)))
