"""Physical parameters as one flat, numba-friendly record, and the one table of the model's
variants and physical defaults.

A case file is validated (``dilaflow.case.validate``) and builds a :class:`Params`
(``dilaflow.case.build``).
Every pointwise physics function and every compiled kernel takes this record; the
integer codes below select closures and laws *inside* the physics functions of
``dilaflow.model``, so the numerical scheme never names a model variant.

The tables here are the only place where a variant name or a physical default is written:
the case schema (``dilaflow.case.schema``) takes its choices and defaults from them, and
:func:`make_params` its defaults, so a case file and a direct ``make_params()`` run the
same physics.
"""
from __future__ import annotations

import math
from typing import NamedTuple

# ------------------------------------------------------------- variant families: name -> code
# closure codes (docs/model.md §3)
CLOSURE_A52 = 0   # (A) with (4.52), Pailha & Pouliquen 2009
CLOSURE_A53 = 1   # (A) with (4.53), Iverson & George 2014
CLOSURE_B = 2     # (B), (4.54)
CLOSURE_C = 3     # (C), (4.55)-(4.56)
CLOSURE_NONE = 4  # Phi = 0 (limit systems 2 and 3): set by LIMITS, not named in a case file
CLOSURES = {"A52": CLOSURE_A52, "A53": CLOSURE_A53, "B": CLOSURE_B, "C": CLOSURE_C,
            "none": CLOSURE_NONE}
CASE_CLOSURES = tuple(name for name, code in CLOSURES.items() if code != CLOSURE_NONE)

# excess pore pressure models (docs/model.md §4)
MODEL_I = 1       # (4.15)
MODEL_II = 2      # (4.16)
PRESSURE_MODELS = {"I": MODEL_I, "II": MODEL_II}

# static critical-state law p_eq_c(phi) for (B) and (C)
PEQ_CRITICAL_STATE = 0   # p_ref exp((phi - phi_ref)/lambda)
PEQ_POWER = 1            # p_ref (phi/phi_ref)**exponent  (p(0) = 0 exactly)
PEQ_LAWS = {"critical_state": PEQ_CRITICAL_STATE, "power": PEQ_POWER}

# drag coefficient law beta(phi)
DRAG_KOZENY_CARMAN = 0   # kc * eta_f phi^2 / (d^2 (1 - phi))
DRAG_CONSTANT = 1        # beta = beta_const
DRAG_LAWS = {"kozeny_carman": DRAG_KOZENY_CARMAN, "constant": DRAG_CONSTANT}

# velocity model: Params.simplified (1: the simplified two-velocity model (4.33)-(4.34))
VELOCITY_FULL = 0
VELOCITY_SIMPLIFIED = 1
VELOCITY_MODELS = {"full": VELOCITY_FULL, "simplified": VELOCITY_SIMPLIFIED}

# limit systems (physics.limit): what each one sets in make_params (docs/model.md §6);
# the conditions on the initial phi of each limit are in case/fields1d.py
LIMIT_NONE = "none"
LIMIT_SHALLOW_WATER = "shallow_water"       # phi = 0: pure fluid
LIMIT_TWO_LAYER = "two_layer"               # no dilatancy
LIMIT_FERNANDEZ_NIETO = "fernandez_nieto"   # u = v (limit 3)
LIMIT_DRY = "dry"                           # rho_f = 0 (case/validate.py)
LIMITS = {
    LIMIT_NONE: {},
    LIMIT_SHALLOW_WATER: {},
    LIMIT_TWO_LAYER: {"closure": CLOSURE_NONE},
    LIMIT_FERNANDEZ_NIETO: {"closure": CLOSURE_NONE, "K": 0.0, "rigid_drag": True},
    LIMIT_DRY: {},
}


def names_of(family: dict, *codes) -> tuple:
    """The names of a variant family (a name -> code table) whose code is one of ``codes``,
    in the table's order."""
    return tuple(name for name, code in family.items() if code in codes)


def name_of(family: dict, code) -> str:
    """The name of ``code`` in a variant family (a name -> code table)."""
    name, = names_of(family, code)
    return name


# ------------------------------------------------------------------ physical defaults (SI)
# A case file must give rho_s, theta_deg, delta_deg and closure, rho_f and eta_f unless
# physics.limit is "dry", and beta with the constant drag (the schema's REQUIRED keys and
# the cross-key rules of case/validate.py); make_params takes the values below for them too,
# so that tests name only what they vary.
DEFAULTS = dict(
    rho_s=2500.0, rho_f=1000.0, g=9.81, theta_deg=0.0, delta_deg=25.0,
    K=1.0, K_p=1e-3, K_2=0.5, phi_stat=0.58, eta_f=1e-3, delta_c=1.6e-4,
    closure=name_of(CLOSURES, CLOSURE_C), pressure_model=name_of(PRESSURE_MODELS, MODEL_II),
    velocity_model=name_of(VELOCITY_MODELS, VELOCITY_FULL), limit=LIMIT_NONE,
    peq_law=name_of(PEQ_LAWS, PEQ_CRITICAL_STATE), p_ref=100.0, phi_ref=0.58, lam=0.02,
    exponent=20.0, drag_law=name_of(DRAG_LAWS, DRAG_KOZENY_CARMAN), d=1.6e-4, kc=150.0,
    beta_const=0.0, k_visc=0.0, h_dry=1e-8)


