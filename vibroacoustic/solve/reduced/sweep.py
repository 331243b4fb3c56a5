r"""Reduced-order frequency sweep: multi-point moment matching with a greedy error control.

For ``A(omega) x = b`` with ``A(omega) = sum_q f_q(omega) A_q``
(:class:`~vibroacoustic.system.affine.AffineOperator`) on many output frequencies:

1. factorise ``A(omega_p)`` at an expansion point and add the first ``n_moments``
   moments of ``x`` there (:func:`.krylov.moment_basis`) to an orthonormal basis ``V``;
2. project every term once, ``A_q^r = V^H A_q V`` and ``b^r = V^H b`` (Galerkin), and
   solve the ``k x k`` system ``sum_q f_q(omega) A_q^r y = b^r`` at every output frequency;
3. evaluate the error indicator, the sketched relative residual
   ``Delta(omega) = ||S D (b - A(omega) V y)|| / ||S D b||`` (:mod:`.sketch`; ``D`` scales
   each row by the inverse of its norm at the band's centre, so structural and pressure
   equations count alike), at every output frequency;
4. if ``max Delta > tol``, take the frequency where it is largest as the next expansion
   point and go to 1.

The cost is one factorisation and ``n_moments`` solves per expansion point, plus small
dense work per output frequency, so it hardly grows with the number of frequencies. The
indicator is not a bound: :func:`check_against_direct` compares outputs with direct solves.

Resume: with ``checkpoint`` the whole state of the greedy (basis, projected terms,
sketches, expansion points, timings) is written atomically after every expansion point
(:class:`~vibroacoustic.checkpoint.CheckpointStore`, one ``state`` entry replaced each
time). A sweep killed at any moment and started again with the same inputs continues
after the last finished point and returns bit for bit what an uninterrupted sweep
returns; started again after it finished, it factorises nothing. The store's
fingerprint (:func:`reduced_sweep_fingerprint`) covers the operator, the right-hand side,
the frequencies and every option that changes the result.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
import scipy.linalg
import scipy.sparse as sp

from ... import _validate as check
from ...checkpoint import CheckpointStore, fingerprint
from ...system.affine import AffineOperator
from ..direct import factorize
from .krylov import moment_basis
from .products import sparse_times
from .sketch import sparse_sign_embedding

__all__ = ["ReducedSweepResult", "reduced_sweep", "check_against_direct"]

logger = logging.getLogger(__name__)


@dataclass
class ReducedSweepResult:
    """What :func:`reduced_sweep` returns.

    Attributes
    ----------
    freq_hz : ndarray, shape (n_f,)
    basis : ndarray, shape (n, k)
        Reduced basis ``V`` (orthonormal in the scaled unknowns ``z = D^-1 x``).
    coordinates : ndarray, shape (k, n_f)
        ``y(omega)``: the reduced solution is ``x = V y``.
    indicator : ndarray, shape (n_f,)
        Sketched relative residual at each frequency.
    expansion_hz : list of float
        Expansion points in the order the greedy chose them.
    history : list of float
        ``max Delta`` after each expansion point.
    converged : bool
        ``max Delta <= tol``.
    metadata : dict
        Tolerance, counts (factorisations, solves, basis size), timings.
    """

    freq_hz: np.ndarray
    basis: np.ndarray
    coordinates: np.ndarray
    indicator: np.ndarray
    expansion_hz: list[float]
    history: list[float]
    converged: bool
    metadata: dict[str, Any] = field(default_factory=dict)

    def solution(self, index: int) -> np.ndarray:
        """Full solution ``x = V y`` at ``freq_hz[index]``."""
        return self.basis @ self.coordinates[:, index]

    def restrict(self, rows: np.ndarray) -> np.ndarray:
        """``x[rows]`` at every frequency, shape ``(len(rows), n_f)`` (no full solutions)."""
        return self.basis[np.asarray(rows)] @ self.coordinates


class _Projection:
    """Reduced terms ``V^H A_q V``, ``V^H b`` and their sketches, grown column by column."""

    def __init__(self, operator: AffineOperator, rhs: np.ndarray, row_scale: np.ndarray,
                 sketch: sp.csr_matrix) -> None:
        self.operator, self.rhs = operator, rhs
        self.n_terms = len(operator.matrices)
        # A_q^H per term, or None where A_q is Hermitian (most terms: stiffness and mass
        # blocks, real and symmetric); then V^H A_q V is Hermitian too and its new rows
        # are the conjugate transpose of its new columns, which halves the sparse products.
        # A real A_q^H is a transposed view of A_q (no copy of the largest terms).
        self.adjoints = [None if _is_hermitian(m) else (m.conj() if m.dtype.kind == "c" else m).T
                         for m in operator.matrices]
        # Rows where each A_q has entries (PML and fluid terms touch a fraction of the
        # unknowns): the dense products with the basis need only those rows of A_q N.
        # Terms with the same rows share one gather of the basis rows.
        groups: dict[bytes, list[int]] = {}
        rows = [_stored_rows(m) for m in operator.matrices]
        for q_, r in enumerate(rows):
            groups.setdefault(b"all" if isinstance(r, slice) else r.tobytes(), []).append(q_)
        # The rows of A_q^H with entries are the columns of A_q with entries.
        self.adjoint_rows = [None if a is None else _stored_rows(m, columns=True)
                             for m, a in zip(operator.matrices, self.adjoints)]
        self.scaled_sketch = sketch @ sp.diags(row_scale)  # S D
        # (rows, the sketch's columns on those rows, the terms)
        self.row_groups = []
        for members in groups.values():
            r = rows[members[0]]
            columns = self.scaled_sketch if isinstance(r, slice) else self.scaled_sketch[:, r]
            self.row_groups.append((r, columns, members))
        self.sketched_rhs = self.scaled_sketch @ rhs
        n = rhs.size
        self.basis = np.zeros((n, 0), dtype=complex)
        self.reduced = np.zeros((self.n_terms, 0, 0), dtype=complex)
        self.reduced_rhs = np.zeros(0, dtype=complex)
        self.sketched = np.zeros((self.n_terms, sketch.shape[0], 0), dtype=complex)

    @property
    def size(self) -> int:
        return self.basis.shape[1]

    def state(self) -> dict[str, np.ndarray]:
        """The arrays that :meth:`restore` needs (for a checkpoint)."""
        return {"basis": self.basis, "reduced": self.reduced,
                "reduced_rhs": self.reduced_rhs, "sketched": self.sketched}

    def restore(self, state: dict[str, Any]) -> None:
        """Put back a :meth:`state` saved from a projection of the same system."""
        n_terms, sketch_rows = self.n_terms, self.scaled_sketch.shape[0]
        k = state["basis"].shape[1]
        shapes = {"basis": (self.rhs.size, k), "reduced": (n_terms, k, k),
                  "reduced_rhs": (k,), "sketched": (n_terms, sketch_rows, k)}
        for name, shape in shapes.items():
            if state[name].shape != shape:
                raise ValueError(f"checkpointed {name} has shape {state[name].shape}, "
                                 f"expected {shape}: the checkpoint is not of this system")
        self.basis, self.reduced = state["basis"], state["reduced"]
        self.reduced_rhs, self.sketched = state["reduced_rhs"], state["sketched"]

    def extend(self, vectors: np.ndarray, drop: float = 1e-12) -> int:
        """Orthonormalise ``vectors`` against the basis and add them; return how many.

        Block Gram-Schmidt twice, then a column-pivoted QR of the remainder: a direction
        shorter than ``drop`` times the longest input column is dropped.
        """
        old = self.basis
        w = np.array(vectors, dtype=complex)
        longest = np.linalg.norm(w, axis=0).max()
        for _ in range(2):
            if old.shape[1]:
                w -= old @ _adjoint_times(old, w)
        q, r, _ = scipy.linalg.qr(w, mode="economic", pivoting=True)
        keep = np.abs(np.diag(r)) > drop * longest
        if not np.any(keep):
            return 0
        block = q[:, keep]
        if old.shape[1]:
            block -= old @ _adjoint_times(old, block)
            block, _ = np.linalg.qr(block)
        k_old, k_new = old.shape[1], block.shape[1]
        k = k_old + k_new
        reduced = np.zeros((self.n_terms, k, k), dtype=complex)
        reduced[:, :k_old, :k_old] = self.reduced
        sketched = np.zeros((self.n_terms, self.sketched.shape[1], k), dtype=complex)
        sketched[:, :, :k_old] = self.sketched
        matrices = self.operator.matrices
        # V^H P as conj(V^T conj(P)), as in _adjoint_times.
        for rows, row_sketch, members in self.row_groups:
            old_rows, block_rows = old[rows], block[rows]
            for q_ in members:
                product = sparse_times(matrices[q_], block)[rows]     # A_q N, stored rows
                conj_product = product.conj()
                reduced[q_, :k_old, k_old:] = (old_rows.T @ conj_product).conj()
                reduced[q_, k_old:, k_old:] = (block_rows.T @ conj_product).conj()
                sketched[q_, :, k_old:] = sparse_times(row_sketch, product)
                adjoint = self.adjoints[q_]
                if adjoint is None:                  # N^H A_q V_old = (V_old^H A_q N)^H
                    reduced[q_, k_old:, :k_old] = reduced[q_, :k_old, k_old:].conj().T
                else:                                # (V_old^H A_q^H N)^H
                    adj_rows = self.adjoint_rows[q_]
                    adj_product = sparse_times(adjoint, block)[adj_rows]
                    reduced[q_, k_old:, :k_old] = (old[adj_rows].T @ adj_product.conj()).T
            del old_rows, block_rows
        self.reduced, self.sketched = reduced, sketched
        self.basis = np.column_stack([old, block])
        self.reduced_rhs = _adjoint_times(self.basis, self.rhs)
        return k_new

    def solve(self, theta: np.ndarray, chunk: int = 64) -> tuple[np.ndarray, np.ndarray]:
        """Reduced coordinates ``y`` (k, n_f) and the sketched relative residual (n_f,), at
        the frequencies whose coefficient values ``f_q(omega)`` are the rows of ``theta``
        (n_f, Q)."""
        k, n_f = self.size, theta.shape[0]
        coords = np.zeros((k, n_f), dtype=complex)
        indicator = np.zeros(n_f)
        sketched_norm = np.linalg.norm(self.sketched_rhs)
        flat = self.reduced.reshape(self.n_terms, k * k)
        for lo in range(0, n_f, chunk):
            t = theta[lo:lo + chunk]                                   # (c, Q)
            matrices = (t @ flat).reshape(t.shape[0], k, k)
            rhs = np.broadcast_to(self.reduced_rhs, (t.shape[0], k))[..., None]
            y = np.linalg.solve(matrices, rhs)[..., 0]                 # (c, k)
            coords[:, lo:lo + chunk] = y.T
            terms = np.einsum("fq,qsk,fk->fqs", t, self.sketched, y, optimize=True)
            residual = self.sketched_rhs[None, :] - terms.sum(axis=1)
            # Normwise backward error: the residual over the size of what cancels in it.
            scale = sketched_norm + np.linalg.norm(terms, axis=2).sum(axis=1)
            indicator[lo:lo + chunk] = np.linalg.norm(residual, axis=1) / scale
        return coords, indicator

def _adjoint_times(basis: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``basis^H x`` as ``conj(basis^T conj(x))``: conjugates the thin ``x``, never a copy
    of the ``n x k`` basis."""
    return (basis.T @ x.conj()).conj()


