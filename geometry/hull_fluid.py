"""Fluid and a PML around a user's hull: one mesh of the solid, the fluid and the layer.

:func:`build_hull_fluid_mesh` takes a checked closed surface (:func:`geometry.hull.load_hull`;
a hollow pressure hull too) and a :class:`~geometry.fluid.FluidDomain` and writes one
conforming tetrahedral mesh:

- ``hull``: the solid bounded by the surface (its wall, for a hollow hull);
- ``fluid``: the sphere of the domain (centred on the hull's bounding box, through its
  corners plus the clearance, or of the given radius) less the hull;
- ``pml``: the spherical shell of the domain's ``pml_thickness`` around it;

with the surfaces ``wet_surface`` (the hull's outer surface, normals into the fluid),
``hull_cavity`` (the inner surfaces of a hollow hull, normals into the cavities),
``fluid_pml_interface`` and ``pml_outer`` (:mod:`geometry.names`). The spheres are gmsh's
own (exact spherical patches, meshed with straight-sided elements at ``element_order=1``).

Sizes: the hull's surface at ``mesh_size``; the fluid from the medium and the sizing
preset, ``c / (f_max n_f)`` (:func:`geometry.sizing.fluid_element_size`), graded from
``mesh_size`` at the hull to that size at a distance of :data:`GRADING_LENGTHS` fluid
elements; the PML at ``pml_thickness / pml_layers`` if that is smaller. Each region's
tetrahedra are checked against the volume it must fill: the hull against the volume its
surface encloses (:data:`geometry.hull.VOLUME_TOLERANCE`), the fluid and the PML against
their spheres (:data:`SPHERE_VOLUME_TOLERANCE`: straight facets on a sphere of radius
``R`` cut off about ``h^2 / (4 R^2)`` of it).
"""

from __future__ import annotations

import logging
import math
import os
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import gmsh
import trimesh

from . import _validate as check
from . import names
from ._gmsh import GmshError, add_physical, gmsh_session, write_msh
from .fluid import FluidDomain
from .hull import (
    VOLUME_TOLERANCE,
    add_hull_shells,
    check_hull,
    filled_volume,
    outer_and_cavities,
    with_surface_fallback,
)
from .sizing import MeshSizing, fluid_and_pml_sizes, sizing_preset

__all__ = ["GRADING_LENGTHS", "SPHERE_VOLUME_TOLERANCE", "build_hull_fluid_mesh",
           "check_fluid_domain", "check_volume", "set_fluid_sizes"]

logger = logging.getLogger(__name__)

#: The fluid's elements grow from the hull's size to their own over this many of them.
GRADING_LENGTHS = 2.0

#: Largest relative difference between the fluid's (or the PML's) tetrahedra and the
#: volume of its spheres: a sphere of radius R faceted at size h loses about
#: h^2 / (4 R^2) of its volume (1.6 % at h = R / 4); a region gmsh did not fill is off
#: by far more.
SPHERE_VOLUME_TOLERANCE = 0.05


def _sphere_surfaces(centre: Sequence[float], radius: float) -> list[int]:
    """The eight octant patches of a sphere in gmsh's built-in kernel (not synchronised)."""
    geo = gmsh.model.geo
    c = geo.addPoint(*centre)
    axis_points = {}
    for axis in range(3):
        for sign in (1, -1):
            xyz = list(centre)
            xyz[axis] += sign * radius
            axis_points[axis, sign] = geo.addPoint(*xyz)
    arcs: dict[tuple[int, int], int] = {}

    def arc(a: int, b: int) -> int:
        if (b, a) in arcs:
            return -arcs[b, a]
        if (a, b) not in arcs:
            arcs[a, b] = geo.addCircleArc(a, c, b)
        return arcs[a, b]

    surfaces = []
    for sx in (1, -1):
        for sy in (1, -1):
            for sz in (1, -1):
                x, y, z = (axis_points[0, sx], axis_points[1, sy], axis_points[2, sz])
                loop = geo.addCurveLoop([arc(x, y), arc(y, z), arc(z, x)])
                surfaces.append(geo.addSurfaceFilling([loop], sphereCenterTag=c))
    return surfaces


