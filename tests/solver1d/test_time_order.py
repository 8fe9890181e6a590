"""Second order in time where the sources are smooth (numerics/splitting.py, issue 20):
splitting="strang2" is T(dt/2) S2(dt) T(dt/2) with S2(dt) = 2 S(dt/2) S(dt/2) - S(dt).

- a uniform sliding layer (1D periodic, no stick) against solver0d at rtol 1e-10:
  observed order in dt >= 1.8 with strang2, ~1 with Lie (Model II dilating, Model I
  contracting), and no step falls back;
- the fallback: a cell that the two paths end at rest in one and sliding in the other
  keeps the momenta of S(dt/2) S(dt/2) bit for bit, a smooth step is 2 S(dt/2) S(dt/2) -
  S(dt) bit for bit; an inadmissible or saturation-changing extrapolation is refused for
  the whole step (S(dt/2) S(dt/2)) and leaves the state as it was;
- a collapse with walls conserves the grain and fluid volumes to round-off and takes both
  paths;
- the option through the case file, the output attributes and the restart fingerprint."""
import warnings

import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.numerics import splitting as sp
from dilaflow.numerics.sources.step import NDIAG, source_step
from dilaflow.solvers import solver0d, solver1d
from dilaflow.solvers.record1d import CheckpointError
from sources1d_helpers import DILATING, STOPPING, fill_periodic, to_conserved

KEYS = ["phi", "h_m", "h_f", "v", "u", "u_f"]
CFLS = (0.4, 0.2, 0.1, 0.05)

# uniform layers that slide all the way (no stick), dilating or contracting
SLIDING = {
    "dilating (C, II)": DILATING,
    "contracting (A52, I)": (dict(theta_deg=25.0, delta_deg=15.0, closure="A52",
                                  pressure_model="I", d=1e-3),
                             dict(phi=0.52, h_m=0.05, h_f=0.02, v=0.5, u=0.5, u_f=0.5), 0.5),
}
# STOPPING (sources1d_helpers): a layer that decelerates and stops within the run


def reference(P, init, t_end):
    ds = solver0d.solve(P, init, t_end=t_end, times=np.array([0.0, t_end]),
                        surface="parallel", rtol=1e-10, atol=1e-14)
    return np.array([float(ds[k][-1]) for k in KEYS]), bool(ds["stuck"].values[-1])


def uniform_run(P, init, t_end, cfl, splitting, nx=4, dx=0.01):
    x = (np.arange(nx) + 0.5) * dx
    f = {k: np.full(nx, float(init[k])) for k in KEYS}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solver1d.solve(P, x, np.zeros(nx), f, bc=("periodic", "periodic"),
                              t_end=t_end, times=np.array([0.0, t_end]), cfl=cfl,
                              splitting=splitting)


def errors(P, init, t_end, splitting):
    """Max relative error against solver0d at each cfl of CFLS, and the last dataset."""
    ref, stuck = reference(P, init, t_end)
    assert not stuck
    scale = np.array([1.0, init["h_m"], init["h_m"], 1.0, 1.0, 1.0])
    errs = []
    for cfl in CFLS:
        ds = uniform_run(P, init, t_end, cfl, splitting)
        st = np.array([ds[k].values[-1] for k in KEYS])
        assert np.ptp(st, axis=1).max() < 1e-13                   # stays uniform
        errs.append(np.max(np.abs(st[:, 0] - ref) / scale))
    return np.array(errs), ds


def orders(errs):
    """Observed orders between successive halvings of the time step."""
    return np.log2(errs[:-1] / errs[1:])


