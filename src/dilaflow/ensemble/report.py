"""The ensemble report (docs/ensembles.md, "The report"): :func:`gather` the members of a
folder over ``member``, :func:`products` over the finished ones, :func:`write_report`."""
from __future__ import annotations

import contextlib
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from dilaflow.ensemble.manifest import read_manifest
from dilaflow.ensemble.sensitivity import rank_correlations, sobol_indices
from dilaflow.ensemble.spec import DEFAULT_H_THRESHOLD, DEFAULT_REPORT
from dilaflow.errors import DilaflowError, OutputError
from dilaflow.io.output import read_dataset, write_netcdf, write_text
from dilaflow.io.variables import MAX_FIELDS
from dilaflow.validation.report import md_table

MAP_FIELDS = MAX_FIELDS + ("h_f_max",)


def gather(out) -> xr.Dataset:
    """The members of the ensemble folder ``out`` as one dataset over ``member``."""
    out = Path(out)
    manifest = read_manifest(out)
    if manifest is None:
        raise DilaflowError(f"{out}: no {out / 'manifest.json'}: not an ensemble folder")
    entries = manifest["members"]
    loaded = {}
    for e in entries:
        if e["status"] == "done":
            try:
                loaded[e["index"]] = read_dataset(out / e["file"])
            except OutputError:
                raise DilaflowError(f"{out / e['file']}: member {e['index']} is marked done "
                                    "but its file is missing or unreadable (rerun the "
                                    "ensemble to redo it)") from None
    if not loaded:
        raise DilaflowError(f"{out}: no finished member to gather")
    template = next(iter(loaded.values()))
    static = [k for k in ("b", "crs") if k in template.variables]
    per_member = [k for k in template.data_vars if k not in static]
    blank = template[per_member].copy(deep=True)
    for k in per_member:
        blank[k] = xr.full_like(blank[k], np.nan, dtype=float)
    members = [loaded.get(e["index"], blank)[per_member].drop_attrs(deep=False)
               for e in entries]
    ds = xr.concat(members, dim="member", coords="minimal", compat="override",
                   join="override", combine_attrs="drop_conflicts")
    ds = ds.assign_coords(member=("member", [e["index"] for e in entries]))
    for k in static:
        ds[k] = template[k]
    for name in manifest["parameters"]:
        ds[f"param_{name}"] = ("member", [e["values"][name] for e in entries])
        ds[f"param_{name}"].attrs["long_name"] = f"sampled value of parameter {name}"
    ds["status"] = ("member", np.array([e["status"] for e in entries], dtype=object))
    ds["error"] = ("member", np.array([e.get("error") or "" for e in entries], dtype=object))
    ds["wall_s"] = ("member", [np.nan if e.get("wall_s") is None else e["wall_s"]
                               for e in entries])
    ds.attrs = {k: v for k, v in template.attrs.items()
                if k not in ("member", "member_digest", "case", "history")
                and not k.startswith("param_")}
    ds.attrs.update(ensemble=manifest["ensemble"], ensemble_digest=manifest["digest"],
                    sampling=manifest["sampling"], seed=manifest["seed"],
                    n_base=manifest["n_base"], parameters=" ".join(manifest["parameters"]),
                    n_members=len(entries), n_done=int(sum(e["status"] == "done"
                                                            for e in entries)),
                    n_failed=int(sum(e["status"] == "failed" for e in entries)))
    return ds


def measure_names(ds: xr.Dataset) -> list[str]:
    return [k for k, v in ds.data_vars.items() if v.dims == ("member",)
            and not k.startswith("param_") and k not in ("status", "error", "wall_s")]


@contextlib.contextmanager
def empty_slices_quiet():
    """numpy's warnings on cells no member reaches (NaN arrival: NaN products) held back."""
    with warnings.catch_warnings():
        for text in ("All-NaN slice", "Degrees of freedom", "Mean of empty slice"):
            warnings.filterwarnings("ignore", text, RuntimeWarning)
        yield


