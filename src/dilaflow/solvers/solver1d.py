"""1D finite-volume solver: transport (numerics/transport/stage1d) + implicit source step
(numerics/sources/step, on one row of cells), split per time step (docs/numerics.md).

    solve(P, x, b, fields, *, bc=("wall", "wall"), t_end, times, cfl=0.45, order=2,
          progress=None, checkpoint=None, restart=None) -> xarray.Dataset

Extra keywords (defaults are the documented method): limiter "minmod" | "mc" (surface-type
variables), splitting "lie" (transport then sources) | "strang" (S(dt/2) T(dt) S(dt/2)) |
"strang2" (T(dt/2) S2(dt) T(dt/2), second order where the sources are smooth:
numerics/splitting.py, docs/convergence.md),
shear_passes (1: the dilatancy at the shear rate of the step's input state; n > 1: up to n
coupled passes towards the shear rate of its output state, docs/convergence.md; a case
file's numerics.source_passes).
"""
from __future__ import annotations

import warnings

import numpy as np

from dilaflow.numerics import reductions1d as dg
from dilaflow.numerics import splitting as sp
from dilaflow.numerics import timeloop1d
from dilaflow.numerics.sources.lines import ST_SHEAR_PASSES
from dilaflow.numerics.sources.step import new_row_scratch
from dilaflow.numerics.transport.muscl import EPS_PHASE, LIM_MC, LIM_MINMOD, new_work
from dilaflow.numerics.transport.stage1d import euler_stage
from dilaflow.solvers.defaults import DEFAULT_CFL, DEFAULT_ORDER
from dilaflow.solvers.record1d import (FIELD_NAMES, NG, DIAG_ROWS, Grid, build_dataset,
                          checkpoint_if_due, collapsed_error, dt_floor, fingerprint,
                          initial_state, load_checkpoint, new_record)

NDIAG = 6
MAX_HALVINGS, MAX_RELEASES = timeloop1d.MAX_HALVINGS, timeloop1d.MAX_RELEASES   # one retry rule


def step_with_release(st, U, dt, diag, rest, tol, release):
    """The retry logic of a split step, shared by the 1D and 2D steppers: ``st._split``
    is redone from the saved state when ``release(used, rest, NG)`` unflags released rest
    cells (at most MAX_RELEASES times), and dt is halved when positivity is lost."""
    st.save(U)
    np.copyto(st.rest0, rest)
    for _ in range(MAX_HALVINGS):
        np.copyto(st.used, st.rest0)
        for k in range(MAX_RELEASES):
            np.copyto(rest, st.used)
            if not st._split(U, dt, diag, rest, tol, k == MAX_RELEASES - 1):
                break
            if release(st.used, rest, NG) == 0 or k == MAX_RELEASES - 1:
                return dt
            st.restart(U)                        # back to the saved state for the redo
        st.restore(U)
        dt *= 0.5
    raise FloatingPointError("positivity lost even after halving the time step "
                             f"{MAX_HALVINGS} times")


class HyperbolicityWarning(UserWarning):
    """The fluid-over-mixture two-layer system has complex eigenvalues somewhere."""


def warn_hyperbolicity(t, where: str, count: int, val, stacklevel: int) -> None:
    """The HyperbolicityWarning of a step where ``count`` cells lost the two-layer
    hyperbolicity, the first at ``where``; ``stacklevel`` as for warnings.warn, counted
    from the caller."""
    warnings.warn(f"two-layer hyperbolicity lost at t = {t:.6g} s, {where} ({count} cells; "
                  f"|v - u_f|/sqrt(g' (h_m + h_f)) = {val:.3g}); no damping is added",
                  HyperbolicityWarning, stacklevel=stacklevel + 1)


def record_hyperbolicity(hyp, t, x, where: str, count: int, val, stacklevel: int) -> None:
    """Count a step of lost hyperbolicity in ``hyp`` (steps, first time, first x, worst
    ratio), warning at the first one (warn_hyperbolicity)."""
    if hyp[0] == 0:
        hyp[1], hyp[2] = t, x
        warn_hyperbolicity(t, where, count, val, stacklevel + 1)
    hyp[0] += 1
    hyp[3] = max(hyp[3], val)


def load_source_step():
    """The implicit source step of the 1D state (numerics/sources/step.py: one
    code for both dimensions, on one row of cells)."""
    from dilaflow.numerics.sources.step import source_step1
    return source_step1


