"""2D outputs on the command line: ``dilaflow plot`` (two PNG files of maps over a hillshade,
drawn by :mod:`dilaflow.plot.maps2d`) and ``dilaflow animate`` (one thickness map per saved time).

``save_maps(ds, FIG.png)`` writes the thickness maps to ``FIG.png`` and the max maps
(h_m_max, speed_max, p_e_base_max, p_e_base_min, arrival_time) to ``FIG_max.png``, each
atomically. A pure-fluid run (no grains: the phi = 0 limit) is mapped by h_f instead.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.colors import Normalize

from dilaflow.plot import maps2d
from dilaflow.errors import DilaflowError
from dilaflow.io.output import check_writable
from dilaflow.plot.figures import (axis_label, movie_writer, new_figure, save_movie,
    select_times, title_of)


def max_path(path: Path) -> Path:
    return path.with_name(f"{path.stem}_max{path.suffix or '.png'}")


def save_maps(ds: xr.Dataset, path, times=None) -> list[Path]:
    """Thickness maps (at ``times``, nearest saved) in ``path``, max maps beside it."""
    path = Path(path)
    if times is not None:
        select_times(ds, times)                # saved-range check, one-line error
    check_writable(path), check_writable(max_path(path))
    var = layer_of(ds)
    thickness = maps2d.thickness_maps(ds, times, var=var)
    maxima = maps2d.max_maps(ds, var=var)
    return [maps2d.save_png(thickness, path), maps2d.save_png(maxima, max_path(path))]


def layer_of(ds: xr.Dataset) -> str:
    """The layer to map: h_m, or h_f for a pure-fluid run (no grains anywhere, ever)."""
    has_grains = "h_m" in ds and bool((ds["h_m"] > maps2d.dry_threshold(ds)).any())
    return "h_f" if not has_grains and "h_f" in ds else "h_m"


def wet(ds: xr.Dataset, field: np.ndarray) -> np.ma.MaskedArray:
    return np.ma.masked_where(~(field > maps2d.dry_threshold(ds)), field)


def animate_maps(ds: xr.Dataset, path, fps: int = 10, var: str | None = None) -> Path:
    """One frame per saved time: ``var`` (default :func:`layer_of`) over the hillshade
    (.gif via Pillow, .mp4 via ffmpeg)."""
    from matplotlib.animation import FuncAnimation
    maps2d.check_2d(ds)
    var = var or layer_of(ds)
    if var not in ds or ds[var].dims != ("time", "y", "x"):
        raise DilaflowError(f"no field {var!r} on (time, y, x) in this output")
    path = check_writable(path)
    writer = movie_writer(path, fps)
    values = ds[var].values
    fig = new_figure(7, 6)
    ax = fig.subplots()
    norm = Normalize(0.0, float(np.nanmax(values)) or 1.0)
    image = maps2d.draw_map(ax, ds, wet(ds, values[0]), label=var, norm=norm)
    fig.colorbar(image, ax=ax, label=axis_label(ds, var), shrink=0.8)
    times = ds["time"].values

    def draw(i: int):
        image.set_data(wet(ds, values[i]))
        ax.set_title(f"{title_of(ds)}   {var}, t = {float(times[i]):.4g} s")
        return [image]
    draw(0)
    movie = FuncAnimation(fig, draw, frames=len(times), blit=False, repeat=False)
    return save_movie(movie, path, writer)
