"""Front and runout of a Rondon collapse (1D) against cfl, Lie splitting against
"strang2" (T(dt/2) S2(dt) T(dt/2), numerics/splitting.py), with the wall time of each run
(docs/convergence.md, "Second order in time"). Not a test: it prints a table.

    PYTHONPATH=src .venv/bin/python bench/time_order.py KIND NX T_END CFLS PASSES SPLITTINGS
    e.g. bench/time_order.py dense 200 12 0.45,0.225,0.1125,0.05625 1,12 lie,strang2

The front and the runout as in bench/convergence_dt.py; S2: the share of the source steps
that extrapolated the volumes (the others kept S(dt/2) S(dt/2)), and the cells per such
step whose stick/slip state differed between the paths (their momenta kept S(dt/2)^2). Each setting runs
once before the timed run, so that the times include no compile or cache load; the CPU
time (the 1D loop is serial) is the figure to compare on a shared host."""
import sys
import time
import warnings

import numpy as np

from dilaflow.solvers import solver1d
from dilaflow.validation import constants, rondon

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from convergence_dt import front  # noqa: E402

warnings.simplefilter("ignore")


def main(kind, nx, t_end, cfls, passes, splittings):
    P = rondon.params(kind, constants.load())
    x, b, f = rondon.initial_fields(kind, nx)
    times = np.unique([t for t in (0.0, 2.0, 5.0, 10.0, t_end) if t <= t_end])
    L0 = rondon.D.RONDON_SETUP["L0"]
    print(f"{kind}, nx = {nx}: runout (cm) at t = {', '.join(f'{t:g}' for t in times[1:])} s")
    for spl in splittings:        # warm: compile or load each loop before timing
        solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=1e-3, times=[0.0, 1e-3],
                       splitting=spl)
    for n in passes:
        for spl in splittings:
            for cfl in cfls:
                t0, c0 = time.perf_counter(), time.process_time()
                ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t_end,
                                    times=times, cfl=cfl, shear_passes=n, splitting=spl)
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                r = [100.0 * (front(x, h) - L0) for h in ds.h_m.values[1:]]
                steps = ds.attrs["n_steps"]
                s2 = ""
                if spl == "strang2":
                    e, k = ds.attrs["source_extrapolated_steps"], ds.attrs["source_kept_steps"]
                    c = ds.attrs["source_momenta_kept_cells"]
                    s2 = (f", S2 in {100.0 * e / max(e + k, 1):.1f} % of source steps, "
                          f"{c / max(e, 1):.2f} cells/step keep their momenta")
                print(f"passes <= {n:2d} {spl:8s} cfl {cfl:7.5f}: "
                      + " ".join(f"{v:6.3f}" for v in r)
                      + f"   {steps} steps{s2}, CPU {cpu:.1f} s, wall {wall:.1f} s",
                      flush=True)


if __name__ == "__main__":
    a = sys.argv[1:]
    main(a[0], int(a[1]), float(a[2]), [float(c) for c in a[3].split(",")],
         [int(p) for p in a[4].split(",")], a[5].split(","))
