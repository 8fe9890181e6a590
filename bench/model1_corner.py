"""The excess pore pressure at the corner of the dense Rondon column, Model (I) + closure (A)
(4.52) (the validation's constants), against dx and against the quasi-static reduced model
(docs/convergence.md, "Model (I) at the corner of the column"). Not a test: it prints tables.

    PYTHONPATH=src .venv/bin/python bench/model1_corner.py solver T_END NXS [CFL [PASSES]]
    PYTHONPATH=src .venv/bin/python bench/model1_corner.py reduced T_END DX[,DX...]
    e.g. bench/model1_corner.py solver 0.1 100,200,400,800,1600,3200      (cfl 0.45, 12 passes)
         bench/model1_corner.py solver 0.1 3200 0.225
         bench/model1_corner.py reduced 0.1 4e-5          (~6 min)
         bench/model1_corner.py reduced 0.0125 2e-5       (~2 min)

Outputs at t = T_END / 2^k, k = 6 .. 0. solver: solver1d on the collapse (walls), per
output max |p_e_base| over x, where, h_m and v there, and the surface slope
(h_m[i+1] - h_m[i-1]) / (2 dx) at that cell. reduced: the same collapse with the grains'
inertia dropped, the fluid surface flat and u = v (stiff drag): the grains' momentum balance
is then the pointwise

    (rho_s - rho_f) phi g' h_m |d_x h_m| = T(|v|) + k |v|,  T = (tan delta_eff)_+ (p_s|b)_+,
    p_s|b = (rho_s - rho_f) phi g' h_m - p^e|b,  p^e|b = -beta_D h_m^2 Phi / 2   (4.15),

with tan delta_eff and Phi of (4.50)-(4.52) at the shear rate |v| / h_m (a numpy
transcription of closure_state and coulomb_threshold for the bisection in |v|; the printed
p^e|b is the package's closure_state at the speed found; phi = phi0 held: the solver's corner cell loses 1.2e-3 of it by 0.05 s), and
d_t h_m + d_x (h_m v) = 0, solved on [4.5, 8] cm by explicit finite volumes (face slopes,
dt = 0.2 dx^2 / (a H0), a = |v| / |d_x h_m| at slope 10). Its p^e|b at the corner decays like
t^(-1/2) (the column's edge spreads like a porous-medium equation from a step: p_e / p_s^h|b
= |d_x h_m| / tan delta_eff - 1 where the grains slide); it prints p_e sqrt(t).
"""
import sys
import time
import warnings

import numpy as np

from dilaflow.validation import constants, rondon

warnings.simplefilter("ignore")
P = rondon.params("dense", constants.load())
H0, PHI0, L0 = 0.042, 0.60, 0.06
LITH = (P.rho_s - P.rho_f) * P.g_n * PHI0 * H0          # 368.3 Pa


def out_times(t_end):
    return t_end / 2.0 ** np.arange(6, -1, -1)


def solver(t_end, nxs, cfl=0.45, passes=12):
    from dilaflow.solvers import solver1d
    times = np.concatenate([[0.0], out_times(t_end)])
    print(f"dense Rondon collapse, A52, Model I, cfl {cfl:g}, passes <= {passes}; "
          f"lithostatic {LITH:.1f} Pa")
    for nx in nxs:
        x, b, f = rondon.initial_fields("dense", nx)
        dx = x[1] - x[0]
        t0 = time.perf_counter()
        ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t_end, times=times,
                            cfl=cfl, shear_passes=passes)
        pe, v, h = ds.p_e_base.values, ds.v.values, ds.h_m.values
        print(f"nx {nx} (dx {dx * 1e3:.3g} mm): {ds.attrs['n_steps']} steps, "
              f"{time.perf_counter() - t0:.1f} s", flush=True)
        for k in range(1, len(times)):
            i = int(np.nanargmax(np.abs(pe[k])))
            print(f"  t {times[k]:.5f} s: max|p_e_base| {abs(pe[k, i]):9.1f} Pa "
                  f"({abs(pe[k, i]) / LITH:6.2f} lith) at x = {x[i] * 100:.3f} cm, "
                  f"h_m {h[k, i] * 100:.3f} cm, v {v[k, i]:.3e} m/s, "
                  f"slope {(h[k, i + 1] - h[k, i - 1]) / (2 * dx):7.2f}", flush=True)


