"""Case loading: schema validation (property test over mutations), mapping to Params, grids."""
import math
import subprocess
import sys
import tomllib

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings, strategies as st

from case_data import valid
from dilaflow.case import schema as S
from dilaflow.case.load import apply_overrides, dump_toml, load_case
from dilaflow.case.validate import DEFAULT_SOURCE_PASSES, validate
from dilaflow.errors import CaseError, DilaflowError, show
from dilaflow.model.params import CLOSURE_A52, CLOSURE_NONE, DRAG_CONSTANT, PEQ_POWER

# --------------------------------------------------------------------- helpers
REQUIRED = {
    0: ["case.name", "case.dimension", "physics.rho_s", "physics.rho_f", "physics.theta_deg",
        "physics.delta_deg", "physics.closure", "physics.eta_f", "numerics.t_end",
        "initial.phi", "initial.h_m"],
    1: ["case.name", "physics.rho_s", "physics.closure", "physics.drag.beta",
        "numerics.t_end", "domain.x_min", "domain.x_max", "domain.nx", "bed.amplitude",
        "bed.width", "initial.phi", "initial.region[0].x_min", "initial.region[0].x_max",
        "initial.table.x"],
    2: ["case.name", "physics.rho_s", "domain.ny", "domain.y_max", "bed.file", "initial.phi",
        "initial.region[0].shape", "initial.region[0].y_min", "initial.region[1].radius",
        "initial.region[2].y", "initial.region[3].radius_y", "initial.raster[0].file",
        "initial.raster[0].field"],
}
TABLES = {
    0: ["case", "physics", "physics.p_eq", "physics.drag", "numerics", "initial", "output"],
    1: ["case", "physics", "physics.p_eq", "physics.drag", "numerics", "domain", "bed",
        "initial", "initial.region[0]", "initial.table", "output"],
    2: ["case", "physics", "numerics", "domain", "bed", "initial", "initial.region[0]",
        "initial.region[2]", "initial.raster[0]", "output"],
}
NUMBER_KEYS = {
    0: ["physics.rho_s", "physics.g", "physics.K", "numerics.t_end", "numerics.rtol",
        "initial.phi", "initial.h_m", "initial.v", "physics.p_eq.lambda"],
    1: ["physics.rho_f", "numerics.cfl", "domain.x_max", "bed.center", "initial.eta",
        "initial.region[0].h_m", "physics.drag.beta", "physics.p_eq.exponent"],
    2: ["domain.y_max", "bed.offset", "initial.v_y", "initial.region[0].y_min",
        "initial.region[1].radius", "initial.region[3].angle_deg", "initial.raster[0].scale",
        "initial.region[1].v_x"],
}
STRING_KEYS = {0: ["case.name", "physics.closure", "initial.surface", "physics.p_eq.law"],
               1: ["physics.pressure_model", "domain.bc_right", "bed.kind", "physics.drag.law"],
               2: ["bed.file", "initial.region[0].shape", "initial.raster[0].field",
                   "domain.bc_top", "initial.raster[0].file"]}
INTEGER_KEYS = {0: ["case.dimension", "numerics.n_output"],
                1: ["domain.nx", "numerics.order", "numerics.source_passes"],
                2: ["domain.ny", "bed.band", "initial.raster[0].band"]}
LIST_KEYS = {0: [], 1: ["numerics.output_times", "initial.table.x", "initial.table.v"],
             2: ["initial.region[2].x", "initial.region[2].y"]}
