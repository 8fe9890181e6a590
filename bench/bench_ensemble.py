"""Throughput of a 1D ensemble: the embedded LocalCluster against the same members one after
another in one process (docs/ensembles.md, "Throughput"; docs/performance.md).

    PYTHONPATH=src python bench/bench_ensemble.py [--members 64] [--nx 100] [--workers 2]
                                                  [--order serial,cluster] [--json FILE]

Every run uses examples/ensemble_collapse_loose.toml with ``ensemble.members`` and
``domain.nx`` overridden, into a fresh folder, in a fresh process (as ``dilaflow
ensemble`` would: a process that ran members serially has started numba's thread pool,
after which the cluster's workers are spawned, not forked); the kernels are compiled (or
loaded) in that process first, and the timed part is ``run_ensemble``. ``--order`` runs
several, e.g. ``serial,cluster,serial,cluster`` (the fastest of each kind is compared).
``--start-method spawn`` makes the cluster spawn its workers instead of forking them.
Every figure printed is a ratio of timings made by this one invocation; the load may
still change from one run to the next (the load average before and after each run is
printed beside it; alternating the runs with ``--order`` shows how much):

- the speed-up: serial wall time / cluster wall time;
- the overhead per member, (workers x wall - sum of the members' solve times) / members,
  as a fraction of the mean solve time of the same run, and where it goes, from the
  ``phases``, ``start`` and ``end`` of each member in the manifest: the time before a
  worker's first member (cluster start, the worker's imports and kernel loads), the gaps
  between a worker's members (scheduling, transfer of results, the client's manifest),
  the time after a worker's last member (waiting for the other workers, closing the
  cluster), and inside the task around the solve (case building, reduction, NetCDF write);
- the slowdown of a solve when ``workers`` members run at once: mean solve time in the
  workers / mean solve time serially (members after the first of each process), and the
  speed-up it allows at zero overhead, workers / slowdown.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dilaflow.ensemble import cluster as ensemble_cluster
from dilaflow.ensemble.runner import run_ensemble, warm_kernels
from dilaflow.ensemble.spec import load_ensemble

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ensemble_collapse_loose.toml"
PHASES = ("case", "reduce", "write")


def timed(ens, out, **kw) -> dict:
    load0 = os.getloadavg()[0]
    c0 = time.process_time()
    t0 = time.time()
    man = run_ensemble(ens, out, progress=False, log=lambda *a: None, **kw)
    t1 = time.time()
    cpu = time.process_time() - c0
    assert all(e["status"] == "done" for e in man["members"]), "a member failed"
    return {"manifest": man, "t0": t0, "t1": t1, "wall": t1 - t0, "cpu": cpu,
            "load": (load0, os.getloadavg()[0])}


def breakdown(run: dict, workers: int) -> dict:
    """Where ``workers`` x wall went, in seconds summed over the worker slots."""
    members = run["manifest"]["members"]
    n = len(members)
    by_pid = {}
    for e in members:
        by_pid.setdefault(e["pid"], []).append(e)
    slots = max(workers, len(by_pid))
    before = gaps = after = 0.0
    for es in by_pid.values():
        es.sort(key=lambda e: e["start"])
        before += es[0]["start"] - run["t0"]
        after += run["t1"] - es[-1]["end"]
        gaps += sum(b["start"] - a["end"] for a, b in zip(es, es[1:]))
    idle = (slots - len(by_pid)) * run["wall"]          # slots that ran no member
    solve = sum(e["solve_s"] for e in members)
    later = [e["solve_s"] for e in members if e["nth"]]
    first = [e["solve_s"] for e in members if not e["nth"]]
    inside = {p: sum(e["phases"].get(p, 0.0) for e in members) for p in PHASES}
    inside["rest"] = sum(e["wall_s"] for e in members) - solve - sum(inside.values())
    return {"n": n, "slots": slots, "wall": run["wall"], "solve": solve,
            "overhead": slots * run["wall"] - solve, "before_first": before + idle,
            "gaps": gaps, "after_last": after, "inside": inside,
            "first_solve_extra": sum(first) - len(first) * statistics.mean(later or first),
            "mean_solve_later": statistics.mean(later or first), "load": run["load"],
            "cpu": run["cpu"]}


def report(name: str, b: dict) -> None:
    n, s = b["n"], b["solve"] / b["n"]
    load = f"load average {b['load'][0]:.1f} -> {b['load'][1]:.1f}"
    print(f"{name}: wall {b['wall']:.2f} s, {b['slots']} slot(s), mean solve {s:.3f} s, "
          f"{load}")
    print(f"  overhead per member {b['overhead'] / n:.3f} s = "
          f"{100 * b['overhead'] / b['solve']:.1f} % of a solve, of which per member:")
    parts = {"before a worker's first member (start, imports, kernel loads)":
             b["before_first"],
             "between a worker's members (scheduling, results, manifest)": b["gaps"],
             "after a worker's last member (waiting, closing)": b["after_last"],
             **{f"in the task: {k}": v for k, v in b["inside"].items()}}
    for label, v in parts.items():
        print(f"    {label:64s} {v / n:7.4f} s  {100 * v / b['solve']:5.1f} %")
    if b["slots"] > 1:
        print(f"  CPU of the client process (client, scheduler, manifest) during the run: "
              f"{b['cpu']:.2f} s = {100 * b['cpu'] / b['wall']:.1f} % of one core")
    print(f"  first solve of each process beyond a later one (kernel loads; inside the "
          f"solve times): {b['first_solve_extra']:.2f} s in all")


def one_run(args) -> None:
    """--run KIND: one timed run in this (fresh) process, its record written to --json."""
    ens = load_ensemble(EXAMPLE, [f"ensemble.members={args.members}",
                                  f'ensemble.set=["domain.nx={args.nx}"]'])
    warm_kernels(ens, ens.members[0])
    if args.start_method == "spawn":
        ensemble_cluster.worker_start_method = lambda: "spawn"
    kw = {"serial": True} if args.run == "serial" else {"n_workers": args.workers}
    run = timed(ens, Path(args.out), **kw)
    Path(args.json).write_text(json.dumps(run))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--members", type=int, default=64)
    ap.add_argument("--nx", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--order", default="serial,cluster",
                    help="which runs, in which order (serial, cluster), each in a fresh process")
    ap.add_argument("--json", help="also write the breakdowns and manifests to this file")
    ap.add_argument("--start-method", choices=("auto", "spawn"), default="auto",
                    help="how the cluster starts its workers: the runner's choice (fork "
                         "where safe) or always spawn, for comparison")
    ap.add_argument("--run", choices=("serial", "cluster"), help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.run:
        return one_run(args)
    order = args.order.split(",")
    if set(order) - {"serial", "cluster"}:
        ap.error(f"--order {args.order}: a comma-separated list of serial, cluster")
    tmp = Path(tempfile.mkdtemp(prefix="bench_ensemble_"))
    runs = {}
    try:
        for i, kind in enumerate(order):
            rec = tmp / f"{kind}{i}.json"
            subprocess.run([sys.executable, __file__, "--run", kind, "--members",
                            str(args.members), "--nx", str(args.nx), "--workers",
                            str(args.workers), "--out", str(tmp / f"{kind}{i}"),
                            "--start-method", args.start_method,
                            "--json", str(rec)], check=True)
            runs[f"{kind}{i}"] = (kind, json.loads(rec.read_text()))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"{args.members} members, nx = {args.nx}, {args.workers} workers, "
          f"{os.cpu_count()} CPUs; runs in the order {args.order}")
    out = {}
    for key, (kind, run) in runs.items():
        b = breakdown(run, 1 if kind == "serial" else args.workers)
        out[key] = {"breakdown": b, "manifest": run["manifest"]}
        method = run["manifest"].get("timing", {}).get("start_method")
        report("serial (one process)" if kind == "serial"
               else f"LocalCluster ({args.workers} workers, {method})", b)
    serial = [out[k]["breakdown"] for k, (kind, _) in runs.items() if kind == "serial"]
    cluster = [out[k]["breakdown"] for k, (kind, _) in runs.items() if kind == "cluster"]
    if serial and cluster:
        ws = min(b["wall"] for b in serial)
        wc = min(b["wall"] for b in cluster)
        slow = (min(b["mean_solve_later"] for b in cluster)
                / min(b["mean_solve_later"] for b in serial))
        print(f"solve time, {args.workers} members at once / one alone: {slow:.3f}; "
              f"speed-up it allows at zero overhead: {args.workers / slow:.2f}")
        print(f"speed-up serial / cluster (fastest of each): {ws / wc:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
