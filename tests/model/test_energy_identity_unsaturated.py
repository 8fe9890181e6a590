"""Energy identity of unsaturated columns, h_f < 0 (docs/model.md §11).

Part 1, symbolic: the equations of §11.2-§11.4, written here independently of the package,
in jet variables (tests/model/test_energy_identity.py for the 1D jets,
tests/model/test_energy_identity2d.py for the 2D ones; their Jet classes and symbols are
imported). The jet fields are phi, h_m, the saturated thickness s = h_m + h_f/(1 - phi)
(h_f < 0), v and u; the missing fluid moves with the pore fluid (u_f = u), so

    d_t phi + v.grad phi = -phi Phi,   d_t h_m + div(h_m v) = h_m Phi,
    d_t n_a + div(n_a u) = 0,          n_a = (1 - phi) s,
    rho_s m (d_t v + v.grad v) = rho_s m G - rho_f g' phi s grad eta - grad P_s^h
        - p_s^h|b grad b + (1 - phi)(grad Pi + p^e|b grad b) - T v/|v| + beta s (u - v) - k v,
    rho_f n_a (d_t u + u.grad u) = rho_f n_a G - rho_f g' n_a grad eta
        - (1 - phi)(grad Pi + p^e|b grad b) - beta s (u - v),

with eta = b + s, P_s^h = phi g' (rho_s h_m^2 - rho_f s^2)/2, p_s^h|b = phi g' (rho_s h_m -
rho_f s), Pi = s pbar^e and the Darcy profile over s. d_t E + div F - R, brought to one
fraction, has the numerator 0 exactly (1D and 2D, Models (II) and (I)), for arbitrary Phi,
beta, b, T, p_eq_c (skeleton energy) and k. Then: negative controls, the closure (C)
dilatancy power, and the continuity of E, F, R at h_f = 0 and their dry limit at s = 0.

Part 2, numeric: the package's closure_state_s, energy_density and dissipation_s against the
formulas of §11.3 and §11.5 at random admissible states, and their continuity as h_f -> 0-.
"""
import functools
import math
import zlib

import numpy as np
import pytest
import sympy as sp

import test_energy_identity as e1d          # tests/model is on sys.path (rootdir insertion)
import test_energy_identity2d as e2d
from test_energy_identity import Jet, numerator_of, rho_s, rho_f, g_n, g_s, k, x, Tsg, peq, e
from test_energy_identity2d import Jet2, dot

from dilaflow.model.params import make_params, CLOSURE_A52, CLOSURE_B, CLOSURE_C
from dilaflow.model import (coulomb_threshold, drag_beta, energy, p_eq_c, phi_eq_c_of_p,
                            skeleton_energy)
from dilaflow.model.closures import closure_state, closure_state_s
from dilaflow.model.pressure import saturated_thickness

T = e2d.T                                   # 2D Coulomb magnitude


def _pressures(phi, h, s, beta, A, S):
    """Hydrostatic and Darcy parts over the column (§11.3): P_s^h, p_s^h|b, Pi, p^e|b."""
    bD = beta / (1 - phi) ** 2
    Psh = phi * g_n * (rho_s * h ** 2 - rho_f * s ** 2) / 2
    psb = phi * g_n * (rho_s * h - rho_f * s)
    Pi = bD * (s ** 2 * A / 2 - S * s ** 3 / 3)          # s * mean p^e over s
    peb = bD * (s * A - S * s ** 2 / 2)
    return Psh, psb, Pi, peb, bD


def _R_terms(pm, phi, h, s, beta, Phi, Pi, Psh, bD, A, S, Aq, divq, du2, coul, v2,
             drag_h=None):
    """The terms of R (§11.5); drag_h: the drag thickness (s unless a control says h)."""
    p_s = (Psh - Pi) / h                                  # column mean P_s / h_m
    dh = s if drag_h is None else drag_h
    terms = {"dil": (p_s - peq) * h * Phi, "coulomb": coul, "drag": -beta * dh * du2,
             "visc": -k * v2}
    if pm == 2:
        terms["Dn"] = -bD * s * ((A - S * s / 2) ** 2 + (S * s) ** 2 / 12)
    else:
        terms["Dn"] = -bD * s ** 3 * Phi ** 2 / 3
        terms["XI"] = bD * s ** 2 * Phi * (Aq / 2 - s * divq / 3)
    return terms, p_s


