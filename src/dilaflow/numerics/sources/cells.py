"""Scratch layout and per-cell primitives of the source step (docs/sources.md, "Contract";
its boxes: docs/numerics2d.md §5), one code for both dimensions (docs/architecture.md, "One
source step, one transport, one set of reductions for both dimensions": a 1D run is one
row, whose y rows of the scratch stay 0). The scratch Q (NQ, NY, NX) is allocated once per
solve; vector quantities take two consecutive rows (x then y): Q_V + a is v_x (a = 0) or
v_y (a = 1).
"""
import math

import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.model import drag_beta
from dilaflow.model.pressure import saturated_thickness
from dilaflow.model.phases import drag_is_rigid, fluid_at_pore_velocity, one_fluid_velocity
from dilaflow.numerics.sources.coupling import reduced_mass
from dilaflow.numerics.state import COMP, ROW_HF, ROW_M, ROW_MV, ROW_N, ROW_NU, ROW_QF
from dilaflow.numerics.uindex import ONE

Q_H, Q_PHI, Q_V, Q_U, Q_UF, Q_Q, Q_G, Q_W = 0, 1, 2, 4, 6, 8, 10, 12
Q_BETA, Q_ACT, Q_PHI0, Q_T, Q_NF, Q_DIVQ, Q_AQ, Q_ALPHA = 14, 15, 16, 17, 18, 19, 20, 21
Q_PIC2, Q_PC2, Q_PIC, Q_PC, Q_VA, Q_UA, Q_QN = 22, 23, 24, 25, 26, 28, 30
Q_STK, Q_CA, Q_CB, Q_CC, Q_CPI, Q_CPB = 32, 33, 34, 35, 36, 37   # stick flag, Psi coeffs
Q_VI, Q_UI, Q_PIP0, Q_PBP0 = 38, 40, 42, 43    # input v, u, Phi-parts (stick iteration)
Q_QH = 44                                      # input q of stage A, grains held where stuck
# v and u rows are adjacent (stage_a, stick copy both in one pass of 4 rows;
# the line solves find u at the v row + 2)
assert Q_U == Q_V + 2 and Q_UA == Q_VA + 2 and Q_UI == Q_VI + 2
assert Q_PC == Q_PIC + 1 and Q_PC2 == Q_PIC2 + 1   # cross terms: (Pi^c, p^c|b) rows
Q_SG = 46                 # the speed |v| whose |v| / h_m is the shear rate of the dilatancy
Q_SLO, Q_SHI = 47, 48     # the bracket of the speed at the fixed point (stages.shear_update)
Q_S = 49                  # saturated thickness s (= h_m where h_f >= 0): drag and Darcy column
Q_SAVE_U = 50             # the state rows the coupled passes change, kept for a next pass
SAVE_U = (ROW_N, ROW_HF, ROW_NU, ROW_QF, ROW_NU + COMP, ROW_QF + COMP)   # n, h_f, n u, h_f u_f
Q_SAVE_Q = Q_SAVE_U + len(SAVE_U)
SAVE_Q = (Q_V, Q_V + 1, Q_U, Q_U + 1, Q_UF, Q_UF + 1, Q_H, Q_PHI, Q_BETA, Q_NF, Q_T, Q_CPI,
          Q_CPB, Q_ACT, Q_S)
Q_VS = Q_SAVE_Q + len(SAVE_Q)   # v, u that stage A starts from (the A-B fixed point)
Q_J = Q_VS + 4                  # the friction impulse on the grains of stage B (2 rows)
NQ = Q_J + 2
EPS_PHASE = 1e-14      # a phase with volume <= EPS_PHASE h_m is absent: moves with the other


@kernel(forceinline=True)
def pore_fluid(n, hf, qn, qf):
    """(n_a, n_a u): the pore fluid present and its momentum, from the rows n, h_f, n u,
    h_f u_f of one component (docs/model.md §11, docs/sources.md "Unsaturated columns").
    Where h_f < 0 the missing fluid -h_f moves with the pore fluid (u_f := u): the rows
    hold n u and h_f u, so n_a = n + h_f and n_a u = (n u) + (h_f u_f). Elsewhere n and
    n u. The one reading of the pore fluid of a state; its writers (stages._dilate,
    pore_flux.fluid_momenta) write n u and h_f u where h_f < 0."""
    if hf < 0.0:
        return n + hf, qn + qf
    return n, qn


