"""Tests of the implicit source step (src/dilaflow/numerics/sources/, docs/sources.md)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st, HealthCheck

from dilaflow.model.params import make_params
from dilaflow.model import closure_state, coulomb_threshold, drag_beta
from dilaflow.model.closures import closure_state_s
from dilaflow.model.energy import dissipation_s, energy_density
from dilaflow.model.pressure import saturated_thickness
from dilaflow.numerics.sources.diagnostics import (DIAG_PHI, DIAG_PE_BASE, DIAG_PS_BASE,
                                                   DIAG_TAN_DELTA_EFF, DIAG_R, DIAG_V)
from dilaflow.numerics.sources.step import source_step
from sources1d_helpers import variant, uniform_source_run, fill_periodic, to_conserved, from_conserved
from sources1d_helpers import DILATING, STOPPING

# constants these tests were sized with (where they differ from model.params.DEFAULTS)
SIZED = dict(phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)

NG = 2


def momentum(U, P):
    return P.rho_s * U[3] + P.rho_f * (U[4] + U[5])


def run_step(U, P, dt, dx=0.05, b=None, periodic=True):
    N = U.shape[1]
    if periodic:
        fill_periodic(U, NG)
    b = np.zeros(N) if b is None else b
    diag = np.zeros((6, N))
    rest = np.zeros(N, dtype=np.int8)
    nlim = source_step(U, b, dx, dt, NG, P, diag, rest)
    return diag, rest, nlim


def random_column(rng, hf_zero=False):
    phi = rng.uniform(0.05, 0.95)
    h = 10 ** rng.uniform(-3, 0)
    hf = 0.0 if hf_zero else 10 ** rng.uniform(-6, 0)
    v, u, uf = rng.uniform(-5, 5, 3)
    return to_conserved(phi, h, hf, v, u, uf)


def random_field(rng, N, hf_zero_frac=0.2):
    x = np.linspace(0, 2 * np.pi, N)
    phi = np.clip(rng.uniform(0.1, 0.9) + 0.1 * rng.standard_normal() * np.sin(x + rng.uniform(0, 6)),
                  0.02, 0.98)
    h = 10 ** rng.uniform(-2.5, 0) * (1 + 0.3 * np.sin(2 * x + rng.uniform(0, 6)) ** 2)
    hf = 10 ** rng.uniform(-5, 0) * rng.uniform(0, 1, N)
    hf[rng.uniform(0, 1, N) < hf_zero_frac] = 0.0
    v = rng.uniform(-3, 3) + rng.uniform(-1, 1, N)
    u = v + rng.uniform(-1, 1, N) * 10 ** rng.uniform(-3, 0)
    uf = rng.uniform(-3, 3, N)
    return to_conserved(phi, h, hf, v, u, uf)


# ------------------------------------------------------------------ conservation
def test_conservation_per_cell_uniform():
    """Uniform states: m exact, n + h_f and the total momentum (T = 0) to round-off."""
    rng = np.random.default_rng(1)
    worst = np.zeros(3)
    for k in range(300):
        P = variant(rng, simplified=bool(k % 5 == 0), rigid_drag=bool(k % 7 == 0))
        P = P._replace(tan_delta=-1e12)                     # (tan delta_eff)_+ = 0: T = 0
        col = random_column(rng, hf_zero=(k % 9 == 0))
        U = np.repeat(col[:, None], 5, axis=1)
        U0 = U.copy()
        dt = 10 ** rng.uniform(-6, -1)
        run_step(U, P, dt)
        i = NG
        assert U[0, i] == U0[0, i]
        e_f = abs(U[1, i] + U[2, i] - U0[1, i] - U0[2, i]) / (U0[1, i] + U0[2, i])
        M0 = momentum(U0, P)[i]
        scale = P.rho_s * abs(U0[3, i]) + P.rho_f * (abs(U0[4, i]) + abs(U0[5, i])) + 1e-300
        e_M = abs(momentum(U, P)[i] - M0) / scale
        worst = np.maximum(worst, [0.0, e_f, e_M])
    print("uniform per-cell conservation: rel. error n+h_f %.1e, momentum %.1e" % tuple(worst[1:]))
    assert worst[1] < 1e-14 and worst[2] < 1e-13


@pytest.mark.parametrize("bc", ["periodic", "wall"])
def test_conservation_nonuniform(bc):
    """Non-uniform fields: domain sums of m, n + h_f, momentum (T = 0) kept to round-off,
    with periodic ghosts and with walls (no relative pore flux through a wall)."""
    rng = np.random.default_rng(2)
    worst = np.zeros(3)
    N = 24
    for k in range(60):
        P = variant(rng, simplified=bool(k % 4 == 0))._replace(tan_delta=-1e12)
        U = random_field(rng, N)
        b = 0.05 * np.sin(np.linspace(0, 2 * np.pi, N)) if bc == "periodic" else np.zeros(N)
        for _ in range(3):
            if bc == "wall":
                U[:, :NG] = U[:, 2 * NG - 1:NG - 1:-1]
                U[:, -NG:] = U[:, -NG - 1:-2 * NG - 1:-1]
                U[3:, :NG] *= -1
                U[3:, -NG:] *= -1
            else:
                fill_periodic(U, NG)
            I = slice(NG, N - NG)
            U0 = U.copy()
            dt = 10 ** rng.uniform(-5, -2)
            diag = np.zeros((6, N))
            rest = np.zeros(N, np.int8)
            source_step(U, b, 0.05, dt, NG, P, diag, rest)
            assert np.all(U[0, I] == U0[0, I])
            F0 = (U0[1, I] + U0[2, I]).sum()
            e_f = abs((U[1, I] + U[2, I]).sum() - F0) / F0
            if bc == "periodic":
                M0 = momentum(U0, P)[I].sum()
                sc = np.abs(momentum(U0, P)[I]).sum() + np.abs(P.rho_f * U0[5, I]).sum()
                e_M = abs(momentum(U, P)[I].sum() - M0) / sc
            else:
                e_M = 0.0
            worst = np.maximum(worst, [0.0, e_f, e_M])
    print(bc, "domain conservation: rel. error n+h_f %.1e, momentum %.1e" % tuple(worst[1:]))
    assert worst[1] < 1e-13 and worst[2] < 1e-12


# ------------------------------------------------------------------ positivity (hypothesis)
@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), ldt=st.floats(-6, -1), lbeta=st.floats(0, 10),
       flags=st.integers(0, 3))
def test_positivity_random(seed, ldt, lbeta, flags):
    """n_a = n + min(h_f, 0) >= 0, 0 < phi < 1, finite values, for random fields, dt in
    [1e-6, 1e-1], constant beta up to 1e10, every closure and model, simplified/rigid
    variants (h_f may turn negative: docs/sources.md "Unsaturated columns")."""
    rng = np.random.default_rng(seed)
    P = variant(rng, drag_law="constant", beta_const=10 ** lbeta,
                simplified=bool(flags & 1), rigid_drag=bool(flags & 2))
    N = 16
    U = random_field(rng, N, hf_zero_frac=0.3)
    b = 0.1 * rng.standard_normal() * np.sin(np.linspace(0, 2 * np.pi, N))
    m0 = U[0].copy()
    for _ in range(3):
        diag, rest, _ = run_step(U, P, 10 ** ldt, b=b)
        I = slice(NG, N - NG)
        assert np.all(np.isfinite(U)) and np.all(np.isfinite(diag[:, I]))
        assert np.all(U[1, I] + np.minimum(U[2, I], 0.0) >= 0.0)
        assert np.all(U[1, I] > 0.0) and np.all(U[0, I] == m0[I])   # 0 < phi < 1


# ------------------------------------------------------------------ stiff drag
def test_huge_beta_relaxes_and_stays_bounded():
    """beta = 1e10, Model II with gradients, dt = 1e-3: u - v relaxes, nothing blows up."""
    P = make_params(theta_deg=20, closure="C", pressure_model="II", drag_law="constant",
                    beta_const=1e10)
    rng = np.random.default_rng(3)
    N = 40
    U = random_field(rng, N, hf_zero_frac=0.0)
    x = np.linspace(0, 1, N)
    U[4] = U[1] * (U[3] / U[0] + np.sin(2 * np.pi * x))         # |u - v| = O(1)
    b = 0.05 * np.sin(2 * np.pi * x)
    vmax0 = np.abs(from_conserved(U)[3]).max() + 1
    for k in range(50):
        run_step(U, P, 1e-3, dx=1.0 / N, b=b)
    phi, h, hf, v, u, uf = from_conserved(U[:, NG:-NG])
    w = np.abs(u - v).max()
    print("beta=1e10: max |u - v| after 50 steps %.2e, max |v| %.2f" % (w, np.abs(v).max()))
    assert np.all(np.isfinite(U)) and w < 1e-6 and np.abs(v).max() < vmax0


def test_drag_relaxation_vs_exponential():
    """Uniform, Phi = 0, T = 0, constant beta: one step is exactly backward Euler,
    w1 = w0 / (1 + lambda dt), and w(t) -> w0 exp(-lambda t) at first order in dt."""
    P = make_params(closure="none", drag_law="constant", beta_const=2e3)._replace(tan_delta=-1e12)
    phi, h, hf, v0, u0 = 0.55, 0.1, 0.05, 1.0, 2.0
    m, n = phi * h, (1 - phi) * h
    mu = P.rho_s * m * P.rho_f * n / (P.rho_s * m + P.rho_f * n)
    lam = P.beta_const * h / mu
    col = to_conserved(phi, h, hf, v0, u0, 0.3)
    t_end = 3.0 / lam
    errs = []
    for nst in (30, 60, 120, 240):
        out, _ = uniform_source_run(col, t_end / nst, nst, P, 0.0)
        _, _, _, v, u, _ = from_conserved(out.T)
        w1 = u[1] - v[1]
        assert abs(w1 - (u0 - v0) / (1 + lam * t_end / nst)) < 1e-13
        Mx = P.rho_s * m * v + P.rho_f * n * u
        assert np.abs(Mx - Mx[0]).max() < 1e-13 * abs(Mx[0])
        errs.append(abs(u[-1] - v[-1] - (u0 - v0) * math.exp(-3.0)))
    ratios = [errs[i] / errs[i + 1] for i in range(3)]
    print("drag: |w - w_exact| at t = 3/lambda:", ["%.2e" % e for e in errs], "ratios",
          ["%.2f" % r for r in ratios])
    assert all(1.8 < r < 2.2 for r in ratios) and errs[-1] < 2e-3


# ------------------------------------------------------------------ Coulomb friction
def test_coulomb_below_threshold_stays_exactly_at_rest():
    """Grains at rest on a slope gentler than the friction angle, with the slope gravity on
    every layer and the pore fluid dragging: v == 0.0 exactly for 500 steps."""
    P = make_params(theta_deg=12, delta_deg=30, closure="C", d=5e-4, p_ref=SIZED["p_ref"],
                    phi_stat=SIZED["phi_stat"], delta_c=SIZED["delta_c"])
    col = to_conserved(0.58, 0.1, 0.03, 0.0, 0.0, 0.0)
    for dt in (1e-4, 1e-2):
        out, rest = uniform_source_run(col, dt, 500, P, P.g_t)
        assert np.all(out[:, 3] == 0.0) and np.all(rest[1:] == 1)
        assert np.all(out[:, 1] == col[1])                      # no dilatancy at rest
    # rigid drag: the locked pore fluid is held too (projection on the mixture momentum)
    Pr = P._replace(rigid_drag=1)
    out, rest = uniform_source_run(col, 1e-3, 500, Pr, Pr.g_t)
    assert np.all(out[:, 3] == 0.0) and np.all(out[:, 4] == 0.0)


def friction_applied(U, v_in, P):
    """T of stage B: the threshold at the dilated state (phi', h_m' after the step) with the
    input shear rate (uniform column: A = divq = 0)."""
    phi, h = U[0, NG] / (U[0, NG] + U[1, NG]), U[0, NG] + U[1, NG]
    r = closure_state(phi, h, v_in, 0.0, 0.0, P)
    return coulomb_threshold(r[1], r[5], P)


def test_coulomb_deceleration_exact():
    """Above threshold one step decelerates by exactly T dt / (rho_s m) (dry grains,
    rho_f = 0), and with a coupled pore fluid the total momentum drops by exactly T dt."""
    P = make_params(rho_f=0.0, theta_deg=0, delta_deg=30, closure="C")
    col = to_conserved(0.58, 0.1, 0.0, 2.0, 2.0, 0.0)
    U = np.repeat(col[:, None], 5, axis=1)
    run_step(U, P, 1e-3)
    T = friction_applied(U, 2.0, P)
    v1 = U[3, NG] / U[0, NG]
    dec = (2.0 - v1) / 1e-3
    print("dry: deceleration %.12f, T/(rho_s m) %.12f" % (dec, T / (P.rho_s * col[0])))
    assert T > 0 and abs(dec - T / (P.rho_s * col[0])) < 1e-10 * dec
    P = make_params(theta_deg=0, delta_deg=30, closure="C", d=5e-4)
    for phi in (0.55, 0.6):
        col = to_conserved(phi, 0.1, 0.05, 2.0, 2.1, 1.0)
        U = np.repeat(col[:, None], 5, axis=1)
        M0 = momentum(U, P)[NG]
        run_step(U, P, 1e-3)
        T = friction_applied(U, 2.0, P)
        dM = M0 - momentum(U, P)[NG]
        print("coupled, phi = %.2f: momentum drop / (T dt) - 1 = %.1e" % (phi, dM / (T * 1e-3) - 1))
        assert T > 0 and abs(dM - T * 1e-3) < 1e-10 * T * 1e-3 + 1e-13 * abs(M0)


def test_fluidized_no_friction():
    """p_s|b <= 0 (loose, compacting mixture under (B): a large excess pore pressure): T = 0, the
    total momentum is unchanged by the step (tan delta = tan 30 deg)."""
    P = make_params(theta_deg=0, delta_deg=30, closure="B", pressure_model="II", d=1e-4)
    col = to_conserved(0.45, 0.2, 0.05, 3.0, 3.0, 3.0)
    U = np.repeat(col[:, None], 5, axis=1)
    M0 = momentum(U, P)[NG]
    diag, rest, _ = run_step(U, P, 1e-3)
    print("fluidized: p_s|b = %.3g Pa, Phi = %.3g 1/s" % (diag[DIAG_PS_BASE, NG], diag[DIAG_PHI, NG]))
    assert diag[DIAG_PS_BASE, NG] <= 0.0 and diag[DIAG_PHI, NG] < 0
    assert abs(momentum(U, P)[NG] - M0) < 1e-13 * abs(M0)


# ------------------------------------------------------------------ energy
def column_energy(col, P):
    phi, h, hf, v, u, uf = from_conserved(col[:, None], P.h_dry)
    return energy_density(phi[0], h[0], hf[0], v[0], u[0], uf[0], 0.0, 0.0, P)


def test_energy_never_increases_model2_C_uniform():
    """Model II + (C), random uniform states, one source step: E never increases, and for
    small dt (E1 - E0)/dt matches R of diag (the dissipation the step realises)."""
    rng = np.random.default_rng(4)
    worst = -np.inf
    for k in range(400):
        P = make_params(theta_deg=0, delta_deg=rng.uniform(0, 35), closure="C",
                        pressure_model="II", K_p=10 ** rng.uniform(-5, -2),
                        d=10 ** rng.uniform(-4, -2), simplified=bool(k % 5 == 0),
                        rigid_drag=bool(k % 11 == 0), k_visc=(5.0 if k % 3 == 0 else 0.0))
        col = random_column(rng, hf_zero=(k % 7 == 0))
        U = np.repeat(col[:, None], 5, axis=1)
        E0 = column_energy(U[:, NG], P)
        sc = abs(E0) + P.rho_s * col[0] * 25 + 1.0
        run_step(U, P, 10 ** rng.uniform(-6, -1))
        worst = max(worst, (column_energy(U[:, NG], P) - E0) / sc)
    print("max relative energy increase over 400 states: %.2e" % worst)
    assert worst < 1e-13
    rel = []
    for k in range(40):
        P = make_params(theta_deg=0, delta_deg=25, closure="C", pressure_model="II",
                        K_p=1e-3, d=10 ** rng.uniform(-4, -3))
        col = to_conserved(rng.uniform(0.5, 0.62), rng.uniform(0.05, 0.3), 0.05,
                           rng.uniform(0.5, 2), rng.uniform(0.5, 2), rng.uniform(0, 2))
        U = np.repeat(col[:, None], 5, axis=1)
        E0 = column_energy(U[:, NG], P)
        dt = 1e-8
        diag, _, _ = run_step(U, P, dt)
        R = diag[DIAG_R, NG]
        rel.append(abs((column_energy(U[:, NG], P) - E0) / dt - R) / abs(R))
    print("|dE/dt - R| / |R| at dt = 1e-8: max %.2e" % max(rel))
    assert max(rel) < 1e-3


# ------------------------------------------------------------------ diagnostics
def test_diag_matches_physics():
    """diag rows equal model.closures.closure_state_s / energy.dissipation_s (with the
    saturated thickness s, G = n_a (u - v)) at the output state
    (centred differences with the ghosts refilled), and at the input state for dt = 0."""
    rng = np.random.default_rng(5)
    N, dx = 20, 0.03
    for k in range(20):
        P = variant(rng)
        U = random_field(rng, N, hf_zero_frac=0.0)
        b = 0.03 * np.sin(np.linspace(0, 2 * np.pi, N))
        for dt in (1e-3, 0.0):
            diag, _, _ = run_step(U, P, dt, dx=dx, b=b)
            fill_periodic(U, NG)
            phi, h, hf, v, u, uf = from_conserved(U)
            q = (1 - phi) * (u - v)
            G = (U[1] + np.minimum(hf, 0.0)) * (u - v)             # n_a (u - v)
            for i in range(NG, N - NG):
                A = q[i] * (b[i + 1] - b[i - 1]) / (2 * dx)
                dq = (q[i + 1] - q[i - 1]) / (2 * dx)
                s = saturated_thickness(phi[i], h[i], hf[i])
                Phi, tpsi, peb, pem, ps, psb = closure_state_s(phi[i], h[i], s, v[i], A, dq,
                                                               P)
                T = coulomb_threshold(tpsi, psb, P)
                V = h[i] * Phi + (G[i + 1] - G[i - 1]) / (2 * dx)
                R = dissipation_s(phi[i], h[i], s, v[i], u[i], uf[i], V, Phi, ps, T,
                                  drag_beta(phi[i], P), A, dq, P)
                np.testing.assert_allclose(diag[:, i], [Phi, peb, psb, P.tan_delta + tpsi, R, V],
                                           rtol=1e-10, atol=1e-12)


# ------------------------------------------------------------------ uniform run vs 0D
UNIFORM_CASES = {
    "sliding, dilating (C, II)": DILATING,
    "decelerating to rest (A52, I)": STOPPING,
    "stopping, compacting (C, II)": (dict(theta_deg=10.0, delta_deg=30.0, closure="C",
                                          pressure_model="II", d=1e-3),
                                     dict(phi=0.58, h_m=0.05, h_f=0.02, v=1.0, u=1.0,
                                          u_f=1.0), 1.5),
}


@pytest.mark.parametrize("name", list(UNIFORM_CASES))
def test_uniform_run_matches_0d(name):
    """(gravity step + source_step) on a uniform periodic column converges at first order
    in dt to solver0d.solve(..., surface="parallel")."""
    solver0d = pytest.importorskip("dilaflow.solvers.solver0d")
    pk, init, t_end = UNIFORM_CASES[name]
    P = make_params(**pk)
    ds = solver0d.solve(P, init, t_end=t_end, times=np.array([0.0, t_end]), surface="parallel",
                        rtol=1e-10, atol=1e-13)
    keys = ["phi", "h_m", "h_f", "v", "u", "u_f"]
    ref = np.array([float(ds[k][-1]) for k in keys])
    scale = np.array([1.0, init["h_m"], init["h_m"], 1.0, 1.0, 1.0])
    col = to_conserved(*[init[k] for k in keys])
    stuck = bool(ds["stuck"].values[-1])
    errs = []
    for nst in (250, 500, 1000, 2000):
        out, rest = uniform_source_run(col, t_end / nst, nst, P, P.g_t)
        st_ = np.array(from_conserved(out[-1][:, None])).ravel()
        errs.append(np.max(np.abs(st_ - ref) / scale))
        assert bool(rest[-1]) == stuck and (st_[3] == 0.0) == stuck
    ratios = [errs[i] / errs[i + 1] for i in range(3)]
    print(name, "max rel. error vs 0D:", ["%.2e" % e for e in errs], "ratios",
          ["%.2f" % r for r in ratios])
    assert all(r > 1.6 for r in ratios) and errs[-1] < 2e-2


def test_solver1d_uniform_periodic_matches_0d():
    """The same comparison through solver1d.solve (periodic, 4 cells, transport + source
    step at the CFL time step): the state stays uniform and converges at first order."""
    solver0d = pytest.importorskip("dilaflow.solvers.solver0d")
    solver1d = pytest.importorskip("dilaflow.solvers.solver1d")
    pk, init, t_end = UNIFORM_CASES["sliding, dilating (C, II)"]
    P = make_params(**pk)
    keys = ["phi", "h_m", "h_f", "v", "u", "u_f"]
    ds0 = solver0d.solve(P, init, t_end=t_end, times=np.array([0.0, t_end]), surface="parallel",
                         rtol=1e-10, atol=1e-13)
    ref = np.array([float(ds0[k][-1]) for k in keys])
    scale = np.array([1.0, init["h_m"], init["h_m"], 1.0, 1.0, 1.0])
    errs, steps = [], []
    for dx in (0.01, 0.005, 0.0025):
        nx = 4
        x = (np.arange(nx) + 0.5) * dx
        f = {k: np.full(nx, float(init[k])) for k in keys}
        with __import__("warnings").catch_warnings():
            __import__("warnings").simplefilter("ignore")
            ds = solver1d.solve(P, x, np.zeros(nx), f, bc=("periodic", "periodic"), t_end=t_end,
                                times=np.array([0.0, t_end]))
        st_ = np.array([ds[k].values[-1] for k in keys])          # (6, nx)
        assert np.ptp(st_, axis=1).max() < 1e-13                  # stays uniform
        errs.append(np.max(np.abs(st_[:, 0] - ref) / scale))
        steps.append(int(ds.attrs["n_steps"]))
    ratios = [errs[i] / errs[i + 1] for i in range(2)]
    print("solver1d vs 0D: steps", steps, "errors", ["%.2e" % e for e in errs], "ratios",
          ["%.2f" % r for r in ratios])
    assert all(r > 1.6 for r in ratios) and errs[-1] < 2e-2


# ------------------------------------------------------------------ dilatancy details
@pytest.mark.parametrize("closure", ["A52", "A53", "B", "C"])
def test_implicit_phi_never_crosses_equilibrium(closure):
    """Huge dt: phi' lies between phi and the equilibrium (Phi(phi') has the sign of Phi(phi)
    or vanishes), both for dilation and compaction, and 0 < phi' < 1."""
    P = make_params(closure=closure, K=5.0, K_p=1e-2, delta_deg=0.0, rho_f=1000.0)
    for phi0 in (0.3, 0.5, 0.62, 0.7):
        col = to_conserved(phi0, 0.1, 1.0, 3.0, 3.0, 3.0)
        U = np.repeat(col[:, None], 5, axis=1)
        r0 = closure_state(phi0, 0.1, 3.0, 0.0, 0.0, P)[0]
        run_step(U, P, 10.0)
        phi1 = U[0, NG] / (U[0, NG] + U[1, NG])
        r1 = closure_state(phi1, U[0, NG] + U[1, NG], 3.0, 0.0, 0.0, P)[0]
        assert 0.0 < phi1 < 1.0 and r0 * r1 >= -1e-12 * abs(r0)
        assert (phi1 - phi0) * r0 <= 0.0


