"""1D finite-volume solver: transport (numerics/transport/stage) + implicit source step
(numerics/sources/step), both on the state as one row of cells of the 2D code, split per
time step (docs/numerics.md).

    solve(P, x, b, fields, *, bc=("wall", "wall"), t_end, times, cfl=0.45, order=2,
          progress=None, checkpoint=None, restart=None) -> xarray.Dataset

Further keywords: limiter, reconstruction (docs/numerics.md §2), splitting (§7:
numerics/splitting.SPLITTINGS), shear_passes (the coupled passes of the source step,
docs/sources.md "Coupled passes"); their defaults: solvers/defaults.py.
"""
from __future__ import annotations

import numpy as np

from dilaflow.numerics import reductions as dg
from dilaflow.numerics import splitting as sp
from dilaflow.numerics import timeloop1d
from dilaflow.model.params import name_of
from dilaflow.numerics.ghosts import BC_CODES, BC_WALL, side_speed
from dilaflow.numerics.sources.cells import EPS_PHASE
from dilaflow.numerics.sources.diagnostics import NDIAG
from dilaflow.numerics.sources.lines import ST_SHEAR_PASSES
from dilaflow.numerics.sources.step import new_row_scratch
from dilaflow.numerics.state import COMP, NV_1D, ROW_M, ROW_MV, ROW_N
from dilaflow.numerics.transport.muscl import limiter_code
from dilaflow.numerics.transport.stage import StageWork
from dilaflow.solvers.defaults import DEFAULT_CFL, DEFAULT_LIMITER, DEFAULT_ORDER, \
    DEFAULT_RECONSTRUCTION, DEFAULT_SHEAR_PASSES, DEFAULT_SPLITTING, check_settings
from dilaflow.solvers.timeloop import (  # noqa: F401 (HyperbolicityWarning: solver1d's name)
    HyperbolicityWarning, TimeLoop, cfl_step, nonfinite_error, positivity_error, run_attrs,
    step_with_release, warn_hyperbolicity)
from dilaflow.solvers.record1d import (FIELD_NAMES, NG, DIAG_ROWS, Grid, build_dataset,
                          checkpoint_if_due, checkpoint_spec, fingerprint, initial_state,
                          load_checkpoint, new_record, positivity_tol, run_limits)

WALLS = (name_of(BC_CODES, BC_WALL),) * 2     # the default bc: closed sides


def load_source_step():
    """The implicit source step of the 1D state (numerics/sources/step.py: one
    code for both dimensions, on one row of cells)."""
    from dilaflow.numerics.sources.step import source_step1
    return source_step1


