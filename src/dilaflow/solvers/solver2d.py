"""2D finite-volume solver on a uniform grid over b(x, y) (docs/numerics2d.md).

    solve(P, x, y, b, fields, *, bc, t_end, times, cfl=0.25, order=2, progress=None,
          checkpoint=None, restart=None) -> xarray.Dataset on (time, y, x)

fields: dict of (ny, nx) arrays phi, h_m, h_f, v_x, v_y, u_x, u_y, u_f_x, u_f_y; bc: dict
(left, right, bottom, top) or 4-tuple, each "wall" | "outflow" | "periodic". Each step:
unsplit transport (numerics/transport/stage2d, SSP-RK2 + MUSCL, the 1D interface flux per
direction), then the implicit source step (numerics/sources/step), dt halved from the same
state if positivity is lost (as solver1d). dt = cfl min(dx/s_x, dy/s_y) with the 1D speed
bound per direction; cfl <= 0.25 keeps dt (s_x/dx + s_y/dy) <= 0.5, the 1D bound.
checkpoint=(path, interval), restart=path: as solver1d (docs/numerics2d.md §6).
"""
from __future__ import annotations

import math
import warnings

import numba
import numpy as np

from dilaflow.numerics import reductions2d as dg
from dilaflow.numerics.ghosts import BC_CODES
from dilaflow.numerics.ghosts import fill_scalar2d, fill_state2d
from dilaflow.numerics.transport.muscl import EPS_PHASE, LIM_MC, LIM_MINMOD
from dilaflow.numerics.sources.lines import ST_SHEAR_PASSES, LineScratch
from dilaflow.numerics.sources.step import join_boxes, new_memo, source_step2d
from dilaflow.numerics.sources.cells import BOX_MARGIN, new_scratch, occupied_box, within
from dilaflow.numerics.transport.stage2d import (StageWork, changed_box, copy_box, copy_outside,
                                  keep_changed, primitives2d, stage, stage_region, STENCIL,
                                  wave_speeds)
from dilaflow.solvers.solver1d import HyperbolicityWarning, NDIAG, check_passes, \
    step_with_release
from dilaflow.solvers.record1d import Grid, checkpoint_if_due, collapsed_error, load_checkpoint
from dilaflow.solvers.record2d import (NG, build_dataset, fingerprint, initial_state, new_record,
                          record_output)

SIDES = ("left", "right", "bottom", "top")


class Grid2D:
    """Uniform grid with NG ghosts per side; b (ghosted bed), btx (b~ = b - x tan theta of
    the rows, x-ghosts as record1d.Grid), bty (the same b~ with the y-ghosts of b), both
    (NY, NX)."""

    def __init__(self, P, x, y, b, bc):
        self.bc = _bc_tuple(bc)
        codes = [BC_CODES.get(s) for s in self.bc]
        if None in codes or any((self.bc[k] == "periodic") != (self.bc[k + 1] == "periodic")
                                for k in (0, 2)):
            raise ValueError(f"bc={bc!r}: each side 'wall'|'outflow'|'periodic' (periodic on "
                             "both sides of a direction)")
        self.codes = tuple(codes)
        b = np.asarray(b, dtype=float)
        self.gx = Grid(P, x, b[0], self.bc[:2])
        self.gy = Grid(P, y, b[:, 0], self.bc[2:])
        self.nx, self.ny, self.dx, self.dy = self.gx.nx, self.gy.nx, self.gx.dx, self.gy.dx
        if b.shape != (self.ny, self.nx):
            raise ValueError(f"b: shape {b.shape}, expected (ny, nx) = {(self.ny, self.nx)}")
        self.x, self.y, self.xg = self.gx.x, self.gy.x, self.gx.xg
        self.NX, self.NY = self.nx + 2 * NG, self.ny + 2 * NG
        self.b = np.zeros((self.NY, self.NX))
        self.b[NG:-NG, NG:-NG] = b
        fill_scalar2d(self.b, NG, *self.codes)
        self.btx = np.zeros((self.NY, self.NX))
        for j in range(self.ny):
            self.btx[NG + j] = Grid(P, x, b[j], self.bc[:2]).bt
        self.bty = self.b - (self.xg * math.tan(P.theta))[None, :]

    def fill(self, U, rest=None):
        fill_state2d(U, NG, *self.codes)
        if rest is not None:
            fill_scalar2d(rest, NG, *self.codes)


