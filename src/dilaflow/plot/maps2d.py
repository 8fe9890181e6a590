"""Maps of a saved 2D output (dims time, y, x) over a hillshade of the bed.

Two figures, both from the dataset only (no solver imports):

- :func:`thickness_maps`: h_m (or another field) at chosen times, dry cells transparent;
- :func:`max_maps`: the per-cell maxima/minima written by the 2D solver (h_m_max,
  speed_max, p_e_base_max, p_e_base_min, arrival_time); h_m_max is computed from h_m when
  the file lacks it.

Images are drawn with ``origin="lower"`` on the extent of the cells (x right, y up). Each
image carries a label (``"h_m t=1.5"``, ``"speed_max"``, ``"hillshade"``) that tests and
callers can find it by; its array is the dataset's values, dry cells masked.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.colors import LightSource, Normalize

from dilaflow.errors import DilaflowError
from dilaflow.io.output import atomic_write
from dilaflow.plot.figures import axis_label, new_figure, title_of

DRY_DEFAULT = 1e-6      # m: thinner layers are not drawn (dataset attr "dry_threshold" wins)
MAX_NAMES = ("h_m_max", "speed_max", "p_e_base_max", "p_e_base_min", "arrival_time")
N_DEFAULT_TIMES = 4
CMAPS = {"p_e_base_max": "RdBu_r", "p_e_base_min": "RdBu_r", "arrival_time": "viridis_r"}


# --------------------------------------------------------------------- helpers
def check_2d(ds: xr.Dataset) -> None:
    if not {"time", "y", "x"} <= set(ds.dims):
        raise DilaflowError(f"2D maps need dims (time, y, x); this output has "
                            f"{tuple(ds.dims)}")


def extent(ds: xr.Dataset) -> tuple:
    """(left, right, bottom, top) of the cells (centres +- half a cell)."""
    x, y = np.asarray(ds.x, float), np.asarray(ds.y, float)
    hx, hy = 0.5 * (x[1] - x[0]), 0.5 * (y[1] - y[0])
    return (x[0] - hx, x[-1] + hx, y[0] - hy, y[-1] + hy)


def bed_of(ds: xr.Dataset) -> np.ndarray:
    if "b" not in ds:
        return np.zeros((ds.sizes["y"], ds.sizes["x"]))
    b = ds["b"]
    return np.asarray(b.isel(time=0) if "time" in b.dims else b, float)


def hillshade(b: np.ndarray, dx: float, dy: float, azdeg=315.0, altdeg=45.0) -> np.ndarray:
    """Illumination in [0, 1] of the bed (rows at ascending y), light from the north-west."""
    ls = LightSource(azdeg=azdeg, altdeg=altdeg)
    north_up = ls.hillshade(b[::-1], dx=dx, dy=abs(dy))
    return north_up[::-1]


def draw_hillshade(ax, ds: xr.Dataset) -> None:
    x, y = np.asarray(ds.x), np.asarray(ds.y)
    shade = hillshade(bed_of(ds), x[1] - x[0], y[1] - y[0])
    ax.imshow(shade, cmap="gray", vmin=0, vmax=1, origin="lower", extent=extent(ds),
              interpolation="nearest", label="hillshade")


def dry_threshold(ds: xr.Dataset) -> float:
    return float(ds.attrs.get("dry_threshold", DRY_DEFAULT))


def draw_map(ax, ds, values, *, label, cmap="viridis", norm=None):
    """One field over the hillshade, with axis labels; returns the image."""
    draw_hillshade(ax, ds)
    image = ax.imshow(values, cmap=cmap, norm=norm, origin="lower", extent=extent(ds),
                      interpolation="nearest", alpha=0.85, label=label)
    ax.set_xlabel(axis_label(ds, "x") if "x" in ds.variables else "x [m]")
    ax.set_ylabel(axis_label(ds, "y") if "y" in ds.variables else "y [m]")
    ax.set_aspect("equal")
    return image


def panel_grid(fig, n: int):
    cols = min(n, 2)
    rows = -(-n // cols)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False).ravel())
    for ax in axes[n:]:
        ax.set_visible(False)
    return axes[:n]


def nearest_times(ds: xr.Dataset, times) -> list[float]:
    t = np.asarray(ds.time, float)
    if times is None:
        idx = np.unique(np.linspace(0, len(t) - 1, min(N_DEFAULT_TIMES, len(t))).round())
        return [float(t[int(i)]) for i in idx]
    return [float(t[np.abs(t - s).argmin()]) for s in times]


# ---------------------------------------------------------------------- figures
def thickness_maps(ds: xr.Dataset, times=None, var: str = "h_m"):
    """``var`` at the saved times nearest ``times`` (default: 4 spread over the run)."""
    check_2d(ds)
    if var not in ds or ds[var].dims != ("time", "y", "x"):
        raise DilaflowError(f"no field {var!r} on (time, y, x) in this output")
    chosen = nearest_times(ds, times)
    fields = [ds[var].sel(time=t).values for t in chosen]
    norm = Normalize(0.0, max(float(np.nanmax(f)) for f in fields) or 1.0)
    fig = new_figure(11, 4.2 * -(-len(chosen) // 2))
    for ax, t, field in zip(panel_grid(fig, len(chosen)), chosen, fields):
        wet = np.ma.masked_where(~(field > dry_threshold(ds)), field)
        image = draw_map(ax, ds, wet, label=f"{var} t={t:g}", norm=norm)
        ax.set_title(f"{var}, t = {t:g} s")
    fig.colorbar(image, ax=fig.axes, label=axis_label(ds, var), shrink=0.8)
    fig.suptitle(title_of(ds))
    return fig


def max_fields(ds: xr.Dataset, var: str = "h_m") -> dict[str, np.ndarray]:
    """The max/min maps in the file (``var``_max, default h_m_max, computed from ``var`` if
    absent; var = "h_f" for a pure-fluid run)."""
    top = f"{var}_max"
    names = (top,) + MAX_NAMES[1:]
    maps = {n: ds[n].values for n in names if n in ds and ds[n].dims == ("y", "x")}
    if top not in maps and var in ds:
        maps = {top: ds[var].max("time").values, **maps}
    if not maps:
        raise DilaflowError(f"no max maps ({', '.join(names)}) nor {var} in this output")
    return maps


def max_maps(ds: xr.Dataset, var: str = "h_m"):
    """One panel per max/min map; cells never wet (``var``_max <= dry threshold) masked."""
    check_2d(ds)
    maps = max_fields(ds, var)
    reached = maps.get(f"{var}_max", ds[var].max("time").values if var in ds else None)
    fig = new_figure(11, 4.2 * -(-len(maps) // 2))
    for ax, (name, values) in zip(panel_grid(fig, len(maps)), maps.items()):
        never = ~np.isfinite(values)
        if reached is not None:
            never |= ~(reached > dry_threshold(ds))
        image = draw_map(ax, ds, np.ma.masked_where(never, values), label=name,
                         cmap=CMAPS.get(name, "viridis"))
        fig.colorbar(image, ax=ax, label=axis_label(ds, name) if name in ds else name)
        ax.set_title(name)
    fig.suptitle(title_of(ds))
    return fig


def save_png(fig, path) -> Path:
    """Save atomically (temporary file beside ``path``, then ``os.replace``)."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format=fmt), "figure")
