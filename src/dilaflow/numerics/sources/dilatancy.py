"""The dilatancy of the source step: the implicit phi update (4.6) of one cell
(docs/sources.md, step 3).
"""
import math


from dilaflow.jit import kernel
from dilaflow.model.closures import closure_state_s, illinois_step
from dilaflow.model.pressure import saturated_thickness

PHI_MAX_LOG = -1e-12        # ln(phi) <= this: phi <= 1 - 1e-12, so n > 0 always
PHI_MIN_LOG = math.log(1e-3)    # where the explicit end of a dilation step is not a state
# the closure can be evaluated at (phi = e^(s - dt Phi) underflows, h_m = m / phi
# overflows), the step's bracket starts at phi = 1e-3 instead (below it the skeleton law
# is frozen: model.laws._PHI_LO)


@kernel
def _g(s, s0, m, tot, v, A, divq, dt, P):
    """Residual of backward Euler for (4.6) in s = ln phi: s - s0 + dt Phi(e^s), h_m = m e^-s,
    the fluid n + h_f = tot kept (h_f = tot - n, its saturated thickness: docs/model.md §11.1)."""
    phi = math.exp(s)
    h = m / phi
    sat = saturated_thickness(phi, h, tot - (h - m))
    return s - s0 + dt * closure_state_s(phi, h, sat, v, A, divq, P)[0]


@kernel
def _root(sa, ga, sb, gb, s0, m, tot, v, A, divq, dt, P):
    """Illinois (regula falsi) root of _g on [sa, sb], ga < 0 < gb (or reversed); stops
    where the bracket has shrunk to round-off or the new iterate repeats the last one to
    within half an ulp (the secant has converged: a further evaluation of _g moves s by
    at most an ulp or two)."""
    side = 0
    s = sa
    sp = math.inf
    for _ in range(100):
        s = (sa * gb - sb * ga) / (gb - ga)
        if abs(sb - sa) <= 4e-16 * (abs(sa) + abs(sb)) + 1e-300:
            break
        if abs(s - sp) <= 1e-16 * abs(s):
            break
        sp = s
        gs = _g(s, s0, m, tot, v, A, divq, dt, P)
        if gs == 0.0:
            break
        sa, ga, sb, gb, side = illinois_step(sa, ga, sb, gb, s, gs, side,
                                             (gs > 0.0) == (gb > 0.0))
    return s


@kernel
def dilatancy_update_f0(m, n, hf, v, A, divq, dt, F0, P):
    """Implicit (4.6): ln phi' = ln phi - dt Phi(phi'), m fixed, h_m' = m / phi', v, A,
    divq frozen, n + h_f kept (docs/sources.md, step 3: the bracket, the bounds
    PHI_MAX_LOG, PHI_MIN_LOG, the non-monotone fallback; "Unsaturated columns"). Returns
    (n', h_f'); n' + h_f' = n + h_f to round-off. F0 is Phi at the input state
    (closure_state_s(m/h, h, s, v, A, divq, P)[0], h = m + n), from the closure the
    caller has already evaluated.
    """
    h = m + n
    if m <= 0.0 or h <= P.h_dry or n <= 0.0:
        return n, hf
    s0 = math.log(m / h)
    if F0 == 0.0 or not math.isfinite(F0):
        return n, hf
    tot = n + hf
    s_e = s0 - dt * F0
    if F0 > 0.0:                                       # dilation: phi decreases
        sa = s_e
        ga = _g(sa, s0, m, tot, v, A, divq, dt, P)
        if not math.isfinite(ga):
            sa = max(s_e, min(PHI_MIN_LOG, s0))
            ga = _g(sa, s0, m, tot, v, A, divq, dt, P)
        if ga >= 0.0:
            s = sa
        else:
            s = _root(sa, ga, s0, dt * F0, s0, m, tot, v, A, divq, dt, P)
    else:                                              # compaction: phi increases
        sb = min(s_e, PHI_MAX_LOG)
        gb = _g(sb, s0, m, tot, v, A, divq, dt, P)
        if gb <= 0.0:
            s = sb
        else:
            s = _root(s0, dt * F0, sb, gb, s0, m, tot, v, A, divq, dt, P)
    n1 = m * math.expm1(-s)
    return n1, tot - n1