class _Stepper:
    """Work arrays (allocated once) and one split time step."""

    def __init__(self, P, grid, order, limiter, splitting, shear_passes=1):
        self.P, self.g, self.order, self.splitting = P, grid, order, splitting
        self.lim = {"minmod": LIM_MINMOD, "mc": LIM_MC}[limiter]
        N = grid.N
        self.W, self.Rm, self.Rp = new_work(N)
        self.FL, self.FR = np.zeros((6, N)), np.zeros((6, N))
        self.U1, self.Ub = np.zeros((6, N)), np.zeros((6, N))
        self.source = load_source_step()
        self.fused = self.source is timeloop1d.source_step1
        self.wk = (grid.bt, self.W, self.Rm, self.Rp, self.FL, self.FR, self.U1, grid.bcL,
                   grid.bcR, grid.dx, new_row_scratch(N))
        self.wk[10][1][7][ST_SHEAR_PASSES] = shear_passes
        self.rest0 = np.zeros(N, dtype=np.int8)
        self.used = np.zeros(N, dtype=np.int8)
        inner = np.zeros(N, dtype=np.int8)
        inner[NG:-NG] = 1
        self.wk += (sp.new_scratch(self.U1, inner, self.wk[10][1][7]),)   # strang2
        self.sc = (self.Ub, self.rest0, self.used)

    def _stage(self, U, U0, Uout, c0, c1, dt, rest):
        g = self.g
        g.fill(U)
        return euler_stage(U, U0, Uout, c0, c1, dt, g.dx, g.bt, self.W, self.Rm, self.Rp,
                           self.FL, self.FR, rest, NG, self.order, self.lim, self.P)

    def transport(self, U, dt, rest):
        """SSP-RK2 (Heun) or forward Euler on the interior of U, in place."""
        self.g.fill(U, rest)
        if self.order == 1:
            self._stage(U, U, self.U1, 0.0, 1.0, dt, rest)
        else:
            self._stage(U, U, self.U1, 0.0, 1.0, dt, rest)
            self._stage(self.U1, U, self.U1, 0.5, 0.5, dt, rest)
        U[:, NG:-NG] = self.U1[:, NG:-NG]

    def sources(self, U, dt, diag, rest):
        self.g.fill(U, rest)
        self.source(U, self.g.b, self.g.dx, dt, NG, self.P, diag, rest, self.wk[10])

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
        if self.splitting == "strang2":
            raise NotImplementedError("splitting='strang2' runs in the compiled time loop "
                                      "only (solve, not run_steps)")
        if self.splitting == "strang":
            self.sources(U, 0.5 * dt, diag, rest)
        self.transport(U, dt, rest)
        if dg.clean_up(U, NG, self.P.h_dry, tol, self.P.rho_f <= 0.0) < 0.0:
            return False
        self.sources(U, 0.5 * dt if self.splitting == "strang" else dt, diag, rest)
        return dg.clean_up(U, NG, self.P.h_dry, tol, self.P.rho_f <= 0.0) >= 0.0

    def step(self, U, dt, diag, rest, tol):
        """One split step; halves dt (from the same state) if positivity was lost.
        A cell flagged at rest that the source step releases (v != 0 after it) is unflagged
        and the step redone from the same state (docs/numerics.md §5: the blocked
        interface must not apply a force without the mass flux that pays its work).
        Returns the dt actually used."""
        return step_with_release(self, U, dt, diag, rest, tol, dg.release)


def _initial_diag(stepper, U):
    """diag of the initial state: the source step with dt = 0 (diag only), on a copy."""
    diag = np.zeros((NDIAG, stepper.g.N))
    rest = np.zeros(stepper.g.N, dtype=np.int8)
    stepper.sources(U.copy(), 0.0, diag, rest)
    return diag


def _initial_rest(U, h_dry):
    """Grains at rest at t = 0 where v == 0 and the cell has grains (the source step
    updates it every step; cells without grains are never at rest)."""
    h = U[0] + U[1]
    return ((U[3] == 0.0) & (h > h_dry) & (U[0] > EPS_PHASE * h)).astype(np.int8)


