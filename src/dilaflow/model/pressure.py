"""Shear rate, excess pore pressure (4.15)/(4.16) and solid pressures (4.48).

An unsaturated column (h_f < 0, docs/model.md §11.3): the Darcy balance acts over its
saturated thickness s <= h_m (:func:`saturated_thickness`, :func:`p_s_hydro_col`,
:func:`p_s_hydro_base`); with h_f >= 0, s = h_m, bit for bit the saturated formulas.

The Darcy normal balance makes p^e parabolic in depth (docs/model.md §4). Both models give
basal and mean values *affine* in the dilatancy rate Phi:

    p^e|b  = eb0 + eb1 Phi,      pbar^e = em0 + em1 Phi

so every closure is written once, against these coefficients; the model variant only
changes the coefficients.
"""

from dilaflow.jit import kernel
from dilaflow.model.params import MODEL_I


@kernel
def shear_rate(v, h_m, P):
    """Mean shear rate (4.18): gamma_dot = |v| / h_m (zero on dry cells)."""
    if h_m <= P.h_dry:
        return 0.0
    return abs(v) / h_m


@kernel
def p_s_hydro(phi, h_m, P):
    """Hydrostatic mean solid pressure (4.54): 1/2 (rho_s - rho_f) phi g cos(theta) h_m."""
    return 0.5 * (P.rho_s - P.rho_f) * phi * P.g_n * h_m


@kernel
def saturated_thickness(phi, h_m, h_f):
    """s = h_m + min(h_f, 0)/(1 - phi) (docs/model.md §11.1): the thickness of the column
    below the water table; s = h_m when h_f >= 0, 0 <= s <= h_m for admissible states
    (h_f >= -(1 - phi) h_m)."""
    if h_f >= 0.0:
        return h_m
    if phi >= 1.0:
        return 0.0
    return min(max(h_m + h_f / (1.0 - phi), 0.0), h_m)


@kernel
def p_s_hydro_col(phi, h_m, s, P):
    """Hydrostatic solid pressure averaged over the grain column, P_s^h / h_m (§11.3):
    P_s^h = rho_s phi g' (d^2/2 + d s) + (rho_s - rho_f) phi g' s^2/2, d = h_m - s,
    i.e. phi g' (rho_s h_m^2 - rho_f s^2)/2. Equals (4.54) at s = h_m."""
    if s >= h_m:
        return p_s_hydro(phi, h_m, P)
    if h_m <= 0.0:
        return 0.0
    return 0.5 * phi * P.g_n * (P.rho_s * h_m * h_m - P.rho_f * s * s) / h_m


@kernel
def p_s_hydro_base(phi, h_m, s, P):
    """Hydrostatic solid pressure at the bed (§11.3): rho_s phi g' d + (rho_s - rho_f) phi g' s
    = phi g' (rho_s h_m - rho_f s); (rho_s - rho_f) phi g' h_m at s = h_m ((4.48))."""
    if s >= h_m:
        return (P.rho_s - P.rho_f) * phi * P.g_n * h_m
    return phi * P.g_n * (P.rho_s * h_m - P.rho_f * s)


@kernel
def no_darcy_pressure(phi, beta, P):
    """True where p^e = 0: no drag (dry, beta = 0), rigid drag (limit 3, q = 0), or no pore
    fluid (phi >= 1, limit 2: the Darcy balance has no fluid to act on)."""
    return P.rigid_drag == 1 or beta <= 0.0 or phi >= 1.0


@kernel
def excess_pressure_coeffs(phi, h_m, beta, A, divq, P):
    """Coefficients (eb0, eb1, em0, em1) of p^e|b and pbar^e as affine maps of Phi.

    h_m is the thickness of the Darcy column: the mixture thickness of a saturated column,
    the saturated thickness s of an unsaturated one (§11.3; pbar^e is then the mean over s).

    A = q . grad b, divq = div q with q = (1 - phi)(u - v); beta_D = beta / (1 - phi)^2.
    Model (II), (4.16): p^e|b = beta_D (h A - S h^2/2), pbar^e = beta_D (h A/2 - S h^2/3),
    S = Phi + div q.  Model (I), (4.15): the same with A = 0 and S = Phi.
    With rigid drag (limit 3, beta -> infinity, q = 0) p^e = 0.
    """
    if no_darcy_pressure(phi, beta, P):
        return 0.0, 0.0, 0.0, 0.0
    bD = beta / ((1.0 - phi) * (1.0 - phi))
    if P.pressure_model == MODEL_I:
        A = 0.0
        divq = 0.0
    h = h_m
    eb0 = bD * (h * A - 0.5 * h * h * divq)
    eb1 = -0.5 * bD * h * h
    em0 = bD * (0.5 * h * A - h * h * divq / 3.0)
    em1 = -bD * h * h / 3.0
    return eb0, eb1, em0, em1
