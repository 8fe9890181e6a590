"""Integration tests of solver1d with the real source step (kernels/sources.py): exact
dam breaks, smooth-order, well-balance, conservation, limits, random states, the
hyperbolicity warning, checkpoint/restart."""
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from scipy.optimize import brentq

from dilaflow import solver1d
from dilaflow.params import make_params

NONE = dict(closure="none", delta_deg=0.0, K=0.0, h_dry=1e-10)


def grid(nx, L, x0=0.0):
    return x0 + (np.arange(nx) + 0.5) * L / nx


def fields(nx, **kw):
    f = {k: np.zeros(nx) for k in ("phi", "h_m", "h_f", "v", "u", "u_f")}
    f.update({k: np.broadcast_to(np.asarray(v, float), (nx,)).copy() for k, v in kw.items()})
    return f


# ---------------------------------------------------------------- exact solutions
def _wave_fn(h, hk, g):
    """Toro's f_K: rarefaction (h <= hk) or shock branch of the SWE Riemann problem."""
    if h <= hk:
        return 2.0 * (np.sqrt(g * h) - np.sqrt(g * hk))
    return (h - hk) * np.sqrt(0.5 * g * (h + hk) / (h * hk))


def ritter(hL, g, xi):
    """Dam break on a dry bed (Ritter 1892) at xi = x/t, still water on the left."""
    c = np.sqrt(g * hL)
    return np.where(xi < -c, hL, np.where(xi < 2 * c, (2 * c - xi) ** 2 / (9 * g), 0.0))


def stoker(hL, hR, g, xi):
    """Dam break on a wet bed (Stoker 1957): rarefaction, middle state, shock."""
    hs = brentq(lambda h: _wave_fn(h, hL, g) + _wave_fn(h, hR, g), 1e-12, hL)
    cL, cs = np.sqrt(g * hL), np.sqrt(g * hs)
    us = 2.0 * (cL - cs)
    shock = hs * us / (hs - hR)                         # Rankine-Hugoniot (mass)
    fan = (2 * cL - xi) ** 2 / (9 * g)
    return np.where(xi < -cL, hL, np.where(xi < us - cs, fan, np.where(xi < shock, hs, hR)))


def l1(a, b, L):
    return float(np.mean(np.abs(a - b)) * L)


def rate(e):
    return float(np.log2(e[0] / e[1]))


