"""What the 1D and 2D solvers do around the step, written once: the release redo and dt
halving (step_with_release) and the Python time loop (TimeLoop), each solver's run giving
the pieces of its dimension (docs/architecture.md, "One source step, one transport, one
set of reductions for both dimensions")."""
from __future__ import annotations

import math
import warnings

import numpy as np

from dilaflow.numerics.timeloop1d import MAX_HALVINGS, MAX_RELEASES, PROGRESS_EVERY  # one rule
from dilaflow.solvers.record1d import NG, checkpoint_if_due, collapsed_error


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
    raise positivity_error()


def positivity_error():
    return FloatingPointError("positivity lost even after halving the time step "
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


def nonfinite_error(t, where):
    return FloatingPointError(f"non-finite state at t = {t:.6g} s, {where}")


class TimeLoop:
    """The time loop on one run record ``rec`` (record1d.new_record, record2d.new_record):
    ckpt = (path, interval, fingerprint) or None. A solver's run defines cfl_dt, step,
    nonfinite, update_maxima, hyperbolicity, fastest and record_output; stepped (what a
    step adds to the record besides t and nstep) is optional."""

    def __init__(self, P, grid, st, rec, times, t_end, cfl, progress, ckpt):
        self.P, self.g, self.st, self.rec = P, grid, st, rec
        self.times, self.t_end, self.cfl = np.asarray(times, float), float(t_end), cfl
        self.progress, self.ckpt = progress, ckpt
        self.dt_min = float(rec["dt_min"]) if "dt_min" in rec else 0.0
        self.prim = np.zeros((len(rec["U"]),) + rec["maxima"].shape[1:])   # output primitives

    def stepped(self, used):
        """What a step of length ``used`` adds to the record (t and nstep aside)."""

    def next_dt(self, target):
        """The CFL step (cfl_dt: inf without a wave speed) up to target; a step below
        the floor dt_min (record1d.dt_floor) raises record1d.collapsed_error."""
        cfl_dt = self.cfl_dt()
        if cfl_dt < self.dt_min:
            self.collapsed(cfl_dt)
        return min(target - float(self.rec["t"]), cfl_dt)

    def collapsed(self, dt):
        """Raise record1d.collapsed_error at the fastest cell."""
        raise collapsed_error(dt, float(self.rec["t"]), f", {self.fastest()}")

    def check_hyperbolicity(self):
        """Count a step of lost hyperbolicity in rec["hyp"] (steps, first time, first x,
        worst ratio), warning at the first one."""
        count, x, where, val = self.hyperbolicity()
        hyp, t = self.rec["hyp"], float(self.rec["t"])
        if count > 0:
            if hyp[0] == 0:
                hyp[1], hyp[2] = t, x
                warn_hyperbolicity(t, where, count, val, stacklevel=4)
            hyp[0] += 1
            hyp[3] = max(hyp[3], val)

    def report(self):
        """Progress every PROGRESS_EVERY steps."""
        if self.progress is not None and self.rec["nstep"] % PROGRESS_EVERY == 0:
            self.progress(float(self.rec["t"]))

    def advance(self, target):
        """Steps until t == target."""
        rec = self.rec
        while float(rec["t"]) < target:
            t = float(rec["t"])
            dt = self.next_dt(target)
            used = self.step(dt, target - t)
            rec["t"] = np.float64(target if used == target - t else t + used)
            self.stepped(used)
            rec["nstep"] += 1
            where = self.nonfinite()
            if where is not None:
                raise nonfinite_error(float(rec["t"]), where)
            self.update_maxima()
            self.check_hyperbolicity()
            checkpoint_if_due(self.ckpt, rec)
            self.report()

    def run(self):
        """Every output time, then t_end."""
        rec = self.rec
        while int(rec["out_idx"]) < self.times.size:
            self.advance(self.times[int(rec["out_idx"])])
            self.record_output()
        self.advance(self.t_end)
        if self.progress is not None:
            self.progress(float(rec["t"]))


def run_attrs(rec, solver, order, cfl, limiter, splitting, shear_passes, h_thr,
              reconstruction):
    """The attributes of a run's dataset: its settings, steps and hyperbolicity record."""
    hyp = rec["hyp"]
    return {"solver": solver, "order": int(order), "cfl": float(cfl), "limiter": limiter,
            "reconstruction": reconstruction, "splitting": splitting,
            "source_passes": int(shear_passes),
            "n_steps": int(rec["nstep"]), "arrival_threshold": float(h_thr),
            "hyperbolicity_lost_steps": int(hyp[0]),
            "hyperbolicity_first_time": float(hyp[1]),
            "hyperbolicity_first_x": float(hyp[2]),
            "hyperbolicity_worst_ratio": float(hyp[3])}


def cfl_step(s, d, cfl):
    """cfl d / s of a wave speed s over cells of size d, inf where s <= 0."""
    return cfl * d / s if s > 0.0 else math.inf
