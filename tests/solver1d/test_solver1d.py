"""Integration tests of solver1d with the real source step (numerics/sources/step.py): exact
dam breaks, smooth-order, well-balance, conservation, limits, random states, the
hyperbolicity warning, checkpoint/restart."""
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from scipy.optimize import brentq

from dilaflow.solvers import solver1d
from dilaflow.model.params import make_params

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
    # 0.1183: a released cell is unflagged and its step redone (docs/numerics.md §5); a
    # one-step start delay of the rest rule would offset the front (0.1074)
    assert errs[0] < 0.125 and rate(errs) > 0.9


# ---------------------------------------------------------------- smooth order
def test_second_order_smooth_two_layer():
    """phi ~ 1 (grains under fluid, two-layer SW), periodic smooth waves, t = 0.1 s before
    any shock: L1 errors against nx = 800 (cell averages) give order >= 1.8."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, drag_law="constant", beta_const=0.0, **NONE)
    sols = {}
    for nx in (50, 100, 200, 800):
        x = grid(nx, 1.0)
        s = np.sin(2 * np.pi * x)
        f = fields(nx, phi=1.0, h_m=0.3 + 0.05 * s, h_f=0.4 - 0.03 * np.cos(2 * np.pi * x),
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


@pytest.mark.parametrize("layer,velocity", [("h_f", "u_f"), ("h_m", "u")])
def test_lake_at_rest_inclined_with_island(layer, velocity):
    """Fluid at rest (horizontal surface on a 10 deg plane) over an emerging bumpy bed,
    2 s with the real source step, held in the upper layer or in the mixture layer as a
    grain-free mixture (phi = 0, the paper's limit 1): |dh|, |velocity| <= 1e-12 at every
    shore (the mixture's fluid-pressure force at an emerged face, flux.mixture_share)."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=10.0, closure="C", delta_deg=30.0,
                    h_dry=1e-10)
    x = grid(200, 10.0)
    b = bumpy(x)
    h = np.maximum(0.6 + (x - 5.0) * np.tan(P.theta) - b, 0.0)
    assert np.sum(h == 0) > 20 and np.sum(np.diff(h == 0) != 0) == 3     # 3 shores
    ds = solver1d.solve(P, x, b, fields(200, **{layer: h}), t_end=2.0, times=[0.0, 2.0])
    assert float(np.abs(ds[layer][-1] - ds[layer][0]).max()) <= 1e-12
    assert float(np.abs(ds[velocity][-1]).max()) <= 1e-12
    assert float(np.abs(ds.h_m[-1] + ds.h_f[-1] - h).max()) <= 1e-12


@pytest.mark.parametrize("layer,velocities", [("h_m", ("v", "u")), ("h_f", ("u_f",))])
def test_supercritical_film_on_an_incline_stays_uniform(layer, velocities):
    """A uniform film (1 cm at 0.72 m/s, Froude 2.3) down a 5 deg plane, zero-gradient ends,
    held in the mixture layer as a grain-free mixture (phi = 0) or in the upper layer: the
    exact solution stays uniform, h = h0 and u = u0 + g sin(theta) t, to 1e-12 over 5 s."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=5.0, closure="none", K=0.0,
                    delta_deg=0.0, h_dry=1e-10)
    nx, h0, u0, t = 100, 0.01, 0.72, 5.0
    f = fields(nx, **{layer: h0}, **{v: u0 for v in velocities})
    ds = solver1d.solve(P, grid(nx, 10.0), np.zeros(nx), f, bc=("outflow", "outflow"),
                        t_end=t, times=[0.0, t])
    assert float(np.abs(ds[layer][-1] - h0).max()) <= 1e-12 * h0
    exact = u0 + P.g_t * t
    for v in velocities:
        assert float(np.abs(ds[v][-1] - exact).max()) <= 1e-12 * exact, v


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


def test_submerged_mass_at_rest_real_sources():
    """Fluid at rest over a submerged mass at rest (closure C, Model II): 1e-12 over 1 s."""
    # p_ref, d: the constants this test was sized with (model.params.DEFAULTS differ)
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=8.0, delta_deg=35.0, closure="C",
                    h_dry=1e-10, p_ref=1000.0, d=2e-4)
    assert_at_rest(*mass_at_rest(P, submerged=True))


def coulomb_standin(U, b, dx, dt, ng, P, diag, rest, sc=None):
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


# ---------------------------------------------------------------- limits 2 and 3
LIMITS = {
    "fernandez_nieto": dict(closure="none", rigid_drag=True, K=0.0, delta_deg=20.0),
    "two_layer": dict(closure="none", K=0.0, delta_deg=20.0, drag_law="constant",
                      beta_const=0.0),
}


def limit_run(name, nx, phi):
    """Symmetric mound of mixture under fluid between walls, symmetric bump."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, h_dry=1e-10, **LIMITS[name])
    x = grid(nx, 2.0)
    b = 0.05 * np.exp(-(x - 1.0) ** 2 / 0.05)
    b = 0.5 * (b + b[::-1])                               # bitwise symmetric
    hm = np.where(np.abs(x - 1.0) < 0.3, 0.2, 0.0)
    f = fields(nx, phi=phi, h_m=hm, h_f=0.5 - b - hm)
    return solver1d.solve(P, x, b, f, t_end=0.4, times=[0.0, 0.4])


@pytest.mark.parametrize("name,phi", [("fernandez_nieto", 0.6), ("two_layer", 1 - 1e-9),
                                      ("two_layer", 1.0)])
def test_limit_symmetry_conservation_refinement(name, phi):
    """Limits 3 (rigid drag, Fernandez-Nieto et al. 2008) and 2 (phi ~ 1, two-layer SW):
    mirror symmetry (h_m to 1e-12 m, h_m v to 1e-12 max|h_m v|; the operation order is not
    mirrored, so round-off differs), solid and total volume to 1e-12, and the L1 distance to a
    nx = 800 reference halves at least 1.6x per refinement (100 -> 200 -> 400)."""
    ref = limit_run(name, 800, phi)
    errs = []
    for nx in (100, 200, 400):
        ds = limit_run(name, nx, phi)
        hm = ds.h_m[-1].values
        assert np.max(np.abs(hm - hm[::-1])) <= 1e-12
        q = hm * ds.v[-1].values
        assert np.max(np.abs(q + q[::-1])) <= 1e-12 * np.max(np.abs(q))
        sv, fv = ds.solid_volume.values, ds.fluid_volume.values
        assert abs(sv[-1] - sv[0]) <= 1e-12 * sv[0]
        assert abs(sv[-1] + fv[-1] - sv[0] - fv[0]) <= 1e-12 * (sv[0] + fv[0])
        coarse = ref.h_m[-1].values.reshape(nx, -1).mean(axis=1)
        errs.append(l1(hm, coarse, 2.0))
    assert errs[0] / errs[1] > 1.6 and errs[1] / errs[2] > 1.6
    assert float(ds.speed_max.max()) > 0.05          # the mound did collapse


# ---------------------------------------------------------------- random states
CLOSURES = ("A52", "A53", "B", "C")


@settings(max_examples=200, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2 ** 31 - 1), closure=st.sampled_from(CLOSURES),
       model=st.sampled_from(("I", "II")), theta=st.floats(0.0, 30.0),
       bc=st.sampled_from((("wall", "wall"), ("wall", "outflow"), ("periodic", "periodic"))),
       order=st.sampled_from((1, 2)))
