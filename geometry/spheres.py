"""Layered spherical meshes for the acoustic and fluid-structure validations.

A sphere of radius ``a`` (rigid, or an elastic shell of thickness ``h``) sits at the origin
in a fluid that reaches the radius ``R``; beyond ``R`` either a PML shell of thickness
``L`` or nothing (the sphere ``r = R`` is then the absorbing boundary). The mesh is
*layered*: gmsh triangulates the unit sphere once, and every spherical shell
``r_l <= r <= r_{l+1}`` between the radii below is the radial extrusion of that
triangulation, each prism split into three tetrahedra by the vertex-number rule (the
diagonal of each quadrilateral face starts at the lower-numbered vertex at the inner
radius), which keeps neighbouring prisms conforming. Consequences that the validation
relies on:

* every radius in the list (wet surface, control surface, fluid/PML interface, PML
  sub-layer boundaries, outer boundary) is a mesh surface, so the PML sub-layers of
  :mod:`vibroacoustic.physics.acoustics` are exactly element layers;
* quadratic (``tetra10``) elements place each edge node at the mean radius of its end
  vertices, along their mean direction: faces on a sphere are curved onto it.

Groups (names): volumes ``shell`` (elastic shell only), ``fluid``, ``pml`` (PML only);
surfaces ``shell_inner`` (the cavity wall of the shell), ``wet_surface`` (``r = a``),
``control_surface`` (a closed sphere in the fluid, for the power check),
``fluid_pml_interface`` and ``pml_outer`` (PML), or ``absorbing_boundary`` (no PML).
:func:`sphere_normal_from` gives the side each normal leaves: all point outward (+r),
except the wet surface of a rigid sphere, an exterior boundary of the fluid mesh, whose
normals point out of the fluid (-r); :mod:`vibroacoustic.system.acoustic` orients wet
surfaces itself, so either is fine.
"""

from __future__ import annotations

import os
from pathlib import Path

import gmsh
import numpy as np

from . import _validate as check
from . import names
from .fluid import add_box_fluid_domain
from ._gmsh import (GmshError, add_physical, gmsh_session, straighten_inverted_tetrahedra,
                    write_msh)

__all__ = [
    "SHELL",
    "SHELL_INNER",
    "CONTROL_SURFACE",
    "ABSORBING_BOUNDARY",
    "FLUID_INNER",
    "sphere_normal_from",
    "unit_sphere_triangulation",
    "layer_radii",
    "build_sphere_mesh",
    "build_unstructured_sphere_mesh",
    "build_sphere_in_box_mesh",
]

SHELL = "shell"
SHELL_INNER = "shell_inner"
CONTROL_SURFACE = "control_surface"
ABSORBING_BOUNDARY = "absorbing_boundary"

#: The fluid inside the control surface (a volume group of its own).
FLUID_INNER = "fluid_inner"


def unit_sphere_triangulation(size: float) -> tuple[np.ndarray, np.ndarray]:
    """gmsh's triangulation of the unit sphere with element size ``size`` (relative).

    Returns ``(points (n, 3) on the unit sphere, triangles (m, 3))``.
    """
    size = check.in_interval("size", size, 0.02, 1.5)
    with gmsh_session("unit_sphere"):
        gmsh.model.occ.addSphere(0, 0, 0, 1.0)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.5 * size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        _, elem_nodes = gmsh.model.mesh.getElementsByType(2)
    coords = np.asarray(coords).reshape(-1, 3)
    tags = np.asarray(tags, dtype=np.int64)
    tri_tags = np.asarray(elem_nodes, dtype=np.int64).reshape(-1, 3)
    used = np.unique(tri_tags)
    lookup = np.full(tags.max() + 1, -1, dtype=np.int64)
    lookup[tags] = np.arange(tags.size)
    points = coords[lookup[used]]
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    remap = np.full(tags.max() + 1, -1, dtype=np.int64)
    remap[used] = np.arange(used.size)
    triangles = remap[tri_tags]
    return points, triangles


