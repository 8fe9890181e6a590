"""splitting="strang2" in 2D (numerics/splitting.py, the same S2 as 1D): a uniform sliding
layer on a small periodic grid converges at second order in dt to solver0d (first with
Lie), conserving the volumes; the key reaches solver2d from a case file and enters the
restart fingerprint."""
import warnings

import numpy as np
import pytest
import tomli_w

from case_data import valid
from dilaflow import api
from dilaflow.model.params import make_params
from dilaflow.solvers import solver0d, solver2d
from dilaflow.solvers.record1d import CheckpointError

pytestmark = pytest.mark.filterwarnings("ignore::dilaflow.solvers.solver1d.HyperbolicityWarning")

KEYS = ["phi", "h_m", "h_f", "v", "u", "u_f"]
PK = dict(theta_deg=25.0, delta_deg=20.0, closure="C", pressure_model="II", d=1e-3)
INIT = dict(phi=0.6, h_m=0.05, h_f=0.02, v=0.5, u=0.5, u_f=0.5)
T_END = 0.5


def fields2d(n=4):
    f = {k: np.full((n, n), float(INIT[k])) for k in ("phi", "h_m", "h_f")}
    for k in ("v", "u", "u_f"):
        f[k + "_x"], f[k + "_y"] = np.full((n, n), float(INIT[k])), np.zeros((n, n))
    return f


def run2d(cfl, splitting, n=4, dx=0.01, **kw):
    x = (np.arange(n) + 0.5) * dx
    kw = dict(dict(bc=("periodic",) * 4, t_end=T_END, times=np.array([0.0, T_END])), **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solver2d.solve(make_params(**PK), x, x, np.zeros((n, n)), fields2d(n), cfl=cfl,
                              splitting=splitting, **kw)


@pytest.mark.slow
def test_uniform_sliding_layer_second_order_2d():
    P = make_params(**PK)
    ds0 = solver0d.solve(P, INIT, t_end=T_END, times=np.array([0.0, T_END]),
                         surface="parallel", rtol=1e-10, atol=1e-14)
    ref = np.array([float(ds0[k][-1]) for k in KEYS])
    scale = np.array([1.0, INIT["h_m"], INIT["h_m"], 1.0, 1.0, 1.0])
    names = ["phi", "h_m", "h_f", "v_x", "u_x", "u_f_x"]
    orders = {}
    for spl in ("strang2", "lie"):
        errs = []
        for cfl in (0.2, 0.1, 0.05):
            ds = run2d(cfl, spl)
            st = np.array([ds[k].values[-1] for k in names])          # (6, ny, nx)
            assert np.ptp(st.reshape(6, -1), axis=1).max() < 1e-13     # stays uniform
            assert np.all(ds.v_y.values[-1] == 0.0)
            errs.append(np.max(np.abs(st[:, 0, 0] - ref) / scale))
        errs = np.array(errs)
        orders[spl] = np.log2(errs[:-1] / errs[1:])
        print(spl, errs, orders[spl])
        if spl == "strang2":
            assert ds.attrs["splitting"] == "strang2"
            assert ds.attrs["source_kept_steps"] == 0
            for v in ("solid_volume", "fluid_volume"):
                s = ds[v].values
                assert abs(s[-1] - s[0]) <= 1e-13 * abs(s[0])
    assert np.all(orders["strang2"] >= 1.8)
    assert np.all((orders["lie"] > 0.8) & (orders["lie"] < 1.3))


def test_case_key_reaches_solver2d_and_the_fingerprint(tmp_path):
    case = valid(2)
    case["numerics"].update(t_end=0.05, output_times=[0.0, 0.05], splitting="strang2")
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    c = api.load_case(path)
    assert c.numerics.splitting == "strang2"
    ds = api.run(c)
    assert ds.attrs["splitting"] == "strang2"
    assert ds.attrs["source_extrapolated_steps"] + ds.attrs["source_kept_steps"] >= \
        ds.attrs["n_steps"]
    ck = tmp_path / "ck.npz"
    run2d(0.2, "lie", t_end=0.02, times=np.array([0.0, 0.02]), checkpoint=(ck, 0.01))
    with pytest.raises(CheckpointError, match="splitting"):
        run2d(0.2, "strang2", t_end=0.02, times=np.array([0.0, 0.02]), restart=ck)
    with pytest.raises(ValueError, match="splitting='strang'"):
        run2d(0.2, "strang")