def closure(h, s):
    """T and p^e|b (Model I, A52) of a cell of thickness h, speed s, phi = PHI0 (arrays):
    the package's closure_state and coulomb_threshold, cell by cell."""
    from dilaflow.model import coulomb_threshold
    from dilaflow.model.closures import closure_state
    T, pe = np.empty_like(h), np.empty_like(h)
    for j in range(h.size):
        r = closure_state(PHI0, h[j], s[j], 0.0, 0.0, P)
        T[j], pe[j] = coulomb_threshold(r[1], r[5], P), r[2]
    return T, pe


def _closure_np(h, s):
    """closure() written with numpy (the same formulas: (4.15), (4.50)-(4.52), _tan_psi_a52,
    coulomb_threshold), for the bisection on whole arrays."""
    beta = P.kc * P.eta_f * PHI0 ** 2 / (P.d ** 2 * (1.0 - PHI0))
    Cb = 0.5 * beta / (1.0 - PHI0) ** 2 * h * h
    pb0 = (P.rho_s - P.rho_f) * PHI0 * P.g_n * h
    gd = np.where(h > P.h_dry, s / np.maximum(h, 1e-30), 0.0)
    kap = P.K_2 * P.eta_f * gd
    a = pb0 + Cb * P.K * gd * (PHI0 - P.phi_stat)
    c = Cb * P.K * kap * gd
    sq = np.hypot(a, 2.0 * np.sqrt(c))
    p = np.where(a >= 0.0, 0.5 * (a + sq), 2.0 * c / np.maximum(sq - a, 1e-300))
    tp = np.where(p <= 0.0, P.K * PHI0,
                  P.K * (PHI0 - np.maximum(P.phi_stat - kap / np.maximum(p, 1e-300), 0.0)))
    tp = np.where(gd > 0.0, tp, P.K * (PHI0 - P.phi_stat))
    pe = -Cb * gd * tp
    return np.maximum(P.tan_delta + tp, 0.0) * np.maximum(pb0 - pe, 0.0), pe


def speed(h, slope):
    """v of the quasi-static balance (bisection in |v|; 0 below the static threshold)."""
    drive = (P.rho_s - P.rho_f) * PHI0 * P.g_n * h * np.abs(slope)
    lo, hi = np.zeros_like(h), np.full_like(h, 10.0)
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        f = _closure_np(h, mid)[0] + P.k_visc * mid - drive
        lo, hi = np.where(f < 0.0, mid, lo), np.where(f < 0.0, hi, mid)
    T0 = _closure_np(h, np.zeros_like(h))[0]
    return np.where(drive > T0, 0.5 * (lo + hi), 0.0) * -np.sign(slope)


def reduced(t_end, dx, x0=0.045, x1=0.08):
    x = np.arange(x0 + dx / 2, x1, dx)
    h = np.where(x < L0, H0, 0.0)
    a = abs(speed(np.array([H0]), np.array([-10.0]))[0]) / 10.0
    dt = 0.2 * dx * dx / (a * H0)
    t, res = 0.0, []
    for t_out in out_times(t_end):
        while t < t_out - 1e-15:
            step = min(dt, t_out - t)
            hf = 0.5 * (h[1:] + h[:-1])
            F = hf * speed(hf, np.diff(h) / dx)
            h[1:-1] -= step / dx * (F[1:] - F[:-1])
            t += step
        hf, sl = 0.5 * (h[1:] + h[:-1]), np.diff(h) / dx
        v = speed(hf, sl)
        j = int(np.argmax(np.abs(_closure_np(hf, np.abs(v))[1])))
        T, pe = closure(hf[j:j + 1], np.abs(v[j:j + 1]))      # the package's closure there
        res.append((t, abs(pe[0]), x[j] + dx / 2, hf[j], v[j], sl[j]))
    return res


def main(a):
    if a[0] == "solver":
        solver(float(a[1]), [int(n) for n in a[2].split(",")],
               float(a[3]) if len(a) > 3 else 0.45, int(a[4]) if len(a) > 4 else 12)
        return
    for dx in (float(d) for d in a[2].split(",")):
        t0 = time.perf_counter()
        res = reduced(float(a[1]), dx)
        print(f"reduced model, dx {dx:.3g} m ({time.perf_counter() - t0:.0f} s); "
              f"lithostatic {LITH:.1f} Pa")
        for t, pe, xx, hh, vv, sl in res:
            print(f"  t {t:.5f} s: max|p_e_base| {pe:9.1f} Pa ({pe / LITH:6.2f} lith) at x = "
                  f"{xx * 100:.3f} cm, h_m {hh * 100:.3f} cm, v {vv:.3e} m/s, slope {sl:7.2f}, "
                  f"p_e sqrt(t) {pe * np.sqrt(t):6.1f} Pa s^1/2", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
