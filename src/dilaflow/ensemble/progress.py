"""The progress bar of an ensemble run, over members (a terminal only)."""
from __future__ import annotations

import contextlib
import sys


class MemberProgress:
    """A bar over members: done / failed / running, time left (a terminal only)."""

    def __init__(self, total: int, manifest: dict, enabled: bool = True, *,
                 console=None):
        from dilaflow.progress import terminal_attached
        self.total = total
        self.manifest = manifest
        self.console = console        # a rich Console: shown there whatever the terminal
        self.enabled = enabled and (console is not None or terminal_attached())
        self.bar = self.task = self.client = None
        self.running = 0

    def counts(self) -> tuple[int, int]:
        st = [e["status"] for e in self.manifest["members"]]
        return st.count("done"), st.count("failed")

    def running_now(self) -> int:
        if self.client is not None:
            try:
                return sum(len(v) for v in self.client.processing().values())
            except Exception:            # noqa: BLE001  (a display detail)
                return 0
        return self.running

    def update(self) -> None:
        if self.bar is None:
            return
        done, failed = self.counts()
        self.bar.update(self.task, completed=done + failed,
                        status=f"done {done}  failed {failed}  running {self.running_now()}")

    def __enter__(self):
        if self.enabled:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, \
                TimeElapsedColumn, TimeRemainingColumn
            self.bar = Progress(TextColumn("members"), BarColumn(), MofNCompleteColumn(),
                                TextColumn("{task.fields[status]}"), TimeElapsedColumn(),
                                TimeRemainingColumn(),
                                console=self.console or Console(file=sys.stderr))
            done, failed = self.counts()
            self.task = self.bar.add_task("members", total=self.total,
                                          completed=done + failed, status="")
            self.bar.start()
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.update()
            self.bar.stop()

    @contextlib.contextmanager
    def paused(self):
        """The bar stopped (no refresh thread, stdout and stderr not redirected) while the
        cluster forks its workers: a fork copies the locks such a thread may hold in the
        middle of a write, and a worker would hang at its first line on stderr."""
        if self.bar is None:
            yield
            return
        live = self.bar.live
        transient, live.transient = live.transient, True     # erased, drawn again after
        try:
            self.bar.stop()
        finally:
            live.transient = transient
        try:
            yield
        finally:
            self.bar.start()
