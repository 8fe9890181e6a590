"""Unit tests of the validation data loaders and metrics (synthetic series, no solver)."""
import math
import os

import numpy as np
import pytest

from dilaflow.validation import data as D
from dilaflow.validation import metrics as M
from dilaflow.io.output import write_text
from dilaflow.validation.report import md_table, fmt


def _data_missing():
    """Why the laboratory data cannot be found (None when it can)."""
    try:
        D.data_root()
    except D.DataError as exc:
        return str(exc)
    return None


# The lab-data tests need the data folder (validation.data.data_root) or $DILAFLOW_DATA. A clone
# elsewhere skips them and says why; DILAFLOW_REQUIRE_DATA=1 (set by .ci/run) makes a
# missing data folder a failure instead, so CI cannot pass without them.
MISSING_DATA = _data_missing()
need_data = pytest.mark.skipif(
    MISSING_DATA is not None and os.environ.get("DILAFLOW_REQUIRE_DATA") != "1",
    reason=f"{MISSING_DATA} (DILAFLOW_REQUIRE_DATA=1 turns this skip into a failure)")


def test_rms_error_of_a_constant_offset_is_the_offset():
    t = np.linspace(0.0, 10.0, 21)
    tm = np.linspace(0.0, 10.0, 1001)
    assert M.rms_error(t, np.sin(t), tm, np.sin(tm) + 0.25) == pytest.approx(0.25, abs=2e-3)


def test_rms_error_uses_only_the_overlap_and_sorts_the_data():
    td = np.array([3.0, 1.0, 2.0, 50.0])        # out of order, last point outside the model
    yd = 2.0 * td
    tm = np.linspace(0.0, 10.0, 11)
    assert M.rms_error(td, yd, tm, 2.0 * tm) == pytest.approx(0.0, abs=1e-12)


def test_rel_error_sign_and_value():
    assert M.rel_error(1.2, 1.0) == pytest.approx(20.0)
    assert M.rel_error(-150.0, -100.0) == pytest.approx(-50.0)   # model more negative
    assert math.isnan(M.rel_error(1.0, 0.0))


def test_signed_peak_keeps_the_sign():
    t = np.linspace(0, 4, 401)
    y = -3.0 * np.exp(-(t - 1.0) ** 2) + 0.5
    tp, yp = M.signed_peak(t, y)
    assert tp == pytest.approx(1.0, abs=0.01) and yp == pytest.approx(-2.5, abs=1e-3)


def test_delay_time_of_a_ramp():
    t = np.linspace(0.0, 100.0, 101)
    v = np.clip((t - 20.0) / 60.0, 0.0, 1.0)     # reaches 0.5 at t = 50
    assert M.delay_time(t, v, 0.5) == pytest.approx(50.0, abs=1e-9)
    # same series observed only until t = 50: max 0.5, half reached at t = 35
    assert M.delay_time(t, v, 0.5, t_max=50.0) == pytest.approx(35.0, abs=1e-9)


def test_first_crossing_never_reached_is_nan():
    assert math.isnan(M.first_crossing([0, 1, 2], [0, 0.1, 0.2], 1.0))


def test_front_position_subcell():
    x = np.array([0.0, 1.0, 2.0, 3.0])
    h = np.array([2.0, 1.0, 0.0, 0.0])
    assert M.front_position(x, h, 0.5) == pytest.approx(1.5)
    assert math.isnan(M.front_position(x, np.zeros(4), 0.5))


def test_profile_rms_zero_beyond_grid():
    xd = np.array([0.0, 0.5, 2.0])
    yd = np.array([1.0, 1.0, 0.0])
    assert M.profile_rms(xd, yd, [0.0, 1.0], [1.0, 1.0]) == pytest.approx(0.0)


def test_bad_curves_are_rejected():
    with pytest.raises(ValueError):
        M.rms_error([0, 1], [0, np.nan], [0, 1], [0, 1])
    with pytest.raises(ValueError):
        M.delay_time([0, 1], [0, 1], frac=1.5)


@need_data
def test_loaders_give_si_sorted_values():
    lp = D.rondon_pressure("loose")
    assert np.all(np.diff(lp.x) >= 0) and lp.y.max() == pytest.approx(144.078)
    fr = D.rondon_front("loose")
    assert fr.y[-1] == pytest.approx(0.21201, abs=1e-6)          # cm -> m
    prof = {p.time: p for p in D.rondon_profiles("dense")}
    assert sorted(prof) == [3.0, 6.0, 9.0, 12.0, 18.0, 60.0]
    assert prof[9.0].y.max() == pytest.approx(0.0425, abs=1e-3)   # the _cm file, in m
    assert np.all(np.diff(prof[3.0].x) >= 0)
    v = D.pailha_velocity(0.562)
    assert 5e-4 < v.y.max() < 7e-4                                # mm/s -> m/s