def layer_radii(start: float, stop: float, layers: int, grading: float = 1.0) -> np.ndarray:
    """``layers + 1`` radii from ``start`` to ``stop``; layer thickness ratio ``grading``
    between neighbours (1: uniform)."""
    layers = int(check.positive("layers", layers))
    grading = check.positive("grading", grading)
    widths = grading ** np.arange(layers)
    edges = np.concatenate([[0.0], np.cumsum(widths)]) / widths.sum()
    return start + (stop - start) * edges


def _prism_tets(tri: np.ndarray, n_surface: int, layer: int) -> np.ndarray:
    """Three tetrahedra per prism over triangle ``tri`` between layers ``layer`` and
    ``layer + 1`` (vertex ``i`` of layer ``l`` is ``l * n_surface + i``)."""
    s = np.sort(tri, axis=1)
    a, b, c = s[:, 0], s[:, 1], s[:, 2]
    lo, hi = layer * n_surface, (layer + 1) * n_surface
    return np.concatenate([
        np.stack([a + lo, b + lo, c + lo, c + hi], axis=1),
        np.stack([a + lo, b + lo, b + hi, c + hi], axis=1),
        np.stack([a + lo, a + hi, b + hi, c + hi], axis=1),
    ])


def _sphere_radii(radius: float, fluid_radius: float) -> tuple[float, float]:
    """``a`` and ``R``, checked: both positive, ``R > a``."""
    a = check.positive("radius", radius)
    big_r = check.positive("fluid_radius", fluid_radius)
    if big_r <= a:
        raise ValueError(f"fluid_radius={fluid_radius!r} is not allowed: the fluid must enclose "
                         f"the sphere, so it must exceed radius={radius!r}")
    return a, big_r


