"""The tests' Dask cluster: two worker processes on loopback, one BLAS thread each (as
:func:`vibroacoustic.parallel.run_tasks` starts its own), no dashboard."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any


@contextlib.contextmanager
def two_process_client() -> Iterator[Any]:
    """A ``distributed.Client`` of a fresh two-process local cluster, closed afterwards."""
    import distributed

    from vibroacoustic.parallel import BLAS_THREAD_VARIABLES

    env = {name: "1" for name in BLAS_THREAD_VARIABLES}
    with distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, env=env,
            scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
    ) as cluster, distributed.Client(cluster, set_as_default=False) as client:
        yield client
