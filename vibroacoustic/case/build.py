"""Build the model of a case: load and check the mesh, assemble the structure, the fluid
or both coupled (Eq. 21) once, the load of the registry, the fixed DOFs, the unknowns
solved for, and the outputs evaluated at each frequency.

:func:`build_model` returns a :class:`CaseModel`: an operator affine in frequency and a
load on the active unknowns, and :class:`CaseOutputs`, the function ``outputs(x, omega)``
that turns a solution into one row of ``results.csv``.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .checks import (
    check_enclosure,
    check_groups,
    check_touch,
    element_mask,
    group_references,
    nearest_node,
    normal_from,
    box_pml_geometry,
    pml_geometry,
    wrap,
)
from .loads import LoadTerms, ModelParts, describe_load, load_type
from .schema import Case, CaseError

if TYPE_CHECKING:
    from skfem.mesh import Mesh

    from ..system import AcousticModel

__all__ = ["CaseModel", "CaseOutputs", "build_model"]

logger = logging.getLogger(__name__)


class CaseOutputs:
    """``outputs(x, omega) -> {column: value}``: one row of ``results.csv`` from the
    solution ``x`` on the active unknowns at ``omega`` (rad/s).

    With a fluid: ``sound_power_w`` (the wet-surface power plus each load's power term),
    ``lw_db``, ``control_surface_power_w`` and ``<point>_pressure_pa`` /
    ``<point>_spl_db``; then ``<surface>_accel_ms2`` / ``<surface>_accel_db`` for each
    response surface. :attr:`names` lists the columns in that order.
    """

    def __init__(self, case: Case, mesh: Mesh, parts: ModelParts, active: np.ndarray,
                 pressure_reference_pa: float) -> None:
        from ..post import SurfaceAcceleration

        self.case = case
        self.parts = parts
        self.active = active
        self.pressure_reference_pa = pressure_reference_pa
        # The loads that put power into the fluid, and their power terms.
        self.powered = [(ld, power) for ld in case.loads
                        if (power := load_type(ld).power) is not None]
        spec = case.outputs
        self.points = (np.array([spec.points[k] for k in spec.points]).T if spec.points
                       else None)
        if self.points is not None and parts.acoustic is not None:
            _check_points(parts.acoustic, spec.points, self.points)
        structure = parts.structure  # there are response surfaces only with a structure
        self.responses = ({} if structure is None else
                          {s: SurfaceAcceleration(mesh, structure.facets(s))
                           for s in spec.responses})
        self._n_u = 0 if structure is None else structure.n_dofs
        names: list[str] = []
        if parts.acoustic is not None:
            names += ["sound_power_w", "lw_db"]
            if spec.control_surface is not None:
                names.append("control_surface_power_w")
            if self.points is not None:
                for label in spec.points:
                    names += [f"{label}_pressure_pa", f"{label}_spl_db"]
        for surface in self.responses:
            names += [f"{surface}_accel_ms2", f"{surface}_accel_db"]
        #: The columns, in the order of the CSV.
        self.names: tuple[str, ...] = tuple(names)

    def __call__(self, x_active: np.ndarray, omega: float) -> dict[str, float]:
        from ..conventions import acceleration_level_db, sound_power_level_db
        from ..post import (
            closed_surface_power,
            pressure_at,
            sound_pressure_level_db,
            wet_surface_power,
        )

        parts, spec = self.parts, self.case.outputs
        x = np.zeros(parts.n_dofs, dtype=complex)
        x[self.active] = x_active
        row: dict[str, float] = {}
        if parts.acoustic is not None:
            p = x[parts.fluid_offset:]
            power = wet_surface_power(parts.coupled, x, omega) if parts.coupled is not None \
                else 0.0
            for ld, load_power in self.powered:
                power += load_power(parts, ld, p, omega)
            row["sound_power_w"] = power
            row["lw_db"] = (float(sound_power_level_db(power)) if power > 0 else math.nan)
            if spec.control_surface is not None:
                row["control_surface_power_w"] = closed_surface_power(
                    parts.acoustic, p, spec.control_surface, omega)
            if self.points is not None:
                values = pressure_at(parts.acoustic, p, self.points)
                for label, value in zip(spec.points, values):
                    row[f"{label}_pressure_pa"] = float(abs(value))
                    row[f"{label}_spl_db"] = float(sound_pressure_level_db(
                        value, self.pressure_reference_pa))
        for surface, response in self.responses.items():
            accel = response(x[:self._n_u], omega)[1]
            row[f"{surface}_accel_ms2"] = accel
            row[f"{surface}_accel_db"] = float(acceleration_level_db(accel))
        return row


@dataclass(frozen=True)
class CaseModel:
    """A case assembled once: ``operator(omega) x = load(omega)`` on the active unknowns.

    Attributes
    ----------
    case : Case
    mesh : skfem mesh
    parts : ModelParts
        The structural / acoustic / coupled models and the numbering.
    operator : AffineOperator
        ``A(omega)`` on the active unknowns (the fixed DOFs and the DOFs no element
        touches removed).
    load : AffineLoad
        ``b(omega)`` on the active unknowns.
    outputs : CaseOutputs
    full_operator : AffineOperator
        ``A(omega)`` on the whole numbering (its term labels go to the metadata).
    fixed, active : ndarray
        Fixed DOFs and the unknowns solved for, in the model's numbering.
    pml_profile : PMLProfile or None
    resolution : float or None
        P2 elements per wavelength at the highest frequency (with a fluid).
    mesh_time_s, assembly_time_s : float
    loads : tuple of dict
        Each load as built, for ``metadata.json`` (:func:`~vibroacoustic.case.loads.
        describe_load`: value, centre, the node of a point force, ...).
    """

    case: Case
    mesh: Any
    parts: ModelParts
    operator: Any
    load: Any
    outputs: CaseOutputs
    full_operator: Any
    fixed: np.ndarray
    active: np.ndarray
    pml_profile: Any
    resolution: float | None
    mesh_time_s: float
    assembly_time_s: float
    loads: tuple[dict[str, Any], ...] = ()

    @property
    def kind(self) -> str:
        """``"coupled"``, ``"in_vacuo"`` or ``"fluid"``."""
        return ("coupled" if self.parts.coupled is not None else
                "in_vacuo" if self.parts.structure is not None else "fluid")


def _load_mesh(case: Case):
    from ..mesh.loader import MeshTagError, load_mesh

    if not case.mesh_file.is_file():
        raise CaseError(f"mesh.file: {str(case.mesh_file)!r} does not exist")
    try:
        mesh = load_mesh(case.mesh_file, normal_from=normal_from(case))
    except MeshTagError as err:
        key = "outputs.control_surface" if case.outputs.control_surface and \
            repr(case.outputs.control_surface) in str(err) else "mesh.file"
        raise wrap(key, err) from None
    groups = {**{k: 3 for k in mesh.subdomains}, **{k: 2 for k in mesh.boundaries}}
    check_groups(case, {k: d for k, d in groups.items() if not k.startswith("gmsh:")})
    return mesh


def _check_mesh(case: Case, mesh) -> tuple[np.ndarray, np.ndarray, tuple[Any, ...] | None]:
    """The checks on the loaded mesh; returns the structure and fluid element masks and
    the PML's (inner radius, thickness)."""
    named = {name for _, name, dim in group_references(case) if dim == 3}
    unused = sorted(n for n in mesh.subdomains if n not in named and not n.startswith("gmsh:"))
    if unused:
        logger.warning("%s: mesh volume group(s) %s are not in the case and are left out of the "
                       "model (void)", case.name, unused)
    solid = element_mask(mesh, [m.volume for m in case.materials])
    fluid = (element_mask(mesh, case.fluid.volumes) if case.fluid is not None
             else np.zeros(mesh.nelements, dtype=bool))
    pml = (element_mask(mesh, case.pml.volumes) if case.pml is not None
           else np.zeros(mesh.nelements, dtype=bool))
    for ld in case.loads:
        entry = load_type(ld)
        if entry.group == "surface":
            check_touch(mesh, ld.name, f"loads.{ld.name}",
                        solid if entry.acts_on == "structure" else fluid, entry.touches)
        elif entry.group == "point":
            assert ld.position is not None  # LoadType.parse: a point force has one
            nearest_node(mesh, solid, ld.position, f"loads.{ld.name}.position")
    for i, s in enumerate(case.fixed):
        check_touch(mesh, s, f"constraints.fixed[{i}]", solid, "structural")
    for i, s in enumerate(case.outputs.responses):
        check_touch(mesh, s, f"outputs.responses[{i}]", solid, "structural")
    if case.materials and case.fluid is not None:
        check_enclosure(mesh, solid, fluid | pml, case.fluid, [m.volume for m in case.materials])
    radii: tuple[Any, ...] | None = None
    if case.pml is not None and case.fluid is not None:  # parse_case: a PML needs a fluid
        radii = (box_pml_geometry(mesh, case.pml, solid, fluid) if case.pml.shape == "box"
                 else pml_geometry(mesh, case.pml, case.fluid, solid, fluid))
    return solid, fluid, radii


def _assemble(case: Case, mesh, pml_radii: tuple[Any, ...] | None
              ) -> tuple[ModelParts, Any, Any]:
    """The structural, acoustic and coupled models (the PML of ``pml_radii``, its inner
    radius and thickness); returns ``(parts, operator, PML profile)``."""
    from ..physics.acoustics import PMLProfile
    from ..physics.box_pml import BoxPMLProfile
    from ..system import AcousticModel, CoupledModel, StructuralModel

    structure = acoustic = coupled = None
    pml_profile: PMLProfile | BoxPMLProfile | None = None
    if case.materials:
        try:
            structure = StructuralModel(mesh, {m.volume: m.material for m in case.materials},
                                        mixed=[m.volume for m in case.materials if m.mixed])
        except ValueError as err:
            raise wrap("materials", err) from None
    fluid, fluid_spec = case.medium.fluid, case.fluid  # parse_case: both or neither
    if fluid is not None and fluid_spec is not None:
        kwargs: dict[str, Any] = {"centre": fluid_spec.centre}
        if case.pml is not None and pml_radii is not None:
            spec = case.pml
            try:
                if spec.shape == "box":
                    lower, upper, thickness = pml_radii
                    pml_profile = BoxPMLProfile(
                        lower, upper, thickness, fluid.sound_speed,
                        absorption=spec.absorption, power=spec.power,
                        frequency_shift=spec.frequency_shift or 0.0,
                        termination="rigid" if spec.outer_surface is None else "plane_wave")
                    if spec.lowest_frequency_hz is not None:
                        pml_profile = dataclasses.replace(
                            pml_profile, lowest_frequency_hz=spec.lowest_frequency_hz)
                else:
                    inner, thickness = pml_radii
                    pml_profile = PMLProfile(inner, thickness, fluid.sound_speed,
                                             absorption=spec.absorption, power=spec.power,
                                             sublayers=spec.sublayers,
                                             frequency_shift=spec.frequency_shift)
            except ValueError as err:
                raise wrap("pml", err) from None
            kwargs.update(pml_subdomains=list(case.pml.volumes), pml=pml_profile,
                          pml_outer=case.pml.outer_surface)
        if case.absorbing_boundary is not None:
            kwargs.update(absorbing_boundary=case.absorbing_boundary.surface,
                          abc_order=case.absorbing_boundary.order,
                          abc_radius=case.absorbing_boundary.radius)
        try:
            acoustic = AcousticModel(mesh, fluid, list(fluid_spec.volumes), **kwargs)
        except ValueError as err:
            section = ("pml" if "PML" in str(err) or "pml" in str(err)
                       else "absorbing_boundary" if case.absorbing_boundary is not None
                       and repr(case.absorbing_boundary.surface) in str(err) else "fluid")
            raise wrap(section, err) from None
    if structure is not None and acoustic is not None:
        assert fluid_spec is not None and fluid_spec.wet_surface is not None  # parse_case
        try:
            coupled = CoupledModel(structure, acoustic, fluid_spec.wet_surface)
        except ValueError as err:
            raise wrap("fluid.wet_surface", err) from None
        operator, n, offset = coupled.operator(), coupled.n_dofs, coupled.n_u
    elif structure is not None:
        operator, n, offset = structure.operator(), structure.n_dofs, 0
    else:
        assert acoustic is not None  # parse_case: a structure or a fluid
        operator, n, offset = acoustic.operator(), acoustic.n_dofs, 0
    return ModelParts(structure, acoustic, coupled, n, offset), operator, pml_profile


def _load_terms(case: Case, parts: ModelParts) -> LoadTerms:
    """The right-hand side terms of every load, in the model's numbering."""
    terms: LoadTerms = []
    for ld in case.loads:
        try:
            terms += load_type(ld).terms(parts, ld)
        except CaseError:
            raise
        except ValueError as err:
            raise wrap(f"loads.{ld.name}", err) from None
    return terms


def _dofs(parts: ModelParts) -> np.ndarray:
    """The unknowns some element touches, in the model's numbering."""
    if parts.coupled is not None:
        return parts.coupled.dofs
    if parts.structure is not None:
        return parts.structure.dofs
    assert parts.acoustic is not None  # _assemble built one of them
    return parts.acoustic.dofs


def _check_points(acoustic: AcousticModel, labels: Iterable[str], points: np.ndarray
                  ) -> None:
    """Each field point (``points`` (3, n), one per label) lies in the fluid, not outside
    the mesh or in the PML (where the field is the layer's, not a physical one):
    :class:`CaseError` naming the first that does not."""
    from ..post import locate_points

    cells = locate_points(acoustic, points)
    in_layer = np.isin(cells, acoustic.pml_elements)
    for label, cell, layer, xyz in zip(labels, cells, in_layer, points.T):
        where = [round(float(c), 6) for c in xyz]
        if cell < 0:
            raise CaseError(f"outputs.points.{label} = {where} is not allowed: the point lies "
                            "outside the fluid mesh")
        if layer:
            raise CaseError(f"outputs.points.{label} = {where} is not allowed: the point lies "
                            "in the PML, where the field is not physical; put it inside the "
                            "fluid/PML interface")


def _check_size(case: Case, mesh) -> None:
    """Refuse, before assembly, a case whose factorisation cannot fit this machine.

    The unknowns are counted on the mesh (three per quadratic node of the solids, one per
    node of the fluid); the memory is the fill model
    :func:`~vibroacoustic.solve.iterative.estimate_factorization_bytes` with the
    non-zeros per row of P2 elasticity and P2 Helmholtz measured in ``shared/SOLVERS.md``.
    Refused when it exceeds the available memory plus the free
    disk of the out-of-core folder, as for the glider
    (:mod:`vibroacoustic.models.size_estimate`)."""
    from ..mesh import node_count
    from ..solve.iterative import (
        ELASTICITY_P2_NNZ_PER_ROW,
        HELMHOLTZ_P2_NNZ_PER_ROW,
        estimate_factorization_bytes,
    )
    from ..solve.memory import available_memory_bytes, out_of_core_folder, out_of_core_free_bytes

    solid = 3 * node_count(mesh, [m.volume for m in case.materials], 2) \
        if case.materials else 0
    fluid_volumes = [] if case.fluid is None else list(case.fluid.volumes)
    fluid_volumes += [] if case.pml is None else list(case.pml.volumes)
    fluid = node_count(mesh, fluid_volumes, 2) if fluid_volumes else 0
    n = solid + fluid
    if n == 0:
        return
    need = estimate_factorization_bytes(n, int(ELASTICITY_P2_NNZ_PER_ROW * solid
                                               + HELMHOLTZ_P2_NNZ_PER_ROW * fluid))
    folder = out_of_core_folder()
    have = available_memory_bytes() + out_of_core_free_bytes()
    if need > have:
        gib = 2.0 ** 30
        raise CaseError(
            f"mesh.file={str(case.mesh_file)!r} is not allowed: its {n} unknowns ({solid} "
            f"structural, {fluid} fluid) need about {need / gib:.1f} GiB to factorise, more "
            f"than the {have / gib:.1f} GiB of available memory and free disk for "
            f"out-of-core factors ({folder}) together; use a coarser mesh")


def build_model(case: Case, start: float | None = None) -> CaseModel:
    """Load the case's mesh, check the case against it and assemble everything once.

    ``start`` (a :func:`time.perf_counter` value) is when the work on the case began; the
    mesh time is counted from it (default: now).

    Raises
    ------
    CaseError
        For a case that does not fit its mesh, before anything is assembled.
    """
    from ..post import AIR_PRESSURE_REFERENCE, WATER_PRESSURE_REFERENCE
    from ..system import AffineLoad

    start = time.perf_counter() if start is None else start
    mesh = _load_mesh(case)  # (a case with [mesh.build] was meshed by load_case)
    mesh_time = time.perf_counter() - start
    _, _, pml_radii = _check_mesh(case, mesh)
    _check_size(case, mesh)

    assembly_start = time.perf_counter()
    parts, operator, pml_profile = _assemble(case, mesh, pml_radii)
    terms = _load_terms(case, parts)
    structure = parts.structure  # parse_case: fixed surfaces need a structure
    fixed = (np.unique(np.concatenate([structure.boundary_dofs(s) for s in case.fixed]))
             if case.fixed and structure is not None else np.zeros(0, dtype=np.int64))
    active = np.setdiff1d(_dofs(parts), fixed)
    reduced = operator.submatrix(active, active)
    load = AffineLoad(terms).restricted(active)
    if case.outputs.pressure_reference_pa is not None:
        p_ref = case.outputs.pressure_reference_pa
    else:
        p_ref = AIR_PRESSURE_REFERENCE if case.medium.kind == "air" else WATER_PRESSURE_REFERENCE
    outputs = CaseOutputs(case, mesh, parts, active, p_ref)
    loads = tuple(describe_load(parts, ld) for ld in case.loads)
    assembly_time = time.perf_counter() - assembly_start

    resolution = None
    if parts.acoustic is not None:
        resolution = parts.acoustic.check_resolution(case.frequencies_hz,
                                                     case.solver.min_elements_per_wavelength)
    return CaseModel(case, mesh, parts, reduced, load, outputs, operator, fixed, active,
                     pml_profile, resolution, mesh_time, assembly_time, loads)
