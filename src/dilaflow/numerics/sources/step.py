"""The implicit source step, one code for 1D and 2D (docs/sources.md, "Source step";
docs/numerics2d.md §5). The state is U (3 + 3 nd, NY, NX) with nd velocity components; a
1D run is one row (NY = 1, nd = 1; cells), in its compiled time loop through the
serial twin (jit.serial).

    source_step2d(U, b2, dx, dy, dt, ng, P, diag, rest, Q, ls, ...)   2D, parallel loops
    source_step(U, b, dx, dt, ng, P, diag, rest)                       1D state U (6, N)

  1. closure at the input state with the drag-relaxed q (vector), A = q.grad b,
     divq = div q (centred), gamma_dot = |v|/h_m; T; Psi coefficients (input state).
     The drag and the Darcy balance act over the saturated thickness s (cells.Q_S; s =
     h_m where h_f >= 0), the pore fluid is n_a = n + min(h_f, 0) (cells.pore_fluid):
     unsaturated columns, docs/model.md §11, docs/sources.md "Unsaturated columns".
  2. stick/slip decision before any coupling (numerics/sources/stick: active set on the
     stage-A solve with stuck grains held at v = 0, |tau| <= T_static at the end-state
     q'), then the implicit phi update (4.6) of the sliding cells with its exchange
     momentum; T at the dilated state.
  3. stage A: drag + Model (II) stresses, line-implicit (numerics/sources/lines).
  4. stage B: Coulomb friction |tau| <= T jointly with the implicit drag: M_e v_A shrunk
     by T dt along its direction (zero inside the disc): _coulomb_cell.
  5. pore flux G = n_a (u - v) at x- and y-faces, donor-limited (n_a >= 0; h_f of either
     sign), its momentum G u (upwind) and the exchange rho_f (div G) u_I (upwind);
     write-back (pore_flux).
  6. diag at the output state.
First ghosts of every line follow the ghost map of the line (line_layout.ghost_map).
"""

import numpy as np
from numba import prange

from dilaflow.jit import kernel, python_twin, serial
from dilaflow.model import coulomb_threshold, drag_beta, tan_delta_eff
from dilaflow.model.closures import closure_state_s
from dilaflow.model.energy import dissipation_s
from dilaflow.model.pressure import saturated_thickness
from dilaflow.model.phases import (drag_is_rigid, fluid_at_pore_velocity,
    fluid_share_of_grain_impulse, one_fluid_velocity)
from dilaflow.numerics.sources.coupling import stress_coeffs
from dilaflow.numerics.sources.dilatancy import dilatancy_update_f0
from dilaflow.numerics.uindex import ONE, ix
from dilaflow.numerics.sources.cells import (centred_A_divq, Q_H, Q_PHI, Q_V, Q_U, Q_UF, Q_Q,
    Q_G, Q_BETA, Q_ACT, Q_PHI0, Q_T, Q_NF, Q_DIVQ, Q_AQ, Q_STK, Q_CA, Q_CB, Q_CC, Q_CPI, Q_CPB,
    Q_PIP0, Q_PBP0, Q_SG, Q_SLO, Q_SHI, Q_S, Q_SAVE_U, Q_SAVE_Q, SAVE_U, SAVE_Q, EPS_PHASE,
    BOX_MARGIN, NQ, cell_primitives, line_range, ncomp, norm2,
    AX_X, AX_Y, OFF, ON, ONE_ROW, occupied_box, pos, whole_box, within, ydim)
from dilaflow.numerics.reductions2d import released
from dilaflow.numerics.sources.lines import (ST_PASSES, ST_SHEAR_PASSES, ST_SOURCE_BOXES,
    ST_SWITCHES, WHOLE_SOURCE_BOX, active_region)
from dilaflow.numerics.sources.lines import LineScratch, ghost_maps, relative_stage
from dilaflow.numerics.sources.stick import map_phi_parts, stick_set
from dilaflow.numerics.sources.pore_flux import (face_fluxes, limit_faces, map_ghosts,
    map_state_ghosts, write_back)