def test_loader_errors_name_the_problem(tmp_path):
    with pytest.raises(D.DataError, match="allowed"):
        D.pailha_velocity(0.6)
    with pytest.raises(D.DataError, match="not found"):
        D.read_table(tmp_path / "nope.tsv")
    bad = tmp_path / "bad.tsv"
    bad.write_text("t\tv\n1\n")
    with pytest.raises(D.DataError):
        D.read_table(bad)


def test_report_table_and_atomic_write(tmp_path):
    t = md_table(["a", "b"], [[1.23456, float("nan")], ["x", 2]])
    assert "| 1.23 | n/a |" in t and t.count("\n") == 4
    p = write_text(tmp_path / "r.md", t)
    assert p.read_text() == t and not list(tmp_path.glob(".r.md.*"))
    assert fmt(True) == "yes"
    with pytest.raises(ValueError):
        md_table(["a"], [[1, 2]])


# --------------------------------------------------------------------------- cases (--quick)
import importlib.util  # noqa: E402

from dilaflow.validation import constants as C  # noqa: E402
from dilaflow.validation import calibrate as CAL  # noqa: E402
from dilaflow.validation import cli as VCLI  # noqa: E402

HAVE_1D = importlib.util.find_spec("dilaflow.solvers.solver1d") is not None
TOL_CAL_OBJECTIVE = 0.55     # docs/validation.md: each calibration layer's objective <= 0.55
TOL_CAL_DELAY = (0.8, 1.25)  # and its delay ratio model/data within this band


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """One `validate --quick` run shared by the case tests (Pailha 0D + Rondon 1D)."""
    from dilaflow.validation.runner import validate
    out = tmp_path_factory.mktemp("validation")
    res = validate(out, quick=True, log=lambda *a: None)
    return out, res


@need_data
def test_quick_report_files(quick):
    out, res = quick
    text = (out / "report.md").read_text()
    assert "## Headline" in text and "calibrated on" in text
    for r in res["pailha"]:
        assert (out / "figures" / r["figure"]).stat().st_size > 10_000
        assert r["role"] in text
    assert len(list((out / "netcdf").glob("pailha_*.nc"))) == 5
    if not HAVE_1D:
        assert "the 1D solver is not available" in text


@need_data
def test_pailha_peak_sign_of_p_e_matches_data(quick):
    for r in quick[1]["pailha"]:
        assert np.sign(r["peak_p_model"]) == np.sign(r["peak_p_data"]), r["phi0"]


@need_data
def test_pailha_early_sign_matches_except_the_documented_miss(quick):
    """Early (first 10 % of the record) sign of p_e: all but 0.571, whose short positive
    phase (+0.4..+0.9 Pa for 20 s) the model misses; the report must say MISSED."""
    out, res = quick
    for r in res["pailha"]:
        if abs(r["phi0"] - 0.571) < 1e-6:
            assert r["sign_data"] == 1
            assert "MISSED" in (out / "report.md").read_text().split("| 0.571 |")[1]
        else:
            assert r["sign_model"] == r["sign_data"], r["phi0"]


@need_data
def test_pailha_calibrated_layers_within_stated_error(quick):
    cal = [r for r in quick[1]["pailha"] if r["role"] == "calibration"]
    assert [r["phi0"] for r in cal] == C.load()["calibration"]["phi0"]
    for r in cal:
        assert r["objective"] <= TOL_CAL_OBJECTIVE, r
        if abs(r["phi0"] - 0.562) < 1e-6:      # the documented miss: the loose layer
            from dilaflow.validation.report_text import pailha_verdict      # no delay
            assert r["delay_ratio"] < 1e-2 and "delay" in pailha_verdict(r), r
        else:
            assert TOL_CAL_DELAY[0] <= r["delay_ratio"] <= TOL_CAL_DELAY[1], r


@need_data
def test_pailha_delay_grows_with_phi0_like_the_data(quick):
    rows = quick[1]["pailha"]
    dm = [r["delay_model"] for r in rows]
    dd = [r["delay_data"] for r in rows]
    assert all(b > a for a, b in zip(dd[1:], dd[2:]))          # data: 0.571 < ... < 0.592
    assert all(b > a for a, b in zip(dm[1:], dm[2:]))          # model: same order
    assert dm[-1] > 100.0 * dm[0]                               # steep growth (data: ~570x)


