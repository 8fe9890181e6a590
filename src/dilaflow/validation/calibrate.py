"""Calibrate the model constants ONCE, on Pailha et al. (2008) layers; write calibrated.toml.

    python -m dilaflow.validation.calibrate [--phi0 0.562 0.588] [--maxfev 300] [--dry-run]

The rule (what is fitted on which data, the objective, Nelder-Mead from ``START`` in log
coordinates for the positive constants, kc held at 150): docs/validation.md.
"""
from __future__ import annotations

import argparse
import math
import subprocess
import sys

import numpy as np
from scipy.optimize import minimize

from dilaflow.model.params import CLOSURE_A52, CLOSURES, MODEL_I, PRESSURE_MODELS, \
    VELOCITY_FULL, VELOCITY_MODELS, name_of
from dilaflow.validation import data as D
from dilaflow.validation import constants as C
from dilaflow.validation import pailha

CAL_PHI0 = (0.562, 0.588)
START = dict(delta_deg=21.0, K=4.0, K_2=20.0, phi_stat=0.58, b_visc=300.0)
FIXED = dict(kc=150.0)
MODEL = dict(closure=name_of(CLOSURES, CLOSURE_A52),
             pressure_model=name_of(PRESSURE_MODELS, MODEL_I),
             velocity_model=name_of(VELOCITY_MODELS, VELOCITY_FULL))
_LOG = ("K", "K_2", "b_visc")
_THETA_DEG = 25.0


def _to_x(c: dict) -> np.ndarray:
    return np.array([math.log(c[k]) if k in _LOG else c[k] for k in C.CALIBRATED])


def _to_consts(x) -> dict:
    return {k: (math.exp(v) if k in _LOG else float(v)) for k, v in zip(C.CALIBRATED, x)}


def table_of(consts: dict, info: dict | None = None) -> dict:
    return {"calibration": info or {"case": "none"}, "model": dict(MODEL),
            "constants": {**consts, **FIXED}}


def _simplex(x0):
    """Initial simplex: steps of 1 deg, 0.3 in log K, 0.5 in log K_2, 0.004 in phi_stat,
    0.5 in log b_visc."""
    steps = np.array([1.0, 0.3, 0.5, 0.004, 0.5])
    return np.vstack([x0] + [x0 + s * e for s, e in zip(steps, np.eye(x0.size))])


def cost(x, phis) -> float:
    """Objective of the constants x summed over the layers ``phis`` (penalised outside the
    valid region)."""
    c = _to_consts(x)
    if not (0.0 < c["delta_deg"] < _THETA_DEG and 0.45 < c["phi_stat"] < 0.65):
        return 1e3
    total = 0.0
    for phi0 in phis:
        try:
            # the objective of the calibration: model outputs every 1 s (no early ones)
            ds = pailha.run(phi0, table_of(c), dt=1.0, early=False, rtol=1e-6, atol=1e-10)
            total += float(pailha.objective(phi0, ds))
        except D.DataError:    # no data: nothing to calibrate on (calibrate checks first)
            raise
        except Exception:      # a failed integration is a bad point, not a crash
            return 1e3
    return total


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def calibrate(phis=CAL_PHI0, maxfev: int = 300, verbose: bool = True) -> dict:
    """Run the optimisation; return the calibrated.toml table."""
    x0 = _to_x(START)
    phis = tuple(float(p) for p in phis)
    for phi0 in phis:           # every series must be there before any evaluation
        D.pailha_velocity(phi0)
        D.pailha_pressure(phi0)
    j0 = cost(x0, phis)
    res = minimize(cost, x0, args=(phis,), method="Nelder-Mead",
                   options=dict(maxfev=maxfev, xatol=1e-4, fatol=1e-5,
                                initial_simplex=_simplex(x0)))
    best = _to_consts(res.x)
    tag = ", ".join(f"{p:.3f}" for p in phis)
    info = dict(case=f"pailha2008 phi0 = {tag} (velocity and pressure series)",
                phi0=list(phis),
                objective="sum over the calibration layers of "
                          "RMS(v_surface)/max(v_data) + RMS(p_e_base)/max|p_data|",
                method=f"scipy.optimize.minimize Nelder-Mead, maxfev = {maxfev}, "
                       "log coordinates for K, K_2, b_visc",
                start=[START[k] for k in C.CALIBRATED], objective_start=j0,
                objective_value=float(res.fun), evaluations=int(res.nfev),
                predictions="every other Pailha phi0; Rondon loose and dense",
                code_commit=_git_commit())
    if verbose:
        print(f"objective {j0:.4f} -> {res.fun:.4f} in {res.nfev} evaluations")
        print({k: round(v, 5) for k, v in best.items()})
    return table_of(best, info)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m dilaflow.validation.calibrate",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--phi0", type=float, nargs="+", default=list(CAL_PHI0))
    ap.add_argument("--maxfev", type=int, default=300)
    ap.add_argument("--dry-run", action="store_true", help="do not rewrite calibrated.toml")
    a = ap.parse_args(argv)
    if not 10 <= a.maxfev <= 5000:
        ap.error("--maxfev must be in [10, 5000]")
    try:
        table = calibrate(a.phi0, a.maxfev)
    except D.DataError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not a.dry_run:
        C.dump(table, header="Calibrated model constants of the validation cases.\n"
               "Written by `python -m dilaflow.validation.calibrate`; do not edit by hand.")
        print(f"wrote {C.PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