DIAG_PHI, DIAG_PE_BASE, DIAG_PS_BASE, DIAG_TAN_DELTA_EFF, DIAG_R, DIAG_V = range(6)
NDIAG = 6


@kernel(inline="always")
def empty(U, j, i):
    """No grains, no pore fluid, no upper fluid (exactly)."""
    return U[0, j, i] == 0.0 and U[1, j, i] == 0.0 and U[2, j, i] == 0.0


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


@kernel(inline="always")
def empty_primitives(Q, j, i, beta0):
    """What cells.cell_primitives writes for an empty cell (beta0 =
    drag_beta(0)), without evaluating it."""
    for r in (Q_H, Q_S, Q_PHI, Q_NF, Q_ACT, Q_STK):
        Q[r, j, i] = 0.0
    for a in range(2):
        for r in (Q_V, Q_U, Q_UF, Q_G, Q_Q):
            Q[r + a, j, i] = 0.0
    Q[Q_BETA, j, i] = beta0


@kernel(parallel=True)
def prepare(U, Q, dt, P, box):
    beta0 = drag_beta(0.0, P)
    j0, j1, i0, i1 = within(box, 0, 0, U.shape[1], U.shape[2])
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            if empty(U, j, i):
                empty_primitives(Q, j, i, beta0)
            else:
                cell_primitives(U, Q, j, i, dt, P)


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _grad_terms(Q, b2, dx, dy, j, i):
    """(A, divq, V - h Phi) of cell (j, i), centred (rows Q_Q, Q_G)."""
    A, divq = centred_A_divq(Q, Q_Q, b2, dx, dy, j, i)
    dG = (Q[Q_G, j, i + ONE] - Q[Q_G, j, i - ONE]) / (2.0 * dx)
    if ydim(Q):
        dG += (Q[Q_G + 1, j + 1, i] - Q[Q_G + 1, j - 1, i]) / (2.0 * dy)
    return A, divq, dG


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def cell_coeffs(Q, j, i, P):
    """Psi coefficients of coupling.stress_coeffs (0 where inactive)."""
    if Q[Q_ACT, j, i] <= 0.0:
        a, bb, c, piP, pbP = 0.0, 0.0, 0.0, 0.0, 0.0
    else:
        a, bb, c, piP, pbP = stress_coeffs(Q[Q_PHI, j, i], Q[Q_S, j, i], Q[Q_BETA, j, i],
                                           Q[Q_PHI0, j, i], P)   # Darcy column: s
    Q[Q_CA, j, i], Q[Q_CB, j, i], Q[Q_CC, j, i] = a, bb, c
    Q[Q_CPI, j, i], Q[Q_CPB, j, i] = piP, pbP
    Q[Q_PIP0, j, i], Q[Q_PBP0, j, i] = piP, pbP


@kernel(parallel=True)
def closures(Q, b2, dx, dy, ng, P, box):
    """Step 1 on the interior (of the box): A, divq, Phi (row Q_PHI0), T, Psi
    coefficients."""
    NY, NX = Q.shape[1], Q.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            if Q[Q_H, j, i] <= P.h_dry:            # closure: Phi = 0; T, A, div q never
                Q[Q_PHI0, j, i], Q[Q_T, j, i] = 0.0, 0.0   # read (dry)
                cell_coeffs(Q, j, i, P)
                continue
            A, divq = centred_A_divq(Q, Q_Q, b2, dx, dy, j, i)
            Q[Q_AQ, j, i], Q[Q_DIVQ, j, i] = A, divq
            sp = norm2(Q[Q_V, j, i], Q[Q_V + 1, j, i])
            r = closure_state_s(Q[Q_PHI, j, i], Q[Q_H, j, i], Q[Q_S, j, i], sp, A, divq, P)
            Q[Q_PHI0, j, i], Q[Q_T, j, i] = r[0], coulomb_threshold(r[1], r[5], P)
            cell_coeffs(Q, j, i, P)