@empty_slices_quiet()
def products(ds: xr.Dataset, report: dict | None = None,
             h_threshold: float = DEFAULT_H_THRESHOLD) -> xr.Dataset:
    """Add the probability, percentile, envelope and sensitivity products to ``ds``."""
    report = report or DEFAULT_REPORT
    done = ds["status"] == "done"
    sub = ds.isel(member=np.nonzero(done.values)[0])
    pct = np.asarray(report["percentiles"], float)
    ds = ds.assign_coords(percentile=("percentile", pct))
    thresholds = dict(report["thresholds"])
    thresholds.setdefault("h_m_max", [h_threshold])
    for name in MAP_FIELDS:
        if name not in ds or not {"x", "y"} & set(ds[name].dims):
            continue
        field = sub[name]
        if name in thresholds:
            thr = np.asarray(thresholds[name], float)
            dim = f"threshold_{name}"
            t = xr.DataArray(thr, dims=(dim,), coords={dim: thr})
            ds[f"P_{name}"] = (field > t).mean("member").transpose(dim, ...)
            ds[f"P_{name}"].attrs = {"long_name": f"probability that {name} exceeds the "
                                     "threshold", "units": "1"}
        ds[f"{name}_mean"] = field.mean("member")
        ds[f"{name}_std"] = field.std("member")
        ds[f"{name}_percentile"] = percentiles(field, pct)
        for suffix in ("_mean", "_std", "_percentile"):
            ds[name + suffix].attrs = {"long_name": f"{suffix[1:]} of {name} over the "
                                       "members", "units": ds[name].attrs.get("units", "")}
    if "front" in ds:
        ds["front_percentile"] = percentiles(sub["front"], pct)
        ds["front_percentile"].attrs = {"long_name": "percentiles of the front position",
                                        "units": "m"}
    if "h_m" in ds and "time" in ds["h_m"].dims:
        ds["h_m_percentile"] = percentiles(sub["h_m"], pct)
    return sensitivity(ds)


def percentiles(da: xr.DataArray, pct: np.ndarray) -> xr.DataArray:
    """The percentiles ``pct`` of ``da`` over the members (NaN skipped), along ``percentile``."""
    return da.quantile(pct / 100.0, dim="member", skipna=True) \
        .rename(quantile="percentile").assign_coords(percentile=pct)


def sensitivity(ds: xr.Dataset) -> xr.Dataset:
    params = ds.attrs["parameters"].split()
    measures = measure_names(ds)
    if not params or not measures:
        return ds
    x = np.column_stack([ds[f"param_{p}"].values for p in params])
    done = (ds["status"] == "done").values
    rho = np.array([rank_correlations(x[done], ds[m].values[done]) for m in measures])
    ds = ds.assign_coords(measure=("measure", measures), parameter=("parameter", params))
    ds["rank_correlation"] = (("measure", "parameter"), rho)
    ds["rank_correlation"].attrs["long_name"] = "Spearman rank correlation of the measure " \
        "with the parameter"
    if ds.attrs.get("sampling") == "saltelli":
        res = [sobol_indices(ds[m].values, len(params)) for m in measures]
        for key in ("S1", "ST", "S1_conf", "ST_conf"):
            ds[f"sobol_{key}"] = (("measure", "parameter"), np.array([r[key] for r in res]))
        ds["sobol_S1"].attrs["long_name"] = "first-order Sobol' index (Saltelli 2010)"
        ds["sobol_ST"].attrs["long_name"] = "total Sobol' index (Jansen 1999)"
    return ds


# -------------------------------------------------------------------- writing
def write_report(out, figures: bool = True) -> xr.Dataset:
    """Gather ``out``, derive the products (with the settings the run saved), write
    ensemble.nc, report.md, figures, maps."""
    out = Path(out)
    ds = products(gather(out), *stored_settings(out))
    write_netcdf(ds.assign(status=ds.status.astype(str), error=ds.error.astype(str)),
                 out / "ensemble.nc")
    paths = []
    if figures:
        from dilaflow.ensemble.plots import save_figures
        paths = save_figures(ds, out / "figures")
        if "y" in ds.dims:
            paths += export_maps(ds, out / "maps")
    text = report_text(ds, paths, out)
    write_text(out / "report.md", text, "report")
    return ds


