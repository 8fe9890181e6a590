"""Ranges that keep the arithmetic finite, checked on the resolved case (:func:`check_ranges`;
the table and why: docs/case-format.md). Dotted key -> (lowest, highest, unit, why)."""
from __future__ import annotations

from dilaflow.case.keys import dotted
from dilaflow.case.schema import VECTOR_FIELDS_2D
from dilaflow.errors import CaseError

RANGES = {
    "physics.g": (1e-3, 1e3, "m s-2", "gravity of a planet"),
    "physics.rho_s": (1.0, 1e5, "kg m-3", "density of a solid"),
    "physics.rho_f": (0.0, 1e5, "kg m-3", "density of a fluid"),
    "physics.eta_f": (1e-7, 1e3, "Pa s", "viscosity of a fluid, gases to lava"),
    **{f"physics.{k}": (0.0, 1e3, "", "dilatancy constant") for k in ("K", "K_p", "K_2")},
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
    **{f"domain.{k}": (4, 100_000_000, "", "number of cells") for k in ("nx", "ny")},
    **{f"domain.{k}": (-1e8, 1e8, "m", "coordinate")
       for k in ("x_min", "x_max", "y_min", "y_max")},
    "bed.amplitude": (-1e5, 1e5, "m", "bed elevation"),
    "bed.width": (0.0, 1e8, "m", "length"),
    "bed.offset": (-1e5, 1e5, "m", "bed elevation"),
    "bed.scale": (-1e5, 1e5, "", "scale factor"),
}
FIELD_RANGES = {        # initial values, wherever they are given (tables, regions, rasters)
    "h_m": (0.0, 1e4, "m", "thickness"),
    "h_f": (-1e4, 1e4, "m", "thickness; < 0: fluid missing from the pores"),
    "eta": (-1e5, 1e5, "m", "surface elevation"),
    **{name: (-1e3, 1e3, "m s-1", "speed") for name in ("v", "u", "u_f") + VECTOR_FIELDS_2D},
    "offset": (-1e5, 1e5, "", "offset"), "scale": (-1e5, 1e5, "", "scale factor"),
    "fill": (-1e5, 1e5, "", "fill value"),
    "water_table": (-1e5, 1e5, "m", "surface elevation"),
}
LOWEST_H_M_0D = 1e-6      # a 0D layer thinner than 1 micrometre (smaller than a grain)


def range_text(lo, hi, unit: str, why: str) -> str:
    u = f" {unit}" if unit else ""
    return f"must lie in [{lo:g}, {hi:g}]{u} ({why})"


def check_range(key: str, value, bounds) -> None:
    lo, hi, unit, why = bounds
    values = value if isinstance(value, list) else [value]
    if any(not (lo <= v <= hi) for v in values if isinstance(v, (int, float))):
        raise CaseError(key, range_text(lo, hi, unit, why), value)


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


def check_ranges(resolved: dict) -> None:
    """Every value of the resolved case within :data:`RANGES` and :data:`FIELD_RANGES`."""
    for key, name, value in _walk("", resolved):
        if key in RANGES:
            check_range(key, value, RANGES[key])
        elif key.startswith("initial") and name in FIELD_RANGES:
            check_range(key, value, FIELD_RANGES[name])
    init = resolved.get("initial", {})
    if resolved["case"]["dimension"] == 0 and init.get("h_m", 1.0) < LOWEST_H_M_0D:
        raise CaseError("initial.h_m", f"must be >= {LOWEST_H_M_0D:g} m (a layer thinner "
                        "than a grain)", init["h_m"])
