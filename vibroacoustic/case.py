"""Case files: solve a user's own gmsh mesh without writing code.

A case file (TOML, schema in ``docs/case_files.md``) names a mesh, maps its volume groups
to solid materials, fluid and PML and its surface groups to roles (loads, fixed supports,
wet surface, absorbing boundary, response surfaces), and gives the medium and the
frequencies. :func:`load_case` reads and checks it strictly (unknown keys, missing
sections, bad numbers and group names that are not in the mesh raise :class:`CaseError`
naming the key path, e.g. ``materials.wing.density``); :func:`solve_case` assembles the
affine system once, factorises ``A(omega)`` at each frequency and writes

``DIR/results.csv``
    ``freq_hz``, then ``sound_power_w`` and ``lw_db`` (with a fluid),
    ``<surface>_accel_ms2`` and ``<surface>_accel_db`` for each response surface (the
    area average of ``|a| = omega^2 |u|``, level re 1e-6 m/s^2),
    ``control_surface_power_w`` and ``<point>_pressure_pa`` / ``<point>_spl_db`` when asked;
``DIR/metadata.json``
    the case, mesh sizes, DOF counts, solver metadata, versions and wall time.

Three kinds of case are solved: a structure in vacuo (the paper's "in air"), a structure
coupled to a fluid through the wet surface (Eq. 21), and a fluid alone driven by a
prescribed normal velocity (e.g. a pulsating sphere).
"""

from __future__ import annotations

import dataclasses
import difflib
import logging
import math
import time
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _validate as check
from .materials import ALUMINIUM, AIR, RUBBER, WATER, FluidMaterial, SolidMaterial, rubber_from_shore

__all__ = [
    "CaseError",
    "Case",
    "SolidSpec",
    "MediumSpec",
    "FluidSpec",
    "PMLSpec",
    "AbsorbingBoundarySpec",
    "LoadSpec",
    "OutputSpec",
    "SolverSpec",
    "CaseResult",
    "load_case",
    "parse_case",
    "solve_case",
    "SOLID_PRESETS",
    "MEDIUM_PRESETS",
]

logger = logging.getLogger(__name__)

#: Solid presets a material can start from (``preset = "..."``).
SOLID_PRESETS: dict[str, SolidMaterial] = {"aluminium": ALUMINIUM, "rubber": RUBBER}
#: Media by ``medium.kind`` (``"vacuum"``: no fluid; ``"custom"``: density and sound speed).
MEDIUM_PRESETS: dict[str, FluidMaterial | None] = {"vacuum": None, "water": WATER, "air": AIR,
                                                   "custom": None}
_LOAD_KINDS = {"force_n": "force", "pressure_pa": "pressure",
               "normal_velocity_ms": "normal_velocity"}
_REQUIRED = object()


class CaseError(ValueError):
    """A case file that breaks the schema or does not fit its mesh; the message names the
    key path (e.g. ``pml.thickness``) and the value."""


# --- the schema as data ------------------------------------------------------------

@dataclass(frozen=True)
class SolidSpec:
    """``materials.<volume>``: the solid material of one volume group."""

    volume: str
    material: SolidMaterial
    mixed: bool = False


@dataclass(frozen=True)
class MediumSpec:
    """``medium``: ``kind`` and, unless in vacuo, the fluid."""

    kind: str
    fluid: FluidMaterial | None


@dataclass(frozen=True)
class FluidSpec:
    """``fluid``: the fluid volume groups, the wet surface and the centre of the PML /
    absorbing spheres."""

    volumes: tuple[str, ...]
    wet_surface: str | None = None
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class PMLSpec:
    """``pml``: a spherical PML about ``fluid.centre``; radius and thickness default to
    what the mesh's PML volumes span."""

    volumes: tuple[str, ...]
    inner_radius: float | None = None
    thickness: float | None = None
    outer_surface: str | None = None
    absorption: float = 4.0
    power: float = 2.0
    sublayers: int = 4
    frequency_shift: float | None = None


@dataclass(frozen=True)
class AbsorbingBoundarySpec:
    """``absorbing_boundary``: a Bayliss-Turkel condition on a sphere about
    ``fluid.centre``."""

    surface: str
    order: int = 2
    radius: float | None = None


@dataclass(frozen=True)
class LoadSpec:
    """``loads.<surface>``: a total force (N, spread as uniform traction), a pressure
    (Pa, pushing into the structure) or a normal velocity (m/s, into the fluid)."""

    surface: str
    kind: str
    value: float | tuple[float, float, float]


@dataclass(frozen=True)
class OutputSpec:
    """``outputs``: response surfaces, field points and a control surface."""

    responses: tuple[str, ...] = ()
    points: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    control_surface: str | None = None
    control_inside: tuple[str, ...] = ()
    pressure_reference_pa: float | None = None


@dataclass(frozen=True)
class SolverSpec:
    """``solver``: back-end and the resolution below which a warning is given."""

    backend: str = "auto"
    min_elements_per_wavelength: float = 3.0


@dataclass(frozen=True)
class Case:
    """A checked case file. Build with :func:`load_case`; change with
    :func:`dataclasses.replace` (e.g. fewer frequencies)."""

    name: str
    mesh_file: Path
    frequencies_hz: tuple[float, ...]
    medium: MediumSpec
    materials: tuple[SolidSpec, ...] = ()
    fluid: FluidSpec | None = None
    pml: PMLSpec | None = None
    absorbing_boundary: AbsorbingBoundarySpec | None = None
    loads: tuple[LoadSpec, ...] = ()
    fixed: tuple[str, ...] = ()
    outputs: OutputSpec = field(default_factory=OutputSpec)
    solver: SolverSpec = field(default_factory=SolverSpec)
    description: str = ""
    source: Path | None = None
    raw: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class CaseResult:
    """What :func:`solve_case` returns: the CSV columns, the metadata and the files."""

    name: str
    freq_hz: np.ndarray
    columns: Mapping[str, np.ndarray]
    metadata: dict[str, Any]
    paths: tuple[Path, ...] = ()

    def __getitem__(self, column: str) -> np.ndarray:
        if column not in self.columns:
            raise KeyError(f"column {column!r} is not in the result: it has {list(self.columns)}")
        return self.columns[column]


