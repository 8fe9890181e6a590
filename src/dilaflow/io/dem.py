"""Beds and initial fields of 2D runs from rasters (GeoTIFF, ESRI ASCII grid), and shapes:
read on the run's cell centres (crop, bilinear or nearest, results (ny, nx), row ``j`` at
``y[j]``); every problem is a one-line :class:`DemError` ``<file>: <problem>`` (the list:
docs/dem.md)."""
from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from dilaflow.errors import DilaflowError

REL_TOL = 1e-9          # relative slack on extents (float round-off of cell edges)


class DemError(DilaflowError):
    """A raster (bed, release area, initial field) cannot be used for the run."""


class Bed(NamedTuple):
    b: np.ndarray          # (ny, nx) bed elevation at cell centres, m
    crs_wkt: str | None    # CRS of the raster (WKT), None if the raster has none
    geotransform: tuple    # GDAL order (x_left, dx, 0, y_top, 0, -dy) of the run grid


# ------------------------------------------------------------------ public readers
def read_bed(path, x, y, *, band: int = 1) -> Bed:
    """The bed b(x, y) from a raster, with the CRS and the run grid's geotransform."""
    values, crs_wkt = _read_on_grid(path, x, y, band=band, method="bilinear", fill=None)
    return Bed(values, crs_wkt, grid_geotransform(x, y))


def read_field(path, x, y, *, band: int = 1, method: str = "bilinear",
               fill: float | None = None) -> np.ndarray:
    """An initial field (h_m, phi, ...) from a raster, (ny, nx); ``fill``: the value of
    nodata pixels (None: nodata where the run needs a value is an error)."""
    return _read_on_grid(path, x, y, band=band, method=method, fill=fill)[0]


