"""Glider bodies from a user's closed surface (STL, OBJ, PLY) through trimesh.

:func:`load_hull` reads the file, scales it to metres and refuses, with a message that
says what is wrong, a surface that is not closed (watertight), has inconsistent or
inward-facing normals, intersects itself, or has an implausible size for its stated
units. A hollow hull (a pressure hull) is one outer surface with its normals outward and,
inside it, closed inner surfaces with their normals pointing into the cavities they
bound. :func:`hull_properties` gives volume, mass, centre of gravity and inertia of the
solid body (uniform density); :func:`build_hull_mesh` fills it with tetrahedra (groups
``hull`` and ``wet_surface`` of :mod:`geometry.names`; ``wet_surface`` is the outer
surface only).
"""

from __future__ import annotations

import logging
import math
import os
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import gmsh
import numpy as np
import trimesh

from . import _validate as check
from . import names
from ._gmsh import GmshError, add_physical, gmsh_session, write_msh
from ._media import ElasticMedium
from ._validate import LENGTH_UNITS

__all__ = [
    "HullError",
    "HullProperties",
    "UNITS",
    "load_hull",
    "read_surface",
    "meshed_surface",
    "check_hull",
    "self_intersections",
    "hull_properties",
    "build_hull_mesh",
    "filled_volume",
    "with_surface_fallback",
    "revolved_hull",
]

logger = logging.getLogger(__name__)

#: Length units a surface file may be in, and their size in metres.
UNITS = LENGTH_UNITS

#: Plausible largest extent of a glider hull, m. Outside it the units are probably wrong.
PLAUSIBLE_EXTENT = (0.05, 50.0)


class HullError(ValueError):
    """A hull surface that cannot bound a solid body (or has implausible units)."""


@dataclass(frozen=True)
class HullProperties:
    """Mass properties of a solid hull body of uniform density.

    Attributes
    ----------
    volume : float
        m^3.
    area : float
        Surface area, m^2.
    mass : float
        kg.
    centre_of_gravity : tuple of float
        m.
    inertia : tuple of tuple of float
        Inertia tensor about the centre of gravity, kg m^2.
    extents : tuple of float
        Bounding-box size, m.
    """

    volume: float
    area: float
    mass: float
    centre_of_gravity: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]
    extents: tuple[float, float, float]


#: Largest relative difference allowed between the volume the tetrahedra fill and the
#: volume the surface encloses: remeshing a curved surface at ``mesh_size`` moves its
#: facets by a fraction of a percent; a body that gmsh meshed only in part is off by far
#: more (20 % was seen with a badly classified surface).
VOLUME_TOLERANCE = 0.02

#: Candidate pairs tested at a time by :func:`self_intersections` (bounds its memory).
PAIR_CHUNK = 1_000_000


def self_intersections(mesh: trimesh.Trimesh, max_pairs: int = 50_000_000) -> int:
    """Number of pairs of non-adjacent triangles that cross each other.

    Candidate pairs are the triangles whose bounding boxes overlap, found with an R-tree
    of the boxes (``rtree`` through :func:`trimesh.util.bounds_tree`); each pair is tested
    edge-against-triangle (Moller-Trumbore) both ways, :data:`PAIR_CHUNK` pairs at a time.
    Triangles sharing a vertex are skipped (they meet by construction). Boxes, not a
    radius common to all triangles, keep a surface of long thin triangles among small ones
    cheap: a capsule of 8192 triangles has 58 k candidate pairs (33 M with one radius).

    Raises
    ------
    HullError
        With more than ``max_pairs`` candidate pairs: the check would take too long (and
        memory), and a body that may cross itself is not meshed.
    """
    tri = np.asarray(mesh.triangles)
    faces = np.asarray(mesh.faces)
    if len(faces) < 2:
        return 0
    scale = float(np.ptp(mesh.vertices, axis=0).max())
    pad = 1e-9 * scale  # boxes that touch are candidates too
    lower, upper = tri.min(axis=1) - pad, tri.max(axis=1) + pad
    tree = trimesh.util.bounds_tree(np.hstack([lower, upper]))
    found, counts = tree.intersection_v(lower, upper)
    first = np.repeat(np.arange(len(faces)), np.asarray(counts, dtype=np.int64))
    pairs = np.column_stack([first, np.asarray(found, dtype=np.int64)])
    pairs = pairs[pairs[:, 0] < pairs[:, 1]]
    if len(pairs) > max_pairs:
        raise HullError(f"surface: {len(pairs)} candidate pairs of triangles for the "
                        f"self-intersection check, more than max_pairs={max_pairs}: remesh "
                        "the surface into fewer or more even triangles first")
    hits = 0
    for start in range(0, len(pairs), PAIR_CHUNK):
        chunk = pairs[start:start + PAIR_CHUNK]
        fa, fb = faces[chunk[:, 0]], faces[chunk[:, 1]]
        chunk = chunk[~(fa[:, :, None] == fb[:, None, :]).any(axis=(1, 2))]
        a, b = tri[chunk[:, 0]], tri[chunk[:, 1]]
        hits += int((_edges_cross(a, b, scale) | _edges_cross(b, a, scale)).sum())
    return hits