def test_dry_and_thin_cells():
    """Cells with h_m <= h_dry or h_f = 0 next to wet ones: finite, n_a = n + min(h_f, 0)
    >= 0, no dilatancy in dry cells, momentum kept (dry mixture momentum goes to the fluid
    above it)."""
    P = make_params(closure="C", h_dry=1e-8)._replace(tan_delta=-1e12)
    N = 12
    U = to_conserved(np.full(N, 0.55), np.r_[np.full(6, 0.1), np.full(6, 1e-9)],
                     np.r_[np.zeros(3), np.full(9, 0.05)], np.full(N, 1.0), np.full(N, 1.2),
                     np.full(N, 0.5))
    fill_periodic(U, NG)
    I = slice(NG, N - NG)
    M0 = momentum(U, P)[I].sum()
    U0 = U.copy()
    run_step(U, P, 1e-3)
    assert np.all(np.isfinite(U)) and np.all(U[1] + np.minimum(U[2], 0.0) >= 0)
    dry = (U0[0] + U0[1] <= P.h_dry)
    dry[:NG] = dry[-NG:] = False
    assert np.all(U[1, dry] == U0[1, dry]) and np.all(U[3, dry] == 0.0)
    assert abs(momentum(U, P)[I].sum() - M0) < 1e-13 * abs(M0)