def build_sphere_mesh(
    path: str | os.PathLike[str],
    *,
    radius: float,
    fluid_radius: float,
    surface_size: float,
    fluid_layers: int,
    pml_thickness: float = 0.0,
    pml_layers: int = 4,
    shell_thickness: float | None = None,
    shell_layers: int = 1,
    control_radius: float | None = None,
    fluid_grading: float = 1.0,
    curved: bool = True,
) -> Path:
    """Write a layered quadratic tetrahedral mesh of a sphere in a fluid (MSH 4.1).

    Parameters
    ----------
    path : path-like
        Output ``.msh`` file.
    radius : float
        Sphere (wet-surface) radius ``a``, m.
    fluid_radius : float
        Outer radius ``R`` of the fluid, m (> ``a``).
    surface_size : float
        Edge length of the surface triangulation relative to the radius (e.g. 0.35).
    fluid_layers : int
        Element layers between ``a`` and ``R``.
    pml_thickness : float, optional
        PML thickness ``L``, m; 0 (default) gives an absorbing boundary at ``R``.
    pml_layers : int, optional
        Element layers (= PML sub-layers) in the PML.
    shell_thickness : float, optional
        If given, an elastic shell volume ``shell`` of this thickness inside ``r = a``
        (``shell_layers`` element layers), with its cavity wall ``shell_inner``.
    control_radius : float, optional
        Radius of the closed ``control_surface`` in the fluid (default: the layer radius
        nearest to ``(a + R) / 2``). The fluid inside it is the volume ``fluid_inner``
        (listed in the mesh groups; the fluid is ``fluid`` + ``fluid_inner``).
    fluid_grading : float, optional
        Thickness ratio of neighbouring fluid layers.
    curved : bool, optional
        ``True`` (default): mid-edge nodes on the spheres (curved faces). ``False``: at the
        edge midpoints, so every element is straight-sided and every spherical surface a
        polyhedron, as in meshes whose generator does not curve elements.
    """
    a, big_r = _sphere_radii(radius, fluid_radius)
    pml_thickness = check.non_negative("pml_thickness", pml_thickness)
    fluid_layers = int(check.positive("fluid_layers", fluid_layers))
    if fluid_layers < 2:
        raise ValueError(f"fluid_layers={fluid_layers!r} is not allowed: at least 2 (a control "
                         "surface lies between them)")
    fluid = layer_radii(a, big_r, fluid_layers, fluid_grading)
    if control_radius is None:
        control_index = int(np.argmin(np.abs(fluid[1:-1] - 0.5 * (a + big_r)))) + 1
    else:
        control_radius = check.in_interval("control_radius", control_radius, a, big_r)
        control_index = int(np.argmin(np.abs(fluid[1:-1] - control_radius))) + 1
        fluid[control_index] = control_radius
    radii = [fluid]
    volumes: list[tuple[str, int, int]] = []  # (name, first layer, last layer + 1)
    offset = 0
    if shell_thickness is not None:
        h = check.in_interval("shell_thickness", shell_thickness, 0.0, a,
                              closed_low=False, closed_high=False)
        shell = layer_radii(a - h, a, shell_layers)[:-1]
        radii.insert(0, shell)
        offset = shell.size
        volumes.append((SHELL, 0, offset))
    volumes.append((FLUID_INNER, offset, offset + control_index))
    volumes.append((names.FLUID, offset + control_index, offset + fluid_layers))
    if pml_thickness > 0.0:
        radii.append(layer_radii(big_r, big_r + pml_thickness, pml_layers)[1:])
        volumes.append((names.PML, offset + fluid_layers, offset + fluid_layers + pml_layers))
    r = np.concatenate(radii)
    n_layers = r.size - 1

    directions, triangles = unit_sphere_triangulation(surface_size)
    ns = directions.shape[0]
    vertices = (r[:, None, None] * directions[None]).reshape(-1, 3)
    tets_by_layer = [_prism_tets(triangles, ns, layer) for layer in range(n_layers)]

    # Quadratic nodes: mean radius along the mean direction of each edge.
    all_tets = np.concatenate(tets_by_layer)
    pairs = ((0, 1), (1, 2), (0, 2), (0, 3), (2, 3), (1, 3))  # gmsh tetra10 order
    edges = np.concatenate([np.sort(all_tets[:, list(p)], axis=1) for p in pairs])
    unique_edges, inverse = np.unique(edges, axis=0, return_inverse=True)
    inverse = inverse.reshape(len(pairs), -1).T
    ri = np.linalg.norm(vertices, axis=1)
    dirs = vertices / ri[:, None]
    d = dirs[unique_edges[:, 0]] + dirs[unique_edges[:, 1]]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    mid = 0.5 * (ri[unique_edges[:, 0]] + ri[unique_edges[:, 1]])[:, None] * d
    if not curved:
        mid = 0.5 * (vertices[unique_edges[:, 0]] + vertices[unique_edges[:, 1]])
    nodes = np.vstack([vertices, mid])
    nv = vertices.shape[0]
    tet10 = np.hstack([all_tets, nv + inverse])
    # Positive orientation (swap vertices 1, 2 and the matching edge nodes).
    x = vertices[all_tets]
    det = np.einsum("ij,ij->i", np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]),
                    x[:, 3] - x[:, 0])
    neg = det < 0
    # swapping 1 <-> 2 maps edges (0,1)<->(0,2), (1,3)<->(2,3), (1,2) fixed
    tet10[neg] = tet10[neg][:, [0, 2, 1, 3, 6, 5, 4, 7, 9, 8]]

    edge_index = {tuple(e): nv + k for k, e in enumerate(unique_edges)}

    def surface_triangles(layer: int) -> np.ndarray:
        t = triangles + layer * ns
        mids = [[edge_index[tuple(sorted((int(p), int(q))))] for p, q in
                 ((row[0], row[1]), (row[1], row[2]), (row[2], row[0]))] for row in t]
        return np.hstack([t, np.asarray(mids)])

    surfaces: list[tuple[str, int]] = [(names.WET_SURFACE, offset),
                                       (CONTROL_SURFACE, offset + control_index)]
    if shell_thickness is not None:
        surfaces.append((SHELL_INNER, 0))
    if pml_thickness > 0.0:
        surfaces += [(names.FLUID_PML_INTERFACE, offset + fluid_layers),
                     (names.PML_OUTER, n_layers)]
    else:
        surfaces.append((ABSORBING_BOUNDARY, n_layers))

    n_tri = triangles.shape[0]
    with gmsh_session("sphere_in_fluid"):
        gmsh.model.addDiscreteEntity(3, 1)
        gmsh.model.mesh.addNodes(3, 1, np.arange(1, nodes.shape[0] + 1), nodes.ravel())
        next_elem = 1
        for k, (name, first, stop) in enumerate(volumes, start=1):
            tag = k
            if k > 1:
                gmsh.model.addDiscreteEntity(3, tag)
            rows = np.concatenate([np.arange(3 * n_tri) + 3 * n_tri * layer
                                   for layer in range(first, stop)])
            conn = tet10[rows] + 1
            gmsh.model.mesh.addElementsByType(tag, 11,
                                              np.arange(next_elem, next_elem + rows.size),
                                              conn.ravel())
            next_elem += rows.size
            add_physical(3, [tag], name)
        for k, (name, layer) in enumerate(surfaces, start=1):
            gmsh.model.addDiscreteEntity(2, k)
            conn = surface_triangles(layer) + 1
            gmsh.model.mesh.addElementsByType(k, 9, np.arange(next_elem, next_elem + n_tri),
                                              conn.ravel())
            next_elem += n_tri
            add_physical(2, [k], name)
        out = write_msh(path)
    if not out.exists():
        raise GmshError(f"{out} was not written")
    return out


