"""Measures of the Rondon collapse's front under dx/2 (1D; docs/convergence.md, "Under
dx/2"). Not a test. Two commands:

    PYTHONPATH=src .venv/bin/python bench/grid_fronts.py run KIND NX T_END CFL PASSES FILE [K=V ...]
    PYTHONPATH=src .venv/bin/python bench/grid_fronts.py table FILE [FILE ...] [t=T1,T2,...]
    PYTHONPATH=src .venv/bin/python bench/grid_fronts.py flux FILE X1,X2,... T1,T2,...
    e.g. bench/grid_fronts.py run dense 200 12 0.45 12 /tmp/d200.npz splitting=lagged
         bench/grid_fronts.py table /tmp/d100.npz /tmp/d200.npz /tmp/d400.npz

run: one run of bench/convergence_dt.py (the same outputs every 0.05 s, the same
KEY=VALUE options: closure, model, splitting, order); it prints convergence_dt's row
and saves x, the output times and the fields h_m, v, phi and p_e_base to FILE (.npz).
Two diagnoses, not the Rondon case: ramp=W (m) starts from a column whose face is a
linear ramp from H0 at L0 − W/2 to 0 at L0 + W/2 (the same volume), early=1 adds
outputs every 2.5 ms before 0.1 s (the time steps then land on them too), eta0=E (m)
puts the fluid's free surface at E instead of rondon.ETA0.

table: from the saved runs (give them coarse to fine), at t = 2, 5, 10 s (or the times
of t=) and the last output, the front − L0 (cm) of each measure below, then the
increments between successive files and the ratio of successive increments:

- h>H: where h_m crosses H (0.5, 1 = rondon.FRONT_H, 2, 5 mm; bench/convergence_dt.py's
  interpolation);
- q99, q99.9: where the cumulative mixture volume ∫ h_m dx from the back wall reaches
  99 % and 99.9 % of the whole (linear in the cell);
- 2xc: twice the h_m-weighted centroid ∫ x h_m dx / ∫ h_m dx, the length of the
  rectangle against the back wall with the same volume and centroid;
- A2/I2: (∫ h_m dx)² / ∫ h_m² dx, the length of the rectangle with the same volume and
  the same ∫ h_m².

It also prints, at 2 s, how many cells the front's tongue spans: the cells with
FRONT_H < h_m < 5 mm and those with FRONT_H < h_m < 10 mm.

flux: the grain volume m = phi h_m that crosses the cell face nearest each X (m) over each
interval [T_k, T_k+1] (s), from the change of ∫ m dx beyond the face (only the transport
moves m), per unit time, against the advective flux m v at the face (the mean of its two
cells' m v at each saved output, integrated over the interval by the trapezoid rule):
where the first is the larger, the transport's numerical flux carries the difference."""
import sys
import time

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import convergence_dt as cd  # noqa: E402

from dilaflow.solvers import solver1d  # noqa: E402
from dilaflow.validation import rondon  # noqa: E402
from dilaflow.validation.metrics import signed_peak  # noqa: E402

L0 = rondon.D.RONDON_SETUP["L0"]
THRESHOLDS = (5e-4, 1e-3, 2e-3, 5e-3)
REPORT_T = (2.0, 5.0, 10.0)


