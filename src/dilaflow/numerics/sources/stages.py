"""The cell passes of the source step (docs/sources.md, "Source step"): the primitives
and closures of the input state (step 1), the dilatancy of the sliding cells (step 2,
_dilate, with its record for a release redo), stage B (Coulomb jointly with the drag,
_coulomb_cell) and the pieces of its fixed point with stage A (stick_slip_coupled,
impulse_input; step.friction_stages), and the control of the coupled passes (keep_pass,
shear_update)."""
import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.model import coulomb_threshold, drag_beta
from dilaflow.model.closures import closure_state_s
from dilaflow.model.pressure import saturated_thickness
from dilaflow.model.phases import (fluid_at_pore_velocity, fluid_share_of_grain_impulse,
    one_fluid_velocity)
from dilaflow.numerics.sources.coupling import stress_coeffs
from dilaflow.numerics.sources.dilatancy import dilatancy_update_f0
from dilaflow.numerics.sources.cells import (centred_A_divq, Q_H, Q_PHI, Q_V, Q_U, Q_UF,
    Q_Q, Q_BETA, Q_ACT, Q_PHI0, Q_T, Q_NF, Q_DIVQ, Q_AQ, Q_STK, Q_CA, Q_CB, Q_CC, Q_CPI,
    Q_CPB, Q_PIP0, Q_PBP0, Q_SG, Q_SLO, Q_SHI, Q_S, Q_SAVE_U, Q_SAVE_Q, SAVE_U, SAVE_Q, Q_VS, Q_J,
    EPS_PHASE, ONE_ROW, cell_primitives, empty, empty_primitives, ghost_end, ghost_ends, ncomp,
    norm2, within)
from dilaflow.numerics.state import COMP, ROW_HF, ROW_M, ROW_N, ROW_NU, ROW_QF
from dilaflow.numerics.uindex import ONE, ix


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
    for t in range(ghost_ends(Q, ng)):
        _, _, _, jg, ig, js, is_ = ghost_end(Q, GM, ng, t)
        Q[Q_PHI0, jg, ig] = Q[Q_PHI0, js, is_]
        cell_coeffs(Q, jg, ig, P)


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _dilate(U, Q, dt, j, i, P, again):
    """(4.6) implicit per cell at the input shear rate with its exchange momentum
    (docs/sources.md, step 3, and step 4 for the Phi-parts scaled to the dilated state),
    then the state rows of Q and T at the dilated state; where h_f ends < 0 the fluid
    rows are written n u, h_f u (cells.pore_fluid). Returns 1 where the cell turned
    unsaturated (h_f >= 0 before, < 0 after)."""
    m, n, hf = U[ROW_M, j, i], U[ROW_N, j, i], U[ROW_HF, j, i]
    sp = Q[Q_SG, j, i] if again else norm2(Q[Q_V, j, i], Q[Q_V + 1, j, i])
    F0 = Q[Q_PHI0, j, i]                                        # Phi0: the same closure
    phi0, h0, beta0, s0 = Q[Q_PHI, j, i], Q[Q_H, j, i], Q[Q_BETA, j, i], Q[Q_S, j, i]
    if again:                            # a later pass: the shear rate of the last one
        F0 = closure_state_s(phi0, h0, s0, sp, Q[Q_AQ, j, i], Q[Q_DIVQ, j, i], P)[0]
    n1, hf1 = dilatancy_update_f0(m, n, hf, sp, Q[Q_AQ, j, i], Q[Q_DIVQ, j, i], dt, F0, P)
    dn = n1 - n
    if dn == 0.0:
        return 0
    U[ROW_N, j, i], U[ROW_HF, j, i] = n1, hf1
    na1 = n1 + hf1 if hf1 < 0.0 else n1
    for a in range(ncomp(U)):
        rnu, rqf = ROW_NU + COMP * a, ROW_QF + COMP * a
        uI = Q[Q_UF + a, j, i] if dn > 0.0 else Q[Q_U + a, j, i]
        U[rnu, j, i] += dn * uI
        U[rqf, j, i] -= dn * uI
        if hf1 < 0.0:                        # one pore velocity: rows n u, h_f u
            u1 = (U[rnu, j, i] + U[rqf, j, i]) / na1 if na1 > EPS_PHASE * (m + n1) \
                else Q[Q_V + a, j, i]
            U[rnu, j, i], U[rqf, j, i] = n1 * u1, hf1 * u1
            Q[Q_U + a, j, i], Q[Q_UF + a, j, i] = u1, u1
        elif not one_fluid_velocity(P):                # (simplified: N u is unchanged)
            Q[Q_U + a, j, i] = U[rnu, j, i] / n1
            if hf1 > P.h_dry:
                Q[Q_UF + a, j, i] = U[rqf, j, i] / hf1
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