# --- strict reading -----------------------------------------------------------------

def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _check_keys(table: Mapping[str, Any], path: str, allowed: Sequence[str]) -> None:
    for key in table:
        if key not in allowed:
            near = difflib.get_close_matches(key, allowed, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            where = f"[{path}]" if path else "the top level"
            raise CaseError(f"{_join(path, key)}: unknown key{hint}; allowed in {where}: "
                            f"{sorted(allowed)}")


def _table(parent: Mapping[str, Any], key: str, path: str, required: bool = False
           ) -> dict[str, Any] | None:
    full = _join(path, key)
    if key not in parent:
        if required:
            raise CaseError(f"{full}: required section [{full}] is missing")
        return None
    value = parent[key]
    if not isinstance(value, dict):
        raise CaseError(f"{full}={value!r} is not allowed: must be a table [{full}]")
    return value


def _lookup(table: Mapping[str, Any], key: str, path: str, default: Any
            ) -> tuple[str, Any, bool]:
    """``(key path, value, found)``; a missing key without a default is an error."""
    full = _join(path, key)
    if key not in table:
        if default is _REQUIRED:
            raise CaseError(f"{full}: required key is missing")
        return full, default, False
    return full, table[key], True


def _number(table: Mapping[str, Any], key: str, path: str, rule: str = "positive",
            default: Any = _REQUIRED) -> Any:
    full, value, found = _lookup(table, key, path, default)
    if not found:
        return value
    try:
        if rule == "positive":
            return check.positive(full, value)
        if rule == "non_negative":
            return check.non_negative(full, value)
        if rule == "poisson":
            return check.in_interval(full, value, -1.0, 0.5, closed_low=False, closed_high=False)
        return check.real_number(full, value)
    except ValueError as err:
        raise CaseError(str(err)) from None


def _integer(table: Mapping[str, Any], key: str, path: str, allowed: Sequence[int] | None = None,
             minimum: int = 1, default: Any = _REQUIRED) -> Any:
    full, value, found = _lookup(table, key, path, default)
    if not found:
        return value
    if isinstance(value, bool) or not isinstance(value, int):
        raise CaseError(f"{full}={value!r} is not allowed: must be an integer")
    if allowed is not None and value not in allowed:
        raise CaseError(f"{full}={value!r} is not allowed: must be one of {list(allowed)}")
    if value < minimum:
        raise CaseError(f"{full}={value!r} is not allowed: must be an integer >= {minimum}")
    return value


def _string(table: Mapping[str, Any], key: str, path: str, allowed: Sequence[str] | None = None,
            default: Any = _REQUIRED) -> Any:
    full, value, found = _lookup(table, key, path, default)
    if not found:
        return value
    if not isinstance(value, str) or not value:
        raise CaseError(f"{full}={value!r} is not allowed: must be a non-empty string")
    if allowed is not None and value not in allowed:
        raise CaseError(f"{full}={value!r} is not allowed: must be one of {list(allowed)}")
    return value


def _names(table: Mapping[str, Any], key: str, path: str, default: Any = _REQUIRED
           ) -> tuple[str, ...]:
    full, value, found = _lookup(table, key, path, default)
    if not found:
        return value
    if isinstance(value, str):
        value = [value]
    if (not isinstance(value, list) or not value
            or not all(isinstance(v, str) and v for v in value)):
        raise CaseError(f"{full}={value!r} is not allowed: must be a group name or a non-empty "
                        "list of group names")
    if len(set(value)) != len(value):
        raise CaseError(f"{full}={value!r} is not allowed: a name is repeated")
    return tuple(value)


def _vector(table: Mapping[str, Any], key: str, path: str, default: Any = _REQUIRED
            ) -> tuple[float, float, float]:
    full, value, found = _lookup(table, key, path, default)
    if not found:
        return value
    if not isinstance(value, list) or len(value) != 3:
        raise CaseError(f"{full}={value!r} is not allowed: must be a list of 3 numbers")
    out = []
    for i, v in enumerate(value):
        try:
            out.append(check.real_number(f"{full}[{i}]", v))
        except ValueError as err:
            raise CaseError(str(err)) from None
    return (out[0], out[1], out[2])


def _frequencies(table: dict[str, Any]) -> tuple[float, ...]:
    path = "frequencies"
    if "values_hz" in table:
        _check_keys(table, path, ["values_hz"])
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
    _check_keys(table, path, ["start_hz", "stop_hz", "count", "spacing", "values_hz"])
    if "start_hz" not in table:
        raise CaseError("frequencies: give values_hz = [...] or start_hz, stop_hz and count")
    start = _number(table, "start_hz", path)
    stop = _number(table, "stop_hz", path)
    count = _integer(table, "count", path)
    spacing = _string(table, "spacing", path, ("linear", "log"), default="linear")
    if stop < start or (stop == start and count > 1):
        raise CaseError(f"frequencies.stop_hz={stop!r} is not allowed: must exceed "
                        f"frequencies.start_hz={start!r}")
    grid = (np.geomspace(start, stop, count) if spacing == "log"
            else np.linspace(start, stop, count))
    return tuple(float(f) for f in grid)


def _solid(volume: str, table: Any) -> SolidSpec:
    path = f"materials.{volume}"
    if not isinstance(table, dict):
        raise CaseError(f"{path}={table!r} is not allowed: must be a table [{path}]")
    _check_keys(table, path, ["preset", "shore_a", "density", "youngs_modulus",
                              "poisson_ratio", "loss_factor", "mixed", "name"])
    mixed = table.get("mixed", False)
    if not isinstance(mixed, bool):
        raise CaseError(f"{path}.mixed={mixed!r} is not allowed: must be true or false")
    name = _string(table, "name", path, default=volume)
    loss = _number(table, "loss_factor", path, "non_negative", default=None)
    if "preset" in table and "shore_a" in table:
        raise CaseError(f"{path}: give preset or shore_a, not both")
    if "preset" in table:
        base = SOLID_PRESETS[_string(table, "preset", path, sorted(SOLID_PRESETS))]
        material = SolidMaterial(
            name if "name" in table else base.name,
            _number(table, "density", path, default=base.density),
            _number(table, "youngs_modulus", path, default=base.youngs_modulus),
            _number(table, "poisson_ratio", path, "poisson", default=base.poisson_ratio),
            base.loss_factor if loss is None else loss)
    elif "shore_a" in table:
        if "youngs_modulus" in table:
            raise CaseError(f"{path}.youngs_modulus: not allowed with shore_a (Eq. 17 gives E)")
        hardness = _number(table, "shore_a", path)
        try:
            rubber = rubber_from_shore(
                hardness, poisson_ratio=_number(table, "poisson_ratio", path, "poisson",
                                                default=0.49),
                density=_number(table, "density", path, default=1100.0),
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
        material = SolidMaterial(name, _number(table, "density", path),
                                 _number(table, "youngs_modulus", path),
                                 _number(table, "poisson_ratio", path, "poisson"),
                                 0.0 if loss is None else loss)
    return SolidSpec(volume, material, mixed)


def _medium(table: dict[str, Any]) -> MediumSpec:
    path = "medium"
    kind = _string(table, "kind", path, sorted(MEDIUM_PRESETS))
    if kind == "vacuum":
        _check_keys(table, path, ["kind"])
        return MediumSpec(kind, None)
    _check_keys(table, path, ["kind", "density", "sound_speed", "name"])
    base = MEDIUM_PRESETS[kind]
    if base is None:
        missing = [k for k in ("density", "sound_speed") if k not in table]
        if missing:
            raise CaseError(f"medium: kind = 'custom' needs density and sound_speed "
                            f"(missing {missing})")
    default_name = "fluid" if base is None else base.name
    fluid = FluidMaterial(
        _string(table, "name", path, default=default_name),
        _number(table, "density", path, default=None if base is None else base.density),
        _number(table, "sound_speed", path, default=None if base is None else base.sound_speed))
    return MediumSpec(kind, fluid)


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
    _check_keys(data, "", ["case", "mesh", "frequencies", "medium", "materials", "fluid",
                           "pml", "absorbing_boundary", "loads", "constraints", "outputs",
                           "solver"])
    head = _table(data, "case", "") or {}
    _check_keys(head, "case", ["name", "description"])
    default_name = source.stem if source is not None else "case"
    name = _string(head, "name", "case", default=default_name)
    if any(c in name for c in '/\\,"\n'):
        raise CaseError(f"case.name={name!r} is not allowed: no / \\ , \" or newline")
    description = head.get("description", "")
    if not isinstance(description, str):
        raise CaseError(f"case.description={description!r} is not allowed: must be a string")

    mesh = _table(data, "mesh", "", required=True)
    _check_keys(mesh, "mesh", ["file"])
    mesh_file = Path(base_dir) / _string(mesh, "file", "mesh")

    freqs = _frequencies(_table(data, "frequencies", "", required=True))
    medium = _medium(_table(data, "medium", "", required=True))

    materials = tuple(_solid(vol, tab) for vol, tab in
                      (_table(data, "materials", "") or {}).items())

    fluid = pml = abc = None
    fluid_table = _table(data, "fluid", "")
    for section in ("fluid", "pml", "absorbing_boundary"):
        if medium.fluid is None and section in data:
            raise CaseError(f"{section}: not allowed with medium.kind = 'vacuum' (in vacuo there "
                            "is no fluid); remove it or choose a fluid medium")
    if medium.fluid is not None:
        if fluid_table is None:
            raise CaseError(f"fluid: required section [fluid] is missing (medium.kind = "
                            f"{medium.kind!r} needs the fluid volume groups)")
        _check_keys(fluid_table, "fluid", ["volumes", "wet_surface", "centre"])
        wet = _string(fluid_table, "wet_surface", "fluid", default=None)
        if materials and wet is None:
            raise CaseError("fluid.wet_surface: required key is missing (a structure in a fluid "
                            "needs the surface group between them, normals from structure "
                            "into fluid)")
        if wet is not None and not materials:
            raise CaseError(f"fluid.wet_surface={wet!r} is not allowed without [materials]: "
                            "there is no structure to couple (use loads.<surface>."
                            "normal_velocity_ms for a prescribed wall motion)")
        fluid = FluidSpec(_names(fluid_table, "volumes", "fluid"), wet,
                          _vector(fluid_table, "centre", "fluid", default=(0.0, 0.0, 0.0)))
        pml_table = _table(data, "pml", "")
        if pml_table is not None:
            p = "pml"
            _check_keys(pml_table, p, ["volumes", "inner_radius", "thickness", "outer_surface",
                                       "absorption", "power", "sublayers", "frequency_shift"])
            pml = PMLSpec(
                _names(pml_table, "volumes", p),
                _number(pml_table, "inner_radius", p, default=None),
                _number(pml_table, "thickness", p, default=None),
                _string(pml_table, "outer_surface", p, default=None),
                _number(pml_table, "absorption", p, default=4.0),
                _number(pml_table, "power", p, "non_negative", default=2.0),
                _integer(pml_table, "sublayers", p, default=4),
                _number(pml_table, "frequency_shift", p, "non_negative", default=None))
        abc_table = _table(data, "absorbing_boundary", "")
        if abc_table is not None:
            p = "absorbing_boundary"
            _check_keys(abc_table, p, ["surface", "order", "radius"])
            abc = AbsorbingBoundarySpec(_string(abc_table, "surface", p),
                                        _integer(abc_table, "order", p, (1, 2), default=2),
                                        _number(abc_table, "radius", p, default=None))

    loads = []
    for surface, tab in (_table(data, "loads", "") or {}).items():
        p = f"loads.{surface}"
        if not isinstance(tab, dict):
            raise CaseError(f"{p}={tab!r} is not allowed: must be a table [{p}]")
        _check_keys(tab, p, list(_LOAD_KINDS))
        if len(tab) != 1:
            raise CaseError(f"{p}: give exactly one of {list(_LOAD_KINDS)} (got {sorted(tab)})")
        key = next(iter(tab))
        kind = _LOAD_KINDS[key]
        value = (_vector(tab, key, p) if kind == "force" else _number(tab, key, p, "real"))
        if kind in ("force", "pressure") and not materials:
            raise CaseError(f"{p}.{key}: a {kind} load needs a structure ([materials])")
        if kind == "normal_velocity":
            if fluid is None:
                raise CaseError(f"{p}.{key}: a normal velocity drives a fluid; there is none "
                                "(medium.kind = 'vacuum')")
            if fluid.wet_surface == surface:
                raise CaseError(f"{p}.{key}: not allowed on fluid.wet_surface={surface!r}, "
                                "whose motion is the structure's")
        loads.append(LoadSpec(surface, kind, value))
    if not loads:
        raise CaseError("loads: at least one load is required, e.g. [loads.drive] "
                        "force_n = [0.0, 0.0, 1.0]")

    constraints = _table(data, "constraints", "") or {}
    _check_keys(constraints, "constraints", ["fixed"])
    fixed = _names(constraints, "fixed", "constraints", default=())
    if fixed and not materials:
        raise CaseError("constraints.fixed: fixed surfaces need a structure ([materials])")

    out_table = _table(data, "outputs", "") or {}
    _check_keys(out_table, "outputs", ["responses", "points", "control_surface",
                                       "control_inside", "pressure_reference_pa"])
    responses = _names(out_table, "responses", "outputs", default=())
    if responses and not materials:
        raise CaseError("outputs.responses: response surfaces need a structure ([materials])")
    points_table = _table(out_table, "points", "outputs") or {}
    points = {label: _vector(points_table, label, "outputs.points") for label in points_table}
    control = _string(out_table, "control_surface", "outputs", default=None)
    inside = _names(out_table, "control_inside", "outputs", default=())
    if (points or control) and fluid is None:
        raise CaseError("outputs: points and control_surface need a fluid")
    if control is not None and not inside:
        raise CaseError("outputs.control_inside: required with outputs.control_surface (the "
                        "volume groups inside it, so its normals point away from the sources)")
    for label in points:
        if any(c in label for c in ',"\n'):
            raise CaseError(f"outputs.points.{label}: a label without , \" or newline")
    outputs = OutputSpec(responses, points, control, inside,
                         _number(out_table, "pressure_reference_pa", "outputs", default=None))

    solver_table = _table(data, "solver", "") or {}
    _check_keys(solver_table, "solver", ["backend", "min_elements_per_wavelength"])
    solver = SolverSpec(_string(solver_table, "backend", "solver",
                                ("auto", "mumps", "superlu"), default="auto"),
                        _number(solver_table, "min_elements_per_wavelength", "solver",
                                default=3.0))

    if not materials and fluid is None:
        raise CaseError("materials: a case needs a structure ([materials.<volume>]) or a fluid")
    _check_roles(materials, fluid, pml)
    return Case(name, mesh_file, freqs, medium, materials, fluid, pml, abc, tuple(loads), fixed,
                outputs, solver, description, source, dict(data))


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


def _mesh_groups(path: Path) -> dict[str, int]:
    """Named physical groups of a mesh file and their dimensions."""
    import meshio

    if not path.is_file():
        raise CaseError(f"mesh.file: {str(path)!r} does not exist")
    try:
        raw = meshio.read(path)
    except Exception as err:  # meshio raises many types
        raise CaseError(f"mesh.file: {str(path)!r} could not be read ({err})") from err
    return {name: int(dim) for name, (_, dim) in raw.field_data.items()
            if not name.startswith("gmsh:")}


def _group_references(case: Case) -> list[tuple[str, str, int]]:
    """(key path, group name, dimension) of every group the case names."""
    refs = [(f"materials.{m.volume}", m.volume, 3) for m in case.materials]
    if case.fluid is not None:
        refs += [(f"fluid.volumes[{i}]", v, 3) for i, v in enumerate(case.fluid.volumes)]
        if case.fluid.wet_surface is not None:
            refs.append(("fluid.wet_surface", case.fluid.wet_surface, 2))
    if case.pml is not None:
        refs += [(f"pml.volumes[{i}]", v, 3) for i, v in enumerate(case.pml.volumes)]
        if case.pml.outer_surface is not None:
            refs.append(("pml.outer_surface", case.pml.outer_surface, 2))
    if case.absorbing_boundary is not None:
        refs.append(("absorbing_boundary.surface", case.absorbing_boundary.surface, 2))
    refs += [(f"loads.{ld.surface}", ld.surface, 2) for ld in case.loads]
    refs += [(f"constraints.fixed[{i}]", s, 2) for i, s in enumerate(case.fixed)]
    refs += [(f"outputs.responses[{i}]", s, 2) for i, s in enumerate(case.outputs.responses)]
    if case.outputs.control_surface is not None:
        refs.append(("outputs.control_surface", case.outputs.control_surface, 2))
        refs += [(f"outputs.control_inside[{i}]", v, 3)
                 for i, v in enumerate(case.outputs.control_inside)]
    return refs


def check_groups(case: Case, groups: Mapping[str, int]) -> None:
    """Raise :class:`CaseError` for a group the case names that the mesh lacks (or that has
    the wrong dimension)."""
    kind = {3: "volume", 2: "surface"}
    for key, name, dim in _group_references(case):
        have = sorted(n for n, d in groups.items() if d == dim)
        if name not in groups:
            near = difflib.get_close_matches(name, have, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise CaseError(f"{key}: {kind[dim]} group {name!r} is not in the mesh "
                            f"{str(case.mesh_file)!r}{hint}; its {kind[dim]} groups are {have}")
        if groups[name] != dim:
            raise CaseError(f"{key}: {name!r} is a {kind.get(groups[name], 'lower-dimensional')} "
                            f"group of the mesh, a {kind[dim]} group is needed; its "
                            f"{kind[dim]} groups are {have}")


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
    case = parse_case(data, base_dir=path.parent, source=path.resolve())
    if check_mesh:
        check_groups(case, _mesh_groups(case.mesh_file))
    return case


# --- checks on the loaded mesh -------------------------------------------------------

def _element_mask(mesh, volumes: Sequence[str]) -> np.ndarray:
    mask = np.zeros(mesh.nelements, dtype=bool)
    for v in volumes:
        mask[np.asarray(mesh.subdomains[v])] = True
    return mask


def _sides(mesh, facets: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    e0, e1 = mesh.f2t[0, facets], mesh.f2t[1, facets]
    return mask[e0], np.where(e1 >= 0, mask[np.maximum(e1, 0)], False)


def _touching(mesh, facets: np.ndarray, mask: np.ndarray) -> np.ndarray:
    a, b = _sides(mesh, facets, mask)
    return a | b


def _check_enclosure(mesh, solid: np.ndarray, fluid: np.ndarray, case: Case) -> None:
    """The structure must not reach the outer boundary of the modelled domain, and every
    facet between structure and fluid must be on the wet surface."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    modelled = solid | fluid
    all_facets = np.arange(mesh.facets.shape[1])
    a, b = _sides(mesh, all_facets, modelled)
    boundary = all_facets[a != b]
    tri = mesh.facets[:, boundary]
    nv = mesh.p.shape[1]
    rows = np.concatenate([tri[0], tri[1], tri[2]])
    cols = np.concatenate([tri[1], tri[2], tri[0]])
    graph = coo_matrix((np.ones(rows.size), (rows, cols)), shape=(nv, nv))
    _, label = connected_components(graph, directed=False)
    verts = np.unique(tri)
    centre = np.asarray(case.fluid.centre)[:, None]
    far = verts[np.argmax(np.linalg.norm(mesh.p[:, verts] - centre, axis=0))]
    outer = boundary[label[tri[0]] == label[far]]
    exposed = outer[_touching(mesh, outer, solid)]
    if exposed.size:
        raise CaseError(
            f"fluid.volumes={list(case.fluid.volumes)}: the fluid domain does not enclose the "
            f"structure: {exposed.size} of the {outer.size} facets of the outer boundary of the "
            f"modelled domain belong to the structure ({[m.volume for m in case.materials]})")
    s0, s1 = _sides(mesh, all_facets, solid)
    f0, f1 = _sides(mesh, all_facets, fluid)
    between = all_facets[(s0 & f1) | (s1 & f0)]
    wet = np.asarray(mesh.boundaries[case.fluid.wet_surface])
    missing = np.setdiff1d(between, wet)
    if missing.size:
        raise CaseError(
            f"fluid.wet_surface={case.fluid.wet_surface!r}: {missing.size} of the "
            f"{between.size} facets between the structure and the fluid are not in it, so the "
            "fluid would not feel the structure there; tag the whole interface")


def _radii(mesh, mask: np.ndarray, centre: np.ndarray) -> np.ndarray:
    verts = np.unique(mesh.t[:, mask])
    return np.linalg.norm(mesh.p[:, verts] - centre[:, None], axis=0)


def _pml_geometry(mesh, case: Case, solid: np.ndarray, fluid_only: np.ndarray
                  ) -> tuple[float, float]:
    spec = case.pml
    centre = np.asarray(case.fluid.centre)
    r = _radii(mesh, _element_mask(mesh, spec.volumes), centre)
    r_in, r_out = float(r.min()), float(r.max())
    span = r_out - r_in
    if span <= 1e-9 * max(r_out, 1e-300):
        raise CaseError(f"pml.volumes={list(spec.volumes)}: the PML has no thickness in the "
                        "mesh")
    tol = 0.02 * span
    inner = r_in if spec.inner_radius is None else spec.inner_radius
    thickness = span if spec.thickness is None else spec.thickness
    if abs(inner - r_in) > tol:
        raise CaseError(f"pml.inner_radius={inner!r} does not match the mesh: the PML volumes "
                        f"{list(spec.volumes)} span r = {r_in:.6g} .. {r_out:.6g} m about "
                        f"fluid.centre={list(case.fluid.centre)}")
    if abs(thickness - span) > tol:
        raise CaseError(f"pml.thickness={thickness!r} does not match the mesh: the PML volumes "
                        f"{list(spec.volumes)} span r = {r_in:.6g} .. {r_out:.6g} m "
                        f"(thickness {span:.6g} m) about fluid.centre={list(case.fluid.centre)}")
    inside = solid | fluid_only
    if inside.any():
        r_max = float(_radii(mesh, inside, centre).max())
        if r_max > inner + tol:
            raise CaseError(f"pml.inner_radius={inner!r}: the structure and fluid reach "
                            f"r = {r_max:.6g} m, inside the PML; the PML must enclose them")
    return inner, thickness


def _check_touch(mesh, name: str, key: str, mask: np.ndarray, what: str) -> None:
    facets = np.asarray(mesh.boundaries[name])
    ok = _touching(mesh, facets, mask)
    if not ok.all():
        raise CaseError(f"{key}: {int((~ok).sum())} of the {facets.size} facets of surface "
                        f"{name!r} touch no {what} element")


def _normal_from(case: Case) -> dict[str, tuple[str, ...]]:
    out = {}
    if case.outputs.control_surface is not None:
        out[case.outputs.control_surface] = case.outputs.control_inside
    return out


def _wrap(key: str, err: Exception) -> CaseError:
    return CaseError(f"{key}: {err}")


# --- solving ---------------------------------------------------------------------------

def _pressure_load(structure, surface: str, pressure: float) -> np.ndarray:
    """A uniform pressure on a structural surface, pushing into the structure (against its
    outward normal), in the structure's numbering."""
    from skfem import ElementTetP2, ElementVector, FacetBasis
    from skfem.generic_utils import OrientedBoundary

    from .physics.coupling import pressure_traction_form
    from .system.acoustic import robust_mapping

    mesh = structure.mesh
    facets = structure.facets(surface)
    solid = np.zeros(mesh.nelements, dtype=bool)
    solid[structure.elements] = True
    s0, s1 = _sides(mesh, facets, solid)
    if np.any(s0 & s1):
        raise CaseError(f"loads.{surface}.pressure_pa: surface {surface!r} has structure on both "
                        "sides of some facets; a pressure acts on a surface of the structure")
    ori = np.where(s0, 0, 1)
    fb = FacetBasis(mesh, ElementVector(ElementTetP2()),
                    facets=OrientedBoundary(np.asarray(facets, np.int32), ori),
                    mapping=robust_mapping(mesh))
    vec = pressure_traction_form.assemble(fb, pressure=np.full(fb.dx.shape, complex(pressure)))
    out = np.zeros(structure.n_dofs, dtype=complex)
    out[:vec.size] = vec
    return out


def solve_case(case_or_path: Case | str | Path, out_dir: str | Path | None = None
               ) -> CaseResult:
    """Solve a case at its frequencies; with ``out_dir``, write ``results.csv`` and
    ``metadata.json`` there (atomically).

    The system is assembled once (an affine operator over the active unknowns); each
    frequency is one weighted sum of stored matrices, one factorisation and one solve.

    Returns
    -------
    CaseResult
        ``freq_hz``, the columns of the CSV, the metadata and the paths written.
    """
    from .conventions import (
        ACCELERATION_REFERENCE,
        SOUND_POWER_REFERENCE,
        TIME_CONVENTION,
        acceleration_level_db,
        angular_frequency,
        sound_power_level_db,
    )
    from .mesh.loader import MeshTagError, load_mesh
    from .physics.acoustics import PMLProfile
    from .post import (
        SurfaceAcceleration,
        AIR_PRESSURE_REFERENCE,
        WATER_PRESSURE_REFERENCE,
        closed_surface_power,
        prescribed_velocity_power,
        pressure_at,
        sound_pressure_level_db,
        wet_surface_power,
    )
    from .results import package_versions, write_json, write_panel_csv, Panel
    from .solve.direct import factorize
    from .system import AcousticModel, AffineLoad, CoupledModel, StructuralModel
    from .system.affine import ONE

    start = time.perf_counter()
    case = case_or_path if isinstance(case_or_path, Case) else load_case(case_or_path)
    if not case.mesh_file.is_file():
        raise CaseError(f"mesh.file: {str(case.mesh_file)!r} does not exist")
    try:
        mesh = load_mesh(case.mesh_file, normal_from=_normal_from(case))
    except MeshTagError as err:
        key = "outputs.control_surface" if case.outputs.control_surface and \
            repr(case.outputs.control_surface) in str(err) else "mesh.file"
        raise _wrap(key, err) from None
    groups = {**{k: 3 for k in mesh.subdomains}, **{k: 2 for k in mesh.boundaries}}
    check_groups(case, {k: d for k, d in groups.items() if not k.startswith("gmsh:")})
    mesh_time = time.perf_counter() - start
    named = {name for _, name, dim in _group_references(case) if dim == 3}
    unused = sorted(n for n in mesh.subdomains if n not in named and not n.startswith("gmsh:"))
    if unused:
        logger.warning("%s: mesh volume group(s) %s are not in the case and are left out of the "
                       "model (void)", case.name, unused)

    solid = _element_mask(mesh, [m.volume for m in case.materials])
    fluid_mask = (_element_mask(mesh, case.fluid.volumes) if case.fluid is not None
                  else np.zeros(mesh.nelements, dtype=bool))
    pml_mask = (_element_mask(mesh, case.pml.volumes) if case.pml is not None
                else np.zeros(mesh.nelements, dtype=bool))
    for ld in case.loads:
        if ld.kind == "normal_velocity":
            _check_touch(mesh, ld.surface, f"loads.{ld.surface}", fluid_mask, "fluid")
        else:
            _check_touch(mesh, ld.surface, f"loads.{ld.surface}", solid, "structural")
    for i, s in enumerate(case.fixed):
        _check_touch(mesh, s, f"constraints.fixed[{i}]", solid, "structural")
    for i, s in enumerate(case.outputs.responses):
        _check_touch(mesh, s, f"outputs.responses[{i}]", solid, "structural")
    if case.materials and case.fluid is not None:
        _check_enclosure(mesh, solid, fluid_mask | pml_mask, case)
    if case.pml is not None:
        inner, thickness = _pml_geometry(mesh, case, solid, fluid_mask)

    assembly_start = time.perf_counter()
    structure = acoustic = coupled = None
    pml_profile = None
    if case.materials:
        try:
            structure = StructuralModel(mesh, {m.volume: m.material for m in case.materials},
                                        mixed=[m.volume for m in case.materials if m.mixed])
        except ValueError as err:
            raise _wrap("materials", err) from None
    if case.fluid is not None:
        fluid = case.medium.fluid
        kwargs: dict[str, Any] = {"centre": case.fluid.centre}
        if case.pml is not None:
            try:
                pml_profile = PMLProfile(inner, thickness, fluid.sound_speed,
                                         absorption=case.pml.absorption, power=case.pml.power,
                                         sublayers=case.pml.sublayers,
                                         frequency_shift=case.pml.frequency_shift)
            except ValueError as err:
                raise _wrap("pml", err) from None
            kwargs.update(pml_subdomains=list(case.pml.volumes), pml=pml_profile,
                          pml_outer=case.pml.outer_surface)
        if case.absorbing_boundary is not None:
            kwargs.update(absorbing_boundary=case.absorbing_boundary.surface,
                          abc_order=case.absorbing_boundary.order,
                          abc_radius=case.absorbing_boundary.radius)
        try:
            acoustic = AcousticModel(mesh, fluid, list(case.fluid.volumes), **kwargs)
        except ValueError as err:
            section = ("pml" if "PML" in str(err) or "pml" in str(err)
                       else "absorbing_boundary" if case.absorbing_boundary is not None
                       and repr(case.absorbing_boundary.surface) in str(err) else "fluid")
            raise _wrap(section, err) from None
    if structure is not None and acoustic is not None:
        try:
            coupled = CoupledModel(structure, acoustic, case.fluid.wet_surface)
        except ValueError as err:
            raise _wrap("fluid.wet_surface", err) from None
        operator, n, dofs, offset = coupled.operator(), coupled.n_dofs, coupled.dofs, coupled.n_u
    elif structure is not None:
        operator, n, dofs, offset = structure.operator(), structure.n_dofs, structure.dofs, 0
    else:
        operator, n, dofs, offset = acoustic.operator(), acoustic.n_dofs, acoustic.dofs, 0

    terms: list = []
    for ld in case.loads:
        if ld.kind == "force":
            vec = structure.surface_load(ld.surface, np.asarray(ld.value))
            full = np.zeros(n, dtype=complex)
            full[:vec.size] = vec
            terms.append((ONE, full))
        elif ld.kind == "pressure":
            vec = _pressure_load(structure, ld.surface, float(ld.value))
            full = np.zeros(n, dtype=complex)
            full[:vec.size] = vec
            terms.append((ONE, full))
        else:
            try:
                source = acoustic.normal_velocity_load(ld.surface, float(ld.value))
            except ValueError as err:
                raise _wrap(f"loads.{ld.surface}", err) from None
            source = source.embedded(n, offset) if coupled is not None else source
            terms += list(zip(source.coefficients, source.vectors))
    load = AffineLoad(terms)

    fixed = (np.unique(np.concatenate([structure.boundary_dofs(s) for s in case.fixed]))
             if case.fixed else np.zeros(0, dtype=np.int64))
    active = np.setdiff1d(dofs, fixed)
    reduced = operator.submatrix(active, active)
    responses = {s: SurfaceAcceleration(mesh, structure.facets(s))
                 for s in case.outputs.responses}
    assembly_time = time.perf_counter() - assembly_start

    resolution = None
    if acoustic is not None:
        resolution = acoustic.check_resolution(case.frequencies_hz,
                                               case.solver.min_elements_per_wavelength)
    if case.outputs.pressure_reference_pa is not None:
        p_ref = case.outputs.pressure_reference_pa
    else:
        p_ref = AIR_PRESSURE_REFERENCE if case.medium.kind == "air" else WATER_PRESSURE_REFERENCE
    points = (np.array([case.outputs.points[k] for k in case.outputs.points]).T
              if case.outputs.points else None)

    freqs = np.asarray(case.frequencies_hz, dtype=float)
    rows: list[dict[str, float]] = []
    solver_meta: dict[str, Any] = {}
    totals = {"factor_time_s": 0.0, "solve_time_s": 0.0}
    for freq in freqs:
        omega = float(angular_frequency(freq))
        lu = factorize(reduced(omega), backend=case.solver.backend)
        x = np.zeros(n, dtype=complex)
        x[active] = lu.solve(load(omega)[active])
        solver_meta = lu.metadata
        for key in totals:
            totals[key] += solver_meta[key]
        row: dict[str, float] = {}
        if acoustic is not None:
            p = x[offset:]
            power = wet_surface_power(coupled, x, omega) if coupled is not None else 0.0
            for ld in case.loads:
                if ld.kind == "normal_velocity":
                    power += prescribed_velocity_power(acoustic, p, ld.surface, float(ld.value))
            row["sound_power_w"] = power
            row["lw_db"] = (float(sound_power_level_db(power)) if power > 0 else math.nan)
            if power <= 0:
                logger.warning("%s: radiated power %.3g W <= 0 at %g Hz (lw_db = nan): the "
                               "mesh or the PML does not resolve this frequency", case.name,
                               power, freq)
            if case.outputs.control_surface is not None:
                row["control_surface_power_w"] = closed_surface_power(
                    acoustic, p, case.outputs.control_surface, omega)
            if points is not None:
                values = pressure_at(acoustic, p, points)
                for label, value in zip(case.outputs.points, values):
                    row[f"{label}_pressure_pa"] = float(abs(value))
                    row[f"{label}_spl_db"] = float(sound_pressure_level_db(value, p_ref))
        for surface, response in responses.items():
            accel = response(x[:structure.n_dofs], omega)[1]
            row[f"{surface}_accel_ms2"] = accel
            row[f"{surface}_accel_db"] = float(acceleration_level_db(accel))
        rows.append(row)
    names = list(rows[0])
    columns = {k: np.array([r[k] for r in rows]) for k in names}

    wall = time.perf_counter() - start
    metadata: dict[str, Any] = {
        "case": {"name": case.name, "description": case.description,
                 "file": None if case.source is None else str(case.source),
                 "input": dict(case.raw), "frequencies_hz": freqs.tolist()},
        "mesh": {"file": str(case.mesh_file.resolve()), "cell_type": type(mesh).__name__,
                 "n_elements": int(mesh.nelements), "n_vertices": int(mesh.p.shape[1]),
                 "volumes": {k: int(len(v)) for k, v in mesh.subdomains.items()},
                 "surfaces": {k: int(len(v)) for k, v in mesh.boundaries.items()},
                 "load_time_s": round(mesh_time, 4)},
        "model": {"kind": ("coupled" if coupled is not None else
                           "in_vacuo" if structure is not None else "fluid"),
                  "medium": case.medium.kind,
                  "fluid": None if case.medium.fluid is None
                  else dataclasses.asdict(case.medium.fluid),
                  "materials": {m.volume: {**dataclasses.asdict(m.material), "mixed": m.mixed}
                                for m in case.materials},
                  "pml": None if pml_profile is None else {
                      "inner_radius_m": pml_profile.inner_radius,
                      "thickness_m": pml_profile.thickness,
                      "absorption_np": pml_profile.absorption, "power": pml_profile.power,
                      "sublayers": pml_profile.sublayers,
                      "frequency_shift_rad_s": pml_profile.frequency_shift},
                  "affine_terms": list(operator.labels),
                  "assembly_time_s": round(assembly_time, 4)},
        "dofs": {"structure": 0 if structure is None else int(structure.dofs.size),
                 "fluid": 0 if acoustic is None else int(acoustic.dofs.size),
                 "fixed": int(fixed.size), "unknowns": int(active.size)},
        "resolution": None if acoustic is None else {
            "elements_per_wavelength_at_max_frequency": round(float(resolution), 4),
            "max_element_size_m": acoustic.max_element_size(),
            "minimum_advised": case.solver.min_elements_per_wavelength},
        "solver": {**solver_meta, "n_frequencies": int(freqs.size),
                   "total_factor_time_s": round(totals["factor_time_s"], 4),
                   "total_solve_time_s": round(totals["solve_time_s"], 4)},
        "columns": _column_doc(names),
        "conventions": {"time": TIME_CONVENTION, "amplitudes": "peak (not rms)",
                        "acceleration_reference_ms2": ACCELERATION_REFERENCE,
                        "sound_power_reference_w": SOUND_POWER_REFERENCE,
                        "pressure_reference_pa": p_ref},
        "versions": package_versions(),
        "wall_time_s": round(wall, 3),
    }
    paths: tuple[Path, ...] = ()
    if out_dir is not None:
        out = Path(out_dir)
        panel = Panel("results", case.name, freqs, columns, "see metadata.json: columns")
        csv = write_panel_csv(panel, out / "results.csv")
        metadata["wall_time_s"] = round(time.perf_counter() - start, 3)
        paths = (csv, write_json(metadata, out / "metadata.json"))
        logger.info("%s: %d frequencies, %d unknowns, wrote %s (%.2f s)", case.name,
                    freqs.size, active.size, out, metadata["wall_time_s"])
    return CaseResult(case.name, freqs, columns, metadata, paths)


def _column_doc(names: Sequence[str]) -> dict[str, str]:
    doc = {"freq_hz": "frequency, Hz"}
    for name in names:
        if name == "sound_power_w":
            doc[name] = "radiated sound power 1/2 Re int p conj(v_n) dS over the sources, W"
        elif name == "lw_db":
            doc[name] = "sound power level 10 lg(W / 1e-12 W), dB"
        elif name == "control_surface_power_w":
            doc[name] = "power through outputs.control_surface, W"
        elif name.endswith("_accel_ms2"):
            doc[name] = "area average of |a| = omega^2 |u| over the surface, m/s^2 (amplitude)"
        elif name.endswith("_accel_db"):
            doc[name] = "acceleration level 20 lg(a / 1e-6 m/s^2), dB"
        elif name.endswith("_pressure_pa"):
            doc[name] = "pressure amplitude |p| at the point, Pa"
        elif name.endswith("_spl_db"):
            doc[name] = "sound pressure level 20 lg(|p| / sqrt 2 / p_ref), dB"
    return doc