OUT_OF_RANGE = {
    0: {"physics.rho_s": [0.0, -1.0], "physics.rho_f": [-1.0, 2500.0, 3000.0],
        "physics.theta_deg": [90.0, -95.0], "physics.delta_deg": [-1.0, 90.0],
        "physics.K": [-0.5], "physics.phi_stat": [0.0, 1.0], "physics.eta_f": [0.0, -1e-3],
        "numerics.t_end": [0.0, -2.0], "numerics.n_output": [1, 0], "numerics.rtol": [0.0, 1.0],
        "initial.phi": [0.0, 1.0, 1.5, -0.1], "initial.h_m": [0.0, -1e-3],
        "initial.h_f": [-0.01], "physics.p_eq.p_ref": [0.0], "physics.drag.d": [-1e-4],
        "numerics.h_dry": [0.0], "case.dimension": [3, -1], "physics.g": [0.0]},
    1: {"domain.nx": [3, 0], "domain.x_max": [0.0, -1.0], "numerics.cfl": [0.0, 1.5],
        "bed.width": [0.0], "initial.region[0].x_min": [-5.0], "initial.region[0].x_max":
        [2.0, 0.0], "initial.region[0].phi": [1.0, 0.0], "initial.phi": [1.2],
        "output.checkpoint_interval": [-1.0], "physics.drag.beta": [0.0],
        "numerics.source_passes": [0, -2, 1001], "numerics.output_times": [[0.0, 2.0], [0.5, 0.2], [-1.0, 0.5]],
        "initial.table.x": [[0.2, 1.0], [0.0, 0.0, 1.0]], "initial.table.v": [[0.0, 1.0, 2.0]]},
    2: {"domain.ny": [3], "domain.y_max": [0.1, -1.0],
        "initial.region[0].y_max": [5.0, 0.05], "initial.region[0].x_min": [0.0],
        "initial.region[1].center_x": [-3.0, 1.9], "initial.region[1].radius": [0.0],
        "initial.region[2].x": [[1.2, 1.8], [1.2, 1.8, 2.5]], "initial.region[2].y": [[0.1, 0.2]],
        "initial.region[3].radius_x": [-0.1], "bed.band": [0], "initial.raster[0].band": [0],
        "initial.phi": [1.0], "initial.region[1].h_m": [-0.1], "numerics.cfl": [1.0]},
}
# mutations named by another key: (key set, value, key the error must name)
CROSS = {0: [], 1: [], 2: [
    ("domain.x_max", 2.5, "bed.file"),                      # raster does not cover the domain
    ("domain.y_min", -0.2, "bed.file"),
    ("bed.file", "no_such_dem.tif", "bed.file"),             # missing (relative to the case)
    ("initial.raster[0].file", "/nonexistent/h.asc", "initial.raster[0].file"),
    ("initial.raster[0].scale", -0.01, "initial.raster[0].file"),   # h_f < 0 from the raster
    ("initial.region[1].radius", 0.01, "initial.region[1]"),        # no cell centre inside
    ("initial.region[0].radius", 0.3, "initial.region[0].radius"),  # not for a rectangle
    ("initial.region[2].center_x", 1.0, "initial.region[2].center_x"),
    ("bed.center", 0.5, "bed.center"),                       # the 1D key name
    ("initial.v", 0.5, "initial.v"),                         # 1D field name
    ("initial.region[1].phi", 1.2, "initial.region[1].phi"),
    ("domain.bc_bottom", "periodic", "domain.bc_top"),
    ("domain.bc_top", "periodic", "domain.bc_bottom")]}
ENUM_KEYS = {0: ["physics.closure", "physics.pressure_model", "physics.velocity_model",
                 "physics.limit", "physics.p_eq.law", "physics.drag.law", "initial.surface"],
             1: ["domain.bc_left", "domain.bc_right", "bed.kind", "physics.closure",
                 "physics.limit"],
             2: ["domain.bc_bottom", "bed.kind", "initial.region[0].shape",
                 "initial.region[3].shape", "initial.raster[0].field",
                 "initial.raster[0].method"]}


def split(key: str) -> list:
    """'initial.region[0].x_min' -> ['initial', 'region', 0, 'x_min']"""
    out = []
    for part in key.split("."):
        name, _, index = part.partition("[")
        out.append(name)
        if index:
            out.append(int(index.rstrip("]")))
    return out


