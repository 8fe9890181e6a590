"""Symbolic check of the 1D energy identity  d_t E + d_x F = R  (docs/model.md §8).

The fields are *jet variables*: a symbol for the value of each field and one for each of its
x-derivatives (phi, phi_x, phi_xx, ...). The total x-derivative D_x acts by the chain rule on the
jets; d_t E is formed from dE/dw * w_t with the time derivatives w_t substituted from the model
equations (mass, (4.6), momentum (4.10b) and the two fluid equations, written here independently
of the package). The residual d_t E + D_x F - R, brought to one fraction, must have the numerator
0 exactly.

Arbitrary inputs (so every closure (A), (B), (C) is covered): the dilatancy rate Phi(t, x), the
drag coefficient beta(t, x), the bed b(x), the Coulomb force T sgn(v) (any friction law), the
static law p_eq_c(phi) (through the skeleton energy e, e'(phi) = p_eq_c/phi^2) and the bottom
viscous coefficient k. The exchange velocity is upwind: both branches are checked,
u_I = u_f with |V| = V and u_I = u with |V| = -V.

A second part cross-checks the package's pointwise ``energy.dissipation``, ``energy_density`` and
``closure_state`` pressures against these symbolic expressions at random numeric states.
"""
import functools
import math
import zlib

import numpy as np
import pytest
import sympy as sp

from dilaflow.model.params import make_params, CLOSURE_B, CLOSURE_C
from dilaflow.model import (closure_state, coulomb_threshold, drag_beta, p_eq_c,
                              skeleton_energy, energy)

ORDER = 4                                   # highest x-derivative jet kept
FIELDS_FULL = ("phi", "h", "hf", "v", "u", "uf")
FIELDS_SIMP = ("phi", "h", "N", "v", "u")   # simplified model: N = (1 - phi) h + h_f
AUX = ("Phi", "beta", "b")                  # arbitrary inputs with x-derivatives

rho_s, rho_f, g_n, g_s, k = sp.symbols("rho_s rho_f g_n g_s k", positive=True)
x = sp.Symbol("x")
Tsg = sp.Symbol("Tsg")    # T sgn(v): the Coulomb force, any friction law
peq = sp.Symbol("p_eq")   # value of p_eq_c(phi), arbitrary law
e = sp.Symbol("e")        # value of the skeleton energy e(phi), e'(phi) = p_eq / phi^2


def _jets(name):
    return [sp.Symbol(f"{name}_{'x' * j}" if j else name) for j in range(ORDER + 1)]


class Jet:
    """Jet space of the given fields, with the total x-derivative."""

    def __init__(self, fields):
        self.fields = fields
        self.J = {f: _jets(f) for f in fields + AUX}

    def __getitem__(self, name):
        return self.J[name][0]

    def d(self, name, j=1):
        return self.J[name][j]

    def Dx(self, ex):
        out = sp.diff(ex, x)
        for js in self.J.values():
            for j in range(ORDER):
                if ex.has(js[j]):
                    out += sp.diff(ex, js[j]) * js[j + 1]
        if ex.has(e):   # chain rule through the skeleton energy: e_x = e'(phi) phi_x
            out += sp.diff(ex, e) * peq / self["phi"] ** 2 * self.d("phi")
        return out