@kernel(forceinline=True)
def one_velocity(n, hf, qn, qf, u0):
    """(n u, h_f u_f) of one component with the pore fluid and the rest of the fluid moving
    at one velocity u = u_f = (q_n + q_f)/(n + h_f), the fluid's momentum kept (u0 where
    n + h_f <= 0). The rows' rule where h_f < 0 (u_f := u, pore_fluid), the simplified
    model's, and that of a column an update took from h_f < 0 to h_f > 0: there u_f =
    q_f/h_f has no meaning (the row held the missing fluid's h_f u; a 0.2 mm layer read
    81 m/s from it), so the fluid that refilled the pores and the new upper fluid leave
    together."""
    tot = n + hf
    uc = (qn + qf) / tot if tot > 0.0 else u0
    return n * uc, hf * uc


@kernel
def phase_velocities(m, n, hf, qm, qn, qf, P):
    """(v, u, u_f) of one component: degenerate phases take the centre-of-mass velocity;
    the simplified model merges u, u_f. The pore fluid is pore_fluid's (n_a, n_a u); u_f =
    u where h_f <= h_dry."""
    h = m + n
    n, qn = pore_fluid(n, hf, qn, qf)
    rs, rf = P.rho_s, P.rho_f
    small = EPS_PHASE * h
    if m > small and n > small:
        v, u = qm / m, qn / n
    elif m > small:
        v = qm / m
        u = v
    elif n > small:
        u = qn / n
        v = u
    elif h > 0.0 and rs * m + rf * n > 0.0:
        v = (rs * qm + rf * qn) / (rs * m + rf * n)
        u = v
    else:
        v, u = 0.0, 0.0
    uf = qf / hf if hf > P.h_dry else u
    if one_fluid_velocity(P):
        tot = n + hf
        if tot > 0.0 and hf > P.h_dry:
            u = (qn + qf) / tot
        uf = u
    return v, u, uf


@kernel(forceinline=True)
def norm2(x, y):
    """|(x, y)|: math.hypot, or |x| where y is 0 (the same number without the libm call:
    every cell of a 1D run)."""
    return abs(x) if y == 0.0 else math.hypot(x, y)


@kernel(inline="always")
def ncomp(U):
    """Velocity components nd of a state U (3 + 3 nd rows)."""
    return (U.shape[0] - ROW_MV) // COMP


ONE_ROW = False    # True in the one-row twins (jit.serial(..., one_row=True)): there the
                   # branches "if not ONE_ROW and ydim(U):" are pruned before typing
# Flags, and the rows and axes that the line passes of stage A take, as typed values, not
# literals: one compile for every value (docs/performance.md, "First run").
ON, OFF = np.True_, np.False_
R_V, R_VA, R_VI, R_PIC, R_PIC2, R_QH, R_QN, R_VS, NO_ROW = (
    np.int64(r) for r in (Q_V, Q_VA, Q_VI, Q_PIC, Q_PIC2, Q_QH, Q_QN, Q_VS, -1))
AX_X, AX_Y = np.int64(0), np.int64(1)


@kernel(inline="always")
def whole_box(A):
    """The box of the whole array A (rows, NY, NX): (0, NY, 0, NX), four int64 (a literal
    0 would type it apart from the other boxes, a second compile of its callees)."""
    return np.int64(0), A.shape[1], np.int64(0), A.shape[2]


@kernel(inline="always")
def ydim(A):
    """The array (rows, NY, NX) has a y direction (NY > 1); else it is one row of a 1D
    run, without y ghosts."""
    return A.shape[1] > 1


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def cell_primitives(U, Q, j, i, dt, P):
    """Rows H, PHI, S, V, U, UF, Q, G, NF, ACT of cell (j, i) from the state; q is the
    drag-relaxed one for dt > 0 (per component, below), else (1 - phi)(u - v).
    The pore fluid is n_a = n + min(h_f, 0) over the saturated thickness s (docs/model.md
    §11): G = n_a (u - v) = s q, the drag beta s (u - v) relaxes q."""
    m, n, hf = U[ROW_M, j, i], U[ROW_N, j, i], U[ROW_HF, j, i]
    h = m + n
    phi = m / h if h > 0.0 else 0.0
    na = n + hf if hf < 0.0 else n                         # n_a (pore_fluid)
    s = saturated_thickness(phi, h, hf)
    Q[Q_H, j, i] = h
    Q[Q_S, j, i] = s
    Q[Q_PHI, j, i] = phi
    Q[Q_BETA, j, i] = drag_beta(phi, P)
    nd = ncomp(U)
    for a in range(nd):
        rmv, rnu, rqf = ROW_MV + COMP * a, ROW_NU + COMP * a, ROW_QF + COMP * a
        v, u, uf = phase_velocities(m, n, hf, U[rmv, j, i], U[rnu, j, i], U[rqf, j, i], P)
        Q[Q_V + a, j, i] = v
        Q[Q_U + a, j, i] = u
        Q[Q_UF + a, j, i] = uf
        Q[Q_G + a, j, i] = na * (u - v)                    # G = n_a (u - v) = s q
    Q[Q_NF, j, i] = fluid_at_pore_velocity(na, max(hf, 0.0), P)
    sm = EPS_PHASE * h
    act = h > P.h_dry and m > sm and na > sm
    Q[Q_ACT, j, i] = 1.0 if act else 0.0
    Q[Q_STK, j, i] = 0.0
    f = 1.0
    if drag_is_rigid(P):
        f = 0.0
    elif dt > 0.0:
        mu = reduced_mass(m, Q[Q_NF, j, i], P) if act else 0.0
        if mu > 0.0:
            f = mu / (mu + dt * Q[Q_BETA, j, i] * s)
    for a in range(nd):
        w = Q[Q_U + a, j, i] - Q[Q_V + a, j, i]
        if f != 1.0:
            w *= f
        Q[Q_Q + a, j, i] = (1.0 - phi) * w


