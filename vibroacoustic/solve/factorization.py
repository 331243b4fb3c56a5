"""The interface of every direct solver back-end: factorise once, solve many right-hand sides.

:class:`Factorization` checks the right-hand sides, times the factorisation and the solves,
and gives the :attr:`~Factorization.metadata` that goes into result files; a back-end
implements ``_factor`` and ``_solve`` (:mod:`vibroacoustic.solve.direct` for MUMPS and
SuperLU, :mod:`vibroacoustic.solve.petsc` for MUMPS through PETSc).
"""

from __future__ import annotations

import logging
import time
from abc import ABC, abstractmethod
from typing import Any

import numpy as np
import scipy
import scipy.sparse as sp
from numpy.typing import ArrayLike

__all__ = ["Factorization"]

logger = logging.getLogger(__name__)


class Factorization(ABC):
    """An LU factorisation of a square sparse matrix ``A``; :meth:`solve` gives ``A^{-1} b``.

    Attributes
    ----------
    backend : str
        ``"mumps"`` or ``"superlu"``.
    options : dict
        The options the back-end ran with.
    shape : tuple of int
    dtype : numpy.dtype
        Real or complex, as the matrix.
    factor_time_s : float
        Wall time of the factorisation, s.
    """

    backend: str

    def __init__(self, matrix: sp.csc_matrix, options: dict[str, Any]) -> None:
        self.shape = matrix.shape
        self.nnz = int(matrix.nnz)
        self.dtype = matrix.dtype
        self.options = dict(options)
        self.n_solves = 0
        self.solve_time_s = 0.0
        start = time.perf_counter()
        self._factor(matrix)
        self.factor_time_s = time.perf_counter() - start
        logger.debug(
            "%s factorised n=%d nnz=%d in %.2f s", self.backend, self.shape[0], self.nnz,
            self.factor_time_s,
        )

    @abstractmethod
    def _factor(self, matrix: sp.csc_matrix) -> None: ...

    @abstractmethod
    def _solve(self, rhs: np.ndarray) -> np.ndarray: ...

    def solve(self, rhs: ArrayLike) -> np.ndarray:
        """Solve ``A x = b`` for one right-hand side ``(n,)`` or several ``(n, k)``."""
        b = np.asarray(rhs)
        if b.ndim not in (1, 2) or b.shape[0] != self.shape[0]:
            raise ValueError(
                f"rhs.shape={b.shape} is not allowed: must be ({self.shape[0]},) or "
                f"({self.shape[0]}, k)"
            )
        if not np.isfinite(b).all():
            row = int(np.flatnonzero((~np.isfinite(b)).reshape(b.shape[0], -1).any(axis=1))[0])
            raise ValueError(f"rhs[{row}]={b[row].tolist()!r} is not allowed: every entry must be "
                             "finite (a NaN or infinite load gives a NaN solution)")
        dtype = np.result_type(self.dtype, b.dtype, np.float64)
        start = time.perf_counter()
        x = self._solve(b.astype(dtype, copy=False))
        self.solve_time_s += time.perf_counter() - start
        self.n_solves += 1 if b.ndim == 1 else b.shape[1]
        return x

    @property
    def metadata(self) -> dict[str, Any]:
        """Back-end, options, size and timings, for result files."""
        return {
            "backend": self.backend,
            "options": self.options,
            "n": int(self.shape[0]),
            "nnz": self.nnz,
            "dtype": str(self.dtype),
            "factor_time_s": round(self.factor_time_s, 6),
            "n_solves": self.n_solves,
            "solve_time_s": round(self.solve_time_s, 6),
            "versions": self._versions(),
        }

    def _versions(self) -> dict[str, str]:
        return {"scipy": scipy.__version__}
