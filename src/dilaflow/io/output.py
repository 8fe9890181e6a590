"""Output variables (units, long_name, CF standard_name) and the atomic NetCDF writer.

Every name in docs/architecture.md has an entry in :data:`VARIABLES`. :func:`annotate` fills
missing attributes of a solver's dataset; :func:`write_netcdf` writes it atomically (temporary
file ``.NAME.XXXXXXXX.tmp`` in the target directory, fsync, ``os.replace``): a reader never
sees a partial file, and a failed write leaves nothing behind.

Faults. ``write_netcdf(..., isolate=True)`` (the command line) writes in a forked child
process: an interrupt (Ctrl-C, SIGTERM, SIGHUP) kills the child and removes its temporary
file at once, so no lock inside the NetCDF/HDF5 libraries can hang the run, and a crash of
those libraries is one line. A write error names its cause (a full disk is "no space left
on device", found from errno or from the free space of the folder). :func:`remove_stale_temporaries`
removes what a killed run (SIGKILL) left; :class:`OutputLock` keeps two runs off one output.
Cleanups run under :func:`shielded`, which holds back the command line's signal handlers.
"""
from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import re
import signal
import tempfile
from pathlib import Path
from typing import NamedTuple

import xarray as xr

from dilaflow.errors import OutputError


class Var(NamedTuple):
    long_name: str
    units: str | tuple      # one string, or (0D, 1D, 2D) for domain-integrated quantities
    standard_name: str | None = None


VARIABLES: dict[str, Var] = {
    # coordinates
    "time": Var("time", "s", "time"),
    "x": Var("downslope coordinate x1 (slope-attached frame)", "m"),
    "y": Var("cross-slope coordinate x2 (slope-attached frame)", "m"),
    # fields
    "h_m": Var("mixture layer thickness h_m", "m"),
    "h_f": Var("upper fluid layer thickness h_f (negative: fluid missing from the pores of "
               "an unsaturated grain column)", "m"),
    "s": Var("saturated thickness of the grain column s = h_m + min(h_f, 0)/(1 - phi) "
             "(below the water table)", "m"),
    "water_table": Var("elevation of the fluid surface eta in the frame of b: b + h_m + h_f "
                       "where h_f >= 0, the water table b + s inside an unsaturated grain "
                       "column (0D: above the bed)", "m"),
    "phi": Var("solid volume fraction of the mixture (phi bar)", "1"),
    "v": Var("solid velocity in the mixture v", "m s-1"),
    "u": Var("fluid velocity in the mixture u", "m s-1"),
    "u_f": Var("velocity of the upper fluid layer u_f", "m s-1"),
    "b": Var("bed elevation b above the reference plane", "m"),
    "p_e_base": Var("excess pore fluid pressure at the bed p^e_fm|b", "Pa"),
    "p_s_base": Var("solid pressure at the bed p_s|b", "Pa"),
    "Phi": Var("dilatancy rate Phi bar (4.51)", "s-1"),
    "tan_delta_eff": Var("effective friction coefficient tan delta_eff (4.50)", "1"),
    # time series, integrated over the domain (per unit area in 0D)
    "energy": Var("total energy E", ("J m-2", "J m-1", "J")),
    "dissipation": Var("dissipation rate R (integrated over the domain)",
                       ("W m-2", "W m-1", "W")),
    "solid_volume": Var("solid volume (integral of phi h_m)", ("m", "m2", "m3")),
    "fluid_volume": Var("fluid volume (integral of (1 - phi) h_m + h_f)",
                        ("m", "m2", "m3")),
    "v_surface": Var("surface velocity of the grains, 1.5 v (semi-parabolic profile)",
                     "m s-1"),
    "energy_dissipated": Var("energy dissipated since t = 0 (integral of -R)",
                             ("J m-2", "J m-1", "J")),
    "work_driving": Var("work of the downslope driving forces since t = 0",
                        ("J m-2", "J m-1", "J")),
    "stuck": Var("1 while the grains are at rest (stuck phase), else 0", "1"),
    # maxima over time, per cell
    "h_m_max": Var("maximum over time of h_m", "m"),
    "h_f_max": Var("maximum over time of h_f", "m"),
    "speed_max": Var("maximum over time of the solid speed |v|", "m s-1"),
    "p_e_base_max": Var("maximum over time of p^e_fm|b", "Pa"),
    "p_e_base_min": Var("minimum over time of p^e_fm|b", "Pa"),
    "arrival_time": Var("first time h_m exceeds the dry threshold", "s"),
}
VECTOR_BASES = ("v", "u", "u_f")
AXES = {"time": "T", "x": "X", "y": "Y"}


