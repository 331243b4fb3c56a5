"""Harmonic solves of an affine operator with Dirichlet (prescribed) DOFs.

Partition the unknowns into free ``f`` and prescribed ``d`` DOFs. At each frequency

.. math::

    A_{ff}(\\omega)\\, x_f = b_f - A_{fd}(\\omega)\\, x_d,\\qquad
    r_d = A_{df}(\\omega)\\, x_f + A_{dd}(\\omega)\\, x_d - b_d,

where ``r_d`` are the reactions (forces the constraint exerts to hold ``x_d``). The four
blocks are cut from the affine terms once; a frequency costs one weighted sum of stored
arrays, one factorisation and one solve.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import _validate as check
from ..conventions import angular_frequency
from ..system import AffineLoad
from ..system.affine import ONE, AffineOperator
from .direct import factorize
from .frequency import Direct, FrequencyProblem, Output, sweep

__all__ = ["HarmonicProblem", "HarmonicSolution", "combine_prescribed"]

logger = logging.getLogger(__name__)


def combine_prescribed(*conditions: tuple[ArrayLike, ArrayLike | complex]
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Merge ``(dofs, values)`` pairs into one set of prescribed DOFs.

    A DOF named by several conditions (an edge shared by two faces) must get the same
    value from each, to 1e-12 relative; otherwise this raises ``ValueError``.
    """
    dofs_list, values_list = [], []
    for dofs, values in conditions:
        d = np.asarray(dofs, dtype=np.int64).ravel()
        dofs_list.append(d)
        values_list.append(np.broadcast_to(np.asarray(values, dtype=complex), d.shape))
    if not dofs_list:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=complex)
    dofs = np.concatenate(dofs_list)
    values = np.concatenate(values_list)
    order = np.argsort(dofs, kind="stable")
    dofs, values = dofs[order], values[order]
    unique, first = np.unique(dofs, return_index=True)
    chosen = values[first]
    scale = max(float(np.abs(values).max(initial=0.0)), 1e-300)
    spread = np.abs(values - np.repeat(chosen, np.diff(np.append(first, dofs.size))))
    if spread.max(initial=0.0) > 1e-12 * scale:
        bad = int(dofs[int(np.argmax(spread))])
        raise ValueError(f"DOF {bad} is prescribed twice with different values")
    return unique, chosen


@dataclass(frozen=True)
class HarmonicSolution:
    """Complex amplitudes at one frequency: the full vector and the reactions.

    Attributes
    ----------
    frequency_hz : float
    x : ndarray
        All DOFs, prescribed ones included.
    reactions : ndarray
        ``r_d`` at the prescribed DOFs, in the order of ``HarmonicProblem.prescribed_dofs``.
    solver : dict
        Metadata of the factorisation that produced it.
    """

    frequency_hz: float
    x: np.ndarray
    reactions: np.ndarray
    solver: dict[str, Any]


