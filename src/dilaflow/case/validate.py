"""Validation of a raw case dict: every table against its schema (:mod:`dilaflow.case.schema`;
2D tables: :mod:`dilaflow.case.domain2d`), then the cross-key rules (docs/case-format.md,
"Rules beyond the per-key ranges"); the first problem is one CaseError line."""
from __future__ import annotations

from itertools import accumulate
from pathlib import Path, PurePosixPath, PureWindowsPath

from dilaflow.case import schema as S
from dilaflow.case.boundary import validate_boundary
from dilaflow.case.domain2d import check_bounds, check_domain, default_theta, \
    validate_grid_2d
from dilaflow.case.fields1d import check_field_values, check_phi, h_f_of_water_table
from dilaflow.case.keys import NUMBER, array_of_tables, as_table, check_increasing, \
    check_no_unknown, take_table
from dilaflow.case.memory import check_memory
from dilaflow.case.ranges import check_ranges
from dilaflow.errors import CaseError, show
from dilaflow.model.params import CLOSURE_NONE, LIMIT_DRY, LIMIT_SHALLOW_WATER, \
    LIMIT_TWO_LAYER, LIMITS
from dilaflow.solvers.defaults import DEFAULT_CFL, DEFAULT_SHEAR_PASSES, DEFAULT_SPLITTING, \
    DEFAULT_SPLITTING_DILATING

DEFAULT_SOURCE_PASSES = 12     # where the grains dilate (1 elsewhere): docs/case-format.md
LIMITS_1D = (LIMIT_SHALLOW_WATER, LIMIT_TWO_LAYER)   # no dilatancy in a uniform layer (0D)


def table_at(raw: dict, key: str, required: bool = False) -> dict:
    """The table ``key`` (dotted: ``raw`` holds its last part) of ``raw``; {} if absent."""
    name = key.rpartition(".")[2]
    if name not in raw:
        if required:
            raise CaseError(key, f"required table [{key}] missing")
        return {}
    return as_table(key, raw[name])


def validate(raw: dict, base_dir=None) -> dict:
    """Check a raw case dict; return the resolved nested dict (defaults filled); ``base_dir``:
    the folder relative raster paths are read from (default: the current one)."""
    ctx: dict = {}
    case = take_table("case", table_at(raw, "case", True), S.CASE, ctx)
    check_sections(raw, case["dimension"])
    if case["dimension"] == 2:
        raw = default_theta(raw)
    out = {"case": case, "physics": validate_physics(table_at(raw, "physics", True), ctx)}
    out["numerics"] = validate_numerics(table_at(raw, "numerics", True), ctx)
    if case["dimension"] == 0:
        out["initial"] = validate_initial_0d(table_at(raw, "initial", True), ctx)
    elif case["dimension"] == 1:
        validate_grid(raw, out, ctx)
    else:
        tables = {name: table_at(raw, name, name != "bed") for name in ("domain", "bed",
                                                                        "initial")}
        validate_grid_2d(tables, out, ctx, Path(base_dir or ".").resolve())
    if case["dimension"] in (1, 2):
        out["boundary"] = validate_boundary(raw.get("boundary"), out["domain"],
                                            S.SIDES[case["dimension"]], ctx)
    out["output"] = take_table("output", table_at(raw, "output"), S.OUTPUT, ctx)
    if "path" in out["output"]:
        check_output_path(out["output"]["path"])
    check_ranges(out)
    if case["dimension"] == 0 and out["initial"]["h_m"] <= out["numerics"]["h_dry"]:
        raise CaseError("initial.h_m", "must be > numerics.h_dry = "
                        f"{show(out['numerics']['h_dry'])} (else the layer is dry)",
                        out["initial"]["h_m"])
    check_memory(out)
    return {k: v for k, v in out.items() if v != {}}


