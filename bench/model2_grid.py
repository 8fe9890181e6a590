"""Excess pore pressure of the dense Rondon collapse (1D) under grid refinement, Model (II)
+ closure (C) or the validation's Model (I) + (A) (4.52) (docs/convergence.md, "Model (II)
under dx/2"). Not a test: it prints a table.

    PYTHONPATH=src .venv/bin/python bench/model2_grid.py T_END NXS [PASSES [MODEL [CFL]]]
    e.g. bench/model2_grid.py 2 100,200,400 1          (MODEL = II, closure C; CFL 0.45)
         bench/model2_grid.py 0.5 100,200,400,800 12 I  (the validation's A52, Model I)
         bench/model2_grid.py 2 100,200,400 1 II 0.225  (the same at cfl/2)

For each nx: max |p_e_base| over space and the 41 outputs in [0, T_END], where and when,
the lithostatic scale (rho_s - rho_f) g' max(phi h_m), the probe (x = 3 cm) extremes, and
the solid velocity on both sides of the peak cell (a stick/slip boundary shows v = 0 on
one side), and the stage-A re-solves of the A-B fixed points per time step
(step.friction_stages)."""
import sys
import time
import warnings

import numpy as np

from dilaflow.model.params import CLOSURE_C, MODEL_II
from dilaflow.numerics.sources.lines import ST_FIXED_POINT
from dilaflow.solvers import solver1d
from dilaflow.validation import constants, rondon

warnings.simplefilter("ignore")


def spy_scratch():
    """Wrap solver1d.new_row_scratch to keep the scratches it makes (their state row)."""
    made, orig = [], solver1d.new_row_scratch

    def spy(*a):
        made.append(orig(*a))
        return made[-1]
    solver1d.new_row_scratch = spy
    return made


def main(t_end, nxs, passes, model, cfl=0.45):
    made = spy_scratch()
    P = rondon.params("dense", constants.load())
    if model == "II":
        P = P._replace(closure=CLOSURE_C, pressure_model=MODEL_II)
    times = np.linspace(0.0, t_end, 41)
    print(f"dense Rondon collapse, {'closure C, Model II' if model == 'II' else 'A52, Model I'}"
          f", cfl {cfl:g}, passes <= {passes}")
    for nx in nxs:
        x, b, f = rondon.initial_fields("dense", nx)
        t0 = time.perf_counter()
        ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t_end, times=times,
                            cfl=cfl, shear_passes=passes)
        wall = time.perf_counter() - t0
        fixed = sum(int(sc[1][7][ST_FIXED_POINT]) for sc in made)
        made.clear()
        pe, v = ds.p_e_base.values, ds.v.values
        lith = (P.rho_s - P.rho_f) * P.g_n * np.nanmax(ds.phi.values * ds.h_m.values)
        k, i = np.unravel_index(np.nanargmax(np.abs(pe)), pe.shape)
        probe = pe[:, np.argmin(np.abs(x - 0.03))]
        print(f"nx {nx:5d}: max|p_e_base| {np.nanmax(np.abs(pe)):8.1f} Pa "
              f"({np.nanmax(np.abs(pe)) / lith:5.2f} lith) at t = {times[k]:.3g} s, "
              f"x = {x[i]:.4f} m, v there {v[k, i - 1]:.2e} | {v[k, i]:.2e} | "
              f"{v[k, i + 1]:.2e} m/s; probe {probe.min():7.1f} .. {probe.max():6.1f} Pa; "
              f"A-B re-solves {fixed / ds.attrs['n_steps']:.2f} per step; {wall:.1f} s",
              flush=True)


if __name__ == "__main__":
    a = sys.argv[1:]
    main(float(a[0]), [int(n) for n in a[1].split(",")], int(a[2]) if len(a) > 2 else 1,
         a[3] if len(a) > 3 else "II", float(a[4]) if len(a) > 4 else 0.45)