def test_random_admissible_states(seed, closure, model, theta, bc, order):
    """50 steps from a random admissible state (dry patches of either layer, bumpy bed,
    velocities up to 1 m/s) with the real source step: finite, m, n >= 0 and the pore fluid
    n + min(h_f, 0) >= 0 (h_f < 0 where a column dilates below its surface), phi in (0,1)."""
    rng = np.random.default_rng(seed)
    nx = 16
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=theta, closure=closure,
                    pressure_model=model, delta_deg=25.0, K=2.0, h_dry=1e-8)
    x = grid(nx, 0.5)
    wet = rng.random((2, nx)) > 0.25
    f = fields(nx, phi=rng.uniform(0.45, 0.64, nx), h_m=rng.uniform(0.0, 0.05, nx) * wet[0],
               h_f=rng.uniform(0.0, 0.1, nx) * wet[1], v=rng.uniform(-1, 1, nx),
               u=rng.uniform(-1, 1, nx), u_f=rng.uniform(-1, 1, nx))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", solver1d.HyperbolicityWarning)
        U, _ = solver1d.run_steps(P, x, rng.uniform(0, 0.02, nx), f, bc=bc, nsteps=50,
                                  order=order)
    assert np.all(np.isfinite(U)) and U[:2].min() >= 0.0
    assert (U[1] + np.minimum(U[2], 0.0)).min() >= 0.0
    h = U[0] + U[1]
    wet = h > P.h_dry
    assert np.all(U[0][wet] > 0) and np.all(U[1][wet] > 0)     # 0 < phi < 1


