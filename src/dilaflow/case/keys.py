"""The machinery of the case-file schema: a :class:`Key` per key of a table (kind, default,
range, choices, ``only``: the condition under which it may appear), and :func:`take_table`,
which validates a table against its keys (a one-line CaseError naming key, value and what
is allowed) and returns the resolved values."""
from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from typing import Callable

from dilaflow.errors import CaseError, show

REQUIRED = object()   # no default: the key must be given (when its ``only`` condition holds)
OPTIONAL = object()   # no default: absent stays absent (cross-key rules decide)

NUMBER, INTEGER, STRING, NUMBERS = "a number", "an integer", "a string", "a list of numbers"
STRINGS, BOOLEAN = "a list of strings", "true or false"       # ensemble files


@dataclass(frozen=True)
class Check:
    """A range condition and its wording (``must be > 0``)."""
    ok: Callable[[object], bool]
    text: str


def gt(a):
    return Check(lambda v: v > a, f"must be > {a}")


def ge(a):
    return Check(lambda v: v >= a, f"must be >= {a}")


def open_interval(a, b):
    return Check(lambda v: a < v < b, f"must be in ({a}, {b})")


def half_open(a, b):
    return Check(lambda v: a <= v < b, f"must be in [{a}, {b})")


NAME_PATTERN = re.compile(r"[A-Za-z0-9_.-]+")
NAME = Check(lambda v: NAME_PATTERN.fullmatch(v) is not None,
             "must match [A-Za-z0-9_.-]+ (letters, digits, '_', '.', '-')")


@dataclass(frozen=True)
class Key:
    kind: str
    default: object = REQUIRED
    check: Check | None = None
    choices: tuple = ()
    only: tuple = ()      # (dotted key, allowed values): the key exists only under that setting


def choice(*names, default=REQUIRED, only=()):
    return Key(STRING, default, None, tuple(names), only)


def is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_kind(key: str, value, kind: str):
    """Type check; returns the value normalised (numbers as float)."""
    if kind == STRING and isinstance(value, str):
        return value
    if kind == INTEGER and isinstance(value, int) and not isinstance(value, bool):
        return value
    if kind == NUMBER and is_number(value):
        return check_finite(key, value)
    if kind == NUMBERS and isinstance(value, list) and value and all(map(is_number, value)):
        return [check_finite(key, v, value) for v in value]
    if kind == STRINGS and isinstance(value, list) and all(isinstance(v, str) for v in value):
        return value
    if kind == BOOLEAN and isinstance(value, bool):
        return value
    raise CaseError(key, f"must be {kind}", value)


def check_finite(key: str, v, shown=None) -> float:
    if not math.isfinite(v):
        raise CaseError(key, "must be a finite number", v if shown is None else shown)
    return float(v)


def check_value(key: str, value, spec: Key) -> None:
    if spec.choices and value not in spec.choices:
        raise CaseError(key, "must be one of " + ", ".join(map(show, spec.choices)), value)
    values = value if isinstance(value, list) else [value]
    if spec.check is not None and not all(spec.check.ok(v) for v in values):
        raise CaseError(key, spec.check.text + (" (every entry)" if spec.kind == NUMBERS else ""),
                        value)


def check_increasing(key: str, values) -> None:
    if any(b <= a for a, b in zip(values, values[1:])):
        raise CaseError(key, "must be strictly increasing", values)


def dotted(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def check_no_unknown(prefix: str, table: dict, known) -> None:
    """Every key of ``table`` in ``known``, else the closest known one (or all) named."""
    for name in table:
        if name not in known:
            close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
            hint = f"; did you mean {show(close[0])}?" if close else \
                "; allowed here: " + ", ".join(sorted(known))
            raise CaseError(dotted(prefix, name), "unknown key" + hint)


def as_table(key: str, value) -> dict:
    if not isinstance(value, dict):
        raise CaseError(key, "must be a table ([" + key + "])", value)
    return value


def array_of_tables(key: str, value) -> list:
    if not isinstance(value, list):
        raise CaseError(key, f"must be an array of tables ([[{key}]])", value)
    return value


def take_key(key: str, table: dict, name: str, spec: Key, context: dict):
    """Resolve one key: presence rules, type, choices, range. Returns the value or OPTIONAL."""
    applies = not spec.only or context.get(spec.only[0]) in spec.only[1]
    if name not in table:
        if spec.default is REQUIRED and applies:
            raise CaseError(key, f"required key missing ({spec.kind})")
        return spec.default if applies and spec.default is not REQUIRED else OPTIONAL
    value = check_kind(key, table[name], spec.kind)
    if not applies:
        path, allowed = spec.only
        raise CaseError(key, f"only used with {path} = " + " or ".join(map(show, allowed)),
                        table[name])
    check_value(key, value, spec)
    return value


def take_table(prefix: str, table: dict, spec: dict, context: dict, children=()) -> dict:
    """Validate ``table`` (the TOML table at ``prefix``) against ``spec``; ``context``: the
    dotted keys resolved so far (read by ``Key.only``, extended here); ``children``: the
    sub-tables allowed inside."""
    check_no_unknown(prefix, table, list(spec) + list(children))
    out = {}
    for name, key_spec in spec.items():
        key = dotted(prefix, name)
        value = take_key(key, table, name, key_spec, context)
        if value is not OPTIONAL:
            out[name] = value
            context[key] = value
    return out