def parent_and_name(case: dict, key: str):
    path = split(key)
    node = case
    for p in path[:-1]:
        node = node[p]
    return node, path[-1]


def set_key(case: dict, key: str, value) -> None:
    node, name = parent_and_name(case, key)
    node[name] = value


def error_of(case: dict, tmp_path) -> CaseError:
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    with pytest.raises(DilaflowError) as info:
        load_case(path)
    return info.value


def assert_names(error: Exception, key: str, path) -> None:
    text = str(error)
    assert "\n" not in text
    assert text.startswith(f"{path}: {key}: ") or text.startswith(f"{path}: {key} = "), text


# ------------------------------------------------------------ property test
dimension = st.sampled_from([0, 1, 2])
identifier = st.from_regex(r"[a-z][a-z_]{0,12}", fullmatch=True)


@st.composite
def mutation(draw):
    """(dimension, key the error must name, function that applies the mutation)."""
    dim = draw(dimension)
    kind = draw(st.sampled_from(["drop", "unknown", "type", "range", "enum"] +
                                ["cross"] * bool(CROSS[dim])))
    if kind == "cross":
        key, value, named = draw(st.sampled_from(CROSS[dim]))
        return dim, named, lambda c: set_key(c, key, value)
    if kind == "drop":
        key = draw(st.sampled_from(REQUIRED[dim]))
        return dim, key, lambda c: parent_and_name(c, key)[0].pop(parent_and_name(c, key)[1])
    if kind == "unknown":
        table = draw(st.sampled_from(TABLES[dim]))
        name = draw(identifier.filter(lambda n: n not in known_names(table, dim)))
        return dim, f"{table}.{name}", lambda c: parent_and_name(c, f"{table}.{name}")[0]\
            .__setitem__(name, 1.0)
    if kind == "type":
        key, value = draw(wrong_type(dim))
    elif kind == "range":
        key = draw(st.sampled_from(sorted(OUT_OF_RANGE[dim])))
        value = draw(st.sampled_from(OUT_OF_RANGE[dim][key]))
    else:
        key = draw(st.sampled_from(ENUM_KEYS[dim]))
        value = draw(st.text(min_size=1, max_size=8).filter(lambda v: v not in all_choices()))
    return dim, key, lambda c: set_key(c, key, value)


@st.composite
def wrong_type(draw, dim):
    groups = [(NUMBER_KEYS, ["abc", True, [1.0], {"a": 1}]), (STRING_KEYS, [1.5, 2, False]),
              (INTEGER_KEYS, [1.5, "4", True]), (LIST_KEYS, ["abc", 3.0, ["a", "b"], []])]
    keys, values = draw(st.sampled_from([g for g in groups if g[0][dim]]))
    return draw(st.sampled_from(keys[dim])), draw(st.sampled_from(values))


def known_names(table: str, dim: int) -> set:
    specs = {"case": S.CASE, "physics": S.PHYSICS, "physics.p_eq": S.P_EQ,
             "physics.drag": S.DRAG, "numerics": S.NUMERICS, "initial": S.INITIAL_1D,
             "domain": S.DOMAIN, "bed": S.BED, "initial.region[0]": S.REGION,
             "initial.table": S.FIELD_TABLE, "output": S.OUTPUT}
    if dim == 2:
        specs.update({"initial": S.INITIAL_2D, "domain": S.DOMAIN_2D, "bed": S.BED_2D,
                      "initial.region[0]": S.REGION_2D, "initial.region[2]": S.REGION_2D,
                      "initial.raster[0]": S.RASTER_FIELD})
    return set(specs[table]) | {"p_eq", "drag", "region", "table", "surface", "raster"}


