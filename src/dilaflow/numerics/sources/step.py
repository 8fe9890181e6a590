"""The implicit source step, one code for 1D and 2D (docs/sources.md, "Method, in the
order of the code"; docs/numerics2d.md §3): its orchestration source_step_core and its
entry points. The state is U (3 + 3 nd, NY, NX) with nd velocity components; a 1D run is
one row (NY = 1, nd = 1), run in its compiled time loop through the one-row twin
(jit.serial).

    source_step2d(U, b2, dx, dy, dt, ng, P, diag, rest, Q, ls, ...)   2D, parallel loops
    source_step(U, b, dx, dt, ng, P, diag, rest)                       1D state U (6, N)
"""
import numpy as np

from dilaflow.jit import kernel, python_twin, serial
from dilaflow.numerics.reductions import released
from dilaflow.numerics.sources.cells import BOX_MARGIN, NQ, AX_X, AX_Y, OFF, ON, ONE_ROW, \
    R_V, R_VS, mixture_box, occupied_box, whole_box, ydim
from dilaflow.numerics.sources.diagnostics import NDIAG, diagnostics, rest_flags
from dilaflow.numerics.sources.line_gather import ghost_maps
from dilaflow.numerics.sources.lines import (ST_FIXED_POINT, ST_PASSES, ST_SHEAR_PASSES,
    ST_SOURCE_BOXES, ST_SWITCHES, WHOLE_SOURCE_BOX, LineScratch, active_region)
from dilaflow.numerics.sources.pore_flux import (face_fluxes, limit_faces, map_ghosts,
    map_state_ghosts, write_back)
from dilaflow.numerics.sources.stage_a import copy_rows, relative_stage
from dilaflow.numerics.sources.stages import (NMEMO, SHEAR_RTOL, closures, coulomb,
    dilatancy_stage, ghost_coeffs, impulse_input, keep_pass, prepare, shear_update,
    stick_slip_coupled)
from dilaflow.numerics.sources.stick import map_phi_parts, stick_set
from dilaflow.numerics.state import NV_1D


def new_memo(NY, NX):
    """Record of dilatancy_stage (allocated once per solve): what _dilate left in each
    cell, and the cell's stick flag."""
    return np.zeros((NMEMO, NY, NX)), np.zeros((NY, NX))

NO_MEMO = (np.zeros((NMEMO, 1, 1)), np.zeros((1, 1)), 0, np.zeros((1, 1), np.int8))


@kernel(inline="always")   # from Python (2D) a kernel; its serial twin goes into source_step1
def source_step_core(U, b2, dx, dy, dt, ng, P, diag, rest, Q, lt, gy, full_diag, used,
                     use_used, memo):
    """One implicit source step of length dt on the interior of U (in place). diag (6,
    NY, NX) gets the diagnostics of the output state (only its p_e_base row
    unless full_diag); Q, lt (lines.line_tuple), gy: scratch. use_used: used holds the
    rest flags of the step's transport, and the caller redoes a step that releases one of
    them (timeloop.step_with_release): then diag is not written when one is released
    (returns -1), the redo writes it. memo: (M, stk, mode, changed) of dilatancy_stage
    (NO_MEMO: no record). Returns the number of cells whose dilation turned them
    unsaturated (_dilate; 0 for dt <= 0: diag and rest of the state only, U untouched).
    The cell passes run on a box, the occupied cells (one row: cells.mixture_box) widened
    by BOX_MARGIN and joined with the previous call's (docs/numerics2d.md §5,
    docs/performance.md "What the one-row path does"), kept in lt's state row."""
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
    if ST[ST_SWITCHES] & WHOLE_SOURCE_BOX:
        new = whole
    elif ONE_ROW:                    # one row: the mixture cells (a plain fluid: identity)
        new = mixture_box(U, ng, BOX_MARGIN, P)
    else:
        new = occupied_box(U, ng, BOX_MARGIN)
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
        friction_stages(U, Q, b2, dx, dy, dt, ng, P, rest, lt, gy, box, abox)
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


FIXED_POINT_RTOL = 1e-6  # stages A and B: until B moves v by less than this (relative)
FIXED_POINT_MAX = 30     # stage-A re-solves at the most (each contracts the distance)


@kernel(inline="always")   # orchestration: no module of its own (numerics/__init__.py)
def friction_stages(U, Q, b2, dx, dy, dt, ng, P, rest, lt, gy, box, abox):
    """Stage A (stage_a.relative_stage) and stage B (stages.coulomb) of one pass,
    iterated to their fixed point where stages.stick_slip_coupled says so
    (docs/sources.md, step 5, "Stages A and B to their fixed point"). Returns the number
    of further stage-A solves (also added to lt's state row ST_FIXED_POINT)."""
    ST = lt[7]
    copy_rows(Q, R_VS, R_V, 4, box)                 # v, u stage A starts from
    relative_stage(U, Q, b2, dx, dy, dt, ng, P, lt, gy, abox, OFF)
    coulomb(U, Q, dt, ng, P, rest, box, OFF)
    if not stick_slip_coupled(U, Q, rest, ng, P, box):
        return 0
    it = 0
    while it < FIXED_POINT_MAX:
        it += 1
        impulse_input(U, Q, ng, P, box)
        relative_stage(U, Q, b2, dx, dy, dt, ng, P, lt, gy, abox, OFF)
        if coulomb(U, Q, dt, ng, P, rest, box, ON) <= FIXED_POINT_RTOL:
            break
    ST[ST_FIXED_POINT] += it
    return it


@kernel(inline="always")
def _set_boxes(ST, box, done):
    """lt's state row: the occupied box of this call (box), the box it ran on (done)."""
    ST[1], ST[2], ST[3], ST[4] = box
    ST[5], ST[6], ST[7], ST[8] = done


@kernel(inline="always")
def join_boxes(a, b):
    """Bounding box of two boxes."""
    return min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3])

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
    return source_step_rows(U.reshape((NV_1D, 1, N)), b.reshape((1, N)), dx, dx, dt, ng, P,
                            diag.reshape((NDIAG, 1, N)), rest.reshape((1, N)), Q, lt, 1,
                            ON, used, False, memo)


def source_step(U, b, dx, dt, ng, P, diag, rest):
    """source_step1 with its scratch allocated (tests, one-off calls)."""
    return source_step1(U, b, dx, dt, ng, P, diag, rest, new_row_scratch(U.shape[1]))

source_step_rows = serial(source_step_core, one_row=True)   # no thread launches, no y passes

source_step_py = python_twin(source_step_core)    # 2D: kernels compiled as a run reaches them
