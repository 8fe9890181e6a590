"""Uniform layers without fluid above (h_f <= 0, docs/model.md §11) in a periodic 1D
domain (the transport of a uniform state is trivial: the source step does the physics),
against the 0D solver, and the same run y-invariant in 2D."""
import warnings

import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.solvers import solver0d, solver1d, solver2d
from sources1d_helpers import from_conserved, to_conserved, uniform_source_run

# a sand-water layer on a 30 degree slope, no fluid above (as tests/solver0d/test_unsaturated0d)
SUB = dict(rho_s=2650.0, rho_f=1000.0, theta_deg=30.0, delta_deg=25.0, closure="C",
           pressure_model="II", K_p=1e-3, eta_f=1e-3, d=1.6e-4, p_ref=100.0, phi_ref=0.58,
           lam=0.02)
H_M = 0.05
KEYS = ("phi", "h_m", "h_f", "v", "u", "u_f")
NX = 4


def layer(phi, h_f=0.0, v=0.0):
    return dict(phi=phi, h_m=H_M, h_f=h_f, v=v, u=v, u_f=v)


def run1d(kw, init, t_end, dx=0.01, n=21, cfl=0.45, passes=12):
    P = make_params(**{**SUB, **kw})
    x = (np.arange(NX) + 0.5) * dx
    f = {k: np.full(NX, float(init[k])) for k in KEYS}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solver1d.solve(P, x, np.zeros(NX), f, bc=("periodic", "periodic"),
                              t_end=t_end, times=np.linspace(0.0, t_end, n), cfl=cfl,
                              shear_passes=passes)


def cell(ds, k):
    """Field k of the first cell, after checking that the state stayed uniform (to 1e-10
    relative or 1e-13 absolute: the cyclic solve of stage A is not exactly
    translation-invariant; measured at 0.5 s with up to 12 coupled passes, dx = 0.01 to
    0.0025: v 5e-12, h_f 4.5e-13, h_m 1.9e-15 relative. While the 1D passes left the
    h_f u_f row unrestored, the cells of the dense layer under a drained cover drifted 3.3e-7
    apart in v where h_f crosses 0)."""
    a = ds[k].values
    assert np.ptp(a, axis=1).max() <= 1e-10 * np.abs(a).max() + 1e-13, k
    return a[:, 0]


def run0d(kw, init, t_end, n=21):
    P = make_params(**{**SUB, **kw})
    return solver0d.solve(P, init, t_end=t_end, times=np.linspace(0.0, t_end, n),
                          surface="parallel", rtol=1e-10, atol=1e-14)


# ------------------------------------------------------------------ Iverson's contrast
def test_dense_layer_lowers_its_water_table_and_is_held_back():
    """Dense, saturated to its surface: it dilates, its water table drops (h_f < 0),
    p_e < 0, and it is far slower than the same layer with the dilatancy off (K_p = 0:
    it stays at h_f = 0 and slides as a rigid block; its 0D run)."""
    dense = run1d({}, layer(0.62), 1.0)
    off = run0d({"K_p": 0.0}, layer(0.62), 1.0)
    mv = slice(1, None)
    assert np.all(np.diff(cell(dense, "phi")) < 0.0)
    assert np.all(cell(dense, "h_f")[mv] < 0.0)
    assert np.all(cell(dense, "p_e_base")[mv] < 0.0)
    assert np.all(off.h_f.values == 0.0)
    print("dense v(1 s) %.2e m/s, dilatancy off %.2e m/s"
          % (cell(dense, "v")[-1], off.v.values[-1]))
    assert np.all(cell(dense, "v")[mv] < 0.1 * off.v.values[mv])


def test_loose_layer_expels_fluid_on_top_and_runs_faster():
    """Loose, saturated to its surface: it contracts, free fluid appears on top
    (h_f > 0), p_e > 0, and it outruns the same layer with the dilatancy off."""
    loose = run1d({}, layer(0.55), 1.0)
    off = run0d({"K_p": 0.0}, layer(0.55), 1.0)
    mv = slice(1, None)
    assert np.all(cell(loose, "h_f")[mv] > 0.0)
    assert np.all(cell(loose, "p_e_base")[mv] > 0.0)
    print("loose v(1 s) %.2e m/s, dilatancy off %.2e m/s"
          % (cell(loose, "v")[-1], off.v.values[-1]))
    assert np.all(cell(loose, "v")[mv] > off.v.values[mv])


