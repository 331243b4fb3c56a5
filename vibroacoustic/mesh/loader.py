"""Load a gmsh ``.msh`` file into a scikit-fem tetrahedral mesh with named groups.

scikit-fem's own meshio loader has pitfalls that matter here (see ``DESIGN.md``): it keeps
``gmsh:`` bookkeeping sets as subdomains, finds no boundaries at all on quadratic
(``tetra10``) meshes because their facets are ``triangle6``, and orients interior
interfaces by the triangle winding in the file. This loader instead

* maps every named volume physical group to ``mesh.subdomains[name]`` (element indices)
  and every named surface group to ``mesh.boundaries[name]`` (facet indices), ignoring
  names that start with ``gmsh:``;
* accepts linear (``tetra``/``triangle``) and quadratic (``tetra10``/``triangle6``) meshes,
  returning :class:`skfem.MeshTet1` or :class:`skfem.MeshTet2` (curved edges);
* checks that every tetrahedron is in exactly one volume group and that every tagged
  triangle is a facet of the mesh;
* checks the geometry of every tetrahedron (:func:`check_jacobians`): its straight-sided
  tetrahedron on the 4 vertices must be positively oriented and not flat, and a curved
  (quadratic) element's Jacobian determinant must keep that sign, at a safe distance from
  zero, at every sampled point (:func:`jacobian_sample_points`). A curved element inverted
  *everywhere* has a Jacobian of one sign and passes a sign-change test, yet it is turned
  inside out; scikit-fem integrates with ``|det J|``, so it would silently give wrong
  matrices;
* orients each surface that appears in ``normal_from`` so that its normals leave the
  named volumes (e.g. the wet surface from the structure into the fluid), returning it as
  :class:`skfem.generic_utils.OrientedBoundary`. Exterior surfaces are oriented outward.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import meshio
import numpy as np
from skfem import MeshTet1, MeshTet2
from skfem.generic_utils import OrientedBoundary

from geometry import names

from .oriented import oriented_facets

__all__ = [
    "MIN_JACOBIAN_RATIO",
    "MIN_STRAIGHT_VOLUME_RATIO",
    "MeshTagError",
    "check_jacobians",
    "facet_sides",
    "jacobian_ratios",
    "jacobian_sample_points",
    "load_mesh",
    "mesh_from_meshio",
    "orient_facets",
    "straight_determinants",
]

logger = logging.getLogger(__name__)

_CELL_TYPES = {"tetra": ("triangle", MeshTet1), "tetra10": ("triangle6", MeshTet2)}


class MeshTagError(ValueError):
    """The physical groups of a mesh file break the contract of :mod:`geometry.names`, or
    its tetrahedra are unusable (flat, mirrored or inverted: :func:`check_jacobians`)."""


def _facet_keys(tri: np.ndarray, n: int) -> np.ndarray:
    s = np.sort(tri.astype(np.int64), axis=0)
    return (s[0] * n + s[1]) * n + s[2]


def facet_sides(mesh: MeshTet1, facets: np.ndarray, element_mask: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Which sides of each facet lie in the flagged elements.

    Parameters
    ----------
    mesh : skfem.MeshTet1
        The mesh.
    facets : ndarray of int
        Facet indices.
    element_mask : ndarray of bool, shape (nelements,)
        True for the elements of interest (a structure, a fluid, ...).

    Returns
    -------
    side0, side1 : ndarray of bool, shape (len(facets),)
        ``side0[i]``: the element ``mesh.f2t[0, facets[i]]`` is flagged; ``side1[i]``: the
        element ``mesh.f2t[1, facets[i]]`` exists (the facet is interior) and is flagged.
        ``side0 | side1``: the facet touches the flagged elements; ``side0 & side1``: they
        are on both sides; ``side0 != side1``: the facet separates them from the rest.
    """
    e0 = mesh.f2t[0, facets]
    e1 = mesh.f2t[1, facets]
    return element_mask[e0], np.where(e1 >= 0, element_mask[np.maximum(e1, 0)], False)