class _Run:
    """The time loop on one run record."""

    def __init__(self, P, grid, stepper, rec, times, t_end, cfl, progress, checkpoint):
        self.P, self.g, self.st, self.rec = P, grid, stepper, rec
        self.times, self.t_end, self.cfl = np.asarray(times, float), float(t_end), cfl
        self.progress, self.ckpt = progress, checkpoint
        self.tol, self.h_thr = float(rec["tol"]), float(rec["h_thr"])
        self.dt_min = float(rec["dt_min"]) if "dt_min" in rec else 0.0
        self.prim = np.zeros((6, grid.nx))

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

    def update_maxima(self):
        rec = self.rec
        mx = rec["maxima"]
        dg.update_maxima(rec["U"], rec["diag"], float(rec["t"]), NG, self.h_thr, self.P,
                         mx[0], mx[1], mx[2], mx[3], mx[4], mx[5])

    def check_hyperbolicity(self):
        count, worst, val = dg.hyperbolicity_check(self.rec["U"], NG, self.P)
        if count > 0:
            x = self.g.xg[worst]
            record_hyperbolicity(self.rec["hyp"], float(self.rec["t"]), x, f"x = {x:.6g} m",
                                 count, val, stacklevel=4)

    def next_dt(self, target):
        s = dg.wave_speed_bound(self.rec["U"], NG, self.P)
        dt = target - float(self.rec["t"])
        if s <= 0.0:
            return dt
        cfl_dt = self.cfl * self.g.dx / s
        if cfl_dt < self.dt_min:
            self.collapsed(cfl_dt)
        return min(dt, cfl_dt)

    def collapsed(self, dt):
        """Raise record1d.collapsed_error at the fastest cell."""
        dg.primitive_rows(self.rec["U"], NG, self.P.h_dry, self.prim)
        i = int(np.argmax(np.max(np.abs(self.prim[3:6]), axis=0)))
        raise collapsed_error(dt, float(self.rec["t"]), f", x = {self.g.x[i]:.6g} m")

    def advance(self, target):
        if self.st.fused:
            return self.advance_fused(target)
        rec = self.rec
        while float(rec["t"]) < target:
            t = float(rec["t"])
            dt = self.next_dt(target)
            used = self.st.step(rec["U"], dt, rec["diag"], rec["rest"], self.tol)
            rec["t"] = np.float64(target if used == target - t else t + used)
            rec["dissipated"] = np.float64(float(rec["dissipated"])
                                           - used * dg.total_dissipation(rec["diag"], NG,
                                                                         self.g.dx))
            rec["nstep"] += 1
            bad = dg.is_finite(rec["U"], NG)
            if bad >= 0:
                raise FloatingPointError(f"non-finite state at t = {float(rec['t']):.6g} s, "
                                         f"x = {self.g.xg[bad]:.6g} m")
            self.update_maxima()
            self.check_hyperbolicity()
            self.maybe_checkpoint()
            if self.progress is not None and rec["nstep"] % 50 == 0:
                self.progress(float(rec["t"]))

    def advance_fused(self, target):
        """The same loop compiled (numerics/timeloop1d.advance): Python only at stops, and
        every 50 steps also without a progress report, so that a signal (Ctrl-C, SIGTERM)
        is seen within 50 steps, not at the next output."""
        rec, st, g = self.rec, self.st, self.g
        state = np.array([float(rec["t"]), float(rec["nstep"]), float(rec["dissipated"]),
                          float(rec["next_ckpt"]) if self.ckpt else np.inf])
        info = np.zeros(3)
        while True:
            code = timeloop1d.advance(rec["U"], rec["diag"], rec["rest"], g.b, g.xg, st.wk,
                                  st.sc, rec["maxima"], rec["hyp"], state, info,
                                  float(target), self.cfl, self.tol, self.h_thr, st.order,
                                  st.lim, sp.SPLITTINGS.index(st.splitting), True,
                                  self.dt_min,
                                  self.P)
            rec["t"], rec["nstep"] = np.float64(state[0]), np.int64(state[1])
            rec["dissipated"] = np.float64(state[2])
            if code == timeloop1d.POSITIVITY:
                raise FloatingPointError("positivity lost even after halving the time "
                                         f"step {MAX_HALVINGS} times")
            if code == timeloop1d.NONFINITE:
                raise FloatingPointError(f"non-finite state at t = {state[0]:.6g} s, "
                                         f"x = {g.xg[int(info[0])]:.6g} m")
            if code == timeloop1d.COLLAPSED:
                self.collapsed(info[0])
            if code == timeloop1d.HYP_LOST:
                warn_hyperbolicity(state[0], f"x = {info[1]:.6g} m", int(info[0]), info[2],
                                   stacklevel=4)
            self.maybe_checkpoint()
            if self.ckpt is not None:
                state[3] = float(rec["next_ckpt"])
            if self.progress is not None and rec["nstep"] % 50 == 0:
                self.progress(float(rec["t"]))
            if state[0] >= target:
                return

    def maybe_checkpoint(self):
        checkpoint_if_due(self.ckpt, self.rec)

    def run(self):
        rec = self.rec
        while int(rec["out_idx"]) < self.times.size:
            target = self.times[int(rec["out_idx"])]
            self.advance(target)
            self.record_output()
        self.advance(self.t_end)
        if self.progress is not None:
            self.progress(float(rec["t"]))


