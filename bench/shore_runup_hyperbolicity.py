"""examples/shore_runup.toml on a ladder of grids, to its first second(s): the grains that
have crossed the shoreline (x > 12 m) and the front at each output, and where the
fluid-over-mixture two-layer system has complex eigenvalues (docs/numerics.md §8): the
steps with such cells (the run's hyperbolicity record) and, at each output, their total
length and extent counting the cells where both layers are thicker than 1 mm; at each
output also the thinnest mixture within 0.5 m shoreward of the lake water's bore (the
last cell past x = 11 m with h_f > 0.2 m) and the grains in 10 < x < 11 m, 12 < x < 13 m
and x > 13.5 m (docs/convergence.md, "The shore runup (1D)").

    PYTHONPATH=src .venv/bin/python bench/shore_runup_hyperbolicity.py [nx,...] [t_end] [--set KEY=VALUE ...]

(default: nx 200,400,800, t_end 1 s, outputs every 0.1 s; the example's other settings,
changed by the --set overrides of `dilaflow run`, e.g. --set physics.limit=two_layer.)
"""
import re
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

from dilaflow import api
from dilaflow.case.load import load_case
from dilaflow.numerics.hyperbolic import two_layer_hyperbolic

sys.path.insert(0, str(Path(__file__).resolve().parent))
from shore_runup_grid import EXAMPLE, SHORELINE, front  # noqa: E402


THICK = 1e-3     # m: the layers counted (both thicker than this; not the films)
BORE_H = 0.2     # m: h_f of the lake water's bore


def non_hyperbolic(ds, k, rho_s, rho_f, g, h_dry):
    """x of the cells of output k with both layers thicker than h_dry whose two-layer
    system (mixture density rho_s phi + rho_f (1 - phi)) has complex eigenvalues."""
    hm, hf, phi = ds.h_m.values[k], ds.h_f.values[k], ds.phi.values[k]
    v, uf = ds.v.values[k], ds.u_f.values[k]
    out = []
    for i in range(hm.size):
        if hm[i] > h_dry and hf[i] > h_dry:
            r = rho_f / (rho_s * phi[i] + rho_f * (1.0 - phi[i]))
            if not two_layer_hyperbolic(hf[i], uf[i], hm[i], v[i], r, g):
                out.append(float(ds.x.values[i]))
    return out


def run(nx, t_end, folder, sets=()):
    text = re.sub(r"(?m)^nx = \d+", f"nx = {nx}", EXAMPLE.read_text())
    text = re.sub(r"(?m)^t_end = .*", f"t_end = {t_end}", text)
    text = re.sub(r"(?m)^n_output = .*", f"n_output = {int(round(t_end / 0.1)) + 1}", text)
    path = Path(folder) / f"shore_{nx}.toml"
    path.write_text(text)
    case = load_case(path, list(sets))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = api.run(case)
    P = case.params
    x = ds.x.values
    dx = float(x[1] - x[0])
    m = ds.phi.values * ds.h_m.values
    a = ds.attrs
    print(f"nx {nx}: {a['n_steps']} steps, {a['hyperbolicity_lost_steps']} with lost "
          f"hyperbolicity (worst |v - u_f|/sqrt(g' (h_m + h_f)) "
          f"{a['hyperbolicity_worst_ratio']:.2f})")
    for k, t in enumerate(ds.time.values):
        if k == 0:
            continue
        bad = non_hyperbolic(ds, k, P.rho_s, P.rho_f, P.g_n, THICK)
        where = f" [{min(bad):.2f}, {max(bad):.2f}] m" if bad else ""
        print(f"  t = {t:.1f} s: grains past x = {SHORELINE:g} m {m[k][x > SHORELINE].sum() * dx:.5f}"
              f" m^2, front {front(x, ds.h_m.values[k]):.2f} m, non-hyperbolic "
              f"{len(bad) * dx:.2f} m{where}", flush=True)
        hm, hf = ds.h_m.values[k], ds.h_f.values[k]
        bore = np.nonzero((hf > BORE_H) & (x > 11.0))[0]
        if bore.size:
            sel = np.arange(bore[-1], min(bore[-1] + int(round(0.5 / dx)), x.size))
            j = sel[np.argmin(hm[sel])]
            notch = (f"bore's edge {x[bore[-1]]:.3f} m, thinnest mixture ahead "
                     f"{100 * hm[j]:.1f} cm at {x[j]:.3f} m (v {ds.v.values[k][j]:.2f} m/s)")
        else:
            notch = "no bore"
        bins = [m[k][(x > a) & (x < b)].sum() * dx for a, b in ((10, 11), (12, 13), (13.5, 1e9))]
        print(f"      {notch}; grains in 10-11, 12-13, > 13.5 m: "
              + ", ".join(f"{v:.4f}" for v in bins) + " m^2")


if __name__ == "__main__":
    args = sys.argv[1:]
    sets = [args[k + 1] for k in range(len(args) - 1) if args[k] == "--set"]
    args = [a for k, a in enumerate(args) if a != "--set" and (k == 0 or args[k - 1] != "--set")]
    nxs = [int(v) for v in args[0].split(",")] if args else [200, 400, 800]
    t_end = float(args[1]) if len(args) > 1 else 1.0
    with tempfile.TemporaryDirectory() as folder:
        for nx in nxs:
            run(nx, t_end, folder, sets)