def _stored_rows(matrix: sp.csr_matrix, columns: bool = False) -> np.ndarray | slice:
    """Indices of the rows (or columns) with stored entries, or ``slice(None)`` when that
    is most of them."""
    n = matrix.shape[1 if columns else 0]
    counts = np.bincount(matrix.indices, minlength=n) if columns else np.diff(matrix.indptr)
    touched = np.flatnonzero(counts)
    return slice(None) if touched.size > 0.9 * n else touched


def _is_hermitian(matrix: sp.spmatrix, rtol: float = 1e-12, floor: float = 1e-14) -> bool:
    """``A == A^H`` to rounding: ``|A_ij - conj(A_ji)| <= rtol (|A_ij| + |A_ji|) + floor
    max|A|`` for every entry.

    Assembled stiffness and mass blocks are symmetric up to the rounding of their
    quadrature (measured 1e-16 of the largest entry on the glider); a loss factor's
    imaginary part (about 1e-5 of the largest entry for the rubber) or a coupling block
    is far above both bounds.
    """
    m = sp.csr_matrix(matrix)
    if m.shape[0] != m.shape[1] or m.nnz == 0:
        return m.shape[0] == m.shape[1]
    adjoint = sp.csr_matrix(m.conj().T)
    excess = abs(m - adjoint) - rtol * (abs(m) + abs(adjoint))
    return bool(excess.max() <= floor * abs(m).max())


