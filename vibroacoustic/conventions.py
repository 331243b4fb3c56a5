"""Conventions of the whole package: time convention, reference values and levels in dB.

Time convention
    Harmonic quantities are complex amplitudes ``X`` of ``Re(X exp(+i omega t))``, as in
    Liu et al. (2022). An outgoing spherical wave is ``exp(-i k r) / r``; a perfectly
    matched layer stretches with ``s = 1 - i sigma / omega``; a time derivative is a
    factor ``+i omega``.

Levels
    ===========================  ===================================  ================
    quantity                     definition                           reference
    ===========================  ===================================  ================
    force transmission ratio     ``20 lg |F_C / F_A|``                 ratio (Eq. 8)
    acceleration level           ``20 lg (a / a_ref)``                ``1e-6 m/s^2``
    sound power level            ``10 lg (W / W_ref)``                ``1e-12 W``
    insertion loss               ``20 lg (x / x0)``                   ratio (Eq. 24)
    ===========================  ===================================  ================

The insertion loss keeps the paper's sign: negative where the isolator helps.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "TIME_CONVENTION",
    "ACCELERATION_REFERENCE",
    "SOUND_POWER_REFERENCE",
    "amplitude_ratio_db",
    "acceleration_level_db",
    "sound_power_level_db",
    "insertion_loss_db",
    "angular_frequency",
]

#: Complex amplitudes multiply ``exp(+i omega t)``.
TIME_CONVENTION = "exp(+i omega t)"
#: Reference acceleration of the acceleration level, m/s^2 (ISO 1683).
ACCELERATION_REFERENCE = 1e-6
#: Reference sound power of the sound power level, W (ISO 1683).
SOUND_POWER_REFERENCE = 1e-12


def amplitude_ratio_db(ratio: ArrayLike) -> np.ndarray:
    """Level ``20 lg |ratio|`` in dB of an amplitude (field-quantity) ratio.

    Used for the force transmission ratio ``eta = 20 lg |F_C / F_A|`` (Eq. 8). A zero
    ratio gives ``-inf``.
    """
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(np.abs(np.asarray(ratio)))


def acceleration_level_db(acceleration: ArrayLike) -> np.ndarray:
    """Acceleration level ``20 lg (|a| / 1e-6 m/s^2)`` in dB; ``acceleration`` in m/s^2."""
    return amplitude_ratio_db(np.abs(np.asarray(acceleration)) / ACCELERATION_REFERENCE)


def sound_power_level_db(power: ArrayLike) -> np.ndarray:
    """Sound power level ``10 lg (W / 1e-12 W)`` in dB; ``power`` in W (Eq. 23)."""
    with np.errstate(divide="ignore"):
        return 10.0 * np.log10(np.asarray(power, dtype=float) / SOUND_POWER_REFERENCE)


def insertion_loss_db(response: ArrayLike, reference_response: ArrayLike) -> np.ndarray:
    """Insertion loss ``20 lg (|x| / |x0|)`` in dB (Eq. 24, the paper's sign).

    ``response`` is with the isolator, ``reference_response`` without; negative values
    mean the isolator reduces the response.
    """
    x = np.abs(np.asarray(response))
    x0 = np.abs(np.asarray(reference_response))
    return amplitude_ratio_db(x / x0)


def angular_frequency(frequency_hz: ArrayLike) -> np.ndarray:
    """Angular frequency ``omega = 2 pi f`` in rad/s of ``frequency_hz`` in Hz."""
    return 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
