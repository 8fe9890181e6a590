"""Energy density and the dissipation R term by term, dE/dt + dF/dx = R ((4.41), (4.47);
docs/model.md §8, unsaturated columns §11.5; claims: docs/energy.md). The skeleton energy
m e(phi) (and the p_eq_c term in R) exists under (B) and (C) only.
"""

from dilaflow.jit import kernel
from dilaflow.model.params import CLOSURE_B, CLOSURE_C, MODEL_I
from dilaflow.model.laws import p_eq_c, skeleton_energy
from dilaflow.model.pressure import no_darcy_pressure, saturated_thickness


@kernel
def has_skeleton_energy(P):
    """Closures (B), (C) carry the skeleton energy m e(phi); (A) has p_compr = 0 [E]."""
    return P.closure == CLOSURE_B or P.closure == CLOSURE_C


@kernel
def energy_density(phi, h_m, h_f, v, u, u_f, b, x, P):
    """E per unit bed area (J/m^2), docs/model.md §8, including the slope potential -g_t x.

    h_f < 0 (§11.5): E = rho_s m v^2/2 + rho_f n_a u^2/2 + rho_s g' m (b + h_m/2)
    + rho_f g' n_a (b + s/2) - (rho_s m + rho_f n_a) g_t x + m e(phi), n_a = (1 - phi) s
    (u_f is not read: the missing fluid moves with the pore fluid).
    """
    m = phi * h_m
    if h_f < 0.0:
        s = saturated_thickness(phi, h_m, h_f)
        na = (1.0 - phi) * s
        E = 0.5 * (P.rho_s * m * v * v + P.rho_f * na * u * u)
        E += P.g_n * (P.rho_s * m * (b + 0.5 * h_m) + P.rho_f * na * (b + 0.5 * s))
        E -= (P.rho_s * m + P.rho_f * na) * P.g_t * x
        if has_skeleton_energy(P) and m > 0.0:
            E += m * skeleton_energy(phi, P)
        return E
    n = (1.0 - phi) * h_m
    eta = b + h_m + h_f
    E = 0.5 * (P.rho_s * m * v * v + P.rho_f * n * u * u + P.rho_f * h_f * u_f * u_f)
    E += (P.rho_s - P.rho_f) * P.g_n * m * (b + 0.5 * h_m)
    E += 0.5 * P.rho_f * P.g_n * (eta * eta - b * b)
    E -= (P.rho_s * m + P.rho_f * n + P.rho_f * h_f) * P.g_t * x
    if has_skeleton_energy(P) and m > 0.0:
        E += m * skeleton_energy(phi, P)
    return E


@kernel
def dilatancy_power(phi, h_m, Phi, p_s, P):
    """(p_s - p_eq_c(phi)) h_m Phi; under (C) it equals -h_m Phi^2 / (K_p gamma_dot) <= 0."""
    peq = p_eq_c(phi, P) if has_skeleton_energy(P) else 0.0
    return (p_s - peq) * h_m * Phi


@kernel
def normal_darcy_dissipation(phi, h_m, beta, Phi, A, divq, P):
    """D_n = beta_D int_0^h w^2 dz >= 0: Model (II) beta_D h [(A - S h/2)^2 + (S h)^2/12],
    S = Phi + divq; Model (I) beta_D h^3 Phi^2 / 3."""
    if no_darcy_pressure(phi, beta, P):
        return 0.0
    bD = beta / ((1.0 - phi) * (1.0 - phi))
    h = h_m
    if P.pressure_model == MODEL_I:
        return bD * h * h * h * Phi * Phi / 3.0
    S = Phi + divq
    return bD * h * ((A - 0.5 * S * h) ** 2 + (S * h) ** 2 / 12.0)


@kernel
def model_i_remainder(phi, h_m, beta, Phi, A, divq, P):
    """X_I = beta_D h^2 Phi (A/2 - h divq/3), the unsigned Model (I) remainder (0 in Model II)."""
    if P.pressure_model != MODEL_I or no_darcy_pressure(phi, beta, P):
        return 0.0
    bD = beta / ((1.0 - phi) * (1.0 - phi))
    return bD * h_m * h_m * Phi * (0.5 * A - h_m * divq / 3.0)


@kernel
def dissipation(phi, h_m, v, u, u_f, V, Phi, p_s, T, beta, A, divq, P):
    """R (W/m^2) of one saturated state (h_f >= 0): dissipation_s with s = h_m."""
    return dissipation_s(phi, h_m, h_m, v, u, u_f, V, Phi, p_s, T, beta, A, divq, P)


@kernel
def dissipation_s(phi, h_m, s, v, u, u_f, V, Phi, p_s, T, beta, A, divq, P):
    """R (W/m^2) of one state, the sum of the terms above (u_I upwind), with the drag and
    the Darcy terms over the saturated thickness s (= h_m when h_f >= 0; docs/model.md
    §11.5). p_s is the column mean P_s / h_m (closure_state_s). An unsaturated state has
    u_f = u, so its exchange term is zero."""
    R = dilatancy_power(phi, h_m, Phi, p_s, P)
    R -= T * abs(v)
    if P.rigid_drag == 0:
        R -= beta * s * (u - v) ** 2
    R -= normal_darcy_dissipation(phi, s, beta, Phi, A, divq, P)
    R += model_i_remainder(phi, s, beta, Phi, A, divq, P)
    if P.simplified == 0:
        R -= 0.5 * P.rho_f * abs(V) * (u - u_f) ** 2
    R -= P.k_visc * v * v
    return R