@kernel
def ghost_coeffs(Q, ng, GM, P):
    """First ghosts of every line: Phi of the cell they copy (else of the nearest interior
    cell), then their Psi coefficients."""
    NY, NX = Q.shape[1], Q.shape[2]
    for axis in range(2 if ydim(Q) else 1):
        l0, nl, N = line_range(axis, NY, NX, ng)
        for k in range(nl):
            line = l0 + k
            for side in range(2):
                src = int(GM[axis, line, 2 * side])
                g = ng - 1 if side == 0 else N - ng
                near = ng if side == 0 else N - ng - 1
                jg, ig = pos(axis, line, g)
                js, is_ = pos(axis, line, src if src >= 0 else near)
                Q[Q_PHI0, jg, ig] = Q[Q_PHI0, js, is_]
                cell_coeffs(Q, jg, ig, P)


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _dilate(U, Q, dt, j, i, P, again):
    """(4.6) implicit per cell at the input shear rate, n += h_m Phi dt, h_f -= h_m Phi dt,
    and the exchange momentum rho_f (h_m Phi) u_I (upwind on the sign of h_m Phi; u_I = u
    where h_f <= 0, whose u_f is u); then the state rows of Q (h_m, s, phi, beta, coupled
    fluid, velocities) and the friction threshold T at the dilated state, and the
    Phi-parts of stage A scaled to the dilated state's Phi. Nothing but n_a >= 0 limits
    the dilation (docs/sources.md "Unsaturated columns"): a dilating column draws its
    upper fluid and then lowers its water table (h_f < 0), a contracting one raises it.
    Where h_f ends < 0 the fluid rows are written n u, h_f u (cells.pore_fluid). Returns
    1 where the cell turned unsaturated (h_f >= 0 before, < 0 after)."""
    m, n, hf = U[0, j, i], U[1, j, i], U[2, j, i]
    sp = Q[Q_SG, j, i] if again else norm2(Q[Q_V, j, i], Q[Q_V + 1, j, i])
    F0 = Q[Q_PHI0, j, i]                                        # Phi0: the same closure
    phi0, h0, beta0, s0 = Q[Q_PHI, j, i], Q[Q_H, j, i], Q[Q_BETA, j, i], Q[Q_S, j, i]
    if again:                            # a later pass: the shear rate of the last one
        F0 = closure_state_s(phi0, h0, s0, sp, Q[Q_AQ, j, i], Q[Q_DIVQ, j, i], P)[0]
    n1, hf1 = dilatancy_update_f0(m, n, hf, sp, Q[Q_AQ, j, i], Q[Q_DIVQ, j, i], dt, F0, P)
    dn = n1 - n
    if dn == 0.0:
        return 0
    U[1, j, i], U[2, j, i] = n1, hf1
    na1 = n1 + hf1 if hf1 < 0.0 else n1
    for a in range(ncomp(U)):
        o = 3 + 3 * a
        uI = Q[Q_UF + a, j, i] if dn > 0.0 else Q[Q_U + a, j, i]
        U[o + 1, j, i] += dn * uI
        U[o + 2, j, i] -= dn * uI
        if hf1 < 0.0:                        # one pore velocity: rows n u, h_f u
            u1 = (U[o + 1, j, i] + U[o + 2, j, i]) / na1 if na1 > EPS_PHASE * (m + n1) \
                else Q[Q_V + a, j, i]
            U[o + 1, j, i], U[o + 2, j, i] = n1 * u1, hf1 * u1
            Q[Q_U + a, j, i], Q[Q_UF + a, j, i] = u1, u1
        elif not one_fluid_velocity(P):                # (simplified: N u is unchanged)
            Q[Q_U + a, j, i] = U[o + 1, j, i] / n1
            if hf1 > P.h_dry:
                Q[Q_UF + a, j, i] = U[o + 2, j, i] / hf1
    h = m + n1
    phi = m / h
    s = saturated_thickness(phi, h, hf1)
    Q[Q_H, j, i], Q[Q_PHI, j, i], Q[Q_S, j, i] = h, phi, s
    Q[Q_BETA, j, i] = drag_beta(phi, P)
    Q[Q_NF, j, i] = fluid_at_pore_velocity(na1, max(hf1, 0.0), P)
    r = closure_state_s(phi, h, s, sp, Q[Q_AQ, j, i], Q[Q_DIVQ, j, i], P)
    Q[Q_T, j, i] = coulomb_threshold(r[1], r[5], P)
    if again:                       # stage A's Phi-parts at the dilated state's rate
        c = stress_coeffs(phi0, s0, beta0, r[0], P)             # (docs/sources.md step 4)
        Q[Q_CPI, j, i], Q[Q_CPB, j, i] = c[3], c[4]
    else:
        f = r[0] / Q[Q_PHI0, j, i]
        Q[Q_CPI, j, i] *= f
        Q[Q_CPB, j, i] *= f
    return 1 if hf >= 0.0 and hf1 < 0.0 else 0