@pytest.mark.parametrize("model", ["I", "II"])
def test_pore_flux_beside_a_film_keeps_its_velocity_bounded(model):
    """A film (h_m = 1e-8 m) between thick cells whose pore fluid slides past the grains
    (u - v = 0.5 m/s, weak drag, no friction): the face means of G = n (u - v) are set by
    the thick sides and, uncapped, move ~5e5 times the film's pore fluid in one step, so
    its pore velocity came out at 1e6 m/s. Capped at a quarter of the thinner side's pore
    fluid per face (line_layout.content_capped), the film's new u is a convex
    combination of the velocities involved; mass and momentum stay conserved."""
    P = make_params(closure="none", pressure_model=model, drag_law="constant",
                    beta_const=1.0, h_dry=1e-10)._replace(tan_delta=-1e12)
    N = 12
    h = np.full(N, 0.1)
    h[6] = 1e-8
    v = np.where(np.arange(N) < 6, 1.0, -1.0)
    U = to_conserved(np.full(N, 0.55), h, np.full(N, 0.05), v, v + 0.5, np.zeros(N))
    fill_periodic(U, NG)
    I = slice(NG, N - NG)
    m0, M0 = U[0, I].sum(), momentum(U, P)[I].sum()
    vol0 = U[:3, I].sum()
    run_step(U, P, 1e-2)
    u_film = U[4, 6] / U[1, 6]
    assert np.all(np.isfinite(U))
    assert -1.0 - 1e-12 <= u_film <= 1.5 + 1e-12      # within the velocities involved
    assert abs(U[0, I].sum() - m0) <= 1e-15 * m0
    assert abs(U[:3, I].sum() - vol0) <= 1e-14 * vol0
    assert abs(momentum(U, P)[I].sum() - M0) <= 1e-13 * np.abs(momentum(U, P)[I]).sum()


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(0, 40), min_size=1, max_size=8), st.booleans(),
       st.integers(0, 2**32 - 1))
