"""Case keys of an ensemble file: the dotted keys of ``--set``, with ``[i]`` to index an array
of tables (``physics.K``, ``initial.phi``, ``initial.region[0].h_m``); reading and setting
them in a raw case dict, and ``section.key=value`` assignments.
"""
from __future__ import annotations

import re

from dilaflow.case.load import toml_value
from dilaflow.errors import CaseError, DilaflowError, show

KEY_PART = re.compile(r"([A-Za-z0-9_-]+)(?:\[(\d+)\])?")


def split_key(key: str) -> list:
    """``initial.region[0].h_m`` -> ["initial", "region", 0, "h_m"]."""
    parts: list = []
    for text in key.split("."):
        m = KEY_PART.fullmatch(text.strip())
        if m is None:
            raise ValueError(key)
        parts.append(m.group(1))
        if m.group(2) is not None:
            parts.append(int(m.group(2)))
    return parts


def get_key(raw: dict, key: str):
    node = raw
    for part in split_key(key):
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            return None
    return node


def set_key(raw: dict, key: str, value) -> None:
    """Set ``key`` in ``raw`` (tables created as needed; arrays of tables must exist)."""
    parts = split_key(key)
    node = raw
    for depth, part in enumerate(parts[:-1]):
        where = key_prefix(parts[:depth + 1])
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                raise CaseError(where, "no such entry in the base case")
            node = node[part]
        else:
            if not isinstance(node, dict):
                raise CaseError(where, "is not a table")
            node = node.setdefault(part, {})
    last = parts[-1]
    if isinstance(last, int):
        raise CaseError(key, "must name a key, not an array entry")
    if not isinstance(node, dict):
        raise CaseError(key, "its parent is not a table")
    node[last] = value


def key_prefix(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def parse_assignment(text: str) -> tuple[str, object]:
    key, sep, raw = str(text).partition("=")
    if not sep or not key.strip():
        raise DilaflowError(f"ensemble.set: {show(text)}: expected section.key=value")
    return key.strip(), toml_value(raw)

