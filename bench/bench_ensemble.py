"""Throughput of a 1D ensemble: the embedded LocalCluster against the same members one after
another in one process (docs/ensembles.md, "Throughput"; docs/performance.md).

    PYTHONPATH=src python bench/bench_ensemble.py [--members 64] [--nx 100] [--workers 2]
        [--order cluster,serial,cluster,serial] [--start-method auto|spawn] [--json FILE]
    PYTHONPATH=src python bench/bench_ensemble.py --idle 20     # an idle cluster's CPU

Every run uses examples/ensemble_collapse_loose.toml with ``ensemble.members`` and
``domain.nx`` overridden, into a fresh folder, in a fresh process (as ``dilaflow
ensemble`` would: a process that ran members serially has started numba's thread pool,
after which the cluster's workers are spawned, not forked); the kernels are compiled (or
loaded) in that process first, and the timed part is ``run_ensemble``. ``--order`` lists
the runs: ``serial``, ``cluster`` (the embedded cluster as the runner starts it) and
``cluster_default`` (the same with dask's default settings instead of the runner's
``CLUSTER_CONFIG``, for comparison); the default alternates cluster and serial runs twice.
``--start-method spawn`` makes the cluster spawn its workers instead of forking them.

Every figure printed is a ratio of timings made by this one invocation. The machine may be
shared: each run prints the load averages before and after it and the CPU the machine's
other processes took meanwhile (cores, on average: the machine's busy time from
``psutil.cpu_times`` less the benchmark's own processes), and the invocation prints the
load averages at its start and end. Per run:

- the overhead per member, (workers x wall - sum of the members' solve times) / members,
  as a fraction of the mean solve time of the same run, and where it goes, from the
  ``phases``, ``start``, ``end`` and ``received`` of each member in the manifest: the time
  before a worker's first member (cluster start, the worker's imports and kernel loads),
  the gaps between a worker's members (scheduling, the next task's arrival), the time
  after a worker's last member (waiting for the other workers, closing the cluster), and
  inside the task around the solve (case building, reduction, NetCDF write); how long after
  a task's end the client had recorded its result;
- the CPU seconds of each thread of the client process (the client, the scheduler and the
  nannies of the embedded cluster share its event loop thread, ``IO loop``; the manifest
  is written by its main thread) and of the workers (the task thread, which runs the
  members, and the rest: the worker's event loop with its heartbeats, monitors and
  profiler), sampled every 0.5 s by a thread of each process (forked workers only);
- then, for each neighbouring pair of a cluster and a serial run: the speed-up, serial
  wall / cluster wall, both runs' overheads, the slowdown of a solve when ``workers``
  members run at once (mean solve time in the workers / serially, members after the first
  of each process) and the speed-up it allows at zero overhead, workers / slowdown; and
  the same from the fastest run of each kind.
"""
import argparse
import contextlib
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from dilaflow.ensemble import cluster as ensemble_cluster
from dilaflow.ensemble.runner import run_ensemble, warm_kernels
from dilaflow.ensemble.spec import load_ensemble

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ensemble_collapse_loose.toml"
PHASES = ("case", "reduce", "write")
KINDS = ("serial", "cluster", "cluster_default")


# ------------------------------------------------------------------ CPU accounting
class ThreadCpu:
    """CPU seconds (user + system) of every thread of this process, sampled every
    ``every`` s by a daemon thread (the last sample of a thread that has ended is kept);
    in a worker forked from the bench (``_start_in_child``) each sample is also written to
    ``DIR/PID.json``, which the bench reads after the run. Names are the Python threads'
    (``native``: a thread that Python did not start)."""

    def __init__(self, every: float = 0.5, dump: Path | None = None,
                 children: bool = False):
        self.every, self.dump, self.seen, self.kids = every, dump, {}, {}
        self.children = children
        self.base = {}
        self.sample()
        self.base = {tid: cpu for tid, (_, cpu) in self.seen.items()}
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._loop, name="bench-cpu-sampler",
                                       daemon=True)
        self.thread.start()

    def sample(self) -> dict:
        import psutil
        names = {t.native_id: t.name for t in threading.enumerate()}
        me = psutil.Process()
        for t in me.threads():
            name = names.get(t.id, self.seen.get(t.id, ("native",))[0])
            self.seen[t.id] = (name, t.user_time + t.system_time)
        if self.children:                # process totals of the workers (also spawned ones)
            for kid in me.children(recursive=True):
                with contextlib.suppress(psutil.Error):
                    c = kid.cpu_times()
                    self.kids[str(kid.pid)] = c.user + c.system
        out = {}
        for tid, (name, cpu) in self.seen.items():
            key = thread_kind(name)
            out[key] = out.get(key, 0.0) + cpu - self.base.get(tid, 0.0)
        if self.dump is not None:
            tmp = self.dump.with_suffix(".tmp")
            tmp.write_text(json.dumps(out))
            os.replace(tmp, self.dump)
        return out

    def _loop(self) -> None:
        while not self.stop.wait(self.every):
            try:
                self.sample()
            except Exception:            # noqa: BLE001  (the process is going away)
                return

    def close(self) -> dict:
        self.stop.set()
        self.thread.join()
        return self.sample()


