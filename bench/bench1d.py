"""Throughput of the 1D solver (cell updates per second = n_steps * nx / wall time) on a
granular-fluid dam break (Model II, closure C, walls), nx = 400 and 20000.
    .venv/bin/python bench/bench1d.py [nsteps]"""
import sys
import time

import numpy as np

from dilaflow.solvers import solver1d
from dilaflow.model.params import make_params


# the constants the quoted timings were measured with
BENCH_CONSTANTS = dict(phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)


def dam_break(nx):
    P = make_params(rho_s=2500.0, rho_f=1000.0, closure="C", pressure_model="II",
                    delta_deg=25.0, K=2.0, h_dry=1e-8, **BENCH_CONSTANTS)
    x = (np.arange(nx) + 0.5) * 10.0 / nx
    hm = np.where(x < 3.0, 0.1, 0.0)
    z = np.zeros(nx)
    return P, x, z, dict(phi=0.58 + z, h_m=hm, h_f=0.15 - hm, v=z, u=z, u_f=z)


def rate(nx, nsteps):
    P, x, b, f = dam_break(nx)
    dt_cfl = 0.45 * (10.0 / nx) / np.sqrt(P.g_n * 0.15)
    t_end = nsteps * dt_cfl
    solver1d.solve(P, x, b, f, t_end=t_end / nsteps, times=[t_end / nsteps])   # compile
    t0 = time.perf_counter()
    ds = solver1d.solve(P, x, b, f, t_end=t_end, times=[0.0, t_end])
    wall = time.perf_counter() - t0
    return ds.attrs["n_steps"] * nx / wall, ds.attrs["n_steps"], wall


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 400
    for nx, ns in ((400, n), (20000, max(n // 20, 10))):
        r, steps, wall = rate(nx, ns)
        print(f"nx = {nx:6d}: {steps:5d} steps in {wall:7.3f} s -> {r / 1e6:6.3f} M cell updates/s")
