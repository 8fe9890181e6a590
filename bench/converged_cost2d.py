"""Cost of a converged answer in 2D (docs/performance.md): the benchmark's full case (c)
(bench/ours_run.py: Model II + closure C, a disc of grains phi = 0.58, 1 m high, 20 m in
radius, under 5 cm of fluid, flat bed, walls, 2.5 s), one pass of the source step against
up to 12 coupled passes, over a ladder of cfl, at one grid size. Not a test: it prints a
table.

    PYTHONPATH=src .venv/bin/python bench/converged_cost2d.py [N [CFLS [PASSES]]]
    e.g. bench/converged_cost2d.py 128 0.25,0.125,0.0625,0.03125 1,12

The answer at the final time: the runout, the radius of the area where h_m > 1 mm
(sqrt(area / pi), a cell thinner than 1 mm counted in proportion h_m / 1 mm, so that the
figure does not jump by a ring of cells) less the disc's radius R0; the spread, the growth of the grains' radius of
gyration about the disc's centre (sqrt(sum phi h_m r^2 / sum phi h_m)) since t = 0; and the
largest |p_e_base|. The reference is the run with the most passes at the
smallest cfl. CPU time of the solve (process time, both threads counted: on a busy host
numba's threads spin and inflate it) and its wall time; a scheme's converged answer is
its cheapest run (by wall time, on a quiet host) whose three figures are within
2 % (runout, spread) and 10 % (p_e) of the reference."""
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import ours_run  # noqa: E402
import problem  # noqa: E402

warnings.simplefilter("ignore")
H_FRONT = 1e-3


def measure(n, cfl, passes):
    from dilaflow.solvers import solver2d
    x, y, dx = problem.grid(n)
    c0, w0 = time.process_time(), time.perf_counter()
    ds = solver2d.solve(ours_run.params("full"), x, y, np.zeros((n, n)),
                        ours_run.fields(n, "full", False), bc=("wall",) * 4,
                        t_end=problem.T_END, times=[0.0, problem.T_END], cfl=cfl, order=2,
                        shear_passes=passes)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    X, Y = np.meshgrid(x - problem.L / 2, y - problem.L / 2)
    h = ds.h_m.values[-1]
    runout = np.sqrt(np.clip(h / H_FRONT, 0.0, 1.0).sum() * dx * dx / np.pi) - problem.R0
    gyr = [np.sqrt(np.nansum(g * (X * X + Y * Y)) / np.nansum(g))
           for g in ds.phi.values * ds.h_m.values]
    pe = np.nanmax(np.abs(ds.p_e_base.values[-1]))
    return np.array([runout, gyr[1] - gyr[0], pe]), cpu, wall, int(ds.attrs["n_steps"])


def main(n=128, cfls=(0.25, 0.125, 0.0625, 0.03125), passes=(1, 12)):
    measure(32, 0.25, max(passes))                       # compile outside the timings
    runs = {(p, c): measure(n, c, p) for p in passes for c in cfls}
    key = (max(passes), min(cfls))
    ref = runs[key][0]
    print(f"bench full case (c), {n}^2, t = {problem.T_END} s; reference: passes <= "
          f"{key[0]}, cfl {key[1]}: runout {ref[0]:.4f} m, spread {ref[1]:.4f} m, "
          f"max|p_e_base| {ref[2]:.1f} Pa")
    best = {}
    for (p, c), (r, cpu, wall, steps) in runs.items():
        err = np.abs(r / ref - 1.0)
        print(f"passes <= {p:2d} cfl {c:8.6f}: runout {r[0]:.4f} m ({100 * err[0]:.2f} %), "
              f"spread {r[1]:.4f} m ({100 * err[1]:.2f} %), p_e {r[2]:8.1f} Pa "
              f"({100 * err[2]:.1f} %), {steps} steps, cpu {cpu:7.1f} s, wall {wall:7.1f} s",
              flush=True)
        if (p, c) != key and err[0] <= 0.02 and err[1] <= 0.02 and err[2] <= 0.10:
            if wall < best.get(p, (np.inf,))[0]:
                best[p] = (wall, c)
    for p in passes:
        v = best.get(p)
        print(f"converged, passes <= {p}: " + (f"{v[0]:.1f} s wall (cfl {v[1]})" if v
                                                else "not reached on this ladder"))


if __name__ == "__main__":
    a = sys.argv[1:]
    main(int(a[0]) if a else 128,
         tuple(float(c) for c in a[1].split(",")) if len(a) > 1 else (0.25, 0.125, 0.0625, 0.03125),
         tuple(int(p) for p in a[2].split(",")) if len(a) > 2 else (1, 12))