@kernel(forceinline=True)
def line_range(axis, NY, NX, ng):
    """(l0, nl, N): the interior lines of direction axis (0: rows, 1: columns) are
    l0 .. l0 + nl - 1, each of N cells (ghosts included); one row without y ghosts where
    NY = 1."""
    if axis == 0:
        g = ng if NY > 1 else 0
        return g, NY - 2 * g, NX
    return ng, NX - 2 * ng, NY


@kernel
def pos(axis, line, p):
    """(j, i) of position p on line `line` of direction axis (0: rows, 1: columns)."""
    if axis == 0:
        return line, p
    return p, line


@kernel(inline="always")
def ghost_ends(A, ng):
    """The number of line ends of the ghost map of A (rows, NY, NX): two per interior line of
    each direction (of x alone in one row), numbered by ghost_end."""
    NY, NX = A.shape[1], A.shape[2]
    n = 2 * line_range(0, NY, NX, ng)[1]
    return n + 2 * line_range(1, NY, NX, ng)[1] if ydim(A) else n


@kernel(inline="always")
def ghost_end(A, GM, ng, t):
    """Line end t of the ghost map GM (the x lines' ends, low then high, then the y lines'):
    (axis, src, sgn, jg, ig, js, is_): the first ghost (jg, ig) of that end, the position
    src on the line of the cell it copies (< 0: none; (js, is_) is then the nearest
    interior cell) and the sign of its normal momentum."""
    NY, NX = A.shape[1], A.shape[2]
    axis = 0
    l0, nl, N = line_range(0, NY, NX, ng)
    if t >= 2 * nl:
        axis, t = 1, t - 2 * nl
        l0, nl, N = line_range(1, NY, NX, ng)
    line, side = l0 + t // 2, t % 2
    src, sgn = int(GM[axis, line, 2 * side]), GM[axis, line, 2 * side + 1]
    jg, ig = pos(axis, line, ng - 1 if side == 0 else N - ng)
    js, is_ = pos(axis, line, src if src >= 0 else (ng if side == 0 else N - ng - 1))
    return axis, src, sgn, jg, ig, js, is_


def new_scratch(NY, NX):
    return np.zeros((NQ, NY, NX))


BOX_MARGIN = np.int64(4)    # cells between the occupied cells and the edge of the source box


@kernel(inline="always")
def within(box, lo, hi, NY, NX):
    """(j0, j1, i0, i1): the rows j0 .. j1 - 1 and columns i0 .. i1 - 1 of the box
    (ja, jb, ia, ib) that lie in lo .. N - hi - 1; the whole box (0, NY, 0, NX) gives
    exactly lo .. N - hi - 1. NY = 1 (a 1D run: no y ghosts): the row of the box."""
    ja, jb, ia, ib = box
    if NY == 1:
        return max(ja, 0), min(jb, 1), max(ia, lo), min(ib, NX - hi)
    return max(ja, lo), min(jb, NY - hi), max(ia, lo), min(ib, NX - hi)


