"""Area-averaged acceleration of a structural surface (the wing's front face)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from skfem import ElementTetP2, ElementVector, FacetBasis

from ..system.acoustic import robust_mapping

if TYPE_CHECKING:
    from skfem.mesh import Mesh

__all__ = ["SurfaceAcceleration"]


class SurfaceAcceleration:
    """Area averages of ``a = -omega^2 u`` over a surface of the P2 structure.

    Parameters
    ----------
    mesh : skfem mesh
    facets : ndarray
        Facet indices of the surface.

    Calling it with the displacement DOFs ``u`` (the first ``basis.N`` entries are used)
    and ``omega`` (rad/s) returns ``(mean complex acceleration vector (3,), mean |a|)``
    in m/s^2: the vector keeps the phase (a free rigid body has ``a = F / m``); the mean
    magnitude ``(1/S) int |a| dS`` is the scalar reported as the surface's acceleration.
    """

    def __init__(self, mesh: Mesh, facets: np.ndarray) -> None:
        self.basis = FacetBasis(mesh, ElementVector(ElementTetP2()), facets=facets,
                                intorder=4, mapping=robust_mapping(mesh))
        self.area = float(np.sum(self.basis.dx))

    def __call__(self, u: np.ndarray, omega: float) -> tuple[np.ndarray, float]:
        uh = np.asarray(self.basis.interpolate(np.asarray(u)[: self.basis.N]))  # (3, f, q)
        a = -omega**2 * uh
        vector = np.sum(a * self.basis.dx, axis=(1, 2)) / self.area
        magnitude = np.sqrt(np.sum(np.abs(a) ** 2, axis=0))
        return vector, float(np.sum(magnitude * self.basis.dx) / self.area)
