"""Argument checks shared by :mod:`geometry` and :mod:`vibroacoustic`.

Every check raises :class:`ValueError` whose message names the parameter, the value that
was given and what is allowed, e.g. ``density=-1.0 is not allowed: must be a finite
number > 0``. The checks live here, in the lower layer, so that :mod:`geometry` needs
nothing from :mod:`vibroacoustic`; :mod:`vibroacoustic._validate` re-exports them.
"""

from __future__ import annotations

import math
import numbers

__all__ = ["LENGTH_UNITS", "fail", "real_number", "positive", "non_negative", "in_interval"]

#: Length units a file's coordinates may be in, and their size in metres.
LENGTH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048}


def fail(name: str, value: object, allowed: str) -> ValueError:
    """The error for ``name=value``: ``"<name>=<value!r> is not allowed: must be <allowed>"``."""
    return ValueError(f"{name}={value!r} is not allowed: must be {allowed}")


def real_number(name: str, value: object) -> float:
    """Return ``value`` as a finite float, or raise ``ValueError``.

    Booleans, strings, complex numbers, NaN and infinities are rejected.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise fail(name, value, "a finite real number")
    out = float(value)
    if not math.isfinite(out):
        raise fail(name, value, "a finite real number")
    return out


def positive(name: str, value: object) -> float:
    """Return ``value`` as a float if it is finite and > 0."""
    try:
        out = real_number(name, value)
    except ValueError:
        raise fail(name, value, "a finite number > 0") from None
    if out <= 0.0:
        raise fail(name, value, "a finite number > 0")
    return out


def non_negative(name: str, value: object) -> float:
    """Return ``value`` as a float if it is finite and >= 0."""
    try:
        out = real_number(name, value)
    except ValueError:
        raise fail(name, value, "a finite number >= 0") from None
    if out < 0.0:
        raise fail(name, value, "a finite number >= 0")
    return out


def in_interval(
    name: str,
    value: object,
    low: float,
    high: float,
    *,
    closed_low: bool = True,
    closed_high: bool = True,
) -> float:
    """Return ``value`` as a float if it lies in the interval from ``low`` to ``high``.

    ``closed_low`` / ``closed_high`` say whether each end point is allowed.
    """
    left = "[" if closed_low else "("
    right = "]" if closed_high else ")"
    allowed = f"a finite number in {left}{low:g}, {high:g}{right}"
    try:
        out = real_number(name, value)
    except ValueError:
        raise fail(name, value, allowed) from None
    above = out >= low if closed_low else out > low
    below = out <= high if closed_high else out < high
    if not (above and below):
        raise fail(name, value, allowed)
    return out
