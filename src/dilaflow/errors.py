"""Errors a user can fix: each carries one line that names what is wrong and what is allowed
(the command line prints ``error: <message>`` and exits with status 2)."""
from __future__ import annotations

import json


class DilaflowError(Exception):
    """Base of every user-facing error (bad input, unwritable path, a run that cannot go on)."""


_NO_VALUE = object()


class CaseError(DilaflowError):
    """A case file (or a ``--set`` override) is invalid: ``key`` the dotted key, ``value``
    the offending value (if any), ``message`` what is allowed, ``source`` the file."""

    def __init__(self, key: str, message: str, value=_NO_VALUE, source: str | None = None):
        self.key = key
        self.message = message
        self.value = value
        self.source = source
        super().__init__(str(self))

    def with_source(self, source: str) -> "CaseError":
        return CaseError(self.key, self.message, self.value, source)

    def __str__(self) -> str:
        key = shorten(self.key)
        head = key if self.value is _NO_VALUE else f"{key} = {shorten(show(self.value, 6))}"
        body = f"{head}: {self.message}" if head else self.message
        return f"{self.source}: {body}" if self.source else body


class CaseWarning(UserWarning):
    """A valid case that is probably not what was meant (nothing to move, no CRS, ...)."""


class OutputError(DilaflowError):
    """An output file cannot be written or read back."""


class SolverError(DilaflowError, RuntimeError):
    """A valid run that cannot go on (integration failure, exhausted layer): exit status 1."""


class Interrupted(KeyboardInterrupt):
    """The run was stopped by a signal (SIGINT, SIGTERM or SIGHUP); ``signum`` says which."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signum)


def shorten(text: str, limit: int = 80) -> str:
    """``text`` cut to about ``limit`` characters for a message (a 100k-character key): its
    head and its tail, which keeps the name at the end of a long path."""
    if len(text) <= limit:
        return text
    k = limit // 2 - 12
    return f"{text[:k]}...{text[-k:]} ({len(text)} characters)"


def show(value, limit: int | None = None) -> str:
    """A value written the way a TOML file spells it (strings quoted, lists bracketed); lists
    longer than ``limit`` abbreviated (for messages, not for files)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        if limit is not None and len(value) > limit:
            head = ", ".join(show(v) for v in value[:limit - 1])
            return f"[{head}, ..., {show(value[-1])}] ({len(value)} values)"
        return "[" + ", ".join(show(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{...} (a table)"
    return repr(value)
