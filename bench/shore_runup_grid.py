"""examples/shore_runup.toml (1D) on a ladder of grids and CFL numbers: the front at 4 s,
the runup past the shoreline, the grains on the shore and their centroid at 4 s, the
longest unsaturated stretch and the lowest h_f over the outputs (or the error that stopped
the run), then each figure's change under dt/2 and dx/2 (docs/convergence.md, "The shore
runup").

    PYTHONPATH=src .venv/bin/python bench/shore_runup_grid.py [nx,...] [cfl,...] [--set KEY=VALUE ...]

(default: nx 200,400,800 and cfl 0.45,0.225; every run through the case loader and
dilaflow.api.run with the example's other settings, changed by the --set overrides of
`dilaflow run`, e.g. --set physics.closure=none.)
"""
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

from dilaflow import api
from dilaflow.case.load import load_case

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "shore_runup.toml"
SHORELINE = 12.0          # m: where the lake level (0.4 m) meets the 1:5 shore
FRONT_H = 1e-3            # m: the front is where h_m crosses this, between cell centres


def front(x, hm, thr=FRONT_H):
    """The largest x where h_m falls through thr, linear between the two cell centres."""
    wet = np.nonzero(hm > thr)[0]
    if wet.size == 0:
        return float("nan")
    i = wet[-1]
    if i + 1 >= x.size:
        return float(x[i])
    return float(x[i] + (x[i + 1] - x[i]) * (hm[i] - thr) / (hm[i] - hm[i + 1]))


def figures(ds):
    """(front at 4 s, solid volume on the shore x > SHORELINE at 4 s (m^2), x of its
    centroid, the longest unsaturated length at an output (m), min h_f (m))."""
    x = ds.x.values
    dx = float(x[1] - x[0])
    hm, hf, phi = ds.h_m.values, ds.h_f.values, ds.phi.values
    m = phi[-1] * hm[-1]
    on = x > SHORELINE
    return (front(x, hm[-1]), float(m[on].sum() * dx),
            float((m[on] * x[on]).sum() / m[on].sum()), float((hf < 0).sum(1).max() * dx),
            float(hf.min()))


NAMES = ("front at 4 s (m)", "grains on the shore (m^2)", "their centroid (m)",
         "unsaturated length (m)", "min h_f (mm)")


def run(nx, cfl, folder, sets=()):
    """The example at nx cells and this cfl: (figures, steps), or the error's text."""
    text = re.sub(r"(?m)^nx = \d+", f"nx = {nx}", EXAMPLE.read_text())
    text = re.sub(r"(?m)^\[numerics\]", f"[numerics]\ncfl = {cfl}", text)
    path = Path(folder) / f"shore_{nx}_{cfl}.toml"
    path.write_text(text)
    try:
        ds = api.run(load_case(path, list(sets)))
    except Exception as exc:                      # a run that stops is a result here
        return f"stopped: {str(exc)[:160]}"
    return figures(ds), ds.attrs["n_steps"]


def row(nx, cfl, res):
    if isinstance(res, str):
        return f"| {nx} | {cfl} | {res} |"
    (f, vol, cen, unsat, hf), steps = res
    return (f"| {nx} | {cfl} | {f:.3f} | {f - SHORELINE:.3f} | {vol:.5f} | {cen:.3f} | "
            f"{unsat:.2f} | {1e3 * hf:.3f} | {steps} |")


def changes(results, nxs, cfls):
    """Each figure's change under dt/2 (same nx) and dx/2 (same cfl), relative (the front
    as the runup past the shoreline, front - SHORELINE)."""
    out = []
    for (nx, cfl), res in sorted(results.items()):
        if isinstance(res, str):
            continue
        for label, other in (("dt/2", (nx, cfl / 2)), ("dx/2", (2 * nx, cfl))):
            o = results.get(other)
            if o is None or isinstance(o, str):
                continue
            a = np.array(res[0]) - np.array([SHORELINE, 0, 0, 0, 0])
            b = np.array(o[0]) - np.array([SHORELINE, 0, 0, 0, 0])
            rel = (b - a) / np.abs(a)
            out.append(f"nx {nx} cfl {cfl} -> {label}: " + ", ".join(
                f"{n.split(' (')[0]} {100 * r:+.1f} %" for n, r in zip(
                    ("runup",) + NAMES[1:], rel)))
    return out


if __name__ == "__main__":
    args = sys.argv[1:]
    sets = [args[k + 1] for k in range(len(args) - 1) if args[k] == "--set"]
    args = [a for k, a in enumerate(args) if a != "--set" and (k == 0 or args[k - 1] != "--set")]
    nxs = [int(v) for v in args[0].split(",")] if args else [200, 400, 800]
    cfls = [float(v) for v in args[1].split(",")] if len(args) > 1 else [0.45, 0.225]
    print("| nx | cfl | front at 4 s | runup past the shoreline | grains on the shore (m²) "
          "| their centroid | longest unsaturated stretch (m) | min h_f (mm) | steps |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|", flush=True)
    results = {}
    with tempfile.TemporaryDirectory() as folder:
        for nx in nxs:
            for cfl in cfls:
                results[(nx, cfl)] = run(nx, cfl, folder, sets)
                print(row(nx, cfl, results[(nx, cfl)]), flush=True)
    print()
    for line in changes(results, nxs, cfls):
        print(line)