def test_random_film_states_stay_finite_and_admissible():
    """200 random states of thin films beside thick cells: thicknesses of either layer
    log-uniform in 1e-8 .. 1e-1 m (h_dry = 1e-8), a quarter of the cells grain-free (phi =
    0), velocities up to 1 m/s, all closures and both models, 50 steps: finite, h >= 0,
    0 < phi < 1 where wet (h_f >= -n: n_a >= 0), and no velocity above 5 m/s in any layer
    thicker than h_dry (measured: 2.3 m/s; bench/film_speeds.py). What keeps them so: the
    blocked-interface contact bound and the pore-flux cap (docs/numerics.md §5,
    docs/sources.md step 6), stage A's Phi-parts at the dilated state's rate and the share
    of a face's Phi-force beside a film (docs/sources.md step 4)."""
    worst = 0.0
    for seed in range(200):
        rng = np.random.default_rng(seed)
        nx = 16
        P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=float(rng.uniform(0, 30)),
                        closure=CLOSURES[seed % 4], pressure_model=("I", "II")[seed // 4 % 2],
                        delta_deg=25.0, K=2.0, h_dry=1e-8)
        x = grid(nx, 0.5)
        wet = rng.random((2, nx)) > 0.25
        f = fields(nx, h_m=10 ** rng.uniform(-8, -1, nx) * wet[0],
                   h_f=10 ** rng.uniform(-8, -1, nx) * wet[1],
                   phi=np.where(rng.random(nx) < 0.25, 0.0, rng.uniform(0.45, 0.64, nx)),
                   v=rng.uniform(-1, 1, nx), u=rng.uniform(-1, 1, nx), u_f=rng.uniform(-1, 1, nx))
        bc = (("wall", "wall"), ("wall", "outflow"), ("periodic", "periodic"))[seed % 3]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", solver1d.HyperbolicityWarning)
            U, _ = solver1d.run_steps(P, x, rng.uniform(0, 0.02, nx), f, bc=bc, nsteps=50,
                                      order=1 + seed % 2)
        assert np.all(np.isfinite(U)) and U[:2].min() >= 0.0, seed
        assert (U[1] + np.minimum(U[2], 0.0)).min() >= 0.0, seed       # n_a >= 0
        h = U[0] + U[1]
        wet = h > P.h_dry
        assert np.all(U[0][wet] >= 0) and np.all(U[1][wet] > 0), seed   # 0 <= phi < 1
        unsat = U[2] < 0.0          # the pore fluid n_a, its momentum n u + h_f u_f there
        na, qa = np.where(unsat, U[1] + U[2], U[1]), np.where(unsat, U[4] + U[5], U[4])
        for q, d in ((U[3], U[0]), (qa, na), (U[5], np.maximum(U[2], 0.0))):
            thick = d > P.h_dry
            worst = max(worst, float(np.abs(q[thick] / d[thick]).max(initial=0.0)))
    assert 0.0 < worst <= 5.0


