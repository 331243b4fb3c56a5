"""A glider from a user's hull: the standard section placed in any closed hull surface.

:class:`HullGlider` takes the outer surface of a hull (STL, OBJ or PLY through trimesh;
STEP, IGES or BREP through gmsh's OpenCASCADE importer) and puts the section of
:class:`~geometry.glider.GliderGeometry` inside it: power module, O-ring, battery, C-ring
and the wing plates, on the hull's axis. The hull becomes the ``frame``:

* the **bore**, a cylinder of radius ``R_i`` on the section's length, holds the internals
  (ring 2 bonded to its wall, as in the built-in glider). ``R_i`` is the hull's
  inscribed radius about the axis over the section with its end caps, less
  ``hull_thickness``: the largest bore that leaves at least that wall everywhere, and the
  radial stack is fitted from it inwards (:meth:`GliderGeometry.section`);
* beyond the end caps the **nose and tail are hollow**, a wall of ``hull_thickness``
  (the surface offset inwards along its vertex normals), sealed and empty;
* between the bore and the outer surface the hull is solid (where the hull is wider than
  the bore, a thicker wall);
* the **wing** is the two plates of the section, from inside the hull wall out to
  ``wing_span`` beyond the hull's widest ``|y|``, or the user's own wing and fin bodies
  (``wings=``); their parts inside the hull belong to the frame.

One OCC fragment of all these solids (and of the fluid sphere or box and its PML) makes
every interface conforming; each piece is named by the solids it lies in
(:func:`add_hull_glider_volumes`).

Everything is placed in the section's frame (the axis is ``x``, the power module's front
face at ``x = 0``): the hull's coordinates are shifted by :attr:`HullGlider.shift`. The
surface is first remeshed at ``facet_size``, and the solids are the faceted ones: the
faces of the hull are flat (and a mesh of order 2 follows them).

:func:`geometry.hull_glider_mesh.build_hull_glider_mesh` meshes it with the groups and
the sizing of :func:`geometry.glider_mesh.build_glider_mesh`, so that
:class:`vibroacoustic.models.glider.GliderSweep` runs it as it runs the built-in glider.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import math
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import gmsh
import numpy as np
import trimesh

from . import _validate as check
from . import names
from ._gmsh import GmshError, gmsh_session
from .fluid import FluidDomain
from .glider import GliderGeometry, PartGeometry, add_internal_volumes, solid_properties
from .hull import (
    UNITS,
    HullError,
    add_hull_shells,
    check_hull,
    load_hull,
    meshed_surface,
    outer_and_cavities,
    read_surface,
    self_intersections,
)
from .hull_cad import CAD_SUFFIXES, MILLIMETRE_SUFFIXES, import_solids

__all__ = ["HullGlider", "add_hull_glider_volumes", "DEFAULT_FACET_SIZE"]

logger = logging.getLogger(__name__)

#: Edge of the hull's remeshed facets, m: the built-in glider's frame element on
#: ``coarse`` is about 34 mm; 25 mm facets keep the chord sagitta on a 0.1 m radius at
#: 0.8 mm.
DEFAULT_FACET_SIZE = 0.025

_INTERNALS = (names.POWER_MODULE, names.RING1, names.BATTERY, names.RING2)


@dataclass(frozen=True)
class HullGlider:
    """The glider section placed in a user's hull.

    Parameters
    ----------
    hull : str or path-like
        The hull's closed outer surface: ``.stl``, ``.obj``, ``.ply`` (in ``units``) or
        ``.step``/``.stp``, ``.iges``/``.igs`` (in the unit they declare), ``.brep``
        (metres). The hull's axis must be parallel to ``x``.
    units : {"m", "cm", "mm", "in", "ft"}, optional
        Unit of a surface file's coordinates (default ``"m"``; CAD files declare theirs).
    internals : GliderGeometry, optional
        The section's parts (default ``GliderGeometry()``); its ``hull_radius`` is
        replaced by the one fitted to the hull, its ``hull_thickness`` is the wall.
    front : float, optional
        ``x`` of the power module's front face in the hull's coordinates, m (default:
        the section centred on the hull's length).
    axis : tuple of float, optional
        ``(y, z)`` of the hull's axis in its coordinates, m (default: the centre of its
        bounding box).
    facet_size : float, optional
        Edge of the hull's remeshed facets, m (default :data:`DEFAULT_FACET_SIZE`).
    wings : str or path-like, optional
        Your own wings and fins instead of the section's plates: one file (a format and
        unit as ``hull``'s, the hull's coordinates) with one or more closed bodies, each
        reaching into the hull. Their parts inside the hull join the frame (a root cut by
        the bore or a hollow end is trimmed there); the response surface ``wing_front``
        is then their whole wet surface, and their thinnest extent sizes their elements.

    Attributes
    ----------
    section : GliderGeometry
        ``internals`` with the fitted ``hull_radius`` (the bore's radius plus the wall).
    shift : tuple of float
        Added to the hull's coordinates to place it in the section's frame, m.
    sha256 : str
        Digest of the hull file and of the wings file if any (meshes are cached by it).
    hull_volume : float
        Volume the hull's faceted outer surface encloses, m^3.
    inscribed_at : float
        ``x`` (section frame) where the hull is tightest about the axis, m.

    Raises
    ------
    HullError
        A hull that cannot be read, is not closed, is shorter than the section or too
        narrow for the internals (naming the hull dimension and the parts), or whose
        wall folds when offset.
    """

    hull: str
    units: str = "m"
    internals: GliderGeometry = field(default_factory=GliderGeometry)
    front: float | None = None
    axis: tuple[float, float] | None = None
    facet_size: float = DEFAULT_FACET_SIZE
    wings: str | None = None
    section: GliderGeometry = field(init=False)
    shift: tuple[float, float, float] = field(init=False)
    sha256: str = field(init=False)
    hull_volume: float = field(init=False)
    inscribed_at: float = field(init=False)

    def __post_init__(self) -> None:
        path = Path(self.hull)
        object.__setattr__(self, "hull", str(self.hull))
        if self.units not in UNITS:
            raise ValueError(f"units={self.units!r} is not allowed: must be one of "
                             f"{sorted(UNITS)}")
        if not isinstance(self.internals, GliderGeometry):
            raise ValueError(f"internals of type {type(self.internals).__name__} is not "
                             "allowed: must be a geometry.GliderGeometry")
        object.__setattr__(self, "facet_size", check.positive("facet_size", self.facet_size))
        files = [path] if self.wings is None else [path, Path(self.wings)]
        for file in files:
            if not file.is_file():
                raise FileNotFoundError(2, "No such file", str(file))
        digest = hashlib.sha256()
        for file in files:
            digest.update(file.read_bytes())
        object.__setattr__(self, "sha256", digest.hexdigest())
        if self.wings is not None:
            object.__setattr__(self, "wings", str(self.wings))
        surface = _read_bodies(path, self.units, self.facet_size, "hull")[0]
        lower, upper = surface.bounds
        g = self.internals
        x0, x1 = g.hull_extent
        if self.front is None:
            front = 0.5 * (lower[0] + upper[0]) - 0.5 * (x0 + x1)
        else:
            front = check.real_number("front", self.front)
        if self.axis is None:
            y, z = 0.5 * (lower[1] + upper[1]), 0.5 * (lower[2] + upper[2])
        else:
            if len(self.axis) != 2:
                raise ValueError(f"axis={self.axis!r} is not allowed: must be (y, z), m")
            y, z = (check.real_number("axis", v) for v in self.axis)
        shift = (-float(front), -float(y), -float(z))
        surface.apply_translation(shift)
        object.__setattr__(self, "shift", shift)
        object.__setattr__(self, "hull_volume", float(surface.volume))
        lower, upper = surface.bounds
        if lower[0] > x0 or upper[0] < x1:
            raise HullError(
                f"{path}: the hull reaches x = "
                f"{lower[0] - shift[0]:.4g}..{upper[0] - shift[0]:.4g} m (length {upper[0] - lower[0]:.4g} m) and the section with its end caps "
                f"needs x = {x0 - shift[0]:.4g}..{x1 - shift[0]:.4g} m (length {x1 - x0:.4g} "
                "m: power_module_length, battery_length, axial_gap, end_clearance and "
                "end_cap_thickness); move front or shorten the section")
        radius, at = _inscribed_radius(surface, x0, x1, self.facet_size)
        object.__setattr__(self, "inscribed_at", at)
        wings = [] if self.wings is None else _placed_wings(
            Path(self.wings), self.units, self.facet_size, shift, surface)
        changes: dict[str, float] = {"hull_radius": radius}
        if wings:  # the thinnest extent of any wing or fin: what sizes their elements
            changes["wing_thickness"] = min(float(np.ptp(w.vertices, axis=0).min())
                                            for w in wings)
        try:
            section = dataclasses.replace(g, **changes)
        except ValueError as err:
            raise HullError(
                f"{path}: the internals do not fit in this hull: its inscribed radius about "
                f"the axis over the section (x = {x0 - shift[0]:.4g}..{x1 - shift[0]:.4g} m) "
                f"is {radius:.4g} m, at x = {at - shift[0]:.4g} m; with it as hull_radius, "
                f"{err}") from err
        object.__setattr__(self, "section", section)
        for i, wing in enumerate(wings):
            _check_wing_root(wing, section, f"{self.wings}: body {i}")
        cavities = _end_cavities(surface, section, str(path))
        object.__setattr__(self, "_surface", surface)
        object.__setattr__(self, "_cavities", cavities)
        object.__setattr__(self, "_wings", wings)

    # ---- what the glider model reads ------------------------------------------------
    @property
    def surface(self) -> trimesh.Trimesh:
        """The hull's faceted outer surface in the section's frame, m."""
        return self._surface  # type: ignore[attr-defined]

    @property
    def cavities(self) -> list[trimesh.Trimesh]:
        """The hollow nose and tail: open surfaces (the offset wall) whose boundary lies
        on the end caps' outer planes, section frame, m."""
        return self._cavities  # type: ignore[attr-defined]

    @property
    def wing_bodies(self) -> list[trimesh.Trimesh]:
        """Your own wings and fins (empty: the section's plates), section frame, m."""
        return self._wings  # type: ignore[attr-defined]

    @property
    def wing_tip(self) -> float:
        """``|y|`` of the wing tips, m: ``wing_span`` beyond the hull's widest ``|y|``."""
        lower, upper = self.surface.bounds
        return max(-lower[1], upper[1]) + self.section.wing_span

    @property
    def bounding_box(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Axis-aligned bounding box of the structure (hull and wings), m."""
        lower, upper = self.surface.bounds
        if self.wing_bodies:
            boxes = np.array([self.surface.bounds, *(w.bounds for w in self.wing_bodies)])
            lower, upper = boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)
            return (tuple(float(v) for v in lower),  # type: ignore[return-value]
                    tuple(float(v) for v in upper))
        y = self.wing_tip
        return ((float(lower[0]), -y, float(lower[2])), (float(upper[0]), y, float(upper[2])))

    @property
    def thin_walls(self) -> dict[str, float]:
        """The thin walls' thickness, m: those of :attr:`section`."""
        return self.section.thin_walls

    def part_geometry(self) -> dict[str, PartGeometry]:
        """Volume, centroid and inertia per unit density of every part, from the faceted
        solids (OpenCASCADE's mass properties; computed once per hull glider)."""
        return _part_geometry(self)

    def displaced_volume(self) -> float:
        """Volume the wet surface encloses, m^3: the hull's and the wings outside it."""
        return self.hull_volume + self.part_geometry()[names.WING].volume


#: Part geometry of the hull gliders of this process, from their first OCC build (a
#: fragment of the faceted hull: 24 s for the example hull's 3,766 facets).
_PARTS: dict[HullGlider, dict[str, PartGeometry]] = {}


def _part_geometry(glider: HullGlider) -> dict[str, PartGeometry]:
    if glider not in _PARTS:
        with gmsh_session("hull-glider-properties"):
            add_hull_glider_volumes(glider)  # keeps the parts' geometry
    return _PARTS[glider]


def _remember_parts(glider: HullGlider, vols: Mapping[str, list[int]]) -> None:
    """Keep the part geometry of ``glider`` from its fragmented, synced solids."""
    if len(_PARTS) >= 8:
        _PARTS.pop(next(iter(_PARTS)))
    _PARTS[glider] = {name: solid_properties(vols[name]) for name in names.STRUCTURE_VOLUMES}


# ---- the hull surface ------------------------------------------------------------------
def _read_bodies(path: Path, units: str, size: float, what: str) -> list[trimesh.Trimesh]:
    """The closed outer surfaces of the bodies in ``path``, in metres, remeshed with
    facets of about ``size``: the hull's (``what="hull"``, one body; a hollow one's outer
    surface) or the wings' and fins' (``what="wings"``, one or more)."""
    suffix = path.suffix.lower()
    if suffix in CAD_SUFFIXES:
        scale = 1e-3 if suffix in MILLIMETRE_SUFFIXES else 1.0
        with gmsh_session("hull-surface"):
            solids = import_solids(str(path), scale)
            if what == "hull" and len(solids) != 1:
                raise HullError(f"{path}: holds {len(solids)} solids; give the hull alone "
                                "(wings and fins go in wings=)")
            gmsh.option.setNumber("Mesh.MeshSizeMax", size / scale)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.1 * size / scale)
            gmsh.model.mesh.generate(2)
            bodies = [meshed_surface(scale, [abs(t) for _, t in gmsh.model.getBoundary(
                [(3, v)], oriented=False)]) for v in solids]
    else:
        if what == "hull":
            shells = [outer_and_cavities(load_hull(path, units=units), str(path))[0]]
        else:
            shells = _surface_bodies(path, units)
        bodies = [_remeshed(shell, size, path) for shell in shells]
    out = []
    for body in bodies:
        parts = body.split(only_watertight=False)
        body = max(parts, key=lambda m: float(np.ptp(m.vertices, axis=0).prod()))
        body.fix_normals()
        check_hull(body, source=str(path))
        out.append(body)
    return out


def _surface_bodies(path: Path, units: str) -> list[trimesh.Trimesh]:
    """The closed bodies of a surface file (wings and fins: several allowed), metres."""
    bodies = list(read_surface(path, units).split(only_watertight=False))
    for body in bodies:
        check_hull(body, source=str(path))
    return bodies


def _remeshed(shell: trimesh.Trimesh, size: float, path: Path) -> trimesh.Trimesh:
    """``shell`` remeshed by gmsh with facets of about ``size`` (its own triangles if
    gmsh fails on it, with a warning)."""
    try:
        with tempfile.TemporaryDirectory() as tmp, gmsh_session("hull-surface"):
            add_hull_shells(shell, [], Path(tmp), True, 40.0)
            gmsh.option.setNumber("Mesh.MeshSizeMax", size)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.1 * size)
            gmsh.model.mesh.generate(2)
            return meshed_surface(1.0)
    except GmshError as err:
        logger.warning("%s: remeshing the surface failed (%s); its own triangles are the "
                       "facets", path, err)
        return shell