@pytest.mark.parametrize("name", list(SLIDING))
def test_uniform_sliding_layer_second_order(name):
    pk, init, t_end = SLIDING[name]
    P = make_params(**pk)
    e2, ds = errors(P, init, t_end, "strang2")
    e1, _ = errors(P, init, t_end, "lie")
    print(name, "strang2", e2, orders(e2), "lie", e1, orders(e1))
    assert ds.attrs["splitting"] == "strang2"
    assert ds.attrs["source_kept_steps"] == 0                       # smooth: S2 every step
    assert ds.attrs["source_kept_steps"] == 0             # (a released step counts twice)
    assert ds.attrs["source_extrapolated_steps"] >= ds.attrs["n_steps"]
    assert np.all(orders(e2) >= 1.8)
    assert np.all((orders(e1) > 0.8) & (orders(e1) < 1.3))
    assert e2[-1] < 0.05 * e1[-1]
    for v in ("solid_volume", "fluid_volume"):                      # conservative
        s = ds[v].values
        assert abs(s[-1] - s[0]) <= 1e-13 * abs(s[0])


# ---------------------------------------------------------------- the source step S2
NG = 2


def _source(U, dt, diag, rest, ctx):
    """SOURCE of splitting.source_step2 for a periodic 1D row (tests: one-off scratch)."""
    b, P = ctx
    fill_periodic(U, NG)
    source_step(U, b, 1.0, dt, NG, P, diag, rest)


source_step2_py = sp.bind(sp.source_step2, _source, "test")


def column_state(init, ncell=3):
    N = ncell + 2 * NG
    U = np.empty((6, N))
    U[:] = to_conserved(*[init[k] for k in KEYS])[:, None]
    return U


def scratch(U):
    rest = np.zeros(U.shape[1], dtype=np.int8)
    inner = rest.copy()
    inner[NG:-NG] = 1
    return rest, sp.new_scratch(U, inner, np.zeros(15, dtype=np.int64))


def by_parts(U, dt, P):
    """(S(dt/2) S(dt/2) U, its rest flags, S(dt) U, its rest flags) as separate calls."""
    b, diag = np.zeros(U.shape[1]), np.zeros((NDIAG, U.shape[1]))
    full, half = U.copy(), U.copy()
    rf, rh = np.zeros(U.shape[1], np.int8), np.zeros(U.shape[1], np.int8)
    _source(full, dt, diag, rf, (b, P))
    _source(half, 0.5 * dt, diag, rh, (b, P))
    _source(half, 0.5 * dt, diag, rh, (b, P))
    return half, rh, full, rf


def test_source_step2_extrapolates_where_smooth():
    pk, init, _ = SLIDING["dilating (C, II)"]
    P = make_params(**pk)
    U = column_state(init)
    dt = 2e-3
    half, _, full, _ = by_parts(U, dt, P)
    rest, sv = scratch(U)
    diag = np.zeros((NDIAG, U.shape[1]))
    assert source_step2_py(U, dt, diag, rest, sv, (np.zeros(U.shape[1]), P))
    i = slice(NG, -NG)
    np.testing.assert_array_equal(U[:, i], 2.0 * half[:, i] - full[:, i])
    assert not np.array_equal(U[:, i], half[:, i])
    assert sv[-1][sp.N_EXTRAPOLATED] == 1 and sv[-1][sp.N_KEPT] == 0
    d0 = np.zeros_like(diag)                          # diag: that of the extrapolated state
    _source(U.copy(), 0.0, d0, np.zeros_like(rest), (np.zeros(U.shape[1]), P))
    np.testing.assert_array_equal(diag[:, i], d0[:, i])


def _critical_speed(init, dt, P, halves):
    """The initial speed below which the column ends the source step at rest: S(dt)
    (halves False) or S(dt/2) S(dt/2) (bisection)."""
    lo, hi = 0.0, 2.0
    for _ in range(50):
        v = 0.5 * (lo + hi)
        _, rh, _, rf = by_parts(column_state(dict(init, v=v, u=v, u_f=v)), dt, P)
        if (rh if halves else rf)[NG] == 1:
            lo = v
        else:
            hi = v
    return 0.5 * (lo + hi)


