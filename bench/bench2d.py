"""Speed of dilaflow's 2D solver against clawpack on one machine, in one run.

    .venv/bin/python bench/bench2d.py [--sizes 256,512,1024] [--skip-claw] [--skip-ours]
                                      [--only abcdef] [--repeat N]

Prints cell updates per second (cells x time steps / wall time; stages per step noted) of
  (a) our phi = 0 limit (shallow water) - dilaflow.solvers.solver2d, "not available" without it;
  (b) clawpack 2D shallow water, Fortran kernels: sw_aug_2D (GeoClaw's dry-capable solver)
      on the dam break over a partly dry bed, shallow_hlle_2D on the fully wet variant;
      and the ratios (a)/(b);
  (c) the full model (Model II + closure C, second order) and its ratio to (a);
  (d) the speed-up of (a) from 1 to 2 threads (NUMBA_NUM_THREADS; fastest of 3 alternated
      pairs of runs);
  (e) bytes of memory per cell (peak RSS growth of the run / cells);
  (f) compile time of a first run (empty numba cache) and of a cached second run.
--repeat N runs each (a), (b), (c) case N times and reports the fastest (the host's
noise is one-sided: a busy neighbour only slows a run down); the runs of one size are
interleaved (a, b, c, a, b, c, ...), so that each ratio compares runs made side by side.
Every run is a fresh subprocess. clawpack lives in its own environment bench/.venv-claw, built here on first
use (gfortran from apt if missing, then pip). Not part of the tests.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
CLAW_VENV = HERE / ".venv-claw"
CLAW_PY = CLAW_VENV / "bin" / "python"
TIMEOUT = 1800


# ------------------------------------------------------------- environments
def ensure_gfortran() -> None:
    if shutil.which("gfortran"):
        return
    print("installing gfortran (apt-get)", flush=True)
    if subprocess.run(["apt-get", "install", "-y", "gfortran"]).returncode:
        subprocess.run(["apt-get", "update"], check=True)
        subprocess.run(["apt-get", "install", "-y", "gfortran"], check=True)


def claw_ready() -> bool:
    probe = "import clawpack.pyclaw, clawpack.riemann.sw_aug_2D, clawpack.riemann.shallow_hlle_2D"
    return CLAW_PY.exists() and subprocess.run([str(CLAW_PY), "-c", probe],
                                               capture_output=True).returncode == 0


def ensure_claw_env() -> None:
    """bench/.venv-claw with numpy and clawpack built from source (a few minutes once)."""
    if claw_ready():
        return
    ensure_gfortran()
    print(f"building clawpack in {CLAW_VENV} (a few minutes)", flush=True)
    subprocess.run([sys.executable, "-m", "venv", str(CLAW_VENV)], check=True)
    pip = [str(CLAW_PY), "-m", "pip", "install", "--quiet"]
    subprocess.run(pip + ["numpy", "meson-python", "meson", "ninja"], check=True)
    env = {**os.environ, "PATH": f"{CLAW_VENV / 'bin'}:{os.environ['PATH']}"}
    subprocess.run(pip + ["--no-build-isolation", "clawpack"], check=True, env=env)


def ours_available() -> bool:
    try:
        return importlib.util.find_spec("dilaflow.solvers.solver2d") is not None
    except ImportError:
        return False


# ------------------------------------------------------------------- runs
def run_json(cmd, env=None, cwd=HERE) -> dict:
    """Run one benchmark subprocess; its JSON line (or an error record)."""
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT,
                          env={**os.environ, **(env or {})}, cwd=cwd)
    lines = [s for s in proc.stdout.splitlines() if s.startswith("{")]
    if proc.returncode or not lines:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no output"]
        return {"error": f"exit {proc.returncode}: {tail[0]}"}
    result = json.loads(lines[-1])
    result["negative_depth_warnings"] = proc.stdout.count("Negative input")
    return result


def claw(n, solver, variant) -> dict:
    """pyclaw writes pyclaw.log into its working directory: run it in a temporary one."""
    with tempfile.TemporaryDirectory(prefix="bench-claw-") as work:
        return run_json([str(CLAW_PY), str(HERE / "claw_run.py"), str(n), solver, variant],
                        cwd=work)


def ours(n, model, variant, threads=None) -> dict:
    env = {"NUMBA_NUM_THREADS": str(threads)} if threads else None
    return run_json([sys.executable, "ours_run.py", str(n), model, variant], env)


# ---------------------------------------------------------------- printing
def show(label, r) -> str:
    if r is None:
        return f"{label:44s} not available (no dilaflow.solvers.solver2d, or --skip-ours)"
    if "error" in r:
        return f"{label:44s} failed: {r['error']}"
    extra = f", {r['negative_depth_warnings']} negative-depth warnings" \
        if r.get("negative_depth_warnings") else ""
    return (f"{label:44s} {r['cells']:>8d} cells {r['steps']:>6d} steps x {r['stages']} "
            f"stage(s) {r['wall_s']:8.2f} s  {r['updates_per_s'] / 1e6:7.3f} M cell "
            f"updates/s ({r['stage_updates_per_s'] / 1e6:.3f} M per stage){extra}")


def ratio(a, b) -> str:
    if not a or not b or "error" in a or "error" in b:
        return "not available"
    return f"{a['updates_per_s'] / b['updates_per_s']:.3f} (per stage " \
           f"{a['stage_updates_per_s'] / b['stage_updates_per_s']:.3f})"


def load() -> str:
    try:
        return "load average %.2f %.2f %.2f on %d cores" % (*os.getloadavg(), os.cpu_count())
    except OSError:
        return "load unknown"


# --------------------------------------------------------------- sections
THREAD_PAIRS = 3


def _fastest(runs):
    ok = [r for r in runs if "error" not in r]
    return min(ok, key=lambda r: r["wall_s"]) if ok else runs[0]


def interleaved(runs, repeat):
    """runs: {label: callable}; each called `repeat` times, round robin (a, b, c, a, b, c,
    ...: a slow spell of the host then meets every case, not one, so the ratios of one size
    compare runs made side by side); the fastest of each (each run's wall time printed when
    repeat > 1). A label whose callable gives None (not available) maps to None."""
    got = {label: [] for label in runs}
    for _ in range(repeat):
        for label, run in runs.items():
            got[label].append(run())
    out = {}
    for label, rs in got.items():
        if repeat > 1 and all(r is not None for r in rs):
            walls = ", ".join(f"{r['wall_s']:.2f}" if "error" not in r else "failed"
                              for r in rs)
            print(f"    {label}: {repeat} runs, wall {walls} s; the fastest is shown")
        out[label] = None if rs[0] is None else _fastest(rs)
    return out


def section_abc(sizes, skip_claw, have_ours, claw_solvers=("sw_aug_2D", "shallow_hlle_2D"),
                repeat=1, with_ab=True, with_c=False) -> None:
    """(a) and (b) on both variants and (c) of each size; the runs of one size and variant
    interleaved (interleaved: (c) with the dry (a) and (b), whose ratios it is printed
    with)."""
    for n in sizes:
        for variant, solver in (("dry", "sw_aug_2D"), ("wet", "shallow_hlle_2D")):
            runs = {}
            if with_ab:
                runs["a"] = (lambda: ours(n, "swe", variant)) if have_ours else (lambda: None)
                if not skip_claw and solver in claw_solvers:
                    runs["b"] = lambda: claw(n, solver, variant)
            if with_c and variant == "dry":
                runs["c"] = (lambda: ours(n, "full", "dry")) if have_ours else (lambda: None)
            if not runs:
                continue
            names = {"a": f"(a) {variant} {n}^2", "b": f"(b) {solver} {n}^2", "c": f"(c) {n}^2"}
            got = interleaved({names[k]: f for k, f in runs.items()}, repeat)
            a, b, c = (got.get(names[k]) for k in "abc")
            if with_ab:
                print(show(f"(a) ours phi=0 limit, {variant}, {n}^2", a))
                if "b" in runs:
                    print(show(f"(b) clawpack {solver}, {variant}, {n}^2", b))
                print(f"    ratio (a)/(b) {n}^2 {variant}: {ratio(a, b)}    [{load()}]",
                      flush=True)
            if "c" in runs:
                print(show(f"(c) ours Model II + closure C, dry, {n}^2", c))
                print(f"    ratio (c)/(a) {n}^2: {ratio(c, a)}    [{load()}]", flush=True)


def section_def(have_ours, n=256) -> None:
    if not have_ours:
        for label in ("(d) threads 1 -> 2", "(e) bytes per cell", "(f) compile time"):
            print(f"{label:44s} not available (no dilaflow.solvers.solver2d)")
        return
    # alternated pairs, fastest of each: single runs here swing by 1.5x (a busy neighbour
    # slows whichever run it meets), which a lone pair turns into a speed-up of 1.2 or 2.4
    pairs = [(ours(n, "swe", "dry", threads=1), ours(n, "swe", "dry", threads=2))
             for _ in range(THREAD_PAIRS)]
    for k, (p1, p2) in enumerate(pairs):
        if "error" not in p1 and "error" not in p2:
            print(f"(d) pair {k + 1}: 1 thread {p1['wall_s']:.2f} s, 2 threads "
                  f"{p2['wall_s']:.2f} s")
    one, two = (_fastest([p[k] for p in pairs]) for k in (0, 1))
    print(show(f"(d) ours phi=0, {n}^2, 1 thread, fastest", one))
    print(show(f"(d) ours phi=0, {n}^2, 2 threads, fastest", two))
    print(f"    speed-up 1 -> 2 threads (fastest of {THREAD_PAIRS} each): {ratio(two, one)}")
    for r in (one, two):
        if "error" not in r:
            print(f"(e) bytes per cell ({r['threads']} thread(s)): {r['bytes_per_cell']:.0f}")
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
        env = {"NUMBA_CACHE_DIR": cache}
        first = run_json([sys.executable, "ours_run.py", "compile"], env)
        second = run_json([sys.executable, "ours_run.py", "compile"], env)
    for label, r in (("first run (empty cache)", first), ("second run (cached)", second)):
        text = r.get("error") or f"{r['wall_s']:.2f} s (import + 32^2 solves of both models)"
        print(f"(f) compile, {label}: {text}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="256,512", help="comma-separated n (n x n cells); "
                    "default 256,512 (add 1024 when the machine is free)")
    ap.add_argument("--skip-claw", action="store_true", help="do not run clawpack")
    ap.add_argument("--skip-ours", action="store_true", help="do not run dilaflow")
    ap.add_argument("--only", default="abcdef", help="sections to run, e.g. 'ab' or 'c' "
                    "(default abcdef; d-f always at 256^2)")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each (a), (b), (c) "
                    "case; the fastest is reported (default 1)")
    ap.add_argument("--claw-solvers", default="sw_aug_2D,shallow_hlle_2D",
                    help="clawpack solvers to run in (b) (e.g. shallow_hlle_2D alone)")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    have_ours = ours_available() and not args.skip_ours
    if not args.skip_claw:
        ensure_claw_env()
    status = "skipped" if args.skip_ours else "present" if have_ours else "not available"
    print(f"# bench2d: sizes {sizes}; {load()}; dilaflow.solvers.solver2d {status}", flush=True)
    section_abc(sizes, args.skip_claw, have_ours, args.claw_solvers.split(","),
                args.repeat, with_ab=bool(set("ab") & set(args.only)),
                with_c="c" in args.only)
    if set("def") & set(args.only):
        section_def(have_ours)
    print(f"# done; {load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
