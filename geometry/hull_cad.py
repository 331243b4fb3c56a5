"""Hulls from CAD: STEP, IGES or BREP solids through gmsh's OpenCASCADE importer.

:func:`build_cad_hull_mesh` reads the solid(s) of a CAD file as a hull designer exports
them, converts STEP and IGES from the unit they declare to metres (through
OpenCASCADE's millimetres, :data:`MILLIMETRE_SUFFIXES`; a BREP file has no unit and is
read as metres), checks the
size, and meshes the hull alone or, with a :class:`~geometry.fluid.FluidDomain`, the hull,
the fluid sphere around it and its PML in one conforming mesh. The groups and the sizing
are those of :func:`geometry.hull_fluid.build_hull_fluid_mesh` (``hull``, ``wet_surface``,
``fluid``, ``pml``, ``fluid_pml_interface``, ``pml_outer``), and each region's tetrahedra
are checked against the volume the CAD gives it (OpenCASCADE's own mass properties).

A hull made of several solids (hull and fins, say) is one ``hull`` group; solids that
touch are fragmented into a conforming mesh. A solid with an inner void (a pressure hull
exported as one solid) keeps it, in vacuo and in a fluid (the fluid is cut by the solid's
outer shell alone); the void's surfaces are the group ``hull_cavity``, where an internal
pressure acts.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import time
from collections.abc import Sequence
from pathlib import Path

import gmsh

from . import _validate as check
from . import names
from ._gmsh import GmshError, add_physical, gmsh_session, write_msh
from .fluid import FluidDomain, add_fluid_domain
from .hull import PLAUSIBLE_EXTENT, VOLUME_TOLERANCE, HullError, filled_volume
from .hull_fluid import (
    SPHERE_VOLUME_TOLERANCE,
    check_fluid_domain,
    check_volume,
    set_fluid_sizes,
)
from .sizing import MeshSizing, fluid_and_pml_sizes, sizing_preset

__all__ = ["CAD_SUFFIXES", "MILLIMETRE_SUFFIXES", "build_cad_hull_mesh", "import_solids"]

logger = logging.getLogger(__name__)

#: What to try when a region of a CAD hull is refused: straight sides cut off curved
#: surfaces (2.7 % of a capsule of radius 95 mm at 40 mm elements).
CAD_HINT = "use a smaller mesh_size, or element_order=2 (curved elements follow the CAD)"

#: File name endings read by :func:`build_cad_hull_mesh`.
CAD_SUFFIXES = (".step", ".stp", ".iges", ".igs", ".brep")

#: Formats that declare their unit: OpenCASCADE's reader converts them to millimetres, its
#: session unit. The model is built and meshed in millimetres and the mesh's nodes are
#: scaled to metres before it is written: scaling the CAD instead approximates its curved
#: surfaces (measured: +0.9 % on a capsule's volume), and gmsh's
#: ``Geometry.OCCTargetUnit`` changes OpenCASCADE's session unit for the rest of the
#: process (a STEP file written later declares metres for millimetres).
MILLIMETRE_SUFFIXES = (".step", ".stp", ".iges", ".igs")


def _faces(volumes: Sequence[int]) -> set[int]:
    return {abs(t) for _, t in gmsh.model.getBoundary([(3, v) for v in volumes],
                                                      combined=False, oriented=False)}


def import_solids(source: str, scale: float) -> list[int]:
    """The solids of ``source`` in the current model, in its units (``scale`` metres)."""
    occ = gmsh.model.occ
    try:
        shapes = occ.importShapes(source)
    except Exception as err:  # gmsh raises a bare Exception with its own message
        raise HullError(f"{source}: cannot be read as CAD ({err})") from err
    occ.synchronize()
    solids = [t for d, t in shapes if d == 3]
    if not solids:
        surfaces = len([1 for d, _ in shapes if d == 2])
        raise HullError(f"{source}: holds no solid ({surfaces} surface(s)): export the hull "
                        "as a closed solid")
    box = gmsh.model.getBoundingBox(-1, -1)
    extent = scale * max(box[3] - box[0], box[4] - box[1], box[5] - box[2])
    lo, hi = PLAUSIBLE_EXTENT
    if not lo <= extent <= hi:
        raise HullError(f"{source}: largest extent {extent:.4g} m (after conversion to "
                        f"metres) is outside the plausible range [{lo}, {hi}] m for a "
                        "glider hull; check the unit the file declares")
    return solids


def build_cad_hull_mesh(
    source: str | os.PathLike[str],
    path: str | os.PathLike[str],
    *,
    mesh_size: float,
    fluid: FluidDomain | None = None,
    sizing: str | MeshSizing = "coarse",
    element_order: int = 1,
) -> Path:
    """Mesh the solid(s) of a CAD file, with the fluid and a spherical PML if ``fluid``.

    Parameters
    ----------
    source : path-like
        A ``.step``/``.stp``, ``.iges``/``.igs`` or ``.brep`` file.
    path : path-like
        The mesh to write (MSH 4.1, atomically).
    mesh_size : float
        Element size in the hull, m.
    fluid : FluidDomain, optional
        Medium, clearance (or radius) and PML thickness (a sphere); default: in vacuo.
    sizing : str or MeshSizing, optional
        Sizes the fluid and the PML (:func:`geometry.sizing.fluid_and_pml_sizes`).
    element_order : {1, 2}, optional
        Geometric order (2: curved elements that follow the CAD surfaces).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    HullError
        A file that cannot be read, holds no solid or has an implausible size.
    GmshError
        If a region's tetrahedra do not fill its CAD volume.
    """
    source_path = Path(source)
    if source_path.suffix.lower() not in CAD_SUFFIXES:
        raise ValueError(f"source={str(source)!r} is not allowed: must end in one of "
                         f"{list(CAD_SUFFIXES)} (STL, OBJ and PLY surfaces: "
                         "geometry.load_hull)")
    if not source_path.is_file():
        raise FileNotFoundError(2, "No such file", str(source))
    mesh_size = check.positive("mesh_size", mesh_size)
    if element_order not in (1, 2):
        raise ValueError(f"element_order={element_order!r} is not allowed: must be 1 or 2")
    if fluid is not None:
        check_fluid_domain(fluid)
    preset = sizing_preset(sizing)
    scale = 1e-3 if source_path.suffix.lower() in MILLIMETRE_SUFFIXES else 1.0
    unit = 1.0 / scale  # metres to the model's units
    start = time.perf_counter()
    occ = gmsh.model.occ
    with gmsh_session("cad_hull"):
        solids = import_solids(str(source_path), scale)
        cad_volume = scale ** 3 * sum(occ.getMass(3, v) for v in solids)  # m^3
        fluid_volumes: list[int] = []
        pml_volumes: list[int] = []
        radius = enclosed = 0.0
        if fluid is not None:
            box = gmsh.model.getBoundingBox(-1, -1)
            lower, upper = (box[0], box[1], box[2]), (box[3], box[4], box[5])
            envelope = _envelope(solids)
            enclosed = scale ** 3 * sum(occ.getMass(3, e) for e in envelope)  # voids too
            in_units = dataclasses.replace(
                fluid, clearance=fluid.clearance * unit,
                pml_thickness=fluid.pml_thickness * unit,
                radius=None if fluid.radius is None else fluid.radius * unit)
            fluid_volumes, pml_volumes, (_, radius) = add_fluid_domain(in_units, envelope,
                                                                       lower, upper)
            radius *= scale
        parts = [solids, fluid_volumes, pml_volumes]
        hull_volumes, fluid_volumes, pml_volumes = _fragment(parts)

        add_physical(3, hull_volumes, names.HULL)
        hull_faces = _faces(hull_volumes)
        cavities = sorted(_void_faces(hull_volumes))
        if cavities:
            add_physical(2, cavities, names.HULL_CAVITY)
        if fluid is None:
            wet = sorted(hull_faces - set(cavities)
                         - {t for t in hull_faces if _shared(t, hull_volumes)})
            gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size * unit)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.1 * mesh_size * unit)
            gmsh.option.setNumber("Mesh.ElementOrder", element_order)
        else:
            fluid_faces, pml_faces = _faces(fluid_volumes), _faces(pml_volumes)
            wet = sorted(hull_faces & fluid_faces)
            interface = sorted(fluid_faces & pml_faces)
            add_physical(3, fluid_volumes, names.FLUID)
            add_physical(3, pml_volumes, names.PML)
            add_physical(2, interface, names.FLUID_PML_INTERFACE)
            add_physical(2, sorted(pml_faces - fluid_faces), names.PML_OUTER)
            h_fluid, h_pml = fluid_and_pml_sizes(fluid.material, fluid.pml_thickness,
                                                 preset)
            set_fluid_sizes(hull_volumes, wet, pml_volumes, mesh_size=mesh_size * unit,
                            fluid_size=h_fluid * unit, pml_size=h_pml * unit,
                            element_order=element_order)
        add_physical(2, wet, names.WET_SURFACE)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(element_order)
        if scale != 1.0:  # the nodes to metres (the CAD stays as read)
            gmsh.model.mesh.affineTransform([scale, 0, 0, 0, 0, scale, 0, 0, 0, 0, scale, 0])

        check_volume(names.HULL, filled_volume(hull_volumes), cad_volume, VOLUME_TOLERANCE,
                     CAD_HINT)
        if fluid is not None:
            outer = radius + fluid.pml_thickness
            check_volume(names.FLUID, filled_volume(fluid_volumes),
                         4.0 / 3.0 * math.pi * radius ** 3 - enclosed,
                         SPHERE_VOLUME_TOLERANCE, CAD_HINT)
            check_volume(names.PML, filled_volume(pml_volumes),
                         4.0 / 3.0 * math.pi * (outer ** 3 - radius ** 3),
                         SPHERE_VOLUME_TOLERANCE, CAD_HINT)
        out = write_msh(path)
    logger.info("CAD hull %s (%d solid(s), %.4g m^3) meshed into %s in %.2f s", source,
                len(hull_volumes), cad_volume, out, time.perf_counter() - start)
    return out


def _fragment(parts: Sequence[Sequence[int]]) -> list[list[int]]:
    """Fragment every volume of ``parts`` (so that touching volumes share their faces) and
    return each part's new volume tags (synchronised)."""
    occ = gmsh.model.occ
    objects = [(3, v) for group in parts for v in group]
    if len(objects) > 1:  # gmsh skips a fragment of one volume
        _, pieces = occ.fragment(objects, [])
        new = [t for piece in pieces for d, t in piece if d == 3]
        if len(new) != len(objects):
            raise GmshError(f"fragmenting {len(objects)} CAD and fluid volumes gave "
                            f"{len(new)}: do the solids overlap?")
    else:
        new = [t for _, t in objects]
    occ.synchronize()
    regrouped, offset = [], 0
    for group in parts:
        regrouped.append(new[offset:offset + len(group)])
        offset += len(group)
    return regrouped