def test_water_table_drop_is_the_volume_budget():
    """m and the fluid n + h_f are kept, so h_f = H - h_m: the drop of the water table is
    the dilatancy's volume change h_m(phi) - h_m(phi_0) = m (1/phi - 1/phi_0), to
    round-off; the domain volumes are kept to round-off."""
    init = layer(0.62, h_f=-0.002)
    ds = run1d({}, init, 1.0)
    phi, h_m, h_f = cell(ds, "phi"), cell(ds, "h_m"), cell(ds, "h_f")
    m = 0.62 * H_M
    np.testing.assert_allclose(h_f - (-0.002), -(m / phi - m / 0.62), rtol=0, atol=2e-16)
    np.testing.assert_allclose(h_f + h_m, H_M - 0.002, rtol=0, atol=1e-15)   # 4e-16 measured
    assert h_f[-1] < -0.002 - 2e-5                                   # it dropped
    sv, fv = ds.solid_volume.values, ds.fluid_volume.values
    assert np.abs(sv / sv[0] - 1).max() < 1e-14 and np.abs(fv / fv[0] - 1).max() < 1e-14


# ------------------------------------------------------------------ against 0D
CASES_0D = {"dense": (0.62, 0.0, 0.0), "loose": (0.55, 0.0, 0.0),
            "dense, drained cover": (0.62, 2e-5, 0.0)}

@pytest.mark.slow
@pytest.mark.parametrize("name", CASES_0D)
def test_uniform_periodic_run_converges_to_0d(name):
    """The periodic uniform run against solver0d (same parameters, surface "parallel")
    at t = 0.5 s, dx = 0.01, 0.005, 0.0025 (dt ~ dx at the CFL number), up to 12 coupled
    passes (the case-file default where grains dilate). The error of phi, h_m, h_f (the
    water table) shrinks with dt at each refinement or is below 1e-5 at all three;
    measured (printed): dense 2.7e-6, 1.7e-6, 4.8e-7 (order 0.7, 1.8; below 1e-5, the
    level of the stick-slip steps of its creep), dense under a drained cover 2.1e-6,
    7.6e-7, 4.0e-7 (order 1.5, 0.9), loose 1.4e-5, 9.8e-6, 6.4e-6 (order 0.47,
    0.61: the upper layer that starts from h_f = 0 is not yet in the first-order range). The
    loose layer's speed error shrinks too (4.9e-4, 3.3e-4, 2.0e-4 relative); the dense
    layer creeps at 3e-4 m/s with stick-slip steps, whose speed is not compared."""
    phi0, hf0, v0 = CASES_0D[name]
    init, t_end = layer(phi0, h_f=hf0, v=v0), 0.5
    P = make_params(**SUB)
    d0 = solver0d.solve(P, init, t_end=t_end, times=np.array([0.0, t_end]),
                        surface="parallel", rtol=1e-11, atol=1e-15)
    ref = np.array([float(d0[k][-1]) for k in KEYS[:4]])
    scale = np.array([1.0, H_M, H_M, abs(ref[3])])
    errs, verrs, steps = [], [], []
    for dx in (0.01, 0.005, 0.0025):
        ds = run1d({}, init, t_end, dx=dx, n=2)
        st = np.array([cell(ds, k)[-1] for k in KEYS[:4]])
        e = np.abs(st - ref) / scale
        errs.append(e[:3].max())
        verrs.append(e[3])
        steps.append(int(ds.attrs["n_steps"]))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    print(name, "steps", steps, "errors (phi, h_m, h_f) vs 0D", ["%.2e" % e for e in errs],
          "orders", ["%.2f" % o for o in orders], "speed", ["%.2e" % e for e in verrs])
    assert errs[-1] < 1e-3
    assert np.all(orders > 0.4) or max(errs) < 1e-5, (errs, orders)
    if ref[3] > 0.1:
        assert verrs[0] > verrs[1] > verrs[2]


# ------------------------------------------------------------------ 2D y-invariant
@pytest.mark.parametrize("phi0, hf0, passes", [(0.62, 0.0, 1), (0.55, 0.0, 1),
                                               (0.62, 0.0, 12), (0.55, 0.0, 12),
                                               (0.62, 0.02, 12)])