def grid_geotransform(x, y) -> tuple:
    """GDAL geotransform of the north-up raster whose pixel centres are the run's cells."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    dx, dy = _spacing(x, "x"), _spacing(y, "y")
    return (float(x[0] - dx / 2), dx, 0.0, float(y[-1] + dy / 2), 0.0, -dy)


# ----------------------------------------------------------------------- shapes
def rectangle_mask(x, y, x_range, y_range) -> np.ndarray:
    """Cells whose centre lies in [x0, x1] x [y0, y1]."""
    X, Y = np.meshgrid(x, y)
    (x0, x1), (y0, y1) = sorted(x_range), sorted(y_range)
    return (X >= x0) & (X <= x1) & (Y >= y0) & (Y <= y1)


def ellipse_mask(x, y, centre, semi_axes, angle_deg: float = 0.0) -> np.ndarray:
    """Cells whose centre lies in the ellipse (semi-axes (a, b), a along x rotated by angle)."""
    a, b = semi_axes
    if a <= 0 or b <= 0:
        raise DilaflowError(f"ellipse semi_axes = {tuple(semi_axes)}: must be > 0")
    X, Y = np.meshgrid(x, y)
    c, s = np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))
    dx, dy = X - centre[0], Y - centre[1]
    xi, eta = c * dx + s * dy, -s * dx + c * dy
    return (xi / a) ** 2 + (eta / b) ** 2 <= 1.0


def disc_mask(x, y, centre, radius: float) -> np.ndarray:
    """Cells whose centre lies in the disc."""
    return ellipse_mask(x, y, centre, (radius, radius))


def polygon_mask(x, y, vertices) -> np.ndarray:
    """Cells whose centre lies inside the polygon (even-odd rule; vertices (k, 2))."""
    poly = np.asarray(vertices, float)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
        raise DilaflowError(f"polygon vertices: need >= 3 points (x, y), got shape "
                            f"{poly.shape}")
    X, Y = np.meshgrid(x, y)
    inside = np.zeros(X.shape, bool)
    for (xa, ya), (xb, yb) in zip(poly, np.roll(poly, -1, axis=0)):
        crosses = (ya > Y) != (yb > Y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = xa + (Y - ya) * (xb - xa) / (yb - ya)
        inside ^= crosses & (X < x_cross)
    return inside


# -------------------------------------------------------------------- internals
def _read_on_grid(path, x, y, *, band, method, fill):
    if method not in ("bilinear", "nearest"):
        raise DilaflowError(f"method = {method!r}: allowed \"bilinear\", \"nearest\"")
    x, y = np.asarray(x, float), np.asarray(y, float)
    _spacing(x, "x"), _spacing(y, "y")
    with _open(path) as src:
        _check_raster(src, path, band)
        col, row = _fractional_indices(src, x, y)
        _check_extent(src, path, x, y)
        window, col, row = _crop(src, col, row)
        data = _read_window(src, path, band, window, fill)
        crs_wkt = src.crs.to_wkt() if src.crs else None
    interpolate = _bilinear if method == "bilinear" else _nearest
    values = interpolate(data, col, row)
    _check_nodata(values, path, x, y)
    return values, crs_wkt


def _open(path):
    rasterio = rasterio_module("reading rasters")
    path = Path(path)
    if not path.is_file():
        raise DemError(f"{path}: no such raster file")
    try:
        return rasterio.open(path)
    except rasterio.errors.RasterioIOError as exc:
        raise DemError(f"{path}: not a readable raster (GeoTIFF or ESRI ASCII grid): "
                       f"{str(exc).splitlines()[0]}") from None


def rasterio_module(what: str):
    """rasterio (with rasterio.errors), imported when ``what`` first needs it."""
    try:
        import rasterio
        import rasterio.errors  # noqa: F401
    except ImportError:
        raise DilaflowError(f"{what} needs rasterio (a dependency of dilaflow: pip install "
                            "rasterio)") from None
    return rasterio


def _check_raster(src, path, band):
    if not 1 <= band <= src.count:
        raise DemError(f"{path}: band {band} not in the raster (it has {src.count})")
    t = src.transform
    if t.b != 0 or t.d != 0:
        raise DemError(f"{path}: rotated or sheared rasters are not supported "
                       f"(geotransform {tuple(src.transform.to_gdal())})")
    if src.crs is not None and src.crs.is_geographic:
        raise DemError(f"{path}: geographic CRS (degrees); reproject the raster to a "
                       f"projected CRS in metres")


def _fractional_indices(src, x, y):
    """Column and row positions of x and y in pixel-centre units (0 = first pixel centre)."""
    t = src.transform
    return (x - t.c) / t.a - 0.5, (y - t.f) / t.e - 0.5


def _check_extent(src, path, x, y):
    dx, dy = _spacing(x, "x"), _spacing(y, "y")
    run = (x[0] - dx / 2, y[0] - dy / 2, x[-1] + dx / 2, y[-1] + dy / 2)
    r = src.bounds
    slack = REL_TOL * max(r.right - r.left, r.top - r.bottom, run[2] - run[0],
                          run[3] - run[1])
    lo_y, hi_y = min(r.bottom, r.top), max(r.bottom, r.top)
    if (run[0] < r.left - slack or run[2] > r.right + slack or run[1] < lo_y - slack
            or run[3] > hi_y + slack):
        raise DemError(f"{path}: run extent x [{run[0]:g}, {run[2]:g}], y [{run[1]:g}, "
                       f"{run[3]:g}] is not inside the raster extent x [{r.left:g}, "
                       f"{r.right:g}], y [{lo_y:g}, {hi_y:g}]")


def _crop(src, col, row):
    """The smallest window holding every pixel the interpolation touches."""
    from rasterio.windows import Window
    c0 = int(np.clip(np.floor(col.min()), 0, src.width - 1))
    c1 = int(np.clip(np.floor(col.max()) + 1, 0, src.width - 1))
    r0 = int(np.clip(np.floor(row.min()), 0, src.height - 1))
    r1 = int(np.clip(np.floor(row.max()) + 1, 0, src.height - 1))
    return Window(c0, r0, c1 - c0 + 1, r1 - r0 + 1), col - c0, row - r0


def _read_window(src, path, band, window, fill):
    try:
        data = src.read(band, window=window, masked=True).astype(float)
    except Exception as exc:  # rasterio raises several classes for corrupt data
        raise DemError(f"{path}: cannot read band {band}: {str(exc).splitlines()[0]}") \
            from None
    values = data.filled(np.nan)
    values[np.isinf(values)] = np.nan       # an infinite pixel is nodata (and inf * 0 of a
    if fill is not None:                    # bilinear weight would warn)
        values[~np.isfinite(values)] = fill
    return values


def _pair(pos, n):
    """Left node (clamped so the pair stays inside) and weight of the right node."""
    i0 = np.clip(np.floor(pos), 0, max(n - 2, 0)).astype(int)
    w = pos - i0 if n > 1 else np.zeros_like(pos)
    return i0, np.minimum(i0 + 1, n - 1), w


def _bilinear(data, col, row):
    c0, c1, wc = _pair(col, data.shape[1])
    r0, r1, wr = _pair(row, data.shape[0])
    R0, R1, WR = r0[:, None], r1[:, None], wr[:, None]
    top = data[R0, c0] * (1 - wc) + data[R0, c1] * wc
    bottom = data[R1, c0] * (1 - wc) + data[R1, c1] * wc
    return top * (1 - WR) + bottom * WR


def _nearest(data, col, row):
    c = np.clip(np.rint(col), 0, data.shape[1] - 1).astype(int)
    r = np.clip(np.rint(row), 0, data.shape[0] - 1).astype(int)
    return data[r[:, None], c[None, :]]


def _check_nodata(values, path, x, y):
    bad = ~np.isfinite(values)
    if bad.any():
        j, i = np.argwhere(bad)[0]
        raise DemError(f"{path}: nodata inside the run domain ({int(bad.sum())} cells, "
                       f"first at x = {x[i]:g}, y = {y[j]:g})")


def _spacing(c, name) -> float:
    if c.ndim != 1 or len(c) < 2:
        raise DilaflowError(f"{name}: need >= 2 cell centres (1D array), got shape {c.shape}")
    d = np.diff(c)
    if not (d > 0).all() or np.ptp(d) > 1e-6 * d.mean():
        raise DilaflowError(f"{name}: cell centres must be uniform and ascending")
    return float(d.mean())
