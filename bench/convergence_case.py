"""The answer of a case file (1D or 2D) against numerics.cfl and numerics.source_passes
(docs/convergence.md). Not a test: it prints a table, one row per run, every run through
dilaflow.api (the case loader and the solver the command line uses).

    PYTHONPATH=src .venv/bin/python bench/convergence_case.py CASE CFLS PASSES [--set K=V ...]
    e.g. bench/convergence_case.py examples/dem_collapse.toml 0.25,0.125,0.03125 1,12

Per output time t > 0 (at most the last four): the front, the largest x of a cell with
h_m > H_FRONT (1D: interpolated between cells), and the solid centroid x (the mean x of
phi h_m). 2D adds the area where h_m_max > H_FRONT at the end. Passes per step: the
source step's coupled passes (lines.LineScratch.st[ST_PASSES]) over the time steps."""
import sys
import time
import warnings

import numpy as np

import dilaflow
from dilaflow.numerics.sources.lines import ST_PASSES
from dilaflow.solvers import solver1d, stepper2d

warnings.simplefilter("ignore")
H_FRONT = 1e-3   # m


def front(x, h):
    """The largest x where h > H_FRONT (1D profile: linear between the cells around it)."""
    k = np.nonzero(h > H_FRONT)[0]
    if k.size == 0:
        return np.nan
    k = k[-1]
    if k + 1 == h.size:
        return x[k]
    return x[k] + (h[k] - H_FRONT) / (h[k] - h[k + 1]) * (x[k + 1] - x[k])


def metrics(ds):
    """(front, centroid) per reported time, and the end area (2D) or None."""
    out = []
    times = ds.time.values[1:][-4:]
    for t in times:
        h = ds.h_m.sel(time=t).values
        s = h * ds.phi.sel(time=t).values
        if h.ndim == 1:
            fr = front(ds.x.values, h)
            cx = float(np.sum(s * ds.x.values) / np.sum(s))
        else:
            wet = np.nonzero((h > H_FRONT).any(axis=0))[0]
            fr = float(ds.x.values[wet[-1]]) if wet.size else np.nan
            cx = float(np.sum(s * ds.x.values[None, :]) / np.sum(s))
        out.append((float(t), fr, cx))
    area = None
    if "y" in ds.dims:
        cell = float(ds.x[1] - ds.x[0]) * float(ds.y[1] - ds.y[0])
        area = float(np.sum(ds.h_m_max.values > H_FRONT)) * cell
    return out, area


def counting(module, name):
    """Wrap module.name (the scratch factory of a solver) to keep what it makes."""
    made, orig = [], getattr(module, name)

    def spy(*a):
        made.append(orig(*a))
        return made[-1]
    setattr(module, name, spy)
    return made


def passes_of(made, dim):
    st = made[-1][1][7] if dim == 1 else made[-1].st
    return float(st[ST_PASSES])


def main(path, cfls, passes, sets):
    made = {1: counting(solver1d, "new_row_scratch"), 2: counting(stepper2d, "LineScratch")}
    x0 = None
    for n in passes:
        for cfl in cfls:
            case = dilaflow.load_case(path, [*sets, f"numerics.cfl={cfl}",
                                             f"numerics.source_passes={n}"])
            t0 = time.perf_counter()
            ds = dilaflow.run(case)
            wall = time.perf_counter() - t0
            rows, area = metrics(ds)
            if x0 is None:
                x0 = rows[0][2]
                print(f"{case.name}: front / solid centroid x (m) at t = "
                      + ", ".join(f"{t:g}" for t, _, _ in rows) + " s"
                      + ("; area where h_m_max > 1 mm (m2)" if area is not None else ""))
            steps = ds.attrs["n_steps"]
            pps = passes_of(made[case.dimension], case.dimension) / steps
            print(f"passes <= {n:2d}  cfl {cfl:7.5f}: "
                  + "  ".join(f"{fr:.4f} / {cx:.4f}" for _, fr, cx in rows)
                  + (f"  area {area:.1f}" if area is not None else "")
                  + f"   {steps} steps, {pps:.2f} passes/step, {wall:.1f} s", flush=True)


if __name__ == "__main__":
    a = sys.argv[1:]
    sets = [s for i, s in enumerate(a) if i > 0 and a[i - 1] == "--set"]
    main(a[0], [float(c) for c in a[1].split(",")], [int(p) for p in a[2].split(",")], sets)
