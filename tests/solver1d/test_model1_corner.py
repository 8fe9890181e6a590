"""Model (I)'s excess pore pressure at the corner of a column is the model's, not the
grid's (docs/convergence.md, "Model (I) at the corner of the column"): the validation's
Model (I) + closure (A) (4.52) on the dense Rondon collapse, nx = 400, to t = 0.05 s.

Where the grains slide slowly, their momentum balance is quasi-static: the Coulomb
friction T = (tan delta_eff)_+ (p_s|b)_+, whose p_s|b carries the suction p^e|b =
-beta_D h_m |v| tan psi / 2 of (4.15), balances the pressure gradient (rho_s - rho_f)
phi g' h_m |d_x h_m|. So p^e|b follows the surface slope, and the edge of a column, a
step at t = 0, spreads like a porous-medium equation: slope and p^e|b at the corner decay
like t^(-1/2) (bench/model1_corner.py reduced: p_e sqrt(t) = 502, 494, 482 Pa s^1/2 at
0.0125, 0.025, 0.05 s). The test checks both in the solver's output: a clip of p^e (or
of the shear rate) at the corner would break the balance."""
import warnings

import numpy as np

from dilaflow.solvers import solver1d
from dilaflow.validation import constants, data, rondon

TIMES = (0.0125, 0.025, 0.05)


def test_corner_pressure_is_the_quasi_static_balance_and_decays_like_t_half():
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", 400)
    dx = x[1] - x[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=TIMES[-1],
                            times=np.array((0.0,) + TIMES), cfl=0.45, shear_passes=12)
    L0 = data.RONDON_SETUP["L0"]
    scaled = []
    for k, t in enumerate(TIMES, start=1):
        pe, h = ds.p_e_base.values[k], ds.h_m.values[k]
        i = int(np.nanargmax(np.abs(pe)))
        assert abs(x[i] - L0) < dx, (t, x[i])              # the corner cell
        phi, v = ds.phi.values[k, i], ds.v.values[k, i]
        drive = (P.rho_s - P.rho_f) * phi * P.g_n * h[i] * abs(h[i + 1] - h[i - 1]) / (2 * dx)
        T = max(ds.tan_delta_eff.values[k, i], 0.0) * max(ds.p_s_base.values[k, i], 0.0)
        assert abs(T + P.k_visc * abs(v) - drive) < 0.1 * drive, (t, T, drive)  # 2-3 %
        lith = (P.rho_s - P.rho_f) * phi * P.g_n * h[i]
        assert -pe[i] > 5.0 * lith, (t, pe[i], lith)       # suction, well above p_s^h|b
        scaled.append(-pe[i] * np.sqrt(t))
    assert max(scaled) < 1.1 * min(scaled), scaled          # 376, 376, 375 Pa s^1/2