def _edges_cross(a: np.ndarray, b: np.ndarray, scale: float) -> np.ndarray:
    """For each pair, does an edge of triangle ``a`` pass through the inside of ``b``?"""
    eps = 1e-9
    v0, e1, e2 = b[:, 0], b[:, 1] - b[:, 0], b[:, 2] - b[:, 0]
    out = np.zeros(len(a), dtype=bool)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        p, d = a[:, i], a[:, j] - a[:, i]
        h = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, h)
        ok = np.abs(det) > eps * scale**3
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = p - v0
        u = inv * np.einsum("ij,ij->i", s, h)
        q = np.cross(s, e1)
        v = inv * np.einsum("ij,ij->i", d, q)
        t = inv * np.einsum("ij,ij->i", e2, q)
        out |= ok & (u > eps) & (v > eps) & (u + v < 1 - eps) & (t > eps) & (t < 1 - eps)
    return out


#: Key of ``mesh.metadata`` under which :func:`check_hull` records the content hash of a
#: surface it passed, so that a surface checked by :func:`load_hull` and not changed since
#: is not checked again by :func:`build_hull_mesh` (the self-intersection test dominates).
_CHECKED = "vibroacoustic_checked_hash"


def check_hull(mesh: trimesh.Trimesh, *, source: str = "surface") -> None:
    """Raise :class:`HullError` unless ``mesh`` bounds a solid body.

    Checks, in order: non-empty, watertight, consistent winding, outward normals
    (positive enclosed volume), no self-intersection, plausible size. A surface that
    passed is recorded by its content hash in ``mesh.metadata`` and not checked again
    until it changes.
    """
    if mesh.metadata.get(_CHECKED) == hash(mesh):
        return
    if len(mesh.faces) == 0:
        raise HullError(f"{source}: has no triangles")
    if not mesh.is_watertight:
        edges = trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
        raise HullError(
            f"{source}: is not watertight ({len(edges)} edges belong to only one triangle); "
            f"close the holes before using it as a hull"
        )
    if not mesh.is_winding_consistent:
        raise HullError(f"{source}: triangle windings are inconsistent (normals flip)")
    if mesh.volume <= 0:
        raise HullError(
            f"{source}: normals point inward (enclosed volume {mesh.volume:.4g} m^3 <= 0); "
            f"pass fix_orientation=True or invert the surface"
        )
    n = self_intersections(mesh)
    if n:
        raise HullError(f"{source}: intersects itself ({n} pairs of crossing triangles)")
    extent = float(np.ptp(mesh.vertices, axis=0).max())
    lo, hi = PLAUSIBLE_EXTENT
    if not lo <= extent <= hi:
        raise HullError(
            f"{source}: largest extent {extent:.4g} m is outside the plausible range "
            f"{lo}..{hi} m for a glider hull; are the units right (units=...)?"
        )
    mesh.metadata[_CHECKED] = hash(mesh)