def all_choices() -> set:
    return {c for spec in (S.PHYSICS, S.P_EQ, S.DRAG, S.INITIAL_0D, S.DOMAIN, S.BED,
                           S.DOMAIN_2D, S.BED_2D, S.REGION_2D, S.RASTER_FIELD)
            for key in spec.values() for c in key.choices}


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutation())
def test_every_mutation_is_a_one_line_error_naming_the_key(tmp_path, m):
    dim, key, mutate = m
    case = valid(dim)
    mutate(case)
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    with pytest.raises(DilaflowError) as info:
        load_case(path)
    assert_names(info.value, key, path)
    assert list(tmp_path.iterdir()) == [path]       # nothing written next to the case


@pytest.mark.parametrize("dim", [0, 1, 2])
def test_unmutated_cases_are_valid(dim, tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(valid(dim)))
    assert load_case(path).dimension == dim


CLI_MUTATIONS = [(0, "physics.closure", "D"), (0, "initial.h_m", -1.0),
                 (1, "domain.nx", 2.5), (1, "bed.kind", "wavy"),
                 (2, "initial.region[0].shape", "hexagon"), (2, "bed.file", "missing.tif")]


def mutated_case_file(tmp_path, dim, key, value):
    case = valid(dim)
    set_key(case, key, value)
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    return path


def assert_one_line_rejection(tmp_path, path, key, stderr):
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}: {key} = ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml"]     # no out.nc


@pytest.mark.parametrize("dim,key,value", CLI_MUTATIONS)
def test_cli_rejects_mutation_with_exit_2_and_no_traceback(dim, key, value, tmp_path,
                                                           capsys):
    """`dilaflow run` (cli.main, in this process) on each mutated case: exit 2, one line."""
    from dilaflow.cli import main
    path = mutated_case_file(tmp_path, dim, key, value)
    assert main(["run", str(path), "-o", str(tmp_path / "out.nc")]) == 2
    assert_one_line_rejection(tmp_path, path, key, capsys.readouterr().err)


