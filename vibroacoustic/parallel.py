"""Run independent tasks over local processes or a Dask cluster, checkpointing each result.

:func:`run_tasks` is the one path for frequency chunks, expansion points and parameter
studies (many ring designs or hull variants): ``function(task)`` for every task, results
in task order.

Schedulers
    ``scheduler=None`` (default) starts a :class:`distributed.LocalCluster` of worker
    *processes* on loopback (``127.0.0.1``, one thread each, no dashboard, nothing
    listening beyond loopback) and closes it afterwards. ``"serial"`` runs the tasks one
    after another in this process, for debugging and tests. An address such as
    ``"tcp://10.0.0.5:8786"`` connects to a running ``dask scheduler`` and its workers;
    an existing :class:`distributed.Client` may be passed too (it is left open).

BLAS threads
    Each task runs with one BLAS/OpenMP thread, so that ``n`` workers on ``n`` cores do
    not start ``n x n`` threads (on the project's 2-core machines two BLAS threads made a
    MUMPS factorisation only 1.4x faster than one, so two single-threaded processes get
    more out of the cores). Two mechanisms, because neither covers every case:

    - a local cluster's workers get ``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``,
      ``MKL_NUM_THREADS`` and their kin (:data:`BLAS_THREAD_VARIABLES`) set to 1 in their
      environment before they start (``env=`` of the nanny): read by every BLAS and
      OpenMP runtime when it loads, before any pool exists;
    - every task, wherever it runs (a cluster someone else started, serial mode), runs
      inside ``threadpoolctl.threadpool_limits(1)`` when threadpoolctl is installed,
      which resizes the pools of the BLAS and OpenMP libraries already loaded.

    One thread per task also makes the arithmetic of a task independent of where it ran:
    a local cluster, a killed worker's task run again on another worker, and the serial
    mode give bit-identical results (measured on ``study fig16``, the coarse glider in
    water at three frequencies, every variable of ``results.nc``; tested on a case file and
    on the glider in water, each with a worker killed mid-task:
    ``tests/test_parallel_models.py``). What differs is the command's default path, the
    tasks run in this process with BLAS and MUMPS threads on every core: threaded sums
    add in another order, which moved the same study's results by up to 1.6e-10 relative
    (3e-12 relative on its dB levels). A checkpointed run resumed in the same mode is
    bit-identical.

Lost workers
    A worker process that dies mid-task (killed, out of memory) costs only its task: the
    scheduler reschedules it on another worker, up to Dask's
    ``distributed.scheduler.allowed-failures`` (3) times before it gives up with
    ``KilledWorker``. ``retries`` re-runs a task that *raised*, for transient failures.
    Tasks may therefore run more than once and must not depend on running once.

Failures
    A task that raises (after its retries) stops the run with :class:`TaskError`: tasks
    not yet finished are cancelled; those finished are already in the checkpoint.

Checkpoints
    With a :class:`~vibroacoustic.checkpoint.CheckpointStore`, every result is saved the
    moment it arrives (in completion order) and tasks already stored are not submitted
    again; a run killed at any point and started again continues where it stopped.

Scripts that use the default local cluster must guard their entry point with
``if __name__ == "__main__":``: worker processes are started with ``spawn`` and import
the main module.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import os
import time
import uuid
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from tqdm import tqdm

if TYPE_CHECKING:
    import distributed

__all__ = ["BLAS_THREAD_VARIABLES", "TaskError", "check_scheduler", "restore_environment",
           "run_tasks"]

logger = logging.getLogger(__name__)

#: Environment variables set to ``"1"`` in local worker processes (see module docstring).
BLAS_THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)

_SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")


class TaskError(RuntimeError):
    """A task raised; the message names the task, the original error is its ``__cause__``."""

    def __init__(self, message: str, index: int, key: str) -> None:
        super().__init__(message)
        self.index = index
        self.key = key


def _import_distributed() -> Any:
    try:
        return importlib.import_module("distributed")
    except ImportError as err:
        raise ImportError(
            "parallel runs (scheduler=None or a cluster address) need dask.distributed: "
            "pip install 'vibroacoustic[parallel]', or pass scheduler='serial'"
        ) from err


@contextlib.contextmanager
def _one_blas_thread() -> Iterator[None]:
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # the local cluster's environment still limits BLAS
        yield
        return
    with threadpool_limits(limits=1):
        yield


def _execute(function: Callable[[Any], Any], task: Any) -> Any:
    """Run one task with one BLAS thread (on a worker, or here in serial mode)."""
    with _one_blas_thread():
        return function(task)


def _available_cores() -> int:
    """Cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS, Windows
        return os.cpu_count() or 1


