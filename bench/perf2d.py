"""Cell updates/s of solver2d steps (the bench2d problem, bench/problem.py), one case per
fresh process: python bench/perf2d.py N MODEL [STEPS]  (MODEL swe | full; threads from
NUMBA_NUM_THREADS); python bench/perf2d.py compile  (import + a 16^2 run of both models:
the JIT or cache-load time). Prints one JSON line. Owner: solver2d (docs/numerics2d.md)."""
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import ours_run  # noqa: E402
import problem  # noqa: E402


def setup(n, model):
    from dilaflow.solvers import solver2d
    x, y, _ = problem.grid(n)
    P = ours_run.params(model)
    return P, solver2d._setup(P, x, y, np.zeros((n, n)), ours_run.fields(n, model, False),
                              ("wall",) * 4, 2, 0.25, "minmod")


def steps(n, model, k):
    P, (grid, st, U, rest, diag) = setup(n, model)
    tol = 1e-12 * float(np.max(U[:3].sum(axis=0)))
    for _ in range(2):                                    # warm-up (compiled or cached)
        st.step(U, st.next_dt(U, 0.25), diag, rest, tol)
    best = np.inf
    for _ in range(3):                                    # best of 3 blocks of k steps
        t0 = time.perf_counter()
        for _ in range(k):
            st.step(U, st.next_dt(U, 0.25), diag, rest, tol)
        best = min(best, time.perf_counter() - t0)
    return dict(n=n, model=model, steps=k, wall_s=best, mcups=n * n * k / best / 1e6,
                threads=os.environ.get("NUMBA_NUM_THREADS", "default"))


def compile_time():
    t0 = time.perf_counter()
    from dilaflow.solvers import solver2d
    for model in ("swe", "full"):
        x, y, _ = problem.grid(16)
        solver2d.run_steps(ours_run.params(model), x, y, np.zeros((16, 16)),
                           ours_run.fields(16, model, False), bc=("wall",) * 4, nsteps=2)
    return dict(compile_s=time.perf_counter() - t0)


if __name__ == "__main__":
    a = sys.argv[1:]
    print(json.dumps(compile_time() if a[0] == "compile" else
                     steps(int(a[0]), a[1], int(a[2]) if len(a) > 2 else 10)))