@functools.lru_cache(maxsize=None)
def build(pm, simplified, branch):
    """E, F, the R terms and the residual of one variant.

    pm: 2 = Model (II) (4.16), 1 = Model (I) (4.15); simplified: the two-velocity model
    (4.33)-(4.34); branch: +1 for u_I = u_f (V > 0), -1 for u_I = u (V < 0).
    """
    fields = FIELDS_SIMP if simplified else FIELDS_FULL
    J = Jet(fields)
    Dx = J.Dx
    phi, h, v, u, Phi, beta, b = (J[n] for n in ("phi", "h", "v", "u", "Phi", "beta", "b"))
    bx = J.d("b")
    if simplified:
        N = J["N"]
        hf, uf = N - (1 - phi) * h, u
    else:
        hf, uf = J["hf"], J["uf"]
    m, n = phi * h, (1 - phi) * h
    eta = b + h + hf
    drho = rho_s - rho_f
    q = (1 - phi) * (u - v)
    qx = Dx(q)
    bD = beta / (1 - phi) ** 2
    # excess pore pressure, parabolic profile: (4.16) Model II, (4.15) Model I
    A, S = (q * bx, Phi + qx) if pm == 2 else (sp.Integer(0), Phi)
    Pi = bD * (h ** 2 * A / 2 - S * h ** 3 / 3)          # h * mean p^e
    peb = bD * (h * A - S * h ** 2 / 2)                  # basal p^e
    Pst = drho * phi * g_n * h ** 2 / 2                  # h * p_s^hydro
    V = h * Phi + Dx(h * q)                              # fluid sucked into the mixture
    etax = Dx(eta)
    tang = (1 - phi) * (Dx(Pi) + peb * bx)               # tangential excess-pressure force
    # solid momentum (4.10b): rho_s m (v_t + v v_x) = Fs
    Fs = (rho_s * m * g_s - rho_f * g_n * m * etax - Dx(Pst) - drho * g_n * m * bx + tang
          - Tsg + beta * h * (u - v) - k * v)
    t = {"phi": -v * J.d("phi") - phi * Phi,             # (4.6)
         "h": -Dx(h * v) + h * Phi,
         "v": Fs / (rho_s * m) - v * J.d("v")}
    if simplified:
        t["N"] = -Dx(N * u)
        Ff = rho_f * N * g_s - rho_f * g_n * N * etax - tang - beta * h * (u - v)
        t["u"] = Ff / (rho_f * N) - u * J.d("u")
    else:
        uI = uf if branch > 0 else u
        t["hf"] = -Dx(hf * uf) - V
        Ff = (rho_f * V * uI + rho_f * n * g_s - rho_f * g_n * n * etax - tang
              - beta * h * (u - v))
        t["u"] = (Ff - rho_f * u * V) / (rho_f * n) - u * J.d("u")
        Fuf = -rho_f * V * uI + rho_f * hf * g_s - rho_f * g_n * hf * etax
        t["uf"] = (Fuf + rho_f * uf * V) / (rho_f * hf) - uf * J.d("uf")
    if simplified:
        kin = rho_s * m * v ** 2 / 2 + rho_f * N * u ** 2 / 2
        kinF = rho_s * m * v ** 3 / 2 + rho_f * N * u ** 3 / 2
        mom, vol, mass = rho_s * m * v + rho_f * N * u, m * v + N * u, rho_s * m + rho_f * N
    else:
        kin = rho_s * m * v ** 2 / 2 + rho_f * n * u ** 2 / 2 + rho_f * hf * uf ** 2 / 2
        kinF = rho_s * m * v ** 3 / 2 + rho_f * n * u ** 3 / 2 + rho_f * hf * uf ** 3 / 2
        mom = rho_s * m * v + rho_f * n * u + rho_f * hf * uf
        vol = m * v + n * u + hf * uf
        mass = rho_s * m + rho_f * n + rho_f * hf
    E = (kin + drho * g_n * m * (b + h / 2) + rho_f * g_n * (eta ** 2 - b ** 2) / 2
         - mass * g_s * x + m * e)
    F = (kinF + v * (drho * g_n * m * (b + h) + m * e) + rho_f * g_n * eta * vol
         - g_s * x * mom + q * Pi)
    Et = sum(sp.diff(E, J[f]) * t[f] for f in fields) + sp.diff(E, e) * peq / phi ** 2 * t["phi"]
    p_s = drho * phi * g_n * h / 2 - Pi / h                              # (4.48), mean
    terms = {"dil": (p_s - peq) * h * Phi,                               # dilatancy power
             "coulomb": -Tsg * v,                                         # -T |v|
             "drag": -beta * h * (u - v) ** 2,
             "visc": -k * v ** 2}
    if pm == 2:
        terms["Dn"] = -bD * h * ((A - S * h / 2) ** 2 + (S * h) ** 2 / 12)
    else:
        terms["Dn"] = -bD * h ** 3 * Phi ** 2 / 3
        terms["XI"] = bD * h ** 2 * Phi * (q * bx / 2 - h * qx / 3)
    if not simplified:
        terms["exch"] = -rho_f * (branch * V) * (u - uf) ** 2 / 2     # -rho_f |V| (u-u_f)^2/2
    lhs = Et + Dx(F)
    # A passed to the package is always q d_x b (Model I ignores it in p^e, not in X_I)
    return dict(J=J, E=E, F=F, terms=terms, lhs=lhs, V=V, qx=qx, A=q * bx, p_s=p_s, Pi=Pi,
                peb=peb)


