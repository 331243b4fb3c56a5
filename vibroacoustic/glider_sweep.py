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

Field snapshots
---------------
``run(..., snapshots_hz=[500, 1000], snapshot_dir=DIR)`` writes, at the sweep frequency
nearest to each requested one, one VTU per configuration
(``DIR/<medium>_<configuration>_<f>Hz.vtu``, :func:`~vibroacoustic.post.vtu.write_vtu`):
the complex displacement (real and imaginary parts, m) and, with a fluid, the pressure
(real, imaginary, magnitude, Pa) at the mesh vertices. Each file is written under a
temporary name and renamed, so an interrupted run never leaves a half-written file.

Memory
------
Before the loop the run estimates the bytes it keeps (the responses per frequency and
configuration, the snapshot being written) and refuses, naming the number of
frequencies, the estimate and the limit, a request that would take more than
:data:`MEMORY_FRACTION` of the available memory (:func:`available_memory_bytes`); the
rest is left for the factorisation. Solution vectors are not kept. The factorisation's own
memory (about 11 GB peak for the ``reference`` model in vacuo, 177 k unknowns) is not part
of the estimate: it does not grow with the number of frequencies.

Resolution of the fluid
-----------------------
:attr:`GliderSweep.resolved_frequency_hz` is the highest frequency at which 90 % of the
fluid element edges give at least
:data:`~vibroacoustic.system.acoustic.MIN_ELEMENTS_PER_WAVELENGTH` quadratic elements
per wavelength, ``c / (3 h_90)``. On the coarse preset (``h_90 = 0.233`` m) that is
2.15 kHz in water and 488 Hz in air: the coarse mesh resolves water over the paper's
band, air only to about 500 Hz. The studies blank (``nan``) a fluid's curves above it.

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

import contextlib
import dataclasses
import functools
import logging
import os
import tempfile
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

__all__ = [
    "GliderSweep",
    "GliderSweepResult",
    "CONFIGURATIONS",
    "MEDIA",
    "MEMORY_FRACTION",
    "REDUCED_ABOVE",
    "RESOLVED_EDGE_QUANTILE",
    "available_memory_bytes",
]

logger = logging.getLogger(__name__)

#: Isolation configurations, in the paper's order (reference first).
CONFIGURATIONS: tuple[str, ...] = ("none", "single_stage", "two_stage")
#: Media: ``vacuum`` is the paper's "in air" (no fluid loading); ``air`` and ``water``
#: are fluids around the glider.
MEDIA: dict[str, FluidMaterial | None] = {"vacuum": None, "water": WATER, "air": AIR}
#: ``run(method="auto")`` uses the reduced-order sweep above this many frequencies: a
#: reduced sweep costs one factorisation and 20 solves per expansion point and needs 1-3
#: points on a sub-band (``docs/reduced_sweep.md``), about 2-6 factorisations; a direct
#: sweep costs one factorisation per frequency.
REDUCED_ABOVE = 6
#: The configuration insertion loss is measured against.
REFERENCE_CONFIGURATION = "none"
#: Share of the available memory a run may fill with what it keeps; the rest is left for
#: the sparse factorisation (MUMPS needs some hundred MB for the coarse water model).
MEMORY_FRACTION = 0.5
#: Quantile of the fluid edge lengths that :attr:`GliderSweep.resolved_frequency_hz` uses.
RESOLVED_EDGE_QUANTILE = 0.9
#: Bytes kept per frequency and configuration: |a| (8), the complex vector (48), the
#: power (8), the factorisation time as a Python float in a list (32), with headroom for
#: the metadata lists written from them.
_BYTES_PER_RESULT = 256


