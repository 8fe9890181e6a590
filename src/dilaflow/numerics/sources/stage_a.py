"""Stage A of the source step: implicit drag + Model (II) stresses for the relative
velocity w = u - v, solved line by line (line_solve.lines), the cross terms of the other
direction lagged (cross_terms), the x-y and y-x sweeps averaged: one symmetric block
Gauss-Seidel sweep (docs/numerics2d.md §3). One row (a 1D run): the x-line solve alone.
"""
import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.model import excess_pressure_coeffs
from dilaflow.model.phases import drag_is_rigid
from dilaflow.numerics.sources.coupling import reduced_mass
from dilaflow.numerics.sources.cells import (Q_PHI, Q_U, Q_Q, Q_BETA, Q_ACT, Q_NF, Q_VA,
    Q_UA, Q_QN, Q_STK, Q_QH, Q_S, Q_V, ghost_end, ghost_ends, line_range, pos, within, ydim,
    ONE_ROW, OFF, ON, R_V, R_VA, R_PIC, R_PIC2, R_QH, R_QN, NO_ROW, AX_X, AX_Y)
from dilaflow.numerics.sources.line_solve import lines
from dilaflow.numerics.sources.lines import window_stamp
from dilaflow.numerics.state import ROW_M
from dilaflow.numerics.uindex import ix


@kernel(inline="always")
def _inner(ng, NY, NX, box):
    """Interior part of the box: (j0, j1, i0, i1); and whether the box is the whole array."""
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    return j0, j1, i0, i1, box == (0, NY, 0, NX)


@kernel(parallel=True)
def cross_terms(Q, b2, other, d, ng, qrow, P, box, prow, qrow2=-1, prow2=-1):
    """Pi^c, p^c|b (rows prow, prow + 1) of the interior part of the box from (A_o, D_o)
    of direction `other` (q from rows qrow + other); 0 in inactive cells. If qrow2 >= 0,
    also those of q from rows qrow2 + other into rows prow2, prow2 + 1, in the same pass
    (each the same numbers as computed alone)."""
    NY, NX = Q.shape[1], Q.shape[2]
    j0, j1, i0, i1, _ = _inner(ng, NY, NX, box)
    dj, di = (0, ix(1)) if other == 0 else (1, ix(0))
    two = qrow2 >= 0
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            Q[prow, j, i] = 0.0
            Q[prow + 1, j, i] = 0.0
            if two:
                Q[prow2, j, i] = 0.0
                Q[prow2 + 1, j, i] = 0.0
            if Q[Q_ACT, j, i] <= 0.0:
                continue
            db = b2[j + dj, i + di] - b2[j - dj, i - di]
            h, phi, beta = Q[Q_S, j, i], Q[Q_PHI, j, i], Q[Q_BETA, j, i]   # Darcy over s
            for k in range(2 if two else 1):
                qr, pr = (qrow, prow) if k == 0 else (qrow2, prow2)
                q = Q[qr + other, j, i]
                Ao = q * db / (2.0 * d)
                Do = (Q[qr + other, j + dj, i + di] - Q[qr + other, j - dj, i - di]) / (2.0 * d)
                eb0, _, em0, _ = excess_pressure_coeffs(phi, h, beta, Ao, Do, P)
                Q[pr, j, i] = h * em0
                Q[pr + 1, j, i] = eb0


@kernel(parallel=True)
def new_q(Q, axis, ng, GM, box, vrow):
    """q' = (1 - phi)(u' - v') of direction axis (v', u' in rows vrow + axis, vrow + 2 +
    axis) into Q_QN + axis on the box (interior cells; the others keep the input q),
    and, where the box is the whole array, in the first ghosts of every line through
    its ghost map."""
    NY, NX = Q.shape[1], Q.shape[2]
    ja, jb, ia, ib = box
    j0, j1, i0, i1, full = _inner(ng, NY, NX, box)
    r = Q_QN + axis
    for j in prange(ja, jb):
        for i in range(ix(ia), ix(ib)):
            Q[r, j, i] = Q[Q_Q + axis, j, i]
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            Q[r, j, i] = (1.0 - Q[Q_PHI, j, i]) * (Q[vrow + 2 + axis, j, i]
                                                  - Q[vrow + axis, j, i])
    if not full:
        return
    l0, nl, N = line_range(axis, NY, NX, ng)
    for k in prange(nl):
        line = l0 + k
        for side in range(2):
            src, sgn = int(GM[axis, line, 2 * side]), GM[axis, line, 2 * side + 1]
            g = ng - 1 if side == 0 else N - ng
            if src >= 0:
                jg, ig = pos(axis, line, g)
                js, is_ = pos(axis, line, src)
                Q[r, jg, ig] = sgn * Q[r, js, is_]