@functools.lru_cache(maxsize=None)
def build1(pm, drag_mom="s", drag_R="s", buoy="s"):
    """1D: E, F, R terms, d_t E + d_x F of Model (II) (pm = 2) or (I) (pm = 1).
    drag_mom / drag_R: thickness of the drag in the momentum equations / in R ("s", "h");
    buoy: thickness of the buoyancy -rho_f g' phi (.) d_x eta on the grains (controls)."""
    J = Jet(("phi", "h", "s", "v", "u"))
    Dx = J.Dx
    phi, h, s, v, u, Phi, beta, b = (J[n] for n in ("phi", "h", "s", "v", "u", "Phi", "beta",
                                                     "b"))
    bx = J.d("b")
    m, na, eta = phi * h, (1 - phi) * s, b + s
    q = (1 - phi) * (u - v)
    qx = Dx(q)
    Aq = q * bx
    A, S = (Aq, Phi + qx) if pm == 2 else (sp.Integer(0), Phi)
    Psh, psb, Pi, peb, bD = _pressures(phi, h, s, beta, A, S)
    tang = (1 - phi) * (Dx(Pi) + peb * bx)
    dm = s if drag_mom == "s" else h
    Fs = (rho_s * m * g_s - rho_f * g_n * phi * (s if buoy == "s" else h) * Dx(eta) - Dx(Psh)
          - psb * bx + tang - Tsg + beta * dm * (u - v) - k * v)
    Ff = rho_f * na * g_s - rho_f * g_n * na * Dx(eta) - tang - beta * dm * (u - v)
    t = {"phi": -v * J.d("phi") - phi * Phi, "h": -Dx(h * v) + h * Phi,
         "v": Fs / (rho_s * m) - v * J.d("v"), "u": Ff / (rho_f * na) - u * J.d("u")}
    t["s"] = (-Dx(na * u) + s * t["phi"]) / (1 - phi)     # d_t n_a = (1-phi) s_t - s phi_t
    E = (rho_s * m * v ** 2 / 2 + rho_f * na * u ** 2 / 2 + rho_s * g_n * m * (b + h / 2)
         + rho_f * g_n * na * (b + s / 2) - (rho_s * m + rho_f * na) * g_s * x + m * e)
    F = (v * (rho_s * m * v ** 2 / 2 + rho_s * g_n * m * (b + h) + m * e)
         + u * (rho_f * na * u ** 2 / 2 + rho_f * g_n * eta * na)
         - g_s * x * (rho_s * m * v + rho_f * na * u) + q * Pi)
    Et = (sum(sp.diff(E, J[f]) * t[f] for f in J.fields)
          + sp.diff(E, e) * peq / phi ** 2 * t["phi"])
    terms, p_s = _R_terms(pm, phi, h, s, beta, Phi, Pi, Psh, bD, A, S, Aq, qx, (u - v) ** 2,
                          -Tsg * v, v ** 2, drag_h=None if drag_R == "s" else h)
    return dict(J=J, E=E, F=F, terms=terms, lhs=Et + Dx(F), p_s=p_s, Pi=Pi, peb=peb)


