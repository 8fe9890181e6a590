"""examples/shore_runup.toml (1D) and shore_runup2d.toml (2D, the valley DEM with a lake):
they validate (``dilaflow check``) and their initial state is the one described: a lake at
its level over part of the bed, a submerged mass, dry ground above the level (h_f = 0 there,
h_f >= 0 everywhere at t = 0), the water table at the lake level; the 1D one run to its end
(slow)."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dilaflow.case.load import load_case
from dilaflow.solvers.record1d import saturation_fields

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("name", ["shore_runup", "shore_runup2d"])
def test_examples_check(name):
    run = subprocess.run([sys.executable, "-m", "dilaflow", "check",
                          str(EXAMPLES / f"{name}.toml")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "water_table = " in run.stdout


def lake_state(case, level):
    f, b = case.fields, case.b
    s, eta = saturation_fields(f["h_m"], f["h_f"], f["phi"], b)
    lake = level > b
    grains = f["h_m"] > 0
    assert (f["h_f"] >= 0).all() and not np.signbit(f["h_f"]).any()
    np.testing.assert_array_equal(f["h_f"][~lake], 0.0)           # dry ground, no fluid
    np.testing.assert_allclose(eta[lake], level, rtol=1e-14)       # the lake at its level
    np.testing.assert_array_equal(eta[~lake], b[~lake])
    np.testing.assert_array_equal(s, f["h_m"])                     # saturated grains
    assert grains.any() and (b + f["h_m"] < level)[grains].all()   # the mass submerged
    return f, b, lake, grains


def test_shore_runup_1d_initial_state():
    case = load_case(EXAMPLES / "shore_runup.toml")
    f, b, lake, grains = lake_state(case, 0.4)
    dx = case.x[1] - case.x[0]
    solid = float(np.sum(f["phi"] * f["h_m"]) * dx)
    fluid = float(np.sum((1 - f["phi"]) * f["h_m"] + f["h_f"]) * dx)
    assert solid == pytest.approx(0.59 * 0.3 * 3.0, rel=1e-12)    # 3 m x 0.3 m at 0.59
    # the lake up to the shoreline x = 12 m (floor at 0 to x = 10, then 1 in 5), less the
    # grains' own volume
    assert fluid == pytest.approx(0.4 * 10.0 + 0.5 * 2.0 * 0.4 - solid, rel=1e-12)
    assert case.x[lake].max() < 12.0 < case.x[~lake].min()
    assert (f["v"][grains] == 4.0).all() and (f["v"][~grains] == 0.0).all()
    assert case.x[grains].min() > 7.0 and case.x[grains].max() < 10.0


def test_shore_runup_2d_initial_state():
    case = load_case(EXAMPLES / "shore_runup2d.toml")
    f, b, lake, grains = lake_state(case, 101.0)
    cell = (case.x[1] - case.x[0]) * (case.y[1] - case.y[0])
    assert 0.05 < lake.mean() < 0.5                                # a lake in part of it
    X, Y = np.meshgrid(case.x, case.y)
    disc = np.hypot(X - 500056.0, Y - 5100035.0) <= 3.0
    np.testing.assert_array_equal(grains, disc)
    assert float(np.sum(f["phi"] * f["h_m"]) * cell) == pytest.approx(
        0.59 * 0.4 * disc.sum() * cell, rel=1e-12)
    fluid = float(np.sum((1 - f["phi"]) * f["h_m"] + f["h_f"]) * cell)
    assert fluid == pytest.approx(float(np.sum(np.maximum(101.0 - b, 0)) * cell
                                        - np.sum(f["phi"] * f["h_m"]) * cell), rel=1e-12)
    column = np.abs(X[0] - 500056.5) < 0.1                          # x = 500056.5 m
    wet_y = case.y[lake[:, column][:, 0]]
    assert 5100041.0 < wet_y.max() < 5100042.0                      # the northern shore
    assert (f["h_f"][:, column][case.y > 5100042.0] == 0).all()     # dry ground north of it
    assert (~lake[X < 500030.0]).all()                              # the hillslope: dry
    assert (~lake[np.hypot(X - 500046.0, Y - 5100030.0) <= 2.0]).all()   # the knoll: dry
    assert (f["v_y"][grains] == 5.0).all() and (f["u_y"][grains] == 5.0).all()
    assert (f["v_x"] == 0.0).all()


def shore_front(ds, thr=1e-3):
    """The front at the last output: where h_m falls through thr (1 mm), linear between
    cell centres (bench/shore_runup_grid.py)."""
    x, hm = ds.x.values, ds.h_m.values[-1]
    i = np.nonzero(hm > thr)[0][-1]
    return float(x[i] + (x[i + 1] - x[i]) * (hm[i] - thr) / (hm[i] - hm[i + 1]))


def shore_grains(ds):
    """The grain volume on the shore (x > 12 m, above the lake level) at the last output."""
    x = ds.x.values
    m = ds.phi.values[-1] * ds.h_m.values[-1]
    return float(m[x > 12.0].sum() * (x[1] - x[0]))


@pytest.fixture(scope="module")
def shore_runs():
    """The 1D example at its cfl (0.45) and at cfl 0.225 (dt/2)."""
    from dilaflow import api
    path = EXAMPLES / "shore_runup.toml"
    return {cfl: api.run(load_case(path, [f"numerics.cfl={cfl}"])) for cfl in (0.45, 0.225)}


@pytest.mark.slow
@pytest.mark.parametrize("cfl", [0.45, 0.225])
def test_shore_runup_1d_runs_out_of_the_lake_and_its_water_table_enters_the_grains(
        shore_runs, cfl):
    """The 1D example to its end (4 s), at its cfl and at dt/2 (at cfl 0.3 and 0.225 the
    run stopped at t = 1.7-2.0 s with a collapsed time step while the source step's coupled
    passes left the h_f u_f row of a 1D state unrestored): the front passes the shoreline
    (x = 12 m; measured 15.44 m), some columns become unsaturated on the way (measured: up
    to 12 cells, h_f down to -0.94 mm) with n_a >= 0 everywhere, and the volumes of grains
    and of fluid are kept to 1e-12 relative."""
    ds = shore_runs[cfl]
    assert float(ds.time[-1]) == 4.0
    hm, hf, phi = ds.h_m.values, ds.h_f.values, ds.phi.values
    assert shore_front(ds) > 13.0
    assert (hf < 0).sum(axis=1).max() >= 3 and hf.min() < -1e-4
    assert ((1 - phi) * hm + np.minimum(hf, 0)).min() >= -1e-12
    for k in ("solid_volume", "fluid_volume"):
        v = ds[k].values
        assert np.max(np.abs(v - v[0])) <= 1e-12 * v[0], k


@pytest.mark.slow
def test_shore_runup_1d_is_converged_in_dt(shore_runs):
    """dt/2 (cfl 0.225 against 0.45, nx = 200) moves the runup past the shoreline and the
    grains on the shore at 4 s by less than 2 % (measured +0.03 % and -0.3 %), and the
    lowest h_f by less than 3 % (measured 0.6 %; docs/convergence.md, "The shore
    runup")."""
    a, b = shore_runs[0.45], shore_runs[0.225]
    ra, rb = shore_front(a) - 12.0, shore_front(b) - 12.0
    assert abs(rb - ra) <= 0.02 * ra
    assert abs(shore_grains(b) - shore_grains(a)) <= 0.02 * shore_grains(a)
    ha, hb = float(a.h_f.min()), float(b.h_f.min())
    assert abs(hb - ha) <= 0.03 * abs(ha)
