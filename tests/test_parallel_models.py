"""The models on a local Dask cluster: bit-identical to the serial run, also when a worker
process is killed in the middle of a task.

What is exact here, and why: every task runs with one BLAS thread, in a worker process
(cluster) or in this one (``scheduler="serial"``); the task's inputs travel pickled, and a
pickled copy of an operator, a mesh or a problem computes the same bits as the original.
A killed worker's task runs again, from the same inputs, on the worker the nanny starts
in its place; so the results are compared with ``np.array_equal``, not a tolerance. The
default path (this process with BLAS threads on every core) is not compared: its sums are
split over threads and round differently (measured: 1e-10 relative on the coarse glider
in water, docs/parallel.md).

- a case file (a rigid sphere pulsating in water, PML, on the mesh of
  ``examples/shell_in_water.toml``), four frequencies, one per task;
- the coarse glider in water, two configurations, one per task, two frequencies each
  (``slow``: about 60 s);
- pickling round trips of what travels to a worker: the shell's coupled problem in water,
  solved from its copy here, gives the original's bits.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from meshes import example_shell_mesh
from vibroacoustic.case import solve_case

distributed = pytest.importorskip("distributed")
cloudpickle = pytest.importorskip("cloudpickle")  # how Dask sends a task's inputs
pytest.importorskip("threadpoolctl")

from clusters import two_process_client  # noqa: E402
from test_case_file import PULSATING as PULSATING_SPHERE  # noqa: E402

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SHARED_FUNCTION = "_identity"  # key prefix of run_tasks' task that carries the function


@pytest.fixture
def client():
    """A fresh two-process cluster on loopback for each test: a test kills one of its
    workers."""
    with two_process_client() as c:
        yield c


def _running_keys(dask_worker) -> list[str]:
    """Keys of the tasks this worker is executing (run on the worker by ``client.run``)."""
    return [str(task.key) for task in dask_worker.state.executing]


class WorkerKiller(threading.Thread):
    """SIGKILL the first worker process seen executing a model's task (not the task that
    carries the function), as the OOM killer would: no exception, no clean-up."""

    def __init__(self, client, timeout_s: float = 300.0) -> None:
        super().__init__(daemon=True)
        self.client = client
        self.timeout_s = timeout_s
        self.killed: str | None = None  # the key of the task that was running

    def run(self) -> None:
        pids = self.client.run(os.getpid)
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline and self.killed is None:
            for address, keys in self.client.run(_running_keys).items():
                model_tasks = [k for k in keys if not k.startswith(SHARED_FUNCTION)]
                if model_tasks:
                    os.kill(pids[address], signal.SIGKILL)
                    self.killed = model_tasks[0]
                    return
            time.sleep(0.01)


def _with_a_killed_worker(client, run):
    killer = WorkerKiller(client)
    killer.start()
    result = run()
    killer.join(timeout=10)
    assert killer.killed is not None, "no worker was killed: the test proved nothing"
    return result, killer.killed


#: The example mesh's rigid sphere pulsating in water (the structure left out: 13 k
#: unknowns, tests/test_case_file.py) at four frequencies, with every fluid output.
PULSATING = PULSATING_SPHERE.replace("values_hz = [300.0, 2000.0]",
                                     "values_hz = [100.0, 700.0, 1300.0, 2000.0]") + """
[outputs]
control_surface = "control_surface"
control_inside = ["fluid_inner"]
points = { hydrophone = [0.0, 0.0, 0.18] }
"""


@pytest.fixture(scope="module")
def shell_case(tmp_path_factory):
    folder = tmp_path_factory.mktemp("shell")
    example_shell_mesh(folder / "shell.msh")
    case = folder / "case.toml"
    case.write_text(PULSATING)
    return case


def test_a_case_file_with_a_killed_worker_matches_the_serial_run(shell_case, client):
    serial = solve_case(shell_case, scheduler="serial")
    parallel, killed = _with_a_killed_worker(
        client, lambda: solve_case(shell_case, scheduler=client))
    assert killed.startswith("chunk-")
    assert serial.metadata["solver"]["parallel"]["n_chunks"] == 4
    assert parallel.metadata["solver"]["parallel"]["n_worker_processes"] >= 2
    assert list(parallel.columns) == list(serial.columns)
    for name, column in serial.columns.items():
        assert np.array_equal(parallel.columns[name], column, equal_nan=True), name


@pytest.fixture(scope="module")
def water_sweep():
    from vibroacoustic.models.glider import GliderSweep

    return GliderSweep(("none", "two_stage"), medium="water")


GLIDER_FREQS = np.array([300.0, 700.0])


@pytest.mark.slow
def test_the_glider_in_water_with_a_killed_worker_matches_the_serial_run(water_sweep,
                                                                          client):
    serial = water_sweep.run(GLIDER_FREQS, progress=False, method="direct",
                             scheduler="serial")
    parallel, killed = _with_a_killed_worker(
        client, lambda: water_sweep.run(GLIDER_FREQS, progress=False, method="direct",
                                        scheduler=client))
    names = [water_sweep.problem(c).name for c in ("none", "two_stage")]
    assert any(killed.startswith(name + "-") for name in names), (killed, names)
    assert parallel.metadata["parallel"]["n_run"] == 2
    for c in ("none", "two_stage"):
        assert np.array_equal(parallel.accel_vector[c], serial.accel_vector[c]), c
        assert np.array_equal(parallel.power[c], serial.power[c]), c
        assert np.all(parallel.power[c] > 0)


def test_a_pickled_problem_solves_to_the_same_bits(shell_case):
    """What a worker receives: a problem (affine operator, load, outputs with the oriented
    wet surface of a coupled model) as Dask sends it (cloudpickle); its solution here is
    the original's."""
    from vibroacoustic.case import load_case
    from vibroacoustic.case.build import build_model
    from vibroacoustic.solve.frequency import Direct, FrequencyProblem, sweep

    text = (EXAMPLES / "shell_in_water.toml").read_text().replace(
        "values_hz = [100.0, 1000.0, 2000.0]", "values_hz = [1000.0]")
    case_file = shell_case.with_name("shell_in_water.toml")
    case_file.write_text(text)
    model = build_model(load_case(case_file))
    problem = FrequencyProblem(model.operator, model.load, model.outputs, name="shell")
    copy = cloudpickle.loads(cloudpickle.dumps(problem))
    one = sweep(problem, [1000.0], Direct())
    two = sweep(copy, [1000.0], Direct())
    assert one.outputs.keys() == two.outputs.keys() and "sound_power_w" in one.outputs
    for name in one.outputs:
        assert np.array_equal(one.outputs[name], two.outputs[name], equal_nan=True), name
