"""The case-file schema as data, and the generic checks that walk it.

Each table of a case file is a ``dict`` of :class:`Key` (kind, default, range, choices,
``only``: the condition under which the key may appear). :func:`take_table` validates one
table against it and returns the resolved values; every failure is a one-line
:class:`~dilaflow.errors.CaseError` naming the dotted key, the value and what is allowed.
Cross-key rules (rho_f < rho_s, regions inside the domain, ...) live in ``dilaflow.case.load``.
"""
from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from typing import Callable

from dilaflow.errors import CaseError, show
from dilaflow.model.params import CASE_CLOSURES, DEFAULTS as D, DRAG_CONSTANT, \
    DRAG_KOZENY_CARMAN, DRAG_LAWS, LIMITS, PEQ_CRITICAL_STATE, PEQ_LAWS, PEQ_POWER, \
    PRESSURE_MODELS, VELOCITY_FULL, VELOCITY_MODELS

REQUIRED = object()   # no default: the key must be given (when its ``only`` condition holds)
OPTIONAL = object()   # no default: absent stays absent (cross-key rules decide)

NUMBER, INTEGER, STRING, NUMBERS = "a number", "an integer", "a string", "a list of numbers"


@dataclass(frozen=True)
class Check:
    """A range condition and its wording (``must be > 0``)."""
    ok: Callable[[object], bool]
    text: str


def gt(a):
    return Check(lambda v: v > a, f"must be > {a}")


def ge(a):
    return Check(lambda v: v >= a, f"must be >= {a}")


def open_interval(a, b):
    return Check(lambda v: a < v < b, f"must be in ({a}, {b})")


def half_open(a, b):
    return Check(lambda v: a <= v < b, f"must be in [{a}, {b})")


NAME_PATTERN = re.compile(r"[A-Za-z0-9_.-]+")
NAME = Check(lambda v: NAME_PATTERN.fullmatch(v) is not None,
             "must match [A-Za-z0-9_.-]+ (letters, digits, '_', '.', '-')")


@dataclass(frozen=True)
class Key:
    kind: str
    default: object = REQUIRED
    check: Check | None = None
    choices: tuple = ()
    only: tuple = ()      # (dotted key, allowed values): the key exists only under that setting


def choice(*names, default=REQUIRED, only=()):
    return Key(STRING, default, None, tuple(names), only)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_kind(key: str, value, kind: str):
    """Type check; returns the value normalised (numbers as float)."""
    if kind == STRING and isinstance(value, str):
        return value
    if kind == INTEGER and isinstance(value, int) and not isinstance(value, bool):
        return value
    if kind == NUMBER and _is_number(value):
        return check_finite(key, value)
    if kind == NUMBERS and isinstance(value, list) and value and all(map(_is_number, value)):
        return [check_finite(key, v, value) for v in value]
    raise CaseError(key, f"must be {kind}", value)


def check_finite(key: str, v, shown=None) -> float:
    if not math.isfinite(v):
        raise CaseError(key, "must be a finite number", v if shown is None else shown)
    return float(v)


def choices_text(choices) -> str:
    return "must be one of " + ", ".join(show(c) for c in choices)


def check_value(key: str, value, spec: Key) -> None:
    if spec.choices and value not in spec.choices:
        raise CaseError(key, choices_text(spec.choices), value)
    values = value if isinstance(value, list) else [value]
    if spec.check is not None and not all(spec.check.ok(v) for v in values):
        raise CaseError(key, spec.check.text + (" (every entry)" if spec.kind == NUMBERS else ""),
                        value)


def only_text(only) -> str:
    path, allowed = only
    return f"only used with {path} = " + " or ".join(show(a) for a in allowed)


def unknown_key_error(prefix: str, name: str, known) -> CaseError:
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    hint = f"; did you mean {show(close[0])}?" if close else \
        "; allowed here: " + ", ".join(sorted(known))
    return CaseError(dotted(prefix, name), "unknown key" + hint)


