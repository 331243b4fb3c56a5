"""Direct frequency sweeps in parallel, with checkpoints: one factorisation per frequency.

:func:`direct_sweep` solves ``A(omega) x = b`` at every frequency of a list, with
``omega = 2 pi f`` and ``A(omega) = sum_j f_j(omega) A_j`` an assembled
:class:`~vibroacoustic.system.affine.AffineOperator`. The frequencies are cut into chunks;
each chunk is one task of :func:`vibroacoustic.parallel.run_tasks`, so chunks run on local
worker processes (default), on a Dask cluster, or in this process (``"serial"``). The
operator is sent to each worker once. An ``outputs`` function, evaluated on the worker,
reduces each solution to the few numbers wanted (a wing acceleration, a radiated power)
so that only those travel back.

With ``checkpoint_dir`` every finished chunk is stored at once. A sweep that was killed,
run again with the same arguments and folder, solves only the chunks that are missing,
and its result is bit-identical to that of an uninterrupted run: each frequency is solved
the same way wherever and whenever it runs (one BLAS thread per task, and Scotch's random
generator reset before each MUMPS factorisation, see
:func:`~vibroacoustic.solve.direct.scotch_random_reset`), and stored arrays come back bit for bit. The folder's fingerprint covers the operator, the
right-hand side, the frequencies, the chunk size, the back-end and its options, and the
code of ``outputs``; a folder written with other inputs is refused.

The direct sweep is the reference for reduced-order sweeps and the method for small
problems; each frequency costs a full factorisation. It is the sweep engine's
:class:`~vibroacoustic.solve.methods.Direct` method on a constant load
(:func:`vibroacoustic.solve.frequency.sweep`), with local worker processes as the default.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .. import _validate as check
from ..system.affine import AffineOperator
from .frequency import Direct, Executor, FrequencyProblem, sweep
from .problem import check_load
from .methods import MAX_DEFAULT_CHUNKS

if TYPE_CHECKING:
    import distributed

__all__ = ["DirectSweepResult", "MAX_DEFAULT_CHUNKS", "direct_sweep"]

@dataclass(frozen=True)
class DirectSweepResult:
    """Outputs of a direct sweep, stacked over frequency.

    Attributes
    ----------
    frequencies_hz : ndarray, shape (n_f,)
        Frequencies, Hz, in the order given.
    outputs : dict of str to ndarray
        Each output of ``outputs(x, omega)`` with a leading frequency axis, shape
        ``(n_f, ...)``; ``{"x": ...}`` by default.
    factor_time_s : ndarray, shape (n_f,)
        Wall time of each factorisation, s.
    solve_time_s : ndarray, shape (n_f,)
        Wall time of each solve (forward and back substitution), s.
    frequency_time_s : ndarray, shape (n_f,)
        Wall time of each frequency on its worker (operator evaluation, factorisation,
        solve and outputs), s.
    metadata : dict
        ``solver`` (back-end, options, size and versions of the factorisations, and
        ``history_independent``: whether each solution depends on its matrix alone, false
        only for MUMPS where Scotch's generator could not be reset),
        ``n_frequencies``, ``chunk_size``, ``n_chunks``, ``n_chunks_from_checkpoint``,
        ``scheduler``, ``n_workers`` (workers of this run; 0 when every chunk came from the
        checkpoint), ``n_worker_processes`` (distinct processes that solved the chunks, over
        all runs of a resumed sweep), ``wall_time_s`` (this run), ``checkpoint_dir`` and
        ``fingerprint``.
        Timings and the run description differ between runs; the outputs do not.
    """

    frequencies_hz: np.ndarray
    outputs: dict[str, np.ndarray]
    factor_time_s: np.ndarray
    solve_time_s: np.ndarray
    frequency_time_s: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        """``outputs[name]``."""
        try:
            return self.outputs[name]
        except KeyError:
            raise KeyError(f"no output {name!r}: the sweep has {sorted(self.outputs)}") from None


def direct_sweep(
    operator: AffineOperator,
    rhs: ArrayLike,
    frequencies_hz: Sequence[float] | ArrayLike,
    outputs: Callable[[np.ndarray, float], Mapping[str, Any]] | None = None,
    *,
    backend: str = "auto",
    solver_options: Mapping[str, Any] | None = None,
    chunks: int | None = None,
    scheduler: str | distributed.Client | None = None,
    n_workers: int | None = None,
    checkpoint_dir: str | os.PathLike[str] | None = None,
    progress: bool = True,
) -> DirectSweepResult:
    """Solve ``operator(2 pi f) x = rhs`` at every frequency ``f`` by sparse LU.

    Parameters
    ----------
    operator : AffineOperator
        ``A(omega) = sum_j f_j(omega) A_j``, square, assembled once.
    rhs : array, shape (n,) or (n, k)
        Right-hand side (frequency-independent); ``k`` columns share each factorisation.
    frequencies_hz : sequence of float
        Frequencies, Hz: finite, > 0, non-empty; solved and returned in this order.
    outputs : callable, optional
        ``outputs(x, omega) -> dict`` of names to arrays or numbers, evaluated on the
        worker for the solution ``x`` at angular frequency ``omega`` (rad/s); only these
        travel back and are stored. Same names and shapes at every frequency. Default
        ``{"x": x}``. Must be serialisable by cloudpickle (a lambda or closure will do).
    backend : {"auto", "mumps", "superlu", "petsc"}
        Direct solver (:func:`vibroacoustic.solve.direct.factorize`). ``"auto"`` is
        resolved here, once, so that every chunk uses the same back-end.
    solver_options : mapping, optional
        Back-end options passed to ``factorize`` (e.g. ``{"ordering": "pord"}`` for
        MUMPS); part of the checkpoint fingerprint.
    chunks : int, optional
        Frequencies per task. Default: the frequencies cut into at most
        :data:`MAX_DEFAULT_CHUNKS` chunks. Smaller chunks lose less work when killed and
        balance better; larger ones have less overhead. Part of the checkpoint fingerprint.
    scheduler : None, "serial", str or distributed.Client, optional
        Where chunks run (:func:`vibroacoustic.parallel.run_tasks`): default local worker
        processes; ``"serial"`` in this process; ``"tcp://host:port"`` a running cluster.
    n_workers : int, optional
        Worker processes of the local cluster; default one per core, at most one per
        chunk.
    checkpoint_dir : path, optional
        Folder of a :class:`~vibroacoustic.checkpoint.CheckpointStore`: finished chunks are
        saved there at once, and a re-run with the same inputs skips them.
    progress : bool, optional
        Show a progress bar over chunks.

    Returns
    -------
    DirectSweepResult

    Raises
    ------
    ValueError
        Bad arguments (the message names the parameter and value).
    vibroacoustic.checkpoint.CheckpointMismatchError
        ``checkpoint_dir`` holds results of a sweep with other inputs.
    vibroacoustic.parallel.TaskError
        A chunk failed (e.g. a singular matrix); chunks finished before are kept in the
        checkpoint.

    Examples
    --------
    >>> result = direct_sweep(op, b, np.arange(10.0, 2001.0),            # doctest: +SKIP
    ...                       lambda x, w: {"wing_a": -w**2 * x[wing_dofs]},
    ...                       checkpoint_dir="runs/in_water")
    >>> result["wing_a"].shape                                           # doctest: +SKIP
    (1991, 12)
    """
    start = time.perf_counter()
    if not isinstance(operator, AffineOperator):
        raise ValueError(f"operator of type {type(operator).__name__} is not allowed: must be "
                         "a vibroacoustic.system.affine.AffineOperator")
    if operator.shape[0] != operator.shape[1]:
        raise ValueError(f"operator.shape={operator.shape} is not allowed: must be square")
    b = check_load(np.asarray(rhs), operator.shape[0], "rhs")
    freqs = check.positive_array("frequencies_hz", frequencies_hz)
    if outputs is not None and not callable(outputs):
        raise ValueError(f"outputs={outputs!r} is not allowed: must be a callable "
                         "outputs(x, omega) -> dict, or None")
    if solver_options is not None and not isinstance(solver_options, Mapping):
        raise ValueError(f"solver_options={solver_options!r} is not allowed: must be a dict of "
                         "back-end option names to values, or None")
    method = Direct(backend=backend, solver_options=dict(solver_options or {}), chunks=chunks)
    problem = FrequencyProblem(operator, b, outputs, name="direct_sweep")
    result = sweep(problem, freqs, method, store=checkpoint_dir,
                   executor=Executor(scheduler, n_workers), progress=progress)
    meta = result.metadata
    solver = {k: v for k, v in meta["solver"].items()
              if k not in ("n_frequencies", "total_factor_time_s", "total_solve_time_s")}
    metadata = {
        "solver": solver, "n_frequencies": int(freqs.size),
        "chunk_size": meta["direct"]["chunk_size"], "n_chunks": meta["direct"]["n_chunks"],
        **{k: meta["direct"][k] for k in ("n_chunks_from_checkpoint", "scheduler",
                                          "n_workers", "n_worker_processes")},
        "wall_time_s": round(time.perf_counter() - start, 6),
        "checkpoint_dir": None if checkpoint_dir is None else os.fspath(checkpoint_dir),
        "fingerprint": meta["fingerprint"],
    }
    return DirectSweepResult(frequencies_hz=result.freq_hz, outputs=result.outputs,
                             factor_time_s=result.timings["factor_time_s"],
                             solve_time_s=result.timings["solve_time_s"],
                             frequency_time_s=result.timings["frequency_time_s"],
                             metadata=metadata)
