"""Dilatancy closures (A) (4.52), (A) (4.53), (B) (4.54), (C) (4.55)-(4.56).

:func:`closure_state` (:func:`closure_state_s`) is the one entry point; tan psi = Phi /
gamma_dot is defined also at rest. The model variant (I or II) enters only through the
affine coefficients of :func:`dilaflow.model.pressure.excess_pressure_coeffs`:

    p_s|b = pb0 + Cb Phi,  pb0 = (rho_s - rho_f) phi g' h_m - eb0,  Cb = -eb1 >= 0   (4.48)
    p_s   = ps0 + Cm Phi,  ps0 = p_s^hydro - em0,                   Cm = -em1 >= 0   (4.48)
"""
import math


from dilaflow.jit import kernel
from dilaflow.model.params import CLOSURE_A52, CLOSURE_A53, CLOSURE_B, CLOSURE_C, CLOSURE_NONE
from dilaflow.model.laws import p_eq_c, phi_eq_c_of_p, drag_beta
from dilaflow.model.pressure import (shear_rate, excess_pressure_coeffs, p_s_hydro,
                                     p_s_hydro_col, p_s_hydro_base)


@kernel
def _positive_root(a, c):
    """Positive root of p^2 - a p - c = 0 (c > 0), cancellation-free and overflow-safe.

    a >= 0: p = (a + s)/2; a < 0: p = 2c/(s - a) (= 2c/(s + |a|)), s = hypot(a, 2 sqrt(c)).
    Neither form subtracts nearly equal numbers.
    """
    s = math.hypot(a, 2.0 * math.sqrt(c))
    if a >= 0.0:
        return 0.5 * (a + s)
    return 2.0 * c / (s - a)


@kernel
def _tan_psi_a52(phi, gd, pb0, Cb, P):
    """(4.51) with (4.52): Phi = K gd (phi - phi_eq), phi_eq = phi_stat - K_2 eta_f gd / p,
    p = p_s|b = pb0 + Cb Phi (Cb >= 0).

    For p > 0, f(p) = (p - pb0)/Cb - K gd (phi - phi_stat) - K K_2 eta_f gd^2 / p is strictly
    increasing from -inf to +inf, so the root is unique [R]; multiplying by Cb p gives
    p^2 - a p - c = 0, a = pb0 + Cb K gd (phi - phi_stat), c = Cb K K_2 eta_f gd^2 > 0, whose
    roots have opposite signs: p is the positive one. tan psi is then formed as
    K (phi - phi_eq) from p (no subtraction p - pb0, exact also for tiny Cb).
    phi_eq is clipped at 0 [C] (a volume fraction; continuous as Cb -> 0, where p = pb0 and
    p <= 0 gives phi_eq = 0); the clipped equation is still monotone and its unique root is
    the unclipped one when phi_eq >= 0 there, else Phi = K gd phi.
    Returns tan psi = Phi / gd.
    """
    if gd <= 0.0:
        return P.K * (phi - P.phi_stat)
    kap = P.K_2 * P.eta_f * gd                  # phi_stat - phi_eq = kap / p
    if kap <= 0.0 or P.K == 0.0:
        return P.K * (phi - P.phi_stat)        # (4.52) without rate dependence (or K = 0)
    if Cb <= 0.0:
        p = pb0                                 # no pore-pressure feedback: explicit (4.52)
    else:
        a = pb0 + Cb * P.K * gd * (phi - P.phi_stat)
        p = _positive_root(a, Cb * P.K * kap * gd)
    if p <= 0.0:
        return P.K * phi                        # phi_eq clipped at 0: loosest state
    return P.K * (phi - max(P.phi_stat - kap / p, 0.0))


@kernel
def _phi_eq_a53(gd, p, P):
    """(4.53): phi_eq = phi_stat / (1 + sqrt(N)), N = eta_f gd / (rho_s gd^2 delta_c^2 + p_+)."""
    den = P.rho_s * gd * gd * P.delta_c * P.delta_c + max(p, 0.0)
    if den <= 0.0:
        return 0.0
    return P.phi_stat / (1.0 + math.sqrt(P.eta_f * gd / den))


@kernel(inline="always")
def illinois_step(a, fa, b, fb, x, fx, side, to_b):
    """One bracket update of the Illinois (modified regula falsi) iteration on [a, b] at the
    iterate x, f(x) = fx: x replaces b where to_b (fx has the sign of fb), else a; the kept
    end's f is halved where the same end was replaced the step before (side: 1 for b, -1
    for a, 0 at the start). Returns (a, fa, b, fb, side)."""
    if to_b:
        if side == 1:
            fa *= 0.5
        return a, fa, x, fx, 1
    if side == -1:
        fb *= 0.5
    return x, fx, b, fb, -1