class _Stepper:
    """Work arrays (allocated once) and one split time step."""

    def __init__(self, P, grid, order, limiter, splitting,
                 shear_passes=DEFAULT_SHEAR_PASSES, reconstruction=DEFAULT_RECONSTRUCTION):
        self.P, self.g, self.order = P, grid, order
        self.split = sp.SPLITTINGS.index(splitting)     # its code (numerics/splitting.py)
        self.lim = limiter_code(limiter, reconstruction)
        N = grid.N
        work = StageWork(1, N, 1)
        self.U1, self.Ub = np.zeros((NV_1D, N)), np.zeros((NV_1D, N))
        self.source = load_source_step()
        self.fused = self.source is timeloop1d.source_step1
        rows = new_row_scratch(N)
        st = rows[1][7]                          # the line scratch's state row
        st[ST_SHEAR_PASSES] = shear_passes
        self.rest0 = np.zeros(N, dtype=np.int8)
        self.used = np.zeros(N, dtype=np.int8)
        inner = np.zeros(N, dtype=np.int8)
        inner[NG:-NG] = 1
        self.wk = (grid.bt, (work.W,) + work.args(), self.U1, grid.bcL, grid.bcR, grid.dx,
                   rows, sp.new_scratch(self.U1, inner, st), (grid.TT, grid.TV, grid.BV),
                   sp.new_lag(self.U1) + (inner,))          # timeloop1d.WK_*
        self.sc = (self.Ub, self.rest0, self.used)

    def sources(self, U, dt, diag, rest):
        self.g.fill(U, rest)
        self.source(U, self.g.b, self.g.dx, dt, NG, self.P, diag, rest,
                    self.wk[timeloop1d.WK_ROWS])

    def save(self, U):
        """Ub = U: the start state of a step (step_with_release)."""
        np.copyto(self.Ub, U)

    def restore(self, U):
        """U = the saved start state, before the step is tried again."""
        np.copyto(U, self.Ub)

    def restart(self, U):
        """U = the saved start state, before a release redo (step_with_release)."""
        self.restore(U)

    def _split(self, U, dt, diag, rest, tol, last=True):
        """Transport then sources (or Strang); False if positivity was lost. (last: the
        2D stepper's; every 1D attempt writes its diag.)"""
        if self.split == sp.STRANG2:
            raise NotImplementedError("splitting='strang2' runs in the compiled time loop "
                                      "only (solve, not run_steps)")
        lagged, strang = self.split == sp.LAGGED, self.split == sp.STRANG
        if strang:
            self.sources(U, 0.5 * dt, diag, rest)
        if lagged:                               # as timeloop1d.split
            J, _, app, U0, inner = self.wk[timeloop1d.WK_LAG]
            sp.lag_in(U, J, app, inner, 0.5 * dt)
        timeloop1d.transport(U, dt, rest, self.wk, self.order, self.lim, self.P)
        if lagged:
            sp.lag_out(U, app)
        if dg.clean_up(U, NG, self.P.h_dry, tol, self.P.rho_f <= 0.0) < 0.0:
            return False
        if lagged:
            sp.copy_rows(U0, U)
        self.sources(U, 0.5 * dt if strang else dt, diag, rest)
        if lagged:
            sp.lag_keep(self.wk[timeloop1d.WK_LAG][1], U, U0, inner, dt, self.P.h_dry)
        return dg.clean_up(U, NG, self.P.h_dry, tol, self.P.rho_f <= 0.0) >= 0.0

    def step(self, U, dt, diag, rest, tol):
        """One split step with the release redo and dt halving (timeloop.step_with_release,
        docs/numerics.md §5). Returns the dt actually used ("lagged": the impulse of the
        accepted attempt kept, as timeloop1d.step)."""
        used = step_with_release(self, U, dt, diag, rest, tol, dg.release)
        if self.split == sp.LAGGED:
            sp.copy_rows(self.wk[timeloop1d.WK_LAG][0], self.wk[timeloop1d.WK_LAG][1])
        return used


def initial_rest(U, h_dry):
    """Grains at rest at t = 0 where every component of v is 0 and the cell has grains
    (the source step updates it every step; cells without grains are never at rest);
    U (3 + 3 nd, ...) of either dimension."""
    h = U[ROW_M] + U[ROW_N]
    rest = (h > h_dry) & (U[ROW_M] > EPS_PHASE * h)
    for row in range(ROW_MV, U.shape[0], COMP):
        rest &= U[row] == 0.0
    return rest.astype(np.int8)


