r"""The glider study's core: one mesh, one assembly, three isolation configurations.

:class:`GliderSweep` joins the pieces of Sec. 4.2-4.4 of the paper: the glider mesh
(:func:`geometry.cache.cached_glider_mesh`), the structure with the two rings in the
mixed P2/P1 form (:class:`~vibroacoustic.system.structure.StructuralModel`), and with a
fluid the P2 Helmholtz model with a spherical PML
(:class:`~vibroacoustic.system.acoustic.AcousticModel`) coupled through the wet surface
(:class:`~vibroacoustic.system.coupled.CoupledModel`, Eq. 21).

The three configurations differ only in the materials of ``ring1`` and ``ring2``
(:func:`geometry.glider.material_map`), which enter the assembled subdomain matrices as
scalars. So everything is assembled once; per configuration the operator is the coupled
one of Eq. (21) with a fluid (``K_c - omega^2 M_c`` in vacuo) built from the same stored
matrices with that configuration's scalars, ``K_c, M_c`` the structure's stiffness and mass
for configuration ``c`` (the differences live on the ring blocks only). Per frequency
the sweep evaluates ``A_c(omega)`` (a weighted sum of stored arrays), factorises it and
solves: no finite-element assembly in the frequency loop.

The structure is free (no supports), as in the paper: in vacuo ``K - omega^2 M`` is
singular only at ``omega = 0`` (six rigid-body modes), so any ``f > 0`` is solvable; the
tests use ``f >= 10 Hz``.

Responses
---------
``accel_vector``
    The area average over ``wing_front`` of the complex acceleration vector
    ``a = -omega^2 u`` (m/s^2, amplitude), shape ``(3,)`` per frequency: phase-aware,
    for closed-form checks (a free rigid body has ``a = F / m``).
``accel``
    The area average of ``|a| = omega^2 |u|`` over ``wing_front`` (m/s^2): the scalar of
    the paper's "acceleration of the front surface of the wing", and the same quantity
    as :mod:`vibroacoustic.case` writes (``<surface>_accel_ms2``). Levels and insertion
    loss use this one.
``power``
    With a fluid, ``W = 1/2 Re \int_\Gamma p \overline{v_n} dS`` on the wet surface
    (:func:`~vibroacoustic.post.power.wet_surface_power`), W.

PML on the glider mesh
----------------------
The PML profile is piecewise constant in ``sublayers`` radial sub-layers, and each PML
element gets the ``sigma`` of the sub-layer that holds its centroid radius. On the sphere
test meshes each sub-layer is one structured element layer, so that is exact; the glider's
PML is unstructured (gmsh's layers are not aligned with the sub-layer edges) and, on the
coarse preset, one element thick, so the assignment there is approximate. The default
``pml_sublayers`` is the sizing's ``pml_layers``.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from . import _validate as check
from .conventions import (
    acceleration_level_db,
    angular_frequency,
    insertion_loss_db,
    sound_power_level_db,
)
from .materials import AIR, WATER, FluidMaterial, SolidMaterial
from .solve.direct import factorize
from .system.affine import AffineOperator

__all__ = ["GliderSweep", "GliderSweepResult", "CONFIGURATIONS", "MEDIA"]

logger = logging.getLogger(__name__)

#: Isolation configurations, in the paper's order (reference first).
CONFIGURATIONS: tuple[str, ...] = ("none", "single_stage", "two_stage")
#: Media: ``vacuum`` is the paper's "in air" (no fluid loading); ``air`` and ``water``
#: are fluids around the glider.
MEDIA: dict[str, FluidMaterial | None] = {"vacuum": None, "water": WATER, "air": AIR}
#: The configuration insertion loss is measured against.
REFERENCE_CONFIGURATION = "none"


@dataclass(frozen=True)
class GliderSweepResult:
    """What :meth:`GliderSweep.run` returns.

    Attributes
    ----------
    medium : str
    freq_hz : ndarray, shape (n,)
    accel : dict of str to ndarray (n,)
        Area-averaged ``|a|`` on ``wing_front`` per configuration, m/s^2.
    accel_vector : dict of str to ndarray (n, 3), complex
        Area-averaged complex acceleration vector on ``wing_front``, m/s^2.
    power : dict of str to ndarray (n,)
        Radiated sound power through the wet surface, W (empty in vacuo).
    metadata : dict
    """

    medium: str
    freq_hz: np.ndarray
    accel: Mapping[str, np.ndarray]
    accel_vector: Mapping[str, np.ndarray]
    power: Mapping[str, np.ndarray] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def configurations(self) -> tuple[str, ...]:
        return tuple(self.accel)

    def _check(self, configuration: str) -> None:
        if configuration not in self.accel:
            raise ValueError(f"configuration={configuration!r} is not in this result: it has "
                             f"{list(self.accel)}")

    def acceleration_level_db(self, configuration: str) -> np.ndarray:
        """``20 lg(a / 1e-6 m/s^2)`` of the area-averaged ``|a|``, dB."""
        self._check(configuration)
        return acceleration_level_db(self.accel[configuration])

    def sound_power_level_db(self, configuration: str) -> np.ndarray:
        """``10 lg(W / 1e-12 W)``, dB (``nan`` where ``W <= 0``)."""
        self._check(configuration)
        if configuration not in self.power:
            raise ValueError(f"no sound power in medium={self.medium!r} (in vacuo nothing "
                             "radiates)")
        w = np.asarray(self.power[configuration], float)
        return np.where(w > 0, sound_power_level_db(np.where(w > 0, w, 1.0)), np.nan)

    def insertion_loss_db(self, configuration: str,
                          reference: str = REFERENCE_CONFIGURATION) -> np.ndarray:
        """Eq. (24) on the wing acceleration: ``20 lg(a / a_ref)``, dB (negative: the
        isolation helps)."""
        self._check(configuration)
        self._check(reference)
        return insertion_loss_db(self.accel[configuration], self.accel[reference])

    def power_insertion_loss_db(self, configuration: str,
                                reference: str = REFERENCE_CONFIGURATION) -> np.ndarray:
        """Insertion loss on the radiated power, ``10 lg(W / W_ref)`` (= ``20 lg`` of the
        amplitude ``sqrt W``, i.e. the difference of sound power levels), dB."""
        self._check(configuration)
        self._check(reference)
        if not self.power:
            raise ValueError(f"no sound power in medium={self.medium!r}")
        return insertion_loss_db(np.sqrt(np.abs(self.power[configuration])),
                                 np.sqrt(np.abs(self.power[reference])))


def _configurations(names: Iterable[str]) -> tuple[str, ...]:
    if isinstance(names, str):
        names = (names,)
    out = tuple(names)
    if not out:
        raise ValueError("configuration_names=() is not allowed: give at least one of "
                         f"{list(CONFIGURATIONS)}")
    for name in out:
        if name not in CONFIGURATIONS:
            raise ValueError(f"configuration={name!r} is not allowed: must be one of "
                             f"{list(CONFIGURATIONS)}")
    if len(set(out)) != len(out):
        raise ValueError(f"configuration_names={list(out)!r} is not allowed: a name is repeated")
    return out


def _frequencies(frequencies_hz: Any) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"frequencies_hz={frequencies_hz!r} is not allowed: give a non-empty "
                         "1-D list of frequencies > 0 Hz")
    return check.positive_array("frequencies_hz", arr)


class GliderSweep:
    """Harmonic response of the free glider for several isolation configurations.

    Parameters
    ----------
    configuration_names : sequence of str, optional
        Any of ``"none"``, ``"single_stage"``, ``"two_stage"`` (default all three).
    medium : {"vacuum", "water", "air"}, optional
        ``vacuum`` (default) is the paper's "in air": no fluid loading.
    sizing : str or geometry.sizing.MeshSizing, optional
        Mesh preset (``coarse``, ``reference``, ``fine``) or explicit sizing.
    glider : geometry.glider.GliderGeometry, optional
        Dimensions (default the paper's).
    force : 3-vector, optional
        Total harmonic force on the ``drive`` face (front of the power module), N,
        spread as uniform traction; default 1 N along the glider axis ``x``.
    structure_material, rubber : SolidMaterial, optional
        Passed to :func:`geometry.glider.material_map` (defaults: Table 1).
    fluid_domain : geometry.fluid.FluidDomain, optional
        Override the fluid sphere (its ``material`` must be the medium's).
    pml_absorption : float, optional
        One-way PML attenuation, nepers (default 4).
    pml_sublayers : int, optional
        PML sub-layers of constant ``sigma`` (default the sizing's ``pml_layers``).
    backend : str, optional
        Solver back-end for :func:`vibroacoustic.solve.factorize` (``auto``, ``mumps``,
        ``superlu``).
    cache_dir : path-like, optional
        Mesh cache folder (default :func:`geometry.cache.default_cache_dir`).
    """

    def __init__(self, configuration_names: Sequence[str] = CONFIGURATIONS,
                 medium: str = "vacuum", sizing: Any = "coarse", glider: Any = None,
                 force: Sequence[float] = (1.0, 0.0, 0.0), *,
                 structure_material: SolidMaterial | None = None,
                 rubber: SolidMaterial | None = None, fluid_domain: Any = None,
                 pml_absorption: float = 4.0, pml_sublayers: int | None = None,
                 backend: str = "auto", cache_dir: str | Path | None = None) -> None:
        from geometry import names
        from geometry.cache import cached_glider_mesh
        from geometry.fluid import FluidDomain
        from geometry.glider import GliderGeometry, material_map
        from geometry.sizing import sizing_preset

        from .mesh import load_mesh
        from .post.acceleration import SurfaceAcceleration
        from .system import StructuralModel

        start = time.perf_counter()
        self.configurations = _configurations(configuration_names)
        if medium not in MEDIA:
            raise ValueError(f"medium={medium!r} is not allowed: must be one of {list(MEDIA)}")
        self.medium = medium
        self.sizing = sizing_preset(sizing)  # ValueError naming the preset
        self.glider = GliderGeometry() if glider is None else glider
        f = np.asarray(force, dtype=float)
        if f.shape != (3,) or not np.all(np.isfinite(f)) or not np.any(f):
            raise ValueError(f"force={force!r} is not allowed: must be 3 finite numbers, not "
                             "all zero (N)")
        self.force = f
        self.backend = backend
        fluid_material = MEDIA[medium]
        if fluid_material is None:
            if fluid_domain is not None:
                raise ValueError("fluid_domain is not allowed with medium='vacuum'")
            self.fluid_domain = None
        else:
            self.fluid_domain = (FluidDomain(material=fluid_material) if fluid_domain is None
                                 else fluid_domain)
            if self.fluid_domain.material != fluid_material:
                raise ValueError(f"fluid_domain.material={self.fluid_domain.material!r} "
                                 f"differs from medium={medium!r}")
        kwargs = {}
        if structure_material is not None:
            kwargs["structure"] = structure_material
        if rubber is not None:
            kwargs["rubber"] = rubber
        self.materials = {c: material_map(c, **kwargs) for c in self.configurations}

        self.mesh_file = cached_glider_mesh(self.glider, fluid=self.fluid_domain,
                                            sizing=self.sizing, cache_dir=cache_dir)
        self.mesh = load_mesh(self.mesh_file)
        mesh_time = time.perf_counter() - start

        assembly_start = time.perf_counter()
        first = self.materials[self.configurations[0]]
        self.structure = StructuralModel(self.mesh, first, mixed=names.ISOLATOR_VOLUMES)
        self.acoustic = self.coupled = self.pml = None
        if self.fluid_domain is not None:
            self._build_fluid(names, pml_absorption, pml_sublayers)
        self.active = self.coupled.dofs if self.coupled is not None else self.structure.dofs
        model = self.coupled if self.coupled is not None else self.structure
        # Each configuration's operator re-uses every assembled matrix: only the ring
        # materials' scalars differ.
        self.operators: dict[str, AffineOperator] = {
            name: model.operator(self.materials[name]).submatrix(self.active, self.active)
            for name in self.configurations
        }
        load = self.structure.surface_load(names.DRIVE, self.force)
        self.load = self.coupled.structural_load(load) if self.coupled is not None else load
        self.response = SurfaceAcceleration(self.mesh, self.structure.facets(names.WING_FRONT))
        self.assembly_time_s = time.perf_counter() - assembly_start
        self.setup_time_s = time.perf_counter() - start
        self._mesh_time_s = mesh_time
        logger.info("glider sweep (%s, %s): %d unknowns, set up in %.2f s", medium,
                    list(self.configurations), self.active.size, self.setup_time_s)

    def _build_fluid(self, names: Any, absorption: float, sublayers: int | None) -> None:
        from .physics.acoustics import PMLProfile
        from .system import AcousticModel, CoupledModel

        lower, upper = self.glider.bounding_box
        centre, radius = self.fluid_domain.sphere(lower, upper)
        thickness = self.fluid_domain.pml_thickness
        # The mesh's sphere is polygonal: check the nominal radii against its vertices.
        pml_vertices = np.unique(self.mesh.t[:, self.mesh.subdomains[names.PML]])
        r = np.linalg.norm(self.mesh.p[:, pml_vertices] - np.asarray(centre)[:, None], axis=0)
        if abs(r.min() - radius) > 0.05 * thickness or \
                abs(r.max() - radius - thickness) > 0.05 * thickness:
            raise RuntimeError(f"the mesh's PML spans r = {r.min():.4g} .. {r.max():.4g} m, "
                               f"expected {radius:.4g} .. {radius + thickness:.4g} m")
        n_sub = self.sizing.pml_layers if sublayers is None else sublayers
        fluid = self.fluid_domain.material
        self.pml = PMLProfile(radius, thickness, fluid.sound_speed, absorption=absorption,
                              sublayers=int(n_sub))
        self.centre = tuple(float(c) for c in centre)
        self.acoustic = AcousticModel(self.mesh, fluid, [names.FLUID],
                                      pml_subdomains=[names.PML], pml=self.pml,
                                      centre=centre, pml_outer=names.PML_OUTER)
        self.coupled = CoupledModel(self.structure, self.acoustic, names.WET_SURFACE)

    @property
    def n_unknowns(self) -> int:
        """Unknowns of the solved system (structure, plus fluid pressure with a fluid)."""
        return int(self.active.size)

    def run(self, frequencies_hz: Sequence[float], progress: bool = True,
            configurations: Sequence[str] | None = None) -> GliderSweepResult:
        """Solve every configuration (or those given) at every frequency.

        Parameters
        ----------
        frequencies_hz : sequence of float
            Frequencies, Hz (each > 0; the structure is free, so ``f = 0`` is singular).
        progress : bool, optional
            Show a progress bar over the frequencies.
        configurations : sequence of str, optional
            A subset of the sweep's configurations (default all of them).

        Returns
        -------
        GliderSweepResult
        """
        from .post.power import wet_surface_power

        freqs = _frequencies(frequencies_hz)
        chosen = self.configurations if configurations is None else \
            _configurations(configurations)
        missing = [c for c in chosen if c not in self.configurations]
        if missing:
            raise ValueError(f"configuration(s) {missing} are not in this sweep: it has "
                             f"{list(self.configurations)}")
        resolution = None
        if self.acoustic is not None:  # warns (naming the number) below 3 P2 elements/wavelength
            resolution = float(self.acoustic.check_resolution(freqs))
        run_start = time.perf_counter()
        n_f = freqs.size
        accel = {c: np.zeros(n_f) for c in chosen}
        vector = {c: np.zeros((n_f, 3), complex) for c in chosen}
        power = {c: np.zeros(n_f) for c in chosen} if self.coupled is not None else {}
        factor_times: dict[str, list[float]] = {c: [] for c in chosen}
        solver_meta: dict[str, Any] = {}
        n = self.load.size
        steps = tqdm(enumerate(freqs), total=freqs.size, desc=f"glider {self.medium}",
                     unit="f", disable=not progress, leave=False)
        for i, freq in steps:
            omega = float(angular_frequency(freq))
            for name in chosen:
                t0 = time.perf_counter()
                lu = factorize(self.operators[name](omega), backend=self.backend)
                x = np.zeros(n, dtype=complex)
                x[self.active] = lu.solve(self.load[self.active])
                solver_meta = lu.metadata
                factor_times[name].append(lu.factor_time_s)
                vector[name][i], accel[name][i] = self.response(x, omega)
                if self.coupled is not None:
                    power[name][i] = wet_surface_power(self.coupled, x, omega)
                logger.debug("%s %s %g Hz: |a| = %.4g m/s^2%s (%.2f s)", self.medium,
                             name, freq, accel[name][i],
                             f", W = {power[name][i]:.4g} W" if power else "",
                             time.perf_counter() - t0)
        wall = time.perf_counter() - run_start
        metadata = self.metadata()
        metadata["frequencies_hz"] = freqs.tolist()
        metadata["parameters"]["configurations_run"] = list(chosen)
        metadata["elements_per_wavelength_at_max_frequency"] = resolution
        metadata["solver"] = {
            "backend": solver_meta.get("backend"), "options": solver_meta.get("options"),
            "n": solver_meta.get("n"), "nnz": solver_meta.get("nnz"),
            "factor_time_s": {c: [round(t, 4) for t in ts] for c, ts in factor_times.items()},
            "versions": solver_meta.get("versions")}
        metadata["wall_time_s"] = {"setup": round(self.setup_time_s, 3), "run": round(wall, 3),
                                   "per_frequency": round(wall / n_f, 3)}
        return GliderSweepResult(self.medium, freqs, accel, vector, power, metadata)

    def metadata(self) -> dict[str, Any]:
        """Parameters, mesh, DOF counts and assembly times (no solver data)."""
        from .results import package_versions

        mesh = self.mesh
        acoustic = self.acoustic
        return {
            "parameters": {
                "configurations": list(self.configurations), "medium": self.medium,
                "sizing": dataclasses.asdict(self.sizing),
                "glider": dataclasses.asdict(self.glider),
                "force_n": self.force.tolist(), "load_surface": "drive",
                "response_surface": "wing_front",
                "response": "area average of |a| = omega^2 |u| (accel); of the complex "
                            "vector a = -omega^2 u (accel_vector)",
                "materials": {c: {v: dataclasses.asdict(m) for v, m in mats.items()}
                              for c, mats in self.materials.items()},
                "fluid_domain": (None if self.fluid_domain is None
                                 else dataclasses.asdict(self.fluid_domain)),
                "pml": (None if self.pml is None else {
                    "centre_m": list(self.centre), "inner_radius_m": self.pml.inner_radius,
                    "thickness_m": self.pml.thickness, "absorption_np": self.pml.absorption,
                    "power": self.pml.power, "sublayers": self.pml.sublayers,
                    "frequency_shift_rad_s": self.pml.frequency_shift,
                    "sigma_assignment": "per element by centroid radius (approximate on "
                                        "the unstructured glider PML)"}),
            },
            "mesh": {"file": str(self.mesh_file), "cell_type": type(mesh).__name__,
                     "n_elements": int(mesh.nelements), "n_vertices": int(mesh.p.shape[1]),
                     "volumes": {k: int(len(v)) for k, v in mesh.subdomains.items()
                                 if not k.startswith("gmsh:")}},
            "dofs": {"structure": int(self.structure.dofs.size),
                     "fluid": 0 if acoustic is None else int(acoustic.dofs.size),
                     "unknowns": self.n_unknowns},
            "assembly_time_s": round(self.assembly_time_s, 3),
            "mesh_time_s": round(self._mesh_time_s, 3),
            "versions": package_versions(),
        }

