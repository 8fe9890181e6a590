"""The figure canvas: Agg figures without pyplot (no global backend state), titles wrapped
to the figure's width, axis labels with units, colours per saved time, y-limits with a
margin, and movies: their writer, the time stamp inside a panel, the atomic save."""
from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib import cm
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from dilaflow.errors import DilaflowError
from dilaflow.io.output import atomic_write, check_writable

TITLE_SIZE = 12.0       # points, suptitle
CHAR_WIDTH = 0.62       # mean glyph width of the default font, in font sizes (wrapping)


def new_figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path) -> Path:
    """Save to ``path`` atomically (format from the suffix); nothing is left behind on failure."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format=fmt), "figure")


def axis_label(ds: xr.Dataset, name: str) -> str:
    attrs = ds[name].attrs if name in ds.variables else {}
    units = attrs.get("units", "")
    return f"{name} [{units}]" if units else name


def title_of(ds: xr.Dataset) -> str:
    return str(ds.attrs.get("title", ds.attrs.get("case_name", "dilaflow")))


def wrapped(text: str, width_in: float, fontsize: float = TITLE_SIZE) -> str:
    """``text`` broken into lines that fit ``width_in`` inches at ``fontsize`` points."""
    chars = max(int(width_in * 72.0 / (CHAR_WIDTH * fontsize)), 10)
    return "\n".join(textwrap.wrap(text, chars)) or text


def set_title(fig: Figure, text: str) -> None:
    """The figure's title, wrapped to its width (a long case description stays inside)."""
    fig.suptitle(wrapped(text, fig.get_figwidth() - 0.3), fontsize=TITLE_SIZE)


def panel_grid(fig: Figure, n: int, sharex: bool = False) -> list:
    """``n`` axes in two columns (one for n = 1), row by row; a spare cell of the grid is
    removed."""
    cols = min(n, 2)
    axes = list(fig.subplots(-(-n // cols), cols, squeeze=False, sharex=sharex).ravel())
    for ax in axes[n:]:
        fig.delaxes(ax)
    return axes[:n]


def time_colors(n: int):
    return [cm.viridis(v) for v in np.linspace(0.0, 0.9, max(n, 1))]


def span(values: np.ndarray) -> tuple[float, float]:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return -1.0, 1.0
    lo, hi = float(values.min()), float(values.max())
    pad = 0.05 * (hi - lo) if hi > lo else 0.05 * max(abs(hi), 1e-3)
    return lo - pad, hi + pad

# ---------------------------------------------------------------------- animation
def movie_writer(path: Path, fps: int):
    from matplotlib import animation
    suffix = path.suffix.lower()
    if suffix == ".gif":
        return animation.PillowWriter(fps=fps)
    if suffix == ".mp4":
        if not animation.FFMpegWriter.isAvailable():
            raise DilaflowError(f"{path}: writing .mp4 needs ffmpeg on PATH; use a .gif name")
        return animation.FFMpegWriter(fps=fps)
    raise DilaflowError(f"{path}: unknown movie format {suffix!r}; must be .gif or .mp4")


def corner_text(ax, text: str, gid: str, fontsize: str = "medium"):
    """``text`` inside ``ax`` (top left, on a white box): never clipped."""
    return ax.text(0.01, 0.96, text, transform=ax.transAxes, ha="left", va="top",
                   fontsize=fontsize, gid=gid,
                   bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.6",
                         "alpha": 0.9})


def write_movie(path, fps: int, frames, count: int) -> Path:
    """Write a movie of ``count`` frames to ``path`` atomically (.gif via Pillow, .mp4 via
    ffmpeg); ``frames()`` gives the figure and ``draw(i)`` for frame i, built once the path
    and the writer are known to work."""
    from matplotlib.animation import FuncAnimation
    path = check_writable(path)
    writer = movie_writer(path, fps)
    fig, draw = frames()
    movie = FuncAnimation(fig, draw, frames=count, blit=False, repeat=False)
    return atomic_write(path, lambda tmp: movie.save(tmp, writer=writer), "animation",
                        suffix=f".tmp{path.suffix}")