MEMO_U = (1, 2, 4, 5, 7, 8)             # what _dilate writes: state rows, Q rows
MEMO_Q = (Q_U, Q_U + 1, Q_UF, Q_UF + 1, Q_H, Q_PHI, Q_BETA, Q_NF, Q_T, Q_CPI, Q_CPB, Q_S)
NMEMO = len(MEMO_U) + len(MEMO_Q)


def new_memo(NY, NX):
    """Record of dilatancy_stage (allocated once per solve): what _dilate left in each
    cell, and the cell's stick flag."""
    return np.zeros((NMEMO, NY, NX)), np.zeros((NY, NX))


@kernel(inline="always")
def _replay(U, Q, M, j, i, record):
    """record: M := the cell's _dilate outputs; else the outputs := M."""
    for k in range(len(MEMO_U)):
        if record:
            M[k, j, i] = U[MEMO_U[k], j, i]
        else:
            U[MEMO_U[k], j, i] = M[k, j, i]
    for k in range(len(MEMO_Q)):
        if record:
            M[len(MEMO_U) + k, j, i] = Q[MEMO_Q[k], j, i]
        else:
            Q[MEMO_Q[k], j, i] = M[len(MEMO_U) + k, j, i]


NO_MEMO = (np.zeros((NMEMO, 1, 1)), np.zeros((1, 1)), 0, np.zeros((1, 1), np.int8))


@kernel(parallel=True)
def dilatancy_stage(U, Q, dt, ng, P, box, M, stk, mode, changed, again):
    """_dilate in every sliding cell of the box; mode 0: that only, 1: recorded in (M,
    stk), 2: as 1, but this call redoes the recorded one (same start state and dt), and
    the state it starts from differs from the record's only in the cells flagged in
    changed (stepper2d.Stepper2D.keep_transport). _dilate's inputs then are bit for bit
    those of the record in a cell whose four neighbours (their q enter A and div q) and
    itself are not flagged and whose stick flag is the recorded one: there the record is
    replayed instead (2D only). Returns the number of cells that turned unsaturated
    (_dilate)."""
    NY, NX = U.shape[1], U.shape[2]
    cnt = np.zeros(NY, dtype=np.int64)
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            st = Q[Q_STK, j, i]
            if Q[Q_H, j, i] > P.h_dry and st <= 0.0:   # stuck: phi kept
                if (mode == 2 and stk[j, i] == st and changed[j, i] == 0
                        and changed[j - 1, i] == 0 and changed[j + 1, i] == 0
                        and changed[j, i - ONE] == 0 and changed[j, i + ONE] == 0):
                    _replay(U, Q, M, j, i, False)
                else:
                    cnt[j] += _dilate(U, Q, dt, j, i, P, again)
                    if mode > 0:
                        _replay(U, Q, M, j, i, True)
            if mode > 0:
                stk[j, i] = st
    return cnt.sum()


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _coulomb_cell(U, Q, dt, j, i, P, rest):
    """Stage B of one cell (coupling.coulomb_stage with vectors)."""
    rs, rf = P.rho_s, P.rho_f
    m, h, nf = U[0, j, i], Q[Q_H, j, i], Q[Q_NF, j, i]
    rest[j, i] = 0
    if h <= P.h_dry or m <= EPS_PHASE * h:          # no grains: never "at rest"
        return
    c = fluid_share_of_grain_impulse(dt, Q[Q_BETA, j, i], Q[Q_S, j, i], nf, P)   # drag: s
    Me = rs * m + c * rf * nf
    vAx, vAy = Q[Q_V, j, i], Q[Q_V + 1, j, i]
    px, py = Me * vAx, Me * vAy
    pn = norm2(px, py)
    thr = Q[Q_T, j, i] * dt
    if pn <= thr:
        vx, vy = 0.0, 0.0
    else:                                     # p/|p| is exactly sign(p) in 1D
        vx = (px - thr * (px / pn)) / (Me + P.k_visc * dt)
        vy = (py - thr * (py / pn)) / (Me + P.k_visc * dt)
    if vx == 0.0 and vy == 0.0:
        rest[j, i] = 1
    Q[Q_U, j, i] += c * (vx - vAx)
    Q[Q_U + 1, j, i] += c * (vy - vAy)
    Q[Q_V, j, i] = vx
    Q[Q_V + 1, j, i] = vy


