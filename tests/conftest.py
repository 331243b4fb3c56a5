"""Test configuration: make the helper modules beside the tests importable, run BLAS on one
thread per xdist worker, and keep the BLAS thread variables of the test process as they
were when the session started."""

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from vibroacoustic.parallel import BLAS_THREAD_VARIABLES, restore_environment  # noqa: E402

if os.environ.get("PYTEST_XDIST_WORKER"):
    # Under ``pytest -n 2`` two workers share the two cores: one BLAS thread each, here and
    # in the subprocesses the tests start (the same thread count, so the same bits). Measured
    # on the default suite (2 cores, 2026-12-18): 450 s against 595 s with two threads per
    # worker, whose spinning threads took 198 s of system time against 49 s.
    import threadpoolctl

    for _name in BLAS_THREAD_VARIABLES:
        os.environ[_name] = "1"
    threadpoolctl.threadpool_limits(1)

_SESSION_START = {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES}


@pytest.fixture(autouse=True)
def _blas_environment_kept() -> Iterator[None]:
    """Starting or closing worker processes, distributed writes ``OMP_NUM_THREADS=1`` and
    its kin into this process's environment (with the clusters the tests start themselves,
    as a user's would, also at a module fixture's teardown); a subprocess started by a
    later test would then run BLAS on one thread and differ in the last bits from this
    process. Every test starts and ends with the session's values."""
    restore_environment(_SESSION_START)
    yield
    restore_environment(_SESSION_START)