def set_fluid_sizes(hull_volumes: Sequence[int], wet_surfaces: Sequence[int],
                    pml_volumes: Sequence[int], *, mesh_size: float, fluid_size: float,
                    pml_size: float, element_order: int) -> None:
    """The background size field of a hull in a fluid (module docstring): ``mesh_size`` in
    and on the hull, graded to ``fluid_size`` over :data:`GRADING_LENGTHS` fluid elements
    from ``wet_surfaces``, ``pml_size`` in the layer; sizes from points, curvature and
    boundaries off."""
    field = gmsh.model.mesh.field
    distance = field.add("Distance")
    field.setNumbers(distance, "SurfacesList", list(wet_surfaces))
    field.setNumber(distance, "Sampling", 40)
    graded = field.add("Threshold")
    field.setNumber(graded, "InField", distance)
    field.setNumber(graded, "SizeMin", min(mesh_size, fluid_size))
    field.setNumber(graded, "SizeMax", fluid_size)
    field.setNumber(graded, "DistMin", 0.0)
    field.setNumber(graded, "DistMax", GRADING_LENGTHS * fluid_size)
    constants = []
    for size, volumes in ((mesh_size, hull_volumes), (pml_size, pml_volumes)):
        constant = field.add("Constant")
        field.setNumber(constant, "VIn", size)
        field.setNumbers(constant, "VolumesList", list(volumes))
        field.setNumber(constant, "IncludeBoundary", 1)
        constants.append(constant)
    smallest = field.add("Min")
    field.setNumbers(smallest, "FieldsList", [graded, *constants])
    field.setAsBackgroundMesh(smallest)
    for option, value in (("MeshSizeExtendFromBoundary", 0), ("MeshSizeFromPoints", 0),
                          ("MeshSizeFromCurvature", 0), ("ElementOrder", element_order)):
        gmsh.option.setNumber(f"Mesh.{option}", value)


#: What to try when a surface hull's region is refused by :func:`check_volume`.
SURFACE_HINT = "try remesh_surface=False, a smaller mesh_size or another feature_angle"


def check_volume(name: str, filled: float, expected: float, tolerance: float,
                 hint: str = SURFACE_HINT) -> None:
    """Refuse a region whose tetrahedra fill ``filled`` m^3 where ``expected`` is due."""
    if abs(filled - expected) > tolerance * expected:
        raise GmshError(
            f"the tetrahedra of {name!r} fill {filled:.6g} m^3, it should hold "
            f"{expected:.6g} m^3 ({100 * (filled / expected - 1):+.2f} %, more than "
            f"{100 * tolerance:g} %): {hint}")


def check_fluid_domain(fluid: FluidDomain) -> None:
    """Refuse, by name, what is not a spherical :class:`~geometry.fluid.FluidDomain`."""
    if not isinstance(fluid, FluidDomain):
        raise ValueError(f"fluid of type {type(fluid).__name__} is not allowed: must be a "
                         "geometry.FluidDomain")
    if fluid.shape != "sphere":
        raise ValueError(f"fluid.shape={fluid.shape!r} is not allowed: a hull's fluid domain "
                         "is a sphere")


