"""The standard figure of a saved dataset (no solver imports): 0D time series, 1D profiles
and the x-t diagram (2D maps: :mod:`dilaflow.plot.maps2d`); what a figure shows:
docs/plots.md. Every line carries a label naming its variable (and time, for profiles).
"""
from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from dilaflow.errors import DilaflowError, OutputError
from dilaflow.plot.canvas import axis_label, corner_text, new_figure, panel_grid, save_figure, \
    set_title, span, time_colors, title_of
from dilaflow.plot.dataset import bed_of, constant, dry_threshold, finite_values, free_surface, \
    has_layer, is_unsaturated, layer_of_field, main_layer, saturated_thickness, select_times, \
    water_table_inside, wet_values
from dilaflow.plot.maps2d import thickness_maps

VELOCITIES = (("v", "-"), ("u", "--"), ("u_f", ":"))
PRESSURES = (("p_e_base", "-"), ("p_s_base", "--"))
SURFACE_APART = 2.0     # free surface higher than this many mixture heights above it: own panel


def figure_for(ds: xr.Dataset, times=None) -> Figure:
    """The standard figure: time series (0D, no ``x``), profiles + x-t diagram (1D), or
    thickness maps over a hillshade (2D, ``y`` present)."""
    if "time" not in ds.dims:
        raise OutputError("dataset has no time dimension: not a dilaflow output")
    if "y" in ds.dims:
        if times is not None:
            select_times(ds, times)
        return thickness_maps(ds, times, var=main_layer(ds))
    if "x" in ds.dims:
        return plot_1d(ds, times)
    if times is not None:
        raise DilaflowError("--times applies to 1D and 2D outputs only (this one has no x "
                            "dimension)")
    return plot_0d(ds)


