"""One split time step of the 2D solver on work arrays allocated once (solver1d._Stepper in
2D): the transport (numerics/transport/stage) on the occupied box or the whole interior,
the source step (numerics/sources/step), the clean-ups, and the release redo that reruns
only what a released cell can change (docs/numerics2d.md §5)."""
from __future__ import annotations

import numba
import numpy as np

from dilaflow.numerics import reductions as dg
from dilaflow.numerics import splitting as sp
from dilaflow.numerics.ghosts import side_speeds2d
from dilaflow.numerics.sources.cells import BOX_MARGIN, new_scratch, occupied_box, within
from dilaflow.numerics.sources.lines import ST_SHEAR_PASSES, ST_SWITCHES, \
    WHOLE_SOURCE_BOX, LineScratch
from dilaflow.numerics.sources.step import join_boxes, new_memo, source_step2d
from dilaflow.numerics.state import NV_2D
from dilaflow.numerics.transport.muscl import limiter_code
from dilaflow.numerics.transport.boxes import changed_box, copy_box, copy_outside, keep_changed
from dilaflow.numerics.transport.stage import STENCIL, StageWork, primitives, stage, \
    stage_region
from dilaflow.solvers.defaults import DEFAULT_RECONSTRUCTION, DEFAULT_SHEAR_PASSES, \
    DEFAULT_SPLITTING
from dilaflow.solvers.record2d import NG
from dilaflow.solvers.timeloop import cfl_step, step_with_release


