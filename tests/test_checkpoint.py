"""Checkpoint store: exact round trips, atomic writes, fingerprints that refuse other inputs."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp

from vibroacoustic.checkpoint import (
    CheckpointMismatchError,
    CheckpointStore,
    fingerprint,
)
from vibroacoustic.system.affine import MINUS_OMEGA_SQUARED, ONE, AffineOperator, Coefficient

FP_A = "a" * 64
FP_B = "b" * 64


def _chain(n=6, eta=0.02):
    k = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n), format="csr")
    return AffineOperator([(Coefficient("1+i eta", lambda w: 1.0 + 1j * eta), k),
                           (MINUS_OMEGA_SQUARED, sp.eye(n, format="csr"))])


def _tmp_files(folder):
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp")]


def test_round_trip_is_bit_identical(tmp_path):
    """Arrays come back with their dtype, shape and exact bits; JSON values as JSON gives."""
    rng = np.random.default_rng(0)
    result = {
        "x": rng.standard_normal((4, 3)) + 1j * rng.standard_normal((4, 3)),
        "f32": rng.standard_normal(5).astype(np.float32),
        "mask": np.array([True, False, True]),
        "index": np.arange(7, dtype=np.int32),
        "zero_d": np.array(np.pi),
        "scalar": np.complex128(1.0 / 3.0 + 2j),
        "nan": np.array([np.nan, -0.0, np.inf]),
        "meta": {"backend": "superlu", "times": [0.1, 0.2], "nested": {"n": 3}},
        "note": "chunk 3",
        "ratio": 1.0 / 3.0,
    }
    store = CheckpointStore(tmp_path / "ck", FP_A)
    store.save("chunk-000003", result)
    back = CheckpointStore(tmp_path / "ck", FP_A).load("chunk-000003")
    assert set(back) == set(result)
    for name, value in result.items():
        if isinstance(value, np.ndarray | np.generic):
            got = back[name]
            assert type(got) is type(value), name  # ndarray stays ndarray, scalar scalar
            assert got.dtype == value.dtype and np.shape(got) == np.shape(value), name
            assert np.asarray(got).tobytes() == np.asarray(value).tobytes(), name
        else:
            assert back[name] == value, name  # JSON keeps floats exactly (repr round trip)


def test_keys_done_and_len(tmp_path):
    store = CheckpointStore(tmp_path, FP_A)
    assert store.keys() == [] and len(store) == 0 and not store.done("a")
    for key in ("task-2", "task-0", "design=soft+1.5"):
        store.save(key, {"v": np.ones(2)})
    assert store.keys() == ["design=soft+1.5", "task-0", "task-2"]
    assert store.done("task-0") and "task-2" in store and "task-1" not in store
    assert "../etc" not in store  # an invalid key is simply absent here
    assert len(store) == 3


def test_save_replaces_and_leaves_no_temporary_files(tmp_path):
    store = CheckpointStore(tmp_path, FP_A)
    store.save("k", {"v": np.zeros(3)})
    store.save("k", {"v": np.ones(3)})
    np.testing.assert_array_equal(store.load("k")["v"], np.ones(3))
    assert _tmp_files(tmp_path) == []


def test_crash_while_writing_keeps_the_previous_result(tmp_path, monkeypatch):
    """A write that dies half-way (here: numpy.savez raising after writing some bytes)
    leaves the earlier result under the key and no temporary file behind."""
    store = CheckpointStore(tmp_path, FP_A)
    store.save("k", {"v": np.arange(4.0)})

    def half_write(handle, **arrays):
        handle.write(b"PK\x03\x04 partial")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", half_write)
    with pytest.raises(OSError, match="disk full"):
        store.save("k", {"v": np.zeros(4)})
    with pytest.raises(OSError, match="disk full"):
        store.save("new", {"v": np.zeros(4)})
    monkeypatch.undo()
    np.testing.assert_array_equal(store.load("k")["v"], np.arange(4.0))
    assert store.keys() == ["k"]
    assert _tmp_files(tmp_path) == []


def test_values_that_cannot_be_stored_raise_and_write_nothing(tmp_path):
    store = CheckpointStore(tmp_path, FP_A)
    with pytest.raises(ValueError, match="'bad'.*JSON-serialisable"):
        store.save("bad", {"v": np.ones(2), "when": object()})
    with pytest.raises(ValueError, match="dtype object"):
        store.save("bad", {"v": np.array([None, 1])})
    with pytest.raises(ValueError, match="mapping"):
        store.save("bad", [1, 2])
    assert store.keys() == [] and _tmp_files(tmp_path) == []


@pytest.mark.parametrize("key", ["", ".hidden", "a/b", "../up", "-x", "a b", 3, "k" * 201])
def test_bad_keys_are_named(tmp_path, key):
    store = CheckpointStore(tmp_path, FP_A)
    with pytest.raises(ValueError, match="key=") as err:
        store.save(key, {"v": np.ones(1)})
    assert repr(key)[:50] in str(err.value)


def test_missing_key_raises_key_error(tmp_path):
    with pytest.raises(KeyError, match="chunk-9"):
        CheckpointStore(tmp_path, FP_A).load("chunk-9")


def test_a_damaged_result_is_moved_aside_by_get(tmp_path, caplog):
    """``get``: the result when it reads, ``None`` when absent, and for a damaged file
    (truncated) ``None`` with a warning naming it, the file kept as ``.<key>.npz.corrupt``
    and no longer listed; the task's next ``save`` stores it again."""
    store = CheckpointStore(tmp_path, FP_A)
    store.save("chunk-1", {"x": np.arange(3.0)})
    assert np.array_equal(store.get("chunk-1")["x"], np.arange(3.0))
    assert store.get("chunk-2") is None
    path = tmp_path / "results" / "chunk-1.npz"
    path.write_bytes(path.read_bytes()[:40])
    with caplog.at_level("WARNING", logger="vibroacoustic.checkpoint"):
        assert store.get("chunk-1") is None
    assert f"checkpoint file {path} cannot be read" in caplog.text
    assert (tmp_path / "results" / ".chunk-1.npz.corrupt").exists()
    assert store.keys() == [] and not store.done("chunk-1")
    store.save("chunk-1", {"x": np.ones(2)})
    assert np.array_equal(store.get("chunk-1")["x"], np.ones(2))