@functools.lru_cache(maxsize=None)
def build2(pm):
    """2D (vectors, bed b(x, y), slope gravity along x): as build1."""
    J = Jet2(("phi", "h", "s", "vx", "vy", "ux", "uy"))
    Dx, Dy = J.Dx, J.Dy
    grad = lambda f: (Dx(f), Dy(f))                                      # noqa: E731
    div = lambda a: Dx(a[0]) + Dy(a[1])                                  # noqa: E731
    phi, h, s, Phi, beta, b = (J[n] for n in ("phi", "h", "s", "Phi", "beta", "b"))
    v, u = (J["vx"], J["vy"]), (J["ux"], J["uy"])
    m, na, eta = phi * h, (1 - phi) * s, b + s
    q = tuple((1 - phi) * (u[a] - v[a]) for a in range(2))
    gb = grad(b)
    Aq, divq = dot(q, gb), div(q)
    A, S = (Aq, Phi + divq) if pm == 2 else (sp.Integer(0), Phi)
    Psh, psb, Pi, peb, bD = _pressures(phi, h, s, beta, A, S)
    speed = sp.sqrt(dot(v, v))
    ge, gP, gPi = grad(eta), grad(Psh), grad(Pi)
    G = (g_s, sp.Integer(0))
    t = {"phi": -dot(v, grad(phi)) - phi * Phi, "h": -div((h * v[0], h * v[1])) + h * Phi}
    t["s"] = (-div((na * u[0], na * u[1])) + s * t["phi"]) / (1 - phi)
    for a, c in enumerate("xy"):
        tang = (1 - phi) * (gPi[a] + peb * gb[a])
        drag = beta * s * (u[a] - v[a])
        Fs = (rho_s * m * G[a] - rho_f * g_n * phi * s * ge[a] - gP[a] - psb * gb[a] + tang
              - T * v[a] / speed + drag - k * v[a])
        Ff = rho_f * na * G[a] - rho_f * g_n * na * ge[a] - tang - drag
        t["v" + c] = Fs / (rho_s * m) - dot(v, grad(v[a]))
        t["u" + c] = Ff / (rho_f * na) - dot(u, grad(u[a]))
    v2, u2 = dot(v, v), dot(u, u)
    E = (rho_s * m * v2 / 2 + rho_f * na * u2 / 2 + rho_s * g_n * m * (b + h / 2)
         + rho_f * g_n * na * (b + s / 2) - (rho_s * m + rho_f * na) * g_s * x + m * e)
    F = tuple(v[a] * (rho_s * m * v2 / 2 + rho_s * g_n * m * (b + h) + m * e)
              + u[a] * (rho_f * na * u2 / 2 + rho_f * g_n * eta * na)
              - g_s * x * (rho_s * m * v[a] + rho_f * na * u[a]) + q[a] * Pi for a in range(2))
    Et = (sum(sp.diff(E, J[f]) * t[f] for f in J.fields)
          + sp.diff(E, e) * peq / phi ** 2 * t["phi"])
    du = (u[0] - v[0], u[1] - v[1])
    terms, p_s = _R_terms(pm, phi, h, s, beta, Phi, Pi, Psh, bD, A, S, Aq, divq, dot(du, du),
                          -T * speed, v2)
    return dict(J=J, E=E, F=F, terms=terms, lhs=Et + Dx(F[0]) + Dy(F[1]))


def _residual(M, drop=()):
    return M["lhs"] - sum(val for key, val in M["terms"].items() if key not in drop)


@pytest.mark.parametrize("pm", [2, 1], ids=["II", "I"])
def test_identity_exact_1d(pm):
    """1D: d_t E + d_x F - R is exactly 0 (rational function with zero numerator)."""
    assert numerator_of(_residual(build1(pm))) == 0


@pytest.mark.parametrize("pm", [2, 1], ids=["II", "I"])
def test_identity_exact_2d(pm):
    """2D: d_t E + d_x F_x + d_y F_y - R is exactly 0."""
    assert numerator_of(_residual(build2(pm))) == 0


# ------------------------------------------------------------------------------------------
# negative controls: the check is sensitive to each term

@pytest.mark.parametrize("pm,drop", [(2, "Dn"), (2, "drag"), (1, "XI"), (2, "dil"),
                                     (1, "Dn"), (2, "coulomb")])
def test_negative_controls_drop_1d(pm, drop):
    """Dropping one term of R leaves a nonzero residual, equal to the dropped term."""
    M = build1(pm)
    e1d.assert_dropped_term(_residual(M, (drop,)), sp.sympify(M["terms"][drop]), 11)


@pytest.mark.parametrize("pm,drop", [(2, "Dn"), (2, "drag"), (1, "XI"), (2, "dil")])
def test_negative_controls_drop_2d(pm, drop):
    M = build2(pm)
    e1d.assert_dropped_term(_residual(M, (drop,)), sp.sympify(M["terms"][drop]), 12,
                            e2d._rational_point)


def test_drag_thickness_must_match():
    """beta h_m (u - v) in the momentum equations with beta s |u - v|^2 in R leaves a nonzero
    residual; beta h_m in both closes as well (the energy does not fix the drag thickness,
    §11.5), and buoyancy over h_m instead of s breaks the identity."""
    for variant in [dict(drag_mom="h", drag_R="s"), dict(drag_mom="s", drag_R="h"),
                    dict(buoy="h")]:
        res = _residual(build1(2, **variant))
        assert e1d._at(res, e1d._rational_point(res.free_symbols, 13)) != 0, variant
    assert numerator_of(_residual(build1(2, drag_mom="h", drag_R="h"))) == 0


# ------------------------------------------------------------------------------------------
# Model (II) + closure (C): the dilatancy power of the h_f < 0 form of (4.56)