class HarmonicProblem:
    """``A(omega) x = b`` with some DOFs prescribed and others excluded.

    Parameters
    ----------
    operator : AffineOperator
        The assembled system, ``A(omega) = sum_j f_j(omega) A_j``.
    load : array, optional
        Right-hand side ``b`` (frequency-independent), default zero.
    prescribed_dofs, prescribed_values : array, optional
        DOFs held at given complex amplitudes (zero for a fixed boundary). Values of shape
        ``(n_prescribed, k)`` define ``k`` load cases that share each factorisation; the
        solution and reactions then have ``k`` columns.
    active_dofs : array, optional
        DOFs that are unknowns at all (default every DOF); the others are dropped, e.g.
        DOFs of a shared numbering that no element of this physics touches.
    """

    def __init__(self, operator: AffineOperator, load: ArrayLike | None = None, *,
                 prescribed_dofs: ArrayLike = (), prescribed_values: ArrayLike | complex = 0.0,
                 active_dofs: ArrayLike | None = None) -> None:
        n = operator.shape[0]
        active = np.arange(n) if active_dofs is None else np.unique(np.asarray(active_dofs))
        prescribed = np.asarray(prescribed_dofs, dtype=np.int64)
        if prescribed.size and (prescribed.min() < 0 or prescribed.max() >= n):
            raise ValueError(f"prescribed_dofs must lie in [0, {n}); got range "
                             f"[{prescribed.min()}, {prescribed.max()}]")
        if np.unique(prescribed).size != prescribed.size:
            raise ValueError("prescribed_dofs has repeated entries: each DOF once")
        values = np.asarray(prescribed_values, dtype=complex)
        if values.ndim == 2:
            if values.shape[0] != prescribed.size:
                raise ValueError(f"prescribed_values.shape={values.shape} does not match "
                                 f"{prescribed.size} prescribed DOFs")
        else:
            values = np.broadcast_to(values, prescribed.shape)
        outside = np.setdiff1d(prescribed, active)
        if outside.size:
            raise ValueError(f"prescribed_dofs {outside[:5].tolist()}... are not active DOFs")
        b = np.zeros(n, dtype=complex) if load is None else np.asarray(load, dtype=complex)
        if b.shape != (n,):
            raise ValueError(f"load.shape={b.shape} does not match the operator's ({n},)")
        self.operator = operator
        self.prescribed_dofs = prescribed
        self.prescribed_values = values.copy()
        self.free_dofs = np.setdiff1d(active, prescribed)
        self.load = b
        f, d = self.free_dofs, prescribed
        self._aff = operator.submatrix(f, f)
        self._afd = operator.submatrix(f, d) if d.size else None
        self._adf = operator.submatrix(d, f) if d.size else None
        self._add = operator.submatrix(d, d) if d.size else None

    def solve(self, frequency_hz: float, *, backend: str = "auto") -> HarmonicSolution:
        """Factorise ``A_ff`` at one frequency (Hz, > 0) and solve."""
        freq = check.positive("frequency_hz", frequency_hz)
        return self._solve(freq, backend)

    def solve_static(self, *, backend: str = "auto") -> HarmonicSolution:
        """The static solution, ``A(0) x = b`` (reported at ``frequency_hz = 0``)."""
        return self._solve(0.0, backend)

    def _solve(self, freq: float, backend: str) -> HarmonicSolution:
        omega = float(angular_frequency(freq))
        f = self.free_dofs
        xd = self.prescribed_values
        cases = xd.shape[1:]  # () for one load case, (k,) for k cases
        load = self.load.reshape((-1,) + (1,) * len(cases))
        rhs = np.broadcast_to(load[f], (f.size,) + cases).copy()
        if self._afd is not None:
            rhs -= self._afd(omega) @ xd
        lu = factorize(self._aff(omega), backend=backend)
        solution = self._solution(omega, lu.solve(rhs), lu.metadata)
        return dataclasses.replace(solution, frequency_hz=freq)

    def frequency_problem(self, output: Callable[[HarmonicSolution], Any], *,
                          name: str = "harmonic") -> FrequencyProblem:
        """This problem for the sweep engine: unknowns ``x_f``, load
        ``b_f - A_fd(omega) x_d`` (affine in frequency, one term per term of ``A_fd``), and
        one output ``output(solution)`` of the full :class:`HarmonicSolution`."""
        f, d = self.free_dofs, self.prescribed_dofs
        xd = self.prescribed_values
        cases = xd.shape[1:]  # () for one load case, (k,) for k cases
        load = self.load.reshape((-1,) + (1,) * len(cases))
        terms = [(ONE, np.broadcast_to(load[f], (f.size,) + cases).astype(complex))]
        if d.size:
            afd = self._afd
            assert afd is not None
            terms += [(c, -(m @ xd)) for c, m in zip(afd.coefficients, afd.matrices)]

        def evaluate(x_free: np.ndarray, omega: float) -> Any:
            return output(self._solution(omega, x_free, "sweep"))

        return FrequencyProblem(self._aff, AffineLoad(terms), {"output": Output(evaluate)},
                                name=name)

    def _solution(self, omega: float, x_free: np.ndarray, solver: Any) -> HarmonicSolution:
        f, d = self.free_dofs, self.prescribed_dofs
        xd = self.prescribed_values
        cases = xd.shape[1:]
        load = self.load.reshape((-1,) + (1,) * len(cases))
        x = np.zeros((self.operator.shape[0],) + cases, dtype=complex)
        x[f] = x_free
        x[d] = xd
        reactions = (self._adf(omega) @ x[f] + self._add(omega) @ xd - load[d]
                     if self._adf is not None and self._add is not None
                     else np.zeros((0,) + cases, dtype=complex))
        return HarmonicSolution(omega / (2.0 * np.pi), x, reactions, solver)

    def sweep(self, frequencies_hz: ArrayLike,
              output: Callable[[HarmonicSolution], Any], *, backend: str = "auto",
              progress: bool = True) -> tuple[list[Any], dict[str, Any]]:
        """Solve at each frequency (the sweep engine, direct method) and keep
        ``output(solution)`` only.

        Returns the outputs and the metadata of the factorisations (back-end, options,
        sizes, with the summed factor and solve times of all of them).
        """
        freqs = check.positive_array("frequencies_hz", frequencies_hz)
        result = sweep(self.frequency_problem(output), freqs, Direct(backend=backend),
                       progress=progress)
        return list(result["output"]), result.metadata["solver"]
