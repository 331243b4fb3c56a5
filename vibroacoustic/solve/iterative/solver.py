r"""The iterative solver object: preconditioned (F)GMRES with the interface of a direct
factorisation.

The direct layer (:mod:`vibroacoustic.solve.direct`) factorises ``A`` once and solves many
right-hand sides. :class:`IterativeSolver` offers the same interface (``solve``,
``metadata``, ``factor_time_s``, ``solve_time_s``, ``n_solves``), so it can be passed
wherever a :class:`~vibroacoustic.solve.direct.Factorization` of one matrix is used for
many solves: as the ``factorization`` argument of
:func:`vibroacoustic.solve.reduced.moment_basis`, or returned by the ``factorizer`` of
:func:`vibroacoustic.solve.reduced.reduced_sweep`. Its "factorisation" is the set-up of a
preconditioner ``P ~ A`` (``factor_time_s`` is that set-up time) and each solve runs a
Krylov method (:mod:`.krylov`) to a relative residual ``||b - A x|| <= tol ||b||``,
checked on the true residual.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy
from numpy.typing import ArrayLike

from ... import _validate as check
from ._matrices import as_square
from .krylov import METHODS, fgmres, gmres
from .preconditioners import Preconditioner

if TYPE_CHECKING:
    from ..._types import MatrixLike

__all__ = ["IterativeSolver"]


def _versions() -> dict[str, str]:
    import pyamg

    return {"scipy": scipy.__version__, "pyamg": str(pyamg.__version__)}


@dataclass
class _SolveRecord:
    iterations: list[int] = field(default_factory=list)
    residuals: list[float] = field(default_factory=list)
    times_s: list[float] = field(default_factory=list)


class IterativeSolver:
    r"""Preconditioned (F)GMRES with the interface of a direct factorisation.

    ``solve(b)`` returns ``x`` with ``||b - A x||_2 <= tol ||b||_2`` (the true residual,
    checked after every solve) or raises ``RuntimeError``.

    Parameters
    ----------
    matrix : sparse matrix, (n, n)
        ``A``, real or complex.
    preconditioner : Preconditioner or None
        ``P ~ A^{-1}`` (e.g. :func:`~.factories.structure_preconditioner`); ``None`` runs
        unpreconditioned GMRES (for comparison only).
    tol : float, optional
        Relative residual target (default 1e-10, close to what a direct solve gives, so
        that moment recurrences built on many solves stay accurate).
    restart : int, optional
        Krylov vectors kept between restarts (default 200; memory ``(restart + 1) n``
        complex numbers, twice that for ``"fgmres"``).
    maxiter : int, optional
        Largest number of iterations (matrix-vector products) per right-hand side (default
        2000). For ``"gmres"`` it is rounded up to whole restart cycles.
    method : {"gmres", "fgmres"}, optional
        See the module docstring; default ``"fgmres"`` (right-preconditioned: it
        monitors the true residual, and it measured faster here, see
        ``docs/iterative_solvers.md``).

    Attributes
    ----------
    factor_time_s : float
        Set-up time of the preconditioner, s (the counterpart of the factorisation time).
    solve_time_s : float
        Total time in :meth:`solve`, s.
    n_solves : int
        Right-hand sides solved.
    iterations, residuals, solve_times_s : list
        Per right-hand side: iterations, final relative residual, wall time (s).
    """

    backend = "iterative"

    def __init__(self, matrix: MatrixLike, *, preconditioner: Preconditioner | None,
                 tol: float = 1e-10, restart: int = 200, maxiter: int = 2000,
                 method: str = "fgmres") -> None:
        a = as_square(matrix)
        self.matrix = a
        self.shape = a.shape
        self.nnz = int(a.nnz)
        self.dtype = a.dtype
        if preconditioner is not None:
            if not isinstance(preconditioner, Preconditioner):
                raise ValueError(f"preconditioner={preconditioner!r} is not allowed: must be "
                                 "a Preconditioner or None")
            if preconditioner.shape != a.shape:
                raise ValueError(f"preconditioner.shape={preconditioner.shape} is not "
                                 f"allowed: must be {a.shape} like matrix")
        self.preconditioner = preconditioner
        self.tol = check.in_interval("tol", tol, 0.0, 1.0, closed_low=False, closed_high=False)
        for name, value in (("restart", restart), ("maxiter", maxiter)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name}={value!r} is not allowed: must be an integer >= 1")
        if method not in METHODS:
            raise ValueError(f"method={method!r} is not allowed: must be one of {METHODS}")
        self.restart, self.maxiter, self.method = int(restart), int(maxiter), method
        self.factor_time_s = 0.0 if preconditioner is None else preconditioner.setup_time_s
        self.n_solves = 0
        self.solve_time_s = 0.0
        self._record = _SolveRecord()
        self.options = {"method": method, "tol": self.tol, "restart": self.restart,
                        "maxiter": self.maxiter,
                        "preconditioner": None if preconditioner is None
                        else preconditioner.kind}

    @property
    def iterations(self) -> list[int]:
        return list(self._record.iterations)

    @property
    def residuals(self) -> list[float]:
        return list(self._record.residuals)

    @property
    def solve_times_s(self) -> list[float]:
        return list(self._record.times_s)

    def _identity(self, r: np.ndarray) -> np.ndarray:
        return np.asarray(r, dtype=complex)

    def _matvec(self, v: np.ndarray) -> np.ndarray:
        """``A v`` for complex ``v``; a real ``A`` is applied to both parts (SciPy would
        otherwise convert the whole matrix to complex on every product)."""
        a = self.matrix
        if a.dtype.kind == "f":
            out = (a @ np.ascontiguousarray(v.real)).astype(complex)
            out.imag = a @ np.ascontiguousarray(v.imag)
            return out
        return a @ v

    def _solve_one(self, b: np.ndarray, x0: np.ndarray | None) -> np.ndarray:
        precond = self.preconditioner
        start = time.perf_counter()
        bnorm = float(np.linalg.norm(b))
        if self.method == "fgmres":
            psolve = self._identity if precond is None else precond.apply
            x, its, _, status = fgmres(self._matvec, psolve, b, x0, tol=self.tol,
                                       restart=self.restart, maxiter=self.maxiter)
        else:
            x, its, _, status = gmres(self._matvec, None if precond is None
                                      else precond.apply, b, x0, tol=self.tol,
                                      restart=self.restart, maxiter=self.maxiter)
        residual = float(np.linalg.norm(b - self._matvec(x))) / bnorm if bnorm > 0 else 0.0
        elapsed = time.perf_counter() - start
        self._record.iterations.append(int(its))
        self._record.residuals.append(residual)
        self._record.times_s.append(elapsed)
        if residual > self.tol * (1.0 + 1e-6) or status not in ("converged",):
            if residual <= self.tol * (1.0 + 1e-6):
                status = "converged"
            else:
                raise RuntimeError(
                    f"{self.method.upper()} did not converge ({status}): {its} iterations "
                    f"(maxiter={self.maxiter}, restart={self.restart}) reached relative "
                    f"residual {residual:.3e} > tol={self.tol:.1e}; preconditioner "
                    f"{self.options['preconditioner']}. Try a larger maxiter or restart, "
                    "another shift, or the direct solver")
        return x

    def solve(self, rhs: ArrayLike, x0: ArrayLike | None = None) -> np.ndarray:
        """Solve ``A x = b`` for one right-hand side ``(n,)`` or several ``(n, k)``.

        Parameters
        ----------
        rhs : array, (n,) or (n, k)
        x0 : array, same shape as ``rhs``, optional
            Initial guess (default zero).

        Raises
        ------
        RuntimeError
            If a right-hand side does not reach ``tol`` within ``maxiter`` iterations;
            the message names the iterations, the residual reached and ``tol``.
        """
        b = np.asarray(rhs)
        n = self.shape[0]
        if b.ndim not in (1, 2) or b.shape[0] != n:
            raise ValueError(f"rhs.shape={b.shape} is not allowed: must be ({n},) or ({n}, k)")
        if x0 is not None and np.shape(x0) != b.shape:
            raise ValueError(f"x0.shape={np.shape(x0)} is not allowed: must be {b.shape} "
                             "like rhs")
        start = time.perf_counter()
        try:
            if b.ndim == 1:
                out = self._solve_one(b.astype(complex), None if x0 is None
                                      else np.asarray(x0, dtype=complex))
                self.n_solves += 1
            else:
                out = np.empty(b.shape, dtype=complex)
                for j in range(b.shape[1]):
                    out[:, j] = self._solve_one(
                        b[:, j].astype(complex),
                        None if x0 is None else np.asarray(x0, dtype=complex)[:, j])
                    self.n_solves += 1
        finally:
            self.solve_time_s += time.perf_counter() - start
        return out

    @property
    def memory_bytes(self) -> int:
        """Bytes of the preconditioner plus the Krylov vectors, estimated."""
        vectors = (self.restart + 1) * self.shape[0] * 16 * (2 if self.method == "fgmres"
                                                             else 1)
        return int(vectors + (0 if self.preconditioner is None
                              else self.preconditioner.memory_bytes))

    @property
    def metadata(self) -> dict[str, Any]:
        """Method, options, size, per-solve iterations and residuals, timings."""
        its = self._record.iterations
        return {
            "backend": self.backend,
            "options": self.options,
            "n": int(self.shape[0]),
            "nnz": self.nnz,
            "dtype": str(self.dtype),
            "factor_time_s": round(self.factor_time_s, 6),
            "n_solves": self.n_solves,
            "solve_time_s": round(self.solve_time_s, 6),
            "iterations": list(its),
            "mean_iterations": float(np.mean(its)) if its else None,
            "residuals": [float(f"{r:.3e}") for r in self._record.residuals],
            "solve_times_s": [round(t, 6) for t in self._record.times_s],
            "memory_bytes": self.memory_bytes,
            "preconditioner": None if self.preconditioner is None
            else self.preconditioner.metadata,
            "versions": _versions(),
        }