def run(kind, nx, t_end, cfl, passes, path, opts):
    P = cd.case_params(kind, opts.pop("closure", None), opts.pop("model", None))
    splitting = opts.pop("splitting", "lie")
    order = int(opts.pop("order", 2))
    ramp = float(opts.pop("ramp", 0.0))
    early = opts.pop("early", "0") == "1"
    eta0 = float(opts.pop("eta0", rondon.ETA0))
    if opts:
        raise SystemExit(f"unknown option(s) {', '.join(opts)}")
    made = cd.counting()
    x, b, f = rondon.initial_fields(kind, nx)
    if ramp > 0.0:
        f["h_m"] = ramp_column(x, rondon.D.RONDON_CASES[kind]["H0"], ramp)
    f["h_f"] = eta0 - f["h_m"]
    times = np.unique(np.round(np.concatenate(
        [np.arange(0.0, t_end + 1e-9, 0.05), [t for t in REPORT_T if t <= t_end],
         [t_end]] + ([np.arange(0.0, min(t_end, 0.1), 0.0025)] if early else [])), 10))
    t0, c0 = time.perf_counter(), time.process_time()
    ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t_end, times=times,
                        cfl=cfl, order=order, shear_passes=passes, splitting=splitting)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    tt = ds.time.values
    at = [t for t in REPORT_T if t < t_end] + [t_end]
    r = [100.0 * (cd.front(x, ds.h_m.values[int(np.argmin(abs(tt - t)))]) - L0) for t in at]
    tp, pp = signed_peak(*rondon.model_probe(ds))
    steps = ds.attrs["n_steps"]
    st = made[-1][1][7]
    pps, sps = float(st[cd.ST_PASSES]) / steps, float(st[0]) / steps
    print(f"{kind}, nx = {nx}, closure code {P.closure}, model code {P.pressure_model}, "
          f"order {order}, {splitting}, passes <= {passes}, cfl {cfl:g}: runout (cm) at t = "
          f"{', '.join(f'{t:g}' for t in at)} s: " + " ".join(f"{v:6.3f}" for v in r)
          + f"   p_e {pp:8.2f} at {tp:5.2f}   {steps} steps, {pps:.2f} passes/step, "
          f"{sps:.2f} source steps/step, {wall:.1f} s, CPU {cpu:.1f} s", flush=True)
    np.savez_compressed(path, x=x, time=tt, h_m=ds.h_m.values, v=ds.v.values,
                        phi=ds.phi.values, p_e_base=ds.p_e_base.values,
                        info=np.array([kind, nx, cfl, passes, splitting, order, steps, pps,
                                       sps, cpu], dtype=object), allow_pickle=True)


def ramp_column(x, H0, w):
    """Cell averages of the column H0 on [0, L0 − w/2], falling linearly to 0 at L0 + w/2
    (its volume: H0 L0)."""
    a, c = L0 - w / 2, L0 + w / 2

    def G(s):                                       # ∫_0^s of the profile / H0
        s = np.clip(s, 0.0, c)
        return np.where(s <= a, s, a + (s - a) - (s - a) ** 2 / (2 * w))
    dx = x[1] - x[0]
    return H0 * (G(x + dx / 2) - G(x - dx / 2)) / dx


def quantile_front(x, h, q):
    """Where the cumulative volume (cells of width dx centred at x) reaches q of the
    whole, linear within the cell."""
    dx = x[1] - x[0]
    c = np.concatenate([[0.0], np.cumsum(h) * dx])
    k = int(np.searchsorted(c, q * c[-1]))          # c[k-1] < q c[-1] <= c[k]
    return x[k - 1] - dx / 2 + (q * c[-1] - c[k - 1]) / (c[k] - c[k - 1]) * dx


def measures(x, h):
    """{name: front − L0 (cm)} of one profile h_m(x)."""
    out = {}
    for th in THRESHOLDS:
        k = np.nonzero(h > th)[0][-1]
        out[f"h>{th * 1e3:g}"] = x[k] + (h[k] - th) / (h[k] - h[k + 1]) * (x[k + 1] - x[k])
    out["q99"] = quantile_front(x, h, 0.99)
    out["q99.9"] = quantile_front(x, h, 0.999)
    out["2xc"] = 2.0 * np.sum(x * h) / np.sum(h)
    out["A2/I2"] = np.sum(h) ** 2 / np.sum(h * h) * (x[1] - x[0])
    return {k: 100.0 * (v - L0) for k, v in out.items()}