def test_other_fingerprint_refuses_then_overwrite_discards(tmp_path):
    store = CheckpointStore(tmp_path, FP_A, info={"n_frequencies": 3})
    store.save("k", {"v": np.ones(1)})
    with pytest.raises(CheckpointMismatchError) as err:
        CheckpointStore(tmp_path, FP_B)
    message = str(err.value)
    assert FP_A in message and FP_B in message and "overwrite=True" in message
    assert isinstance(err.value, ValueError)
    assert CheckpointStore(tmp_path, FP_A).keys() == ["k"]  # refusing touched nothing
    fresh = CheckpointStore(tmp_path, FP_B, overwrite=True)
    assert fresh.keys() == []
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["fingerprint"] == FP_B
    with pytest.raises(CheckpointMismatchError):
        CheckpointStore(tmp_path, FP_A)


def test_results_without_manifest_or_from_another_store_are_refused(tmp_path):
    store = CheckpointStore(tmp_path / "one", FP_A)
    store.save("k", {"v": np.ones(1)})
    os.remove(tmp_path / "one" / "manifest.json")
    with pytest.raises(CheckpointMismatchError, match="no manifest"):
        CheckpointStore(tmp_path / "one", FP_A)
    # a result file copied in from a run with another fingerprint is refused on load
    other = CheckpointStore(tmp_path / "two", FP_B)
    os.replace(tmp_path / "one" / "results" / "k.npz", tmp_path / "two" / "results" / "k.npz")
    with pytest.raises(CheckpointMismatchError, match=FP_A):
        other.load("k")


@pytest.mark.parametrize("bad", ["", "   ", None, 12])
def test_fingerprint_argument_is_checked(tmp_path, bad):
    with pytest.raises(ValueError, match="fingerprint="):
        CheckpointStore(tmp_path, bad)


