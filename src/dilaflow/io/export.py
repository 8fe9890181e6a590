"""2D maps of an output dataset as GeoTIFF (``dilaflow export OUT.nc VAR -o FILE.tif``), and
the CF grid mapping ``crs`` of a georeferenced run (docs/dem.md, "Georeferenced output")."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from dilaflow.errors import DilaflowError
from dilaflow.io.output import atomic_write, check_writable

GRID_MAPPING = "crs"


# ------------------------------------------------------------------- datasets
def with_crs(ds: xr.Dataset, crs_wkt: str | None) -> xr.Dataset:
    """Attach a CF grid mapping ``crs`` (WKT) to ``ds`` and to its (…, y, x) variables."""
    if crs_wkt is None:
        return ds
    ds = ds.copy()
    ds[GRID_MAPPING] = xr.DataArray(np.int32(0), attrs={
        "crs_wkt": crs_wkt, "spatial_ref": crs_wkt,
        "GeoTransform": " ".join(f"{v!r}" for v in _geotransform(ds, "dataset"))})
    for name, var in ds.data_vars.items():
        if var.dims[-2:] == ("y", "x"):
            var.attrs["grid_mapping"] = GRID_MAPPING
    return ds


def map_array(ds: xr.Dataset, var: str, time: float | None = None,
              source: str = "dataset") -> xr.DataArray:
    """The (y, x) map ``var`` (at the saved time nearest ``time`` for a time series)."""
    if var not in ds.data_vars:
        maps = [n for n, v in ds.data_vars.items() if v.dims[-2:] == ("y", "x")]
        raise DilaflowError(f"{source}: no variable {var!r}; maps on (y, x): "
                            f"{', '.join(maps) or 'none (not a 2D output)'}")
    da = ds[var]
    if "time" in da.dims:
        if time is None:
            raise DilaflowError(f"{source}: {var} depends on time; choose one with --time "
                                f"(saved {float(ds.time[0]):g} .. {float(ds.time[-1]):g} s)")
        da = da.sel(time=time, method="nearest")
    elif time is not None:
        raise DilaflowError(f"{source}: {var} does not depend on time; drop --time")
    if da.dims != ("y", "x"):
        raise DilaflowError(f"{source}: {var} has dimensions {da.dims}; a map needs (y, x)")
    return da


def crs_wkt_of(ds: xr.Dataset, da: xr.DataArray) -> str | None:
    name = da.attrs.get("grid_mapping", GRID_MAPPING)
    if name not in ds.variables:
        return None
    attrs = ds[name].attrs
    return attrs.get("crs_wkt") or attrs.get("spatial_ref")


# -------------------------------------------------------------------- GeoTIFF
def export_geotiff(ds: xr.Dataset, var: str, path, *, time: float | None = None,
                   source: str = "dataset") -> Path:
    """Write the map ``var`` of ``ds`` to ``path`` (GeoTIFF, float64, north-up), atomically."""
    da = map_array(ds, var, time, source)
    path = check_writable(path)
    transform = _geotransform(ds, source)
    data = np.asarray(da.values, float)
    if ds.y.values[-1] > ds.y.values[0]:
        data = data[::-1]                         # north-up: first row at the largest y
    profile = _profile(data, transform, crs_wkt_of(ds, da))
    _write_atomic(path, data, profile, _tags(da, time))
    return path


def _geotransform(ds, source) -> tuple:
    from dilaflow.io.dem import grid_geotransform
    for name in ("x", "y"):
        if name not in ds.coords:
            raise DilaflowError(f"{source}: no coordinate {name!r}; a map needs x and y")
    x, y = np.asarray(ds.x, float), np.asarray(ds.y, float)
    try:
        return grid_geotransform(x, np.sort(y))
    except DilaflowError as exc:
        raise DilaflowError(f"{source}: {exc}") from None


def _profile(data, transform, crs_wkt) -> dict:
    from rasterio.crs import CRS
    from rasterio.transform import Affine
    return dict(driver="GTiff", width=data.shape[1], height=data.shape[0], count=1,
                dtype="float64", nodata=np.nan, transform=Affine.from_gdal(*transform),
                crs=CRS.from_wkt(crs_wkt) if crs_wkt else None, compress="deflate")


def _tags(da, time) -> dict:
    tags = {"variable": str(da.name), "units": da.attrs.get("units", ""),
            "long_name": da.attrs.get("long_name", "")}
    if time is not None:
        tags["time_s"] = repr(float(da.time))
    return tags


def _write_atomic(path: Path, data, profile, tags) -> None:
    from dilaflow.io.dem import rasterio_module
    rasterio = rasterio_module("GeoTIFF export")

    def write(tmp):
        with rasterio.open(tmp, "w", **profile) as dst:
            dst.write(data, 1)
            dst.update_tags(**tags)
    atomic_write(path, write, "GeoTIFF", (OSError, rasterio.errors.RasterioError))
