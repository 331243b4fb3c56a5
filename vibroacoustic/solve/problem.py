"""What the sweep engine solves and returns: problems, outputs, results, stores, executors.

A model builder describes a frequency problem with these objects and hands it to
:func:`vibroacoustic.solve.frequency.sweep`; see that module for the engine itself.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..checkpoint import CheckpointStore
from ..system import AffineLoad
from ..system.affine import AffineOperator

if TYPE_CHECKING:
    import distributed

__all__ = [
    "Checkpoints",
    "Executor",
    "FrequencyProblem",
    "Output",
    "OutputFunction",
    "Store",
    "SweepResult",
    "check_load",
    "open_store",
]

logger = logging.getLogger(__name__)

#: ``outputs(x, omega) -> {name: value}``: every output at once, from the solution ``x``
#: (the problem's unknowns, one column per load case) at ``omega`` (rad/s).
OutputFunction = Callable[[np.ndarray, float], Mapping[str, Any]]


@dataclass(frozen=True)
class Output:
    """One output of a frequency problem (a wing acceleration, a radiated power, ...).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(x, omega) -> array``: the value from a solution ``x`` of the problem's
        unknowns at angular frequency ``omega`` (rad/s). Same shape at every frequency.
    reduced : callable, optional
        ``reduced(basis) -> g`` with ``g(y, omega) -> array`` equal to
        ``evaluate(basis @ y, omega)``, computed from the reduced coordinates ``y`` (the
        work on ``basis`` done once). Without it a reduced sweep forms ``basis @ y``.
    rows : array of int, optional
        The unknowns ``evaluate`` reads; a reduced sweep weights its error indicator to
        them (a small response among large ones is then controlled to the same relative
        accuracy).
    """

    evaluate: Callable[[np.ndarray, float], ArrayLike]
    reduced: Callable[[np.ndarray], Callable[[np.ndarray, float], ArrayLike]] | None = None
    rows: np.ndarray | None = None


def _solution_output(x: np.ndarray, omega: float) -> dict[str, np.ndarray]:
    return {"x": x}


class FrequencyProblem:
    """``A(omega) x = b(omega)`` and the outputs wanted from ``x``.

    Parameters
    ----------
    operator : AffineOperator
        Square ``n x n``, on the unknowns solved for (prescribed or inactive DOFs removed).
    load : array (n,) or (n, k), or AffineLoad
        Right-hand side(s): ``k`` columns are load cases that share each factorisation (the
        outputs then see ``x`` of shape ``(n, k)``). An :class:`AffineLoad` depends on
        frequency, ``b(omega) = sum_j g_j(omega) b_j``.
    outputs : mapping of str to Output, or callable, optional
        Named :class:`Output` objects, or one function ``outputs(x, omega) -> dict``
        (direct sweeps only). Default: the whole solution, ``{"x": x}``.
    name : str, optional
        Label for logs, checkpoint folders and metadata (e.g. ``"water-two_stage"``).
    """

    def __init__(self, operator: AffineOperator, load: ArrayLike | AffineLoad,
                 outputs: Mapping[str, Output] | OutputFunction | None = None, *,
                 name: str = "problem") -> None:
        if not isinstance(operator, AffineOperator):
            raise ValueError(f"operator of type {type(operator).__name__} is not allowed: must "
                             "be a vibroacoustic.system.affine.AffineOperator")
        n = operator.shape[0]
        if operator.shape != (n, n):
            raise ValueError(f"operator.shape={operator.shape} is not allowed: must be square")
        self.operator = operator
        self.load = check_load(load, n)
        if outputs is None:
            outputs = _solution_output
        if isinstance(outputs, Mapping):
            if not outputs:
                raise ValueError("outputs={} is not allowed: name at least one Output")
            for key, value in outputs.items():
                if not isinstance(key, str) or not isinstance(value, Output):
                    raise ValueError(f"outputs entry {key!r}: {type(value).__name__} is not "
                                     "allowed: must map names (str) to Output objects")
            outputs = dict(outputs)
        elif not callable(outputs):
            raise ValueError(f"outputs={outputs!r} is not allowed: must be a mapping of names "
                             "to Output, a callable outputs(x, omega) -> dict, or None")
        self.outputs = outputs
        if not isinstance(name, str) or not name:
            raise ValueError(f"name={name!r} is not allowed: must be a non-empty string")
        self.name = name

    @property
    def n(self) -> int:
        """Unknowns."""
        return int(self.operator.shape[0])

    @property
    def constant_load(self) -> np.ndarray | None:
        """The load if it does not depend on frequency, else ``None``."""
        return self.load if isinstance(self.load, np.ndarray) else None

    def load_at(self, omega: float) -> np.ndarray:
        """``b(omega)``."""
        if isinstance(self.load, np.ndarray):
            return self.load
        return np.asarray(self.load(omega))

    def output_rows(self) -> np.ndarray | None:
        """The unknowns the outputs read (``None``: not known, or all of them)."""
        if not isinstance(self.outputs, Mapping):
            return None
        rows = [o.rows for o in self.outputs.values()]
        if any(r is None for r in rows):
            return None
        return np.unique(np.concatenate([np.asarray(r, dtype=np.int64).ravel() for r in rows]))

    def evaluate(self, x: np.ndarray, omega: float) -> dict[str, np.ndarray]:
        """Every output at one solution (same names and shapes at every frequency)."""
        if isinstance(self.outputs, Mapping):
            values: Mapping[str, Any] = {k: o.evaluate(x, omega)
                                         for k, o in self.outputs.items()}
        else:
            values = self.outputs(x, omega)
        return _numeric_outputs(values, omega)

    def fingerprint_parts(self) -> dict[str, Any]:
        """What decides the results, for a checkpoint fingerprint."""
        outputs: Any = self.outputs
        if isinstance(outputs, Mapping):
            outputs = {k: (o.evaluate, o.reduced) for k, o in outputs.items()}
        return {"operator": self.operator, "load": self.load, "outputs": outputs}

    def __repr__(self) -> str:
        names = list(self.outputs) if isinstance(self.outputs, Mapping) else "function"
        return f"FrequencyProblem({self.name!r}, n={self.n}, outputs={names})"


def check_load(load: Any, n: int, name: str = "load") -> np.ndarray | AffineLoad:
    """``load`` as a right-hand side of ``n`` unknowns: an :class:`AffineLoad` or a finite
    numeric array of shape ``(n,)`` or ``(n, k)``; the message names it ``name``."""
    if isinstance(load, AffineLoad):
        if load.shape[0] != n or len(load.shape) not in (1, 2):
            raise ValueError(f"{name}.shape={load.shape} is not allowed: must be ({n},) or "
                             f"({n}, k) for an operator of {n} unknowns")
        return load
    b = np.asarray(load)
    if b.dtype.kind not in "biufc":
        raise ValueError(f"{name} of dtype {b.dtype} is not allowed: must be numeric")
    if b.ndim not in (1, 2) or b.shape[0] != n:
        raise ValueError(f"{name}.shape={b.shape} is not allowed: must be ({n},) or ({n}, k) "
                         f"for an operator of {n} unknowns")
    if not np.all(np.isfinite(b)):
        raise ValueError(f"{name} has NaN or infinite entries: not allowed")
    return b


def _numeric_outputs(values: Any, omega: float) -> dict[str, np.ndarray]:
    frequency_hz = omega / (2.0 * np.pi)
    if not isinstance(values, Mapping) or not values:
        raise ValueError(f"outputs(x, omega) at {frequency_hz:.6g} Hz returned "
                         f"{type(values).__name__} {values!r:.80}: must be a non-empty dict of "
                         "names to arrays or numbers")
    out = {}
    for name, value in values.items():
        arr = np.asarray(value)
        if not isinstance(name, str) or arr.dtype.hasobject:
            raise ValueError(f"outputs(x, omega) entry {name!r} at {frequency_hz:.6g} Hz is "
                             "not allowed: names must be strings and values numeric arrays "
                             "or numbers")
        out[name] = arr
    return out


@dataclass(frozen=True)
class SweepResult:
    """What :func:`sweep` returns.

    Attributes
    ----------
    freq_hz : ndarray, shape (n_f,)
        Frequencies, Hz, in the order given.
    outputs : dict of str to ndarray
        Each output with a leading frequency axis, shape ``(n_f, ...)``.
    solutions : dict of int to ndarray
        The full solution at the frequency indices asked for with ``keep_solutions``.
    timings : dict of str to ndarray
        Per-frequency wall times of a direct sweep (``factor_time_s``, ``solve_time_s``,
        ``frequency_time_s``), s; empty for a reduced sweep.
    metadata : dict
        ``method``, ``problem``, ``n_frequencies``, ``solver`` (back-end, options,
        versions, ``n``), the method's own record (``reduced``: expansion points,
        factorisations, indicator, ...; direct: chunks, workers), ``checkpoint``,
        ``wall_time_s``.
    """

    freq_hz: np.ndarray
    outputs: dict[str, np.ndarray]
    solutions: dict[int, np.ndarray] = field(default_factory=dict)
    timings: dict[str, np.ndarray] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        """``outputs[name]``."""
        try:
            return self.outputs[name]
        except KeyError:
            raise KeyError(f"no output {name!r}: the sweep has {sorted(self.outputs)}") from None


@dataclass(frozen=True)
class Checkpoints:
    """A folder of checkpoints, one sub-folder per sweep, named by method, label and the
    first 16 hex digits of the inputs' fingerprint (``<method>-<label>-<fingerprint>``):
    sweeps with other inputs get other folders, and a finished one is read back by any
    run with the same inputs."""

    root: str | os.PathLike[str]
    label: str

    def store(self, kind: str, fingerprint: str, info: Mapping[str, Any]) -> CheckpointStore:
        folder = Path(self.root) / f"{kind}-{self.label}-{fingerprint[:16]}"
        return CheckpointStore(folder, fingerprint, info=dict(info))


Store = str | os.PathLike[str] | CheckpointStore | Checkpoints | None


def open_store(store: Store, kind: str, fingerprint: str,
               info: Mapping[str, Any]) -> CheckpointStore | None:
    """The checkpoint store of one sweep (``None`` without checkpoints)."""
    if store is None:
        return None
    if isinstance(store, Checkpoints):
        return store.store(kind, fingerprint, info)
    if isinstance(store, CheckpointStore):
        if store.fingerprint != fingerprint:
            raise ValueError(f"store has fingerprint {store.fingerprint!r}, this sweep "
                             f"{fingerprint!r}: pass a folder, or a store opened with the "
                             "fingerprint of the same inputs")
        return store
    if isinstance(store, str | os.PathLike):
        return CheckpointStore(store, fingerprint, info=dict(info))
    raise ValueError(f"store of type {type(store).__name__} is not allowed: must be a folder "
                     "(str or path), a CheckpointStore, a Checkpoints or None")


@dataclass(frozen=True)
class Executor:
    """Where the work runs (:func:`vibroacoustic.parallel.run_tasks`).

    Parameters
    ----------
    scheduler : None, "serial", str or distributed.Client
        ``None`` with ``n_workers``: a local cluster of that many processes (one BLAS
        thread each); ``"serial"``: this process, one BLAS thread per task (what worker
        processes do, so results agree bit for bit with theirs); an address such as
        ``"tcp://host:8786"`` or a ``Client``: a running Dask cluster.
    n_workers : int, optional
        Worker processes of the local cluster.
    """

    scheduler: str | distributed.Client | None = None
    n_workers: int | None = None

    def __post_init__(self) -> None:
        from ..parallel import check_scheduler

        check_scheduler(self.scheduler, self.n_workers)  # before any set-up, by name

    def run(self, function: Callable[[Any], Any], tasks: Sequence[Any], *, keys: Sequence[str],
            checkpoint: CheckpointStore | None, progress: bool) -> tuple[list[Any], dict[str, Any]]:
        from ..parallel import run_tasks

        results, report = run_tasks(function, list(tasks), scheduler=self.scheduler,
                                    n_workers=self.n_workers, checkpoint=checkpoint,
                                    keys=list(keys), progress=progress, return_report=True)
        return results, report


def _in_process(function: Callable[[Any], Any], tasks: Sequence[Any], *, keys: Sequence[str],
                checkpoint: CheckpointStore | None, progress: bool
                ) -> tuple[list[Any], dict[str, Any]]:
    """Run the tasks here with this process's BLAS threads, checkpointing each result."""
    from tqdm import tqdm

    start = time.perf_counter()
    results: list[Any] = []
    n_stored = 0
    for key, task in tqdm(list(zip(keys, tasks)), desc="tasks", unit="task",
                          disable=not progress, leave=False):
        stored = None if checkpoint is None else checkpoint.get(key)
        if stored is not None:
            results.append(stored)
            n_stored += 1
            continue
        result = function(task)
        if checkpoint is not None:
            checkpoint.save(key, result)
            result = checkpoint.load(key)
        results.append(result)
    report = {"scheduler": "this process", "n_workers": 1 if n_stored < len(tasks) else 0,
              "n_tasks": len(tasks), "n_run": len(tasks) - n_stored,
              "n_from_checkpoint": n_stored, "wall_time_s": round(time.perf_counter() - start, 6)}
    return results, report