def thread_kind(name: str) -> str:
    """Threads of one kind under one name (pool threads carry a running number)."""
    import re
    kind = re.sub(r"^\d+-", "", re.sub(r"\(.*\)", "", name))
    return re.sub(r"(?:[-_ ]\d+)+$", "", kind).strip() or name


_CHILD_CPU = {"dir": None}


def _start_in_child() -> None:
    if _CHILD_CPU["dir"] is not None:
        ThreadCpu(dump=Path(_CHILD_CPU["dir"]) / f"{os.getpid()}.json")


def timed(ens, out, **kw) -> dict:
    load0 = os.getloadavg()
    cpu_dir = Path(tempfile.mkdtemp(prefix="bench_ensemble_cpu_"))
    _CHILD_CPU["dir"] = str(cpu_dir)
    os.register_at_fork(after_in_child=_start_in_child)
    sampler = ThreadCpu(children=True)
    m0 = machine_busy()
    c0 = time.process_time()
    t0 = time.time()
    man = run_ensemble(ens, out, progress=False, log=lambda *a: None, **kw)
    t1 = time.time()
    cpu = time.process_time() - c0
    threads = sampler.close()
    busy = machine_busy() - m0
    _CHILD_CPU["dir"] = None
    workers = {}
    for f in cpu_dir.glob("*.json"):
        workers[f.stem] = json.loads(f.read_text())
    shutil.rmtree(cpu_dir, ignore_errors=True)
    assert all(e["status"] == "done" for e in man["members"]), "a member failed"
    return {"manifest": man, "t0": t0, "t1": t1, "wall": t1 - t0, "cpu": cpu,
            "load": (load0, os.getloadavg()), "client_threads": threads,
            "worker_threads": workers, "worker_cpu": sampler.kids, "machine_busy": busy}


def machine_busy() -> float:
    """CPU seconds the whole machine has been busy (every process, nice included)."""
    import psutil
    c = psutil.cpu_times()
    return sum(c) - c.idle - getattr(c, "iowait", 0.0)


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
    latency = statistics.median(e["received"] - e["end"] for e in members)
    return {"n": n, "slots": slots, "wall": run["wall"], "solve": solve,
            "overhead": slots * run["wall"] - solve, "before_first": before + idle,
            "gaps": gaps, "after_last": after, "inside": inside,
            "first_solve_extra": sum(first) - len(first) * statistics.mean(later or first),
            "mean_solve_later": statistics.mean(later or first), "load": run["load"],
            "cpu": run["cpu"], "latency": latency, "client_threads": run.get("client_threads", {}),
            "worker_threads": run.get("worker_threads", {}),
            "worker_cpu": run.get("worker_cpu", {}),
            "others": others_cpu(run) / run["wall"]}


def others_cpu(run: dict) -> float:
    """CPU seconds of the processes that are not the benchmark's during the run."""
    own = sum(run["client_threads"].values()) + sum(run["worker_cpu"].values())
    return max(0.0, run["machine_busy"] - own)


def report_cpu(b: dict) -> None:
    """CPU seconds of each process and thread kind during the run, as a percentage of the
    run's wall time (of one core) and per member."""
    n, wall = b["n"], b["wall"]

    def line(label, sec):
        print(f"    {label:64s} {sec:7.2f} s  {100 * sec / wall:5.1f} % of a core  "
              f"{1000 * sec / n:6.1f} ms/member")

    ct = {k: v for k, v in b["client_threads"].items() if k != "bench-cpu-sampler"}
    if not ct:
        return
    print("  CPU during the run (user + system; bench's own sampler left out):")
    line("client process (client, scheduler, nannies, manifest)", sum(ct.values()))
    for k, v in sorted(ct.items(), key=lambda kv: -kv[1]):
        if v >= 0.005:
            line(f"  thread {k}", v)
    if b["worker_threads"]:
        kinds = {}
        for d in b["worker_threads"].values():
            for k, v in d.items():
                if k != "bench-cpu-sampler":
                    kinds[k] = kinds.get(k, 0.0) + v
        line(f"worker processes ({len(b['worker_threads'])}), every thread",
             sum(kinds.values()))
        for k, v in sorted(kinds.items(), key=lambda kv: -kv[1]):
            if v >= 0.005:
                line(f"  thread {k}", v)
    elif b["worker_cpu"]:
        line(f"worker processes ({len(b['worker_cpu'])}, spawned: no thread split)",
             sum(b["worker_cpu"].values()))