def test_source_step2_keeps_momenta_across_stick_slip():
    """A column that S(dt) stops and S(dt/2) S(dt/2) does not (or the reverse): its speed
    lies between the two paths' critical speeds. The stick/slip sets differ, so the
    momenta are those of S(dt/2) S(dt/2), bit for bit, with its rest flags; the volumes
    are 2 S(dt/2) S(dt/2) - S(dt) (module doc of numerics/splitting.py)."""
    pk, init, _ = STOPPING
    P = make_params(**pk)
    dt = 2e-2
    v1, v2 = _critical_speed(init, dt, P, False), _critical_speed(init, dt, P, True)
    assert 0.0 < min(v1, v2) and abs(v1 - v2) > 1e-6 * max(v1, v2)
    v = 0.5 * (v1 + v2)
    init = dict(init, v=v, u=v, u_f=v)
    half, rh, full, rf = by_parts(column_state(init), dt, P)
    assert rh[NG] != rf[NG]
    U = column_state(init)
    rest, sv = scratch(U)
    diag = np.zeros((NDIAG, U.shape[1]))
    assert source_step2_py(U, dt, diag, rest, sv, (np.zeros(U.shape[1]), P))
    i = slice(NG, -NG)
    np.testing.assert_array_equal(U[3:, i], half[3:, i])
    np.testing.assert_array_equal(U[:3, i], 2.0 * half[:3, i] - full[:3, i])
    np.testing.assert_array_equal(rest[i], rh[i])
    assert tuple(sv[-1]) == (1, 0, 3)          # extrapolated; 3 cells kept their momenta


def test_extrapolate_refuses_inadmissible_and_saturation_changes():
    inner = np.array([0, 1, 1, 0], dtype=np.int8)
    R = np.zeros(4, dtype=np.int8)
    col = to_conserved(0.6, 0.05, 0.02, 0.5, 0.5, 0.5)
    base = np.repeat(col[:, None], 4, axis=1)
    # fine: a small difference
    A, B = base.copy(), base.copy()
    B[3, 1] *= 1.01
    U = A.copy()
    assert sp.extrapolate(U, B, base, inner, R, R) == 0
    np.testing.assert_array_equal(U[:, 1:3], 2.0 * A[:, 1:3] - B[:, 1:3])
    # a cell ending at rest in one path only: its momenta are kept, its volumes not
    R1 = R.copy()
    R1[1] = 1
    U = A.copy()
    assert sp.extrapolate(U, B, base, inner, R1, R) == 1
    np.testing.assert_array_equal(U[3:, 1], A[3:, 1])
    np.testing.assert_array_equal(U[:3, 1], 2.0 * A[:3, 1] - B[:3, 1])
    np.testing.assert_array_equal(U[:, 2], 2.0 * A[:, 2] - B[:, 2])
    # n_a < 0 after the extrapolation (an unsaturated column drawn dry)
    dry = to_conserved(0.6, 0.05, -0.019, 0.5, 0.5, 0.5)
    A = np.repeat(dry[:, None], 4, axis=1)
    B = A.copy()
    B[2, 2] = -0.0195                             # 2 (-0.019) + 0.0195 = -0.0185 > -n
    B[1, 2] = A[1, 2] + 0.002                     # n: 2 n_A - n_B = n_A - 0.002
    U = A.copy()
    ok = sp.extrapolate(U, B, A, inner, R, R) >= 0
    na = 2 * A[1, 2] - B[1, 2] + 2 * A[2, 2] - B[2, 2]
    assert ok == (na >= 0.0)
    B[1, 2] = A[1, 2] + 0.01                      # now n_a = 0.008 - 0.01 - 0.0185 < 0
    U = A.copy()
    assert sp.extrapolate(U, B, A, inner, R, R) == -1
    np.testing.assert_array_equal(U, A)           # left as it was
    # the sign of h_f changes along one path
    A, B = base.copy(), base.copy()
    B[2, 1] = -1e-4
    U = A.copy()
    assert sp.extrapolate(U, B, base, inner, R, R) == -1
    np.testing.assert_array_equal(U, A)
    # the ghosts (inner = 0) are not looked at
    B = base.copy()
    B[1, 0] = 10.0
    U = base.copy()
    assert sp.extrapolate(U, B, base, inner, R, R) == 0
    np.testing.assert_array_equal(U, base)


