"""2D outputs on the command line: ``dilaflow plot`` (two PNG files of maps over a hillshade,
drawn by :mod:`dilaflow.plot.maps2d`) and ``dilaflow animate`` (one thickness map per saved time,
the time stamp inside the map).

``save_maps(ds, FIG.png)`` writes the thickness maps to ``FIG.png`` and the max maps
the run has (maps2d.max_maps) to ``FIG_max.png``, each atomically, and, for a run with
unsaturated grain columns (h_f < 0 somewhere), the water-table depth maps
(maps2d.water_table_maps) to ``FIG_water_table.png``. A pure-fluid run (no grains: the
phi = 0 limit) is mapped by h_f instead.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.colors import Normalize

from dilaflow.plot import maps2d
from dilaflow.errors import DilaflowError
from dilaflow.io.output import check_writable
from dilaflow.plot.figures import (axis_label, is_unsaturated, main_layer, movie_writer,
    new_figure, save_movie, select_times, set_title, time_stamp, title_of)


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
    var = layer_of(ds)
    thickness = maps2d.thickness_maps(ds, times, var=var)
    maxima = maps2d.max_maps(ds, var=var)
    paths = [maps2d.save_png(thickness, path), maps2d.save_png(maxima, max_path(path))]
    if water:
        paths.append(maps2d.save_png(maps2d.water_table_maps(ds, times),
                                     max_path(path, "water_table")))
    return paths


def layer_of(ds: xr.Dataset) -> str:
    """The layer to map: h_m, or h_f for a pure-fluid run (no grains anywhere, ever)."""
    return main_layer(ds)


def wet(ds: xr.Dataset, field: np.ndarray) -> np.ma.MaskedArray:
    return maps2d.masked_dry(ds, field)


def map_frames(ds: xr.Dataset, var: str | None = None):
    """A figure with ``var`` (default :func:`layer_of`) over the bed and ``draw(i)`` for
    frame i: the title is fixed (wrapped to the frame), the time stamp inside the map."""
    maps2d.check_2d(ds)
    var = var or layer_of(ds)
    if var not in ds or ds[var].dims != ("time", "y", "x"):
        raise DilaflowError(f"no field {var!r} on (time, y, x) in this output")
    values = ds[var].values
    fig = new_figure(*maps2d.map_size(ds, 1, width=7.0))
    ax = fig.subplots()
    wet_all = wet(ds, values)
    norm = Normalize(0.0, float(np.ma.max(wet_all)) if wet_all.count() else 1.0)
    image = maps2d.draw_map(ax, ds, wet(ds, values[0]), label=var, norm=norm)
    fig.colorbar(image, ax=ax, label=axis_label(ds, var), shrink=0.8)
    ax.set_title(f"{var} over the bed")
    stamp = time_stamp(ax)
    stamp.set_position((0.01, 0.985))
    set_title(fig, title_of(ds))
    times = ds["time"].values

    def draw(i: int):
        image.set_data(wet(ds, values[i]))
        stamp.set_text(f"t = {float(times[i]):.4g} s")
        return [image, stamp]
    draw(0)
    return fig, draw


def animate_maps(ds: xr.Dataset, path, fps: int = 10, var: str | None = None) -> Path:
    """One frame per saved time: ``var`` (default :func:`layer_of`) over the bed
    (.gif via Pillow, .mp4 via ffmpeg)."""
    from matplotlib.animation import FuncAnimation
    fig, draw = map_frames(ds, var)
    path = check_writable(path)
    writer = movie_writer(path, fps)
    movie = FuncAnimation(fig, draw, frames=ds.sizes["time"], blit=False, repeat=False)
    return save_movie(movie, path, writer)
