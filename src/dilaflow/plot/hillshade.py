"""2D outputs on the command line: ``dilaflow plot`` (:func:`save_maps`: FIG.png,
FIG_max.png and, for unsaturated grain columns, FIG_water_table.png) and ``dilaflow
animate`` (:func:`animate_maps`); what each shows: docs/plots.md, "2D: maps"."""
from __future__ import annotations

from pathlib import Path

import xarray as xr

from dilaflow.plot import maps2d
from dilaflow.io.output import check_writable
from dilaflow.plot.canvas import axis_label, corner_text, new_figure, save_figure, set_title, \
    title_of, write_movie
from dilaflow.plot.dataset import is_unsaturated, main_layer, select_times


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
    thickness = maps2d.thickness_maps(ds, times, var=var)
    maxima = maps2d.max_maps(ds, var=var)
    paths = [save_figure(thickness, path), save_figure(maxima, max_path(path))]
    if water:
        paths.append(save_figure(maps2d.water_table_maps(ds, times),
                                 max_path(path, "water_table")))
    return paths


def map_frames(ds: xr.Dataset):
    """A figure with the run's main layer (dataset.main_layer) over the bed and ``draw(i)``
    for frame i: the title is fixed (wrapped to the frame), the time stamp inside the map."""
    var = main_layer(ds)
    maps2d.check_2d(ds, var)
    values = ds[var].values
    fig = new_figure(*maps2d.map_size(ds, 1, width=7.0))
    ax = fig.subplots()
    norm = maps2d.norm_from_zero([maps2d.masked_dry(ds, values)])
    image = maps2d.draw_map(ax, ds, maps2d.masked_dry(ds, values[0]), label=var, norm=norm)
    fig.colorbar(image, ax=ax, label=axis_label(ds, var), shrink=0.8)
    ax.set_title(f"{var} over the bed")
    stamp = corner_text(ax, "", "time")                    # the frame's time
    stamp.set_position((0.01, 0.985))
    set_title(fig, title_of(ds))
    times = ds["time"].values

    def draw(i: int):
        image.set_data(maps2d.masked_dry(ds, values[i]))
        stamp.set_text(f"t = {float(times[i]):.4g} s")
        return [image, stamp]
    draw(0)
    return fig, draw


def animate_maps(ds: xr.Dataset, path, fps: int = 10) -> Path:
    """One frame per saved time: the run's main layer over the bed (.gif via Pillow, .mp4
    via ffmpeg)."""
    return write_movie(path, fps, lambda: map_frames(ds), ds.sizes["time"])