def numerator_of(ex):
    num, _den = sp.fraction(sp.together(ex))
    return sp.expand(num)


VARIANTS = [(2, False, 1), (2, False, -1), (1, False, 1), (1, False, -1), (2, True, 1),
            (1, True, 1)]
IDS = ["II-uI=uf", "II-uI=u", "I-uI=uf", "I-uI=u", "II-simplified", "I-simplified"]


@pytest.mark.parametrize("variant", VARIANTS, ids=IDS)
def test_identity_exact(variant):
    """d_t E + d_x F - R is exactly 0 (rational function with zero numerator)."""
    M = build(*variant)
    res = M["lhs"] - sum(M["terms"].values())
    assert numerator_of(res) == 0


def _rational_point(symbols, seed):
    """A random rational point (phi in (0, 1), the others nonzero rationals); seed may be a
    numpy Generator (np.random.default_rng returns it unchanged), drawn on from here."""
    rng = np.random.default_rng(seed)
    subs = {}
    for s in sorted(symbols, key=str):
        if s.name == "phi":
            subs[s] = sp.Rational(int(rng.integers(10, 90)), 100)
        else:
            subs[s] = sp.Rational(int(rng.integers(-99, 99)) or 7, int(rng.integers(1, 20)))
    return subs


def _at(ex, subs):
    return sp.nsimplify(sp.sympify(ex).xreplace(subs))


def assert_dropped_term(res, term, seed, point=_rational_point):
    """res, the residual with one term of R left out, is nonzero at a rational point and
    equal to that term there."""
    pt = point(res.free_symbols | term.free_symbols, seed)
    val = _at(res, pt)
    assert val != 0
    assert val == _at(term, pt)      # ... and it is exactly the dropped term there


@pytest.mark.parametrize("variant,drop", [((2, False, 1), "Dn"), ((2, False, 1), "exch"),
                                          ((2, False, -1), "exch"), ((1, False, 1), "XI"),
                                          ((1, False, -1), "Dn"), ((2, True, 1), "Dn"),
                                          ((2, False, 1), "dil")])
def test_negative_controls(variant, drop):
    """Dropping one term from R leaves a nonzero residual: the check is sensitive to it."""
    M = build(*variant)
    res = M["lhs"] - sum(v for key, v in M["terms"].items() if key != drop)
    assert_dropped_term(res, sp.sympify(M["terms"][drop]), 1)


def test_wrong_exchange_branch_detected():
    """u_I = u_f paired with |V| = -V (a fixed one-sided u_I used for V < 0) breaks the identity."""
    M = build(2, False, 1)
    terms = dict(M["terms"])
    terms["exch"] = -terms["exch"]
    res = M["lhs"] - sum(terms.values())
    assert _at(res, _rational_point(res.free_symbols, 2)) != 0


# ------------------------------------------------------------------------------------------
# numeric cross-check of the package's pointwise energy code against the symbolic terms

STATE_SYMS = ("phi", "h", "v", "u", "uf", "phi_x", "h_x", "v_x", "u_x", "b_x")


@functools.lru_cache(maxsize=None)
def lambdified(pm, simplified, branch):
    M = build(pm, simplified, branch)
    J = M["J"]
    names = list(STATE_SYMS)
    if simplified:
        names = [s for s in names if s != "uf"]
    syms = [sp.Symbol(s) for s in names]
    extra = [J["Phi"], J["beta"], Tsg, peq, k, J["b"], x, sp.Symbol("hf"), e,
             rho_s, rho_f, g_n, g_s]
    uf_sym = sp.Symbol("uf")
    args = syms + extra
    hf_expr = sp.Symbol("hf")
    sub = {}
    if simplified:   # express N through h_f so that both models take the same inputs
        sub = {J["N"]: hf_expr + (1 - J["phi"]) * J["h"], uf_sym: J["u"]}
    f = {key: sp.lambdify(args, sp.sympify(val).subs(sub), "math")
         for key, val in M["terms"].items()}
    for key in ("V", "qx", "A", "p_s", "Pi", "peb", "E"):
        f[key] = sp.lambdify(args, sp.sympify(M[key]).subs(sub), "math")
    return f, names


