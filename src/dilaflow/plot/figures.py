"""Figures from saved datasets only (no solver imports): 0D time series, 1D profiles, x-t diagram.

Figures are built on the Agg canvas directly (no pyplot, no global backend state). Every line
carries a label naming its variable (and time, for profiles), which the tests read back.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib import cm
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from dilaflow.errors import DilaflowError, OutputError
from dilaflow.io.output import atomic_write, check_writable

VELOCITIES = (("v", "-"), ("u", "--"), ("u_f", ":"))
PRESSURES = (("p_e_base", "-"), ("p_s_base", "--"))
N_DEFAULT_PROFILES = 5


def new_figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def axis_label(ds: xr.Dataset, name: str) -> str:
    attrs = ds[name].attrs
    units = attrs.get("units", "")
    return f"{name} [{units}]" if units else name


def title_of(ds: xr.Dataset) -> str:
    return str(ds.attrs.get("title", ds.attrs.get("case_name", "dilaflow")))


def figure_for(ds: xr.Dataset, times=None) -> Figure:
    """The standard figure: time series (0D, no ``x``), profiles + x-t diagram (1D), or
    thickness maps over a hillshade (2D, ``y`` present)."""
    if "time" not in ds.dims:
        raise OutputError("dataset has no time dimension: not a dilaflow output")
    if "y" in ds.dims:
        from dilaflow.plot.maps2d import thickness_maps          # 2D (max maps: maps2d.max_maps)
        if times is not None:
            select_times(ds, times)
        return thickness_maps(ds, times)
    if "x" in ds.dims:
        return plot_1d(ds, times)
    if times is not None:
        raise DilaflowError("--times applies to 1D and 2D outputs only (this one has no x "
                            "dimension)")
    return plot_0d(ds)


# ---------------------------------------------------------------------------- 0D
def plot_0d(ds: xr.Dataset) -> Figure:
    fig = new_figure(10, 7)
    axes = fig.subplots(2, 2, sharex=True)
    t = ds["time"].values
    series_panel(axes[0, 0], ds, t, VELOCITIES, "velocities", "velocity [m s-1]")
    series_panel(axes[0, 1], ds, t, PRESSURES, "basal pressures", "pressure [Pa]")
    series_panel(axes[1, 0], ds, t, (("phi", "-"),), "solid volume fraction",
                 axis_label(ds, "phi") if "phi" in ds else "phi")
    energy_panel(axes[1, 1], ds, t)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    for ax in axes.ravel():
        ax.ticklabel_format(axis="y", useOffset=False)
    fig.suptitle(title_of(ds))
    return fig


def series_panel(ax, ds, t, names, title: str, ylabel: str) -> None:
    for name, style in names:
        if name in ds:
            ax.plot(t, ds[name].values, style, label=name)
    ax.set_title(title)
    ax.set_ylabel(ylabel)
    if ax.lines:
        ax.legend(loc="best")


def energy_panel(ax, ds, t) -> None:
    ax.set_title("energy")
    if "energy" in ds:
        ax.plot(t, ds["energy"].values, "-", label="energy")
        ax.set_ylabel(axis_label(ds, "energy"))
    if "dissipation" in ds:
        twin = ax.twinx()
        twin.plot(t, ds["dissipation"].values, "--", color="tab:red", label="dissipation")
        twin.set_ylabel(axis_label(ds, "dissipation"))
        twin.ticklabel_format(axis="y", useOffset=False)
        ax.legend(ax.lines + twin.lines, [ln.get_label() for ln in ax.lines + twin.lines],
                  loc="best")


# ---------------------------------------------------------------------------- 1D
def select_times(ds: xr.Dataset, times=None) -> np.ndarray:
    """Indices of the saved times nearest to ``times`` (default: 5 spread over the run)."""
    saved = ds["time"].values
    if times is None:
        count = min(N_DEFAULT_PROFILES, saved.size)
        return np.unique(np.linspace(0, saved.size - 1, count).round().astype(int))
    out = []
    for t in times:
        if not saved[0] - 1e-9 <= t <= saved[-1] + 1e-9:
            raise DilaflowError(f"--times {t:g}: outside the saved times "
                                f"[{saved[0]:g}, {saved[-1]:g}] s")
        out.append(int(np.abs(saved - t).argmin()))
    return np.array(out)


def time_colors(n: int):
    return [cm.viridis(v) for v in np.linspace(0.0, 0.9, max(n, 1))]


def plot_1d(ds: xr.Dataset, times=None) -> Figure:
    fig = new_figure(11, 11)
    axes = fig.subplots(5, 1, sharex=True)
    idx = select_times(ds, times)
    layers_panel(axes[0], ds, idx)
    profile_panel(axes[1], ds, idx, (("phi", "-"),), "solid volume fraction", "phi [1]")
    profile_panel(axes[2], ds, idx, VELOCITIES, "velocities (v -, u --, u_f :)",
                  "velocity [m s-1]")
    profile_panel(axes[3], ds, idx, (("p_e_base", "-"),), "excess pore pressure at the bed",
                  "p_e_base [Pa]")
    xt_panel(fig, axes[4], ds, "h_m")
    axes[4].set_xlabel(axis_label(ds, "x"))
    fig.suptitle(title_of(ds))
    return fig


def bed_of(ds: xr.Dataset) -> np.ndarray:
    if "b" not in ds:
        return np.zeros(ds.sizes["x"])
    b = ds["b"]
    return (b.isel(time=0) if "time" in b.dims else b).values


def layers_panel(ax, ds: xr.Dataset, idx) -> None:
    """Bed, mixture top b + h_m (solid) and free surface b + h_m + h_f (dashed)."""
    x, b = ds["x"].values, bed_of(ds)
    ax.fill_between(x, b.min() - 0.05 * (np.ptp(b) + 1e-12), b, color="0.75", label="bed")
    ax.plot(x, b, "k-", lw=1, label="b")
    for color, i in zip(time_colors(len(idx)), idx):
        t = float(ds["time"].values[i])
        top = b + ds["h_m"].values[i]
        ax.plot(x, top, "-", color=color, label=f"b+h_m t={t:g}")
        if "h_f" in ds:
            ax.plot(x, top + ds["h_f"].values[i], "--", color=color, label=f"eta t={t:g}")
    last = idx[-1]
    ax.fill_between(x, b, b + ds["h_m"].values[last], color="tab:brown", alpha=0.3)
    ax.set_title("layers: mixture top (-) and free surface (--)")
    ax.set_ylabel("elevation [m]")
    ax.legend(loc="upper right", fontsize="x-small", ncol=2)


def profile_panel(ax, ds, idx, names, title: str, ylabel: str) -> None:
    x = ds["x"].values
    for color, i in zip(time_colors(len(idx)), idx):
        t = float(ds["time"].values[i])
        for name, style in names:
            if name in ds:
                ax.plot(x, ds[name].values[i], style, color=color, label=f"{name} t={t:g}")
    ax.set_title(title)
    ax.set_ylabel(ylabel)


def xt_panel(fig, ax, ds, name: str) -> None:
    mesh = ax.pcolormesh(ds["x"].values, ds["time"].values, ds[name].values,
                         shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=axis_label(ds, name))
    ax.set_title(f"x-t diagram of {name}")
    ax.set_ylabel("time [s]")


# -------------------------------------------------------------------------- files
def save_figure(fig: Figure, path) -> Path:
    """Save to ``path`` atomically (format from the suffix); nothing is left behind on failure."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format=fmt), "figure")