# ---------------------------------------------------------------- hyperbolicity warning
@pytest.mark.parametrize("du,expect", [(3.0, True), (0.5, False)])
def test_hyperbolicity_warning(du, expect):
    """h_m = h_f = 0.5 m, phi = 0.6: the two-layer system (mixture density) loses real
    internal eigenvalues near |v - u_f| ~ 2.2 m/s; the warning names time and place."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, **NONE)
    x = grid(40, 4.0)
    f = fields(40, phi=0.6, h_m=0.5, h_f=0.5, u_f=du)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        ds = solver1d.solve(P, x, 0 * x, f, bc=("periodic", "periodic"), t_end=0.05,
                            times=[0.05])
    hyp = [w for w in rec if issubclass(w.category, solver1d.HyperbolicityWarning)]
    assert (len(hyp) == 1) == expect and (ds.attrs["hyperbolicity_lost_steps"] > 0) == expect
    if expect:
        assert "t = " in str(hyp[0].message) and "x = " in str(hyp[0].message)


# ---------------------------------------------------------------- checkpoint / restart
def test_checkpoint_restart_bit_identical(tmp_path):
    """A run restarted from its last checkpoint gives a bit-identical dataset."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, closure="C", delta_deg=20.0, h_dry=1e-10)
    x = grid(80, 1.0)
    hm = np.where(x < 0.3, 0.1, 0.0)
    f = fields(80, phi=0.58, h_m=hm, h_f=0.3 - hm)
    kw = dict(bc=("wall", "outflow"), t_end=0.3, times=np.linspace(0, 0.3, 7))
    ck = tmp_path / "run.ckpt.npz"
    full = solver1d.solve(P, x, 0 * x, f, checkpoint=(ck, 0.1), **kw)
    with np.load(ck) as z:
        t_ck = float(z["t"])
    assert 0.2 <= t_ck < 0.3
    again = solver1d.solve(P, x, 0 * x, f, restart=ck, **kw)
    for name in full.variables:
        assert np.array_equal(full[name].values, again[name].values, equal_nan=True), name
    assert full.attrs["n_steps"] == again.attrs["n_steps"]
    with pytest.raises(ValueError, match="different settings"):
        solver1d.solve(P, x, 0 * x, f, restart=ck, **{**kw, "t_end": 0.4})


def test_restart_continues_only_the_same_reconstruction(tmp_path):
    """A checkpoint of a "thickness" run restarts bit for bit with "thickness" and is
    refused with "surfaces", naming the setting; one without the entry (written before the
    setting existed) ran "surfaces"."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, closure="C", delta_deg=20.0, h_dry=1e-10)
    x = grid(40, 1.0)
    hm = np.where(x < 0.3, 0.1, 0.0)
    f = fields(40, phi=0.58, h_m=hm, h_f=0.3 - hm)
    kw = dict(bc=("wall", "outflow"), t_end=0.2, times=np.linspace(0, 0.2, 3))
    ck = tmp_path / "run.ckpt.npz"
    full = solver1d.solve(P, x, 0.1 * x, f, checkpoint=(ck, 0.1), reconstruction="thickness",
                          **kw)
    assert full.attrs["reconstruction"] == "thickness"
    with np.load(ck) as z:
        assert str(z["fp_reconstruction"]) == "thickness"
        stored = {k: z[k] for k in z.files if k != "fp_reconstruction"}
    again = solver1d.solve(P, x, 0.1 * x, f, restart=ck, reconstruction="thickness", **kw)
    for name in full.variables:
        assert np.array_equal(full[name].values, again[name].values, equal_nan=True), name
    with pytest.raises(ValueError) as info:
        solver1d.solve(P, x, 0.1 * x, f, restart=ck, **kw)
    assert str(info.value) == (f"{ck}: checkpoint written with different settings: "
                               "reconstruction (thickness in the checkpoint, surfaces now)")
    old = tmp_path / "old.ckpt.npz"
    np.savez(old, **stored)
    with pytest.raises(ValueError, match=r"reconstruction \(surfaces in the checkpoint, "
                                         r"thickness now\)"):
        solver1d.solve(P, x, 0.1 * x, f, restart=old, reconstruction="thickness", **kw)
    assert solver1d.solve(P, x, 0.1 * x, f, restart=old, **kw).attrs[
        "reconstruction"] == "surfaces"
    with pytest.raises(ValueError, match="reconstruction='foo': must be one of 'surfaces', "
                                         "'thickness'"):
        solver1d.solve(P, x, 0.1 * x, f, reconstruction="foo", **kw)
