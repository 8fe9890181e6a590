"""Runout, fronts and probe excess pressure of a Rondon collapse (1D) against cfl and the
source step's coupled passes (docs/convergence.md). Not a test: it prints a table.

    PYTHONPATH=src .venv/bin/python bench/convergence_dt.py KIND NX T_END CFLS PASSES [KEY=VAL ...]
    e.g. bench/convergence_dt.py dense 200 12 0.45,0.225,0.05625 1,12
         bench/convergence_dt.py dense 200 12 0.45,0.05625 12 closure=C model=II

KEY=VALUE: closure=A52|A53|B|C (default: the calibrated constants' closure),
model=I|II (pressure model, default: the constants'), splitting=lie|strang2|lagged or a
comma-separated list of them, run in turn at each cfl (default lie), order=1|2 (default
2). Each run prints its wall and CPU time (the CPU time of the serial 1D loop is what a
shared host's load moves least); the first run of a process also loads the kernels.

The front is where h_m crosses rondon.FRONT_H, interpolated between cells; the runout is
the front minus the column's length, printed at t = 2, 5, 10 s and T_END (those within
T_END); p_e peak: the signed extremum of p_e_base at rondon.X_PROBE over the outputs
(every 0.05 s); passes/step: the source step's passes (lines.LineScratch.st[ST_PASSES])
over the time steps, the redone steps counted; source steps/step: the source steps
(LineScratch.st[0]: the release redos of a step and, with strang2, its three source steps
counted) over the time steps."""
import sys
import time
import warnings

import numpy as np

from dilaflow.model.params import CLOSURES, PRESSURE_MODELS
from dilaflow.numerics.sources.lines import ST_PASSES
from dilaflow.solvers import solver1d
from dilaflow.validation import constants, rondon
from dilaflow.validation.metrics import signed_peak

warnings.simplefilter("ignore")

REPORT_T = (2.0, 5.0, 10.0)


def front(x, h):
    """Where h falls below rondon.FRONT_H after its last cell above it (linear)."""
    k = np.nonzero(h > rondon.FRONT_H)[0][-1]
    return x[k] + (h[k] - rondon.FRONT_H) / (h[k] - h[k + 1]) * (x[k + 1] - x[k])


def counting():
    """Keep the row scratch each run makes (its LineScratch state counts the passes)."""
    made, orig = [], solver1d.new_row_scratch

    def spy(N):
        made.append(orig(N))
        return made[-1]
    solver1d.new_row_scratch = spy
    return made


def case_params(kind, closure=None, model=None):
    """Params of the Rondon case, with the closure / pressure model replaced if given."""
    P = rondon.params(kind, constants.load())
    if closure is not None:
        if closure not in CLOSURES:
            raise SystemExit(f"closure = {closure!r}: allowed {', '.join(CLOSURES)}")
        P = P._replace(closure=CLOSURES[closure])
    if model is not None:
        if model not in PRESSURE_MODELS:
            raise SystemExit(f"model = {model!r}: allowed {', '.join(PRESSURE_MODELS)}")
        P = P._replace(pressure_model=PRESSURE_MODELS[model])
    return P


def run(kind, nx, t_end, cfl, passes, P, made, splitting="lie", order=2):
    """One run: (report times, runouts there (cm), (t, p_e) of the probe's peak, steps,
    passes/step, source steps/step, (wall s, CPU s)); made: counting()'s list."""
    x, b, f = rondon.initial_fields(kind, nx)
    times = np.unique(np.round(np.concatenate(
        [np.arange(0.0, t_end + 1e-9, 0.05), [t for t in REPORT_T if t <= t_end],
         [t_end]]), 10))
    t0, c0 = time.perf_counter(), time.process_time()
    ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t_end, times=times,
                        cfl=cfl, order=order, shear_passes=passes, splitting=splitting)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    L0 = rondon.D.RONDON_SETUP["L0"]
    tt = ds.time.values
    at = [t for t in REPORT_T if t < t_end] + [t_end]
    r = [100.0 * (front(x, ds.h_m.values[int(np.argmin(abs(tt - t)))]) - L0) for t in at]
    tp, pp = signed_peak(*rondon.model_probe(ds))
    steps = ds.attrs["n_steps"]
    st = made[-1][1][7]
    pps, sps = float(st[ST_PASSES]) / steps, float(st[0]) / steps
    return at, r, (tp, pp), steps, pps, sps, (wall, cpu)


def main(kind, nx, t_end, cfls, passes, opts):
    P = case_params(kind, opts.pop("closure", None), opts.pop("model", None))
    splittings = opts.pop("splitting", "lie").split(",")
    order = int(opts.pop("order", 2))
    if opts:
        raise SystemExit(f"unknown option(s) {', '.join(opts)}: allowed closure, model, "
                         "splitting, order")
    head, made = True, counting()
    for n in passes:
        for cfl in cfls:
            for splitting in splittings:
                at, r, (tp, pp), steps, pps, sps, (wall, cpu) = run(
                    kind, nx, t_end, cfl, n, P, made, splitting, order)
                if head:
                    print(f"{kind}, nx = {nx}, closure code {P.closure}, model code "
                          f"{P.pressure_model}, order {order}: runout (cm) at t = "
                          f"{', '.join(f'{t:g}' for t in at)} s; probe p_e peak (Pa) at t (s)")
                    head = False
                print(f"{splitting:7s} passes <= {n:3d}  cfl {cfl:7.5f}: "
                      + " ".join(f"{v:6.3f}" for v in r)
                      + f"   p_e {pp:8.2f} at {tp:5.2f}   {steps} steps, {pps:.2f} passes/"
                      f"step, {sps:.2f} source steps/step, {wall:.1f} s, CPU {cpu:.1f} s",
                      flush=True)


if __name__ == "__main__":
    a = sys.argv[1:]
    bad = [s for s in a[5:] if "=" not in s]
    if bad:
        raise SystemExit(f"option {bad[0]!r}: must be KEY=VALUE")
    kw = dict(s.split("=", 1) for s in a[5:])
    main(a[0], int(a[1]), float(a[2]), [float(c) for c in a[3].split(",")],
         [int(p) for p in a[4].split(",")], kw)
