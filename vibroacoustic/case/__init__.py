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
``DIR/results.nc``
    the same columns as a labelled dataset on the coordinate ``freq_hz``, with units,
    references and the metadata as attributes (``docs/results_dataset.md``);
``DIR/metadata.json``
    the case, mesh sizes, DOF counts, solver metadata, versions and wall time.

Three kinds of case are solved: a structure in vacuo (the paper's "in air"), a structure
coupled to a fluid through the wet surface (Eq. 21), and a fluid alone driven by a
prescribed normal velocity (e.g. a pulsating sphere).

Modules
-------
schema
    The specs, :class:`Case`, :class:`CaseResult`, :class:`CaseError`, the presets.
read
    Strict readers of TOML values (each error names its key path).
parse
    TOML to :class:`Case`: :func:`parse_case`, :func:`load_case`.
loads
    The load registry :data:`~vibroacoustic.case.loads.LOAD_TYPES`: one entry per load
    type (its key, group, value, side, right-hand side and power term).
expressions
    Loads that vary over a surface or volume: :func:`parse_expression` checks a string
    such as ``"0.01 * cos(theta)"`` against a whitelist (no ``eval``) and
    :class:`Expression` evaluates it at arrays of points.
checks
    Group names against the mesh; enclosure, PML radii and touch checks on the loaded mesh.
build
    The model assembled once: operator and load on the active unknowns, and the outputs.
solve
    :func:`solve_case`: build, sweep, write.
"""

from .expressions import Expression, parse_expression
from .loads import LOAD_TYPES, LoadType
from .parse import load_case, parse_case
from .schema import (
    MEDIUM_PRESETS,
    SOLID_PRESETS,
    AbsorbingBoundarySpec,
    Case,
    CaseError,
    CaseResult,
    FluidSpec,
    LoadSpec,
    MediumSpec,
    OutputSpec,
    PMLSpec,
    SolidSpec,
    SolverSpec,
)
from .solve import solve_case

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
    "LOAD_TYPES",
    "LoadType",
    "Expression",
    "parse_expression",
]
