"""The 1D (one-row) source step alone on bench/bench1d.py's dam break at its 150th step:
CPU time per call (the fastest of 7 x 2000 calls in a compiled loop, the copy of the state
subtracted), then each pass of the orchestration (source_step_core's callees, their one-row
twins) timed alone in a compiled loop (the fastest of REPS x 50 calls; the sum exceeds the
step by the calls' own overhead). Docs: docs/performance.md, "The shared source step".

    PYTHONPATH=src .venv/bin/python bench/source_step1d.py [nx] [REPS]"""
import sys, time
import numpy as np
from numba import njit
sys.path.insert(0, "bench")
from bench1d import dam_break
import calltime
from dilaflow.solvers import solver1d
from dilaflow.solvers.record1d import NG, Grid
from dilaflow.numerics import reductions as dg
from dilaflow.numerics.sources import step as sstep
from dilaflow.numerics.sources.lines import ST_SHEAR_PASSES
from dilaflow.jit import serial

nx = int(sys.argv[1]) if len(sys.argv) > 1 else 400
P, x, b, f = dam_break(nx)
grid = Grid(P, x, b, ("wall", "wall"))
st = solver1d._Stepper(P, grid, 2, "minmod", "lie", 1)
U = solver1d.initial_state(grid, f); grid.fill(U)
rest, diag = solver1d.initial_rest(U, P.h_dry), np.zeros((6, grid.N))
tol = 1e-12 * max(float(np.max(U[:3].sum(axis=0))), P.h_dry)
snap = {}
orig = st.source
calls = [0]
def spy(U_, b_, dx, dt, ng, P_, diag_, rest_, sc):
    calls[0] += 1
    if calls[0] == 150:
        snap.update(U=U_.copy(), dt=dt, rest=rest_.copy(), diag=diag_.copy())
    return orig(U_, b_, dx, dt, ng, P_, diag_, rest_, sc)
st.source = spy
for _ in range(160):
    s = dg.wave_speed_bound(U, NG, P)
    st.step(U, 0.45 * grid.dx / s, diag, rest, tol)
U0, dt = snap["U"], snap["dt"]

@njit
def loop_total(K, U, U0, b, dx, dt, ng, P, diag, rest, rest0, sc):
    r = 0
    for _ in range(K):
        U[:, :] = U0
        rest[:] = rest0
        r += sstep_source(U, b, dx, dt, ng, P, diag, rest, sc)
    return r
@njit
def loop_copy(K, U, U0, rest, rest0):
    for _ in range(K):
        U[:, :] = U0
        rest[:] = rest0
sstep_source = sstep.source_step1
g = loop_total.py_func.__globals__; g["sstep_source"] = sstep.source_step1
sc = sstep.new_row_scratch(grid.N); sc[1][7][ST_SHEAR_PASSES] = 1
Uw, rw = U0.copy(), snap["rest"].copy()
K = 2000
best = []
for rep in range(8):
    t0 = time.process_time(); loop_total(K, Uw, U0, grid.b, grid.dx, dt, NG, P, diag, rw, snap["rest"], sc); t1 = time.process_time()
    loop_copy(K, Uw, U0, rw, snap["rest"]); t2 = time.process_time()
    best.append(((t1 - t0) - (t2 - t1)) / K * 1e6)
best = best[1:]                                          # the first call compiles the loop
print(f"nx = {nx}: source step (one row) {min(best):.1f} us CPU (fastest), median {np.median(best):.1f} us")

# ---- per pass: the row twin's orchestration in Python, each direct callee timed in a compiled loop
times = {}
REPS = int(sys.argv[2]) if len(sys.argv) > 2 else 20
pycore = calltime.instrumented(sstep.source_step_core, times, REPS,
                               lambda c: serial(c, one_row=True), ONE_ROW=True)
N = grid.N
Q, lt, used, memo = sc
Uw[:, :] = U0; rw[:] = snap["rest"]
pycore(Uw.reshape((6, 1, N)), grid.b.reshape((1, N)), grid.dx, grid.dx, dt, NG, P, diag.reshape((6, 1, N)), rw.reshape((1, N)), Q, lt, 1, sstep.ON, used, False, memo)
tot = 0
for k, v in sorted(times.items(), key=lambda kv: -sum(kv[1])):
    print(f"  {k:20s} {sum(v):7.2f} us")
    tot += sum(v)
print(f"  sum {tot:.1f} us")

