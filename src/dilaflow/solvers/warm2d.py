"""The second compiling process of a first 2D run (docs/performance.md, "First run").

A 2D run compiles its kernels in the order it first calls them: the diagnostics of the
initial state, the CFL speeds and the transport of the first step, then the passes of its
first source step (about half of the compile), then the kernels of the release redo and
the checks after a step. On the first run of a machine (no kernels in numba's cache for
these sources; two cores or more; DILAFLOW_COMPILE_HELPER not "0") api.run starts this
module in a second process, which runs one source step on the run's initial state and
then compiles the kernels the run reaches after it (step_tail, the last first), and
stops. Both processes compile under the kernels' file locks
(dilaflow.jit.compile_locks): a kernel either of them reaches first is compiled once, and
the other waits for it and loads it from the cache. So that the two do not reach the
same kernels one after the other (the second waiting on each), the run first compiles
the passes its source step runs last (source_tail, the last first: jit.compile_for), and
the helper the kernels after the source step from the other end. The helper's results
are thrown away; whatever it does not reach, or an error in it, leaves the run as it is.

    python -m dilaflow.solvers.warm2d ARGS.pkl     (ARGS.pkl: pickle of start's arguments)
"""
from __future__ import annotations

import os
import pickle
import subprocess
import sys
import tempfile

import numpy as np

from dilaflow import jit


DT = 1e-4       # the helper's source step: any dt > 0 reaches the same kernels
N = 6           # cells of the small arrays of compile_for (the types are the run's)


def source_tail(P):
    """(kernel, arguments) of the passes the first source step of a 2D run reaches last
    (step.source_step_core: the pore flux and write-back, and from the coupled passes
    stage B and the dilatancy stage), the last first, with arguments of the types the
    source step gives them."""
    from dilaflow.numerics.sources import pore_flux as pf
    from dilaflow.numerics.sources import stages as sg
    from dilaflow.numerics.sources.cells import OFF, new_scratch
    from dilaflow.numerics.sources.lines import LineScratch
    from dilaflow.numerics.sources.step import new_memo
    from dilaflow.solvers.record2d import NG

    U, Q, GM = np.zeros((9, N, N)), new_scratch(N, N), LineScratch(N, N).tuple[4]
    rest, box, d = np.zeros((N, N), dtype=np.int8), (0, N, 0, N), 1.0
    memo, stk = new_memo(N, N)
    return ((pf.write_back, (U, Q, d, d, d, NG, P, box)),
            (pf.limit_faces, (U, Q, d, d, d, NG, GM, box)),
            (pf.face_fluxes, (U, Q, NG, GM, box, d, d, d)),
            (pf.map_ghosts, (Q, NG, GM)),
            (sg.coulomb, (U, Q, d, NG, P, rest, box, OFF)),
            (sg.dilatancy_stage, (U, Q, d, NG, P, box, memo, stk, 1, rest, False)))


def step_tail(P):
    """(kernel, arguments) of the kernels a 2D run reaches after its first source step
    (the release redo: reductions.release_all, the transport's boxes; the checks of a
    step), the last first, then two that the run reaches in its first step and the
    helper's source step does not (the clean-up after the transport, the impulse input
    of the fixed point of stages A and B), with arguments of the types the run gives
    them."""
    from dilaflow.numerics import reductions as dg
    from dilaflow.numerics.sources import stages as sg
    from dilaflow.numerics.sources.cells import new_scratch
    from dilaflow.numerics.transport import boxes as bx
    from dilaflow.solvers.record2d import NG
    from dilaflow.solvers.stepper2d import Stepper2D

    U, flags = np.zeros((9, N, N)), np.zeros((N, N), dtype=np.int8)
    box = (0, N, 0, N)
    return ((dg.hyperbolicity_cells, (U, NG, P)),
            (dg.nonfinite_cell, (U, NG)),
            (bx.keep_changed, (U, U, box, box, flags)),
            (bx.copy_outside, (U, U, box, box)),
            (bx.changed_box, (flags, flags, NG, Stepper2D.REDO_MARGIN)),
            (dg.release_all, (flags, flags, NG)),
            (sg.impulse_input, (U, new_scratch(N, N), NG, P, box)),
            (dg.clean_up_box, (U, P.h_dry, 1e-12, P.rho_f <= 0.0, box)))


def compile_all(pairs):
    """jit.compile_for of each (kernel, arguments)."""
    for k, args in pairs:
        jit.compile_for(k, *args)


def compile_source_step(P, x, y, b, fields, bc, order, limiter, cfl, shear_passes):
    """Run one source step of dt = DT on the initial state, as the run's first step runs
    it after its transport (the cells flagged at rest, the transport's output kept for a
    redo: Stepper2D.keep_transport; the rest flags of the transport passed, as in an
    attempt that may be redone), so that it reaches the kernels and signatures the run
    will, then compile step_tail; the results are not used."""
    from dilaflow.solvers.grid2d import Grid2D
    from dilaflow.solvers.record2d import initial_state
    from dilaflow.solvers.solver1d import NDIAG, initial_rest
    from dilaflow.solvers.stepper2d import Stepper2D

    grid = Grid2D(P, x, y, b, bc)
    st = Stepper2D(P, grid, order, limiter, shear_passes)
    U = initial_state(grid, fields)
    rest = initial_rest(U, P.h_dry)
    diag = np.zeros((NDIAG, grid.NY, grid.NX))
    grid.fill(U, rest)
    st.flagged = bool(rest.any())
    st.keep_transport(U, DT, rest)
    st.sources(U, DT, diag, rest, st.used)
    compile_all(step_tail(P))


class Helper:
    """Context manager: start the helper process (start's arguments), and at exit end it
    if it still runs and remove its argument file. Inert where ``needed`` is False."""

    def __init__(self, needed, P, x, y, b, fields, bc, order, limiter, cfl, shear_passes):
        self.needed = needed
        self.args = (P, x, y, b, fields and dict(fields), bc, order, limiter, cfl,
                     shear_passes)
        self.proc, self.path, self.locks = None, None, None

    @staticmethod
    def useful():
        """Two cores or more, and DILAFLOW_COMPILE_HELPER is not "0"."""
        try:
            cores = len(os.sched_getaffinity(0))
        except AttributeError:
            cores = os.cpu_count() or 1
        return cores >= 2 and os.environ.get("DILAFLOW_COMPILE_HELPER") != "0"

    def __enter__(self):
        if not self.needed:
            return self
        self.locks = jit.compile_locks()
        self.locks.__enter__()
        fd, self.path = tempfile.mkstemp(prefix="dilaflow-warm2d-", suffix=".pkl")
        with os.fdopen(fd, "wb") as f:
            pickle.dump(self.args, f)
        env = dict(os.environ, NUMBA_NUM_THREADS="1")
        self.proc = subprocess.Popen([sys.executable, "-m", "dilaflow.solvers.warm2d",
                                      self.path], env=env, stdin=subprocess.DEVNULL,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            compile_all(source_tail(self.args[0]))  # in the run, while the helper starts
        except BaseException:
            self.__exit__()
            raise
        return self

    def __exit__(self, *exc):
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.terminate()    # numba writes each cache file whole (os.replace)
            self.proc.wait()
        if self.path is not None:
            try:
                os.remove(self.path)
            except OSError:
                pass
        if self.locks is not None:
            self.locks.__exit__(None, None, None)
        return False


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    with open(argv[0], "rb") as f:
        args = pickle.load(f)
    compile_source_step(*args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