def build_unstructured_sphere_mesh(
    path: str | os.PathLike[str],
    *,
    radius: float,
    fluid_radius: float,
    pml_thickness: float,
    size: float,
    surface_size: float | None = None,
    order: int = 2,
    curved: bool = True,
) -> Path:
    """Write an unstructured tetrahedral mesh of a rigid sphere in a fluid and a PML shell.

    gmsh's OpenCASCADE kernel builds the spheres ``a``, ``R`` and ``R + L``; gmsh's
    Delaunay mesher fills fluid and PML with tetrahedra of edge ``size`` (``surface_size``
    on the sphere ``a``, default ``size``), so nothing is layered: elements cross the PML
    at any angle, as in most users' meshes.

    Parameters
    ----------
    path : path-like
        Output ``.msh`` file.
    radius, fluid_radius, pml_thickness : float
        ``a``, ``R`` and ``L``, m.
    size : float
        Target element edge in fluid and PML, m.
    surface_size : float, optional
        Edge on the sphere ``a``, m (graded to ``size`` outward).
    order : int, optional
        1 (``tetra``) or 2 (``tetra10``, default).
    curved : bool, optional
        For ``order=2``: mid-edge nodes on the spheres (default) or at the straight edges'
        midpoints.

    Groups: volumes ``fluid``, ``pml``; surfaces ``wet_surface``, ``fluid_pml_interface``,
    ``pml_outer`` (no control surface).
    """
    a, big_r = _sphere_radii(radius, fluid_radius)
    thick = check.positive("pml_thickness", pml_thickness)
    h = check.positive("size", size)
    h_wet = h if surface_size is None else check.positive("surface_size", surface_size)
    if order not in (1, 2):
        raise ValueError(f"order={order!r} is not allowed: 1 or 2")
    with gmsh_session("unstructured_sphere"):
        occ = gmsh.model.occ
        balls = [occ.addSphere(0, 0, 0, rad) for rad in (a, big_r, big_r + thick)]
        occ.fragment([(3, balls[2])], [(3, balls[0]), (3, balls[1])])
        occ.synchronize()
        size_of = {tag: gmsh.model.getBoundingBox(3, tag)[3] for _, tag in gmsh.model.getEntities(3)}
        if len(size_of) != 3:
            raise GmshError(f"sphere construction gave {len(size_of)} volumes, expected 3")
        ball, inner, outer = sorted(size_of, key=lambda t: size_of[t])
        occ.remove([(3, ball)])
        occ.synchronize()
        inner = [inner]
        surf_r = {}
        for dim, tag in gmsh.model.getEntities(2):
            bb = gmsh.model.getBoundingBox(dim, tag)
            surf_r[tag] = 0.5 * (bb[3] - bb[0])
        def nearest(r: float) -> int:
            return min(surf_r, key=lambda t: abs(surf_r[t] - r))
        add_physical(3, inner, names.FLUID)
        add_physical(3, [outer], names.PML)
        add_physical(2, [nearest(a)], names.WET_SURFACE)
        add_physical(2, [nearest(big_r)], names.FLUID_PML_INTERFACE)
        add_physical(2, [nearest(big_r + thick)], names.PML_OUTER)
        return _mesh_graded(path, [nearest(a)], h_wet, h, big_r - a, order, curved)


