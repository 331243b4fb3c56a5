r"""Outputs of a reduced-order sweep evaluated from the reduced coordinates.

A reduced sweep gives ``x(omega) = V y(omega)`` with ``V`` an ``n x k`` basis. The glider's
outputs only need the solution on two surfaces, and they are linear (the acceleration
field) or sesquilinear (the power) in ``x``; so the surface interpolation is applied to
the ``k`` basis columns once, and each frequency then costs ``O(k q)`` or ``O(k^2)``, with
no ``n``-sized vector:

* wing acceleration: ``a(x_q) = -omega^2 sum_j y_j U_j(x_q)``, ``U_j`` the interpolated
  column ``j`` at the surface's quadrature points (:class:`ReducedSurfaceAcceleration`,
  the same surface averages as :class:`~vibroacoustic.post.acceleration.SurfaceAcceleration`);
  the mean vector is linear in ``y`` (``(1/S) \int U_j dS`` once per basis), the mean
  square a Hermitian form, ``(1/S) \int |a|^2 dS = omega^4 y^H G y / S`` with
  ``G_{jl} = \int \overline{U_j} . U_l dS`` (``k x k``, once per basis), so the RMS
  costs ``O(k^2)``; only the mean magnitude needs the field at the points, ``O(k q)``;
* radiated power ``W = 1/2 Re \int p \overline{i omega u.n} dS = (omega / 2) Im(y^T R
  \bar y)`` with ``R_{jl} = \int P_j \overline{U_l . n} dS`` (:class:`ReducedWetSurfacePower`,
  the same quantity as :func:`~vibroacoustic.post.power.wet_surface_power`);
* outgoing-wave power on a sphere ``W_out = sum |a_nm|^2 / (2 rho c k^2)``
  (:class:`ReducedOutgoingPower`, the same quantity as
  :class:`~vibroacoustic.post.outgoing.OutgoingWavePower`): the harmonic moments of ``p``
  and ``d_r p`` are real matrices applied to the ``k`` basis columns once (``(N + 1)^2 x
  k`` each), so each frequency costs ``O(N^2 k)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from skfem import FacetBasis

from ..system.acoustic import robust_mapping
from .acceleration import SurfaceAcceleration, SurfaceAverages, interpolate_columns
from .outgoing import ReducedOutgoingPower

if TYPE_CHECKING:
    from ..system.coupled import CoupledModel

__all__ = ["ReducedOutgoingPower", "ReducedSurfaceAcceleration", "ReducedWetSurfacePower"]


class ReducedSurfaceAcceleration:
    r"""Surface averages of ``a = -omega^2 u`` on a surface, from reduced coordinates.

    Parameters
    ----------
    response : SurfaceAcceleration
        The full-order response (its facet basis and area are reused).
    displacement_basis : ndarray, shape (N_u, k)
        Displacement rows of the reduced basis in the structure's numbering.

    Attributes
    ----------
    gram : ndarray, shape (k, k)
        ``G_{jl} = \int \overline{U_j} . U_l dS`` (Hermitian, m^2 times the basis' units
        squared): the mean square of ``u = V y`` is ``y^H G y / S``.
    mean_columns : ndarray, shape (k, 3)
        ``(1/S) \int U_j dS``.
    """

    def __init__(self, response: SurfaceAcceleration, displacement_basis: np.ndarray) -> None:
        self.area = response.area
        self.dx = response.basis.dx
        self.columns = response.interpolate(np.asarray(displacement_basis))  # (k, 3, f, q)
        self.gram = np.einsum("jifq,lifq,fq->jl", np.conj(self.columns), self.columns, self.dx)
        self.gram = 0.5 * (self.gram + self.gram.conj().T)  # Hermitian to rounding: exactly
        self.mean_columns = np.einsum("jifq,fq->ji", self.columns, self.dx) / self.area

    def __call__(self, y: np.ndarray, omega: float) -> SurfaceAverages:
        """The :class:`~vibroacoustic.post.acceleration.SurfaceAverages` (mean vector, mean
        magnitude, RMS) in m/s^2 of ``x = V y``; ``y`` of shape ``(k,)``, or ``(k, r)``
        for ``r`` solutions (a leading dimension ``r`` in the result)."""
        y = np.asarray(y)
        yk = y.reshape(y.shape[0], -1)  # (k, r)
        scale = -omega ** 2
        vector = scale * (yk.T @ self.mean_columns)  # (r, 3)
        # y^H G y as one matrix product (a three-operand einsum would loop without BLAS)
        square = np.real(np.einsum("jr,jr->r", np.conj(yk), self.gram @ yk))
        rms = omega ** 2 * np.sqrt(np.maximum(square, 0.0) / self.area)
        a = scale * np.tensordot(yk.T, self.columns, axes=1)  # (r, 3, f, q)
        magnitude = np.sqrt(np.sum(np.abs(a) ** 2, axis=1))
        mean_abs = np.einsum("rfq,fq->r", magnitude, self.dx) / self.area
        if y.ndim == 1:
            return SurfaceAverages(vector[0], mean_abs[0], rms[0])
        return SurfaceAverages(vector, mean_abs, rms)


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
        un = np.einsum("kijq,ijq->kjq", interpolate_columns(ub, u_rows), ub.normals)
        ph = interpolate_columns(pb, p_rows)
        self.matrix = np.einsum("jfq,lfq,fq->jl", ph, np.conj(un), ub.dx)  # R

    def __call__(self, y: np.ndarray, omega: float) -> float | np.ndarray:
        """``W`` in watts of ``x = V y``; ``y`` of shape ``(k,)`` (a float), or ``(k, r)``
        for ``r`` solutions (an array ``(r,)``)."""
        y = np.asarray(y)
        yk = y.reshape(y.shape[0], -1)
        power = 0.5 * omega * np.imag(np.einsum("jr,jr->r", yk, self.matrix @ np.conj(yk)))
        return float(power[0]) if y.ndim == 1 else power