def dotted(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def check_no_unknown(prefix: str, table: dict, known) -> None:
    for name in table:
        if name not in known:
            raise unknown_key_error(prefix, name, known)


def as_table(key: str, value) -> dict:
    if not isinstance(value, dict):
        raise CaseError(key, "must be a table ([" + key + "])", value)
    return value


def take_key(key: str, table: dict, name: str, spec: Key, context: dict):
    """Resolve one key: presence rules, type, choices, range. Returns the value or OPTIONAL."""
    applies = not spec.only or context.get(spec.only[0]) in spec.only[1]
    if name not in table:
        if spec.default is REQUIRED and applies:
            raise CaseError(key, f"required key missing ({spec.kind})")
        return spec.default if applies and spec.default is not REQUIRED else OPTIONAL
    value = check_kind(key, table[name], spec.kind)
    if not applies:
        raise CaseError(key, only_text(spec.only), table[name])
    check_value(key, value, spec)
    return value


def take_table(prefix: str, table: dict, spec: dict, context: dict, children=()) -> dict:
    """Validate ``table`` (the TOML table at ``prefix``) against ``spec``.

    ``context`` maps dotted keys resolved so far to values (read by ``Key.only``, and
    extended here). ``children`` names sub-tables allowed inside this table.
    """
    check_no_unknown(prefix, table, list(spec) + list(children))
    out = {}
    for name, key_spec in spec.items():
        key = dotted(prefix, name)
        value = take_key(key, table, name, key_spec, context)
        if value is not OPTIONAL:
            out[name] = value
            context[key] = value
    return out


def names_of(family: dict, *codes) -> tuple:
    """The names of a variant family (model/params.py) whose code is one of ``codes``."""
    return tuple(name for name, code in family.items() if code in codes)


# ---------------------------------------------------------------- the tables of a case file
# variant choices and physical defaults come from the one table in dilaflow.model.params
BCS = ("wall", "outflow", "periodic")
FIELDS = ("phi", "h_m", "h_f", "eta", "water_table", "v", "u", "u_f")
# h_f < 0: an unsaturated grain column (docs/model.md §11); its lower bound -(1 - phi) h_m
# is checked on the built fields (case/fields1d.py FluidSurface)
GRIDDED = ("case.dimension", (1, 2))
FULL_VELOCITIES = ("physics.velocity_model", names_of(VELOCITY_MODELS, VELOCITY_FULL))

CASE = {
    "name": Key(STRING, REQUIRED, NAME),
    "dimension": Key(INTEGER, REQUIRED, None, (0, 1, 2)),
    "description": Key(STRING, OPTIONAL),
}

PHYSICS = {
    "limit": choice(*LIMITS, default=D["limit"]),
    "rho_s": Key(NUMBER, REQUIRED, gt(0)),
    "rho_f": Key(NUMBER, OPTIONAL, ge(0)),     # required, < rho_s, 0 under "dry": case/load.py
    "g": Key(NUMBER, D["g"], gt(0)),
    "theta_deg": Key(NUMBER, REQUIRED, open_interval(-90, 90)),
    "delta_deg": Key(NUMBER, REQUIRED, half_open(0, 90)),
    "closure": choice(*CASE_CLOSURES),
    "pressure_model": choice(*PRESSURE_MODELS, default=D["pressure_model"]),
    "velocity_model": choice(*VELOCITY_MODELS, default=D["velocity_model"]),
    "K": Key(NUMBER, D["K"], ge(0)),
    "K_p": Key(NUMBER, D["K_p"], ge(0)),
    "K_2": Key(NUMBER, D["K_2"], ge(0)),
    "phi_stat": Key(NUMBER, D["phi_stat"], open_interval(0, 1)),
    "eta_f": Key(NUMBER, OPTIONAL, gt(0)),     # required unless rho_f = 0: see case/load.py
    "delta_c": Key(NUMBER, D["delta_c"], gt(0)),
    "bottom_viscous": Key(NUMBER, D["k_visc"], ge(0)),
}

CRITICAL_STATE = ("physics.p_eq.law", names_of(PEQ_LAWS, PEQ_CRITICAL_STATE))
POWER_LAW = ("physics.p_eq.law", names_of(PEQ_LAWS, PEQ_POWER))
P_EQ = {
    "law": choice(*PEQ_LAWS, default=D["peq_law"]),
    "p_ref": Key(NUMBER, D["p_ref"], gt(0)),
    "phi_ref": Key(NUMBER, D["phi_ref"], open_interval(0, 1)),
    "lambda": Key(NUMBER, D["lam"], gt(0), only=CRITICAL_STATE),
    "exponent": Key(NUMBER, D["exponent"], gt(0), only=POWER_LAW),
}

KOZENY_CARMAN = ("physics.drag.law", names_of(DRAG_LAWS, DRAG_KOZENY_CARMAN))
CONSTANT_DRAG = ("physics.drag.law", names_of(DRAG_LAWS, DRAG_CONSTANT))
DRAG = {
    "law": choice(*DRAG_LAWS, default=D["drag_law"]),
    "d": Key(NUMBER, D["d"], gt(0), only=KOZENY_CARMAN),
    "kc": Key(NUMBER, D["kc"], gt(0), only=KOZENY_CARMAN),
    "beta": Key(NUMBER, REQUIRED, gt(0), only=CONSTANT_DRAG),
}

NUMERICS = {
    "t_end": Key(NUMBER, REQUIRED, gt(0)),
    "n_output": Key(INTEGER, OPTIONAL, ge(2)),         # default 101 unless output_times
    "output_times": Key(NUMBERS, OPTIONAL, ge(0)),
    "cfl": Key(NUMBER, 0.45, open_interval(0, 1), only=GRIDDED),
    "order": Key(INTEGER, 2, None, (1, 2), only=GRIDDED),
    # coupled passes of the source step per time step at the most (docs/convergence.md);
    # default by variant: case/load.py (DEFAULT_SOURCE_PASSES)
    "source_passes": Key(INTEGER, 1, ge(1), only=GRIDDED),
    "h_dry": Key(NUMBER, D["h_dry"], gt(0)),
    "rtol": Key(NUMBER, 1e-8, open_interval(0, 1), only=("case.dimension", (0,))),
    "atol": Key(NUMBER, 1e-12, gt(0), only=("case.dimension", (0,))),
}

# phi's range depends on physics.limit and is checked in case/load.py
INITIAL_0D = {
    "phi": Key(NUMBER, REQUIRED),
    "h_m": Key(NUMBER, REQUIRED, gt(0)),
    "h_f": Key(NUMBER, OPTIONAL),             # < 0: unsaturated column (docs/model.md §11)
    "water_table": Key(NUMBER, OPTIONAL, ge(0)),   # or the fluid surface above the bed
    "v": Key(NUMBER, 0.0),
    "u": Key(NUMBER, 0.0),
    "u_f": Key(NUMBER, 0.0, only=FULL_VELOCITIES),
    "surface": choice("horizontal", "parallel", default="horizontal"),
}

INITIAL_1D = {
    "phi": Key(NUMBER, REQUIRED),
    "h_m": Key(NUMBER, 0.0, ge(0)),
    "h_f": Key(NUMBER, OPTIONAL),             # h_f, eta or water_table (default h_f = 0)
    "eta": Key(NUMBER, OPTIONAL),
    "water_table": Key(NUMBER, OPTIONAL),     # the level continued inside the grains
    "v": Key(NUMBER, 0.0),
    "u": Key(NUMBER, 0.0),
    "u_f": Key(NUMBER, 0.0, only=FULL_VELOCITIES),
}

REGION = {
    "x_min": Key(NUMBER, REQUIRED),
    "x_max": Key(NUMBER, REQUIRED),
    "phi": Key(NUMBER, OPTIONAL),
    "h_m": Key(NUMBER, OPTIONAL, ge(0)),
    "h_f": Key(NUMBER, OPTIONAL),
    "eta": Key(NUMBER, OPTIONAL),
    "water_table": Key(NUMBER, OPTIONAL),
    "v": Key(NUMBER, OPTIONAL),
    "u": Key(NUMBER, OPTIONAL),
    "u_f": Key(NUMBER, OPTIONAL, only=FULL_VELOCITIES),
}

FIELD_TABLE = {
    "x": Key(NUMBERS, REQUIRED),
    "phi": Key(NUMBERS, OPTIONAL),
    "h_m": Key(NUMBERS, OPTIONAL, ge(0)),
    "h_f": Key(NUMBERS, OPTIONAL),
    "eta": Key(NUMBERS, OPTIONAL),
    "water_table": Key(NUMBERS, OPTIONAL),
    "v": Key(NUMBERS, OPTIONAL),
    "u": Key(NUMBERS, OPTIONAL),
    "u_f": Key(NUMBERS, OPTIONAL, only=FULL_VELOCITIES),
}

DOMAIN = {
    "x_min": Key(NUMBER, REQUIRED),
    "x_max": Key(NUMBER, REQUIRED),
    "nx": Key(INTEGER, REQUIRED, ge(4)),
    "bc_left": choice(*BCS, default="wall"),
    "bc_right": choice(*BCS, default="wall"),
}

BED = {
    "kind": choice("flat", "table", "gaussian", default="flat"),
    "x": Key(NUMBERS, REQUIRED, only=("bed.kind", ("table",))),
    "b": Key(NUMBERS, REQUIRED, only=("bed.kind", ("table",))),
    "amplitude": Key(NUMBER, REQUIRED, only=("bed.kind", ("gaussian",))),
    "center": Key(NUMBER, REQUIRED, only=("bed.kind", ("gaussian",))),
    "width": Key(NUMBER, REQUIRED, gt(0), only=("bed.kind", ("gaussian",))),
}

OUTPUT = {
    "path": Key(STRING, OPTIONAL),
    "checkpoint_interval": Key(NUMBER, 0.0, ge(0), only=("case.dimension", (1, 2))),
}

# ------------------------------------------------------------------------------ 2D
VECTOR_FIELDS_2D = ("v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")
FIELDS_2D = ("phi", "h_m", "h_f", "eta", "water_table") + VECTOR_FIELDS_2D
SHAPES = ("rectangle", "disc", "ellipse", "polygon")


def field_keys_2d(default_h_m=OPTIONAL, velocity_default=OPTIONAL) -> dict:
    """phi, h_m, h_f, eta, water_table and the six velocity components (u_f_* only with
    full velocities)."""
    keys = {"phi": Key(NUMBER, OPTIONAL), "h_m": Key(NUMBER, default_h_m, ge(0)),
            "h_f": Key(NUMBER, OPTIONAL), "eta": Key(NUMBER, OPTIONAL),
            "water_table": Key(NUMBER, OPTIONAL)}
    for name in VECTOR_FIELDS_2D:
        only = FULL_VELOCITIES if name.startswith("u_f") else ()
        keys[name] = Key(NUMBER, velocity_default, None, (), only)
    return keys


DOMAIN_2D = {
    "x_min": Key(NUMBER, REQUIRED), "x_max": Key(NUMBER, REQUIRED),
    "nx": Key(INTEGER, REQUIRED, ge(4)),
    "y_min": Key(NUMBER, REQUIRED), "y_max": Key(NUMBER, REQUIRED),
    "ny": Key(INTEGER, REQUIRED, ge(4)),
    "bc_left": choice(*BCS, default="wall"), "bc_right": choice(*BCS, default="wall"),
    "bc_bottom": choice(*BCS, default="wall"), "bc_top": choice(*BCS, default="wall"),
}

GAUSSIAN_2D = ("bed.kind", ("gaussian",))
RASTER_BED = ("bed.kind", ("raster",))
BED_2D = {
    "kind": choice("flat", "gaussian", "raster", default="flat"),
    "amplitude": Key(NUMBER, REQUIRED, only=GAUSSIAN_2D),
    "center_x": Key(NUMBER, REQUIRED, only=GAUSSIAN_2D),
    "center_y": Key(NUMBER, REQUIRED, only=GAUSSIAN_2D),
    "width": Key(NUMBER, REQUIRED, gt(0), only=GAUSSIAN_2D),
    "file": Key(STRING, REQUIRED, only=RASTER_BED),
    "band": Key(INTEGER, 1, ge(1), only=RASTER_BED),
    "offset": Key(NUMBER, 0.0, only=RASTER_BED),
    "scale": Key(NUMBER, 1.0, only=RASTER_BED),
}

INITIAL_2D = {**field_keys_2d(default_h_m=0.0, velocity_default=0.0),
              "phi": Key(NUMBER, REQUIRED)}

REGION_KEY = "initial.region.shape"
RECTANGLE, ROUND = ("rectangle",), ("disc", "ellipse")
REGION_2D = {
    "shape": choice(*SHAPES),
    "x_min": Key(NUMBER, REQUIRED, only=(REGION_KEY, RECTANGLE)),
    "x_max": Key(NUMBER, REQUIRED, only=(REGION_KEY, RECTANGLE)),
    "y_min": Key(NUMBER, REQUIRED, only=(REGION_KEY, RECTANGLE)),
    "y_max": Key(NUMBER, REQUIRED, only=(REGION_KEY, RECTANGLE)),
    "center_x": Key(NUMBER, REQUIRED, only=(REGION_KEY, ROUND)),
    "center_y": Key(NUMBER, REQUIRED, only=(REGION_KEY, ROUND)),
    "radius": Key(NUMBER, REQUIRED, gt(0), only=(REGION_KEY, ("disc",))),
    "radius_x": Key(NUMBER, REQUIRED, gt(0), only=(REGION_KEY, ("ellipse",))),
    "radius_y": Key(NUMBER, REQUIRED, gt(0), only=(REGION_KEY, ("ellipse",))),
    "angle_deg": Key(NUMBER, 0.0, only=(REGION_KEY, ("ellipse",))),
    "x": Key(NUMBERS, REQUIRED, only=(REGION_KEY, ("polygon",))),
    "y": Key(NUMBERS, REQUIRED, only=(REGION_KEY, ("polygon",))),
    **field_keys_2d(),
}

RASTER_FIELD = {
    "field": choice(*FIELDS_2D),
    "file": Key(STRING, REQUIRED),
    "band": Key(INTEGER, 1, ge(1)),
    "method": choice("bilinear", "nearest", default="bilinear"),
    "offset": Key(NUMBER, 0.0),
    "scale": Key(NUMBER, 1.0),
    "fill": Key(NUMBER, OPTIONAL),      # value for nodata pixels (absent: nodata is an error)
}

# top-level tables per dimension, in validation order
SECTIONS_0D = ("case", "physics", "numerics", "initial", "output")
SECTIONS_1D = ("case", "physics", "numerics", "domain", "bed", "initial", "output")
# ------------------------------------------------- ranges that keep the arithmetic finite
# Upper (and a few lower) bounds on top of the tables above, checked on the resolved case
# by :func:`check_limits`: beyond them a run overflows, stalls (a stiff system that takes
# steps of 1e-300 s) or produces nonsense (speeds of 1e7 m/s). Each is wide enough for any
# physical flow on Earth or another planet. Dotted key -> (lowest, highest, unit, why).
LIMITS = {
    "physics.g": (1e-3, 1e3, "m s-2", "gravity of a planet"),
    "physics.rho_s": (1.0, 1e5, "kg m-3", "density of a solid"),
    "physics.rho_f": (0.0, 1e5, "kg m-3", "density of a fluid"),
    "physics.eta_f": (1e-7, 1e3, "Pa s", "viscosity of a fluid, gases to lava"),
    "physics.K": (0.0, 1e3, "", "dilatancy constant"),
    "physics.K_p": (0.0, 1e3, "", "dilatancy constant"),
    "physics.K_2": (0.0, 1e3, "", "dilatancy constant"),
    "physics.delta_c": (1e-12, 1.0, "m", "length scale"),
    "physics.bottom_viscous": (0.0, 1e6, "", "friction coefficient"),
    "physics.p_eq.p_ref": (1e-6, 1e9, "Pa", "reference pressure"),
    "physics.p_eq.lambda": (1e-6, 1e3, "", "compressibility"),
    "physics.p_eq.exponent": (1e-6, 1e3, "", "exponent"),
    "physics.drag.d": (1e-9, 1.0, "m", "grain diameter"),
    "physics.drag.kc": (1e-6, 1e6, "", "Kozeny-Carman constant"),
    "physics.drag.beta": (1e-6, 1e15, "Pa s m-2", "drag coefficient"),
    "numerics.t_end": (0.0, 1e8, "s", "duration"),
    "numerics.n_output": (2, 10**9, "", "number of output times"),
    "numerics.h_dry": (1e-14, 1e-2, "m", "dry threshold"),
    "numerics.source_passes": (1, 1000, "", "coupled passes of the source step per step"),
    "domain.nx": (4, 100_000_000, "", "number of cells"),
    "domain.ny": (4, 100_000_000, "", "number of cells"),
    "domain.x_min": (-1e8, 1e8, "m", "coordinate"),
    "domain.x_max": (-1e8, 1e8, "m", "coordinate"),
    "domain.y_min": (-1e8, 1e8, "m", "coordinate"),
    "domain.y_max": (-1e8, 1e8, "m", "coordinate"),
    "bed.amplitude": (-1e5, 1e5, "m", "bed elevation"),
    "bed.width": (0.0, 1e8, "m", "length"),
    "bed.offset": (-1e5, 1e5, "m", "bed elevation"),
    "bed.scale": (-1e5, 1e5, "", "scale factor"),
}
FIELD_LIMITS = {        # initial values, wherever they are given (tables, regions, rasters)
    "h_m": (0.0, 1e4, "m", "thickness"),
    "h_f": (-1e4, 1e4, "m", "thickness; < 0: fluid missing from the pores"),
    "eta": (-1e5, 1e5, "m", "surface elevation"), "v": (-1e3, 1e3, "m s-1", "speed"),
    "u": (-1e3, 1e3, "m s-1", "speed"), "u_f": (-1e3, 1e3, "m s-1", "speed"),
    "offset": (-1e5, 1e5, "", "offset"), "scale": (-1e5, 1e5, "", "scale factor"),
    "fill": (-1e5, 1e5, "", "fill value"),
    "water_table": (-1e5, 1e5, "m", "surface elevation"),
}
for _c in ("x", "y"):
    for _base in ("v", "u", "u_f"):
        FIELD_LIMITS[f"{_base}_{_c}"] = FIELD_LIMITS[_base]
LOWEST_H_M_0D = 1e-6      # a 0D layer thinner than 1 micrometre (smaller than a grain)


def limit_text(lo, hi, unit: str, why: str) -> str:
    u = f" {unit}" if unit else ""
    return f"must lie in [{lo:g}, {hi:g}]{u} ({why})"


def check_range(key: str, value, bounds) -> None:
    lo, hi, unit, why = bounds
    values = value if isinstance(value, list) else [value]
    if any(not (lo <= v <= hi) for v in values if isinstance(v, (int, float))):
        raise CaseError(key, limit_text(lo, hi, unit, why), value)


def _walk(prefix: str, table: dict):
    for name, value in table.items():
        key = dotted(prefix, name)
        if isinstance(value, dict):
            yield from _walk(key, value)
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            for i, item in enumerate(value):
                yield from _walk(f"{key}[{i}]", item)
        else:
            yield key, name, value


def check_limits(resolved: dict) -> None:
    """Every value of the resolved case within :data:`LIMITS` and :data:`FIELD_LIMITS`."""
    for key, name, value in _walk("", resolved):
        if key in LIMITS:
            check_range(key, value, LIMITS[key])
        elif key.startswith("initial") and name in FIELD_LIMITS:
            check_range(key, value, FIELD_LIMITS[name])
    init = resolved.get("initial", {})
    if resolved["case"]["dimension"] == 0 and init.get("h_m", 1.0) < LOWEST_H_M_0D:
        raise CaseError("initial.h_m", f"must be >= {LOWEST_H_M_0D:g} m (a layer thinner "
                        "than a grain)", init["h_m"])
