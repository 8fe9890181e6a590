"""One 1D step of bench/bench1d.py's dam break (Model II, closure C, walls) at its step K,
part by part, in whatever tree PYTHONPATH points at (this one, or a checkout of the
separate 1D code, git history, commit b343968): CPU time (time.process_time) per call of
the transport (timeloop1d.transport: ghosts, two SSP-RK2 stages), the source step
(timeloop1d.sources), the whole split step (timeloop1d.step: with both clean-ups and the
release check), two clean-ups and a release check, and the reductions of a step
(wave_speed_bound, total_dissipation, is_finite, hyperbolicity_check, clean_up), each in a
compiled loop from the same state (the copy of the state subtracted), fastest and median
of REPS x 400 calls (x 20 at nx > 400; the loops compile at each run, some minutes, as
they hold the orchestration of the tree's step). --old-passes: each pass of the separate 1D code's
source step timed alone (bench/source_step1d.py does that for this tree). Docs:
docs/performance.md, "The shared source step".

    PYTHONPATH=TREE/src .venv/bin/python bench/step_parts1d.py [nx] [K] [REPS] [--old-passes]"""
import sys, time
from pathlib import Path
import numpy as np
from numba import njit
from dilaflow.solvers import solver1d
sys.path.insert(0, str(Path(__file__).parent))
from bench1d import dam_break  # noqa: E402
import calltime  # noqa: E402
from dilaflow.numerics import timeloop1d as tl
OLD_PASSES = "--old-passes" in sys.argv
if OLD_PASSES:
    sys.argv.remove("--old-passes")
nx = int(sys.argv[1]) if len(sys.argv) > 1 else 400
K = int(sys.argv[2]) if len(sys.argv) > 2 else 150
REPS = int(sys.argv[3]) if len(sys.argv) > 3 else 7
P, x, z, f = dam_break(nx)
grid = solver1d.Grid(P, x, z, ("wall", "wall"))
st = solver1d._Stepper(P, grid, 2, "minmod", "lie")
U = solver1d.initial_state(grid, f); grid.fill(U)
NG = tl.NG
rest = solver1d._initial_rest(U, P.h_dry) if hasattr(solver1d, "_initial_rest") else solver1d.initial_rest(U, P.h_dry)
diag = np.zeros((6, grid.N))
tol = 1e-12 * max(float(np.max(U[:3].sum(axis=0))), P.h_dry)
wsb = tl.wave_speed_bound


def old_passes():
    """Each pass of the separate 1D code's source step (its module
    sources/source_step1d.py) timed alone at step 150 (fastest of REPS x 50 calls)."""
    from dilaflow.numerics.sources import source_step1d as ss
    U = solver1d.initial_state(grid, f); grid.fill(U)
    rest = solver1d._initial_rest(U, P.h_dry); diag = np.zeros((6, grid.N))
    snap = {}
    orig = st.source; calls = [0]
    def spy(U_, b_, dx, dt, ng, P_, diag_, rest_, *a):
        calls[0] += 1
        if calls[0] == 150:
            snap.update(U=U_.copy(), dt=dt, rest=rest_.copy())
        return orig(U_, b_, dx, dt, ng, P_, diag_, rest_, *a)
    st.source = spy
    for _ in range(160):
        s = tl.wave_speed_bound(U, tl.NG, P)
        st.step(U, 0.45 * grid.dx / s, diag, rest, tol)
    U0, dt = snap["U"], snap["dt"]
    times = {}
    py = calltime.instrumented(ss.source_step, times, REPS)
    Uw = U0.copy(); rw = snap["rest"].copy()
    py(Uw, grid.b, grid.dx, dt, tl.NG, P, diag, rw)
    tot = 0
    for k, v in sorted(times.items(), key=lambda kv: -sum(kv[1])):
        print(f"  {k:20s} {sum(v):7.2f} us"); tot += sum(v)
    print(f"  sum {tot:.1f} us")


if OLD_PASSES:
    old_passes()
    raise SystemExit
for _ in range(K):
    s = wsb(U, NG, P)
    st.step(U, 0.45 * grid.dx / s, diag, rest, tol)
s = wsb(U, NG, P)
dt = 0.45 * grid.dx / s
U0, r0, d0 = U.copy(), rest.copy(), diag.copy()
new = hasattr(tl, "STRANG")
strang = 0 if new else False
b = grid.b; wk, sc = st.wk, st.sc
transport, sources, step, clean_up = tl.transport, tl.sources, tl.step, tl.clean_up
hyp, is_finite, tdiss, release = tl.hyperbolicity_check, tl.is_finite, tl.total_dissipation, tl.release

@njit
def l_copy(n, U, U0, rest, r0):
    for _ in range(n):
        U[:, :] = U0; rest[:] = r0
@njit
def l_transport(n, U, U0, rest, r0, dt, wk, P):
    for _ in range(n):
        U[:, :] = U0; rest[:] = r0
        transport(U, dt, rest, wk, 2, 0, P)
@njit
def l_sources(n, U, U0, rest, r0, dt, diag, b, wk, P):
    for _ in range(n):
        U[:, :] = U0; rest[:] = r0
        sources(U, dt, diag, rest, (b, wk, P))
@njit
def l_step(n, U, U0, rest, r0, dt, diag, b, wk, sc, tol, strang, P):
    r = 0.0
    for _ in range(n):
        U[:, :] = U0; rest[:] = r0
        r += step(U, dt, diag, rest, b, wk, sc, tol, 2, 0, strang, P)
    return r
@njit
def l_red(n, U, U0, rest, r0, diag, dx, P):
    r = 0.0
    for _ in range(n):
        U[:, :] = U0; rest[:] = r0
        r += wave_speed_bound(U, 2, P)
        r += tdiss(diag, 2, dx)
        r += is_finite(U, 2)
        c, w, v = hyp(U, 2, P)
        r += c
        r += clean_up(U, 2, P.h_dry, 1e-14, False)
    return r
wave_speed_bound = wsb
@njit
def l_clean(n, U, U0, rest, r0, P):
    r = 0.0
    for _ in range(n):
        U[:, :] = U0; rest[:] = r0
        r += clean_up(U, 2, P.h_dry, 1e-14, False)
        r += clean_up(U, 2, P.h_dry, 1e-14, False)
        r += release(rest, r0, 2)
    return r
def best(fn, *a, n=None):
    n = n or (400 if nx <= 400 else 20)
    fn(1, *a)
    ts = []
    for _ in range(REPS):
        t0 = time.process_time(); fn(n, *a); ts.append((time.process_time() - t0) / n * 1e6)
    return min(ts), float(np.median(ts))
Uw, rw = U0.copy(), r0.copy()
res = {}
res["copy"] = best(l_copy, Uw, U0, rw, r0)
res["transport"] = best(l_transport, Uw, U0, rw, r0, dt, wk, P)
res["sources"] = best(l_sources, Uw, U0, rw, r0, dt, diag, b, wk, P)
res["step"] = best(l_step, Uw, U0, rw, r0, dt, diag, b, wk, sc, tol, strang, P)
res["2 clean_up + release"] = best(l_clean, Uw, U0, rw, r0, P)
res["reductions(ws,tdiss,fin,hyp,clean)"] = best(l_red, Uw, U0, rw, r0, diag, grid.dx, P)
c = res["copy"][0]
print(f"nx={nx} step {K}: occupied {int((U0[0]>0).sum())} grain cells; dt={dt:.3e}")
for k, (a, m) in res.items():
    print(f"  {k:38s} fastest {a - (0 if k=='copy' else c):8.1f} us  median {m - (0 if k=='copy' else c):8.1f} us")