def _identity(value: Any) -> Any:
    return value


def _check_scheduler(scheduler: Any) -> str:
    """``"local"``, ``"serial"``, ``"address"`` or ``"client"``."""
    if scheduler is None:
        return "local"
    if isinstance(scheduler, str):
        if scheduler == "serial":
            return "serial"
        if scheduler.startswith(_SCHEMES) and len(scheduler) > scheduler.index("//") + 2:
            return "address"
    else:
        try:
            from distributed import Client
        except ImportError:
            pass  # then no object can be a Client
        else:
            if isinstance(scheduler, Client):
                return "client"
    raise ValueError(
        f"scheduler={scheduler!r} is not allowed: must be None (local worker processes), "
        "'serial' (in this process), a scheduler address such as 'tcp://host:8786', or a "
        "distributed.Client"
    )


def _check_n_workers(n_workers: Any, mode: str, scheduler: Any) -> int | None:
    if n_workers is None:
        return None
    if isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1:
        raise ValueError(f"n_workers={n_workers!r} is not allowed: must be an integer >= 1 "
                         "or None")
    if mode != "local":
        raise ValueError(
            f"n_workers={n_workers!r} is not allowed with scheduler={scheduler!r}: it sizes the "
            "local cluster only (scheduler=None); a running cluster has the workers it was "
            "started with, and 'serial' runs in this process"
        )
    return n_workers


def check_scheduler(scheduler: Any, n_workers: Any = None) -> None:
    """Refuse, naming the value, a ``scheduler`` or ``n_workers`` that :func:`run_tasks`
    would refuse; for callers that check their options before a long set-up."""
    _check_n_workers(n_workers, _check_scheduler(scheduler), scheduler)


def _task_keys(keys: Sequence[str] | None, n_tasks: int) -> list[str]:
    if keys is None:
        return [f"task-{i:06d}" for i in range(n_tasks)]
    out = list(keys)
    if len(out) != n_tasks:
        raise ValueError(f"len(keys)={len(out)} does not match len(tasks)={n_tasks}: "
                         "one key per task")
    seen: set[str] = set()
    for key in out:
        if key in seen:
            raise ValueError(f"keys has {key!r} more than once: each task needs its own key")
        seen.add(key)
    return out


@contextlib.contextmanager
def _client(mode: str, scheduler: Any, n_workers: int,
            cluster_options: Mapping[str, Any] | None) -> Iterator[Any]:
    distributed = _import_distributed()
    if mode == "client":
        yield scheduler
        return
    if mode == "address":
        with distributed.Client(scheduler, set_as_default=False) as client:
            yield client
        return
    options: dict[str, Any] = {
        "n_workers": n_workers,
        "threads_per_worker": 1,
        "processes": True,
        "host": "127.0.0.1",
        "dashboard_address": None,
        # No dashboard; the scheduler's small HTTP endpoint (health, metrics) on a free
        # loopback port, so that several clusters on one machine do not compete for 8787.
        "scheduler_kwargs": {"dashboard": False, "dashboard_address": "127.0.0.1:0"},
        "env": {name: "1" for name in BLAS_THREAD_VARIABLES},
    }
    options.update(cluster_options or {})
    with _environment_kept(BLAS_THREAD_VARIABLES), \
            distributed.LocalCluster(**options) as cluster, \
            distributed.Client(cluster, set_as_default=False) as client:
        yield client


