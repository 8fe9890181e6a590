"""Stage A of the 2D source step: implicit drag + Model (II) stresses for the relative
velocity w = u - v (docs/numerics2d.md §5.2).

Each grid line is gathered into the 1D layout (U (6, N), S (NS, N), b (N), momenta of the
line's direction) and solved by the 1D kernel sources_coupling.relative_solve (the SPD
tridiagonal of the dissipation potential along that line, ghost folding, cyclic seams).
The excess-pressure stresses couple q_x and q_y through A = q.grad b and div q; the part
of the force on the x-line that comes from (A_y, D_y) = (q_y d_y b, d_y q_y) (and vice
versa) enters the line's right-hand side explicitly (lagged): F^c = (1 - phi)(d Pi^c +
p^c|b d b) with Pi^c, p^c|b the pressures of physics.excess_pressure_coeffs at (A_o, D_o).
The two lines families are taken in both orders (x then y with the updated q_x, y then x)
and the results averaged: one symmetric block Gauss-Seidel sweep of the backward-Euler
system (symmetric under x <-> y; in the stiff limit it projects onto the kernel of the
stresses instead of oscillating like a block-Jacobi step).
"""
import numpy as np
from numba import int64, prange

from ..jit import kernel
from ..physics import excess_pressure_coeffs
from .sources_common import (NS, S_H, S_PHI, S_V, S_U, S_Q, S_BETA, S_ACT, S_A,
                             S_B, S_C, S_PIPHI, S_PBPHI, S_NF, S_V2, S_U2, ghost_map)
from .sources_coupling import reduced_mass, relative_solve_n
from .uindex import ONE, ix
from .sources_common import S_STK
from .sources2d_common import (Q_H, Q_PHI, Q_V, Q_U, Q_Q, Q_BETA, Q_ACT, Q_NF,
                               Q_PIC, Q_PIC2, Q_VA, Q_UA, Q_QN, Q_STK, Q_CA,
                               Q_CB, Q_CC, Q_CPI, Q_CPB, Q_QH, pos, widened_box,
                               within)


NBLK = 64           # line blocks of a sweep: one set of 1D buffers each, reused line by line


class LineScratch:
    """1D-layout buffers of the line blocks (allocated once per solve): a block's lines
    are solved one after the other in its buffers, which so stay in cache."""

    def __init__(self, NY, NX):
        n = max(NY, NX)
        nb = min(n, NBLK)
        self.U = np.zeros((nb, 6, n))
        self.S = np.zeros((nb, NS, n))
        self.b = np.zeros((nb, n))
        self.tri = np.zeros((nb, 7, n))     # lo, di, up, r, x, r2, x2 (relative_solve_n)
        self.gmap = np.zeros((2, n, 4))      # srcL, sgnL, srcR, sgnR per axis and line
        self.win = np.full((2, n, 3), -1, dtype=np.int64)   # off, Nw, stamp (line_solve)
        self.stamp = 0                       # source steps so far (sources2d.source_step2d)
        self.box = (0, NY, 0, NX)            # occupied box of the last source step and
        self.done = (0, NY, 0, NX)           # the box it ran on (sources2d.source_step2d)


@kernel(_nrt=False)   # no refcounts: kernels/__init__.py
def _build(U, Q, b2, axis, line, off, N, ng, vrow, vrow2, two, Ul, Sl, bl):
    """Cells off .. off + N - 1 of the line into the 1D layout (positions 0 .. N - 1):
    the rows that _cross_shift and sources_coupling.relative_solve read (of U only m;
    the other rows of Ul are left as they are); v and u of the line's component from
    rows vrow + axis and vrow + 2 + axis (if two, the second pair from vrow2 + axis,
    vrow2 + 2 + axis into S_V2, S_U2). One copy loop per source row (row lines:
    contiguous copies). q (row S_Q) only in the two first ghosts (positions ng - 1 and
    N - ng): the solve reads it nowhere else (sources_coupling._boundary)."""
    _gather(U, 0, line, off, N, axis == 0, Ul, 0)
    _gather_b(b2, line, off, N, axis == 0, bl)
    _gather(Q, vrow + axis, line, off, N, axis == 0, Sl, S_V)
    _gather(Q, vrow + 2 + axis, line, off, N, axis == 0, Sl, S_U)
    if two:
        _gather(Q, vrow2 + axis, line, off, N, axis == 0, Sl, S_V2)
        _gather(Q, vrow2 + 2 + axis, line, off, N, axis == 0, Sl, S_U2)
    for k in range(len(_ROWS)):
        src, dst = _ROWS[k]
        _gather(Q, src, line, off, N, axis == 0, Sl, dst)
    for p in (ng - 1, N - ng):
        j, i = pos(axis, line, off + p)
        Sl[S_Q, p] = Q[Q_Q + axis, j, i]


