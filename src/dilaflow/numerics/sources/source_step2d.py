"""The implicit source step of the 2D solver (docs/numerics2d.md §5): the 1D source step
(numerics/sources/source_step1d.py, same order, same pointwise physics) with vector velocities.

    source_step2d(U, b2, dx, dy, dt, ng, P, diag, rest, Q, ls)

  1. closure at the input state with the drag-relaxed q (vector), A = q.grad b,
     divq = div q (centred), gamma_dot = |v|/h_m; T; Psi coefficients (input state).
  2. stick/slip decision before any coupling (numerics/sources/stick2d: active set on the
     stage-A solve with stuck grains held at v = 0, |tau| <= T_static at the end-state
     q'), then the implicit phi update (4.6) of the sliding cells with its exchange
     momentum; T at the dilated state.
  3. stage A: drag + Model (II) stresses, line-implicit (numerics/sources/lines2d).
  4. stage B: Coulomb friction |tau| <= T jointly with the implicit drag: M_e v_A shrunk
     by T dt along its direction (zero inside the disc): coupling.coulomb_stage.
  5. pore flux G = n (u - v) at x- and y-faces, donor-limited (h_f >= 0), its momentum G u
     (upwind) and the exchange rho_f (div G) u_I (upwind); write-back (pore_flux2d).
  6. diag at the output state.
First ghosts of every line follow the 1D ghost map (cells1d.ghost_map of the line).
"""
import math

import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.model import closure_state, coulomb_threshold, drag_beta, tan_delta_eff
from dilaflow.model.energy import dissipation
from dilaflow.model.phases import (drag_is_rigid, fluid_at_pore_velocity,
    fluid_share_of_grain_impulse, one_fluid_velocity)
from dilaflow.numerics.sources.coupling import stress_coeffs
from dilaflow.numerics.sources.dilatancy import dilatancy_update_f0
from dilaflow.numerics.uindex import ONE, ix
from dilaflow.numerics.sources.cells2d import (centred_A_divq, Q_H, Q_PHI, Q_V, Q_U, Q_UF, Q_Q,
    Q_G, Q_BETA, Q_ACT, Q_PHI0, Q_T, Q_NF, Q_DIVQ, Q_AQ, Q_STK, Q_CA, Q_CB, Q_CC, Q_CPI, Q_CPB,
    Q_PIP0, Q_PBP0, EPS_PHASE, BOX_MARGIN, cell_primitives, occupied_box, pos, within)
from dilaflow.numerics.reductions2d import released
from dilaflow.numerics.sources.lines2d import ghost_maps, relative_stage
from dilaflow.numerics.sources.stick2d import map_phi_parts, stick_set2d
from dilaflow.numerics.sources.pore_flux2d import (face_fluxes, limit_faces, map_ghosts,
    map_state_ghosts, write_back)

DIAG_PHI, DIAG_PE_BASE, DIAG_PS_BASE, DIAG_TAN_DELTA_EFF, DIAG_R, DIAG_V = range(6)


@kernel(inline="always")
def empty(U, j, i):
    """No grains, no pore fluid, no upper fluid (exactly)."""
    return U[0, j, i] == 0.0 and U[1, j, i] == 0.0 and U[2, j, i] == 0.0


@kernel(inline="always")
def empty_cross(U, j, i):
    """The cell and its four neighbours are empty: every centred difference is 0."""
    return (empty(U, j, i) and empty(U, j, i - ONE) and empty(U, j, i + ONE)
            and empty(U, j - 1, i) and empty(U, j + 1, i))


