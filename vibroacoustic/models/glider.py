r"""The glider model: one mesh, one assembly, a frequency problem per isolation configuration.

:class:`GliderSweep` says what the glider of Sec. 4.2-4.4 of the paper is: the glider mesh
(:func:`geometry.cache.cached_glider_mesh`), the structure with the two rings in the
mixed P2/P1 form (:class:`~vibroacoustic.system.structure.StructuralModel`), and with a
fluid the P2 Helmholtz model with a spherical PML
(:class:`~vibroacoustic.system.acoustic.AcousticModel`) coupled through the wet surface
(:class:`~vibroacoustic.system.coupled.CoupledModel`, Eq. 21); the loads (the drives of
:data:`~vibroacoustic.models.drives.DRIVES` on the ``drive`` face: unit forces along
``x``, ``y``, ``z`` and a unit moment about the axis, ``rx``, each one right-hand side of
the same solve) and the outputs. It hands one
:class:`~vibroacoustic.solve.frequency.FrequencyProblem` per configuration
(:meth:`GliderSweep.problem`) to the sweep engine (:func:`vibroacoustic.solve.frequency.sweep`);
it runs no frequency loop of its own.

The configurations (:mod:`vibroacoustic.models.isolation`) differ only in the materials of
``ring1`` and ``ring2``, which enter the assembled subdomain matrices as scalars, so
everything is assembled once; per configuration the operator is built from the same stored
matrices with that configuration's scalars.

The structure is free (no supports), as in the paper: in vacuo ``K - omega^2 M`` is
singular only at ``omega = 0`` (six rigid-body modes), so any ``f > 0`` is solvable.

Outputs
-------
Each has the drive as its first dimension (``k`` drives):

``accel_vector``
    The area average over ``wing_front`` of the complex acceleration vector
    ``a = -omega^2 u`` (m/s^2, amplitude), shape ``(k, 3)`` per frequency.
``accel``
    A surface average of ``|a|`` over ``wing_front`` (m/s^2), shape ``(k,)``: by default
    the spatial RMS ``sqrt((1/S) \int |a|^2 dS)`` (``surface_average="rms"``), whose
    square is the mean-square acceleration that band (energy) averages add up; with
    ``surface_average="mean_abs"`` the mean magnitude ``(1/S) \int |a| dS``, the
    paper's "acceleration of the front surface of the wing" as this package computed it
    before (:mod:`vibroacoustic.post.acceleration`). Levels and insertion loss use it.
``power``
    With a fluid, the power of the outgoing part of the field on the fluid/PML interface
    (:class:`~vibroacoustic.post.outgoing.OutgoingWavePower`), W, shape ``(k,)``: it leaves
    out what the truncation sends back, which at low frequency (the true power only
    ``~(ka)^3`` of the reactive one) made the wet-surface power negative; with
    ``power_method="wet_surface"``, ``W = 1/2 Re \int_\Gamma p \overline{v_n} dS``
    (:func:`~vibroacoustic.post.power.wet_surface_power`).

Each output also evaluates from reduced coordinates (:mod:`vibroacoustic.post.reduced`),
so a reduced sweep never forms a full solution except for the field snapshots: one VTU
per configuration and drive at the sweep frequency nearest to each requested one
(``DIR/<medium>_<configuration>_<drive>_<f>Hz.vtu``, written atomically).

Memory: before a run the bytes it keeps are estimated (responses per frequency and
configuration, the snapshot solutions) and a request above :data:`MEMORY_FRACTION` of the
available memory is refused, naming the numbers; the factorisation's own memory does not
grow with the number of frequencies and is not part of the estimate.

Resolution: :meth:`GliderSweep.mesh_resolution` judges every element against the waves
that travel in it (:mod:`vibroacoustic.mesh.resolution`: shear in each solid, bending in
the thin walls, the fluid wavelength), 3 quadratic elements per wavelength on its longest
edge. :attr:`GliderSweep.resolved_frequency_hz` is the fluid's rule (the studies blank a
fluid's curves above it), :attr:`GliderSweep.valid_up_to_hz` the lowest of all rules (the
studies mark the band above it on every plot); both are in the metadata.

PML: the coordinate map of :mod:`vibroacoustic.physics.acoustics` with the continuous
profile, exact on the glider's unstructured (and, on ``coarse``, straight-sided) layer.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from geometry import names
from geometry._files import atomic_path
from geometry.fluid import FluidDomain
from geometry.glider import GliderGeometry
from geometry.sizing import MeshSizing

from .. import _validate as check
from ..materials import ALUMINIUM, MEDIA, RUBBER, FluidMaterial, SolidMaterial
from ..physics.box_pml import MIN_LAYER_WAVELENGTHS, BoxPMLProfile
from ..post.acceleration import SURFACE_AVERAGES, SurfaceAcceleration
from ..solve.frequency import (
    Checkpoints,
    Direct,
    Executor,
    FrequencyProblem,
    Reduced,
    SweepResult,
    resolve_method,
    sweep_many,
)
from ..solve.memory import available_memory_bytes, release_freed_memory
from ..system.affine import AffineOperator
from ..system.coupled import COUPLINGS
from .drives import DEFAULT_DRIVES, DRIVES, check_drives, drive_load
from .glider_outputs import POWER_METHODS, GliderOutputs
from .glider_result import GliderSweepResult
from .size_estimate import check_fluid_size
from .isolation import (
    CONFIGURATIONS,
    check_configurations,
    displaced_volume,
    material_map,
    part_properties,
)

if TYPE_CHECKING:
    import distributed

    from geometry.hull_glider import HullGlider

    from ..physics.acoustics import PMLProfile
    from ..system import AcousticModel, CoupledModel
    from ..mesh.resolution import MeshResolution

__all__ = ["DRIVES", "GliderSweep", "GliderSweepResult", "MEMORY_FRACTION", "PAPER_OPTIONS"]

logger = logging.getLogger(__name__)

#: :class:`GliderSweep` keyword arguments of the paper's model (Sec. 4.2-4.4): undamped
#: Table-1 rubber and aluminium, all-aluminium parts, the axial drive only, the mean of
#: ``|a|`` over the wing front. The defaults are the damped (rubber and structure),
#: neutrally buoyant glider driven along x, y and z with the RMS acceleration.
PAPER_OPTIONS: Mapping[str, Any] = MappingProxyType({
    "rubber": RUBBER, "structure_material": ALUMINIUM, "drives": ("x",),
    "surface_average": "mean_abs", "buoyancy": "paper"})
#: Share of the available memory a run may fill with what it keeps; the rest is left for
#: the sparse factorisation.
MEMORY_FRACTION = 0.5
#: Bytes kept per frequency, configuration and drive (|a|, the complex vector, the power,
#: the timings), with headroom for the metadata lists written from them.
_BYTES_PER_RESULT = 256


class GliderSweep:
    """The free glider for several isolation configurations, assembled once.

    Parameters
    ----------
    configuration_names : sequence of str, optional
        Configurations of :data:`vibroacoustic.models.isolation.CONFIGURATIONS` (default all).
    medium : str, optional
        A medium of :data:`vibroacoustic.materials.MEDIA`; ``vacuum`` (default) is the
        paper's "in air": no fluid loading.
    sizing : str or geometry.sizing.MeshSizing, optional
        Mesh preset (``coarse``, ``reference``, ``fine``) or explicit sizing.
    glider : geometry.glider.GliderGeometry or geometry.hull_glider.HullGlider, optional
        Dimensions (default the paper's), or the section placed in a user's hull.
    drives : sequence of str, optional
        Drives of :data:`~vibroacoustic.models.drives.DRIVES` on the ``drive`` face (front
        of the power module), each a right-hand side of the same solve: ``x``, ``y``,
        ``z`` (1 N along that axis, uniform traction; the default is these three) and
        ``rx`` (1 N m about the glider axis).
    surface_average : {"rms", "mean_abs"}, optional
        The surface average of ``|a|`` on the wing front that ``accel`` is (default the
        RMS; see Outputs).
    structure_material, rubber : SolidMaterial, optional
        Passed to :func:`vibroacoustic.models.isolation.material_map` (defaults: Table 1's
        aluminium and the damped Table-1 rubber
        :data:`~vibroacoustic.materials.DAMPED_RUBBER`; ``rubber=RUBBER`` is the paper's
        undamped one).
    buoyancy : {"neutral", "paper"}, optional
        ``neutral`` (default): the power module and the battery are an equivalent solid
        of effective density 778.1 kg/m^3 (the structure's stiffness), so that the section
        (30.5 kg with aluminium rings) weighs the 0.03047 m^3 of water it displaces;
        ``paper``: every part aluminium, 63.1 kg
        (:mod:`vibroacoustic.models.isolation`, "Buoyancy").
    fluid_domain : geometry.fluid.FluidDomain, optional
        Override the fluid sphere (its ``material`` must be the medium's); with
        ``shape="box"`` a box of fluid and a Cartesian PML
        (:mod:`vibroacoustic.physics.box_pml`; it absorbs from
        ``BoxPMLProfile.absorbing_from_hz`` up, see
        :mod:`vibroacoustic.models.band_split`), which needs
        ``power_method="wet_surface"``.
    pml_absorption : float, optional
        One-way PML attenuation, nepers (default 4).
    pml_sublayers : int, optional
        Sub-layers of constant ``sigma`` instead of the continuous profile (default).
    backend : str, optional
        Solver back-end (``auto``, ``mumps``, ``superlu``).
    power_method : {"wet_surface", "outgoing"}, optional
        What the ``power`` output is
        (:data:`~vibroacoustic.models.glider_outputs.POWER_METHODS`): the outgoing-wave
        power on the fluid/PML interface (default), which leaves out the field the
        truncation sends back, or the wet-surface power (docs/low_frequency_power.md).
    coupling : {"two_way", "one_way"}, optional
        How structure and fluid act on each other
        (:class:`~vibroacoustic.system.coupled.CoupledModel`): Eq. (21) (default), or the
        structure radiating into the fluid without its load back (a light fluid).
    cache_dir : path-like, optional
        Mesh cache folder (default :func:`geometry.cache.default_cache_dir`).
    keep_fluid_terms : bool, optional
        Keep the acoustic model's own (unrestricted) terms after the configurations'
        operators are built from them: a design study builds its operators from them
        again (:mod:`vibroacoustic.models.designs`). Default ``False``: they are released
        (a quarter of the live memory after the set-up of the coarse glider's finest air
        band) and assembled again where asked for.
    """

    def __init__(self, configuration_names: Sequence[str] = CONFIGURATIONS,
                 medium: str = "vacuum", sizing: str | MeshSizing = "coarse",
                 glider: GliderGeometry | HullGlider | None = None,
                 drives: Sequence[str] = DEFAULT_DRIVES, *, surface_average: str = "rms",
                 structure_material: SolidMaterial | None = None,
                 rubber: SolidMaterial | None = None, buoyancy: str = "neutral",
                 fluid_domain: FluidDomain | None = None,
                 pml_absorption: float = 4.0, pml_sublayers: int | None = None,
                 backend: str = "auto", power_method: str = "outgoing",
                 coupling: str = "two_way",
                 cache_dir: str | Path | None = None,
                 keep_fluid_terms: bool = False) -> None:
        from geometry.cache import cached_glider_mesh
        from geometry.sizing import sizing_preset

        from ..mesh import load_mesh
        from ..system import StructuralModel

        start = time.perf_counter()
        self.configurations = check_configurations(configuration_names)
        if medium not in MEDIA:
            raise ValueError(f"medium={medium!r} is not allowed: must be one of {list(MEDIA)}")
        self.medium = medium
        self.sizing = sizing_preset(sizing)  # ValueError naming the preset
        from geometry.hull_glider import HullGlider

        if glider is not None and not isinstance(glider, (GliderGeometry, HullGlider)):
            raise ValueError(f"glider of type {type(glider).__name__} is not allowed: must be "
                             "a geometry.GliderGeometry or a geometry.HullGlider")
        self.glider = GliderGeometry() if glider is None else glider
        self.drives = check_drives(drives)
        if surface_average not in SURFACE_AVERAGES:
            raise ValueError(f"surface_average={surface_average!r} is not allowed: must be "
                             f"one of {list(SURFACE_AVERAGES)}")
        self.surface_average = surface_average
        if power_method not in POWER_METHODS:
            raise ValueError(f"power_method={power_method!r} is not allowed: must be one of "
                             f"{list(POWER_METHODS)}")
        self.power_method = power_method
        if coupling not in COUPLINGS:
            raise ValueError(f"coupling={coupling!r} is not allowed: must be one of "
                             f"{list(COUPLINGS)}")
        if coupling != "two_way" and MEDIA[medium] is None:
            raise ValueError(f"coupling={coupling!r} is not allowed with medium='vacuum'")
        self.coupling = coupling
        self.backend = backend
        fluid_material = MEDIA[medium]
        self.fluid_domain: FluidDomain | None
        if fluid_material is None:
            for name, value, unset in (("fluid_domain", fluid_domain, None),
                                       ("pml_absorption", pml_absorption, 4.0),
                                       ("pml_sublayers", pml_sublayers, None)):
                if value != unset:  # options of the fluid: in vacuo they would do nothing
                    raise ValueError(f"{name}={value!r} is not allowed with "
                                     "medium='vacuum': there is no fluid")
            self.fluid_domain = None
        else:
            self.fluid_domain = (FluidDomain(material=fluid_material) if fluid_domain is None
                                 else fluid_domain)
            if self.fluid_domain.material != fluid_material:
                raise ValueError(f"fluid_domain.material={self.fluid_domain.material!r} "
                                 f"differs from medium={medium!r}")
        if self.fluid_domain is not None and self.fluid_domain.shape == "box":
            if pml_sublayers is not None:
                raise ValueError(f"pml_sublayers={pml_sublayers!r} is not allowed with a box "
                                 "fluid domain (its layer's profile is continuous)")
            if power_method == "outgoing":
                raise ValueError("power_method='outgoing' is not allowed with a box fluid "
                                 "domain: the outgoing-wave split needs a sphere in the fluid; "
                                 "use power_method='wet_surface'")
        kwargs: dict[str, SolidMaterial] = {}
        if structure_material is not None:
            kwargs["structure"] = structure_material
        if rubber is not None:
            kwargs["rubber"] = rubber
        self.buoyancy = buoyancy
        self.materials = {c: material_map(c, buoyancy=buoyancy, **kwargs)
                          for c in self.configurations}  # ValueError naming buoyancy
        #: Lower bounds on the fluid's size, checked before meshing (None in vacuo).
        self.size_estimate = (None if self.fluid_domain is None else check_fluid_size(
            self.glider, self.fluid_domain, self.sizing))
        self.mesh_file = cached_glider_mesh(self.glider, fluid=self.fluid_domain,
                                            sizing=self.sizing, cache_dir=cache_dir)
        self.mesh = load_mesh(self.mesh_file)
        self._mesh_time_s = time.perf_counter() - start

        assembly_start = time.perf_counter()
        first = self.materials[self.configurations[0]]
        self.structure = StructuralModel(self.mesh, first, mixed=names.ISOLATOR_VOLUMES)
        self.acoustic: AcousticModel | None = None
        self.coupled: CoupledModel | None = None
        self.pml: PMLProfile | BoxPMLProfile | None = None
        if self.fluid_domain is not None:
            self._build_fluid(pml_absorption, pml_sublayers)
        self.active = self.coupled.dofs if self.coupled is not None else self.structure.dofs
        # The configurations differ only in the rings' materials: their operators share
        # every other term's matrix (the fluid's, restricted to the active unknowns once).
        shared: dict = {}
        fluid_blocks: dict = {}
        # The coupled blocks are restricted before they are embedded (no copy of the
        # fluid's terms over the whole system).
        self.operators: dict[str, AffineOperator] = {
            name: (self.structure.operator(self.materials[name]).submatrix(
                       self.active, self.active, shared) if self.coupled is None else
                   self.coupled.operator(self.materials[name], fluid_blocks,
                                         active=self.active, shared=shared))
            for name in self.configurations
        }
        del shared, fluid_blocks  # the originals: only the restrictions are kept
        if self.acoustic is not None and not keep_fluid_terms:
            # assembled again only where asked for (the iterative solvers' preconditioners)
            self.acoustic.release_terms()
        columns = [drive_load(self.structure, names.DRIVE, d) for d in self.drives]
        if self.coupled is not None:
            columns = [self.coupled.structural_load(c) for c in columns]
        #: The drives' loads in the full numbering, ``(n_full, k)``.
        self.load = np.stack(columns, axis=1)
        self.n_full = int(self.load.shape[0])
        self.response = SurfaceAcceleration(self.mesh, self.structure.facets(names.WING_FRONT))
        self.assembly_time_s = time.perf_counter() - assembly_start
        release_freed_memory()  # the assembly's temporaries, before any factorisation
        self.setup_time_s = time.perf_counter() - start
        logger.info("glider sweep (%s, %s): %d unknowns, set up in %.2f s", medium,
                    list(self.configurations), self.active.size, self.setup_time_s)

    def _build_fluid(self, absorption: float, sublayers: int | None) -> None:
        from ..physics.acoustics import PMLProfile
        from ..system import AcousticModel, CoupledModel

        assert self.fluid_domain is not None
        lower, upper = self.glider.bounding_box
        centre, radius = self.fluid_domain.sphere(lower, upper)
        thickness = self.fluid_domain.pml_thickness
        # AcousticModel checks the nominal radii (or box) against the mesh's PML vertices.
        fluid = self.fluid_domain.material
        if not isinstance(fluid, FluidMaterial):
            raise ValueError(f"fluid_domain.material={fluid!r} is not allowed: the acoustic "
                             "model needs a vibroacoustic.materials.FluidMaterial")
        if self.fluid_domain.shape == "box":
            inner_lower, inner_upper = self.fluid_domain.box(lower, upper)
            # fitted from half the band the layer absorbs in, so it can be checked below it
            self.pml = BoxPMLProfile(inner_lower, inner_upper, thickness, fluid.sound_speed,
                                     absorption=absorption, lowest_frequency_hz=0.5
                                     * MIN_LAYER_WAVELENGTHS * fluid.sound_speed / thickness)
        else:
            self.pml = PMLProfile(radius, thickness, fluid.sound_speed, absorption=absorption,
                                  sublayers=None if sublayers is None else int(sublayers))
        self.centre = tuple(float(c) for c in centre)
        self.acoustic = AcousticModel(self.mesh, fluid, [names.FLUID],
                                      pml_subdomains=[names.PML], pml=self.pml,
                                      centre=centre, pml_outer=names.PML_OUTER)
        self.coupled = CoupledModel(self.structure, self.acoustic, names.WET_SURFACE,
                                    coupling=self.coupling)

    def _pml_report(self) -> dict[str, Any] | None:
        """The PML's parameters for the metadata."""
        if self.pml is None:
            return None
        pml = self.pml
        shape = ({"shape": "box", "lower_m": list(pml.lower), "upper_m": list(pml.upper),
                  "termination": pml.termination,
                  "lowest_frequency_hz": pml.lowest_frequency_hz}
                 if isinstance(pml, BoxPMLProfile) else
                 {"shape": "sphere", "centre_m": list(self.centre),
                  "inner_radius_m": pml.inner_radius, "sublayers": pml.sublayers})
        assert self.acoustic is not None
        stretch = self.acoustic.pml_stretch
        return {**shape, "thickness_m": pml.thickness, "absorption_np": pml.absorption,
                "power": pml.power, "frequency_shift_rad_s": pml.frequency_shift,
                "stretch_nodes": None if stretch is None else int(stretch.nodes.size)}

    @property
    def n_unknowns(self) -> int:
        """Unknowns of the solved system (structure, plus fluid pressure with a fluid)."""
        return int(self.active.size)

    @property
    def resolved_frequency_hz(self) -> float | None:
        """Highest frequency the fluid mesh resolves, Hz (``None`` in vacuo): the ``fluid``
        rule of :meth:`mesh_resolution`, ``c / (n h_max)`` with ``n`` =
        :data:`~vibroacoustic.mesh.resolution.ELEMENTS_PER_WAVELENGTH` quadratic elements
        per wavelength on the longest edge ``h_max`` of any fluid or PML element (m).
        The studies blank a fluid's curves above it."""
        if self.acoustic is None or self.fluid_domain is None:
            return None
        return float(self.mesh_resolution().rules["fluid"])

    @property
    def valid_up_to_hz(self) -> float:
        """Highest frequency every rule of :meth:`mesh_resolution` holds to (structure and
        fluid), Hz: the numbers above it are not mesh-resolved."""
        return float(self.mesh_resolution().resolved_frequency_hz)

    def mesh_resolution(self) -> MeshResolution:
        """Per-element resolution rules of the mesh
        (:func:`vibroacoustic.mesh.resolution.mesh_resolution`: shear in every solid,
        bending in the thin walls, the fluid), each part judged with its softest material
        over this sweep's configurations (the rubber where a ring is rubber in any).
        Computed once per sweep and recorded in :meth:`metadata`."""
        from ..mesh.resolution import mesh_resolution

        known_resolution: MeshResolution | None = getattr(self, "_mesh_resolution", None)
        if known_resolution is not None:
            return known_resolution
        softest: dict[str, SolidMaterial] = {}
        for mats in self.materials.values():
            for volume, material in mats.items():
                known = softest.get(volume)
                if known is None or material.shear_wave_speed < known.shear_wave_speed:
                    softest[volume] = material
        fluid: dict[str, Any] = {}
        if self.fluid_domain is not None:
            fluid = {"fluid": self.fluid_domain.material,
                     "fluid_subdomains": (names.FLUID, names.PML)}
        resolution = mesh_resolution(self.mesh, softest,
                                     wall_thickness=self.glider.thin_walls, **fluid)
        self._mesh_resolution = resolution
        return resolution

    def output_rows(self) -> np.ndarray:
        """Rows of the solved system (active numbering) that the wing response reads."""
        inverse = -np.ones(self.n_full, dtype=np.int64)
        inverse[self.active] = np.arange(self.active.size)
        rows = inverse[np.unique(self.response.basis.element_dofs)]
        return rows[rows >= 0]

    def problem(self, configuration: str) -> FrequencyProblem:
        """The frequency problem of one configuration: its operator on the active unknowns,
        the drives' loads ``(n, k)`` (one drive: a vector ``(n,)``, the same column) and
        the outputs ``accel_vector``, ``accel`` (and ``power``), each with the drive as
        its first dimension."""
        if configuration not in self.operators:
            raise ValueError(f"configuration={configuration!r} is not in this sweep: it has "
                             f"{list(self.configurations)}")
        outputs = GliderOutputs(self.n_full, self.active, self.response, self.coupled,
                                self.surface_average, self.power_method)
        load = self.load[self.active]
        return FrequencyProblem(self.operators[configuration],
                                load[:, 0] if load.shape[1] == 1 else load,
                                outputs.outputs(self.output_rows()),
                                name=f"{self.medium}-{configuration}")

    def estimated_run_bytes(self, n_frequencies: int, n_configurations: int,
                            n_snapshots: int = 0) -> int:
        """Bytes a run keeps: responses per frequency, configuration and drive, the
        solutions at the snapshot frequencies, plus the largest snapshot being written,
        bytes."""
        n_vertices = int(self.mesh.t.max()) + 1
        per_snapshot = n_vertices * 8 * (3 + 6 + 3) * 2 + int(self.mesh.t.size) * 8 * 2
        solutions = n_snapshots * self.load.size * 16  # kept until they are written
        return int(n_frequencies * n_configurations * len(self.drives) * _BYTES_PER_RESULT
                   + solutions + (per_snapshot if n_snapshots else 0))

    def _check_memory(self, n_frequencies: int, n_configurations: int, n_snapshots: int
                      ) -> int:
        estimate = self.estimated_run_bytes(n_frequencies, n_configurations, n_snapshots)
        limit = int(MEMORY_FRACTION * available_memory_bytes())
        if estimate > limit:
            raise ValueError(
                f"frequencies_hz with {n_frequencies} frequencies is not allowed: the run "
                f"would keep about {estimate} bytes ({n_configurations} configuration(s), "
                f"{n_snapshots} snapshot(s)), more than the limit of {limit} bytes "
                f"({MEMORY_FRACTION:g} of the available memory); sweep fewer frequencies "
                "or split the sweep")
        return estimate

    def _snapshot_indices(self, freqs: np.ndarray, snapshots_hz: Any,
                          snapshot_dir: str | Path | None) -> dict[int, list[float]]:
        """Sweep index -> the requested snapshot frequencies nearest to it."""
        if snapshots_hz is None:
            return {}
        wanted = check.positive_array("snapshots_hz", snapshots_hz)
        if snapshot_dir is None:
            raise ValueError(f"snapshot_dir=None is not allowed with snapshots_hz="
                             f"{wanted.tolist()!r}: give the folder to write the VTU files to")
        out: dict[int, list[float]] = {}
        for f in wanted:
            out.setdefault(int(np.argmin(np.abs(freqs - f))), []).append(float(f))
        return out

    def _write_snapshots(self, folder: Path, name: str, freq: float, x_active: np.ndarray
                         ) -> list[Path]:
        """One VTU per drive of the solution ``x_active`` (``(n,)`` or ``(n, k)``)."""
        from ..post.vtu import write_vtu

        x_active = np.asarray(x_active).reshape(self.active.size, -1)
        folder.mkdir(parents=True, exist_ok=True)
        written = []
        for j, drive in enumerate(self.drives):
            x = np.zeros(self.n_full, dtype=complex)
            x[self.active] = x_active[:, j]
            u = x[:self.structure.basis.N]
            p = None if self.coupled is None else self.coupled.split(x)[1]
            target = folder / f"{self.medium}_{name}_{drive}_{freq:g}Hz.vtu"
            with atomic_path(target) as tmp:
                write_vtu(tmp, self.mesh, displacement=u, pressure=p)
            written.append(target)
        return written

    def run(self, frequencies_hz: Sequence[float] | np.ndarray, progress: bool = True,
            configurations: Sequence[str] | None = None, *,
            snapshots_hz: Sequence[float] | None = None,
            snapshot_dir: str | Path | None = None, method: str = "auto",
            tol: float = 1e-3, checkpoint_dir: str | Path | None = None,
            scheduler: str | distributed.Client | None = None,
            n_workers: int | None = None) -> GliderSweepResult:
        """Solve every configuration (or those given) at every frequency.

        Parameters
        ----------
        frequencies_hz : sequence of float
            Frequencies, Hz (each > 0; the structure is free, so ``f = 0`` is singular).
        progress : bool, optional
            Progress bars and one log line per expansion point.
        configurations : sequence of str, optional
            A subset of the sweep's configurations (default all of them).
        snapshots_hz : sequence of float, optional
            Write field snapshots (VTU) at the sweep frequencies nearest to these, Hz.
        snapshot_dir : path-like, optional
            Folder for the snapshots (needed with ``snapshots_hz``).
        method : {"auto", "direct", "reduced"}, optional
            The sweep engine's method (:mod:`vibroacoustic.solve.frequency`): ``direct``
            factorises at every frequency; ``reduced`` is the error-controlled
            reduced-order sweep with its indicator weighted to the wing's unknowns;
            ``auto`` (default) reduced above
            :data:`~vibroacoustic.solve.frequency.REDUCED_ABOVE` frequencies.
        tol : float, optional
            Tolerance of the reduced sweep's indicator (default 1e-3).
        checkpoint_dir : path-like, optional
            Folder of the sweeps' checkpoints, one sub-folder per method, medium,
            configuration and fingerprint of the inputs
            (``<method>-<medium>-<configuration>-<16 hex digits>``): a run killed and
            started again continues, and a configuration already finished (by this or
            another study with the same inputs) is read back. Bit-identical results.
        scheduler, n_workers : optional
            With either, the configurations run as tasks of
            :class:`~vibroacoustic.solve.frequency.Executor` (a local cluster of
            ``n_workers`` processes, or a running Dask cluster at ``scheduler``; the
            checkpoint and snapshot folders must then be on a shared file system).
            Default: one configuration after another in this process.

        Returns
        -------
        GliderSweepResult
            ``metadata["snapshots"]`` lists the files written.
        """
        freqs = check.positive_array("frequencies_hz", frequencies_hz)
        chosen = self.configurations if configurations is None else \
            check_configurations(configurations)
        missing = [c for c in chosen if c not in self.configurations]
        if missing:
            raise ValueError(f"configuration(s) {missing} are not in this sweep: it has "
                             f"{list(self.configurations)}")
        if method not in ("auto", "direct", "reduced"):
            raise ValueError(f"method={method!r} is not allowed: must be 'auto', 'direct' or "
                             "'reduced'")
        tol = check.positive("tol", tol)
        snap_at = self._snapshot_indices(freqs, snapshots_hz, snapshot_dir)
        estimate = self._check_memory(freqs.size, len(chosen), len(snap_at) * len(chosen))
        resolution = None
        if self.acoustic is not None:  # warns (naming the number) below 3 P2 elements/wavelength
            resolution = float(self.acoustic.check_resolution(freqs))
        run_start = time.perf_counter()
        problems = [self.problem(c) for c in chosen]
        kind = resolve_method(method, problems[0], freqs.size).kind
        engine_method = (Reduced(tol=tol, backend=self.backend) if kind == "reduced"
                         else Direct(backend=self.backend))
        stores = (None if checkpoint_dir is None else
                  [Checkpoints(checkpoint_dir, f"{self.medium}-{c}") for c in chosen])
        executor = None if scheduler is None and n_workers is None else \
            Executor(scheduler, n_workers)
        results, parallel = sweep_many(problems, freqs, engine_method, stores=stores,
                                       executor=executor, keep_solutions=sorted(snap_at),
                                       progress=progress)
        snapshots: list[dict[str, Any]] = []
        if snapshot_dir is not None:
            for name, res in zip(chosen, results):
                for i, x in sorted(res.solutions.items()):
                    paths = self._write_snapshots(Path(snapshot_dir), name, float(freqs[i]), x)
                    snapshots += [{"requested_hz": snap_at[i], "frequency_hz": float(freqs[i]),
                                   "configuration": name, "drive": drive, "path": str(path)}
                                  for drive, path in zip(self.drives, paths)]
        wall = time.perf_counter() - run_start
        metadata = self.metadata()
        metadata["frequencies_hz"] = freqs.tolist()
        metadata["parameters"]["configurations_run"] = list(chosen)
        metadata["elements_per_wavelength_at_max_frequency"] = resolution
        metadata["resolved_frequency_hz"] = self.resolved_frequency_hz
        metadata["valid_up_to_hz"] = self.valid_up_to_hz
        metadata["snapshots"] = snapshots
        metadata["memory"] = {"estimate_bytes": estimate,
                              "fraction_of_available_allowed": MEMORY_FRACTION}
        metadata["method"] = kind
        if kind == "reduced":
            metadata["reduced"] = {c: r.metadata["reduced"] for c, r in zip(chosen, results)}
        metadata["parallel"] = parallel
        metadata["solver"] = _solver_metadata(chosen, results)
        metadata["wall_time_s"] = {"setup": round(self.setup_time_s, 3), "run": round(wall, 3),
                                   "per_frequency": round(wall / freqs.size, 3)}
        k = len(self.drives)
        power: dict[str, np.ndarray] = (
            {c: np.asarray(r["power"], dtype=float).reshape(freqs.size, k)
             for c, r in zip(chosen, results)} if self.coupled is not None else {})
        return GliderSweepResult(
            self.medium, freqs,
            {c: np.asarray(r["accel"], dtype=float).reshape(freqs.size, k)
             for c, r in zip(chosen, results)},
            {c: np.asarray(r["accel_vector"]).reshape(freqs.size, k, 3)
             for c, r in zip(chosen, results)},
            power, metadata, drives=self.drives)

    def buoyancy_report(self) -> dict[str, Any]:
        """Mass and displaced water of the section: the CAD masses of each configuration
        (:func:`~vibroacoustic.models.isolation.part_properties`) and the mesh's
        (``t^T M t``, ``t`` a rigid translation), kg; the volume the wet surface encloses
        (:func:`~vibroacoustic.models.isolation.displaced_volume`, m^3) and its mass of
        :data:`~vibroacoustic.materials.WATER`, kg."""
        from ..materials import WATER

        volume = displaced_volume(self.glider)
        translation = self.structure.rigid_body_modes()[:, 0]
        return {
            "choice": self.buoyancy,
            "displaced_volume_m3": volume,
            "displaced_water_mass_kg": WATER.density * volume,
            "water_density_kg_m3": WATER.density,
            "mass_kg": {c: sum(p.mass for p in part_properties(
                self.glider, materials=mats).values()) for c, mats in self.materials.items()},
            "mesh_mass_kg": {c: float(translation @ (self.structure.mass(mats) @ translation))
                             for c, mats in self.materials.items()},
        }

    def parts_report(self) -> dict[str, dict[str, Any]]:
        """Every structural part's volume and centre of mass from the CAD solids
        (:func:`geometry.glider.part_geometry`) and from the mesh's tetrahedra (by
        quadrature), and its mass per configuration (CAD volume times density): what the
        mesh keeps of each part."""
        from geometry.glider import part_geometry

        from ..mesh import subdomain_centroids, subdomain_volumes

        cad = part_geometry(self.glider)
        volumes = subdomain_volumes(self.mesh)
        centres = subdomain_centroids(self.mesh)
        return {name: {"cad_volume_m3": part.volume, "mesh_volume_m3": volumes[name],
                       "mesh_to_cad": volumes[name] / part.volume,
                       "cad_centre_m": [float(c) for c in part.centre_of_gravity],
                       "mesh_centre_m": list(centres[name]),
                       "mass_kg": {c: mats[name].density * part.volume
                                   for c, mats in self.materials.items()}}
                for name, part in cad.items()}

    def metadata(self) -> dict[str, Any]:
        """Parameters, mesh, DOF counts and assembly times (no solver data)."""
        from ..results import package_versions

        mesh = self.mesh
        acoustic = self.acoustic
        return {
            "parameters": {
                "configurations": list(self.configurations), "medium": self.medium,
                "sizing": dataclasses.asdict(self.sizing),
                "glider": dataclasses.asdict(self.glider),
                "drives": {d: {"load": DRIVES[d].describe(), "kind": DRIVES[d].kind,
                               "direction": list(DRIVES[d].direction),
                               "magnitude": DRIVES[d].magnitude, "unit": DRIVES[d].unit}
                           for d in self.drives},
                "load_surface": names.DRIVE,
                "response_surface": names.WING_FRONT,
                "surface_average": self.surface_average,
                "power_method": self.power_method, "power": POWER_METHODS[self.power_method],
                "coupling": self.coupling,
                "response": (SURFACE_AVERAGES[self.surface_average] + " (accel); area "
                             "average of the complex vector a = -omega^2 u (accel_vector)"),
                "materials": {c: {v: dataclasses.asdict(m) for v, m in mats.items()}
                              for c, mats in self.materials.items()},
                "buoyancy": self.buoyancy_report(),
                "parts": self.parts_report(),
                "fluid_domain": (None if self.fluid_domain is None
                                 else dataclasses.asdict(self.fluid_domain)),
                "pml": self._pml_report(),
            },
            "mesh_resolution": self.mesh_resolution().as_dict(),
            "mesh": {"file": str(self.mesh_file), "cell_type": type(mesh).__name__,
                     "n_elements": int(mesh.nelements), "n_vertices": int(mesh.p.shape[1]),
                     "volumes": {k: int(len(v)) for k, v in mesh.subdomains.items()
                                 if not k.startswith("gmsh:")}},
            "dofs": {"structure": int(self.structure.dofs.size),
                     "fluid": 0 if acoustic is None else int(acoustic.dofs.size),
                     "unknowns": self.n_unknowns},
            # the lower bounds checked before meshing, against the counts above
            "fluid_size_estimate": (None if self.size_estimate is None
                                    else dataclasses.asdict(self.size_estimate)),
            "assembly_time_s": round(self.assembly_time_s, 3),
            "mesh_time_s": round(self._mesh_time_s, 3),
            "versions": package_versions(),
        }


def _solver_metadata(chosen: Sequence[str], results: Sequence[SweepResult]) -> dict[str, Any]:
    """Back-end, options, size, versions and whether MUMPS kept its factors out of core
    (``None`` for SuperLU) of the last configuration's (last) factorisation, and each
    configuration's factorisation times (s)."""
    last = results[-1].metadata["solver"]
    times = {}
    for name, result in zip(chosen, results):
        if "reduced" in result.metadata:
            times[name] = list(result.metadata["reduced"]["factor_time_s"])
        else:
            times[name] = [round(float(t), 4) for t in result.timings["factor_time_s"]]
    return {"backend": last.get("backend"), "options": last.get("options"),
            "n": last.get("n"), "nnz": last.get("nnz"), "factor_time_s": times,
            "out_of_core": last.get("out_of_core"), "versions": last.get("versions")}
