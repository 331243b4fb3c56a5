"""Sparse-times-dense products of the reduced sweep, real matrices without complex copies.

Most affine terms of the glider are real (mass, PML and boundary terms); the vectors they
multiply are complex. scipy would convert the real matrix to complex for every product and
do complex arithmetic. Viewing a complex ``(n, k)`` array as a real ``(n, 2k)`` one
(real and imaginary parts interleaved) gives the same product with real arithmetic on
the stored matrix: half the floating-point work and no copy of the matrix.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["sparse_times"]


def sparse_times(matrix: sp.spmatrix, x: np.ndarray) -> np.ndarray:
    """``matrix @ x`` for a complex vector ``(n,)`` or block ``(n, k)``, as complex128."""
    x = np.asarray(x)
    if matrix.dtype.kind == "c" or x.dtype.kind != "c":
        return np.asarray(matrix @ x, dtype=complex)
    block = np.ascontiguousarray(x.reshape(x.shape[0], -1), dtype=np.complex128)
    out = np.ascontiguousarray(matrix @ block.view(np.float64)).view(np.complex128)
    return out.reshape((matrix.shape[0],) + x.shape[1:])
