"""Symbolic check of the 2D energy identity  d_t E + d_x F_x + d_y F_y = R  (docs/model.md,
section "2D energy identity"; docs/model.md §8 generalised to vectors).

As tests/model/test_energy_identity.py, in two space dimensions: the fields are *jet variables*, a
symbol for the value of each field and one for each mixed derivative d_x^i d_y^j (phi,
phi_x, phi_y, phi_xx, phi_xy, ...). The total derivatives D_x, D_y act by the chain rule on
the jets; d_t E is dE/dw * w_t with the time derivatives w_t taken from the 2D model
equations, written here independently of the package (docs/model.md §2, §5 with v.grad,
div, grad):

    unknowns phi, h_m, h_f and the vectors v = (v_x, v_y), u, u_f; bed b(x, y);
    q = (1 - phi)(u - v),  A = q.grad b,  S = Phi + div q  (Model II; Model I: A = 0, S = Phi),
    V = h_m Phi + div(h_m q),  Coulomb force -T v/|v|,  |v| = sqrt(v_x^2 + v_y^2),
    slope gravity g_s along x only.

The residual d_t E + D_x F_x + D_y F_y - R, brought to one fraction, must have the numerator
0 exactly. Arbitrary inputs: Phi(t, x, y), beta(t, x, y), b(x, y), the Coulomb magnitude T
(any friction law), p_eq_c(phi) (through the skeleton energy e, e'(phi) = p_eq_c/phi^2) and
the viscous coefficient k; both upwind branches of u_I.

A second part checks the code's pointwise 2D R -- what numerics/sources/diagnostics._diag_cell
computes: energy.dissipation with the x components, plus diagnostics._dissipation_y, minus
T (|v| - |v_x|) -- against the symbolic R at random states, and its x <-> y symmetry.
"""
import functools
import math
import zlib

import numpy as np
import pytest
import sympy as sp

from dilaflow.model.params import make_params, CLOSURE_B, CLOSURE_C
from dilaflow.model import closure_state, coulomb_threshold, drag_beta, p_eq_c
from dilaflow.model import energy
from dilaflow.numerics.sources.diagnostics import _dissipation_y

import test_energy_identity as e1d          # tests/model is on sys.path (rootdir insertion)
from test_energy_identity import IDS, VARIANTS, _at, assert_dropped_term, numerator_of

ORDER = 3                                   # highest total derivative order of the jets
FULL = ("phi", "h", "hf", "vx", "vy", "ux", "uy", "ufx", "ufy")
SIMP = ("phi", "h", "N", "vx", "vy", "ux", "uy")   # simplified model: N = (1 - phi) h + h_f
AUX = ("Phi", "beta", "b")                  # arbitrary inputs with x- and y-derivatives

rho_s, rho_f, g_n, g_s, k = sp.symbols("rho_s rho_f g_n g_s k", positive=True)
x = sp.Symbol("x")
T = sp.Symbol("T")        # Coulomb magnitude (T = (tan delta_eff)_+ (p_s|b)_+ or any law)
peq = sp.Symbol("p_eq")   # value of p_eq_c(phi), arbitrary law
e = sp.Symbol("e")        # value of the skeleton energy e(phi), e'(phi) = p_eq / phi^2


def _name(f, i, j):
    return f + ("_" + "x" * i + "y" * j if i + j else "")


class Jet2:
    """Jet space of the given fields in (x, y), with the total derivatives D_x, D_y."""

    def __init__(self, fields):
        self.fields = fields
        self.J = {f: {(i, j): sp.Symbol(_name(f, i, j))
                      for i in range(ORDER + 1) for j in range(ORDER + 1 - i)}
                  for f in fields + AUX}

    def __getitem__(self, name):
        return self.J[name][(0, 0)]

    def d(self, name, i, j=0):
        return self.J[name][(i, j)]

    def _D(self, ex, di, dj):
        out = sp.diff(ex, x) if di else sp.Integer(0)
        for js in self.J.values():
            for (i, j), s in js.items():
                if i + j < ORDER and ex.has(s):
                    out += sp.diff(ex, s) * js[(i + di, j + dj)]
        if ex.has(e):   # chain rule through the skeleton energy: D e = e'(phi) D phi
            out += sp.diff(ex, e) * peq / self["phi"] ** 2 * self.d("phi", di, dj)
        return out

    def Dx(self, ex):
        return self._D(ex, 1, 0)

    def Dy(self, ex):
        return self._D(ex, 0, 1)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1]