def load_hull(
    path: str | os.PathLike[str],
    *,
    units: str = "m",
    fix_orientation: bool = False,
) -> trimesh.Trimesh:
    """Read a closed hull surface, scale it to metres and check it.

    Parameters
    ----------
    path : path-like
        STL, OBJ or PLY file (anything trimesh reads as one triangle mesh).
    units : {"m", "cm", "mm", "in", "ft"}, optional
        Length unit of the file's coordinates.
    fix_orientation : bool, optional
        Flip a consistently wound surface whose normals point inward instead of refusing.

    Returns
    -------
    trimesh.Trimesh
        The surface in metres.

    Raises
    ------
    HullError
        See :func:`check_hull`; also for unreadable files or several bodies.
    """
    path = Path(path)
    mesh = read_surface(path, units)
    if fix_orientation and mesh.is_watertight and mesh.is_winding_consistent and mesh.volume < 0:
        mesh.invert()
    outer_and_cavities(mesh, str(path))
    check_hull(mesh, source=str(path))
    return mesh


def read_surface(path: str | os.PathLike[str], units: str = "m") -> trimesh.Trimesh:
    """The triangles of a surface file (STL, OBJ, PLY) as one mesh in metres, unchecked.

    Raises
    ------
    ValueError
        For a unit not in :data:`UNITS`.
    HullError
        For a file trimesh cannot read as triangles.
    """
    if units not in UNITS:
        raise ValueError(f"units={units!r} is not allowed: must be one of {sorted(UNITS)}")
    try:
        mesh = trimesh.load(Path(path), force="mesh", process=True)
    except Exception as exc:  # trimesh raises many kinds
        raise HullError(f"{path}: cannot be read as a triangle surface: {exc}") from exc
    if not isinstance(mesh, trimesh.Trimesh):
        raise HullError(f"{path}: did not load as a single triangle mesh")
    mesh = mesh.copy()
    mesh.apply_scale(UNITS[units])
    return mesh