def build_hull_fluid_mesh(
    hull: trimesh.Trimesh,
    path: str | os.PathLike[str],
    *,
    mesh_size: float,
    fluid: FluidDomain,
    sizing: str | MeshSizing = "coarse",
    element_order: int = 1,
    feature_angle: float = 40.0,
    remesh_surface: bool = True,
) -> Path:
    """Mesh a checked hull, the fluid around it and a spherical PML; write ``path`` (MSH 4.1).

    Parameters
    ----------
    hull : trimesh.Trimesh
        A closed surface in metres (:func:`geometry.hull.load_hull`), possibly hollow.
    path : path-like
        The mesh file to write (atomically).
    mesh_size : float
        Element size on and in the hull, m.
    fluid : FluidDomain
        Medium, clearance (or radius) and PML thickness; ``shape="sphere"`` only.
    sizing : str or MeshSizing, optional
        Preset or sizing whose ``f_max``, ``fluid_elements_per_wavelength``, bounds and
        ``pml_layers`` size the fluid (default ``"coarse"``).
    element_order : {1, 2}, optional
        Geometric order of the elements (default 1: straight-sided).
    feature_angle : float, optional
        Degrees; edges sharper than this stay edges when the surface is remeshed.
    remesh_surface : bool, optional
        Remesh the hull's surface at ``mesh_size`` (default) or keep the file's triangles.

    Returns
    -------
    pathlib.Path
        The mesh written.

    Raises
    ------
    HullError
        For a surface that fails :func:`geometry.hull.check_hull`.
    GmshError
        If a region's tetrahedra do not fill its volume (module docstring), on the remeshed
        surface and on the file's own triangles (the second try,
        :func:`geometry.hull.with_surface_fallback`).
    """
    mesh_size = check.positive("mesh_size", mesh_size)
    angle = check.in_interval("feature_angle", feature_angle, 0.0, 180.0, closed_low=False)
    if element_order not in (1, 2):
        raise ValueError(f"element_order={element_order!r} is not allowed: must be 1 or 2")
    check_fluid_domain(fluid)
    preset = sizing_preset(sizing)
    check_hull(hull)
    outer, cavities = outer_and_cavities(hull, "surface")
    lower, upper = (tuple(float(v) for v in b) for b in hull.bounds)
    centre, radius = fluid.sphere(lower, upper)  # type: ignore[arg-type]
    thickness = fluid.pml_thickness
    h_fluid, h_pml = fluid_and_pml_sizes(fluid.material, fluid.pml_thickness, preset)

    def build(remesh: bool) -> Path:
        start = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp, gmsh_session("hull_fluid"):
            shells = add_hull_shells(outer, cavities, Path(tmp), remesh, angle)
            geo = gmsh.model.geo
            hull_loops = [geo.addSurfaceLoop(s) for s in shells]  # the outer surface first
            hull_volume = geo.addVolume(hull_loops)
            interface = _sphere_surfaces(centre, radius)
            boundary = _sphere_surfaces(centre, radius + thickness)
            interface_loop = geo.addSurfaceLoop(interface)
            fluid_volume = geo.addVolume([interface_loop, hull_loops[0]])
            pml_volume = geo.addVolume([geo.addSurfaceLoop(boundary), interface_loop])
            geo.synchronize()
            add_physical(3, [hull_volume], names.HULL)
            add_physical(3, [fluid_volume], names.FLUID)
            add_physical(3, [pml_volume], names.PML)
            add_physical(2, shells[0], names.WET_SURFACE)
            if cavities:
                add_physical(2, [s for shell in shells[1:] for s in shell], names.HULL_CAVITY)
            add_physical(2, interface, names.FLUID_PML_INTERFACE)
            add_physical(2, boundary, names.PML_OUTER)

            set_fluid_sizes([hull_volume], shells[0], [pml_volume], mesh_size=mesh_size,
                            fluid_size=h_fluid, pml_size=h_pml, element_order=element_order)
            gmsh.model.mesh.generate(3)
            gmsh.model.mesh.setOrder(element_order)

            shell_volume = 4.0 / 3.0 * math.pi * ((radius + thickness) ** 3 - radius ** 3)
            check_volume(names.HULL, filled_volume([hull_volume]), float(hull.volume),
                         VOLUME_TOLERANCE)
            check_volume(names.FLUID, filled_volume([fluid_volume]),
                         4.0 / 3.0 * math.pi * radius ** 3 - float(outer.volume),
                         SPHERE_VOLUME_TOLERANCE)
            check_volume(names.PML, filled_volume([pml_volume]), shell_volume,
                         SPHERE_VOLUME_TOLERANCE)
            out = write_msh(path)
        logger.info("hull, fluid (R = %.3g m, h = %.3g m) and PML (%.3g m) mesh %s written in "
                    "%.2f s", radius, h_fluid, thickness, out, time.perf_counter() - start)
        return out

    return with_surface_fallback(build, remesh_surface, "hull")
