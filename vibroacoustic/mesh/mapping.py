"""A sturdier isoparametric mapping for bases on curved (``MeshTet2``) meshes.

Used by every basis of the package on a curved mesh (structure, fluid, surfaces, point
location); it lives with the mesh so that the system modules share it without importing
each other.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from skfem.mapping import MappingIsoparametric
from skfem.mesh import Mesh

__all__ = ["robust_mapping"]


class _RobustIsoparametric(MappingIsoparametric):
    """scikit-fem's isoparametric mapping with a sturdier inverse: Newton from the element
    centroid, unclipped, stopping on the largest update (scikit-fem's starts at (.5, .5,
    .5), outside the reference tetrahedron, clips to the unit cube and sums the updates of
    all points, which fails to converge on thin curved elements such as a shell layer)."""

    strict = True  #: raise if the inverse does not converge (False: for point location)

    def invF(self, x: Any, tind: Any = None, newton_max_iters: int = 50,
             newton_tol: float = 1e-12) -> Any:
        X = np.full(x.shape, 0.25)
        step = np.inf
        for _ in range(newton_max_iters):
            dX = np.einsum("ijkl,jkl->ikl", self.invDF(X, tind), x - self.F(X, tind))
            X = X + dX
            step = float(np.abs(dX).max(initial=0.0))
            if step < newton_tol:
                return X
        if step < 1e-9 or not self.strict:
            return X
        raise RuntimeError("inverse isoparametric mapping did not converge "
                           f"(last step {step:.2e})")


def robust_mapping(mesh: Mesh, strict: bool = True) -> MappingIsoparametric | None:
    """A mapping for bases on curved (``MeshTet2``) meshes whose inverse converges on thin
    elements; ``None`` (scikit-fem's default) for straight-sided meshes. ``strict=False``
    returns the last Newton iterate instead of raising, for locating points (the candidate
    elements that do not contain a point need not converge; they are rejected as outside).
    """
    if mesh.affine:
        return None
    attr = "_robust_mapping" if strict else "_locating_mapping"
    if not hasattr(mesh, attr):
        mapping = _RobustIsoparametric(mesh, mesh.elem(), mesh.bndelem)
        mapping.strict = strict
        object.__setattr__(mesh, attr, mapping)
    return getattr(mesh, attr)
