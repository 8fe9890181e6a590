"""Case files: read TOML, apply ``--set`` overrides, validate everything, build a :class:`Case`.

``load_case(path)`` is the only way in. Validation runs before any numerical work and stops
at the first problem with a one-line :class:`~dilaflow.errors.CaseError` that names the key,
the value and what is allowed. ``Case.resolved`` is the fully resolved case (defaults
filled) as a plain nested dict; :func:`dump_toml` writes it back as TOML that loads again.
The schema itself is data in :mod:`dilaflow.case.schema`; docs/case-format.md documents it.
"""
from __future__ import annotations

import os
import tomllib
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path, PurePosixPath, PureWindowsPath

import numpy as np

from dilaflow.case import schema as S
from dilaflow.case.domain2d import default_theta, validate_grid_2d
from dilaflow.case.fields2d import build_grid_2d
from dilaflow.case.fields1d import bed_profile, cell_centres, check_field_values, check_phi, \
    initial_fields
from dilaflow.errors import CaseError, CaseWarning, DilaflowError, show
from dilaflow.model.params import LIMITS, VELOCITY_MODELS, VELOCITY_SIMPLIFIED, Params, \
    make_params

DEFAULT_CFL = {1: 0.45, 2: 0.25}      # 2D: cfl <= 0.25 keeps the 1D positivity bound
# numerics.source_passes by default: up to this many coupled passes of the source step
# where the grains dilate (the dt-converged runout at the default cfl, docs/convergence.md),
# one pass where nothing dilates (the passes would only repeat it)
DEFAULT_SOURCE_PASSES = 12


@dataclass(frozen=True)
class Numerics:
    t_end: float
    times: np.ndarray          # output times (s), increasing, within [0, t_end]
    cfl: float = 0.45
    order: int = 2
    source_passes: int = 1     # coupled passes of the source step (solvers: shear_passes)
    rtol: float = 1e-8
    atol: float = 1e-12
    checkpoint_interval: float = 0.0


@dataclass(frozen=True)
class Case:
    name: str
    dimension: int
    params: Params
    numerics: Numerics
    resolved: dict             # the resolved case, plain nested dict (TOML-ready)
    source: str = "<case>"
    init: dict | None = None   # dimension 0: phi, h_m, h_f, v, u, u_f
    surface: str = "horizontal"
    x: np.ndarray | None = None        # dimensions 1, 2: cell centres in x
    b: np.ndarray | None = None        # bed at cell centres: (nx,) in 1D, (ny, nx) in 2D
    fields: dict | None = None         # 1D: phi, h_m, h_f, v, u, u_f (nx,); 2D: the nine
                                       # solver2d fields phi, h_m, h_f, v_x, ..., u_f_y (ny, nx)
    bc: tuple = ("wall", "wall")       # 1D: (left, right); 2D: (left, right, bottom, top)
    y: np.ndarray | None = None        # dimension 2: cell centres in y
    crs_wkt: str | None = None         # dimension 2: CRS of a raster bed (WKT)
    output_path: str | None = None
    description: str = field(default="")
    overrides: tuple = ()              # the --set overrides applied (recorded in history)