def _inscribed_radius(surface: trimesh.Trimesh, x0: float, x1: float, size: float
                      ) -> tuple[float, float]:
    """Smallest distance from the ``x`` axis to the hull's cross-sections over
    ``[x0, x1]`` and the ``x`` where it is, m. Sections every ``size / 4`` and at every
    vertex between (where a faceted surface's distance has its corners)."""
    verts = surface.vertices[:, 0]
    xs = np.union1d(np.linspace(x0, x1, max(int(math.ceil(4 * (x1 - x0) / size)), 2) + 1),
                    verts[(verts > x0) & (verts < x1)])
    best, at = math.inf, x0
    for x in xs:
        segments = trimesh.intersections.mesh_plane(surface, [1.0, 0.0, 0.0], [x, 0.0, 0.0])
        if not len(segments):
            raise HullError(f"the hull has no cross-section at x = {x:.4g} m of the section")
        a, b = segments[:, 0, 1:], segments[:, 1, 1:]  # (n, 2): y and z of the ends
        d = b - a
        t = np.clip(-np.einsum("ij,ij->i", a, d) / np.maximum(np.einsum("ij,ij->i", d, d),
                                                               1e-30), 0.0, 1.0)
        r = float(np.min(np.linalg.norm(a + t[:, None] * d, axis=1)))
        if r < best:
            best, at = r, float(x)
    if not surface.contains([[at, 0.0, 0.0]])[0]:
        raise HullError(f"the axis (y = z = 0 in the section's frame) is outside the hull at "
                        f"x = {at:.4g} m: give axis=(y, z)")
    return best, at