def stored_settings(out: Path) -> tuple[dict, float]:
    import json
    p = out / "settings.json"
    if p.is_file():
        s = json.loads(p.read_text())
        return s["report"], s["h_threshold"]
    return DEFAULT_REPORT, DEFAULT_H_THRESHOLD


def save_settings(out, ens) -> None:
    import json
    text = json.dumps({"report": ens.report, "h_threshold": ens.keep["h_threshold"]})
    write_text(Path(out) / "settings.json", text)


def export_maps(ds: xr.Dataset, folder: Path) -> list[Path]:
    from dilaflow.io.export import export_geotiff
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in [k for k in ds.data_vars if k.startswith("P_")]:
        dim = next(d for d in ds[name].dims if d.startswith("threshold_"))
        for thr in ds[dim].values:
            one = ds.assign({"map": ds[name].sel({dim: thr})})
            paths.append(export_geotiff(one, "map", folder / f"{name}_gt_{thr:g}.tif"))
    for name in [k for k in ds.data_vars if k.endswith("_mean") and k[:-5] in MAP_FIELDS]:
        paths.append(export_geotiff(ds, name, folder / f"{name}.tif"))
    return paths


def report_text(ds: xr.Dataset, paths, out: Path) -> str:
    lines = [f"# Ensemble {ds.attrs['ensemble']}", "",
             f"{ds.attrs['n_members']} members ({ds.attrs['sampling']}, seed "
             f"{ds.attrs['seed']}): {ds.attrs['n_done']} done, {ds.attrs['n_failed']} "
             "failed.", ""]
    failed = [[str(int(m)), str(e)] for m, s, e in zip(ds.member.values, ds.status.values,
                                                        ds.error.values) if s == "failed"]
    if failed:
        lines += ["## Failed members", "", md_table(["member", "error"], failed)]
    measures = list(ds.coords["measure"].values) if "measure" in ds.coords else []
    params = list(ds.coords["parameter"].values) if "parameter" in ds.coords else []
    if measures:
        done = ds.isel(member=np.nonzero((ds.status == "done").values)[0])
        pct = ds.percentile.values
        rows = []
        for m in measures:
            v = done[m].values
            ok = np.isfinite(v).any()
            q = np.nanpercentile(v, pct) if ok else [np.nan] * len(pct)
            rows.append([m, f"{np.nanmean(v) if ok else np.nan:.6g}", *(f"{x:.6g}" for x in q)])
        rank = [[m, *(f"{v:+.3f}" for v in r)] for m, r in zip(measures,
                                                              ds.rank_correlation.values)]
        lines += ["## Scalar measures", "",
                  md_table(["measure", "mean", *(f"p{p:g}" for p in pct)], rows),
                  "## Sensitivity: rank correlation (Spearman)", "",
                  md_table(["measure", *params], rank).rstrip("\n")]
        if "sobol_S1" in ds:
            s1, c1, st, ct = (ds[k].values for k in ("sobol_S1", "sobol_S1_conf", "sobol_ST",
                                                     "sobol_ST_conf"))
            rows = [[m, *(f"{s1[i, j]:.3f} +- {c1[i, j]:.3f} / {st[i, j]:.3f} +- "
                          f"{ct[i, j]:.3f}" for j in range(len(params)))]
                    for i, m in enumerate(measures)]
            lines += ["", "## Sensitivity: Sobol' indices (first order S1 / total ST, "
                      "+- 95 % bootstrap half-width)", "",
                      md_table(["measure", *params], rows).rstrip("\n")]
    if paths:
        lines += ["", "## Figures and maps", ""]
        lines += [f"- {Path(p).relative_to(out)}" for p in paths]
    return "\n".join(lines) + "\n"
