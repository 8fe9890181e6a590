"""Basal Coulomb friction with dilatancy, (4.50) and the threshold T of (4.10b)."""
from dilaflow.jit import kernel


@kernel
def tan_delta_eff(tan_psi, P):
    """(4.50): tan delta_eff = tan delta + tan psi, tan psi = K (phi - phi_eq_c) (A, B)
    or K_p (p_eq_c - p_s) (C)."""
    return P.tan_delta + tan_psi


@kernel
def coulomb_threshold(tan_psi, p_s_b, P):
    """Friction force per unit area T = (tan delta_eff)_+ (p_s|b)_+ (docs/model.md §3).

    The clip of tan delta_eff is [E]: loose states reduce the friction, never reverse it;
    the clip of p_s|b is the paper's fluidization (p_s|b <= 0 => no friction).
    """
    return max(tan_delta_eff(tan_psi, P), 0.0) * max(p_s_b, 0.0)