def _placed_wings(path: Path, units: str, size: float, shift: tuple[float, float, float],
                  hull: trimesh.Trimesh) -> list[trimesh.Trimesh]:
    """The wing and fin bodies of ``path`` in the section's frame; each must reach into
    the hull (a body beside it would float free)."""
    bodies = _read_bodies(path, units, size, "wings")
    for i, body in enumerate(bodies):
        body.apply_translation(shift)
        if not hull.contains(body.vertices).any():
            lower, upper = body.bounds - np.asarray(shift)
            raise HullError(f"{path}: body {i} (x = {lower[0]:.4g}..{upper[0]:.4g} m, y = "
                            f"{lower[1]:.4g}..{upper[1]:.4g} m, z = {lower[2]:.4g}.."
                            f"{upper[2]:.4g} m) does not reach into the hull: a wing or fin "
                            "must be joined to it")
    return bodies


def _check_wing_root(wing: trimesh.Trimesh, section: GliderGeometry, source: str) -> None:
    """Refuse a wing or fin with a vertex among the internals (``r`` below the battery's
    radius, between the power module's front and the battery's end; the solids' fragment
    catches any other overlap)."""
    x, r = wing.vertices[:, 0], np.hypot(wing.vertices[:, 1], wing.vertices[:, 2])
    inside = (x >= 0.0) & (x <= section.battery_end) & (r < section.battery_radius)
    if inside.any():
        raise HullError(f"{source}: a wing or fin reaches into the internals (a vertex at "
                        f"r = {float(r[inside].min()):.4g} m, within the battery's radius "
                        f"{section.battery_radius:.4g} m): end its root in the hull's wall")