_ROWS = ((Q_H, S_H), (Q_PHI, S_PHI), (Q_BETA, S_BETA), (Q_ACT, S_ACT), (Q_NF, S_NF),
         (Q_STK, S_STK), (Q_CA, S_A), (Q_CB, S_B), (Q_CC, S_C), (Q_CPI, S_PIPHI),
         (Q_CPB, S_PBPHI))


@kernel(inline="always")
def _gather(A, r, line, off, N, row, D, d):
    """D[d, p] = A[r, cell off + p of the line]."""
    o = ix(off)
    if row:
        for p in range(ix(N)):
            D[d, p] = A[r, line, o + p]
    else:
        for p in range(ix(N)):
            D[d, p] = A[r, o + p, line]


@kernel(inline="always")
def _gather_b(b2, line, off, N, row, bl):
    """bl[p] = b2[cell off + p of the line]."""
    o = ix(off)
    if row:
        for p in range(ix(N)):
            bl[p] = b2[line, o + p]
    else:
        for p in range(ix(N)):
            bl[p] = b2[o + p, line]


@kernel(inline="always")
def _window(Q, axis, line, N, ng, srcL, srcR, p0, p1):
    """Part of the line the solve can change: (off, n) = the cells off .. off + n - 1,
    n = 0 where none; its cells with ACT > 0 or STK > 0 lie in p0 .. p1 - 1 (the box of
    lines). Only cells with ACT > 0 or STK > 0 are changed by the solve
    (relative_solve, _cross_shift: every other row is the identity and uncoupled), so
    the window is their range widened by ng + 1 cells per side (the widened cells are
    uncoupled, so its ends act as the identity rows of the whole line, and a stencil of
    _cross_shift never reaches past them); clipped to the line, whose ghosts then stay.
    Where a ghost is a periodic image and the widened range reaches an end of the line,
    the whole line (the seam couples the two ends). A line with dry ends matches the
    periodic pattern of ghost_map whatever its BCs; a window inside the line then gives
    the same solve, since the cells outside it are uncoupled identity rows (Thomas'
    elimination passes them exactly)."""
    c0, c1 = -1, -1
    ul = ix(line)
    for p in range(ix(p0), ix(p1)):
        j, i = pos(axis, ul, p)
        if Q[Q_ACT, j, i] > 0.0 or Q[Q_STK, j, i] > 0.0:
            if c0 < 0:
                c0 = int64(p)
            c1 = int64(p)
    if c0 < 0:
        return 0, 0
    lo, hi = c0 - ng - 1, c1 + ng + 2
    if lo <= 0 or hi >= N:
        if srcL == N - ng - 1 or srcR == ng:             # periodic pattern of ghost_map
            return 0, N
    lo = lo if lo > 0 else 0
    hi = hi if hi < N else N
    return lo, hi - lo


