"""Fingerprints: a SHA-256 of everything that decides the results of a run.

:func:`fingerprint` hashes values, never object identities or memory addresses, so the same
inputs give the same digest in every process (the checkpoint of a killed run is recognised
by the process that resumes it, :class:`vibroacoustic.checkpoint.CheckpointStore`). The
hash is a stream of tagged, length-prefixed records, so no two different inputs share a
stream.

What is hashed:

- affine operators and loads (:mod:`vibroacoustic.system.affine`) by their terms: each
  coefficient, then the matrix (its CSR arrays, duplicates summed and indices sorted) or
  the vector;
- a coefficient of a registered kind (:mod:`vibroacoustic.system.coefficients`) by its
  name, kind and parameter values. A coefficient that wraps a user callable (kind
  ``"callable"``, or a coefficient-like object of other code) by its name and its values at
  :data:`FINGERPRINT_OMEGAS`: its code is not looked at, so two such coefficients that
  agree at those frequencies and differ elsewhere hash equal;
- arrays, sparse matrices, numbers (exact bits), strings, bytes, paths, ``None``, and
  lists, tuples and dicts of these;
- any other callable (an output function, a factoriser) by its code: the one path that
  still hashes Python byte code (:func:`_hash_callable`), because a user's function has no
  other identity that survives a new process.

Version 2 of the stream (coefficients as data) differs from version 1 for the same inputs:
checkpoints written before it are not reused.
"""

from __future__ import annotations

import functools
import hashlib
import os
import struct
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

__all__ = ["FINGERPRINT_OMEGAS", "FINGERPRINT_VERSION", "fingerprint"]

#: Version of the hashed stream; a change makes every fingerprint new.
FINGERPRINT_VERSION = 2

#: Angular frequencies (rad/s) at which :func:`fingerprint` evaluates coefficients that wrap
#: user callables: irregular values over the audio band (about 1.2 Hz to 16 kHz), so that
#: two coefficient functions that differ anywhere ordinary are told apart.
FINGERPRINT_OMEGAS = (7.389, 113.7, 1234.5, 12345.6, 101234.5)


class _Hasher:
    """SHA-256 over tagged, length-prefixed records: no two different inputs share a stream."""

    def __init__(self) -> None:
        self._sha = hashlib.sha256()

    def record(self, tag: str, payload: bytes) -> None:
        head = tag.encode()
        self._sha.update(struct.pack("<Q", len(head)) + head)
        self._sha.update(struct.pack("<Q", len(payload)))
        self._sha.update(payload)

    def hexdigest(self) -> str:
        return self._sha.hexdigest()


def _float_bytes(value: Any) -> bytes:
    return float(value).hex().encode()


def _complex_bytes(value: Any) -> bytes:
    z = complex(value)
    return _float_bytes(z.real) + b"," + _float_bytes(z.imag)


def _hash_array(h: _Hasher, arr: np.ndarray) -> None:
    if arr.dtype.hasobject:
        raise ValueError(f"an array of dtype {arr.dtype} is not allowed in a fingerprint: "
                         "must hold numbers, booleans or fixed-width strings")
    arr = np.ascontiguousarray(arr)
    h.record("array", f"{arr.dtype.str}|{arr.shape}".encode())
    h.record("array-data", arr.tobytes())


def _hash_sparse(h: _Hasher, matrix: Any) -> None:
    csr = matrix.tocsr(copy=True)
    csr.sum_duplicates()
    csr.sort_indices()
    h.record("sparse", f"{csr.shape}".encode())
    for part in (csr.indptr.astype(np.int64), csr.indices.astype(np.int64), csr.data):
        _hash_array(h, part)


def _is_affine_operator(obj: Any) -> bool:
    return hasattr(obj, "coefficients") and hasattr(obj, "matrices") and hasattr(obj, "shape")


def _is_affine_load(obj: Any) -> bool:
    return hasattr(obj, "coefficients") and hasattr(obj, "vectors") and hasattr(obj, "shape")


def _is_data_coefficient(obj: Any) -> bool:
    return (getattr(obj, "is_data", False) is True and isinstance(getattr(obj, "kind", None), str)
            and isinstance(getattr(obj, "parameters", None), tuple))


