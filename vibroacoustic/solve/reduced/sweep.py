r"""Reduced-order frequency sweep: multi-point moment matching with a greedy error control.

For ``A(omega) x = b`` with ``A(omega) = sum_q f_q(omega) A_q``
(:class:`~vibroacoustic.system.affine.AffineOperator`) on many output frequencies:

1. factorise ``A(omega_p)`` at an expansion point and add the first ``n_moments``
   moments of ``x`` there (:func:`.krylov.moment_basis`) to an orthonormal basis ``V``;
2. project every term once, ``A_q^r = V^H A_q V`` and ``b^r = V^H b`` (Galerkin), and
   solve the ``m x m`` system ``sum_q f_q(omega) A_q^r y = b^r`` at every output frequency;
3. evaluate the error indicator, the sketched relative residual
   ``Delta(omega) = ||S D (b - A(omega) V y)|| / ||S D b||`` (:mod:`.sketch`; ``D`` scales
   each row by the inverse of its norm at the band's centre, so structural and pressure
   equations count alike), at every output frequency;
4. if ``max Delta > tol``, take the frequency where it is largest as the next expansion
   point and go to 1.

Several right-hand sides ``B = [b_1, ..., b_k]`` (load cases, e.g. forces along x, y, z)
share everything but the small solves: each expansion point factorises once and adds the
block moments of all columns (one solve with ``k`` columns per moment) to one common
basis; step 2 solves ``m x m`` systems with ``k`` right-hand sides; ``Delta_j`` is the
indicator of column ``j`` (each with its own output weighting) and the greedy takes the
worst over columns, ``max_j Delta_j(omega)``. The basis grows about ``k``-fold
(``16 n m`` bytes, ``m <= max_points n_moments k``), fewer where the columns' responses
share directions (a column that is a combination of the others adds none).

The cost is one factorisation and ``n_moments`` solves per expansion point, plus small
dense work per output frequency, so it hardly grows with the number of frequencies. The
indicator is not a bound: :func:`vibroacoustic.solve.verify.check_against_direct` compares
outputs with direct solves.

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
import scipy.sparse as sp

from ... import _validate as check
from ...checkpoint import CheckpointStore, fingerprint
from ...system.affine import AffineOperator
from ..direct import factorize
from .krylov import moment_basis
from .projection import Projection, row_scaling, unknown_scaling
from .sketch import sparse_sign_embedding

__all__ = ["ReducedSweepResult", "reduced_sweep", "reduced_sweep_bytes",
           "reduced_sweep_fingerprint"]

logger = logging.getLogger(__name__)


@dataclass
class ReducedSweepResult:
    """What :func:`reduced_sweep` returns.

    Attributes
    ----------
    freq_hz : ndarray, shape (n_f,)
    basis : ndarray, shape (n, m)
        Reduced basis ``V`` (orthonormal in the scaled unknowns ``z = D^-1 x``); ``m``
        the basis size, ``16 n m`` bytes.
    coordinates : ndarray, shape (m, n_f) for a right-hand side (n,), (m, k, n_f) for (n, k)
        ``y(omega)``: the reduced solution is ``x = V y`` (``x[:, j] = V y[:, j]`` for
        right-hand side ``j``).
    indicator : ndarray, shape (n_f,)
        Sketched relative residual at each frequency; with ``k`` right-hand sides the
        worst over them (what the greedy and ``tol`` use).
    expansion_hz : list of float
        Expansion points in the order the greedy chose them.
    history : list of float
        ``max Delta`` after each expansion point.
    converged : bool
        ``max Delta <= tol``.
    metadata : dict
        Tolerance, counts (factorisations, solves, basis size), timings;
        ``n_rhs`` (``k``, 1 for a right-hand side (n,)) and ``max_indicator_per_rhs``
        (``k`` floats).
    column_indicator : ndarray, shape (k, n_f), or None
        The indicator of each right-hand side (``None`` for a right-hand side (n,)).
    """

    freq_hz: np.ndarray
    basis: np.ndarray
    coordinates: np.ndarray
    indicator: np.ndarray
    expansion_hz: list[float]
    history: list[float]
    converged: bool
    metadata: dict[str, Any] = field(default_factory=dict)
    column_indicator: np.ndarray | None = None

    def solution(self, index: int) -> np.ndarray:
        """Full solution ``x = V y`` at ``freq_hz[index]``: shape (n,), or (n, k)."""
        return self.basis @ self.coordinates[..., index]

    def restrict(self, rows: np.ndarray) -> np.ndarray:
        """``x[rows]`` at every frequency, shape ``(len(rows), n_f)``, or
        ``(len(rows), k, n_f)`` (no full solutions)."""
        return _basis_times(self.basis[np.asarray(rows)], self.coordinates)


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
    b = np.asarray(rhs, dtype=complex)
    if b.ndim == 2:  # k right-hand sides: the shape counts (a 1-D one hashes as before)
        values["rhs_shape"] = b.shape
    return fingerprint(_STATE_FORMAT, operator=operator, rhs=b.ravel(), frequencies_hz=freqs,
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
    rhs : array_like, shape (n,) or (n, k)
        Right-hand side ``b`` (independent of frequency), or ``k`` of them (load cases
        sharing each factorisation; no column may be zero). One column given as (n, 1)
        gives the same numbers as (n,) to the last bit, in the (n, k) layout.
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
        scaled solution; per right-hand side), so that a response much smaller than the
        rest of the solution (a well-isolated wing) is controlled to the same relative
        accuracy.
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
        basis: ``16 n m`` bytes (``m`` the basis size).

    Returns
    -------
    ReducedSweepResult
        ``metadata["resumed_from_point"]`` is the number of expansion points read from the
        checkpoint (0 for a fresh sweep); ``wall_time_s`` and
        ``factorization_equivalents`` include the time of the earlier runs.

    Notes
    -----
    Memory besides the factorisation (:func:`reduced_sweep_bytes`): the basis ``16 n m``
    bytes with ``m <= max_points n_moments k`` for ``k`` right-hand sides (about ``k``
    times the basis of one), twice while a point's block is appended, plus that point's
    moments (``16 n n_moments k``), the sketched terms ``16 Q s m`` and the coordinates
    ``16 m k n_f``.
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
    n = operator.shape[0]
    b = _check_rhs(rhs, operator.shape)
    rows = _check_output_rows(output_rows, n)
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
    unknown_scale, operator, b = scaled_system(operator, b, centre)
    row_scale = row_scaling(operator(centre))
    projection = Projection(operator, b, row_scale,
                             sparse_sign_embedding(n, min(sketch_size, n), seed=seed))
    first = centre if first_hz is None else 2.0 * np.pi * check.positive("first_hz", first_hz)
    # The greedy's bookkeeping: everything a resumed run needs besides the projection.
    log: dict[str, Any] = {"points": [], "history": [], "factor_times": [],
                           "moment_times": [], "solves": 0, "added": 0, "solver_meta": {},
                           "elapsed_s": 0.0}
    resumed = 0
    state = None if store is None else store.get("state")
    if store is not None and state is not None:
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
    coords = np.zeros((0,) + b.shape[1:] + (omegas.size,), dtype=complex)
    per_rhs = np.full((1 if b.ndim == 1 else b.shape[1], omegas.size), np.inf)
    indicator = per_rhs[0]
    fresh = resumed == 0
    while True:
        if fresh:
            matrix = operator(omega_p)
            lu = factorize(matrix, backend=backend) if factorizer is None else factorizer(matrix)
            log["factor_times"].append(lu.factor_time_s)
            moments = moment_basis(operator, b, omega_p, lu, n_moments, radius)
            log["solver_meta"] = {k: lu.metadata.get(k) for k in ("backend", "options",
                                                                   "versions", "out_of_core")}
            del lu
            log["solves"] += moments.solves
            log["moment_times"].append(moments.time_s)
            log["added"] = projection.extend(moments.vectors)
            points.append(omega_p)
        coords, indicator = projection.solve(theta)
        if rows is not None:
            # ||z|| = ||y|| (orthonormal basis); the output part is a few rows of V y.
            indicator = _output_weighted(indicator, coords, projection.basis[rows])
        per_rhs = indicator.reshape(-1, omegas.size)
        indicator = per_rhs.max(axis=0) if b.ndim == 2 else indicator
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
        # With a progress callback the caller reports the point (with its own label).
        logger.log(logging.DEBUG if progress is not None else logging.INFO, message)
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
        "n_rhs": int(per_rhs.shape[0]),
        "max_indicator_per_rhs": [float(v) for v in per_rhs.max(axis=1)],
        "basis_bytes": int(projection.basis.nbytes),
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
                              metadata, per_rhs if b.ndim == 2 else None)


def scaled_system(operator: AffineOperator, rhs: np.ndarray, omega: float
                  ) -> tuple[np.ndarray, AffineOperator, np.ndarray]:
    """``D``, ``D A D`` and ``D b`` with ``D = |diag A(omega)|^(-1/2)``: unknowns of different
    kinds (displacement in m, pressure in Pa) differ by many orders of magnitude, so the
    sweeps orthonormalise and project the symmetrically scaled system ``(D A D) z = D b``,
    ``x = D z``."""
    scale = unknown_scaling(operator(omega))
    b = scale * rhs if rhs.ndim == 1 else scale[:, None] * rhs
    return scale, operator.scaled(scale, scale), b


def _check_output_rows(output_rows: Sequence[int] | None, n: int) -> np.ndarray | None:
    """``output_rows`` as sorted unique indices in ``[0, n)`` (``None`` stays ``None``)."""
    if output_rows is None:
        return None
    rows = np.unique(np.asarray(output_rows, dtype=np.int64))
    if rows.size == 0 or rows[0] < 0 or rows[-1] >= n:
        raise ValueError(f"output_rows must be a non-empty set of indices in [0, {n}), "
                         f"got {rows.size} indices spanning {rows[:1]}..{rows[-1:]}")
    return rows


def _check_rhs(rhs: ArrayLike, shape: tuple[int, ...]) -> np.ndarray:
    """``rhs`` as a complex array (n,) or (n, k) of a square operator of ``shape``, with
    finite entries and no zero column."""
    n = shape[0]
    b = np.asarray(rhs)
    if b.dtype.kind not in "biufc":
        raise ValueError(f"rhs of dtype {b.dtype} is not allowed: must be numeric")
    b = b.astype(complex)
    if shape != (n, n) or b.ndim not in (1, 2) or b.shape[0] != n or b.size == 0:
        raise ValueError(f"rhs.shape={b.shape} is not allowed with an operator of shape "
                         f"{shape}: must be ({n},) or ({n}, k), k >= 1, of a square system")
    if not np.all(np.isfinite(b)):
        raise ValueError("rhs has NaN or infinite entries: not allowed")
    zero = np.flatnonzero(~np.any(b.reshape(n, -1), axis=0))
    if zero.size:
        raise ValueError(f"rhs column(s) {zero.tolist()} are zero: not allowed (the solution "
                         "would be zero at every frequency and its relative residual undefined)")
    return b


def _output_weighted(indicator: np.ndarray, coords: np.ndarray, rows: np.ndarray
                     ) -> np.ndarray:
    """``indicator * ||y|| / ||V[rows] y||`` per right-hand side (``rows`` the basis's
    output rows ``V[rows]``; ``coords`` (m, n_f) or (m, k, n_f), ``indicator`` (n_f,) or
    (k, n_f))."""
    part = np.linalg.norm(_basis_times(rows, coords), axis=0)           # (n_f,) or (k, n_f)
    return indicator * np.linalg.norm(coords, axis=0) / np.maximum(part, np.finfo(float).tiny)


def _basis_times(basis: np.ndarray, coords: np.ndarray) -> np.ndarray:
    """``V y`` for coordinates (m, n_f) or (m, k, n_f): (n, n_f) or (n, k, n_f)."""
    return basis @ coords if coords.ndim == 2 else np.tensordot(basis, coords, axes=1)


def reduced_sweep_bytes(n: int, n_rhs: int = 1, *, n_moments: int = 20, max_points: int = 16,
                        n_terms: int = 4, sketch_size: int = 400,
                        n_frequencies: int = 0) -> int:
    r"""Upper estimate of the bytes :func:`reduced_sweep` holds besides the factorisation.

    The largest basis has ``m = max_points n_moments n_rhs`` columns (fewer when the
    greedy converges earlier or directions deflate); while a point's moments are added
    the sweep holds the old basis, the new one and the moments with their QR:

    .. math:: 16 \, (2 n m + 3 n \, n_m k + Q s m + m k n_f + Q m^2)

    with ``n_m`` = ``n_moments``, ``k`` = ``n_rhs``, ``Q`` = ``n_terms``, ``s`` =
    ``sketch_size``, ``n_f`` = ``n_frequencies``.

    Parameters
    ----------
    n : int
        Unknowns.
    n_rhs : int, optional
        Right-hand sides ``k``.
    n_moments, max_points, sketch_size :
        As for :func:`reduced_sweep`.
    n_terms : int, optional
        Affine terms ``Q`` of the operator.
    n_frequencies : int, optional
        Output frequencies.

    Returns
    -------
    int
        Bytes.
    """
    for name, value in (("n", n), ("n_rhs", n_rhs), ("n_moments", n_moments),
                        ("max_points", max_points), ("n_terms", n_terms),
                        ("sketch_size", sketch_size)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ValueError(f"{name}={value!r} is not allowed: must be an integer >= 1")
    if isinstance(n_frequencies, bool) or not isinstance(n_frequencies, (int, np.integer)) \
            or n_frequencies < 0:
        raise ValueError(f"n_frequencies={n_frequencies!r} is not allowed: must be an "
                         "integer >= 0")
    block = min(n, n_moments * n_rhs)
    m = min(n, max_points * block)
    return int(16 * (2 * n * m + 3 * n * block + n_terms * sketch_size * m
                     + m * n_rhs * n_frequencies + n_terms * m * m))