def orient_facets(
    mesh: MeshTet1,
    facets: np.ndarray,
    from_elements: np.ndarray,
    name: str = "surface",
) -> OrientedBoundary:
    """Orient ``facets`` so that their normals leave the elements flagged ``from_elements``.

    Parameters
    ----------
    mesh : skfem.MeshTet1
        The mesh.
    facets : ndarray of int
        Facet indices.
    from_elements : ndarray of bool, shape (nelements,)
        True for the elements the normals must point away from.
    name : str, optional
        Used in error messages.

    Returns
    -------
    OrientedBoundary
        ``ori[i]`` picks the element ``mesh.f2t[ori[i], facets[i]]`` that the normal leaves
        (scikit-fem's :class:`~skfem.FacetBasis` takes normals outward of that element).

    Raises
    ------
    MeshTagError
        If a facet has the flagged volume on both sides or on neither.
    """
    in0, in1 = facet_sides(mesh, facets, from_elements)
    ori = np.where(in1 & ~in0, 1, 0)
    bad = in0 == in1
    if bad.any():
        raise MeshTagError(
            f"surface {name!r}: {int(bad.sum())} of {len(facets)} facets do not separate the "
            f"volumes their normals should leave from the rest (both sides or neither side "
            f"belongs to them)"
        )
    return oriented_facets(np.asarray(facets, dtype=np.int32), ori)


def load_mesh(
    path: str | os.PathLike[str],
    *,
    normal_from: Mapping[str, Sequence[str]] | None = None,
    require: Sequence[str] = (),
) -> MeshTet1:
    """Read a gmsh mesh file and return a scikit-fem mesh with named groups.

    Parameters
    ----------
    path : path-like
        A ``.msh`` file (MSH 4.1 as written by :mod:`geometry`; any meshio-readable
        tetrahedral mesh with named physical groups works).
    normal_from : mapping, optional
        For each surface name, the volume names its normals must point away from.
        Default :data:`geometry.names.NORMAL_FROM`.
    require : sequence of str, optional
        Group names that must be present; a missing one raises :class:`MeshTagError`.

    Returns
    -------
    skfem.MeshTet1 or skfem.MeshTet2
        ``mesh.subdomains`` maps each volume name to element indices, ``mesh.boundaries``
        each surface name to facet indices (oriented where ``normal_from`` says how).

    Raises
    ------
    MeshTagError
        No tetrahedra, a tetrahedron in no or several volume groups, a flat, mirrored or
        (curved) inverted tetrahedron (:func:`check_jacobians`), a tagged triangle that is
        not a mesh facet, a badly separated oriented surface, or a missing name.
    """
    path = Path(path)
    return mesh_from_meshio(meshio.read(path), normal_from=normal_from, require=require,
                            source=str(path))