def n_blocks(ny):
    """Row blocks of the transport stage: 4 per thread (load balance), >= 4 rows each."""
    return max(1, min(4 * numba.get_num_threads(), ny // 4))


def _contains(outer, box):
    """box lies within outer."""
    return (outer[0] <= box[0] and box[1] <= outer[1] and outer[2] <= box[2]
            and box[3] <= outer[3])


def _widen(box, w):
    """box widened by w cells on every side (not clipped)."""
    return box[0] - w, box[1] + w, box[2] - w, box[3] + w


class Stepper2D:
    """Work arrays (allocated once) and one split time step (solver1d._Stepper in 2D)."""

    def __init__(self, P, grid, order, limiter, shear_passes=DEFAULT_SHEAR_PASSES,
                 splitting=DEFAULT_SPLITTING, reconstruction=DEFAULT_RECONSTRUCTION):
        self.P, self.g, self.order = P, grid, order
        self.lim = limiter_code(limiter, reconstruction)
        shape = (NV_2D, grid.NY, grid.NX)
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
        self.sv, self.lag = None, None
        inner = np.zeros((grid.NY, grid.NX), dtype=np.int8)
        inner[NG:-NG, NG:-NG] = 1
        if splitting == sp.SPLITTINGS[sp.LAGGED]:    # the last source step's impulse: _split
            self.lag = sp.new_lag(self.U1) + (inner,)
        if splitting == sp.SPLITTINGS[sp.STRANG2]:   # T(dt/2) S2(dt) T(dt/2): _strang2
            self.sv = sp.new_scratch(self.U1, inner, self.ls.st)
            self.ls.st[ST_SWITCHES] |= WHOLE_SOURCE_BOX   # ls.done: the whole array

    def _stage(self, U, U0, Uout, c0, c1, dt, rest, box, region):
        """One stage on box, the primitives of U computed on region (stage_region of box,
        or of wbox for the whole interior)."""
        g, P, w = self.g, self.P, self.work
        g.fill(U)
        primitives(U, w.W, P.h_dry, w.EXT, region)
        stage(U, U0, Uout, w.W, g.btx, g.bty, rest, *w.args(), c0, c1, dt / g.dx, dt / g.dy,
              NG, self.order, self.lim, P, box)

    def transport(self, U, dt, rest):
        """SSP-RK2 (order 2) or forward Euler, in place (stage outputs: U1, then U), on the
        occupied box (stage_boxes), the whole interior, or in a redo near the released
        cells (redo_box); "lagged": on the state with half the last source step's impulse
        added (numerics/splitting.py), taken off again before the kept attempt's output
        fills the cells outside a redo's box."""
        g = self.g
        if self.lag is not None:
            J, _, app, _, inner = self.lag
            sp.lag_in(U, J, app, inner, 0.5 * dt)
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
        if self.lag is not None:
            sp.lag_out(U, self.lag[2])
        if box != self.whole:
            copy_outside(U, self.Ut, self.sbox, box)
        self.box = box

    def stage_boxes(self, sbox):
        """((box, region) of stage 1 (None at order 1), (box, region) of the last stage)
        of a transport on the occupied box sbox (the last stage on sbox, stage 1 on sbox
        widened by STENCIL), or None (the whole interior) where a stage would read a
        ghost cell (docs/numerics2d.md §5, "The transport of the whole grid on the
        occupied box")."""
        stages = (sbox,) if self.order == 1 else (_widen(sbox, STENCIL), sbox)
        boxes = self._regions(*stages)
        if boxes[0][1] != self.interior(boxes[0][1]):   # the widest region reads a ghost
            return None
        return boxes if self.order == 2 else (None, boxes[0])

    def _regions(self, *boxes):
        """(box, stage_region(box)) of each box: a stage's box, its primitives' region."""
        return tuple((b, stage_region(b, self.g.NY, self.g.NX)) for b in boxes)

    REDO_MARGIN = 4   # a flag's reach through both stages (3 cells), + 1

    def interior(self, box):
        """The interior cells of box."""
        return within(box, NG, NG, self.g.NY, self.g.NX)

    def redo_box(self, dt, rest):
        """Interior box the transport runs on: in a redo (same start state and dt as the
        attempt kept by keep_transport), the released cells' box widened by REDO_MARGIN,
        every other cell taking the kept attempt's output; else, or where that box would
        reach a ghost or read U1 where the kept stage 1 did not write it, the whole
        interior (docs/numerics2d.md §5, "A release redo recomputes what it changes")."""
        if self.saved != dt:
            return self.whole
        box = changed_box(self.flags, rest, NG, self.REDO_MARGIN)
        if self.order == 2 and not _contains(self.u1box, _widen(box, STENCIL)):
            return self.whole
        return box

    def keep_transport(self, U, dt, rest):
        """Keep the transport's output (after the clean-up) and its flags for redo_box;
        after a redo's transport, flag the cells where it differs from the kept one
        (self.changed, for the source step's replay: stages.dilatancy_stage). Nothing
        where no cell is flagged at rest (no release, no redo: the phi = 0 limit)."""
        if not self.flagged:
            return
        if self.Ut is None:
            NY, NX = self.g.NY, self.g.NX
            self.Ut, self.flags = np.zeros((NV_2D, NY, NX)), np.zeros((NY, NX), dtype=np.int8)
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
        cells an attempt of the step can change: the occupied cells widened by
        SAVE_MARGIN joined with ls.box (docs/numerics2d.md §5, "Saved state"); the ghosts
        are not saved (each transport refills them)."""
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

    def _clean(self, U, tol, after_sources):
        """dg.clean_up_box after the transport (on the cells it changed; elsewhere: the
        cleaned cells of a step or an attempt) or after the source step (on ls.done);
        False if positivity was lost."""
        if after_sources:
            box = self.interior(self.ls.done)
        else:
            box = self.interior(self.wbox) if self.box == self.whole else self.box
        return dg.clean_up_box(U, self.P.h_dry, tol, self.P.rho_f <= 0.0, box) >= 0.0

    def _split(self, U, dt, diag, rest, tol, last=True):
        """Transport then sources; False if positivity was lost. Unless last (the attempt
        is kept whatever it releases), an attempt that releases a flagged cell writes no
        diag (source_step2d): step_with_release redoes it."""
        if self.sv is not None:
            return self._strang2(U, dt, diag, rest, tol)
        self.transport(U, dt, rest)
        if not self._clean(U, tol, False):
            return False
        self.keep_transport(U, dt, rest)
        if self.lag is not None:
            sp.copy_rows(self.lag[3], U)
        self.sources(U, dt, diag, rest, None if last else self.used)
        if self.lag is not None:
            sp.lag_keep(self.lag[1], U, self.lag[3], self.lag[4], dt, self.P.h_dry)
        return self._clean(U, tol, True)

    def _strang2(self, U, dt, diag, rest, tol):
        """T(dt/2) S2(dt) T(dt/2) (numerics/splitting.py); False if positivity was lost.
        Every transport runs as a new one (saved = None) and every source step on the
        whole array (WHOLE_SOURCE_BOX), so that the boxes of save, redo_box and next_dt
        stay valid."""
        for k in range(2):
            self.saved = None
            self.transport(U, 0.5 * dt, rest)
            if not self._clean(U, tol, False):
                return False
            if k == 0:
                source_step2_2d(U, dt, diag, rest, self.sv, self)
                if not self._clean(U, tol, True):
                    return False
        return True

    def step(self, U, dt, diag, rest, tol):
        """One split step (timeloop.step_with_release); returns the dt used ("lagged": the
        impulse of the accepted attempt kept)."""
        self.saved = None                       # a new start state: redo_box
        used = step_with_release(self, U, dt, diag, rest, tol, dg.release_all)
        if self.lag is not None:
            sp.copy_rows(self.lag[0], self.lag[1])
        return used

    def next_dt(self, U, cfl):
        """cfl min(dx/s_x, dy/s_y) (inf where a direction has no speed), the speeds taken
        on the box of the last source step (every cell outside it is empty)."""
        sx, sy = dg.wave_speeds(U, NG, self.P, self.ls.done)
        gx, gy = side_speeds2d(U, NG, *self.g.codes, self.g.BV)      # inflow sides
        sx, sy = max(sx, gx), max(sy, gy)
        return min(cfl_step(sx, self.g.dx, cfl), cfl_step(sy, self.g.dy, cfl))


def _sources2d(U, dt, diag, rest, st):
    """The 2D source step of splitting.source_step2 (SOURCE): every diag row, no record."""
    st.g.fill(U, rest)
    source_step2d(U, st.g.b, st.g.dx, st.g.dy, dt, NG, st.P, diag, rest, st.Q, st.ls)


source_step2_2d = sp.bind(sp.source_step2, _sources2d, "2d")   # S2, run in Python