@contextlib.contextmanager
def _environment_kept(names: Sequence[str]) -> Iterator[None]:
    """Put back this process's values of ``names`` afterwards.

    Starting worker processes, distributed (2026.11) writes ``OMP_NUM_THREADS=1`` and its
    kin into this process's own environment (its ``pre-spawn-environ``); the processes this
    one starts later would then inherit one BLAS thread and compute differently in the
    last bits from this process (measured: a reduced sweep resumed after a killed
    subprocess differed at 1e-16 relative)."""
    before = {name: os.environ.get(name) for name in names}
    try:
        yield
    finally:
        restore_environment(before)


def restore_environment(values: Mapping[str, str | None]) -> None:
    """Set each variable of ``values`` in this process's environment (remove it where the
    value is ``None``): e.g. the BLAS thread variables saved before starting a cluster of
    one's own, which distributed overwrites in the starting process."""
    for name, value in values.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


def _fail(err: BaseException, index: int, key: str) -> TaskError:
    return TaskError(f"task {index} (key {key!r}) failed: {type(err).__name__}: {err}",
                     index, key)


def run_tasks(
    function: Callable[[Any], Any],
    tasks: Iterable[Any],
    *,
    scheduler: str | distributed.Client | None = None,
    n_workers: int | None = None,
    checkpoint: Any = None,
    keys: Sequence[str] | None = None,
    retries: int = 1,
    progress: bool = True,
    cluster_options: Mapping[str, Any] | None = None,
    return_report: bool = False,
) -> list[Any] | tuple[list[Any], dict[str, Any]]:
    """``[function(task) for task in tasks]``, in parallel, checkpointed, in task order.

    Parameters
    ----------
    function : callable
        ``function(task) -> result``; sent to the workers once (it may carry large data,
        e.g. an assembled operator, in a closure or ``functools.partial``). It must be
        serialisable by cloudpickle, and importable on the workers if it is defined in a
        module. With ``checkpoint``, results must be mappings that
        :meth:`~vibroacoustic.checkpoint.CheckpointStore.save` accepts.
    tasks : iterable
        One argument per task (small: each travels with its task); read once, up front.
    scheduler : None, "serial", str or distributed.Client, optional
        Where the tasks run; see the module docstring. Default: a local cluster of
        processes.
    n_workers : int, optional
        Worker processes of the local cluster (``scheduler=None`` only); default the
        number of CPU cores, at most the number of tasks to run.
    checkpoint : vibroacoustic.checkpoint.CheckpointStore, optional
        Stores each result as it arrives; tasks whose key it already holds are loaded,
        not run. Returned results are then those read back from the store, so a resumed
        run returns exactly what an uninterrupted one does.
    keys : sequence of str, optional
        One checkpoint key per task (default ``"task-000000"``, ``"task-000001"``, ...).
    retries : int, optional
        Times a task that raised is run again on the cluster before the run fails (default
        1; serial runs do not retry). Worker loss is handled by the scheduler
        independently of this.
    progress : bool, optional
        Show a progress bar of finished tasks.
    cluster_options : mapping, optional
        Extra keyword arguments of :class:`distributed.LocalCluster`, overriding the
        defaults (e.g. ``{"memory_limit": "8GiB"}``).
    return_report : bool, optional
        Also return a dict: ``scheduler``, ``n_workers``, ``n_tasks``, ``n_run``,
        ``n_from_checkpoint``, ``wall_time_s``.

    Returns
    -------
    list
        The results, in the order of ``tasks`` (and the report, if asked for).

    Raises
    ------
    TaskError
        A task raised (after its retries); names the task's index and key, with the
        original exception as ``__cause__``. Results finished before it are checkpointed.
    ValueError
        A bad argument; the message names it.
    """
    start = time.perf_counter()
    if not callable(function):
        raise ValueError(f"function={function!r} is not allowed: must be callable")
    if isinstance(tasks, str | bytes) or not isinstance(tasks, Iterable):
        raise ValueError(f"tasks of type {type(tasks).__name__} is not allowed: must be a "
                         "list, tuple or other iterable of task arguments")
    mode = _check_scheduler(scheduler)
    workers = _check_n_workers(n_workers, mode, scheduler)
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries={retries!r} is not allowed: must be an integer >= 0")
    if checkpoint is not None and not all(callable(getattr(checkpoint, m, None))
                                          for m in ("keys", "save", "load", "get")):
        raise ValueError(f"checkpoint of type {type(checkpoint).__name__} is not allowed: "
                         "must be a vibroacoustic.checkpoint.CheckpointStore (or an object "
                         "with its keys, save, load and get methods) or None")
    task_list = list(tasks)
    n_tasks = len(task_list)
    task_keys = _task_keys(keys, n_tasks)

    results: list[Any] = [None] * n_tasks
    pending = list(range(n_tasks))
    if checkpoint is not None:
        stored = set(checkpoint.keys())
        for i in [i for i in pending if task_keys[i] in stored]:
            results[i] = checkpoint.get(task_keys[i])  # None: unreadable, moved aside
        pending = [i for i in pending if task_keys[i] not in stored or results[i] is None]
    n_resumed = n_tasks - len(pending)
    if n_resumed:
        logger.info("%d of %d tasks loaded from checkpoint %s", n_resumed, n_tasks,
                    getattr(checkpoint, "folder", checkpoint))

    def finish(i: int, result: Any) -> None:
        if checkpoint is not None:
            checkpoint.save(task_keys[i], result)
            result = checkpoint.load(task_keys[i])
        results[i] = result

    bar = tqdm(total=n_tasks, initial=n_resumed, desc="tasks", unit="task",
               disable=not progress, leave=False)
    report: dict[str, Any] = {"scheduler": "serial" if mode == "serial" else
                              "local" if mode == "local" else str(scheduler),
                              "n_tasks": n_tasks, "n_run": len(pending),
                              "n_from_checkpoint": n_resumed}
    try:
        if not pending:
            report["n_workers"] = 0
        elif mode == "serial":
            report["n_workers"] = 1
            for i in pending:
                try:
                    result = _execute(function, task_list[i])
                except Exception as err:
                    raise _fail(err, i, task_keys[i]) from err
                finish(i, result)
                bar.update()
        else:
            n_local = workers or max(1, min(_available_cores(), len(pending)))
            _run_on_cluster(function, task_list, task_keys, pending, finish, bar, mode,
                            scheduler, n_local, retries, cluster_options, report)
    finally:
        bar.close()
    report["wall_time_s"] = round(time.perf_counter() - start, 6)
    return (results, report) if return_report else results


def _run_on_cluster(function: Callable[[Any], Any], tasks: list[Any], keys: list[str],
                    pending: list[int], finish: Callable[[int, Any], None], bar: Any,
                    mode: str, scheduler: Any, n_workers: int, retries: int,
                    cluster_options: Mapping[str, Any] | None,
                    report: dict[str, Any]) -> None:
    distributed = _import_distributed()
    with _client(mode, scheduler, n_workers, cluster_options) as client:
        report["n_workers"] = len(client.nthreads())
        # The function travels once, as the result of a task rather than as scattered
        # data: should the worker holding it die, the scheduler can compute it again.
        shared = client.submit(_identity, function, pure=False, retries=retries)
        futures = {}
        for i in pending:
            future = client.submit(_execute, shared, tasks[i], pure=False, retries=retries,
                                   key=f"{keys[i]}-{uuid.uuid4().hex}")
            futures[future] = i
        try:
            for future in distributed.as_completed(list(futures), loop=client.loop):
                i = futures.pop(future)
                try:
                    result = future.result()
                except Exception as err:
                    raise _fail(err, i, keys[i]) from err
                finally:
                    future.release()
                finish(i, result)
                bar.update()
        finally:
            if futures:
                client.cancel(list(futures), force=True)
            shared.release()
