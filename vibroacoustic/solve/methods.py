r"""Sweep methods of the engine (:func:`vibroacoustic.solve.frequency.sweep`).

:class:`Direct`
    At every frequency: ``A(omega)`` (a weighted sum of stored arrays), one factorisation,
    one solve (all load cases at once), the outputs. Frequencies are cut into chunks; a
    chunk is one task, run in this process or by an
    :class:`~vibroacoustic.solve.frequency.Executor`, and with a store every finished chunk
    is saved at once. Each chunk starts by resetting Scotch's random generator before its
    MUMPS factorisations (:func:`~vibroacoustic.solve.direct.scotch_random_reset`), so each
    frequency is solved the same way wherever and whenever it runs.
:class:`Reduced`
    The greedy multi-point moment-matching sweep
    (:func:`vibroacoustic.solve.reduced.reduced_sweep`), checkpointed after every expansion
    point; the outputs are evaluated from the reduced coordinates where the output
    supports it (:class:`~vibroacoustic.solve.frequency.Output` ``reduced``). A constant
    load of ``k`` columns shares one basis; the outputs see ``x`` of shape ``(n, k)`` (or
    ``y`` of shape ``(m, k)``), as with :class:`Direct`.
"""

from __future__ import annotations

import functools
import importlib
import logging
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._threads import single_blas_thread
from ..checkpoint import fingerprint
from ..conventions import angular_frequency
from .direct import BACKENDS, default_backend, factorize, scotch_random_reset
from .problem import (
    Executor,
    FrequencyProblem,
    Output,
    Store,
    SweepResult,
    _in_process,
    _numeric_outputs,
    open_store,
)

__all__ = ["Direct", "MAX_DEFAULT_CHUNKS", "Reduced", "reduced_outputs"]

logger = logging.getLogger(__name__)

#: With ``chunks=None`` a direct sweep cuts the frequencies into at most this many chunks
#: (fewer, larger tasks for long lists; at least one frequency per chunk).
MAX_DEFAULT_CHUNKS = 100

#: Version of the chunk record layout; part of the direct sweep's fingerprint.
_DIRECT_FORMAT = "direct_sweep/2"
_OUTPUT_PREFIX = "out:"
_SOLUTION_PREFIX = "x:"
# Timings of the factorisation that vary per frequency: kept as arrays, not in metadata.
_PER_FACTORISATION = ("factor_time_s", "solve_time_s", "n_solves")
_TIMINGS = ("factor_time_s", "solve_time_s", "frequency_time_s")


def _check_backend(backend: str) -> str:
    allowed = ("auto",) + BACKENDS
    if backend not in allowed:
        raise ValueError(f"backend={backend!r} is not allowed: must be one of {allowed}")
    return default_backend() if backend == "auto" else backend


def _reproducible_mumps(backend: str) -> bool:
    """Prepare MUMPS to be history-independent here; ``False`` where that is not possible."""
    if backend != "mumps":
        return True
    importlib.import_module("mumps")  # loads Scotch, if MUMPS was built with it
    if scotch_random_reset() is not None:
        return True
    logger.warning("Scotch's random generator cannot be reset in this process: MUMPS "
                   "solutions may differ in the last bits between runs and worker layouts "
                   "(pass solver_options={'ordering': 'pord'} for reproducible sweeps)")
    return False


