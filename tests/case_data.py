"""Valid case dicts shared by the case/CLI tests (deep-copied by each test)."""
import copy
from pathlib import Path

# 20 x 15 pixels of 0.1 m on [0, 2] x [0, 1.5], no CRS: b = 1 + 0.1 x - 0.05 y at the pixel
# centres (6 decimals), nodata -9999 (none used)
PLANE_ASC = str(Path(__file__).parent / "data" / "plane2d.asc")

VALID_0D = {
    "case": {"name": "loose_layer", "dimension": 0},
    "physics": {"rho_s": 2500.0, "rho_f": 1041.0, "theta_deg": 25.0, "delta_deg": 22.0,
                "closure": "C", "eta_f": 0.096,
                "p_eq": {"law": "critical_state", "p_ref": 100.0, "lambda": 0.02},
                "drag": {"law": "kozeny_carman", "d": 1.6e-4}},
    "numerics": {"t_end": 2.0, "n_output": 11, "rtol": 1e-8},
    "initial": {"phi": 0.56, "h_m": 4.9e-3, "h_f": 0.05, "surface": "horizontal"},
    "output": {"path": "loose.nc"},
}

VALID_1D = {
    "case": {"name": "dam_break", "dimension": 1, "description": "granular dam break"},
    "physics": {"rho_s": 2500.0, "rho_f": 1000.0, "theta_deg": 10.0, "delta_deg": 25.0,
                "closure": "A52", "eta_f": 1e-3, "pressure_model": "I",
                "p_eq": {"law": "power", "exponent": 10.0},
                "drag": {"law": "constant", "beta": 1e5}},
    "numerics": {"t_end": 1.0, "output_times": [0.0, 0.5, 1.0], "cfl": 0.4, "order": 2},
    "domain": {"x_min": 0.0, "x_max": 1.0, "nx": 20, "bc_left": "wall", "bc_right": "outflow"},
    "bed": {"kind": "gaussian", "amplitude": 0.01, "center": 0.5, "width": 0.1},
    "initial": {"phi": 0.55, "h_m": 0.0, "eta": 0.1,
                "region": [{"x_min": 0.0, "x_max": 0.3, "h_m": 0.05, "phi": 0.6}],
                "table": {"x": [0.0, 1.0], "v": [0.0, 1.0]}},
    "output": {"checkpoint_interval": 0.0},
}


VALID_2D = {
    "case": {"name": "dem_release", "dimension": 2},
    "physics": {"rho_s": 2500.0, "rho_f": 1000.0, "delta_deg": 25.0, "closure": "C",
                "eta_f": 1e-3, "pressure_model": "II",
                "p_eq": {"law": "critical_state", "p_ref": 100.0},
                "drag": {"law": "constant", "beta": 1e5}},       # no theta_deg: DEM, 0
    "numerics": {"t_end": 0.02, "output_times": [0.0, 0.01, 0.02], "order": 2},
    "domain": {"x_min": 0.2, "x_max": 1.8, "nx": 8, "y_min": 0.1, "y_max": 1.3, "ny": 6,
               "bc_left": "wall", "bc_right": "outflow", "bc_bottom": "wall",
               "bc_top": "wall"},
    "bed": {"kind": "raster", "file": PLANE_ASC, "offset": -1.0},
    "initial": {"phi": 0.55, "h_m": 0.0, "h_f": 0.0, "v_y": 0.0,
                "raster": [{"field": "h_f", "file": PLANE_ASC, "scale": 0.01}],
                "region": [
                    {"shape": "rectangle", "x_min": 0.2, "x_max": 0.6, "y_min": 0.1,
                     "y_max": 0.7, "h_m": 0.05, "phi": 0.6},
                    {"shape": "disc", "center_x": 1.0, "center_y": 0.7, "radius": 0.25,
                     "h_m": 0.02, "v_x": 0.1},
                    {"shape": "polygon", "x": [1.2, 1.8, 1.8], "y": [0.1, 0.1, 0.8],
                     "h_m": 0.01},
                    {"shape": "ellipse", "center_x": 0.5, "center_y": 1.1, "radius_x": 0.3,
                     "radius_y": 0.12, "angle_deg": 10.0, "h_m": 0.03, "u_y": 0.01}]},
    "output": {"path": "dem.nc"},
}


def valid(dimension: int) -> dict:
    return copy.deepcopy({0: VALID_0D, 1: VALID_1D, 2: VALID_2D}[dimension])