MEMO_U = SAVE_U                         # what _dilate writes: state rows, Q rows

MEMO_Q = (Q_U, Q_U + 1, Q_UF, Q_UF + 1, Q_H, Q_PHI, Q_BETA, Q_NF, Q_T, Q_CPI, Q_CPB, Q_S)

NMEMO = len(MEMO_U) + len(MEMO_Q)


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


@kernel(parallel=True)
def dilatancy_stage(U, Q, dt, ng, P, box, M, stk, mode, changed, again):
    """_dilate in every sliding cell of the box; mode 0: that only, 1: recorded in (M,
    stk), 2: as 1, but this call redoes the recorded one (same start state and dt), the
    state differing from the record's only in the cells flagged in changed, and the
    record is replayed where _dilate's inputs are bit for bit the record's (2D only;
    docs/numerics2d.md §5, "Dilatancy"). Returns the number of cells that turned
    unsaturated (_dilate)."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        return _dilatancy_row(U, Q, dt, j0, i0, i1, P, M, stk, mode, changed, again)
    cnt = np.zeros(NY, dtype=np.int64)
    for j in prange(j0, j1):
        cnt[j] = _dilatancy_row(U, Q, dt, j, i0, i1, P, M, stk, mode, changed, again)
    return cnt.sum()


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of dilatancy_stage
def _dilatancy_row(U, Q, dt, j, i0, i1, P, M, stk, mode, changed, again):
    """dilatancy_stage on row j, columns i0 .. i1 - 1: the cells that turned unsaturated."""
    cnt = 0
    for i in range(ix(i0), ix(i1)):
        st = Q[Q_STK, j, i]
        if Q[Q_H, j, i] > P.h_dry and st <= 0.0:   # stuck: phi kept
            if (mode == 2 and stk[j, i] == st and changed[j, i] == 0
                    and changed[j - 1, i] == 0 and changed[j + 1, i] == 0
                    and changed[j, i - ONE] == 0 and changed[j, i + ONE] == 0):
                _replay(U, Q, M, j, i, False)
            else:
                cnt += _dilate(U, Q, dt, j, i, P, again)
                if mode > 0:
                    _replay(U, Q, M, j, i, True)
        if mode > 0:
            stk[j, i] = st
    return cnt


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _coulomb_cell(U, Q, dt, j, i, P, rest, again):
    """Stage B of one cell on the v_A, u_A of stage A (docs/sources.md, step 5); J (rows
    Q_J) := the grain impulse of the friction it applied, M_e (v - v_A); again: stage A
    ran with the impulse J on the grains (impulse_input), the projection is taken on
    v_A - J / M_e and J += M_e (v - v_A). Returns |v - v_A| (the max norm)."""
    rs, rf = P.rho_s, P.rho_f
    m, h, nf = U[ROW_M, j, i], Q[Q_H, j, i], Q[Q_NF, j, i]
    rest[j, i] = 0
    if h <= P.h_dry or m <= EPS_PHASE * h:          # no grains: never "at rest"
        Q[Q_J, j, i], Q[Q_J + 1, j, i] = 0.0, 0.0
        return 0.0
    c = fluid_share_of_grain_impulse(dt, Q[Q_BETA, j, i], Q[Q_S, j, i], nf, P)   # drag: s
    Me = rs * m + c * rf * nf
    vAx, vAy = Q[Q_V, j, i], Q[Q_V + 1, j, i]
    px, py = Me * vAx, Me * vAy
    Jx, Jy = 0.0, 0.0
    if again:
        Jx, Jy = Q[Q_J, j, i], Q[Q_J + 1, j, i]
        px, py = px - Jx, py - Jy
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
    Q[Q_J, j, i] = Jx + Me * (vx - vAx)
    Q[Q_J + 1, j, i] = Jy + Me * (vy - vAy)
    return max(abs(vx - vAx), abs(vy - vAy))


@kernel(parallel=True)
def coulomb(U, Q, dt, ng, P, rest, box, again):
    """Stage B (_coulomb_cell) on the interior of the box. Returns the largest change
    |v - v_A| relative to the largest speed |v_A|, |v| or |v| that stage A started
    from (rows Q_VS; 0 where nothing moves): the distance of stages A and B to their
    fixed point (step.friction_stages). The speed stage A starts from sets the scale
    where the friction stops every cell (v_A is then round-off)."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        d, sm = _coulomb_row(U, Q, dt, j0, i0, i1, P, rest, again)
        return d / sm if sm > 0.0 else 0.0
    dmax = np.zeros(NY)
    smax = np.zeros(NY)
    for j in prange(j0, j1):
        dmax[j], smax[j] = _coulomb_row(U, Q, dt, j, i0, i1, P, rest, again)
    d, sm = dmax.max(), smax.max()
    return d / sm if sm > 0.0 else 0.0


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of coulomb
def _coulomb_row(U, Q, dt, j, i0, i1, P, rest, again):
    """_coulomb_cell on row j, columns i0 .. i1 - 1: (largest |v - v_A|, largest speed)."""
    dm, sm = 0.0, 0.0
    for i in range(ix(i0), ix(i1)):
        sA = norm2(Q[Q_V, j, i], Q[Q_V + 1, j, i])
        dm = max(dm, _coulomb_cell(U, Q, dt, j, i, P, rest, again))
        sm = max(sm, sA, norm2(Q[Q_V, j, i], Q[Q_V + 1, j, i]),
                 norm2(Q[Q_VS, j, i], Q[Q_VS + 1, j, i]))
        if one_fluid_velocity(P):
            Q[Q_UF, j, i] = Q[Q_U, j, i]
            Q[Q_UF + 1, j, i] = Q[Q_U + 1, j, i]
    return dm, sm


