"""Case files: read TOML, apply ``--set`` overrides, validate, build a :class:`Case`; write
a resolved case back as TOML.

``load_case(path)`` is the only way in: :func:`~dilaflow.case.validate.validate` checks
everything before any numerical work and stops at the first problem with a one-line
:class:`~dilaflow.errors.CaseError` that names the key, the value and what is allowed;
:func:`~dilaflow.case.build.build_case` builds the :class:`~dilaflow.case.build.Case`.
``Case.resolved`` is the fully resolved case (defaults filled) as a plain nested dict;
:func:`dump_toml` writes it back as TOML that loads again. The schema itself is data in
:mod:`dilaflow.case.schema`; docs/case-format.md documents it.
"""
from __future__ import annotations

import tomllib
from dataclasses import replace
from pathlib import Path

from dilaflow.case import schema as S
from dilaflow.case.build import Case, build_case
from dilaflow.case.keys import NAME_PATTERN
from dilaflow.case.validate import validate
from dilaflow.errors import CaseError, DilaflowError, show


# ------------------------------------------------------------------------- reading
def read_toml(path) -> dict:
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DilaflowError(f"{path}: no such case file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DilaflowError(f"{path}: cannot read case file ({exc})") from None
    text = text.removeprefix("\ufeff")       # a UTF-8 byte order mark (Windows editors)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DilaflowError(f"{path}: TOML syntax error: {exc}") from None


def parse_override(text: str) -> tuple[list[str], object]:
    """``section.key=value`` -> (path, value); the value is read as TOML, else as a string."""
    key, sep, raw = text.partition("=")
    path = key.strip().split(".")
    if not sep or not all(p.strip() for p in path):
        raise CaseError("--set", "expected section.key=value", text)
    return [p.strip() for p in path], toml_value(raw)


def toml_value(text: str):
    """``text`` read as a TOML value, else as a string (stripped)."""
    try:
        return tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        return text.strip()


# Tables whose keys exist only under a choice of a sibling key (law, kind): a --set of that
# choice drops the file's keys of the old choice (``--set physics.p_eq.law=power`` removes
# ``lambda``), unless they are themselves set.
SWITCHED = {"physics.p_eq": S.P_EQ, "physics.drag": S.DRAG, "bed": S.BED_2D | S.BED}


def apply_overrides(raw: dict, overrides) -> dict:
    """Set each ``section.key=value`` in ``raw`` (in place), creating tables as needed."""
    parsed = [parse_override(text) for text in overrides]
    given = {".".join(path) for path, _ in parsed}
    for path, value in parsed:
        table = raw
        for depth, name in enumerate(path[:-1]):
            table = table.setdefault(name, {})
            if not isinstance(table, dict):
                raise CaseError(".".join(path[:depth + 1]), "is not a table: cannot --set "
                                "inside it", None if isinstance(table, list) else table)
        table[path[-1]] = value
        drop_switched_keys(table, ".".join(path[:-1]), ".".join(path), value, given)
    return raw


def drop_switched_keys(table: dict, prefix: str, key: str, value, given) -> None:
    spec = SWITCHED.get(prefix, {})
    for name in list(table):
        only = getattr(spec.get(name), "only", ())
        if only and only[0] == key and value not in only[1] and f"{prefix}.{name}" not in given:
            del table[name]


def load_case(path, overrides=()) -> Case:
    """Read, override, validate and build a case; a DilaflowError (one line) on any
    problem."""
    source = str(path)
    try:
        raw = apply_overrides(read_toml(path), overrides)
        resolved = validate(raw, Path(path).resolve().parent)
        case = build_case(resolved, source)
        return replace(case, overrides=tuple(overrides))
    except CaseError as exc:
        raise exc.with_source(source) from None

# ---------------------------------------------------------------------- TOML writing
def dump_toml(resolved: dict) -> str:
    """The resolved case as TOML (tables, arrays of tables, scalars, lists of numbers)."""
    lines: list[str] = []
    write_table(lines, "", resolved)
    return "\n".join(lines).strip() + "\n"


def write_table(lines: list, prefix: str, table: dict, header: str | None = None) -> None:
    scalars = {k: v for k, v in table.items() if not is_subtable(v)}
    if header or (prefix and scalars):
        lines += ["", header or f"[{prefix}]"]
    lines += [f"{toml_key(k)} = {show(v)}" for k, v in scalars.items()]
    for k, v in table.items():
        path = f"{prefix}.{toml_key(k)}" if prefix else toml_key(k)
        if isinstance(v, dict):
            write_table(lines, path, v)
        elif is_subtable(v):
            for item in v:
                write_table(lines, path, item, header=f"[[{path}]]")


def is_subtable(v) -> bool:
    return isinstance(v, dict) or (isinstance(v, list) and bool(v) and isinstance(v[0], dict))


def toml_key(k: str) -> str:
    return k if NAME_PATTERN.fullmatch(k) and "." not in k else show(k)
