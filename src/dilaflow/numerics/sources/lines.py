"""Stage A of the 2D source step: implicit drag + Model (II) stresses for the relative
velocity w = u - v (docs/numerics2d.md §3).

Each grid line is gathered into the 1D layout (U (6, N), S (NS, N), b (N), momenta of the
line's direction) and solved by the 1D kernel coupling.relative_solve (the SPD
tridiagonal of the dissipation potential along that line, ghost folding, cyclic seams).
Lines are taken GY at a time (lines, _group): gathered together, so that each cache line
of Q is read once for GY cells of adjacent columns, and their tridiagonal systems
eliminated together (coupling.thomas_lockstep), so that their chains of
divisions overlap.
The excess-pressure stresses couple q_x and q_y through A = q.grad b and div q; the part
of the force on the x-line that comes from (A_y, D_y) = (q_y d_y b, d_y q_y) (and vice
versa) enters the line's right-hand side explicitly (lagged): F^c = (1 - phi)(d Pi^c +
p^c|b d b) with Pi^c, p^c|b the pressures of model.pressure.excess_pressure_coeffs at (A_o, D_o).
The two lines families are taken in both orders (x then y with the updated q_x, y then x)
and the results averaged: one symmetric block Gauss-Seidel sweep of the backward-Euler
system (symmetric under x <-> y; in the stiff limit it projects onto the kernel of the
stresses instead of oscillating like a block-Jacobi step).
"""
import numpy as np
from numba import int64, prange

from dilaflow.jit import kernel
from dilaflow.model import excess_pressure_coeffs
from dilaflow.model.phases import drag_is_rigid
from dilaflow.numerics.sources.line_layout import (NS, S_H, S_PHI, S_V, S_U, S_Q, S_BETA, S_ACT, S_A,
                             S_B, S_C, S_PIPHI, S_PBPHI, S_NF, S_V2, S_U2, S_XP, S_XB,
                             S_XP2, S_XB2, ghost_map)
from dilaflow.numerics.sources.coupling import (reduced_mass, relative_solve_n, relative_update_n,
                               thomas_lockstep)
from dilaflow.numerics.uindex import ONE, ix
from dilaflow.numerics.sources.line_layout import (S_STK, RS_XP, RS_V, RS_U, RS_XP2, RS_V2,
                                                   RS_U2)
from dilaflow.numerics.sources.cells import (Q_PHI, Q_V, Q_U, Q_Q, Q_BETA, Q_ACT, Q_NF,
                               Q_PIC, Q_PIC2, Q_VA, Q_UA, Q_QN, Q_STK, Q_CA,
                               Q_CB, Q_CC, Q_CPI, Q_CPB, Q_QH, Q_S, line_range, pos,
                               widened_box, within, ydim, ONE_ROW, OFF, ON, R_V, R_VA,
                               R_PIC, R_PIC2, R_QH, R_QN, NO_ROW, AX_X, AX_Y)


NBLK = 64           # buffer sets of a sweep (1D layout, reused line by line): see lines
GY = 8              # lines per group: 8 doubles = one 64-byte cache line of a column
PB = 64             # positions per block of a column gather (_copy_in)


class LineScratch:
    """1D-layout buffers of the line passes (allocated once per solve): a pass runs in
    groups of lines, each with its own buffer sets, whose lines are solved one after
    the other in those buffers, which so stay in cache (lines)."""

    def __init__(self, NY, NX):
        n = max(NY, NX)
        nb = max(min(n, NBLK), GY)           # >= GY: a group of lines (lines)
        if NY == 1:                          # one row (a 1D run): one line, one set
            nb = 1
        self.U = np.zeros((nb, 6, n))
        self.S = np.zeros((nb, NS, n))
        self.b = np.zeros((nb, 1, n))
        self.tri = np.zeros((nb, 7, n))     # lo, di, up, r, x, r2, x2 (relative_solve_n)
        self.gmap = np.zeros((2, n, 4))      # srcL, sgnL, srcR, sgnR per axis and line
        self.win = np.full((2, n, 3), -1, dtype=np.int64)   # off, Nw, stamp (_line_window)
        self.gy = GY if NY > 1 else 1        # lines per gather (lines)
        self.nsol = np.zeros(nb, dtype=np.int64)   # sizes of their systems (_group)
        # state (step.source_step_core): source steps so far (the stamp of the windows),
        # the occupied box of the last source step and the box it ran on; then the
        # switches of the active-region machinery (off = the whole array, for the tests
        # that compare the two), the numbers of source and stage-A passes that ran on a
        # box smaller than the array, the last stamp of a fresh window, and the number of
        # coupled passes of the source steps, and the most passes a step may take
        # (step.source_step_core; 1: one pass at the input shear rate)
        self.st = np.array([0, 0, NY, 0, NX, 0, NY, 0, NX, 0, 0, 0, -10, 0, 1], dtype=np.int64)
        self.tuple = line_tuple(self)

    @property
    def box(self):
        return tuple(int(v) for v in self.st[1:5])

    @box.setter
    def box(self, b):
        self.st[1:5] = b

    @property
    def done(self):
        return tuple(int(v) for v in self.st[5:9])