@functools.lru_cache(maxsize=None)
def build(pm, simplified, branch):
    """E, (F_x, F_y), the R terms and d_t E + div F of one variant.

    pm: 2 = Model (II) (4.16), 1 = Model (I) (4.15); simplified: the two-velocity model;
    branch: +1 for u_I = u_f (V > 0), -1 for u_I = u (V < 0).
    """
    fields = SIMP if simplified else FULL
    J = Jet2(fields)
    Dx, Dy = J.Dx, J.Dy
    grad = lambda s: (Dx(s), Dy(s))                                    # noqa: E731
    div = lambda a: Dx(a[0]) + Dy(a[1])                                # noqa: E731
    phi, h, Phi, beta, b = (J[n] for n in ("phi", "h", "Phi", "beta", "b"))
    v, u = (J["vx"], J["vy"]), (J["ux"], J["uy"])
    if simplified:
        N = J["N"]
        hf, uf = N - (1 - phi) * h, u
    else:
        hf, uf = J["hf"], (J["ufx"], J["ufy"])
    m, n = phi * h, (1 - phi) * h
    eta = b + h + hf
    drho = rho_s - rho_f
    q = tuple((1 - phi) * (u[a] - v[a]) for a in range(2))
    gb = grad(b)
    Aq = dot(q, gb)                                    # q . grad b
    divq = div(q)
    bD = beta / (1 - phi) ** 2
    A, S = (Aq, Phi + divq) if pm == 2 else (sp.Integer(0), Phi)
    Pi = bD * (h ** 2 * A / 2 - S * h ** 3 / 3)        # h * mean p^e
    peb = bD * (h * A - S * h ** 2 / 2)                # basal p^e
    Pst = drho * phi * g_n * h ** 2 / 2                # h * p_s^hydro
    V = h * Phi + div((h * q[0], h * q[1]))            # fluid sucked into the mixture
    speed = sp.sqrt(v[0] ** 2 + v[1] ** 2)             # |v|
    ge, gP, gPi = grad(eta), grad(Pst), grad(Pi)
    G = (g_s, sp.Integer(0))                           # slope gravity along x only
    uI = (uf if branch > 0 else u) if not simplified else None
    t = {"phi": -dot(v, grad(phi)) - phi * Phi,        # (4.6)
         "h": -div((h * v[0], h * v[1])) + h * Phi}
    if simplified:
        t["N"] = -div((N * u[0], N * u[1]))
    else:
        t["hf"] = -div((hf * uf[0], hf * uf[1])) - V
    for a, c in enumerate("xy"):
        tang = (1 - phi) * (gPi[a] + peb * gb[a])      # tangential excess-pressure force
        drag = beta * h * (u[a] - v[a])
        Fs = (rho_s * m * G[a] - rho_f * g_n * m * ge[a] - gP[a] - drho * g_n * m * gb[a]
              + tang - T * v[a] / speed + drag - k * v[a])
        t["v" + c] = Fs / (rho_s * m) - dot(v, grad(v[a]))
        if simplified:
            Ff = rho_f * N * G[a] - rho_f * g_n * N * ge[a] - tang - drag
            t["u" + c] = Ff / (rho_f * N) - dot(u, grad(u[a]))
        else:
            Ff = rho_f * V * uI[a] + rho_f * n * G[a] - rho_f * g_n * n * ge[a] - tang - drag
            t["u" + c] = (Ff - rho_f * u[a] * V) / (rho_f * n) - dot(u, grad(u[a]))
            Fuf = -rho_f * V * uI[a] + rho_f * hf * G[a] - rho_f * g_n * hf * ge[a]
            t["uf" + c] = (Fuf + rho_f * uf[a] * V) / (rho_f * hf) - dot(uf, grad(uf[a]))
    v2, u2, uf2 = dot(v, v), dot(u, u), dot(uf, uf)
    if simplified:
        kin = rho_s * m * v2 / 2 + rho_f * N * u2 / 2
        mass = rho_s * m + rho_f * N
        kinF = [rho_s * m * v2 * v[a] / 2 + rho_f * N * u2 * u[a] / 2 for a in range(2)]
        mom = [rho_s * m * v[a] + rho_f * N * u[a] for a in range(2)]
        vol = [m * v[a] + N * u[a] for a in range(2)]
    else:
        kin = rho_s * m * v2 / 2 + rho_f * n * u2 / 2 + rho_f * hf * uf2 / 2
        mass = rho_s * m + rho_f * n + rho_f * hf
        kinF = [rho_s * m * v2 * v[a] / 2 + rho_f * n * u2 * u[a] / 2
                + rho_f * hf * uf2 * uf[a] / 2 for a in range(2)]
        mom = [rho_s * m * v[a] + rho_f * n * u[a] + rho_f * hf * uf[a] for a in range(2)]
        vol = [m * v[a] + n * u[a] + hf * uf[a] for a in range(2)]
    E = (kin + drho * g_n * m * (b + h / 2) + rho_f * g_n * (eta ** 2 - b ** 2) / 2
         - mass * g_s * x + m * e)
    F = tuple(kinF[a] + v[a] * (drho * g_n * m * (b + h) + m * e) + rho_f * g_n * eta * vol[a]
              - g_s * x * mom[a] + q[a] * Pi for a in range(2))
    Et = sum(sp.diff(E, J[f]) * t[f] for f in fields) + sp.diff(E, e) * peq / phi ** 2 * t["phi"]
    p_s = drho * phi * g_n * h / 2 - Pi / h                            # (4.48), mean
    du2 = dot((u[0] - v[0], u[1] - v[1]), (u[0] - v[0], u[1] - v[1]))
    terms = {"dil": (p_s - peq) * h * Phi,                             # dilatancy power
             "coulomb": -T * speed,                                     # -T |v|
             "drag": -beta * h * du2,                                   # -beta h |u - v|^2
             "visc": -k * v2}
    if pm == 2:
        terms["Dn"] = -bD * h * ((A - S * h / 2) ** 2 + (S * h) ** 2 / 12)
    else:
        terms["Dn"] = -bD * h ** 3 * Phi ** 2 / 3
        terms["XI"] = bD * h ** 2 * Phi * (Aq / 2 - h * divq / 3)
    if not simplified:
        duf2 = dot((u[0] - uf[0], u[1] - uf[1]), (u[0] - uf[0], u[1] - uf[1]))
        terms["exch"] = -rho_f * (branch * V) * duf2 / 2               # -rho_f |V| |u-u_f|^2/2
    lhs = Et + Dx(F[0]) + Dy(F[1])
    return dict(J=J, E=E, F=F, terms=terms, lhs=lhs, V=V, divq=divq, A=Aq, p_s=p_s, Pi=Pi,
                peb=peb, speed=speed, q=q, gb=gb, t=t, Dx=Dx, Dy=Dy)


