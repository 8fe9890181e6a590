"""solvers/warm1d (run by `make warm`): it compiles the signatures that the test suite's
Python callers of the 1D kernels reach, so that the suite loads them instead of compiling
them. In a fresh process: warm1d.compile_all, then the suite's own calls (the 1D loop in
Python with tests/solver1d's Coulomb stand-in, tests/numerics/test_transport1d's one stage
and CFL bound) add no signature to any kernel warm1d names."""
import json
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]

CHILD = r"""
import importlib, json, sys
sys.path[:0] = [sys.argv[1], sys.argv[1] + "/solver1d", sys.argv[1] + "/numerics"]
import numpy as np
from dilaflow.solvers import warm1d

def sigs():
    return {f"{m}.{n}": [str(s) for s in getattr(importlib.import_module(m), n).signatures]
            for m, n in warm1d.KERNELS}

before = sigs()
warm1d.compile_all()
warmed = sigs()
import test_solver1d as t1, test_transport1d as tt
from dilaflow.solvers import solver1d
solver1d.load_source_step = lambda: t1.coulomb_standin
P = t1.make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=8.0, delta_deg=35.0, h_dry=1e-10)
x = t1.grid(20, 10.0)
b, hm = t1.bumpy(x), np.where(np.abs(x - 5) < 1.5, 0.2, 0.0)
solver1d.solve(P, x, b, t1.fields(20, phi=0.6, h_m=hm, h_f=1.5 - b - hm), t_end=1e-2,
               times=[0.0, 1e-2])
grid = tt.Grid(tt.P0, t1.grid(20, 1.0), np.zeros(20), ("wall", "wall"))
U = tt.initial_state(grid, tt.random_fields(np.random.default_rng(0), 20))
rest = np.zeros(grid.N, np.int8)
tt.stage(tt.P0, grid, U, 0.1 * grid.dx / tt.wave_speed_bound(U, tt.NG, tt.P0), rest)
print(json.dumps(dict(before=before, warmed=warmed, after=sigs())))
"""


def test_warm1d_compiles_the_signatures_the_suite_calls():
    out = subprocess.run([sys.executable, "-c", CHILD, str(TESTS)], capture_output=True,
                         text=True, check=True).stdout
    rec = json.loads(out.strip().splitlines()[-1])
    assert not any(rec["before"].values())                 # a fresh process: none loaded
    for name, sigs in rec["warmed"].items():
        assert sigs, name                                  # warm1d reaches every kernel
        assert rec["after"][name] == sigs, name            # the suite's calls add none