def test_closure_c_dilatancy_power_symbolic():
    """With Phi from the h_f < 0 form of (4.56) (§11.3), (p_s - p_eq_c) h_m Phi equals
    -h_m Phi^2 / (K_p gamma_dot) identically (Models (II) and (I)); each other term of R is a
    nonpositive product (D_n a sum of squares), so R <= 0."""
    phi, h, s, beta, Kp, gd = sp.symbols("phi h s beta K_p gd", positive=True)
    A, divq = sp.symbols("A divq", real=True)           # A = q.grad b, divq = div q
    bD = beta / (1 - phi) ** 2
    Psh = phi * g_n * (rho_s * h ** 2 - rho_f * s ** 2) / 2
    for pm in (2, 1):
        Ab, dq = (A, divq) if pm == 2 else (0, 0)
        # (4.56), h_f < 0, as printed in §11.3 ((u - v).grad b = A / (1 - phi))
        rhs = Kp * gd * (peq - Psh / h - beta / (1 - phi) * (
            s ** 3 * dq / (3 * h * (1 - phi)) - s ** 2 * (Ab / (1 - phi)) / (2 * h)))
        Phi = rhs / (1 + beta * Kp * gd * s ** 3 / (3 * h * (1 - phi) ** 2))
        S = Phi + dq
        Pi = bD * (s ** 2 * Ab / 2 - S * s ** 3 / 3)
        p_s = (Psh - Pi) / h
        assert numerator_of((p_s - peq) * h * Phi + h * Phi ** 2 / (Kp * gd)) == 0
        # ... and it is (4.55) with the column mean p_s: Phi = K_p gd (p_eq_c - p_s)
        assert numerator_of(Phi - Kp * gd * (peq - p_s)) == 0
    # D_n of Model (II) is beta_D s times a sum of squares
    a, S_ = sp.symbols("a S", real=True)
    Dn = bD * s * ((a - S_ * s / 2) ** 2 + (S_ * s) ** 2 / 12)
    assert sp.expand(Dn - bD * s * (a ** 2 - a * S_ * s + S_ ** 2 * s ** 2 / 3)) == 0


# ------------------------------------------------------------------------------------------
# continuity at h_f = 0 and the dry limit s = 0

def _jet_sub(J, frm, to):
    """Replace every jet of field frm by the same jet of field to (or by 0 if to is None)."""
    if isinstance(J, Jet):
        return {a: (sp.Integer(0) if to is None else bb) for a, bb in
                zip(J.J[frm], J.J[to] if to else J.J[frm])}
    return {sym: (sp.Integer(0) if to is None else J.J[to][ij]) for ij, sym in J.J[frm].items()}


def _eq(a, b):
    return numerator_of(sp.sympify(a) - sp.sympify(b)) == 0


@pytest.mark.parametrize("pm", [2, 1], ids=["II", "I"])
def test_continuity_at_hf0_1d(pm):
    """At s = h_m, E, F and R of §11.5 are §8's with h_f = 0, u_f = u (either u_I branch);
    E(h_f) is C^1 there: dE/dh_f = rho_f (u^2/2 + g' eta - g_s x) on both sides."""
    M, J = build1(pm), build1(pm)["J"]
    sub = _jet_sub(J, "s", "h")
    hf, uf = sp.Symbol("hf"), sp.Symbol("uf")
    u, phi, h, b = J["u"], J["phi"], J["h"], J["b"]
    for branch in (1, -1):
        S = e1d.build(pm, False, branch)
        sat = {hf: sp.Integer(0), uf: u}
        assert _eq(M["E"].xreplace(sub), S["E"].xreplace(sat))
        assert _eq(M["F"].xreplace(sub), S["F"].xreplace(sat))
        assert _eq(sum(M["terms"].values()).xreplace(sub),
                   sum(S["terms"].values()).xreplace(sat))
    # C^1 in h_f: s = h + h_f/(1 - phi) below, the §8 E above
    Eu = M["E"].xreplace({J["s"]: h + hf / (1 - phi)})
    dEu = sp.diff(Eu, hf).xreplace({hf: 0})
    dEs = sp.diff(e1d.build(pm, False, 1)["E"], hf).xreplace({hf: 0, uf: u})
    slope = rho_f * (u ** 2 / 2 + g_n * (b + h) - g_s * x)
    assert _eq(dEu, slope) and _eq(dEs, slope)
    # the kink of eta: d eta/d h_f is 1/(1 - phi) below, 1 above
    assert _eq(sp.diff(b + h + hf / (1 - phi), hf), 1 / (1 - phi))


