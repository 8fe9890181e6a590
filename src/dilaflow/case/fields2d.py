"""Gridded inputs of a 2D case: cell centres x (nx,), y (ny,), bed b (ny, nx) and the nine
solver fields (ny, nx), built in the order of docs/case-format.md ("dimension = 2"); a
raster's problem (:mod:`dilaflow.io.dem`) becomes a CaseError naming its ``file`` key."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dilaflow.io import dem
from dilaflow.case.fields1d import FluidSurface, assign, centres, check_phi
from dilaflow.errors import CaseError, DilaflowError, show

SOLVER_FIELDS_2D = ("phi", "h_m", "h_f", "v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")


class Grid2D(NamedTuple):
    x: np.ndarray
    y: np.ndarray
    b: np.ndarray
    fields: dict
    crs_wkt: str | None         # CRS of the raster bed (None: no raster or no CRS)


def build_grid_2d(resolved: dict, simplified: bool) -> Grid2D:
    dom, limit = resolved["domain"], resolved["physics"]["limit"]
    x = centres(dom["x_min"], dom["x_max"], dom["nx"])
    y = centres(dom["y_min"], dom["y_max"], dom["ny"])
    b, crs_wkt = bed_2d(resolved["bed"], x, y)
    fields = initial_fields_2d(resolved["initial"], x, y, b, simplified, limit)
    return Grid2D(x, y, b, fields, crs_wkt)


def reading(key: str, path: str, read):
    """``read()``, with a raster problem turned into a CaseError naming ``key``."""
    try:
        return read()
    except dem.DemError as exc:
        text = str(exc)
        text = text[len(path) + 2:] if text.startswith(f"{path}: ") else text
        raise CaseError(key, text, path) from None
    except DilaflowError as exc:
        raise CaseError(key, str(exc), path) from None


def bed_2d(bed: dict, x, y) -> tuple[np.ndarray, str | None]:
    """b at the cell centres (flat, 2D gaussian bump, or raster * scale + offset)."""
    X, Y = np.meshgrid(x, y)
    if bed["kind"] == "gaussian":
        r2 = (X - bed["center_x"]) ** 2 + (Y - bed["center_y"]) ** 2
        return bed["amplitude"] * np.exp(-0.5 * r2 / bed["width"] ** 2), None
    if bed["kind"] == "raster":
        got = reading("bed.file", bed["file"],
                      lambda: dem.read_bed(bed["file"], x, y, band=bed["band"]))
        return got.b * bed["scale"] + bed["offset"], got.crs_wkt
    return np.zeros_like(X), None


def raster_field(i: int, ras: dict, x, y) -> np.ndarray:
    key = f"initial.raster[{i}].file"
    values = reading(key, ras["file"], lambda: dem.read_field(
        ras["file"], x, y, band=ras["band"], method=ras["method"], fill=ras.get("fill")))
    return values * ras["scale"] + ras["offset"]


def check_raster_values(i: int, ras: dict, values: np.ndarray, limit: str) -> None:
    key, name = f"initial.raster[{i}].file", ras["field"]
    if name == "h_m" and values.min() < 0:
        raise CaseError(key, f"{name} from this raster (times scale, plus offset) must be "
                        f">= 0; its minimum on the grid is {values.min():g}", ras["file"])
    if name == "phi":
        check_phi_span(key, "phi from this raster", values, limit, ras["file"])


def shape_mask(reg: dict, x, y) -> np.ndarray:
    shape = reg["shape"]
    if shape == "rectangle":
        return dem.rectangle_mask(x, y, (reg["x_min"], reg["x_max"]),
                                  (reg["y_min"], reg["y_max"]))
    if shape == "disc":
        return dem.disc_mask(x, y, (reg["center_x"], reg["center_y"]), reg["radius"])
    if shape == "ellipse":
        return dem.ellipse_mask(x, y, (reg["center_x"], reg["center_y"]),
                                (reg["radius_x"], reg["radius_y"]), reg["angle_deg"])
    return dem.polygon_mask(x, y, list(zip(reg["x"], reg["y"])))


def region_mask_2d(i: int, reg: dict, x, y) -> np.ndarray:
    mask = shape_mask(reg, x, y)
    if not mask.any():
        raise CaseError(f"initial.region[{i}]", f"the {reg['shape']} contains no cell centre "
                        f"(cells {x[1] - x[0]:g} x {y[1] - y[0]:g} m); enlarge it or refine "
                        "the grid")
    return mask


def initial_fields_2d(initial: dict, x, y, b, simplified: bool, limit: str) -> dict:
    """The nine solver fields as (ny, nx) float arrays."""
    shape = (y.size, x.size)
    values = {name: np.zeros(shape) for name in SOLVER_FIELDS_2D}
    surface = FluidSurface(shape)
    everywhere = np.ones(shape, dtype=bool)
    assign(values, surface, initial, everywhere, SOLVER_FIELDS_2D)
    for i, ras in enumerate(initial.get("raster", [])):
        data = raster_field(i, ras, x, y)
        check_raster_values(i, ras, data, limit)
        assign(values, surface, {ras["field"]: data}, everywhere, SOLVER_FIELDS_2D,
               key=f"initial.raster[{i}].file")
    for i, reg in enumerate(initial.get("region", [])):
        assign(values, surface, reg, region_mask_2d(i, reg, x, y), SOLVER_FIELDS_2D,
               f"initial.region[{i}]")
    check_wet_phi(values, limit)
    surface.apply(values, b, lambda k: f"(x, y) = ({x[k % x.size]:.6g}, "
                                       f"{y[k // x.size]:.6g}) m")
    if simplified:
        values["u_f_x"], values["u_f_y"] = values["u_x"].copy(), values["u_y"].copy()
    return values


def check_wet_phi(values: dict, limit: str) -> None:
    """phi must be in the limit's range where there are grains (after every source)."""
    wet = values["h_m"] > 0
    if wet.any():
        check_phi_span("initial.phi", "the initial phi where h_m > 0", values["phi"][wet],
                       limit)


def check_phi_span(key: str, what: str, phi: np.ndarray, limit: str, *value) -> None:
    """The range of ``phi`` within the limit's (check_phi), else a CaseError naming ``key``."""
    lo, hi = float(phi.min()), float(phi.max())
    try:
        check_phi(key, [lo, hi], limit)
    except CaseError as exc:
        raise CaseError(key, f"{what} spans [{show(lo)}, {show(hi)}]; {exc.message}",
                        *value) from None
