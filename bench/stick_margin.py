"""The stick/slip margin of the dense Rondon collapse (1D) step by step (docs/convergence.md,
"What moves the early fronts"). Not a test: it prints, over each interval between the
report times, the fraction of the time steps in which each cell's grains move (v != 0
after the step), the changes of its rest flag per step, the source steps per time step
(the release redos counted) and the front (m above L0, cm) where h_m crosses 1, 2, 5
and 10 mm; cells with h_m > 1 mm, counted from the back wall (0 = the first cell).

    PYTHONPATH=src .venv/bin/python bench/stick_margin.py NX T_END CFL PASSES [OPTION ...]
    e.g. bench/stick_margin.py 100 2 0.45 12

splitting=lie|lagged (default lie) picks the splitting (numerics/splitting.py). Options,
each a diagnosis, not the scheme: unblocked: the transport is given no rest flags (every
face carries its mass flux, the faces between resting cells too: docs/numerics.md §5
blocks those); sources=K: each step's source step is K source steps
of dt/K; transport=K: each step's transport is K transports of dt/K.

It steps in Python (solver1d._Stepper: the compiled time loop's transport, source step and
release redo, called one step at a time), so the rest flags of every step can be read."""
import sys
import warnings

import numpy as np

from dilaflow.numerics import reductions as dg
from dilaflow.numerics.state import ROW_M, ROW_MV, ROW_N
from dilaflow.solvers import solver1d as S
from dilaflow.validation import constants, metrics, rondon

warnings.simplefilter("ignore")

REPORT_T = (0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
FRONTS_H = (1e-3, 2e-3, 5e-3, 1e-2)


def main(nx, t_end, cfl, passes, unblocked=False, ksrc=1, ktr=1, splitting="lie"):
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", nx)
    grid = S.Grid(P, x, b, ("wall", "wall"))
    st = S._Stepper(P, grid, 2, "minmod", splitting, passes)
    if unblocked:
        free, transport = np.zeros(grid.N, dtype=np.int8), S.timeloop1d.transport
        S.timeloop1d.transport = lambda U, dt, rest, *a: transport(U, dt, free, *a)
    if ksrc > 1:
        sources = st.sources
        st.sources = lambda U, dt, diag, rest: [sources(U, dt / ksrc, diag, rest)
                                                for _ in range(ksrc)]
    if ktr > 1:
        transport1 = S.timeloop1d.transport
        S.timeloop1d.transport = lambda U, dt, rest, *a: [transport1(U, dt / ktr, rest, *a)
                                                          for _ in range(ktr)]
    U = S.initial_state(grid, f)
    grid.fill(U)
    rest, diag = S.initial_rest(U, P.h_dry), np.zeros((S.NDIAG, grid.N))
    tol = 1e-12 * max(float(np.max(U[:3].sum(axis=0))), P.h_dry)
    ng, L0 = S.NG, rondon.D.RONDON_SETUP["L0"]
    counts = st.wk[S.timeloop1d.WK_ROWS][1][7]          # LineScratch.st: [0] source steps
    moving, flips, prev = np.zeros(grid.N), np.zeros(grid.N), rest.copy()
    t, n, n0, s0 = 0.0, 0, 0, int(counts[0])
    report = [r for r in REPORT_T if r <= t_end]
    print(f"dense, nx = {nx}, cfl {cfl}, passes <= {passes}, {splitting}"
          + (", transport without rest flags" if unblocked else "")
          + (f", {ksrc} source steps of dt/{ksrc}" if ksrc > 1 else "")
          + (f", {ktr} transports of dt/{ktr}" if ktr > 1 else ""))
    while report:
        s = dg.wave_speed_bound(U, ng, P)
        t += st.step(U, cfl * grid.dx / s, diag, rest, tol)
        n += 1
        moving += U[ROW_MV] != 0.0
        flips += rest != prev
        prev[:] = rest
        if t < report[0]:
            continue
        h = (U[ROW_M] + U[ROW_N])[ng:-ng]
        occ = h > 1e-3
        k = n - n0
        fr = [100.0 * (metrics.front_position(x, h, th) - L0) for th in FRONTS_H]
        print(f"t {t:.2f} s: {(counts[0] - s0) / k:.2f} source steps/step, fronts "
              + " ".join(f"{v:.2f}" for v in fr) + " cm")
        print("  moving:  " + " ".join(f"{v:.2f}" for v in moving[ng:-ng][occ] / k))
        print("  flips:   " + " ".join(f"{v:.2f}" for v in flips[ng:-ng][occ] / k), flush=True)
        moving[:], flips[:], n0, s0 = 0.0, 0.0, n, int(counts[0])
        report.pop(0)


if __name__ == "__main__":
    a = sys.argv[1:]
    kw = dict(o.split("=") for o in a[4:] if "=" in o)
    main(int(a[0]), float(a[1]), float(a[2]), int(a[3]), "unblocked" in a[4:],
         int(kw.get("sources", 1)), int(kw.get("transport", 1)), kw.get("splitting", "lie"))
