"""The Python API: ``load_case``, ``run``, ``write``, ``ensemble`` (README.md, "Quick start:
Python"; the command line is a thin layer over it). Solvers are imported inside
:func:`run`, so loading and checking cases never compiles them."""
from __future__ import annotations

import importlib
import warnings
from datetime import datetime, timezone
from typing import Callable, NamedTuple

import numpy as np
import xarray as xr

from dilaflow import __version__
from dilaflow.case.build import Case
from dilaflow.case.load import dump_toml, load_case
from dilaflow.io.output import write_netcdf as write   # atomic, known variables annotated
from dilaflow.io.variables import annotate
from dilaflow.numerics.ghosts import BC_CODES, BC_PERIODIC, BC_WALL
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
    from dilaflow.progress import CompileNotice, kernels_compiled, mark_compiled
    bar = progress_reporter(progress, case)
    notice = CompileNotice(case.dimension, progress is True
                           and not kernels_compiled(case.dimension))
    report = bar if progress else None
    if notice.needed:
        report = first_report_stops(notice, report)
    notice.start()
    try:
        with bar, first_run_helper(case):
            ds = solve(case, report, checkpoint, restart)
    finally:
        notice.stop()
    mark_compiled(case.dimension)
    check_result(ds, case)
    return attach_metadata(annotate(ds), case)


def first_run_helper(case: Case):
    """On the first 2D run of a machine, the second process that compiles the kernels the
    run reaches after its first source step (solvers/warm2d.py); otherwise inert."""
    from dilaflow.progress import kernels_compiled
    from dilaflow.solvers.defaults import DEFAULT_LIMITER
    from dilaflow.solvers.warm2d import Helper
    num = case.numerics
    needed = case.dimension == 2 and not kernels_compiled(2) and Helper.useful()
    if not needed:
        return Helper(False, *(None,) * 10)
    return Helper(True, case.params, case.x, case.y, case.b, case.fields, case.bc, num.order,
                  DEFAULT_LIMITER, num.cfl, num.source_passes)


def first_report_stops(notice, inner):
    """``progress(t)`` that ends the compile notice at the solver's first report."""
    def report(t):
        notice.stop()
        if inner is not None:
            inner(t)
    return report


class StallGuard:
    """``progress(t)`` for the 0D integrator, forwarding to ``inner``: a FloatingPointError
    once ``STALLED_CALLS`` reports in a row (500 right-hand sides each) move t by less than
    ``1e-12 t_end`` in all: the time step has collapsed (a stiff or exploding system)."""

    STALLED_CALLS = 400

    def __init__(self, inner, t_end: float):
        self.inner, self.t_end = inner, float(t_end)
        self.t_mark, self.count = -np.inf, 0

    def __call__(self, t: float) -> None:
        if not np.isfinite(t):
            raise FloatingPointError(f"non-finite time {t} in the 0D integration")
        if t - self.t_mark > 1e-12 * self.t_end:
            self.t_mark, self.count = t, 0
        else:
            self.count += 1
            if self.count >= self.STALLED_CALLS:
                raise FloatingPointError(f"the time step collapsed at t = {t:.6g} s (the "
                                         f"0D system is too stiff or blows up)")
        if self.inner is not None:
            self.inner(t)


SPEED_FACTOR = 10.0


def speed_bound(case: Case) -> float:
    """A speed no flow of the case can reach: 10 (sqrt(g H) + sqrt(2 g dB) + g t_end +
    the fastest initial speed), H the thickest layer, dB the relief of the bed."""
    g = float(case.params.g)
    if case.dimension == 0:
        init = case.init
        H, relief = init["h_m"] + init["h_f"], 0.0
        fastest = max(abs(init[k]) for k in ("v", "u", "u_f"))
    else:
        H = max(float(np.max(case.fields[k])) for k in ("h_m", "h_f"))
        relief = float(np.ptp(case.b))
        fastest = max((float(np.max(np.abs(v))) for k, v in case.fields.items()
                       if k not in ("phi", "h_m", "h_f")), default=0.0)
    return SPEED_FACTOR * (np.sqrt(g * H) + np.sqrt(2 * g * relief)
                           + g * case.numerics.t_end + fastest)


def fastest_speed(ds: xr.Dataset) -> float:
    worst = 0.0
    for base in ("v", "u", "u_f"):
        if base in ds:
            worst = max(worst, float(np.nanmax(np.abs(ds[base].values))))
        elif f"{base}_x" in ds and f"{base}_y" in ds:
            worst = max(worst, float(np.nanmax(np.hypot(ds[f"{base}_x"].values,
                                                        ds[f"{base}_y"].values))))
    return worst


ENERGY_GROWTH = 1e-6      # relative: beyond round-off and the integrator's tolerance
ENERGY_GROWTH_GRID = 1e-6  # relative to |E(0)|: far beyond the schemes' round-off (~1e-12)


