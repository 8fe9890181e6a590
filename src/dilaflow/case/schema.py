"""The case-file schema as data: one ``dict`` of :class:`~dilaflow.case.keys.Key` per table
(docs/case-format.md); the variant choices and physical defaults are model/params.py's, the
cross-key rules case/validate.py's."""
from __future__ import annotations

from dilaflow.case.keys import INTEGER, NAME, NUMBER, NUMBERS, OPTIONAL, REQUIRED, STRING, \
    Key, choice, ge, gt, half_open, open_interval
from dilaflow.model.params import CASE_CLOSURES, DEFAULTS as D, DRAG_CONSTANT, \
    DRAG_KOZENY_CARMAN, DRAG_LAWS, LIMITS, PEQ_CRITICAL_STATE, PEQ_LAWS, PEQ_POWER, \
    PRESSURE_MODELS, VELOCITY_FULL, VELOCITY_MODELS, name_of, names_of
from dilaflow.numerics.ghosts import BC_CODES, BC_INFLOW, BC_OUTFLOW, BC_PERIODIC, BC_WALL
from dilaflow.numerics.transport.muscl import RECONSTRUCTIONS
from dilaflow.solvers.defaults import DEFAULT_ATOL_0D, DEFAULT_ORDER, DEFAULT_RECONSTRUCTION, \
    DEFAULT_RTOL_0D, SPLITTINGS_BOTH


# ---------------------------------------------------------------- the tables of a case file
BCS = tuple(name_of(BC_CODES, code) for code in (BC_WALL, BC_OUTFLOW, BC_PERIODIC, BC_INFLOW))
DEFAULT_BC = name_of(BC_CODES, BC_WALL)
FIELDS = ("phi", "h_m", "h_f", "eta", "water_table", "v", "u", "u_f")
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
    "rho_f": Key(NUMBER, OPTIONAL, ge(0)),     # required, < rho_s, 0 under "dry": case/validate.py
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
    "eta_f": Key(NUMBER, OPTIONAL, gt(0)),     # required unless rho_f = 0: case/validate.py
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
    "n_output": Key(INTEGER, OPTIONAL, ge(2)),         # default: case/validate.py
    "output_times": Key(NUMBERS, OPTIONAL, ge(0)),
    # the defaults of cfl, source_passes, splitting by dimension and variant: case/validate.py
    "cfl": Key(NUMBER, OPTIONAL, open_interval(0, 1), only=GRIDDED),
    "order": Key(INTEGER, DEFAULT_ORDER, None, (1, 2), only=GRIDDED),
    "reconstruction": choice(*RECONSTRUCTIONS, default=DEFAULT_RECONSTRUCTION, only=GRIDDED),
    "source_passes": Key(INTEGER, OPTIONAL, ge(1), only=GRIDDED),
    "splitting": choice(*SPLITTINGS_BOTH, default=OPTIONAL, only=GRIDDED),
    "h_dry": Key(NUMBER, D["h_dry"], gt(0)),
    "rtol": Key(NUMBER, DEFAULT_RTOL_0D, open_interval(0, 1), only=("case.dimension", (0,))),
    "atol": Key(NUMBER, DEFAULT_ATOL_0D, gt(0), only=("case.dimension", (0,))),
}

# phi's range depends on physics.limit and is checked in case/validate.py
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


def field_keys_1d(kind: str) -> dict:
    """The 1D fields, each optional: numbers ([[initial.region]]) or lists of numbers
    ([initial.table]); h_m >= 0, u_f only with full velocities."""
    return {name: Key(kind, OPTIONAL, ge(0) if name == "h_m" else None, (),
                      FULL_VELOCITIES if name == "u_f" else ()) for name in FIELDS}


REGION = {"x_min": Key(NUMBER, REQUIRED), "x_max": Key(NUMBER, REQUIRED),
          **field_keys_1d(NUMBER)}
FIELD_TABLE = {"x": Key(NUMBERS, REQUIRED), **field_keys_1d(NUMBERS)}


def domain_keys(axes: tuple, sides: tuple) -> dict:
    """[domain]: the bounds and cell count of each axis, then the type of each side."""
    keys = {}
    for axis in axes:
        keys.update({f"{axis}_min": Key(NUMBER), f"{axis}_max": Key(NUMBER),
                     f"n{axis}": Key(INTEGER, REQUIRED, ge(4))})
    return {**keys, **{f"bc_{side}": choice(*BCS, default=DEFAULT_BC) for side in sides}}


SIDES = {1: ("left", "right"), 2: ("left", "right", "bottom", "top")}
DOMAIN = domain_keys(("x",), SIDES[1])

BED = {
    "kind": choice("flat", "table", "gaussian", default="flat"),
    "x": Key(NUMBERS, REQUIRED, only=("bed.kind", ("table",))),
    "b": Key(NUMBERS, REQUIRED, only=("bed.kind", ("table",))),
    "amplitude": Key(NUMBER, REQUIRED, only=("bed.kind", ("gaussian",))),
    "center": Key(NUMBER, REQUIRED, only=("bed.kind", ("gaussian",))),
    "width": Key(NUMBER, REQUIRED, gt(0), only=("bed.kind", ("gaussian",))),
}

# [boundary.<side>] (case/boundary.py; docs/case-format.md "Boundary values")
BOUNDARY_SIDE = {
    "q_m": Key(NUMBER, OPTIONAL, ge(0)),
    "phi": Key(NUMBER, OPTIONAL),
    "q_f": Key(NUMBER, OPTIONAL, ge(0)),
    "h_m": Key(NUMBER, OPTIONAL, ge(0)),
    "h_f": Key(NUMBER, OPTIONAL, ge(0)),
}
HYDROGRAPH = {"t": Key(NUMBERS, REQUIRED),
              **{name: Key(NUMBERS, OPTIONAL, key.check)
                 for name, key in BOUNDARY_SIDE.items()}}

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


DOMAIN_2D = domain_keys(("x", "y"), SIDES[2])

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


def shape_keys(shapes: tuple, names: tuple, kind=NUMBER, check=None) -> dict:
    """Required keys of an [[initial.region]] that exist only for the ``shapes``."""
    return {name: Key(kind, REQUIRED, check, only=(REGION_KEY, shapes)) for name in names}


REGION_2D = {
    "shape": choice(*SHAPES),
    **shape_keys(("rectangle",), ("x_min", "x_max", "y_min", "y_max")),
    **shape_keys(("disc", "ellipse"), ("center_x", "center_y")),
    **shape_keys(("disc",), ("radius",), check=gt(0)),
    **shape_keys(("ellipse",), ("radius_x", "radius_y"), check=gt(0)),
    "angle_deg": Key(NUMBER, 0.0, only=(REGION_KEY, ("ellipse",))),
    **shape_keys(("polygon",), ("x", "y"), NUMBERS),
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
SECTIONS_1D = ("case", "physics", "numerics", "domain", "bed", "initial", "boundary",
               "output")
