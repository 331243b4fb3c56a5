"""Mesh the glider, in vacuo or in a fluid with a PML, with every group named.

The structure's volumes, and the fluid and PML when asked for, are fragmented together
(OCC ``fragment``), so every interface is conforming: both sides share the nodes. The
physical groups are those of :mod:`geometry.names`; :func:`build_glider_mesh` checks
that every volume entity is in exactly one volume group before it writes the file.

Element sizes come from :mod:`geometry.sizing`: one constant size per structural part
(rings sized for rubber, the softest material of any configuration, so that one mesh
serves all three isolation configurations), a fluid size graded linearly from the wet
surface's size to ``c / (f_max n_f)`` with a growth of about 30 % per element, and a
PML size that puts ``pml_layers`` elements across the layer.

With a :class:`~geometry.sizing.GradedSizing` (the ``default`` preset) the parts are
sized per material and wave type (rubber shear in the rings, plate bending in the
aluminium walls), the solid battery body is sized as a solid while a box around its
thin sleeve keeps the curved-wall limit, and the aluminium coarsens away from the rings
(a distance field from the ring surfaces, ``h = h_ring + grading d``).
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import gmsh

from . import names
from ._gmsh import (
    GmshError,
    add_physical,
    bounding_box,
    gmsh_session,
    set_mesh_options,
    straighten_inverted_tetrahedra,
    write_msh,
)
from .fluid import FluidDomain, add_box_fluid_domain, add_fluid_domain
from .glider import GliderGeometry, add_glider_volumes
from .sizing import (
    ElasticMedium,
    GradedSizing,
    MeshSizing,
    SizingSolid,
    fluid_and_pml_sizes,
    sizing_preset,
    structural_element_size,
)

__all__ = [
    "MeshReport",
    "build_glider_mesh",
    "glider_element_sizes",
    "mesh_glider",
    "count_vertices",
    "adjacent_volume_groups",
    "classify_surfaces",
    "INTERFACES",
    "fold_limit",
    "battery_sleeve_size",
    "GROWTH",
    "FOLD_FRACTION",
    "SIZING_STRUCTURE",
    "SIZING_RUBBER",
]

logger = logging.getLogger(__name__)

#: Element growth rate away from the wet surface in the fluid (size gain per unit distance).
GROWTH = 0.3

#: Curved walls are meshed with elements of at most this fraction of ``sqrt(2 r t)``.
#: At the full limit the hull (r = 0.102 m, t = 8 mm, sqrt(2 r t) = 40.4 mm) meshed at
#: 40 mm had inverted curved elements, and gmsh's high-order optimiser aborted the process
#: ("Failed to reach critical value ... ScaledJac"); at 0.85 of it (34 mm) none folded.
FOLD_FRACTION = 0.85

#: The solids the glider mesh is sized for, whatever the isolation configuration: the
#: parts in the aluminium of the paper's Table 1 and both rings in its rubber, the softest
#: material a ring takes, so that one mesh serves every configuration. Only element sizes
#: depend on them (the model's materials are chosen in
#: :mod:`vibroacoustic.models.isolation`; a test checks that these are its defaults).
SIZING_STRUCTURE = SizingSolid("aluminium", 2780.0, 7.2e10, 0.3)
#: See :data:`SIZING_STRUCTURE`.
SIZING_RUBBER = SizingSolid("rubber", 1100.0, 1.0e7, 0.49)


@dataclass(frozen=True)
class MeshReport:
    """What a mesh build produced.

    Attributes
    ----------
    path : pathlib.Path
        The ``.msh`` file.
    elements : dict
        Number of tetrahedra per volume group.
    nodes : int
        Number of mesh nodes (vertices, plus edge nodes for a quadratic mesh).
    vertices : int
        Number of mesh vertices.
    seconds : float
        Wall time of the build, s.
    sizes : dict
        Target element size per volume group, m.
    sphere : tuple or None
        ``(centre, radius)`` of a spherical fluid/PML interface, m.
    box : tuple or None
        ``(lower, upper)`` corners of a box fluid/PML interface, m.
    """

    path: Path
    elements: dict[str, int]
    nodes: int
    vertices: int
    seconds: float
    sizes: dict[str, float]
    sphere: tuple[tuple[float, float, float], float] | None = None
    box: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    extra: dict[str, object] = field(default_factory=dict)

    @property
    def total_elements(self) -> int:
        """Total number of tetrahedra."""
        return sum(self.elements.values())


def glider_element_sizes(
    glider: GliderGeometry,
    sizing: MeshSizing,
    *,
    fluid: FluidDomain | None = None,
    structure: ElasticMedium = SIZING_STRUCTURE,
    rubber: ElasticMedium = SIZING_RUBBER,
) -> dict[str, float]:
    """Target element size of every volume group, m.

    Each part is sized from its thinnest wall: the power module from its diameter, the
    battery from its sleeve, the frame from the hull wall, the wing from its thickness and
    each ring (in rubber) from its radial thickness. Curved thin walls are further limited
    to :func:`fold_limit` (a fraction of ``sqrt(2 r t)``, the size whose chord sagitta is a
    quarter of the wall) when the mesh is curved (``element_order=2``): larger curved
    elements fold over a thin wall.

    With a :class:`~geometry.sizing.GradedSizing` the rings take its rubber rule
    (``rubber_elements_per_wavelength`` per shear wavelength, at most the ring thickness
    over ``ring_thickness_elements``) and the battery is sized as a solid body of its
    diameter (its sleeve by :func:`battery_sleeve_size` in a box around it).

    Parameters
    ----------
    glider : GliderGeometry
        The dimensions.
    sizing : MeshSizing
        Frequency, elements per wavelength and bounds.
    fluid : FluidDomain, optional
        Also size the fluid (from its medium's sound speed) and the PML.
    structure, rubber : ElasticMedium, optional
        The solids the parts and the rings are sized for (default
        :data:`SIZING_STRUCTURE` and :data:`SIZING_RUBBER`, the meshes
        :func:`build_glider_mesh` writes).
    """
    g = glider
    graded = isinstance(sizing, GradedSizing)
    walls = {
        names.POWER_MODULE: (structure, 2.0 * g.power_module_radius),
        # graded: the solid body (its thin sleeve is sized by battery_sleeve_size)
        names.BATTERY: (structure, 2.0 * g.battery_radius if graded
                        else g.battery_sleeve_thickness),
        names.FRAME: (structure, g.hull_thickness),
        names.WING: (structure, g.wing_thickness),
        names.RING1: (rubber, g.ring1_thickness),
        names.RING2: (rubber, g.ring2_thickness),
    }
    sizes = {k: structural_element_size(m, t, sizing) for k, (m, t) in walls.items()}
    if isinstance(sizing, GradedSizing):
        for k in names.ISOLATOR_VOLUMES:
            m, t = walls[k]
            sizes[k] = structural_element_size(
                m, t, sizing, elements_per_wavelength=sizing.rubber_elements_per_wavelength,
                thickness_elements=sizing.ring_thickness_elements)
    if sizing.element_order == 2:  # straight-sided elements cannot fold over a thin wall
        for k, (r, t) in _curved_walls(g).items():
            if k != names.BATTERY or not graded:
                sizes[k] = min(sizes[k], fold_limit(r, t))
    if fluid is not None:
        sizes[names.FLUID], sizes[names.PML] = fluid_and_pml_sizes(
            fluid.material, fluid.pml_thickness, sizing)
    return sizes


def _curved_walls(g: GliderGeometry) -> dict[str, tuple[float, float]]:
    """Inner radius and thickness of each thin curved wall, m."""
    return {
        names.FRAME: (g.hull_inner_radius, g.hull_thickness),
        names.BATTERY: (g.battery_bore_radius, g.battery_sleeve_thickness),
        names.RING1: (g.power_module_radius, g.ring1_thickness),
        names.RING2: (g.battery_radius, g.ring2_thickness),
    }


def fold_limit(radius: float, thickness: float) -> float:
    """Largest curved element on a wall of inner ``radius`` and ``thickness``, m.

    A curved wall of radius ``r`` and thickness ``t`` meshed with elements of size ``h``
    has a chord sagitta ``h^2 / (8 r)``; keeping it below ``t / 4`` lets one element across
    the wall follow it, ``h <= sqrt(2 r t)``, taken with the margin :data:`FOLD_FRACTION`.
    """
    return FOLD_FRACTION * math.sqrt(2.0 * radius * thickness)


def battery_sleeve_size(glider: GliderGeometry, sizing: MeshSizing,
                        structure: ElasticMedium = SIZING_STRUCTURE) -> float:
    """Element size in the battery's thin forward sleeve under a :class:`GradedSizing`, m:
    the bending rule of its wall, and with curved elements :func:`fold_limit`."""
    g = glider
    h = structural_element_size(structure, g.battery_sleeve_thickness, sizing)
    if sizing.element_order == 2:
        h = min(h, fold_limit(g.battery_bore_radius, g.battery_sleeve_thickness))
    return h


def _fragment(groups: Mapping[str, list[int]]) -> dict[str, list[int]]:
    """Fragment all volumes; return the new tags per name; refuse overlapping parts."""
    order = [(name, t) for name, tags in groups.items() for t in tags]
    out, out_map = gmsh.model.occ.fragment([(3, t) for _, t in order], [])
    result: dict[str, list[int]] = {name: [] for name in groups}
    owner: dict[int, str] = {}
    for (name, _), pieces in zip(order, out_map):
        vols = [t for d, t in pieces if d == 3]
        if len(vols) != 1:
            raise ValueError(
                f"parts overlap: {name!r} was split into {len(vols)} pieces by the others"
            )
        if vols[0] in owner and owner[vols[0]] != name:
            raise ValueError(f"parts overlap: {name!r} and {owner[vols[0]]!r} share a volume")
        owner[vols[0]] = name
        result[name].append(vols[0])
    if len([d for d, _ in out if d == 3]) != len(order):
        raise ValueError(
            f"parts overlap: fragmenting {len(order)} volumes gave "
            f"{len([d for d, _ in out if d == 3])}"
        )
    return result


#: Surface groups that are the interface of two volume groups.
INTERFACES = {
    names.RING1_INNER: {names.POWER_MODULE, names.RING1},
    names.RING1_OUTER: {names.RING1, names.BATTERY},
    names.RING2_INNER: {names.BATTERY, names.RING2},
    names.RING2_OUTER: {names.RING2, names.FRAME},
    names.FRAME_WING: {names.FRAME, names.WING},
    names.FLUID_PML_INTERFACE: {names.FLUID, names.PML},
}


def adjacent_volume_groups(vols: Mapping[str, list[int]]) -> dict[int, set[str]]:
    """The volume groups on either side of every surface of the synced model."""
    name_of = {t: name for name, tags in vols.items() for t in tags}
    adjacent: dict[int, set[str]] = {}
    for _, s in gmsh.model.getEntities(2):
        up, _ = gmsh.model.getAdjacencies(2, s)
        adjacent[s] = {name_of[v] for v in up if v in name_of}
    return adjacent


def classify_surfaces(
    glider: GliderGeometry, vols: Mapping[str, list[int]], with_fluid: bool,
    wet_sides: Callable[[set[str]], bool] | None = None, whole_wing_front: bool = False,
) -> dict[str, list[int]]:
    """The surface groups of :mod:`geometry.names` in the fragmented, synced model.

    Interfaces are told by the volume groups on their two sides (:data:`INTERFACES`), the
    drive and the wing front by their place in the section ``glider`` (with
    ``whole_wing_front``, the wing front is the wing's whole wet surface). The wet surface
    is the built-in hull's outer shape (checked against the fluid's side when there is
    one), or, with ``wet_sides``, every surface whose adjacent groups it accepts.
    """
    adjacent = adjacent_volume_groups(vols)
    out: dict[str, list[int]] = {k: [s for s, a in adjacent.items() if a == v]
                                 for k, v in INTERFACES.items()}
    g = glider
    tol = 1e-6 + 1e-5 * g.hull_radius  # OCC pads bounding boxes by ~1e-7 m
    w0 = g.wing_centre - 0.5 * g.wing_chord
    wet, drive, front, pml_outer = [], [], [], []
    for s, a in adjacent.items():
        box = bounding_box(2, s)
        flat_x = box[3] - box[0] < tol
        is_wet = (_on_hull(g, s, a, box, with_fluid, tol) if wet_sides is None
                  else wet_sides(a))
        if is_wet:
            wet.append(s)
            if a & {names.WING} and (whole_wing_front or (flat_x and abs(box[0] - w0) < tol)):
                front.append(s)
        if a == {names.POWER_MODULE} and flat_x and abs(box[0]) < tol:
            drive.append(s)
        if a == {names.PML}:
            pml_outer.append(s)
    out[names.WET_SURFACE] = wet
    out[names.WING_FRONT] = front
    out[names.DRIVE] = drive
    out[names.PML_OUTER] = pml_outer
    if not with_fluid:
        for k in names.FLUID_SURFACES:
            out.pop(k)
    empty = [k for k, v in out.items() if not v]
    if empty:
        raise GmshError(f"surface groups {empty} came out empty")
    return out


def _on_hull(g: GliderGeometry, s: int, a: set[str], box: tuple[float, ...],
             with_fluid: bool, tol: float) -> bool:
    """Whether surface ``s`` (between groups ``a``, bounding ``box``) is wet: on the
    outer shape of the built-in glider (wing faces, hull faces at radius ``R``, the outer
    caps, to within ``tol`` m), and with a fluid also between the structure and the
    fluid."""
    x0, x1 = g.hull_extent
    bx0, by0, bz0, bx1, by1, bz1 = box
    flat_x = bx1 - bx0 < tol
    reach = max(abs(by0), abs(by1), abs(bz0), abs(bz1))
    outer = a & {names.WING} or (
        names.FRAME in a
        and (
            (flat_x and (abs(bx0 - x0) < tol or abs(bx0 - x1) < tol))
            or (not flat_x and abs(reach - g.hull_radius) < tol)
        )
    )
    structural_sides = a & set(names.STRUCTURE_VOLUMES)
    if not with_fluid:
        return bool(outer) and len(a) == 1
    is_wet = bool(structural_sides) and names.FLUID in a
    if is_wet != bool(outer and len(structural_sides) == 1):
        raise GmshError(f"surface {s} (adjacent to {sorted(a)}) breaks the wet-surface "
                        f"classification: is the fluid conformal with the hull?")
    return is_wet


def _check_volume_tagging() -> None:
    for _, v in gmsh.model.getEntities(3):
        groups = gmsh.model.getPhysicalGroupsForEntity(3, v)
        if len(groups) != 1:
            raise GmshError(f"volume entity {v} is in {len(groups)} physical groups, expected 1")


def _graded_fields(glider: GliderGeometry, sizing: GradedSizing,
                   vols: Mapping[str, list[int]], sizes: Mapping[str, float]) -> list[int]:
    """The battery sleeve's box and the grading away from the rings (field ids)."""
    field = gmsh.model.mesh.field
    g = glider
    box = field.add("Box")
    field.setNumber(box, "VIn", battery_sleeve_size(g, sizing))
    field.setNumber(box, "VOut", 1e22)
    margin = 0.5 * g.battery_sleeve_thickness
    field.setNumber(box, "XMin", g.battery_start - margin)
    field.setNumber(box, "XMax", g.battery_body_start + margin)
    for axis in "YZ":
        field.setNumber(box, f"{axis}Min", -g.battery_radius - margin)
        field.setNumber(box, f"{axis}Max", g.battery_radius + margin)
    rings = [t for name in names.ISOLATOR_VOLUMES for t in vols[name]]
    ring_surfaces = sorted({abs(s) for _, s in gmsh.model.getBoundary(
        [(3, t) for t in rings], combined=False, oriented=False)})
    h_ring = min(sizes[name] for name in names.ISOLATOR_VOLUMES)
    dist = field.add("Distance")
    field.setNumbers(dist, "SurfacesList", ring_surfaces)
    field.setNumber(dist, "Sampling", 40)
    thr = field.add("Threshold")
    field.setNumber(thr, "InField", dist)
    field.setNumber(thr, "SizeMin", h_ring)
    field.setNumber(thr, "SizeMax", sizing.max_size)
    field.setNumber(thr, "DistMin", 0.0)
    field.setNumber(thr, "DistMax", (sizing.max_size - h_ring) / sizing.grading)
    res = field.add("Restrict")  # the structure only: the fluid has its own grading
    field.setNumber(res, "InField", thr)
    field.setNumbers(res, "VolumesList",
                     [t for name in names.STRUCTURE_VOLUMES for t in vols[name]])
    field.setNumber(res, "IncludeBoundary", 1)
    return [box, res]


def _size_fields(
    vols: Mapping[str, list[int]], surfaces: Mapping[str, list[int]], sizes: Mapping[str, float],
    extra: list[int] | None = None,
) -> None:
    field = gmsh.model.mesh.field
    ids = list(extra or [])
    for name, tags in vols.items():
        if name == names.FLUID:
            continue
        f = field.add("Constant")
        field.setNumbers(f, "VolumesList", tags)
        field.setNumber(f, "VIn", sizes[name])
        field.setNumber(f, "VOut", 1e22)
        field.setNumber(f, "IncludeBoundary", 1)
        ids.append(f)
    if names.FLUID in vols:
        h_wet = min(sizes[names.FRAME], sizes[names.WING])
        h_f = sizes[names.FLUID]
        dist = field.add("Distance")
        field.setNumbers(dist, "SurfacesList", surfaces[names.WET_SURFACE])
        field.setNumber(dist, "Sampling", 20)
        thr = field.add("Threshold")
        field.setNumber(thr, "InField", dist)
        field.setNumber(thr, "SizeMin", h_wet)
        field.setNumber(thr, "SizeMax", h_f)
        field.setNumber(thr, "DistMin", 0.0)
        field.setNumber(thr, "DistMax", max(h_f - h_wet, 0.0) / GROWTH + 1e-9)
        res = field.add("Restrict")
        field.setNumber(res, "InField", thr)
        field.setNumbers(res, "VolumesList", vols[names.FLUID])
        field.setNumber(res, "IncludeBoundary", 1)
        ids.append(res)
    fmin = field.add("Min")
    field.setNumbers(fmin, "FieldsList", ids)
    field.setAsBackgroundMesh(fmin)


def build_glider_mesh(
    path: str | os.PathLike[str],
    glider: GliderGeometry | None = None,
    *,
    fluid: FluidDomain | None = None,
    sizing: str | MeshSizing = "coarse",
    threads: int = 1,
) -> MeshReport:
    """Build, mesh and write the glider (in vacuo if ``fluid`` is None).

    Parameters
    ----------
    path : path-like
        Output ``.msh`` (MSH 4.1, written atomically).
    glider : GliderGeometry, optional
        Dimensions (default :class:`GliderGeometry()`).
    fluid : FluidDomain, optional
        Add a spherical fluid domain and PML around the glider.
    sizing : str or MeshSizing, optional
        A preset name (``coarse``, ``reference``, ``fine``) or explicit sizing.
    threads : int, optional
        gmsh threads (default 1: reproducible meshes, see :func:`geometry._gmsh.gmsh_session`).

    Returns
    -------
    MeshReport
        File, element counts per group, node count, timing and target sizes.
    """
    glider = GliderGeometry() if glider is None else glider
    sizing = sizing_preset(sizing)
    sizes = glider_element_sizes(glider, sizing, fluid=fluid)
    start = time.perf_counter()
    sphere = None
    box = None
    with gmsh_session("glider", threads=threads):
        occ = gmsh.model.occ
        vols = add_glider_volumes(glider)
        if fluid is not None:
            lower, upper = glider.bounding_box
            x0, x1 = glider.hull_extent
            envelope = [occ.addCylinder(x0, 0, 0, x1 - x0, 0, 0, glider.hull_radius)]
            envelope += [t for _, t in occ.copy([(3, w) for w in vols[names.WING]])]
            if fluid.shape == "box":
                fluid_tags, pml_tags, box = add_box_fluid_domain(
                    envelope, lower, upper, clearance=fluid.clearance,
                    pml_thickness=fluid.pml_thickness)
            else:
                fluid_tags, pml_tags, sphere = add_fluid_domain(fluid, envelope, lower, upper)
            vols[names.FLUID] = fluid_tags
            vols[names.PML] = pml_tags
        vols = _fragment(vols)
        occ.synchronize()
        surfaces = classify_surfaces(glider, vols, fluid is not None)
        elements, nodes, out, straightened = mesh_glider(path, glider, sizing, sizes, vols,
                                                         surfaces)
    seconds = time.perf_counter() - start
    vertices = nodes if sizing.element_order == 1 else count_vertices(out)
    report = MeshReport(out, elements, nodes, vertices, seconds, sizes, sphere, box,
                        {"straightened": straightened})
    logger.info(
        "glider mesh %s: %d tetrahedra, %d nodes, %.1f s (%s)",
        out, report.total_elements, nodes, seconds, elements,
    )
    return report


def mesh_glider(path: str | os.PathLike[str], glider: GliderGeometry, sizing: MeshSizing,
                sizes: Mapping[str, float], vols: Mapping[str, list[int]],
                surfaces: Mapping[str, list[int]]) -> tuple[dict[str, int], int, Path, int]:
    """Name the groups of the fragmented, synced model, mesh it with the sizes of
    :func:`glider_element_sizes` (``glider`` the section's dimensions) and write ``path``.

    Returns
    -------
    tuple
        Tetrahedra per volume group, node count, the file written and the number of
        inverted curved tetrahedra straightened.
    """
    for name, tags in vols.items():
        add_physical(3, tags, name)
    for name, tags in surfaces.items():
        add_physical(2, tags, name)
    _check_volume_tagging()
    set_mesh_options(
        size_min=sizing.min_size,
        size_max=max(sizes.values()),
        order=sizing.element_order,
        curvature_elements=sizing.curvature_elements,
    )
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    extra = (_graded_fields(glider, sizing, vols, sizes)
             if isinstance(sizing, GradedSizing) else None)
    _size_fields(vols, surfaces, sizes, extra)
    gmsh.model.mesh.generate(3)
    straightened = 0
    if sizing.element_order == 2:
        gmsh.model.mesh.setOrder(2)
        straightened = straighten_inverted_tetrahedra()
    elements = {}
    for name, tags in vols.items():
        n = 0
        for t in tags:
            _, etags, _ = gmsh.model.mesh.getElements(3, t)
            n += sum(len(e) for e in etags)
        elements[name] = n
    node_tags, _, _ = gmsh.model.mesh.getNodes()
    return elements, len(node_tags), write_msh(path), straightened


def count_vertices(path: Path) -> int:
    import meshio
    import numpy as np

    m = meshio.read(path)
    return int(np.unique(m.cells_dict["tetra10"][:, :4]).size)
