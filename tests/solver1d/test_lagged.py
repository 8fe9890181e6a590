"""The splitting "lagged" (numerics/splitting.py, docs/convergence.md "The lagged source
impulse"): the Lie step with the transport on the state that carries half of the last
source step's impulse.

- the kernels: lag_in then lag_out leave the volumes bit for bit and the momenta to
  round-off; lag_in leaves a cell whose grains slide fast against the impulse; lag_keep
  keeps nothing in a dry mixture nor on a thin upper layer's row;
- a collapse with walls conserves the grain and fluid volumes to round-off, and a column
  that friction holds stays exactly at rest (v == 0.0 at every output);
- the step-by-step Python loop (solver1d._Stepper) equals the compiled loop to round-off
  (as with the Lie step: 60 steps of the dense column, 1e-12 relative);
- a restart continues with the kept impulse: bit-identical to the uninterrupted run;
- a y-invariant 2D run equals the 1D run, and the 2D release redo on the box of the
  released cells equals the redo of the whole grid (the impulse with the transport
  boxes);
- the case file's default where the grains dilate, "lie" where nothing dilates."""
import warnings

import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.numerics import reductions as dg
from dilaflow.numerics import splitting as sp
from dilaflow.solvers import solver1d, solver2d
from dilaflow.solvers.record1d import NG
from dilaflow.validation import constants, rondon

pytestmark = pytest.mark.filterwarnings(
    "ignore::dilaflow.solvers.solver1d.HyperbolicityWarning")


def dense(nx, t_end, n_out=5, **kw):
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", nx)
    return solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t_end,
                          times=np.linspace(0.0, t_end, n_out), shear_passes=12,
                          splitting="lagged", **kw)


# ---------------------------------------------------------------- kernels
def test_lag_in_out_touch_only_the_momenta():
    rng = np.random.default_rng(3)
    U = rng.uniform(0.01, 0.1, (6, 40))
    U[3:] = rng.normal(0.0, 0.05, (3, 40))
    J = rng.choice([-1.0, 1.0], (6, 40)) * rng.uniform(50.0, 300.0, (6, 40))   # |w J| > |m v|
    inner = np.zeros(40, dtype=np.int8)
    inner[NG:-NG] = 1
    app = np.zeros_like(U)
    U0 = U.copy()
    sp.lag_in(U, J, app, inner, 0.5 * 1e-3)
    assert np.array_equal(U[:3], U0[:3])
    assert np.array_equal(U[:, :NG], U0[:, :NG]) and np.array_equal(U[:, -NG:], U0[:, -NG:])
    np.testing.assert_allclose(U[3:, NG:-NG] - U0[3:, NG:-NG], 0.5e-3 * J[3:, NG:-NG],
                               rtol=1e-12, atol=1e-18)
    sp.lag_out(U, app)
    assert np.array_equal(U[:3], U0[:3])
    assert np.max(np.abs(U - U0)) <= 1e-16


def test_lag_in_acts_only_where_the_impulse_matters():
    """A cell whose grains slide fast against the half step's impulse (|w J_mv| below a
    tenth of |m v|) is left as it is (the Lie step); a slow one and one at rest take the
    impulse on every momentum row."""
    U = np.zeros((6, 7))
    U[0], U[1], U[2] = 0.03, 0.02, 0.05
    U[3, 2:5] = 0.03 * np.array([1.0, 1e-3, 0.0])          # fast, slow, at rest
    U[4, 2:5] = 0.02 * np.array([1.0, 1e-3, 0.0])
    J = np.zeros_like(U)
    J[3:, 2:5] = -0.5                                       # w J_mv = -2.5e-4
    inner = np.array([0, 0, 1, 1, 1, 0, 0], dtype=np.int8)
    app, U0 = np.zeros_like(U), U.copy()
    sp.lag_in(U, J, app, inner, 5e-4)
    assert np.all(U[:, 2] == U0[:, 2]) and np.all(app[:, 2] == 0.0)
    assert np.all(app[3:, 3:5] == -2.5e-4) and np.all(U[3:, 3:5] == U0[3:, 3:5] - 2.5e-4)


def test_lag_keep_skips_dry_mixtures_and_thin_upper_layers():
    h_dry = 1e-6
    U0 = np.zeros((6, 8))
    U0[0], U0[1], U0[2] = 0.03, 0.02, 0.05
    U0[1, 3] = U0[0, 3] = 4e-7                     # a dry mixture (m + n <= h_dry)
    U0[2, 4] = 5e-7                                # a thin upper layer
    U = U0.copy()
    U[3:] += 1e-4
    J = np.full_like(U, np.nan)
    inner = np.array([0, 0, 1, 1, 1, 1, 0, 0], dtype=np.int8)
    sp.lag_keep(J, U, U0, inner, 1e-3, h_dry)
    assert np.all(np.isnan(J[:3]))                  # the volume rows are not written
    want = np.zeros((3, 8))
    want[:, 2:6] = 0.1
    want[:, 3] = 0.0
    want[2, 4] = 0.0
    np.testing.assert_allclose(J[3:], want, rtol=1e-12, atol=0.0)


