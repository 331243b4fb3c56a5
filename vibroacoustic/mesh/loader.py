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

__all__ = ["MeshTagError", "facet_sides", "load_mesh", "mesh_from_meshio", "orient_facets"]

logger = logging.getLogger(__name__)

_CELL_TYPES = {"tetra": ("triangle", MeshTet1), "tetra10": ("triangle6", MeshTet2)}


class MeshTagError(ValueError):
    """The physical groups of a mesh file break the contract of :mod:`geometry.names`."""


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
    return OrientedBoundary(np.asarray(facets, dtype=np.int32), ori)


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
        No tetrahedra, a tetrahedron in no or several volume groups, a tagged triangle
        that is not a mesh facet, a badly separated oriented surface, or a missing name.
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

    if ctype == "tetra10":
        _check_jacobians(mesh, path)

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
        return OrientedBoundary(facets, np.zeros(len(facets), dtype=int))
    logger.debug("surface %r has interior facets and no orientation rule; left unoriented", name)
    return facets


def _check_jacobians(mesh: MeshTet2, path: str) -> None:
    """Refuse curved elements whose Jacobian determinant changes sign inside them."""
    from skfem import Basis
    from skfem.element import ElementTetP0

    basis = Basis(mesh, ElementTetP0(), intorder=4)
    det = np.asarray(basis.mapping.detDF(basis.X))  # (nelements, nquadrature)
    sign = np.sign(det)
    mixed = np.any(sign != sign[:, :1], axis=1) | np.any(det == 0.0, axis=1)
    if mixed.any():
        raise MeshTagError(
            f"{path}: {int(mixed.sum())} curved tetrahedra are inverted (Jacobian changes sign)"
        )