def _loops(volume: int) -> list[list[int]]:
    """The closed shells of an OCC volume as surface tags, the outer one (the largest
    bounding box) first."""
    occ = gmsh.model.occ
    _, loops = occ.getSurfaceLoops(volume)
    shells = [[int(s) for s in loop] for loop in loops]

    def size(shell: list[int]) -> float:
        boxes = [occ.getBoundingBox(2, s) for s in shell]
        lo = [min(b[i] for b in boxes) for i in range(3)]
        hi = [max(b[i + 3] for b in boxes) for i in range(3)]
        return math.prod(h - low for low, h in zip(lo, hi))

    return sorted(shells, key=size, reverse=True)


def _envelope(solids: Sequence[int]) -> list[int]:
    """New OCC volumes that fill the space the solids take up, their voids included: for a
    solid with voids (a pressure hull), the volume its outer shell alone bounds. The fluid
    is cut by these, so that it does not fill a void."""
    occ = gmsh.model.occ
    envelope = []
    for v in solids:
        shells = _loops(v)
        if len(shells) == 1:
            envelope += [t for _, t in occ.copy([(3, v)])]
        else:
            copies = [t for _, t in occ.copy([(2, s) for s in shells[0]])]
            envelope.append(occ.addVolume([occ.addSurfaceLoop(copies, sewing=True)]))
    return envelope


def _void_faces(volumes: Sequence[int]) -> set[int]:
    """Faces of the inner shells (the voids) of ``volumes``."""
    return {s for v in volumes for shell in _loops(v)[1:] for s in shell}


def _shared(face: int, volumes: Sequence[int]) -> bool:
    """Whether ``face`` lies between two of ``volumes`` (an inner interface of the hull)."""
    up, _ = gmsh.model.getAdjacencies(2, face)
    return sum(1 for v in up if v in volumes) > 1
