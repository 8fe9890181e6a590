"""Constitutive laws: the static critical-state law, its skeleton energy, the drag.

docs/model.md §3 and §7 (the laws), §8 and §10 item 3 (the skeleton energy).
"""
import math

import numpy as np

from dilaflow.jit import kernel
from dilaflow.model.params import PEQ_POWER, DRAG_CONSTANT

# 8-point Gauss-Legendre rule on [-1, 1] (composite rule for the skeleton energy)
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_PHI_LO = 1e-3   # below this the law is frozen at its value there (energy only)


@kernel
def p_eq_c(phi, P):
    """Static critical-state pressure p_eq_c(phi) (Pa), increasing [E]: used by (B), (C)."""
    if P.peq_law == PEQ_POWER:
        return P.p_ref * (max(phi, 0.0) / P.phi_ref) ** P.lam   # p(0) = 0 exactly
    return P.p_ref * math.exp((phi - P.phi_ref) / P.lam)      # critical-state line


@kernel
def phi_eq_c_of_p(p, P):
    """Inverse law phi_eq_c(p) of (4.54), clipped to [0, 1] [C] (sign-preserving clip)."""
    if p <= 0.0:
        return 0.0
    if P.peq_law == PEQ_POWER:
        phi = P.phi_ref * (p / P.p_ref) ** (1.0 / P.lam)
    else:
        phi = P.phi_ref + P.lam * math.log(p / P.p_ref)
    return min(max(phi, 0.0), 1.0)


@kernel
def _int_peq_over_s2(a, b, P):
    """Integral of p_eq_c(s)/s^2 from a to b (a, b >= _PHI_LO), composite 8-point
    Gauss-Legendre on a graded partition: each panel [s, s + w] has w <= s/2 (resolves 1/s^2)
    and, for the critical-state line, w <= 2 lambda (resolves the exponential)."""
    lo = min(a, b)
    hi = max(a, b)
    cap = 2.0 * P.lam if P.peq_law != PEQ_POWER else 1.0
    tot = 0.0
    s = lo
    while s < hi:
        s1 = min(s + min(cap, 0.5 * s), hi)
        if s1 <= s:
            break
        c = 0.5 * (s + s1)
        r = 0.5 * (s1 - s)
        for j in range(_GL_X.size):
            t = c + r * _GL_X[j]
            tot += r * _GL_W[j] * p_eq_c(t, P) / (t * t)
        s = s1
    return tot if b >= a else -tot


@kernel
def skeleton_energy(phi, P):
    """Skeleton energy per unit solid volume e(phi), phi^2 e'(phi) = p_eq_c(phi), e(phi_ref) = 0.

    docs/model.md §8 (closures B and C; zero under A). Power law p_ref (phi/phi_ref)^n: closed
    form (n = 1: logarithm). Critical-state line: quadrature (:func:`_int_peq_over_s2`).
    Below phi = 1e-3 the law is frozen at its value there (p_eq_c is negligible anyway):
    e = e(1e-3) + p_eq_c(1e-3) (1/1e-3 - 1/phi).
    """
    if P.peq_law == PEQ_POWER:
        n = P.lam
        c = P.p_ref / P.phi_ref ** n
        x = max(phi, 1e-300)
        if abs(n - 1.0) <= 1e-12:
            return c * math.log(x / P.phi_ref)
        return c / (n - 1.0) * (x ** (n - 1.0) - P.phi_ref ** (n - 1.0))
    if phi >= _PHI_LO:
        return _int_peq_over_s2(P.phi_ref, phi, P)
    e_lo = _int_peq_over_s2(P.phi_ref, _PHI_LO, P)
    return e_lo + p_eq_c(_PHI_LO, P) * (1.0 / _PHI_LO - 1.0 / max(phi, 1e-300))


@kernel
def drag_beta(phi, P):
    """Interphase drag coefficient beta (Pa s / m^2), force per unit volume beta (u - v).

    Kozeny-Carman [C]: beta = kc eta_f phi^2 / (d^2 (1 - phi)); zero without fluid.
    """
    if P.rho_f <= 0.0:
        return 0.0                                   # limit 4: rho_f = 0 gives beta = 0
    if P.drag_law == DRAG_CONSTANT:
        return P.beta_const
    return P.kc * P.eta_f * phi * phi / (P.d * P.d * max(1.0 - phi, 1e-6))