@pytest.mark.parametrize("variant", VARIANTS, ids=IDS)
def test_identity_exact_2d(variant):
    """d_t E + d_x F_x + d_y F_y - R is exactly 0 (rational function, zero numerator)."""
    M = build(*variant)
    res = M["lhs"] - sum(M["terms"].values())
    assert numerator_of(res) == 0


def _rational_point(symbols, seed):
    """The 1D random rational point, with |v| rational (v = (3c, -4c))."""
    rng = np.random.default_rng(seed)
    subs = e1d._rational_point(symbols, rng)
    c = sp.Rational(int(rng.integers(1, 30)), int(rng.integers(1, 20)))
    subs[sp.Symbol("vx")], subs[sp.Symbol("vy")] = 3 * c, -4 * c
    return subs


def _residual(M, terms=None, lhs=None):
    terms = M["terms"] if terms is None else terms
    return (M["lhs"] if lhs is None else lhs) - sum(terms.values())


@pytest.mark.parametrize("variant,drop", [((2, False, 1), "Dn"), ((2, False, -1), "exch"),
                                          ((1, False, 1), "XI"), ((2, True, 1), "dil"),
                                          ((2, False, 1), "coulomb"), ((1, False, -1), "drag")])
def test_negative_controls_drop(variant, drop):
    """Dropping one term from R leaves a nonzero residual, equal to the dropped term."""
    M = build(*variant)
    res = _residual(M, {key: v for key, v in M["terms"].items() if key != drop})
    assert_dropped_term(res, sp.sympify(M["terms"][drop]), 1, _rational_point)