# ---------------------------------------------------------------- a collapse
def test_collapse_conserves_and_takes_both_paths():
    """The dense Rondon column (nx = 60, walls, 0.4 s): grains and fluid conserved to
    round-off; the source steps extrapolate, and the cells whose stick/slip state differs
    between the paths (at the margins) keep the momenta of S(dt/2)^2."""
    from dilaflow.validation import constants, rondon
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", 60)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=0.4,
                            times=np.linspace(0.0, 0.4, 5), splitting="strang2")
    e, k = ds.attrs["source_extrapolated_steps"], ds.attrs["source_kept_steps"]
    c = ds.attrs["source_momenta_kept_cells"]
    print("extrapolated", e, "kept", k, "cells", c, "steps", ds.attrs["n_steps"])
    assert e > k and c > 0 and e + k >= ds.attrs["n_steps"]
    for v in ("solid_volume", "fluid_volume"):
        s = ds[v].values
        assert np.max(np.abs(s - s[0])) <= 1e-12 * abs(s[0])
    assert float(ds.h_m.values[-1].max()) > 0.0


def test_stopping_layer_stops_exactly():
    """The uniform layer that stops (A52, I): both paths of each source step end with the
    layer at rest or both sliding, so every step extrapolates, and the layer stops
    exactly: at the end the grains carry only the impulse of the last half transport,
    g sin(theta) dt/2 (docs/convergence.md), and phi is the 0D solution's."""
    pk, init, t_end = STOPPING
    P = make_params(**pk)
    ref, stuck = reference(P, init, t_end)
    assert stuck and ref[3] == 0.0
    ds = uniform_run(P, init, t_end, 0.4, "strang2")
    assert ds.attrs["source_kept_steps"] == 0             # (a released step counts twice)
    assert ds.attrs["source_extrapolated_steps"] >= ds.attrs["n_steps"]
    v = ds.v.values[-1]                  # <= g_t dt/2 with dt within twice the mean step
    assert np.all((v > 0.0) & (v <= P.g_t * t_end / ds.attrs["n_steps"]))
    assert abs(float(ds.phi.values[-1, 0]) - ref[0]) < 1e-3


# ---------------------------------------------------------------- plumbing
def test_bad_splitting_is_refused():
    pk, init, t_end = SLIDING["dilating (C, II)"]
    with pytest.raises(ValueError, match="splitting='rk4'"):
        uniform_run(make_params(**pk), init, t_end, 0.4, "rk4")


def test_restart_refuses_another_splitting(tmp_path):
    pk, init, _ = SLIDING["dilating (C, II)"]
    P = make_params(**pk)
    nx, dx = 4, 0.01
    x = (np.arange(nx) + 0.5) * dx
    f = {k: np.full(nx, float(init[k])) for k in KEYS}
    ck = tmp_path / "ck.npz"
    kw = dict(bc=("periodic", "periodic"), t_end=0.1, times=np.array([0.0, 0.1]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        solver1d.solve(P, x, np.zeros(nx), f, checkpoint=(ck, 0.05), **kw)
        with pytest.raises(CheckpointError, match="splitting"):
            solver1d.solve(P, x, np.zeros(nx), f, restart=ck, splitting="strang2", **kw)


def test_case_key_reaches_solver1d(tmp_path):
    import tomli_w
    from case_data import valid
    from dilaflow import api
    from dilaflow.errors import CaseError
    case = valid(1)
    case["numerics"].update(t_end=0.05, output_times=[0.0, 0.05])
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    assert api.load_case(path).numerics.splitting == "lagged"     # the default (it dilates)
    c = api.load_case(path, ['numerics.splitting="strang2"'])
    assert c.numerics.splitting == "strang2"
    ds = api.run(c)
    assert ds.attrs["splitting"] == "strang2"
    assert ds.attrs["source_extrapolated_steps"] + ds.attrs["source_kept_steps"] >= \
        ds.attrs["n_steps"]
    with pytest.raises(CaseError, match=r"numerics\.splitting = \"rk4\": must be one of \"lie\", \"strang2\""):
        api.load_case(path, ['numerics.splitting="rk4"'])
    assert api.load_case(path).resolved["numerics"]["splitting"] == "lagged"
