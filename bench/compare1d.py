"""The 1D bench (bench/bench1d.py's dam break: Model II, closure C, walls) run by two or
more source trees in alternated processes: CPU time of the timed solve
(time.process_time; the 1D time loop is serial), fastest of `--solves` solves per
process, `--rounds` rounds of (A, B, ...), each size in its own processes.

    .venv/bin/python bench/compare1d.py TREE_A TREE_B [TREE_C ...] [--rounds 4]
        [--solves 5] [--sizes 400,20000] [--steps 400]

TREE_A, TREE_B, ...: roots of checkouts of this repository (e.g. a `git worktree` of an
older commit and this one); each process imports `dilaflow` from TREE/src (PYTHONPATH)
and runs the case of this tree's bench/bench1d.py (dam_break), so every tree runs the same case whatever its own
bench/bench1d.py says. Each tree compiles its own kernels (its own __pycache__): run a
first time to compile. Prints one line per process and, per size, the fastest and median
CPU time of each tree and their ratios to A. nx = 20000 runs max(steps // 20, 10) CFL
steps, as bench/bench1d.py."""
import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

# The child: the case of this tree's bench/bench1d.py (dam_break), so that every tree runs it.
CHILD = r"""
import json, sys, time
import numpy as np
from dilaflow.solvers import solver1d
nx, nsteps, solves = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
sys.path.insert(0, sys.argv[4])
from bench1d import dam_break
P, x, z, f = dam_break(nx)
t_end = nsteps * 0.45 * (10.0 / nx) / np.sqrt(P.g_n * 0.15)
solver1d.solve(P, x, z, f, t_end=t_end / nsteps, times=[t_end / nsteps])   # compile/load
cpu, wall = [], []
for _ in range(solves):
    c0, w0 = time.process_time(), time.perf_counter()
    ds = solver1d.solve(P, x, z, f, t_end=t_end, times=[0.0, t_end])
    cpu.append(time.process_time() - c0)
    wall.append(time.perf_counter() - w0)
print(json.dumps(dict(nx=nx, steps=int(ds.attrs["n_steps"]), cpu=cpu, wall=wall,
                      h_m=float(np.asarray(ds["h_m"])[-1].sum()))))
"""


def one(tree, nx, nsteps, solves):
    env = dict(os.environ, PYTHONPATH=str(Path(tree).resolve() / "src"))
    out = subprocess.run([sys.executable, "-c", CHILD, str(nx), str(nsteps), str(solves),
                          str(Path(__file__).resolve().parent)],
                         env=env, capture_output=True, text=True, check=True).stdout
    rec = json.loads(out.strip().splitlines()[-1])
    with open("/proc/loadavg") as fh:
        rec["load"] = float(fh.read().split()[0])
    return rec


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trees", nargs="+", metavar="TREE")
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--solves", type=int, default=5)
    ap.add_argument("--sizes", default="400,20000")
    ap.add_argument("--steps", type=int, default=400)
    a = ap.parse_args()
    if len(a.trees) < 2:
        ap.error(f"trees: {len(a.trees)} given, at least 2 needed")
    trees = {chr(ord("A") + k): t for k, t in enumerate(a.trees)}
    for nx in (int(s) for s in a.sizes.split(",")):
        ns = a.steps if nx <= 400 else max(a.steps // 20, 10)
        best = {key: [] for key in trees}
        steps, mass = {}, {}
        for r in range(a.rounds):
            for key in trees:
                rec = one(trees[key], nx, ns, a.solves)
                best[key].append(min(rec["cpu"]))
                steps[key], mass[key] = rec["steps"], rec["h_m"]
                print(f"nx = {nx:6d} round {r + 1} {key}: {rec['steps']} steps, CPU "
                      + " ".join(f"{c:.4f}" for c in rec["cpu"])
                      + f" s (fastest {min(rec['cpu']):.4f}), load {rec['load']:.2f}",
                      flush=True)
        if len(set(steps.values())) > 1 or len(set(mass.values())) > 1:
            print(f"nx = {nx}: the trees differ (steps {steps}, sum of h_m {mass})")
        fa, ma = min(best["A"]), statistics.median(best["A"])
        for key in trees:
            fb, mb = min(best[key]), statistics.median(best[key])
            print(f"nx = {nx:6d}, {steps[key]} steps: {key} fastest {fb:.4f} median "
                  f"{mb:.4f} s; {key} / A {fb / fa:.3f} (fastest), {mb / ma:.3f} (median)"
                  f"  [{trees[key]}]", flush=True)


if __name__ == "__main__":
    main()