def test_fingerprint_sees_every_input():
    """Each change that alters results alters the fingerprint; equal data hash equal."""
    op = _chain()
    b = np.zeros(6)
    b[0] = 1.0
    base = fingerprint(op, rhs=b, chunk_size=4)
    assert len(base) == 64 and base == fingerprint(_chain(), rhs=b.copy(), chunk_size=4)

    # the same matrix built another way (COO with duplicate entries) hashes equal
    coo = op.matrices[0].tocoo()
    rows = np.concatenate([coo.row, coo.row[:1]])
    cols = np.concatenate([coo.col, coo.col[:1]])
    vals = np.concatenate([coo.data[:1] - 0.5, coo.data[1:], [0.5]])
    duplicated = sp.coo_matrix((vals, (rows, cols)), shape=(6, 6))
    assert fingerprint(duplicated) == fingerprint(op.matrices[0])
    rebuilt = AffineOperator([(op.coefficients[0], duplicated),
                              (MINUS_OMEGA_SQUARED, sp.eye(6))])
    assert fingerprint(rebuilt, rhs=b, chunk_size=4) == base

    k = op.matrices[0].copy()
    k.data[2] = np.nextafter(k.data[2], 3.0)  # one unit in the last place
    changed = {
        "one ulp in a matrix": fingerprint(AffineOperator(
            [(op.coefficients[0], k), (MINUS_OMEGA_SQUARED, sp.eye(6))]), rhs=b, chunk_size=4),
        "coefficient function": fingerprint(_chain(eta=0.03), rhs=b, chunk_size=4),
        "coefficient name": fingerprint(AffineOperator(
            [(Coefficient("other", op.coefficients[0].function), op.matrices[0]),
             (MINUS_OMEGA_SQUARED, sp.eye(6))]), rhs=b, chunk_size=4),
        "rhs": fingerprint(op, rhs=np.roll(b, 1), chunk_size=4),
        "rhs dtype": fingerprint(op, rhs=b.astype(complex), chunk_size=4),
        "parameter": fingerprint(op, rhs=b, chunk_size=5),
        "parameter name": fingerprint(op, load=b, chunk_size=4),
        "term order": fingerprint(AffineOperator(
            [(MINUS_OMEGA_SQUARED, sp.eye(6)), (op.coefficients[0], op.matrices[0])]),
            rhs=b, chunk_size=4),
    }
    for what, value in changed.items():
        assert value != base, what
    assert len(set(changed.values())) == len(changed)


def test_fingerprint_of_callables_follows_their_code():
    def scale(factor):
        return lambda x, omega: {"y": factor * x}

    assert fingerprint(scale(2.0)) == fingerprint(scale(2.0))
    assert fingerprint(scale(2.0)) != fingerprint(scale(3.0))  # closure value
    assert fingerprint(lambda x, omega: {"y": x}) != fingerprint(lambda x, omega: {"y": -x})
    assert fingerprint(ONE) != fingerprint(MINUS_OMEGA_SQUARED)


def test_fingerprint_refuses_unknown_objects():
    with pytest.raises(ValueError, match="type object is not allowed"):
        fingerprint(object())
    with pytest.raises(ValueError, match="dtype object"):
        fingerprint(np.array([None]))


_IN_FRESH_PROCESS = """
import numpy as np, scipy.sparse as sp
from vibroacoustic.checkpoint import fingerprint
from vibroacoustic.system.affine import AffineOperator, Coefficient, MINUS_OMEGA_SQUARED
n = 6
k = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n), format="csr")
op = AffineOperator([(Coefficient("1+i eta", lambda w: 1.0 + 0.02j), k),
                     (MINUS_OMEGA_SQUARED, sp.eye(n, format="csr"))])
def pick(x, omega):
    return {"y": x[0]} if "a" in {"a", "b", "c"} else {}
print(fingerprint(op, rhs=np.ones(n), outputs=pick, names={"z": 1, "a": 2}))
"""


def test_fingerprint_is_the_same_in_another_process(tmp_path):
    """Resuming happens in a new process: string hashing is randomised per process
    (PYTHONHASHSEED), so set-valued constants and dict keys must not leak their order."""
    script = tmp_path / "fp.py"
    script.write_text(_IN_FRESH_PROCESS)
    runs = [subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                           env={**os.environ, "PYTHONHASHSEED": seed}, check=True).stdout
            for seed in ("1", "2")]
    assert runs[0] == runs[1] and len(runs[0].strip()) == 64


