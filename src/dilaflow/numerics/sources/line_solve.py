"""The line solve of stage A: the lines of one direction, in groups of adjacent lines
gathered together (line_gather) whose tridiagonal systems (coupling.relative_solve_n) are
eliminated together (coupling.thomas_lockstep), each on its window (lines._line_window),
with the lagged cross force of the other direction (_cross_shift)."""
import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.numerics.sources.coupling import (reduced_mass, relative_solve_n,
    relative_update_n, thomas_lockstep)
from dilaflow.numerics.sources.cells import Q_Q, ONE_ROW, pos, within
from dilaflow.numerics.sources.line_gather import _build, _scatter
from dilaflow.numerics.sources.line_layout import (S_PHI, S_Q, S_ACT, S_NF, S_STK, RS_XP,
    RS_V, RS_U, RS_XP2, RS_V2, RS_U2)
from dilaflow.numerics.sources.lines import _line_window
from dilaflow.numerics.state import ROW_M
from dilaflow.numerics.uindex import ONE, ix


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
        m, nf = Ul[ROW_M, p], Sl[S_NF, p]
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
    if not ONE_ROW:     # one row: no cross force (its rows Q_PIC stay 0: F = 0 in every cell)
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