def check_output_path(text: str) -> None:
    """[output] path: relative, inside the working directory (``-o`` may go anywhere)."""
    parts = PurePosixPath(text.replace("\\", "/")).parts
    depths = accumulate(-1 if part == ".." else 0 if part == "." else 1 for part in parts)
    if (not text.strip() or "\0" in text or PurePosixPath(text).is_absolute()
            or PureWindowsPath(text).drive or text.startswith("~") or min(depths, default=0) < 0):
        raise CaseError("output.path", "must be a relative path that stays inside the working "
                        "directory (-o may name any path)", text)


def check_sections(raw: dict, dimension: int) -> None:
    sections = S.SECTIONS_0D if dimension == 0 else S.SECTIONS_1D
    for name in raw:
        if name not in sections and name in S.SECTIONS_0D + S.SECTIONS_1D:
            raise CaseError(name, f"table [{name}] is not used with case.dimension = "
                            f"{dimension}")
    check_no_unknown("", raw, sections)


def validate_physics(table: dict, ctx: dict) -> dict:
    phys = take_table("physics", table, S.PHYSICS, ctx, children=("p_eq", "drag"))
    phys["p_eq"] = take_table("physics.p_eq", table_at(table, "physics.p_eq"), S.P_EQ, ctx)
    phys["drag"] = take_table("physics.drag", table_at(table, "physics.drag"), S.DRAG, ctx)
    check_densities(phys)
    ctx["physics.rho_f"] = phys["rho_f"]
    return phys


def check_densities(phys: dict) -> None:
    dry = phys["limit"] == LIMIT_DRY
    if "rho_f" not in phys:
        if not dry:
            raise CaseError("physics.rho_f", f"required key missing ({NUMBER})")
        phys["rho_f"] = 0.0
    if dry and phys["rho_f"] != 0:
        raise CaseError("physics.rho_f", f'must be 0 with physics.limit = "{LIMIT_DRY}" '
                        "(or left out)", phys["rho_f"])
    if phys["rho_f"] >= phys["rho_s"]:
        raise CaseError("physics.rho_f", f"must be < physics.rho_s = {show(phys['rho_s'])}",
                        phys["rho_f"])
    if phys["rho_f"] > 0 and "eta_f" not in phys:
        raise CaseError("physics.eta_f", f"required key missing ({NUMBER} > 0, Pa s) "
                        "when physics.rho_f > 0")
    if phys["rho_f"] == 0 and "eta_f" in phys:
        raise CaseError("physics.eta_f", "only used when physics.rho_f > 0", phys["eta_f"])


def validate_numerics(table: dict, ctx: dict) -> dict:
    num = take_table("numerics", table, S.NUMERICS, ctx)
    if ctx["case.dimension"] in DEFAULT_CFL:
        num.setdefault("cfl", DEFAULT_CFL[ctx["case.dimension"]])
        num.setdefault("source_passes", DEFAULT_SOURCE_PASSES if dilates(ctx)
                       else DEFAULT_SHEAR_PASSES)
        num.setdefault("splitting", DEFAULT_SPLITTING_DILATING if dilates(ctx)
                       else DEFAULT_SPLITTING)
        num = {key: num[key] for key in S.NUMERICS if key in num}     # the schema's order
    if "output_times" in num:
        if "n_output" in num:
            raise CaseError("numerics.output_times", "give either numerics.n_output or "
                            "numerics.output_times, not both", num["output_times"])
        check_increasing("numerics.output_times", num["output_times"])
        if num["output_times"][-1] > num["t_end"]:
            raise CaseError("numerics.output_times", "must lie in [0, numerics.t_end = "
                            f"{show(num['t_end'])}]", num["output_times"])
    else:
        num.setdefault("n_output", 101)
    return num


def dilates(ctx: dict) -> bool:
    """Whether the grains dilate under the resolved physics: not where physics.limit sets
    the closure "none" (model/params.py LIMITS) nor in the pure fluid (shallow_water)."""
    limit = ctx["physics.limit"]
    return limit != LIMIT_SHALLOW_WATER and LIMITS[limit].get("closure") != CLOSURE_NONE