def fmt_load(load) -> str:
    return "/".join(f"{x:.2f}" for x in load)


def report(name: str, b: dict) -> None:
    n, s = b["n"], b["solve"] / b["n"]
    load = f"load average (1/5/15 min) {fmt_load(b['load'][0])} -> {fmt_load(b['load'][1])}"
    print(f"{name}: wall {b['wall']:.2f} s, {b['slots']} slot(s), mean solve {s:.3f} s, "
          f"{load}, other processes busy {b['others']:.2f} cores on average")
    print(f"  overhead per member {b['overhead'] / n:.3f} s = "
          f"{100 * b['overhead'] / b['solve']:.1f} % of a solve, of which per member:")
    parts = {"before a worker's first member (start, imports, kernel loads)":
             b["before_first"],
             "between a worker's members (scheduling, results, manifest)": b["gaps"],
             "after a worker's last member (waiting, closing)": b["after_last"],
             **{f"in the task: {k}": v for k, v in b["inside"].items()}}
    for label, v in parts.items():
        print(f"    {label:64s} {v / n:7.4f} s  {100 * v / b['solve']:5.1f} %")
    print(f"  a member's result recorded by the client (manifest entry) "
          f"{1000 * b['latency']:.1f} ms after its task ended (median; overlaps the next "
          f"member)")
    if b["slots"] > 1:
        print(f"  CPU of the client process (client, scheduler, manifest) during the run: "
              f"{b['cpu']:.2f} s = {100 * b['cpu'] / b['wall']:.1f} % of one core")
    print(f"  first solve of each process beyond a later one (kernel loads; inside the "
          f"solve times): {b['first_solve_extra']:.2f} s in all")
    report_cpu(b)


def idle_cpu(seconds: float, workers: int) -> None:
    """--idle SECONDS: the CPU the embedded cluster takes with no task, with the runner's
    settings and with dask's defaults (each a fresh cluster of forked workers, in this
    process), in % of one core: the client process's threads and each worker."""
    import psutil
    saved = dict(ensemble_cluster.CLUSTER_CONFIG)
    for label, config in (("CLUSTER_CONFIG", saved), ("dask's defaults", {})):
        ensemble_cluster.CLUSTER_CONFIG.clear()
        ensemble_cluster.CLUSTER_CONFIG.update(config)
        cl, client = ensemble_cluster.embedded_cluster(workers, "fork")
        try:
            time.sleep(3.0)                  # started and settled
            me = psutil.Process()
            kids = me.children(recursive=True)

            def snap():
                return ({t.id: t.user_time + t.system_time for t in me.threads()},
                        {p.pid: sum(p.cpu_times()[:2]) for p in kids})
            (t0, k0), w0 = snap(), time.time()
            time.sleep(seconds)
            (t1, k1), wall = snap(), time.time() - w0
            names = {t.native_id: t.name for t in threading.enumerate()}
            own = {}
            for tid, cpu in t1.items():
                kind = thread_kind(names.get(tid, "native"))
                own[kind] = own.get(kind, 0.0) + 100 * (cpu - t0.get(tid, 0.0)) / wall
            per_worker = [100 * (k1[p] - k0.get(p, 0.0)) / wall for p in k1]
        finally:
            client.close()
            cl.close()
        threads = ", ".join(f"{k} {v:.2f} %" for k, v in sorted(own.items()) if v >= 0.01)
        print(f"idle cluster, {label}: client process {sum(own.values()):.2f} % of a core "
              f"({threads}); workers " + ", ".join(f"{v:.2f} %" for v in per_worker)
              + f"; all: {(sum(own.values()) + sum(per_worker)) / os.cpu_count():.2f} % "
              f"of the {os.cpu_count()} cores")
    ensemble_cluster.CLUSTER_CONFIG.clear()
    ensemble_cluster.CLUSTER_CONFIG.update(saved)


def one_run(args) -> None:
    """--run KIND: one timed run in this (fresh) process, its record written to --json."""
    ens = load_ensemble(EXAMPLE, [f"ensemble.members={args.members}",
                                  f'ensemble.set=["domain.nx={args.nx}"]'])
    warm_kernels(ens, ens.members[0])
    if args.start_method == "spawn":
        ensemble_cluster.worker_start_method = lambda: "spawn"
    if args.run == "cluster_default":    # dask's own settings, for comparison
        ensemble_cluster.CLUSTER_CONFIG.clear()
    kw = {"serial": True} if args.run == "serial" else {"n_workers": args.workers}
    run = timed(ens, Path(args.out), **kw)
    Path(args.json).write_text(json.dumps(run))


