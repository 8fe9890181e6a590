"""The Python API: ``load_case``, ``run``, ``write`` (the command line is a thin layer over it).

    import dilaflow
    case = dilaflow.load_case("examples/uniform_layer_loose.toml", ["numerics.t_end=2"])
    ds = dilaflow.run(case)          # an xarray.Dataset with CF attributes
    dilaflow.write(ds, "out.nc")     # atomic NetCDF

Solvers are imported inside :func:`run`, so loading and checking cases never compiles them.
"""
from __future__ import annotations

import importlib
from datetime import datetime, timezone
from typing import Callable, NamedTuple

import xarray as xr

from dilaflow import __version__
from dilaflow.case.load import Case, dump_toml, load_case
from dilaflow.errors import NotAvailableError
from dilaflow.io.output import annotate, write_netcdf
from dilaflow.progress import ProgressBar, NullProgress

__all__ = ["load_case", "run", "write", "Checkpoint", "ensemble"]

REFERENCE = ("F. Bouchut, E. D. Fernandez-Nieto, A. Mangeney, G. Narbona-Reina, J. Fluid Mech. "
             "801 (2016) 166-221, doi:10.1017/jfm.2016.420")


class Checkpoint(NamedTuple):
    """Where and how often a gridded run saves its state (for ``restart``)."""
    path: str
    interval: float     # simulated seconds between checkpoints


def run(case: Case, progress: bool | Callable[[float], None] = False, *,
        checkpoint: Checkpoint | None = None, restart: str | None = None) -> xr.Dataset:
    """Solve ``case`` and return its dataset, annotated, with the resolved case attached.

    ``progress``: False (silent), True (a rich progress bar on a terminal, after one
    second), or a callable ``progress(t)``. ``checkpoint``, ``restart`` (1D and 2D runs):
    save the run's state every ``checkpoint.interval`` simulated seconds; continue from a
    saved state (bit-identical to the uninterrupted run; a ValueError if the checkpoint
    was written with other settings).
    """
    bar = progress_reporter(progress, case)
    with bar:
        ds = solve(case, bar if progress else None, checkpoint, restart)
    return attach_metadata(annotate(ds), case)


def progress_reporter(progress, case: Case):
    if callable(progress):
        return NullProgress(progress)
    if progress:
        return ProgressBar(case.numerics.t_end, label=case.name)
    return NullProgress(None)


def solve(case: Case, progress, checkpoint, restart) -> xr.Dataset:
    """Dispatch on the dimension to the solver's ``solve`` (contract: docs/architecture.md)."""
    num = case.numerics
    if case.dimension == 0:
        solver = importlib.import_module("dilaflow.solvers.solver0d")
        return solver.solve(case.params, dict(case.init), t_end=num.t_end, times=num.times,
                            surface=case.surface, rtol=num.rtol, atol=num.atol,
                            progress=progress)
    if case.dimension == 1:
        solver = importlib.import_module("dilaflow.solvers.solver1d")
        return solver.solve(case.params, case.x, case.b, dict(case.fields), bc=case.bc,
                            t_end=num.t_end, times=num.times, cfl=num.cfl, order=num.order,
                            progress=progress, checkpoint=checkpoint, restart=restart)
    if case.dimension == 2:
        solver = importlib.import_module("dilaflow.solvers.solver2d")
        ds = solver.solve(case.params, case.x, case.y, case.b, dict(case.fields), bc=case.bc,
                          t_end=num.t_end, times=num.times, cfl=num.cfl, order=num.order,
                          progress=progress, checkpoint=checkpoint, restart=restart)
        return georeference(ds, case)
    raise NotAvailableError(f"case.dimension = {case.dimension}: {case.dimension}D runs are "
                            "not available in this version (use 0, 1 or 2)")


def georeference(ds: xr.Dataset, case: Case) -> xr.Dataset:
    """A raster bed's CRS as the CF grid mapping ``crs`` (docs/dem.md); x, y in its units."""
    if case.resolved["bed"]["kind"] != "raster":
        return ds
    for name, axis in (("x", "easting"), ("y", "northing")):
        ds[name].attrs.update(long_name=f"{name} ({axis} in the raster's CRS, reference "
                              "plane horizontal)", standard_name=f"projection_{name}_coordinate")
    from dilaflow.io.export import with_crs
    return with_crs(ds, case.crs_wkt)


def attach_metadata(ds: xr.Dataset, case: Case) -> xr.Dataset:
    """Global CF attributes; the resolved case as a TOML string in ``case``."""
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    history = f"{stamp} dilaflow {__version__} run {case.source}"
    previous = ds.attrs.get("history")
    ds.attrs.update(
        title=case.description or case.name, Conventions="CF-1.8",
        source=f"dilaflow {__version__} (dimension {case.dimension})",
        history=f"{previous}\n{history}" if previous else history,
        references=REFERENCE, dilaflow_version=__version__, case_name=case.name,
        case=dump_toml(case.resolved))
    return ds


def write(ds: xr.Dataset, path) -> None:
    """Write ``ds`` as NetCDF atomically (annotating known variables first)."""
    write_netcdf(ds, path)


def ensemble(path, output, *, client=None, scheduler: str | None = None, serial: bool = False,
             n_workers: int | None = None, overrides=(), retry_failed: bool = True,
             figures: bool = False, progress: bool = False) -> xr.Dataset:
    """Run (or resume) the ensemble file ``path`` into the folder ``output``; return the
    gathered dataset (``member`` dimension) with its products (docs/ensembles.md).

    ``client``: a ``distributed.Client`` of your own (a notebook's); else ``scheduler``
    (an address), else an embedded LocalCluster; ``serial=True``: no Dask.
    """
    from dilaflow.ensemble.report import save_settings, write_report
    from dilaflow.ensemble.runner import run_ensemble
    from dilaflow.ensemble.spec import load_ensemble
    ens = load_ensemble(path, overrides)
    run_ensemble(ens, output, client=client, scheduler=scheduler, serial=serial,
                 n_workers=n_workers, retry_failed=retry_failed, progress=progress,
                 log=lambda *a, **k: None)
    save_settings(output, ens)
    return write_report(output, figures=figures)