def test_python_m_dilaflow_rejects_a_mutation_with_exit_2_and_no_traceback(tmp_path):
    """The same through a fresh interpreter (`python -m dilaflow`: its exit status and
    stderr), for one mutation."""
    dim, key, value = CLI_MUTATIONS[0]
    path = mutated_case_file(tmp_path, dim, key, value)
    proc = subprocess.run([sys.executable, "-m", "dilaflow", "run", str(path), "-o",
                           str(tmp_path / "out.nc")], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 2
    assert_one_line_rejection(tmp_path, path, key, proc.stderr)


# -------------------------------------------------------------- exact messages
def test_bad_closure_message_lists_the_choices(tmp_path):
    case = valid(0)
    case["physics"]["closure"] = "D"
    assert str(error_of(case, tmp_path)).endswith(
        'physics.closure = "D": must be one of "A52", "A53", "B", "C"')


def test_unknown_key_suggests_the_close_match(tmp_path):
    case = valid(0)
    case["physics"]["rho_ss"] = 2.0
    assert str(error_of(case, tmp_path)).endswith('physics.rho_ss: unknown key; did you mean '
                                                  '"rho_s"?')


def test_periodic_on_one_side_only_is_an_error(tmp_path):
    case = valid(1)
    case["domain"]["bc_left"] = "periodic"
    assert 'domain.bc_right = "outflow": "periodic" must be set on both sides' in \
        str(error_of(case, tmp_path))


def test_region_between_cell_centres_is_an_error(tmp_path):
    case = valid(1)
    case["initial"]["region"][0].update(x_min=0.0, x_max=0.02)    # dx = 0.05
    assert "initial.region[0]: [0.0, 0.02) contains no cell centre" in \
        str(error_of(case, tmp_path))


def test_toml_syntax_error_is_one_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[case]\nname = \n")
    with pytest.raises(DilaflowError) as info:
        load_case(path)
    assert str(info.value).startswith(f"{path}: TOML syntax error") and \
        "\n" not in str(info.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(DilaflowError, match="no such case file"):
        load_case(tmp_path / "nope.toml")


def test_dry_limit_rejects_a_fluid_layer(tmp_path):
    case = valid(0)
    case["physics"].update(limit="dry")
    del case["physics"]["rho_f"], case["physics"]["eta_f"]
    assert "initial.h_f = 0.05: must be 0 when physics.rho_f = 0" in str(error_of(case, tmp_path))


def test_long_lists_are_abbreviated_in_messages(tmp_path):
    case = valid(1)
    case["initial"]["table"] = {"x": [float(v) for v in range(10, 0, -1)], "v": [0.0] * 10}
    text = str(error_of(case, tmp_path))
    assert "initial.table.x = [10.0, 9.0, 8.0, 7.0, 6.0, ..., 1.0] (10 values)" in text


# --------------------------------------------------------- mapping to Params
def write_case(tmp_path, case) -> str:
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    return str(path)


def test_0d_case_maps_onto_params_and_numerics(tmp_path):
    case = valid(0)
    case["physics"].update(bottom_viscous=3.0, velocity_model="simplified")
    c = load_case(write_case(tmp_path, case), overrides=["numerics.h_dry=1e-6"])
    P = c.params
    assert (P.rho_s, P.rho_f, P.eta_f, P.k_visc, P.h_dry, P.simplified) == \
        (2500.0, 1041.0, 0.096, 3.0, 1e-6, 1)
    assert math.isclose(P.theta, math.radians(25.0)) and P.rigid_drag == 0
    np.testing.assert_allclose(c.numerics.times, np.linspace(0, 2.0, 11))
    assert c.init == {"phi": 0.56, "h_m": 4.9e-3, "h_f": 0.05, "v": 0.0, "u": 0.0, "u_f": 0.0}
    assert (c.surface, c.output_path, c.numerics.rtol) == ("horizontal", "loose.nc", 1e-8)


def test_1d_laws_map_onto_params(tmp_path):
    c = load_case(write_case(tmp_path, valid(1)))
    P = c.params
    assert (P.closure, P.peq_law, P.lam, P.drag_law, P.beta_const, P.pressure_model) == \
        (CLOSURE_A52, PEQ_POWER, 10.0, DRAG_CONSTANT, 1e5, 1)
    assert (c.numerics.cfl, c.numerics.order, c.bc) == (0.4, 2, ("wall", "outflow"))


@pytest.mark.parametrize("limit,closure,K,rigid", [("two_layer", CLOSURE_NONE, 1.0, 0),
                                                    ("fernandez_nieto", CLOSURE_NONE, 0.0, 1)])
def test_limits_force_their_closure_settings(tmp_path, limit, closure, K, rigid):
    case = valid(1)
    if limit == "two_layer":
        case["initial"]["phi"] = case["initial"]["region"][0]["phi"] = 1.0
    c = load_case(write_case(tmp_path, case), overrides=[f"physics.limit={limit}"])
    assert (c.params.closure, c.params.K, c.params.rigid_drag) == (closure, K, rigid)


def test_dry_limit_sets_rho_f_and_eta_f_to_zero(tmp_path):
    case = valid(0)
    case["physics"]["limit"] = "dry"
    case["initial"]["h_f"] = 0.0
    del case["physics"]["rho_f"], case["physics"]["eta_f"]
    c = load_case(write_case(tmp_path, case))
    assert (c.params.rho_f, c.params.eta_f) == (0.0, 0.0)


def test_shallow_water_requires_phi_zero_and_two_layer_allows_one(tmp_path):
    case = valid(1)
    case["initial"]["region"][0]["phi"] = 0.0
    case["initial"]["phi"] = 0.0
    c = load_case(write_case(tmp_path, case), ["physics.limit=shallow_water"])
    assert np.all(c.fields["phi"] == 0)
    case["initial"]["region"][0]["phi"] = 1.0
    case["initial"]["phi"] = 1.0
    c = load_case(write_case(tmp_path, case), ["physics.limit=two_layer"])
    assert np.all(c.fields["phi"] == 1)
    with pytest.raises(CaseError, match="initial.phi = 0.55: must be 0 with physics.limit"):
        load_case(write_case(tmp_path, valid(1)), ["physics.limit=shallow_water"])


@pytest.mark.parametrize("limit,passes", [("none", 12), ("dry", 12), ("two_layer", 1),
                                          ("fernandez_nieto", 1), ("shallow_water", 1)])
def test_source_passes_default_to_the_coupled_passes_where_the_grains_dilate(tmp_path,
                                                                             limit, passes):
    case = valid(1)
    phi = {"shallow_water": 0.0, "two_layer": 1.0}.get(limit)
    if phi is not None:
        case["initial"]["phi"] = case["initial"]["region"][0]["phi"] = phi
    if limit == "dry":
        del case["physics"]["rho_f"], case["physics"]["eta_f"]
        case["initial"] = {"phi": 0.55, "h_m": 0.0,
                           "region": [{"x_min": 0.0, "x_max": 0.3, "h_m": 0.05}]}
    case["physics"]["limit"] = limit
    c = load_case(write_case(tmp_path, case))
    assert c.numerics.source_passes == c.resolved["numerics"]["source_passes"] == passes
    assert passes == (DEFAULT_SOURCE_PASSES if limit in ("none", "dry") else 1)
    c = load_case(write_case(tmp_path, case), ["numerics.source_passes=3"])
    assert c.numerics.source_passes == 3


def test_source_passes_given_set_and_resolved_round_trip(tmp_path):
    case = valid(1)
    case["numerics"]["source_passes"] = 5
    c = load_case(write_case(tmp_path, case))
    assert c.numerics.source_passes == 5
    again = tmp_path / "again.toml"
    again.write_text(dump_toml(c.resolved))
    assert load_case(again).resolved["numerics"]["source_passes"] == 5
    assert load_case(again, ["numerics.source_passes=1"]).numerics.source_passes == 1


@pytest.mark.parametrize("value,allowed", [
    (0, "must be >= 1"), (-3, "must be >= 1"), (2.5, "must be an integer"),
    (True, "must be an integer"), ("4", "must be an integer"),
    (1001, "must lie in [1, 1000] (coupled passes of the source step per step)")])
def test_source_passes_bad_values_are_one_line_errors(tmp_path, value, allowed):
    case = valid(1)
    case["numerics"]["source_passes"] = value
    path = write_case(tmp_path, case)
    with pytest.raises(CaseError) as info:
        load_case(path)
    assert str(info.value) == (f"{path}: numerics.source_passes = {show(value)}: "
                               f"{allowed}")


def test_source_passes_are_refused_in_0d(tmp_path):
    with pytest.raises(CaseError, match="numerics.source_passes = 2: only used with "
                                        "case.dimension = 1 or 2"):
        load_case(write_case(tmp_path, valid(0)), ["numerics.source_passes=2"])


@pytest.mark.parametrize("value,allowed", [
    ("foo", 'must be one of "surfaces", "thickness"'),
    ("Thickness", 'must be one of "surfaces", "thickness"'), (2, "must be a string")])
def test_reconstruction_bad_values_are_one_line_errors_naming_the_choices(tmp_path, value,
                                                                          allowed):
    case = valid(1)
    case["numerics"]["reconstruction"] = value
    path = write_case(tmp_path, case)
    with pytest.raises(CaseError) as info:
        load_case(path)
    assert str(info.value) == f"{path}: numerics.reconstruction = {show(value)}: {allowed}"


def test_reconstruction_default_set_and_resolved_round_trip(tmp_path):
    """Left out: "surfaces" (in the resolved case too); --set and a resolved case carry
    "thickness" to Numerics; 0D refuses the key."""
    path = write_case(tmp_path, valid(1))
    c = load_case(path)
    assert c.numerics.reconstruction == c.resolved["numerics"]["reconstruction"] == "surfaces"
    c = load_case(path, ['numerics.reconstruction="thickness"'])
    assert c.numerics.reconstruction == "thickness"
    again = tmp_path / "again.toml"
    again.write_text(dump_toml(c.resolved))
    assert load_case(again).numerics.reconstruction == "thickness"
    with pytest.raises(CaseError, match='numerics.reconstruction = "thickness": only used '
                                        "with case.dimension = 1 or 2"):
        load_case(write_case(tmp_path, valid(0)), ['numerics.reconstruction="thickness"'])


def test_0d_refuses_the_pure_fluid_and_pure_grain_limits(tmp_path):
    path = write_case(tmp_path, valid(0))
    for limit in ("shallow_water", "two_layer"):
        with pytest.raises(CaseError, match=f'physics.limit = "{limit}": must be "none"'):
            load_case(path, [f"physics.limit={limit}", "initial.phi=0"])


# ------------------------------------------------------------------ 1D grid
def test_1d_grid_bed_and_initial_fields(tmp_path):
    c = load_case(write_case(tmp_path, valid(1)))
    dx = 1.0 / 20
    np.testing.assert_allclose(c.x, dx * (np.arange(20) + 0.5))
    np.testing.assert_allclose(c.b, 0.01 * np.exp(-0.5 * ((c.x - 0.5) / 0.1) ** 2))
    inside = c.x < 0.3
    np.testing.assert_allclose(c.fields["h_m"], np.where(inside, 0.05, 0.0))
    np.testing.assert_allclose(c.fields["phi"], np.where(inside, 0.6, 0.55))
    np.testing.assert_allclose(c.fields["h_f"], np.maximum(0.1 - c.b - c.fields["h_m"], 0))
    np.testing.assert_allclose(c.fields["v"], c.x)          # table v = x
    assert set(c.fields) == {"phi", "h_m", "h_f", "v", "u", "u_f"}


def test_bed_table_is_interpolated(tmp_path):
    case = valid(1)
    case["bed"] = {"kind": "table", "x": [0.0, 1.0], "b": [0.2, 0.0]}
    c = load_case(write_case(tmp_path, case))
    np.testing.assert_allclose(c.b, 0.2 * (1 - c.x))


# ------------------------------------------------------ overrides, resolved case
def test_overrides_are_toml_values_or_strings():
    raw = apply_overrides({"physics": {}}, ["physics.closure=B", 'physics.pressure_model="I"',
                                            "numerics.t_end=3", "new.table.key=[1, 2]"])
    assert raw == {"physics": {"closure": "B", "pressure_model": "I"}, "numerics": {"t_end": 3},
                   "new": {"table": {"key": [1, 2]}}}


def test_override_without_equals_sign_is_an_error():
    with pytest.raises(CaseError, match=r'--set = "physics.closure": expected section.key'):
        apply_overrides({}, ["physics.closure"])


def test_override_indexes_an_array_of_tables():
    raw = apply_overrides({"initial": {"region": [{"h_m": 1.0}]}}, ["initial.region[0].h_m=0.2"])
    assert raw == {"initial": {"region": [{"h_m": 0.2}]}}
    with pytest.raises(CaseError, match=r"initial\.region\[1\]: no such entry"):
        apply_overrides(raw, ["initial.region[1].h_m=0.2"])


@pytest.mark.parametrize("dim", [0, 1, 2])
def test_resolved_case_round_trips_through_toml(dim, tmp_path):
    c = load_case(write_case(tmp_path, valid(dim)))
    text = dump_toml(c.resolved)
    assert tomllib.loads(text) == c.resolved
    assert validate(tomllib.loads(text)) == c.resolved
    assert c.resolved["physics"]["g"] == 9.81 and c.resolved["physics"]["limit"] == "none"


def test_table_of_the_other_dimension_is_named(tmp_path):
    case = valid(0)
    case["domain"] = {"x_min": 0.0, "x_max": 1.0, "nx": 10}
    assert str(error_of(case, tmp_path)).endswith(
        "domain: table [domain] is not used with case.dimension = 0")