@pytest.mark.parametrize("pm", [2, 1], ids=["II", "I"])
def test_continuity_at_hf0_2d(pm):
    """2D: at s = h_m, E, F_x, F_y, R are those of the 2D §8 model with h_f = 0, u_f = u."""
    M = build2(pm)
    J = M["J"]
    sub = _jet_sub(J, "s", "h")
    for branch in (1, -1):
        S = e2d.build(pm, False, branch)
        JS = S["J"]
        sat = {JS["hf"]: sp.Integer(0), JS["ufx"]: JS["ux"], JS["ufy"]: JS["uy"]}
        assert _eq(M["E"].xreplace(sub), S["E"].xreplace(sat))
        for a in range(2):
            assert _eq(M["F"][a].xreplace(sub), S["F"][a].xreplace(sat))
        assert _eq(sum(M["terms"].values()).xreplace(sub),
                   sum(S["terms"].values()).xreplace(sat))


@pytest.mark.parametrize("pm", [2, 1], ids=["II", "I"])
def test_dry_limit_s0(pm):
    """At s = 0 (no pore fluid), E, F, R of §11.5 (any beta) are §8's with rho_f = 0 and
    beta = 0 (limit 4: the dry dilatant layer of density rho_s), in 1D and 2D."""
    for M, S in [(build1(pm), e1d.build(pm, False, 1)), (build2(pm), e2d.build(pm, False, 1))]:
        sub = _jet_sub(M["J"], "s", None)
        dry = {rho_f: sp.Integer(0)}
        dry.update(_jet_sub(S["J"], "beta", None))
        F0 = M["F"] if isinstance(M["F"], tuple) else (M["F"],)
        F1 = S["F"] if isinstance(S["F"], tuple) else (S["F"],)
        assert _eq(M["E"].xreplace(sub), S["E"].xreplace(dry))
        for fa, fb in zip(F0, F1):
            assert _eq(fa.xreplace(sub), fb.xreplace(dry))
        assert _eq(sum(M["terms"].values()).xreplace(sub),
                   sum(S["terms"].values()).xreplace(dry))


# ------------------------------------------------------------------------------------------
# numeric: the package's pointwise functions against §11.3 and §11.5

PARAMS = dict(rho_s=2500.0, rho_f=1000.0, theta_deg=20.0, delta_deg=25.0, K=1.0, K_p=1e-3,
              K_2=0.5, phi_stat=0.6, eta_f=0.01, delta_c=2e-4, d=2e-4, k_visc=0.3)
CLOSURES = ["A52", "A53", "B", "C"]


def _params(closure, pm, **kw):
    return make_params(closure=closure, pressure_model="II" if pm == 2 else "I",
                       **{**PARAMS, **kw})


def _state(rng, frac=None):
    """A random admissible unsaturated state: h_f = -frac (1 - phi) h_m, frac in (0, 1]."""
    phi, h = rng.uniform(0.3, 0.7), rng.uniform(0.05, 1.0)
    frac = rng.uniform(0.0, 1.0) if frac is None else frac
    v = rng.uniform(-2, 2)
    return dict(phi=phi, h=h, hf=-max(frac, 1e-3) * (1 - phi) * h, v=v,
                u=v + rng.normal(0, 1e-2), uf=rng.uniform(-2, 2), A=rng.normal(0, 2e-3),
                divq=rng.normal(0, 1e-2), b=rng.uniform(-1, 1), x=rng.uniform(-3, 3),
                T=rng.uniform(0, 1e4), beta=10 ** rng.uniform(3, 7), V=rng.normal(0, 0.1))


def ref_pressures(P, pm, phi, h, s, A, divq, Phi):
    """§11.3: p^e|b, pbar^e (mean over s), p_s = P_s / h_m, p_s|b, P_s^h, as printed."""
    bD = drag_beta(phi, P) / (1 - phi) ** 2
    A_, S = (A, Phi + divq) if pm == 2 else (0.0, Phi)
    peb = bD * (s * A_ - S * s * s / 2)
    pem = bD * (s * A_ / 2 - S * s * s / 3)
    d, dr = h - s, P.rho_s - P.rho_f
    Psh = P.rho_s * phi * P.g_n * (d * d / 2 + d * s) + dr * phi * P.g_n * s * s / 2
    return dict(p_e_b=peb, p_e_mean=pem, p_s=(Psh - s * pem) / h,
                p_s_b=P.rho_s * phi * P.g_n * d + dr * phi * P.g_n * s - peb, Psh=Psh)