def mesh_from_meshio(
    raw: meshio.Mesh,
    *,
    normal_from: Mapping[str, Sequence[str]] | None = None,
    require: Sequence[str] = (),
    source: str = "<meshio.Mesh>",
) -> MeshTet1:
    """:func:`load_mesh` for a :class:`meshio.Mesh` already in memory (same checks)."""
    path = source
    if normal_from is None:
        normal_from = names.NORMAL_FROM
    cells = raw.cells_dict
    ctype = next((c for c in ("tetra10", "tetra") if c in cells), None)
    if ctype is None:
        raise MeshTagError(f"{path}: no tetrahedra (found cell types {sorted(cells)})")
    ftype, mesh_cls = _CELL_TYPES[ctype]

    groups = {
        name: (int(tag), int(dim))
        for name, (tag, dim) in raw.field_data.items()
        if not name.startswith("gmsh:")
    }
    sets = raw.cell_sets_dict
    volume_names = sorted(n for n, (_, d) in groups.items() if d == 3)
    surface_names = sorted(n for n, (_, d) in groups.items() if d == 2)
    missing = [n for n in require if n not in groups]
    if missing:
        raise MeshTagError(f"{path}: required groups {missing} are missing; found {sorted(groups)}")

    # Keep only the nodes the tetrahedra use, numbered compactly.
    t_file = np.asarray(cells[ctype])
    used, t_compact = np.unique(t_file, return_inverse=True)
    t_compact = np.ascontiguousarray(t_compact.reshape(t_file.shape).T, dtype=np.int32)
    points = np.ascontiguousarray(raw.points[used].T)
    mesh = mesh_cls(points, t_compact)
    # scikit-fem numbers the vertices of a quadratic mesh by rank among the corner nodes.
    corners = np.unique(t_compact[:4])
    nvert = int(mesh.t.max()) + 1
    if nvert != len(corners) or not np.allclose(
        mesh.p[:, :nvert], points[:, corners], rtol=0.0, atol=1e-12 * (1 + np.abs(points).max())
    ):
        raise MeshTagError(f"{path}: vertex numbering of the {ctype} mesh is not as expected")

    def to_vertex(file_nodes: np.ndarray) -> np.ndarray:
        compact = np.searchsorted(used, file_nodes)
        if np.any(compact >= len(used)) or np.any(used[np.minimum(compact, len(used) - 1)] != file_nodes):
            raise MeshTagError(f"{path}: a tagged triangle uses a node of no tetrahedron")
        vert = np.searchsorted(corners, compact)
        return vert.astype(np.int64)

    # Volumes: every tetrahedron in exactly one group.
    nelem = t_compact.shape[1]
    count = np.zeros(nelem, dtype=np.int64)
    subdomains: dict[str, np.ndarray] = {}
    for name in volume_names:
        idx = np.asarray(sets.get(name, {}).get(ctype, []), dtype=np.int64)
        if idx.size == 0:
            raise MeshTagError(f"{path}: volume group {name!r} has no {ctype} cells")
        subdomains[name] = np.sort(idx).astype(np.int32)
        np.add.at(count, idx, 1)
    if volume_names and np.any(count != 1):
        raise MeshTagError(
            f"{path}: every cell must be in exactly one volume group; "
            f"{int((count == 0).sum())} cells are in none and {int((count > 1).sum())} in "
            f"several of {volume_names}"
        )
    if not volume_names:
        raise MeshTagError(f"{path}: no named volume groups")
    check_jacobians(mesh, path, subdomains)

    # Surfaces: match triangles to mesh facets by their three vertices.
    mesh_keys = _facet_keys(mesh.facets, nvert)
    order = np.argsort(mesh_keys)
    sorted_keys = mesh_keys[order]
    tri_all = np.asarray(cells.get(ftype, np.zeros((0, 3), dtype=np.int64)))
    boundaries: dict[str, np.ndarray] = {}
    for name in surface_names:
        idx = np.asarray(sets.get(name, {}).get(ftype, []), dtype=np.int64)
        if idx.size == 0:
            raise MeshTagError(f"{path}: surface group {name!r} has no {ftype} cells")
        tri = to_vertex(tri_all[idx, :3].T)
        keys = _facet_keys(tri, nvert)
        pos = np.searchsorted(sorted_keys, keys)
        pos = np.minimum(pos, len(sorted_keys) - 1)
        ok = sorted_keys[pos] == keys
        if not ok.all():
            raise MeshTagError(
                f"{path}: {int((~ok).sum())} of {len(keys)} triangles of {name!r} are not "
                f"facets of the tetrahedral mesh (non-conforming interface?)"
            )
        facets = np.unique(order[pos]).astype(np.int32)
        boundaries[name] = _orient(mesh, name, facets, normal_from, subdomains, nelem)

    logger.info(
        "loaded %s: %d %s cells, %d vertices, volumes %s, surfaces %s",
        path, nelem, ctype, nvert, volume_names, surface_names,
    )
    return mesh.with_subdomains(subdomains).with_boundaries(boundaries)


def _orient(
    mesh: MeshTet1,
    name: str,
    facets: np.ndarray,
    normal_from: Mapping[str, Sequence[str]],
    subdomains: Mapping[str, np.ndarray],
    nelem: int,
) -> np.ndarray:
    exterior = mesh.f2t[1, facets] < 0
    if name in normal_from:
        flag = np.zeros(nelem, dtype=bool)
        for vol in normal_from[name]:
            if vol in subdomains:
                flag[subdomains[vol]] = True
        return orient_facets(mesh, facets, flag, name)
    if exterior.all():
        return oriented_facets(facets, np.zeros(len(facets), dtype=int))
    logger.debug("surface %r has interior facets and no orientation rule; left unoriented", name)
    return facets


#: Smallest allowed ratio ``det J(xi) / det J0`` of a curved element at a sampled point,
#: ``J0`` the Jacobian of its straight-sided tetrahedron. The ratio is 1 everywhere when the
#: mid-edge nodes sit at the edge midpoints and 0 where the quadratic map is singular (at a
#: vertex whose edge node sits at the quarter point, for instance); near 0 the inverse
#: Jacobian, hence every gradient, blows up. The project's gmsh meshes have 0.08 and more.
MIN_JACOBIAN_RATIO = 1e-3

#: Smallest allowed ``det J0 / l^3`` (six times the volume over the cube of the longest
#: edge) of a straight-sided tetrahedron; a regular one has 0.71, the flattest sliver in
#: the project's gmsh meshes 1.8e-5. Only flat (degenerate) elements fall below.
MIN_STRAIGHT_VOLUME_RATIO = 1e-9

_JACOBIAN_CHUNK = 2048  # elements per vectorised block; small blocks stay in cache


