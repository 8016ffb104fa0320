"""Problem files: read, validate and write a :class:`~isolator_opt.parameters.Problem`.

A problem file is TOML with one table per section of
:class:`~isolator_opt.parameters.Problem` and the same key names as the fields
of the section dataclasses, all in SI units::

    [isolator]
    stiffness = 2e6
    damping_law = "quadratic"

    [payout]
    release_velocity_m_per_min = 4.0

The only non-SI keys accepted are those that carry their unit in their name
(:data:`UNIT_ALIASES`, e.g. ``release_velocity_m_per_min``); giving such a key
and its SI key together is an error.

Everything is validated before a :class:`Problem` is returned: unknown
sections and keys (with the nearest valid name suggested), value types (from
the dataclass annotations), the per-field checks in the field metadata (see
:func:`isolator_opt.parameters.check_value`), and the cross-field rules
(consistent ``sea`` harmonics lists, a ``payout`` schedule starting at 0,
``solver.output_interval < solver.duration``, and no key set that the chosen
``kind`` does not use). Every failure is a
:class:`~isolator_opt.errors.ProblemError` naming the source (file, ``--set``
or ``<dict>``), the dotted key and what is allowed.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
import tomllib
import typing
from collections.abc import Mapping, Sequence
from functools import cache
from typing import Any, NamedTuple

from ..errors import ProblemError
from .parameters import GRAVITY, M_PER_MIN, Problem, check_value

__all__ = [
    "KIND_FIELDS",
    "UNIT_ALIASES",
    "UnitAlias",
    "describe_keys",
    "load_problem",
    "parse_override",
    "problem_from_dict",
    "problem_to_toml",
]

OVERRIDE_SOURCE = "--set"
"""The ``source`` of errors in command-line overrides."""


class UnitAlias(NamedTuple):
    """A key named with its non-SI unit, standing for an SI field.

    Attributes
    ----------
    field : str
        The SI field it sets.
    factor : float
        SI value per unit of the alias (the SI value is ``value * factor``).
    unit : str
        The alias's unit, for help texts.
    """

    field: str
    factor: float
    unit: str


UNIT_ALIASES: dict[str, dict[str, UnitAlias]] = {
    "payout": {
        "release_velocity_m_per_min": UnitAlias("release_velocity", M_PER_MIN, "m/min"),
        "velocities_m_per_min": UnitAlias("velocities", M_PER_MIN, "m/min"),
    },
    "optimize": {
        "accel_limit_g": UnitAlias("accel_limit", GRAVITY, "g"),
        "winch_speed_min_m_per_min": UnitAlias("winch_speed_min", M_PER_MIN, "m/min"),
        "winch_speed_max_m_per_min": UnitAlias("winch_speed_max", M_PER_MIN, "m/min"),
    },
}
"""Non-SI keys accepted per section: alias key -> (SI field, factor, unit)."""

KIND_FIELDS: dict[str, dict[str, tuple[str, ...]]] = {
    "sea": {
        "sinusoid": ("amplitude", "frequency", "phase"),
        "harmonics": ("amplitudes", "frequencies", "phases"),
        "calm": (),
    },
    "payout": {
        "constant": ("release_velocity", "ramp_time"),
        "schedule": ("times", "velocities"),
    },
}
"""Per section with a ``kind``: the kind-specific fields each kind uses.