PARAMS = dict(rho_s=2500.0, rho_f=1000.0, theta_deg=20.0, delta_deg=25.0, K=1.0, K_p=1e-3,
              K_2=0.5, phi_stat=0.6, eta_f=0.01, delta_c=2e-4, d=2e-4, k_visc=0.3)


@pytest.mark.parametrize("closure", ["A52", "A53", "B", "C"])
@pytest.mark.parametrize("pm,simplified", [(2, False), (1, False), (2, True)])
def test_package_dissipation_matches_symbolic(closure, pm, simplified):
    """energy.dissipation, energy_density and closure_state's pressures vs the symbolic
    expressions, 40 random states each, relative tolerance 1e-10 (w.r.t. the sum of |terms|)."""
    P = make_params(closure=closure, pressure_model="II" if pm == 2 else "I",
                    simplified=simplified, **PARAMS)
    rng = np.random.default_rng(zlib.crc32(f"{closure}{pm}{simplified}".encode()))
    skel = P.closure in (CLOSURE_B, CLOSURE_C)
    n_pos = n_neg = 0
    for _ in range(40):
        st = dict(phi=rng.uniform(0.3, 0.7), h=rng.uniform(0.05, 1.0), v=rng.uniform(-2, 2),
                  u=None, uf=rng.uniform(-2, 2), phi_x=rng.normal(0, 0.2),
                  h_x=rng.normal(0, 0.2), v_x=rng.normal(0, 1.0), u_x=rng.normal(0, 1.0),
                  b_x=rng.normal(0, 0.2))
        st["u"] = st["v"] + rng.normal(0, 1e-2)
        branch = None
        for br in (1, -1):
            f, names = lambdified(pm, simplified, br)
            vals = [st[s] for s in names]
            rhog = [P.rho_s, P.rho_f, P.g_n, P.g_t]
            base = vals + [0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 1.7, 0.4, 0.0] + rhog
            qx, A, V = f["qx"](*base), f["A"](*base), f["V"](*base)
            # the package's closure and pressures at this state
            Phi, tan_psi, p_e_b, p_e_m, p_s, p_s_b = closure_state(
                st["phi"], st["h"], st["v"], A, qx, P)
            beta = drag_beta(st["phi"], P)
            T = coulomb_threshold(tan_psi, p_s_b, P)
            pq = p_eq_c(st["phi"], P) if skel else 0.0
            ee = skeleton_energy(st["phi"], P) if skel else 0.0
            full = vals + [Phi, beta, T * math.copysign(1.0, st["v"]), pq, P.k_visc,
                           0.3, 1.7, 0.4, ee] + rhog
            Vn = f["V"](*full)
            if simplified or (Vn >= 0) == (br > 0):
                branch = br
                break
        assert branch is not None
        n_pos += Vn >= 0
        n_neg += Vn < 0
        terms = {key: f[key](*full) for key in f if key not in
                 ("V", "qx", "A", "p_s", "Pi", "peb", "E")}
        R_sym = sum(terms.values())
        scale = sum(abs(t) for t in terms.values()) + 1e-300
        uf = st["u"] if simplified else st["uf"]
        R_pkg = energy.dissipation(st["phi"], st["h"], st["v"], st["u"], uf, Vn, Phi, p_s, T,
                                   beta, A, qx, P)
        assert abs(R_pkg - R_sym) <= 1e-10 * scale, (terms, R_pkg)
        # pressures (4.48), (4.15)/(4.16) as used by the package
        ps_sym = f["p_s"](*full)
        assert abs(p_s - ps_sym) <= 1e-10 * (abs(ps_sym) + abs(p_e_m) + 1.0)
        peb_sym = f["peb"](*full)
        assert abs(p_e_b - peb_sym) <= 1e-10 * (abs(peb_sym) + 1.0)
        assert abs(p_e_m - f["Pi"](*full) / st["h"]) <= 1e-10 * (abs(p_e_m) + 1.0)
        # energy density (skeleton energy value from the package, checked in test_physics)
        E_sym = f["E"](*full)
        E_pkg = energy.energy_density(st["phi"], st["h"], 0.4, st["v"], st["u"], uf, 0.3,
                                      1.7, P)
        assert abs(E_pkg - E_sym) <= 1e-12 * (abs(E_sym) + 1e4)
    if not simplified:
        assert n_pos > 0 and n_neg > 0, "both exchange branches must be exercised"
