"""Strict readers of TOML values: each names the key path of what it refuses.

Every reader takes the table, the key and the table's path (``"pml"``,
``"materials.wing"``; ``""`` for the top level) and raises :class:`CaseError` whose
message starts with the full key path (``pml.thickness=0.0 is not allowed: ...``).
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from typing import Any

from .. import _validate as check
from .schema import CaseError

__all__ = ["REQUIRED", "join", "check_keys", "section", "required_section", "number",
           "integer", "string", "group_names", "vector"]

#: Default of a key that must be given.
REQUIRED = object()


def join(path: str, key: str) -> str:
    """``path.key`` (``key`` at the top level)."""
    return f"{path}.{key}" if path else key


def check_keys(table: Mapping[str, Any], path: str, allowed: Sequence[str]) -> None:
    """Refuse a key not in ``allowed``, suggesting the nearest allowed one."""
    for key in table:
        if key not in allowed:
            near = difflib.get_close_matches(key, allowed, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            where = f"[{path}]" if path else "the top level"
            raise CaseError(f"{join(path, key)}: unknown key{hint}; allowed in {where}: "
                            f"{sorted(allowed)}")


def section(parent: Mapping[str, Any], key: str, path: str) -> dict[str, Any] | None:
    """The sub-table ``[path.key]``, ``None`` when it is absent."""
    full = join(path, key)
    if key not in parent:
        return None
    value = parent[key]
    if not isinstance(value, dict):
        raise CaseError(f"{full}={value!r} is not allowed: must be a table [{full}]")
    return value


def required_section(parent: Mapping[str, Any], key: str, path: str) -> dict[str, Any]:
    """The sub-table ``[path.key]``, which must be there."""
    table = section(parent, key, path)
    if table is None:
        full = join(path, key)
        raise CaseError(f"{full}: required section [{full}] is missing")
    return table


def _lookup(table: Mapping[str, Any], key: str, path: str, default: Any
            ) -> tuple[str, Any, bool]:
    """``(key path, value, found)``; a missing key without a default is an error."""
    full = join(path, key)
    if key not in table:
        if default is REQUIRED:
            raise CaseError(f"{full}: required key is missing")
        return full, default, False
    return full, table[key], True


def number(table: Mapping[str, Any], key: str, path: str, rule: str = "positive",
           default: Any = REQUIRED) -> Any:
    """A finite real number; ``rule`` is ``"positive"``, ``"non_negative"``, ``"poisson"``
    (in (-1, 0.5)) or ``"real"``."""
    full, value, found = _lookup(table, key, path, default)
    if not found:
        return value
    try:
        if rule == "positive":
            return check.positive(full, value)
        if rule == "non_negative":
            return check.non_negative(full, value)
        if rule == "poisson":
            return check.in_interval(full, value, -1.0, 0.5, closed_low=False, closed_high=False)
        return check.real_number(full, value)
    except ValueError as err:
        raise CaseError(str(err)) from None


def integer(table: Mapping[str, Any], key: str, path: str, allowed: Sequence[int] | None = None,
            minimum: int = 1, default: Any = REQUIRED, maximum: int | None = None) -> Any:
    """An integer (not a boolean) in ``[minimum, maximum]``, one of ``allowed`` if given."""
    full, value, found = _lookup(table, key, path, default)
    if not found:
        return value
    if isinstance(value, bool) or not isinstance(value, int):
        raise CaseError(f"{full}={value!r} is not allowed: must be an integer")
    if allowed is not None and value not in allowed:
        raise CaseError(f"{full}={value!r} is not allowed: must be one of {list(allowed)}")
    if value < minimum:
        raise CaseError(f"{full}={value!r} is not allowed: must be an integer >= {minimum}")
    if maximum is not None and value > maximum:
        raise CaseError(f"{full}={value!r} is not allowed: must be an integer <= {maximum}")
    return value


def string(table: Mapping[str, Any], key: str, path: str, allowed: Sequence[str] | None = None,
           default: Any = REQUIRED) -> Any:
    """A non-empty string, one of ``allowed`` if given."""
    full, value, found = _lookup(table, key, path, default)
    if not found:
        return value
    if not isinstance(value, str) or not value:
        raise CaseError(f"{full}={value!r} is not allowed: must be a non-empty string")
    if allowed is not None and value not in allowed:
        raise CaseError(f"{full}={value!r} is not allowed: must be one of {list(allowed)}")
    return value


def group_names(table: Mapping[str, Any], key: str, path: str, default: Any = REQUIRED
                ) -> tuple[str, ...]:
    """A group name or a non-empty list of distinct group names, as a tuple."""
    full, value, found = _lookup(table, key, path, default)
    if not found:
        return value
    if isinstance(value, str):
        value = [value]
    if (not isinstance(value, list) or not value
            or not all(isinstance(v, str) and v for v in value)):
        raise CaseError(f"{full}={value!r} is not allowed: must be a group name or a non-empty "
                        "list of group names")
    if len(set(value)) != len(value):
        raise CaseError(f"{full}={value!r} is not allowed: a name is repeated")
    return tuple(value)


def vector(table: Mapping[str, Any], key: str, path: str, default: Any = REQUIRED
           ) -> tuple[float, float, float]:
    """A list of 3 finite real numbers, as a tuple."""
    full, value, found = _lookup(table, key, path, default)
    if not found:
        return value
    if not isinstance(value, list) or len(value) != 3:
        raise CaseError(f"{full}={value!r} is not allowed: must be a list of 3 numbers")
    out = []
    for i, v in enumerate(value):
        try:
            out.append(check.real_number(f"{full}[{i}]", v))
        except ValueError as err:
            raise CaseError(str(err)) from None
    return (out[0], out[1], out[2])