def ref_tan_psi(P, pm, phi, h, s, v, A, divq, ps_b):
    """The closure at the unsaturated pressures: (C) and (B) explicit, (A) the equation that
    its root satisfies at the package's p_s|b."""
    gd = abs(v) / h
    if P.closure == CLOSURE_C:                       # (4.56), h_f < 0 form (§11.3)
        beta = drag_beta(phi, P)
        Psh = ref_pressures(P, pm, phi, h, s, A, divq, 0.0)["Psh"]
        dq, ab = (divq, A / (1 - phi)) if pm == 2 else (0.0, 0.0)   # ab = (u - v).grad b
        rhs = P.K_p * gd * (p_eq_c(phi, P) - Psh / h - beta / (1 - phi) * (
            s ** 3 * dq / (3 * h * (1 - phi)) - s * s * ab / (2 * h)))
        return rhs / (1 + beta * P.K_p * gd * s ** 3 / (3 * h * (1 - phi) ** 2)) / gd
    if P.closure == CLOSURE_B:
        Psh = ref_pressures(P, pm, phi, h, s, A, divq, 0.0)["Psh"]
        return P.K * (phi - phi_eq_c_of_p(Psh / h, P))
    if P.closure == CLOSURE_A52:                     # (4.52), phi_eq clipped at 0
        if ps_b <= 0.0:
            return P.K * phi
        return P.K * (phi - max(P.phi_stat - P.K_2 * P.eta_f * gd / ps_b, 0.0))
    N = P.eta_f * gd / (P.rho_s * gd * gd * P.delta_c ** 2 + max(ps_b, 0.0))   # (4.53)
    phi_eq = P.phi_stat / (1 + math.sqrt(N))
    return P.K * (phi - phi_eq)


def ref_E(P, st, s):
    """§11.5 E with h_f < 0 (h_f^+ = 0)."""
    phi, h, v, u, b, x_ = st["phi"], st["h"], st["v"], st["u"], st["b"], st["x"]
    m, na = phi * h, (1 - phi) * s
    ee = skeleton_energy(phi, P) if P.closure in (CLOSURE_B, CLOSURE_C) else 0.0
    terms = [P.rho_s * m * v * v / 2, P.rho_f * na * u * u / 2,
             P.rho_s * P.g_n * m * (b + h / 2), P.rho_f * P.g_n * na * (b + s / 2),
             -(P.rho_s * m + P.rho_f * na) * P.g_t * x_, m * ee]
    return sum(terms), sum(abs(t) for t in terms)


def ref_R(P, pm, st, s, Phi, p_s):
    """§11.5 R term by term (no exchange term); returns (R, sum |terms|, dilatancy power)."""
    phi, h, v, u, A, divq, beta = (st[n] for n in ("phi", "h", "v", "u", "A", "divq", "beta"))
    peq_ = p_eq_c(phi, P) if P.closure in (CLOSURE_B, CLOSURE_C) else 0.0
    bD = beta / (1 - phi) ** 2
    dil = (p_s - peq_) * h * Phi
    terms = [dil, -st["T"] * abs(v), -beta * s * (u - v) ** 2, -P.k_visc * v * v]
    if pm == 2:
        S = Phi + divq
        terms.append(-bD * s * ((A - S * s / 2) ** 2 + (S * s) ** 2 / 12))
    else:
        terms += [-bD * s ** 3 * Phi ** 2 / 3, bD * s * s * Phi * (A / 2 - s * divq / 3)]
    return sum(terms), sum(abs(t) for t in terms), dil


def _close(a, b, scale, tol=1e-12):
    return abs(a - b) <= tol * scale