def _end_cavities(surface: trimesh.Trimesh, section: GliderGeometry, source: str
                  ) -> list[trimesh.Trimesh]:
    """The hollow nose and tail: the surface offset inwards by the wall, beyond the end
    caps (open meshes whose boundary is the cap plane)."""
    t = section.hull_thickness
    inner = surface.copy()
    inner.vertices = surface.vertices - t * surface.vertex_normals
    distance = trimesh.proximity.signed_distance(surface, inner.vertices)  # > 0 inside
    if inner.volume <= 0 or float(distance.min()) < 0.5 * t or self_intersections(inner):
        raise HullError(
            f"{source}: the hull's wall of hull_thickness={t:.4g} m folds when the surface "
            f"is offset inwards (nearest offset vertex {float(distance.min()):.3g} m from "
            "the surface): a radius of curvature of the hull is below the wall; use a "
            "thinner wall or a smoother hull")
    x0, x1 = section.hull_extent
    out = []
    for normal, x in (((-1.0, 0.0, 0.0), x0), ((1.0, 0.0, 0.0), x1)):
        if (normal[0] < 0 and inner.bounds[0][0] >= x) or (
                normal[0] > 0 and inner.bounds[1][0] <= x):
            continue  # the offset surface ends before the cap: no cavity there
        piece = trimesh.intersections.slice_mesh_plane(inner, normal, (x, 0.0, 0.0))
        piece.merge_vertices(digits_vertex=8)
        if len(piece.faces):
            out.append(piece)
    return out


