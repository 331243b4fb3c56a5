r"""Isolator designs: the glider's response for many ring hardnesses and loss factors from one
reduced model per isolation configuration.

A design (:class:`RingDesign`) gives each rubber ring a Shore A hardness ``H`` and a loss
factor ``eta``. Against the sweep's rubber (Young's modulus ``E_ref``, loss factor
``eta_ref``, its viscoelastic shape ``g(omega)`` and Poisson's ratio kept) that is the modulus
factor

.. math:: s = \frac{E(H)}{E_\mathrm{ref}}\,\frac{1 + i\eta}{1 + i\eta_\mathrm{ref}},

with ``E(H)`` the Kunz-Studer relation (Eq. 17,
:func:`~vibroacoustic.materials.shore_a_youngs_modulus`). A ring's stiffness terms scale by
``s`` and ``1 / s`` (:class:`~vibroacoustic.system.design.DesignOperator`), so every design
of a configuration shares its matrices, and one reduced basis, grown by a greedy over
(design, frequency) samples (:func:`~vibroacoustic.solve.reduced.design_sweep`), serves all
of them. ``single_stage`` has one rubber ring: designs that differ only in ring 2 are one
design there and are solved once.

:func:`sweep_designs` returns the wing acceleration (and, in a fluid, the radiated power)
of every design, configuration, drive and frequency, with the unisolated glider
(``none``, one reduced sweep) as the reference of the insertion losses
(:class:`DesignStudy`).
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from geometry import names

from ..checkpoint import CheckpointStore
from ..conventions import insertion_loss_db
from ..materials import SHORE_A_RANGE, SolidMaterial, shore_a_youngs_modulus
from ..solve.methods import reduced_outputs
from ..solve.problem import Executor, FrequencyProblem
from ..solve.reduced import design_sweep, design_sweep_fingerprint
from ..system.design import DesignOperator
from .isolation import ISOLATION_CONFIGURATIONS, REFERENCE_CONFIGURATION

if TYPE_CHECKING:
    from .glider import GliderSweep

__all__ = ["DesignStudy", "RingDesign", "design_grid", "frequency_bands", "modulus_factor",
           "sweep_designs"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class RingDesign:
    """Shore A hardness and loss factor of ring 1 and ring 2.

    Parameters
    ----------
    hardness : (float, float)
        Shore A of ring 1 and ring 2, in :data:`~vibroacoustic.materials.SHORE_A_RANGE`.
    loss_factor : (float, float), optional
        Structural loss factor of each ring, on top of the rubber's viscoelastic model
        (default 0, 0: the sweep's rubber as it is).
    """

    hardness: tuple[float, float]
    loss_factor: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name, value in (("hardness", self.hardness), ("loss_factor", self.loss_factor)):
            if not (isinstance(value, Sequence) and len(value) == 2):
                raise ValueError(f"{name}={value!r} is not allowed: give two numbers (ring 1, "
                                 "ring 2)")
        lo, hi = SHORE_A_RANGE
        for i, h in enumerate(self.hardness):
            if isinstance(h, bool) or not isinstance(h, (int, float)) or not lo <= h <= hi:
                raise ValueError(f"hardness[{i}]={h!r} is not allowed: Shore A must be in "
                                 f"[{lo:g}, {hi:g}] (Eq. 17)")
        for i, eta in enumerate(self.loss_factor):
            if isinstance(eta, bool) or not isinstance(eta, (int, float)) \
                    or not np.isfinite(eta) or eta < 0:
                raise ValueError(f"loss_factor[{i}]={eta!r} is not allowed: must be a finite "
                                 "number >= 0")
        object.__setattr__(self, "hardness", tuple(float(h) for h in self.hardness))
        object.__setattr__(self, "loss_factor", tuple(float(e) for e in self.loss_factor))

    def modulus_factors(self, rubber: Mapping[str, SolidMaterial], *, static: bool = False
                        ) -> dict[str, complex]:
        """:func:`modulus_factor` of each ring in ``rubber`` (ring name to the sweep's
        rubber there); ``static``: without the loss factors (the static modulus)."""
        out = {}
        for ring, reference in rubber.items():
            i = names.ISOLATOR_VOLUMES.index(ring)
            out[ring] = (modulus_factor(self.hardness[i], 0.0, _lossless(reference)) if static
                         else modulus_factor(self.hardness[i], self.loss_factor[i], reference))
        return out

    @property
    def label(self) -> str:
        """E.g. ``HS 60/70, eta 0/0.1``."""
        h, e = self.hardness, self.loss_factor
        return f"HS {h[0]:g}/{h[1]:g}, eta {e[0]:g}/{e[1]:g}"


def design_grid(hardness1: Sequence[float], hardness2: Sequence[float] | None = None,
                loss_factors: Sequence[float] = (0.0,)) -> list[RingDesign]:
    """Every combination of ring 1's and ring 2's hardness (``hardness2`` default the same
    list) and one loss factor for both rings, ring 2 varying fastest."""
    second = hardness1 if hardness2 is None else hardness2
    if not len(hardness1) or not len(second) or not len(loss_factors):
        raise ValueError("hardness1, hardness2 and loss_factors must each hold at least one "
                         "value")
    return [RingDesign((h1, h2), (eta, eta))
            for eta, h1, h2 in itertools.product(loss_factors, hardness1, second)]


def _lossless(material: SolidMaterial) -> SolidMaterial:
    return dataclasses.replace(material, loss_factor=0.0)


def modulus_factor(hardness: float, loss_factor: float, reference: SolidMaterial) -> complex:
    """``s = E(H) / E_ref * (1 + i eta) / (1 + i eta_ref)`` (module docstring)."""
    return complex(shore_a_youngs_modulus(hardness) / reference.youngs_modulus
                   * (1 + 1j * loss_factor) / (1 + 1j * reference.loss_factor))


@dataclass
class DesignStudy:
    """What :func:`sweep_designs` returns.

    Attributes
    ----------
    designs : list of RingDesign
    freq_hz : ndarray, shape (n_f,)
    drives : tuple of str
    medium : str
    accel : dict
        Configuration to the wing acceleration, m/s^2, shape ``(n_d, n_f, k)``.
    power : dict
        Configuration to the radiated power, W, ``(n_d, n_f, k)`` (empty in vacuo).
    reference_accel, reference_power : ndarray, shape (n_f, k)
        The unisolated glider's (``reference_power`` ``None`` in vacuo).
    indicator : dict
        Configuration to each design's largest indicator over all frequencies, ``(n_d,)``.
    indicator_hz : dict
        Configuration to the frequency of each design's largest indicator, Hz, ``(n_d,)``.
    metadata : dict
    """

    designs: list[RingDesign]
    freq_hz: np.ndarray
    drives: tuple[str, ...]
    medium: str
    accel: dict[str, np.ndarray]
    power: dict[str, np.ndarray]
    reference_accel: np.ndarray
    reference_power: np.ndarray | None
    indicator: dict[str, np.ndarray]
    indicator_hz: dict[str, np.ndarray] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)

    def _values(self, configuration: str, quantity: str) -> tuple[np.ndarray, np.ndarray]:
        if configuration not in self.accel:
            raise ValueError(f"configuration={configuration!r} is not in this study: it has "
                             f"{sorted(self.accel)}")
        if quantity == "acceleration":
            return self.accel[configuration], self.reference_accel
        if quantity == "power":
            if self.reference_power is None:
                raise ValueError(f"quantity='power' is not allowed in medium={self.medium!r}: "
                                 "nothing radiates in vacuo")
            return np.sqrt(self.power[configuration]), np.sqrt(self.reference_power)
        raise ValueError(f"quantity={quantity!r} is not allowed: 'acceleration' or 'power'")

    def insertion_loss_db(self, configuration: str, quantity: str = "acceleration"
                          ) -> np.ndarray:
        """Eq. (24) per design, frequency and drive, ``(n_d, n_f, k)``, dB (negative: the
        isolation helps); on the power, ``10 lg(W / W_ref)``."""
        values, reference = self._values(configuration, quantity)
        return np.asarray(insertion_loss_db(values, reference[None]))

    def band_insertion_loss_db(self, configuration: str, quantity: str = "acceleration",
                               f_lo: float | None = None, f_hi: float | None = None
                               ) -> np.ndarray:
        """The insertion loss of the band ``[f_lo, f_hi]`` (default the whole sweep),
        ``10 lg(sum |x|^2 / sum |x_ref|^2)`` over its frequencies, per design and drive,
        ``(n_d, k)``, dB."""
        values, reference = self._values(configuration, quantity)
        lo = self.freq_hz.min() if f_lo is None else f_lo
        hi = self.freq_hz.max() if f_hi is None else f_hi
        inside = (self.freq_hz >= lo) & (self.freq_hz <= hi)
        if not inside.any():
            raise ValueError(f"f_lo={f_lo!r}, f_hi={f_hi!r}: no frequency of the study "
                             f"({self.freq_hz.min():g}-{self.freq_hz.max():g} Hz) in that band")
        energy = np.sum(np.abs(values[:, inside]) ** 2, axis=1)
        return 10 * np.log10(energy / np.sum(np.abs(reference[inside]) ** 2, axis=0))

    def best(self, configuration: str, drive: str | None = None,
             quantity: str = "acceleration", count: int = 5) -> list[tuple[RingDesign, float]]:
        """The ``count`` designs with the lowest band insertion loss (whole sweep) for one
        drive (default the first), best first."""
        k = 0 if drive is None else self._drive(drive)
        loss = self.band_insertion_loss_db(configuration, quantity)[:, k]
        order = np.argsort(loss, kind="stable")[:count]
        return [(self.designs[int(i)], float(loss[i])) for i in order]

    def _drive(self, drive: str) -> int:
        if drive not in self.drives:
            raise ValueError(f"drive={drive!r} is not in this study: it has {list(self.drives)}")
        return self.drives.index(drive)


def _design_operator(sweep: GliderSweep, configuration: str,
                     designable: Sequence[str]) -> DesignOperator:
    """The configuration's operator on the sweep's active unknowns with the rings' terms
    apart."""
    materials = sweep.materials[configuration]
    if sweep.coupled is not None:
        return sweep.coupled.design_operator(designable, materials, active=sweep.active)
    full = sweep.structure.design_operator(designable, materials)
    return DesignOperator(full.operator.submatrix(sweep.active, sweep.active),
                          full.modulus_terms, full.pressure_terms)


def frequency_bands(bands: int | Sequence[float], freq_hz: np.ndarray) -> list[np.ndarray]:
    """The frequencies of each of a design study's bands: indices into ``freq_hz``.

    Parameters
    ----------
    bands : int or sequence of float
        A count ``N >= 1``: ``N`` bands of equal width over ``[min, max]`` of ``freq_hz``;
        or the edges between bands, Hz, increasing and inside that range. A band holds
        the frequencies from its lower edge up to, not including, its upper one (the last
        band includes the highest frequency); a band that holds none is left out.
    freq_hz : ndarray
        The study's frequencies, Hz (in any order).
    """
    lo, hi = float(freq_hz.min()), float(freq_hz.max())
    if isinstance(bands, (int, np.integer)) and not isinstance(bands, bool):
        if bands < 1:
            raise ValueError(f"bands={bands!r} is not allowed: a count must be >= 1")
        inner = np.linspace(lo, hi, int(bands) + 1)[1:-1]
    else:
        try:
            inner = np.asarray(bands, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"bands={bands!r} is not allowed: must be a count or "
                             "a sequence of band edges, Hz") from None
        if not np.all(np.isfinite(inner)) or np.any(np.diff(inner) <= 0) \
                or np.any((inner <= lo) | (inner >= hi)):
            raise ValueError(f"bands={bands!r} is not allowed: band edges must be "
                             f"increasing and between the lowest and the highest frequency "
                             f"({lo:g}, {hi:g} Hz)")
    band = np.searchsorted(inner, freq_hz, side="right")
    return [np.flatnonzero(band == b) for b in range(inner.size + 1) if np.any(band == b)]


#: Counts of a configuration's band sweeps that add up over its bands.
_SUMMED = ("factorizations", "solves", "wall_time_s", "training_time_s",
           "evaluation_time_s", "frequencies_solved_on_the_shared_basis")


def sweep_designs(sweep: GliderSweep, designs: Sequence[RingDesign],
                  frequencies_hz: Sequence[float] | np.ndarray, *,
                  configurations: Sequence[str] | None = None, tol: float = 1e-3,
                  n_moments: int = 20, max_points: int = 32, training_count: int = 200,
                  sensitivities: bool = True, nested_tol: float | None = None,
                  bands: int | Sequence[float] = 1, separate_drives: bool = False,
                  nested_training: bool = False,
                  checkpoint_dir: str | Path | None = None,
                  progress: bool = True, scheduler: Any = None,
                  n_workers: int | None = None) -> DesignStudy:
    """Every design's response in the isolated configurations of ``sweep``.

    Parameters
    ----------
    sweep : GliderSweep
        The glider, medium and drives; it must hold ``none`` (the reference) and the
        isolated configurations asked for.
    designs : sequence of RingDesign
    frequencies_hz : sequence of float
    configurations : sequence of str, optional
        Isolated configurations (default those of ``sweep`` besides ``none``).
    tol, n_moments, max_points, training_count :
        Of :func:`~vibroacoustic.solve.reduced.design_sweep` (and ``tol`` of the reference
        sweep); ``max_points`` and ``training_count`` per band.
    sensitivities : bool, optional
        Add each expansion sample's sensitivities to the rings' moduli to the basis
        (``term_exponents`` of :func:`~vibroacoustic.solve.reduced.design_sweep`; default
        True).
    nested_tol : float, optional
        Each design's projected system is swept by a reduced sweep of its own to this
        tolerance (:meth:`~vibroacoustic.solve.reduced.DesignSweepResult.solve`; default
        ``tol / 1000``), which makes a frequency of a design cost a solve of that sweep's
        basis instead of the shared one's; where the full system's indicator (weighted to
        the wing) then exceeds ``tol``, that frequency is solved on the shared basis.
        ``0`` solves the shared basis at every frequency.
    bands : int or sequence of float, optional
        Frequency bands with a basis each (:func:`frequency_bands`; default 1, one basis
        for the whole sweep). A band's basis holds only what its frequencies need, and a
        reduced solve costs the cube of the basis size: more bands trade factorisations
        (each band expands at least once) for smaller dense solves.
    separate_drives : bool, optional
        A basis per drive direction (``separate_rhs`` of
        :func:`~vibroacoustic.solve.reduced.design_sweep`): the factorisations are
        shared, each drive's moments form its own basis. Default False (one basis for
        all drives).
    nested_training : bool, optional
        The greedy's training designs are solved by reduced sweeps of their projected
        systems (to ``nested_tol``), as the designs are evaluated
        (``training_nested_tol`` of :func:`~vibroacoustic.solve.reduced.design_sweep`).
        Default False: a solve of the whole basis at every training frequency.
    checkpoint_dir : path-like, optional
        One sub-folder per configuration's and band's design sweep
        (``design-<medium>-<configuration>-<16 hex digits>``) and the reference sweep's
        (:meth:`GliderSweep.run`): a run killed and started again continues.
    progress : bool, optional
        Log each expansion sample.
    scheduler, n_workers : optional
        Run the (configuration, band) design sweeps as tasks of
        :func:`vibroacoustic.parallel.run_tasks`: ``n_workers`` local worker processes
        (one BLAS thread each), ``"serial"``, or a running Dask cluster's address or
        ``Client``; each task receives its configuration's operator. Default: one after
        another in this process, with its BLAS threads, one configuration's design operator
        at a time (the least memory).

    Returns
    -------
    DesignStudy
        ``metadata["design_sweeps"][configuration]`` holds the counts summed over the
        bands (factorisations, solves, times), the largest basis and, under ``"bands"``,
        each band's own metadata.
    """
    start = time.perf_counter()
    chosen = [c for c in sweep.configurations if c != REFERENCE_CONFIGURATION] \
        if configurations is None else list(configurations)
    for c in [REFERENCE_CONFIGURATION, *chosen]:
        if c not in sweep.configurations:
            raise ValueError(f"configuration {c!r} is not in the sweep: it has "
                             f"{list(sweep.configurations)}")
    if not chosen or REFERENCE_CONFIGURATION in chosen:
        raise ValueError(f"configurations={configurations!r} is not allowed: name one or more "
                         f"isolated configurations (not {REFERENCE_CONFIGURATION!r})")
    designs = list(designs)
    if not designs or not all(isinstance(d, RingDesign) for d in designs):
        raise ValueError("designs must be a non-empty sequence of RingDesign")
    given = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    if given.size and np.all(np.isfinite(given)):
        frequency_bands(bands, given)  # refused before anything is solved
    executor = (None if scheduler is None and n_workers is None
                else Executor(scheduler, n_workers))  # checked here too
    reference = sweep.run(frequencies_hz, progress=progress,
                          configurations=[REFERENCE_CONFIGURATION], method="reduced", tol=tol,
                          checkpoint_dir=checkpoint_dir)
    freqs = reference.freq_hz
    in_band = frequency_bands(bands, freqs)
    accel: dict[str, np.ndarray] = {}
    power: dict[str, np.ndarray] = {}
    indicator: dict[str, np.ndarray] = {}
    indicator_hz: dict[str, np.ndarray] = {}
    runs: dict[str, Any] = {}
    inner = tol / 1000 if nested_tol is None else nested_tol

    def band_tasks(configuration: str) -> tuple[list[_DesignBandTask], np.ndarray]:
        """The configuration's tasks, one per band, and each design's distinct row."""
        rings = ISOLATION_CONFIGURATIONS[configuration]
        operator = _design_operator(sweep, configuration, rings)
        rubber = {ring: sweep.materials[configuration][ring] for ring in rings}
        scales = np.array([operator.term_scales(d.modulus_factors(rubber)) for d in designs])
        unique, which = np.unique(scales, axis=0, return_inverse=True)
        problem = sweep.problem(configuration)
        # the configuration's outputs and loads on the design operator (equal to its
        # operator to rounding): a worker receives one operator, not two
        problem = FrequencyProblem(operator.operator, problem.load, problem.outputs,
                                   name=problem.name)
        options: dict[str, Any] = dict(
            tol=tol, n_moments=n_moments, max_points=max_points,
            training_count=training_count, output_rows=problem.output_rows(),
            term_exponents=operator.term_exponents(rings) if sensitivities else None,
            separate_rhs=bool(separate_drives))
        if nested_training and inner:
            options["training_nested_tol"] = inner
        tasks = [_DesignBandTask(sweep.medium, configuration, problem, unique, freqs[index],
                                 options, inner, checkpoint_dir, progress, len(sweep.drives),
                                 sweep.coupled is not None)
                 for index in in_band]
        return tasks, np.asarray(which).reshape(-1)

    if executor is None:
        def results_of(configuration: str) -> tuple[list[dict[str, Any]], np.ndarray]:
            tasks, which = band_tasks(configuration)
            return [task() for task in tasks], which
        parallel: dict[str, Any] | None = None
    else:
        planned = {c: band_tasks(c) for c in chosen}
        flat = [t for c in chosen for t in planned[c][0]]
        done, parallel = executor.run(_run_task, flat, keys=[
            f"{t.configuration}-{t.freqs[0]:.6g}-{t.freqs[-1]:.6g}" for t in flat],
            checkpoint=None, progress=progress)
        by_configuration: dict[str, list[dict[str, Any]]] = {c: [] for c in chosen}
        for task, result in zip(flat, done):
            by_configuration[task.configuration].append(result)

        def results_of(configuration: str) -> tuple[list[dict[str, Any]], np.ndarray]:
            return by_configuration[configuration], planned[configuration][1]

    for configuration in chosen:
        parts, which = results_of(configuration)
        unique_count = parts[0]["worst"].size
        accel[configuration] = _joined(parts, in_band, "accel")[which]
        if sweep.coupled is not None:
            power[configuration] = _joined(parts, in_band, "power")[which]
        worst = np.stack([p["worst"] for p in parts])        # (bands, n_unique)
        band_of_worst = np.argmax(worst, axis=0)
        columns = np.arange(unique_count)
        indicator[configuration] = worst.max(axis=0)[which]
        indicator_hz[configuration] = np.stack([p["worst_hz"] for p in parts])[
            band_of_worst, columns][which]
        per_band = [p["metadata"] for p in parts]
        runs[configuration] = {
            **{key: sum(m[key] for m in per_band) for key in _SUMMED},
            "distinct_designs": int(unique_count), "nested_tol": inner,
            "basis_size": max(m["basis_size"] for m in per_band),
            "converged": all(m["converged"] for m in per_band),
            "max_indicator_all_frequencies": float(worst.max()),
            "bands": per_band}
        logger.info("designs %s: %d distinct designs, %d band(s), %d factorisations, largest "
                    "basis %d, worst indicator %.3g over all %d frequencies", configuration,
                    unique_count, len(parts), runs[configuration]["factorizations"],
                    runs[configuration]["basis_size"], worst.max(), freqs.size)
    metadata = {"sweep": reference.metadata, "designs": [d.label for d in designs],
                "design_sweeps": runs, "wall_time_s": round(time.perf_counter() - start, 3),
                "reference_sweep": reference.metadata.get("reduced"), "parallel": parallel}
    return DesignStudy(designs, freqs, tuple(sweep.drives), sweep.medium, accel, power,
                       reference.accel[REFERENCE_CONFIGURATION],
                       reference.power.get(REFERENCE_CONFIGURATION), indicator,
                       indicator_hz, metadata)


def _joined(parts: Sequence[Mapping[str, Any]], in_band: Sequence[np.ndarray], key: str
            ) -> np.ndarray:
    """The bands' ``key`` outputs ``(n_d, n_f_band, k)`` on the study's frequencies."""
    first = parts[0][key]
    out = np.empty((first.shape[0], sum(i.size for i in in_band), first.shape[2]))
    for part, index in zip(parts, in_band):
        out[:, index] = part[key]
    return out


@dataclass
class _DesignBandTask:
    """One configuration's designs (``scales``, distinct) over one band of frequencies,
    picklable for a worker process: calling it gives the outputs ``(n_d, n_f, k)``, each
    design's largest indicator and where, and the design sweep's metadata."""

    medium: str
    configuration: str
    problem: FrequencyProblem       # on the design operator, with the outputs and loads
    scales: np.ndarray
    freqs: np.ndarray
    options: dict[str, Any]
    nested_tol: float
    checkpoint_dir: str | Path | None
    progress: bool
    n_drives: int
    coupled: bool

    def __call__(self) -> dict[str, Any]:
        freqs, scales, options = self.freqs, self.scales, self.options
        operator = self.problem.operator
        rhs = self.problem.constant_load
        assert rhs is not None  # the glider's drives are constant loads
        store = None
        if self.checkpoint_dir is not None:
            fp = design_sweep_fingerprint(operator, rhs, freqs, scales, **options)
            folder = f"design-{self.medium}-{self.configuration}-{fp[:16]}"
            store = CheckpointStore(Path(self.checkpoint_dir) / folder, fp,
                                    info={"what": "design_sweep", "n_designs": len(scales),
                                          "band_hz": [float(freqs[0]), float(freqs[-1])]})
        band = f"{freqs[0]:.6g}-{freqs[-1]:.6g} Hz"
        configuration = self.configuration
        report = ((lambda m: logger.info("designs %s, %s: %s", configuration, band, m))
                  if self.progress else None)
        result = design_sweep(operator, rhs, freqs, scales, progress=report,
                              checkpoint=store, **options)
        evaluate = reduced_outputs(self.problem, result.basis)
        tol = float(options["tol"])
        per_design = []
        worst, worst_hz = np.zeros(len(scales)), np.zeros(len(scales))
        replaced = 0
        tick = time.perf_counter()
        for u in range(len(scales)):
            if self.nested_tol:
                coords, ind, count = result.solve_nested(u, tol, nested_tol=self.nested_tol)
                replaced += count
            else:
                coords, ind = result.solve(u)
            worst[u], worst_hz[u] = float(ind.max()), freqs[int(np.argmax(ind))]
            per_design.append(evaluate(coords, freqs))
        k = self.n_drives
        out = {"accel": np.stack([np.asarray(o["accel"], float).reshape(freqs.size, k)
                                  for o in per_design]),
               "worst": worst, "worst_hz": worst_hz,
               "metadata": {**result.metadata, "band_hz": [float(freqs[0]), float(freqs[-1])],
                            "frequencies_solved_on_the_shared_basis": replaced,
                            "max_indicator_all_frequencies": float(worst.max()),
                            "evaluation_time_s": round(time.perf_counter() - tick, 3)}}
        if self.coupled:
            out["power"] = np.stack([np.asarray(o["power"], float).reshape(freqs.size, k)
                                     for o in per_design])
        return out


def _run_task(task: _DesignBandTask) -> dict[str, Any]:
    """``task()``, as a module-level function for :func:`~vibroacoustic.parallel.run_tasks`."""
    return task()