def _wrong_2d(M, which):
    """R (or F) with one plausible but wrong 2D generalisation; returns the residual."""
    J, terms, F = M["J"], dict(M["terms"]), M["F"]
    vx, vy = J["vx"], J["vy"]
    ux, uy = J["ux"], J["uy"]
    lhs = None
    if which == "coulomb_Tvx":          # 1D dissipation's -T|v_x| without the 2D correction
        terms["coulomb"] = -T * sp.sqrt(vx ** 2)
    elif which == "coulomb_l1":         # -T (|v_x| + |v_y|)
        terms["coulomb"] = -T * (sp.sqrt(vx ** 2) + sp.sqrt(vy ** 2))
    elif which == "drag_x_only":        # tangential drag of the x components only
        terms["drag"] = -J["beta"] * J["h"] * (ux - vx) ** 2
    elif which == "visc_x_only":
        terms["visc"] = -k * vx ** 2
    elif which in ("Dn_Ax_only", "Dn_divq_x_only"):
        # D_n with A = q_x b_x (no q_y b_y) or S = Phi + d_x q_x (no d_y q_y)
        q, gb = M["q"], M["gb"]
        A = q[0] * gb[0] if which == "Dn_Ax_only" else M["A"]
        S = J["Phi"] + (M["Dx"](q[0]) if which == "Dn_divq_x_only" else M["divq"])
        h, bD = J["h"], J["beta"] / (1 - J["phi"]) ** 2
        terms["Dn"] = -bD * h * ((A - S * h / 2) ** 2 + (S * h) ** 2 / 12)
    elif which == "exch_x_only":
        terms["exch"] = -rho_f * M["V"] * (ux - J["ufx"]) ** 2 / 2
    elif which == "Fy_no_qPi":          # F_y without the excess-pressure work q_y Pi
        lhs = M["lhs"] - M["Dy"](M["q"][1] * M["Pi"])
    elif which == "Fy_no_slope":        # F_y without the slope-potential flux -g_s x (mom)_y
        rs = rho_s * J["phi"] * J["h"] * vy + rho_f * (1 - J["phi"]) * J["h"] * uy
        rs += rho_f * J["hf"] * J["ufy"]
        lhs = M["lhs"] + M["Dy"](g_s * x * rs)
    else:
        raise ValueError(which)
    return _residual(M, terms, lhs)


WRONG = [((2, False, 1), "coulomb_Tvx"), ((2, False, 1), "coulomb_l1"),
         ((2, False, -1), "drag_x_only"), ((1, False, 1), "visc_x_only"),
         ((2, False, 1), "Dn_Ax_only"), ((2, False, 1), "Dn_divq_x_only"),
         ((2, False, 1), "exch_x_only"), ((2, False, -1), "Fy_no_qPi"),
         ((1, False, 1), "Fy_no_slope")]


@pytest.mark.parametrize("variant,which", WRONG, ids=[w for _, w in WRONG])
def test_negative_controls_wrong_2d(variant, which):
    """Plausible but wrong 2D generalisations (x components only, l1 Coulomb norm, F_y
    incomplete) leave a nonzero residual: the identity is sensitive to each y term."""
    res = _wrong_2d(build(*variant), which)
    assert _at(res, _rational_point(res.free_symbols, 3)) != 0


def test_wrong_exchange_branch_detected_2d():
    """u_I = u_f paired with |V| = -V breaks the identity (as in 1D)."""
    M = build(2, False, 1)
    terms = dict(M["terms"])
    terms["exch"] = -terms["exch"]
    res = _residual(M, terms)
    assert _at(res, _rational_point(res.free_symbols, 2)) != 0


