"""Maps of a saved 2D output (dims time, y, x) over a hillshade and labelled contours of the
bed, from the dataset only (what each shows: docs/plots.md, "2D: maps").

Images are drawn with ``origin="lower"`` on the extent of the cells; each carries a label
(``"h_m t=1.5"``, ``"speed_max"``, ``"hillshade"``) to be found by, its array the dataset's
values with dry cells masked; the bed contours carry the gid ``"bed contours"``.

On the command line: ``dilaflow plot`` (:func:`save_maps`: FIG.png, FIG_max.png and, for
unsaturated grain columns, FIG_water_table.png) and ``dilaflow animate``
(:func:`animate_maps`).
"""
from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import xarray as xr
from matplotlib.colors import LightSource, Normalize
from matplotlib.ticker import MaxNLocator

from dilaflow.errors import DilaflowError
from dilaflow.io.output import check_writable
from dilaflow.io.variables import MAX_FIELDS
from dilaflow.plot.canvas import axis_label, corner_text, new_figure, panel_grid, \
    save_figure, set_title, title_of, write_movie
from dilaflow.plot.dataset import bed_of, dry_threshold, informative, is_unsaturated, \
    main_layer, saturated_thickness, select_times

N_DEFAULT_TIMES = 4
KM_ABOVE = 5000.0       # m: a domain wider than this is drawn in km
DIVERGING = ("p_e_base_max", "p_e_base_min", "p_e_base")
CMAPS = {"p_e_base_max": "RdBu_r", "p_e_base_min": "RdBu_r", "p_e_base": "RdBu_r",
         "arrival_time": "viridis_r", "fluid_arrival_time": "viridis_r"}
TITLES = {"h_m_max": "maximum mixture thickness", "h_f_max": "maximum fluid thickness",
          "speed_max": "maximum solid speed |v|",
          "p_e_base_max": "maximum basal excess pore pressure",
          "p_e_base_min": "minimum basal excess pore pressure",
          "arrival_time": "arrival time of the grains",
          "fluid_speed_max": "maximum fluid speed |u_f| (saved times)",
          "fluid_arrival_time": "arrival time of the fluid (saved times)"}
COMPUTED_LABELS = {"fluid_speed_max": "max |u_f| [m s-1]",
                   "fluid_arrival_time": "first saved time h_f > dry [s]"}


# --------------------------------------------------------------------- helpers
def check_2d(ds: xr.Dataset, var: str | None = None) -> None:
    """A 2D output, with the field ``var`` on (time, y, x) where one is named."""
    if not {"time", "y", "x"} <= set(ds.dims):
        raise DilaflowError(f"2D maps need dims (time, y, x); this output has "
                            f"{tuple(ds.dims)}")
    if var is not None and (var not in ds or ds[var].dims != ("time", "y", "x")):
        raise DilaflowError(f"no field {var!r} on (time, y, x) in this output")


class Frame(NamedTuple):
    """Map axes: distances (x - x0) / scale, (y - y0) / scale in ``unit``."""
    x0: float
    y0: float
    scale: float
    unit: str


def raw_extent(ds: xr.Dataset) -> tuple:
    """(left, right, bottom, top) of the cells (centres +- half a cell), in x, y."""
    x, y = np.asarray(ds.x, float), np.asarray(ds.y, float)
    hx, hy = 0.5 * (x[1] - x[0]), 0.5 * (y[1] - y[0])
    return (x[0] - hx, x[-1] + hx, y[0] - hy, y[-1] + hy)


def frame_of(ds: xr.Dataset) -> Frame:
    left, right, bottom, top = raw_extent(ds)
    km = max(right - left, top - bottom) > KM_ABOVE
    return Frame(left, bottom, 1000.0 if km else 1.0, "km" if km else "m")


def extent(ds: xr.Dataset) -> tuple:
    """(left, right, bottom, top) of the cells as drawn: distances from the lower-left
    corner of the domain (in the unit of :func:`frame_of`)."""
    f = frame_of(ds)
    left, right, bottom, top = raw_extent(ds)
    return ((left - f.x0) / f.scale, (right - f.x0) / f.scale,
            (bottom - f.y0) / f.scale, (top - f.y0) / f.scale)


