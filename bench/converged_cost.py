"""Cost of a converged answer (docs/performance.md): the dense Rondon collapse (1D, nx = 200,
12 s), one pass of the source step with the Lie splitting (the solvers' keyword defaults)
against the case-file default where the grains dilate (up to DEFAULT_SOURCE_PASSES = 12
coupled passes, splitting DEFAULT_SPLITTING_DILATING = "lagged"), each over a ladder of
cfl, in one process. Not a test: it prints a table.

    PYTHONPATH=src .venv/bin/python bench/converged_cost.py [NX [T_END [CFLS [CFLS_DEFAULT]]]]
    e.g. bench/converged_cost.py 200 12 0.45,0.225,0.1125,0.05625,0.028125,0.0140625

CFLS: the ladder of one pass Lie; CFLS_DEFAULT: the default scheme's (the first five of
CFLS if not given). The reference is the default scheme at its finest cfl; the script
prints how far it moves from the default scheme at the cfl before (its last halving).
For each run: fronts at 2, 5 and 10 s and the runout at T_END (front - L0, cm), the probe
p_e peak (the signed extremum of p_e_base at rondon.X_PROBE over outputs every 0.05 s, as
bench/convergence_dt.py), their relative differences from the reference, the time steps
and the CPU time (process time: the 1D loop is serial, so a busy host changes it less than
the wall time, printed beside it). A scheme's converged answer, for a criterion, is its
cheapest run (CPU) that is within the tolerances and whose finer runs on the ladder are
within them too: runout within 2 %; runout and the three fronts within 2 %; those and the
probe p_e peak within 10 % (issue 20). The speed-up: one pass Lie's cheapest converged run over
the default's."""
import os
import sys
import time
import warnings

import numpy as np

from dilaflow.case.validate import DEFAULT_SOURCE_PASSES
from dilaflow.solvers import solver1d
from dilaflow.solvers.defaults import DEFAULT_SPLITTING_DILATING
from dilaflow.validation import constants, rondon
from dilaflow.validation.metrics import signed_peak

warnings.simplefilter("ignore")
CFLS = (0.45, 0.225, 0.1125, 0.05625, 0.028125, 0.0140625)
TODAY = (1, "lie")                                          # one pass, Lie
DEFAULT = (DEFAULT_SOURCE_PASSES, DEFAULT_SPLITTING_DILATING)  # the case-file default
REPORT_T = (2.0, 5.0, 10.0)
# criterion: (name, index of the figures it holds, tolerance of each)
CRITERIA = (("runout 2 %", [3], [0.02]),
            ("runout + fronts 2 %", [0, 1, 2, 3], [0.02] * 4),
            ("+ p_e peak 10 %", [0, 1, 2, 3, 4], [0.02] * 4 + [0.10]))


def front(x, h):
    k = np.nonzero(h > rondon.FRONT_H)[0][-1]
    return x[k] + (h[k] - rondon.FRONT_H) / (h[k] - h[k + 1]) * (x[k + 1] - x[k])


def measure(P, x, b, f, t_end, cfl, scheme):
    """(fronts - L0 at 2, 5, 10 s and T_END in cm, then the probe p_e peak in Pa), CPU s,
    wall s, time steps."""
    passes, splitting = scheme
    times = np.unique(np.round(np.concatenate(
        [np.arange(0.0, t_end + 1e-9, 0.05), [t for t in REPORT_T if t <= t_end], [t_end]]),
        10))
    t0, w0 = time.process_time(), time.perf_counter()
    ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t_end, times=times, cfl=cfl,
                        shear_passes=passes, splitting=splitting)
    cpu, wall = time.process_time() - t0, time.perf_counter() - w0
    L0 = rondon.D.RONDON_SETUP["L0"]
    tt = ds.time.values
    r = [100.0 * (front(x, ds.h_m.values[int(np.argmin(abs(tt - t)))]) - L0)
         for t in REPORT_T + (t_end,)]
    r.append(signed_peak(*rondon.model_probe(ds))[1])
    return np.array(r), cpu, wall, int(ds.attrs["n_steps"])


def name(scheme, pad=True):
    n = f"{scheme[0]} pass{'es' if scheme[0] > 1 else ''} {scheme[1]}"
    return f"{n:16s}" if pad else n