def test_reduces_to_1d():
    """y-independent fields with v_y = u_y = u_f,y = 0: E, F_x and R are those of
    tests/model/test_energy_identity.py (1D), and F_y = 0."""
    import test_energy_identity as e1d      # the 1D module (tests/ is on sys.path)
    vs = sp.Symbol("v")
    for variant in [(2, False, 1), (1, False, -1), (2, True, 1)]:
        M2, M1 = build(*variant), e1d.build(*variant)
        sub = {}
        for f, js in M2["J"].J.items():
            base = {"vx": "v", "ux": "u", "ufx": "uf"}.get(f, f)
            for (i, j), s in js.items():
                zero = f in ("vy", "uy", "ufy") or j > 0
                sub[s] = sp.Integer(0) if zero else sp.Symbol(base + ("_" + "x" * i if i else ""))
        R2 = sum(M2["terms"].values()).xreplace(sub)
        # 1D Coulomb term -Tsg v with Tsg = T sgn(v) = T |v| / v
        R1 = sum(M1["terms"].values()).xreplace({e1d.Tsg: T * sp.sqrt(vs ** 2) / vs})
        assert sp.expand(R2 - R1) == 0
        assert sp.expand(M2["E"].xreplace(sub) - M1["E"]) == 0
        assert sp.expand(M2["F"][0].xreplace(sub) - M1["F"]) == 0
        assert sp.expand(M2["F"][1].xreplace(sub)) == 0


def _swap_map(J):
    """x <-> y relabelling of the jets: f_{ij} -> f_{ji}, with vector components swapped."""
    pair = {"vx": "vy", "vy": "vx", "ux": "uy", "uy": "ux", "ufx": "ufy", "ufy": "ufx"}
    sub = {}
    for f, js in J.J.items():
        g = pair.get(f, f)
        for (i, j), s in js.items():
            sub[s] = J.J[g][(j, i)]
    return sub


@pytest.mark.parametrize("variant", [(2, False, 1), (1, False, -1), (2, True, 1)],
                         ids=["II", "I", "II-simplified"])
def test_symbolic_xy_symmetry(variant):
    """R is invariant under x <-> y; at g_s = 0, E is invariant and F_x <-> F_y."""
    M = build(*variant)
    sw = _swap_map(M["J"])
    R = sum(M["terms"].values())
    assert sp.expand(R.xreplace(sw) - R) == 0
    E0, Fx0, Fy0 = (sp.sympify(z).subs(g_s, 0) for z in (M["E"], *M["F"]))
    assert sp.expand(E0.xreplace(sw) - E0) == 0
    assert sp.expand(Fx0.xreplace(sw) - Fy0) == 0


# ------------------------------------------------------------------------------------------
# numeric cross-check of the code's 2D R (numerics/sources/diagnostics._diag_cell) against the symbols

STATE = ("phi", "h", "vx", "vy", "ux", "uy", "ufx", "ufy", "phi_x", "phi_y", "h_x", "h_y",
         "vx_x", "vx_y", "vy_x", "vy_y", "ux_x", "ux_y", "uy_x", "uy_y", "b_x", "b_y")
INPUTS = (sp.Symbol("Phi"), sp.Symbol("beta"), T, peq, k, sp.Symbol("hf"), e,
          rho_s, rho_f, g_n, g_s)
DERIVED = ("V", "divq", "A", "p_s", "Pi", "peb")


@functools.lru_cache(maxsize=None)
def lambdified(pm, simplified, branch):
    M = build(pm, simplified, branch)
    J = M["J"]
    args = [sp.Symbol(s) for s in STATE] + list(INPUTS)
    sub = {}
    if simplified:   # N through h_f so that both models take the same inputs; u_f = u
        sub = {J["N"]: sp.Symbol("hf") + (1 - J["phi"]) * J["h"]}
    f = {key: sp.lambdify(args, sp.sympify(val).subs(sub), "math")
         for key, val in M["terms"].items()}
    for key in DERIVED:
        f[key] = sp.lambdify(args, sp.sympify(M[key]).subs(sub), "math")
    return f


PARAMS = dict(rho_s=2500.0, rho_f=1000.0, theta_deg=20.0, delta_deg=25.0, K=1.0, K_p=1e-3,
              K_2=0.5, phi_stat=0.6, eta_f=0.01, delta_c=2e-4, d=2e-4, k_visc=0.3)


def _params(closure, pm, simplified):
    return make_params(closure=closure, pressure_model="II" if pm == 2 else "I",
                       simplified=simplified, **PARAMS)