@kernel   # serial: little work per call (docs/performance.md, "First run")
def occupied_box(U, ng, w):
    """The box (ja, jb, ia, ib) of the interior cells that are not empty (some of m, n,
    h_f non-zero), widened by w cells; the whole array (0, NY, 0, NX) where it would come
    within w cells of a ghost, or where every cell is empty (or the state is one row)."""
    NY, NX = U.shape[1], U.shape[2]
    if NY == 1:
        return 0, NY, 0, NX
    lo = np.full(NY, NX, dtype=np.int64)
    hi = np.full(NY, -1, dtype=np.int64)
    for j in prange(ng, NY - ng):
        for i in range(ng, NX - ng):
            if U[ROW_M, j, i] != 0.0 or U[ROW_N, j, i] != 0.0 or U[ROW_HF, j, i] != 0.0:
                lo[j] = min(lo[j], i)
                hi[j] = max(hi[j], i)
    return widened_box(lo, hi, ng, w, NY, NX)


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def plain_fluid(U, j, i, h_dry):
    """Cell (j, i) holds no mixture and nothing the source step changes: m = n = 0, the
    grain and pore momenta 0, and an upper fluid thicker than h_dry or without momentum
    (an empty cell is one); its step is the identity (docs/performance.md, "What the
    one-row path does")."""
    if U[ROW_M, j, i] != 0.0 or U[ROW_N, j, i] != 0.0 or U[ROW_HF, j, i] < 0.0:
        return False
    dry = U[ROW_HF, j, i] <= h_dry
    for a in range(ncomp(U)):
        if U[ROW_MV + COMP * a, j, i] != 0.0 or U[ROW_NU + COMP * a, j, i] != 0.0:
            return False
        if dry and U[ROW_QF + COMP * a, j, i] != 0.0:
            return False
    return True


@kernel
def mixture_box(U, ng, w, P):
    """One row (a 1D run, NY = 1): the box (0, 1, ia, ib) of the cells that are not a
    plain fluid, widened by w cells, a side within w cells of a ghost or with flagged
    ghosts taking that side's ghosts; the whole row where no cell is flagged or with
    one_fluid_velocity (docs/performance.md, "What the one-row path does")."""
    NX = U.shape[2]
    z = np.int64(0)
    if one_fluid_velocity(P):
        return z, np.int64(1), z, NX
    lo, hi = z, NX - 1    # the first and the last flagged cell, from each end; a flagged
    #                       ghost (inflow data beside a plain fluid) takes its side's ghosts
    while lo <= hi and plain_fluid(U, 0, lo, P.h_dry):
        lo += 1
    if lo > hi:
        return z, np.int64(1), z, NX
    while plain_fluid(U, 0, hi, P.h_dry):
        hi -= 1
    ia = lo - w if lo - w >= ng else z
    ib = hi + w + 1 if hi + w < NX - ng else NX
    return z, np.int64(1), ia, ib


@kernel(inline="always")
def widened_box(lo, hi, ng, w, NY, NX):
    """The box (ja, jb, ia, ib) of the interior cells flagged in rows ng .. NY - ng - 1
    (row j: columns lo[j] .. hi[j], none where hi[j] < 0) widened by w cells; the whole
    array (0, NY, 0, NX) where the widened box would reach a ghost cell or where no cell
    is flagged."""
    ja, jb, ia, ib = NY, -1, NX, -1
    for j in range(ng, NY - ng):
        if hi[j] >= 0:
            ja, jb = min(ja, j), j
            ia, ib = min(ia, lo[j]), max(ib, hi[j])
    if jb < 0 or ja - w < ng or jb + w >= NY - ng or ia - w < ng or ib + w >= NX - ng:
        return 0, NY, 0, NX
    return ja - w, jb + w + 1, ia - w, ib + w + 1


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def centred_A_divq(Q, row, b2, dx, dy, j, i):
    """A = q . grad b and div q of cell (j, i), centred, q = (Q[row], Q[row + 1])."""
    A = Q[row, j, i] * (b2[j, i + ONE] - b2[j, i - ONE]) / (2.0 * dx)
    divq = (Q[row, j, i + ONE] - Q[row, j, i - ONE]) / (2.0 * dx)
    if ydim(Q):
        A += Q[row + 1, j, i] * (b2[j + 1, i] - b2[j - 1, i]) / (2.0 * dy)
        divq += (Q[row + 1, j + 1, i] - Q[row + 1, j - 1, i]) / (2.0 * dy)
    return A, divq


@kernel(inline="always")
def empty(U, j, i):
    """No grains, no pore fluid, no upper fluid (exactly)."""
    return U[ROW_M, j, i] == 0.0 and U[ROW_N, j, i] == 0.0 and U[ROW_HF, j, i] == 0.0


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
