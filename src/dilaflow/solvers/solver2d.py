"""2D finite-volume solver on a uniform grid over b(x, y) (docs/numerics2d.md).

    solve(P, x, y, b, fields, *, bc, t_end, times, cfl=0.25, order=2, progress=None,
          checkpoint=None, restart=None) -> xarray.Dataset on (time, y, x)

fields: dict of (ny, nx) arrays phi, h_m, h_f, v_x, v_y, u_x, u_y, u_f_x, u_f_y; bc: dict
(left, right, bottom, top) or 4-tuple, each "wall" | "outflow" | "periodic" (or a side
with values, as solver1d's). Each step: the transport, then the source step
(docs/numerics2d.md §2-§3); checkpoint, restart: §6; the other keywords as solver1d's
(splitting: all of numerics/splitting.SPLITTINGS but "strang").
"""
from __future__ import annotations

import math

import numpy as np

from dilaflow.numerics import reductions as dg
from dilaflow.solvers.defaults import DEFAULT_CFL, DEFAULT_LIMITER, DEFAULT_ORDER, \
    DEFAULT_RECONSTRUCTION, DEFAULT_SHEAR_PASSES, DEFAULT_SPLITTING, SPLITTINGS_BOTH, \
    check_settings
from dilaflow.solvers.grid2d import Grid2D
from dilaflow.solvers.record1d import checkpoint_spec, load_checkpoint, positivity_tol
from dilaflow.solvers.record2d import NG, build_dataset, fingerprint, initial_state, \
    new_record, record_output
from dilaflow.solvers.solver1d import NDIAG, initial_rest, keep_lag, source_counts
from dilaflow.solvers.stepper2d import Stepper2D
from dilaflow.solvers.timeloop import TimeLoop, run_attrs


class _Run(TimeLoop):
    """The time loop on one run record (solvers/timeloop.TimeLoop)."""

    def cfl_dt(self):
        return self.st.next_dt(self.rec["U"], self.cfl)

    def step(self, dt, remaining):
        rec = self.rec
        self.st.full_diag = dt == remaining       # a step that lands on an output time
        self.g.set_time(float(rec["t"]) + 0.5 * dt)   # the side values (hydrographs)
        return self.st.step(rec["U"], dt, rec["diag"], rec["rest"], rec["tol"])

    def nonfinite(self):
        j, i = dg.nonfinite_cell(self.rec["U"], NG)
        return None if j < 0 else f"(x, y) = ({self.g.xg[i]:.6g}, {self.g.gy.xg[j]:.6g}) m"

    def update_maxima(self):
        rec = self.rec
        dg.update_maxima_box(rec["U"], rec["diag"], rec["t"], NG, rec["h_thr"], self.P,
                             rec["maxima"], self.st.ls.done)

    def fastest(self):
        dg.primitive_fields(self.rec["U"], NG, self.P.h_dry, self.prim)
        p = self.prim
        speed = np.maximum(np.maximum(np.hypot(p[3], p[4]), np.hypot(p[5], p[6])),
                           np.hypot(p[7], p[8]))
        j, i = np.unravel_index(int(np.argmax(speed)), speed.shape)
        return f"(x, y) = ({self.g.x[i]:.6g}, {self.g.gy.x[j]:.6g}) m"

    def hyperbolicity(self):
        count, j, i, val = dg.hyperbolicity_cells(self.rec["U"], NG, self.P)
        x, y = self.g.xg[i], self.g.gy.xg[j]
        return count, x, f"(x, y) = ({x:.6g}, {y:.6g}) m", val

    def record_output(self):
        record_output(self.rec, self.g, self.P, self.prim)


def _setup(P, x, y, b, fields, bc, order, cfl, limiter,
           shear_passes=DEFAULT_SHEAR_PASSES, splitting=DEFAULT_SPLITTING,
           reconstruction=DEFAULT_RECONSTRUCTION):
    check_settings(order, cfl, splitting, SPLITTINGS_BOTH, shear_passes, reconstruction)
    grid = Grid2D(P, x, y, b, bc)
    st = Stepper2D(P, grid, order, limiter, shear_passes, splitting, reconstruction)
    U = initial_state(grid, fields)
    grid.fill(U)
    rest = initial_rest(U, P.h_dry)
    diag = np.zeros((NDIAG, grid.NY, grid.NX))
    st.sources(U.copy(), 0.0, diag, rest.copy())     # diag of the initial state (as 1D)
    return grid, st, U, rest, diag


def solve(P, x, y, b, fields, *, bc, t_end, times, cfl=DEFAULT_CFL[2], order=DEFAULT_ORDER,
          progress=None, limiter=DEFAULT_LIMITER, checkpoint=None, restart=None,
          shear_passes=DEFAULT_SHEAR_PASSES, splitting=DEFAULT_SPLITTING,
          reconstruction=DEFAULT_RECONSTRUCTION):
    """Run the 2D model (module doc, docs/numerics2d.md); shear_passes, reconstruction: as
    solver1d."""
    grid, st, U, rest, diag = _setup(P, x, y, b, fields, bc, order, cfl, limiter,
                                     shear_passes, splitting, reconstruction)
    times = np.asarray(times, float)
    fp = fingerprint(P, grid, t_end, times, cfl, order, limiter, shear_passes, splitting,
                     reconstruction)
    ck = checkpoint_spec(checkpoint, fp)
    if restart is not None:
        rec = load_checkpoint(restart, fp)
    else:
        rec = new_record(U, rest, diag, times.size, grid, P, ck[1] if ck else np.inf)
        dg.update_maxima_box(U, diag, 0.0, NG, rec["h_thr"], P, rec["maxima"],
                           (0, grid.NY, 0, grid.NX))
    if st.lag is not None:
        keep_lag(rec, st.lag[0], splitting)
    _Run(P, grid, st, rec, times, t_end, cfl, progress, ck).run()
    attrs = run_attrs(rec, "dilaflow.solvers.solver2d", order, cfl, limiter, splitting,
                      shear_passes, rec["h_thr"], reconstruction)
    if st.sv is not None:
        attrs.update(source_counts(st.sv))
    return build_dataset(rec, grid, times, attrs)


def run_steps(P, x, y, b, fields, *, bc, nsteps, cfl=DEFAULT_CFL[2], order=DEFAULT_ORDER,
              limiter=DEFAULT_LIMITER, shear_passes=DEFAULT_SHEAR_PASSES,
              splitting=DEFAULT_SPLITTING, reconstruction=DEFAULT_RECONSTRUCTION):
    """Advance ``nsteps`` CFL steps (no outputs); returns (U interior (9, ny, nx), t).
    For tests and benchmarks."""
    grid, st, U, rest, diag = _setup(P, x, y, b, fields, bc, order, cfl, limiter,
                                     shear_passes, splitting, reconstruction)
    tol = positivity_tol(U, P)
    t = 0.0
    for _ in range(nsteps):
        dt = st.next_dt(U, cfl)
        dt = dt if math.isfinite(dt) else 1e-3
        grid.set_time(t + 0.5 * dt)
        t += st.step(U, dt, diag, rest, tol)
        if dg.nonfinite_cell(U, NG)[0] >= 0:
            raise FloatingPointError(f"non-finite state at t = {t:.6g} s")
    return U[:, NG:-NG, NG:-NG].copy(), t