A field listed under some kind may be set only when ``kind`` is one that
lists it (an empty list ``[]`` is always accepted, it states "none"). Fields
not listed anywhere (such as ``kind``) are always allowed.
"""


# --------------------------------------------------------------------------- tables


@cache
def _section_classes() -> dict[str, type]:
    hints = typing.get_type_hints(Problem)
    return {f.name: hints[f.name] for f in dataclasses.fields(Problem)}


@cache
def _fields(section: str) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(_section_classes()[section])}


@cache
def _hints(section: str) -> dict[str, Any]:
    return typing.get_type_hints(_section_classes()[section])


@cache
def _defaults(section: str) -> Any:
    return _section_classes()[section]()


def _keys(section: str) -> list[str]:
    """Every key accepted in ``section``: the fields, then the unit aliases."""
    return [*_fields(section), *UNIT_ALIASES.get(section, {})]


def _field_of(section: str, key: str) -> tuple[str, float] | None:
    """(SI field, factor) that ``key`` sets in ``section``, or None if unknown."""
    if key in _fields(section):
        return key, 1.0
    alias = UNIT_ALIASES.get(section, {}).get(key)
    return (alias.field, alias.factor) if alias else None


def _kind_users(section: str, field: str) -> list[str]:
    return [kind for kind, used in KIND_FIELDS.get(section, {}).items() if field in used]


def _is_kind_specific(section: str, field: str) -> bool:
    return bool(_kind_users(section, field))


def _keys_for_kind(section: str, kind: str) -> list[str]:
    """The keys of ``section`` that may be set with ``kind``."""
    used = KIND_FIELDS[section][kind]
    keys = []
    for key in _keys(section):
        field = _field_of(section, key)[0]  # type: ignore[index]
        if field in used or not _is_kind_specific(section, field):
            keys.append(key)
    return keys


# --------------------------------------------------------------------------- checks


def _unknown(source: str, dotted: str, word: str, candidates: Sequence[str], what: str) -> ProblemError:
    close = difflib.get_close_matches(word, list(candidates), n=1)
    reason = f"unknown {what}" + (f"; did you mean {close[0]!r}?" if close else "")
    return ProblemError(source, dotted, reason, ", ".join(candidates))


def _resolve(source: str, section: str, key: str) -> tuple[str, float]:
    """(SI field, factor) for ``section.key``; ProblemError if the key is unknown."""
    found = _field_of(section, key)
    if found is None:
        raise _unknown(source, f"{section}.{key}", key, _keys(section), "key")
    return found


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _coerce(source: str, dotted: str, hint: Any, value: Any) -> Any:
    """``value`` converted to the annotated type ``hint``, or ProblemError.

    float: int or float (not bool); int: int, or a float with an integral
    value (3.0 -> 3); bool: bool only; str: str only; tuple[float, ...]: an
    array (list or tuple) of numbers, stored as a tuple of float; tuple[str, ...]:
    an array of strings.
    """
    expected: str
    if hint is float:
        expected = "a number"
        if _is_number(value):
            try:
                return float(value)
            except OverflowError:
                expected = "a finite number"
    elif hint is bool:
        expected = "true or false"
        if isinstance(value, bool):
            return value
    elif hint is int:
        expected = "an integer"
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
    elif hint is str:
        expected = "a string"
        if isinstance(value, str):
            return value
    elif typing.get_origin(hint) is tuple and typing.get_args(hint) == (float, ...):
        expected = "a list of numbers"
        if isinstance(value, (list, tuple)) and all(_is_number(v) for v in value):
            try:
                return tuple(float(v) for v in value)
            except OverflowError:
                expected = "a list of finite numbers"
    elif typing.get_origin(hint) is tuple and typing.get_args(hint) == (str, ...):
        expected = "a list of strings"
        if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
            return tuple(value)
    else:  # pragma: no cover - a field type the loader does not know yet
        raise TypeError(f"{dotted}: unsupported field annotation {hint!r}")
    raise ProblemError(source, dotted, f"expected {expected}, got {value!r} ({type(value).__name__})", expected)


def _check_entry(source: str, section: str, key: str, raw: Any) -> tuple[str, Any]:
    """Resolve, type-convert, unit-convert and value-check one ``section.key = raw``.

    Returns the SI field name and its SI value.
    """
    dotted = f"{section}.{key}"
    field, factor = _resolve(source, section, key)
    value = _coerce(source, dotted, _hints(section)[field], raw)
    if factor != 1.0:
        value = tuple(v * factor for v in value) if isinstance(value, tuple) else value * factor
    problem = check_value(_fields(section)[field].metadata["check"], value)
    if problem is not None:
        raise ProblemError(source, dotted, f"must be {problem}, got {raw!r}", problem)
    return field, value


def _build(data: Any, source: str, origins: Mapping[tuple[str, str], str] | None = None) -> Problem:
    """Validate raw problem data and build the Problem.

    ``origins`` maps ``(section, key)`` as written to the source of that entry
    when it is not ``source`` (``"--set"`` for overrides).
    """
    origins = origins or {}
    sections = _section_classes()
    if not isinstance(data, Mapping):
        raise ProblemError(source, "", f"expected a table of sections, got {type(data).__name__}")

    values: dict[str, dict[str, Any]] = {name: {} for name in sections}
    written: dict[tuple[str, str], str] = {}  # (section, field) -> key as written

    def origin(section: str, key: str) -> str:
        return origins.get((section, key), source)

    for name, table in data.items():
        name = str(name)
        if name not in sections:
            raise _unknown(source, name, name, list(sections), "section")
        if not isinstance(table, Mapping):
            raise ProblemError(
                source, name, f"expected a table [{name}], got {table!r} ({type(table).__name__})", f"[{name}]"
            )
        for key, raw in table.items():
            key = str(key)
            src = origin(name, key)
            field, value = _check_entry(src, name, key, raw)
            if (name, field) in written:
                first = written[(name, field)]
                raise ProblemError(
                    src,
                    f"{name}.{key}",
                    f"sets {name}.{field} already given as {name}.{first}; give only one of them",
                    f"{first} or {key}, not both",
                )
            values[name][field] = value
            written[(name, field)] = key

    def locate(section: str, field: str) -> tuple[str, str]:
        """Source and dotted key (as written) to blame for ``section.field``."""
        if (section, field) in written:
            key = written[(section, field)]
            return origin(section, key), f"{section}.{key}"
        if (section, "kind") in written:
            return origin(section, "kind"), f"{section}.{field}"
        return source, f"{section}.{field}"

    # keys that the chosen kind does not use
    for section, kinds in KIND_FIELDS.items():
        kind = values[section].get("kind", getattr(_defaults(section), "kind"))
        used = kinds[kind]
        for field in _fields(section):
            if field in used or not _is_kind_specific(section, field) or (section, field) not in written:
                continue
            value = values[section][field]
            if isinstance(value, tuple) and not value:
                continue  # "none": harmless with any kind
            src, dotted = locate(section, field)
            users = " or ".join(repr(k) for k in _kind_users(section, field))
            raise ProblemError(
                src,
                dotted,
                f"is used only with {section}.kind = {users}, not with {section}.kind = {kind!r}; remove it",
                ", ".join(_keys_for_kind(section, kind)),
            )

    problem = Problem(**{name: cls(**values[name]) for name, cls in sections.items()})

    # cross-field rules
    sea = problem.sea
    if sea.kind == "harmonics":
        names = ("amplitudes", "frequencies", "phases")
        lengths = [len(getattr(sea, n)) for n in names]
        for n, length in zip(names, lengths):
            if length == 0:
                src, dotted = locate("sea", n)
                raise ProblemError(
                    src, dotted, "must be a non-empty list with sea.kind = 'harmonics'", "a non-empty list"
                )
        for n, length in zip(names, lengths):
            if length != lengths[0]:
                src, dotted = locate("sea", n)
                got = ", ".join(f"{m} {k}" for m, k in zip(names, lengths))
                raise ProblemError(
                    src,
                    dotted,
                    f"sea.amplitudes, sea.frequencies and sea.phases must have equal lengths, got {got}",
                    "lists of equal length",
                )

    payout = problem.payout
    if payout.kind == "schedule":
        for n in ("times", "velocities"):
            if not getattr(payout, n):
                src, dotted = locate("payout", n)
                raise ProblemError(
                    src, dotted, "must be a non-empty list with payout.kind = 'schedule'", "a non-empty list"
                )
        if len(payout.velocities) != len(payout.times):
            src, dotted = locate("payout", "velocities")
            raise ProblemError(
                src,
                dotted,
                f"must have as many entries as payout.times ({len(payout.times)}), got {len(payout.velocities)}",
                "a list as long as payout.times",
            )
        if payout.times[0] != 0.0:
            src, dotted = locate("payout", "times")
            raise ProblemError(src, dotted, f"must start at 0, got {payout.times[0]!r}", "a first entry of 0")

    solver = problem.solver
    if not solver.output_interval < solver.duration:
        src, dotted = locate("solver", "output_interval")
        raise ProblemError(
            src,
            dotted,
            f"must be < solver.duration ({solver.duration!r} s), got {solver.output_interval!r}",
            "a number < solver.duration",
        )
    return problem


# --------------------------------------------------------------------------- public API


def problem_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Problem:
    """Validate problem data (as parsed from TOML) and build the Problem.

    Parameters
    ----------
    data : Mapping
        ``{section: {key: value}}`` with the sections and keys of a problem
        file (SI keys or the unit-named aliases of :data:`UNIT_ALIASES`).
        Lists may be lists or tuples. Sections missing from ``data`` take the
        dataclass defaults, as do keys missing from a section. (The shipped
        ``problems/paper.toml`` writes every value explicitly, so that it does
        not depend on these defaults.)
    source : str, optional
        Where ``data`` came from, used in error messages.

    Returns
    -------
    Problem
        The validated problem, SI units.

    Raises
    ------
    ProblemError
        For an unknown section or key, a value of the wrong type, a value that
        fails its field check, an SI key given together with its unit alias,
        a key the section's ``kind`` does not use, or a broken cross-field
        rule (see the module docstring).

    Notes
    -----
    ``Problem.to_dict()`` reads back through this function only when it
    carries no key that its ``kind`` does not use (true for the defaults);
    :func:`problem_to_toml` always writes a readable file.
    """
    return _build(data, source)


def parse_override(text: str) -> tuple[str, str, Any]:
    """Split a command-line override ``section.key=value``.

    Parameters
    ----------
    text : str
        E.g. ``"isolator.stiffness=2e5"``, ``"isolator.damping_law=linear"``
        or ``"sea.amplitudes=[0.2, 0.1]"``. Whitespace around the name and the
        value is ignored.

    Returns
    -------
    section : str
    key : str
        As written (it may be a unit alias such as
        ``release_velocity_m_per_min``).
    value : Any
        The value parsed as a TOML value (``tomllib.loads("v = " + value)``);
        if that fails, the bare text as a string, so that strings need no
        quotes. The value's type and range are checked later, when the
        problem is built.

    Raises
    ------
    ProblemError
        With source ``"--set"``: no ``=``, no section, or an unknown section
        or key (the nearest valid name is suggested).
    """
    name, sep, value_text = text.partition("=")
    name = name.strip()
    example = "section.key=value, e.g. isolator.stiffness=2e5"
    if not sep:
        raise ProblemError(OVERRIDE_SOURCE, name, f"malformed override {text!r}; expected {example}", example)
    sections = list(_section_classes())
    section, dot, key = name.partition(".")
    section, key = section.strip(), key.strip()
    if not dot:
        everywhere = [f"{s}.{k}" for s in sections for k in _keys(s)]
        matches = [d for d in everywhere if d.split(".", 1)[1] == name]
        if not matches:
            close = difflib.get_close_matches(name, {d.split(".", 1)[1] for d in everywhere}, n=1)
            matches = [d for d in everywhere if close and d.split(".", 1)[1] == close[0]]
        hint = f"; did you mean {' or '.join(repr(m) for m in matches)}?" if matches else ""
        raise ProblemError(
            OVERRIDE_SOURCE,
            name,
            f"no section in {text!r}; expected {example}{hint}",
            "sections " + ", ".join(sections),
        )
    if section not in sections:
        raise _unknown(OVERRIDE_SOURCE, name, section, sections, "section")
    _resolve(OVERRIDE_SOURCE, section, key)
    return section, key, _parse_value(value_text.strip())


def _parse_value(text: str) -> Any:
    try:
        parsed = tomllib.loads("v = " + text)
    except tomllib.TOMLDecodeError:
        return text
    return parsed["v"] if set(parsed) == {"v"} else text


def load_problem(path: str | os.PathLike[str], overrides: Sequence[str] = ()) -> Problem:
    """Read a TOML problem file, apply ``--set`` overrides, validate and build.

    Parameters
    ----------
    path : str or path-like
        The problem file. It is named in every error message as given. A
        top-level ``extends = "base.toml"`` (relative to the file) starts
        from that file's values and changes only what this file sets (errors
        in the base's entries name the base).
    overrides : sequence of str, optional
        ``section.key=value`` strings (see :func:`parse_override`), applied in
        order after the file; an override replaces the file's value of the
        same field however it was spelled (SI key or unit alias), and a later
        override replaces an earlier one.

    Returns
    -------
    Problem
        The validated problem, SI units. Sections and keys missing from the
        file take the dataclass defaults (see :func:`problem_from_dict`).

    Raises
    ------
    ProblemError
        If the file cannot be read or is not valid TOML (the message carries
        tomllib's text with line and column), an override is malformed, or
        anything fails validation (see :func:`problem_from_dict`). Errors in
        the file's entries have the file as source, errors in overrides
        ``"--set"``. Nothing is returned unless everything is valid.

    Notes
    -----
    When an override changes a section's ``kind`` (e.g.
    ``--set payout.kind=schedule``), the file's entries that only the file's
    own kind uses (here ``release_velocity``, ``ramp_time``) are checked on
    their own and then dropped, so a file that writes every key can still be
    switched to another kind from the command line. Entries set by ``--set``
    are never dropped: an override the final kind does not use is an error.
    """
    source = os.fsdecode(os.fspath(path))
    merged, origins = _read_with_base(source, ())
    parsed = [parse_override(text) for text in overrides]

    for section, key, value in parsed:
        table = merged.setdefault(section, {})
        if not isinstance(table, dict):
            raise ProblemError(
                source, section, f"expected a table [{section}], got {table!r} ({type(table).__name__})", f"[{section}]"
            )
        field = _field_of(section, key)[0]  # type: ignore[index]  # parse_override checked the key
        if field == "kind" and section in KIND_FIELDS:
            _drop_for_new_kind(source, section, table, origins, value)
        _set_entry(table, section, key, value, origins)
        origins[(section, key)] = OVERRIDE_SOURCE
    return _build(merged, source, origins)


EXTENDS_KEY = "extends"
"""Top-level key of a problem file naming a base problem file (relative to it) whose values it changes."""


def _read_toml(source: str) -> dict[str, Any]:
    try:
        with open(source, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemError(source, "", f"invalid TOML: {exc}") from exc
    except OSError as exc:
        raise ProblemError(source, "", f"cannot read the problem file: {exc.strerror or exc}") from exc


def _read_with_base(source: str, chain: tuple[str, ...]) -> tuple[dict[str, Any], dict[tuple[str, str], str]]:
    """The file's tables merged over those of its ``extends`` base, and the origin of every base entry.

    An entry of the file replaces the base's entry for the same field however
    either is spelled, and a ``kind`` the file changes drops the base's
    entries that only the base's kind uses.
    """
    data = _read_toml(source)
    base_name = data.pop(EXTENDS_KEY, None)
    merged: dict[str, Any] = {name: dict(t) if isinstance(t, Mapping) else t for name, t in data.items()}
    if base_name is None:
        return merged, {}
    if not isinstance(base_name, str):
        raise ProblemError(
            source, EXTENDS_KEY, f"expected a file name, got {base_name!r}", "a path relative to this file"
        )
    base_path = os.path.join(os.path.dirname(source), base_name)
    if os.path.abspath(base_path) in chain + (os.path.abspath(source),):
        raise ProblemError(
            source, EXTENDS_KEY, f"{base_name!r} extends itself (a cycle)", "a file that does not lead back here"
        )
    base, origins = _read_with_base(base_path, chain + (os.path.abspath(source),))
    for key in {(sec, k) for sec, t in base.items() if isinstance(t, Mapping) for k in t}:
        origins.setdefault(key, base_path)
    for section, table in merged.items():
        if not isinstance(table, Mapping) or not isinstance(base.get(section), dict):
            base[section] = table
            continue
        target = base[section]
        if section in KIND_FIELDS and "kind" in table:
            _drop_for_new_kind(base_path, section, target, origins, table["kind"])
        for key, value in table.items():
            _set_entry(target, section, str(key), value, origins)
            origins.pop((section, str(key)), None)
    return base, origins


def _set_entry(table: dict[str, Any], section: str, key: str, value: Any, origins: dict[tuple[str, str], str]) -> None:
    """Set ``table[key]``, removing the entry of the same field under another spelling (SI key or alias)."""
    found = _field_of(section, key)
    if found is not None:
        for other in list(table):
            other_field = _field_of(section, str(other))
            if other != key and other_field is not None and other_field[0] == found[0]:
                del table[other]
                origins.pop((section, str(other)), None)
    table[key] = value


def _drop_for_new_kind(
    source: str, section: str, table: dict[str, Any], origins: Mapping[tuple[str, str], str], new_kind: Any
) -> None:
    """Drop the entries used only by the table's own kind when ``--set`` or an extending file switches kind."""
    kinds = KIND_FIELDS[section]
    if not isinstance(new_kind, str) or new_kind not in kinds:
        return  # the bad kind is reported when the problem is built
    old_kind = table.get("kind", getattr(_defaults(section), "kind"))
    if origins.get((section, "kind")) == OVERRIDE_SOURCE or not isinstance(old_kind, str) or old_kind not in kinds:
        return  # only the file's own, valid kind licenses its entries
    for key in list(table):
        key = str(key)
        if origins.get((section, key)) == OVERRIDE_SOURCE:
            continue
        found = _field_of(section, key)
        if found and found[0] in kinds[old_kind] and found[0] not in kinds[new_kind]:
            _check_entry(
                origins.get((section, key), source), section, key, table[key]
            )  # still validate what the file says
            del table[key]


