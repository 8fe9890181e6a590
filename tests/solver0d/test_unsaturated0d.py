"""Uniform layer with no fluid above (h_f <= 0, docs/model.md §11): a column saturated to its
surface or below it, integrated through every change of sign of h_f."""
import math

import numpy as np
import pytest

from dilaflow.solvers import solver0d
from dilaflow.model.params import make_params

G = 9.81
# a sand-water layer on a 30 degree slope, no fluid above (subaerial debris-flow set-up)
SUB = dict(rho_s=2650.0, rho_f=1000.0, theta_deg=30.0, delta_deg=25.0, closure="C",
           pressure_model="II", K_p=1e-3, eta_f=1e-3, d=1.6e-4, p_ref=100.0, phi_ref=0.58,
           lam=0.02)
H_M = 0.05


def layer(phi, h_f=0.0, v=0.0, u=None):
    return dict(phi=phi, h_m=H_M, h_f=h_f, v=v, u=v if u is None else u, u_f=0.0)


def run(kw, init, t_end, n=41, surface="parallel", **opt):
    P = make_params(**{**SUB, **kw})
    return solver0d.solve(P, init, t_end=t_end, times=np.linspace(0.0, t_end, n),
                          surface=surface, **opt)


def budget(ds):
    """max |E_0D(t) - E_0D(0) + dissipated(t)| relative to the energy scale."""
    E, Ed = ds.energy.values, ds.energy_dissipated.values
    scale = max(np.abs(E).max(), ds.work_driving.values.max(), 1e-30)
    return np.abs(E - E[0] + Ed).max() / scale


# ------------------------------------------------------------------ Iverson's contrast
def test_dense_layer_sucks_its_pores_dry_and_is_held_back():
    """Dense, saturated to its surface: it dilates, its water table drops into the column
    (h_f < 0), p_e < 0, and it is far slower than the same layer without dilatancy."""
    dense = run({}, layer(0.62), 2.0)
    off = run({"K_p": 0.0}, layer(0.62), 2.0)
    moving = slice(1, None)
    assert np.all(np.diff(dense.phi.values) < 0.0)                   # dilation
    assert np.all(dense.h_f.values[moving] < 0.0)                    # unsaturated
    assert np.all(dense.s.values[moving] < dense.h_m.values[moving])
    assert np.all(dense.p_e_base.values[moving] < 0.0)               # suction
    assert np.all(off.h_f.values == 0.0) and np.all(off.p_e_base.values == 0.0)
    assert np.all(dense.v.values[moving] < 0.05 * off.v.values[moving])


def test_loose_layer_expels_fluid_on_top_and_runs_faster():
    """Loose, saturated to its surface: it contracts, free fluid appears on top (h_f > 0),
    p_e > 0 lowers the friction, and it outruns the same layer without dilatancy."""
    loose = run({}, layer(0.55), 2.0)
    off = run({"K_p": 0.0}, layer(0.55), 2.0)
    moving = slice(1, None)
    assert np.all(loose.h_f.values[moving] > 0.0)
    assert np.all(loose.s.values == loose.h_m.values)                # saturated throughout
    assert np.all(loose.p_e_base.values[moving] > 0.0)
    assert np.all(loose.v.values[moving] > off.v.values[moving])


def test_water_table_follows_the_volume_budget():
    """0D: the pore fluid present n_a = (1 - phi) s is constant while h_f < 0, and
    h_f = H - h_m: the drop of the water table is the dilatancy's volume change."""
    init = layer(0.62, h_f=-0.002)
    ds = run({}, init, 2.0)
    n_a0 = (1 - 0.62) * H_M - 0.002
    phi, s, h_m, h_f = (ds[k].values for k in ("phi", "s", "h_m", "h_f"))
    np.testing.assert_allclose((1 - phi) * s, n_a0, rtol=1e-12)
    np.testing.assert_allclose(h_f, H_M - 0.002 - h_m, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ds.water_table.values, s, rtol=0, atol=0)
    np.testing.assert_allclose(ds.fluid_volume.values, n_a0, rtol=1e-12)
    np.testing.assert_allclose(ds.solid_volume.values, 0.62 * H_M, rtol=1e-14)
    assert s[-1] < s[0] - 1e-4                                       # it dropped


# ------------------------------------------------------------------ sign changes
def test_dense_layer_drains_its_cover_and_runs_on():
    """A thin cover of fluid over a dilating layer is sucked in: h_f crosses 0 once and
    the run goes on below it (the model of §2-§8 alone stops there)."""
    ds = run({}, layer(0.62, h_f=2e-5), 2.0, n=81, rtol=1e-9, atol=1e-14)
    h_f = ds.h_f.values
    assert h_f[0] > 0.0 and h_f[-1] < 0.0
    assert np.count_nonzero(np.diff(np.sign(h_f)) != 0) == 1
    assert budget(ds) < 1e-7
    assert np.all(ds.dissipation.values <= 0.0)                      # Model (II) + (C)
    assert np.all(np.diff(ds.energy_dissipated.values) >= 0.0)


@pytest.mark.parametrize("phi0", [0.62, 0.55])
def test_runs_starting_on_either_side_of_zero_differ_by_order_eps(phi0):
    """Continuity in h_f = 0: h_f(0) = +eps and -eps give answers O(eps) apart."""
    diffs = []
    for eps in (1e-6 * H_M, 1e-8 * H_M):
        a = run({}, layer(phi0, h_f=eps), 1.0, rtol=1e-11, atol=1e-15)
        b = run({}, layer(phi0, h_f=-eps), 1.0, rtol=1e-11, atol=1e-15)
        d = max(np.abs(a[k].values - b[k].values).max() / (np.abs(a[k].values).max() + 1e-30)
                for k in ("v", "phi", "p_e_base", "h_m"))
        diffs.append(d)
    assert diffs[0] < 1e-3
    assert diffs[1] < 0.05 * diffs[0] + 1e-9                           # shrinks with eps