@kernel   # serial: little work per call (docs/performance.md, "First run")
def copy_rows(Q, dst, src, nrows, box):
    """Q[dst + r] = Q[src + r], r < nrows, on the box."""
    ja, jb, ia, ib = box
    for j in prange(ja, jb):
        for r in range(nrows):
            for i in range(ix(ia), ix(ib)):
                Q[dst + r, j, i] = Q[src + r, j, i]


@kernel(parallel=True)
def held_q(Q, dt, ng, GM, P, box):
    """Input q of stage A (rows Q_QH) for the lagged cross force of the first line family,
    on the box: the drag-relaxed q (Q_Q), but in a stuck cell, whose grains are held at
    v = 0, the relaxed q of its pore fluid alone, (1 - phi) u rho_f n_f / (rho_f n_f + dt
    beta s) (0 with the rigid drag; s the saturated thickness); where the box is the
    whole array, first ghosts of every line through its ghost map."""
    NY, NX = Q.shape[1], Q.shape[2]
    ja, jb, ia, ib = box
    j0, j1, i0, i1, full = _inner(ng, NY, NX, box)
    rf = P.rho_f
    for j in prange(ja, jb):
        for i in range(ix(ia), ix(ib)):
            for a in range(2):
                Q[Q_QH + a, j, i] = Q[Q_Q + a, j, i]
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            if Q[Q_STK, j, i] <= 0.0:
                continue
            mu = rf * Q[Q_NF, j, i] if Q[Q_ACT, j, i] > 0.0 else 0.0
            f = 0.0
            if not drag_is_rigid(P) and mu > 0.0:
                f = mu / (mu + dt * Q[Q_BETA, j, i] * Q[Q_S, j, i])
            for a in range(2):
                Q[Q_QH + a, j, i] = (1.0 - Q[Q_PHI, j, i]) * f * Q[Q_U + a, j, i]
    if not full:
        return
    for t in range(ghost_ends(Q, ng)):
        axis, src, sgn, jg, ig, js, is_ = ghost_end(Q, GM, ng, t)
        if src >= 0:
            Q[Q_QH + axis, jg, ig] = sgn * Q[Q_QH + axis, js, is_]


@kernel(inline="always")   # orchestration: no module of its own (numerics/__init__.py)
def _sweeps(U, Q, b2, dx, dy, dt, ng, P, lt, gy, box):
    """The x-y sweep on the v, u of rows Q_V, Q_U and the y-x sweep on those of rows Q_VA,
    Q_UA: x-lines (x-y, cross force from the input q_y), y-lines of both
    sweeps in one pass (x-y: from the updated q_x; y-x: from the input q_x; the same
    matrices), x-lines (y-x: from its updated q_y). Each line family of a sweep sees the
    same inputs as when the two sweeps ran one after the other."""
    LU, LS, LB, LT, GM, WIN, NN, ST = lt
    cross_terms(Q, b2, AX_Y, dy, ng, R_QH, P, box, R_PIC, NO_ROW, NO_ROW)
    lines(U, Q, b2, AX_X, dx, dt, ng, P, LU, LS, LB, LT, GM, box, R_V, WIN, window_stamp(ST),
          R_PIC, R_V, R_PIC, OFF, gy, NN)
    new_q(Q, AX_X, ng, GM, box, R_V)
    cross_terms(Q, b2, AX_X, dx, ng, R_QN, P, box, R_PIC, R_QH, R_PIC2)
    lines(U, Q, b2, AX_Y, dy, dt, ng, P, LU, LS, LB, LT, GM, box, R_V, WIN, window_stamp(ST),
          R_PIC, R_VA, R_PIC2, ON, gy, NN)
    new_q(Q, AX_Y, ng, GM, box, R_VA)
    cross_terms(Q, b2, AX_Y, dy, ng, R_QN, P, box, R_PIC, NO_ROW, NO_ROW)
    lines(U, Q, b2, AX_X, dx, dt, ng, P, LU, LS, LB, LT, GM, box, R_VA, WIN, window_stamp(ST),
          R_PIC, R_V, R_PIC, OFF, gy, NN)