# ---------------------------------------------------------------- 1D runs
def test_collapse_conserves_the_volumes():
    ds = dense(60, 0.4)
    for v in ("solid_volume", "fluid_volume"):
        s = ds[v].values
        assert np.max(np.abs(s - s[0])) <= 1e-12 * abs(s[0])
    assert float(ds.v.values[-1].max()) > 0.0       # it still moves at 0.4 s


def column(tan_delta, phi, nx=60, T=1.0, nout=11, model="II", closure="A52", h_m=0.048):
    """A column (0.048 m over 6 cm, water to 0.1 m, walls, dx = 5 mm) on a flat bed:
    tests/solver1d/test_energy1d.py's collapse, run with splitting "lagged"."""
    P = make_params(rho_s=2500.0, rho_f=1010.0, closure=closure, pressure_model=model,
                    delta_deg=float(np.degrees(np.arctan(tan_delta))), K=1.92, eta_f=0.0121,
                    d=2.25e-4, h_dry=1e-6, phi_stat=0.6, delta_c=1e-4, p_ref=1000.0)
    x = (np.arange(nx) + 0.5) * 0.3 / nx
    hm = np.where(x < 0.06, h_m, 0.0)
    z = np.zeros(nx)
    f = dict(phi=phi + z, h_m=hm, h_f=0.1 - hm, v=z, u=z, u_f=z)
    return solver1d.solve(P, x, z, f, bc=("wall", "wall"), t_end=T,
                          times=np.linspace(0.0, T, nout), splitting="lagged")


def test_held_column_stays_exactly_at_rest():
    """Friction holds the column from the start (A52 at phi = phi_stat, tan delta = 3,
    Model II): v == 0.0 at every output, |u|, |u_f| <= 1e-12 m/s, |p_e_base| <= 1e-9 Pa
    (as with the Lie step, tests/solver1d/test_energy1d.py)."""
    ds = column(3.0, 0.6)
    assert float(ds.time[-1]) == 1.0
    assert np.all(ds.v.values == 0.0)
    assert float(np.abs(ds.u).max()) <= 1e-12
    assert float(np.abs(ds.u_f).max()) <= 1e-12
    assert float(np.abs(ds.p_e_base).max()) <= 1e-9


def test_energy_never_increases():
    """The loose column (closure C, Model II, delta = 22.27 deg) collapses; E(t_{k+1}) -
    E(t_k) <= 1e-10 E(0) for every output interval (every ~step), and the numerical
    dissipation -(E(t) - E(0)) - energy_dissipated(t) >= -1e-10 E(0)."""
    ds = column(np.tan(np.radians(22.27)), 0.55, closure="C", nout=201)
    E, D = ds.energy.values, ds.energy_dissipated.values
    assert np.all(np.isfinite(E)) and float(ds.speed_max.max()) > 0.05
    assert np.max(np.diff(E)) <= 1e-10 * abs(E[0])
    assert np.min(-(E - E[0]) - D) >= -1e-10 * abs(E[0])


def test_python_loop_equals_compiled_loop():
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", 40)
    U, t = solver1d.run_steps(P, x, b, f, bc=("wall", "wall"), nsteps=60,
                              shear_passes=12, splitting="lagged")
    ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t, times=[0.0, t],
                        shear_passes=12, splitting="lagged")
    assert ds.attrs["n_steps"] == 60
    prim = np.zeros((6, U.shape[1]))
    dg.primitive_rows(np.pad(U, ((0, 0), (NG, NG))), NG, P.h_dry, prim)
    for k, name in enumerate(("h_m", "h_f", "phi", "v", "u", "u_f")):
        scale = max(float(np.max(np.abs(prim[k]))), 1e-300)
        assert float(np.max(np.abs(ds[name].values[-1] - prim[k]))) <= 1e-12 * scale, name


def test_restart_continues_with_the_kept_impulse(tmp_path):
    """A run restarted from its checkpoint is bit-identical to the uninterrupted one
    (without the kept impulse in the checkpoint the first step after the restart would
    be a Lie step)."""
    ck = tmp_path / "run.ckpt.npz"
    full = dense(40, 0.3, 4, checkpoint=(ck, 0.2))
    with np.load(ck) as z:
        assert 0.2 <= float(z["t"]) < 0.3 and np.any(z["lag"] != 0.0)
    again = dense(40, 0.3, 4, restart=ck)
    assert full.attrs["n_steps"] == again.attrs["n_steps"]
    for name in full.variables:
        assert np.array_equal(full[name].values, again[name].values, equal_nan=True), name


