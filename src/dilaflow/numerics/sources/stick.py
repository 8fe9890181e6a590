"""Stick/slip decision of the source step, taken before the coupling: the active set
(removal only) of the cells whose grains end at rest, each tested with the static threshold
at the end state of a stage-A solve with the stuck grains held at v = 0 (docs/sources.md,
step 2).
"""
import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.model import coulomb_threshold
from dilaflow.model.closures import closure_state_s
from dilaflow.numerics.sources.lines import active_region
from dilaflow.numerics.sources.stage_a import copy_rows, relative_stage
from dilaflow.numerics.sources.cells import (centred_A_divq, Q_H, Q_PHI, Q_V, Q_U, Q_NF,
    Q_STK, Q_T, Q_ACT, Q_CPI, Q_CPB, Q_QN, Q_VI, Q_UI, Q_PIP0, Q_PBP0, Q_S, EPS_PHASE, ghost_end,
    ghost_ends, ON, ONE_ROW, norm2, within)
from dilaflow.numerics.sources.cells import R_V, R_VI
from dilaflow.numerics.state import ROW_M
from dilaflow.numerics.uindex import ix

MAX_PASSES = 64     # removal passes (each drops >= 1 cell or ends); the rest stays held


@kernel   # serial: little work per call (docs/performance.md, "First run")
def _start_stuck(U, Q, ng, P, box):
    """S_STK := 1 in every interior cell (of the box) with grains; returns their number."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        return _start_row(U, Q, j0, i0, i1, P)
    cnt = np.zeros(NY, dtype=np.int64)
    for j in prange(j0, j1):
        cnt[j] = _start_row(U, Q, j, i0, i1, P)
    return cnt.sum()


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of _start_stuck
def _start_row(U, Q, j, i0, i1, P):
    """_start_stuck on row j, columns i0 .. i1 - 1: the number flagged."""
    cnt = 0
    for i in range(ix(i0), ix(i1)):
        h = Q[Q_H, j, i]
        g = h > P.h_dry and U[ROW_M, j, i] > EPS_PHASE * h
        Q[Q_STK, j, i] = 1.0 if g else 0.0
        cnt += 1 if g else 0
    return cnt


@kernel   # serial: little work per call (docs/performance.md, "First run")
def _restore(Q, ng, box):
    """Input velocities and Phi-parts of the interior (of the box); Phi-parts 0 where
    held."""
    NY, NX = Q.shape[1], Q.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            for a in range(2):
                Q[Q_V + a, j, i], Q[Q_U + a, j, i] = Q[Q_VI + a, j, i], Q[Q_UI + a, j, i]
            if Q[Q_STK, j, i] > 0.0:
                Q[Q_CPI, j, i], Q[Q_CPB, j, i] = 0.0, 0.0
            else:
                Q[Q_CPI, j, i], Q[Q_CPB, j, i] = Q[Q_PIP0, j, i], Q[Q_PBP0, j, i]


@kernel
def map_phi_parts(Q, ng, GM):
    """First ghosts take the Phi-parts of the cell they copy (after the stick decision)."""
    for t in range(ghost_ends(Q, ng)):
        _, src, _, jg, ig, js, is_ = ghost_end(Q, GM, ng, t)
        if src >= 0 and Q[Q_ACT, jg, ig] > 0.0:
            Q[Q_CPI, jg, ig] = Q[Q_CPI, js, is_]
            Q[Q_CPB, jg, ig] = Q[Q_CPB, js, is_]


@kernel(parallel=True)
def _test_pass(U, Q, b2, dx, dy, dt, ng, P, box):
    """Stick test of every held cell at the solve in Q (q' in Q_QN); drops the cells whose
    reaction exceeds the static threshold, T = T_static for the others. Returns the
    number dropped."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        return _test_row(U, Q, b2, dx, dy, dt, j0, i0, i1, P)
    cnt = np.zeros(NY, dtype=np.int64)
    for j in prange(j0, j1):
        cnt[j] = _test_row(U, Q, b2, dx, dy, dt, j, i0, i1, P)
    return cnt.sum()


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of _test_pass
def _test_row(U, Q, b2, dx, dy, dt, j, i0, i1, P):
    """_test_pass on row j, columns i0 .. i1 - 1: the number dropped."""
    cnt = 0
    rs, rf = P.rho_s, P.rho_f
    for i in range(ix(i0), ix(i1)):
        if Q[Q_STK, j, i] <= 0.0:
            continue
        A, divq = centred_A_divq(Q, Q_QN, b2, dx, dy, j, i)       # A', div q' from q'
        r = closure_state_s(Q[Q_PHI, j, i], Q[Q_H, j, i], Q[Q_S, j, i], 0.0, A, divq, P)
        T0 = coulomb_threshold(r[1], r[5], P)
        m, nf = U[ROW_M, j, i], Q[Q_NF, j, i]
        tx = rs * m * Q[Q_VI, j, i] + rf * nf * (Q[Q_UI, j, i] - Q[Q_U, j, i])
        ty = rs * m * Q[Q_VI + 1, j, i] + rf * nf * (Q[Q_UI + 1, j, i] - Q[Q_U + 1, j, i])
        if norm2(tx, ty) <= T0 * dt:
            Q[Q_T, j, i] = T0
        else:
            Q[Q_STK, j, i] = 0.0
            cnt += 1
    return cnt


@kernel(inline="always")   # orchestration: no module of its own (numerics/__init__.py)
def stick_set(U, Q, b2, dx, dy, dt, ng, P, lt, gy, sbox):
    """Final stuck set in row Q_STK on the source box sbox (step.source_step_core); lt,
    gy: line scratch. On return the velocities are the input ones, the Phi-parts those of
    the final set (0 where stuck, first ghosts mapped), T = T_static where stuck. Returns
    the number of stuck cells."""
    GM = lt[4]
    nstk = _start_stuck(U, Q, ng, P, sbox)
    if nstk == 0:
        return 0
    copy_rows(Q, R_VI, R_V, 4, sbox)                   # v, u -> v_I, u_I (adjacent rows)
    box = active_region(Q, ng, sbox, lt[7])    # the held set and ACT only shrink over the passes
    for _ in range(MAX_PASSES):
        _restore(Q, ng, sbox)
        map_phi_parts(Q, ng, GM)
        relative_stage(U, Q, b2, dx, dy, dt, ng, P, lt, gy, box, ON)   # and q'
        dropped = _test_pass(U, Q, b2, dx, dy, dt, ng, P, sbox)
        nstk -= dropped
        if dropped == 0 or nstk == 0:     # none left to test: a further solve (no cell
            break                         # held) would change nothing that _restore keeps
    _restore(Q, ng, sbox)
    map_phi_parts(Q, ng, GM)
    return nstk
