"""run_tasks: serial and Dask runs agree bit for bit, checkpoints skip work, lost workers
cost only their task, failures name the task, bad arguments name the value."""

import os
import pickle
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

distributed = pytest.importorskip("distributed")
cloudpickle = pytest.importorskip("cloudpickle")
pytest.importorskip("threadpoolctl")

from clusters import two_process_client  # noqa: E402
from vibroacoustic.checkpoint import CheckpointStore, fingerprint  # noqa: E402
from vibroacoustic.parallel import TaskError, run_tasks  # noqa: E402
from vibroacoustic.system.affine import (  # noqa: E402
    MINUS_OMEGA_SQUARED,
    AffineOperator,
    Coefficient,
)


@pytest.fixture(scope="module")
def client():
    """A two-process cluster on loopback, shared by the tests of this module (starting one
    costs a few seconds: the workers import numpy, scipy and the package)."""
    with two_process_client() as c:
        yield c


def _solve_random_system(seed):
    """A floating-point-heavy task: a dense complex solve whose last bits would show any
    difference in how or where it ran (BLAS threads, a different library)."""
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((60, 60)) + 1j * rng.standard_normal((60, 60)) + 8 * np.eye(60)
    b = rng.standard_normal(60)
    return {"x": np.linalg.solve(a, b), "seed": seed}


def _environment(_):
    from threadpoolctl import threadpool_info

    blas = [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]
    return {"env": {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")},
            "blas_threads": blas, "pid": os.getpid()}


def _sleep_then_square(args):
    value, delay = args
    time.sleep(delay)
    return value * value


def _record_and_square(args):
    folder, value = args
    Path(folder, f"ran-{value}").touch()
    return {"square": np.array(value * value)}


def _die_once(args):
    """Kill this worker process the first time (no exception, no cleanup: as a crash or
    the OOM killer would), then compute normally on the rescheduled run."""
    marker, value = args
    if value == 3 and not os.path.exists(marker):
        Path(marker).touch()
        os._exit(1)
    return value * 10


def _fail_on_two(value):
    if value == 2:
        raise ArithmeticError(f"no result for {value}")
    return {"v": np.array(value)}


def test_serial_and_cluster_results_are_identical(client):
    tasks = list(range(6))
    serial = run_tasks(_solve_random_system, tasks, scheduler="serial", progress=False)
    by_client = run_tasks(_solve_random_system, tasks, scheduler=client, progress=False)
    by_address = run_tasks(_solve_random_system, tasks, scheduler=client.scheduler.address,
                           progress=False)
    for one, two, three in zip(serial, by_client, by_address):
        assert one["seed"] == two["seed"] == three["seed"]
        # bit-identical, not merely close: one BLAS thread per task everywhere
        assert one["x"].tobytes() == two["x"].tobytes() == three["x"].tobytes()


def test_default_local_cluster_limits_blas_threads():
    """scheduler=None starts its own worker processes, each with one BLAS thread."""
    results, report = run_tasks(_environment, [0, 1, 2, 3], n_workers=2, progress=False,
                                return_report=True)
    assert report["scheduler"] == "local" and report["n_workers"] == 2
    for r in results:
        assert r["env"] == {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
        assert r["blas_threads"] and set(r["blas_threads"]) == {1}
        assert r["pid"] != os.getpid()


def test_serial_tasks_run_with_one_blas_thread():
    [r] = run_tasks(_environment, [0], scheduler="serial", progress=False)
    assert r["pid"] == os.getpid() and set(r["blas_threads"]) == {1}


def test_results_come_back_in_task_order(client):
    # the first tasks sleep longest, so they finish last
    tasks = [(v, 0.4 - 0.1 * v) for v in range(4)]
    assert run_tasks(_sleep_then_square, tasks, scheduler=client, progress=False) == [0, 1, 4, 9]


def test_checkpointed_tasks_are_not_resubmitted(client, tmp_path):
    store = CheckpointStore(tmp_path / "ck", fingerprint("squares"))
    store.save("task-000001", {"square": np.array(-1)})  # a marker value, not 1 * 1
    tasks = [(str(tmp_path), v) for v in range(4)]
    results, report = run_tasks(_record_and_square, tasks, scheduler=client, checkpoint=store,
                                progress=False, return_report=True)
    assert [int(r["square"]) for r in results] == [0, -1, 4, 9]
    assert sorted(p.name for p in tmp_path.glob("ran-*")) == ["ran-0", "ran-2", "ran-3"]
    assert report["n_from_checkpoint"] == 1 and report["n_run"] == 3
    assert store.keys() == [f"task-{i:06d}" for i in range(4)]
    # all done: a second run submits nothing and returns the same
    again, report = run_tasks(_record_and_square, tasks, scheduler="serial", checkpoint=store,
                              progress=False, return_report=True)
    assert report["n_run"] == 0 and [int(r["square"]) for r in again] == [0, -1, 4, 9]


def test_lost_worker_costs_only_its_task(client, tmp_path):
    """A worker process that dies mid-task is restarted by its nanny and the task is
    rescheduled; retries=0 shows this does not rely on re-running failed tasks."""
    marker = tmp_path / "died"
    tasks = [(str(marker), v) for v in range(6)]
    results = run_tasks(_die_once, tasks, scheduler=client, retries=0, progress=False)
    assert marker.exists(), "the task never killed its worker: the test proved nothing"
    assert results == [0, 10, 20, 30, 40, 50]


@pytest.mark.parametrize("where", ["serial", "cluster"])
def test_failing_task_names_itself_and_keeps_finished_results(request, tmp_path, where):
    store = CheckpointStore(tmp_path, fingerprint("fail-on-two"))
    scheduler = "serial" if where == "serial" else request.getfixturevalue("client")
    with pytest.raises(TaskError, match=r"task 2 \(key 'task-000002'\) failed: "
                                        r"ArithmeticError: no result for 2") as err:
        run_tasks(_fail_on_two, list(range(5)), scheduler=scheduler, checkpoint=store,
                  retries=0, progress=False)
    assert isinstance(err.value.__cause__, ArithmeticError)
    assert err.value.index == 2 and err.value.key == "task-000002"
    stored = store.keys()
    assert "task-000002" not in stored
    for key in stored:
        assert int(store.load(key)["v"]) == int(key[-1])
    if where == "serial":  # in order: exactly the tasks before the failing one were kept
        assert stored == ["task-000000", "task-000001"]


def test_operator_with_lambdas_travels_to_workers(client):
    """AffineOperator coefficients are lambdas: plain pickle refuses them, cloudpickle and
    Dask's serialisation carry them, and the operator evaluates identically on a worker."""
    n = 8
    eta = 0.05
    k = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n), format="csr")
    op = AffineOperator([(Coefficient("1+i eta", lambda w: 1.0 + 1j * eta), k),
                         (MINUS_OMEGA_SQUARED, sp.eye(n, format="csr"))])
    with pytest.raises((pickle.PicklingError, AttributeError, TypeError)):
        pickle.dumps(op)
    omega = 2 * np.pi * 37.0
    expected = op(omega).toarray()
    back = cloudpickle.loads(cloudpickle.dumps(op))
    assert back(omega).toarray().tobytes() == expected.tobytes()
    assert fingerprint(back) == fingerprint(op)
    from distributed.protocol import deserialize, serialize

    assert deserialize(*serialize(op))(omega).toarray().tobytes() == expected.tobytes()
    on_worker = client.submit(lambda o: o(omega).toarray(), op, pure=False).result()
    assert on_worker.tobytes() == expected.tobytes()