def converged(runs, scheme, ladder, ref, crit):
    """The cheapest (CPU s, cfl) of scheme's runs (the reference left out) within crit's
    tolerances whose finer runs on the ladder are within them too; None if none is."""
    _, idx, tol = crit
    cfls = [c for c in sorted(ladder, reverse=True) if (scheme, c) != ref]
    ok = [bool(np.all(np.abs(runs[(scheme, c)][0][idx] / runs[ref][0][idx] - 1.0)
                      <= np.array(tol))) for c in cfls]
    good = [(runs[(scheme, c)][1], c) for i, c in enumerate(cfls) if all(ok[i:])]
    return min(good) if good else None


def main(nx=200, t_end=12.0, cfls=CFLS, cfls_default=CFLS[:5]):
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", nx)
    for s in (TODAY, DEFAULT):
        measure(P, x, b, f, 0.01, 0.45, s)                     # compile outside the timings
    print(f"load (1, 5, 15 min) before: {os.getloadavg()}", flush=True)
    runs = {}
    for s, ladder in ((TODAY, cfls), (DEFAULT, cfls_default)):
        for c in ladder:
            runs[(s, c)] = measure(P, x, b, f, t_end, c, s)
            r, cpu, wall, steps = runs[(s, c)]
            print(f"{name(s)} cfl {c:9.7f}: fronts {r[0]:.3f} {r[1]:.3f} {r[2]:.3f}, runout "
                  f"{r[3]:.3f} cm, p_e peak {r[4]:7.2f} Pa, {steps} steps, cpu {cpu:6.1f} s, "
                  f"wall {wall:6.1f} s", flush=True)
    print(f"load (1, 5, 15 min) after: {os.getloadavg()}")
    ref = (DEFAULT, min(cfls_default))
    rv = runs[ref][0]
    print(f"\ndense Rondon, nx = {nx}, t = {t_end:g} s; reference: {name(DEFAULT, False)} at cfl "
          f"{ref[1]}: fronts 2/5/10 s {rv[0]:.3f} {rv[1]:.3f} {rv[2]:.3f} cm, runout "
          f"{rv[3]:.3f} cm, probe p_e peak {rv[4]:.2f} Pa")
    prev = (DEFAULT, sorted(cfls_default)[1]) if len(cfls_default) > 1 else None
    if prev:
        d = runs[prev][0] / rv - 1.0
        print(f"the reference's last halving (cfl {prev[1]} -> {ref[1]}): fronts and runout "
              f"move by at most {100 * np.abs(d[:4]).max():.2f} %, the p_e peak by "
              f"{100 * abs(d[4]):.2f} %")
    print("\n| scheme | cfl | fronts 2 / 5 / 10 s (cm) | runout | off | fronts off (max) "
          "| p_e peak | off | steps | CPU | wall |")
    for (s, c), (r, cpu, wall, steps) in runs.items():
        e = 100.0 * (r / rv - 1.0)
        k = int(np.argmax(np.abs(e[:3])))
        print(f"| {name(s, False)} | {c:g} | {r[0]:.3f} / {r[1]:.3f} / {r[2]:.3f} | "
              f"{r[3]:.3f} | {e[3]:+.1f} % | {e[k]:+.1f} % | {r[4]:.2f} Pa | {e[4]:+.1f} % | "
              f"{steps} | {cpu:.1f} s | {wall:.1f} s |")
    print()
    for crit in CRITERIA:
        a = converged(runs, TODAY, cfls, ref, crit)
        d = converged(runs, DEFAULT, cfls_default, ref, crit)
        text = lambda v: f"{v[0]:.1f} s CPU (cfl {v[1]:g})" if v else "not reached"
        ratio = f"{a[0] / d[0]:.2f}x" if a and d else "-"
        print(f"converged ({crit[0]}): {name(TODAY, False)} {text(a)}, "
              f"{name(DEFAULT, False)} {text(d)}; speed-up {ratio}")


if __name__ == "__main__":
    a = sys.argv[1:]
    lad = tuple(float(c) for c in a[2].split(",")) if len(a) > 2 else CFLS
    main(int(a[0]) if a else 200, float(a[1]) if len(a) > 1 else 12.0, lad,
         tuple(float(c) for c in a[3].split(",")) if len(a) > 3 else lad[:5])
