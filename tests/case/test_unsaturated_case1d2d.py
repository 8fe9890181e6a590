"""1D and 2D case files of unsaturated grain columns (h_f < 0, docs/model.md §11): a
negative initial h_f (number, table column, region, raster) or a water_table level, checked
against the pore volume h_f >= -(1 - phi) h_m in every cell before any work; a subaerial
case needs no fluid above the grains."""
import warnings

import numpy as np
import pytest
import tomli_w

from case_data import valid
from dilaflow.case.build import build_case
from dilaflow.case.load import load_case
from dilaflow.case.validate import validate
from dilaflow.errors import CaseError

PLANE = {"x": [0.0, 1.0], "b": [0.0, 0.1]}          # 1D bed: b = 0.1 x


def case_1d(**initial):
    c = valid(1)
    c["bed"] = {"kind": "table", **PLANE}
    c["initial"] = {"phi": 0.6, "h_m": 0.0,
                    "region": [{"x_min": 0.0, "x_max": 0.6, "h_m": 0.05}], **initial}
    return c


def built(c):
    with warnings.catch_warnings():
        warnings.simplefilter("error")                  # no "every cell is dry" warning
        return build_case(validate(c))


def expected_from_level(level, b, h_m, phi):
    """docs/model.md §11.1 read backwards, written out case by case."""
    out = np.empty_like(b)
    for i, (bb, h, p) in enumerate(zip(b, h_m, phi)):
        if level >= bb + h:
            out[i] = level - bb - h                     # fluid above the grains
        elif level >= bb:
            out[i] = -(1 - p) * (bb + h - level)        # water table inside the grains
        else:
            out[i] = -(1 - p) * h                       # below the bed: a dry column
    return out


def test_negative_h_f_background_where_there_are_grains():
    c = case_1d()
    c["initial"]["h_m"] = 0.05
    c["initial"]["h_f"] = -0.01
    case = built(c)
    assert (case.fields["h_f"] == -0.01).all()
    assert case.resolved["initial"]["h_f"] == -0.01


@pytest.mark.parametrize("level", [0.08, 0.07, 0.03, -0.01])
def test_water_table_level_1d(level):
    case = built(case_1d(water_table=level))
    f = case.fields
    want = expected_from_level(level, case.b, f["h_m"], f["phi"])
    np.testing.assert_allclose(f["h_f"], want, rtol=1e-12, atol=1e-15)
    grains = f["h_m"] > 0
    s = f["h_m"] + np.minimum(f["h_f"], 0) / (1 - f["phi"])
    eta = np.where(f["h_f"] >= 0, case.b + f["h_m"] + f["h_f"], case.b + s)
    wet_above = level >= case.b + f["h_m"]
    np.testing.assert_allclose(eta[grains & (level >= case.b)], level, rtol=1e-12)
    assert (f["h_f"][grains & ~wet_above] < 0).all()
    assert (f["h_f"][~grains] >= 0).all() and not np.signbit(f["h_f"][~grains]).any()
    assert case.resolved["initial"]["water_table"] == level       # kept: loads again


def test_h_f_profile_table_and_region():
    c = case_1d(h_f=0.0)
    c["initial"]["table"] = {"x": [0.0, 0.6, 1.0], "h_f": [-0.02, 0.0, 0.0]}
    c["initial"]["region"].append({"x_min": 0.2, "x_max": 0.4, "h_f": -0.015})
    case = built(c)
    x, h_f = case.x, case.fields["h_f"]
    inside = (x >= 0.2) & (x < 0.4)
    np.testing.assert_array_equal(h_f[inside], -0.015)
    table = ~inside & (x < 0.6)
    np.testing.assert_allclose(h_f[table], np.interp(x[table], [0, 0.6], [-0.02, 0]))
    assert (h_f[table] < 0).all()


