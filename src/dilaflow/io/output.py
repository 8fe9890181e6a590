"""The atomic writer of every output file (:func:`atomic_write`: a temporary file
``.NAME.XXXXXXXX.tmp`` beside the target, fsynced and renamed over it), and the NetCDF
writer and reader. ``isolate=True`` (the command line) writes in a forked child, so that an
interrupt or a crash inside the NetCDF/HDF5 libraries is one line and never a hang.
"""
from __future__ import annotations

import contextlib
import os
import signal
import tempfile
from pathlib import Path

import xarray as xr

from dilaflow.errors import OutputError
from dilaflow.io.faults import shielded, write_error_reason
from dilaflow.io.variables import annotate


def check_writable(path) -> Path:
    """Raise OutputError unless ``path`` can be created or replaced."""
    path = Path(path)
    parent = path.parent
    if path.is_dir():
        raise OutputError(f"{path}: output path is a directory")
    if not parent.is_dir():
        raise OutputError(f"{path}: output directory {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{path}: output directory {parent} is not writable")
    return path


def make_folder(path, what: str) -> Path:
    """Create the folder ``path`` (parents too); an OutputError naming ``what`` if it is a
    file or cannot be created."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{path}: the {what} must be a folder, not a file")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{path}: cannot create the {what} ({exc.strerror})") from None
    return path


def _to_netcdf(ds: xr.Dataset, path: str) -> None:
    """Write ``ds`` under the synchronous scheduler's process-local lock (the file is this
    process's alone): inside a Dask worker xarray would take a ``distributed.Lock``, a
    round trip to the scheduler per acquisition (docs/ensembles.md, "Throughput")."""
    import dask
    with dask.config.set(scheduler="synchronous"):
        ds.to_netcdf(path, engine="netcdf4", format="NETCDF4")


def _to_netcdf_classic(ds: xr.Dataset, path: str) -> None:
    """:func:`_to_netcdf` in NetCDF's classic 64-bit offset format (xarray's scipy
    backend: reads back the same, writes a small dataset faster, docs/ensembles.md,
    "Throughput"); what it cannot hold (an integer beyond 32 bits) as NETCDF4."""
    import dask
    try:
        with dask.config.set(scheduler="synchronous"):
            ds.to_netcdf(path, engine="scipy", format="NETCDF3_64BIT")
    except (ValueError, TypeError, OverflowError):       # not representable in nc3
        _to_netcdf(ds, path)


def atomic_write(path, write, what: str = "", errors: tuple = (OSError,),
                 suffix: str = ".tmp", isolate: bool = False) -> Path:
    """Create ``path`` atomically: ``write(tmp)`` fills a temporary file beside it, which is
    given the usual umask mode, fsynced and renamed over ``path``. On any failure or
    interrupt neither ``path`` (an older file stays as it was) nor the temporary file is
    left behind; the exceptions in ``errors`` become one-line :class:`OutputError` messages
    naming the cause. ``suffix`` ends the temporary name (writers that pick the format from
    the extension need it). ``isolate``: run ``write`` in a forked child process (any
    exception of it, or its death, is then an OutputError; an interrupt kills it)."""
    path = check_writable(path)
    what = f" {what}" if what else ""
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write{what} in {path.parent} "
                          f"({write_error_reason(exc, path.parent)})") from None
    os.close(fd)
    try:
        if isolate:
            reason = write_in_child(write, tmp, path.parent)
            if reason is not None:
                raise OutputError(f"{path}: cannot write{what} ({reason})")
        else:
            write(tmp)
        os.chmod(tmp, default_file_mode())     # mkstemp makes 0600; use the usual umask
        fsync_file(tmp)
        os.replace(tmp, path)
    except errors as exc:
        with shielded():
            Path(tmp).unlink(missing_ok=True)
        raise OutputError(f"{path}: cannot write{what} "
                          f"({write_error_reason(exc, path.parent)})") from None
    except BaseException:
        with shielded():
            Path(tmp).unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)
    return path


def write_text(path, text: str, what: str = "") -> Path:
    """Write ``text`` (UTF-8) to ``path`` with :func:`atomic_write`."""
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"), what)


def write_in_child(write, tmp: str, directory) -> str | None:
    """Run ``write(tmp)`` in a forked child; None on success, else the cause in words.
    An exception here (an interrupt) kills the child first, so the caller's cleanup never
    races with it. The fork is shielded: a signal that lands in it, where Python runs the
    at-fork callbacks of other modules (logging's lock) and would only print the
    handler's exception and drop it, is raised once fork returns."""
    r, w = os.pipe()
    pid = None
    try:
        with shielded():
            pid = os.fork()
            if pid == 0:
                _child_write(write, tmp, directory, r, w)      # never returns
        os.close(w)
        w = None
        with os.fdopen(r, "rb") as pipe:
            r = None
            message = pipe.read().decode(errors="replace")
        _, status = os.waitpid(pid, 0)
        pid = None
    finally:
        with shielded():
            for fd in (r, w):
                if fd is not None:
                    with contextlib.suppress(OSError):
                        os.close(fd)
            if pid is not None:                  # interrupted: stop the child, then clean up
                with contextlib.suppress(OSError):
                    os.kill(pid, signal.SIGKILL)
                with contextlib.suppress(OSError):
                    os.waitpid(pid, 0)
    if os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0:
        return None
    if message:
        return message
    if os.WIFSIGNALED(status):
        return f"the writer died of {signal.Signals(os.WTERMSIG(status)).name}"
    return f"the writer failed (exit status {os.WEXITSTATUS(status)})"


def _child_write(write, tmp: str, directory, r: int, w: int) -> None:
    """The forked writer: default signal actions, stderr to /dev/null (HDF5 prints its
    error stacks on fd 2), write(tmp), the cause of a failure into the pipe, then exit."""
    code = 1
    try:
        os.close(r)
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, signal.SIG_DFL)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 2)
        try:
            write(tmp)
            code = 0
        except BaseException as exc:          # noqa: BLE001  (reported to the parent)
            os.write(w, write_error_reason(exc, directory).encode()[:4000])
    finally:
        os._exit(code)


def write_netcdf(ds: xr.Dataset, path, isolate: bool = False, classic: bool = False,
                 what: str = "") -> Path:
    """Write ``ds`` to ``path`` atomically; on any failure no file (nor temp file) is left.
    ``isolate``: write in a child process (see the module docstring); ``classic``: the
    classic format where it can hold ``ds`` (:func:`_to_netcdf_classic`); ``what`` names
    the file in errors."""
    ds = annotate(ds.copy())
    ds.attrs = {k: int(v) if isinstance(v, bool) else v             # what NetCDF can store
                for k, v in ds.attrs.items() if v is not None}

    def write(tmp: str) -> None:                     # the writers looked up at the call
        (_to_netcdf_classic if classic else _to_netcdf)(ds, tmp)

    return atomic_write(path, write, what=what, isolate=isolate)


def default_file_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def fsync_file(path) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def fsync_dir(directory) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def read_dataset(path) -> xr.Dataset:
    """Load a dilaflow output file fully into memory (the file is closed again)."""
    if not Path(path).is_file():
        raise OutputError(f"{path}: no such output file")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return ds.load()
    except (OSError, ValueError) as exc:
        raise OutputError(f"{path}: not a readable NetCDF file ({exc})") from None