@kernel(parallel=True)
def coulomb(U, Q, dt, ng, P, rest, box):
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            _coulomb_cell(U, Q, dt, j, i, P, rest)
            if one_fluid_velocity(P):
                Q[Q_UF, j, i] = Q[Q_U, j, i]
                Q[Q_UF + 1, j, i] = Q[Q_U + 1, j, i]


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


@kernel(parallel=True)
def rest_flags(U, ng, rest):
    """rest = 1 where both solid momenta are exactly 0 (dt <= 0: diagnostics only)."""
    j0, j1, i0, i1 = within((0, U.shape[1], 0, U.shape[2]), ng, ng, U.shape[1], U.shape[2])
    for j in prange(j0, j1):
        for i in range(i0, i1):
            rest[j, i] = 1 if (U[3, j, i] == 0.0 and (ncomp(U) == 1 or U[6, j, i] == 0.0)) else 0


SHEAR_RTOL = 1e-2        # ... until the shear rate moves by less than this (relative)


@kernel(parallel=True)
def keep_pass(U, Q, box, save):
    """save: the rows the coupled passes change (SAVE_U of U, SAVE_Q of Q) into the rows
    Q_SAVE_U, Q_SAVE_Q, the shear speed Q_SG := |v| (the input one) and its bracket
    [0, inf); else those rows back (the start of a next pass). On the cells of the box."""
    NY, NX = U.shape[1], U.shape[2]
    nu = 2 + 2 * ncomp(U)                             # SAVE_U rows that U has: 2 + 2 nd
    j0, j1, i0, i1 = within(box, 0, 0, NY, NX)
    for j in prange(j0, j1):
        for k in range(len(SAVE_U)):
            if k < nu:
                r, q = SAVE_U[k], Q_SAVE_U + k
                for i in range(ix(i0), ix(i1)):
                    if save:
                        Q[q, j, i] = U[r, j, i]
                    else:
                        U[r, j, i] = Q[q, j, i]
        for k in range(len(SAVE_Q)):
            r, q = SAVE_Q[k], Q_SAVE_Q + k
            for i in range(ix(i0), ix(i1)):
                if save:
                    Q[q, j, i] = Q[r, j, i]
                else:
                    Q[r, j, i] = Q[q, j, i]
        if save:
            for i in range(ix(i0), ix(i1)):
                Q[Q_SG, j, i] = norm2(Q[Q_V, j, i], Q[Q_V + 1, j, i])
                Q[Q_SLO, j, i] = 0.0
                Q[Q_SHI, j, i] = np.inf