def _unknown_scale(matrix: sp.csr_matrix) -> np.ndarray:
    """``|A_jj|^(-1/2)``, from the row norm where the diagonal is zero."""
    diagonal = np.abs(matrix.diagonal())
    rows = 1.0 / _row_scale(matrix)
    diagonal = np.where(diagonal > 1e-12 * rows, diagonal, rows)
    return 1.0 / np.sqrt(diagonal)


def _row_scale(matrix: sp.csr_matrix) -> np.ndarray:
    """Inverse Euclidean norm of each row (1 for an empty row)."""
    m = sp.csr_matrix(matrix)
    norms = np.sqrt(np.asarray(abs(m).power(2).sum(axis=1)).ravel())
    norms[norms == 0.0] = 1.0
    return 1.0 / norms


#: Version of the checkpointed state of :func:`reduced_sweep` (part of its fingerprint).
_STATE_FORMAT = "reduced-sweep-state-1"


def reduced_sweep_fingerprint(operator: AffineOperator, rhs: np.ndarray,
                              frequencies_hz: ArrayLike, **options: Any) -> str:
    """Fingerprint of a :func:`reduced_sweep` for its checkpoint.

    Parameters
    ----------
    operator, rhs, frequencies_hz :
        As for :func:`reduced_sweep`.
    **options
        Its keyword arguments that change the result (``tol``, ``n_moments``,
        ``max_points``, ``backend``, ``sketch_size``, ``seed``, ``first_hz``,
        ``output_rows``, ``factorizer``); those not given count with their defaults.

    Returns
    -------
    str
        64 hexadecimal digits (:func:`vibroacoustic.checkpoint.fingerprint`).
    """
    unknown = sorted(set(options) - set(_FINGERPRINT_DEFAULTS))
    if unknown:
        raise ValueError(f"option(s) {unknown} are not allowed: must be among "
                         f"{sorted(_FINGERPRINT_DEFAULTS)}")
    values = {**_FINGERPRINT_DEFAULTS, **options}
    rows = values["output_rows"]
    values["output_rows"] = None if rows is None else np.unique(np.asarray(rows, np.int64))
    freqs = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    values["tol"] = float(values["tol"])
    return fingerprint(_STATE_FORMAT, operator=operator,
                       rhs=np.asarray(rhs, dtype=complex).ravel(), frequencies_hz=freqs,
                       **values)