def solve(P, x, b, fields, *, bc=("wall", "wall"), t_end, times, cfl=DEFAULT_CFL[1],
          order=DEFAULT_ORDER, progress=None, checkpoint=None, restart=None, limiter="minmod",
          splitting="lie", shear_passes=1):
    """Run the 1D model (contract: docs/architecture.md); see docs/numerics.md."""
    if order not in (1, 2) or not 0.0 < cfl < 1.0 or splitting not in sp.SPLITTINGS:
        raise ValueError(f"order={order!r} (1|2), cfl={cfl!r} (0, 1), splitting="
                         f"{splitting!r} ('lie'|'strang'|'strang2')")
    check_passes(shear_passes)
    grid = Grid(P, x, b, bc)
    stepper = _Stepper(P, grid, order, limiter, splitting, shear_passes)
    fp = fingerprint(P, grid, t_end, times, cfl, order, limiter, splitting, shear_passes)
    if restart is not None:
        rec = load_checkpoint(restart, fp)
    else:
        U = initial_state(grid, fields)
        grid.fill(U)
        ck_int = float(checkpoint[1]) if checkpoint else np.inf
        rec = new_record(U, _initial_rest(U, P.h_dry), _initial_diag(stepper, U),
                         len(times), grid.nx, ck_int)
        rec["tol"] = np.float64(1e-12 * max(float(np.max(U[:3].sum(axis=0))), P.h_dry))
        rec["h_thr"] = np.float64(max(10.0 * P.h_dry, 1e-3 * float(np.max(U[0] + U[1]))))
        rec["dt_min"] = np.float64(dt_floor(U, P, grid.dx))
    ck = None
    if checkpoint is not None and float(checkpoint[1]) > 0.0:
        ck = (checkpoint[0], float(checkpoint[1]), fp)
    run = _Run(P, grid, stepper, rec, times, t_end, cfl, progress, ck)
    if restart is None:
        run.update_maxima()
    run.run()
    attrs = _attrs(rec, run, order, cfl, limiter, splitting, shear_passes)
    if splitting == "strang2":
        attrs.update(source_counts(stepper.wk[11]))
    return build_dataset(rec, grid, times, attrs)


def source_counts(sv):
    """The output attributes of a strang2 run: its source steps that took S2, those that
    kept S(dt/2) S(dt/2), and the cells of the former whose momenta kept S(dt/2) S(dt/2)
    (numerics/splitting.py; counted since the start, or the restart; a redone step counts
    again)."""
    counts = sv[-1]
    return {"source_extrapolated_steps": int(counts[sp.N_EXTRAPOLATED]),
            "source_kept_steps": int(counts[sp.N_KEPT]),
            "source_momenta_kept_cells": int(counts[sp.N_CELLS_KEPT])}


def check_passes(shear_passes):
    """shear_passes: an integer >= 1 (ValueError naming it otherwise)."""
    if (isinstance(shear_passes, bool) or not isinstance(shear_passes, (int, np.integer))
            or shear_passes < 1):
        raise ValueError(f"shear_passes={shear_passes!r}: must be an integer >= 1")


def _attrs(rec, run, order, cfl, limiter, splitting, shear_passes):
    hyp = rec["hyp"]
    return {"solver": "dilaflow.solvers.solver1d", "order": int(order), "cfl": float(cfl),
            "limiter": limiter, "splitting": splitting, "source_passes": int(shear_passes),
            "n_steps": int(rec["nstep"]),
            "arrival_threshold": run.h_thr, "hyperbolicity_lost_steps": int(hyp[0]),
            "hyperbolicity_first_time": float(hyp[1]),
            "hyperbolicity_first_x": float(hyp[2]),
            "hyperbolicity_worst_ratio": float(hyp[3])}


def run_steps(P, x, b, fields, *, bc=("wall", "wall"), nsteps, cfl=DEFAULT_CFL[1],
              order=DEFAULT_ORDER, limiter="minmod", splitting="lie", shear_passes=1):
    """Advance ``nsteps`` CFL steps (no outputs); returns (U interior (6, nx), t).
    For tests and benchmarks."""
    grid = Grid(P, x, b, bc)
    stepper = _Stepper(P, grid, order, limiter, splitting, shear_passes)
    U = initial_state(grid, fields)
    grid.fill(U)
    rest, diag = _initial_rest(U, P.h_dry), np.zeros((NDIAG, grid.N))
    tol = 1e-12 * max(float(np.max(U[:3].sum(axis=0))), P.h_dry)
    t = 0.0
    for _ in range(nsteps):
        s = dg.wave_speed_bound(U, NG, P)
        dt = cfl * grid.dx / s if s > 0.0 else 1e-3
        t += stepper.step(U, dt, diag, rest, tol)
        if dg.is_finite(U, NG) >= 0:
            raise FloatingPointError(f"non-finite state at t = {t:.6g} s")
    return U[:, NG:-NG].copy(), t