def _mesh_graded(path: str | os.PathLike[str], wet: list[int], h_wet: float, h: float,
                 ramp_length: float, order: int, curved: bool) -> Path:
    """Mesh the current model with edges ``h_wet`` on the surfaces ``wet`` growing to
    ``h`` over ``ramp_length`` (m), raise it to ``order`` (mid-edge nodes on the geometry
    if ``curved``) and write it to ``path``."""
    field = gmsh.model.mesh.field
    dist = field.add("Distance")
    field.setNumbers(dist, "SurfacesList", wet)
    ramp = field.add("Threshold")
    field.setNumber(ramp, "InField", dist)
    field.setNumber(ramp, "SizeMin", h_wet)
    field.setNumber(ramp, "SizeMax", h)
    field.setNumber(ramp, "DistMin", 0.0)
    field.setNumber(ramp, "DistMax", max(ramp_length, 1e-12))
    field.setAsBackgroundMesh(ramp)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.model.mesh.generate(3)
    if order == 2:
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 0 if curved else 1)
        gmsh.model.mesh.setOrder(2)
        if curved:
            straighten_inverted_tetrahedra()
    out = write_msh(path)
    if not out.exists():
        raise GmshError(f"{out} was not written")
    return out


def build_sphere_in_box_mesh(
    path: str | os.PathLike[str],
    *,
    radius: float,
    clearance: float,
    pml_thickness: float,
    size: float,
    surface_size: float | None = None,
    order: int = 2,
) -> Path:
    """Write an unstructured mesh of a rigid sphere in a box of fluid and a box-shell PML.

    The fluid/PML interface is the cube ``|x_i| <= a + clearance``, the outer wall the cube
    ``pml_thickness`` larger (:func:`geometry.fluid.add_box_fluid_domain`); gmsh's Delaunay
    tetrahedra of edge ``size`` (``surface_size`` on the sphere, graded outward), curved on
    the sphere (``order=2``). Groups as :func:`build_unstructured_sphere_mesh`.
    """
    a = check.positive("radius", radius)
    h = check.positive("size", size)
    h_wet = h if surface_size is None else check.positive("surface_size", surface_size)
    if order not in (1, 2):
        raise ValueError(f"order={order!r} is not allowed: 1 or 2")
    with gmsh_session("sphere_in_box"):
        occ = gmsh.model.occ
        ball = occ.addSphere(0, 0, 0, a)
        fluid, pml, (lo, hi) = add_box_fluid_domain(
            [ball], (-a, -a, -a), (a, a, a), clearance=clearance, pml_thickness=pml_thickness)
        _, children = occ.fragment([(3, t) for t in fluid], [(3, t) for t in pml])
        fluid = [t for _, t in children[0]]
        pml = [t for _, t in children[1]]
        occ.synchronize()
        wet: list[int] = []
        interface: list[int] = []
        outer: list[int] = []
        faces = gmsh.model.getBoundary([(3, t) for t in fluid + pml], combined=False,
                                       oriented=False)
        for tag in sorted({t for _, t in faces}):
            bb = np.asarray(gmsh.model.getBoundingBox(2, tag))
            reach = np.abs(bb).max()
            (wet if reach < a * 1.01 else interface if reach < hi[0] * 1.001 else outer).append(tag)
        add_physical(3, fluid, names.FLUID)
        add_physical(3, pml, names.PML)
        add_physical(2, wet, names.WET_SURFACE)
        add_physical(2, interface, names.FLUID_PML_INTERFACE)
        add_physical(2, outer, names.PML_OUTER)
        return _mesh_graded(path, wet, h_wet, h, float(clearance), order, True)


def sphere_normal_from(shell: bool = False) -> dict[str, tuple[str, ...]]:
    """``normal_from`` for :func:`vibroacoustic.mesh.load_mesh` on these meshes (+r).

    Exterior surfaces (``pml_outer``, ``absorbing_boundary``, ``shell_inner`` and the wet
    surface of a rigid sphere) are left to the loader, which orients them out of the mesh.
    """
    rules = {
        CONTROL_SURFACE: (SHELL, FLUID_INNER),
        names.FLUID_PML_INTERFACE: (SHELL, FLUID_INNER, names.FLUID),
    }
    if shell:
        rules[names.WET_SURFACE] = (SHELL,)
    return rules