_FINGERPRINT_DEFAULTS: dict[str, Any] = {
    "tol": 1e-3, "n_moments": 20, "max_points": 16, "backend": "auto", "sketch_size": 400,
    "seed": 0, "first_hz": None, "output_rows": None, "factorizer": None,
}


def _open_checkpoint(checkpoint: Any, fp: str, info: dict[str, Any]) -> CheckpointStore | None:
    if checkpoint is None:
        return None
    if isinstance(checkpoint, CheckpointStore):
        if checkpoint.fingerprint != fp:
            raise ValueError(f"checkpoint has fingerprint {checkpoint.fingerprint!r}, this "
                             f"sweep {fp!r}: open the store with reduced_sweep_fingerprint() "
                             "of the same inputs, or pass a folder")
        return checkpoint
    if isinstance(checkpoint, (str, os.PathLike)):
        return CheckpointStore(checkpoint, fp, info=info)
    raise ValueError(f"checkpoint of type {type(checkpoint).__name__} is not allowed: must "
                     "be a folder (str or path), a CheckpointStore or None")


def reduced_sweep(operator: AffineOperator, rhs: np.ndarray,
                  frequencies_hz: ArrayLike, *, tol: float = 1e-3,
                  n_moments: int = 20, max_points: int = 16, backend: str = "auto",
                  sketch_size: int = 400, seed: int = 0, first_hz: float | None = None,
                  output_rows: Sequence[int] | None = None,
                  factorizer: Callable[[sp.csr_matrix], Any] | None = None,
                  progress: Callable[[str], None] | None = None,
                  checkpoint: str | os.PathLike[str] | CheckpointStore | None = None
                  ) -> ReducedSweepResult:
    """Solve ``operator(2 pi f) x = rhs`` at every frequency by a greedy reduced basis.

    Parameters
    ----------
    operator : AffineOperator
        ``A(omega)``, square ``n x n``; its coefficient functions must accept complex
        ``omega`` (they are expanded in Taylor series, :mod:`.taylor`).
    rhs : array_like, shape (n,)
        Right-hand side ``b`` (independent of frequency).
    frequencies_hz : sequence of float
        Output frequencies, Hz (> 0); they are also the greedy's training set.
    tol : float, optional
        Target of the largest sketched relative residual (> 0). The default 1e-3 gave
        output errors below 0.01 dB on the verification problems (tests/test_reduced_sweep.py).
    n_moments : int, optional
        Moments matched per expansion point (>= 1).
    max_points : int, optional
        Largest number of expansion points (factorisations); the result says whether
        ``tol`` was met.
    backend : str, optional
        Solver back-end for :func:`vibroacoustic.solve.factorize`.
    sketch_size : int, optional
        Rows of the random sketch of the residual.
    seed : int, optional
        Seed of the sketch (the result is reproducible for a given seed).
    first_hz : float, optional
        First expansion point, Hz (default the middle of the band).
    output_rows : array_like of int, optional
        Unknowns the outputs are computed from (e.g. the DOFs of a response surface).
        The indicator is then weighted by ``||z|| / ||z[output_rows]||`` (``z`` the
        scaled solution), so that a response much smaller than the rest of the solution
        (a well-isolated wing) is controlled to the same relative accuracy.
    factorizer : callable, optional
        ``factorizer(matrix)`` returns an object with ``solve(b)``, ``factor_time_s`` and
        ``metadata`` for the (scaled) matrix at an expansion point: e.g. an
        :class:`~vibroacoustic.solve.iterative.IterativeSolver` for systems too large to
        factorise. Default :func:`vibroacoustic.solve.factorize` with ``backend``.
    progress : callable, optional
        Called with a one-line message after each expansion point.
    checkpoint : path-like or CheckpointStore, optional
        Folder (or store opened with :func:`reduced_sweep_fingerprint`) for the greedy's
        state after each expansion point; an existing state of the same inputs is resumed
        (see the module docstring). A folder of a sweep with other inputs raises
        :class:`~vibroacoustic.checkpoint.CheckpointMismatchError`. The state holds the
        basis: ``16 n k`` bytes (``k`` the basis size).

    Returns
    -------
    ReducedSweepResult
        ``metadata["resumed_from_point"]`` is the number of expansion points read from the
        checkpoint (0 for a fresh sweep); ``wall_time_s`` and
        ``factorization_equivalents`` include the time of the earlier runs.
    """
    start = time.perf_counter()
    freqs = check.positive_array("frequencies_hz",
                                 np.atleast_1d(np.asarray(frequencies_hz, dtype=float)))
    if freqs.ndim != 1 or freqs.size == 0:
        raise ValueError(f"frequencies_hz={frequencies_hz!r} is not allowed: give a non-empty "
                         "1-D list of frequencies > 0 Hz")
    tol = check.positive("tol", tol)
    if not isinstance(max_points, (int, np.integer)) or max_points < 1:
        raise ValueError(f"max_points={max_points!r} is not allowed: must be an integer >= 1")
    b = np.asarray(rhs, dtype=complex).ravel()
    n = operator.shape[0]
    if operator.shape != (n, n) or b.size != n:
        raise ValueError(f"rhs has {b.size} entries but the operator is {operator.shape}: "
                         "they must match a square system")
    rows = None
    if output_rows is not None:
        rows = np.unique(np.asarray(output_rows, dtype=np.int64))
        if rows.size == 0 or rows[0] < 0 or rows[-1] >= n:
            raise ValueError(f"output_rows must be a non-empty set of indices in [0, {n}), "
                             f"got {rows.size} indices spanning {rows[:1]}..{rows[-1:]}")
    store = None
    if checkpoint is not None:
        fp = reduced_sweep_fingerprint(
            operator, b, freqs, tol=tol, n_moments=n_moments, max_points=int(max_points),
            backend=backend, sketch_size=sketch_size, seed=seed, first_hz=first_hz,
            output_rows=rows, factorizer=factorizer)
        store = _open_checkpoint(checkpoint, fp, {"n": n, "n_frequencies": int(freqs.size),
                                                  "what": "reduced_sweep state"})
    omegas = 2.0 * np.pi * freqs
    lo, hi = float(omegas.min()), float(omegas.max())
    centre = 0.5 * (lo + hi)
    radius = max(0.5 * (hi - lo), 0.05 * hi)
    # Unknowns of different kinds (displacement in m, pressure in Pa) differ by many
    # orders of magnitude: orthonormalise and project the symmetrically scaled system
    # (D A D) z = D b, x = D z, with D = |diag A(centre)|^(-1/2).
    unknown_scale = _unknown_scale(operator(centre))
    operator = operator.scaled(unknown_scale, unknown_scale)
    b = unknown_scale * b
    row_scale = _row_scale(operator(centre))
    projection = _Projection(operator, b, row_scale,
                             sparse_sign_embedding(n, min(sketch_size, n), seed=seed))
    first = centre if first_hz is None else 2.0 * np.pi * check.positive("first_hz", first_hz)
    # The greedy's bookkeeping: everything a resumed run needs besides the projection.
    log: dict[str, Any] = {"points": [], "history": [], "factor_times": [],
                           "moment_times": [], "solves": 0, "added": 0, "solver_meta": {},
                           "elapsed_s": 0.0}
    resumed = 0
    if store is not None and store.done("state"):
        state = store.load("state")
        projection.restore(state)
        log = {k: state[k] for k in log}
        resumed = len(log["points"])
        logger.info("reduced sweep: resuming after %d expansion point(s) from %s", resumed,
                    store.folder)
    earlier_s = float(log["elapsed_s"])
    points, history = log["points"], log["history"]
    # f_q(omega) at every output frequency, for the reduced solves of every iteration.
    theta = np.array([operator.coefficient_values(float(w)) for w in omegas])
    omega_p = first
    floor = False
    coords = np.zeros((0, omegas.size), dtype=complex)
    indicator = np.full(omegas.size, np.inf)
    fresh = resumed == 0
    while True:
        if fresh:
            matrix = operator(omega_p)
            lu = factorize(matrix, backend=backend) if factorizer is None else factorizer(matrix)
            log["factor_times"].append(lu.factor_time_s)
            moments = moment_basis(operator, b, omega_p, lu, n_moments, radius)
            log["solver_meta"] = {k: lu.metadata.get(k) for k in ("backend", "options",
                                                                   "versions")}
            del lu
            log["solves"] += moments.solves
            log["moment_times"].append(moments.time_s)
            log["added"] = projection.extend(moments.vectors)
            points.append(omega_p)
        coords, indicator = projection.solve(theta)
        if rows is not None:
            # ||z|| = ||y|| (orthonormal basis); the output part is a few rows of V y.
            part = np.linalg.norm(projection.basis[rows] @ coords, axis=0)
            indicator = indicator * np.linalg.norm(coords, axis=0) / np.maximum(
                part, np.finfo(float).tiny)
        worst = int(np.argmax(indicator))
        if fresh:
            history.append(float(indicator[worst]))
            if store is not None:
                log["elapsed_s"] = earlier_s + time.perf_counter() - start
                store.save("state", {**projection.state(), **log})
        message = (f"expansion point {len(points)} at {points[-1] / (2 * np.pi):.6g} Hz"
                   f"{'' if fresh else ' (from the checkpoint)'}: +{log['added']} vectors "
                   f"(basis {projection.size}), max indicator {indicator[worst]:.3g} at "
                   f"{freqs[worst]:.6g} Hz")
        fresh = True
        logger.info(message)
        if progress is not None:
            progress(message)
        if indicator[worst] <= tol or len(points) >= max_points:
            break
        omega_p = float(omegas[worst])
        if log["added"] == 0 or np.any(np.isclose(omega_p, points, rtol=1e-9, atol=0.0)):
            # The worst frequency is already an expansion point (its residual is the
            # rounding floor of the solve there) or the space stopped growing: more
            # points cannot lower the indicator.
            floor = True
            break
    wall = earlier_s + time.perf_counter() - start
    factor_times = log["factor_times"]
    converged = bool(indicator.max() <= tol)
    metadata = {
        "method": "multi-point moment matching (compact infinite Arnoldi), Galerkin "
                  "projection, greedy on the sketched relative residual",
        "tol": tol, "output_weighted": rows is not None, "n_moments": n_moments,
        "max_points": max_points,
        "sketch_size": int(projection.scaled_sketch.shape[0]), "seed": seed,
        "n": n, "basis_size": projection.size, "n_frequencies": int(freqs.size),
        "expansion_hz": [p / (2 * np.pi) for p in points],
        "factorizations": len(points), "solves": int(log["solves"]),
        "factor_time_s": [round(t, 4) for t in factor_times],
        "moment_time_s": [round(t, 4) for t in log["moment_times"]],
        "wall_time_s": round(wall, 3),
        "factorization_equivalents": round(wall / max(np.mean(factor_times), 1e-12), 2),
        "solver": dict(log["solver_meta"]),
        "converged": converged, "max_indicator": float(indicator.max()),
        "stopped_at_rounding_floor": floor,
        "resumed_from_point": resumed,
        "checkpoint": None if store is None else str(store.folder),
    }
    if not converged:
        logger.warning("reduced sweep stopped at max indicator %.3g > tol %.3g after %d "
                       "expansion points", indicator.max(), tol, len(points))
    return ReducedSweepResult(freqs, unknown_scale[:, None] * projection.basis, coords,
                              indicator,
                              [p / (2 * np.pi) for p in points], list(history), converged,
                              metadata)


