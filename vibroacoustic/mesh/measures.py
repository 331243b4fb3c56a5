"""Volumes and areas of named groups of a loaded mesh, by quadrature.

On a :class:`skfem.MeshTet2` the quadrature follows the curved (quadratic) geometry, so
cylinder volumes come out within ~1e-4 of closed form on coarse meshes, where a straight
sided mesh with 16 segments per turn is off by ~2.6 %.
"""

from __future__ import annotations

import numpy as np
from skfem import Basis, FacetBasis, MeshTet1, MeshTet2
from skfem.element import ElementTetP0

from .loader import facet_sides

__all__ = ["subdomain_volumes", "subdomain_centroids", "boundary_areas",
           "interface_is_conforming", "node_count"]


def _intorder(mesh: MeshTet1) -> int:
    return 4 if isinstance(mesh, MeshTet2) else 1


def subdomain_volumes(mesh: MeshTet1) -> dict[str, float]:
    """Volume of each named subdomain, m^3."""
    basis = Basis(mesh, ElementTetP0(), intorder=_intorder(mesh))
    per_element = np.asarray(basis.dx).sum(axis=1)
    return {name: float(per_element[idx].sum()) for name, idx in (mesh.subdomains or {}).items()}


def subdomain_centroids(mesh: MeshTet1) -> dict[str, tuple[float, float, float]]:
    """Centroid of each named subdomain, m: ``int x dV / int dV`` by the same quadrature."""
    basis = Basis(mesh, ElementTetP0(), intorder=_intorder(mesh))
    dx = np.asarray(basis.dx)  # (elements, points)
    x = np.asarray(basis.global_coordinates())  # (3, elements, points)
    out = {}
    for name, idx in (mesh.subdomains or {}).items():
        weights = dx[idx]
        moment = np.einsum("ijk,jk->i", x[:, idx], weights)
        out[name] = tuple(float(v) for v in moment / weights.sum())
    return out  # type: ignore[return-value]


def boundary_areas(mesh: MeshTet1) -> dict[str, float]:
    """Area of each named boundary, m^2."""
    out = {}
    for name, facets in (mesh.boundaries or {}).items():
        fb = FacetBasis(mesh, ElementTetP0(), facets=np.asarray(facets), intorder=_intorder(mesh))
        out[name] = float(np.asarray(fb.dx).sum())
    return out


def interface_is_conforming(mesh: MeshTet1, surface: str, side_a: str, side_b: str) -> bool:
    """Whether every facet of ``surface`` has an element of ``side_a`` on one side and of
    ``side_b`` on the other (i.e. the two volumes share the interface's nodes)."""
    facets = np.asarray(mesh.boundaries[surface])
    a = np.zeros(mesh.t.shape[1], dtype=bool)
    b = np.zeros_like(a)
    a[mesh.subdomains[side_a]] = True
    b[mesh.subdomains[side_b]] = True
    a0, a1 = facet_sides(mesh, facets, a)  # side 1 of an exterior facet is in neither
    b0, b1 = facet_sides(mesh, facets, b)
    return bool(np.all((a0 & b1) | (b0 & a1)))


def node_count(mesh: MeshTet1, subdomains: list[str] | tuple[str, ...], order: int) -> int:
    """Number of Lagrange nodes of ``order`` (1 or 2) on the elements of ``subdomains``.

    Multiply by the field's components (3 for displacement) to get DOFs. Nodes on an
    interface between two listed subdomains are counted once.
    """
    if order not in (1, 2):
        raise ValueError(f"order={order!r} is not allowed: must be 1 or 2")
    elements = np.unique(np.concatenate([np.asarray(mesh.subdomains[s]) for s in subdomains]))
    n = np.unique(mesh.t[:, elements]).size
    if order == 2:
        n += np.unique(mesh.t2e[:, elements]).size
    return int(n)
