"""Physical parameters as one flat, numba-friendly record.

The case file (``dilaflow.case.load``) validates user input and builds a :class:`Params`.
Every pointwise physics function and every compiled kernel takes this record; the
integer codes below select closures and laws *inside* the physics functions, so the
numerical scheme never names a model variant.
"""
from __future__ import annotations

import math
from typing import NamedTuple

# closure codes (docs/model.md §3)
CLOSURE_A52 = 0   # (A) with (4.52), Pailha & Pouliquen 2009
CLOSURE_A53 = 1   # (A) with (4.53), Iverson & George 2014
CLOSURE_B = 2     # (B), (4.54)
CLOSURE_C = 3     # (C), (4.55)-(4.56)
CLOSURE_NONE = 4  # Phi = 0 (limit systems 2 and 3)
CLOSURES = {"A52": CLOSURE_A52, "A53": CLOSURE_A53, "B": CLOSURE_B, "C": CLOSURE_C,
            "none": CLOSURE_NONE}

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


def make_params(*, rho_s=2500.0, rho_f=1000.0, g=9.81, theta_deg=0.0, delta_deg=25.0,
                K=1.0, K_p=1e-3, K_2=0.5, phi_stat=0.6, eta_f=1e-3, delta_c=1e-4,
                closure="C", pressure_model="II", simplified=False, rigid_drag=False,
                peq_law="critical_state", p_ref=1000.0, phi_ref=0.58, lam=0.02,
                drag_law="kozeny_carman", d=2e-4, kc=150.0, beta_const=0.0,
                k_visc=0.0, h_dry=1e-8) -> Params:
    """Build a :class:`Params` from named SI values (angles in degrees)."""
    th = math.radians(theta_deg)
    return Params(
        rho_s=float(rho_s), rho_f=float(rho_f), g=float(g), theta=th,
        g_n=float(g) * math.cos(th), g_t=float(g) * math.sin(th),
        tan_delta=math.tan(math.radians(delta_deg)), K=float(K), K_p=float(K_p),
        K_2=float(K_2), phi_stat=float(phi_stat), eta_f=float(eta_f), delta_c=float(delta_c),
        closure=CLOSURES[closure] if isinstance(closure, str) else int(closure),
        pressure_model=(PRESSURE_MODELS[pressure_model] if isinstance(pressure_model, str)
                        else int(pressure_model)),
        simplified=int(bool(simplified)), rigid_drag=int(bool(rigid_drag)),
        peq_law=PEQ_LAWS[peq_law] if isinstance(peq_law, str) else int(peq_law),
        p_ref=float(p_ref), phi_ref=float(phi_ref), lam=float(lam),
        drag_law=DRAG_LAWS[drag_law] if isinstance(drag_law, str) else int(drag_law),
        d=float(d), kc=float(kc), beta_const=float(beta_const), k_visc=float(k_visc),
        h_dry=float(h_dry))