@kernel(inline="always")
def empty_primitives(Q, j, i, beta0):
    """What cells2d.cell_primitives writes for an empty cell (beta0 =
    drag_beta(0)), without evaluating it."""
    for r in (Q_H, Q_PHI, Q_NF, Q_ACT, Q_STK):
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
    dG = ((Q[Q_G, j, i + ONE] - Q[Q_G, j, i - ONE]) / (2.0 * dx)
          + (Q[Q_G + 1, j + 1, i] - Q[Q_G + 1, j - 1, i]) / (2.0 * dy))
    return A, divq, dG


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def cell_coeffs(Q, j, i, P):
    """Psi coefficients of coupling.stress_coeffs (0 where inactive)."""
    if Q[Q_ACT, j, i] <= 0.0:
        a, bb, c, piP, pbP = 0.0, 0.0, 0.0, 0.0, 0.0
    else:
        a, bb, c, piP, pbP = stress_coeffs(Q[Q_PHI, j, i], Q[Q_H, j, i], Q[Q_BETA, j, i],
                                           Q[Q_PHI0, j, i], P)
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
            A, divq, _ = _grad_terms(Q, b2, dx, dy, j, i)
            Q[Q_AQ, j, i], Q[Q_DIVQ, j, i] = A, divq
            if Q[Q_H, j, i] <= P.h_dry:            # closure: Phi = 0; T never read (dry)
                Q[Q_PHI0, j, i], Q[Q_T, j, i] = 0.0, 0.0
                cell_coeffs(Q, j, i, P)
                continue
            sp = math.hypot(Q[Q_V, j, i], Q[Q_V + 1, j, i])
            r = closure_state(Q[Q_PHI, j, i], Q[Q_H, j, i], sp, A, divq, P)
            Q[Q_PHI0, j, i], Q[Q_T, j, i] = r[0], coulomb_threshold(r[1], r[5], P)
            cell_coeffs(Q, j, i, P)


@kernel
def ghost_coeffs(Q, ng, GM, P):
    """First ghosts of every line: Phi of the cell they copy (else of the nearest interior
    cell), then their Psi coefficients (as source_step1d._prepare)."""
    NY, NX = Q.shape[1], Q.shape[2]
    for axis in range(2):
        N = NX if axis == 0 else NY
        for k in range((NY if axis == 0 else NX) - 2 * ng):
            line = ng + k
            for side in range(2):
                src = int(GM[axis, line, 2 * side])
                g = ng - 1 if side == 0 else N - ng
                near = ng if side == 0 else N - ng - 1
                jg, ig = pos(axis, line, g)
                js, is_ = pos(axis, line, src if src >= 0 else near)
                Q[Q_PHI0, jg, ig] = Q[Q_PHI0, js, is_]
                cell_coeffs(Q, jg, ig, P)


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _dilate(U, Q, dt, j, i, P):
    """(4.6) implicit with the exchange momentum (source_step1d._dilatancy_stage per cell)."""
    m, n, hf = U[0, j, i], U[1, j, i], U[2, j, i]
    sp = math.hypot(Q[Q_V, j, i], Q[Q_V + 1, j, i])
    n1, hf1, lim = dilatancy_update_f0(m, n, hf, sp, Q[Q_AQ, j, i], Q[Q_DIVQ, j, i], dt,
                                       Q[Q_PHI0, j, i], P)      # Phi0: the same closure
    dn = n1 - n
    if dn == 0.0:
        return
    U[1, j, i], U[2, j, i] = n1, hf1
    for a in range(2):
        o = 3 + 3 * a
        uI = Q[Q_UF + a, j, i] if dn > 0.0 else Q[Q_U + a, j, i]
        U[o + 1, j, i] += dn * uI
        U[o + 2, j, i] -= dn * uI
        if not one_fluid_velocity(P):                  # (simplified: N u is unchanged)
            Q[Q_U + a, j, i] = U[o + 1, j, i] / n1
            if hf1 > P.h_dry:
                Q[Q_UF + a, j, i] = U[o + 2, j, i] / hf1
    h = m + n1
    phi = m / h
    Q[Q_H, j, i], Q[Q_PHI, j, i] = h, phi
    Q[Q_BETA, j, i] = drag_beta(phi, P)
    Q[Q_NF, j, i] = fluid_at_pore_velocity(n1, hf1, P)
    r = closure_state(phi, h, sp, Q[Q_AQ, j, i], Q[Q_DIVQ, j, i], P)
    Q[Q_T, j, i] = coulomb_threshold(r[1], r[5], P)
    if lim == 0:                        # stage A's Phi-parts at the dilated state's rate
        f = r[0] / Q[Q_PHI0, j, i]                      # (as 1D: docs/sources.md step 4)
        Q[Q_CPI, j, i] *= f
        Q[Q_CPB, j, i] *= f


