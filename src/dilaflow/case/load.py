"""Case files: read TOML, apply ``--set`` overrides, validate (:mod:`dilaflow.case.validate`),
build a :class:`Case` (``load_case``, the only way in); write a resolved case back as TOML
(:func:`dump_toml`, docs/case-format.md, "The resolved case")."""
from __future__ import annotations

import re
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


def parse_override(text: str, where: str = "--set") -> tuple[str, object]:
    """``section.key=value`` -> (key, value); the value is read as TOML, else as a string.
    A key indexes an array of tables with ``[i]``: ``initial.region[0].h_m``."""
    key, sep, raw = str(text).partition("=")
    try:
        key = key_path(split_key(key))
    except ValueError:
        sep = ""
    if not sep:
        raise CaseError(where, "expected section.key=value", text)
    try:
        return key, tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        return key, raw.strip()


KEY_PART = re.compile(r"([A-Za-z0-9_-]+)(?:\[(\d+)\])?")


def split_key(key: str) -> list:
    """``initial.region[0].h_m`` -> ["initial", "region", 0, "h_m"] (ValueError: no key)."""
    parts: list = []
    for text in key.split("."):
        m = KEY_PART.fullmatch(text.strip())
        if m is None:
            raise ValueError(key)
        parts.append(m.group(1))
        if m.group(2) is not None:
            parts.append(int(m.group(2)))
    return parts


def key_path(parts) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in parts).lstrip(".")


def get_key(raw: dict, key: str):
    """The value at ``key`` in ``raw`` (None where there is none)."""
    node = raw
    for part in split_key(key):
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            return None
    return node


def set_key(raw: dict, key: str, value) -> dict:
    """Set ``key`` in ``raw`` (tables created as needed, array entries must exist); returns
    the table that holds it."""
    parts = split_key(key)
    if isinstance(parts[-1], int):
        raise CaseError(key, "must name a key, not an array entry")
    node = raw
    for depth, part in enumerate(parts):
        if isinstance(part, int) and not (isinstance(node, list) and part < len(node)):
            raise CaseError(key_path(parts[:depth + 1]), "no such entry")
        if isinstance(part, str) and not isinstance(node, dict):
            raise CaseError(key_path(parts[:depth]), "is not a table: cannot --set inside "
                            "it", None if isinstance(node, list) else node)
        if depth < len(parts) - 1:
            node = node[part] if isinstance(part, int) else node.setdefault(part, {})
    node[parts[-1]] = value
    return node


# Tables whose keys exist only under a choice of a sibling key (law, kind): a --set of that
# choice drops the file's keys of the old choice (``--set physics.p_eq.law=power`` removes
# ``lambda``), unless they are themselves set.
SWITCHED = {"physics.p_eq": S.P_EQ, "physics.drag": S.DRAG, "bed": S.BED_2D | S.BED}


def apply_overrides(raw: dict, overrides) -> dict:
    """Set each ``section.key=value`` in ``raw`` (in place), creating tables as needed."""
    parsed = [parse_override(text) for text in overrides]
    given = {key for key, _ in parsed}
    for key, value in parsed:
        table = set_key(raw, key, value)
        drop_switched_keys(table, key.rpartition(".")[0], key, value, given)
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