# --------------------------------------------------------------------------- writing


def _toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(value: Any) -> str:
    """A TOML value: bools lowercase, ints, floats by repr, quoted strings, arrays."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # 'inf', '-inf', 'nan', '1e-05' are all TOML floats
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} ({type(value).__name__}) as TOML")


def _meaning(section: str, field: dataclasses.Field) -> str:
    meta = field.metadata
    text = meta["doc"]
    if isinstance(meta["check"], tuple):
        text += "; one of " + ", ".join(_toml_value(c) for c in meta["check"])
    users = _kind_users(section, field.name)
    if users:
        text += f"; only with {section}.kind = {' or '.join(repr(k) for k in users)}"
    return text


def problem_to_toml(problem: Problem) -> str:
    """The problem as a complete TOML problem file, SI units.

    Every key of every section is written, with its unit and meaning as a
    comment. A kind-specific key that the section's ``kind`` does not use is
    written commented out (it would be rejected), except empty lists, which
    are written as ``[]``; so the defaults produce a file that sets every key.

    Parameters
    ----------
    problem : Problem

    Returns
    -------
    str
        TOML text that :func:`load_problem` reads back to an equal Problem.

    Raises
    ------
    ValueError
        If the problem would not read back equal: it fails validation (e.g.
        built in code with a negative mass), or a key its ``kind`` does not
        use holds a non-default value (which cannot be written).
    """
    lines = ["# isolator_opt problem file: every key, SI units.", ""]
    for section in _section_classes():
        obj = getattr(problem, section)
        doc = (type(obj).__doc__ or "").strip().splitlines()
        if doc:
            lines.append(f"# {doc[0]}")
        lines.append(f"[{section}]")
        kind = getattr(obj, "kind", None)
        used = KIND_FIELDS.get(section, {}).get(kind, ())
        entries = []
        for field in _fields(section).values():
            value = getattr(obj, field.name)
            text = f"{field.name} = {_toml_value(value)}"
            unit = field.metadata["unit"]
            comment = (f"[{unit}] " if unit != "-" else "") + _meaning(section, field)
            if _is_kind_specific(section, field.name) and field.name not in used and value not in ((), []):
                text = "# " + text
                comment += f"; not used with kind = {kind!r}"
            entries.append((text, comment))
        width = max(len(t) for t, _ in entries)
        lines.extend(f"{t:<{width}}  # {c}" for t, c in entries)
        lines.append("")
    text = "\n".join(lines)

    try:
        back = problem_from_dict(tomllib.loads(text), source="<problem_to_toml>")
    except ProblemError as exc:
        raise ValueError(f"the problem cannot be written as a valid problem file: {exc}") from exc
    if back != problem:
        differ = [
            f"{s}.{f}"
            for s in _section_classes()
            for f in _fields(s)
            if getattr(getattr(back, s), f) != getattr(getattr(problem, s), f)
        ]
        raise ValueError(
            "the problem cannot be written so that it reads back equal; "
            f"these values would not survive: {', '.join(differ)} (unused by their kind, or not of the field's type)"
        )
    return text


def describe_keys() -> str:
    """A table of every ``section.key`` with its unit, default and meaning.

    For the command line's help. Unit aliases (:data:`UNIT_ALIASES`) are
    listed after their section's fields.

    Returns
    -------
    str
        Plain-text table, one key per line, with a header line.
    """
    rows = [("key", "unit", "default", "meaning")]
    for section in _section_classes():
        defaults = _defaults(section)
        for field in _fields(section).values():
            rows.append(
                (
                    f"{section}.{field.name}",
                    field.metadata["unit"],
                    _toml_value(getattr(defaults, field.name)),
                    _meaning(section, field),
                )
            )
        for alias, (field_name, factor, unit) in UNIT_ALIASES.get(section, {}).items():
            default = getattr(defaults, field_name)
            if isinstance(default, tuple):
                shown = "[" + ", ".join(f"{v / factor:.10g}" for v in default) + "]"
            else:
                shown = f"{default / factor:.10g}"
            rows.append(
                (
                    f"{section}.{alias}",
                    unit,
                    shown,
                    f"{section}.{field_name} in {unit} (give one or the other, not both)",
                )
            )
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    out = []
    for i, row in enumerate(rows):
        out.append("  ".join(c.ljust(w) for c, w in zip(row[:3], widths)) + "  " + row[3])
        if i == 0:
            out.append("  ".join("-" * w for w in widths) + "  " + "-" * len(row[3]))
    return "\n".join(line.rstrip() for line in out) + "\n"
