"""Faults around an output file: the lock that keeps two runs off one output, the temporaries
a killed run left, a file dilaflow did not write, the cause of a failed write in words, and
the shield that holds back the command line's signal handlers while a cleanup runs."""
from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import re
from pathlib import Path

from dilaflow.errors import OutputError


_shield = {"depth": 0, "pending": None}


@contextlib.contextmanager
def shielded():
    """Hold back signals routed through :func:`deliver_signal` (the command line's handlers)
    while a cleanup runs; a signal that came meanwhile is raised at the end."""
    _shield["depth"] += 1
    try:
        yield
    finally:
        _shield["depth"] -= 1
        pending = _shield["pending"]
        if _shield["depth"] == 0 and pending is not None:
            _shield["pending"] = None
            raise pending


def deliver_signal(exc: BaseException) -> None:
    """Raise ``exc`` now, or at the end of the current :func:`shielded` block."""
    if _shield["depth"] > 0:
        if _shield["pending"] is None:
            _shield["pending"] = exc
        return
    raise exc


SPACE_ERRNOS = (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC))
LOW_SPACE = 1 << 20      # a failed write into a folder with less free space than this: disk full


def free_bytes(directory) -> int | None:
    try:
        st = os.statvfs(directory)
    except OSError:
        return None
    return st.f_bavail * st.f_frsize


def write_error_reason(exc: BaseException, directory) -> str:
    """The cause of a failed write in words: a full disk whatever the library said
    (netCDF's "HDF error", a misleading "Permission denied"), else errno's text or the
    first line of the message."""
    if getattr(exc, "errno", None) in SPACE_ERRNOS:
        return "no space left on device"
    free = free_bytes(directory)
    if free is not None and free < LOW_SPACE:
        return f"no space left on device ({free} bytes free in {directory})"
    text = getattr(exc, "strerror", None) or str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def remove_stale_temporaries(path) -> list[Path]:
    """Remove the temporaries a killed writer of ``path`` left beside it; returns them.
    Call it while holding the output's :class:`OutputLock` (no live writer then)."""
    path = Path(path)
    removed = []
    try:
        entries = list(path.parent.iterdir())
    except OSError:
        return removed
    # the names atomic_write's mkstemp gives: .NAME. 8 random characters .tmp
    pattern = re.compile(re.escape(f".{path.name}.") + r"[a-z0-9_]{8}\.tmp")
    for entry in entries:
        if pattern.fullmatch(entry.name) and entry.is_file():
            with contextlib.suppress(OSError):
                entry.unlink()
                removed.append(entry)
    return removed


class OutputLock:
    """An exclusive ``flock`` on ``.NAME.lock`` beside the output, held for a whole run; a
    second run on the same output is refused (OutputError) instead of silently racing.
    The lock file is removed on release."""

    def __init__(self, path):
        self.path = Path(path)
        self.lock_path = self.path.parent / f".{self.path.name}.lock"
        self.fd = None

    def acquire(self) -> "OutputLock":
        """Create and lock the file. A signal that comes meanwhile is held back until
        ``self.fd`` is set, then raised after the file is removed again, so that no
        moment of the acquisition leaves a stale lock file."""
        try:
            with shielded():
                self._acquire()
        except BaseException:
            self.release()
            raise
        return self

    def _acquire(self) -> None:
        try:
            fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OutputError(f"{self.path}: cannot create the lock file {self.lock_path} "
                              f"({write_error_reason(exc, self.path.parent)})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise OutputError(f"{self.path}: another dilaflow run is writing this output "
                              f"(lock file {self.lock_path}); wait for it or choose another "
                              "output with -o") from None
        self.fd = fd
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())

    def release(self) -> None:
        """Remove and unlock the file (again after a signal that landed before the shield
        was up, so that the file never outlives the run)."""
        try:
            self._release()
        except BaseException:
            self._release()
            raise

    def _release(self) -> None:
        with shielded():
            if self.fd is None:
                return
            with contextlib.suppress(OSError):
                self.lock_path.unlink()
            fd, self.fd = self.fd, None
            os.close(fd)

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


NETCDF_MAGIC = (b"CDF\x01", b"CDF\x02", b"CDF\x05", b"\x89HDF\r\n\x1a\n")


def is_dilaflow_output(path) -> bool:
    """True if ``path`` is a NetCDF file with the ``dilaflow_version`` attribute (a file
    dilaflow wrote); False for anything else (text, other NetCDF, unreadable)."""
    try:
        with open(path, "rb") as f:
            head = f.read(8)
    except OSError:
        return False
    if not head.startswith(NETCDF_MAGIC):
        return False
    try:
        import netCDF4
        with netCDF4.Dataset(path, "r") as nc:
            return "dilaflow_version" in nc.ncattrs()
    except Exception:      # noqa: BLE001  (any unreadable file is "not ours")
        return False


def check_replaceable(path, force: bool = False) -> None:
    """Refuse to replace an existing file that dilaflow did not write (unless ``force``)."""
    path = Path(path)
    if force or not path.exists() or path.is_dir():
        return
    if not is_dilaflow_output(path):
        raise OutputError(f"{path}: exists and is not a dilaflow output; it is kept (choose "
                          "another output, or pass --force to replace it)")