def check_against_direct(result: ReducedSweepResult, operator: AffineOperator,
                         rhs: np.ndarray, indices: Sequence[int],
                         output: Callable[[np.ndarray], np.ndarray], *,
                         backend: str = "auto") -> dict[str, Any]:
    """Compare an output of the reduced sweep with direct solves at chosen frequencies.

    Parameters
    ----------
    result : ReducedSweepResult
    operator, rhs :
        The system the sweep solved.
    indices : sequence of int
        Frequencies (indices into ``result.freq_hz``) to check.
    output : callable
        ``output(x) -> array`` of positive amplitudes (e.g. an acceleration magnitude).

    Returns
    -------
    dict
        ``freq_hz``, ``db_error`` (``20 lg(reduced / direct)`` per frequency and output
        entry), ``max_abs_db``, ``relative_error`` (of the full solution), ``time_s``.
    """
    start = time.perf_counter()
    b = np.asarray(rhs, dtype=complex).ravel()
    db, rel = [], []
    for i in indices:
        omega = 2.0 * np.pi * float(result.freq_hz[i])
        exact = factorize(operator(omega), backend=backend).solve(b)
        approx = result.solution(int(i))
        rel.append(float(np.linalg.norm(approx - exact) / np.linalg.norm(exact)))
        db.append(20.0 * np.log10(np.abs(output(approx)) / np.abs(output(exact))))
    db_arr = np.asarray(db, dtype=float)
    return {"freq_hz": [float(result.freq_hz[i]) for i in indices],
            "db_error": db_arr.tolist(), "max_abs_db": float(np.abs(db_arr).max()),
            "relative_error": rel, "time_s": round(time.perf_counter() - start, 3)}
