"""Argument checks shared by the public API.

Every check raises :class:`ValueError` whose message names the parameter, the value that
was given and what is allowed, e.g. ``density=-1.0 is not allowed: must be a finite
number > 0``.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["real_number", "positive", "non_negative", "in_interval", "positive_array"]


def _fail(name: str, value: object, allowed: str) -> ValueError:
    return ValueError(f"{name}={value!r} is not allowed: must be {allowed}")


def real_number(name: str, value: object) -> float:
    """Return ``value`` as a finite float, or raise ``ValueError``.

    Booleans, strings, complex numbers, NaN and infinities are rejected.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise _fail(name, value, "a finite real number")
    out = float(value)
    if not math.isfinite(out):
        raise _fail(name, value, "a finite real number")
    return out


def positive(name: str, value: object) -> float:
    """Return ``value`` as a float if it is finite and > 0."""
    try:
        out = real_number(name, value)
    except ValueError:
        raise _fail(name, value, "a finite number > 0") from None
    if out <= 0.0:
        raise _fail(name, value, "a finite number > 0")
    return out


def non_negative(name: str, value: object) -> float:
    """Return ``value`` as a float if it is finite and >= 0."""
    try:
        out = real_number(name, value)
    except ValueError:
        raise _fail(name, value, "a finite number >= 0") from None
    if out < 0.0:
        raise _fail(name, value, "a finite number >= 0")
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
        raise _fail(name, value, allowed) from None
    above = out >= low if closed_low else out > low
    below = out <= high if closed_high else out < high
    if not (above and below):
        raise _fail(name, value, allowed)
    return out


def positive_array(name: str, values: object) -> np.ndarray:
    """Return ``values`` as a 1-D float array whose entries are all finite and > 0.

    A scalar becomes an array of one entry. The message names the first bad entry.
    """
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise _fail(name, values, "a sequence of finite numbers > 0") from None
    if arr.ndim != 1 or arr.size == 0:
        raise _fail(name, values, "a non-empty 1-D sequence of finite numbers > 0")
    bad = ~np.isfinite(arr) | (arr <= 0.0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name}[{i}]={float(arr[i])!r} is not allowed: every entry must be a finite number > 0"
        )
    return arr
