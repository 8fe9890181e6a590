"""Throughput of a 1D ensemble: the embedded LocalCluster against the same members one after
another in one process (docs/ensembles.md, "Throughput").

    PYTHONPATH=src python bench/bench_ensemble.py [--members 64] [--nx 100] [--workers 2]

Both runs use examples/ensemble_collapse_loose.toml with ``ensemble.members`` and
``domain.nx`` overridden, into fresh folders; the kernels are compiled (or loaded) in this
process first. Printed: the wall time of each, the speed-up, and the overhead per member:
(workers x wall - sum of the members' solve times) / members, for the cluster, and
(wall - sum of solve times) / members for the serial run (case building, reduction,
NetCDF writing, manifest; in the cluster also the cluster's start, task scheduling,
transfers and each worker's first load of the kernels), as a fraction of the mean solve
time; and the part of it spent inside the task around the solve.
"""
import argparse
import shutil
import tempfile
import time
from pathlib import Path

from dilaflow.ensemble.runner import run_ensemble, warm_kernels
from dilaflow.ensemble.spec import load_ensemble

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ensemble_collapse_loose.toml"


def timed(ens, out, **kw):
    t0 = time.perf_counter()
    man = run_ensemble(ens, out, progress=False, log=lambda *a: None, **kw)
    wall = time.perf_counter() - t0
    assert all(e["status"] == "done" for e in man["members"]), "a member failed"
    solve = sum(e["solve_s"] for e in man["members"])
    task = sum(e["wall_s"] - e["solve_s"] for e in man["members"])
    return wall, solve, task


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--members", type=int, default=64)
    ap.add_argument("--nx", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    ens = load_ensemble(EXAMPLE, [f"ensemble.members={args.members}",
                                  f'ensemble.set=["domain.nx={args.nx}"]'])
    warm_kernels(ens, ens.members[0])
    tmp = Path(tempfile.mkdtemp(prefix="bench_ensemble_"))
    try:
        w_s, s_s, k_s = timed(ens, tmp / "serial", serial=True)
        w_c, s_c, k_c = timed(ens, tmp / "cluster", n_workers=args.workers)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    n = args.members
    print(f"{n} members, nx = {args.nx}, mean solve time {s_s / n:.3f} s (serial), "
          f"{s_c / n:.3f} s (in the workers)")
    print(f"serial (one process):        {w_s:8.2f} s   overhead per member "
          f"{(w_s - s_s) / n:.3f} s = {100 * (w_s - s_s) / s_s:.1f} % of a solve")
    print(f"LocalCluster ({args.workers} workers):     {w_c:8.2f} s   overhead per member "
          f"{(args.workers * w_c - s_c) / n:.3f} s = "
          f"{100 * (args.workers * w_c - s_c) / s_c:.1f} % of a solve")
    print(f"in the task, around the solve (case, reduction, NetCDF): {k_s / n:.3f} s serial, "
          f"{k_c / n:.3f} s in the workers, per member")
    print(f"speed-up serial / cluster: {w_s / w_c:.2f}")


if __name__ == "__main__":
    main()