# ---- the solids ------------------------------------------------------------------------
def _add_polyhedron(mesh: trimesh.Trimesh) -> int:
    """An OCC volume bounded by the triangles of ``mesh``, closed by one flat face on its
    boundary loop if it is open (a surface cut by a plane)."""
    occ = gmsh.model.occ
    points = [occ.addPoint(*map(float, v)) for v in mesh.vertices]
    lines: dict[tuple[int, int], int] = {}

    def line(a: int, b: int) -> int:
        key = (min(a, b), max(a, b))
        if key not in lines:
            lines[key] = occ.addLine(points[key[0]], points[key[1]])
        return lines[key] if a == key[0] else -lines[key]

    faces = [occ.addPlaneSurface([occ.addCurveLoop([line(f[0], f[1]), line(f[1], f[2]),
                                                    line(f[2], f[0])])])
             for f in mesh.faces]
    edges = mesh.edges_sorted
    single = trimesh.grouping.group_rows(edges, require_count=1)
    if len(single):
        chain = _loop(edges[single])
        faces.append(occ.addPlaneSurface([occ.addCurveLoop(
            [line(a, b) for a, b in zip(chain, chain[1:] + chain[:1])])]))
    return occ.addVolume([occ.addSurfaceLoop(faces)])


def _loop(edges: np.ndarray) -> list[int]:
    """The boundary edges ``(n, 2)`` of an open surface as one closed chain of vertices."""
    neighbours: dict[int, list[int]] = {}
    for a, b in edges:
        neighbours.setdefault(int(a), []).append(int(b))
        neighbours.setdefault(int(b), []).append(int(a))
    start = int(edges[0][0])
    chain, previous, current = [start], -1, start
    simple = all(len(v) == 2 for v in neighbours.values())  # else not one closed loop
    while simple:
        a, b = neighbours[current]
        following = b if a == previous else a
        if following == start:
            break
        chain.append(following)
        previous, current = current, following
    if len(chain) != len(neighbours):
        raise HullError("the hull's offset wall meets an end cap's plane in more than one "
                        "loop: move front or shorten the section")
    return chain