def test_a_region_water_table_beside_a_lake():
    c = case_1d(eta=0.2)
    c["initial"]["region"].append({"x_min": 0.0, "x_max": 0.3, "water_table": 0.01})
    case = built(c)
    x, f = case.x, case.fields
    left = x < 0.3
    np.testing.assert_allclose(f["h_f"][left], expected_from_level(
        0.01, case.b[left], f["h_m"][left], f["phi"][left]), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(f["h_f"][~left], (0.2 - case.b - f["h_m"])[~left])


def test_a_dry_column_within_round_off_is_the_bound():
    c = case_1d()
    c["initial"]["region"][0]["h_f"] = -0.4 * 0.05 * (1 + 1e-14)
    case = built(c)
    grains = case.fields["h_m"] > 0
    np.testing.assert_array_equal(case.fields["h_f"][grains],
                                  -(1.0 - case.fields["phi"][grains]) * 0.05)


def one_line_error(c):
    with pytest.raises(CaseError) as info:
        build_case(validate(c))
    text = str(info.value)
    assert "\n" not in text, text
    return text


@pytest.mark.parametrize("where,key,words", [
    ("region", "initial.region[0].h_f", "(h_m = 0.05 m, phi = 0.6"),
    ("background", "initial.h_f", "no grains there"),
    ("table", "initial.table.h_f", "no grains there"),
])
def test_h_f_below_the_pore_volume_is_refused_naming_key_value_and_place(where, key, words):
    c = case_1d()
    if where == "region":
        c["initial"]["region"][0]["h_f"] = -0.03          # pores hold 0.4 x 0.05 = 0.02
    elif where == "background":
        c["initial"]["h_f"] = -0.01                       # also on the bare bed
    else:
        c["initial"]["table"] = {"x": [0.0, 1.0], "h_f": [-0.01, -0.01]}
    text = one_line_error(c)
    assert text.startswith(f"{key} = "), text
    assert "h_f must be >= -(1 - phi) h_m" in text and words in text, text
    assert "at x = " in text, text


def test_bound_message_names_the_cell_and_its_bound():
    c = case_1d()
    c["initial"]["region"][0]["h_f"] = -0.03
    text = one_line_error(c)
    assert "at x = 0.025 m" in text and "= -0.02 m" in text, text


@pytest.mark.parametrize("extra,key,words", [
    (dict(h_f=-0.01, water_table=0.0), "initial.water_table", "not both h_f and water_table"),
    (dict(eta=0.1, water_table=0.0), "initial.water_table", "not both eta and water_table"),
])
def test_one_source_of_h_f_per_table(extra, key, words):
    text = one_line_error(case_1d(**extra))
    assert text.startswith(key) and words in text, text


def test_dry_limit_has_no_water_table():
    c = case_1d(water_table=0.01)
    c["physics"].update(limit="dry", rho_f=0.0)
    c["physics"].pop("eta_f")
    text = one_line_error(c)
    assert text.startswith("initial.water_table") and "physics.rho_f = 0" in text, text


def test_subaerial_case_needs_no_fluid_above():
    """No fluid key at all: the grains are saturated to their top, no fluid above; a level
    below every grain: no fluid anywhere but the pores' lower part, both valid."""
    c = case_1d()
    case = built(c)
    assert (case.fields["h_f"] == 0.0).all() and "h_f" in case.resolved["initial"]
    c = case_1d(water_table=-1.0)                       # below the bed: dry grains
    case = built(c)
    f = case.fields
    assert (f["h_f"][f["h_m"] > 0] == -(1 - 0.6) * 0.05).all()
    assert (f["h_f"] <= 0).all() and (f["h_f"][f["h_m"] == 0] == 0).all()


def test_check_command_accepts_a_negative_h_f(tmp_path, capsys):
    from dilaflow.cli import main
    c = case_1d(water_table=0.03)
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(c))
    code = main(["check", str(path)])
    run = capsys.readouterr()
    assert code == 0, run.err
    assert "water_table = 0.03" in run.out
    again = tmp_path / "again.toml"                     # the resolved case loads again
    again.write_text(run.out)
    np.testing.assert_array_equal(load_case(again).fields["h_f"],
                                  load_case(path).fields["h_f"])


# --------------------------------------------------------------------------------- 2D
def case_2d(**initial):
    c = valid(2)                                         # b = 0.1 x - 0.05 y on the plane
    c["initial"].update(initial)
    return c


def test_water_table_level_2d():
    c = case_2d()
    del c["initial"]["raster"]
    c["initial"].pop("h_f")
    c["initial"]["water_table"] = 0.02
    case = built(c)
    f = case.fields
    want = np.array([expected_from_level(0.02, b_row, h_row, p_row) for b_row, h_row, p_row
                     in zip(case.b, f["h_m"], f["phi"])])
    np.testing.assert_allclose(f["h_f"], want, rtol=1e-12, atol=1e-15)
    assert (f["h_f"] < 0).any() and (f["h_f"] > 0).any()


def test_negative_h_f_from_a_raster_and_a_region_2d():
    c = case_2d()
    c["initial"]["raster"][0]["offset"] = -0.02        # h_f = 0.01 raster - 0.02 < 0
    c["initial"]["region"][0]["h_f"] = -0.01            # 0.05 m of grains at phi = 0.6
    text = one_line_error(c)                            # negative on bare cells: refused
    assert text.startswith("initial.raster[0].file = ") and "at (x, y) = (" in text, text
    assert "no grains there" in text
    c["initial"]["raster"][0]["offset"] = 0.0
    case = built(c)
    X, Y = np.meshgrid(case.x, case.y)
    inside = (X >= 0.2) & (X <= 0.6) & (Y >= 0.1) & (Y <= 0.7)
    np.testing.assert_array_equal(case.fields["h_f"][inside], -0.01)
    assert (case.fields["h_f"][~inside] >= 0).all()


def test_region_bound_2d_names_the_region():
    c = case_2d()
    c["initial"]["region"][0]["h_f"] = -0.03
    text = one_line_error(c)
    assert text.startswith("initial.region[0].h_f = -0.03") and "(h_m = 0.05 m" in text
