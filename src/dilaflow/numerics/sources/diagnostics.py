"""The diagnostics of the source step: Phi, p_e_base, p_s_base, tan delta_eff, R and V of
the output state (rows DIAG_*), and the rest flags of a diagnostics-only call."""
from numba import prange

from dilaflow.jit import kernel
from dilaflow.model import coulomb_threshold, drag_beta, tan_delta_eff
from dilaflow.model.closures import closure_state_s
from dilaflow.model.energy import dissipation_s
from dilaflow.model.phases import drag_is_rigid, one_fluid_velocity
from dilaflow.numerics.sources.cells import (centred_A_divq, Q_H, Q_PHI, Q_V, Q_U, Q_UF,
    Q_Q, Q_G, Q_BETA, Q_S, cell_primitives, empty, empty_primitives, ncomp, norm2, within,
    ydim)
from dilaflow.numerics.state import COMP, ROW_MV
from dilaflow.numerics.uindex import ONE, ix


NDIAG = 6
DIAG_PHI, DIAG_PE_BASE, DIAG_PS_BASE, DIAG_TAN_DELTA_EFF, DIAG_R, DIAG_V = range(NDIAG)


@kernel(inline="always")
def empty_cross(U, j, i):
    """The cell and its (four) neighbours are empty: every centred difference is 0."""
    return (empty(U, j, i) and empty(U, j, i - ONE) and empty(U, j, i + ONE)
            and (not ydim(U) or (empty(U, j - 1, i) and empty(U, j + 1, i))))


@kernel(inline="always")
def quiet_cross(Q, j, i):
    """No mixture in cell (j, i) (so v = u = q = G = 0 there) and q, G = 0 in its (four)
    neighbours: every input of the diagnostics is that of the empty state (u_f enters
    them only times V = 0), after cells.cell_primitives."""
    if Q[Q_H, j, i] != 0.0:
        return False
    for a in range(2):
        if a == 1 and not ydim(Q):
            break
        dj, di = (0, ONE) if a == 0 else (1, ix(0))
        for r in (Q_Q + a, Q_G + a):
            if Q[r, j - dj, i - di] != 0.0 or Q[r, j + dj, i + di] != 0.0:
                return False
    return True


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _grad_terms(Q, b2, dx, dy, j, i):
    """(A, divq, V - h Phi) of cell (j, i), centred (rows Q_Q, Q_G)."""
    A, divq = centred_A_divq(Q, Q_Q, b2, dx, dy, j, i)
    dG = (Q[Q_G, j, i + ONE] - Q[Q_G, j, i - ONE]) / (2.0 * dx)
    if ydim(Q):
        dG += (Q[Q_G + 1, j + 1, i] - Q[Q_G + 1, j - 1, i]) / (2.0 * dy)
    return A, divq, dG


@kernel
def _dissipation_y(s, beta, vy, uy, ufy, V, P):
    """The y-velocity terms of model.energy.dissipation_s (drag over the saturated
    thickness s, exchange, viscous)."""
    R = 0.0
    if not drag_is_rigid(P):
        R -= beta * s * (uy - vy) ** 2
    if not one_fluid_velocity(P):
        R -= 0.5 * P.rho_f * abs(V) * (uy - ufy) ** 2
    return R - P.k_visc * vy * vy


@kernel
def _diag_values(h, s, phi, beta, vx, vy, ux, uy, ufx, ufy, A, divq, dG, P):
    """(Phi, p_e_base, p_s_base, tan_delta_eff, R, V) of one cell (s: its saturated
    thickness)."""
    sp = norm2(vx, vy)
    Phi, tpsi, peb, pem, ps, psb = closure_state_s(phi, h, s, sp, A, divq, P)
    T = coulomb_threshold(tpsi, psb, P)
    V = h * Phi + dG
    R = dissipation_s(phi, h, s, vx, ux, ufx, V, Phi, ps, T, beta, A, divq, P)
    R += _dissipation_y(s, beta, vy, uy, ufy, V, P)
    R -= T * (sp - abs(vx))                         # Coulomb power T |v|, not T |v_x|
    return Phi, peb, psb, tan_delta_eff(tpsi, P), R, V


@kernel(inline="always")
def _put_diag(diag, j, i, d):
    diag[DIAG_PHI, j, i], diag[DIAG_PE_BASE, j, i], diag[DIAG_PS_BASE, j, i] = d[0], d[1], d[2]
    diag[DIAG_TAN_DELTA_EFF, j, i], diag[DIAG_R, j, i], diag[DIAG_V, j, i] = d[3], d[4], d[5]


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _diag_cell(Q, b2, dx, dy, j, i, P, diag):
    A, divq, dG = _grad_terms(Q, b2, dx, dy, j, i)
    _put_diag(diag, j, i, _diag_values(
        Q[Q_H, j, i], Q[Q_S, j, i], Q[Q_PHI, j, i], Q[Q_BETA, j, i], Q[Q_V, j, i],
        Q[Q_V + 1, j, i],
        Q[Q_U, j, i], Q[Q_U + 1, j, i], Q[Q_UF, j, i], Q[Q_UF + 1, j, i], A, divq, dG, P))


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _p_e_base_cell(Q, b2, dx, dy, j, i, P, diag):
    """Only p_e_base of _diag_cell (the same closure_state_s call)."""
    A, divq = centred_A_divq(Q, Q_Q, b2, dx, dy, j, i)
    sp = norm2(Q[Q_V, j, i], Q[Q_V + 1, j, i])
    diag[DIAG_PE_BASE, j, i] = closure_state_s(Q[Q_PHI, j, i], Q[Q_H, j, i], Q[Q_S, j, i],
                                               sp, A, divq, P)[2]


@kernel(parallel=True)
def diagnostics(U, Q, b2, dx, dy, ng, P, diag, box, full):
    """diag of the state in U (unrelaxed q; first ghosts mapped beforehand), on the box;
    all rows if full, else only p_e_base (the running extremes need it every step, the
    other rows are read at the outputs only: solver2d). An empty cell with empty
    neighbours gets all rows of the empty state (all its centred differences are 0),
    evaluated once."""
    NY, NX = U.shape[1], U.shape[2]
    beta0 = drag_beta(0.0, P)
    d0 = _diag_values(0.0, 0.0, 0.0, beta0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, P)
    j0, j1, i0, i1 = within(box, 0, 0, NY, NX)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            if empty(U, j, i):
                empty_primitives(Q, j, i, beta0)
            else:
                cell_primitives(U, Q, j, i, 0.0, P)
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            if empty_cross(U, j, i) or quiet_cross(Q, j, i):   # all rows even if not full:
                _put_diag(diag, j, i, d0)   # the cell may leave the source box after this
            elif full:
                _diag_cell(Q, b2, dx, dy, j, i, P, diag)
            else:
                _p_e_base_cell(Q, b2, dx, dy, j, i, P, diag)


@kernel   # serial: little work per call (docs/performance.md, "First run")
def rest_flags(U, ng, rest):
    """rest = 1 where both solid momenta are exactly 0 (dt <= 0: diagnostics only)."""
    j0, j1, i0, i1 = within((0, U.shape[1], 0, U.shape[2]), ng, ng, U.shape[1], U.shape[2])
    for j in prange(j0, j1):
        for i in range(i0, i1):
            at_rest = U[ROW_MV, j, i] == 0.0 and (ncomp(U) == 1
                                                    or U[ROW_MV + COMP, j, i] == 0.0)
            rest[j, i] = 1 if at_rest else 0
