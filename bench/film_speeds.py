"""Speeds of thin films beside thick cells: the 200 random states of
tests/solver1d/test_solver1d.py::test_random_film_states_stay_finite_and_admissible (50 steps
each), the largest layer speed |q|/h by thickness band of the layer at the end.

    PYTHONPATH=src .venv/bin/python bench/film_speeds.py [n_states]
"""
import sys
import warnings

import numpy as np

from dilaflow.model.params import make_params
from dilaflow.solvers import solver1d

CLOSURES = ("A52", "A53", "B", "C")   # the order of the test
BANDS = (1e-8, 1e-7, 1e-6, 1e-5, 1e-4)


def run(seed):
    rng = np.random.default_rng(seed)
    nx = 16
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=float(rng.uniform(0, 30)),
                    closure=CLOSURES[seed % 4], pressure_model=("I", "II")[seed // 4 % 2],
                    delta_deg=25.0, K=2.0, h_dry=1e-8)
    x = (np.arange(nx) + 0.5) * 0.5 / nx
    wet = rng.random((2, nx)) > 0.25
    f = {"h_m": 10 ** rng.uniform(-8, -1, nx) * wet[0],
         "h_f": 10 ** rng.uniform(-8, -1, nx) * wet[1],
         "phi": np.where(rng.random(nx) < 0.25, 0.0, rng.uniform(0.45, 0.64, nx)),
         "v": rng.uniform(-1, 1, nx), "u": rng.uniform(-1, 1, nx), "u_f": rng.uniform(-1, 1, nx)}
    bc = (("wall", "wall"), ("wall", "outflow"), ("periodic", "periodic"))[seed % 3]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", solver1d.HyperbolicityWarning)
        U, _ = solver1d.run_steps(P, x, rng.uniform(0, 0.02, nx), f, bc=bc, nsteps=50,
                                  order=1 + seed % 2)
    unsat = U[2] < 0.0
    na, qa = np.where(unsat, U[1] + U[2], U[1]), np.where(unsat, U[4] + U[5], U[4])
    pairs = ((U[3], U[0]), (qa, na), (U[5], np.maximum(U[2], 0.0)))
    speeds = []
    for q, d in pairs:
        ok = d > 1e-8
        speeds += list(zip(d[ok], np.abs(q[ok] / d[ok])))
    return speeds


def main(n=200):
    speeds = [s for seed in range(n) for s in run(seed)]
    d, s = np.array(speeds).T
    print(f"{n} random film states, 50 steps each: the largest speed of a layer thicker than")
    for lo in BANDS:
        print(f"  {lo:.0e} m: {s[d > lo].max():9.3g} m/s")
    fast = d[s > 20.0]
    print(f"layers faster than 20 m/s: {fast.size}, thickness {fast.min() if fast.size else 0:.2g}"
          f" .. {fast.max() if fast.size else 0:.2g} m")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
