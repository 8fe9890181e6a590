"""Where the cold compile of the numba kernels goes: one run of a case file from an empty
numba cache (a fresh NUMBA_CACHE_DIR), each dispatcher compile timed with numba's event
API ("numba:compile", one event per kernel and type signature) in CPU time of the process
(compiling is single-threaded; CPU time moves far less than wall time on a loaded host).
Nested compiles of callees are subtracted, so "self" is the time of that kernel's own
typing, lowering, LLVM optimisation of its module with its callees linked in (every
kernel's module holds a copy of its whole call tree, optimised again) and machine code.

    .venv/bin/python bench/compile_profile.py examples/collapse_loose.toml
    .venv/bin/python bench/compile_profile.py examples/dem_collapse.toml --set numerics.t_end=0.01
    .venv/bin/python bench/compile_profile.py CASE --top 40 --json out.json --cache-dir DIR

Prints the load average, the wall time of the run, the total compile time, the number of
compiles, and the kernels by self time (with the number of signatures each was compiled
for). The run's output file goes to a temporary folder.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time


def child(case, sets, top, json_out):
    from numba.core import event

    stack, rows = [], []

    class Listener(event.Listener):
        def on_start(self, ev):
            stack.append([time.process_time(), 0.0, time.perf_counter()])

        def on_end(self, ev):
            t0, nested, w0 = stack.pop()
            dt = time.process_time() - t0
            if stack:
                stack[-1][1] += dt
            d = ev.data["dispatcher"]
            name = f"{d.py_func.__module__}.{d.py_func.__qualname__}"
            rows.append(dict(kernel=name, sig=str(ev.data["args"]), total=dt,
                             self=dt - nested, wall=time.perf_counter() - w0,
                             top=not stack))

    event.register("numba:compile", Listener())
    import dilaflow
    t0, c0 = time.perf_counter(), time.process_time()
    c = dilaflow.load_case(case, sets)
    with tempfile.TemporaryDirectory() as out:
        ds = dilaflow.run(c)
        dilaflow.write(ds, os.path.join(out, "run.nc"))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    compile_total = sum(r["total"] for r in rows if r["top"])
    compile_wall = sum(r["wall"] for r in rows if r["top"])
    per = {}
    for r in rows:
        k = per.setdefault(r["kernel"], dict(self=0.0, n=0, sigs=[]))
        k["self"] += r["self"]
        k["n"] += 1
        k["sigs"].append(r["sig"])
    print(f"case {case} {' '.join(sets)}")
    print(f"load average at the end {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}")
    print(f"run: wall {wall:.1f} s, CPU {cpu:.1f} s; compile: CPU {compile_total:.1f} s, "
          f"wall {compile_wall:.1f} s; {len(rows)} compiles of {len(per)} kernels")
    print(f"{'self CPU s':>10} {'%':>5} {'sigs':>4}  kernel")
    for name, k in sorted(per.items(), key=lambda kv: -kv[1]["self"])[:top]:
        print(f"{k['self']:10.2f} {100 * k['self'] / max(compile_total, 1e-9):5.1f} "
              f"{k['n']:4d}  {name}")
    multi = [(n, k) for n, k in per.items() if k["n"] > 1]
    if multi:
        print("kernels compiled for several signatures:")
        for name, k in sorted(multi, key=lambda kv: -kv[1]["self"]):
            print(f"  {name} ({k['n']}, {k['self']:.2f} s)")
            for s in k["sigs"]:
                print(f"      {s[:300]}")
    if json_out:
        with open(json_out + ".tmp", "w") as f:
            json.dump(dict(case=case, sets=sets, wall=wall, cpu=cpu, compile=compile_total,
                           compile_wall=compile_wall, compiles=rows), f, indent=1)
        os.replace(json_out + ".tmp", json_out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case")
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--top", type=int, default=30)
    ap.add_argument("--json", default=None)
    ap.add_argument("--cache-dir", default=None,
                    help="an empty or new folder for the numba cache, kept after the run")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.case, a.sets, a.top, a.json)
        return
    if a.cache_dir:
        os.makedirs(a.cache_dir, exist_ok=True)
        if os.listdir(a.cache_dir):
            sys.exit(f"--cache-dir: {a.cache_dir} is not empty; an empty or new folder is "
                     "needed (the profile is of a cold compile)")
    with tempfile.TemporaryDirectory() as tmp:
        cache = a.cache_dir or tmp
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cmd = [sys.executable, __file__, a.case, "--child", "--top", str(a.top)]
        cmd += [x for s in a.sets for x in ("--set", s)]
        cmd += ["--json", os.path.abspath(a.json)] if a.json else []
        sys.exit(subprocess.call(cmd, env=env))


if __name__ == "__main__":
    main()