WHOLE_SOURCE_BOX, WHOLE_STAGE_A_BOX, FRESH_WINDOWS = 1, 2, 4   # bits of LineScratch.st[9]
ST_SWITCHES, ST_SOURCE_BOXES, ST_STAGE_A_BOXES, ST_FRESH, ST_PASSES = 9, 10, 11, 12, 13
ST_SHEAR_PASSES = 14


def line_tuple(ls):
    """The arrays of a LineScratch, as the compiled source step takes them."""
    return (ls.U, ls.S, ls.b, ls.tri, ls.gmap, ls.win, ls.nsol, ls.st)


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
    """line_layout.ghost_map of every interior line of direction axis (into GM). It
    reads only the 2 ng cells at each end, so those are gathered (4 ng cells: ends
    side by side, the far interior cell hi at 3 ng - 1) where the line is long enough."""
    NY, NX = U.shape[1], U.shape[2]
    l0, nl, _ = line_range(axis, NY, NX, ng)
    nb = LU.shape[0]
    for blk in prange(nb):
        for k in range(blk * nl // nb, (blk + 1) * nl // nb):
            _ghost_map_line(U, ng, LU[blk], GM, axis, l0 + k)


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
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


@kernel(inline="always")
def _copy_in(A, r, line, G, Wa, row, p0, p1, D, s, dd):
    """D[s + g, dd, q] = A[r, cell off + q of line line + g] for q < Nw, g < G, (off, Nw)
    = Wa[line + g, :2] (the windows, _line_window; p0 .. p1 - 1 their union). Row lines:
    one contiguous copy each. Column lines: in blocks of PB positions, each of the G
    adjacent columns in turn, so that the block's PB cache lines of A stay in L1 while
    the G columns read them: each 64-byte line is fetched once for 8 cells (one column
    at a time fetched a line per cell, and at 512² the next column found it evicted)."""
    if row:
        for g in range(G):
            o = ix(Wa[line + g, 0])
            for q in range(ix(Wa[line + g, 1])):
                D[s + g, dd, q] = A[r, line + g, o + q]
        return
    for pb in range(p0, p1, PB):          # blocks of PB positions: PB lines of A in L1
        pe = min(pb + PB, p1)
        for g in range(G):
            o = Wa[line + g, 0]
            lo, hi = max(pb, o), min(pe, o + Wa[line + g, 1])
            c, uo = ix(line + g), ix(o)
            for p in range(ix(lo), ix(max(lo, hi))):   # ix of a negative: 2^64 - k
                D[s + g, dd, p - uo] = A[r, p, c]


@kernel(inline="always")
def _copy_out(A, r, line, G, Wa, ng, row, p0, p1, D, s, dd):
    """A[r, cell off + q of line line + g] = D[s + g, dd, q] on the interior positions
    ng <= q < Nw - ng of each window (_copy_in's layout; a line with Nw = 0 has none)."""
    if row:
        for g in range(G):
            o, n = ix(Wa[line + g, 0]), Wa[line + g, 1]
            if n > 2 * ng:
                for q in range(ix(ng), ix(n - ng)):
                    A[r, line + g, o + q] = D[s + g, dd, q]
        return
    for pb in range(p0, p1, PB):
        pe = min(pb + PB, p1)
        for g in range(G):
            o = Wa[line + g, 0]
            lo, hi = max(pb, o + ng), min(pe, o + Wa[line + g, 1] - ng)
            c, uo = ix(line + g), ix(o)
            for p in range(ix(lo), ix(max(lo, hi))):
                A[r, p, c] = D[s + g, dd, p - uo]


# S_H takes the drag thickness: the saturated thickness s (docs/model.md §11)
_ROWS = ((Q_S, S_H), (Q_PHI, S_PHI), (Q_BETA, S_BETA), (Q_ACT, S_ACT), (Q_NF, S_NF),
         (Q_STK, S_STK), (Q_CA, S_A), (Q_CB, S_B), (Q_CC, S_C), (Q_CPI, S_PIPHI),
         (Q_CPB, S_PBPHI))


_LINE_ROWS = (S_V, S_U, S_XP, S_XB, S_V2, S_U2, S_XP2, S_XB2)   # _build's rows of the lines' v, u
_OUT_ROWS = (S_V, S_U, S_ACT, S_V2, S_U2)                      # _scatter's rows


@kernel(inline="always")
def _line_source(k, axis, vrow, prow, vrow2, prow2):
    """Row of Q that _build copies into _LINE_ROWS[k]: v, u of the lines' component (rows
    vrow + axis, vrow + 2 + axis), the lagged cross terms (prow, prow + 1); k >= 4: the
    same of vrow2, prow2."""
    if k < 4:
        v, p, a = vrow, prow, k
    else:
        v, p, a = vrow2, prow2, k - 4
    return v + axis + 2 * a if a < 2 else p + a - 2


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _build(U, Q, b3, axis, line, G, Wa, p0, p1, vrow, prow, vrow2, prow2, two, LU, LS,
           LB, s):
    """Lines line .. line + G - 1 into the 1D layout of buffer sets s .. s + G - 1 (the
    cells of each line's window at positions 0 .. Nw - 1): the rows that _cross_shift
    and coupling.relative_solve read (of U only m; the other rows of the U
    buffer are left as they are); v and u of the line's component from rows vrow + axis
    and vrow + 2 + axis, the lagged cross terms from rows prow, prow + 1 (if two, also
    those of vrow2, prow2 into S_V2, S_U2, S_XP2, S_XB2). One copy per source row, all
    of Q in one loop (_copy_in is inlined once: each inlined copy is compiled anew). q
    (row S_Q) is gathered by _prepare_line (only its two first ghosts are read)."""
    row = axis == 0
    _copy_in(U, 0, line, G, Wa, row, p0, p1, LU, s, 0)
    _copy_in(b3, 0, line, G, Wa, row, p0, p1, LB, s, 0)
    nv = 8 if two else 4
    for k in range(nv + len(_ROWS)):
        if k < nv:
            src, dst = _line_source(k, axis, vrow, prow, vrow2, prow2), _LINE_ROWS[k]
        else:
            src, dst = _ROWS[k - nv]
        _copy_in(Q, src, line, G, Wa, row, p0, p1, LS, s, dst)


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _scatter(Q, axis, line, G, Wa, ng, p0, p1, vrow, vrow2, two, LS, s):
    """New v, u of the lines' component (rows vrow + axis, vrow + 2 + axis; if two, also
    vrow2) and ACT of the interior of each window back into Q (_build's layout), in one
    loop over the rows (_OUT_ROWS)."""
    row = axis == 0
    for k in range(5 if two else 3):
        if k == 2:
            r = Q_ACT
        else:
            r = (vrow if k < 2 else vrow2) + axis + (2 if k == 1 or k == 4 else 0)
        _copy_out(Q, r, line, G, Wa, ng, row, p0, p1, LS, s, _OUT_ROWS[k])


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _line_window(Q, axis, line, N, ng, gm, p0, p1, win, stamp):
    """(off, Nw, srcL, sgnL, srcR, sgnR) of a line: the window of its solve (_window;
    Nw = 0 where it has none) and its ghost map (gm) relative to it. win = (off, Nw,
    stamp): the window of the line's first solve in this source step (stamp), reused by
    its later solves. Their windows can only be smaller: the cells with ACT > 0 or STK >
    0 only lose members within a source step (the stick passes drop STK, the solves set
    ACT := 0 where mu = 0, nothing sets either), and a wider window gives the same solve
    (its extra cells are uncoupled identity rows; _window)."""
    srcL, sgnL, srcR, sgnR = int(gm[0]), gm[1], int(gm[2]), gm[3]
    if win[2] == stamp:
        off, Nw = win[0], win[1]
    else:
        off, Nw = _window(Q, axis, line, N, ng, srcL, srcR, p0, p1)
        win[0], win[1], win[2] = off, Nw, stamp
    if off > 0:
        srcL, sgnL = -1, 1.0                 # window ends inside the line: no ghost map
    if off + Nw < N:
        srcR, sgnR = -1, 1.0
    elif srcR >= 0:
        srcR -= off
    return off, Nw, srcL, sgnL, srcR, sgnR


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _cross_shift(N, ng, d, dt, Ul, Sl, bl, srcL, srcR, P, xp, sv, su):
    """Shift w0 = u - v (rows sv, su of Sl) by the lagged cross force of (Pi^c, p^c|b) in
    rows xp, xp + 1 of Sl (mixture momentum kept); nothing where it is 0. The 1D layout
    holds the N cells of the line's window."""
    rs, rf = P.rho_s, P.rho_f
    for p in range(ix(ng), ix(N - ng)):
        pm = p - ONE if p > ng else ix(srcL if srcL >= 0 else ng)
        pp = p + ONE if p + ONE < N - ng else ix(srcR if srcR >= 0 else N - ng - 1)
        F = (1.0 - Sl[S_PHI, p]) * ((Sl[xp, pp] - Sl[xp, pm]) / (2.0 * d)
                                    + Sl[xp + 1, p] * (bl[p + ONE] - bl[p - ONE]) / (2.0 * d))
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


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _prepare_line(Q, axis, line, N, d, dt, ng, P, Ul, Sl, bl, tri, gm, p0, p1, win, stamp,
                  two):
    """Implicit relative-velocity solve of one line, gathered by _build: new v, u (rows
    S_V, S_U; if two, also S_V2, S_U2 with the cross terms of S_XP2: the same matrix, so
    one assembly and elimination serve both, and each comes out bit for bit as solved
    alone), on the window of the line that it can change (_line_window). Returns the size
    of its tridiagonal system (rows of tri) when that is left to solve (thomas_lockstep,
    then relative_update_n: _group); 0 where the line is done (no window, or
    coupling.relative_solve_n's rigid drag or cyclic system)."""
    off, Nw, srcL, sgnL, srcR, sgnR = _line_window(Q, axis, line, N, ng, gm, p0, p1, win,
                                                   stamp)
    if Nw == 0:
        return 0
    for p in (ng - 1, Nw - ng):      # q: only its two first ghosts are read (_boundary)
        j, i = pos(axis, line, off + p)
        Sl[S_Q, p] = Q[Q_Q + axis, j, i]
    _cross_shift(Nw, ng, d, dt, Ul, Sl, bl, srcL, srcR, P, RS_XP, RS_V, RS_U)
    if two:
        _cross_shift(Nw, ng, d, dt, Ul, Sl, bl, srcL, srcR, P, RS_XP2, RS_V2, RS_U2)
    n = Nw - 2 * ng
    return relative_solve_n(Ul, Sl, bl, Nw, d, dt, ng, P, srcL, sgnL, srcR, sgnR,
                            tri[0, :n], tri[1, :n], tri[2, :n], tri[3, :n], tri[4, :n],
                            tri[5, :n], tri[6, :n], two, True)


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _group(U, Q, b3, axis, line, G, d, dt, ng, P, LU, LS, LB, LT, s, GM, p0, p1, vrow,
           WIN, stamp, prow, vrow2, prow2, two, NN):
    """Lines line .. line + G - 1 of direction axis in buffer sets s .. s + G - 1: their
    windows, one gather (_build), their systems assembled one after the other
    (_prepare_line), eliminated together (coupling.thomas_lockstep: the G
    recurrences overlap), v, u updated, one scatter. NN: the systems' sizes."""
    N = U.shape[2] if axis == 0 else U.shape[1]
    Wa = WIN[axis]
    q0, q1 = N, np.int64(0)           # the union of the windows (q1 int64 from the start:
    # a literal 0 compiles _build and _scatter once more, for numba's first typing pass)
    for g in range(G):
        off, Nw, _, _, _, _ = _line_window(Q, axis, line + g, N, ng, GM[axis, line + g],
                                           p0, p1, Wa[line + g], stamp)
        if Nw > 0:
            q0, q1 = min(q0, off), max(q1, off + Nw)
    if q1 == 0:
        return
    _build(U, Q, b3, axis, line, G, Wa, q0, q1, vrow, prow, vrow2, prow2, two, LU, LS, LB,
           s)
    for g in range(G):
        NN[s + g] = _prepare_line(Q, axis, line + g, N, d, dt, ng, P, LU[s + g], LS[s + g],
                                  LB[s + g, 0], LT[s + g], GM[axis, line + g], p0, p1,
                                  Wa[line + g], stamp, two)
    thomas_lockstep(LT, s, G, NN, two)
    for g in range(G):
        if NN[s + g] > 0:
            relative_update_n(LU[s + g], LS[s + g], Wa[line + g, 1], ng, P, LT[s + g, 4],
                              LT[s + g, 6], two)
    _scatter(Q, axis, line, G, Wa, ng, q0, q1, vrow, vrow2, two, LS, s)


@kernel(parallel=True)
def lines(U, Q, b2, axis, d, dt, ng, P, LU, LS, LB, LT, GM, box, vrow, WIN, stamp, prow,
          vrow2, prow2, two, gy, NN):
    """The implicit solve of every interior line of direction axis that crosses the box,
    with v, u in rows vrow, vrow + 2 (+ axis) and the cross terms in rows prow, prow + 1
    (if two, also vrow2 with prow2). box: rows and columns that hold every cell the
    solve can change (active_box); the other lines have none, and the line's part
    outside the box none either. WIN (2, n, 3), stamp: the windows (_line_window).
    The lines run in groups (one per gy buffer sets), each a range of lines taken gy at
    a time (_group: gathered together, eliminated together). NN: scratch of the
    systems' sizes (LineScratch.nsol)."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    l0, l1, p0, p1 = (j0, j1, i0, i1) if axis == 0 else (i0, i1, j0, j1)
    nl = l1 - l0
    G = gy
    ngr = LU.shape[0] // G
    b3 = b2.reshape((1, NY, NX))
    for grp in prange(ngr):
        a, e = l0 + grp * nl // ngr, l0 + (grp + 1) * nl // ngr
        for c in range(a, e, G):
            _group(U, Q, b3, axis, c, min(G, e - c), d, dt, ng, P, LU, LS, LB, LT, grp * G,
                   GM, p0, p1, vrow, WIN, stamp, prow, vrow2, prow2, two, NN)


@kernel(parallel=True)
def active_box(Q, ng, sbox):
    """(ja, jb, ia, ib): the rows ja .. jb - 1 and columns ia .. ib - 1 that stage A
    reads or changes, i.e. the box of the cells it can change (ACT > 0 or STK > 0)
    widened by ng + 1 (the windows of _line_window, the centred stencils of cross_terms,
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
    for axis in range(2 if ydim(Q) else 1):
        l0, nl, N = line_range(axis, NY, NX, ng)
        for k in range(nl):
            line = l0 + k
            for side in range(2):
                src, sgn = int(GM[axis, line, 2 * side]), GM[axis, line, 2 * side + 1]
                if src >= 0:
                    jg, ig = pos(axis, line, ng - 1 if side == 0 else N - ng)
                    js, is_ = pos(axis, line, src)
                    Q[Q_QH + axis, jg, ig] = sgn * Q[Q_QH + axis, js, is_]


@kernel(inline="always")   # orchestration: no module of its own (numerics/__init__.py)
def _sweeps(U, Q, b2, dx, dy, dt, ng, P, lt, gy, box):
    """The x-y sweep on the v, u of rows Q_V, Q_U and the y-x sweep on those of rows Q_VA,
    Q_UA (module doc): x-lines (x-y, cross force from the input q_y), y-lines of both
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


@kernel(inline="always")
def window_stamp(ST):
    """The stamp of a line pass's windows (_line_window): that of the source step, or a
    stamp no window carries where the windows are to be found afresh (FRESH_WINDOWS)."""
    if ST[ST_SWITCHES] & FRESH_WINDOWS:
        ST[ST_FRESH] -= 1
        return ST[ST_FRESH]
    return ST[0]


@kernel
def active_region(Q, ng, sbox, ST):
    """active_box within the source box sbox, or the whole array where the stage-A box is
    switched off (WHOLE_STAGE_A_BOX); counts the passes on a smaller box."""
    whole = (0, Q.shape[1], 0, Q.shape[2])
    if ST[ST_SWITCHES] & WHOLE_STAGE_A_BOX:
        return whole
    box = active_box(Q, ng, sbox)
    if box != whole:
        ST[ST_STAGE_A_BOXES] += 1
    return box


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
            if drag_is_rigid(P) or Q[Q_STK, j, i] > 0.0:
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


@kernel(inline="always")   # orchestration: no module of its own (numerics/__init__.py)
def relative_stage(U, Q, b2, dx, dy, dt, ng, P, lt, gy, sbox, box, with_q):
    """Stage A (module doc): mean of the x-y and y-x block Gauss-Seidel sweeps; on one
    row (a 1D run) the x-line solve alone, whose cross terms (rows Q_PIC) stay 0.
    Skipped where no cell is coupled (phi = 0 limit, rho_f = 0, dry, ...:
    coupled_cells). The whole-array passes run on box (active_box within the source box
    sbox). with_q: also q' of both directions from the output v, u into rows Q_QN (new_q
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