@need_data
def test_calibration_reproduces_the_stored_objective():
    table = C.load()
    cal = table["calibration"]
    x = CAL._to_x({k: table["constants"][k] for k in C.CALIBRATED})
    assert CAL.cost(x, cal["phi0"]) == pytest.approx(cal["objective_value"], rel=1e-3)
    assert cal["objective_value"] < cal["objective_start"]


def test_constants_are_validated(tmp_path):
    table = C.load()
    table["constants"]["phi_stat"] = 1.5
    with pytest.raises(ValueError, match="constants.phi_stat"):
        C.check(table)
    table = C.load()
    table["model"]["closure"] = "Z"
    with pytest.raises(ValueError, match="model.closure"):
        C.dump(table, tmp_path / "c.toml")
    assert not (tmp_path / "c.toml").exists()


def test_validate_cli_refuses_a_file_as_output(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    from dilaflow.cli import main
    assert main(["validate", "-o", str(f), "--pailha-only", "-q"]) == 2
    assert "must be a folder" in capsys.readouterr().err


def test_main_cli_has_validate():
    from dilaflow.cli import build_parser
    args = build_parser().parse_args(["validate", "--quick", "-o", "x"])
    assert args.quick and args.output == "x" and args.handler is VCLI.run


need_1d = pytest.mark.skipif(not HAVE_1D, reason="dilaflow.solvers.solver1d not available yet")


@need_1d
@need_data
def test_rondon_loose_runs_farther_than_dense(quick):
    """Runout = final front - L0 (data: 15.2 / 6.1 = 2.49); --quick grid dx = 2 mm."""
    rows = {r["kind"]: r for r in quick[1]["rondon"]}
    ratio = rows["loose"]["runout_model"] / rows["dense"]["runout_model"]
    assert 1.8 <= ratio <= 3.0, ratio


@need_1d
@need_data
def test_rondon_early_excess_pressure_signs(quick):
    """Under the column during t <= 3 s: the extremum of p_e_base over 0 <= x < L0 has the
    data's sign (loose > 0, dense < 0, |.| > 10 Pa). At the single probe x = 3 cm the loose
    sign holds; the dense probe reads ~0 there (interior at rest) -- a documented miss."""
    rows = {r["kind"]: r for r in quick[1]["rondon"]}
    assert rows["loose"]["early_p_footprint"] > 10.0
    assert rows["dense"]["early_p_footprint"] < -10.0
    assert rows["loose"]["early_p_mean"] > 0.0


@need_1d
@need_data
def test_rondon_report_and_figures(quick):
    out, res = quick
    for r in res["rondon"]:
        assert (out / "figures" / r["figure"]).stat().st_size > 10_000
        assert (out / "netcdf" / f"rondon_{r['kind']}.nc").is_file()
    assert "Runout ratio loose/dense" in (out / "report.md").read_text()


def test_pailha_verdict_applies_the_peak_pressure_threshold():
    """docs/validation.md: a Pailha layer misses when |peak p_e err| > 50 %, as a Rondon
    column does (the other criteria met here)."""
    from dilaflow.validation.report_text import PEAK_OK, pailha_verdict
    row = dict(sign_model=-1, sign_data=-1, peak_p_model=-2.0, peak_p_data=-5.0,
               delay_ratio=1.0, peak_p_err_pct=-60.0)
    assert pailha_verdict(row) == "MISSED: peak p_e" and PEAK_OK == 50.0
    assert pailha_verdict({**row, "peak_p_err_pct": -40.0}) == "ok"


@need_data
@pytest.mark.parametrize("phi0", [0.562, 0.578])
def test_pailha_delay_does_not_depend_on_the_output_interval(phi0):
    """The model delay (first crossing of half the maximum surface velocity, interpolated
    between outputs) agrees within 1 % at output intervals of 1 s and 0.05 s: the loose
    layer (0.562) reaches it within its first millisecond, which the geometric early
    output times resolve (from uniform 1 s outputs alone its ratio would read 0.93)."""
    from dilaflow.validation import pailha
    consts = C.load()
    d = [pailha.compare(phi0, pailha.run(phi0, consts, dt=dt))["delay_model"]
         for dt in (1.0, 0.05)]
    assert d[0] == pytest.approx(d[1], rel=1e-2)
    assert pailha.output_times(100.0, 1.0)[1] == pytest.approx(1e-4)


def test_calibration_refuses_to_run_without_its_data(tmp_path, monkeypatch, capsys):
    """No data folder: one line, exit 2, before any evaluation (no objective scored 1e3)."""
    monkeypatch.setenv("DILAFLOW_DATA", str(tmp_path / "missing"))
    calls = []
    monkeypatch.setattr(CAL, "cost", lambda *a: calls.append(a) or 0.0)
    assert CAL.main(["--dry-run", "--maxfev", "10"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "does not exist" in err[0]
    assert calls == []
