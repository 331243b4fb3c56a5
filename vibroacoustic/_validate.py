"""Argument checks shared by the public API.

Every check raises :class:`ValueError` whose message names the parameter, the value that
was given and what is allowed, e.g. ``density=-1.0 is not allowed: must be a finite
number > 0``. The scalar checks are those of :mod:`geometry._validate` (the lower layer,
which must not import this package); the array checks are here.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from geometry._validate import fail, in_interval, non_negative, positive, real_number

__all__ = ["MAX_FREQUENCIES", "real_number", "positive", "non_negative", "in_interval",
           "positive_array", "registered_names"]

#: Most frequencies a grid given by a count may have (the command's ``--freq-count``, a
#: case file's ``frequencies.count``): 1 Hz steps over 100 kHz, far beyond any sweep here,
#: and refused before anything is allocated.
MAX_FREQUENCIES = 100_000


def positive_array(name: str, values: object) -> np.ndarray:
    """Return ``values`` as a 1-D float array whose entries are all finite and > 0.

    A scalar becomes an array of one entry. The message names the first bad entry.
    """
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise fail(name, values, "a sequence of finite numbers > 0") from None
    if arr.ndim != 1 or arr.size == 0:
        raise fail(name, values, "a non-empty 1-D sequence of finite numbers > 0")
    bad = ~np.isfinite(arr) | (arr <= 0.0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name}[{i}]={float(arr[i])!r} is not allowed: every entry must be a finite number > 0"
        )
    return arr


def registered_names(values: object, allowed: Sequence[str], *, plural: str,
                     singular: str) -> tuple[str, ...]:
    """``values`` (one name or several) as a tuple of names of ``allowed``.

    Raises
    ------
    ValueError
        No name (``<plural>=()``), a name not in ``allowed`` (``<singular>=...``), or a
        name repeated (``<plural>=[...]``); each message lists the allowed names.
    """
    out = (values,) if isinstance(values, str) else tuple(values)  # type: ignore[arg-type]
    if not out:
        raise ValueError(f"{plural}=() is not allowed: give at least one of {list(allowed)}")
    for name in out:
        if name not in allowed:
            raise ValueError(f"{singular}={name!r} is not allowed: must be one of "
                             f"{list(allowed)}")
    if len(set(out)) != len(out):
        raise ValueError(f"{plural}={list(out)!r} is not allowed: a name is repeated")
    return out