def spatial_dimension(ds: xr.Dataset) -> int:
    return 2 if "y" in ds.dims else 1 if "x" in ds.dims else 0


def metadata(name: str, dimension: int) -> dict:
    """attrs for ``name`` (also 2D components such as ``v_x``); {} for unknown names."""
    base, _, comp = name.rpartition("_")
    if name not in VARIABLES and base in VECTOR_BASES and comp in ("x", "y"):
        var = VARIABLES[base]
        var = var._replace(long_name=f"{var.long_name} ({comp} component)")
    elif name in VARIABLES:
        var = VARIABLES[name]
    else:
        return {}
    units = var.units[dimension] if isinstance(var.units, tuple) else var.units
    attrs = {"long_name": var.long_name, "units": units}
    if var.standard_name:
        attrs["standard_name"] = var.standard_name
    if name in AXES:
        attrs["axis"] = AXES[name]
    return attrs


def annotate(ds: xr.Dataset) -> xr.Dataset:
    """Fill missing ``units``/``long_name``/``standard_name`` of known variables (in place)."""
    dimension = spatial_dimension(ds)
    for name in list(ds.variables):
        for key, value in metadata(str(name), dimension).items():
            ds[name].attrs.setdefault(key, value)
    return ds


def netcdf_safe_attrs(attrs: dict) -> dict:
    """Global attributes NetCDF can store: drop None, booleans as integers."""
    return {k: int(v) if isinstance(v, bool) else v for k, v in attrs.items() if v is not None}


# ---------------------------------------------------------------- faults and cleanups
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


def temporary_pattern(path: Path, suffix: str = ".tmp") -> re.Pattern:
    """Names mkstemp gives the temporaries of ``path`` (``.NAME.`` 8 random chars SUFFIX)."""
    return re.compile(re.escape(f".{path.name}.") + r"[a-z0-9_]{8}" + re.escape(suffix))


def remove_stale_temporaries(path, suffixes=(".tmp",)) -> list[Path]:
    """Remove the temporaries a killed writer of ``path`` left beside it; returns them.
    Call it while holding the output's :class:`OutputLock` (no live writer then)."""
    path = Path(path)
    removed = []
    try:
        entries = list(path.parent.iterdir())
    except OSError:
        return removed
    patterns = [temporary_pattern(path, s) for s in suffixes]
    for entry in entries:
        if any(p.fullmatch(entry.name) for p in patterns) and entry.is_file():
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
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is None:
            return
        with shielded():
            with contextlib.suppress(OSError):
                self.lock_path.unlink()
            os.close(self.fd)
            self.fd = None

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


def _to_netcdf(ds: xr.Dataset, path: str) -> None:
    """Write ``ds`` with a lock of this process. Inside a Dask worker xarray would take a
    ``distributed.Lock`` (a round trip to the scheduler at every acquisition, ~0.5 s for one
    ensemble member's file against 0.05 s outside); the file is this process's alone (a
    temporary name of :func:`atomic_write`), so the process-local lock of the synchronous
    scheduler is enough, and a dataset with dask chunks is computed here, in this thread."""
    import dask
    with dask.config.set(scheduler="synchronous"):
        ds.to_netcdf(path, engine="netcdf4", format="NETCDF4")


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


def write_in_child(write, tmp: str, directory) -> str | None:
    """Run ``write(tmp)`` in a forked child; None on success, else the cause in words.
    An exception here (an interrupt) kills the child first, so the caller's cleanup never
    races with it."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:                                  # the child: never returns
        code = 1
        try:
            os.close(r)
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
                signal.signal(sig, signal.SIG_DFL)
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, 2)                      # HDF5 prints its error stacks on fd 2
            try:
                write(tmp)
                code = 0
            except BaseException as exc:          # noqa: BLE001  (reported to the parent)
                os.write(w, write_error_reason(exc, directory).encode()[:4000])
        finally:
            os._exit(code)
    os.close(w)
    try:
        with os.fdopen(r, "rb") as pipe:
            message = pipe.read().decode(errors="replace")
        _, status = os.waitpid(pid, 0)
        pid = None
    finally:
        if pid is not None:                      # interrupted: stop the child, then clean up
            with shielded():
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


def write_netcdf(ds: xr.Dataset, path, isolate: bool = False) -> Path:
    """Write ``ds`` to ``path`` atomically; on any failure no file (nor temp file) is left.
    ``isolate``: write in a child process (see the module docstring)."""
    ds = annotate(ds.copy())
    ds.attrs = netcdf_safe_attrs(ds.attrs)
    return atomic_write(path, lambda tmp: _to_netcdf(ds, tmp), isolate=isolate)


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