# ---------------------------------------------------------------------------- 0D
def plot_0d(ds: xr.Dataset) -> Figure:
    """One panel per group of series the file has (docs/plots.md, "0D"); a series that is
    NaN throughout is left out, a panel without series is not drawn."""
    t = ds["time"].values
    has = [n for n in ds.data_vars if ds[n].dims == ("time",)
           and np.isfinite(ds[n].values).any()]
    panels = [(title, names, ylabel) for title, names, ylabel in (
        ("velocities", VELOCITIES, "velocity [m s-1]"),
        ("basal pressures", PRESSURES, "pressure [Pa]"),
        ("solid volume fraction", (("phi", "-"),), axis_label(ds, "phi")),
    ) if any(n in has for n, _ in names)]
    if "water_table" in has and "h_m" in has and (
            constant(ds["water_table"].values) is None or np.any(ds["h_f"].values < 0.0)):
        panels.append(("grain column and water table",
                       (("h_m", "-"), ("water_table", "--")), "height above the bed [m]"))
    energy = [n for n in ("energy", "dissipation") if n in has]
    count = len(panels) + bool(energy)
    if count == 0:
        raise OutputError("0D output without any time series to plot")
    fig = new_figure(10, 3.6 * -(-count // 2) + 0.6)
    axes = panel_grid(fig, count, sharex=True)
    for ax, (title, names, ylabel) in zip(axes, panels):
        series_panel(ax, ds, t, [(n, s) for n, s in names if n in has], title, ylabel)
    if energy:
        energy_panel(axes[len(panels)], ds, t)
    cols = min(count, 2)
    for k, ax in enumerate(axes):
        if k + cols >= count:                      # nothing below it: the time axis
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("time [s]")
        ax.ticklabel_format(axis="y", useOffset=False)
    set_title(fig, title_of(ds))
    return fig


def series_panel(ax, ds, t, names, title: str, ylabel: str) -> None:
    for name, style in names:
        ax.plot(t, ds[name].values, style, label=name)
    if any(n == "p_e_base" for n, _ in names):
        ax.axhline(0.0, color="0.5", lw=0.6, zorder=0)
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


class Layout1D:
    """Which 1D panels a run has: grains, an upper fluid layer, a free surface far above the
    mixture (its own panel), the velocities that exist, the excess pore pressure."""

    def __init__(self, ds: xr.Dataset):
        self.grains, self.fluid = has_layer(ds, "h_m"), has_layer(ds, "h_f")
        b = bed_of(ds)
        self.separate_surface = False
        if self.grains and self.fluid:
            top = b + ds["h_m"].values
            eta = top + ds["h_f"].values
            height = float(np.nanmax(top) - np.nanmin(b))
            gap = float(np.nanmax(eta) - np.nanmax(top))
            self.separate_surface = gap > SURFACE_APART * max(height, 1e-12)
        self.unsaturated = is_unsaturated(ds)
        self.notes = []                 # "name = value throughout": a constant, no panel
        self.velocities = [(n, s) for n, s in VELOCITIES if self.varies(ds, n)]
        self.phi = self.varies(ds, "phi")
        self.pressure = self.varies(ds, "p_e_base")

    def varies(self, ds: xr.Dataset, name: str) -> bool:
        """Whether ``name`` gets a line: its layer exists and it takes more than one value
        there (a constant is noted in the layers panel instead)."""
        if name not in ds or not has_layer(ds, layer_of_field(name)):
            return False
        values = wet_values(ds, name)
        value = constant(values)
        if value is not None:
            self.notes.append(f"{name} = {value:.4g} throughout")
        return value is None and finite_values(values).size > 0

    def panels(self, *more) -> list:
        """The panels, top to bottom: [free surface], layers, [phi], [velocities], ``more``."""
        return (["surface"] * self.separate_surface + ["layers"] + ["phi"] * self.phi
                + ["velocities"] * bool(self.velocities) + list(more))


def stacked_axes(kinds, width: float, base: float, per: float):
    """(figure, {kind: axes}): one panel per kind, stacked, x shared, each ``per`` inches
    high (a free-surface panel 0.6 of it) plus ``base``."""
    ratios = [0.6 if k == "surface" else 1.0 for k in kinds]
    fig = new_figure(width, base + per * sum(ratios))
    axes = fig.subplots(len(kinds), 1, sharex=True, squeeze=False,
                        gridspec_kw={"height_ratios": ratios})
    return fig, dict(zip(kinds, axes[:, 0]))


def plot_1d(ds: xr.Dataset, times=None) -> Figure:
    """Panels (top to bottom): [free surface], layers, [phi], [velocities], [p_e_base],
    x-t diagram of the run's layer; each [panel] only when the run has that quantity."""
    idx = select_times(ds, times)
    lay = Layout1D(ds)
    fig, axes = stacked_axes(lay.panels(*["pressure"] * lay.pressure, "xt"), 11, 1.0, 2.1)
    if lay.separate_surface:
        surface_panel(axes["surface"], ds, idx)
    layers_panel(axes["layers"], ds, idx, surface=lay.fluid and not lay.separate_surface)
    if lay.notes:                   # fields that keep one value over the run: no panel
        corner_text(axes["layers"], "; ".join(lay.notes), "constants", "small")
    if lay.phi:
        profile_panel(axes["phi"], ds, idx, (("phi", "-"),), "solid volume fraction "
                      "(dry bed blank)", axis_label(ds, "phi"))
    if lay.velocities:
        styles = ", ".join(f"{n} {s}" for n, s in lay.velocities)
        profile_panel(axes["velocities"], ds, idx, lay.velocities,
                      f"velocities ({styles})", "velocity [m s-1]")
    if lay.pressure:
        profile_panel(axes["pressure"], ds, idx, (("p_e_base", "-"),),
                      "excess pore pressure at the bed", axis_label(ds, "p_e_base"))
        axes["pressure"].axhline(0.0, color="0.5", lw=0.6, zorder=0)
    xt_panel(fig, axes["xt"], ds, main_layer(ds))
    axes["xt"].set_xlabel(axis_label(ds, "x"))
    set_title(fig, title_of(ds))
    return fig


def layers_panel(ax, ds: xr.Dataset, idx, surface: bool = True) -> None:
    """The layers panel (docs/plots.md, "1D"), the free surface only with ``surface``."""
    x, b = ds["x"].values, bed_of(ds)
    grains = has_layer(ds, "h_m")
    unsaturated = is_unsaturated(ds)
    floor = b.min() - 0.05 * (np.ptp(b) + 1e-12)
    ax.fill_between(x, floor, b, color="0.75", label="bed")
    ax.plot(x, b, "k-", lw=1, label="b")
    tops = []
    for color, i in zip(time_colors(len(idx)), idx):
        t = float(ds["time"].values[i])
        top = b + (ds["h_m"].values[i] if "h_m" in ds else 0.0)
        if grains:
            ax.plot(x, top, "-", color=color, label=f"b+h_m t={t:g}")
            tops.append(top)
        if surface and "h_f" in ds:
            eta = top + ds["h_f"].values[i]
            ax.plot(x, np.where(ds["h_f"].values[i] > dry_threshold(ds), eta, np.nan), "--",
                    color=color, label=f"eta t={t:g}")
            tops.append(eta)
        if unsaturated:
            ax.plot(x, water_table_inside(ds, i), ":", color=color, lw=1.6,
                    label=f"water table t={t:g}")
    if grains:
        shade_grains(ax, ds, idx[-1], unsaturated)
    parts = (["mixture top (-)"] * grains + ["free surface (--)"] * (surface and "h_f" in ds)
             + ["water table in the grains (:)"] * unsaturated)
    ax.set_title("layers: " + " and ".join(parts) if parts else "bed")
    ax.set_ylim(*span(np.concatenate([b, floor + 0 * b] + tops)))
    ax.set_ylabel("elevation [m]")
    ax.legend(loc="upper right", fontsize="x-small", ncol=2)


SATURATED_SHADE = {"color": "tab:brown", "alpha": 0.3}
DRY_SHADE = {"facecolor": "khaki", "edgecolor": "darkgoldenrod", "hatch": "..",
             "alpha": 0.6, "lw": 0.0}


def shade_grains(ax, ds: xr.Dataset, i: int, unsaturated: bool) -> list:
    """The grains at time ``i`` shaded: all of b .. b + h_m, or (unsaturated run) the
    saturated part b .. b + s and the dry part b + s .. b + h_m apart (gids ``saturated
    grains``, ``dry grains``). Returns the collections."""
    x, b = ds["x"].values, bed_of(ds)
    top = b + ds["h_m"].values[i]
    if not unsaturated:
        return [ax.fill_between(x, b, top, gid="grains", **SATURATED_SHADE)]
    table = b + saturated_thickness(ds, i)
    dry = top > table
    return [ax.fill_between(x, b, table, gid="saturated grains", label="saturated grains",
                            **SATURATED_SHADE),
            ax.fill_between(x, table, top, where=dry, gid="dry grains",
                            label="dry grains", **DRY_SHADE)]


def surface_panel(ax, ds: xr.Dataset, idx) -> None:
    """The free surface b + h_m + h_f alone, on its own scale (far above the mixture)."""
    x, b = ds["x"].values, bed_of(ds)
    for color, i in zip(time_colors(len(idx)), idx):
        t = float(ds["time"].values[i])
        ax.plot(x, free_surface(ds, b + ds["h_m"].values[i], i), "--", color=color,
                label=f"eta t={t:g}")
    ax.set_title("free surface eta = b + h_m + h_f (far above the mixture: own scale)")
    ax.set_ylabel("eta [m]")
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.legend(loc="upper right", fontsize="x-small", ncol=3)


def profile_panel(ax, ds, idx, names, title: str, ylabel: str) -> None:
    """Profiles at the times ``idx``, NaN (a gap) where the field's layer is dry."""
    x = ds["x"].values
    for color, i in zip(time_colors(len(idx)), idx):
        t = float(ds["time"].values[i])
        for name, style in names:
            if name in ds:
                ax.plot(x, wet_values(ds, name, i), style, color=color,
                        label=f"{name} t={t:g}")
    ax.set_title(title)
    ax.set_ylabel(ylabel)


def xt_panel(fig, ax, ds, name: str) -> None:
    values = np.ma.masked_invalid(wet_values(ds, name))
    mesh = ax.pcolormesh(ds["x"].values, ds["time"].values, values,
                         shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=axis_label(ds, name))
    ax.set_title(f"x-t diagram of {name} (dry: blank)")
    ax.set_ylabel("time [s]")
