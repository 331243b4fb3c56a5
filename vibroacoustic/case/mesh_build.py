"""``[mesh.build]``: a case that meshes its own hull, with the fluid and PML of its medium.

Instead of a volume mesh made beforehand, a case may name a hull file, a closed surface
(STL, OBJ, PLY, through :func:`geometry.load_hull`) or a CAD solid (STEP, IGES, BREP,
through :func:`geometry.build_cad_hull_mesh`), and the element size; the mesh
``mesh.file`` is then written by :func:`geometry.build_hull_mesh` in vacuo, or with the
fluid sphere and PML around the hull in a fluid (:func:`geometry.build_hull_fluid_mesh`).
Its groups are ``hull``, ``wet_surface`` and, in a fluid, ``fluid``, ``pml``,
``fluid_pml_interface`` and ``pml_outer`` (a hollow surface hull also ``hull_cavity``).
With ``section = true`` the glider's section is placed in the hull
(:class:`geometry.hull_glider.HullGlider`, ``mesh_size`` its facet size) and the mesh is the
glider's (:func:`geometry.hull_glider_mesh.build_hull_glider_mesh`, ``sizing`` its preset): the
groups of :mod:`geometry.names`, ``power_module`` to ``wing``, ``drive`` and ``wing_front``.

The mesh is rebuilt only when its inputs change: ``<mesh.file>.build.json`` records a
fingerprint of the hull file's bytes and of every build option, and the sphere's centre
and radius, which become the case's ``fluid.centre`` when the case gives none.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
from pathlib import Path
from typing import Any

from .schema import Case, CaseError, MeshBuildSpec

__all__ = ["SURFACE_SUFFIXES", "built_mesh", "record_path"]

logger = logging.getLogger(__name__)

#: Hull files read as surfaces (the others are CAD solids, ``geometry.hull_cad``).
SURFACE_SUFFIXES = (".stl", ".obj", ".ply")


def record_path(mesh_file: Path) -> Path:
    """The build record next to the mesh: ``<mesh.file>.build.json``."""
    return mesh_file.with_name(mesh_file.name + ".build.json")


def _fingerprint(case: Case, spec: MeshBuildSpec) -> str:
    digest = hashlib.sha256(spec.hull.read_bytes())
    fluid = case.medium.fluid
    options = {**{k: str(v) for k, v in dataclasses.asdict(spec).items() if k != "hull"},
               "fluid": None if fluid is None else [fluid.density, fluid.sound_speed]}
    digest.update(json.dumps(options, sort_keys=True).encode())
    return digest.hexdigest()


def _build(case: Case, spec: MeshBuildSpec) -> dict[str, Any]:
    """Write ``case.mesh_file``; returns its sphere (centre, radius), ``None`` in vacuo."""
    from geometry import FluidDomain
    from geometry._gmsh import GmshError
    from geometry.hull import build_hull_mesh, load_hull
    from geometry.hull_cad import build_cad_hull_mesh
    from geometry.hull_fluid import build_hull_fluid_mesh

    fluid = case.medium.fluid
    domain = None if fluid is None else FluidDomain(
        fluid, clearance=spec.clearance, pml_thickness=spec.pml_thickness, radius=spec.radius)
    options: dict[str, Any] = {"mesh_size": spec.mesh_size,
                               "element_order": spec.element_order}
    if domain is not None:
        options.update(fluid=domain, sizing=spec.sizing)
    try:
        if spec.section:
            from geometry.hull_glider import HullGlider
            from geometry.hull_glider_mesh import build_hull_glider_mesh

            glider = HullGlider(str(spec.hull), units=spec.units, facet_size=spec.mesh_size)
            build_hull_glider_mesh(case.mesh_file, glider, fluid=domain, sizing=spec.sizing)
        elif spec.hull.suffix.lower() not in SURFACE_SUFFIXES:
            build_cad_hull_mesh(spec.hull, case.mesh_file, **options)
        else:
            surface = load_hull(spec.hull, units=spec.units)
            options["remesh_surface"] = spec.remesh_surface
            if domain is None:
                build_hull_mesh(surface, case.mesh_file, **options)
            else:
                build_hull_fluid_mesh(surface, case.mesh_file, **options)
    except (ValueError, GmshError, OSError) as err:
        raise CaseError(f"mesh.build.hull={str(spec.hull)!r}: {err}") from None
    return {"sphere": None if domain is None else _sphere(case.mesh_file)}


def _sphere(mesh_file: Path) -> dict[str, Any]:
    """Centre and radius of the mesh's fluid/PML interface, m: the sphere through its nodes
    (least squares of ``|x|^2 = 2 x.c + R^2 - |c|^2``, exact for nodes on a sphere)."""
    import numpy as np
    from geometry import names

    from ..mesh import load_mesh

    mesh = load_mesh(mesh_file)
    nodes = mesh.p[:, np.unique(mesh.facets[:, mesh.boundaries[names.FLUID_PML_INTERFACE]])]
    system = np.column_stack([2.0 * nodes.T, np.ones(nodes.shape[1])])
    solution = np.linalg.lstsq(system, np.sum(nodes ** 2, axis=0), rcond=None)[0]
    centre = solution[:3]
    radius = float(np.sqrt(solution[3] + centre @ centre))
    return {"centre": centre.tolist(), "radius": radius}


def built_mesh(case: Case) -> Case:
    """Build ``case.mesh_file`` from ``[mesh.build]`` unless its record says it is current;
    return the case with ``fluid.centre`` set to the sphere's centre if it gave none."""
    spec = case.mesh_build
    if spec is None:
        return case
    if not spec.hull.is_file():
        raise CaseError(f"mesh.build.hull: {str(spec.hull)!r} does not exist")
    fingerprint = _fingerprint(case, spec)
    record_file = record_path(case.mesh_file)
    record: dict[str, Any] | None = None
    if case.mesh_file.is_file() and record_file.is_file():
        try:
            record = json.loads(record_file.read_text())
        except (OSError, ValueError):
            record = None
        if record is not None and record.get("fingerprint") != fingerprint:
            record = None
    if record is None:
        case.mesh_file.parent.mkdir(parents=True, exist_ok=True)
        record = {"fingerprint": fingerprint, "hull": str(spec.hull), **_build(case, spec)}
        temporary = record_file.with_name(record_file.name + ".tmp")
        temporary.write_text(json.dumps(record, indent=2) + "\n")
        os.replace(temporary, record_file)
        logger.info("%s: built %s from %s", case.name, case.mesh_file, spec.hull)
    sphere = record.get("sphere")
    given = "centre" in (case.raw.get("fluid") or {})
    if sphere is not None and case.fluid is not None and not given:
        x, y, z = (float(c) for c in sphere["centre"])
        centre = (x, y, z)
        case = dataclasses.replace(case, fluid=dataclasses.replace(case.fluid, centre=centre))
    return case
