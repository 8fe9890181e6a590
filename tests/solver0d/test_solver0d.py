"""Uniform-layer (0D) solver: physics behaviour, exact rest, energy budget, limits, analytics."""
import math
from pathlib import Path

import numpy as np
import pytest

from dilaflow.solvers import solver0d
from dilaflow.model.params import make_params

ROOT = Path(__file__).resolve().parents[2]
G = 9.81
# Pailha et al. (2008) setup with the example constants (examples/uniform_layer_*.toml)
PAILHA = dict(rho_s=2500.0, rho_f=1041.0, theta_deg=25.0, delta_deg=20.9, K=8.0, K_2=70.0,
              phi_stat=0.582, eta_f=0.096, closure="A52", pressure_model="II", d=1.6e-4,
              k_visc=7400.0, p_ref=20.0, phi_ref=0.58, lam=0.02, K_p=1e-3)


def layer(phi, v=0.0, h_m=4.9e-3, h_f=0.05, u=None, u_f=None):
    return dict(phi=phi, h_m=h_m, h_f=h_f, v=v, u=v if u is None else u,
                u_f=v if u_f is None else u_f)


def run(kw, init, t_end, n=101, **opt):
    P = make_params(**{**PAILHA, **kw})
    return solver0d.solve(P, init, t_end=t_end, times=np.linspace(0, t_end, n), **opt)


def p0_of(phi, kw=None, h_m=4.9e-3):
    """Hydrostatic basal solid pressure (rho_s - rho_f) phi g cos(theta) h_m."""
    kw = {**PAILHA, **(kw or {})}
    return (kw["rho_s"] - kw["rho_f"]) * phi * G * math.cos(math.radians(kw["theta_deg"])) * h_m


# ------------------------------------------------------------------------- behaviour
def test_dense_dilates_with_suction_and_is_slower_than_loose():
    loose = run({}, layer(0.562), 100.0)
    dense = run({}, layer(0.592), 100.0)
    moving = slice(1, None)
    assert np.all(np.diff(dense.phi.values) < 0)                 # dilation
    assert np.all(dense.p_e_base.values[moving] < 0)             # suction
    assert np.all(dense.v.values[moving] < 0.2 * loose.v.values[moving])
    # loose: contracts at first, positive excess pressure during the contraction
    k = int(np.argmax(loose.phi.values))
    assert k > 5 and loose.phi.values[k] > 0.562 + 1e-4
    assert np.all(loose.p_e_base.values[1:k] > 0)


def test_loose_layer_fluidizes_without_rate_regulation():
    """Loose layer, K_2 = 0 (phi_eq = phi_stat): the contraction drives p^e|b above the
    hydrostatic p0, p_s|b < 0, no friction: the layer runs at the viscous velocity F / k."""
    kw = dict(K=1.8, K_2=0.0)
    ds = run(kw, layer(0.562), 10.0)
    p0 = p0_of(0.562)                 # constant: (rho_s - rho_f) g' m, m = phi h_m
    fluidized = ds.p_s_base.values <= 0.0
    assert fluidized.sum() >= 20 and ds.p_e_base.values.max() > 5.0 * p0
    m = 0.562 * 4.9e-3
    v_visc = (2500.0 - 1041.0) * G * math.sin(math.radians(25.0)) * m / PAILHA["k_visc"]
    np.testing.assert_allclose(ds.v.values[fluidized], v_visc, rtol=1e-3)
    tan_delta = math.tan(math.radians(PAILHA["delta_deg"]))
    assert np.all(ds.tan_delta_eff.values[fluidized] < tan_delta)   # loose: reduced friction


# ------------------------------------------------------------------------- exact rest
def test_slope_below_friction_stops_in_finite_time_at_hydrostatic_equilibrium():
    ds = run(dict(theta_deg=15.0, delta_deg=25.0), layer(0.575, v=2e-3), 2.0, n=201)
    v, stuck = ds.v.values, ds.stuck.values
    k = int(np.argmax(stuck == 1))
    assert 0 < k < 150                                  # stops within the run
    assert np.all(v[:k] > 0) and np.all(v[k:] == 0.0) and np.all(stuck[k:] == 1)
    assert np.all(ds.p_e_base.values[k:] == 0.0)         # Phi = 0 at rest
    assert np.all(ds.phi.values[k:] == ds.phi.values[k])  # frozen
    assert abs(ds.u.values[-1]) < 1e-6 * 2e-3             # pore fluid relaxed (drag)
    assert ds.p_s_base.values[-1] == pytest.approx(p0_of(0.575, dict(theta_deg=15.0)),
                                                   rel=1e-12)   # hydrostatic, p0 = const


