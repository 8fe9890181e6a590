"""Stage-A line assembly: each grid line's window gathered from the scratch Q into the
layout of one line (line_layout: U (NV_1D, N), S (NS, N), b (N)) and scattered back, lines
taken in groups of adjacent ones (_copy_in); the ghost maps of the lines."""
from dilaflow.jit import kernel
from dilaflow.numerics.sources.line_layout import (S_H, S_PHI, S_V, S_U, S_BETA, S_ACT, S_A,
    S_B, S_C, S_PIPHI, S_PBPHI, S_NF, S_STK, S_V2, S_U2, S_XP, S_XB, S_XP2, S_XB2, ghost_map)
from dilaflow.numerics.sources.cells import (Q_PHI, Q_BETA, Q_ACT, Q_NF, Q_STK, Q_CA, Q_CB,
    Q_CC, Q_CPI, Q_CPB, Q_S, ONE_ROW, line_range, pos)
from dilaflow.numerics.state import COMP, ROW_MV
from dilaflow.numerics.uindex import ix
from numba import prange


PB = 64             # positions per block of a column gather (_copy_in)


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
    o = ROW_MV + COMP * axis
    M = 4 * ng if N >= 4 * ng else N
    for c in range(M):
        p = c if c < 2 * ng or M == N else N - M + c
        j, i = pos(axis, line, p)
        for r in range(ROW_MV):                     # the volumes
            Ul[r, c] = U[r, j, i]
        for r in range(COMP):                       # the momenta of the line's component
            Ul[ROW_MV + r, c] = U[o + r, j, i]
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


_ROWS = ((Q_S, S_H), (Q_PHI, S_PHI), (Q_BETA, S_BETA), (Q_ACT, S_ACT), (Q_NF, S_NF),
         (Q_STK, S_STK), (Q_CA, S_A), (Q_CB, S_B), (Q_CC, S_C), (Q_CPI, S_PIPHI),
         (Q_CPB, S_PBPHI))

_LINE_ROWS = (S_V, S_U, S_XP, S_XB, S_V2, S_U2, S_XP2, S_XB2)   # _build's rows of the lines' v, u

_OUT_ROWS = (S_V, S_U, S_ACT, S_V2, S_U2)                      # _scatter's rows


@kernel(forceinline=True)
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
    if ONE_ROW:                 # one row: v, u only (no cross terms: line_solve._prepare_line)
        nv = 2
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