MEMO_U = (1, 2, 4, 5, 7, 8)             # what _dilate writes: state rows, Q rows
MEMO_Q = (Q_U, Q_U + 1, Q_UF, Q_UF + 1, Q_H, Q_PHI, Q_BETA, Q_NF, Q_T, Q_CPI, Q_CPB)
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
def dilatancy_stage(U, Q, dt, ng, P, box, M, stk, mode, changed):
    """_dilate in every sliding cell of the box; mode 0: that only, 1: recorded in (M,
    stk), 2: as 1, but this call redoes the recorded one (same start state and dt), and
    the state it starts from differs from the record's only in the cells flagged in
    changed (solver2d.Stepper2D.keep_transport). _dilate's inputs then are bit for bit
    those of the record in a cell whose four neighbours (their q enter A and div q) and
    itself are not flagged and whose stick flag is the recorded one: there the record is
    replayed instead."""
    NY, NX = U.shape[1], U.shape[2]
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
                    _dilate(U, Q, dt, j, i, P)
                    if mode > 0:
                        _replay(U, Q, M, j, i, True)
            if mode > 0:
                stk[j, i] = st


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _coulomb_cell(U, Q, dt, j, i, P, rest):
    """Stage B of one cell (coupling.coulomb_stage with vectors)."""
    rs, rf = P.rho_s, P.rho_f
    m, h, nf = U[0, j, i], Q[Q_H, j, i], Q[Q_NF, j, i]
    rest[j, i] = 0
    if h <= P.h_dry or m <= EPS_PHASE * h:          # no grains: never "at rest"
        return
    c = fluid_share_of_grain_impulse(dt, Q[Q_BETA, j, i], h, nf, P)
    Me = rs * m + c * rf * nf
    vAx, vAy = Q[Q_V, j, i], Q[Q_V + 1, j, i]
    px, py = Me * vAx, Me * vAy
    pn = math.hypot(px, py)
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
def _dissipation_y(h, beta, vy, uy, ufy, V, P):
    """The y-velocity terms of model.energy.dissipation (drag, exchange, viscous)."""
    R = 0.0
    if not drag_is_rigid(P):
        R -= beta * h * (uy - vy) ** 2
    if not one_fluid_velocity(P):
        R -= 0.5 * P.rho_f * abs(V) * (uy - ufy) ** 2
    return R - P.k_visc * vy * vy


@kernel
def _diag_values(h, phi, beta, vx, vy, ux, uy, ufx, ufy, A, divq, dG, P):
    """(Phi, p_e_base, p_s_base, tan_delta_eff, R, V) of one cell."""
    sp = math.hypot(vx, vy)
    Phi, tpsi, peb, pem, ps, psb = closure_state(phi, h, sp, A, divq, P)
    T = coulomb_threshold(tpsi, psb, P)
    V = h * Phi + dG
    R = dissipation(phi, h, vx, ux, ufx, V, Phi, ps, T, beta, A, divq, P)
    R += _dissipation_y(h, beta, vy, uy, ufy, V, P)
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
        Q[Q_H, j, i], Q[Q_PHI, j, i], Q[Q_BETA, j, i], Q[Q_V, j, i], Q[Q_V + 1, j, i],
        Q[Q_U, j, i], Q[Q_U + 1, j, i], Q[Q_UF, j, i], Q[Q_UF + 1, j, i], A, divq, dG, P))


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _p_e_base_cell(Q, b2, dx, dy, j, i, P, diag):
    """Only p_e_base of _diag_cell (the same closure_state call)."""
    A, divq = centred_A_divq(Q, Q_Q, b2, dx, dy, j, i)
    sp = math.hypot(Q[Q_V, j, i], Q[Q_V + 1, j, i])
    diag[DIAG_PE_BASE, j, i] = closure_state(Q[Q_PHI, j, i], Q[Q_H, j, i], sp, A, divq,
                                             P)[2]


