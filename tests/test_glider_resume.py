"""The glider sweep's checkpoints and its configurations on a local Dask cluster.

Coarse glider in vacuo (the default model: neutrally buoyant, damped rubber), 8
frequencies (100-700 Hz), the reduced-order path with the three default drives as
right-hand sides of one basis (two expansion points for ``two_stage``). What is exact
here:

* a configuration read back from its checkpoint is bit-identical to the run that wrote
  it, and costs no factorisation;
* a run killed after its first expansion point and started again gives bit-identical
  results (this needs Scotch's ordering on one thread, which
  :mod:`vibroacoustic.solve.direct` sets: with Scotch 7's default threads two
  uninterrupted runs gave bases of 37 and 38 vectors);
* on a local cluster the configurations run in other processes with one thread each:
  they agree with the in-process run to rounding amplified by the reduced system, well
  inside the reduced sweep's own accuracy (``tol = 1e-3``, about 1e-3 relative): the
  tolerance 1e-5 is 100 times tighter than that and 100 times looser than the 9e-8
  measured with one drive and undamped rubber (BLAS on one thread in the workers, two
  here).
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroacoustic.solve.reduced.sweep as reduced_module
from vibroacoustic.models.glider import GliderSweep

#: One worker runs this module's tests: its module fixtures are built once, not once
#: per worker.
pytestmark = pytest.mark.xdist_group("glider_resume")

FREQS = np.linspace(100.0, 700.0, 8)


class _Killed(Exception):
    pass


@pytest.fixture(scope="module")
def sweep():
    return GliderSweep(("none", "two_stage"), medium="vacuum")


@pytest.fixture(scope="module")
def whole(sweep):
    """The uninterrupted in-process run of ``two_stage``."""
    return sweep.run(FREQS, progress=False, configurations=("two_stage",), method="reduced")


def _count_factorisations(monkeypatch) -> list[int]:
    calls: list[int] = []
    real = reduced_module.factorize

    def counting(matrix, **kwargs):
        calls.append(1)
        return real(matrix, **kwargs)

    monkeypatch.setattr(reduced_module, "factorize", counting)
    return calls


def test_a_finished_configuration_is_read_back(sweep, tmp_path, monkeypatch):
    first = sweep.run(FREQS, progress=False, configurations=("two_stage",), method="reduced",
                      checkpoint_dir=tmp_path)
    folders = sorted(p.name for p in tmp_path.iterdir())
    assert len(folders) == 1 and folders[0].startswith("reduced-vacuum-two_stage-")
    calls = _count_factorisations(monkeypatch)
    again = sweep.run(FREQS, progress=False, configurations=("two_stage",), method="reduced",
                      checkpoint_dir=tmp_path)
    assert calls == []
    assert np.array_equal(first.accel["two_stage"], again.accel["two_stage"])
    assert np.array_equal(first.accel_vector["two_stage"], again.accel_vector["two_stage"])
    meta = again.metadata["reduced"]["two_stage"]
    assert meta["resumed_from_point"] == meta["factorizations"] >= 1


def test_killed_after_one_point_resumes_bit_identically(sweep, whole, tmp_path, monkeypatch):
    assert whole.metadata["reduced"]["two_stage"]["factorizations"] >= 2
    real = reduced_module.moment_basis
    calls: list[int] = []

    def dies_on_the_second_point(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise _Killed
        return real(*args, **kwargs)

    monkeypatch.setattr(reduced_module, "moment_basis", dies_on_the_second_point)
    with pytest.raises(_Killed):
        sweep.run(FREQS, progress=False, configurations=("two_stage",), method="reduced",
                  checkpoint_dir=tmp_path)
    monkeypatch.setattr(reduced_module, "moment_basis", real)
    resumed = sweep.run(FREQS, progress=False, configurations=("two_stage",),
                        method="reduced", checkpoint_dir=tmp_path)
    assert resumed.metadata["reduced"]["two_stage"]["resumed_from_point"] == 1
    assert np.array_equal(whole.accel["two_stage"], resumed.accel["two_stage"])
    assert np.array_equal(whole.accel_vector["two_stage"], resumed.accel_vector["two_stage"])


def test_configurations_on_a_local_cluster(sweep, whole):
    parallel = sweep.run(FREQS, progress=False, method="reduced", n_workers=2)
    report = parallel.metadata["parallel"]
    assert report["scheduler"] == "local" and report["n_workers"] == 2
    assert report["n_run"] == 2
    np.testing.assert_allclose(parallel.accel["two_stage"], whole.accel["two_stage"],
                               rtol=1e-5)
    assert np.all(np.isfinite(parallel.accel["none"]) & (parallel.accel["none"] > 0))


def test_bad_scheduler_is_named(sweep):
    with pytest.raises(ValueError, match="scheduler"):
        sweep.run(FREQS[:2], progress=False, scheduler=42)
    with pytest.raises(ValueError, match="n_workers"):
        sweep.run(FREQS[:2], progress=False, n_workers=0)