@kernel(parallel=True)
def ghost_maps(U, ng, LU, GM, axis):
    """sources_common.ghost_map of every interior line of direction axis (into GM). It
    reads only the 2 ng cells at each end, so those are gathered (4 ng cells: ends
    side by side, the far interior cell hi at 3 ng - 1) where the line is long enough."""
    NY, NX = U.shape[1], U.shape[2]
    nl = (NY if axis == 0 else NX) - 2 * ng
    nb = LU.shape[0]
    for blk in prange(nb):
        for k in range(blk * nl // nb, (blk + 1) * nl // nb):
            _ghost_map_line(U, ng, LU[blk], GM, axis, ng + k)


@kernel(_nrt=False)   # no refcounts: kernels/__init__.py
def _ghost_map_line(U, ng, Ul, GM, axis, line):
    NY, NX = U.shape[1], U.shape[2]
    N = NX if axis == 0 else NY
    o = 3 + 3 * axis
    M = 4 * ng if N >= 4 * ng else N
    for c in range(M):
        p = c if c < 2 * ng or M == N else N - M + c
        j, i = pos(axis, line, p)
        for r in range(3):
            Ul[r, c] = U[r, j, i]
            Ul[3 + r, c] = U[o + r, j, i]
    srcL, sgnL, srcR, sgnR = ghost_map(Ul[:, :M], ng)
    if srcL == M - ng - 1:                              # the far interior cell (periodic)
        srcL = N - ng - 1
    if srcR == M - ng - 1:                              # the right interior cell
        srcR = N - ng - 1
    GM[axis, line, 0], GM[axis, line, 1] = srcL, sgnL
    GM[axis, line, 2], GM[axis, line, 3] = srcR, sgnR


@kernel(_nrt=False)   # no refcounts: kernels/__init__.py
def _cross_shift(Q, axis, line, off, N, ng, d, dt, Ul, Sl, bl, srcL, srcR, P, prow, sv,
                 su):
    """Shift w0 = u - v (rows sv, su of Sl) by the lagged cross force of (Pi^c, p^c|b) in
    rows prow, prow + 1 of Q (mixture momentum kept); nothing where it is 0. The 1D
    layout holds the cells off .. off + N - 1 of the line."""
    rs, rf = P.rho_s, P.rho_f
    o, ul = ix(off), ix(line)
    for p in range(ix(ng), ix(N - ng)):
        pm = p - ONE if p > ng else ix(srcL if srcL >= 0 else ng)
        pp = p + ONE if p + ONE < N - ng else ix(srcR if srcR >= 0 else N - ng - 1)
        jm, im = pos(axis, ul, o + pm)
        jp, ip = pos(axis, ul, o + pp)
        j, i = pos(axis, ul, o + p)
        F = (1.0 - Sl[S_PHI, p]) * ((Q[prow, jp, ip] - Q[prow, jm, im]) / (2.0 * d)
                                    + Q[prow + 1, j, i] * (bl[p + ONE] - bl[p - ONE]) / (2.0 * d))
        m, nf = Ul[0, p], Sl[S_NF, p]
        held = Sl[S_STK, p] > 0.0                      # grains held at v = 0: fluid only
        mu = (rf * nf if held else reduced_mass(m, nf, P)) if Sl[S_ACT, p] > 0.0 else 0.0
        if F == 0.0 or mu <= 0.0:
            continue
        dw = -dt * F / mu
        if held:
            Sl[su, p] += dw
            continue
        v = Sl[sv, p] - rf * nf * dw / (rs * m + rf * nf)
        Sl[su, p] = v + (Sl[su, p] - Sl[sv, p]) + dw
        Sl[sv, p] = v


@kernel(_nrt=False)   # no refcounts: kernels/__init__.py
def line_solve(U, Q, b2, axis, line, d, dt, ng, P, Ul, Sl, bl, tri, gmap, p0, p1, vrow,
               win, stamp, prow, vrow2, prow2, two):
    """Implicit relative-velocity solve of one line; new v, u of the line's component
    (rows vrow + axis, vrow + 2 + axis) with the lagged cross force of rows prow, prow +
    1; if two, also those of rows vrow2 (+ 2) + axis with the cross force of rows prow2,
    prow2 + 1: the same matrix, so one gather, assembly and elimination serve both, and
    each comes out bit for bit as solved alone. Solved on the window of the line that it can
    change (_window; its cells that can change lie in p0 .. p1 - 1), nothing where
    none. win = (off, Nw, stamp) of the line: the window of the first solve of the line
    in this source step (stamp), reused by its later solves. Their windows can only be
    smaller: the cells with ACT > 0 or STK > 0 only lose members within a source step
    (the stick passes drop STK, the solves set ACT := 0 where mu = 0, nothing sets
    either), and a wider window gives the same solve (its extra cells are uncoupled
    identity rows; _window)."""
    N = U.shape[2] if axis == 0 else U.shape[1]
    srcL, sgnL, srcR, sgnR = int(gmap[0]), gmap[1], int(gmap[2]), gmap[3]
    if win[2] == stamp:
        off, Nw = win[0], win[1]
    else:
        off, Nw = _window(Q, axis, line, N, ng, srcL, srcR, p0, p1)
        win[0], win[1], win[2] = off, Nw, stamp
    if Nw == 0:
        return
    if off > 0:
        srcL, sgnL = -1, 1.0                 # window ends inside the line: no ghost map
    if off + Nw < N:
        srcR, sgnR = -1, 1.0
    elif srcR >= 0:
        srcR -= off
    # the line in the first Nw places of the whole (C-contiguous) buffers: constant strides
    _build(U, Q, b2, axis, line, off, Nw, ng, vrow, vrow2, two, Ul, Sl, bl)
    _cross_shift(Q, axis, line, off, Nw, ng, d, dt, Ul, Sl, bl, srcL, srcR, P, prow, S_V,
                 S_U)
    if two:
        _cross_shift(Q, axis, line, off, Nw, ng, d, dt, Ul, Sl, bl, srcL, srcR, P, prow2,
                     S_V2, S_U2)
    n = Nw - 2 * ng
    relative_solve_n(Ul, Sl, bl, Nw, d, dt, ng, P, srcL, sgnL, srcR, sgnR, tri[0, :n],
                     tri[1, :n], tri[2, :n], tri[3, :n], tri[4, :n], tri[5, :n],
                     tri[6, :n], two)
    o, ul = ix(off), ix(line)
    for p in range(ix(ng), ix(Nw - ng)):
        j, i = pos(axis, ul, o + p)
        Q[vrow + axis, j, i] = Sl[S_V, p]
        Q[vrow + 2 + axis, j, i] = Sl[S_U, p]
        Q[Q_ACT, j, i] = Sl[S_ACT, p]
        if two:
            Q[vrow2 + axis, j, i] = Sl[S_V2, p]
            Q[vrow2 + 2 + axis, j, i] = Sl[S_U2, p]


@kernel(parallel=True)
def lines(U, Q, b2, axis, d, dt, ng, P, LU, LS, LB, LT, GM, box, vrow, WIN, stamp, prow,
          vrow2, prow2, two):
    """line_solve on every interior line of direction axis that crosses the box (blocks
    of lines, one set of buffers each), with v, u in rows vrow, vrow + 2 (+ axis) and the
    cross terms in rows prow, prow + 1 (if two, also vrow2 with prow2). box: rows and columns that hold every cell the
    solve can change (active_box); the other lines have none, and the line's part
    outside the box none either. WIN (2, n, 3), stamp: the windows (line_solve)."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    l0, l1, p0, p1 = (j0, j1, i0, i1) if axis == 0 else (i0, i1, j0, j1)
    nl = l1 - l0
    nb = LU.shape[0]
    for blk in prange(nb):
        for k in range(blk * nl // nb, (blk + 1) * nl // nb):
            line_solve(U, Q, b2, axis, l0 + k, d, dt, ng, P, LU[blk], LS[blk], LB[blk],
                       LT[blk], GM[axis, l0 + k], p0, p1, vrow, WIN[axis, l0 + k], stamp,
                       prow, vrow2, prow2, two)


@kernel(parallel=True)
def active_box(Q, ng, sbox):
    """(ja, jb, ia, ib): the rows ja .. jb - 1 and columns ia .. ib - 1 that stage A
    reads or changes, i.e. the box of the cells it can change (ACT > 0 or STK > 0)
    widened by ng + 1 (the windows of line_solve, the centred stencils of cross_terms,
    new_q and the stick test). Where that box would reach a ghost cell (or no cell can
    change), the whole array (0, NY, 0, NX): then the ghost maps are applied as well.
    sbox: a box that holds every such cell (the source box)."""
    NY, NX = Q.shape[1], Q.shape[2]
    lo = np.full(NY, NX, dtype=np.int64)
    hi = np.full(NY, -1, dtype=np.int64)
    j0, j1, i0, i1 = within(sbox, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(i0, i1):
            if Q[Q_ACT, j, i] > 0.0 or Q[Q_STK, j, i] > 0.0:
                lo[j] = min(lo[j], i)
                hi[j] = max(hi[j], i)
    return widened_box(lo, hi, ng, ng + 1, NY, NX)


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
            h, phi, beta = Q[Q_H, j, i], Q[Q_PHI, j, i], Q[Q_BETA, j, i]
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
    N = NX if axis == 0 else NY
    nl = (NY if axis == 0 else NX) - 2 * ng
    for k in prange(nl):
        line = ng + k
        for side in range(2):
            src, sgn = int(GM[axis, line, 2 * side]), GM[axis, line, 2 * side + 1]
            g = ng - 1 if side == 0 else N - ng
            if src >= 0:
                jg, ig = pos(axis, line, g)
                js, is_ = pos(axis, line, src)
                Q[r, jg, ig] = sgn * Q[r, js, is_]


@kernel(parallel=True)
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
    beta h) (0 with the rigid drag); where the box is the whole array, first ghosts of
    every line through its ghost map."""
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
            if P.rigid_drag == 0 and mu > 0.0:
                f = mu / (mu + dt * Q[Q_BETA, j, i] * Q[Q_H, j, i])
            for a in range(2):
                Q[Q_QH + a, j, i] = (1.0 - Q[Q_PHI, j, i]) * f * Q[Q_U + a, j, i]
    if not full:
        return
    for axis in range(2):
        N = NX if axis == 0 else NY
        for k in range((NY if axis == 0 else NX) - 2 * ng):
            line = ng + k
            for side in range(2):
                src, sgn = int(GM[axis, line, 2 * side]), GM[axis, line, 2 * side + 1]
                if src >= 0:
                    jg, ig = pos(axis, line, ng - 1 if side == 0 else N - ng)
                    js, is_ = pos(axis, line, src)
                    Q[Q_QH + axis, jg, ig] = sgn * Q[Q_QH + axis, js, is_]


def _sweeps(U, Q, b2, dx, dy, dt, ng, P, ls, box):
    """The x-y sweep on the v, u of rows Q_V, Q_U and the y-x sweep on those of rows Q_VA,
    Q_UA (module doc): x-lines (x-y, cross force from the input q_y), y-lines of both
    sweeps in one pass (x-y: from the updated q_x; y-x: from the input q_x; the same
    matrices), x-lines (y-x: from its updated q_y). Each line family of a sweep sees the
    same inputs as when the two sweeps ran one after the other."""
    d = (dx, dy)
    args = (ls.U, ls.S, ls.b, ls.tri, ls.gmap)
    one = (Q_V, Q_PIC, False)                # no second set
    cross_terms(Q, b2, 1, dy, ng, Q_QH, P, box, Q_PIC)
    lines(U, Q, b2, 0, dx, dt, ng, P, *args, box, Q_V, ls.win, ls.stamp, Q_PIC, *one)
    new_q(Q, 0, ng, ls.gmap, box, Q_V)
    cross_terms(Q, b2, 0, dx, ng, Q_QN, P, box, Q_PIC, Q_QH, Q_PIC2)
    lines(U, Q, b2, 1, dy, dt, ng, P, *args, box, Q_V, ls.win, ls.stamp, Q_PIC, Q_VA,
          Q_PIC2, True)
    new_q(Q, 1, ng, ls.gmap, box, Q_VA)
    cross_terms(Q, b2, 1, dy, ng, Q_QN, P, box, Q_PIC)
    lines(U, Q, b2, 0, dx, dt, ng, P, *args, box, Q_VA, ls.win, ls.stamp, Q_PIC, *one)


@kernel(parallel=True)
def coupled_cells(U, Q, ng, P, box):
    """Interior cells (of the active box) the line solves would change: stuck (v := 0) or
    active with a reduced mass mu > 0 (drag and stresses act); all of them with the rigid
    drag (centre of mass velocity). Where none, the stage is the identity but for ACT :=
    0 where mu = 0 (relative_solve's 'no coupling' rule), which this kernel writes.
    Outside the box no cell is stuck or active, so the count is > 0 exactly when it is
    over the whole interior."""
    NY, NX = U.shape[1], U.shape[2]
    cnt = np.zeros(NY, dtype=np.int64)
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(i0, i1):
            if P.rigid_drag == 1 or Q[Q_STK, j, i] > 0.0:
                cnt[j] += 1
            elif Q[Q_ACT, j, i] > 0.0:
                if reduced_mass(U[0, j, i], Q[Q_NF, j, i], P) > 0.0:
                    cnt[j] += 1
    n = cnt.sum()
    if n == 0:
        for j in prange(j0, j1):
            for i in range(i0, i1):
                Q[Q_ACT, j, i] = 0.0
    return n


def relative_stage(U, Q, b2, dx, dy, dt, ng, P, ls, sbox, box=None, with_q=False):
    """Stage A (module doc): mean of the x-y and y-x block Gauss-Seidel sweeps; skipped
    where no cell is coupled (phi = 0 limit, rho_f = 0, dry, ...: coupled_cells). The
    whole-array passes run on active_box (computed here within the source box sbox
    unless given). with_q: also q' of both directions from the output v, u into rows
    Q_QN (new_q on the box), in the averaging pass where the box is not the whole array."""
    if box is None:
        box = active_box(Q, ng, sbox)
    fused = False                        # q' computed in the averaging pass
    if coupled_cells(U, Q, ng, P, box) > 0:
        held_q(Q, dt, ng, ls.gmap, P, box)
        copy_rows(Q, Q_VA, Q_V, 4, box)                # v, u -> rows of the y-x order
        _sweeps(U, Q, b2, dx, dy, dt, ng, P, ls, box)
        fused = with_q and box != (0, Q.shape[1], 0, Q.shape[2])   # whole: ghosts of q'
        average(Q, ng, box, fused)
    if with_q and not fused:
        new_q(Q, 0, ng, ls.gmap, box, Q_V)
        new_q(Q, 1, ng, ls.gmap, box, Q_V)


@kernel(parallel=True)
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