@dataclass(frozen=True)
class Direct:
    """Factorise and solve at every frequency.

    Parameters
    ----------
    backend : {"auto", "mumps", "superlu", "petsc"}
        Direct solver (:func:`vibroacoustic.solve.direct.factorize`), resolved once so that
        every chunk uses the same one.
    solver_options : mapping, optional
        Back-end options passed to ``factorize`` (part of the checkpoint fingerprint).
    chunks : int, optional
        Frequencies per task (default: at most :data:`MAX_DEFAULT_CHUNKS` chunks). Smaller
        chunks lose less work when killed; larger ones have less overhead.
    factorizer : callable, optional
        ``factorizer(matrix)`` returning an object with ``solve(b)``, ``factor_time_s``,
        ``solve_time_s`` and ``metadata`` (e.g. an iterative solver for systems too large
        to factorise), instead of ``factorize``.
    """

    backend: str = "auto"
    solver_options: Mapping[str, Any] = field(default_factory=dict)
    chunks: int | None = None
    factorizer: Callable[[sp.csr_matrix], Any] | None = None
    kind: str = field(default="direct", init=False)

    def __post_init__(self) -> None:
        _check_backend(self.backend)
        options = self.solver_options
        if not (isinstance(options, Mapping) and all(isinstance(k, str) for k in options)):
            raise ValueError(f"solver_options={options!r} is not allowed: must be a dict of "
                             "back-end option names to values")
        chunks = self.chunks
        if chunks is not None and (isinstance(chunks, bool) or
                                   not isinstance(chunks, int | np.integer) or chunks < 1):
            raise ValueError(f"chunks={chunks!r} is not allowed: must be an integer >= 1 "
                             "(frequencies per chunk) or None")
        if self.factorizer is not None and not callable(self.factorizer):
            raise ValueError(f"factorizer={self.factorizer!r} is not allowed: must be a "
                             "callable factorizer(matrix) or None")

    def run(self, problem: FrequencyProblem, freqs: np.ndarray, *, store: Store,
            executor: Executor | None, keep: Sequence[int], progress: bool) -> SweepResult:
        start = time.perf_counter()
        backend = _check_backend(self.backend)
        options = dict(self.solver_options)
        size = (max(1, math.ceil(freqs.size / MAX_DEFAULT_CHUNKS)) if self.chunks is None
                else int(self.chunks))
        tasks = [(k, i, freqs[i:i + size]) for k, i in enumerate(range(0, freqs.size, size))]
        keys = [f"chunk-{k:06d}" for k in range(len(tasks))]
        checkpoint = None
        fp = None
        if store is not None:
            fp = fingerprint(_DIRECT_FORMAT, frequencies_hz=freqs, chunk_size=size,
                             backend=backend, solver_options=options, keep=list(keep),
                             factorizer=self.factorizer, **problem.fingerprint_parts())
            checkpoint = open_store(store, "direct", fp, {
                "kind": "direct_sweep", "problem": problem.name,
                "n_frequencies": int(freqs.size), "chunk_size": size, "n_chunks": len(tasks),
                "backend": backend, "n_dofs": problem.n})
        function = functools.partial(_solve_chunk, problem=problem, backend=backend,
                                     solver_options=options, factorizer=self.factorizer,
                                     keep=tuple(keep))
        runner = _in_process if executor is None else executor.run
        records, report = runner(function, tasks, keys=keys, checkpoint=checkpoint,
                                 progress=progress)
        names = [k[len(_OUTPUT_PREFIX):] for k in records[0] if k.startswith(_OUTPUT_PREFIX)]
        outputs = {}
        for name in names:
            try:
                outputs[name] = np.concatenate([r[_OUTPUT_PREFIX + name] for r in records])
            except (KeyError, ValueError) as err:
                raise ValueError(f"output {name!r} differs between chunks: must have the same "
                                 f"name and shape at every frequency ({err})") from err
        solutions = {int(k[len(_SOLUTION_PREFIX):]): r[k] for r in records for k in r
                     if k.startswith(_SOLUTION_PREFIX)}
        timings = {k: np.concatenate([r[k] for r in records]) for k in _TIMINGS}
        solver = dict(records[0]["solver"])
        solver.update(n_frequencies=int(freqs.size),
                      total_factor_time_s=round(float(timings["factor_time_s"].sum()), 4),
                      total_solve_time_s=round(float(timings["solve_time_s"].sum()), 4))
        metadata = {
            "method": "direct", "problem": problem.name, "n_frequencies": int(freqs.size),
            "solver": solver,
            "direct": {"chunk_size": size, "n_chunks": len(tasks),
                       "n_chunks_from_checkpoint": report["n_from_checkpoint"],
                       "scheduler": report["scheduler"], "n_workers": report["n_workers"],
                       "n_worker_processes": len({int(r["worker_pid"]) for r in records})},
            "checkpoint": None if checkpoint is None else str(checkpoint.folder),
            "fingerprint": fp,
            "wall_time_s": round(time.perf_counter() - start, 6),
        }
        return SweepResult(freqs, outputs, solutions, timings, metadata)


