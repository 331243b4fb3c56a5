"""Argument checks for the matrices of the iterative path (shared by its modules)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

if TYPE_CHECKING:
    from ..._types import MatrixLike

__all__ = ["as_square", "check_same_shape", "sparse_bytes"]


def as_square(matrix: MatrixLike, name: str = "matrix") -> sp.csr_matrix:
    """``matrix`` as a square, non-empty, finite CSR matrix with a float or complex dtype.

    Raises
    ------
    ValueError
        Naming ``name``, what was given and what is allowed.
    """
    if not (sp.issparse(matrix) or isinstance(matrix, np.ndarray)):
        raise ValueError(f"{name} of type {type(matrix).__name__} is not allowed: must be a "
                         "SciPy sparse matrix or a NumPy array")
    a = sp.csr_matrix(matrix)
    if a.shape[0] != a.shape[1] or a.shape[0] == 0:
        raise ValueError(f"{name}.shape={a.shape} is not allowed: must be square and non-empty")
    if a.dtype.kind not in "fc":
        a = a.astype(float)
    if not np.all(np.isfinite(a.data)):
        raise ValueError(f"{name} has NaN or infinite entries: not allowed")
    return a


def check_same_shape(name: str, matrix: MatrixLike, shape: tuple[int, int]) -> sp.csr_matrix:
    """:func:`as_square` of ``matrix``, which must have ``shape`` (that of ``matrix``)."""
    m = as_square(matrix, name)
    if m.shape != shape:
        raise ValueError(f"{name}.shape={m.shape} is not allowed: must be {shape} like matrix")
    return m


def sparse_bytes(m: MatrixLike | None) -> int:
    """Bytes of the ``data``, ``indices`` and ``indptr`` arrays of a sparse matrix (0 for
    None)."""
    if m is None:
        return 0
    total = 0
    for attr in ("data", "indices", "indptr"):
        arr = getattr(m, attr, None)
        if arr is not None:
            total += arr.nbytes
    return total