def test_tridiagonal_systems_eliminated_together_equal_one_at_a_time(sizes, two, seed):
    """coupling.thomas_lockstep (the line passes' G systems stepped together,
    line_solve._group) gives every system bit for bit what thomas gives it alone, for
    systems of different sizes (0: none, left untouched), and x solves the system (SPD,
    diagonally dominant like stage A's: residual <= 1e-12 of |r|)."""
    from dilaflow.numerics.sources.coupling import thomas, thomas_lockstep
    rng = np.random.default_rng(seed)
    G, n = len(sizes), 41
    T = np.full((G + 2, 7, n), np.nan)                 # sets 1 .. G used (s = 1)
    for g, m in enumerate(sizes):
        off = rng.uniform(-1.0, 1.0, (2, m))
        if m:                                          # lo[0], up[m-1]: not entries
            off[0, 0] = off[1, m - 1] = 0.0
        T[1 + g, 0, :m], T[1 + g, 2, :m] = off[0], off[1]
        T[1 + g, 1, :m] = 2.5 + rng.uniform(0.0, 3.0, m)
        T[1 + g, 3, :m], T[1 + g, 5, :m] = rng.normal(size=(2, m))
    A = T.copy()
    nn = np.zeros(G + 2, dtype=np.int64)
    nn[1:G + 1] = sizes
    thomas_lockstep(T, 1, G, nn, two)
    for g, m in enumerate(sizes):
        a = A[1 + g].copy()
        if m:
            thomas(a[0, :m], a[1, :m], a[2, :m], a[3, :m], a[4, :m], a[5, :m], a[6, :m], two)
        rows = [4, 6] if two else [4]
        assert np.array_equal(T[1 + g, rows], a[rows], equal_nan=True), (g, m)
        if m == 0:                                     # untouched
            assert np.array_equal(T[1 + g], A[1 + g], equal_nan=True)
            continue
        lo, di, up = A[1 + g, 0, :m], A[1 + g, 1, :m], A[1 + g, 2, :m]
        for xr, rr in zip(rows, [3, 5]):
            x, r = T[1 + g, xr, :m], A[1 + g, rr, :m]
            Ax = di * x
            Ax[1:] += lo[1:] * x[:-1]
            Ax[:-1] += up[:-1] * x[1:]
            assert np.max(np.abs(Ax - r)) <= 1e-12 * max(1.0, np.max(np.abs(r)))
    assert np.isnan(T[0]).all() and np.isnan(T[G + 1]).all()   # other sets untouched