@kernel(parallel=True)
def shear_update(Q, ng, box, h_dry):
    """After a coupled pass: per cell, the speed s it ended with against the speed s_G its
    dilatancy took. The end speed decreases with s_G (more dilation, more suction, more
    friction), so the fixed point s = s_G is bracketed: s > s_G raises the lower end of
    the bracket, s < s_G lowers the upper end. The next s_G is s where it lies inside
    the bracket (a fixed-point step), else its middle. Returns the largest distance to
    the fixed point, min(|s - s_G|, the bracket's width), relative to the largest speed,
    over the cells of the box's interior that dilate (dilatancy_stage; 0 where nothing
    moves): at a jump of the end speed (a
    cell that sticks below the root and slides above it) the bracket closes, |s - s_G|
    does not."""
    NY, NX = Q.shape[1], Q.shape[2]
    dmax = np.zeros(NY)
    smax = np.zeros(NY)
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            if Q[Q_H, j, i] <= h_dry or Q[Q_STK, j, i] > 0.0:   # no dilatancy there
                continue
            s0 = Q[Q_SG, j, i]
            s1 = norm2(Q[Q_V, j, i], Q[Q_V + 1, j, i])
            lo, hi = Q[Q_SLO, j, i], Q[Q_SHI, j, i]
            if s1 > s0:
                lo = max(lo, s0)
            elif s1 < s0:
                hi = min(hi, s0)
            Q[Q_SLO, j, i], Q[Q_SHI, j, i] = lo, hi
            dmax[j] = max(dmax[j], min(abs(s1 - s0), hi - lo))
            smax[j] = max(smax[j], s0, s1)
            Q[Q_SG, j, i] = s1 if lo < s1 < hi else 0.5 * (lo + hi)
    d, sm = dmax.max(), smax.max()
    return d / sm if sm > 0.0 else 0.0


@kernel(inline="always")   # from Python (2D) a kernel; its serial twin goes into source_step1
def source_step_core(U, b2, dx, dy, dt, ng, P, diag, rest, Q, lt, gy, full_diag, used,
                     use_used, memo):
    """One implicit source step of length dt on the interior of U (in place), module doc.
    diag (6, NY, NX) gets the diagnostics of the output state (only its p_e_base row
    unless full_diag); Q, lt (lines.line_tuple), gy: scratch. use_used: used holds the
    rest flags of the step's transport, and the caller redoes a step that releases one of
    them (solver1d.step_with_release): then diag is not written when one is released
    (returns -1), the redo writes it. memo: (M, stk, mode, changed) of dilatancy_stage
    (NO_MEMO: no record). Returns the number of cells whose dilation turned them
    unsaturated (_dilate; 0 for dt <= 0: diag and rest of the state only, U untouched).

    The cell passes run on a box (docs/numerics2d.md §5): the occupied cells widened by
    BOX_MARGIN, joined with the same box of the previous call (the whole array on the
    first call of a solve). Outside it every cell is empty, at least BOX_MARGIN
    cells from an occupied one, and was so at its last pass, which wrote the values of
    the empty state into Q, diag and rest: the step there is the identity, and the
    result equals that of the passes over the whole array. The boxes live in lt's
    state row (lines.LineScratch: box, done)."""
    LU, GM, ST = lt[0], lt[4], lt[7]
    NY, NX = U.shape[1], U.shape[2]
    ghost_maps(U, ng, LU, GM, AX_X)
    if not ONE_ROW and ydim(U):
        ghost_maps(U, ng, LU, GM, AX_Y)
    ST[0] += 1                       # a new source step: line windows to be found again
    whole = whole_box(U)
    if dt <= 0.0:
        map_state_ghosts(U, ng, GM)
        diagnostics(U, Q, b2, dx, dy, ng, P, diag, whole, ON)
        rest_flags(U, ng, rest)
        _set_boxes(ST, whole, whole)
        return 0
    new = whole if ST[ST_SWITCHES] & WHOLE_SOURCE_BOX else occupied_box(U, ng, BOX_MARGIN)
    box = join_boxes(new, (ST[1], ST[2], ST[3], ST[4]))
    if box != whole:
        ST[ST_SOURCE_BOXES] += 1
    _set_boxes(ST, new, box)
    prepare(U, Q, dt, P, box)
    closures(Q, b2, dx, dy, ng, P, box)
    ghost_coeffs(Q, ng, GM, P)
    stick_set(U, Q, b2, dx, dy, dt, ng, P, lt, gy, box)
    abox = active_region(Q, ng, box, ST)
    npass = ST[ST_SHEAR_PASSES]          # coupled passes at the most (1: the input shear)
    if npass > 1:
        keep_pass(U, Q, box, ON)                   # the start of the coupled passes
    nlim = 0
    for k in range(npass):
        if k > 0:
            keep_pass(U, Q, box, OFF)
        nlim = dilatancy_stage(U, Q, dt, ng, P, box, memo[0], memo[1],
                               memo[2] if k == 0 else 0, memo[3], k > 0)
        map_phi_parts(Q, ng, GM)
        relative_stage(U, Q, b2, dx, dy, dt, ng, P, lt, gy, box, abox, OFF)
        coulomb(U, Q, dt, ng, P, rest, box)
        ST[ST_PASSES] += 1
        if k + 1 < npass and shear_update(Q, ng, box, P.h_dry) <= SHEAR_RTOL:
            break
    map_ghosts(Q, ng, GM)
    face_fluxes(U, Q, ng, GM, box, dt, dx, dy)
    limit_faces(U, Q, dx, dy, dt, ng, GM, box)
    write_back(U, Q, dx, dy, dt, ng, P, box)
    if use_used and released(used, rest, ng, box, OFF) > 0:
        _set_boxes(ST, box, box)   # the redo's box covers every cell this call left unwritten
        return -1
    map_state_ghosts(U, ng, GM)
    diagnostics(U, Q, b2, dx, dy, ng, P, diag, box, full_diag)
    return nlim


