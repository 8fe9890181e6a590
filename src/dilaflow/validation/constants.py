"""The calibrated model constants: ``calibrated.toml`` beside this module, rewritten by
``python -m dilaflow.validation.calibrate`` only; the physical values of the experiments
are in :mod:`dilaflow.validation.data`."""
from __future__ import annotations

import tomllib
from pathlib import Path

from dilaflow.case.load import dump_toml
from dilaflow.io.output import write_text
from dilaflow.model.params import CLOSURE_A52, CLOSURE_A53, CLOSURES, PRESSURE_MODELS, \
    VELOCITY_MODELS, VELOCITY_SIMPLIFIED, make_params, names_of

PATH = Path(__file__).with_name("calibrated.toml")

#: calibrated constants (every one must be present in [constants])
CALIBRATED = ("delta_deg", "K", "K_2", "phi_stat", "b_visc")
#: fixed, stated choices (in [constants] too, not optimised)
FIXED = ("kc",)
#: model variant choices ([model])
CHOICES = dict(closure=names_of(CLOSURES, CLOSURE_A52, CLOSURE_A53),
               pressure_model=tuple(PRESSURE_MODELS), velocity_model=tuple(VELOCITY_MODELS))

_BOUNDS = dict(delta_deg=(0.0, 45.0), K=(0.0, 100.0), K_2=(0.0, 1e5), phi_stat=(0.4, 0.7),
               b_visc=(0.0, 1e6), kc=(1.0, 1e4))


def check(table: dict) -> dict:
    """Validate a parsed calibrated.toml; return it (raises ValueError naming the key)."""
    for sec in ("calibration", "model", "constants"):
        if not isinstance(table.get(sec), dict):
            raise ValueError(f"{PATH.name}: missing table [{sec}]")
    for key, allowed in CHOICES.items():
        if table["model"].get(key) not in allowed:
            raise ValueError(f"model.{key} = {table['model'].get(key)!r}: allowed {allowed}")
    for key in CALIBRATED + FIXED:
        val = table["constants"].get(key)
        lo, hi = _BOUNDS[key]
        if not isinstance(val, (int, float)) or not lo <= val <= hi:
            raise ValueError(f"constants.{key} = {val!r}: a number in [{lo}, {hi}]")
    return table


def load(path=None) -> dict:
    """The calibrated constants as {'calibration': ..., 'model': ..., 'constants': ...}."""
    with open(path or PATH, "rb") as fh:
        return check(tomllib.load(fh))


def lab_params(consts: dict, setup: dict, h_ref: float, **extra):
    """Params of a laboratory setup (data.PAILHA_SETUP, data.RONDON_SETUP) with the
    constants ``consts`` (:func:`load`); bottom friction k = b_visc eta_f / h_ref."""
    c, m = consts["constants"], consts["model"]
    return make_params(rho_s=setup["rho_s"], rho_f=setup["rho_f"], g=9.81,
                       theta_deg=setup["theta_deg"], delta_deg=c["delta_deg"], K=c["K"],
                       K_2=c["K_2"], phi_stat=c["phi_stat"], eta_f=setup["eta_f"],
                       closure=m["closure"], pressure_model=m["pressure_model"],
                       simplified=VELOCITY_MODELS[m["velocity_model"]] == VELOCITY_SIMPLIFIED,
                       d=setup["d"], kc=c["kc"], k_visc=c["b_visc"] * setup["eta_f"] / h_ref,
                       delta_c=setup["d"], **extra)


def dump(table: dict, path=None, header: str = "") -> Path:
    """Write the constants TOML atomically (after validation)."""
    check(table)
    text = dump_toml({sec: table[sec] for sec in ("calibration", "model", "constants")})
    return write_text(path or PATH, "".join(f"# {ln}\n" for ln in header.splitlines())
                      + "\n" + text)
