"""Progress reporting for runs: a rich bar over simulated time, shown only when useful.

Solvers call ``progress(t)`` now and then. :class:`ProgressBar` shows nothing for the first
``delay`` seconds of wall time (short runs stay silent) and nothing at all unless both stdout
and stderr are terminals (pipes, files and CI logs get no escape codes).
"""
from __future__ import annotations

import sys
import time
from typing import Callable

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, \
    TimeRemainingColumn


def terminal_attached() -> bool:
    return sys.stdout.isatty() and sys.stderr.isatty()


class NullProgress:
    """Context manager forwarding ``progress(t)`` to a callable (or to nothing)."""

    def __init__(self, callback: Callable[[float], None] | None):
        self.callback = callback

    def __call__(self, t: float) -> None:
        if self.callback is not None:
            self.callback(t)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        pass


class CompileNotice:
    """The first run of a dimension on a machine compiles its kernels (minutes, silently):
    say so in one line before, with a spinner on a terminal until the solver first reports.
    ``needed`` comes from :func:`kernels_compiled`; :func:`mark_compiled` marks them compiled."""

    def __init__(self, dimension: int, needed: bool, *, console: Console | None = None,
                 enabled: bool | None = None):
        self.dimension, self.needed = dimension, needed
        self.console = console or Console(stderr=True)
        self.enabled = terminal_attached() if enabled is None else enabled
        self.status = None

    @property
    def line(self) -> str:
        return ("compiling the solver kernels for this machine, once: about "
                f"{compile_seconds(self.dimension)} s (more on a busy machine)")

    def start(self) -> None:
        if not self.needed:
            return
        if self.enabled:
            self.status = self.console.status(self.line, spinner="dots")
            self.status.start()
        else:
            print(self.line, file=sys.stderr, flush=True)

    def stop(self) -> None:
        if self.status is not None:
            self.status.stop()
            self.console.print(self.line + ": done")
            self.status = None


# cold compile on a quiet 2-core machine (docs/performance.md, "First run": 2D with its
# helper measured, 1D and 2D alone estimated from same-sitting ratios to the kernels of
# the last measurement); a first 2D run compiles in two processes where it can
# (solvers/warm2d.py), else alone
COMPILE_SECONDS = {0: 30, 1: 110, 2: 60}
COMPILE_SECONDS_ALONE_2D = 125


def compile_seconds(dimension: int) -> int:
    if dimension == 2:
        from dilaflow.solvers.warm2d import Helper
        if not Helper.useful():
            return COMPILE_SECONDS_ALONE_2D
    return COMPILE_SECONDS[dimension]


def compiled_marker(dimension: int):
    """A file that says the kernels of ``dimension`` are in numba's cache for the current
    sources (dilaflow.jit's stamp)."""
    import os
    from pathlib import Path
    from dilaflow import jit
    base = os.environ.get("NUMBA_CACHE_DIR")
    folder = Path(base) if base else jit.PACKAGE / "__pycache__"
    return folder / f"dilaflow-kernels-{dimension}d-{jit.StampedLocator.STAMP[:16]}"


def kernels_compiled(dimension: int) -> bool:
    return compiled_marker(dimension).exists()


def mark_compiled(dimension: int) -> None:
    marker = compiled_marker(dimension)
    try:
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.touch()
    except OSError:
        pass


class ProgressBar:
    """``progress(t)`` for a run to ``t_end``; a bar on stderr after ``delay`` seconds."""

    def __init__(self, t_end: float, label: str = "run", *, delay: float = 1.0,
                 enabled: bool | None = None, console: Console | None = None):
        self.t_end = float(t_end)
        self.label = label
        self.delay = delay
        self.enabled = terminal_attached() if enabled is None else enabled
        self.console = console or Console(stderr=True)
        self.started_at = time.monotonic()
        self.bar: Progress | None = None
        self.task = None

    def __call__(self, t: float) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            if time.monotonic() - self.started_at < self.delay:
                return
            self.start()
        self.bar.update(self.task, completed=min(float(t), self.t_end))

    def start(self) -> None:
        self.bar = Progress(TextColumn("{task.description}"), BarColumn(),
                            TextColumn("t = {task.completed:.4g} / {task.total:.4g} s"),
                            TimeElapsedColumn(), TimeRemainingColumn(),
                            console=self.console, transient=False)
        self.task = self.bar.add_task(self.label, total=self.t_end)
        self.bar.start()

    def __enter__(self):
        self.started_at = time.monotonic()
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if self.bar is not None:
            if exc_type is None:
                self.bar.update(self.task, completed=self.t_end)
            self.bar.stop()
