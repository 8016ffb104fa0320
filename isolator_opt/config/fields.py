"""Typed fields of the problem sections: unit, meaning and value check in the field metadata.

Every section of a problem file is a frozen dataclass whose fields are made
by :func:`spec`; the problem-file loader (:mod:`isolator_opt.config.problem_files`)
reads the metadata to reject unknown keys, wrong types and non-physical
values with a message that names the key and what is allowed, and to list
every key with its unit (``isolator-opt keys``).

A check is one of the strings of :func:`check_value`, a tuple of allowed
strings, or a callable returning that tuple (choices read from a registry at
validation time, such as the isolator laws, so that a law registered later is
accepted).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import typing
from collections.abc import Callable
from dataclasses import field
from typing import Any

NumberTable = tuple[tuple[str, float], ...]
"""A TOML table of named numbers (``{ knee_velocity = 0.3 }``), kept as ``((name, value), ...)``."""

RangeTable = tuple[tuple[str, float, float], ...]
"""A TOML table of named ranges (``{ linear = [1e4, 2e7] }``), kept as ``((name, low, high), ...)``."""

Check = str | tuple[str, ...] | Callable[[], tuple[str, ...]] | None

CHECKS = (
    "positive",
    "nonnegative",
    "integer>=1",
    "finite",
    "positive list",
    "nonnegative list",
    "finite list",
    "increasing list",
    "positive ranges",
)


def spec(unit: str, doc: str, check: Check = None, default: Any = dataclasses.MISSING, **kw: Any) -> Any:
    """Dataclass field with its unit, meaning and value check in the metadata.

    Parameters
    ----------
    unit : str
        SI unit of the value (``"-"`` for none).
    doc : str
        One line: what the value is.
    check : str, tuple of str, callable or None
        One of :data:`CHECKS`, a tuple of allowed strings, or a callable
        returning that tuple (see the module docstring).
    default : optional
        The default value (or pass ``default_factory``).
    """
    meta = {"unit": unit, "doc": doc, "check": check}
    if default is dataclasses.MISSING:
        return field(metadata=meta, **kw)
    return field(default=default, metadata=meta, **kw)


def choices(check: Check) -> tuple[str, ...] | None:
    """The allowed strings of a choice check (resolving a registry callable), else None."""
    if callable(check):
        return tuple(check())
    return check if isinstance(check, tuple) else None


def check_value(check: Check, value: Any) -> str | None:
    """Return what is wrong with ``value`` under ``check``, or None if it passes."""
    if check is None:
        return None
    allowed_strings = choices(check)
    if allowed_strings is not None:
        allowed = ", ".join(repr(c) for c in allowed_strings)
        if isinstance(value, tuple):  # a list of names
            return None if value and all(v in allowed_strings for v in value) else f"a non-empty list of {allowed}"
        return None if value in allowed_strings else f"one of {allowed}"
    if check == "positive ranges":
        for _, low, high in value:
            if not (math.isfinite(low) and math.isfinite(high) and 0 < low <= high):
                return "a table of [low, high] ranges with 0 < low <= high"
        return None
    if check.endswith("list"):
        inner = check.removesuffix(" list")
        for v in value:
            if check_value(inner if inner != "increasing" else "finite", v) is not None:
                return f"a list of {inner} numbers"
        if inner == "increasing" and any(b <= a for a, b in zip(value, value[1:])):
            return "a strictly increasing list"
        return None
    if check == "integer>=1":
        return None if value >= 1 else "an integer >= 1"
    if not math.isfinite(value):
        return "a finite number"
    if check == "positive" and not value > 0:
        return "a number > 0"
    if check == "nonnegative" and not value >= 0:
        return "a number >= 0"
    return None


def plain(value: Any, hint: Any = None) -> Any:
    """A field's value as plain JSON-able data: tuples as lists, tables (``hint`` a table type) as dicts."""
    if hint == NumberTable:
        return {name: v for name, v in value}
    if hint == RangeTable:
        return {name: [low, high] for name, low, high in value}
    if isinstance(value, tuple):
        return list(value)
    return value


@functools.cache
def field_hints(cls: type) -> dict[str, Any]:
    """The resolved type annotations of a section class's fields (cached)."""
    return typing.get_type_hints(cls)


def section_dict(section: Any) -> dict[str, Any]:
    """A section dataclass as plain data (its ``kind`` first, for a section chosen by kind)."""
    out: dict[str, Any] = {}
    kind = getattr(type(section), "kind", None)
    if isinstance(kind, str):
        out["kind"] = kind
    hints = field_hints(type(section))
    for f in dataclasses.fields(section):
        out[f.name] = plain(getattr(section, f.name), hints[f.name])
    return out