@pytest.mark.parametrize("kwargs, match", [
    ({"scheduler": "local"}, "scheduler='local' is not allowed"),
    ({"scheduler": "localhost:8786"}, "scheduler='localhost:8786' is not allowed"),
    ({"scheduler": "tcp://"}, "scheduler='tcp://' is not allowed"),
    ({"scheduler": 4}, "scheduler=4 is not allowed"),
    ({"n_workers": 0}, "n_workers=0 is not allowed"),
    ({"n_workers": 2.0}, "n_workers=2.0 is not allowed"),
    ({"n_workers": 2, "scheduler": "serial"},
     "n_workers=2 is not allowed with scheduler='serial'"),
    ({"retries": -1}, "retries=-1 is not allowed"),
    ({"keys": ["a", "b"]}, r"len\(keys\)=2 does not match len\(tasks\)=3"),
    ({"keys": ["a", "b", "a"]}, "'a' more than once"),
    ({"checkpoint": "folder"}, "checkpoint of type str is not allowed"),
])
def test_bad_arguments_name_the_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        run_tasks(_sleep_then_square, [(1, 0), (2, 0), (3, 0)], progress=False, **kwargs)


def test_bad_function_and_tasks():
    with pytest.raises(ValueError, match="function=3 is not allowed"):
        run_tasks(3, [1], scheduler="serial")
    with pytest.raises(ValueError, match="tasks of type int is not allowed"):
        run_tasks(abs, 3, scheduler="serial")
    with pytest.raises(ValueError, match="tasks of type str is not allowed"):
        run_tasks(abs, "abc", scheduler="serial")
    # any other iterable will do
    assert run_tasks(abs, (-i for i in range(3)), scheduler="serial", progress=False) == [0, 1, 2]


def test_no_tasks_start_no_cluster():
    results, report = run_tasks(abs, [], progress=False, return_report=True)
    assert results == [] and report["n_workers"] == 0