def table(paths, report_t=REPORT_T):
    runs = [np.load(p, allow_pickle=True) for p in paths]
    t_last = min(float(r["time"][-1]) for r in runs)
    at = [t for t in report_t if t < t_last] + [t_last]
    rows = []
    for r in runs:
        i = [int(np.argmin(abs(r["time"] - t))) for t in at]
        rows.append([measures(r["x"], r["h_m"][k]) for k in i])
    names = list(rows[0][0])
    print("front − L0 (cm) at t = " + ", ".join(f"{t:g}" for t in at) + " s")
    for r, row in zip(runs, rows):
        kind, nx, cfl, passes, splitting, order, steps, pps, sps, cpu = r["info"]
        print(f"nx = {nx} ({splitting}, order {order}, cfl {cfl}, passes <= {passes}; "
              f"{steps} steps, {pps:.2f} passes/step, CPU {cpu:.0f} s)")
        for name in names:
            print(f"  {name:6s} " + " ".join(f"{m[name]:7.3f}" for m in row))
    for j in range(len(rows) - 1):
        a, b = rows[j], rows[j + 1]
        c = rows[j + 2] if j + 2 < len(rows) else None
        na, nb = runs[j]["info"][1], runs[j + 1]["info"][1]
        print(f"increment {na} -> {nb}" + ("" if c is None else ", ratio to the next"))
        for name in names:
            d1 = [mb[name] - ma[name] for ma, mb in zip(a, b)]
            s = "  " + f"{name:6s} " + " ".join(f"{d:+7.3f}" for d in d1)
            if c is not None:
                d2 = [mc[name] - mb[name] for mb, mc in zip(b, c)]
                s += "   ratio " + " ".join(f"{u / w if w else np.inf:6.2f}"
                                            for u, w in zip(d1, d2))
            print(s)
    print("cells of the tongue at 2 s (1 mm < h_m < 5 mm, 1 mm < h_m < 10 mm):")
    k2 = [int(np.argmin(abs(r["time"] - 2.0))) for r in runs]
    for r, k in zip(runs, k2):
        h = r["h_m"][k]
        print(f"  nx = {r['info'][1]}: {int(np.sum((h > 1e-3) & (h < 5e-3)))}, "
              f"{int(np.sum((h > 1e-3) & (h < 1e-2)))}")


def flux(path, faces, bounds):
    r = np.load(path, allow_pickle=True)
    x, t, h, v, phi = r["x"], r["time"], r["h_m"], r["v"], r["phi"]
    m, dx = phi * h, x[1] - x[0]
    print(f"{path}: nx = {r['info'][1]}; grain volume flux (m²/s): net across the face, "
          "advective m v at the face")
    for xf in faces:
        j = int(np.argmin(abs(x - dx / 2 - xf)))               # the face x[j] - dx/2
        print(f"face x = {100 * (x[j] - dx / 2):.2f} cm")
        for a, b in zip(bounds, bounds[1:]):
            ka, kb = int(np.argmin(abs(t - a))), int(np.argmin(abs(t - b)))
            net = (m[kb, j:].sum() - m[ka, j:].sum()) * dx / (t[kb] - t[ka])
            s = slice(ka, kb + 1)
            mv = 0.5 * (m[s, j - 1] * v[s, j - 1] + m[s, j] * v[s, j])
            adv = np.sum(0.5 * (mv[1:] + mv[:-1]) * np.diff(t[s])) / (t[kb] - t[ka])
            print(f"  {t[ka]:6.3f} .. {t[kb]:6.3f} s: net {net:10.3e}, m v {adv:10.3e}")


if __name__ == "__main__":
    a = sys.argv[1:]
    if a and a[0] == "table":
        ts = [s for s in a[1:] if s.startswith("t=")]
        files = [s for s in a[1:] if not s.startswith("t=")]
        table(files, *[[float(v) for v in ts[-1][2:].split(",")]] if ts else [])
    elif a and a[0] == "flux":
        flux(a[1], [float(v) for v in a[2].split(",")], [float(v) for v in a[3].split(",")])
    elif a and a[0] == "run":
        kw = dict(s.split("=", 1) for s in a[7:])
        run(a[1], int(a[2]), float(a[3]), float(a[4]), int(a[5]), a[6], kw)
    else:
        raise SystemExit(__doc__)
