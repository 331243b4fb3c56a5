r"""One reduced model for many designs: a greedy over (design, frequency) samples.

A design changes only the scales of some affine terms (a rubber ring's modulus factor ``s``
multiplies its stiffness term and divides its pressure term:
:class:`~vibroacoustic.system.design.DesignOperator`), so every design ``d`` has the operator

.. math:: A(\omega; d) = \sum_q s_{dq} f_q(\omega) A_q

with the *same* matrices ``A_q``. One Galerkin projection ``V^H A_q V`` then serves every
design, and a design's reduced system at a frequency is the weighted sum of the projected
terms with the weights ``s_dq f_q(omega)``: no assembly and no projection per design.

The basis is grown as by :func:`~vibroacoustic.solve.reduced.reduced_sweep`, with the
training set extended to the designs:

1. factorise ``A(omega_p; d_p)`` at an expansion sample and add the moments of ``x(omega;
   d_p)`` there (:func:`.krylov.moment_basis`) to the basis;
2. evaluate the sketched relative residual at every training sample: the training designs
   (a few spread over the designs' term scales) at the training frequencies
   (:func:`training_frequencies`);
3. if its largest value exceeds ``tol``, take that (design, frequency) as the next
   expansion sample and go to 1; once it is met, check the other designs at the training
   frequencies, and if one misses ``tol`` it joins the training designs and its worst
   sample is the next expansion sample.

The first sample is the middle design at the band's centre. The moments follow frequency;
with ``term_exponents`` (each term's scale a product of powers of the design parameters,
``s_dq = prod_j p_dj^(e_jq)``: a ring's stiffness term has exponent 1 in its modulus factor,
its pressure term -1) each expansion sample also adds the parameter sensitivities of its
moment vectors, ``A^-1 (d A / d log p_j) v = A^-1 (sum_q e_jq s_dq f_q(omega_p) A_q) v``:
one more solve per moment vector and parameter with the same factorisation, so that the
basis holds the first-order change of the response with each ring's modulus. Other designs
are reached too because each expansion sample is a design of its own (the greedy's count of
factorisations measures how well one sample serves its neighbours). With ``separate_rhs``
each right-hand side (drive) has a basis of its own (:class:`~.split.SplitProjection`),
grown at the same expansion samples. The result holds the projection, and
:meth:`DesignSweepResult.solve` gives one design's reduced coordinates and indicator at
every output frequency on demand (``16 m k n_f`` bytes a design), so that the caller turns
each design into its outputs and keeps no more.

The indicator is controlled on the training samples; :meth:`DesignSweepResult.solve`
returns it at every output frequency, and callers report its largest value over all of
them (:func:`vibroacoustic.solve.verify.check_against_direct` compares with direct solves).
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ... import _validate as check
from ...checkpoint import CheckpointStore, fingerprint
from ...system.affine import AffineOperator
from ..direct import factorize
from .krylov import _solve_block, moment_basis
from .products import sparse_times
from .projection import Projection, row_scaling
from .split import SplitProjection
from .sketch import sparse_sign_embedding
from .sweep import _check_output_rows, _check_rhs, _open_checkpoint, scaled_system

__all__ = ["DesignSweepResult", "design_sweep", "design_sweep_fingerprint",
           "training_frequencies"]

logger = logging.getLogger(__name__)

#: Version of the checkpointed state of :func:`design_sweep` (part of its fingerprint).
_STATE_FORMAT = "design-sweep-state-2"


def training_frequencies(count: int, n_frequencies: int) -> np.ndarray:
    """Indices of ``count`` output frequencies spread evenly over ``n_frequencies`` (all of
    them if ``count >= n_frequencies``), the first and the last included."""
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 2:
        raise ValueError(f"training_count={count!r} is not allowed: must be an integer >= 2")
    if count >= n_frequencies:
        return np.arange(n_frequencies)
    return np.unique(np.round(np.linspace(0, n_frequencies - 1, count)).astype(np.int64))


@dataclass
class DesignSweepResult:
    """What :func:`design_sweep` returns: the projection shared by every design.

    Attributes
    ----------
    freq_hz : ndarray, shape (n_f,)
    term_scales : ndarray, shape (n_d, Q)
        The designs' term scales, as given.
    expansion : list of (int, float)
        The expansion samples ``(design, Hz)`` in the order the greedy chose them.
    history : list of float
        Largest training indicator after each expansion sample.
    converged : bool
        Largest training indicator ``<= tol``.
    metadata : dict
        Tolerance, counts (factorisations, solves, basis size, training samples), timings.
    """

    freq_hz: np.ndarray
    term_scales: np.ndarray
    expansion: list[tuple[int, float]]
    history: list[float]
    converged: bool
    metadata: dict[str, Any] = field(default_factory=dict)
    _projection: SplitProjection | None = field(default=None, repr=False)
    _theta: np.ndarray | None = field(default=None, repr=False)
    _unknown_scale: np.ndarray | None = field(default=None, repr=False)
    _output_rows: np.ndarray | None = field(default=None, repr=False)
    _coefficients: tuple[Any, ...] = field(default=(), repr=False)

    @property
    def n_designs(self) -> int:
        return int(self.term_scales.shape[0])

    @property
    def basis(self) -> np.ndarray:
        """``V`` in the unknowns of the system, shape (n, m): ``x = V y``."""
        assert self._projection is not None and self._unknown_scale is not None
        return self._unknown_scale[:, None] * self._projection.basis

    def solve(self, design: int, frequencies: ArrayLike | None = None, *,
              nested_tol: float | None = None, nested_moments: int = 20
              ) -> tuple[np.ndarray, np.ndarray]:
        """Reduced coordinates and indicator of one design.

        Parameters
        ----------
        design : int
            Row of ``term_scales``.
        frequencies : array_like of int, optional
            Indices into ``freq_hz`` (default all).
        nested_tol : float, optional
            Given, the design's projected system (``m`` unknowns) is itself swept by
            :func:`~vibroacoustic.solve.reduced.reduced_sweep` to this tolerance of its own
            residual, so that each frequency costs a solve of that sweep's smaller basis
            instead of an ``m x m`` one (``m^3``): the cost that dominates many designs.
            The indicator returned is still the full system's.
        nested_moments : int, optional
            Moments per expansion point of that nested sweep.

        Returns
        -------
        coordinates : ndarray, shape (m, n_f) or (m, k, n_f)
            ``x = V y`` (:attr:`basis`).
        indicator : ndarray, shape (n_f,)
            Sketched relative residual (output-weighted if the sweep had ``output_rows``),
            the worst over the right-hand sides.
        """
        if isinstance(design, bool) or not isinstance(design, (int, np.integer)) \
                or not 0 <= design < self.n_designs:
            raise ValueError(f"design={design!r} is not allowed: must be an integer in "
                             f"[0, {self.n_designs})")
        assert self._projection is not None and self._theta is not None
        index = (np.arange(self.freq_hz.size) if frequencies is None
                 else np.asarray(frequencies, dtype=np.int64))
        theta = self._theta[index] * self.term_scales[design]
        projection = self._projection
        if nested_tol is None:
            return projection.solve(theta, self._output_rows)
        coords = _nested_at(projection, self._coefficients, self.freq_hz[index],
                            check.positive("nested_tol", nested_tol),
                            nested_moments)(self.term_scales[design])
        return coords, projection.indicator(theta, coords, self._output_rows)

    def solve_nested(self, design: int, tol: float, *, nested_tol: float,
                     nested_moments: int = 20) -> tuple[np.ndarray, np.ndarray, int]:
        """One design at every frequency by :meth:`solve` with ``nested_tol``, and on the
        whole basis at the frequencies where that indicator exceeds ``tol`` (the nested
        sweep's own residual does not see how small the output rows' response is).

        Returns
        -------
        coordinates, indicator :
            As :meth:`solve`.
        replaced : int
            Frequencies solved on the whole basis.
        """
        coords, indicator = self.solve(design, nested_tol=nested_tol,
                                       nested_moments=nested_moments)
        assert self._projection is not None and self._theta is not None
        replaced = _solve_where_missed(self._projection, self._theta * self.term_scales[design],
                                       coords, indicator, self._output_rows, tol)
        return coords, indicator, replaced


def _solve_where_missed(projection: SplitProjection, theta: np.ndarray, coords: np.ndarray,
                        indicator: np.ndarray, rows: np.ndarray | None, tol: float) -> int:
    """Where ``indicator`` exceeds ``tol``, the whole basis's solve in place of ``coords``
    and ``indicator`` (at the rows of ``theta``); how many frequencies that was."""
    missed = np.flatnonzero(indicator > tol)
    if missed.size:
        coords[..., missed], indicator[missed] = projection.solve(theta[missed], rows)
    return int(missed.size)


def _nested_at(projection: SplitProjection, coefficients: Sequence[Any], freqs: np.ndarray,
               tol: float, n_moments: int) -> Callable[[np.ndarray], np.ndarray]:
    """A design's term scales to its coordinates at ``freqs``, from a reduced sweep of its
    projected system (each part's) to ``tol``."""
    def coordinates(scales: np.ndarray) -> np.ndarray:
        return projection.combine([
            _nested_coordinates(part, coefficients, scales, freqs, tol, n_moments)
            for part in projection.parts])
    return coordinates


def _nested_coordinates(projection: Projection, coefficients: Sequence[Any],
                        scales: np.ndarray, freqs: np.ndarray, tol: float,
                        n_moments: int) -> np.ndarray:
    """The coordinates of one design from a reduced sweep of its projected system."""
    from .sweep import reduced_sweep

    k = projection.size
    terms = [(c, sp.csr_matrix(projection.reduced[q] * scales[q]))
             for q, c in enumerate(coefficients)]
    inner = reduced_sweep(AffineOperator(terms), projection.reduced_rhs, freqs, tol=tol,
                          n_moments=n_moments, sketch_size=min(400, k), backend="superlu")
    if inner.coordinates.ndim == 2:
        return inner.basis @ inner.coordinates
    return np.tensordot(inner.basis, inner.coordinates, axes=1)


def design_sweep_fingerprint(operator: AffineOperator, rhs: np.ndarray,
                             frequencies_hz: ArrayLike, term_scales: ArrayLike,
                             **options: Any) -> str:
    """Fingerprint of a :func:`design_sweep` for its checkpoint: the operator, the
    right-hand side, the frequencies, the designs' term scales and every option that
    changes the result (``tol``, ``n_moments``, ``max_points``, ``backend``,
    ``sketch_size``, ``seed``, ``training_count``, ``training_designs``, ``separate_rhs``,
    ``training_nested_tol``, ``output_rows``, ``term_exponents``, ``factorizer``)."""
    unknown = sorted(set(options) - set(_FINGERPRINT_DEFAULTS))
    if unknown:
        raise ValueError(f"option(s) {unknown} are not allowed: must be among "
                         f"{sorted(_FINGERPRINT_DEFAULTS)}")
    values = {**_FINGERPRINT_DEFAULTS, **options}
    rows = values["output_rows"]
    values["output_rows"] = None if rows is None else np.unique(np.asarray(rows, np.int64))
    values["tol"] = float(values["tol"])
    b = np.asarray(rhs, dtype=complex)
    return fingerprint(_STATE_FORMAT, operator=operator, rhs=b.ravel(), rhs_shape=b.shape,
                       frequencies_hz=np.atleast_1d(np.asarray(frequencies_hz, dtype=float)),
                       term_scales=np.asarray(term_scales, dtype=complex), **values)


_FINGERPRINT_DEFAULTS: dict[str, Any] = {
    "tol": 1e-3, "n_moments": 20, "max_points": 32, "backend": "auto", "sketch_size": 400,
    "seed": 0, "training_count": 200, "output_rows": None, "factorizer": None,
    "term_exponents": None, "training_designs": 8, "separate_rhs": False,
    "training_nested_tol": None,
}


def _spread_designs(scales: np.ndarray, count: int | None) -> list[int]:
    """The middle design, then each design farthest (in ``log`` of the term scales, modulus
    and phase) from those chosen, ``count`` in all (every design for ``None``)."""
    n = scales.shape[0]
    if count is not None and (isinstance(count, bool) or not isinstance(count, (int, np.integer))
                              or count < 1):
        raise ValueError(f"training_designs={count!r} is not allowed: must be an integer >= 1 "
                         "or None")
    if count is None or count >= n:
        return [n // 2] + [d for d in range(n) if d != n // 2]
    logs = np.log(scales)
    points = np.column_stack([logs.real, logs.imag])
    chosen = [n // 2]
    distance = np.linalg.norm(points - points[chosen[0]], axis=1)
    while len(chosen) < count:
        nxt = int(np.argmax(distance))
        chosen.append(nxt)
        distance = np.minimum(distance, np.linalg.norm(points - points[nxt], axis=1))
    return chosen


def _worst(projection: SplitProjection, theta: np.ndarray, train: np.ndarray,
           scales: np.ndarray, designs: Sequence[int], rows: np.ndarray | None,
           nested: Callable[[np.ndarray], np.ndarray] | None = None, tol: float = np.inf
           ) -> tuple[float, tuple[int, int]]:
    """The largest indicator over ``designs`` at the training frequencies, and where.

    With ``nested`` (a design's term scales to its coordinates at the training frequencies,
    from a reduced sweep of its projected system) the indicator is that of those
    coordinates, and the training frequencies where it exceeds ``tol`` are solved on the
    shared basis instead.
    """
    worst_value, worst = -np.inf, (designs[0], int(train[0]))
    for d in designs:
        t = theta[train] * scales[d]
        if nested is None:
            _, indicator = projection.solve(t, rows)
        else:
            coords = nested(scales[d])
            indicator = projection.indicator(t, coords, rows)
            _solve_where_missed(projection, t, coords, indicator, rows, tol)
        i = int(np.argmax(indicator))
        if indicator[i] > worst_value:
            worst_value, worst = float(indicator[i]), (int(d), int(train[i]))
    return worst_value, worst


def _at_a_point(sample: tuple[int, int], omegas: np.ndarray,
                points: Sequence[tuple[float, float]]) -> bool:
    """Whether the (design, frequency index) ``sample`` is an expansion sample already."""
    return any(int(d) == sample[0] and np.isclose(w, omegas[sample[1]], rtol=1e-9, atol=0.0)
               for d, w in points)


def _weighted_product(operator: AffineOperator, weights: np.ndarray, vectors: np.ndarray
                      ) -> np.ndarray:
    """``sum_q w_q A_q V`` over the terms with a nonzero weight."""
    out = np.zeros(vectors.shape, dtype=complex)
    for weight, matrix in zip(weights, operator.matrices):
        if weight != 0:
            out += weight * sparse_times(matrix, vectors)
    return out


def _check_exponents(term_exponents: ArrayLike | None, n_terms: int) -> np.ndarray | None:
    if term_exponents is None:
        return None
    exponents = np.asarray(term_exponents, dtype=float)
    if exponents.ndim != 2 or exponents.shape[0] == 0 or exponents.shape[1] != n_terms \
            or not np.all(np.isfinite(exponents)):
        raise ValueError(f"term_exponents of shape {exponents.shape} is not allowed: must be "
                         f"finite numbers of shape (parameters, {n_terms})")
    return exponents


def _check_scales(term_scales: ArrayLike, n_terms: int) -> np.ndarray:
    try:
        scales = np.asarray(term_scales, dtype=complex)
    except (TypeError, ValueError):
        raise ValueError(f"term_scales={term_scales!r} is not allowed: must be an array of "
                         f"shape (designs, {n_terms}) of numbers") from None
    if scales.ndim != 2 or scales.shape[0] == 0 or scales.shape[1] != n_terms:
        raise ValueError(f"term_scales of shape {scales.shape} is not allowed: must be "
                         f"(designs, {n_terms}), one row per design, one column per term "
                         "of the operator")
    bad = ~np.isfinite(scales) | (scales == 0)
    if bad.any():
        d, q = (int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"term_scales[{d}, {q}]={complex(scales[d, q])!r} is not allowed: every "
                         "scale must be a finite nonzero number")
    return scales


def design_sweep(operator: AffineOperator, rhs: np.ndarray, frequencies_hz: ArrayLike,
                 term_scales: ArrayLike, *, tol: float = 1e-3, n_moments: int = 20,
                 max_points: int = 32, backend: str = "auto", sketch_size: int = 400,
                 seed: int = 0, training_count: int = 200,
                 training_designs: int | None = 8, separate_rhs: bool = False,
                 training_nested_tol: float | None = None,
                 output_rows: Sequence[int] | None = None,
                 term_exponents: ArrayLike | None = None,
                 factorizer: Callable[[sp.csr_matrix], Any] | None = None,
                 progress: Callable[[str], None] | None = None,
                 checkpoint: str | os.PathLike[str] | CheckpointStore | None = None
                 ) -> DesignSweepResult:
    """A reduced basis for ``A(2 pi f; d) x = rhs`` at every frequency and design.

    Parameters
    ----------
    operator : AffineOperator
        ``A(omega)`` of the reference design (every scale 1), square ``n x n``; its
        coefficients must accept complex ``omega``.
    rhs : array_like, shape (n,) or (n, k)
        Right-hand side(s), the same for every design (no zero column).
    frequencies_hz : sequence of float
        Output frequencies, Hz (> 0).
    term_scales : array_like, shape (n_d, Q)
        Row ``d``: the multiplier of each of the operator's ``Q`` terms in design ``d``
        (:meth:`~vibroacoustic.system.design.DesignOperator.term_scales`); finite, nonzero.
    tol : float, optional
        Target of the largest sketched relative residual over the training samples.
    n_moments : int, optional
        Moments matched per expansion sample (>= 1).
    max_points : int, optional
        Largest number of expansion samples (factorisations).
    backend, sketch_size, seed, output_rows, factorizer, progress :
        As for :func:`~vibroacoustic.solve.reduced.reduced_sweep`.
    training_count : int, optional
        Output frequencies per design in the training set (spread evenly,
        :func:`training_frequencies`).
    training_designs : int, optional
        Designs the greedy trains on (default 8; ``None``: all): the first is the
        middle design, each next the farthest from those chosen in the logarithms of the
        term scales. When the indicator meets ``tol`` on them, the other designs are
        checked at the training frequencies, and the worst, if it misses ``tol``, joins
        the training designs and the greedy goes on; the result meets ``tol`` (or its
        floor) on every design at every training frequency.
    separate_rhs : bool, optional
        One basis per column of ``rhs`` (:class:`~.split.SplitProjection`): the
        expansion samples are shared, and each right-hand side's moments (and
        sensitivities) go to its own basis, so that a reduced solve of ``k`` right-hand
        sides costs ``k m_1^3`` instead of ``(k m_1)^3``. Default False: one basis.
    training_nested_tol : float, optional
        Given, a training design's coordinates at the training frequencies come from a
        reduced sweep of its projected system to this tolerance
        (:meth:`DesignSweepResult.solve`'s ``nested_tol``), not from a solve of the whole
        basis at each of them; frequencies where their indicator exceeds ``tol`` are
        solved on the whole basis. Default None: the whole basis everywhere.
    term_exponents : array_like, shape (n_p, Q), optional
        Exponent of each design parameter in each term's scale (module docstring); given,
        every expansion sample adds the moment vectors' sensitivities to the parameters
        (``n_p`` solves per moment vector).
    checkpoint : path-like or CheckpointStore, optional
        Folder (or a store opened with :func:`design_sweep_fingerprint`) for the greedy's
        state after each expansion sample; an existing state of the same inputs is resumed
        and gives the same numbers as an uninterrupted sweep.

    Returns
    -------
    DesignSweepResult
    """
    start = time.perf_counter()
    freqs = check.positive_array("frequencies_hz",
                                 np.atleast_1d(np.asarray(frequencies_hz, dtype=float)))
    tol = check.positive("tol", tol)
    if isinstance(max_points, bool) or not isinstance(max_points, (int, np.integer)) \
            or max_points < 1:
        raise ValueError(f"max_points={max_points!r} is not allowed: must be an integer >= 1")
    scales = _check_scales(term_scales, len(operator.matrices))
    exponents = _check_exponents(term_exponents, len(operator.matrices))
    n = operator.shape[0]
    b = _check_rhs(rhs, operator.shape)
    train = training_frequencies(training_count, freqs.size)
    rows = _check_output_rows(output_rows, n)
    store = None
    if checkpoint is not None:
        fp = design_sweep_fingerprint(
            operator, b, freqs, scales, tol=tol, n_moments=n_moments,
            max_points=int(max_points), backend=backend, sketch_size=sketch_size, seed=seed,
            training_count=int(training_count), output_rows=rows, factorizer=factorizer,
            term_exponents=exponents, training_designs=training_designs,
            separate_rhs=bool(separate_rhs), training_nested_tol=training_nested_tol)
        store = _open_checkpoint(checkpoint, fp, {"n": n, "n_designs": int(scales.shape[0]),
                                                  "n_frequencies": int(freqs.size),
                                                  "what": "design_sweep state"})
    omegas = 2.0 * np.pi * freqs
    lo, hi = float(omegas.min()), float(omegas.max())
    centre = 0.5 * (lo + hi)
    radius = max(0.5 * (hi - lo), 0.05 * hi)
    # The scalings of reduced_sweep, from the reference design at the band's centre.
    unknown_scale, operator, b = scaled_system(operator, b, centre)
    projection = SplitProjection(operator, b, row_scaling(operator(centre)),
                                 sparse_sign_embedding(n, min(sketch_size, n), seed=seed),
                                 separate=separate_rhs)
    theta = np.array([operator.coefficient_values(float(w)) for w in omegas])
    log: dict[str, Any] = {"points": [], "history": [], "factor_times": [],
                           "moment_times": [], "solves": 0, "added": 0, "elapsed_s": 0.0,
                           "training_s": 0.0}
    state = None if store is None else store.get("state")
    if store is not None and state is not None:
        projection.restore(state)
        log = {k: state[k] for k in log}
        log["points"] = [tuple(p) for p in np.asarray(log["points"]).reshape(-1, 2)]
        logger.info("design sweep: resuming after %d expansion sample(s) from %s",
                    len(log["points"]), store.folder)
    resumed = len(log["points"])
    earlier_s = float(log["elapsed_s"])
    points, history = log["points"], log["history"]
    active = (_spread_designs(scales, training_designs) if state is None
              else [int(d) for d in np.asarray(state["active"]).reshape(-1)])
    sample = (active[0], centre)
    nested = None if training_nested_tol is None else _nested_at(
        projection, operator.coefficients, freqs[train],
        check.positive("training_nested_tol", training_nested_tol), 20)
    fresh = resumed == 0
    floor = False
    worst_value = np.inf
    while True:
        if fresh:
            design, omega_p = sample
            design_operator = operator.with_term_scales(scales[int(design)])
            matrix = design_operator(omega_p)
            lu = factorize(matrix, backend=backend) if factorizer is None else factorizer(matrix)
            log["factor_times"].append(lu.factor_time_s)
            log["added"], moment_s = 0, 0.0
            for part in projection.parts:
                moments = moment_basis(design_operator, part.rhs, omega_p, lu, n_moments,
                                       radius)
                vectors = moments.vectors
                if exponents is not None:
                    values = design_operator.coefficient_values(omega_p)
                    sensitivities = [_solve_block(lu, _weighted_product(
                        design_operator, values * row, vectors)) for row in exponents]
                    log["solves"] += len(sensitivities) * vectors.shape[1]
                    # each column at unit length: the projection drops directions by their
                    # length against the longest column, and a sensitivity may be 1e10
                    # times a moment vector's
                    vectors = np.column_stack([vectors, *sensitivities])
                    vectors = vectors / np.maximum(np.linalg.norm(vectors, axis=0),
                                                   np.finfo(float).tiny)
                log["solves"] += moments.solves
                moment_s += moments.time_s
                log["added"] += part.extend(vectors)
            log["moment_times"].append(moment_s)
            del lu, matrix, design_operator
            points.append((float(design), float(omega_p)))
        tick = time.perf_counter()
        worst_value, worst = _worst(projection, theta, train, scales, active, rows,
                                    nested, tol)
        validated = False
        if worst_value <= tol or _at_a_point(worst, omegas, points) or log["added"] == 0:
            # met (or at the floor) on the training designs: check the others once
            rest = [d for d in range(scales.shape[0]) if d not in active]
            if rest:
                validated = True
                value, where = _worst(projection, theta, train, scales, rest, rows,
                                      nested, tol)
                if value > tol:
                    active.append(where[0])       # that design trains from now on
                    worst_value, worst = value, where
        log["training_s"] += time.perf_counter() - tick
        if fresh:
            history.append(worst_value)
            if store is not None:
                log["elapsed_s"] = earlier_s + time.perf_counter() - start
                store.save("state", {**projection.state(), **log,
                                     "points": np.asarray(points, dtype=float),
                                     "active": np.asarray(active, dtype=np.int64)})
        message = (f"expansion sample {len(points)} (design {int(points[-1][0])}, "
                   f"{points[-1][1] / (2 * np.pi):.6g} Hz)"
                   f"{'' if fresh else ' (from the checkpoint)'}: +{log['added']} vectors "
                   f"(basis {projection.size}), max indicator {worst_value:.3g} at design "
                   f"{worst[0]}, {freqs[worst[1]]:.6g} Hz ({len(active)} training designs"
                   f"{', the others checked' if validated else ''})")
        fresh = True
        logger.log(logging.DEBUG if progress is not None else logging.INFO, message)
        if progress is not None:
            progress(message)
        if worst_value <= tol or len(points) >= max_points:
            break
        if _at_a_point(worst, omegas, points) or log["added"] == 0:
            floor = True  # the worst sample is an expansion sample already: rounding floor
            break
        sample = (worst[0], float(omegas[worst[1]]))
    wall = earlier_s + time.perf_counter() - start
    factor_times = log["factor_times"]
    converged = bool(worst_value <= tol)
    metadata = {
        "method": "moment matching at greedily chosen (design, frequency) samples, one "
                  "Galerkin projection for every design, sketched relative residual",
        "tol": tol, "n_moments": n_moments, "max_points": max_points,
        "n_designs": int(scales.shape[0]), "n_frequencies": int(freqs.size),
        "training_frequencies": int(train.size),
        "training_designs": [int(d) for d in active],
        "n": n, "basis_size": projection.size, "basis_bytes": projection.nbytes,
        "basis_sizes": projection.sizes, "separate_rhs": projection.separate,
        "expansion": [{"design": int(d), "hz": w / (2 * np.pi)} for d, w in points],
        "factorizations": len(points), "solves": int(log["solves"]),
        "factor_time_s": [round(t, 4) for t in factor_times],
        "moment_time_s": [round(t, 4) for t in log["moment_times"]],
        "training_time_s": round(float(log["training_s"]), 3),
        "wall_time_s": round(wall, 3),
        "factorization_equivalents": round(wall / max(np.mean(factor_times), 1e-12), 2),
        "converged": converged, "max_training_indicator": worst_value,
        "stopped_at_rounding_floor": floor, "resumed_from_point": resumed,
        "output_weighted": rows is not None,
        "checkpoint": None if store is None else str(store.folder),
    }
    if not converged:
        logger.warning("design sweep stopped at max training indicator %.3g > tol %.3g after "
                       "%d expansion samples", worst_value, tol, len(points))
    return DesignSweepResult(freqs, scales, [(int(d), w / (2 * np.pi)) for d, w in points],
                             list(history), converged, metadata, projection, theta,
                             unknown_scale, rows, tuple(operator.coefficients))