def validate_initial_0d(table: dict, ctx: dict) -> dict:
    init = take_table("initial", table, S.INITIAL_0D, ctx)
    if ctx["physics.limit"] in LIMITS_1D:
        *others, last = (f'"{name}"' for name in LIMITS if name not in LIMITS_1D)
        raise CaseError("physics.limit", f"must be {', '.join(others)} or {last} with "
                        "case.dimension = 0 (a uniform layer of pure fluid or pure grains has "
                        "no dilatancy: use dimension 1)", ctx["physics.limit"])
    check_phi("initial.phi", init["phi"], ctx["physics.limit"])
    if "h_f" in init and "water_table" in init:
        raise CaseError("initial.water_table", "give either initial.h_f or "
                        "initial.water_table, not both", init["water_table"])
    if "water_table" in init:        # height of the fluid surface above the bed
        init["h_f"] = float(h_f_of_water_table(init.pop("water_table"), 0.0, init["h_m"],
                                               init["phi"]))
    init.setdefault("h_f", 0.0)
    lowest = -(1.0 - init["phi"]) * init["h_m"]
    if init["h_f"] < lowest:
        raise CaseError("initial.h_f", f"must be >= -(1 - initial.phi) initial.h_m = "
                        f"{show(lowest)} (a negative h_f is the fluid missing from the "
                        f"pores; at that bound the column is dry)", init["h_f"])
    if ctx["physics.rho_f"] == 0 and init["h_f"] != 0:
        raise CaseError("initial.h_f", "must be 0 when physics.rho_f = 0 (dry: no fluid "
                        "layer)", init["h_f"])
    return init


def validate_grid(raw: dict, out: dict, ctx: dict) -> None:
    dom = out["domain"] = take_table("domain", table_at(raw, "domain", True), S.DOMAIN, ctx)
    check_domain(dom, ("x",))
    bed = out["bed"] = take_table("bed", table_at(raw, "bed"), S.BED, ctx)
    if bed["kind"] == "table":
        check_table("bed", bed, ("b",), dom)
    initial = table_at(raw, "initial", True)
    out["initial"] = validate_initial_1d(initial, dom, ctx)


def check_table(prefix: str, table: dict, columns, dom: dict) -> None:
    """A table: x strictly increasing, covering the domain, columns of the same length."""
    xs = table["x"]
    if len(xs) < 2:
        raise CaseError(f"{prefix}.x", "needs at least 2 values", xs)
    check_increasing(f"{prefix}.x", xs)
    if xs[0] > dom["x_min"] or xs[-1] < dom["x_max"]:
        raise CaseError(f"{prefix}.x", f"must cover the domain [{show(dom['x_min'])}, "
                        f"{show(dom['x_max'])}]", xs)
    for name in columns:
        if name in table and len(table[name]) != len(xs):
            raise CaseError(f"{prefix}.{name}", f"has {len(table[name])} values, "
                            f"{prefix}.x has {len(xs)}", table[name])


def validate_initial_1d(table: dict, dom: dict, ctx: dict) -> dict:
    init = take_table("initial", table, S.INITIAL_1D, ctx, children=("region", "table"))
    check_field_values("initial", init, ctx)
    if not any(name in init for name in ("h_f", "eta", "water_table")):
        init["h_f"] = 0.0
    if "table" in table:
        tab = take_table("initial.table", as_table("initial.table", table["table"]),
                           S.FIELD_TABLE, ctx)
        check_table("initial.table", tab, S.FIELDS, dom)
        check_field_values("initial.table", tab, ctx)
        init["table"] = tab
    regions = array_of_tables("initial.region", table.get("region", []))
    init["region"] = [validate_region(i, r, dom, ctx) for i, r in enumerate(regions)]
    if not init["region"]:
        del init["region"]
    return init


def validate_region(i: int, region, dom: dict, ctx: dict) -> dict:
    prefix = f"initial.region[{i}]"
    reg = take_table(prefix, as_table(prefix, region), S.REGION, ctx)
    check_bounds(prefix, reg, ("x",), dom)
    if not any(name in reg for name in S.FIELDS):
        raise CaseError(prefix, "sets no field; give at least one of " + ", ".join(S.FIELDS))
    check_field_values(prefix, reg, ctx)
    return reg