def add_hull_glider_volumes(glider: HullGlider, fluid: FluidDomain | None = None,
                            outside: bool = False) -> dict[str, list[int]]:
    """Build the hull glider's solids in the current OCC model, fragmented and synced.

    With ``fluid``, its sphere (or box) and PML shell around the structure (groups
    ``fluid`` and ``pml``); with ``outside`` (in vacuo), a box around it in the group ``outside``, for
    telling the wet surface, to be removed before meshing. The bore's air and the hollow
    nose and tail are removed. The parts' geometry is kept for
    :meth:`HullGlider.part_geometry` (the structure is the same with or without fluid).

    Returns
    -------
    dict
        Volume name to OCC volume tags.
    """
    occ = gmsh.model.occ
    g = glider.section
    tools: list[tuple[str, int]] = []
    tools += [(name, t) for name, tags in add_internal_volumes(g).items() for t in tags]
    tools.append(("hull", _add_polyhedron(glider.surface)))
    tools += [("cavity", _add_polyhedron(c)) for c in glider.cavities]
    xi0, xi1 = g.hull_inner_extent
    tools.append(("bore", occ.addCylinder(xi0, 0, 0, xi1 - xi0, 0, 0, g.hull_inner_radius)))
    if glider.wing_bodies:
        tools += [("plate", _add_polyhedron(w)) for w in glider.wing_bodies]
    else:
        y_root = g.hull_inner_radius + 0.5 * g.hull_thickness  # inside the wall
        y_tip = glider.wing_tip
        w0 = g.wing_centre - 0.5 * g.wing_chord
        for sign in (1.0, -1.0):
            y = y_root if sign > 0 else -y_tip
            tools.append(("plate", occ.addBox(w0, y, -0.5 * g.wing_thickness, g.wing_chord,
                                              y_tip - y_root, g.wing_thickness)))
    lower, upper = glider.bounding_box
    if fluid is not None and fluid.shape == "box":  # a Cartesian layer around a box
        lo, hi = fluid.box(lower, upper)
        size = [b - a for a, b in zip(lo, hi)]
        t = fluid.pml_thickness
        tools.append((names.FLUID, occ.addBox(*lo, *size)))
        tools.append((names.PML, occ.addBox(*(a - t for a in lo), *(s + 2 * t for s in size))))
    elif fluid is not None:
        centre, radius = fluid.sphere(lower, upper)
        tools.append((names.FLUID, occ.addSphere(*centre, radius)))
        tools.append((names.PML, occ.addSphere(*centre, radius + fluid.pml_thickness)))
    elif outside:
        pad = 0.1 * max(b - a for a, b in zip(lower, upper))
        tools.append(("outside", occ.addBox(*(a - pad for a in lower),
                                            *(b - a + 2 * pad for a, b in zip(lower, upper)))))
    _, pieces = occ.fragment([(3, t) for _, t in tools], [])
    parents: dict[int, set[str]] = {}
    for (name, _), out in zip(tools, pieces):
        for d, t in out:
            if d == 3:
                parents.setdefault(t, set()).add(name)
    vols: dict[str, list[int]] = {}
    dropped: list[int] = []
    for tag, of in sorted(parents.items()):
        region = _region(of)
        if region is None:
            dropped.append(tag)
        else:
            vols.setdefault(region, []).append(tag)
    occ.remove([(3, t) for t in dropped])
    occ.synchronize()
    missing = [n for n in names.STRUCTURE_VOLUMES if n not in vols]
    if missing:
        raise GmshError(f"the hull glider has no {missing} after fragmenting")
    _remember_parts(glider, vols)
    return vols


def _region(parents: set[str]) -> str | None:
    """The group of a fragment from the solids it lies in (None: removed)."""
    internal = parents & set(_INTERNALS)
    if len(internal) > 1:
        raise GmshError(f"parts overlap: {sorted(internal)}")
    if internal:
        if "plate" in parents:
            raise HullError(f"a wing or fin reaches into {internal.pop()!r}: end its root in "
                            "the hull's wall")
        if "bore" not in parents:
            raise HullError(f"{internal.pop()!r} leaves the hull's bore")
        return internal.pop()
    if "bore" in parents or "cavity" in parents:
        if "hull" not in parents:
            raise HullError("the bore or an end cavity leaves the hull")
        return None
    if "hull" in parents:
        return names.FRAME
    if "plate" in parents:
        return names.WING
    if names.FLUID in parents:
        return names.FLUID
    if names.PML in parents:
        return names.PML
    return "outside"
