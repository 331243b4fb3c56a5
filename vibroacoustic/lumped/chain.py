"""Harmonic response of a grounded spring-mass chain, vectorised over frequency.

A chain of ``n`` masses ``m_0 ... m_{n-1}``: spring ``j`` joins mass ``j`` to mass
``j + 1`` and the last spring joins the last mass to the ground. A harmonic force
``F_A`` acts on mass 0. With ``exp(+i omega t)`` the steady state solves (Eqs. 2-6)

.. math::

    Z_D(\\omega)\\, x = F,\\qquad Z_D = K(\\omega) - \\omega^2 M,\\qquad F = [F_A, 0, \\dots, 0]^T,

and the force transmitted to the ground is ``F_C = k_last x_last``, so the force
transmission ratio is ``H = |k_last x_last / F_A|`` (Eq. 7).

Each spring is one or more :class:`Spring` elements in series; an element may carry a
loss factor ``eta`` (complex stiffness ``k (1 + i eta)``) and a viscous damping ``c``
(``+ i omega c``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from .. import _validate as check
from ..conventions import amplitude_ratio_db, angular_frequency

__all__ = ["Spring", "SpringMassChain"]


@dataclass(frozen=True)
class Spring:
    """A spring element: stiffness ``k`` (N/m), loss factor ``eta`` and damping ``c`` (N s/m).

    Its complex dynamic stiffness is ``k (1 + i eta) + i omega c``.
    """

    stiffness: float
    loss_factor: float = 0.0
    damping: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "stiffness", check.positive("stiffness", self.stiffness))
        object.__setattr__(self, "loss_factor", check.non_negative("loss_factor", self.loss_factor))
        object.__setattr__(self, "damping", check.non_negative("damping", self.damping))

    def complex_stiffness(self, omega: np.ndarray) -> np.ndarray:
        """``k (1 + i eta) + i omega c`` at angular frequencies ``omega`` (rad/s)."""
        return self.stiffness * (1.0 + 1j * self.loss_factor) + 1j * omega * self.damping


def _series(springs: Sequence[Spring], omega: np.ndarray) -> np.ndarray:
    """Stiffness of springs in series, ``1 / sum(1 / k_i)``."""
    compliance = sum(1.0 / s.complex_stiffness(omega) for s in springs)
    # springs is non-empty (SpringMassChain checks it), so the sum is an array, not 0
    assert isinstance(compliance, np.ndarray)
    return 1.0 / compliance


@dataclass(frozen=True)
class SpringMassChain:
    """Grounded chain of masses and (series) springs driven by a force on the first mass.

    Parameters
    ----------
    masses : sequence of float
        Masses in kg, from the driven mass to the one on the ground spring.
    springs : sequence of sequence of Spring
        ``springs[j]`` joins mass ``j`` to mass ``j + 1``; the last joins the last mass to
        the ground. Each entry is a tuple of :class:`Spring` elements in series.
    name : str, optional
        Label used in study output.
    """

    masses: tuple[float, ...]
    springs: tuple[tuple[Spring, ...], ...]
    name: str = "chain"

    def __post_init__(self) -> None:
        masses = tuple(
            check.positive(f"masses[{i}]", m) for i, m in enumerate(self.masses)
        )
        if not masses:
            raise ValueError("masses=() is not allowed: a chain needs at least one mass")
        springs = tuple(tuple(s) for s in self.springs)
        if len(springs) != len(masses):
            raise ValueError(
                f"len(springs)={len(springs)} does not match len(masses)={len(masses)}: "
                "a grounded chain has one spring per mass"
            )
        for j, group in enumerate(springs):
            if not group or not all(isinstance(s, Spring) for s in group):
                raise ValueError(
                    f"springs[{j}]={group!r} is not allowed: must be a non-empty tuple of Spring"
                )
        object.__setattr__(self, "masses", masses)
        object.__setattr__(self, "springs", springs)

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom (masses)."""
        return len(self.masses)

    def mass_matrix(self) -> np.ndarray:
        """Diagonal mass matrix ``M``, kg."""
        return np.diag(self.masses)

    def spring_stiffnesses(self, frequency_hz: ArrayLike) -> np.ndarray:
        """Complex stiffness of every chain spring, shape ``(n_freq, n_dof)``, N/m."""
        omega = angular_frequency(np.atleast_1d(frequency_hz))
        return np.stack([_series(group, omega) for group in self.springs], axis=-1)

    def stiffness_matrix(self, frequency_hz: ArrayLike) -> np.ndarray:
        """Complex stiffness matrices ``K(omega)``, shape ``(n_freq, n_dof, n_dof)``.

        Spring ``j`` adds ``k_j`` to ``K[j, j]`` and ``K[j+1, j+1]`` and ``-k_j`` to
        ``K[j, j+1]`` and ``K[j+1, j]``; the ground spring adds to ``K[n-1, n-1]`` only.
        """
        k = self.spring_stiffnesses(frequency_hz)
        n = self.n_dof
        out = np.zeros(k.shape[:1] + (n, n), dtype=complex)
        for j in range(n):
            out[:, j, j] += k[:, j]
            if j + 1 < n:
                out[:, j + 1, j + 1] += k[:, j]
                out[:, j, j + 1] -= k[:, j]
                out[:, j + 1, j] -= k[:, j]
        return out

    def dynamic_stiffness(self, frequency_hz: ArrayLike) -> np.ndarray:
        """``Z_D = K(omega) - omega^2 M``, shape ``(n_freq, n_dof, n_dof)``, N/m."""
        omega = angular_frequency(np.atleast_1d(frequency_hz))
        return self.stiffness_matrix(frequency_hz) - omega[:, None, None] ** 2 * self.mass_matrix()

    def displacement(self, frequency_hz: ArrayLike, force: float = 1.0) -> np.ndarray:
        """Complex displacement amplitudes ``x = Z_D^{-1} F``, shape ``(n_freq, n_dof)``, m.

        ``force`` is the amplitude ``F_A`` in N on the first mass.
        """
        freq = check.positive_array("frequency_hz", frequency_hz)
        z = self.dynamic_stiffness(freq)
        rhs = np.zeros((freq.size, self.n_dof, 1), dtype=complex)
        rhs[:, 0, 0] = force
        return np.linalg.solve(z, rhs)[..., 0]

    def transmitted_force(self, frequency_hz: ArrayLike, force: float = 1.0) -> np.ndarray:
        """Complex force in the ground spring, ``F_C = k_last x_last``, N."""
        freq = check.positive_array("frequency_hz", frequency_hz)
        x = self.displacement(freq, force)
        return self.spring_stiffnesses(freq)[:, -1] * x[:, -1]

    def force_transmission(self, frequency_hz: ArrayLike) -> np.ndarray:
        """Force transmission ratio ``H = |F_C / F_A|`` (Eq. 7), dimensionless."""
        return np.abs(self.transmitted_force(frequency_hz, 1.0))

    def force_transmission_db(self, frequency_hz: ArrayLike) -> np.ndarray:
        """``eta = 20 lg H`` in dB (Eq. 8)."""
        return amplitude_ratio_db(self.force_transmission(frequency_hz))

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies in Hz, ascending.

        Solves ``K v = omega^2 M v`` with every spring at its real stiffness ``k``
        (loss factors and dampers ignored).
        """
        k_real = np.array([1.0 / sum(1.0 / s.stiffness for s in g) for g in self.springs])
        undamped = SpringMassChain(
            self.masses, tuple((Spring(k),) for k in k_real), self.name
        )
        stiffness = undamped.stiffness_matrix(np.array([1.0]))[0].real
        omega_sq = scipy.linalg.eigh(stiffness, self.mass_matrix(), eigvals_only=True)
        return np.sqrt(omega_sq) / (2.0 * np.pi)