class Params(NamedTuple):
    """All physical constants, SI units. Build with :func:`make_params`."""
    rho_s: float
    rho_f: float
    g: float
    theta: float          # slope angle of the reference plane (rad)
    g_n: float            # g cos(theta), normal gravity g'
    g_t: float            # g sin(theta), downslope gravity
    tan_delta: float      # tan of the bed friction angle delta
    K: float              # dilatancy constant of (4.50), (4.51)
    K_p: float            # pressure-form constant of (4.55) (1/Pa)
    K_2: float            # constant of (4.52)
    phi_stat: float       # phi_c^stat of (4.52), (4.53)
    eta_f: float          # fluid dynamic viscosity (Pa s)
    delta_c: float        # collision length of (4.53) (m)
    closure: int          # CLOSURE_*
    pressure_model: int   # MODEL_I or MODEL_II
    simplified: int       # 1: simplified two-velocity model (4.33)-(4.34), u_f = u
    rigid_drag: int       # 1: beta -> infinity (limit 3): u = v exactly
    peq_law: int          # PEQ_*
    p_ref: float
    phi_ref: float
    lam: float            # lambda of the critical-state line, or the exponent of the power law
    drag_law: int         # DRAG_*
    d: float              # grain diameter (m)
    kc: float             # Kozeny-Carman constant (150)
    beta_const: float     # beta for DRAG_CONSTANT (Pa s / m^2)
    k_visc: float         # optional bottom viscous friction coefficient (kg / (m^2 s)), 0 = off
    h_dry: float          # wet/dry threshold on thicknesses (m)


# keywords of make_params: the Params fields it takes by name, the angles in degrees, and
# the two switches that the velocity model and the limit set
MAKE_PARAMS_KEYS = (
    "rho_s", "rho_f", "g", "theta_deg", "delta_deg", "K", "K_p", "K_2", "phi_stat", "eta_f",
    "delta_c", "closure", "pressure_model", "simplified", "rigid_drag", "peq_law", "p_ref",
    "phi_ref", "lam", "drag_law", "d", "kc", "beta_const", "k_visc", "h_dry")


def _code(table: dict, value) -> int:
    return table[value] if isinstance(value, str) else int(value)


def make_params(**given) -> Params:
    """Build a :class:`Params` from named SI values (angles in degrees); every value not
    given is taken from :data:`DEFAULTS`, as the case schema does. Without ``lam``, the
    power law takes the default exponent and the critical-state line the default lambda."""
    for name in given:
        if name not in MAKE_PARAMS_KEYS:
            raise TypeError(f"make_params: unknown keyword {name!r}; allowed: "
                            + ", ".join(MAKE_PARAMS_KEYS))
    v = {**DEFAULTS, "simplified": bool(VELOCITY_MODELS[DEFAULTS["velocity_model"]]),
         "rigid_drag": False, **given}
    peq_law = _code(PEQ_LAWS, v["peq_law"])
    if "lam" not in given and peq_law == PEQ_POWER:
        v["lam"] = DEFAULTS["exponent"]
    th = math.radians(v["theta_deg"])
    g = float(v["g"])
    return Params(
        rho_s=float(v["rho_s"]), rho_f=float(v["rho_f"]), g=g, theta=th,
        g_n=g * math.cos(th), g_t=g * math.sin(th),
        tan_delta=math.tan(math.radians(v["delta_deg"])), K=float(v["K"]),
        K_p=float(v["K_p"]), K_2=float(v["K_2"]), phi_stat=float(v["phi_stat"]),
        eta_f=float(v["eta_f"]), delta_c=float(v["delta_c"]),
        closure=_code(CLOSURES, v["closure"]),
        pressure_model=_code(PRESSURE_MODELS, v["pressure_model"]),
        simplified=int(bool(v["simplified"])), rigid_drag=int(bool(v["rigid_drag"])),
        peq_law=peq_law, p_ref=float(v["p_ref"]), phi_ref=float(v["phi_ref"]),
        lam=float(v["lam"]), drag_law=_code(DRAG_LAWS, v["drag_law"]), d=float(v["d"]),
        kc=float(v["kc"]), beta_const=float(v["beta_const"]), k_visc=float(v["k_visc"]),
        h_dry=float(v["h_dry"]))