@kernel(parallel=True)
def diagnostics(U, Q, b2, dx, dy, ng, P, diag, box, full):
    """diag of the state in U (unrelaxed q; first ghosts mapped beforehand), on the box;
    all rows if full, else only p_e_base (the running extremes need it every step, the
    other rows are read at the outputs only: solver2d). An empty cell with empty
    neighbours gets all rows of the empty state (all its centred differences are 0),
    evaluated once."""
    NY, NX = U.shape[1], U.shape[2]
    beta0 = drag_beta(0.0, P)
    d0 = _diag_values(0.0, 0.0, beta0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, P)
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
            if empty_cross(U, j, i):      # all rows even if not full: the cell may leave
                _put_diag(diag, j, i, d0)   # the source box (source_step2d) after this
            elif full:
                _diag_cell(Q, b2, dx, dy, j, i, P, diag)
            else:
                _p_e_base_cell(Q, b2, dx, dy, j, i, P, diag)


@kernel(parallel=True)
def rest_flags(U, ng, rest):
    """rest = 1 where both solid momenta are exactly 0 (dt <= 0: diagnostics only)."""
    for j in prange(ng, U.shape[1] - ng):
        for i in range(ng, U.shape[2] - ng):
            rest[j, i] = 1 if (U[3, j, i] == 0.0 and U[6, j, i] == 0.0) else 0


def source_step2d(U, b2, dx, dy, dt, ng, P, diag, rest, Q, ls, full_diag=True,
                  used=None, memo=None):
    """One implicit source step of length dt on the interior of U (in place), module doc.
    diag (6, NY, NX) gets the diagnostics of the output state (only its p_e_base row
    unless full_diag); Q, ls: scratch. used: the rest flags of the step's transport, if
    the caller redoes a step that releases one of them (solver1d.step_with_release);
    then diag is not written when one is released (returns True), the redo writes it.
    memo: (M, stk, mode, changed) of dilatancy_stage (M, stk: new_memo), or None
    (NO_MEMO: no record).

    The cell passes run on a box (docs/numerics2d.md §5): the occupied cells widened by
    BOX_MARGIN, joined with the same box of the previous call (ls.box; the whole array
    on the first call of a solve). Outside it every cell is empty, at least BOX_MARGIN
    cells from an occupied one, and was so at its last pass, which wrote the values of
    the empty state into Q, diag and rest: the step there is the identity, and the
    result equals that of the passes over the whole array."""
    ghost_maps(U, ng, ls.U, ls.gmap, 0)
    ghost_maps(U, ng, ls.U, ls.gmap, 1)
    ls.stamp += 1                    # a new source step: line windows to be found again
    whole = (0, U.shape[1], 0, U.shape[2])
    if dt <= 0.0:
        map_state_ghosts(U, ng, ls.gmap)
        diagnostics(U, Q, b2, dx, dy, ng, P, diag, whole, True)
        rest_flags(U, ng, rest)
        ls.box = ls.done = whole
        return
    new = occupied_box(U, ng, BOX_MARGIN)
    box = join_boxes(new, ls.box)
    ls.box, ls.done = new, box
    prepare(U, Q, dt, P, box)
    closures(Q, b2, dx, dy, ng, P, box)
    ghost_coeffs(Q, ng, ls.gmap, P)
    stick_set2d(U, Q, b2, dx, dy, dt, ng, P, ls, box)
    dilatancy_stage(U, Q, dt, ng, P, box, *(NO_MEMO if memo is None else memo))
    map_phi_parts(Q, ng, ls.gmap)
    relative_stage(U, Q, b2, dx, dy, dt, ng, P, ls, box)
    coulomb(U, Q, dt, ng, P, rest, box)
    map_ghosts(Q, ng, ls.gmap)
    face_fluxes(U, Q, ng, ls.gmap, box, dt, dx, dy)
    limit_faces(U, Q, dx, dy, dt, ng, ls.gmap, box)
    write_back(U, Q, dx, dy, dt, ng, P, box)
    if used is not None and released(used, rest, ng, box, False) > 0:
        ls.box = box            # the redo's box covers every cell this call left unwritten
        return True
    map_state_ghosts(U, ng, ls.gmap)
    diagnostics(U, Q, b2, dx, dy, ng, P, diag, box, full_diag)
    return False


def join_boxes(a, b):
    """Bounding box of two boxes."""
    return min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3])