def default_figure_path(nc_path) -> Path:
    return Path(nc_path).with_suffix(".png")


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


def animation_frames(ds: xr.Dataset):
    """A figure with layers, phi and velocity profiles, and ``draw(i)`` for frame i."""
    fig = new_figure(9, 7)
    axes = fig.subplots(3, 1, sharex=True)
    x, b = ds["x"].values, bed_of(ds)
    axes[0].fill_between(x, b.min() - 0.05 * (np.ptp(b) + 1e-12), b, color="0.75")
    lines = {"b+h_m": axes[0].plot(x, b, "-", color="tab:brown", label="b+h_m")[0]}
    if "h_f" in ds:
        lines["eta"] = axes[0].plot(x, b, "--", color="tab:blue", label="eta")[0]
    lines["phi"] = axes[1].plot(x, ds["phi"].values[0], "-", label="phi")[0]
    for name, style in VELOCITIES:
        if name in ds:
            lines[name] = axes[2].plot(x, ds[name].values[0], style, label=name)[0]
    set_movie_limits(ds, axes, b)
    for ax, label in zip(axes, ("elevation [m]", "phi [1]", "velocity [m s-1]")):
        ax.set_ylabel(label)
        ax.legend(loc="upper right", fontsize="small")
    axes[2].set_xlabel(axis_label(ds, "x"))

    def draw(i: int):
        top = b + ds["h_m"].values[i]
        lines["b+h_m"].set_ydata(top)
        if "eta" in lines:
            lines["eta"].set_ydata(top + ds["h_f"].values[i])
        for name in ("phi",) + tuple(n for n, _ in VELOCITIES if n in lines):
            lines[name].set_ydata(ds[name].values[i])
        fig.suptitle(f"{title_of(ds)}   t = {float(ds['time'].values[i]):.4g} s")
        return list(lines.values())
    return fig, draw


def span(values: np.ndarray) -> tuple[float, float]:
    lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
    pad = 0.05 * (hi - lo) if hi > lo else 0.05 * max(abs(hi), 1e-3)
    return lo - pad, hi + pad


def set_movie_limits(ds, axes, b) -> None:
    eta = b + ds["h_m"].values + (ds["h_f"].values if "h_f" in ds else 0.0)
    axes[0].set_ylim(*span(np.concatenate([b, eta.ravel()])))
    axes[1].set_ylim(*span(ds["phi"].values))
    speeds = [ds[n].values for n, _ in VELOCITIES if n in ds]
    if speeds:
        axes[2].set_ylim(*span(np.concatenate([s.ravel() for s in speeds])))


def animate(ds: xr.Dataset, path, fps: int = 10) -> Path:
    """Animated 1D profiles, one frame per saved time (.gif via Pillow, .mp4 via ffmpeg)."""
    from matplotlib.animation import FuncAnimation
    if "x" not in ds.dims:
        raise DilaflowError("animate needs a 1D output (an x dimension); this one is 0D: "
                            "use dilaflow plot")
    path = check_writable(path)
    writer = movie_writer(path, fps)
    fig, draw = animation_frames(ds)
    movie = FuncAnimation(fig, draw, frames=ds.sizes["time"], blit=False, repeat=False)
    return save_movie(movie, path, writer)


def save_movie(movie, path, writer) -> Path:
    """Save an animation atomically (the temporary file keeps the movie's extension)."""
    return atomic_write(path, lambda tmp: movie.save(tmp, writer=writer), "animation",
                        suffix=f".tmp{Path(path).suffix}")