def n_blocks(ny):
    """Row blocks of the transport stage: 4 per thread (load balance), >= 4 rows each."""
    return max(1, min(4 * numba.get_num_threads(), ny // 4))


def _bc_tuple(bc):
    if isinstance(bc, dict):
        unknown = set(bc) - set(SIDES)
        if unknown or len(bc) != 4:
            raise ValueError(f"bc={bc!r}: need the keys {SIDES}")
        return tuple(bc[s] for s in SIDES)
    bc = tuple(bc)
    if len(bc) != 4:
        raise ValueError(f"bc={bc!r}: need 4 sides (left, right, bottom, top)")
    return bc


def _contains(outer, box):
    """box lies within outer."""
    return (outer[0] <= box[0] and box[1] <= outer[1] and outer[2] <= box[2]
            and box[3] <= outer[3])


def _widen(box, w):
    """box widened by w cells on every side (not clipped)."""
    return box[0] - w, box[1] + w, box[2] - w, box[3] + w


class Stepper2D:
    """Work arrays (allocated once) and one split time step (solver1d._Stepper in 2D)."""

    def __init__(self, P, grid, order, limiter, shear_passes=1):
        self.P, self.g, self.order = P, grid, order
        self.lim = {"minmod": LIM_MINMOD, "mc": LIM_MC}[limiter]
        shape = (9, grid.NY, grid.NX)
        self.U1, self.Ub = np.zeros(shape), np.zeros(shape)
        self.rest0 = np.zeros((grid.NY, grid.NX), dtype=np.int8)
        self.used = np.zeros((grid.NY, grid.NX), dtype=np.int8)
        self.work = StageWork(grid.NY, grid.NX, n_blocks(grid.ny))
        self.Q, self.ls = new_scratch(grid.NY, grid.NX), LineScratch(grid.NY, grid.NX)
        self.ls.st[ST_SHEAR_PASSES] = shear_passes
        self.full_diag = True        # all diag rows (else p_e_base only): _Run.advance
        self.whole = (NG, grid.NY - NG, NG, grid.NX - NG)
        self.saved, self.sbox, self.box = None, self.whole, self.whole   # redo_box
        self.pbox = (0, grid.NY, 0, grid.NX)   # sbox of the last whole transport: wbox
        self.wbox = self.pbox
        self.flagged = False         # a cell flagged at rest: a redo is possible
        self.Ut = None               # keep_transport's arrays, allocated on first use
        self.u1box = self.pbox       # where the last stage 1 wrote U1 (redo_box)

    def _stage(self, U, U0, Uout, c0, c1, dt, rest, box, region):
        """One stage on box, the primitives of U computed on region (stage_region of box,
        or of wbox for the whole interior)."""
        g, P, w = self.g, self.P, self.work
        g.fill(U)
        primitives2d(U, w.W, P.h_dry, w.EXT, region)
        stage(U, U0, Uout, w.W, g.btx, g.bty, rest, *w.args(), c0, c1, dt / g.dx, dt / g.dy,
              NG, self.order, self.lim, P, box)

    def transport(self, U, dt, rest):
        """SSP-RK2 (order 2) or forward Euler, in place (stage outputs: U1, then U): on
        the occupied box (stage_boxes) or on the whole interior; in a release redo only
        near the released cells (redo_box)."""
        g = self.g
        g.fill(U, rest)
        self.flagged = bool(rest.any())
        box = self.redo_box(dt, rest)
        if box == self.whole:                          # keep_transport's box, wbox
            self.sbox = occupied_box(U, NG, self.REDO_MARGIN + 1)
            boxes = self.stage_boxes(self.sbox)
            if boxes is None:
                self.wbox, self.pbox = join_boxes(self.sbox, self.pbox), self.sbox
                region = stage_region(self.wbox, g.NY, g.NX)
                boxes = ((box, region), (box, region))
                self.u1box = (0, g.NY, 0, g.NX)        # where stage 1 wrote U1
            else:
                self.wbox, self.pbox = self.sbox, join_boxes(self.sbox, self.pbox)
                self.u1box = boxes[0][0] if self.order == 2 else None
        else:
            inner = box if self.order == 1 else (box[0] + 2, box[1] - 2, box[2] + 2,
                                                 box[3] - 2)
            boxes = self._regions(inner, box)
        if self.order == 2:
            self._stage(U, U, self.U1, 0.0, 1.0, dt, rest, *boxes[0])
            self._stage(self.U1, U, U, 0.5, 0.5, dt, rest, *boxes[1])
        else:
            self._stage(U, U, U, 0.0, 1.0, dt, rest, *boxes[1])
        if box != self.whole:
            copy_outside(U, self.Ut, self.sbox, box)
        self.box = box

    def stage_boxes(self, sbox):
        """((box, region) of stage 1 (None at order 1), (box, region) of the last stage)
        of a transport on the occupied box, or None (the whole interior) where a stage
        would read a ghost cell. The transport changes no cell outside sbox and leaves a cell's value as a
        stage of the whole interior computes it (stage2d.stage), so the last stage runs
        on sbox; it reads the stage-1 output U1 only on stage_region(sbox), so stage 1
        runs on sbox widened by STENCIL (there U1 = U outside sbox: empty cells without
        fluxes). No ghost is read: the ghosts of U1 need not be filled."""
        stages = (sbox,) if self.order == 1 else (_widen(sbox, STENCIL), sbox)
        boxes = self._regions(*stages)
        if not self._inside(boxes[0][1]):    # the widest region
            return None
        return boxes if self.order == 2 else (None, boxes[0])

    def _regions(self, *boxes):
        """(box, stage_region(box)) of each box: a stage's box, its primitives' region."""
        return tuple((b, stage_region(b, self.g.NY, self.g.NX)) for b in boxes)

    def _inside(self, region):
        """region (stage_region, clipped to the array) keeps off the ghost cells."""
        return region == self.interior(region)

    REDO_MARGIN = 4   # a flag's reach through both stages (3 cells), + 1

    # The transport of the whole interior computes the primitives (W, EXT) only on
    # stage_region(wbox), wbox = sbox joined with the sbox of the previous whole transport
    # (pbox; the whole array on the first one), and cleans up only wbox (within the
    # interior). Outside sbox the transport changes no cell, and every cell outside
    # stage_region(sbox) is empty in U and in U1 (sbox holds the occupied cells widened
    # by REDO_MARGIN + 1), so its primitives are those of the empty state, and so is EXT
    # of a row without a cell of stage_region(sbox). A cell or row outside
    # stage_region(wbox) is outside stage_region(pbox): it got those values at the last
    # whole transport, and a redo writes W and EXT only within its box, inside sbox. So W
    # and EXT equal those of the whole array wherever stage reads them. The clean-up
    # leaves a cleaned cell as it is (reductions2d.clean_up2d), the cells outside sbox
    # are as the last step's clean-ups left them, and the first step cleans the whole
    # interior. The source step changes no cell outside ls.done: the clean-up after it
    # runs there (docs/numerics2d.md §5).

    def interior(self, box):
        """The interior cells of box."""
        return within(box, NG, NG, self.g.NY, self.g.NX)

    def redo_box(self, dt, rest):
        """Interior box the transport runs on. A redo (same start state and dt as the
        attempt kept by keep_transport) differs from that attempt only in the flags of
        the released cells, and a flag reaches the cells of its faces in a stage: the
        order-2 output can differ only within 3 cells of them, the stage-1 output within
        1. So the transport runs on the released cells' box widened by REDO_MARGIN
        (stage 1: by REDO_MARGIN - 2; U1 keeps the kept attempt's stage 1 elsewhere, which
        covers that box widened by STENCIL unless the attempt ran on the occupied box
        and a released cell lies near its edge: a cell emptied at rest), and every other
        cell takes the kept attempt's output: bit for bit a transport of
        the whole grid. The whole interior otherwise, or where that box would reach a
        ghost cell (ghosts copy interior cells). Outside sbox (the start state's occupied
        cells widened by REDO_MARGIN + 1) the transport leaves every cell as it was."""
        if self.saved != dt:
            return self.whole
        box = changed_box(self.flags, rest, NG, self.REDO_MARGIN)
        if self.order == 2 and not _contains(self.u1box, _widen(box, STENCIL)):
            return self.whole           # its last stage would read U1 where the kept
        return box                      # attempt's stage 1 did not write it (stage_boxes)

    def keep_transport(self, U, dt, rest):
        """Keep the transport's output (after the clean-up) and its flags for redo_box;
        after a redo's transport, flag the cells where it differs from the kept one
        (self.changed, for the source step's replay: step.dilatancy_stage). Nothing
        where no cell is flagged at rest (no release, no redo: the phi = 0 limit)."""
        if not self.flagged:
            return
        if self.Ut is None:
            NY, NX = self.g.NY, self.g.NX
            self.Ut, self.flags = np.zeros((9, NY, NX)), np.zeros((NY, NX), dtype=np.int8)
            self.memo = new_memo(NY, NX)
            self.changed = np.zeros((NY, NX), dtype=np.int8)
        if self.box == self.whole:
            copy_box(self.Ut, U, self.sbox)
        else:
            keep_changed(self.Ut, U, self.sbox, self.box, self.changed)
        np.copyto(self.flags, rest)
        self.saved = dt

    SAVE_MARGIN = max(REDO_MARGIN + 1, BOX_MARGIN + 2)   # save: sbox, and ls.done's

    def save(self, U):
        """Ub = U (the start state of a step, step_with_release) on ubox, the box of the
        cells that an attempt of the step can change: its transport changes no cell
        outside sbox (the occupied cells widened by REDO_MARGIN + 1, redo_box) and
        empties none; a stage wets only neighbours of occupied cells, so after the
        transport the occupied cells lie within 2 cells of those before. Its source step
        changes no cell farther than BOX_MARGIN from those, and none outside the box it
        runs on, which joins ls.box (at the start of the step, the previous step's
        occupied box or a redo's box, within ubox) with that occupied box. The ghosts are
        not saved: each attempt's transport refills them from the interior. Both boxes
        are the whole array or keep off the ghosts (occupied_box), and so is their join."""
        self.ubox = join_boxes(occupied_box(U, NG, self.SAVE_MARGIN), self.ls.box)
        copy_box(self.Ub, U, self.ubox)

    def restore(self, U):
        """U = the saved start state (save) before the step is tried again."""
        copy_box(U, self.Ub, self.ubox)

    def restart(self, U):
        """U = the saved start state before a release redo (step_with_release)."""
        self.restore(U)

    def sources(self, U, dt, diag, rest, used=None):
        g = self.g
        g.fill(U, rest)
        memo = None                                  # no redo possible: no record
        if self.flagged:
            mode = 1 if self.box == self.whole else 2   # 2: a redo (transport): replay
            memo = (*self.memo, mode, self.changed)
        source_step2d(U, g.b, g.dx, g.dy, dt, NG, self.P, diag, rest, self.Q, self.ls,
                      self.full_diag, used, memo)

    def _split(self, U, dt, diag, rest, tol, last=True):
        """Transport then sources; False if positivity was lost. Unless last (the attempt
        is kept whatever it releases), an attempt that releases a flagged cell writes no
        diag (source_step2d): step_with_release redoes it."""
        h_dry, slave = self.P.h_dry, self.P.rho_f <= 0.0
        self.transport(U, dt, rest)
        cbox = self.interior(self.wbox) if self.box == self.whole else self.box
        if dg.clean_up2d(U, h_dry, tol, slave, cbox) < 0.0:   # elsewhere: the cleaned
            return False                                  # cells of a step or an attempt
        self.keep_transport(U, dt, rest)
        self.sources(U, dt, diag, rest, None if last else self.used)
        return dg.clean_up2d(U, h_dry, tol, slave, self.interior(self.ls.done)) >= 0.0

    def step(self, U, dt, diag, rest, tol):
        """One Lie step (solver1d.step_with_release): a cell flagged at rest that the source
        step releases is unflagged and the step redone from the same state; dt halved
        (from the same state) if positivity was lost. Returns the dt used."""
        self.saved = None                       # a new start state: redo_box
        return step_with_release(self, U, dt, diag, rest, tol, dg.release2d)

    def next_dt(self, U, cfl):
        """cfl min(dx/s_x, dy/s_y) (inf where a direction has no speed). The speeds are
        taken on the box of the last source step (the whole array before the first): after
        a step, every cell outside it is empty (that box holds the occupied cells after
        the step's transport, and the source step changes no cell outside it)."""
        sx, sy = wave_speeds(U, NG, self.P, self.ls.done)
        cx = cfl * self.g.dx / sx if sx > 0.0 else math.inf
        cy = cfl * self.g.dy / sy if sy > 0.0 else math.inf
        return min(cx, cy)


class _Run:
    """The time loop (solver1d._Run); ckpt = (path, interval, fingerprint) or None."""

    def __init__(self, P, grid, st, rec, times, t_end, cfl, progress, ckpt=None):
        self.P, self.g, self.st, self.rec = P, grid, st, rec
        self.times, self.t_end, self.cfl, self.progress = times, float(t_end), cfl, progress
        self.ckpt = ckpt
        self.dt_min = float(rec["dt_min"]) if "dt_min" in rec else 0.0
        self.prim = np.zeros((9, grid.ny, grid.nx))

    def advance(self, target):
        rec = self.rec
        while rec["t"] < target:
            t = rec["t"]
            cfl_dt = self.st.next_dt(rec["U"], self.cfl)
            if cfl_dt < self.dt_min:
                self.collapsed(cfl_dt)
            dt = min(target - t, cfl_dt)
            self.st.full_diag = dt == target - t     # a step that lands on an output time
            used = self.st.step(rec["U"], dt, rec["diag"], rec["rest"], rec["tol"])
            rec["t"] = target if used == target - t else t + used
            rec["nstep"] += 1
            bad = dg.is_finite2d(rec["U"], NG)
            if bad[0] >= 0:
                raise FloatingPointError(f"non-finite state at t = {rec['t']:.6g} s, (x, y) = "
                                         f"({self.g.xg[bad[1]]:.6g}, "
                                         f"{self.g.gy.xg[bad[0]]:.6g}) m")
            dg.update_maxima2d(rec["U"], rec["diag"], rec["t"], NG, rec["h_thr"], self.P,
                               rec["maxima"], self.st.ls.done)
            self.check_hyperbolicity()
            checkpoint_if_due(self.ckpt, rec)
            if self.progress is not None and rec["nstep"] % 50 == 0:
                self.progress(rec["t"])

    def collapsed(self, dt):
        """Raise record1d.collapsed_error at the fastest cell."""
        dg.primitive_fields(self.rec["U"], NG, self.P.h_dry, self.prim)
        p = self.prim
        speed = np.maximum(np.maximum(np.hypot(p[3], p[4]), np.hypot(p[5], p[6])),
                           np.hypot(p[7], p[8]))
        j, i = np.unravel_index(int(np.argmax(speed)), speed.shape)
        raise collapsed_error(dt, float(self.rec["t"]), f", (x, y) = ({self.g.x[i]:.6g}, "
                              f"{self.g.gy.x[j]:.6g}) m")

    def check_hyperbolicity(self):
        count, j, i, val = dg.hyperbolicity_check2d(self.rec["U"], NG, self.P)
        if count == 0:
            return
        hyp, t = self.rec["hyp"], self.rec["t"]
        if hyp[0] == 0:
            hyp[1:3] = t, self.g.xg[i]
            warnings.warn(f"two-layer hyperbolicity lost at t = {t:.6g} s, (x, y) = "
                          f"({self.g.xg[i]:.6g}, {self.g.gy.xg[j]:.6g}) m ({count} cells; "
                          f"|u_f - v|/sqrt(g' (h_m + h_f)) = {val:.3g}); no damping is added",
                          HyperbolicityWarning, stacklevel=4)
        hyp[0] += 1
        hyp[3] = max(hyp[3], val)

    def run(self):
        rec = self.rec
        while rec["out_idx"] < self.times.size:
            self.advance(self.times[rec["out_idx"]])
            record_output(rec, self.g, self.P, self.prim)
        self.advance(self.t_end)
        if self.progress is not None:
            self.progress(rec["t"])


def _setup(P, x, y, b, fields, bc, order, cfl, limiter, shear_passes=1):
    if order not in (1, 2) or not 0.0 < cfl < 1.0:
        raise ValueError(f"order={order!r} (1|2), cfl={cfl!r} (0, 1)")
    check_passes(shear_passes)
    grid = Grid2D(P, x, y, b, bc)
    st = Stepper2D(P, grid, order, limiter, shear_passes)
    U = initial_state(grid, fields)
    grid.fill(U)
    h = U[0] + U[1]
    rest = ((U[3] == 0.0) & (U[6] == 0.0) & (h > P.h_dry)
            & (U[0] > EPS_PHASE * h)).astype(np.int8)
    diag = np.zeros((NDIAG, grid.NY, grid.NX))
    st.sources(U.copy(), 0.0, diag, rest.copy())     # diag of the initial state (as 1D)
    return grid, st, U, rest, diag


def solve(P, x, y, b, fields, *, bc, t_end, times, cfl=0.25, order=2, progress=None,
          limiter="minmod", checkpoint=None, restart=None, shear_passes=1):
    """Run the 2D model (module doc, docs/numerics2d.md); shear_passes: as solver1d."""
    grid, st, U, rest, diag = _setup(P, x, y, b, fields, bc, order, cfl, limiter,
                                     shear_passes)
    times = np.asarray(times, float)
    fp = fingerprint(P, grid, t_end, times, cfl, order, limiter, shear_passes)
    ck = None
    if checkpoint is not None and float(checkpoint[1]) > 0.0:
        ck = (checkpoint[0], float(checkpoint[1]), fp)
    if restart is not None:
        rec = load_checkpoint(restart, fp)
    else:
        rec = new_record(U, rest, diag, times.size, grid, P, ck[1] if ck else np.inf)
        dg.update_maxima2d(U, diag, 0.0, NG, rec["h_thr"], P, rec["maxima"],
                           (0, grid.NY, 0, grid.NX))
    _Run(P, grid, st, rec, times, t_end, cfl, progress, ck).run()
    hyp = rec["hyp"]
    attrs = {"solver": "dilaflow.solvers.solver2d", "order": int(order), "cfl": float(cfl),
             "limiter": limiter, "splitting": "lie", "source_passes": int(shear_passes),
             "n_steps": int(rec["nstep"]),
             "arrival_threshold": float(rec["h_thr"]),
             "hyperbolicity_lost_steps": int(hyp[0]),
             "hyperbolicity_first_time": float(hyp[1]),
             "hyperbolicity_first_x": float(hyp[2]),
             "hyperbolicity_worst_ratio": float(hyp[3])}
    return build_dataset(rec, grid, times, attrs)


def run_steps(P, x, y, b, fields, *, bc, nsteps, cfl=0.25, order=2, limiter="minmod",
              shear_passes=1):
    """Advance ``nsteps`` CFL steps (no outputs); returns (U interior (9, ny, nx), t).
    For tests and benchmarks."""
    grid, st, U, rest, diag = _setup(P, x, y, b, fields, bc, order, cfl, limiter,
                                     shear_passes)
    tol = 1e-12 * max(float(np.max(U[:3].sum(axis=0))), P.h_dry)
    t = 0.0
    for _ in range(nsteps):
        dt = st.next_dt(U, cfl)
        t += st.step(U, dt if math.isfinite(dt) else 1e-3, diag, rest, tol)
        if dg.is_finite2d(U, NG)[0] >= 0:
            raise FloatingPointError(f"non-finite state at t = {t:.6g} s")
    return U[:, NG:-NG, NG:-NG].copy(), t