def _random_state(rng):
    st = dict(phi=rng.uniform(0.3, 0.7), h=rng.uniform(0.05, 1.0),
              vx=rng.uniform(-2, 2), vy=rng.uniform(-2, 2),
              ufx=rng.uniform(-2, 2), ufy=rng.uniform(-2, 2))
    st["ux"] = st["vx"] + rng.normal(0, 1e-2)
    st["uy"] = st["vy"] + rng.normal(0, 1e-2)
    for s in ("phi_x", "phi_y", "h_x", "h_y", "b_x", "b_y"):
        st[s] = rng.normal(0, 0.2)
    for s in ("vx_x", "vx_y", "vy_x", "vy_y", "ux_x", "ux_y", "uy_x", "uy_y"):
        st[s] = rng.normal(0, 1.0)
    return st


def code_R2d(st, V, Phi, p_s, T_, beta, A, divq, P, simplified):
    """What numerics/sources/diagnostics._diag_cell stores in DIAG_R, from the same pointwise calls."""
    ufx, ufy = (st["ux"], st["uy"]) if simplified else (st["ufx"], st["ufy"])
    sp_ = math.hypot(st["vx"], st["vy"])
    R = energy.dissipation(st["phi"], st["h"], st["vx"], st["ux"], ufx, V, Phi, p_s, T_, beta,
                           A, divq, P)
    R += _dissipation_y(st["h"], beta, st["vy"], st["uy"], ufy, V, P)
    return R - T_ * (sp_ - abs(st["vx"]))


def evaluate(st, closure, pm, simplified, P):
    """Package closure at the state, branch by the sign of V; (R_code, terms, extras)."""
    skel = P.closure in (CLOSURE_B, CLOSURE_C)
    rhog = [P.rho_s, P.rho_f, P.g_n, P.g_t]
    for br in (1, -1):
        f = lambdified(pm, simplified, br)
        base = [st[s] for s in STATE] + [0.0, 0.0, 0.0, 0.0, 0.0, 0.4, 0.0] + rhog
        A, divq = f["A"](*base), f["divq"](*base)
        Phi, tan_psi, p_e_b, p_e_m, p_s, p_s_b = closure_state(
            st["phi"], st["h"], math.hypot(st["vx"], st["vy"]), A, divq, P)
        beta = drag_beta(st["phi"], P)
        T_ = coulomb_threshold(tan_psi, p_s_b, P)
        pq = p_eq_c(st["phi"], P) if skel else 0.0
        full = [st[s] for s in STATE] + [Phi, beta, T_, pq, P.k_visc, 0.4, 0.0] + rhog
        V = f["V"](*full)
        if simplified or (V >= 0) == (br > 0):
            break
    terms = {key: f[key](*full) for key in f if key not in DERIVED}
    R_code = code_R2d(st, V, Phi, p_s, T_, beta, A, divq, P, simplified)
    extra = dict(V=V, A=A, divq=divq, Phi=Phi, p_s=p_s, p_e_b=p_e_b, p_e_m=p_e_m, T=T_,
                 beta=beta, f=f, full=full)
    return R_code, terms, extra


@pytest.mark.parametrize("closure", ["A52", "A53", "B", "C"])
@pytest.mark.parametrize("pm,simplified", [(2, False), (1, False), (2, True), (1, True)],
                         ids=["II", "I", "II-simplified", "I-simplified"])
def test_code_2d_dissipation_matches_symbolic(closure, pm, simplified):
    """The code's 2D R (dissipation(x) + _dissipation_y - T(|v| - |v_x|)) and the package's
    pressures vs the symbolic 2D R, 40 random states, relative 1e-10 (w.r.t. sum |terms|)."""
    P = _params(closure, pm, simplified)
    rng = np.random.default_rng(zlib.crc32(f"2d{closure}{pm}{simplified}".encode()))
    n_pos = n_neg = 0
    for _ in range(40):
        st = _random_state(rng)
        R_code, terms, X = evaluate(st, closure, pm, simplified, P)
        n_pos += X["V"] >= 0
        n_neg += X["V"] < 0
        R_sym = sum(terms.values())
        scale = sum(abs(t) for t in terms.values()) + 1e-300
        assert abs(R_code - R_sym) <= 1e-10 * scale, (terms, R_code)
        f, full = X["f"], X["full"]
        assert abs(X["p_s"] - f["p_s"](*full)) <= 1e-10 * (abs(X["p_s"]) + abs(X["p_e_m"]) + 1)
        assert abs(X["p_e_b"] - f["peb"](*full)) <= 1e-10 * (abs(X["p_e_b"]) + 1.0)
        assert abs(X["p_e_m"] - f["Pi"](*full) / st["h"]) <= 1e-10 * (abs(X["p_e_m"]) + 1.0)
    if not simplified:
        assert n_pos > 0 and n_neg > 0, "both exchange branches must be exercised"