def _solve_chunk(task: tuple[int, int, np.ndarray], *, problem: FrequencyProblem, backend: str,
                 solver_options: Mapping[str, Any],
                 factorizer: Callable[[sp.csr_matrix], Any] | None,
                 keep: Sequence[int]) -> dict[str, Any]:
    """Solve one chunk of frequencies (the package's frequency loop); a checkpoint record."""
    _, first, freqs = task
    per_frequency: list[dict[str, np.ndarray]] = []
    times: dict[str, list[float]] = {k: [] for k in _TIMINGS}
    solver: dict[str, Any] = {}
    record: dict[str, Any] = {}
    reproducible = _reproducible_mumps(backend) if factorizer is None else True
    for i, freq in enumerate(freqs, start=first):
        start = time.perf_counter()
        omega = float(angular_frequency(float(freq)))
        matrix = problem.operator(omega)
        lu = (factorize(matrix, backend=backend, **solver_options) if factorizer is None
              else factorizer(matrix))
        x = lu.solve(problem.load_at(omega))
        per_frequency.append(problem.evaluate(x, omega))
        if i in keep:
            record[f"{_SOLUTION_PREFIX}{i}"] = x
        times["frequency_time_s"].append(time.perf_counter() - start)
        times["factor_time_s"].append(float(lu.factor_time_s))
        times["solve_time_s"].append(float(getattr(lu, "solve_time_s", 0.0)))
        solver = {k: v for k, v in lu.metadata.items() if k not in _PER_FACTORISATION}
        solver["history_independent"] = reproducible
    names = list(per_frequency[0])
    for values in per_frequency:
        if list(values) != names:
            raise ValueError(f"outputs returned names {list(values)} at one frequency and "
                             f"{names} at another: must be the same everywhere")
    for name in names:
        try:
            record[_OUTPUT_PREFIX + name] = np.stack([values[name] for values in per_frequency])
        except ValueError as err:
            raise ValueError(
                f"outputs must have the same shapes at every frequency; entry {name!r} "
                f"differs within the chunk {float(freqs[0])}-{float(freqs[-1])} Hz ({err})"
            ) from err
    record.update({k: np.asarray(v) for k, v in times.items()})
    record.update({"frequencies_hz": np.asarray(freqs, dtype=float), "solver": solver,
                   "worker_pid": os.getpid()})
    return record


@dataclass(frozen=True)
class Reduced:
    """The error-controlled reduced-order sweep (:func:`~vibroacoustic.solve.reduced.reduced_sweep`).

    Parameters are those of ``reduced_sweep``: ``tol`` (largest sketched relative residual;
    default 1e-3), ``n_moments`` per expansion point, ``max_points`` (factorisations),
    ``backend``, ``sketch_size``, ``seed``, ``first_hz`` (first expansion point, default
    the band's middle) and ``factorizer`` (e.g. an iterative solver). The indicator is
    weighted to the rows the problem's outputs read (:meth:`FrequencyProblem.output_rows`).
    Needs a frequency-independent load: one column ``(n,)`` or ``k`` load cases ``(n, k)``,
    which share each factorisation and one basis (about ``k`` times the columns of one:
    ``16 n m`` bytes, :func:`~vibroacoustic.solve.reduced.reduced_sweep_bytes`); the
    greedy controls the worst case at every frequency. The outputs then see, as with
    :class:`Direct`, ``x`` of shape ``(n, k)`` and the reduced evaluators ``y`` of shape
    ``(m, k)``.
    """

    tol: float = 1e-3
    n_moments: int = 20
    max_points: int = 16
    backend: str = "auto"
    sketch_size: int = 400
    seed: int = 0
    first_hz: float | None = None
    factorizer: Callable[[sp.csr_matrix], Any] | None = None
    kind: str = field(default="reduced", init=False)

    def __post_init__(self) -> None:
        _check_backend(self.backend)
        if not (isinstance(self.tol, int | float) and math.isfinite(self.tol) and self.tol > 0):
            raise ValueError(f"tol={self.tol!r} is not allowed: must be a finite number > 0")

    def options(self) -> dict[str, Any]:
        return {"tol": float(self.tol), "n_moments": self.n_moments,
                "max_points": self.max_points, "backend": self.backend,
                "sketch_size": self.sketch_size, "seed": self.seed, "first_hz": self.first_hz,
                "factorizer": self.factorizer}

    def run(self, problem: FrequencyProblem, freqs: np.ndarray, *, store: Store,
            executor: Executor | None, keep: Sequence[int], progress: bool) -> SweepResult:
        from .reduced import reduced_sweep, reduced_sweep_fingerprint

        rhs = problem.constant_load
        if rhs is None:
            raise ValueError(f"method=Reduced is not allowed for problem {problem.name!r} with a "
                             "frequency-dependent load: it needs a constant load of one column "
                             "(n,) or several (n, k); use Direct")
        start = time.perf_counter()
        options = {**self.options(), "output_rows": problem.output_rows()}
        checkpoint = None
        if store is not None:
            fp = reduced_sweep_fingerprint(problem.operator, rhs, freqs, **options)
            checkpoint = open_store(store, "reduced", fp, {
                "problem": problem.name, "n": problem.n, "n_frequencies": int(freqs.size)})
        report = ((lambda m: logger.info("%s: %s", problem.name, m)) if progress else None)
        result = reduced_sweep(problem.operator, rhs, freqs, progress=report,
                               checkpoint=checkpoint, **options)
        outputs = _reduced_outputs(problem, result.basis, result.coordinates, freqs)
        meta = dict(result.metadata)
        solver = {**meta.pop("solver"), "n": problem.n}
        meta["max_indicator_hz"] = float(freqs[int(np.argmax(result.indicator))])
        if not result.converged:
            logger.warning("%s: reduced sweep not converged (max indicator %.3g > tol %.3g)",
                           problem.name, result.indicator.max(), self.tol)
        metadata = {"method": "reduced", "problem": problem.name,
                    "n_frequencies": int(freqs.size), "solver": solver, "reduced": meta,
                    "checkpoint": meta.get("checkpoint"),
                    "wall_time_s": round(time.perf_counter() - start, 6)}
        solutions = {i: result.solution(i) for i in keep}
        return SweepResult(freqs, outputs, solutions, {}, metadata)