@kernel(inline="always")
def _set_boxes(ST, box, done):
    """lt's state row: the occupied box of this call (box), the box it ran on (done)."""
    ST[1], ST[2], ST[3], ST[4] = box
    ST[5], ST[6], ST[7], ST[8] = done


NO_USED = np.zeros((1, 1), np.int8)


def source_step2d(U, b2, dx, dy, dt, ng, P, diag, rest, Q, ls, full_diag=True,
                  used=None, memo=None):
    """source_step_core on a 2D state (parallel loops), its orchestration run by Python
    (source_step_py); ls: lines.LineScratch. Returns True where a cell of used was
    released (diag then not written)."""
    r = source_step_py(U, b2, dx, dy, dt, ng, P, diag, rest, Q, ls.tuple, ls.gy,
                         full_diag, NO_USED if used is None else used, used is not None,
                         NO_MEMO if memo is None else memo)
    return r < 0


def new_row_scratch(N):
    """Scratch of source_step1 for a 1D state of N cells (ghosts included)."""
    return (np.zeros((NQ, 1, N)), LineScratch(1, N).tuple, np.zeros((1, 1), np.int8),
            new_memo(1, 1) + (0, np.zeros((1, 1), np.int8)))


@kernel
def source_step1(U, b, dx, dt, ng, P, diag, rest, sc):
    """The source step of a 1D state U (6, N) with b (N), diag (6, N), rest (N) int8 (the
    ghosts filled): source_step_core on the row (serial twin); sc: new_row_scratch."""
    N = U.shape[1]
    Q, lt, used, memo = sc
    return source_step_rows(U.reshape((6, 1, N)), b.reshape((1, N)), dx, dx, dt, ng, P,
                            diag.reshape((NDIAG, 1, N)), rest.reshape((1, N)), Q, lt, 1,
                            ON, used, False, memo)


def source_step(U, b, dx, dt, ng, P, diag, rest):
    """source_step1 with its scratch allocated (tests, one-off calls)."""
    return source_step1(U, b, dx, dt, ng, P, diag, rest, new_row_scratch(U.shape[1]))


@kernel(inline="always")
def join_boxes(a, b):
    """Bounding box of two boxes."""
    return min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3])


source_step_rows = serial(source_step_core, one_row=True)   # no thread launches, no y passes
source_step_py = python_twin(source_step_core)    # 2D: kernels compiled as a run reaches them