def _is_coefficient(obj: Any) -> bool:
    return _is_data_coefficient(obj) or (
        callable(obj) and hasattr(obj, "name") and hasattr(obj, "kind"))


def _hash_coefficient(h: _Hasher, coefficient: Any) -> None:
    """A data coefficient by name, kind and parameter values; any other by name and its
    values at :data:`FINGERPRINT_OMEGAS`."""
    h.record("coefficient-name", str(coefficient.name).encode())
    if _is_data_coefficient(coefficient):
        h.record("coefficient-kind", coefficient.kind.encode())
        _hash_value(h, coefficient.parameters)
        return
    h.record("coefficient-kind", b"callable")
    for omega in FINGERPRINT_OMEGAS:
        h.record("coefficient-value", _complex_bytes(coefficient(omega)))


def _hash_affine(h: _Hasher, operator: Any) -> None:
    h.record("affine-operator", f"{tuple(operator.shape)}|{len(operator.matrices)}".encode())
    for coefficient, matrix in zip(operator.coefficients, operator.matrices):
        _hash_coefficient(h, coefficient)
        _hash_sparse(h, matrix)


def _hash_load(h: _Hasher, load: Any) -> None:
    h.record("affine-load", f"{tuple(load.shape)}|{len(load.vectors)}".encode())
    for coefficient, vector in zip(load.coefficients, load.vectors):
        _hash_coefficient(h, coefficient)
        _hash_array(h, np.asarray(vector))


def _hash_code(h: _Hasher, code: Any) -> None:
    h.record("code", code.co_code)
    h.record("code-names", "|".join(code.co_names).encode())
    for const in code.co_consts:
        if hasattr(const, "co_code"):
            _hash_code(h, const)
        elif isinstance(const, frozenset):  # member order follows string hashing: sort
            h.record("const-set", "|".join(sorted(repr(c) for c in const)).encode())
        else:
            h.record("const", repr(const).encode())


_MAX_DEPTH = 12  # nesting followed inside callables, against reference cycles


def _hash_callable(h: _Hasher, function: Callable[..., Any], depth: int) -> None:
    """A user's callable by its code: module, qualified name, byte code (constants
    included), default arguments and the values it closes over; for a
    ``functools.partial`` the function and its bound arguments; for a callable object its
    class, the code of its ``__call__`` and its attributes.

    Byte code changes between Python versions, and so does the fingerprint (a resume then
    refuses). Changes the code cannot see (data it reaches through module globals, or
    inside objects of kinds :func:`fingerprint` does not list) are not detected.
    """
    if isinstance(function, functools.partial):
        h.record("partial", b"")
        _hash_callable(h, function.func, depth + 1)
        _hash_value(h, list(function.args), lenient=True, depth=depth + 1)
        _hash_value(h, dict(function.keywords), lenient=True, depth=depth + 1)
        return
    code = getattr(function, "__code__", None)
    if code is None:  # a callable object: its class, the code of __call__, its attributes
        cls = type(function)
        h.record("callable-object", f"{cls.__module__}.{cls.__qualname__}".encode())
        call = getattr(cls.__call__, "__code__", None)
        if call is not None:
            _hash_code(h, call)
        attributes = getattr(function, "__dict__", None)
        if isinstance(attributes, dict):
            _hash_value(h, attributes, lenient=True, depth=depth + 1)
        return
    h.record("function", f"{function.__module__}.{function.__qualname__}".encode())
    _hash_code(h, code)
    _hash_value(h, list(function.__defaults__ or ()), lenient=True, depth=depth + 1)
    for cell in function.__closure__ or ():
        try:
            contents = cell.cell_contents
        except ValueError:  # an empty cell
            h.record("cell", b"")
            continue
        _hash_value(h, contents, lenient=True, depth=depth + 1)