def jacobian_sample_points() -> np.ndarray:
    """Reference points where :func:`check_jacobians` samples a curved element's Jacobian.

    The 4 vertices and 6 edge midpoints (the nodes: pushing a mid-edge node towards a
    vertex makes ``det J`` vanish there first, at the quarter point), the 11 points of the
    order-4 rule that the structural and acoustic operators are assembled with (where a
    wrong ``det J`` enters the matrices directly) and the 31 points of the order-8 rule
    (interior coverage for higher-order assembly and post-processing). ``det J`` of a
    quadratic tetrahedron is a cubic polynomial: it could only dip below zero between
    these 52 points in a small, shallow region, which is not looked for (a certified bound
    would need its Bezier coefficients).

    Returns
    -------
    ndarray, shape (3, 52)
        Points of the reference tetrahedron ``(0,0,0), (1,0,0), (0,1,0), (0,0,1)``.
    """
    from skfem.element import ElementTetP2
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTet

    nodes = ElementTetP2.doflocs.T  # 4 vertices then 6 edge midpoints
    return np.hstack([nodes, get_quadrature(RefTet, 4)[0], get_quadrature(RefTet, 8)[0]])


def straight_determinants(mesh: MeshTet1) -> np.ndarray:
    """``det J0 = (p1 - p0) . ((p2 - p0) x (p3 - p0))`` of each element's straight-sided
    tetrahedron on its 4 vertices (six times its signed volume), shape (nelements,).
    Positive for the orientation gmsh, VTK and scikit-fem's reference element use."""
    x = mesh.p[:, mesh.t[:4]]  # (3, 4, nelements)
    a, b, c = x[:, 1] - x[:, 0], x[:, 2] - x[:, 0], x[:, 3] - x[:, 0]
    return np.asarray(np.einsum("ie,ie->e", a, np.cross(b, c, axis=0)))


def jacobian_ratios(mesh: MeshTet2, points: np.ndarray | None = None) -> np.ndarray:
    """``det J(xi) / det J0`` of each curved element at reference points ``xi``.

    ``J(xi) = sum_k x_k grad phi_k(xi)^T`` is the Jacobian of the quadratic map scikit-fem
    integrates with (its 10 nodes ``x_k``, the P2 shape functions ``phi_k``); ``J0`` that
    of the straight-sided tetrahedron on the 4 vertices. Vectorised over blocks of
    elements.

    Parameters
    ----------
    mesh : skfem.MeshTet2
        The mesh.
    points : ndarray, shape (3, npoints), optional
        Reference points; default :func:`jacobian_sample_points`.

    Returns
    -------
    ndarray, shape (nelements, npoints)
        1 everywhere for straight-sided elements; negative where the curved element is
        inverted relative to its vertices; ``inf``/``nan`` where ``det J0 = 0``.
    """
    from skfem.element import ElementTetP2

    xi = jacobian_sample_points() if points is None else np.asarray(points, dtype=float)
    elem = ElementTetP2()
    dphi = np.stack([elem.lbasis(xi, k)[1] for k in range(10)])  # (10, 3, npoints)
    dofs = mesh.dofs.element_dofs  # (10, nelements), the order of the shape functions
    x = mesh.doflocs
    det0 = straight_determinants(mesh)
    out = np.empty((dofs.shape[1], xi.shape[1]))
    for start in range(0, dofs.shape[1], _JACOBIAN_CHUNK):
        block = slice(start, start + _JACOBIAN_CHUNK)
        xe = x[:, dofs[:, block]]  # (3, 10, nblock)
        # d x_i / d xi_j at each (element, point); einsum, not BLAS: threads gain nothing here
        (a, b, c), (d, e, f), (g, h, k) = (
            [np.einsum("ke,kq->eq", xe[i], dphi[:, j]) for j in range(3)] for i in range(3)
        )
        det = a * (e * k - f * h) - b * (d * k - f * g) + c * (d * h - e * g)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[block] = det / det0[block, None]
    return out


def _element_report(mesh: MeshTet1, bad: np.ndarray, subdomains: Mapping[str, np.ndarray],
                    details: Sequence[str]) -> str:
    """'element i (volume group g, centroid, details[0]); ... (by volume group: ...)' for
    the first 5 flagged elements."""
    group = np.full(mesh.nelements, -1, dtype=np.int64)
    group_names = sorted(subdomains)
    for k, name in enumerate(group_names):
        group[np.asarray(subdomains[name])] = k
    idx = np.flatnonzero(bad)
    label = ["(none)" if group[i] < 0 else group_names[group[i]] for i in idx]
    centroid = mesh.p[:, mesh.t[:4, idx]].mean(axis=1)
    shown = "; ".join(
        f"element {i} (volume group {lab!r}, centroid ({c[0]:.4g}, {c[1]:.4g}, {c[2]:.4g}) m, "
        f"{details[j]})" for j, (i, lab, c) in enumerate(zip(idx[:5], label, centroid.T))
    )
    more = f"; and {len(idx) - 5} more" if len(idx) > 5 else ""
    names_, counts = np.unique(np.asarray(label), return_counts=True)
    by_group = ", ".join(f"{str(n)!r}: {int(c)}" for n, c in zip(names_, counts))
    return (f"{shown}{more} (by volume group: {by_group}; elements are numbered from 0 in the "
            f"order of the file's tetrahedra)")


