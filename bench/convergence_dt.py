"""Runout and front of a Rondon collapse (1D) against cfl and the source step's coupled
passes (docs/convergence.md). Not a test: it prints a table.

    PYTHONPATH=src .venv/bin/python bench/convergence_dt.py KIND NX T_END CFLS PASSES
    e.g. bench/convergence_dt.py dense 200 12 0.45,0.225,0.1,0.05 1,12

The front is where h_m crosses rondon.FRONT_H, interpolated between cells; the runout is
the front minus the column's length; passes/step: the source step's passes
(lines.LineScratch.st[ST_PASSES]) over the time steps."""
import sys
import time
import warnings

import numpy as np

from dilaflow.numerics.sources.lines import ST_PASSES
from dilaflow.solvers import solver1d
from dilaflow.validation import constants, rondon

warnings.simplefilter("ignore")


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


def main(kind, nx, t_end, cfls, passes):
    made = counting()
    P = rondon.params(kind, constants.load())
    x, b, f = rondon.initial_fields(kind, nx)
    times = np.unique([t for t in (0.0, 2.0, 5.0, 10.0, t_end) if t <= t_end])
    L0 = rondon.D.RONDON_SETUP["L0"]
    print(f"{kind}, nx = {nx}: runout (cm) at t = {', '.join(f'{t:g}' for t in times[1:])} s")
    for n in passes:
        for cfl in cfls:
            t0 = time.perf_counter()
            ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t_end, times=times,
                                cfl=cfl, shear_passes=n)
            wall = time.perf_counter() - t0
            r = [100.0 * (front(x, h) - L0) for h in ds.h_m.values[1:]]
            steps = ds.attrs["n_steps"]
            pps = float(made[-1][1][7][ST_PASSES]) / steps
            print(f"passes <= {n:2d}  cfl {cfl:6.4f}: " + " ".join(f"{v:6.3f}" for v in r)
                  + f"   {steps} steps, {pps:.2f} passes/step, {wall:.1f} s", flush=True)


if __name__ == "__main__":
    a = sys.argv[1:]
    main(a[0], int(a[1]), float(a[2]), [float(c) for c in a[3].split(",")],
         [int(p) for p in a[4].split(",")])
