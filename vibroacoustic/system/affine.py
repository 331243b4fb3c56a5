"""Operators and loads affine in frequency: ``A(omega) = sum_j f_j(omega) A_j``,
``b(omega) = sum_j g_j(omega) b_j``.

Every frequency-domain system of the package is assembled once into this form: matrices
``A_j`` (vectors ``b_j``) that never change, and scalar coefficients ``f_j(omega)``
(:mod:`vibroacoustic.system.coefficients`: data, a kind and its parameters). Evaluating the
operator at a frequency is a weighted sum of the stored data arrays on a common sparsity
pattern, with no finite-element assembly. Reduced-order sweeps project the same terms.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from .coefficients import (
    CALLABLE,
    COEFFICIENT_KINDS,
    I_OMEGA,
    MINUS_OMEGA_SQUARED,
    ONE,
    Coefficient,
    CoefficientKind,
)

__all__ = ["AffineOperator", "AffineLoad", "Coefficient", "CoefficientKind",
           "COEFFICIENT_KINDS", "CALLABLE", "ONE", "MINUS_OMEGA_SQUARED", "I_OMEGA"]


def _pattern_keys(matrix: sp.csr_matrix) -> np.ndarray:
    """``row * n_cols + col`` of every stored entry, in CSR order (sorted if canonical)."""
    rows = np.repeat(np.arange(matrix.shape[0], dtype=np.int64), np.diff(matrix.indptr))
    return rows * matrix.shape[1] + matrix.indices


def _canonical(matrix: sp.spmatrix) -> sp.csr_matrix:
    out = sp.csr_matrix(matrix)
    out.sum_duplicates()  # also sorts the indices
    return out


def _same_pattern(a: sp.csr_matrix, b: sp.csr_matrix) -> bool:
    return (a.nnz == b.nnz and np.array_equal(a.indptr, b.indptr)
            and np.array_equal(a.indices, b.indices))


def _union(matrices: Sequence[sp.csr_matrix], shared: dict | None = None
           ) -> tuple[sp.csr_matrix, list[np.ndarray | None]]:
    """The union of the sparsity patterns, and where each matrix's entries sit in it
    (``None``: the matrix has the union's pattern).

    With ``shared`` (a dict the caller keeps across operators, see
    :meth:`AffineOperator.submatrix`), operators whose unions are equal keep one union and
    one array of positions per matrix they have in common: measured on the coarse glider's
    finest air band, the three configurations' positions took 1.15 GiB, as much as two
    thirds of the terms themselves.
    """
    first = matrices[0]
    if all(_same_pattern(first, m) for m in matrices[1:]):
        pattern = sp.csr_matrix((np.ones(first.nnz, dtype=np.int8), first.indices,
                                 first.indptr), shape=first.shape)
        return pattern, [None] * len(matrices)
    coo = [m.tocoo() for m in matrices]
    rows = np.concatenate([c.row for c in coo])
    cols = np.concatenate([c.col for c in coo])
    del coo
    pattern = sp.coo_matrix((np.ones(rows.size, dtype=np.int8), (rows, cols)),
                            shape=first.shape).tocsr()
    del rows, cols
    pattern.sum_duplicates()
    union_key: tuple = ("union", *pattern.shape, pattern.nnz,
                        hashlib.blake2b(pattern.indptr).hexdigest(),
                        hashlib.blake2b(pattern.indices).hexdigest())
    if shared is not None:
        pattern = shared.setdefault(union_key, pattern)
    keys = None
    index = np.int32 if pattern.nnz < np.iinfo(np.int32).max else np.int64
    positions: list[np.ndarray | None] = []
    for m in matrices:
        if _same_pattern(pattern, m):
            positions.append(None)
            continue
        key = ("positions", union_key, m.indices.ctypes.data, m.indptr.ctypes.data, m.nnz)
        entry = None if shared is None else shared.get(key)
        if entry is None:
            if keys is None:
                keys = _pattern_keys(pattern)
            # the entry keeps the matrix alive with it: no address is reused
            entry = (m, np.searchsorted(keys, _pattern_keys(m)).astype(index))
            if shared is not None:
                shared[key] = entry
        positions.append(entry[1])
    return pattern, positions


def _increasing(index: np.ndarray) -> bool:
    return index.ndim == 1 and bool(np.all(index[1:] > index[:-1]))


def _select(matrix: sp.csr_matrix, rows: np.ndarray, cols: np.ndarray) -> sp.csr_matrix:
    """``matrix[rows][:, cols]``; for increasing ``rows`` and ``cols`` (e.g. free DOFs) by
    filtering the stored entries, which keeps them sorted and is several times faster."""
    if not (_increasing(rows) and _increasing(cols)):
        return _canonical(matrix[rows][:, cols])
    new_row = np.full(matrix.shape[0], -1, dtype=np.int64)
    new_row[rows] = np.arange(rows.size)
    new_col = np.full(matrix.shape[1], -1, dtype=np.int64)
    new_col[cols] = np.arange(cols.size)
    counts = np.diff(matrix.indptr)
    r = np.repeat(new_row, counts)
    c = new_col[matrix.indices]
    keep = (r >= 0) & (c >= 0)
    indptr = np.zeros(rows.size + 1, dtype=np.int64)
    np.cumsum(np.bincount(r[keep], minlength=rows.size), out=indptr[1:])
    return sp.csr_matrix((matrix.data[keep], c[keep], indptr), shape=(rows.size, cols.size))


class AffineOperator:
    """``A(omega) = sum_j f_j(omega) A_j`` with the ``A_j`` on one common sparsity pattern.

    Each term keeps its own sparsity (the reduced sweep projects them one by one); the
    union of their patterns is the pattern of ``A(omega)``, and each term stores where its
    entries sit in it, so evaluating ``A(omega)`` costs the terms' entries, not the number
    of terms times the union.

    Parameters
    ----------
    terms : sequence of (Coefficient, sparse matrix)
        All matrices of the same shape.
    shared : dict, optional
        Kept by the caller across operators built from common matrices (as
        :meth:`submatrix` does): equal unions and the positions of common matrices in them
        are stored once.
    """

    def __init__(self, terms: Sequence[tuple[Coefficient, sp.spmatrix]],
                 shared: dict | None = None) -> None:
        if not terms:
            raise ValueError("terms=[] is not allowed: an affine operator needs at least one term")
        shapes = {m.shape for _, m in terms}
        if len(shapes) != 1:
            raise ValueError(f"matrices of an affine operator must share one shape, got {shapes}")
        self.coefficients = tuple(c for c, _ in terms)
        self.matrices = tuple(_canonical(m) for _, m in terms)
        self.shape = self.matrices[0].shape
        self._pattern, self._positions = _union(self.matrices, shared)

    @property
    def labels(self) -> tuple[str, ...]:
        """Coefficient names, one per term."""
        return tuple(c.name for c in self.coefficients)

    @property
    def nnz(self) -> int:
        """Entries of the common sparsity pattern."""
        return int(self._pattern.nnz)

    def coefficient_values(self, omega: float) -> np.ndarray:
        """``[f_j(omega)]``."""
        return np.array([c(omega) for c in self.coefficients])

    def __call__(self, omega: float) -> sp.csr_matrix:
        """``A(omega)`` as a CSR matrix (a weighted sum of stored arrays: no assembly)."""
        values = self.coefficient_values(omega)
        dtype = np.result_type(values, *(m.dtype for m in self.matrices))
        data = np.zeros(self._pattern.nnz, dtype=dtype)
        for value, matrix, where in zip(values, self.matrices, self._positions):
            if where is None:
                data += value * matrix.data
            else:
                data[where] += value * matrix.data
        return sp.csr_matrix((data, self._pattern.indices, self._pattern.indptr),
                             shape=self.shape)

    def submatrix(self, rows: np.ndarray, cols: np.ndarray,
                  shared: dict | None = None) -> AffineOperator:
        """The operator restricted to ``rows`` x ``cols`` (e.g. free DOFs), term by term.

        ``shared``, a dict kept by the caller across calls (and dropped after them), makes
        operators built from the same assembled matrices share their restrictions: a
        term whose stored arrays were restricted to the same rows and columns before is
        reused, not copied (e.g. the fluid's terms, the same in every isolation
        configuration of the glider); so are the union of the patterns and the terms'
        positions in it, where they are equal.
        """
        rows, cols = np.asarray(rows), np.asarray(cols)

        def restricted(matrix: sp.csr_matrix) -> sp.csr_matrix:
            if shared is None:
                return _select(matrix, rows, cols)
            key = (matrix.data.ctypes.data, matrix.indices.ctypes.data, matrix.nnz,
                   *matrix.shape, rows.ctypes.data, rows.size, cols.ctypes.data, cols.size)
            if key not in shared:  # the entry keeps the arrays alive: no address reused
                shared[key] = (matrix, _select(matrix, rows, cols))
            return shared[key][1]

        return AffineOperator([(c, restricted(m)) for c, m in zip(self.coefficients,
                                                                  self.matrices)], shared)

    def scaled(self, rows: np.ndarray, cols: np.ndarray) -> AffineOperator:
        """``diag(rows) A(omega) diag(cols)``, term by term.

        The scaled terms have the patterns of these: only their entries are new; the index
        arrays, the union pattern and the positions in it are shared with this operator
        (on the reference glider's finest air band a full copy took 5 GB).
        """
        n_rows, n_cols = self.shape
        left = np.asarray(rows).reshape(-1)
        right = np.asarray(cols).reshape(-1)
        for name, value, size in (("rows", left, n_rows), ("cols", right, n_cols)):
            if value.size != size or not np.all(np.isfinite(value)):
                raise ValueError(f"{name} of shape {value.shape} is not allowed: the operator "
                                 f"of shape {self.shape} needs {size} finite scales")
        matrices = []
        for m in self.matrices:
            row_of = np.repeat(np.arange(n_rows), np.diff(m.indptr))
            data = m.data * left[row_of] * right[m.indices]
            del row_of
            scaled = sp.csr_matrix((data, m.indices, m.indptr), shape=self.shape, copy=False)
            scaled.has_canonical_format = True
            matrices.append(scaled)
        out = object.__new__(AffineOperator)
        out.coefficients, out.matrices, out.shape = self.coefficients, tuple(matrices), self.shape
        out._pattern, out._positions = self._pattern, self._positions
        return out

    def with_term_scales(self, scales: Sequence[complex] | np.ndarray) -> AffineOperator:
        """``sum_j s_j f_j(omega) A_j``: each term's matrix times its scale (a term of scale
        1 keeps its matrix, not a copy)."""
        values = np.asarray(scales, dtype=complex)
        if values.shape != (len(self.matrices),):
            raise ValueError(f"scales of shape {values.shape} is not allowed: the operator "
                             f"has {len(self.matrices)} terms")
        return AffineOperator([(c, m if v == 1 else (v if v.imag else v.real) * m)
                               for c, m, v in zip(self.coefficients, self.matrices, values)])

    def __add__(self, other: AffineOperator) -> AffineOperator:
        return AffineOperator(list(zip(self.coefficients, self.matrices))
                              + list(zip(other.coefficients, other.matrices)))

    def __repr__(self) -> str:
        return f"AffineOperator(shape={self.shape}, terms={list(self.labels)}, nnz={self.nnz})"


class AffineLoad:
    """``b(omega) = sum_j g_j(omega) b_j``: a right-hand side affine in frequency.

    Parameters
    ----------
    terms : sequence of (Coefficient, array)
        All vectors of one shape: ``(n,)``, or ``(n, k)`` for ``k`` load cases that share
        each factorisation of the operator.
    """

    def __init__(self, terms: Sequence[tuple[Coefficient, np.ndarray]]) -> None:
        if not terms:
            raise ValueError("terms=[] is not allowed: an affine load needs at least one term")
        sizes = {np.shape(v) for _, v in terms}
        if len(sizes) != 1:
            raise ValueError(f"vectors of an affine load must share one shape, got {sizes}")
        self.coefficients = tuple(c for c, _ in terms)
        self.vectors = tuple(np.asarray(v) for _, v in terms)
        self.shape = self.vectors[0].shape
        if len(self.shape) not in (1, 2):
            raise ValueError(f"vectors of shape {self.shape} are not allowed in an affine "
                             "load: must be (n,) or (n, k)")

    @classmethod
    def constant(cls, vector: np.ndarray) -> AffineLoad:
        """``b(omega) = vector`` (the coefficient :data:`ONE`)."""
        return cls([(ONE, vector)])

    @property
    def labels(self) -> tuple[str, ...]:
        """Coefficient names, one per term."""
        return tuple(c.name for c in self.coefficients)

    def coefficient_values(self, omega: float) -> np.ndarray:
        """``[g_j(omega)]``."""
        return np.array([c(omega) for c in self.coefficients])

    def __call__(self, omega: float) -> np.ndarray:
        return np.asarray(sum(c(omega) * v for c, v in zip(self.coefficients, self.vectors)))

    def __add__(self, other: AffineLoad) -> AffineLoad:
        return AffineLoad(list(zip(self.coefficients, self.vectors))
                          + list(zip(other.coefficients, other.vectors)))

    def restricted(self, rows: np.ndarray) -> AffineLoad:
        """The load on the unknowns ``rows`` (e.g. the free DOFs): those rows of every
        vector."""
        rows = np.asarray(rows)
        if rows.dtype.kind not in "biu":
            raise ValueError(f"rows of dtype {rows.dtype} are not allowed: must be integer "
                             "indices or a boolean mask")
        return AffineLoad([(c, v[rows]) for c, v in zip(self.coefficients, self.vectors)])

    def embedded(self, size: int, offset: int) -> AffineLoad:
        """The load placed at rows ``offset ...`` of a load of ``size`` rows (e.g. the ``p``
        block of the coupled ``[u; p]``)."""
        n = self.shape[0]
        if offset < 0 or offset + n > size:
            raise ValueError(f"offset={offset!r} is not allowed: a load of {n} rows at that "
                             f"offset does not fit in {size} rows")
        out = []
        for c, v in zip(self.coefficients, self.vectors):
            full = np.zeros((size,) + v.shape[1:], dtype=np.result_type(v, float))
            full[offset:offset + n] = v
            out.append((c, full))
        return AffineLoad(out)

    def __repr__(self) -> str:
        return f"AffineLoad(shape={self.shape}, terms={list(self.labels)})"
