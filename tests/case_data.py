"""Valid case dicts shared by the case/CLI tests (deep-copied by each test)."""
import copy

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


def valid(dimension: int) -> dict:
    return copy.deepcopy(VALID_0D if dimension == 0 else VALID_1D)