@kernel
def _tan_psi_a53(phi, gd, pb0, Cb, P):
    """(4.51) with (4.53), implicit in p_s|b = pb0 + Cb Phi.

    f(Phi) = Phi - K gd (phi - phi_eq(pb0 + Cb Phi)) is increasing (phi_eq increases with p),
    so the root is unique [R]; it lies in [K gd (phi - phi_stat), K gd phi] since
    0 <= phi_eq <= phi_stat. Bracketed Illinois iteration.
    """
    if gd <= 0.0:
        return P.K * (phi - P.phi_stat)
    lo = P.K * gd * (phi - P.phi_stat)
    hi = P.K * gd * phi
    flo = lo - P.K * gd * (phi - _phi_eq_a53(gd, pb0 + Cb * lo, P))
    fhi = hi - P.K * gd * (phi - _phi_eq_a53(gd, pb0 + Cb * hi, P))
    if flo >= 0.0:
        return lo / gd
    if fhi <= 0.0:
        return hi / gd
    side = 0
    x = lo
    for _ in range(200):
        x = (lo * fhi - hi * flo) / (fhi - flo)
        fx = x - P.K * gd * (phi - _phi_eq_a53(gd, pb0 + Cb * x, P))
        if fx == 0.0 or hi - lo <= 1e-15 * (abs(lo) + abs(hi)) + 1e-300:
            break
        lo, flo, hi, fhi, side = illinois_step(lo, flo, hi, fhi, x, fx, side, fx > 0.0)
    return x / gd


@kernel
def closure_state(phi, h_m, v, A, divq, P):
    """Dilatancy rate and pressures of one saturated state (h_f >= 0): closure_state_s with
    s = h_m. Returns (Phi, tan_psi, p_e_b, p_e_mean, p_s, p_s_b)."""
    return closure_state_s(phi, h_m, h_m, v, A, divq, P)


@kernel
def closure_state_s(phi, h_m, s, v, A, divq, P):
    """Dilatancy rate and pressures of one state whose pore fluid fills the lower s <= h_m.

    phi, h_m, v: local solid fraction, grain-column thickness, solid velocity; s: saturated
    thickness (:func:`dilaflow.model.pressure.saturated_thickness`; s = h_m when h_f >= 0);
    A = q . grad b and divq = div q, q = (1 - phi)(u - v) (zero in a uniform layer).
    The Darcy balance acts over s (docs/model.md §11.3):

        p_s|b = p_s^h|b - p^e|b,   p_s = P_s / h_m = P_s^h / h_m - (s / h_m) pbar^e

    with pbar^e the mean over s. Returns (Phi, tan_psi, p_e_b, p_e_mean, p_s, p_s_b).
    """
    gd = shear_rate(v, h_m, P)
    beta = drag_beta(phi, P)
    eb0, eb1, em0, em1 = excess_pressure_coeffs(phi, s, beta, A, divq, P)
    p0 = p_s_hydro_base(phi, h_m, s, P)
    phyd = p_s_hydro_col(phi, h_m, s, P)
    w = 1.0                                     # s / h_m: pbar^e (over s) onto the column
    if s < h_m:
        w = s / h_m if h_m > 0.0 else 0.0
    pb0, Cb = p0 - eb0, -eb1
    ps0, Cm = phyd - w * em0, -w * em1
    cl = P.closure
    if h_m <= P.h_dry or cl == CLOSURE_NONE:
        tan_psi = 0.0
    elif cl == CLOSURE_A52:
        tan_psi = _tan_psi_a52(phi, gd, pb0, Cb, P)
    elif cl == CLOSURE_A53:
        tan_psi = _tan_psi_a53(phi, gd, pb0, Cb, P)
    elif cl == CLOSURE_B:
        tan_psi = P.K * (phi - phi_eq_c_of_p(phyd, P))                    # (4.54)
    else:  # CLOSURE_C: (4.55) with p_s = ps0 + Cm Phi, solved explicitly: (4.56)
        # tan psi = K_p (p_eq_c - p_s) = Phi / gd with (1 + K_p gd Cm) Phi = K_p gd (p_eq_c - ps0)
        tan_psi = P.K_p * (p_eq_c(phi, P) - ps0) / (1.0 + P.K_p * gd * Cm)
    Phi = gd * tan_psi                                                    # (4.51)
    p_e_b = eb0 + eb1 * Phi
    p_e_mean = em0 + em1 * Phi
    return Phi, tan_psi, p_e_b, p_e_mean, phyd - w * p_e_mean, p0 - p_e_b