def available_memory_bytes() -> int:
    """Memory available to this process now, bytes.

    ``psutil.virtual_memory().available`` where psutil is installed (it counts the page
    cache the kernel can drop), else ``SC_AVPHYS_PAGES * SC_PAGE_SIZE`` (free pages only:
    a lower bound).
    """
    try:
        import psutil
    except ImportError:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    return int(psutil.virtual_memory().available)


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

    @property
    def resolved_frequency_hz(self) -> float | None:
        """Highest frequency the fluid mesh resolves, Hz (``None`` in vacuo).

        ``c / (n h_q)`` with ``n`` =
        :data:`~vibroacoustic.system.acoustic.MIN_ELEMENTS_PER_WAVELENGTH` quadratic
        elements per wavelength and ``h_q`` the :data:`RESOLVED_EDGE_QUANTILE`
        quantile of the fluid and PML element edge lengths (m). Above it the computed
        field, and so the radiated power and the fluid loading, are not to be trusted.
        """
        if self.acoustic is None:
            return None
        from .system.acoustic import MIN_ELEMENTS_PER_WAVELENGTH

        t = self.mesh.t[:, self.acoustic.elements]
        x = self.mesh.p[:, t]
        edges = np.concatenate([np.linalg.norm(x[:, i] - x[:, j], axis=0) for i, j in
                                ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))])
        h = float(np.quantile(edges, RESOLVED_EDGE_QUANTILE))
        return float(self.fluid_domain.material.sound_speed / (MIN_ELEMENTS_PER_WAVELENGTH * h))

    def estimated_run_bytes(self, n_frequencies: int, n_configurations: int,
                            n_snapshots: int = 0) -> int:
        """Bytes a run keeps: responses per frequency and configuration, the solutions at
        the snapshot frequencies, plus the largest snapshot being written (vertex
        coordinates, displacement, pressure and their meshio copies), bytes."""
        n_vertices = int(self.mesh.t.max()) + 1
        per_snapshot = n_vertices * 8 * (3 + 6 + 3) * 2 + int(self.mesh.t.size) * 8 * 2
        solutions = n_snapshots * self.load.size * 16  # kept until they are written
        return int(n_frequencies * n_configurations * _BYTES_PER_RESULT + solutions
                   + (per_snapshot if n_snapshots else 0))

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

    def _write_snapshot(self, folder: Path, name: str, freq: float, x: np.ndarray) -> Path:
        from .post.vtu import write_vtu

        u = x[:self.structure.basis.N]
        p = None if self.coupled is None else self.coupled.split(x)[1]
        target = folder / f"{self.medium}_{name}_{freq:g}Hz.vtu"
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=".vtu", dir=folder)
        os.close(fd)
        try:
            write_vtu(tmp, self.mesh, displacement=u, pressure=p)
            mask = os.umask(0)
            os.umask(mask)
            os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes 0600; give the usual permissions
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            raise
        return target

    def run(self, frequencies_hz: Sequence[float], progress: bool = True,
            configurations: Sequence[str] | None = None, *,
            snapshots_hz: Sequence[float] | None = None,
            snapshot_dir: str | Path | None = None, method: str = "auto",
            tol: float = 1e-3, checkpoint_dir: str | Path | None = None,
            scheduler: Any = None, n_workers: int | None = None) -> GliderSweepResult:
        """Solve every configuration (or those given) at every frequency.

        Parameters
        ----------
        frequencies_hz : sequence of float
            Frequencies, Hz (each > 0; the structure is free, so ``f = 0`` is singular).
        progress : bool, optional
            Show a progress bar over the frequencies.
        configurations : sequence of str, optional
            A subset of the sweep's configurations (default all of them).
        snapshots_hz : sequence of float, optional
            Write field snapshots (VTU) at the sweep frequencies nearest to these, Hz.
        snapshot_dir : path-like, optional
            Folder for the snapshots (needed with ``snapshots_hz``).
        method : {"auto", "direct", "reduced"}, optional
            ``direct``: factorise and solve at every frequency. ``reduced``: the
            reduced-order sweep (:func:`vibroacoustic.solve.reduced.reduced_sweep`), a few
            factorisations for any number of frequencies, with its error indicator
            weighted to the wing's DOFs and the outputs evaluated from the reduced
            coordinates (:mod:`vibroacoustic.post.reduced`). ``auto`` (default): reduced
            above :data:`REDUCED_ABOVE` frequencies, else direct.
        tol : float, optional
            Tolerance of the reduced sweep's indicator (default 1e-3: at most 0.02 dB
            measured on the glider, ``docs/reduced_sweep.md``).
        checkpoint_dir : path-like, optional
            Folder for the reduced sweeps' checkpoints, one sub-folder per medium,
            configuration and fingerprint of the inputs
            (``reduced-<medium>-<configuration>-<16 hex digits>``): a run killed at any
            point and started again continues after the last finished expansion point,
            and a configuration already finished (by this or another study with the
            same mesh, frequencies and options) is read back without a factorisation.
            Results are bit-identical to an uninterrupted run. The direct path (a few
            frequencies) is not checkpointed.
        scheduler : None, "serial", str or distributed.Client, optional
            With ``scheduler`` or ``n_workers``, the configurations run as tasks of
            :func:`vibroacoustic.parallel.run_tasks`: ``None`` with ``n_workers`` a local
            cluster of that many processes, an address such as ``"tcp://host:8786"`` a
            running Dask cluster (``checkpoint_dir`` and ``snapshot_dir`` must then be
            on a file system the workers share; snapshots are written here). Default:
            one configuration after another in this process. Each worker holds its own
            factorisation (about 11 GB peak for the ``reference`` model in vacuo).
        n_workers : int, optional
            Worker processes of the local cluster.

        Returns
        -------
        GliderSweepResult
            ``metadata["snapshots"]`` lists the files written (requested and used
            frequency, configuration, path).

        Raises
        ------
        ValueError
            Bad frequencies or configurations, snapshots without a folder, or more
            frequencies than the available memory allows (the message names the number,
            the estimate and the limit in bytes).
        """
        freqs = _frequencies(frequencies_hz)
        chosen = self.configurations if configurations is None else \
            _configurations(configurations)
        missing = [c for c in chosen if c not in self.configurations]
        if missing:
            raise ValueError(f"configuration(s) {missing} are not in this sweep: it has "
                             f"{list(self.configurations)}")
        if method not in ("auto", "direct", "reduced"):
            raise ValueError(f"method={method!r} is not allowed: must be 'auto', 'direct' or "
                             "'reduced'")
        tol = check.positive("tol", tol)
        snap_at = self._snapshot_indices(freqs, snapshots_hz, snapshot_dir)
        n_snapshots = len(snap_at) * len(chosen)
        estimate = self._check_memory(freqs.size, len(chosen), n_snapshots)
        resolution = None
        if self.acoustic is not None:  # warns (naming the number) below 3 P2 elements/wavelength
            resolution = float(self.acoustic.check_resolution(freqs))
        run_start = time.perf_counter()
        reduced = method == "reduced" or (method == "auto" and freqs.size > REDUCED_ABOVE)
        work = functools.partial(
            self._reduced_configuration if reduced else self._direct_configuration,
            freqs=freqs, snapshot_indices=sorted(snap_at), tol=tol,
            checkpoint_dir=None if checkpoint_dir is None else str(checkpoint_dir),
            progress=progress)
        if scheduler is None and n_workers is None:
            outputs = [work(name) for name in chosen]
            parallel = None
        else:
            from .parallel import run_tasks

            outputs, parallel = run_tasks(work, list(chosen), scheduler=scheduler,
                                          n_workers=n_workers, keys=list(chosen),
                                          progress=progress, return_report=True)
        accel = {c: o["accel"] for c, o in zip(chosen, outputs)}
        vector = {c: o["vector"] for c, o in zip(chosen, outputs)}
        power = {c: o["power"] for c, o in zip(chosen, outputs)} \
            if self.coupled is not None else {}
        snapshots: list[dict[str, Any]] = []
        for name, out in zip(chosen, outputs):
            for i, x in out["snapshots"].items():
                path = self._write_snapshot(Path(snapshot_dir), name, float(freqs[i]), x)
                snapshots.append({"requested_hz": snap_at[i], "frequency_hz": float(freqs[i]),
                                  "configuration": name, "path": str(path)})
        solver_meta = outputs[-1]["solver"]
        wall = time.perf_counter() - run_start
        metadata = self.metadata()
        metadata["frequencies_hz"] = freqs.tolist()
        metadata["parameters"]["configurations_run"] = list(chosen)
        metadata["elements_per_wavelength_at_max_frequency"] = resolution
        metadata["resolved_frequency_hz"] = self.resolved_frequency_hz
        metadata["snapshots"] = snapshots
        metadata["memory"] = {"estimate_bytes": estimate,
                              "fraction_of_available_allowed": MEMORY_FRACTION}
        metadata["method"] = "reduced" if reduced else "direct"
        if reduced:
            metadata["reduced"] = {c: o["reduced"] for c, o in zip(chosen, outputs)}
        metadata["parallel"] = parallel
        metadata["solver"] = {
            "backend": solver_meta.get("backend"), "options": solver_meta.get("options"),
            "n": solver_meta.get("n"), "nnz": solver_meta.get("nnz"),
            "factor_time_s": {c: [round(t, 4) for t in o["factor_time_s"]]
                              for c, o in zip(chosen, outputs)},
            "versions": solver_meta.get("versions")}
        metadata["wall_time_s"] = {"setup": round(self.setup_time_s, 3), "run": round(wall, 3),
                                   "per_frequency": round(wall / freqs.size, 3)}
        return GliderSweepResult(self.medium, freqs, accel, vector, power, metadata)

    def output_rows(self) -> np.ndarray:
        """Rows of the solved system (active numbering) that the wing response reads."""
        inverse = -np.ones(self.load.size, dtype=np.int64)
        inverse[self.active] = np.arange(self.active.size)
        rows = inverse[np.unique(self.response.basis.element_dofs)]
        return rows[rows >= 0]

    def _outputs(self, n_f: int) -> dict[str, Any]:
        return {"accel": np.zeros(n_f), "vector": np.zeros((n_f, 3), complex),
                "power": np.zeros(n_f) if self.coupled is not None else None,
                "snapshots": {}, "factor_time_s": [], "solver": {}, "reduced": None}

    def _direct_configuration(self, name: str, *, freqs: np.ndarray,
                              snapshot_indices: Sequence[int], tol: float,
                              checkpoint_dir: str | None, progress: bool) -> dict[str, Any]:
        """The direct path of :meth:`run` for one configuration: factorise and solve at
        every frequency (``tol`` and ``checkpoint_dir`` do not apply)."""
        from .post.power import wet_surface_power

        out = self._outputs(freqs.size)
        n = self.load.size
        steps = tqdm(enumerate(freqs), total=freqs.size, desc=f"glider {self.medium} {name}",
                     unit="f", disable=not progress, leave=False)
        for i, freq in steps:
            omega = float(angular_frequency(freq))
            t0 = time.perf_counter()
            lu = factorize(self.operators[name](omega), backend=self.backend)
            x = np.zeros(n, dtype=complex)
            x[self.active] = lu.solve(self.load[self.active])
            out["solver"] = lu.metadata
            out["factor_time_s"].append(lu.factor_time_s)
            out["vector"][i], out["accel"][i] = self.response(x, omega)
            if out["power"] is not None:
                out["power"][i] = wet_surface_power(self.coupled, x, omega)
            if i in snapshot_indices:
                out["snapshots"][i] = x
            logger.debug("%s %s %g Hz: |a| = %.4g m/s^2%s (%.2f s)", self.medium, name, freq,
                         out["accel"][i], "" if out["power"] is None else
                         f", W = {out['power'][i]:.4g} W", time.perf_counter() - t0)
        return out

    def _reduced_configuration(self, name: str, *, freqs: np.ndarray,
                               snapshot_indices: Sequence[int], tol: float,
                               checkpoint_dir: str | None, progress: bool) -> dict[str, Any]:
        """The reduced-order path of :meth:`run` for one configuration: the sweep
        (checkpointed under ``checkpoint_dir``), then the outputs from the reduced
        coordinates."""
        from .checkpoint import CheckpointStore
        from .post.reduced import ReducedSurfaceAcceleration, ReducedWetSurfacePower
        from .solve.reduced import reduced_sweep, reduced_sweep_fingerprint

        operator, rhs = self.operators[name], self.load[self.active]
        options = {"tol": tol, "output_rows": self.output_rows(), "backend": self.backend}
        store = None
        if checkpoint_dir is not None:
            fp = reduced_sweep_fingerprint(operator, rhs, freqs, **options)
            folder = Path(checkpoint_dir) / f"reduced-{self.medium}-{name}-{fp[:16]}"
            store = CheckpointStore(folder, fp, info={
                "medium": self.medium, "configuration": name, "n": int(rhs.size),
                "n_frequencies": int(freqs.size), "mesh": str(self.mesh_file)})
        report = (lambda m: logger.info("%s %s: %s", self.medium, name, m)) if progress \
            else None
        result = reduced_sweep(operator, rhs, freqs, progress=report, checkpoint=store,
                               **options)
        out = self._outputs(freqs.size)
        basis = np.zeros((self.load.size, result.basis.shape[1]), dtype=complex)
        basis[self.active] = result.basis
        u_rows = basis if self.coupled is None else self.coupled.split(basis)[0]
        response = ReducedSurfaceAcceleration(self.response, u_rows)
        radiated = None if self.coupled is None else ReducedWetSurfacePower(self.coupled, basis)
        for i, freq in enumerate(freqs):
            omega = float(angular_frequency(freq))
            y = result.coordinates[:, i]
            out["vector"][i], out["accel"][i] = response(y, omega)
            if radiated is not None:
                out["power"][i] = radiated(y, omega)
            if i in snapshot_indices:
                out["snapshots"][i] = basis @ y
        meta = dict(result.metadata)
        out["solver"] = {**meta.pop("solver"), "n": int(self.active.size)}
        out["factor_time_s"] = meta["factor_time_s"]
        meta["max_indicator_hz"] = float(freqs[int(np.argmax(result.indicator))])
        out["reduced"] = meta
        if not result.converged:
            logger.warning("%s %s: reduced sweep not converged (max indicator %.3g > tol "
                           "%.3g)", self.medium, name, result.indicator.max(), tol)
        return out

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