def dissipative(P) -> bool:
    """Variants whose R <= 0 at every admissible state (docs/model.md §8): Model (II) with
    closure (C), no dilatancy (limits 2, 3, shallow water), and the dry limit (rho_f = 0)."""
    from dilaflow.model.params import CLOSURE_C, CLOSURE_NONE, MODEL_II
    return (P.closure == CLOSURE_NONE or P.rho_f == 0.0
            or (P.closure == CLOSURE_C and P.pressure_model == MODEL_II))


def energy_rise(e) -> tuple[float, int]:
    """Largest rise of the series e above its running minimum, and where it peaks."""
    rise = np.asarray(e, float) - np.minimum.accumulate(np.asarray(e, float))
    k = int(np.argmax(rise))
    return float(rise[k]), k


class PhysicsWarning(UserWarning):
    """A finished run with a result outside what the case can physically do."""


def check_result(ds: xr.Dataset, case: Case) -> None:
    """Refuse nonsense a solver returned without noticing (FloatingPointError): a non-finite
    energy or speed, and, in 0D where every variant dissipates (energy(t) +
    energy_dissipated(t) = energy(0)), an energy that grows; warn (PhysicsWarning) of
    speeds beyond :func:`speed_bound`, and of an energy that rises in a 1D or 2D run of a
    dissipative variant in a closed domain (walls, periodic), where the scheme dissipates
    too (the output is still written)."""
    if "energy" in ds and not np.all(np.isfinite(ds["energy"].values)):
        bad = int(np.argmin(np.isfinite(ds["energy"].values)))
        raise FloatingPointError(f"non-finite energy at t = {float(ds['time'][bad]):.6g} s")
    fastest, bound = fastest_speed(ds), speed_bound(case)
    if not np.isfinite(fastest):
        raise FloatingPointError("non-finite speeds in the saved fields")
    if fastest > bound:
        warnings.warn(f"speeds up to {fastest:.3g} m/s, beyond any physical flow of this "
                      f"case (bound {bound:.3g} m/s): check the result (thin films?)",
                      PhysicsWarning, stacklevel=3)
    if case.dimension == 0 and "energy" in ds:
        e = ds["energy"].values
        scale = max(abs(float(e[0])), 1e-30,
                    *(float(np.max(np.abs(ds[k].values))) for k in
                      ("energy_dissipated", "work_driving") if k in ds))
        growth = float(np.max(e - e[0]))
        if growth > ENERGY_GROWTH * scale:
            at = float(ds["time"][int(np.argmax(e - e[0]))])
            raise FloatingPointError(f"the energy grows from {float(e[0]):.4g} to "
                                     f"{float(e[0]) + growth:.4g} (t = {at:.6g} s) in a "
                                     "dissipative 0D run")
    closed = all(isinstance(side, str) and BC_CODES[side] in (BC_WALL, BC_PERIODIC)
                 for side in case.bc)         # a side with values (a dict) is open
    if case.dimension in (1, 2) and "energy" in ds and closed and dissipative(case.params):
        e = ds["energy"].values
        rise, k = energy_rise(e)
        if rise > ENERGY_GROWTH_GRID * max(abs(float(e[0])), 1e-30):
            unit = "J m-1" if case.dimension == 1 else "J"
            warnings.warn(f"the energy rises by {rise:.3g} {unit} (to t = "
                          f"{float(ds['time'][k]):.6g} s) in a closed domain, where "
                          "this variant and the scheme dissipate: the result is not to be "
                          "trusted (lower numerics.cfl)", PhysicsWarning, stacklevel=3)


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
        try:
            return solver.solve(case.params, dict(case.init), t_end=num.t_end,
                                times=num.times, surface=case.surface, rtol=num.rtol,
                                atol=num.atol, progress=StallGuard(progress, num.t_end))
        except (ValueError, ZeroDivisionError, OverflowError, np.linalg.LinAlgError) as exc:
            text = str(exc).strip().splitlines()
            raise FloatingPointError("0D integration failed: "
                                     f"{text[0] if text else type(exc).__name__}") from exc
    grid = dict(bc=case.bc, t_end=num.t_end, times=num.times, cfl=num.cfl, order=num.order,
                reconstruction=num.reconstruction, shear_passes=num.source_passes,
                splitting=num.splitting, progress=progress, checkpoint=checkpoint,
                restart=restart)
    if case.dimension == 1:
        solver = importlib.import_module("dilaflow.solvers.solver1d")
        return solver.solve(case.params, case.x, case.b, dict(case.fields), **grid)
    solver = importlib.import_module("dilaflow.solvers.solver2d")
    ds = solver.solve(case.params, case.x, case.y, case.b, dict(case.fields), **grid)
    return georeference(ds, case)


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
    sets = "".join(f" --set {text}" for text in case.overrides)
    history = f"{stamp} dilaflow {__version__} run {case.source}{sets}"
    previous = ds.attrs.get("history")
    ds.attrs.update(
        title=case.description or case.name, Conventions="CF-1.8",
        source=f"dilaflow {__version__} (dimension {case.dimension})",
        history=f"{previous}\n{history}" if previous else history,
        references=REFERENCE, dilaflow_version=__version__, case_name=case.name,
        case=dump_toml(case.resolved))
    return ds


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