@pytest.mark.parametrize("surface", ["horizontal", "parallel"])
def test_mass_below_threshold_stays_exactly_at_rest(surface):
    # parallel: the seepage drag adds the pore fluid's downslope weight; still below T(v=0)
    seen = []
    ds = run(dict(theta_deg=10.0, delta_deg=25.0), layer(0.58), 10.0, surface=surface,
             progress=seen.append)
    assert seen and seen[-1] == 10.0 and all(np.diff(seen) >= 0)   # progress(t) reported
    assert np.all(ds.v.values == 0.0) and np.all(ds.stuck.values == 1)
    assert np.all(ds.h_m.values == 4.9e-3) and np.all(ds.phi.values == 0.58)
    assert np.all(ds.dissipation.values <= 0.0)


# ------------------------------------------------------------------------- energy
def budget_error(ds):
    """max |E(t) - E(0) + dissipated(t)| / scale, and the largest increase of E / scale."""
    E, Ed = ds.energy.values, ds.energy_dissipated.values
    scale = Ed[-1] + np.abs(ds.work_driving.values).max()
    return np.abs(E - E[0] + Ed).max() / scale, np.diff(E).max() / scale


CLOSURES = [("A52", {}), ("A53", dict(delta_c=1.6e-4, K=2.0)), ("B", dict(K=2.0)),
            ("C", dict(K_p=2e-3))]


@pytest.mark.parametrize("model", ["I", "II"])
@pytest.mark.parametrize("closure,extra", CLOSURES)
def test_energy_budget_closes_and_energy_decreases(closure, extra, model):
    kw = dict(closure=closure, pressure_model=model, **extra)
    errs = []
    for rtol in (1e-5, 1e-8):
        ds = run(kw, layer(0.57, v=2e-4), 20.0, n=41, rtol=rtol, atol=1e-14)
        err, rise = budget_error(ds)
        assert err <= 100 * rtol, (closure, model, rtol, err)
        assert rise <= 100 * rtol
        assert np.all(ds.dissipation.values <= 0.0)      # 0D: every closure dissipates
        errs.append(err)
    assert errs[1] < errs[0] or errs[1] < 1e-12


def test_energy_budget_with_moving_fluid_parallel_surface_and_stop():
    """Free-falling upper fluid (parallel surface), exchange V != 0, a stop event."""
    kw = dict(theta_deg=10.0, delta_deg=25.0, closure="C", K_p=2e-3)
    ds = run(kw, layer(0.57, v=3e-3, u=1e-3, u_f=-2e-3), 3.0, surface="parallel", rtol=1e-9,
             atol=1e-14)
    err, _ = budget_error(ds)
    assert err <= 1e-7
    assert ds.stuck.values[-1] == 1
    assert ds.u_f.values[-1] == pytest.approx(-2e-3 + G * math.sin(math.radians(10)) * 3.0,
                                              rel=1e-3)


# ------------------------------------------------------------------------- limits
def test_dry_limit_has_no_excess_pressure_and_models_coincide():
    dry = dict(rho_f=0.0, k_visc=0.0)
    a = run({**dry, "pressure_model": "I"}, layer(0.57, v=1e-3), 2.0)
    b = run({**dry, "pressure_model": "II"}, layer(0.57, v=1e-3), 2.0)
    assert np.all(a.p_e_base.values == 0.0)
    assert not np.all(a.Phi.values == 0.0)               # dilatancy is active
    for name in a.data_vars:
        assert np.array_equal(a[name].values, b[name].values), name


