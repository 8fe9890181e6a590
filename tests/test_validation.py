"""Unit tests of the validation data loaders and metrics (synthetic series, no solver)."""
import math

import numpy as np
import pytest

from dilaflow.validation import data as D
from dilaflow.validation import metrics as M
from dilaflow.validation.report import md_table, write_text, fmt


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