# ---------------------------------------------------------------- 2D
def test_y_invariant_2d_equals_1d():
    """The dense column (nx = 40) tiled over 4 rows (walls), 0.3 s: the same step count
    and fields within 1e-10 relative of the 1D run (measured 3e-12 in v and u; the Lie
    step is bit-identical here: from the second step on, the 2D source step's output
    differs between the rows at the walls and the inner rows by ~1e-13 relative, from a
    y-invariant input without y-momentum, not traced further), y-velocities within 1e-12
    of the largest |v| (measured 1.3e-13; exactly 0 with the Lie step)."""
    P = rondon.params("dense", constants.load())
    nx, ny = 40, 4
    x, b, f1 = rondon.initial_fields("dense", nx)
    y = (np.arange(ny) + 0.5) * 1.25 * (x[1] - x[0])
    tile = lambda a: np.tile(a, (ny, 1))                               # noqa: E731
    z = np.zeros((ny, nx))
    f2 = dict(phi=tile(f1["phi"]), h_m=tile(f1["h_m"]), h_f=tile(f1["h_f"]), v_x=z, v_y=z,
              u_x=z, u_y=z, u_f_x=z, u_f_y=z)
    times = [0.0, 0.15, 0.3]
    kw = dict(t_end=0.3, times=times, cfl=0.45, shear_passes=12, splitting="lagged")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d1 = solver1d.solve(P, x, b, f1, bc=("wall", "wall"), **kw)
        d2 = solver2d.solve(P, x, y, tile(b), f2, bc=("wall",) * 4, **kw)
    assert d1.attrs["n_steps"] == d2.attrs["n_steps"]
    for n1, n2 in (("h_m", "h_m"), ("phi", "phi"), ("v", "v_x"), ("u", "u_x"),
                   ("p_e_base", "p_e_base")):
        want = d1[n1].values[:, None, :]
        scale = max(float(np.max(np.abs(want))), 1e-300)
        assert float(np.max(np.abs(d2[n2].values - want))) <= 1e-10 * scale, n1
    vmax = float(np.max(np.abs(d1.v.values)))
    for n in ("v_y", "u_y", "u_f_y"):
        assert float(np.max(np.abs(d2[n].values))) <= 1e-12 * vmax, n


def test_2d_redo_near_the_released_cells_equals_whole_grid(monkeypatch):
    """A granular column beside a grain-free puddle on a wavy slope (walls, 0.3 s, the
    set-up of tests/solver2d/test_solver2d_box.py's redo tests) with "lagged": the release
    redos that transport only around the released cells (the impulse taken off before
    the kept attempt's output fills the rest) give the outputs of redos that transport
    the whole grid, bit for bit."""
    from dilaflow.solvers import stepper2d
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0,
                    phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)
    nx, ny = 56, 48
    x, y = (np.arange(nx) + 0.5) * 2.8 / nx, (np.arange(ny) + 0.5) * 2.4 / ny
    X, Y = np.meshgrid(x, y)
    r, puddle = np.hypot(X - 1.3, Y - 1.2), np.hypot(X - 1.75, Y - 1.2) < 0.12
    f = {k: np.zeros((ny, nx)) for k in ("v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")}
    f.update(phi=np.where(puddle, 0.0, 0.58),
             h_m=np.where(r < 0.3, 0.12, np.where(puddle, 0.04, 0.0)),
             h_f=np.where(r < 0.33, 0.03, 0.0))
    b = 0.02 * np.sin(5.0 * X) * np.cos(4.0 * Y) - 0.05 * X
    kw = dict(bc=("wall",) * 4, t_end=0.3, times=[0.15, 0.3], splitting="lagged")
    boxes, changed = [], stepper2d.changed_box

    def spy(a, b_, ng, w):
        boxes.append(changed(a, b_, ng, w))
        return boxes[-1]
    monkeypatch.setattr(stepper2d, "changed_box", spy)
    a = solver2d.solve(P, x, y, b, dict(f), **kw)
    whole = (NG, ny + NG, NG, nx + NG)
    assert sum(bx != whole for bx in boxes) >= 10             # local redos did run
    monkeypatch.setattr(stepper2d.Stepper2D, "redo_box", lambda self, dt, rest: self.whole)
    c = solver2d.solve(P, x, y, b, dict(f), **kw)
    assert float(np.nanmax(np.hypot(a["v_x"], a["v_y"]))) > 0.05
    for name in a.variables:
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name


# ---------------------------------------------------------------- the case file
def test_case_default_by_variant(tmp_path):
    import tomli_w
    from case_data import valid
    from dilaflow import api
    case = valid(1)
    case["numerics"].update(t_end=0.05, output_times=[0.0, 0.05])
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    c = api.load_case(path)
    assert c.numerics.splitting == "lagged"
    ds = api.run(c)
    assert ds.attrs["splitting"] == "lagged"
    for limit in ("two_layer", "fernandez_nieto"):
        assert api.load_case(path, [f'physics.limit="{limit}"']).numerics.splitting == "lie"
    assert api.load_case(path, ['numerics.splitting="lie"']).numerics.splitting == "lie"