def member_cpu_ratio(bc: dict, bs: dict) -> float:
    """CPU seconds a member takes in a worker's task thread / in the serial process (the
    whole member, case to write, both): what running ``workers`` members at once costs
    each in CPU (shared caches and memory), whatever share of the cores the machine's other
    processes took (NaN without the thread samples)."""
    task = sum(v for d in bc["worker_threads"].values() for k, v in d.items()
               if k == "Dask-Default-Threads")
    serial = bs["client_threads"].get("MainThread", 0.0)
    if not task or not serial:
        return float("nan")
    return (task / bc["n"]) / (serial / bs["n"])


def summary(runs: dict, out: dict, workers: int) -> None:
    """The ratios: per pair of neighbouring runs (a cluster run and a serial run, in the
    order run), then the fastest of each kind; the solve slowdown with ``workers`` members
    at once (mean solve time in the cluster / serially, first members left out)."""
    keys = list(runs)
    kinds = [runs[k][0] for k in keys]
    i = 0
    while i + 1 < len(keys):
        pair = (kinds[i], kinds[i + 1])
        if "serial" not in pair or pair == ("serial", "serial"):
            i += 1
            continue
        c, s = (keys[i], keys[i + 1]) if pair[1] == "serial" else (keys[i + 1], keys[i])
        bc, bs = out[c]["breakdown"], out[s]["breakdown"]
        slow = bc["mean_solve_later"] / bs["mean_solve_later"]
        print(f"pair {keys[i]} + {keys[i + 1]}: speed-up serial / cluster "
              f"{bs['wall'] / bc['wall']:.3f}; overhead per member "
              f"{100 * bc['overhead'] / bc['solve']:.1f} % (cluster), "
              f"{100 * bs['overhead'] / bs['solve']:.1f} % (serial) of a solve; "
              f"solve slowdown {slow:.3f} (speed-up at zero overhead {workers / slow:.2f}); "
              f"CPU per member, cluster task / serial {member_cpu_ratio(bc, bs):.3f}; "
              f"other processes {bc['others']:.2f} / {bs['others']:.2f} cores")
        i += 2
    serial = [out[k]["breakdown"] for k in keys if runs[k][0] == "serial"]
    for kind in KINDS[1:]:
        cluster = [out[k]["breakdown"] for k in keys if runs[k][0] == kind]
        if serial and cluster:
            ws = min(b["wall"] for b in serial)
            wc = min(b["wall"] for b in cluster)
            slow = (min(b["mean_solve_later"] for b in cluster)
                    / min(b["mean_solve_later"] for b in serial))
            print(f"fastest of each, serial and {kind}: speed-up {ws / wc:.3f}; solve time, "
                  f"{workers} members at once / one alone {slow:.3f} (speed-up at zero "
                  f"overhead {workers / slow:.2f})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--members", type=int, default=64)
    ap.add_argument("--nx", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--order", default="cluster,serial,cluster,serial",
                    help="which runs, in which order (serial, cluster), each in a fresh process")
    ap.add_argument("--json", help="also write the breakdowns and manifests to this file")
    ap.add_argument("--start-method", choices=("auto", "spawn"), default="auto",
                    help="how the cluster starts its workers: the runner's choice (fork "
                         "where safe) or always spawn, for comparison")
    ap.add_argument("--run", choices=KINDS, help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    ap.add_argument("--idle", type=float, metavar="SECONDS", help="measure the CPU of an "
                    "idle embedded cluster over SECONDS (its settings, then dask's), only")
    args = ap.parse_args()
    if args.idle:
        return idle_cpu(args.idle, args.workers)
    if args.run:
        return one_run(args)
    order = args.order.split(",")
    if set(order) - set(KINDS):
        ap.error(f"--order {args.order}: a comma-separated list of {', '.join(KINDS)}")
    tmp = Path(tempfile.mkdtemp(prefix="bench_ensemble_"))
    runs = {}
    load0 = os.getloadavg()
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
        settings = "dask's default settings" if kind == "cluster_default" else "its settings"
        report(f"{key}: serial (one process)" if kind == "serial"
               else f"{key}: LocalCluster ({args.workers} workers, {method}, {settings})", b)
    summary(runs, out, args.workers)
    print(f"load average (1/5/15 min) at the start {fmt_load(load0)}, at the end "
          f"{fmt_load(os.getloadavg())}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
