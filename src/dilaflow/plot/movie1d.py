"""The 1D movie: one frame per saved time of the run's panels, on y-limits fixed over the
run, the time stamp inside the top panel (docs/plots.md)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from dilaflow.errors import DilaflowError
from dilaflow.plot.canvas import axis_label, corner_text, set_title, span, title_of, write_movie
from dilaflow.plot.dataset import bed_of, dry_threshold, free_surface, wet_values, \
    water_table_inside
from dilaflow.plot.figures import Layout1D, shade_grains, stacked_axes


def animation_frames(ds: xr.Dataset):
    """A figure with the panels the run has (:meth:`Layout1D.panels`) and ``draw(i)`` for
    frame i (what a frame shows: docs/plots.md, "1D")."""
    lay = Layout1D(ds)
    kinds = lay.panels()
    fig, axes = stacked_axes(kinds, 9, 1.2, 2.2)
    x, b = ds["x"].values, bed_of(ds)
    nan = np.full_like(x, np.nan, dtype=float)
    ax = axes["layers"]
    ax.fill_between(x, b.min() - 0.05 * (np.ptp(b) + 1e-12), b, color="0.75")
    lines = {}
    if lay.grains:
        lines["b+h_m"] = ax.plot(x, nan, "-", color="tab:brown", label="b+h_m")[0]
    if lay.fluid:
        where = axes["surface"] if lay.separate_surface else ax
        lines["eta"] = where.plot(x, nan, "--", color="tab:blue", label="eta")[0]
    if lay.unsaturated:
        lines["water table"] = ax.plot(x, nan, ":", color="tab:blue", lw=1.6,
                                       label="water table")[0]
    shades = []
    if lay.phi:
        lines["phi"] = axes["phi"].plot(x, nan, "-", label="phi")[0]
    for name, style in lay.velocities:
        lines[name] = axes["velocities"].plot(x, nan, style, label=name)[0]
    set_movie_limits(ds, axes, b, lay)
    labels = {"surface": "eta [m]", "layers": "elevation [m]", "phi": axis_label(ds, "phi"),
              "velocities": "velocity [m s-1]"}
    for kind, a in axes.items():
        a.set_ylabel(labels[kind])
        if a.lines:
            a.legend(loc="upper right", fontsize="small")
    axes[kinds[-1]].set_xlabel(axis_label(ds, "x"))
    stamp = corner_text(axes[kinds[0]], "", "time")        # the frame's time
    set_title(fig, title_of(ds))
    thr = dry_threshold(ds)

    def draw(i: int):
        h_m = ds["h_m"].values[i] if "h_m" in ds else 0.0 * b
        top = b + h_m
        if "b+h_m" in lines:
            lines["b+h_m"].set_ydata(np.where(h_m > thr, top, np.nan))
        if "eta" in lines:
            lines["eta"].set_ydata(free_surface(ds, top, i))
        if "water table" in lines:
            lines["water table"].set_ydata(water_table_inside(ds, i))
        for name in [n for n in ("phi", "v", "u", "u_f") if n in lines]:
            lines[name].set_ydata(wet_values(ds, name, i))
        if lay.unsaturated:                      # the frame's saturated and dry grains
            for shade in shades:
                shade.remove()
            shades[:] = shade_grains(ax, ds, i, True)
        stamp.set_text(f"t = {float(ds['time'].values[i]):.4g} s")
        return list(lines.values()) + shades + [stamp]
    draw(0)
    return fig, draw


def set_movie_limits(ds, axes, b, lay: Layout1D) -> None:
    top = b + (ds["h_m"].values if "h_m" in ds else 0.0)
    levels = [b]
    if lay.grains:
        levels.append(np.ravel(top))
    if lay.fluid:
        eta = free_surface(ds, top).ravel()
        if lay.separate_surface:
            axes["surface"].set_ylim(*span(eta))
        else:
            levels.append(eta)
    axes["layers"].set_ylim(*span(np.concatenate(levels)))
    if lay.phi:
        axes["phi"].set_ylim(*span(wet_values(ds, "phi")))
    if lay.velocities:
        axes["velocities"].set_ylim(*span(np.concatenate(
            [wet_values(ds, n).ravel() for n, _ in lay.velocities])))


def animate(ds: xr.Dataset, path, fps: int = 10) -> Path:
    """Animated 1D profiles, one frame per saved time (.gif via Pillow, .mp4 via ffmpeg)."""
    if "x" not in ds.dims:
        raise DilaflowError("animate needs a 1D output (an x dimension); this one is 0D: "
                            "use dilaflow plot")
    return write_movie(path, fps, lambda: animation_frames(ds), ds.sizes["time"])
