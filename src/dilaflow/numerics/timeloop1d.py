"""The 1D time loop compiled: one split step (ghosts, SSP-RK2 transport, clean-up, source
step, release redo, dt halving; the splittings of numerics/splitting.py) and the loop of
steps up to the next stop (output time, checkpoint, progress report, first loss of
hyperbolicity, error). Same operations, in the same order, as the step-by-step Python loop
of solver1d (tests/solver1d/test_step1d.py)."""

import numpy as np

from dilaflow.jit import kernel
from dilaflow.numerics.ghosts import fill_rest, fill_sides, side_speed, side_values
from dilaflow.numerics.reductions import (clean_up, hyperbolicity_check, is_finite, release,
                                          total_dissipation, update_maxima, wave_speed_bound)
from dilaflow.numerics.sources.step import source_step1
from dilaflow.numerics.splitting import LAGGED, STRANG, STRANG2, bind, copy_rows, lag_in, \
    lag_keep, lag_out, source_step2
from dilaflow.numerics.transport.stage import stage1

NG = np.int64(2)     # typed, not a literal (docs/performance.md, "First run")
# the work tuple wk of advance (solver1d._Stepper.wk)
WK_BT, WK_STAGE, WK_U1, WK_BCL, WK_BCR, WK_DX, WK_ROWS, WK_S2, WK_SIDES, WK_LAG = range(10)
# WK_S2: strang2's scratch; WK_SIDES: the side tables and values (TT, TV, BV),
# ghosts.side_values; WK_LAG: the arrays of "lagged" (splitting.new_lag) and the interior
# mask
MAX_HALVINGS = 8
MAX_RELEASES = 16
PROGRESS_EVERY = 50     # steps between progress reports (also of solvers/timeloop.TimeLoop)
# stop codes of advance()
DONE, CKPT, PROGRESS, HYP_LOST, NONFINITE, POSITIVITY, COLLAPSED = 0, 1, 2, 3, 4, 5, 6


@kernel(inline="always")   # compiled once, into advance
def transport(U, dt, rest, wk, order, lim, P):
    """SSP-RK2 (order 2) or forward Euler on the interior of U, in place: the stages of
    the 2D transport on U as one row of cells (stage.stage1; stage outputs U1, then U)."""
    bt, work, U1, bcL, bcR, dx = wk[WK_BT], wk[WK_STAGE], wk[WK_U1], wk[WK_BCL], \
        wk[WK_BCR], wk[WK_DX]
    fill_sides(U, NG, bcL, bcR, wk[WK_SIDES][2])
    fill_rest(rest, NG, bcL, bcR)
    for k in range(1 if order == 1 else 2):   # one call site: stage1 is inlined
        if k == 1:
            fill_sides(U1, NG, bcL, bcR, wk[WK_SIDES][2])
        c0 = 0.0 if k == 0 else 0.5
        stage1(U if k == 0 else U1, U, U1 if k < order - 1 else U, bt, rest, work, c0,
               1.0 - c0, dt / dx, NG, order, lim, P)


@kernel(inline="always")   # compiled once, into advance
def sources(U, dt, diag, rest, ctx):
    """The source step of U after its ghosts; ctx = (b, wk, P) (splitting's SOURCE)."""
    b, wk, P = ctx
    fill_sides(U, NG, wk[WK_BCL], wk[WK_BCR], wk[WK_SIDES][2])
    fill_rest(rest, NG, wk[WK_BCL], wk[WK_BCR])
    source_step1(U, b, wk[WK_DX], dt, NG, P, diag, rest, wk[WK_ROWS])


source_step2_1d = bind(source_step2, sources, "1d")   # S2 (numerics/splitting.py)


