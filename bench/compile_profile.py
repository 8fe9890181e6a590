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
    .venv/bin/python bench/compile_profile.py examples/dem_collapse.toml --set numerics.t_end=0.01 --timeline

Prints the load average, the wall time of the run, the total compile time, the number of
compiles, the CPU time of the helper process a first 2D run starts (solvers/warm2d.py;
DILAFLOW_COMPILE_HELPER=0: none), where the time goes (numba's front end by its passes:
typing, the parfor passes, lowering to LLVM IR, the others; LLVM: parse and link, function
passes, module passes, machine code; the cache: split_hooks), the front end's largest
passes, the inlinings of ``inline="always"`` kernels by callee (inline_hooks), the kernels
by self time (with the number of signatures each was compiled for), and the kernels
compiled for several signatures, with their signatures. The run's output file goes to a
temporary folder; --json writes all of it, with the split per kernel. --timeline: for
the run and the helper process of a first 2D run, each top-level compile (its start in
wall time from the run's start, its wall and CPU time) and each wait on a kernel's
compile lock (dilaflow.jit.compile_locks), from a sitecustomize hook (TIMELINE_HOOK) put
on the PYTHONPATH of both processes.
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time


TIMELINE_HOOK = """
import os, time, json, atexit
_log = os.environ.get("DILAFLOW_PROFILE_TIMELINE")
if _log:
    _ev, _st = [], []
    def _install():
        import fcntl
        from numba.core import event
        flock = fcntl.flock
        def timed_flock(f, op):
            if op & fcntl.LOCK_EX:
                t0 = time.time()
                flock(f, op)
                dt = time.time() - t0
                if dt > 0.05:
                    _ev.append(["wait", os.path.basename(f.name), t0, dt, 0.0])
                return None
            return flock(f, op)
        fcntl.flock = timed_flock
        class L(event.Listener):
            def on_start(self, ev):
                _st.append((time.time(), time.process_time()))
            def on_end(self, ev):
                t0, c0 = _st.pop()
                if not _st:
                    d = ev.data["dispatcher"]
                    _ev.append(["compile", d.py_func.__module__ + "." + d.py_func.__qualname__,
                                t0, time.time() - t0, time.process_time() - c0])
        event.register("numba:compile", L())
    _install()
    def _dump():
        with open(_log + "." + str(os.getpid()) + ".json", "w") as f:
            json.dump(dict(pid=os.getpid(), start=_T0, events=_ev), f)
    _T0 = time.time()
    atexit.register(_dump)
    import signal, sys
    signal.signal(signal.SIGTERM, lambda *a: sys.exit(0))
"""


PHASES = ("front end: typing", "front end: parfor passes", "front end: lowering to LLVM IR",
          "front end: other passes", "LLVM: IR parse and link", "LLVM: function passes",
          "LLVM: module passes", "LLVM: machine code", "cache: look-up and write",
          "dispatch and other")


def _pass_phase(name):
    """The phase of a numba compiler pass by its name (numba.core.typed_passes,
    numba.core.untyped_passes, numba.parfors)."""
    name = name.lower()
    if "parfor" in name and "lowering" not in name:
        return "front end: parfor passes"
    if "type_inference" in name or "typing" in name:
        return "front end: typing"
    if "lowering" in name:
        return "front end: lowering to LLVM IR"
    return "front end: other passes"


def split_hooks(frames, phases, passes, owners, by_kernel):
    """Time numba's front end (its passes, from the "numba:run_pass" events), LLVM (the
    methods of numba.core.codegen that parse and link, run the function and module
    passes, and make machine code) and the cache (numba.core.caching.Cache), each in CPU
    time of the process less what runs nested in it, into phases[name] (and each
    compiler pass into passes[name]); by_kernel[kernel][phase] the same per kernel, the
    kernel being owners[-1], the one whose compile is running (None outside)."""

    def add(phase, dt):
        phases[phase] += dt
        k = by_kernel.setdefault(owners[-1] if owners else None, {})
        k[phase] = k.get(phase, 0.0) + dt
    from numba.core import caching, codegen, event

    def timed(phase, fn):
        def wrapper(*args, **kwargs):
            frames.append([time.process_time(), 0.0])
            try:
                return fn(*args, **kwargs)
            finally:
                t0, nested = frames.pop()
                dt = time.process_time() - t0
                if frames:
                    frames[-1][1] += dt
                add(phase, dt - nested)
        return wrapper

    lib = codegen.CPUCodeLibrary
    lib.add_ir_module = timed("LLVM: IR parse and link", lib.add_ir_module)
    lib.finalize = timed("LLVM: IR parse and link", lib.finalize)
    lib._optimize_functions = timed("LLVM: function passes", lib._optimize_functions)
    lib._optimize_final_module = timed("LLVM: module passes", lib._optimize_final_module)
    jlib = codegen.JITCodeLibrary
    jlib._finalize_specific = timed("LLVM: machine code", jlib._finalize_specific)
    caching.Cache.save_overload = timed("cache: look-up and write",
                                        caching.Cache.save_overload)
    caching.Cache.load_overload = timed("cache: look-up and write",
                                        caching.Cache.load_overload)

    class Passes(event.Listener):
        def on_start(self, ev):
            frames.append([time.process_time(), 0.0])

        def on_end(self, ev):
            t0, nested = frames.pop()
            dt = time.process_time() - t0
            if frames:
                frames[-1][1] += dt
            name = ev.data["name"].split(" [")[0]
            add(_pass_phase(name), dt - nested)
            passes[name] = passes.get(name, 0.0) + dt - nested

    event.register("numba:run_pass", Passes())


def inline_hooks(inlined):
    """Time each inlining of an ``inline="always"`` kernel (numba's
    InlineWorker.inline_function: the callee's front end from its bytecode, run again at
    every call site, and the copy of its IR into the caller) by the callee's name:
    inlined[name] = [sites, CPU s less the inlinings nested in it]."""
    from numba.core import inline_closurecall as icc
    stack = []
    inline_function = icc.InlineWorker.inline_function

    def wrapper(self, caller_ir, block, i, function, *args, **kwargs):
        stack.append([time.process_time(), 0.0])
        try:
            return inline_function(self, caller_ir, block, i, function, *args, **kwargs)
        finally:
            t0, nested = stack.pop()
            dt = time.process_time() - t0
            if stack:
                stack[-1][1] += dt
            k = inlined.setdefault(f"{function.__module__}.{function.__qualname__}", [0, 0.0])
            k[0] += 1
            k[1] += dt - nested

    icc.InlineWorker.inline_function = wrapper


def child(case, sets, top, json_out):
    from numba.core import event

    stack, rows = [], []
    frames, phases = [], dict.fromkeys(PHASES, 0.0)
    passes, owners, by_kernel, inlined = {}, [], {}, {}
    split_hooks(frames, phases, passes, owners, by_kernel)
    inline_hooks(inlined)

    class Listener(event.Listener):
        def on_start(self, ev):
            stack.append([time.process_time(), 0.0, time.perf_counter()])
            d = ev.data["dispatcher"]
            owners.append(f"{d.py_func.__module__}.{d.py_func.__qualname__}")
            frames.append([time.process_time(), 0.0])

        def on_end(self, ev):
            t0, nested, w0 = stack.pop()
            owners.pop()
            dt = time.process_time() - t0
            if stack:
                stack[-1][1] += dt
            f0, fnested = frames.pop()
            if frames:
                frames[-1][1] += time.process_time() - f0
            phases["dispatch and other"] += time.process_time() - f0 - fnested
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
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    helper_cpu = kids.ru_utime + kids.ru_stime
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
    print(f"CPU of the helper process (solvers/warm2d.py, first 2D runs): {helper_cpu:.1f} s")
    split = sum(phases.values())
    print(f"where it goes (CPU s, the cache's look-ups and writes included: {split:.1f} s)")
    for name in PHASES:
        print(f"  {phases[name]:8.2f} {100 * phases[name] / max(split, 1e-9):5.1f} %  {name}")
    print("the front end's largest passes (CPU s):")
    for name, t in sorted(passes.items(), key=lambda kv: -kv[1])[:8]:
        print(f"  {t:8.2f}  {name}")
    print(f"inlinings of inline=\"always\" kernels: {sum(v[0] for v in inlined.values())} "
          f"sites, {sum(v[1] for v in inlined.values()):.1f} CPU s; the largest "
          "(sites, CPU s less nested inlinings):")
    for name, (n, t) in sorted(inlined.items(), key=lambda kv: -kv[1][1])[:top // 2]:
        print(f"  {n:5d} {t:8.2f}  {name}")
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
                           compile_wall=compile_wall, helper_cpu=helper_cpu, phases=phases,
                           passes=passes, by_kernel=by_kernel, inlined=inlined,
                           compiles=rows), f, indent=1)
        os.replace(json_out + ".tmp", json_out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case")
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--top", type=int, default=30)
    ap.add_argument("--json", default=None)
    ap.add_argument("--cache-dir", default=None,
                    help="an empty or new folder for the numba cache, kept after the run")
    ap.add_argument("--timeline", action="store_true",
                    help="print when the run and its helper compile each kernel and wait "
                         "on a compile lock")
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
        cache = a.cache_dir or os.path.join(tmp, "cache")
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        if a.timeline:
            hook = os.path.join(tmp, "hook")
            os.makedirs(hook)
            with open(os.path.join(hook, "sitecustomize.py"), "w") as f:
                f.write(TIMELINE_HOOK)
            env["PYTHONPATH"] = os.pathsep.join([hook] + [p for p in [env.get("PYTHONPATH")]
                                                         if p])
            env["DILAFLOW_PROFILE_TIMELINE"] = os.path.join(tmp, "timeline")
        cmd = [sys.executable, __file__, a.case, "--child", "--top", str(a.top)]
        cmd += [x for s in a.sets for x in ("--set", s)]
        cmd += ["--json", os.path.abspath(a.json)] if a.json else []
        proc = subprocess.Popen(cmd, env=env)
        rc = proc.wait()
        if a.timeline:
            print_timeline(tmp, proc.pid)
        sys.exit(rc)


def print_timeline(tmp, run_pid):
    """The compiles (wall start from the run's start, wall s, CPU s) and the waits on the
    kernels' compile locks of the run and of its helper process, one line each."""
    logs = []
    for name in os.listdir(tmp):
        if name.startswith("timeline."):
            with open(os.path.join(tmp, name)) as f:
                logs.append(json.load(f))
    logs.sort(key=lambda d: d["pid"] != run_pid)
    if not logs:
        return
    t0 = logs[0]["start"]
    for d in logs:
        who = "run" if d["pid"] == run_pid else "helper"
        ev = d["events"]
        comp = [e for e in ev if e[0] == "compile"]
        waits = [e for e in ev if e[0] == "wait"]
        end = max((e[2] + e[3] for e in ev), default=d["start"])
        print(f"timeline of the {who}: start {d['start'] - t0:.1f} s, last compile ends "
              f"{end - t0:.1f} s; {len(comp)} top-level compiles, CPU "
              f"{sum(e[4] for e in comp):.1f} s; waits on locks {sum(e[3] for e in waits):.1f}"
              f" s ({len(waits)})")
        for kind, name, ts, dt, cpu in sorted(ev, key=lambda e: e[2]):
            if dt >= 0.3:
                print(f"  {who:6s} {ts - t0:7.1f} {dt:6.1f} {cpu:6.1f}  {kind:7s} {name}")


if __name__ == "__main__":
    main()