@pytest.mark.parametrize("variant", ["rigid", "simplified", "both"])
def test_rigid_drag_and_simplified_variants(variant):
    kw = dict(rigid_drag=variant in ("rigid", "both"),
              simplified=variant in ("simplified", "both"))
    ds = run(kw, layer(0.562, u=0.0, u_f=0.0), 30.0, n=61)
    if kw["rigid_drag"]:
        assert np.array_equal(ds.u.values, ds.v.values)
        assert np.all(ds.p_e_base.values == 0.0)          # limit 3: no excess pressure
    if kw["simplified"]:
        assert np.array_equal(ds.u.values, ds.u_f.values)
    assert ds.v.values[-1] > 0.0
    assert budget_error(ds)[0] <= 1e-6


# ------------------------------------------------------------------------- analytic
@pytest.mark.parametrize("theta,delta,v0", [(30.0, 20.0, 0.0), (10.0, 20.0, 0.5)])
def test_dry_coulomb_block_matches_exact_solution(theta, delta, v0):
    """rho_f = 0, K = 0: v = v0 + g (sin - cos tan delta) t until it stops (then 0 exactly)."""
    kw = dict(rho_f=0.0, K=0.0, k_visc=0.0, theta_deg=theta, delta_deg=delta)
    ds = run(kw, layer(0.6, v=v0), 1.0, n=51)
    a = G * (math.sin(math.radians(theta)) - math.cos(math.radians(theta))
             * math.tan(math.radians(delta)))
    exact = np.maximum(v0 + a * ds.time.values, 0.0) if a < 0 else v0 + a * ds.time.values
    np.testing.assert_allclose(ds.v.values, exact, rtol=1e-7, atol=1e-9)
    if a < 0:
        assert np.all(ds.v.values[ds.time.values > -v0 / a + 1e-6] == 0.0)


def test_drag_relaxation_matches_exact_exponential():
    """theta = 0, tan delta = 0, K = 0, constant beta: u - v decays as exp(-lam t)."""
    beta = 2e4
    kw = dict(theta_deg=0.0, delta_deg=0.0, K=0.0, k_visc=0.0, drag_law="constant",
              beta_const=beta)
    phi, h = 0.55, 4.9e-3
    ds = run(kw, layer(phi, h_m=h, v=0.0, u=1e-2, u_f=0.0), 1.0, n=51)
    ms, mf = 2500.0 * phi * h, 1041.0 * (1 - phi) * h
    lam = beta * h * (1 / ms + 1 / mf)
    w = 1e-2 * np.exp(-lam * ds.time.values)
    vcm = mf * 1e-2 / (ms + mf)
    np.testing.assert_allclose(ds.v.values, vcm - mf / (ms + mf) * w, rtol=1e-6, atol=1e-10)
    np.testing.assert_allclose(ds.u.values - ds.v.values, w, rtol=1e-6, atol=1e-10)
    assert np.all(ds.Phi.values == 0.0) and np.all(ds.p_e_base.values == 0.0)


# ------------------------------------------------------------------------- examples
@pytest.mark.parametrize("kind", ["loose", "dense"])
def test_pailha_examples_behave(kind):
    case = pytest.importorskip("dilaflow.case.load")
    c = case.load_case(ROOT / "examples" / f"uniform_layer_{kind}.toml")
    assert c.dimension == 0 and c.surface == "horizontal"
    ds = solver0d.solve(c.params, c.init, t_end=c.numerics.t_end, times=c.numerics.times,
                        surface=c.surface, rtol=c.numerics.rtol, atol=c.numerics.atol)
    t, vs, pe = ds.time.values, ds.v_surface.values, ds.p_e_base.values
    if kind == "loose":   # fast start: above 0.1 mm/s within 10 s, p_e > 0 early
        assert t[np.argmax(vs > 1e-4)] < 10.0 and pe[(t > 0) & (t < 30)].min() > 0.0
    else:   # creep below 0.02 mm/s (data: ~0.008 mm/s; the loose plateau is ~0.5 mm/s)
        assert vs[(t > 0) & (t < 60)].max() < 2e-5 and pe[(t > 0) & (t < 200)].max() < 0.0
        delay = t[np.argmax(vs > 1e-4)]
        assert 150.0 < delay < 400.0 and vs[-1] > 2e-4