@pytest.mark.parametrize("closure", CLOSURES)
@pytest.mark.parametrize("pm", [2, 1], ids=["II", "I"])
def test_package_unsaturated_matches_formulas(closure, pm):
    """closure_state_s's pressures and Phi, energy_density and dissipation_s vs §11.3 and
    §11.5 at 40 random admissible states (h_f in [-(1 - phi) h_m, 0), the fully dry column
    included), relative 1e-12; tan psi of (B), (C) vs the explicit laws (the h_f < 0 (4.56)),
    of (A) vs its implicit law at the returned p_s|b."""
    P = _params(closure, pm)
    rng = np.random.default_rng(zlib.crc32(f"unsat{closure}{pm}".encode()))
    for i in range(40):
        st = _state(rng, frac=1.0 if i == 0 else None)
        phi, h, hf = st["phi"], st["h"], st["hf"]
        s = saturated_thickness(phi, h, hf)
        assert _close(s, max(h + hf / (1 - phi), 0.0), h, 1e-14) and 0.0 <= s < h
        out = closure_state_s(phi, h, s, st["v"], st["A"], st["divq"], P)
        Phi, tan_psi = out[0], out[1]
        ref = ref_pressures(P, pm, phi, h, s, st["A"], st["divq"], Phi)
        pscale = P.rho_s * phi * P.g_n * h + abs(ref["p_e_b"]) + abs(ref["p_e_mean"])
        for j, key in enumerate(("p_e_b", "p_e_mean", "p_s", "p_s_b"), start=2):
            assert _close(out[j], ref[key], pscale), (key, out[j], ref[key])
        gd = abs(st["v"]) / h
        assert _close(Phi, gd * tan_psi, gd * (abs(tan_psi) + 1e-300), 1e-14)
        # (B), (C): explicit; (A): the root's equation at the package's p_s|b, whose
        # round-off (1e-12 of the pressure scale, p_s|b = p^h|b - p^e|b may cancel) is
        # carried through the law
        dp = 0.0 if closure in ("B", "C") else 1e-12 * pscale
        tps = [ref_tan_psi(P, pm, phi, h, s, st["v"], st["A"], st["divq"], out[5] + c * dp)
               for c in (-1, 0, 1)]
        lo, hi = min(tps), max(tps)
        tol = 1e-12 * (abs(tps[1]) + 1e-3 * P.K * phi)
        assert lo - tol <= tan_psi <= hi + tol, (tan_psi, tps)
        E_pkg = energy.energy_density(phi, h, hf, st["v"], st["u"], st["uf"], st["b"], st["x"],
                                      P)
        E_ref, Escale = ref_E(P, st, s)
        assert _close(E_pkg, E_ref, Escale), (E_pkg, E_ref)
        R_pkg = energy.dissipation_s(phi, h, s, st["v"], st["u"], st["u"], st["V"], Phi,
                                     out[4], st["T"], st["beta"], st["A"], st["divq"], P)
        R_ref, Rscale, _ = ref_R(P, pm, st, s, Phi, out[4])
        assert _close(R_pkg, R_ref, Rscale), (R_pkg, R_ref)


@pytest.mark.parametrize("pm", [2, 1], ids=["II", "I"])
def test_package_closure_c_dissipative(pm):
    """Model (II) + (C): at 400 random admissible unsaturated states (the package's closure,
    drag and friction), the dilatancy power is -h_m Phi^2/(K_p gamma_dot) and R <= 0. In
    Model (I) the dilatancy power is the same, while R keeps the unsigned X_I."""
    P = _params("C", pm)
    rng = np.random.default_rng(zlib.crc32(f"unsatC{pm}".encode()))
    n_pos = 0
    for _ in range(400):
        st = _state(rng)
        st["A"], st["divq"] = rng.normal(0, 2e-2), rng.normal(0, 0.1)
        phi, h = st["phi"], st["h"]
        s = saturated_thickness(phi, h, st["hf"])
        Phi, tan_psi, peb, pem, p_s, p_s_b = closure_state_s(phi, h, s, st["v"], st["A"],
                                                             st["divq"], P)
        st["T"], st["beta"] = coulomb_threshold(tan_psi, p_s_b, P), drag_beta(phi, P)
        gd = abs(st["v"]) / h
        R, scale, dil = ref_R(P, pm, st, s, Phi, p_s)
        # p_s = P_s^h/h_m - (s/h_m) pbar^e and p_s - p_eq_c may cancel: round-off relative
        # to the pressure scale times h_m |Phi|
        psc = P.rho_s * phi * P.g_n * h + abs(peb) + abs(pem) + p_eq_c(phi, P)
        dscale = psc * h * abs(Phi) + 1e-300
        assert _close(energy.dilatancy_power(phi, h, Phi, p_s, P), dil, dscale, 1e-14)
        assert _close(dil, -h * Phi ** 2 / (P.K_p * gd), dscale)
        R_pkg = energy.dissipation_s(phi, h, s, st["v"], st["u"], st["u"], st["V"], Phi, p_s,
                                     st["T"], st["beta"], st["A"], st["divq"], P)
        if pm == 2:
            assert R_pkg <= 0.0, st
        n_pos += R_pkg > 0
    if pm == 1:
        assert n_pos > 0, "Model (I) + (C) should show R > 0 at some states (X_I)"


