"""Figures of an ensemble report: probability of exceedance (profiles in 1D, maps over the
hillshade in 2D), the fan of front positions, runout against each parameter, sensitivity
bars. Every figure is saved atomically (plot.canvas.save_figure)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from dilaflow.plot.canvas import new_figure, save_figure


def save_figures(ds: xr.Dataset, folder: Path) -> list[Path]:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in [k for k in ds.data_vars if k.startswith("P_")]:
        paths.append(save_figure(probability_figure(ds, name), folder / f"{name}.png"))
    if "front" in ds:
        paths.append(save_figure(front_fan(ds), folder / "front_fan.png"))
    if "runout" in ds:
        paths.append(save_figure(scatter(ds, "runout"), folder / "scatter_runout.png"))
    if "rank_correlation" in ds:
        paths.append(save_figure(sensitivity_bars(ds), folder / "sensitivity.png"))
    return paths


def probability_figure(ds: xr.Dataset, name: str):
    da = ds[name]
    dim = next(d for d in da.dims if d.startswith("threshold_"))
    field = name[2:]
    units = ds[field].attrs.get("units", "")
    if "y" in da.dims:
        from dilaflow.plot.canvas import panel_grid
        from dilaflow.plot.maps2d import draw_map
        fig = new_figure(5.5 * min(da.sizes[dim], 2), 4.5 * -(-da.sizes[dim] // 2))
        axes = panel_grid(fig, da.sizes[dim])
        for ax, thr in zip(axes, da[dim].values):
            values = np.ma.masked_less_equal(da.sel({dim: thr}).values, 0.0)
            image = draw_map(ax, ds, values, label=f"{name}>{thr:g}", cmap="magma_r")
            image.set_clim(0, 1)
            ax.set_title(f"P[{field} > {thr:g} {units}]")
            fig.colorbar(image, ax=ax, shrink=0.8, label="probability")
        return fig
    fig = new_figure(7, 4)
    ax = fig.add_subplot(111)
    for thr in da[dim].values:
        ax.plot(ds.x, da.sel({dim: thr}), label=f"{field} > {thr:g} {units}")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("probability")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"P[{field} > threshold] over {ds.attrs['n_done']} members")
    ax.legend()
    return fig


def front_fan(ds: xr.Dataset):
    fig = new_figure(7, 4)
    ax = fig.add_subplot(111)
    done = np.nonzero((ds.status == "done").values)[0]
    for i in done:
        ax.plot(ds.time, ds.front.isel(member=i), color="0.6", lw=0.6)
    if "front_percentile" in ds:
        for p in ds.percentile.values:
            ax.plot(ds.time, ds.front_percentile.sel(percentile=p), lw=1.8,
                    label=f"p{p:g}")
        ax.legend()
    ax.set_xlabel("t [s]")
    ax.set_ylabel("front position [m]")
    ax.set_title(f"front positions of {len(done)} members")
    return fig


def scatter(ds: xr.Dataset, measure: str):
    params = ds.attrs["parameters"].split()
    fig = new_figure(3.6 * max(len(params), 1), 3.4)
    done = (ds.status == "done").values
    for j, p in enumerate(params):
        ax = fig.add_subplot(1, len(params), j + 1)
        ax.scatter(ds[f"param_{p}"].values[done], ds[measure].values[done], s=12)
        ax.set_xlabel(p)
        if j == 0:
            ax.set_ylabel(f"{measure} [{ds[measure].attrs.get('units', '')}]")
    return fig


def sensitivity_bars(ds: xr.Dataset):
    measures = list(ds.measure.values)
    params = list(ds.parameter.values)
    key = "sobol_ST" if "sobol_ST" in ds else "rank_correlation"
    fig = new_figure(max(6, 1.2 * len(measures)), 4)
    ax = fig.add_subplot(111)
    width = 0.8 / max(len(params), 1)
    pos = np.arange(len(measures))
    for j, p in enumerate(params):
        ax.bar(pos + j * width, ds[key].values[:, j], width, label=p)
    ax.set_xticks(pos + 0.4 - width / 2, measures, rotation=30, ha="right")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_ylabel("total Sobol' index" if key == "sobol_ST" else "Spearman rank correlation")
    ax.legend()
    return fig