@kernel   # serial: little work per call (docs/performance.md, "First run")
def stick_slip_coupled(U, Q, rest, ng, P, box):
    """Whether stage B's per-cell projection can break the balance stage A solved: in the
    interior of the box grains are at rest (rest), the friction of stage B moved the
    grains of a cell that the stick set does not hold (J != 0), and stage A's stresses
    couple cells (a Psi coefficient c > 0) (docs/sources.md, step 5)."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        a, b, c = _coupled_row(U, Q, rest, j0, i0, i1, P)
        return a > 0 and b > 0 and c > 0
    nrest = np.zeros(NY, dtype=np.int64)
    nfric = np.zeros(NY, dtype=np.int64)
    ncoup = np.zeros(NY, dtype=np.int64)
    for j in prange(j0, j1):
        nrest[j], nfric[j], ncoup[j] = _coupled_row(U, Q, rest, j, i0, i1, P)
    return nrest.sum() > 0 and nfric.sum() > 0 and ncoup.sum() > 0


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of stick_slip_coupled
def _coupled_row(U, Q, rest, j, i0, i1, P):
    """stick_slip_coupled's counts on row j, columns i0 .. i1 - 1: the cells with grains
    at rest, those whose grains stage B moved that the stick set does not hold, those
    with a Psi coefficient c > 0."""
    nrest, nfric, ncoup = 0, 0, 0
    for i in range(ix(i0), ix(i1)):
        h = Q[Q_H, j, i]
        if h <= P.h_dry or U[ROW_M, j, i] <= EPS_PHASE * h:
            continue
        if rest[j, i] == 1:
            nrest += 1
        if Q[Q_STK, j, i] <= 0.0 and (Q[Q_J, j, i] != 0.0 or Q[Q_J + 1, j, i] != 0.0):
            nfric += 1
        if Q[Q_ACT, j, i] > 0.0 and Q[Q_CC, j, i] > 0.0:
            ncoup += 1
    return nrest, nfric, ncoup


@kernel   # serial: little work per call (docs/performance.md, "First run")
def impulse_input(U, Q, ng, P, box):
    """The input of a further stage-A solve: v, u := those stage A started from (rows
    Q_VS), and the friction impulse J of stage B (rows Q_J) on the grains, v += J /
    (rho_s m) (docs/sources.md, step 5)."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for a in range(2):
            for i in range(ix(i0), ix(i1)):
                Q[Q_V + a, j, i] = Q[Q_VS + a, j, i]
                Q[Q_U + a, j, i] = Q[Q_VS + 2 + a, j, i]
                J = Q[Q_J + a, j, i]
                if J != 0.0:
                    Q[Q_V + a, j, i] += J / (P.rho_s * U[ROW_M, j, i])

