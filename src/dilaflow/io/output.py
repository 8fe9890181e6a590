"""Output variables (units, long_name, CF standard_name) and the atomic NetCDF writer.

Every name in docs/architecture.md has an entry in :data:`VARIABLES`. :func:`annotate` fills
missing attributes of a solver's dataset; :func:`write_netcdf` writes it atomically (temporary
file in the target directory, fsync, ``os.replace``): a reader never sees a partial file, and
a failed write leaves nothing behind.
"""
from __future__ import annotations

import os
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
    "h_f": Var("upper fluid layer thickness h_f", "m"),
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
    ds.to_netcdf(path, engine="netcdf4", format="NETCDF4")


def atomic_write(path, write, what: str = "", errors: tuple = (OSError,),
                 suffix: str = ".tmp") -> Path:
    """Create ``path`` atomically: ``write(tmp)`` fills a temporary file beside it, which is
    given the usual umask mode, fsynced and renamed over ``path``. On any failure neither
    ``path`` (an older file stays as it was) nor the temporary file is left behind; the
    exceptions in ``errors`` become one-line :class:`OutputError` messages. ``suffix`` ends
    the temporary name (writers that pick the format from the extension need it)."""
    path = check_writable(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write in {path.parent} ({exc.strerror})") from None
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, default_file_mode())     # mkstemp makes 0600; use the usual umask
        fsync_file(tmp)
        os.replace(tmp, path)
    except errors as exc:
        Path(tmp).unlink(missing_ok=True)
        reason = getattr(exc, "strerror", None) or str(exc).splitlines()[0]
        raise OutputError(f"{path}: cannot write{' ' + what if what else ''} ({reason})") \
            from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)
    return path


def write_netcdf(ds: xr.Dataset, path) -> Path:
    """Write ``ds`` to ``path`` atomically; on any failure no file (nor temp file) is left."""
    ds = annotate(ds.copy())
    ds.attrs = netcdf_safe_attrs(ds.attrs)
    return atomic_write(path, lambda tmp: _to_netcdf(ds, tmp))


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
