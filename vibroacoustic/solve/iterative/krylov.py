r"""Krylov methods of the iterative path: flexible GMRES, and SciPy's GMRES behind one
interface.

``"fgmres"`` (:func:`fgmres`)
    Flexible GMRES (Saad, SIAM J. Sci. Comput. 14, 1993), right-preconditioned
    (``A P^{-1} y = b``, ``x = P^{-1} y``): the residual it monitors is the true residual,
    the preconditioner may change from one iteration to the next, and the
    orthogonalisation is block classical Gram-Schmidt applied twice (BLAS-2). It keeps
    the preconditioned vectors too: ``2 (restart + 1) n`` complex numbers.
``"gmres"`` (:func:`gmres`)
    :func:`scipy.sparse.linalg.gmres`, left-preconditioned (``P^{-1} A x = P^{-1} b``),
    restarted. SciPy checks the true residual at each restart.

Both take the matrix and the preconditioner as functions of one complex vector and
return a :class:`KrylovResult`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import scipy.sparse.linalg as spla
from scipy.linalg import get_lapack_funcs

from ... import _validate as check

__all__ = ["KrylovResult", "METHODS", "fgmres", "gmres"]

#: Krylov methods of :class:`~vibroacoustic.solve.iterative.IterativeSolver`.
METHODS = ("gmres", "fgmres")

class KrylovResult(NamedTuple):
    """What a Krylov method returns for one right-hand side.

    Attributes
    ----------
    x : ndarray, complex, (n,)
        The approximate solution.
    iterations : int
        Iterations, each one preconditioner application and one product with ``A`` (the
        residual checks at the restarts add a product each).
    residual : float or None
        ``||b - A x|| / ||b||`` at the last restart, computed from ``x`` (FGMRES); None
        where the method does not report it (SciPy's GMRES).
    status : str
        ``"converged"``, ``"maxiter"`` (the iteration limit was reached), ``"stagnated"``
        (FGMRES: the Krylov space became invariant short of ``tol``) or ``"breakdown"``
        (SciPy's GMRES: illegal input or breakdown).
    """

    x: np.ndarray
    iterations: int
    residual: float | None
    status: str


def _check_arguments(b: np.ndarray, x0: np.ndarray | None, tol: float, restart: int,
                     maxiter: int) -> float:
    if b.ndim != 1 or b.size == 0:
        raise ValueError(f"b.shape={b.shape} is not allowed: must be (n,) with n >= 1")
    if x0 is not None and np.shape(x0) != b.shape:
        raise ValueError(f"x0.shape={np.shape(x0)} is not allowed: must be {b.shape} like b")
    for name, value in (("restart", restart), ("maxiter", maxiter)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ValueError(f"{name}={value!r} is not allowed: must be an integer >= 1")
    return check.in_interval("tol", tol, 0.0, 1.0, closed_low=False, closed_high=False)


def _fgmres(matvec: Callable[[np.ndarray], np.ndarray],
            psolve: Callable[[np.ndarray], np.ndarray], b: np.ndarray, x0: np.ndarray | None,
            tol: float, restart: int, maxiter: int) -> tuple[np.ndarray, int, float, str]:
    """Right-preconditioned flexible GMRES(restart), unchecked arguments (see
    :func:`fgmres`). Returns ``(x, iterations, relative residual, status)`` with status
    ``"converged"``, ``"maxiter"`` or ``"stagnated"``."""
    n = b.size
    bnorm = float(np.linalg.norm(b))
    x = np.zeros(n, dtype=complex) if x0 is None else np.array(x0, dtype=complex)
    if bnorm == 0.0:
        return np.zeros(n, dtype=complex), 0, 0.0, "converged"
    lartg = get_lapack_funcs("lartg", dtype=np.complex128)
    m = min(restart, n)
    v = np.empty((m + 1, n), dtype=complex)  # rows: contiguous basis vectors
    z = np.empty((m, n), dtype=complex)
    total = 0
    r = b - matvec(x) if x.any() else b.astype(complex)
    beta = float(np.linalg.norm(r))
    while True:
        if beta <= tol * bnorm:
            return x, total, beta / bnorm, "converged"
        if total >= maxiter:
            return x, total, beta / bnorm, "maxiter"
        h = np.zeros((m + 1, m), dtype=complex)
        g = np.zeros(m + 1, dtype=complex)
        rot = np.zeros((m, 2), dtype=complex)
        g[0] = beta
        v[0] = r / beta
        k = 0
        breakdown = False
        for j in range(m):
            z[j] = psolve(v[j])
            w = matvec(z[j])
            basis = v[: j + 1]
            coef = (basis @ w.conj()).conj()  # V^H w without copying V
            w = w - coef @ basis
            again = (basis @ w.conj()).conj()  # classical Gram-Schmidt, twice
            w -= again @ basis
            coef += again
            hn = float(np.linalg.norm(w))
            h[: j + 1, j] = coef
            h[j + 1, j] = hn
            for i in range(j):
                c, s = rot[i]
                hi, hi1 = h[i, j], h[i + 1, j]
                h[i, j] = c * hi + s * hi1
                h[i + 1, j] = -np.conj(s) * hi + c * hi1
            c, s, mag = lartg(h[j, j], h[j + 1, j])
            rot[j] = c, s
            h[j, j], h[j + 1, j] = mag, 0.0
            g[j + 1] = -np.conj(s) * g[j]
            g[j] = c * g[j]
            total += 1
            k = j + 1
            if hn <= 1e-14 * max(float(np.linalg.norm(coef)), 1e-300):
                breakdown = True
            else:
                v[j + 1] = w / hn
            if abs(g[j + 1]) <= tol * bnorm or total >= maxiter or breakdown:
                break
        y = np.zeros(k, dtype=complex)
        for i in range(k - 1, -1, -1):  # back substitution, upper triangular h[:k, :k]
            y[i] = (g[i] - h[i, i + 1:k] @ y[i + 1:]) / h[i, i] if h[i, i] != 0 else 0.0
        x += y @ z[:k]
        r = b - matvec(x)
        beta_new = float(np.linalg.norm(r))
        if breakdown and beta_new > tol * bnorm:
            return x, total, beta_new / bnorm, "stagnated"
        beta = beta_new


def fgmres(matvec: Callable[[np.ndarray], np.ndarray],
           psolve: Callable[[np.ndarray], np.ndarray], b: np.ndarray,
           x0: np.ndarray | None = None, *, tol: float, restart: int,
           maxiter: int) -> KrylovResult:
    """Right-preconditioned flexible GMRES(restart) for ``A x = b``.

    Stops when ``||b - A x|| <= tol ||b||`` (the recurrence's estimate, then the true
    residual at the restart), after ``maxiter`` iterations, or when the Krylov space
    becomes invariant.

    Parameters
    ----------
    matvec : callable
        ``v -> A v`` for a complex vector ``v`` of shape ``(n,)``.
    psolve : callable
        ``r -> z ~ A^{-1} r`` (e.g. :meth:`.Preconditioner.apply`); it may change between
        calls (flexible).
    b : array, (n,)
    x0 : array, (n,), optional
        Initial guess (default zero).
    tol : float
        Relative residual target, in (0, 1).
    restart : int
        Krylov vectors per cycle (>= 1; memory ``2 (restart + 1) n`` complex numbers).
    maxiter : int
        Largest number of iterations in all (>= 1).

    Returns
    -------
    KrylovResult
    """
    tol = _check_arguments(np.asarray(b), x0, tol, restart, maxiter)
    return KrylovResult(*_fgmres(matvec, psolve, np.asarray(b), x0, tol, int(restart),
                                 int(maxiter)))


def gmres(matvec: Callable[[np.ndarray], np.ndarray],
          psolve: Callable[[np.ndarray], np.ndarray] | None, b: np.ndarray,
          x0: np.ndarray | None = None, *, tol: float, restart: int,
          maxiter: int) -> KrylovResult:
    """Left-preconditioned restarted GMRES of SciPy for ``A x = b``.

    Parameters
    ----------
    matvec : callable
        ``v -> A v`` for a complex vector ``v`` of shape ``(n,)``.
    psolve : callable or None
        ``r -> z ~ A^{-1} r``, or None (no preconditioner).
    b : array, (n,)
    x0 : array, (n,), optional
        Initial guess (default zero).
    tol : float
        Relative residual target, in (0, 1).
    restart : int
        Krylov vectors per cycle (>= 1).
    maxiter : int
        Largest number of iterations (>= 1), rounded up to whole restart cycles.

    Returns
    -------
    KrylovResult
        ``residual`` is None: SciPy does not return it.
    """
    b = np.asarray(b)
    tol = _check_arguments(b, x0, tol, restart, maxiter)
    shape = (b.size, b.size)
    count = [0]

    def callback(_: float) -> None:
        count[0] += 1

    m = None if psolve is None else spla.LinearOperator(shape, matvec=psolve, dtype=complex)
    cycles = -(-maxiter // restart)
    op = spla.LinearOperator(shape, matvec=matvec, dtype=complex)
    x, info = spla.gmres(op, b, x0=x0, rtol=tol,
                         atol=0.0, restart=restart, maxiter=cycles, M=m,
                         callback=callback, callback_type="pr_norm")
    status = "converged" if info == 0 else ("maxiter" if info > 0 else "breakdown")
    return KrylovResult(x, count[0], None, status)
