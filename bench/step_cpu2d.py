"""CPU and wall time of blocks of 2D full-model steps on bench/perf2d.py's set-up (the
bench2d problem, Model II + closure C), fastest and median of 5 blocks of K steps after 2
warm-up steps; prints one JSON line with the sum of the final state (the same in trees
that give the same numbers). For A/B runs of two trees on a loaded host, alternated, one
thread:

    NUMBA_NUM_THREADS=1 PYTHONPATH=src .venv/bin/python bench/step_cpu2d.py 256 5
"""
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import perf2d  # noqa: E402


def main(n, k):
    P, (grid, st, U, rest, diag) = perf2d.setup(n, "full")
    tol = 1e-12 * float(np.max(U[:3].sum(axis=0)))
    for _ in range(2):                                    # warm-up (compiled or cached)
        st.step(U, st.next_dt(U, 0.25), diag, rest, tol)
    cpu, wall = [], []
    for _ in range(5):
        c0, w0 = time.process_time(), time.perf_counter()
        for _ in range(k):
            st.step(U, st.next_dt(U, 0.25), diag, rest, tol)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return dict(n=n, steps=k, cpu_min=min(cpu), cpu_median=sorted(cpu)[2],
                wall_min=min(wall), load=os.getloadavg()[0], sum_U=float(np.nansum(U)))


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]), int(sys.argv[2]))))