def _rotate(st, c, s):
    """The state rotated by the angle with cos c, sin s (vectors, gradients, tensors)."""
    out = dict(st)
    rot = lambda a, b: (c * a - s * b, s * a + c * b)                  # noqa: E731
    for p in ("v", "u", "uf"):
        out[p + "x"], out[p + "y"] = rot(st[p + "x"], st[p + "y"])
    for f in ("phi", "h", "b"):
        out[f + "_x"], out[f + "_y"] = rot(st[f + "_x"], st[f + "_y"])
    for p in ("v", "u"):   # grad of a vector: G' = R G R^T, G[a][d] = d_d p_a
        G = np.array([[st[p + "x_x"], st[p + "x_y"]], [st[p + "y_x"], st[p + "y_y"]]])
        Rm = np.array([[c, -s], [s, c]])
        G2 = Rm @ G @ Rm.T
        out[p + "x_x"], out[p + "x_y"] = G2[0]
        out[p + "y_x"], out[p + "y_y"] = G2[1]
    return out


@pytest.mark.parametrize("closure", ["A52", "C"])
@pytest.mark.parametrize("pm,simplified", [(2, False), (1, False), (2, True)],
                         ids=["II", "I", "II-simplified"])
def test_code_2d_dissipation_xy_symmetry(closure, pm, simplified):
    """A y-only flow gives the R of the x-only flow rotated by 90 degrees (x <-> y), and the
    code's 2D R is invariant under any rotation of the state (isotropy: |v|, |u - v|^2)."""
    P = _params(closure, pm, simplified)
    rng = np.random.default_rng(zlib.crc32(f"sym{closure}{pm}{simplified}".encode()))
    for _ in range(40):
        st = _random_state(rng)
        # x-only flow: no y components, no y-gradients
        for s in ("vy", "uy", "ufy", "phi_y", "h_y", "b_y", "vx_y", "vy_x", "vy_y", "ux_y",
                  "uy_x", "uy_y"):
            st[s] = 0.0
        sty = _rotate(st, 0.0, 1.0)           # (x, y) -> (-y, x): the y-only flow
        sty = {key: (0.0 if abs(val) < 1e-300 else val) for key, val in sty.items()}
        assert sty["vx"] == 0.0 and sty["phi_x"] == 0.0
        Rx, tx, _ = evaluate(st, closure, pm, simplified, P)
        Ry, ty, _ = evaluate(sty, closure, pm, simplified, P)
        scale = sum(abs(t) for t in tx.values()) + 1e-300
        assert abs(Rx - Ry) <= 1e-12 * scale, (Rx, Ry)
        assert abs(sum(tx.values()) - sum(ty.values())) <= 1e-12 * scale
        # rotation by a random angle: the closure inputs A, div q, V, |v| are invariant
        # scalars; R, given the same closure outputs (Phi, p_s, T, beta), is invariant too
        # (the closure's own round-off amplification, e.g. T through p_s|b near
        # fluidization, is not what is tested here)
        a = rng.uniform(0, 2 * math.pi)
        st2 = _random_state(rng)
        R0, t0, X0 = evaluate(st2, closure, pm, simplified, P)
        st3 = _rotate(st2, math.cos(a), math.sin(a))
        _, _, X1 = evaluate(st3, closure, pm, simplified, P)
        for key in ("A", "divq", "V"):
            assert abs(X0[key] - X1[key]) <= 1e-12 * (1.0 + abs(X0[key])), key
        R1 = code_R2d(st3, X0["V"], X0["Phi"], X0["p_s"], X0["T"], X0["beta"], X0["A"],
                      X0["divq"], P, simplified)
        assert abs(R0 - R1) <= 1e-12 * (sum(abs(t) for t in t0.values()) + 1e-300)