def check_jacobians(mesh: MeshTet1, path: str = "<mesh>",
                    subdomains: Mapping[str, np.ndarray] | None = None) -> None:
    """Refuse tetrahedra that are flat, mirrored or (curved) inverted anywhere sampled.

    Every element's straight-sided tetrahedron must have ``det J0 > 0`` and
    ``det J0 > MIN_STRAIGHT_VOLUME_RATIO l^3`` (``l`` its longest edge). A curved
    (:class:`skfem.MeshTet2`) element must moreover have
    ``det J(xi) / det J0 > MIN_JACOBIAN_RATIO`` at every point of
    :func:`jacobian_sample_points`: a curved element whose Jacobian has the sign opposite
    to its vertices' everywhere is as wrong as one whose sign changes inside, because
    scikit-fem integrates with ``|det J|`` and so never sees the sign.

    Parameters
    ----------
    mesh : skfem.MeshTet1 or skfem.MeshTet2
        The mesh.
    path : str, optional
        Named in error messages.
    subdomains : mapping, optional
        Volume group name -> element indices, to name the group of each bad element
        (default ``mesh.subdomains``).

    Raises
    ------
    MeshTagError
        Naming how many elements are affected, the first of them (index among the
        tetrahedra, volume group, centroid) and what is allowed.
    """
    groups = subdomains if subdomains is not None else (mesh.subdomains or {})
    det0 = straight_determinants(mesh)
    x = mesh.p[:, mesh.t[:4]]
    edges = ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))
    longest = np.max([np.linalg.norm(x[:, a] - x[:, b], axis=0) for a, b in edges], axis=0)
    flat = ~(det0 > MIN_STRAIGHT_VOLUME_RATIO * longest ** 3)
    if flat.any():
        bad = np.flatnonzero(flat)
        details = [f"det J0 / l^3 = {det0[i] / longest[i] ** 3:.3g}" for i in bad[:5]]
        raise MeshTagError(
            f"{path}: {len(bad)} of {mesh.nelements} tetrahedra are mirrored or flat: the "
            f"straight-sided tetrahedron on their 4 vertices has det J0 = (p1-p0).((p2-p0) x "
            f"(p3-p0)) <= {MIN_STRAIGHT_VOLUME_RATIO:g} l^3 (l the longest edge): "
            f"{_element_report(mesh, flat, groups, details)}. Allowed are positively oriented "
            f"tetrahedra as gmsh writes them: swap two vertices (and their edge nodes) of a "
            f"mirrored one, remesh a flat one"
        )
    if not isinstance(mesh, MeshTet2):
        return
    ratio = jacobian_ratios(mesh)
    worst = ratio.min(axis=1)
    inverted = ~(worst > MIN_JACOBIAN_RATIO)
    if inverted.any():
        bad = np.flatnonzero(inverted)
        details = [f"det J / det J0 from {worst[i]:.3g} to {ratio[i].max():.3g}"
                   for i in bad[:5]]
        raise MeshTagError(
            f"{path}: {len(bad)} of {mesh.nelements} curved tetrahedra are inverted or "
            f"singular: the Jacobian determinant of the quadratic map has the opposite sign "
            f"to that of the straight-sided tetrahedron on its 4 vertices, or below "
            f"{MIN_JACOBIAN_RATIO:g} of it, at some of the {ratio.shape[1]} sampled points "
            f"(vertices, edge midpoints, quadrature points of orders 4 and 8): "
            f"{_element_report(mesh, inverted, groups, details)}. Allowed is a curved element "
            f"whose det J has the sign of det J0 everywhere: move its mid-edge nodes back "
            f"towards the edge midpoints (the straight-sided element is valid) or regenerate "
            f"the mesh with gmsh's high-order optimisation (gmsh.model.mesh.optimize("
            f"'HighOrder'), as geometry._gmsh.straighten_inverted_tetrahedra does)"
        )
