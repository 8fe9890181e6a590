"""What a saved run has, read from its dataset: which layers are wet (above the dry
threshold) somewhere, some time; a field's values masked (NaN) where its layer is dry;
constant fields; the saturated thickness and the water table of unsaturated grain columns
(h_f < 0, docs/model.md §11); the saved times nearest to those asked for."""
from __future__ import annotations

import numpy as np
import xarray as xr

from dilaflow.errors import DilaflowError

N_DEFAULT_PROFILES = 5
DRY_DEFAULT = 1e-6      # m: thinner layers are dry, not drawn (dataset attr "dry_threshold" wins)


def dry_threshold(ds: xr.Dataset) -> float:
    return float(ds.attrs.get("dry_threshold", DRY_DEFAULT))


def layer_of_field(name: str) -> str:
    """The thickness that says where ``name`` exists: h_f for the upper fluid layer's
    fields (h_f, u_f, u_f_x, u_f_y), h_m for the mixture's (phi, v, u, pressures, ...)."""
    return "h_f" if name == "h_f" or name.startswith("u_f") else "h_m"


def has_layer(ds: xr.Dataset, layer: str) -> bool:
    """Whether ``layer`` (h_m: the grains, h_f: the upper fluid) is wet somewhere, some time."""
    return layer in ds and bool((ds[layer].values > dry_threshold(ds)).any())


def wet_values(ds: xr.Dataset, name: str, index=slice(None)) -> np.ndarray:
    """``ds[name]`` (at time ``index``) as floats, NaN where its layer is dry."""
    values = np.asarray(ds[name].values[index], float)
    layer = layer_of_field(name)
    if layer not in ds:
        return values
    return np.where(ds[layer].values[index] > dry_threshold(ds), values, np.nan)


def finite_values(values) -> np.ndarray:
    v = np.ma.filled(np.ma.masked_invalid(np.ma.asarray(values, float)), np.nan)
    return v[np.isfinite(v)]


def informative(values) -> bool:
    """Some finite value, and not all of them 0 (a field a run does not have is NaN or 0)."""
    finite = finite_values(values)
    return finite.size > 0 and bool(np.any(finite != 0.0))


def constant(values) -> float | None:
    """The one value of ``values`` (NaN ignored) if they are all equal (to 1e-9 relative:
    rounding), else None."""
    finite = finite_values(values)
    if finite.size and np.ptp(finite) <= 1e-9 * np.abs(finite).max():
        return float(np.median(finite))
    return None


def is_unsaturated(ds: xr.Dataset) -> bool:
    """Whether some grain column of the run is unsaturated (h_f < 0 somewhere, some time)."""
    return "h_f" in ds and has_layer(ds, "h_m") and bool((ds["h_f"].values < 0.0).any())


def saturated_thickness(ds: xr.Dataset, index=slice(None)) -> np.ndarray:
    """The saved ``s`` (at time ``index``), or the rule of docs/model.md §11.1 from h_m,
    h_f, phi for a file without it: s = h_m + min(h_f, 0)/(1 - phi) within [0, h_m]."""
    if "s" in ds:
        return np.asarray(ds["s"].values[index], float)
    h_m, h_f, phi = (np.asarray(ds[k].values[index], float) for k in ("h_m", "h_f", "phi"))
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = np.clip(h_m + np.minimum(h_f, 0.0) / (1.0 - phi), 0.0, h_m)
    return np.where(h_f < 0.0, np.where(phi >= 1.0, 0.0, inside), h_m)


def water_table_inside(ds: xr.Dataset, index) -> np.ndarray:
    """The water table b + s where the column at time ``index`` is unsaturated (h_f < 0),
    NaN elsewhere: the saved ``water_table`` there, else b + s."""
    h_f = np.asarray(ds["h_f"].values[index], float)
    if "water_table" in ds:
        eta = np.asarray(ds["water_table"].values[index], float)
    else:
        eta = bed_of(ds) + saturated_thickness(ds, index)
    return np.where(h_f < 0.0, eta, np.nan)


def free_surface(ds: xr.Dataset, top, index=slice(None)) -> np.ndarray:
    """eta = top + h_f (at time ``index``) where the upper fluid layer is wet, else NaN."""
    h_f = ds["h_f"].values[index]
    return np.where(h_f > dry_threshold(ds), top + h_f, np.nan)


def main_layer(ds: xr.Dataset) -> str:
    """The layer a run is about: h_m, or h_f for a pure-fluid run (no grains anywhere, ever)."""
    return "h_f" if not has_layer(ds, "h_m") and "h_f" in ds else "h_m"


def bed_of(ds: xr.Dataset) -> np.ndarray:
    """The bed b on (x,) or (y, x) (its first time if saved over time); 0 without one."""
    if "b" not in ds:
        return np.zeros(tuple(ds.sizes[d] for d in ("y", "x") if d in ds.dims))
    b = ds["b"]
    return np.asarray(b.isel(time=0) if "time" in b.dims else b, float)


def select_times(ds: xr.Dataset, times=None, count: int = N_DEFAULT_PROFILES) -> np.ndarray:
    """Indices of the saved times nearest to ``times`` (default: ``count`` spread over the
    run)."""
    saved = ds["time"].values
    if times is None:
        count = min(count, saved.size)
        return np.unique(np.linspace(0, saved.size - 1, count).round().astype(int))
    out = []
    for t in times:
        check_saved_time(ds, "--times", t)
        out.append(int(np.abs(saved - t).argmin()))
    return np.array(out)


def check_saved_time(ds: xr.Dataset, flag: str, t: float) -> None:
    """A one-line error naming ``flag`` unless ``t`` lies within the saved times."""
    saved = ds["time"].values
    if not saved[0] - 1e-9 <= t <= saved[-1] + 1e-9:
        raise DilaflowError(f"{flag} {t:g}: outside the saved times [{saved[0]:g}, "
                            f"{saved[-1]:g}] s")