# ---------------------------------------------------------------- phi = 0 limit
@pytest.mark.parametrize("hR,bound", [(0.0, 0.105), (0.5, 0.11)])
def test_dam_break_ritter_stoker(hR, bound):
    """Fluid only (h_m = 0): L1 error of h at t = 1 s below `bound` (m^2) at nx = 200 and
    first-order convergence (the solutions have a kink/front or a shock): rate >= 0.9."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, **NONE)
    L, T, errs = 20.0, 1.0, []
    for nx in (200, 400):
        x = grid(nx, L, -10.0)
        f = fields(nx, h_f=np.where(x < 0, 2.0, hR))
        ds = solver1d.solve(P, x, 0 * x, f, bc=("outflow", "outflow"), t_end=T, times=[T])
        exact = ritter(2.0, P.g_n, x / T) if hR == 0 else stoker(2.0, hR, P.g_n, x / T)
        errs.append(l1(ds.h_f[-1].values, exact, L))
    assert errs[0] < bound and rate(errs) > 0.9


def test_stoker_exact_is_consistent():
    """The exact solution itself: mass conservation of the self-similar profile."""
    xi = np.linspace(-10, 10, 200001)
    h = stoker(2.0, 0.5, 9.81, xi)
    mass = np.trapezoid(h - np.where(xi < 0, 2.0, 0.5), xi)
    assert abs(mass) < 1e-3


# ---------------------------------------------------------------- dry granular, Coulomb
def test_dry_granular_dam_break_inclined():
    """rho_f = 0, K = 0, Coulomb friction: Mangeney, Heinrich & Roche (2000), the Ritter
    solution in a frame accelerating at g (sin theta - cos theta tan delta)."""
    P = make_params(rho_s=2500.0, rho_f=0.0, theta_deg=35.0, delta_deg=25.0, closure="A52",
                    K=0.0, eta_f=0.0, h_dry=1e-10)
    a = P.g * (np.sin(P.theta) - np.cos(P.theta) * P.tan_delta)
    L, T, errs = 40.0, 1.0, []
    for nx in (200, 400):
        x = grid(nx, L, -20.0)
        f = fields(nx, phi=0.6, h_m=np.where(x < 0, 1.0, 0.0))
        ds = solver1d.solve(P, x, 0 * x, f, bc=("outflow", "outflow"), t_end=T, times=[T])
        exact = ritter(1.0, P.g_n, (x - 0.5 * a * T * T) / T)
        errs.append(l1(ds.h_m[-1].values, exact, L))
    assert errs[0] < 0.115 and rate(errs) > 0.9


# ---------------------------------------------------------------- smooth order
def test_second_order_smooth_two_layer():
    """phi ~ 1 (grains under fluid, two-layer SW), periodic smooth waves, t = 0.1 s before
    any shock: L1 errors against nx = 800 (cell averages) give order >= 1.8."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, drag_law="constant", beta_const=0.0, **NONE)
    sols = {}
    for nx in (50, 100, 200, 800):
        x = grid(nx, 1.0)
        s = np.sin(2 * np.pi * x)
        f = fields(nx, phi=1 - 1e-9, h_m=0.3 + 0.05 * s, h_f=0.4 - 0.03 * np.cos(2 * np.pi * x),
                   v=0.1 * s, u_f=0.2)
        ds = solver1d.solve(P, x, 0 * x, f, bc=("periodic", "periodic"), t_end=0.1,
                            times=[0.1], cfl=0.4)
        sols[nx] = np.array([ds.h_m[-1], ds.h_f[-1], ds.v[-1] * ds.h_m[-1],
                             ds.u_f[-1] * ds.h_f[-1]])
    errs = [np.abs(sols[n] - sols[800].reshape(4, n, -1).mean(axis=2)).mean(axis=1).sum()
            for n in (50, 100, 200)]
    assert rate(errs[:2]) >= 1.8 and rate(errs[1:]) >= 1.8


# ---------------------------------------------------------------- well-balance
def bumpy(x):
    return 0.3 * np.exp(-(x - 3) ** 2 / 0.3) + 0.8 * np.exp(-(x - 7) ** 2 / 0.2) \
        + 0.05 * np.sin(5 * x)


def test_lake_at_rest_inclined_with_island():
    """Fluid at rest (horizontal surface on a 10 deg plane) over an emerging bumpy bed,
    2 s with the real source step: |dh_f|, |u_f| <= 1e-12."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=10.0, closure="C", delta_deg=30.0,
                    h_dry=1e-10)
    x = grid(200, 10.0)
    b = bumpy(x)
    hf = np.maximum(0.6 + (x - 5.0) * np.tan(P.theta) - b, 0.0)
    assert np.sum(hf == 0) > 20
    ds = solver1d.solve(P, x, b, fields(200, h_f=hf), t_end=2.0, times=[0.0, 2.0])
    assert float(np.abs(ds.h_f[-1] - ds.h_f[0]).max()) <= 1e-12
    assert float(np.abs(ds.u_f[-1]).max()) <= 1e-12


def mass_at_rest(P, submerged):
    """A mound of grains on a bumpy 8 deg bed (below its Coulomb threshold, delta = 35 deg),
    optionally under a fluid at rest; returns (initial, final) datasets."""
    x = grid(100, 10.0)
    b = bumpy(x)
    hm = np.where(np.abs(x - 5) < 1.5, 0.2 * np.cos((x - 5) * np.pi / 3) ** 2, 0.0)
    hf = (1.5 + (x - 5.0) * np.tan(P.theta) - b - hm) if submerged else 0 * x
    ds = solver1d.solve(P, x, b, fields(100, phi=0.6, h_m=hm, h_f=hf), t_end=1.0,
                        times=[0.0, 1.0])
    return ds.isel(time=0), ds.isel(time=-1)


def assert_at_rest(d0, d1, tol=1e-12):
    assert np.array_equal(d1.h_m.values, d0.h_m.values)
    for name in ("h_f", "v", "u", "u_f"):
        assert float(np.abs(d1[name] - d0[name]).max()) <= tol, name


def test_dry_mass_at_rest_on_bumpy_slope():
    P = make_params(rho_s=2500.0, rho_f=0.0, theta_deg=8.0, delta_deg=35.0, closure="A52",
                    K=0.0, eta_f=0.0, h_dry=1e-10)
    assert_at_rest(*mass_at_rest(P, submerged=False))


@pytest.mark.xfail(strict=True, reason="source step: stage A (drag) hands part of the "
                   "transient grain impulse to the pore fluid before the Coulomb projection "
                   "stops the grains; u ~ 1e-4 m/s remains (reported to the sources engineer)")
def test_submerged_mass_at_rest_real_sources():
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=8.0, delta_deg=35.0, closure="C",
                    h_dry=1e-10)
    assert_at_rest(*mass_at_rest(P, submerged=True))


def coulomb_standin(U, b, dx, dt, ng, P, diag, rest):
    """Test stand-in for the source step: Coulomb projection of the grains only
    (T = tan delta (rho_s - rho_f) g' m), no drag, no dilatancy."""
    Ui = U[:, ng:-ng]
    impulse = P.rho_s * np.abs(Ui[3])
    stop = impulse <= dt * P.tan_delta * (P.rho_s - P.rho_f) * P.g_n * Ui[0]
    Ui[3] = np.where(stop, 0.0, Ui[3])
    diag[:] = 0.0
    rest[ng:-ng] = (Ui[3] == 0.0).astype(np.int8)


def test_submerged_mass_at_rest_transport(monkeypatch):
    """The transport's share of the well-balance: with a pure Coulomb stand-in for the source
    step the submerged mass, the pore fluid and the fluid stay at rest to 1e-12."""
    monkeypatch.setattr(solver1d, "load_source_step", lambda: coulomb_standin)
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=8.0, delta_deg=35.0, h_dry=1e-10)
    assert_at_rest(*mass_at_rest(P, submerged=True))


