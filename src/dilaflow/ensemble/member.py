"""One member: build its case, run it, reduce it to what the ensemble keeps, write it.

:func:`run_member` is the Dask task (and the serial runner's step); it never raises for a
member that cannot run: the failure comes back as a result with ``status = "failed"`` and
the one-line error. What a member keeps: docs/ensembles.md.
"""
from __future__ import annotations

import contextlib
import copy
import os
import socket
import time

import numpy as np
import xarray as xr


def case_of(raw: dict, base_dir, source: str):
    from dilaflow.case.load import build_case, validate
    return build_case(validate(copy.deepcopy(raw), base_dir), source)


def run_member(job: dict) -> dict:
    """Run ``job`` (index, raw, base_dir, keep, path, digests, values); return its result,
    with the timings the manifest records (``phases``, ``start``, ``end``, ``nth``:
    docs/ensembles.md, "Manifest and resume")."""
    start = time.time()
    started = time.perf_counter()
    result = {"index": job["index"], "status": "failed", "error": None,
              "host": socket.gethostname(), "pid": os.getpid(), "measures": {},
              "nth": _IN_PROCESS["members"]}
    _IN_PROCESS["members"] += 1
    phases = result["phases"] = {}

    @contextlib.contextmanager
    def clock(name: str):                # adds the block's duration (s) to phases[name]
        t0 = time.perf_counter()
        try:
            yield
        finally:
            phases[name] = phases.get(name, 0.0) + time.perf_counter() - t0
    try:
        from dilaflow import api
        with clock("case"):
            case = case_of(job["raw"], job["base_dir"], job["source"])
        with clock("solve"):
            ds = api.run(case)
        result["solve_s"] = phases["solve"]
        with clock("reduce"):
            out = reduce_member(ds, job["keep"], case.dimension)
            out.attrs.update(member=job["index"], member_digest=job["member_digest"],
                             ensemble_digest=job["ensemble_digest"])
            for name, value in job["values"].items():
                out.attrs[f"param_{name}"] = value
        with clock("write"):
            write_member(out, job["path"])
        result["measures"] = {k: float(out[k]) for k in out.data_vars if out[k].ndim == 0}
        result["status"] = "done"
    except Exception as exc:            # noqa: BLE001  (a member's failure is data)
        result["error"] = one_line(exc)
    result["wall_s"] = time.perf_counter() - started
    result["start"], result["end"] = start, time.time()
    return result


_IN_PROCESS = {"members": 0}            # members run by this process so far


def write_member(ds: xr.Dataset, path) -> None:
    """Write a member's file atomically and annotated as ``dilaflow run`` writes its output,
    in NetCDF's classic format where it can hold the member (io/output.write_netcdf)."""
    from dilaflow.io.output import write_netcdf
    write_netcdf(ds, path, classic=True, what="the member file")


def one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    head = text[0] if text else ""
    from dilaflow.errors import DilaflowError
    if isinstance(exc, DilaflowError):
        return head
    return f"{type(exc).__name__}: {head}" if head else type(exc).__name__


# ------------------------------------------------------------------ reduction
def reduce_member(ds: xr.Dataset, keep: dict, dimension: int) -> xr.Dataset:
    """The kept fields, the front position over time, and the scalar measures, built from
    ``ds``'s variables and coordinates in one step, with no alignment (docs/ensembles.md,
    "Throughput")."""
    from dilaflow.ensemble.spec import MEASURES_DOC
    names = [f for f in keep["fields"] if f in ds.data_vars]
    for k in ("b", "crs", "solid_volume", "fluid_volume", "energy"):   # crs: a raster's
        if k in ds and k not in names:                                  # grid mapping
            names.append(k)
    if keep["time_series"]:
        names += [k for k, v in ds.data_vars.items() if "time" in v.dims and k not in names]
    out = {k: ds.variables[k] for k in names}
    thr = keep["h_threshold"]
    x = ds["x"].values
    wet = ds.variables["h_m"].values > thr               # (time, [y,] x)
    cols = wet.any(axis=1) if dimension == 2 else wet
    idx = cols.shape[-1] - 1 - np.argmax(cols[..., ::-1], axis=-1)   # last wet column
    last = np.where(cols.any(axis=-1), x[idx], np.nan)
    out["front"] = xr.Variable(("time",), last, attrs={
        "long_name": f"largest x where h_m > {thr:g} m (front position)", "units": "m"})
    reach = ds.variables["h_m_max"].values > thr
    reach_cols = reach.any(axis=0) if dimension == 2 else reach
    runout = float(x[np.nonzero(reach_cols)[0][-1]]) if reach_cols.any() else np.nan
    scalars = {"runout": (runout, "m"),
               "h_m_peak": (float(np.nanmax(ds.variables["h_m_max"].values)), "m"),
               "speed_peak": (float(np.nanmax(ds.variables["speed_max"].values)), "m s-1"),
               "p_e_base_peak": (float(np.nanmax(ds.variables["p_e_base_max"].values)),
                                 "Pa"),
               "p_e_base_low": (float(np.nanmin(ds.variables["p_e_base_min"].values)),
                                "Pa")}
    h = ds.variables["h_m"].values[-1]
    phi = ds.variables["phi"].values[-1]
    scalars["phi_final"] = (float(np.sum(phi * h) / np.sum(h)) if np.sum(h) > 0 else np.nan,
                            "1")
    if dimension == 2:
        y = ds["y"].values
        cell = abs(x[1] - x[0]) * abs(y[1] - y[0])
        scalars["reach_area"] = (float(reach.sum() * cell), "m2")
    arrival = ds.variables["arrival_time"]
    for pname, where in keep["points"].items():
        # the cell nearest the point, as arrival.sel(x=.., [y=..,] method="nearest")
        at = dict(zip(("x", "y"), where))
        cell_at = tuple(int(ds.indexes[d].get_indexer([at[d]], method="nearest")[0])
                        for d in arrival.dims)
        scalars[f"arrival_{pname}"] = (float(arrival.values[cell_at]), "s")
    for k, (v, units) in scalars.items():
        long = MEASURES_DOC.get(k, f"first time h_m exceeds the dry threshold at point "
                                   f"{k[8:]}" if k.startswith("arrival_") else k)
        out[k] = xr.Variable((), v, attrs={"long_name": long, "units": units})
    coords = {}                          # in the order a merge of DataArrays gives
    for v in out.values():
        coords.update({k: c for k, c in ds.coords.variables.items()
                       if k not in coords and set(c.dims) <= set(v.dims)})
    out = xr.Dataset(out, coords=coords)
    out.attrs.update({k: v for k, v in ds.attrs.items() if k not in ("case",)})
    out.attrs["case"] = ds.attrs.get("case", "")
    return out