class _Run(TimeLoop):
    """The time loop on one run record (solvers/timeloop.TimeLoop), compiled where the
    stepper is (numerics/timeloop1d.advance)."""

    def __init__(self, P, grid, stepper, rec, times, t_end, cfl, progress, checkpoint):
        super().__init__(P, grid, stepper, rec, times, t_end, cfl, progress, checkpoint)
        self.tol, self.h_thr = float(rec["tol"]), float(rec["h_thr"])

    def record_output(self):
        rec, k, g = self.rec, int(self.rec["out_idx"]), self.g
        U, diag = rec["U"], rec["diag"]
        dg.primitive_rows(U, NG, self.P.h_dry, self.prim)
        for j, name in enumerate(FIELD_NAMES):
            rec["fields"][k, j] = (self.prim[j] if j < 6
                                   else diag[DIAG_ROWS[name], NG:-NG])
        rec["series"][k, :4] = dg.integrals(U, g.b, g.xg, diag, NG, g.dx, self.P)
        rec["series"][k, 4] = rec["dissipated"]
        rec["out_idx"] = np.int64(k + 1)

    def cfl_dt(self):
        U, g = self.rec["U"], self.g
        s = max(dg.wave_speed_bound(U, NG, self.P), side_speed(U, NG, g.bcL, g.bcR, g.BV))
        return cfl_step(s, g.dx, self.cfl)      # as timeloop1d.advance

    def step(self, dt, remaining):
        rec = self.rec
        self.g.set_time(float(rec["t"]) + 0.5 * dt)       # as timeloop1d.advance
        return self.st.step(rec["U"], dt, rec["diag"], rec["rest"], self.tol)

    def stepped(self, used):
        rec = self.rec
        rec["dissipated"] = np.float64(float(rec["dissipated"]) - used
                                       * dg.total_dissipation(rec["diag"], NG, self.g.dx))

    def nonfinite(self):
        bad = dg.is_finite(self.rec["U"], NG)
        return None if bad < 0 else f"x = {self.g.xg[bad]:.6g} m"

    def update_maxima(self):
        rec = self.rec
        dg.update_maxima(rec["U"], rec["diag"], float(rec["t"]), NG, self.h_thr, self.P,
                         rec["maxima"])

    def hyperbolicity(self):
        count, worst, val = dg.hyperbolicity_check(self.rec["U"], NG, self.P)
        x = self.g.xg[worst]
        return count, x, f"x = {x:.6g} m", val

    def fastest(self):
        dg.primitive_rows(self.rec["U"], NG, self.P.h_dry, self.prim)
        i = int(np.argmax(np.max(np.abs(self.prim[3:6]), axis=0)))
        return f"x = {self.g.x[i]:.6g} m"

    def advance(self, target):
        """TimeLoop.advance compiled (numerics/timeloop1d.advance) where the source step is
        the compiled one: Python only at stops, and every PROGRESS_EVERY steps also without
        a progress report, so that a signal (Ctrl-C, SIGTERM) is seen within that many
        steps, not at the next output."""
        if not self.st.fused:
            return super().advance(target)
        rec, st, g = self.rec, self.st, self.g
        state = np.array([float(rec["t"]), float(rec["nstep"]), float(rec["dissipated"]),
                          float(rec["next_ckpt"]) if self.ckpt else np.inf])
        info = np.zeros(3)
        while True:
            code = timeloop1d.advance(rec["U"], rec["diag"], rec["rest"], g.b, g.xg, st.wk,
                                      st.sc, rec["maxima"], rec["hyp"], state, info,
                                      float(target), self.cfl, self.tol, self.h_thr,
                                      st.order, st.lim, st.split, True,
                                      self.dt_min, self.P)
            rec["t"], rec["nstep"] = np.float64(state[0]), np.int64(state[1])
            rec["dissipated"] = np.float64(state[2])
            if code == timeloop1d.POSITIVITY:
                raise positivity_error()
            if code == timeloop1d.NONFINITE:
                raise nonfinite_error(state[0], f"x = {g.xg[int(info[0])]:.6g} m")
            if code == timeloop1d.COLLAPSED:
                self.collapsed(info[0])
            if code == timeloop1d.HYP_LOST:
                warn_hyperbolicity(state[0], f"x = {info[1]:.6g} m", int(info[0]), info[2],
                                   stacklevel=3)
            checkpoint_if_due(self.ckpt, rec)
            if self.ckpt is not None:
                state[3] = float(rec["next_ckpt"])
            self.report()
            if state[0] >= target:
                return


