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

from dilaflow.model.params import make_params, CLOSURE_B, CLOSURE_C
from dilaflow.model import drag_beta, p_eq_c, phi_eq_c_of_p, skeleton_energy, energy
from dilaflow.model.closures import closure_state, closure_state_s
from dilaflow.model.pressure import saturated_thickness

T = e2d.T                                   # 2D Coulomb magnitude


def _pressures(pm, phi, h, s, beta, A, S):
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
def build1(pm, drag_mom="s", drag_R="s"):
    """1D: E, F, R terms, d_t E + d_x F of Model (II) (pm = 2) or (I) (pm = 1).
    drag_mom / drag_R: thickness of the drag in the momentum equations / in R ("s", "h")."""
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
    Psh, psb, Pi, peb, bD = _pressures(pm, phi, h, s, beta, A, S)
    tang = (1 - phi) * (Dx(Pi) + peb * bx)
    dm = s if drag_mom == "s" else h
    Fs = (rho_s * m * g_s - rho_f * g_n * phi * s * Dx(eta) - Dx(Psh) - psb * bx + tang
          - Tsg + beta * dm * (u - v) - k * v)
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
    Psh, psb, Pi, peb, bD = _pressures(pm, phi, h, s, beta, A, S)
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