def test_y_invariant_2d_equals_1d_bit_for_bit(phi0, hf0, passes):
    """The dense and the loose run (and the dense one under 2 cm of water) tiled over 4
    rows in a periodic 2D domain, with one pass of the source step and with up to 12
    coupled passes: every field equals 1D's bit for bit, the y-velocities are 0. (While
    the 1D passes left the h_f u_f row unrestored, the 1D run with passes was not the 2D
    one: at h_f = 0.02 m, 101 against 102 steps, h_m 5e-9 m apart.)"""
    ny = 4
    init = layer(phi0, h_f=hf0)
    d1 = run1d({}, init, 0.3, n=4, passes=passes)
    P = make_params(**SUB)
    dx = 0.01
    x = (np.arange(NX) + 0.5) * dx
    y = (np.arange(ny) + 0.5) * 1.25 * dx
    f = {k: np.full((ny, NX), float(init[k])) for k in ("phi", "h_m", "h_f")}
    for k in ("v", "u", "u_f"):
        f[k + "_x"] = np.full((ny, NX), float(init[k]))
        f[k + "_y"] = np.zeros((ny, NX))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d2 = solver2d.solve(P, x, y, np.zeros((ny, NX)), f, bc=("periodic",) * 4,
                            t_end=0.3, times=np.linspace(0.0, 0.3, 4), cfl=0.45,
                            shear_passes=passes)
    assert d1.attrs["n_steps"] == d2.attrs["n_steps"]
    if hf0 == 0.0:
        assert np.any(d1.h_f.values < 0.0) if phi0 > 0.6 else np.any(d1.h_f.values > 0.0)
    for n1, n2 in (("h_m", "h_m"), ("h_f", "h_f"), ("phi", "phi"), ("v", "v_x"),
                   ("u", "u_x"), ("u_f", "u_f_x"), ("p_e_base", "p_e_base"),
                   ("p_s_base", "p_s_base")):
        want = np.broadcast_to(d1[n1].values[:, None, :], d2[n2].shape)
        assert np.array_equal(d2[n2].values, want), n1
    for n in ("v_y", "u_y", "u_f_y"):
        assert np.all(d2[n].values == 0.0)


# ------------------------------------------------------------------ continuity at h_f = 0
@pytest.mark.parametrize("phi0", [0.62, 0.55])
def test_source_step_from_plus_and_minus_eps_differs_by_order_eps(phi0):
    """A uniform column starting at h_f = +eps and at -eps, 200 source steps of 2.5 ms
    with the downslope gravity (tests/sources1d_helpers.uniform_source_run, the 0D set-up
    of the source step): the runs differ by O(eps) (the difference shrinks with eps;
    measured, printed: dense 5.8e-3 -> 5.9e-5 for eps 5e-7 -> 5e-9 m, loose 0)."""
    P = make_params(**SUB)
    diffs = []
    for eps in (1e-5 * H_M, 1e-7 * H_M):
        a, b = (uniform_source_run(to_conserved(phi0, H_M, sg * eps, 0.0, 0.0, 0.0), 2.5e-3,
                                   200, P, P.g_t)[0] for sg in (1.0, -1.0))
        fa, fb = from_conserved(a.T), from_conserved(b.T)
        d = max(np.abs(fa[k] - fb[k]).max() / (np.abs(fa[k]).max() + 1e-30)
                for k in (0, 1, 3, 4))                          # phi, h_m, v, u
        diffs.append(d)
    print("phi0", phi0, "max rel. difference +eps/-eps:", ["%.2e" % d for d in diffs])
    assert diffs[0] < 1e-2
    assert diffs[1] <= 0.05 * diffs[0] + 1e-12


@pytest.mark.parametrize("phi0", [0.62, 0.55])
def test_solver1d_from_plus_and_minus_eps_differs_by_order_eps(phi0):
    """The same through solver1d (periodic, 4 cells): the runs differ by O(eps)."""
    diffs = []
    for eps in (1e-5 * H_M, 1e-7 * H_M):
        a = run1d({}, layer(phi0, h_f=eps), 0.5, passes=1)
        b = run1d({}, layer(phi0, h_f=-eps), 0.5, passes=1)
        d = max(np.abs(a[k].values - b[k].values).max() / (np.abs(a[k].values).max() + 1e-30)
                for k in ("v", "phi", "h_m"))
        diffs.append(d)
    print("phi0", phi0, "solver1d: max rel. difference +eps/-eps:",
          ["%.2e" % d for d in diffs])
    assert diffs[1] <= 0.05 * diffs[0] + 1e-12


# ------------------------------------------------------------------ energy
@pytest.mark.parametrize("phi0,hf0", [(0.62, 2e-5), (0.62, 0.0), (0.55, -1e-4), (0.55, 0.0)])
def test_energy_never_increases_through_sign_changes(phi0, hf0):
    """Model (II) + closure (C) on a horizontal bed, a layer launched at 1 m/s: h_f
    changes sign or leaves 0, and the energy of the run never increases beyond round-off
    (R <= 0 for every admissible state, docs/model.md §11.5)."""
    ds = run1d({"theta_deg": 0.0}, layer(phi0, h_f=hf0, v=1.0), 0.4, n=81)
    E = ds.energy.values
    hf = cell(ds, "h_f")
    if hf0 > 0.0:
        assert hf[-1] < 0.0
    elif hf0 < 0.0:
        assert hf[-1] > 0.0
    else:
        assert np.any(hf != 0.0)
    rise = np.diff(E).max() / np.abs(E).max()
    print("phi0 %.2f h_f0 %.0e: h_f %.2e .. %.2e, largest rise of E %.1e"
          % (phi0, hf0, hf.min(), hf.max(), rise))
    assert rise <= 1e-13
    assert np.all(ds.dissipation.values <= 1e-12 * np.abs(E).max())