@kernel(inline="always")   # compiled once, into advance
def split(U, dt, diag, rest, b, wk, tol, order, lim, strang, P):
    """Transport then sources (Lie), S(dt/2) T(dt) S(dt/2) (STRANG), T(dt/2) S2(dt)
    T(dt/2) (STRANG2) or Lie with the transport on the state that carries half of the last
    source step's impulse (LAGGED; numerics/splitting.py); False if positivity was lost."""
    slave = P.rho_f <= 0.0
    ctx = (b, wk, P)
    if strang == LAGGED:
        J, Jn, app, U0, inner = wk[WK_LAG]
        lag_in(U, J, app, inner, 0.5 * dt)
        transport(U, dt, rest, wk, order, lim, P)
        lag_out(U, app)
        if clean_up(U, NG, P.h_dry, tol, slave) < 0.0:
            return False
        copy_rows(U0, U)
        sources(U, dt, diag, rest, ctx)
        lag_keep(Jn, U, U0, inner, dt, P.h_dry)
        return clean_up(U, NG, P.h_dry, tol, slave) >= 0.0
    if strang == STRANG2:
        for k in range(2):
            transport(U, 0.5 * dt, rest, wk, order, lim, P)
            if clean_up(U, NG, P.h_dry, tol, slave) < 0.0:
                return False
            if k == 0:
                source_step2_1d(U, dt, diag, rest, wk[WK_S2], ctx)
                if clean_up(U, NG, P.h_dry, tol, slave) < 0.0:
                    return False
        return True
    half = strang == STRANG
    if half:
        sources(U, 0.5 * dt, diag, rest, ctx)
    transport(U, dt, rest, wk, order, lim, P)
    if clean_up(U, NG, P.h_dry, tol, slave) < 0.0:
        return False
    sources(U, 0.5 * dt if half else dt, diag, rest, ctx)
    return clean_up(U, NG, P.h_dry, tol, slave) >= 0.0


@kernel(inline="always")   # compiled once, into advance
def step(U, dt, diag, rest, b, wk, sc, tol, order, lim, strang, P):
    """One split step with the release redo and dt halving (solver1d._Stepper.step);
    returns the dt used, or -1.0 if positivity was lost after all halvings. LAGGED keeps
    the impulse of the attempt it accepts."""
    Ub, rest0, used = sc
    Ub[:, :] = U
    rest0[:] = rest
    for _ in range(MAX_HALVINGS):
        used[:] = rest0
        for k in range(MAX_RELEASES):
            rest[:] = used
            if not split(U, dt, diag, rest, b, wk, tol, order, lim, strang, P):
                break
            if release(used, rest, NG) == 0 or k == MAX_RELEASES - 1:
                if strang == LAGGED:
                    copy_rows(wk[WK_LAG][0], wk[WK_LAG][1])
                return dt
            U[:, :] = Ub
        U[:, :] = Ub
        dt *= 0.5
    return -1.0


@kernel
def advance(U, diag, rest, b, xg, wk, sc, mx, hyp, st, info, target, cfl, tol, h_thr,
            order, lim, strang, progress, dt_min, P):
    """Steps until t == target or a stop; st = [t, nstep, dissipated, next_ckpt] (updated);
    info gets (bad cell | hyperbolicity count, worst x, worst ratio | CFL dt). Returns a
    stop code (COLLAPSED: the CFL step fell below dt_min, record1d.dt_floor)."""
    dx = wk[WK_DX]
    while st[0] < target:
        t = st[0]
        s = wave_speed_bound(U, NG, P)
        s = max(s, side_speed(U, NG, wk[WK_BCL], wk[WK_BCR], wk[WK_SIDES][2]))   # inflow
        dt = target - t
        if s > 0.0:
            if cfl * dx / s < dt_min:
                info[0] = cfl * dx / s
                return COLLAPSED
            dt = min(dt, cfl * dx / s)
        side_values(wk[WK_SIDES][0], wk[WK_SIDES][1], t + 0.5 * dt, wk[WK_SIDES][2])
        used = step(U, dt, diag, rest, b, wk, sc, tol, order, lim, strang, P)
        if used < 0.0:
            return POSITIVITY
        st[0] = target if used == target - t else t + used
        st[2] = st[2] - used * total_dissipation(diag, NG, dx)
        st[1] += 1.0
        bad = is_finite(U, NG)
        if bad >= 0:
            info[0] = bad
            return NONFINITE
        update_maxima(U, diag, st[0], NG, h_thr, P, mx)
        count, worst, val = hyperbolicity_check(U, NG, P)
        code = DONE
        if count > 0:
            if hyp[0] == 0:
                hyp[1], hyp[2] = st[0], xg[worst]
                info[0], info[1], info[2] = count, xg[worst], val
                code = HYP_LOST
            hyp[0] += 1
            hyp[3] = max(hyp[3], val)
        if st[0] >= st[3]:
            return CKPT if code == DONE else code
        if code != DONE:
            return code
        if progress and int(st[1]) % PROGRESS_EVERY == 0:
            return PROGRESS
    return DONE
