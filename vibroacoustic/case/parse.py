"""TOML to :class:`Case`: the schema checked strictly, key by key.

:func:`parse_case` checks a parsed TOML table against the schema (``docs/case_files.md``);
:func:`load_case` reads the file and also checks the group names against the mesh. Each
problem raises :class:`CaseError` naming its key path.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import _validate as check
from ..solve.direct import BACKENDS
from ..materials import (
    RUBBER_VISCOELASTIC,
    FluidMaterial,
    FractionalZener,
    SolidMaterial,
    medium,
    rubber_from_shore,
)
from . import read
from .checks import check_groups, mesh_groups
from .loads import load_type, parse_load
from .mesh_build import built_mesh
from .schema import (
    MEDIUM_PRESETS,
    SOLID_PRESETS,
    AbsorbingBoundarySpec,
    Case,
    CaseError,
    FluidSpec,
    MediumSpec,
    MeshBuildSpec,
    OutputSpec,
    PMLSpec,
    SolidSpec,
    SolverSpec,
)

__all__ = ["parse_case", "load_case"]


def _frequencies(table: dict[str, Any]) -> tuple[float, ...]:
    path = "frequencies"
    if "values_hz" in table:
        read.check_keys(table, path, ["values_hz"])
        values = table["values_hz"]
        if not isinstance(values, list) or not values:
            raise CaseError(f"frequencies.values_hz={values!r} is not allowed: must be a "
                            "non-empty list of numbers > 0")
        out: list[float] = []
        for i, v in enumerate(values):
            try:
                out.append(check.positive(f"frequencies.values_hz[{i}]", v))
            except ValueError as err:
                raise CaseError(str(err)) from None
        return tuple(out)
    read.check_keys(table, path, ["start_hz", "stop_hz", "count", "spacing", "values_hz"])
    if "start_hz" not in table:
        raise CaseError("frequencies: give values_hz = [...] or start_hz, stop_hz and count")
    start = read.number(table, "start_hz", path)
    stop = read.number(table, "stop_hz", path)
    count = read.integer(table, "count", path, maximum=check.MAX_FREQUENCIES)
    spacing = read.string(table, "spacing", path, ("linear", "log"), default="linear")
    if stop < start or (stop == start and count > 1):
        raise CaseError(f"frequencies.stop_hz={stop!r} is not allowed: must exceed "
                        f"frequencies.start_hz={start!r}")
    grid = (np.geomspace(start, stop, count) if spacing == "log"
            else np.linspace(start, stop, count))
    return tuple(float(f) for f in grid)


#: The keys of an inline ``viscoelastic = {...}`` table: the fields of FractionalZener.
_VISCOELASTIC_KEYS = ("high_frequency_ratio", "relaxation_time_s", "order")


def _viscoelastic(table: dict[str, Any], path: str, base: FractionalZener | None
                  ) -> FractionalZener | None:
    """``viscoelastic``: ``"default"`` (:data:`RUBBER_VISCOELASTIC`), ``"none"``, or an
    inline table of the three fractional Zener parameters; absent: ``base`` (a preset's)."""
    full = read.join(path, "viscoelastic")
    value = table.get("viscoelastic", None)
    if "viscoelastic" not in table:
        return base
    if isinstance(value, str):
        choice = read.string(table, "viscoelastic", path, ("default", "none"))
        return RUBBER_VISCOELASTIC if choice == "default" else None
    if not isinstance(value, dict):
        raise CaseError(f"{full}={value!r} is not allowed: must be \"default\", \"none\" or a "
                        f"table {{{', '.join(k + ' = ...' for k in _VISCOELASTIC_KEYS)}}}")
    read.check_keys(value, full, _VISCOELASTIC_KEYS)
    b, tau, alpha = (read.number(value, key, full, "real") for key in _VISCOELASTIC_KEYS)
    try:
        return FractionalZener(b, tau, alpha)
    except ValueError as err:
        raise CaseError(f"{full}.{err}") from None


def _solid(volume: str, table: Any) -> SolidSpec:
    path = f"materials.{volume}"
    if not isinstance(table, dict):
        raise CaseError(f"{path}={table!r} is not allowed: must be a table [{path}]")
    read.check_keys(table, path, ["preset", "shore_a", "density", "youngs_modulus",
                                  "poisson_ratio", "loss_factor", "viscoelastic", "mixed",
                                  "name"])
    mixed = table.get("mixed", False)
    if not isinstance(mixed, bool):
        raise CaseError(f"{path}.mixed={mixed!r} is not allowed: must be true or false")
    name = read.string(table, "name", path, default=volume)
    loss = read.number(table, "loss_factor", path, "non_negative", default=None)
    base_model: FractionalZener | None = None
    if "preset" in table and "shore_a" in table:
        raise CaseError(f"{path}: give preset or shore_a, not both")
    if "preset" in table:
        base = SOLID_PRESETS[read.string(table, "preset", path, sorted(SOLID_PRESETS))]
        base_model = base.viscoelastic
        material = SolidMaterial(
            name if "name" in table else base.name,
            read.number(table, "density", path, default=base.density),
            read.number(table, "youngs_modulus", path, default=base.youngs_modulus),
            read.number(table, "poisson_ratio", path, "poisson", default=base.poisson_ratio),
            base.loss_factor if loss is None else loss)
    elif "shore_a" in table:
        if "youngs_modulus" in table:
            raise CaseError(f"{path}.youngs_modulus: not allowed with shore_a (Eq. 17 gives E)")
        hardness = read.number(table, "shore_a", path)
        try:
            rubber = rubber_from_shore(
                hardness, poisson_ratio=read.number(table, "poisson_ratio", path, "poisson",
                                                    default=0.49),
                density=read.number(table, "density", path, default=1100.0),
                loss_factor=0.0 if loss is None else loss)
        except ValueError as err:
            raise CaseError(f"{path}.shore_a: {err}") from None
        lin = rubber.linearised()
        material = SolidMaterial(name if "name" in table else lin.name, lin.density,
                                 lin.youngs_modulus, lin.poisson_ratio, lin.loss_factor)
    else:
        missing = [k for k in ("density", "youngs_modulus", "poisson_ratio") if k not in table]
        if missing:
            raise CaseError(f"{path}: give preset = {sorted(SOLID_PRESETS)}, shore_a, or all of "
                            f"density, youngs_modulus, poisson_ratio (missing {missing})")
        material = SolidMaterial(name, read.number(table, "density", path),
                                 read.number(table, "youngs_modulus", path),
                                 read.number(table, "poisson_ratio", path, "poisson"),
                                 0.0 if loss is None else loss)
    material = material.with_damping(viscoelastic=_viscoelastic(table, path, base_model))
    return SolidSpec(volume, material, mixed)


def _medium(table: dict[str, Any]) -> MediumSpec:
    path = "medium"
    kind = read.string(table, "kind", path, sorted(MEDIUM_PRESETS))
    if kind == "vacuum":
        read.check_keys(table, path, ["kind"])
        return MediumSpec(kind, None)
    read.check_keys(table, path, ["kind", "density", "sound_speed", "name"])
    base = None if kind == "custom" else medium(kind)
    if base is None:
        missing = [k for k in ("density", "sound_speed") if k not in table]
        if missing:
            raise CaseError(f"medium: kind = 'custom' needs density and sound_speed "
                            f"(missing {missing})")
    default_name = "fluid" if base is None else base.name
    fluid = FluidMaterial(
        read.string(table, "name", path, default=default_name),
        read.number(table, "density", path, default=None if base is None else base.density),
        read.number(table, "sound_speed", path,
                    default=None if base is None else base.sound_speed))
    return MediumSpec(kind, fluid)


def _fluid_sections(data: Mapping[str, Any], medium_spec: MediumSpec, has_structure: bool
                    ) -> tuple[FluidSpec | None, PMLSpec | None, AbsorbingBoundarySpec | None]:
    """``[fluid]``, ``[pml]`` and ``[absorbing_boundary]``."""
    fluid = pml = abc = None
    fluid_table = read.section(data, "fluid", "")
    for name in ("fluid", "pml", "absorbing_boundary"):
        if medium_spec.fluid is None and name in data:
            raise CaseError(f"{name}: not allowed with medium.kind = 'vacuum' (in vacuo there "
                            "is no fluid); remove it or choose a fluid medium")
    if medium_spec.fluid is None:
        return fluid, pml, abc
    if fluid_table is None:
        raise CaseError(f"fluid: required section [fluid] is missing (medium.kind = "
                        f"{medium_spec.kind!r} needs the fluid volume groups)")
    read.check_keys(fluid_table, "fluid", ["volumes", "wet_surface", "centre"])
    wet = read.string(fluid_table, "wet_surface", "fluid", default=None)
    if has_structure and wet is None:
        raise CaseError("fluid.wet_surface: required key is missing (a structure in a fluid "
                        "needs the surface group between them, normals from structure "
                        "into fluid)")
    if wet is not None and not has_structure:
        raise CaseError(f"fluid.wet_surface={wet!r} is not allowed without [materials]: "
                        "there is no structure to couple (use loads.<surface>."
                        "normal_velocity_ms for a prescribed wall motion)")
    fluid = FluidSpec(read.group_names(fluid_table, "volumes", "fluid"), wet,
                      read.vector(fluid_table, "centre", "fluid", default=(0.0, 0.0, 0.0)))
    pml_table = read.section(data, "pml", "")
    if pml_table is not None:
        p = "pml"
        shape = read.string(pml_table, "shape", p, ("sphere", "box"), default="sphere")
        only = {"sphere": ("inner_radius", "sublayers"),
                "box": ("lower", "upper", "lowest_frequency_hz")}
        read.check_keys(pml_table, p, ["volumes", "thickness", "outer_surface", "absorption",
                                       "power", "frequency_shift", "shape", *only[shape]])
        box = shape == "box"
        pml = PMLSpec(
            read.group_names(pml_table, "volumes", p),
            None if box else read.number(pml_table, "inner_radius", p, default=None),
            read.number(pml_table, "thickness", p, default=None),
            read.string(pml_table, "outer_surface", p, default=None),
            read.number(pml_table, "absorption", p, default=4.0),
            read.number(pml_table, "power", p, "non_negative", default=2.0),
            None if box else read.integer(pml_table, "sublayers", p, default=None),
            read.number(pml_table, "frequency_shift", p, "non_negative",
                        default=0.0 if box else None),
            shape,
            read.vector(pml_table, "lower", p, default=None) if box else None,
            read.vector(pml_table, "upper", p, default=None) if box else None,
            read.number(pml_table, "lowest_frequency_hz", p, default=None) if box else None)
    abc_table = read.section(data, "absorbing_boundary", "")
    if abc_table is not None:
        p = "absorbing_boundary"
        read.check_keys(abc_table, p, ["surface", "order", "radius"])
        order = read.integer(abc_table, "order", p, (0, 1, 2), minimum=0, default=2)
        if order == 0 and "radius" in abc_table:
            raise CaseError(f"{p}.radius: not allowed with {p}.order = 0: the plane-wave "
                            "condition d_n p = -ik p has no radius (orders 1 and 2, "
                            "Bayliss-Turkel on a sphere, have)")
        abc = AbsorbingBoundarySpec(read.string(abc_table, "surface", p), order,
                                    read.number(abc_table, "radius", p, default=None))
    return fluid, pml, abc


def _outputs(data: Mapping[str, Any], has_structure: bool, fluid: FluidSpec | None
             ) -> OutputSpec:
    out_table = read.section(data, "outputs", "") or {}
    read.check_keys(out_table, "outputs", ["responses", "points", "control_surface",
                                           "control_inside", "pressure_reference_pa"])
    responses = read.group_names(out_table, "responses", "outputs", default=())
    if responses and not has_structure:
        raise CaseError("outputs.responses: response surfaces need a structure ([materials])")
    points_table = read.section(out_table, "points", "outputs") or {}
    points = {label: read.vector(points_table, label, "outputs.points")
              for label in points_table}
    control = read.string(out_table, "control_surface", "outputs", default=None)
    inside = read.group_names(out_table, "control_inside", "outputs", default=())
    if (points or control) and fluid is None:
        raise CaseError("outputs: points and control_surface need a fluid")
    if control is not None and not inside:
        raise CaseError("outputs.control_inside: required with outputs.control_surface (the "
                        "volume groups inside it, so its normals point away from the sources)")
    for label in points:
        if any(c in label for c in ',"\n'):
            raise CaseError(f"outputs.points.{label}: a label without , \" or newline")
    return OutputSpec(responses, points, control, inside,
                      read.number(out_table, "pressure_reference_pa", "outputs", default=None))


def parse_case(data: Mapping[str, Any], *, base_dir: str | Path = ".",
               source: Path | None = None) -> Case:
    """Check a case already parsed from TOML (a dict) against the schema.

    Paths in it are relative to ``base_dir``. Group names are not checked against the mesh
    here (:func:`load_case` does that).

    Raises
    ------
    CaseError
        Naming the key path of the first problem.
    """
    read.check_keys(data, "", ["case", "mesh", "frequencies", "medium", "materials", "fluid",
                               "pml", "absorbing_boundary", "loads", "constraints", "outputs",
                               "solver"])
    head = read.section(data, "case", "") or {}
    read.check_keys(head, "case", ["name", "description"])
    default_name = source.stem if source is not None else "case"
    name = read.string(head, "name", "case", default=default_name)
    if any(c in name for c in '/\\,"\n'):
        raise CaseError(f"case.name={name!r} is not allowed: no / \\ , \" or newline")
    description = head.get("description", "")
    if not isinstance(description, str):
        raise CaseError(f"case.description={description!r} is not allowed: must be a string")

    mesh = read.required_section(data, "mesh", "")
    read.check_keys(mesh, "mesh", ["file", "build"])
    mesh_file = Path(base_dir) / read.string(mesh, "file", "mesh")

    freqs = _frequencies(read.required_section(data, "frequencies", ""))
    medium_spec = _medium(read.required_section(data, "medium", ""))
    build_table = read.section(mesh, "build", "mesh")
    mesh_build = None if build_table is None else _mesh_build(build_table, base_dir,
                                                              medium_spec)

    materials = tuple(_solid(vol, tab) for vol, tab in
                      (read.section(data, "materials", "") or {}).items())
    has_structure = bool(materials)
    fluid, pml, abc = _fluid_sections(data, medium_spec, has_structure)

    loads = [parse_load(name, tab, has_structure, fluid)
             for name, tab in (read.section(data, "loads", "") or {}).items()]
    if not loads:
        raise CaseError("loads: at least one load is required, e.g. [loads.drive] "
                        "force_n = [0.0, 0.0, 1.0]")
    solids = [m.volume for m in materials]
    for ld in loads:
        entry = load_type(ld)
        if entry.group == "volume" and ld.name not in solids:
            raise CaseError(f"loads.{ld.name}.{entry.key}: a {entry.label} acts on a volume "
                            f"group of the structure; {ld.name!r} has no [materials."
                            f"{ld.name}] (the structure's volumes are {solids})")

    constraints = read.section(data, "constraints", "") or {}
    read.check_keys(constraints, "constraints", ["fixed"])
    fixed = read.group_names(constraints, "fixed", "constraints", default=())
    if fixed and not has_structure:
        raise CaseError("constraints.fixed: fixed surfaces need a structure ([materials])")

    outputs = _outputs(data, has_structure, fluid)

    solver_table = read.section(data, "solver", "") or {}
    read.check_keys(solver_table, "solver", ["backend", "min_elements_per_wavelength"])
    solver = SolverSpec(read.string(solver_table, "backend", "solver",
                                    ("auto",) + BACKENDS, default="auto"),
                        read.number(solver_table, "min_elements_per_wavelength", "solver",
                                    default=3.0))

    if not materials and fluid is None:
        raise CaseError("materials: a case needs a structure ([materials.<volume>]) or a fluid")
    _check_roles(materials, fluid, pml)
    return Case(name, mesh_file, freqs, medium_spec, materials, fluid, pml, abc, tuple(loads),
                fixed, outputs, solver, description, source, dict(data), mesh_build)


def _mesh_build(table: Mapping[str, Any], base_dir: str | Path,
                medium: MediumSpec) -> MeshBuildSpec:
    """``[mesh.build]``: the hull file and how to mesh it (:mod:`.mesh_build`)."""
    from geometry.hull import UNITS
    from geometry.hull_cad import CAD_SUFFIXES
    from geometry.sizing import PRESETS

    from .mesh_build import SURFACE_SUFFIXES

    path = "mesh.build"
    read.check_keys(table, path, ["hull", "mesh_size", "units", "clearance", "pml_thickness",
                                  "radius", "sizing", "element_order", "remesh_surface",
                                  "section"])
    hull = Path(base_dir) / read.string(table, "hull", path)
    suffix = hull.suffix.lower()
    if suffix not in SURFACE_SUFFIXES + CAD_SUFFIXES:
        raise CaseError(f"mesh.build.hull={str(hull)!r} is not allowed: must end in one of "
                        f"{list(SURFACE_SUFFIXES + CAD_SUFFIXES)}")
    if "units" in table and suffix in CAD_SUFFIXES:
        raise CaseError(f"mesh.build.units is not allowed with a {suffix} file: CAD files "
                        "declare their unit (BREP files are read in metres)")
    section = table.get("section", False)
    if not isinstance(section, bool):
        raise CaseError(f"mesh.build.section={section!r} is not allowed: must be true or false")
    if section:  # the glider's mesh: its sizing preset sizes every part
        for key in ("element_order", "remesh_surface"):
            if key in table:
                raise CaseError(f"mesh.build.{key} is not allowed with section = true: the "
                                "glider's parts are sized by mesh.build.sizing")
    if medium.fluid is None:
        for key in ("clearance", "pml_thickness", "radius") + (() if section else ("sizing",)):
            if key in table:
                raise CaseError(f"mesh.build.{key} is not allowed with medium.kind='vacuum': "
                                "there is no fluid to build")
    remesh = table.get("remesh_surface", True)
    if not isinstance(remesh, bool):
        raise CaseError(f"mesh.build.remesh_surface={remesh!r} is not allowed: must be true or "
                        "false")
    if "remesh_surface" in table and suffix in CAD_SUFFIXES:
        raise CaseError("mesh.build.remesh_surface is not allowed with a CAD file: its "
                        "surfaces are meshed from the CAD")
    defaults = MeshBuildSpec(hull, 1.0)
    return MeshBuildSpec(
        hull=hull,
        mesh_size=read.number(table, "mesh_size", path),
        units=read.string(table, "units", path, tuple(UNITS), default=defaults.units),
        clearance=read.number(table, "clearance", path, default=defaults.clearance),
        pml_thickness=read.number(table, "pml_thickness", path,
                                  default=defaults.pml_thickness),
        radius=read.number(table, "radius", path, default=None),
        sizing=read.string(table, "sizing", path, tuple(PRESETS), default=defaults.sizing),
        element_order=read.integer(table, "element_order", path, (1, 2),
                                   default=defaults.element_order),
        remesh_surface=remesh,
        section=section)


def _check_roles(materials: Sequence[SolidSpec], fluid: FluidSpec | None,
                 pml: PMLSpec | None) -> None:
    owner: dict[str, str] = {}
    entries = [(m.volume, f"materials.{m.volume}") for m in materials]
    if fluid is not None:
        entries += [(v, "fluid.volumes") for v in fluid.volumes]
    if pml is not None:
        entries += [(v, "pml.volumes") for v in pml.volumes]
    for volume, key in entries:
        if volume in owner:
            raise CaseError(f"{key}: volume group {volume!r} is also in {owner[volume]}; each "
                            "volume has one role")
        owner[volume] = key


def load_case(path: str | Path, *, check_mesh: bool = True) -> Case:
    """Read a TOML case file and check it: schema, numbers and (``check_mesh``) the group
    names against the mesh file.

    Raises
    ------
    CaseError
        Naming the key path (``materials.wing.density``, ``pml.thickness``, ...).
    """
    path = Path(path)
    if not path.is_file():
        raise CaseError(f"case file {str(path)!r} does not exist")
    try:
        with open(path, "rb") as handle:
            data = tomllib.load(handle)
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"{path}: not valid TOML ({err})") from None
    except UnicodeDecodeError as err:
        raise CaseError(f"{path}: not UTF-8 text (byte {err.start}: {err.reason}); TOML "
                        "files are UTF-8") from None
    case = parse_case(data, base_dir=path.parent, source=path.resolve())
    if check_mesh:
        case = built_mesh(case)  # [mesh.build]: meshed now, unless its record is current
        check_groups(case, mesh_groups(case.mesh_file))
    return case