# ------------------------------------------------------------------------- reading
def read_toml(path) -> dict:
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DilaflowError(f"{path}: no such case file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DilaflowError(f"{path}: cannot read case file ({exc})") from None
    text = text.removeprefix("\ufeff")       # a UTF-8 byte order mark (Windows editors)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DilaflowError(f"{path}: TOML syntax error: {exc}") from None


def parse_override(text: str) -> tuple[list[str], object]:
    """``section.key=value`` -> (path, value); the value is read as TOML, else as a string."""
    key, sep, raw = text.partition("=")
    path = key.strip().split(".")
    if not sep or not all(p.strip() for p in path):
        raise CaseError("--set", "expected section.key=value", text)
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return [p.strip() for p in path], value


# Tables whose keys exist only under a choice of a sibling key (law, kind): a --set of that
# choice drops the file's keys of the old choice (``--set physics.p_eq.law=power`` removes
# ``lambda``), unless they are themselves set.
SWITCHED = {"physics.p_eq": S.P_EQ, "physics.drag": S.DRAG, "bed": S.BED_2D | S.BED}


def apply_overrides(raw: dict, overrides) -> dict:
    """Set each ``section.key=value`` in ``raw`` (in place), creating tables as needed."""
    parsed = [parse_override(text) for text in overrides]
    given = {".".join(path) for path, _ in parsed}
    for path, value in parsed:
        table = raw
        for depth, name in enumerate(path[:-1]):
            table = table.setdefault(name, {})
            if not isinstance(table, dict):
                raise CaseError(".".join(path[:depth + 1]), "is not a table: cannot --set "
                                "inside it", None if isinstance(table, list) else table)
        table[path[-1]] = value
        drop_switched_keys(table, ".".join(path[:-1]), ".".join(path), value, given)
    return raw


def drop_switched_keys(table: dict, prefix: str, key: str, value, given) -> None:
    spec = SWITCHED.get(prefix, {})
    for name in list(table):
        only = getattr(spec.get(name), "only", ())
        if only and only[0] == key and value not in only[1] and f"{prefix}.{name}" not in given:
            del table[name]


def load_case(path, overrides=()) -> Case:
    """Read, override, validate and build a case. Raises DilaflowError (one line) on any problem."""
    source = str(path)
    try:
        raw = apply_overrides(read_toml(path), overrides)
        resolved = validate(raw, Path(path).resolve().parent)
        case = build_case(resolved, source)
        return replace(case, overrides=tuple(overrides))
    except CaseError as exc:
        raise exc.with_source(source) from None


# ---------------------------------------------------------------------- validation
def table_at(raw: dict, name: str, required: bool) -> dict:
    if name not in raw:
        if required:
            raise CaseError(name, f"required table [{name}] missing")
        return {}
    return S.as_table(name, raw[name])


def validate(raw: dict, base_dir=None) -> dict:
    """Check a raw case dict; return the resolved nested dict (defaults filled).

    ``base_dir``: the folder relative raster paths are read from (default: the current one).
    """
    ctx: dict = {}
    case = S.take_table("case", table_at(raw, "case", True), S.CASE, ctx)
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
    out["output"] = S.take_table("output", table_at(raw, "output", False), S.OUTPUT, ctx)
    if "path" in out["output"]:
        check_output_path(out["output"]["path"])
    S.check_limits(out)
    if case["dimension"] == 0 and out["initial"]["h_m"] <= out["numerics"]["h_dry"]:
        raise CaseError("initial.h_m", "must be > numerics.h_dry = "
                        f"{show(out['numerics']['h_dry'])} (else the layer is dry)",
                        out["initial"]["h_m"])
    check_cost(out)
    return {k: v for k, v in out.items() if v != {}}


# What a run holds in memory, per cell: the solver's state and work arrays (~970 B/cell
# measured in 2D, docs/performance.md), and the values saved per cell and output time
# (fields and diagnostics; kept twice while the dataset is assembled).
BYTES_PER_CELL = {0: 0, 1: 800, 2: 1000}
SAVED_PER_CELL = {0: 24, 1: 12, 2: 16}


def machine_memory() -> int:
    """Physical memory of this machine in bytes (0 where unknown: no check)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 0


def human_bytes(n: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} EiB"


def check_cost(out: dict) -> None:
    """Refuse a case whose grid or requested outputs cannot fit in this machine's memory."""
    dim = out["case"]["dimension"]
    dom = out.get("domain", {})
    cells = 1 if dim == 0 else dom["nx"] * (dom["ny"] if dim == 2 else 1)
    num = out["numerics"]
    n_times = len(num["output_times"]) if "output_times" in num else num["n_output"]
    grid = cells * BYTES_PER_CELL[dim]
    outputs = 2 * 8 * n_times * cells * SAVED_PER_CELL[dim]
    total = machine_memory()
    if not total:
        return
    have = f"this machine has {human_bytes(total)}"
    if grid > total:
        key = "domain.nx" if dim == 1 else "domain.nx * domain.ny"
        raise CaseError(key, f"needs ~{human_bytes(grid)} for the grid ({have}); lower "
                        f"{'domain.nx' if dim == 1 else 'domain.nx or domain.ny'}", cells)
    if grid + outputs > total:
        key = "numerics.output_times" if "output_times" in num else "numerics.n_output"
        raise CaseError(key, f"needs ~{human_bytes(outputs)} for the outputs ({have}); "
                        f"lower {key}", num.get("n_output", num.get("output_times")))


def check_output_path(text: str) -> None:
    """[output] path: relative, inside the working directory (``-o`` may go anywhere)."""
    inside = "relative path that stays inside the working directory (-o may name any path)"
    parts = PurePosixPath(text.replace("\\", "/")).parts
    if not text.strip() or "\0" in text:
        raise CaseError("output.path", f"must be a {inside}", text)
    if PurePosixPath(text).is_absolute() or PureWindowsPath(text).drive or text.startswith("~"):
        raise CaseError("output.path", f"must be a {inside}", text)
    depth = 0
    for part in parts:
        depth += -1 if part == ".." else 0 if part == "." else 1
        if depth < 0:
            raise CaseError("output.path", f"must be a {inside}", text)


def check_sections(raw: dict, dimension: int) -> None:
    sections = S.SECTIONS_0D if dimension == 0 else S.SECTIONS_1D
    for name in raw:
        if name not in sections and name in S.SECTIONS_0D + S.SECTIONS_1D:
            raise CaseError(name, f"table [{name}] is not used with case.dimension = "
                            f"{dimension}")
    S.check_no_unknown("", raw, sections)


def validate_physics(table: dict, ctx: dict) -> dict:
    phys = S.take_table("physics", table, S.PHYSICS, ctx, children=("p_eq", "drag"))
    phys["p_eq"] = S.take_table("physics.p_eq", sub_table(table, "physics", "p_eq"), S.P_EQ, ctx)
    phys["drag"] = S.take_table("physics.drag", sub_table(table, "physics", "drag"), S.DRAG, ctx)
    check_densities(phys)
    ctx["physics.rho_f"] = phys["rho_f"]
    return phys


def sub_table(table: dict, prefix: str, name: str) -> dict:
    return S.as_table(f"{prefix}.{name}", table[name]) if name in table else {}


def check_densities(phys: dict) -> None:
    dry = phys["limit"] == "dry"
    if "rho_f" not in phys:
        if not dry:
            raise CaseError("physics.rho_f", f"required key missing ({S.NUMBER})")
        phys["rho_f"] = 0.0
    if dry and phys["rho_f"] != 0:
        raise CaseError("physics.rho_f", 'must be 0 with physics.limit = "dry" (or left out)',
                        phys["rho_f"])
    if phys["rho_f"] >= phys["rho_s"]:
        raise CaseError("physics.rho_f", f"must be < physics.rho_s = {show(phys['rho_s'])}",
                        phys["rho_f"])
    if phys["rho_f"] > 0 and "eta_f" not in phys:
        raise CaseError("physics.eta_f", f"required key missing ({S.NUMBER} > 0, Pa s) "
                        "when physics.rho_f > 0")
    if phys["rho_f"] == 0 and "eta_f" in phys:
        raise CaseError("physics.eta_f", "only used when physics.rho_f > 0", phys["eta_f"])


def validate_numerics(table: dict, ctx: dict) -> dict:
    num = S.take_table("numerics", table, S.NUMERICS, ctx)
    if "cfl" in num and "cfl" not in table:
        num["cfl"] = DEFAULT_CFL[ctx["case.dimension"]]
    if "source_passes" in num and "source_passes" not in table:
        num["source_passes"] = DEFAULT_SOURCE_PASSES if dilates(ctx) else 1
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
    return limit != "shallow_water" and LIMITS[limit].get("closure") != "none"


def check_increasing(key: str, values) -> None:
    if any(b <= a for a, b in zip(values, values[1:])):
        raise CaseError(key, "must be strictly increasing", values)


def validate_initial_0d(table: dict, ctx: dict) -> dict:
    init = S.take_table("initial", table, S.INITIAL_0D, ctx)
    if ctx["physics.limit"] in ("shallow_water", "two_layer"):
        raise CaseError("physics.limit", "must be \"none\", \"fernandez_nieto\" or \"dry\" "
                        "with case.dimension = 0 (a uniform layer of pure fluid or pure "
                        "grains has no dilatancy: use dimension 1)", ctx["physics.limit"])
    check_phi("initial.phi", init["phi"], ctx["physics.limit"])
    if "h_f" in init and "water_table" in init:
        raise CaseError("initial.water_table", "give either initial.h_f or "
                        "initial.water_table, not both", init["water_table"])
    if "water_table" in init:        # height of the fluid surface above the bed
        wt, h_m = init.pop("water_table"), init["h_m"]
        init["h_f"] = wt - h_m if wt >= h_m else -(1.0 - init["phi"]) * (h_m - wt)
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
    dom = out["domain"] = S.take_table("domain", table_at(raw, "domain", True), S.DOMAIN, ctx)
    if dom["x_max"] <= dom["x_min"]:
        raise CaseError("domain.x_max", f"must be > domain.x_min = {show(dom['x_min'])}",
                        dom["x_max"])
    sides = (dom["bc_left"], dom["bc_right"])
    if "periodic" in sides and sides != ("periodic", "periodic"):
        other = "bc_right" if dom["bc_left"] == "periodic" else "bc_left"
        raise CaseError(f"domain.{other}", '"periodic" must be set on both sides',
                        dom[other])
    bed = out["bed"] = S.take_table("bed", table_at(raw, "bed", False), S.BED, ctx)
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
    init = S.take_table("initial", table, S.INITIAL_1D, ctx, children=("region", "table"))
    check_field_values("initial", init, ctx)
    if not any(name in init for name in ("h_f", "eta", "water_table")):
        init["h_f"] = 0.0
    if "table" in table:
        tab = S.take_table("initial.table", S.as_table("initial.table", table["table"]),
                           S.FIELD_TABLE, ctx)
        check_table("initial.table", tab, S.FIELDS, dom)
        check_field_values("initial.table", tab, ctx)
        init["table"] = tab
    regions = table.get("region", [])
    if not isinstance(regions, list):
        raise CaseError("initial.region", "must be an array of tables ([[initial.region]])",
                        regions)
    init["region"] = [validate_region(i, r, dom, ctx) for i, r in enumerate(regions)]
    if not init["region"]:
        del init["region"]
    return init


def validate_region(i: int, region, dom: dict, ctx: dict) -> dict:
    prefix = f"initial.region[{i}]"
    reg = S.take_table(prefix, S.as_table(prefix, region), S.REGION, ctx)
    if reg["x_max"] <= reg["x_min"]:
        raise CaseError(f"{prefix}.x_max", f"must be > {prefix}.x_min = {show(reg['x_min'])}",
                        reg["x_max"])
    for end in ("x_min", "x_max"):
        if not dom["x_min"] <= reg[end] <= dom["x_max"]:
            raise CaseError(f"{prefix}.{end}", f"must lie in the domain [{show(dom['x_min'])}, "
                            f"{show(dom['x_max'])}]", reg[end])
    if not any(name in reg for name in S.FIELDS):
        raise CaseError(prefix, "sets no field; give at least one of " + ", ".join(S.FIELDS))
    check_field_values(prefix, reg, ctx)
    return reg


# -------------------------------------------------------------------------- building
def params_of(phys: dict, numerics: dict) -> Params:
    """Map the resolved [physics] table onto the flat Params record; the limit sets what
    its entry of ``model.params.LIMITS`` names (closure, K, rigid drag)."""
    p_eq, drag = phys["p_eq"], phys["drag"]
    values = dict(
        rho_s=phys["rho_s"], rho_f=phys["rho_f"], g=phys["g"], theta_deg=phys["theta_deg"],
        delta_deg=phys["delta_deg"], K=phys["K"], K_p=phys["K_p"], K_2=phys["K_2"],
        phi_stat=phys["phi_stat"], eta_f=phys.get("eta_f", 0.0), delta_c=phys["delta_c"],
        closure=phys["closure"], pressure_model=phys["pressure_model"],
        simplified=VELOCITY_MODELS[phys["velocity_model"]], peq_law=p_eq["law"],
        p_ref=p_eq["p_ref"], phi_ref=p_eq["phi_ref"],
        lam=p_eq.get("lambda", p_eq.get("exponent")), drag_law=drag["law"],
        d=drag.get("d", S.DRAG["d"].default), kc=drag.get("kc", S.DRAG["kc"].default),
        beta_const=drag.get("beta", 0.0), k_visc=phys["bottom_viscous"],
        h_dry=numerics["h_dry"])
    return make_params(**{**values, **LIMITS[phys["limit"]]})


def numerics_of(num: dict, output: dict) -> Numerics:
    if "output_times" in num:
        times = np.asarray(num["output_times"], dtype=float)
    else:
        times = np.linspace(0.0, num["t_end"], num["n_output"])
    return Numerics(t_end=num["t_end"], times=times, cfl=num.get("cfl", 0.45),
                    order=num.get("order", 2), source_passes=num.get("source_passes", 1),
                    rtol=num.get("rtol", 1e-8),
                    atol=num.get("atol", 1e-12),
                    checkpoint_interval=output.get("checkpoint_interval", 0.0))


def build_case(resolved: dict, source: str = "<case>") -> Case:
    """A Case from a resolved dict (as returned by :func:`validate`)."""
    case, phys, output = resolved["case"], resolved["physics"], resolved.get("output", {})
    common = dict(name=case["name"], dimension=case["dimension"],
                  params=params_of(phys, resolved["numerics"]),
                  numerics=numerics_of(resolved["numerics"], output), resolved=resolved,
                  source=source, output_path=output.get("path"),
                  description=case.get("description", ""))
    simplified = VELOCITY_MODELS[phys["velocity_model"]] == VELOCITY_SIMPLIFIED
    if case["dimension"] == 0:
        init = {k: float(v) for k, v in resolved["initial"].items() if k != "surface"}
        if simplified:
            init["u_f"] = init["u"]
        return Case(init=init, surface=resolved["initial"]["surface"], **common)
    if case["dimension"] == 2:
        g = build_grid_2d(resolved, simplified)
        check_built(resolved, g.b, g.fields)

        return Case(x=g.x, y=g.y, b=g.b, fields=g.fields, bc=g.bc, crs_wkt=g.crs_wkt,
                    **common)
    dom = resolved["domain"]
    x = cell_centres(dom)
    b = bed_profile(resolved["bed"], x)
    fields = initial_fields(resolved["initial"], x, b, simplified)
    check_built(resolved, b, fields)
    return Case(x=x, b=b, fields=fields, bc=(dom["bc_left"], dom["bc_right"]), **common)


BED_LIMIT = 1e5      # m: |b| beyond this loses the thickness (1e-8 m) in round-off


def case_notes(case: Case) -> list[str]:
    """Things a valid case does that may not be meant (the command line prints them)."""
    notes = []
    if case.dimension == 2 and case.resolved["bed"]["kind"] == "raster" and not case.crs_wkt:
        notes.append(f"bed.file = {show(case.resolved['bed']['file'])}: the raster has no "
                     "CRS; x and y are read as metres of a local frame and the output is "
                     "not georeferenced")
    return notes


def check_built(resolved: dict, b, fields: dict) -> None:
    """The built grid: a bed within +-BED_LIMIT, and some material to move."""
    bed = resolved.get("bed", {})
    worst = float(np.max(np.abs(b))) if np.all(np.isfinite(b)) else np.inf
    if worst > BED_LIMIT:
        key = "bed.offset" if bed.get("kind") == "raster" else "bed"
        raise CaseError(key, f"gives bed elevations up to {worst:.3g} m; the bed must lie "
                        f"within +-{BED_LIMIT:g} m (shift it with bed.offset)",
                        bed.get("offset", bed.get("kind")))
    h_dry = resolved["numerics"]["h_dry"]
    thickest = max(float(np.max(fields[name])) for name in ("h_m", "h_f") if name in fields)
    if thickest <= h_dry:
        warnings.warn(f"initial: every cell is dry (h_m and h_f <= numerics.h_dry = "
                      f"{h_dry:g} m): nothing will move; set a thickness, e.g. in an "
                      "[[initial.region]]", CaseWarning, stacklevel=3)


# ---------------------------------------------------------------------- TOML writing
def dump_toml(resolved: dict) -> str:
    """The resolved case as TOML (tables, arrays of tables, scalars, lists of numbers)."""
    lines: list[str] = []
    write_table(lines, "", resolved)
    return "\n".join(lines).strip() + "\n"


def write_table(lines: list, prefix: str, table: dict, header: str | None = None) -> None:
    scalars = {k: v for k, v in table.items() if not is_subtable(v)}
    if header or (prefix and scalars):
        lines += ["", header or f"[{prefix}]"]
    lines += [f"{toml_key(k)} = {show(v)}" for k, v in scalars.items()]
    for k, v in table.items():
        path = f"{prefix}.{toml_key(k)}" if prefix else toml_key(k)
        if isinstance(v, dict):
            write_table(lines, path, v)
        elif is_subtable(v):
            for item in v:
                write_table(lines, path, item, header=f"[[{path}]]")


def is_subtable(v) -> bool:
    return isinstance(v, dict) or (isinstance(v, list) and bool(v) and isinstance(v[0], dict))


def toml_key(k: str) -> str:
    return k if S.NAME_PATTERN.fullmatch(k) and "." not in k else show(k)