@kernel   # serial: little work per call (docs/performance.md, "First run")
def coupled_cells(U, Q, ng, P, box):
    """Interior cells (of the active box) the line solves would change: stuck (v := 0) or
    active with a reduced mass mu > 0 (drag and stresses act); all of them with the rigid
    drag (centre of mass velocity). Where none, the stage is the identity but for ACT :=
    0 where mu = 0 (relative_solve's 'no coupling' rule), which this kernel writes.
    Outside the box no cell is stuck or active, so the count is > 0 exactly when it is
    over the whole interior."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        n = _coupled_count(U, Q, j0, i0, i1, P)
    else:
        cnt = np.zeros(NY, dtype=np.int64)
        for j in prange(j0, j1):
            cnt[j] = _coupled_count(U, Q, j, i0, i1, P)
        n = cnt.sum()
    if n == 0:
        for j in prange(j0, j1):
            for i in range(i0, i1):
                Q[Q_ACT, j, i] = 0.0
    return n


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of coupled_cells
def _coupled_count(U, Q, j, i0, i1, P):
    """coupled_cells' count on row j, columns i0 .. i1 - 1."""
    cnt = 0
    for i in range(i0, i1):
        if drag_is_rigid(P) or Q[Q_STK, j, i] > 0.0:
            cnt += 1
        elif Q[Q_ACT, j, i] > 0.0:
            if reduced_mass(U[ROW_M, j, i], Q[Q_NF, j, i], P) > 0.0:
                cnt += 1
    return cnt


@kernel(inline="always")   # orchestration: no module of its own (numerics/__init__.py)
def relative_stage(U, Q, b2, dx, dy, dt, ng, P, lt, gy, box, with_q):
    """Stage A: mean of the x-y and y-x block Gauss-Seidel sweeps; on one
    row (a 1D run) the x-line solve alone, whose cross terms (rows Q_PIC) stay 0.
    Skipped where no cell is coupled (phi = 0 limit, rho_f = 0, dry, ...:
    coupled_cells). The passes run on box (the active region of the source box).
    with_q: also q' of both directions from the output v, u into rows Q_QN (new_q
    on the box), in the averaging pass where the box is not the whole array."""
    fused = False                        # q' computed in the averaging pass
    GM = lt[4]
    two_d = ydim(U)
    if coupled_cells(U, Q, ng, P, box) > 0:
        if not ONE_ROW and two_d:
            held_q(Q, dt, ng, GM, P, box)
            copy_rows(Q, R_VA, R_V, 4, box)                # v, u -> rows of the y-x order
            _sweeps(U, Q, b2, dx, dy, dt, ng, P, lt, gy, box)
            fused = with_q and box != (0, Q.shape[1], 0, Q.shape[2])   # whole: ghosts of q'
            average(Q, ng, box, fused)
        else:
            LU, LS, LB, LT, _, WIN, NN, ST = lt
            lines(U, Q, b2, AX_X, dx, dt, ng, P, LU, LS, LB, LT, GM, box, R_V, WIN,
                  window_stamp(ST), R_PIC, R_V, R_PIC, OFF, gy, NN)
    if with_q and not fused:
        new_q(Q, AX_X, ng, GM, box, R_V)
        if not ONE_ROW and two_d:
            new_q(Q, AX_Y, ng, GM, box, R_V)


@kernel   # serial: little work per call (docs/performance.md, "First run")
def average(Q, ng, box, with_q):
    """v, u := the mean of the x-y order (rows Q_V, Q_U) and the y-x order (Q_VA, Q_UA);
    with_q: q' = (1 - phi)(u - v) of the mean into rows Q_QN as well (new_q's interior
    values; the box must lie in the interior: new_q's other cells are then none)."""
    NY, NX = Q.shape[1], Q.shape[2]
    j0, j1, i0, i1, _ = _inner(ng, NY, NX, box)
    for j in prange(j0, j1):
        for a in range(2):
            for i in range(ix(i0), ix(i1)):
                v = 0.5 * (Q[Q_VA + a, j, i] + Q[Q_V + a, j, i])
                u = 0.5 * (Q[Q_UA + a, j, i] + Q[Q_U + a, j, i])
                Q[Q_V + a, j, i] = v
                Q[Q_U + a, j, i] = u
                if with_q:
                    Q[Q_QN + a, j, i] = (1.0 - Q[Q_PHI, j, i]) * (u - v)