@pytest.mark.parametrize("closure", CLOSURES)
@pytest.mark.parametrize("pm", [2, 1], ids=["II", "I"])
def test_package_saturated_and_dry_ends(closure, pm):
    """closure_state_s(s = h_m) and dissipation_s(s = h_m) are closure_state and dissipation
    bit for bit; at s = 0 (fully dry column) closure_state_s, energy_density and
    dissipation_s (any beta) equal the saturated functions of the dry model (rho_f = 0)."""
    P, Pdry = _params(closure, pm), _params(closure, pm, rho_f=0.0)
    rng = np.random.default_rng(zlib.crc32(f"ends{closure}{pm}".encode()))
    for _ in range(20):
        st = _state(rng)
        phi, h, v, A, dq = st["phi"], st["h"], st["v"], st["A"], st["divq"]
        sat = closure_state(phi, h, v, A, dq, P)
        assert closure_state_s(phi, h, h, v, A, dq, P) == sat
        assert closure_state_s(phi, h, saturated_thickness(phi, h, 0.0), v, A, dq, P) == sat
        args = (v, st["u"], st["uf"], st["V"], sat[0], sat[4], st["T"], st["beta"], A, dq, P)
        assert energy.dissipation_s(phi, h, h, *args) == energy.dissipation(phi, h, *args)
        # fully dry column
        dry = closure_state_s(phi, h, 0.0, v, A, dq, P)
        ref = closure_state(phi, h, v, A, dq, Pdry)
        for a, b in zip(dry, ref):
            assert _close(a, b, abs(b) + 1e-300, 1e-14), (dry, ref)
        hf = -(1 - phi) * h
        E0 = energy.energy_density(phi, h, hf, v, st["u"], st["uf"], st["b"], st["x"], P)
        E1 = energy.energy_density(phi, h, 0.0, v, st["u"], st["uf"], st["b"], st["x"], Pdry)
        assert _close(E0, E1, ref_E(Pdry, st, 0.0)[1], 1e-13)
        R0 = energy.dissipation_s(phi, h, 0.0, v, st["u"], st["u"], st["V"], dry[0], dry[4],
                                  st["T"], st["beta"], A, dq, P)
        R1 = energy.dissipation(phi, h, v, st["u"], st["u"], 0.0, ref[0], ref[4], st["T"], 0.0,
                                A, dq, Pdry)
        assert _close(R0, R1, abs(R1) + st["T"] * abs(v), 1e-13)


@pytest.mark.parametrize("closure", CLOSURES)
@pytest.mark.parametrize("pm", [2, 1], ids=["II", "I"])
def test_package_continuous_as_hf_to_0(closure, pm):
    """As h_f -> 0-, closure_state_s, energy_density and dissipation_s tend to their h_f = 0
    values with a difference O(eps) (h_f = -eps h_m, eps = 1e-6 and 1e-9), and energy_density
    is C^1: both one-sided slopes are rho_f (u^2/2 + g' eta - g_t x)."""
    P = _params(closure, pm)
    rng = np.random.default_rng(zlib.crc32(f"cont{closure}{pm}".encode()))
    for _ in range(20):
        st = _state(rng)
        phi, h, v, u, A, dq = st["phi"], st["h"], st["v"], st["u"], st["A"], st["divq"]
        gd = abs(v) / h
        o0 = closure_state(phi, h, v, A, dq, P)
        E0 = energy.energy_density(phi, h, 0.0, v, u, u, st["b"], st["x"], P)
        R0 = energy.dissipation(phi, h, v, u, u, st["V"], o0[0], o0[4], st["T"], st["beta"],
                                A, dq, P)
        psc = P.rho_s * phi * P.g_n * h + abs(o0[2]) + abs(o0[3])
        scales = [gd * (1 + abs(o0[1])), 1 + abs(o0[1]), psc, psc, psc, psc]
        Rsc = ref_R(P, pm, st, h, o0[0], o0[4])[1]
        for eps in (1e-6, 1e-9):
            hf = -eps * h
            s = saturated_thickness(phi, h, hf)
            o1 = closure_state_s(phi, h, s, v, A, dq, P)
            for a, b, sc in zip(o1, o0, scales):
                assert abs(a - b) <= 1e3 * eps * sc, (eps, o1, o0)
            R1 = energy.dissipation_s(phi, h, s, v, u, u, st["V"], o1[0], o1[4], st["T"],
                                      st["beta"], A, dq, P)
            assert abs(R1 - R0) <= 1e3 * eps * Rsc
        eps = 1e-6 * h
        slope = P.rho_f * (u * u / 2 + P.g_n * (st["b"] + h) - P.g_t * st["x"])
        Em = energy.energy_density(phi, h, -eps, v, u, u, st["b"], st["x"], P)
        Ep = energy.energy_density(phi, h, eps, v, u, u, st["b"], st["x"], P)
        sl_scale = P.rho_f * (u * u / 2 + P.g_n * abs(st["b"] + h) + P.g_t * abs(st["x"]))
        assert abs((E0 - Em) / eps - slope) <= 1e-4 * sl_scale
        assert abs((Ep - E0) / eps - slope) <= 1e-4 * sl_scale
