"""Command-line flags checked like the case file, and the smaller input cases of the
bad-input report (BOM, long keys, --set switching a law, history, DEM without CRS)."""
import numpy as np
import pytest
import tomli_w
import xarray as xr

from case_data import PLANE_ASC, valid
from dilaflow import api
from dilaflow.case.load import load_case
from dilaflow.cli import main
from dilaflow.io.output import write_netcdf


@pytest.fixture
def saved_2d(tmp_path):
    ds = xr.Dataset({"h_m": (("time", "y", "x"), np.ones((3, 4, 5))),
                     "h_m_max": (("y", "x"), np.ones((4, 5)))},
                    coords={"time": [0.0, 0.5, 1.0], "x": np.arange(5.0), "y": np.arange(4.0)},
                    attrs={"dilaflow_version": "0"})
    return write_netcdf(ds, tmp_path / "out.nc")


@pytest.mark.parametrize("times", [",", ",,", "nan", "0,inf", "a,b"])
def test_plot_times_that_are_not_finite_numbers_are_usage_errors(saved_2d, capsys, times):
    with pytest.raises(SystemExit) as exit_:
        main(["plot", str(saved_2d), "--times", times])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "expected finite numbers separated by commas" in err
    assert "Traceback" not in err


def test_plot_to_an_unknown_figure_format_is_refused_before_reading(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "missing.nc"), "-o", str(tmp_path / "x.jpg2")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: -o {tmp_path / 'x.jpg2'}: unknown figure format '.jpg2'; "
                          "allowed: ") and ".png" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x.jpg2").exists()


@pytest.mark.parametrize("time,expected", [
    ("nan", "--time nan: must be a finite number of seconds"),
    ("inf", "--time inf: must be a finite number of seconds"),
    ("1000", "--time 1000: outside the saved times [0, 1] s"),
    ("-1", "--time -1: outside the saved times [0, 1] s"),
])
def test_export_time_is_checked_like_plot_times(saved_2d, tmp_path, capsys, time, expected):
    tif = tmp_path / "m.tif"
    assert main(["export", str(saved_2d), "h_m", "-o", str(tif), "--time", time]) == 2
    assert capsys.readouterr().err == f"error: {expected}\n"
    assert not tif.exists()


def write(tmp_path, case, name="case.toml", bom=False):
    path = tmp_path / name
    text = tomli_w.dumps(case)
    path.write_bytes(("\ufeff" if bom else "").encode() + text.encode())
    return path


def test_a_utf8_bom_is_accepted(tmp_path):
    assert load_case(write(tmp_path, valid(0), bom=True)).resolved == \
        load_case(write(tmp_path, valid(0), "plain.toml")).resolved


def test_a_long_unknown_key_is_shortened_in_the_message(tmp_path, capsys):
    case = valid(0)
    case["numerics"]["k" * 100_000] = 1
    assert main(["check", str(write(tmp_path, case))]) == 2
    err = capsys.readouterr().err
    assert len(err) < 400 and "(100009 characters)" in err and "unknown key" in err


def test_set_can_switch_the_p_eq_law_and_the_drag_law(tmp_path):
    path = write(tmp_path, valid(0))           # critical_state with lambda, kozeny_carman with d
    case = load_case(path, ["physics.p_eq.law=power", "physics.drag.law=constant",
                            "physics.drag.beta=1e4"])
    p_eq, drag = case.resolved["physics"]["p_eq"], case.resolved["physics"]["drag"]
    assert p_eq["law"] == "power" and "lambda" not in p_eq and p_eq["exponent"] == 20.0
    assert drag == {"law": "constant", "beta": 1e4}
    with pytest.raises(Exception, match="physics.p_eq.lambda = 0.03: only used with "):
        load_case(path, ["physics.p_eq.law=power", "physics.p_eq.lambda=0.03"])


def test_history_records_the_set_overrides(tmp_path, monkeypatch):
    monkeypatch.setattr(api, "solve", lambda case, *a: xr.Dataset(
        {"phi": ("time", np.zeros(case.numerics.times.size))},
        coords={"time": case.numerics.times}))
    path = write(tmp_path, valid(0))
    out = tmp_path / "r.nc"
    assert main(["run", str(path), "-o", str(out), "-q", "--set", "numerics.t_end=4",
                 "--set", "physics.closure=B"]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["history"].endswith(f"run {path} --set numerics.t_end=4 --set "
                                            "physics.closure=B")


def test_a_dem_without_crs_is_warned_by_check_and_run(tmp_path, capsys, monkeypatch):
    case = valid(2)                              # plane2d.asc has no CRS
    assert case["bed"]["file"] == PLANE_ASC
    path = write(tmp_path, case)
    line = (f'warning: bed.file = "{PLANE_ASC}": the raster has no CRS; x and y are read as '
            "metres of a local frame and the output is not georeferenced\n")
    assert main(["check", str(path)]) == 0
    assert capsys.readouterr().err == line
    monkeypatch.setattr(api, "solve", lambda *a: pytest.fail("stop"))
    assert main(["run", str(path), "-o", str(tmp_path / "o.nc"), "--restart", "x"]) == 2
    assert capsys.readouterr().err.startswith(line + "error: --restart x: ")
