"""Cost of a converged answer in 2D (docs/performance.md): the benchmark's full case (c)
(bench/ours_run.py: Model II + closure C, a disc of grains phi = 0.58, 1 m high, 20 m in
radius, under 5 cm of fluid, flat bed, walls, 2.5 s), one pass of the source step with the
Lie splitting (the solvers' keyword defaults) against the case-file default where the
grains dilate (up to DEFAULT_SOURCE_PASSES = 12 coupled passes, splitting
DEFAULT_SPLITTING_DILATING = "lagged"), each over a ladder of cfl, at one grid size, in
one process. Not a test: it prints a table.

    PYTHONPATH=src .venv/bin/python bench/converged_cost2d.py [N [CFLS [CFLS_DEFAULT]]]
    e.g. bench/converged_cost2d.py 128 0.25,0.125,0.0625,0.03125
         NUMBA_NUM_THREADS=1 COST=cpu bench/converged_cost2d.py 128     # on a busy host

CFLS: the ladder of one pass Lie; CFLS_DEFAULT: the default scheme's (CFLS if not given).
The answer at the final time: the runout, the radius of the area where h_m > 1 mm
(sqrt(area / pi), a cell thinner than 1 mm counted in proportion h_m / 1 mm, so that the
figure does not jump by a ring of cells) less the disc's radius R0; the spread, the growth
of the grains' radius of gyration about the disc's centre (sqrt(sum phi h_m r^2 / sum phi
h_m)) since t = 0; and the largest |p_e_base|. The reference is the default scheme at its
finest cfl; the script prints how far it moves from the default scheme at the cfl before
(its last halving). CPU time of the solve (process time, every thread counted: on a busy
host numba's threads spin and inflate it, so that on a busy host NUMBA_NUM_THREADS=1 gives
the figure a load moves least) and its wall time, with the host's load before and after
(the schemes run in turn at each cfl, so that the two see the same load); a scheme's
converged answer is its cheapest run by wall time (COST=cpu: by CPU time) that is within
2 % (runout, spread) and 10 % (p_e) of the reference and whose finer runs on the ladder
are within them too. The speed-up: one pass Lie's cheapest converged run over the default's."""
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import ours_run  # noqa: E402
import problem  # noqa: E402
from dilaflow.case.validate import DEFAULT_SOURCE_PASSES  # noqa: E402
from dilaflow.solvers.defaults import DEFAULT_SPLITTING_DILATING  # noqa: E402

warnings.simplefilter("ignore")
H_FRONT = 1e-3
CFLS = (0.25, 0.125, 0.0625, 0.03125)
TODAY = (1, "lie")                                             # one pass, Lie
DEFAULT = (DEFAULT_SOURCE_PASSES, DEFAULT_SPLITTING_DILATING)  # the case-file default
TOL = np.array([0.02, 0.02, 0.10])                             # runout, spread, p_e


def measure(n, cfl, scheme):
    from dilaflow.solvers import solver2d
    passes, splitting = scheme
    x, y, dx = problem.grid(n)
    c0, w0 = time.process_time(), time.perf_counter()
    ds = solver2d.solve(ours_run.params("full"), x, y, np.zeros((n, n)),
                        ours_run.fields(n, "full", False), bc=("wall",) * 4,
                        t_end=problem.T_END, times=[0.0, problem.T_END], cfl=cfl, order=2,
                        shear_passes=passes, splitting=splitting)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    X, Y = np.meshgrid(x - problem.L / 2, y - problem.L / 2)
    h = ds.h_m.values[-1]
    runout = np.sqrt(np.clip(h / H_FRONT, 0.0, 1.0).sum() * dx * dx / np.pi) - problem.R0
    gyr = [np.sqrt(np.nansum(g * (X * X + Y * Y)) / np.nansum(g))
           for g in ds.phi.values * ds.h_m.values]
    pe = np.nanmax(np.abs(ds.p_e_base.values[-1]))
    return np.array([runout, gyr[1] - gyr[0], pe]), cpu, wall, int(ds.attrs["n_steps"])


def name(scheme):
    return f"{scheme[0]} pass{'es' if scheme[0] > 1 else ''} {scheme[1]}"


