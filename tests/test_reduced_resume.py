"""Checkpoint and resume of the reduced-order sweep (:func:`reduced_sweep`, ``checkpoint=``).

The problem is the hysteretic 120-mass chain of ``tests/test_reduced_sweep.py`` with few
moments per point (``n_moments=6``), so that the greedy needs several expansion points and
a kill can fall between them. What "exact" means here is bit-identity: a resumed sweep
must return the same basis, coordinates, indicator and expansion points, to the last bit,
as one that was never interrupted (SuperLU, whose results do not depend on the history
of earlier factorisations).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import vibroacoustic.solve.reduced.sweep as reduced_module
from vibroacoustic.checkpoint import CheckpointMismatchError, CheckpointStore
from vibroacoustic.solve.reduced import reduced_sweep, reduced_sweep_fingerprint

from test_reduced_sweep import FREQS, N, _chain, _force

HERE = Path(__file__).resolve().parent
OPTIONS = dict(n_moments=6, backend="superlu", output_rows=[N - 1])


class _Killed(Exception):
    pass


def _same(one, two) -> None:
    assert one.expansion_hz == two.expansion_hz
    assert np.array_equal(one.basis, two.basis)
    assert np.array_equal(one.coordinates, two.coordinates)
    assert np.array_equal(one.indicator, two.indicator)
    assert one.history == two.history


@pytest.fixture(scope="module")
def uninterrupted():
    return reduced_sweep(_chain(), _force(), FREQS, **OPTIONS)


def _counting(monkeypatch) -> list[int]:
    calls: list[int] = []
    real = reduced_module.factorize

    def factorize(matrix, **kwargs):
        calls.append(matrix.shape[0])
        return real(matrix, **kwargs)

    monkeypatch.setattr(reduced_module, "factorize", factorize)
    return calls


def test_the_problem_needs_several_points(uninterrupted):
    """Otherwise a kill 'between points' would test nothing."""
    assert uninterrupted.converged
    assert len(uninterrupted.expansion_hz) >= 4, uninterrupted.expansion_hz


def test_checkpointing_does_not_change_the_result(tmp_path, uninterrupted):
    result = reduced_sweep(_chain(), _force(), FREQS, checkpoint=tmp_path / "c", **OPTIONS)
    _same(result, uninterrupted)
    assert result.metadata["resumed_from_point"] == 0


def test_killed_after_two_points_resumes_bit_identically(tmp_path, uninterrupted, monkeypatch):
    """The progress callback raises after the 2nd point (the state is saved before it is
    called); the re-run factorises only the points after the 2nd."""
    seen: list[str] = []

    def kill_after_two(message: str) -> None:
        seen.append(message)
        if len(seen) == 2:
            raise _Killed

    with pytest.raises(_Killed):
        reduced_sweep(_chain(), _force(), FREQS, checkpoint=tmp_path, progress=kill_after_two,
                      **OPTIONS)
    calls = _counting(monkeypatch)
    resumed = reduced_sweep(_chain(), _force(), FREQS, checkpoint=tmp_path, **OPTIONS)
    _same(resumed, uninterrupted)
    assert resumed.metadata["resumed_from_point"] == 2
    assert len(calls) == len(uninterrupted.expansion_hz) - 2
    assert resumed.metadata["factorizations"] == len(uninterrupted.expansion_hz)


def test_hard_kill_in_another_process_resumes_bit_identically(tmp_path, uninterrupted):
    """``os._exit`` (no clean-up, no exception handling) right after the 3rd point, in a
    separate Python process; this process then finishes the sweep."""
    script = tmp_path / "killed.py"
    script.write_text(textwrap.dedent(f"""
        import os, sys
        sys.path.insert(0, {str(HERE)!r})
        from test_reduced_sweep import FREQS, N, _chain, _force
        from vibroacoustic.solve.reduced import reduced_sweep
        count = []
        def progress(message):
            count.append(message)
            if len(count) == 3:
                os._exit(17)
        reduced_sweep(_chain(), _force(), FREQS, checkpoint={str(tmp_path / "store")!r},
                      progress=progress, n_moments=6, backend="superlu", output_rows=[N - 1])
        """))
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 17, run.stderr
    resumed = reduced_sweep(_chain(), _force(), FREQS, checkpoint=tmp_path / "store",
                            **OPTIONS)
    assert resumed.metadata["resumed_from_point"] == 3
    _same(resumed, uninterrupted)


def test_a_finished_sweep_is_read_back_without_factorising(tmp_path, uninterrupted,
                                                           monkeypatch):
    reduced_sweep(_chain(), _force(), FREQS, checkpoint=tmp_path, **OPTIONS)
    calls = _counting(monkeypatch)
    again = reduced_sweep(_chain(), _force(), FREQS, checkpoint=tmp_path, **OPTIONS)
    assert calls == []
    _same(again, uninterrupted)


@pytest.mark.parametrize("damage", ["truncated", "garbled"])
def test_a_damaged_state_is_moved_aside_and_recomputed(tmp_path, uninterrupted, damage,
                                                       caplog):
    """A state file cut short or overwritten with other bytes (after it was written whole):
    the re-run warns naming it, keeps it as ``.state.npz.corrupt`` and sweeps from the
    start, to the same bits."""
    reduced_sweep(_chain(), _force(), FREQS, checkpoint=tmp_path, **OPTIONS)
    state = tmp_path / "results" / "state.npz"
    data = state.read_bytes()
    state.write_bytes(data[:len(data) // 2] if damage == "truncated"
                      else bytes(len(data)))
    with caplog.at_level("WARNING", logger="vibroacoustic.checkpoint"):
        again = reduced_sweep(_chain(), _force(), FREQS, checkpoint=tmp_path, **OPTIONS)
    assert f"checkpoint file {state} cannot be read" in caplog.text
    assert (tmp_path / "results" / ".state.npz.corrupt").exists()
    assert again.metadata["resumed_from_point"] == 0
    _same(again, uninterrupted)
    assert state.exists()  # the recomputed state


@pytest.mark.parametrize("change", [dict(tol=2e-3), dict(n_moments=7),
                                    dict(frequencies_hz=FREQS[:-1]), dict(seed=1)])
def test_a_folder_of_other_inputs_is_refused(tmp_path, change):
    """Every input that changes the result changes the fingerprint."""
    args = {"frequencies_hz": FREQS[::20], **OPTIONS}
    reduced_sweep(_chain(), _force(), checkpoint=tmp_path, max_points=1, **args)
    with pytest.raises(CheckpointMismatchError, match="fingerprint"):
        reduced_sweep(_chain(), _force(), checkpoint=tmp_path, max_points=1,
                      **{**args, **change})


def test_an_open_store_must_match(tmp_path):
    fp = reduced_sweep_fingerprint(_chain(), _force(), FREQS, **OPTIONS)
    store = CheckpointStore(tmp_path, fp)
    result = reduced_sweep(_chain(), _force(), FREQS, checkpoint=store, **OPTIONS)
    assert result.converged and store.done("state")
    with pytest.raises(ValueError, match="fingerprint"):
        reduced_sweep(_chain(), _force(), FREQS[::2], checkpoint=store, **OPTIONS)


def test_bad_checkpoint_and_options_are_named(tmp_path):
    with pytest.raises(ValueError, match="checkpoint of type int"):
        reduced_sweep(_chain(), _force(), FREQS, checkpoint=3, **OPTIONS)
    with pytest.raises(ValueError, match=r"\['n_moment'\]"):
        reduced_sweep_fingerprint(_chain(), _force(), FREQS, n_moment=6)