SHEAR_RTOL = 1e-2        # ... until the shear rate moves by less than this (relative)


@kernel(inline="always")
def _keep_row(A, r, Q, q, j, i0, i1, save):
    """save: Q[q] := A[r], else A[r] := Q[q], on row j, columns i0 .. i1 - 1."""
    for i in range(ix(i0), ix(i1)):
        if save:
            Q[q, j, i] = A[r, j, i]
        else:
            A[r, j, i] = Q[q, j, i]


@kernel   # serial: little work per call (docs/performance.md, "First run")
def keep_pass(U, Q, box, save):
    """save: the rows the coupled passes change (SAVE_U of U, SAVE_Q of Q) into the rows
    Q_SAVE_U, Q_SAVE_Q, the shear speed Q_SG := |v| (the input one) and its bracket
    [0, inf); else those rows back (the start of a next pass). On the cells of the box."""
    NY, NX = U.shape[1], U.shape[2]
    nu = 2 + 2 * ncomp(U)                             # SAVE_U rows that U has: 2 + 2 nd
    j0, j1, i0, i1 = within(box, 0, 0, NY, NX)
    for j in prange(j0, j1):
        for k in range(min(len(SAVE_U), nu)):
            _keep_row(U, SAVE_U[k], Q, Q_SAVE_U + k, j, i0, i1, save)
        for k in range(len(SAVE_Q)):
            _keep_row(Q, SAVE_Q[k], Q, Q_SAVE_Q + k, j, i0, i1, save)
        if save:
            for i in range(ix(i0), ix(i1)):
                Q[Q_SG, j, i] = norm2(Q[Q_V, j, i], Q[Q_V + 1, j, i])
                Q[Q_SLO, j, i] = 0.0
                Q[Q_SHI, j, i] = np.inf


@kernel   # serial: little work per call (docs/performance.md, "First run")
def shear_update(Q, ng, box, h_dry):
    """After a coupled pass: per cell, the speed s it ended with against the speed s_G its
    dilatancy took, the bracket of the fixed point s = s_G narrowed and the next s_G
    (docs/sources.md, "Coupled passes"). Returns the largest distance to the fixed
    point, min(|s - s_G|, the bracket's width: it closes at a jump of the end speed),
    relative to the largest speed, over the cells of the box's interior that dilate (0
    where nothing moves)."""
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
