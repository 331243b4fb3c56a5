r"""Moment-matching basis at one expansion point: a compact infinite Arnoldi process.

Around ``omega_0`` the solution of ``A(omega) x = b`` has the Taylor series
``x(omega_0 + r t) = sum_k t^k x_k`` (``t`` scaled as in :mod:`.taylor`), whose moments obey

.. math:: \bar A_0 x_0 = b, \qquad
          \bar A_0 x_k = -\sum_{i=1}^{k} \bar A_i x_{k-i}.

A Galerkin projection onto ``span{x_0, ..., x_{m-1}}`` matches the first ``m`` moments
(asymptotic waveform evaluation). Computing the moments one after the other is unstable
(they align with the dominant resonance); instead, with ``z_k = [x_k; x_{k-1}; ...; x_0]``,
the recurrence is the linear map

.. math:: (L z)_0 = -\bar A_0^{-1} \sum_{i \ge 1} \bar A_i z_{i-1}, \qquad
          (L z)_j = z_{j-1} \ (j \ge 1),

so ``z_k = L^k z_0`` and Arnoldi's method on ``L`` builds an orthonormal basis of the
Krylov space stably; the span of its first blocks is the moment space. This is the
infinite Arnoldi method of Jarlebring, Michiels & Meerbergen (Numer. Math. 122, 2012)
applied to a linear system. Every block of every Arnoldi vector lies in the moment space,
so a vector is stored as a small coefficient matrix ``C`` (blocks ``U C[:, j]``) on one
orthonormal ``n x m`` basis ``U`` (the compact form of TOAR/CORK): memory ``n m``, and the
extended-space inner products are Frobenius products of coefficient matrices. Each step
costs one solve with the factorisation of ``A(omega_0)`` and one sparse product per
frequency-dependent term.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...system.affine import AffineOperator
from ..direct import Factorization
from .products import sparse_times
from .taylor import taylor_coefficients

__all__ = ["MomentBasis", "moment_basis"]


@dataclass
class MomentBasis:
    """Orthonormal basis of the first moments of ``x(omega)`` at one expansion point.

    Attributes
    ----------
    omega0 : float
        Expansion point, rad/s.
    vectors : ndarray, shape (n, m), complex
        Orthonormal columns (Euclidean inner product).
    radius : float
        Scale of the expansion variable, rad/s.
    solves : int
        Solves with the factorisation of ``A(omega0)``.
    stopped : str
        Why the process stopped: ``"count"`` (``n_moments`` reached), ``"invariant"`` (the
        Krylov space is exhausted: the basis holds the exact solution for every
        ``omega``).
    time_s : float
        Wall time of the moments (the factorisation not included).
    """

    omega0: float
    vectors: np.ndarray
    radius: float
    solves: int
    stopped: str
    time_s: float


def _orthogonalise(basis: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Classical Gram-Schmidt twice against ``basis``: ``(coefficients, remainder)``."""
    h = (y.conj() @ basis).conj()
    y = y - basis @ h
    h2 = (y.conj() @ basis).conj()
    return h + h2, y - basis @ h2


def moment_basis(operator: AffineOperator, rhs: np.ndarray, omega0: float,
                 factorization: Factorization, n_moments: int, radius: float,
                 deflation: float = 1e-10) -> MomentBasis:
    """Orthonormal basis of ``span{x_0, ..., x_{n_moments - 1}}`` at ``omega0``.

    Parameters
    ----------
    operator : AffineOperator
        ``A(omega)``, square ``n x n``.
    rhs : ndarray, shape (n,)
        ``b`` (independent of frequency).
    omega0 : float
        Expansion point, rad/s.
    factorization : Factorization
        Of ``operator(omega0)``.
    n_moments : int
        Moments to match (>= 1).
    radius : float
        Scale ``r`` of the expansion variable, rad/s (about the half-width of the band the
        point should cover; reduced if the coefficient functions need it).
    deflation : float, optional
        A new moment direction shorter than this fraction of the moment is dropped.

    Returns
    -------
    MomentBasis
    """
    if not isinstance(n_moments, (int, np.integer)) or n_moments < 1:
        raise ValueError(f"n_moments={n_moments!r} is not allowed: must be an integer >= 1")
    start = time.perf_counter()
    a, radius = taylor_coefficients(operator.coefficients, omega0, radius, n_moments)
    # Terms whose function is constant near omega0 never enter the recurrence.
    terms = [(q, a[q, 1:]) for q in range(a.shape[0]) if np.any(a[q, 1:])]
    x0 = factorization.solve(rhs)
    norm0 = np.linalg.norm(x0)
    if norm0 == 0.0:
        raise ValueError("rhs is zero: the solution is zero at every frequency")
    store = np.zeros((x0.size, n_moments), dtype=complex)
    store[:, 0] = x0 / norm0
    m = 1
    arnoldi = [np.ones((1, 1), dtype=complex)]  # coefficient matrices, ||C||_F = 1
    solves, stopped = 1, "count"
    for j in range(n_moments - 1):
        c = arnoldi[j]  # (m_j, j + 1): block i of v_j is store[:, :m_j] @ c[:, i]
        m_j = c.shape[0]
        # sum_q A_q U w_q with w_q = sum_i a_{q,i} c[:, i-1]: one product U [w_q ...].
        weights = [(q, c @ aq[: j + 1]) for q, aq in terms]
        weights = [(q, w) for q, w in weights if np.any(w)]
        force = np.zeros(x0.size, dtype=complex)
        if weights:
            combined = np.ascontiguousarray(
                (store[:, :m_j] @ np.column_stack([w for _, w in weights])).T)
            for (q, _), u in zip(weights, combined):
                force += sparse_times(operator.matrices[q], u)
        y = -factorization.solve(force)
        solves += 1
        scale = np.linalg.norm(y)
        h, y = _orthogonalise(store[:, :m], y)
        eta = np.linalg.norm(y)
        if eta > deflation * scale:
            store[:, m] = y / eta
            m += 1
            top = np.append(h, eta)
        else:
            top = h
        w = np.zeros((m, j + 2), dtype=complex)
        w[: top.size, 0] = top
        w[:m_j, 1:] = c
        for _ in range(2):  # Arnoldi in the extended space, re-orthogonalised once
            for v in arnoldi:
                padded = np.zeros_like(w)
                padded[: v.shape[0], : v.shape[1]] = v
                w -= np.vdot(padded, w) * padded
        beta = np.linalg.norm(w)
        if beta <= deflation:
            stopped = "invariant"
            break
        arnoldi.append(w / beta)
    return MomentBasis(float(omega0), store[:, :m].copy(), float(radius), solves, stopped,
                       time.perf_counter() - start)
