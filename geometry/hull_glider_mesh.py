"""Mesh a :class:`~geometry.hull_glider.HullGlider`, in vacuo or in a fluid with a PML.

The solids of :func:`geometry.hull_glider.add_hull_glider_volumes` (one OCC fragment) are
named and sized as the built-in glider's (:mod:`geometry.glider_mesh`): the same groups,
the same element sizes from the fitted section, so that
:class:`vibroacoustic.models.glider.GliderSweep` runs a hull variant as it runs the
built-in glider. The wet surface is every surface between one structural part and the
fluid (in vacuo: a box around the structure, removed before meshing); the meshed wet
surface must enclose the hull's and the wings' volume (:data:`ENVELOPE_TOLERANCE`).
"""

from __future__ import annotations

import logging
import os
import time

import gmsh

from . import names
from ._gmsh import gmsh_session
from .fluid import FluidDomain
from .glider_mesh import (
    MeshReport,
    classify_surfaces,
    count_vertices,
    glider_element_sizes,
    mesh_glider,
)
from .hull import filled_volume, meshed_surface
from .hull_fluid import check_volume
from .hull_glider import HullGlider, add_hull_glider_volumes
from .sizing import MeshSizing, sizing_preset

__all__ = ["build_hull_glider_mesh", "ENVELOPE_TOLERANCE"]

logger = logging.getLogger(__name__)

#: Largest difference between the volume the meshed wet surface encloses and the hull's
#: with the wings': both are flat-faced, so only a mesh that lost part of the body differs.
#: (A part's own tetrahedra are not checked against its solid: straight-sided elements
#: cut the chords of the round parts, -3.0 % on the power module and +8.1 % on the frame
#: that the bore's chords enlarge, on ``coarse``; the report gives both.)
ENVELOPE_TOLERANCE = 0.01

def _wet_sides(sides: set[str]) -> bool:
    """A hull glider's wet surface: between one structural part and the fluid (or, in
    vacuo, the box outside)."""
    return len(sides & set(names.STRUCTURE_VOLUMES)) == 1 and bool(
        sides & {names.FLUID, "outside"})


def _enclosed_volume(surfaces: list[int]) -> float:
    """Volume the meshed triangles of ``surfaces`` enclose (their corners), m^3."""
    surface = meshed_surface(1.0, surfaces)
    surface.fix_normals()
    return abs(float(surface.volume))


def build_hull_glider_mesh(
    path: str | os.PathLike[str],
    glider: HullGlider,
    *,
    fluid: FluidDomain | None = None,
    sizing: str | MeshSizing = "coarse",
) -> object:
    """Mesh a :class:`HullGlider`, in vacuo or in a spherical fluid with its PML.

    The groups and the element sizes are those of
    :func:`geometry.glider_mesh.build_glider_mesh` (the sizes from
    :attr:`HullGlider.section`); the volume the meshed wet surface encloses is checked
    against the hull's and the wings' (:data:`ENVELOPE_TOLERANCE`).

    Parameters
    ----------
    path : path-like
        Output ``.msh`` (MSH 4.1, written atomically).
    glider : HullGlider
        The hull and its section.
    fluid : FluidDomain, optional
        A fluid domain and its PML around the glider: a sphere, or a box with a Cartesian
        layer (``shape="box"``, the air sweeps' upper bands).
    sizing : str or MeshSizing, optional
        A preset name or explicit sizing (default ``coarse``).

    Returns
    -------
    geometry.glider_mesh.MeshReport
        With ``extra["solid_volumes_m3"]`` and ``extra["mesh_volumes_m3"]``: each part's
        faceted solid's volume and its tetrahedra's.
    """
    if not isinstance(glider, HullGlider):
        raise ValueError(f"glider of type {type(glider).__name__} is not allowed: must be a "
                         "geometry.HullGlider")
    if fluid is not None and not isinstance(fluid, FluidDomain):
        raise ValueError(f"fluid of type {type(fluid).__name__} is not allowed: must be a "
                         "geometry.FluidDomain")
    sizing = sizing_preset(sizing)
    sizes = glider_element_sizes(glider.section, sizing, fluid=fluid)
    start = time.perf_counter()
    with gmsh_session("hull-glider"):
        vols = add_hull_glider_volumes(glider, fluid, outside=fluid is None)
        solids = {name: part.volume for name, part in glider.part_geometry().items()}
        surfaces = classify_surfaces(glider.section, vols, fluid is not None, _wet_sides,
                                     whole_wing_front=bool(glider.wing_bodies))
        outside = vols.pop("outside", [])
        if outside:
            gmsh.model.occ.remove([(3, t) for t in outside], recursive=True)
            gmsh.model.occ.synchronize()
        elements, nodes, out, straightened = mesh_glider(path, glider.section, sizing, sizes,
                                                         vols, surfaces)
        meshed = {name: filled_volume(vols[name]) for name in solids}
        envelope = glider.hull_volume + solids[names.WING]
        check_volume(names.WET_SURFACE, _enclosed_volume(surfaces[names.WET_SURFACE]),
                     envelope, ENVELOPE_TOLERANCE, "use a smaller facet_size")
    seconds = time.perf_counter() - start
    sphere = box = None
    if fluid is not None and fluid.shape == "box":
        box = fluid.box(*glider.bounding_box)
    elif fluid is not None:
        sphere = fluid.sphere(*glider.bounding_box)
    vertices = nodes if sizing.element_order == 1 else count_vertices(out)
    report = MeshReport(out, elements, nodes, vertices, seconds, sizes, sphere, box,
                        {"straightened": straightened, "solid_volumes_m3": solids,
                         "mesh_volumes_m3": meshed})
    logger.info("hull glider mesh %s: %d tetrahedra, %d nodes, %.1f s", out,
                report.total_elements, nodes, seconds)
    return report