def _hash_value(h: _Hasher, value: Any, *, lenient: bool = False, depth: int = 0) -> None:
    """Feed one value; ``lenient`` (inside callables) hashes unknown objects by type name."""
    if lenient and depth > _MAX_DEPTH:
        cls = type(value)
        h.record("deep", f"{cls.__module__}.{cls.__qualname__}".encode())
    elif value is None:
        h.record("none", b"")
    elif isinstance(value, bool | np.bool_):
        h.record("bool", b"1" if value else b"0")
    elif isinstance(value, int | np.integer):
        h.record("int", str(int(value)).encode())
    elif isinstance(value, float | np.floating):
        h.record("float", _float_bytes(value))
    elif isinstance(value, complex | np.complexfloating):
        h.record("complex", _complex_bytes(value))
    elif isinstance(value, str):
        h.record("str", value.encode())
    elif isinstance(value, bytes):
        h.record("bytes", value)
    elif isinstance(value, os.PathLike):
        h.record("path", os.fspath(value).encode())
    elif isinstance(value, np.ndarray):
        _hash_array(h, value)
    elif _is_affine_operator(value):
        _hash_affine(h, value)
    elif _is_affine_load(value):
        _hash_load(h, value)
    elif _is_coefficient(value):
        _hash_coefficient(h, value)
    elif hasattr(value, "tocsr") and hasattr(value, "nnz"):
        _hash_sparse(h, value)
    elif isinstance(value, Mapping):
        h.record("mapping", str(len(value)).encode())
        for key in sorted(value, key=str):
            h.record("key", str(key).encode())
            _hash_value(h, value[key], lenient=lenient, depth=depth + 1)
    elif isinstance(value, list | tuple):
        h.record("sequence", str(len(value)).encode())
        for item in value:
            _hash_value(h, item, lenient=lenient, depth=depth + 1)
    elif callable(value):
        _hash_callable(h, value, depth)
    elif lenient:
        cls = type(value)
        h.record("object", f"{cls.__module__}.{cls.__qualname__}".encode())
    else:
        raise ValueError(
            f"a value of type {type(value).__name__} is not allowed in a fingerprint: must "
            "be an AffineOperator, an AffineLoad, a Coefficient, a NumPy array, a SciPy "
            "sparse matrix, a number, a string, bytes, a path, None, a callable, or a "
            "list/tuple/dict of these"
        )


def fingerprint(*parts: Any, **named: Any) -> str:
    """SHA-256 (hex) of the inputs of a run, for a
    :class:`~vibroacoustic.checkpoint.CheckpointStore`.

    Parameters
    ----------
    *parts, **named
        What decides the results. Each may be

        - an affine operator (:class:`vibroacoustic.system.affine.AffineOperator`, or any
          object with ``shape``, ``coefficients`` and ``matrices``): its shape, and per term
          the coefficient and the matrix's shape, dtype and CSR arrays (duplicates summed,
          indices sorted, so equal matrices hash equal however they were built);
        - an affine load (:class:`vibroacoustic.system.affine.AffineLoad`, or any object
          with ``shape``, ``coefficients`` and ``vectors``): its shape, and per term the
          coefficient and the vector (dtype, shape, bytes);
        - a :class:`~vibroacoustic.system.coefficients.Coefficient`: of a registered kind,
          its name, kind and parameter values; wrapping a callable, its name and its values
          ``f(omega)`` at :data:`FINGERPRINT_OMEGAS` (rad/s);
        - a NumPy array (dtype, shape, bytes) or a SciPy sparse matrix (as above);
        - a number (exact bits), string, bytes, path, ``None``;
        - another callable: its module, qualified name and byte code (constants included),
          its default arguments and the values it closes over (those of the kinds listed
          here; other objects count by their type only); for a ``functools.partial``, the
          function and its bound arguments; for a callable object, its class, the code of
          its ``__call__`` and its attributes;
        - a list, tuple or dict of these (dict keys in sorted order).

        Named parts count with their names, so ``fingerprint(rhs=b)`` differs from
        ``fingerprint(load=b)``.

    Returns
    -------
    str
        64 hexadecimal digits.

    Notes
    -----
    Operators, loads and coefficients of registered kinds are hashed by value: the same
    in every process and on every Python version. A plain callable is identified by its
    code, not by evaluating it, so its fingerprint is the same in every process that runs
    the same source on the same Python version (byte code changes between versions, and so
    does the fingerprint: a resume then refuses). Changes the code cannot see (data it
    reaches through module globals, or inside objects other than those listed) are not
    detected: use a fresh checkpoint folder when those change.
    """
    h = _Hasher()
    h.record("fingerprint-version", str(FINGERPRINT_VERSION).encode())
    for part in parts:
        _hash_value(h, part)
    for name in sorted(named):
        h.record("name", name.encode())
        _hash_value(h, named[name])
    return h.hexdigest()
