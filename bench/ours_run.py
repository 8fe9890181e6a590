"""One dilaflow.solvers.solver2d run of the benchmark; prints one JSON line (runs in the main venv).

usage: python ours_run.py N MODEL VARIANT [--no-warmup]  |  python ours_run.py compile
    MODEL: swe  - the phi = 0 limit (pure fluid in the mixture layer, h_m = h, h_f = 0):
                  standard shallow water for h_m + h_f and u (docs/model.md §6, limit 1)
           full - Model II + closure C: a granular column phi = 0.58 under a 5 cm fluid layer
    VARIANT: dry | wet (outside the column: nothing, or the wet variant's layer)

Threads: NUMBA_NUM_THREADS in the environment. Timing: solve() to the final time, outputs
at the final time only; the compile time is in the first call, so a warm-up run of 2 steps
on a 32^2 grid comes first (its time is printed as warmup_s).
"""
import json
import math
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import problem  # noqa: E402

STAGES = 2                   # SSP-RK2: two flux evaluations (x and y) per step
PHI_FULL, H_F_FULL = 0.58, 0.05


def params(model: str):
    from dilaflow.model.params import make_params
    # the constants the quoted timings were measured with
    fixed = dict(phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)
    if model == "swe":
        return make_params(theta_deg=0.0, pressure_model="II", closure="C", **fixed)
    return make_params(theta_deg=0.0, delta_deg=25.0, pressure_model="II", closure="C", **fixed)


def fields(n: int, model: str, wet: bool) -> dict:
    h = problem.initial_depth(n, wet)
    zero = np.zeros_like(h)
    if model == "swe":
        f = dict(phi=zero, h_m=h, h_f=zero)
    else:
        f = dict(phi=np.full_like(h, PHI_FULL), h_m=h,
                 h_f=np.where(h > 0, H_F_FULL, 0.0))
    return {**f, **{k: zero for k in ("v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")}}


def solve(n: int, model: str, wet: bool, t_end: float):
    from dilaflow.solvers import solver2d
    x, y, _ = problem.grid(n)
    return solver2d.solve(params(model), x, y, np.zeros((n, n)), fields(n, model, wet),
                          bc=("wall", "wall", "wall", "wall"), t_end=t_end, times=[t_end],
                          order=2)


def run(n: int, model: str, wet: bool, warmup: bool = True) -> dict:
    start = time.perf_counter()
    if warmup:
        solve(32, model, wet, t_end=1e-3)
    warmup_s = time.perf_counter() - start
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = time.perf_counter()
    ds = solve(n, model, wet, problem.T_END)
    wall = time.perf_counter() - start
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    steps = int(ds.attrs.get("n_steps", -1))
    cells = n * n
    rate = cells * steps / wall if steps > 0 else math.nan
    return dict(code="dilaflow", solver=f"solver2d {model}", variant="wet" if wet else "dry",
                n=n, cells=cells, steps=steps, stages=STAGES, wall_s=wall,
                updates_per_s=rate, stage_updates_per_s=rate * STAGES, warmup_s=warmup_s,
                threads=os.environ.get("NUMBA_NUM_THREADS", "default"),
                bytes_per_cell=(rss1 - rss0) * 1024 / cells)


def compile_only() -> dict:
    """Import + a 2-step-sized solve on 32^2 of both models: the JIT (or cache load) cost."""
    start = time.perf_counter()
    import dilaflow.solvers.solver2d  # noqa: F401
    for model in ("swe", "full"):
        solve(32, model, False, t_end=1e-3)
    return dict(code="dilaflow", mode="compile", wall_s=time.perf_counter() - start,
                cache_dir=os.environ.get("NUMBA_CACHE_DIR", "default"))


if __name__ == "__main__":
    if sys.argv[1:] == ["compile"]:
        print(json.dumps(compile_only()))
        sys.exit(0)
    n, model, variant = int(sys.argv[1]), sys.argv[2], sys.argv[3]
    if model not in ("swe", "full") or variant not in ("dry", "wet"):
        sys.exit(f"model {model!r} (swe|full), variant {variant!r} (dry|wet)")
    warm = "--no-warmup" not in sys.argv
    print(json.dumps(run(n, model, variant == "wet", warmup=warm)))