def solve(P, x, b, fields, *, bc=WALLS, t_end, times, cfl=DEFAULT_CFL[1],
          order=DEFAULT_ORDER, progress=None, checkpoint=None, restart=None,
          limiter=DEFAULT_LIMITER, splitting=DEFAULT_SPLITTING,
          shear_passes=DEFAULT_SHEAR_PASSES, reconstruction=DEFAULT_RECONSTRUCTION):
    """Run the 1D model (contract: docs/architecture.md); see docs/numerics.md."""
    check_settings(order, cfl, splitting, sp.SPLITTINGS, shear_passes, reconstruction)
    grid = Grid(P, x, b, bc)
    stepper = _Stepper(P, grid, order, limiter, splitting, shear_passes, reconstruction)
    fp = fingerprint(P, grid, t_end, times, cfl, order, limiter, splitting, shear_passes,
                     reconstruction)
    ck = checkpoint_spec(checkpoint, fp)
    if restart is not None:
        rec = load_checkpoint(restart, fp)
    else:
        U = initial_state(grid, fields)
        grid.fill(U)
        diag = np.zeros((NDIAG, grid.N))       # of the initial state: dt = 0, on a copy
        stepper.sources(U.copy(), 0.0, diag, np.zeros(grid.N, dtype=np.int8))
        rec = new_record(U, initial_rest(U, P.h_dry), diag, len(times), grid.nx,
                         ck[1] if ck else np.inf)
        rec.update(run_limits(U, P, grid.dx))
    keep_lag(rec, stepper.wk[timeloop1d.WK_LAG][0], splitting)
    run = _Run(P, grid, stepper, rec, times, t_end, cfl, progress, ck)
    if restart is None:
        run.update_maxima()
    run.run()
    attrs = run_attrs(rec, "dilaflow.solvers.solver1d", order, cfl, limiter, splitting,
                      shear_passes, run.h_thr, reconstruction)
    if splitting == sp.SPLITTINGS[sp.STRANG2]:
        attrs.update(source_counts(stepper.wk[timeloop1d.WK_S2]))
    return build_dataset(rec, grid, times, attrs)


def keep_lag(rec, J, splitting):
    """"lagged": the run record holds the kept impulse J (numerics/splitting.py), the
    stepper's array itself, so that a checkpoint writes it; a restart's is copied in."""
    if splitting != sp.SPLITTINGS[sp.LAGGED]:
        return
    if "lag" in rec:
        np.copyto(J, rec["lag"])
    rec["lag"] = J


def source_counts(sv):
    """The output attributes of a strang2 run: its source steps that took S2, those that
    kept S(dt/2) S(dt/2), and the cells of the former whose momenta kept S(dt/2) S(dt/2)
    (numerics/splitting.py; counted since the start, or the restart; a redone step counts
    again)."""
    counts = sv[-1]
    return {"source_extrapolated_steps": int(counts[sp.N_EXTRAPOLATED]),
            "source_kept_steps": int(counts[sp.N_KEPT]),
            "source_momenta_kept_cells": int(counts[sp.N_CELLS_KEPT])}


def run_steps(P, x, b, fields, *, bc=WALLS, nsteps, cfl=DEFAULT_CFL[1],
              order=DEFAULT_ORDER, limiter=DEFAULT_LIMITER, splitting=DEFAULT_SPLITTING,
              shear_passes=DEFAULT_SHEAR_PASSES, reconstruction=DEFAULT_RECONSTRUCTION):
    """Advance ``nsteps`` CFL steps (no outputs); returns (U interior (6, nx), t).
    For tests and benchmarks."""
    check_settings(order, cfl, splitting, sp.SPLITTINGS, shear_passes, reconstruction)
    grid = Grid(P, x, b, bc)
    stepper = _Stepper(P, grid, order, limiter, splitting, shear_passes, reconstruction)
    U = initial_state(grid, fields)
    grid.fill(U)
    rest, diag = initial_rest(U, P.h_dry), np.zeros((NDIAG, grid.N))
    tol = positivity_tol(U, P)
    t = 0.0
    for _ in range(nsteps):
        s = max(dg.wave_speed_bound(U, NG, P), side_speed(U, NG, grid.bcL, grid.bcR, grid.BV))
        dt = cfl * grid.dx / s if s > 0.0 else 1e-3
        grid.set_time(t + 0.5 * dt)
        t += stepper.step(U, dt, diag, rest, tol)
        if dg.is_finite(U, NG) >= 0:
            raise FloatingPointError(f"non-finite state at t = {t:.6g} s")
    return U[:, NG:-NG].copy(), t
