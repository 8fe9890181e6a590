"""The line scratch of stage A and the active region of the source step: the occupied
box of a step, the stage-A box of the cells a line solve can change (active_box), and the
line windows reused within a step (_line_window), with the switches that turn each off
(LineScratch.st; docs/architecture.md, "One source step, one transport, one set of
reductions for both dimensions")."""
import numpy as np
from numba import int64, prange

from dilaflow.jit import kernel
from dilaflow.numerics.sources.line_layout import NS
from dilaflow.numerics.state import NV_1D
from dilaflow.numerics.uindex import ix
from dilaflow.numerics.sources.cells import ONE_ROW, Q_ACT, Q_STK, pos, widened_box, within


NBLK = 64           # buffer sets of a sweep (1D layout, reused line by line): see lines

GY = 8              # lines per group: 8 doubles = one 64-byte cache line of a column


class LineScratch:
    """1D-layout buffers of the line passes (allocated once per solve): a pass runs in
    groups of lines, each with its own buffer sets, whose lines are solved one after
    the other in those buffers, which so stay in cache (line_solve.lines)."""

    def __init__(self, NY, NX):
        n = max(NY, NX)
        nb = max(min(n, NBLK), GY)           # >= GY: a group of lines (line_solve)
        if NY == 1:                          # one row (a 1D run): one line, one set
            nb = 1
        self.U = np.zeros((nb, NV_1D, n))
        self.S = np.zeros((nb, NS, n))
        self.b = np.zeros((nb, 1, n))
        self.tri = np.zeros((nb, 7, n))     # lo, di, up, r, x, r2, x2 (relative_solve_n)
        self.gmap = np.zeros((2, n, 4))      # srcL, sgnL, srcR, sgnR per axis and line
        self.win = np.full((2, n, 3), -1, dtype=np.int64)   # off, Nw, stamp (_line_window)
        self.gy = GY if NY > 1 else 1        # lines per gather (line_solve)
        self.nsol = np.zeros(nb, dtype=np.int64)   # sizes of their systems (_group)
        # state (step.source_step_core): source steps so far (the stamp of the windows),
        # the occupied box of the last source step and the box it ran on, then ST_*
        self.st = np.array([0, 0, NY, 0, NX, 0, NY, 0, NX, 0, 0, 0, -10, 0, 1, 0],
                           dtype=np.int64)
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

# LineScratch.st: the switches (the bits above: off = the whole array, for the tests that
# compare the two), the source and stage-A passes that ran on a box smaller than the
# array, the last stamp of a fresh window, the coupled passes of the source steps, the
# most passes a step may take (1: one pass at the input shear rate), the stage-A
# re-solves of the A-B fixed points (step.friction_stages)
ST_SWITCHES, ST_SOURCE_BOXES, ST_STAGE_A_BOXES, ST_FRESH, ST_PASSES = 9, 10, 11, 12, 13
ST_SHEAR_PASSES, ST_FIXED_POINT = 14, 15


def line_tuple(ls):
    """The arrays of a LineScratch, as the compiled source step takes them."""
    return (ls.U, ls.S, ls.b, ls.tri, ls.gmap, ls.win, ls.nsol, ls.st)


@kernel(inline="always")
def _window(Q, axis, line, N, ng, srcL, srcR, p0, p1):
    """Part of the line the solve can change: (off, n) = the cells off .. off + n - 1,
    n = 0 where none; its cells with ACT > 0 or STK > 0 lie in p0 .. p1 - 1 (the box of
    line_solve.lines). Only cells with ACT > 0 or STK > 0 are changed by the solve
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


@kernel(inline="always")
def window_stamp(ST):
    """The stamp of a line pass's windows (_line_window): that of the source step, or a
    stamp no window carries where the windows are to be found afresh (FRESH_WINDOWS)."""
    if ST[ST_SWITCHES] & FRESH_WINDOWS:
        ST[ST_FRESH] -= 1
        return ST[ST_FRESH]
    return ST[0]


@kernel   # serial: little work per call (docs/performance.md, "First run")
def active_box(Q, ng, sbox):
    """(ja, jb, ia, ib): the rows ja .. jb - 1 and columns ia .. ib - 1 that stage A
    reads or changes, i.e. the box of the cells it can change (ACT > 0 or STK > 0)
    widened by ng + 1 (the windows of _line_window, the centred stencils of cross_terms,
    new_q and the stick test). Where that box would reach a ghost cell (or no cell can
    change), the whole array (0, NY, 0, NX): then the ghost maps are applied as well.
    sbox: a box that holds every such cell (the source box)."""
    NY, NX = Q.shape[1], Q.shape[2]
    if ONE_ROW:                      # one row: widened_box gives the whole array there
        return np.int64(0), NY, np.int64(0), NX
    lo = np.full(NY, NX, dtype=np.int64)
    hi = np.full(NY, -1, dtype=np.int64)
    j0, j1, i0, i1 = within(sbox, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(i0, i1):
            if Q[Q_ACT, j, i] > 0.0 or Q[Q_STK, j, i] > 0.0:
                lo[j] = min(lo[j], i)
                hi[j] = max(hi[j], i)
    return widened_box(lo, hi, ng, ng + 1, NY, NX)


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