def meshed_surface(scale: float, surfaces: list[int] | None = None) -> trimesh.Trimesh:
    """The meshed triangles of the current gmsh model's ``surfaces`` (default all) as one
    surface, coordinates times ``scale``; a curved triangle counts by its corners."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    index = np.full(int(tags.max()) + 1, -1)
    index[tags] = np.arange(tags.size)
    entities = ([t for _, t in gmsh.model.getEntities(2)] if surfaces is None else surfaces)
    faces = []
    for s in entities:
        types, _, nodes = gmsh.model.mesh.getElements(2, s)
        for element_type, n in zip(types, nodes):
            per = gmsh.model.mesh.getElementProperties(element_type)[3]
            faces.append(index[np.asarray(n, dtype=np.int64).reshape(-1, per)[:, :3]])
    if not faces:
        raise GmshError("gmsh produced no triangles on the surface")
    return trimesh.Trimesh(scale * coords.reshape(-1, 3), np.concatenate(faces), process=True)


def outer_and_cavities(mesh: trimesh.Trimesh, source: str
                        ) -> tuple[trimesh.Trimesh, list[trimesh.Trimesh]]:
    """The closed shells of ``mesh``: one outer surface (normals outward) and the inner
    surfaces of its cavities (normals into the cavity, inside the outer one's bounds).

    Raises
    ------
    HullError
        For several bodies side by side, or a shell that is neither.
    """
    shells = list(mesh.split(only_watertight=False))
    if len(shells) <= 1:  # one body (or none: check_hull says so)
        return mesh, []
    shells.sort(key=lambda m: -float(np.ptp(m.vertices, axis=0).prod()))
    outer, inner = shells[0], shells[1:]
    lo, hi = outer.bounds
    for shell in inner:
        inside = bool(np.all(shell.bounds[0] > lo) and np.all(shell.bounds[1] < hi))
        if not (inside and shell.is_watertight and shell.volume < 0 < outer.volume):
            raise HullError(
                f"{source}: holds {len(shells)} disconnected bodies; give one closed hull, "
                "or one outer surface (normals outward) with cavities inside it (their "
                "surfaces' normals pointing into the cavity, as for a pressure hull)")
    return outer, inner


def _surface_shells(surfaces: list[int]) -> list[list[int]]:
    """The gmsh surfaces grouped into closed shells (surfaces that share a boundary curve
    belong to one), the one of the largest bounding box first (the outer surface)."""
    parent = {s: s for s in surfaces}

    def root(s: int) -> int:
        while parent[s] != s:
            s = parent[s]
        return s

    by_curve: dict[int, int] = {}
    for s in surfaces:
        for _, curve in gmsh.model.getBoundary([(2, s)], oriented=False):
            other = by_curve.setdefault(abs(curve), s)
            parent[root(s)] = root(other)
    groups: dict[int, list[int]] = {}
    for s in surfaces:
        groups.setdefault(root(s), []).append(s)

    def size(group: list[int]) -> float:
        boxes = np.array([gmsh.model.getBoundingBox(2, s) for s in group])
        return float(np.prod(boxes[:, 3:].max(axis=0) - boxes[:, :3].min(axis=0)))

    return sorted(groups.values(), key=size, reverse=True)


def add_hull_shells(outer: trimesh.Trimesh, cavities: Sequence[trimesh.Trimesh], folder: Path,
                    remesh_surface: bool, feature_angle: float) -> list[list[int]]:
    """Put the hull's shells into the current gmsh model as discrete surfaces (through STL
    files in ``folder``), reparametrised at ``feature_angle`` degrees if
    ``remesh_surface``; returns the surface tags of each closed shell, the outer first."""
    for i, shell in enumerate([outer, *cavities]):  # one discrete surface each
        stl = folder / f"shell{i}.stl"
        shell.export(stl)
        gmsh.merge(str(stl))
    if remesh_surface:
        gmsh.model.mesh.classifySurfaces(math.radians(feature_angle), True, True, math.pi)
        gmsh.model.mesh.createGeometry()
    return _surface_shells([t for _, t in gmsh.model.getEntities(2)])


def hull_properties(mesh: trimesh.Trimesh, density: float | ElasticMedium) -> HullProperties:
    """Volume, area, mass, centre of gravity and inertia of the solid body.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        A checked hull surface in metres.
    density : float or ElasticMedium
        Uniform density, kg/m^3 (> 0), or a material whose ``density`` it is, e.g.
        :data:`vibroacoustic.materials.ALUMINIUM`.
    """
    rho = check.positive("density", getattr(density, "density", density))
    props = mesh.mass_properties  # unit density
    inertia = np.asarray(props["inertia"]) * rho  # about the centre of mass
    return HullProperties(
        volume=float(props["volume"]),
        area=float(mesh.area),
        mass=float(props["volume"]) * rho,
        centre_of_gravity=tuple(float(c) for c in props["center_mass"]),  # type: ignore[arg-type]
        inertia=tuple((float(row[0]), float(row[1]), float(row[2])) for row in inertia),  # 3 x 3
        extents=tuple(float(e) for e in np.ptp(mesh.vertices, axis=0)),  # type: ignore[arg-type]
    )


def build_hull_mesh(
    mesh: trimesh.Trimesh,
    path: str | os.PathLike[str],
    *,
    mesh_size: float,
    element_order: int = 1,
    feature_angle: float = 40.0,
    remesh_surface: bool = True,
) -> Path:
    """Fill a checked hull surface with tetrahedra and write ``path`` (MSH 4.1).

    With ``remesh_surface`` (default) the surface is reparametrised by gmsh
    (``classifySurfaces`` with the given feature angle, degrees) and remeshed at
    ``mesh_size`` (m); otherwise the file's own triangles are kept as the boundary, so
    the tetrahedra fill exactly the enclosed volume (interior size ``mesh_size``).
    Groups: ``hull`` (volume) and ``wet_surface`` (its boundary).
    """
    mesh_size = check.positive("mesh_size", mesh_size)
    angle = check.in_interval("feature_angle", feature_angle, 0.0, 180.0, closed_low=False)
    if element_order not in (1, 2):
        raise ValueError(f"element_order={element_order!r} is not allowed: must be 1 or 2")
    check_hull(mesh)
    outer, cavities = outer_and_cavities(mesh, "surface")

    def build(remesh: bool) -> Path:
        start = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp, gmsh_session("hull"):
            shells = add_hull_shells(outer, cavities, Path(tmp), remesh, angle)
            loops = [gmsh.model.geo.addSurfaceLoop(s) for s in shells]  # the outer first
            vol = gmsh.model.geo.addVolume(loops)
            gmsh.model.geo.synchronize()
            add_physical(3, [vol], names.HULL)
            add_physical(2, shells[0], names.WET_SURFACE)
            if cavities:  # the inner surfaces of a hollow hull, where it is loaded from
                add_physical(2, [s for shell in shells[1:] for s in shell], names.HULL_CAVITY)
            gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.1 * mesh_size)
            gmsh.option.setNumber("Mesh.ElementOrder", element_order)
            gmsh.model.mesh.generate(3)
            if not len(gmsh.model.mesh.getElements(3)[1]):
                raise GmshError("gmsh produced no tetrahedra for the hull")
            filled = filled_volume([vol])
            if abs(filled - mesh.volume) > VOLUME_TOLERANCE * mesh.volume:
                raise GmshError(
                    f"the tetrahedra of the hull fill {filled:.6g} m^3, the surface encloses "
                    f"{mesh.volume:.6g} m^3 ({100 * (filled / mesh.volume - 1):+.2f} %, more "
                    f"than {100 * VOLUME_TOLERANCE:g} %): gmsh lost part of the body; try "
                    "remesh_surface=False, a smaller mesh_size or another feature_angle")
            out = write_msh(path)
        logger.info("hull mesh %s written in %.2f s", out, time.perf_counter() - start)
        return out

    return with_surface_fallback(build, remesh_surface, "hull")


def filled_volume(volumes: Sequence[int]) -> float:
    """Volume of the elements of gmsh volumes ``volumes``, m^3: Gauss quadrature of the
    Jacobian, so that curved (order-2) elements count their curved volume."""
    total, found = 0.0, False
    for v in volumes:
        for element_type in gmsh.model.mesh.getElementTypes(3, v):
            points, weights = gmsh.model.mesh.getIntegrationPoints(element_type, "Gauss4")
            _, determinants, _ = gmsh.model.mesh.getJacobians(element_type, points, tag=v)
            total += float(np.sum(np.reshape(determinants, (-1, len(weights))) @ weights))
            found = True
    if not found:
        raise GmshError(f"gmsh produced no tetrahedra in volumes {list(volumes)}")
    return total


def with_surface_fallback(build: Callable[[bool], Path], remesh_surface: bool,
                          what: str) -> Path:
    """``build(remesh_surface)``; if gmsh fails on the remeshed surface (a PLC error of
    its reparametrisation, a body it did not fill), ``build(False)`` on the file's own
    triangles, with a warning that names the first error. Raises if both fail."""
    try:
        return build(remesh_surface)
    except GmshError as first:
        if not remesh_surface:
            raise
        logger.warning("%s: meshing the remeshed surface failed (%s); meshing on the file's "
                       "own triangles instead (remesh_surface=False)", what, first)
        try:
            return build(False)
        except GmshError as second:
            raise GmshError(f"{what}: meshing the remeshed surface failed ({first}), and so "
                            f"did meshing on the file's own triangles ({second})") from second


def revolved_hull(radius: float, length: float, nose: float, tail: float, *,
                  sections: int = 48) -> trimesh.Trimesh:
    """A closed hull of revolution about ``x``, from ``x = 0`` to ``length`` (m): an
    ellipsoidal nose of length ``nose``, a cylinder of ``radius`` and a tail whose radius
    closes as ``radius (1 - s^2)`` over ``tail`` (``s`` from 0 to 1), with ``sections``
    facets round. A quick hull variant to try (export it with ``.export("hull.stl")``).

    Raises
    ------
    ValueError
        For a non-positive dimension, ``nose + tail >= length`` or fewer than 8 sections.
    """
    for name, value in (("radius", radius), ("length", length), ("nose", nose),
                        ("tail", tail)):
        check.positive(name, value)
    if nose + tail >= length:
        raise ValueError(f"nose + tail = {nose + tail!r} is not allowed: must be < "
                         f"length={length!r} (the cylinder between them)")
    if not isinstance(sections, int) or sections < 8:
        raise ValueError(f"sections={sections!r} is not allowed: must be an integer >= 8")
    t = np.linspace(0.0, 0.5 * np.pi, 16)
    s = np.linspace(0.0, 1.0, 12)
    x = np.r_[nose * (1 - np.cos(t)), np.linspace(nose, length - tail, 12)[1:-1],
              length - tail + tail * s]
    r = np.r_[radius * np.sin(t), np.full(10, radius), radius * (1 - s ** 2)]
    hull = trimesh.creation.revolve(np.c_[r, x], sections=sections)  # about z
    hull.apply_transform(trimesh.transformations.rotation_matrix(0.5 * np.pi, [0, 1, 0]))
    if hull.volume < 0:
        hull.invert()
    return hull
