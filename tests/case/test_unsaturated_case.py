"""Case files of unsaturated layers (h_f < 0, docs/model.md §11): initial.h_f below 0 or a
water-table height, validated before any work; the subaerial examples."""
import copy
from pathlib import Path

import pytest
import tomli_w
import xarray as xr

from case_data import VALID_0D
from dilaflow.case.load import load_case
from dilaflow.cli import main
from dilaflow.errors import DilaflowError

ROOT = Path(__file__).resolve().parents[2]


def case_with(tmp_path, **initial):
    case = copy.deepcopy(VALID_0D)
    case["initial"].pop("h_f")
    case["initial"].update(initial)
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    return path


def test_negative_h_f_is_an_unsaturated_column(tmp_path):
    c = load_case(case_with(tmp_path, h_f=-1e-3))
    assert c.init["h_f"] == -1e-3


@pytest.mark.parametrize("wt,h_f", [(3e-3, -(1 - 0.56) * (4.9e-3 - 3e-3)), (0.0, -(1 - 0.56) * 4.9e-3),
                                    (4.9e-3, 0.0), (0.02, 0.02 - 4.9e-3)])
def test_water_table_height_gives_h_f(tmp_path, wt, h_f):
    c = load_case(case_with(tmp_path, water_table=wt))
    assert c.init["h_f"] == pytest.approx(h_f, rel=1e-14, abs=1e-18)
    assert "water_table" not in c.init


def test_default_is_saturated_to_the_surface(tmp_path):
    assert load_case(case_with(tmp_path)).init["h_f"] == 0.0


@pytest.mark.parametrize("initial,key,words", [
    (dict(h_f=-3e-3), "initial.h_f", "must be >= -(1 - initial.phi) initial.h_m"),
    (dict(water_table=-1e-3), "initial.water_table", ">= 0"),
    (dict(h_f=-1e-3, water_table=1e-3), "initial.water_table", "not both"),
])
def test_bad_unsaturated_input_is_one_line_naming_the_key(tmp_path, initial, key, words):
    path = case_with(tmp_path, **initial)
    with pytest.raises(DilaflowError) as info:
        load_case(path)
    text = str(info.value)
    assert "\n" not in text and f"{key}" in text and words in text, text


@pytest.mark.parametrize("kind,sign", [("dense", -1), ("loose", 1)])
def test_subaerial_examples_run_and_write_the_water_table(tmp_path, capsys, kind, sign):
    """examples/subaerial_*.toml through the CLI (dilaflow.cli.main in this process;
    tests/interface/test_cli.py runs `python -m dilaflow run` in a process of its own): the
    dense layer's water table drops into the grains (h_f < 0, p_e < 0), the loose one
    expels water on top (h_f > 0, p_e > 0)."""
    out = tmp_path / f"{kind}.nc"
    code = main(["run", str(ROOT / "examples" / f"subaerial_{kind}.toml"), "-q", "-o",
                 str(out)])
    assert code == 0, capsys.readouterr().err
    with xr.open_dataset(out) as ds:
        h_f, pe = ds.h_f.values[1:], ds.p_e_base.values[1:]
        assert ds.s.attrs["units"] == "m" and "water_table" in ds
        assert (sign * h_f > 0).all() and (sign * pe > 0).all()
        if kind == "dense":
            assert (ds.water_table.values[1:] < ds.h_m.values[1:]).all()