def _reduced_outputs(problem: FrequencyProblem, basis: np.ndarray, coords: np.ndarray,
                     freqs: np.ndarray) -> dict[str, np.ndarray]:
    """Every output at every frequency from the reduced coordinates ``y`` (``x = V y``):
    ``coords`` (m, n_f), or (m, k, n_f) for ``k`` load cases, whose outputs see ``y`` of
    shape (m, k). All outputs of one frequency see the same ``y`` (so a model may share
    work between them)."""
    return reduced_outputs(problem, basis)(coords, freqs)


def reduced_outputs(problem: FrequencyProblem, basis: np.ndarray
                    ) -> Callable[[np.ndarray, np.ndarray], dict[str, np.ndarray]]:
    """The outputs of ``problem`` on the basis ``V``, prepared once: a function of the
    reduced coordinates ``coords`` (m, n_f) or (m, k, n_f) and the frequencies (Hz) that
    returns every output at every frequency, as :meth:`Reduced.run` does. Many solutions
    on one basis (the designs of :func:`~vibroacoustic.solve.reduced.design_sweep`) share
    the preparation (e.g. the basis's rows on the wing)."""
    outputs = problem.outputs
    if isinstance(outputs, Mapping):
        evaluators = {name: _reduced_evaluator(o, basis) for name, o in outputs.items()}

        def evaluate(y: np.ndarray, omega: float) -> dict[str, np.ndarray]:
            return _numeric_outputs({name: e(y, omega) for name, e in evaluators.items()},
                                    omega)
    else:
        def evaluate(y: np.ndarray, omega: float) -> dict[str, np.ndarray]:
            return problem.evaluate(basis @ y, omega)

    def at(coords: np.ndarray, freqs: np.ndarray) -> dict[str, np.ndarray]:
        with single_blas_thread():  # small products per frequency (vibroacoustic._threads)
            rows = [evaluate(coords[..., i], float(angular_frequency(float(f))))
                    for i, f in enumerate(freqs)]
        return {k: np.stack([r[k] for r in rows]) for k in rows[0]}

    return at


def _reduced_evaluator(output: Output, basis: np.ndarray
                       ) -> Callable[[np.ndarray, float], Any]:
    if output.reduced is not None:
        return output.reduced(basis)
    return lambda y, omega: output.evaluate(basis @ y, omega)