# --- coefficients as data ---------------------------------------------------------------

_DATA_OPERATOR = """
import numpy as np, scipy.sparse as sp
from vibroacoustic.checkpoint import fingerprint
from vibroacoustic.system.affine import (AffineLoad, AffineOperator, Coefficient, I_OMEGA,
                                         MINUS_OMEGA_SQUARED)
n = 6
k = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n), format="csr")
pml = Coefficient("-omega^2 alpha^2/omega^^2", kind="pml_mass", parameters=(-1j, 15000.0, 2))
op = AffineOperator([(Coefficient.constant(1.0 + 0.02j, "1+i eta"), k),
                     (MINUS_OMEGA_SQUARED, sp.eye(n, format="csr")), (pml, sp.eye(n))])
load = AffineLoad([(I_OMEGA, np.arange(2.0 * n).reshape(n, 2))])
digest = fingerprint(op, load=load, names={"z": 1, "a": 2})
if __name__ == "__main__":
    print(digest)
"""


def test_data_operators_fingerprint_alike_in_every_process(tmp_path):
    """Coefficients of registered kinds are hashed by their values: the operator and load
    built again here, as other objects, give the digest of two fresh processes."""
    script = tmp_path / "fp_data.py"
    script.write_text(_DATA_OPERATOR)
    runs = [subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                           env={**os.environ, "PYTHONHASHSEED": seed}, check=True).stdout
            for seed in ("3", "4")]
    namespace: dict = {"__name__": "not_main"}
    exec(_DATA_OPERATOR, namespace)  # here, as new objects
    assert runs[0] == runs[1] == namespace["digest"] + "\n"


def test_fingerprint_of_data_coefficients_follows_kind_and_parameters():
    from vibroacoustic.physics.acoustics import PMLProfile
    from vibroacoustic.system.acoustic import _pml_coefficient

    def operator(pml):
        terms = [(ONE, sp.eye(4)), (MINUS_OMEGA_SQUARED, sp.eye(4))]
        terms += [(_pml_coefficient("pml", "pml_radial", pml, s, 1), sp.eye(4))
                  for s in pml.sublayer_sigma]
        terms.append((_pml_coefficient("pml", "pml_mass", pml, 2), sp.eye(4)))
        return AffineOperator(terms)

    base = PMLProfile(0.2, 0.1, 1500.0, sublayers=3)
    reference = fingerprint(operator(base))
    assert fingerprint(operator(PMLProfile(0.2, 0.1, 1500.0, sublayers=3))) == reference
    changed = {
        "frequency shift": PMLProfile(0.2, 0.1, 1500.0, sublayers=3, frequency_shift=1e4),
        "absorption (sigma)": PMLProfile(0.2, 0.1, 1500.0, sublayers=3, absorption=5.0),
        "convention (alpha)": PMLProfile(0.2, 0.1, 1500.0, sublayers=3,
                                         convention="exp(-iwt)"),
    }
    digests = {what: fingerprint(operator(pml)) for what, pml in changed.items()}
    for what, digest in digests.items():
        assert digest != reference, what
    assert len(set(digests.values())) == len(digests)
    pml = Coefficient("c", kind="pml_mass", parameters=(-1j, 15000.0, 2))
    assert fingerprint(pml) != fingerprint(Coefficient("c", kind="pml_mass",
                                                       parameters=(-1j, 15000.0, 3)))
    assert fingerprint(pml) != fingerprint(Coefficient("d", kind="pml_mass",
                                                       parameters=pml.parameters))


def test_fingerprint_of_an_affine_load_sees_its_terms():
    from vibroacoustic.system.affine import I_OMEGA, AffineLoad

    b = np.arange(6.0)
    base = fingerprint(AffineLoad([(I_OMEGA, b)]))
    assert base == fingerprint(AffineLoad([(I_OMEGA, b.copy())]))
    assert base != fingerprint(AffineLoad([(ONE, b)]))
    assert base != fingerprint(AffineLoad([(I_OMEGA, b + 1.0)]))
    assert base != fingerprint(AffineLoad([(I_OMEGA, b.reshape(3, 2))]))
    assert base != fingerprint(b)  # an array is not a load
