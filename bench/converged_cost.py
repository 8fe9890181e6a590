"""Cost of a converged answer (docs/performance.md): the dense Rondon collapse (1D, nx = 200,
12 s), one pass of the source step against up to 12 coupled passes, over a ladder of cfl.
Not a test: it prints a table.

    PYTHONPATH=src .venv/bin/python bench/converged_cost.py [NX [T_END]]

The reference is the finest run (up to 12 passes, the smallest cfl). For each run: runout,
front at 2, 5 and 10 s, their largest relative difference from the reference, CPU time
(process time: the 1D loop is serial, so a busy machine changes it less than the wall
time). A scheme's converged answer is its cheapest run whose runout is within 2 % of the
reference, and whose fronts are too (second criterion)."""
import sys
import time
import warnings

import numpy as np

from dilaflow.solvers import solver1d
from dilaflow.validation import constants, rondon

warnings.simplefilter("ignore")
CFLS = (0.45, 0.225, 0.1125, 0.05625, 0.028125)


def front(x, h):
    k = np.nonzero(h > rondon.FRONT_H)[0][-1]
    return x[k] + (h[k] - rondon.FRONT_H) / (h[k] - h[k + 1]) * (x[k + 1] - x[k])


def measure(P, x, b, f, t_end, cfl, passes):
    times = np.array([0.0, 2.0, 5.0, 10.0, t_end])
    t0 = time.process_time()
    ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t_end, times=times, cfl=cfl,
                        shear_passes=passes)
    cpu = time.process_time() - t0
    L0 = rondon.D.RONDON_SETUP["L0"]
    r = np.array([100.0 * (front(x, h) - L0) for h in ds.h_m.values[1:]])
    return r, cpu


def main(nx=200, t_end=12.0):
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", nx)
    measure(P, x, b, f, 0.01, 0.45, 12)                     # compile outside the timings
    runs = {(1, c): measure(P, x, b, f, t_end, c, 1) for c in CFLS}
    runs.update({(12, c): measure(P, x, b, f, t_end, c, 12) for c in CFLS})
    ref = runs[(12, CFLS[-1])][0]
    print(f"dense Rondon, nx = {nx}, t = {t_end:g} s; reference: passes <= 12, "
          f"cfl {CFLS[-1]}: fronts 2/5/10 s {ref[0]:.3f} {ref[1]:.3f} {ref[2]:.3f} cm, "
          f"runout {ref[3]:.3f} cm")
    best = {}
    for (n, c), (r, cpu) in runs.items():
        err = np.abs(r / ref - 1.0)
        print(f"passes <= {n:2d} cfl {c:8.6f}: runout {r[3]:.3f} cm (off by "
              f"{100 * err[3]:.1f} %), fronts max {100 * err[:3].max():.1f} %, "
              f"cpu {cpu:7.1f} s", flush=True)
        if (n, c) == (12, CFLS[-1]):
            continue
        for crit, ok in (("runout", err[3] <= 0.02), ("all", err.max() <= 0.02)):
            if ok and cpu < best.get((n, crit), (np.inf,))[0]:
                best[(n, crit)] = (cpu, c)
    for crit in ("runout", "all"):
        a, b_ = best.get((1, crit)), best.get((12, crit))
        text = lambda v: f"{v[0]:.1f} s (cfl {v[1]})" if v else "not reached"
        ratio = f"{a[0] / b_[0]:.2f}x" if a and b_ else "-"
        print(f"converged ({crit} within 2 %): one pass {text(a)}, passes {text(b_)}; "
              f"ratio {ratio}")


if __name__ == "__main__":
    a = sys.argv[1:]
    main(int(a[0]) if a else 200, float(a[1]) if len(a) > 1 else 12.0)