def centres(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    f = frame_of(ds)
    return ((np.asarray(ds.x, float) - f.x0) / f.scale,
            (np.asarray(ds.y, float) - f.y0) / f.scale)


def distance_labels(ds: xr.Dataset) -> tuple[str, str]:
    f = frame_of(ds)
    return tuple(f"{name} [{f.unit}]" if origin == 0 else
                 f"distance from {name} = {origin:.10g} m [{f.unit}]"
                 for name, origin in (("x", f.x0), ("y", f.y0)))


def hillshade(b: np.ndarray, dx: float, dy: float, azdeg=315.0, altdeg=45.0) -> np.ndarray:
    """Illumination in [0, 1] of the bed (rows at ascending y), light from the north-west."""
    ls = LightSource(azdeg=azdeg, altdeg=altdeg)
    north_up = ls.hillshade(b[::-1], dx=dx, dy=abs(dy))
    return north_up[::-1]


def contour_levels(b: np.ndarray) -> np.ndarray:
    """Round elevations inside the bed's range (none for a flat bed)."""
    lo, hi = float(np.nanmin(b)), float(np.nanmax(b))
    if not hi - lo > 1e-9 * max(1.0, abs(hi)):
        return np.array([])
    levels = MaxNLocator(nbins=8, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
    return levels[(levels > lo) & (levels < hi)]


def draw_bed(ax, ds: xr.Dataset):
    """Hillshade of b, contours of b labelled with their elevation, and a note (contour
    interval, or the elevation of a flat bed) inside the panel; returns the contours or None.
    A dataset without ``b`` gets a flat grey background only."""
    x, y = np.asarray(ds.x), np.asarray(ds.y)
    b = bed_of(ds)
    ax.imshow(hillshade(b, x[1] - x[0], y[1] - y[0]), cmap="gray", vmin=0, vmax=1,
              origin="lower", extent=extent(ds), interpolation="nearest", label="hillshade")
    if "b" not in ds:                                    # nothing known about the bed
        return None
    levels = contour_levels(b)
    note = dict(transform=ax.transAxes, ha="left", va="bottom", fontsize="x-small",
                gid="bed scale", bbox={"boxstyle": "round,pad=0.2", "fc": "white",
                                       "ec": "none", "alpha": 0.8}, zorder=5)
    if levels.size == 0:
        ax.text(0.01, 0.01, f"flat bed, b = {float(np.nanmean(b)):.4g} m", **note)
        return None
    xs, ys = centres(ds)
    contours = ax.contour(xs, ys, b, levels=levels, colors="0.15", linewidths=0.6,
                          alpha=0.8, zorder=3)
    contours.set_gid("bed contours")
    ax.clabel(contours, fmt="%g", fontsize=7.5, inline=True)
    step = float(np.min(np.diff(levels))) if levels.size > 1 else None
    text = (f"bed contours every {step:g} m" if step else f"bed contour at {levels[0]:g} m")
    ax.text(0.01, 0.01, text, **note)
    return contours


def draw_map(ax, ds, values, *, label, cmap="viridis", norm=None):
    """One field over the bed (hillshade and contours), on distance axes; returns the image."""
    draw_bed(ax, ds)
    image = ax.imshow(values, cmap=cmap, norm=norm, origin="lower", extent=extent(ds),
                      interpolation="nearest", alpha=0.85, label=label, zorder=2)
    xlabel, ylabel = distance_labels(ds)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.ticklabel_format(useOffset=False, style="plain")
    ax.set_aspect("equal")
    return image


def centred_norm(values) -> Normalize:
    """Diverging colour limits symmetric about 0: vmin = -vmax = -max |values|."""
    top = float(np.nanmax(np.abs(np.ma.filled(np.ma.masked_invalid(values), np.nan))))
    top = top if np.isfinite(top) and top > 0 else 1.0
    return Normalize(-top, top)


def map_size(ds: xr.Dataset, n: int, width: float = 11.0) -> tuple[float, float]:
    """Figure (width, height) in inches for ``n`` map panels in two columns (one for n = 1),
    each as tall as the domain's aspect asks, plus room for titles and labels."""
    left, right, bottom, top = raw_extent(ds)
    cols, rows = min(n, 2), -(-n // 2)
    panel = (width - 1.4 * cols) / cols                   # colour bars and y labels
    aspect = min(max((top - bottom) / (right - left), 0.2), 3.0)
    return width, rows * (panel * aspect + 1.1) + 0.6


def norm_from_zero(fields) -> Normalize:
    """Colour limits from 0 to the largest value of the masked arrays ``fields`` (1: none)."""
    top = max((float(np.ma.max(f)) for f in fields if f.count()), default=0.0)
    return Normalize(0.0, top if top > 0 else 1.0)


def masked_dry(ds: xr.Dataset, field: np.ndarray) -> np.ma.MaskedArray:
    return np.ma.masked_where(~(field > dry_threshold(ds)), field)


# ---------------------------------------------------------------------- figures
def time_maps(ds: xr.Dataset, times, field_at, name: str, title: str, colorbar: str,
              cmap: str = "viridis"):
    """One map per saved time nearest ``times`` (default: 4 spread over the run) of
    ``field_at(i)`` (masked) at time index i, on one colour scale from 0; the images are
    labelled ``"{name} t={t:g}"``."""
    idx = select_times(ds, times, N_DEFAULT_TIMES)
    fields = [field_at(i) for i in idx]
    norm = norm_from_zero(fields)
    fig = new_figure(*map_size(ds, len(idx)))
    for ax, i, field in zip(panel_grid(fig, len(idx)), idx, fields):
        t = float(ds["time"].values[i])
        image = draw_map(ax, ds, field, label=f"{name} t={t:g}", cmap=cmap, norm=norm)
        ax.set_title(f"{title}, t = {t:g} s")
    fig.colorbar(image, ax=fig.axes, label=colorbar, shrink=0.8)
    set_title(fig, title_of(ds))
    return fig


def thickness_maps(ds: xr.Dataset, times=None, var: str = "h_m"):
    """``var`` at the saved times nearest ``times`` (:func:`time_maps`)."""
    check_2d(ds, var)
    return time_maps(ds, times, lambda i: masked_dry(ds, ds[var].values[i]), var, var,
                     axis_label(ds, var))


def water_table_depth(ds: xr.Dataset, index) -> np.ma.MaskedArray:
    """h_m - s at time ``index`` (the saved s, docs/model.md §11.1), masked where there are
    no grains (h_m at most the dry threshold)."""
    h_m = np.asarray(ds["h_m"].values[index], float)
    depth = h_m - saturated_thickness(ds, index)
    return np.ma.masked_where(~(h_m > dry_threshold(ds)), depth)


def water_table_maps(ds: xr.Dataset, times=None):
    """The water-table depth below the grains' top, h_m - s, at the saved times nearest
    ``times`` (:func:`time_maps`; 0: saturated)."""
    check_2d(ds)
    if not is_unsaturated(ds):
        raise DilaflowError("no unsaturated grain column (h_f < 0) in this output: no "
                            "water-table maps")
    return time_maps(ds, times, lambda i: water_table_depth(ds, i), "water_table_depth",
                     "water-table depth h_m - s", "depth of the water table below the "
                     "grains' top, h_m - s [m] (0: saturated)", cmap="YlOrBr")


def fluid_maps(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """Largest fluid speed |u_f| and first time h_f > dry over the saved times."""
    out = {}
    if {"u_f_x", "u_f_y"} <= set(ds.variables):
        wet = ds["h_f"].values > dry_threshold(ds)
        speed = np.hypot(ds["u_f_x"].values, ds["u_f_y"].values)
        out["fluid_speed_max"] = np.where(wet, speed, -np.inf).max(axis=0)
        out["fluid_speed_max"][~wet.any(axis=0)] = np.nan
    wet = ds["h_f"].values > dry_threshold(ds)
    first = np.argmax(wet, axis=0)
    out["fluid_arrival_time"] = np.where(wet.any(axis=0), ds["time"].values[first], np.nan)
    return out


def max_fields(ds: xr.Dataset, var: str = "h_m") -> dict[str, np.ndarray]:
    """The max/min maps of the run (``var``_max, default h_m_max, computed from ``var`` if
    absent; var = "h_f" for a pure-fluid run: with the fluid maps over the saved times),
    masked where ``var`` never exceeded the dry threshold; maps with nothing left dropped."""
    top = f"{var}_max"
    names = (top,) + (MAX_FIELDS[1:] if var == "h_m" else ())
    maps = {n: ds[n].values for n in names if n in ds and ds[n].dims == ("y", "x")}
    if top not in maps and var in ds:
        maps = {top: ds[var].max("time").values, **maps}
    if var == "h_f" and "h_f" in ds:
        maps.update(fluid_maps(ds))
    if not maps:
        raise DilaflowError(f"no max maps ({', '.join(names)}) nor {var} in this output")
    reached = maps[top] if top in maps else None
    out = {}
    for name, values in maps.items():
        never = ~np.isfinite(values)
        if reached is not None:
            never |= ~(reached > dry_threshold(ds))
        masked = np.ma.masked_where(never, values)
        if informative(masked):
            out[name] = masked
    return out


def max_maps(ds: xr.Dataset, var: str = "h_m"):
    """One panel per max/min map the run has (:func:`max_fields`)."""
    check_2d(ds)
    maps = max_fields(ds, var)
    if not maps:
        raise DilaflowError(f"no max map of {var} has a value above the dry threshold "
                            f"({dry_threshold(ds):g} m): nothing to draw")
    fig = new_figure(*map_size(ds, len(maps)))
    for ax, (name, values) in zip(panel_grid(fig, len(maps)), maps.items()):
        norm = centred_norm(values) if name in DIVERGING else None
        image = draw_map(ax, ds, values, label=name, cmap=CMAPS.get(name, "viridis"),
                         norm=norm)
        label = axis_label(ds, name) if name in ds else COMPUTED_LABELS.get(name, name)
        fig.colorbar(image, ax=ax, label=label, shrink=0.9)
        ax.set_title(TITLES.get(name, name))
    set_title(fig, title_of(ds))
    return fig


def max_path(path: Path, kind: str = "max") -> Path:
    return path.with_name(f"{path.stem}_{kind}{path.suffix or '.png'}")


def save_maps(ds: xr.Dataset, path, times=None) -> list[Path]:
    """Thickness maps (at ``times``, nearest saved) in ``path``, max maps beside it."""
    path = Path(path)
    if times is not None:
        select_times(ds, times)                # saved-range check, one-line error
    water = is_unsaturated(ds)
    check_writable(path), check_writable(max_path(path))
    if water:
        check_writable(max_path(path, "water_table"))
    var = main_layer(ds)
    thickness = thickness_maps(ds, times, var=var)
    maxima = max_maps(ds, var=var)
    paths = [save_figure(thickness, path), save_figure(maxima, max_path(path))]
    if water:
        paths.append(save_figure(water_table_maps(ds, times),
                                 max_path(path, "water_table")))
    return paths


def map_frames(ds: xr.Dataset):
    """A figure with the run's main layer (dataset.main_layer) over the bed and ``draw(i)``
    for frame i: the title is fixed (wrapped to the frame), the time stamp inside the map."""
    var = main_layer(ds)
    check_2d(ds, var)
    values = ds[var].values
    fig = new_figure(*map_size(ds, 1, width=7.0))
    ax = fig.subplots()
    norm = norm_from_zero([masked_dry(ds, values)])
    image = draw_map(ax, ds, masked_dry(ds, values[0]), label=var, norm=norm)
    fig.colorbar(image, ax=ax, label=axis_label(ds, var), shrink=0.8)
    ax.set_title(f"{var} over the bed")
    stamp = corner_text(ax, "", "time")                    # the frame's time
    stamp.set_position((0.01, 0.985))
    set_title(fig, title_of(ds))
    times = ds["time"].values

    def draw(i: int):
        image.set_data(masked_dry(ds, values[i]))
        stamp.set_text(f"t = {float(times[i]):.4g} s")
        return [image, stamp]
    draw(0)
    return fig, draw


def animate_maps(ds: xr.Dataset, path, fps: int = 10) -> Path:
    """One frame per saved time: the run's main layer over the bed (.gif via Pillow, .mp4
    via ffmpeg)."""
    return write_movie(path, fps, lambda: map_frames(ds), ds.sizes["time"])