# ---------------------------------------------------------------- conservation
def test_conservation_closed_domain_real_sources():
    """Walls, bumpy bed, a collapsing dilatant mound under fluid (closure C, Model II):
    solid volume and total volume conserved to 1e-12 relative over 0.5 s."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, closure="C", delta_deg=20.0, h_dry=1e-10)
    x = grid(120, 1.0)
    b = 0.05 * np.sin(6 * x)
    hm = np.where(x < 0.3, 0.1, 0.0)
    f = fields(120, phi=0.55, h_m=hm, h_f=0.3 - b - hm)
    ds = solver1d.solve(P, x, b, f, t_end=0.5, times=[0.0, 0.25, 0.5])
    sv, fv = ds.solid_volume.values, ds.fluid_volume.values
    assert np.max(np.abs(sv - sv[0])) <= 1e-12 * sv[0]
    assert np.max(np.abs(sv + fv - sv[0] - fv[0])) <= 1e-12 * (sv[0] + fv[0])
    assert float(ds.speed_max.max()) > 1e-3                      # it did move


def test_momentum_conservation_periodic_flat():
    """Flat periodic bed, no friction (delta = 0, K = 0, closure none): total momentum
    rho_s m v + rho_f (n u + h_f u_f) conserved to 1e-12 (drag and exchange are internal)."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, **NONE)
    rng = np.random.default_rng(2)
    nx = 64
    x = grid(nx, 1.0)
    f = fields(nx, phi=rng.uniform(0.5, 0.6, nx), h_m=rng.uniform(0.05, 0.1, nx),
               h_f=rng.uniform(0.1, 0.2, nx), v=rng.normal(0, 0.1, nx),
               u=rng.normal(0, 0.1, nx), u_f=rng.normal(0, 0.1, nx))
    m0 = lambda U: np.sum(P.rho_s * U[3] + P.rho_f * (U[4] + U[5]))   # noqa: E731
    U0 = solver1d.initial_state(solver1d.Grid(P, x, 0 * x, ("periodic",) * 2), f)
    U, _ = solver1d.run_steps(P, x, 0 * x, f, bc=("periodic", "periodic"), nsteps=100)
    scale = np.sum(np.abs(P.rho_s * U0[3]) + np.abs(P.rho_f * U0[4]) + np.abs(P.rho_f * U0[5]))
    assert abs(m0(U) - m0(U0)) <= 1e-12 * scale
