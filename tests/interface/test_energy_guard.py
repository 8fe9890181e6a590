"""The 1D/2D energy guard of api.check_result: a dissipative variant in a closed domain
whose energy rises gets a one-line PhysicsWarning; no warning where the energy may rise
(outflow, closures A/B) or does not."""
import copy
import warnings

import numpy as np
import pytest
import tomli_w
import xarray as xr

from case_data import VALID_1D
from dilaflow.api import PhysicsWarning, check_result, dissipative, energy_rise
from dilaflow.case.load import load_case


def case_1d(tmp_path, bc_right="wall", closure="C", model="II"):
    c = copy.deepcopy(VALID_1D)
    c["domain"]["bc_right"] = bc_right
    c["physics"]["closure"] = closure
    c["physics"]["pressure_model"] = model
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(c))
    return load_case(path)


def series(energy):
    t = np.linspace(0.0, 1.0, len(energy))
    return xr.Dataset({"energy": ("time", np.asarray(energy, float)),
                       "v": (("time", "x"), np.zeros((len(t), 3)))}, coords={"time": t})


def guard_warnings(ds, case):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_result(ds, case)
    return [w for w in caught if issubclass(w.category, PhysicsWarning)]


def test_rising_energy_of_a_dissipative_closed_run_is_one_line(tmp_path):
    case = case_1d(tmp_path)
    found = guard_warnings(series([10.0, 9.0, 9.5, 8.0]), case)
    assert len(found) == 1
    text = str(found[0].message)
    assert "\n" not in text and "rises by 0.5 J m-1" in text and "t = 0.666667 s" in text


@pytest.mark.parametrize("energy", [[10.0, 9.0, 9.0, 8.0], [10.0, 10.0 + 1e-9, 9.0]])
def test_falling_energy_or_round_off_is_quiet(tmp_path, energy):
    assert guard_warnings(series(energy), case_1d(tmp_path)) == []


@pytest.mark.parametrize("kw", [dict(bc_right="outflow"), dict(closure="A52"),
                                dict(closure="B"), dict(model="I")])
def test_no_guard_where_the_energy_may_rise(tmp_path, kw):
    assert guard_warnings(series([10.0, 9.0, 9.5]), case_1d(tmp_path, **kw)) == []


def test_dissipative_variants_and_running_minimum(tmp_path):
    assert dissipative(case_1d(tmp_path).params)
    assert not dissipative(case_1d(tmp_path, model="I").params)
    assert energy_rise([5.0, 3.0, 4.0, 2.0, 2.5]) == (1.0, 2)