def converged(runs, scheme, ladder, ref):
    """The cheapest (wall s, or CPU s if COST=cpu; cfl) of scheme's runs (the reference
    left out) within TOL of the reference whose finer runs on the ladder are within it too;
    None if none is."""
    cfls = [c for c in sorted(ladder, reverse=True) if (scheme, c) != ref]
    ok = [bool(np.all(np.abs(runs[(scheme, c)][0] / runs[ref][0] - 1.0) <= TOL))
          for c in cfls]
    k = 1 if os.environ.get("COST") == "cpu" else 2
    good = [(runs[(scheme, c)][k], c) for i, c in enumerate(cfls) if all(ok[i:])]
    return min(good) if good else None


def main(n=128, cfls=CFLS, cfls_default=None):
    cfls_default = cfls if cfls_default is None else cfls_default
    for s in (TODAY, DEFAULT):
        measure(32, 0.25, s)                                 # compile outside the timings
    import numba
    print(f"{numba.get_num_threads()} thread(s); load (1, 5, 15 min) before: "
          f"{os.getloadavg()}", flush=True)
    runs = {}
    for c in sorted(set(cfls) | set(cfls_default), reverse=True):   # the schemes alternated
        for s in [s for s, lad in ((TODAY, cfls), (DEFAULT, cfls_default)) if c in lad]:
            runs[(s, c)] = measure(n, c, s)
            r, cpu, wall, steps = runs[(s, c)]
            print(f"{name(s):16s} cfl {c:8.6f}: runout {r[0]:.4f} m, spread {r[1]:.4f} m, "
                  f"p_e {r[2]:8.1f} Pa, {steps} steps, cpu {cpu:7.1f} s, wall {wall:7.1f} s",
                  flush=True)
    print(f"load (1, 5, 15 min) after: {os.getloadavg()}")
    ref = (DEFAULT, min(cfls_default))
    rv = runs[ref][0]
    print(f"\nbench full case (c), {n}^2, t = {problem.T_END} s; reference: {name(DEFAULT)} "
          f"at cfl {ref[1]}: runout {rv[0]:.4f} m, spread {rv[1]:.4f} m, max|p_e_base| "
          f"{rv[2]:.1f} Pa")
    if len(cfls_default) > 1:
        prev = (DEFAULT, sorted(cfls_default)[1])
        d = 100.0 * (runs[prev][0] / rv - 1.0)
        print(f"the reference's last halving (cfl {prev[1]} -> {ref[1]}): runout {d[0]:+.2f} "
              f"%, spread {d[1]:+.2f} %, p_e {d[2]:+.2f} %")
    print("\n| scheme | cfl | runout | off | spread | off | max abs p_e_base | off | steps "
          "| CPU | wall |")
    for (s, c), (r, cpu, wall, steps) in sorted(runs.items(), key=lambda kv: kv[0][0] != TODAY):
        e = 100.0 * (r / rv - 1.0)
        print(f"| {name(s)} | {c:g} | {r[0]:.3f} m | {e[0]:+.2f} % | {r[1]:.3f} m | "
              f"{e[1]:+.2f} % | {r[2]:.0f} Pa | {e[2]:+.1f} % | {steps} | {cpu:.1f} s | "
              f"{wall:.1f} s |")
    print()
    a = converged(runs, TODAY, cfls, ref)
    d = converged(runs, DEFAULT, cfls_default, ref)
    unit = "CPU" if os.environ.get("COST") == "cpu" else "wall"
    text = lambda v: f"{v[0]:.1f} s {unit} (cfl {v[1]:g})" if v else "not reached"
    ratio = f"{a[0] / d[0]:.2f}x" if a and d else "-"
    print(f"converged (runout, spread 2 %, p_e 10 %): {name(TODAY)} {text(a)}, "
          f"{name(DEFAULT)} {text(d)}; speed-up {ratio}")


if __name__ == "__main__":
    a = sys.argv[1:]
    main(int(a[0]) if a else 128,
         tuple(float(c) for c in a[1].split(",")) if len(a) > 1 else CFLS,
         tuple(float(c) for c in a[2].split(",")) if len(a) > 2 else None)