@pytest.mark.parametrize("model", ["I", "II"])
@pytest.mark.parametrize("closure,extra", [("A52", dict(K=1.0, K_2=0.5)),
                                           ("A53", dict(K=2.0)), ("B", dict(K=2.0)),
                                           ("C", {})])
def test_energy_budget_closes_on_the_unsaturated_side(closure, extra, model):
    """d_t E_0D = R through h_f < 0 for every closure (0D: every closure dissipates)."""
    kw = dict(closure=closure, pressure_model=model, **extra)
    ds = run(kw, layer(0.6, h_f=-0.003, v=0.05), 1.0, rtol=1e-9, atol=1e-14)
    assert np.any(ds.h_f.values < 0.0)
    assert budget(ds) < 1e-7, (closure, model)
    assert np.all(ds.dissipation.values <= 1e-12 * np.abs(ds.energy.values).max())


# ------------------------------------------------------------------ limits
@pytest.mark.parametrize("surface", ["parallel", "horizontal"])
def test_fully_dry_column_equals_the_dry_limit(surface):
    """h_f = -(1 - phi) h_m (no fluid at all) is the rho_f = 0 model (limit 4)."""
    phi = 0.6
    dry_col = run({}, layer(phi, h_f=-(1 - phi) * H_M, v=0.3), 1.0, surface=surface)
    limit4 = run({"rho_f": 0.0}, layer(phi, h_f=0.0, v=0.3), 1.0, surface=surface)
    lith = 2650.0 * phi * G * H_M
    assert np.all(dry_col.s.values <= 1e-14 * H_M)                   # round-off of n + h_f
    assert np.all(np.abs(dry_col.p_e_base.values) <= 1e-12 * lith)
    for k in ("v", "phi", "h_m", "p_s_base", "Phi", "tan_delta_eff", "energy"):
        np.testing.assert_allclose(dry_col[k].values, limit4[k].values, rtol=1e-9,
                                   atol=1e-12 * np.abs(limit4[k].values).max(), err_msg=k)


def test_full_and_simplified_models_coincide_when_unsaturated():
    """Below the water table there is one fluid velocity: u_f = u in both models."""
    init = layer(0.6, h_f=-0.004, v=0.05, u=0.02)
    full = run({}, init, 0.5, rtol=1e-10, atol=1e-15)
    simp = run({"simplified": True}, init, 0.5, rtol=1e-10, atol=1e-15)
    assert np.all(full.h_f.values < 0.0)
    assert np.array_equal(full.u.values, full.u_f.values)
    for k in ("v", "u", "phi", "p_e_base"):
        np.testing.assert_allclose(full[k].values, simp[k].values, rtol=1e-9,
                                   atol=1e-12 * np.abs(full[k].values).max(), err_msg=k)


def test_inadmissible_state_is_refused():
    P = make_params(**SUB)
    with pytest.raises(ValueError, match="h_f >= -"):
        solver0d.solve(P, layer(0.6, h_f=-0.41 * H_M), t_end=1.0, times=[0.0, 1.0])


# ------------------------------------------------------------------ random states
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402


RANDOM_LAYER = dict(phi=st.floats(0.45, 0.66), sat=st.floats(0.0, 1.0),
                    cover=st.floats(0.0, 0.01), v=st.floats(-0.5, 0.5),
                    du=st.floats(-0.05, 0.05), closure=st.sampled_from(["A52", "A53", "B", "C"]),
                    model=st.sampled_from(["I", "II"]),
                    surface=st.sampled_from(["parallel", "horizontal"]))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**RANDOM_LAYER)
def test_random_states_of_both_signs_stay_admissible(phi, sat, cover, v, du, closure, model,
                                                     surface):
    """Random layers, unsaturated (a fraction sat of the pores filled) or under a cover of
    fluid: finite, admissible (0 < phi < 1, 0 <= s <= h_m, n_a constant), and the energy
    budget closes, for every closure and both models (12 layers; the slow twin below:
    100)."""
    random_layer_run(phi, sat, cover, v, du, closure, model, surface)


@pytest.mark.slow
@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**RANDOM_LAYER)
def test_random_states_of_both_signs_stay_admissible_many(phi, sat, cover, v, du, closure,
                                                          model, surface):
    random_layer_run(phi, sat, cover, v, du, closure, model, surface)


def random_layer_run(phi, sat, cover, v, du, closure, model, surface):
    h_f = cover if cover > 0.005 else -(1.0 - sat) * (1.0 - phi) * H_M
    kw = dict(closure=closure, pressure_model=model, K=2.0, K_2=0.5)
    ds = run(kw, dict(phi=phi, h_m=H_M, h_f=h_f, v=v, u=v + du, u_f=0.0), 0.3, n=13,
             surface=surface, rtol=1e-9, atol=1e-14)
    for k in ("h_m", "h_f", "s", "phi", "v", "u", "p_e_base", "energy"):
        assert np.all(np.isfinite(ds[k].values)), k
    phi_t, s, h_m = ds.phi.values, ds.s.values, ds.h_m.values
    assert np.all((phi_t > 0.0) & (phi_t < 1.0))
    assert np.all((s >= 0.0) & (s <= h_m))
    np.testing.assert_allclose(ds.fluid_volume.values, ds.fluid_volume.values[0],
                               rtol=1e-12, atol=1e-15 * H_M)
    assert budget(ds) < 1e-6
