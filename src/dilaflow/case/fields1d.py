"""Gridded inputs of a 1D case (2D: case/fields2d.py): cell centres, bed b(x), initial fields.

Initial fields are built in this order: the background values of ``[initial]``, then the
columns of ``[initial.table]`` (linear interpolation), then each ``[[initial.region]]`` in
order (cells with ``x_min <= x < x_max``). A free-surface level ``eta`` given anywhere turns
into ``h_f = max(eta - b - h_m, 0)`` after all sources are applied.
"""
from __future__ import annotations

import numpy as np

from dilaflow.errors import CaseError, show

LIMIT_PHI_RULES = {
    "shallow_water": (lambda v: v == 0, 'must be 0 with physics.limit = "shallow_water"'),
    "two_layer": (lambda v: 0 < v <= 1, 'must be in (0, 1] with physics.limit = "two_layer"'),
}
DEFAULT_PHI_RULE = (lambda v: 0 < v < 1, "must be in (0, 1)")
SOLVER_FIELDS = ("phi", "h_m", "h_f", "v", "u", "u_f")


def check_phi(key: str, value, limit: str) -> None:
    """phi (a number or a list) must lie in the range the physics.limit allows."""
    ok, text = LIMIT_PHI_RULES.get(limit, DEFAULT_PHI_RULE)
    values = value if isinstance(value, list) else [value]
    if not all(ok(v) for v in values):
        raise CaseError(key, text + (" (every entry)" if isinstance(value, list) else ""), value)


def cell_centres(domain: dict) -> np.ndarray:
    """Uniform grid of ``nx`` cells on [x_min, x_max]: the centres."""
    x_min, x_max, nx = domain["x_min"], domain["x_max"], domain["nx"]
    dx = (x_max - x_min) / nx
    return x_min + dx * (np.arange(nx) + 0.5)


def bed_profile(bed: dict, x: np.ndarray) -> np.ndarray:
    """b(x) at the cell centres: flat (0), table (linear interpolation) or gaussian."""
    if bed["kind"] == "table":
        return np.interp(x, bed["x"], bed["b"])
    if bed["kind"] == "gaussian":
        return bed["amplitude"] * np.exp(-0.5 * ((x - bed["center"]) / bed["width"]) ** 2)
    return np.zeros_like(x)


def region_mask(region: dict, x: np.ndarray, index: int) -> np.ndarray:
    mask = (x >= region["x_min"]) & (x < region["x_max"])
    if not mask.any():
        dx = x[1] - x[0]
        raise CaseError(f"initial.region[{index}]", f"[{show(region['x_min'])}, "
                        f"{show(region['x_max'])}) contains no cell centre (cell size {dx:g})")
    return mask


def initial_fields(initial: dict, x: np.ndarray, b: np.ndarray, simplified: bool) -> dict:
    """The six solver fields as float arrays at the cell centres."""
    values = {name: np.zeros_like(x) for name in SOLVER_FIELDS}
    eta = np.full_like(x, np.nan)          # NaN: h_f given directly in that cell
    everywhere = np.ones(x.shape, dtype=bool)
    assign(values, eta, initial, everywhere, lambda v: v)
    if "table" in initial:
        table = initial["table"]
        assign(values, eta, table, everywhere, lambda col: np.interp(x, table["x"], col))
    for i, region in enumerate(initial.get("region", [])):
        assign(values, eta, region, region_mask(region, x, i), lambda v: v)
    from_eta = ~np.isnan(eta)
    values["h_f"][from_eta] = np.maximum(eta - b - values["h_m"], 0.0)[from_eta]
    if simplified:
        values["u_f"] = values["u"].copy()
    return values


def assign(values: dict, eta: np.ndarray, source: dict, mask: np.ndarray, convert,
           names=SOLVER_FIELDS) -> None:
    """Write each field of ``names`` that ``source`` gives into the cells of ``mask``."""
    for name in names:
        if name in source:
            values[name][mask] = np.broadcast_to(convert(source[name]), mask.shape)[mask]
            if name == "h_f":
                eta[mask] = np.nan
    if "eta" in source:
        eta[mask] = np.broadcast_to(convert(source["eta"]), mask.shape)[mask]


def check_field_values(prefix: str, values: dict, ctx: dict) -> None:
    """Rules on initial fields that depend on other tables (phi by limit, h_f vs eta, dry)."""
    if "phi" in values:
        check_phi(f"{prefix}.phi", values["phi"], ctx["physics.limit"])
    if "h_f" in values and "eta" in values:
        raise CaseError(f"{prefix}.eta", f"give either {prefix}.h_f or {prefix}.eta, not both",
                        values["eta"])
    if ctx["physics.rho_f"] == 0:
        for name in ("h_f", "eta"):
            if name in values and (name == "eta" or np.any(np.asarray(values[name]) != 0)):
                raise CaseError(f"{prefix}.{name}", "must be 0 (or left out) when "
                                "physics.rho_f = 0 (dry: no fluid layer)", values[name])
