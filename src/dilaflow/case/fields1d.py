"""Gridded inputs of a 1D case (2D: case/fields2d.py): cell centres, bed b(x), initial fields,
built in the order of docs/case-format.md (levels eta, water_table into h_f once every
source is in: :class:`FluidSurface`; then the pore-volume bound h_f >= -(1 - phi) h_m)."""
from __future__ import annotations

import numpy as np

from dilaflow.errors import CaseError, show
from dilaflow.model.params import LIMIT_SHALLOW_WATER, LIMIT_TWO_LAYER

LIMIT_PHI_RULES = {
    LIMIT_SHALLOW_WATER: (lambda v: v == 0,
                          f'must be 0 with physics.limit = "{LIMIT_SHALLOW_WATER}"'),
    LIMIT_TWO_LAYER: (lambda v: 0 < v <= 1,
                      f'must be in (0, 1] with physics.limit = "{LIMIT_TWO_LAYER}"'),
}
DEFAULT_PHI_RULE = (lambda v: 0 < v < 1, "must be in (0, 1)")
SOLVER_FIELDS = ("phi", "h_m", "h_f", "v", "u", "u_f")


def check_phi(key: str, value, limit: str) -> None:
    """phi (a number or a list) must lie in the range the physics.limit allows."""
    ok, text = LIMIT_PHI_RULES.get(limit, DEFAULT_PHI_RULE)
    values = value if isinstance(value, list) else [value]
    if not all(ok(v) for v in values):
        raise CaseError(key, text + (" (every entry)" if isinstance(value, list) else ""), value)


def centres(lo: float, hi: float, n: int) -> np.ndarray:
    """The centres of ``n`` uniform cells on [lo, hi]."""
    return lo + (hi - lo) / n * (np.arange(n) + 0.5)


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
    surface = FluidSurface(x.shape)
    everywhere = np.ones(x.shape, dtype=bool)
    assign(values, surface, initial, everywhere)
    if "table" in initial:
        table = initial["table"]
        assign(values, surface, table, everywhere, prefix="initial.table",
               convert=lambda col: np.interp(x, table["x"], col))
    for i, region in enumerate(initial.get("region", [])):
        assign(values, surface, region, region_mask(region, x, i), prefix=f"initial.region[{i}]")
    surface.apply(values, b, lambda i: f"x = {x[i]:.6g} m")
    if simplified:
        values["u_f"] = values["u"].copy()
    return values


LEVELS = ("eta", "water_table")        # the keys that give h_f as a level


def h_f_of_eta(eta, b, h_m):
    """A free-surface level: h_f = max(eta - b - h_m, 0) (grains below it saturated)."""
    return np.maximum(eta - b - h_m, 0.0)


def h_f_of_water_table(level, b, h_m, phi):
    """A water-table level (docs/model.md §11.1, η = b + h_m + h_f above the grains, b + s
    inside them): h_f = level - b - h_m where the level is above the grains, else the fluid
    missing above the water table, -(1 - phi) (b + h_m - level), at most the whole pore
    volume -(1 - phi) h_m (a level below the bed: a dry column); 0 on a bare bed above it."""
    above = level - (b + h_m)
    inside = -(1.0 - phi) * np.minimum(-above, h_m) + 0.0       # + 0.0: no -0.0 on bare beds
    return np.where(above >= 0.0, above, inside)


class FluidSurface:
    """Where each cell's h_f comes from: given directly (which key), or from a level
    (``eta`` or ``water_table``, applied once every source is in)."""

    def __init__(self, shape):
        self.levels = {name: np.full(shape, np.nan) for name in LEVELS}
        self.origin = np.zeros(shape, dtype=int)      # index into self.keys
        self.keys = ["initial.h_f"]                   # the default h_f = 0

    def given(self, mask: np.ndarray, key: str) -> None:
        """h_f set directly on ``mask`` by ``key`` (a level set there before is dropped)."""
        for level in self.levels.values():
            level[mask] = np.nan
        self.keys.append(key)
        self.origin[mask] = len(self.keys) - 1

    def level(self, name: str, mask: np.ndarray, values, key: str) -> None:
        self.given(mask, key)
        self.levels[name][mask] = np.broadcast_to(values, mask.shape)[mask]

    def apply(self, values: dict, b: np.ndarray, where) -> None:
        """h_f from the levels, then the pore-volume bound checked in every cell
        (``where(index)`` words the place of a bad cell: ``x = 1.5 m``)."""
        h_m, phi = values["h_m"], values["phi"]
        eta, table = self.levels["eta"], self.levels["water_table"]
        for mask, h_f in ((~np.isnan(eta), lambda: h_f_of_eta(eta, b, h_m)),
                          (~np.isnan(table), lambda: h_f_of_water_table(table, b, h_m, phi))):
            if mask.any():
                values["h_f"][mask] = h_f()[mask]
        check_pore_volume(values, self, where)


def check_pore_volume(values: dict, surface: FluidSurface, where) -> None:
    """h_f >= -(1 - phi) h_m in every cell (the fluid missing from a column's pores is at
    most their volume; none where there are no grains). Within 1e-12 h_m of the bound
    (round-off of a hand-computed dry column) h_f is set to the bound."""
    h_m, phi, h_f = values["h_m"], values["phi"], values["h_f"]
    lowest = -(1.0 - phi) * h_m
    bad = h_f < lowest - 1e-12 * h_m
    if bad.any():
        i = np.unravel_index(int(np.argmax(bad)), bad.shape)
        flat = int(np.ravel_multi_index(i, bad.shape))
        key = surface.keys[int(surface.origin[i])]
        there = ("no grains there" if h_m[i] <= 0.0 else
                 f"h_m = {h_m[i]:.6g} m, phi = {phi[i]:.6g}: -h_f, the fluid missing from "
                 "the pores, is at most their volume")
        raise CaseError(key, f"gives h_f = {h_f[i]:.6g} m at {where(flat)}, where h_f must "
                        f"be >= -(1 - phi) h_m = {lowest[i] + 0.0:.6g} m ({there})",
                        float(h_f[i]))
    np.copyto(h_f, np.maximum(h_f, lowest), where=h_f < lowest)


def assign(values: dict, surface: FluidSurface, source: dict, mask: np.ndarray,
           names=SOLVER_FIELDS, prefix: str = "initial", key: str | None = None,
           convert=lambda v: v) -> None:
    """Write each field of ``names`` that ``source`` gives (``convert``-ed) into the cells of
    ``mask``; ``prefix`` (or ``key`` for every field) names where h_f and the levels came
    from."""
    for name in names:
        if name in source:
            values[name][mask] = np.broadcast_to(convert(source[name]), mask.shape)[mask]
            if name == "h_f":
                surface.given(mask, key or f"{prefix}.h_f")
    for name in LEVELS:
        if name in source:
            surface.level(name, mask, convert(source[name]), key or f"{prefix}.{name}")


def check_field_values(prefix: str, values: dict, ctx: dict) -> None:
    """Rules on initial fields that depend on other tables (phi by limit, h_f vs eta, dry)."""
    if "phi" in values:
        check_phi(f"{prefix}.phi", values["phi"], ctx["physics.limit"])
    given = [name for name in ("h_f",) + LEVELS if name in values]
    if len(given) > 1:
        raise CaseError(f"{prefix}.{given[1]}", f"give one of {prefix}.h_f, {prefix}.eta, "
                        f"{prefix}.water_table, not both {' and '.join(given)}", values[given[1]])
    if ctx["physics.rho_f"] == 0:
        for name in ("h_f",) + LEVELS:
            if name in values and (name != "h_f" or np.any(np.asarray(values[name]) != 0)):
                raise CaseError(f"{prefix}.{name}", "must be 0 (or left out) when "
                                "physics.rho_f = 0 (dry: no fluid layer)", values[name])
