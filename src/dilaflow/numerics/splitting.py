"""The splittings "strang2" and "lagged" of both time loops, one code for 1D and 2D.

"lagged": the Lie step with the transport on a state carrying half of the last source
step's impulse J (lag_in, lag_out, lag_keep; docs/convergence.md, "The lagged source
impulse"). "strang2": T(dt/2) S2(dt) T(dt/2),

    S2(dt) = 2 S(dt/2) S(dt/2) - S(dt)        Richardson extrapolation of the source step S

the volumes extrapolated for the whole step or not at all, the momenta per cell
(extrapolate; docs/convergence.md, "Second order in time"; docs/numerics.md §7).

The orchestration ``source_step2`` is written once and calls the source step of its
dimension through the global ``SOURCE(U, dt, diag, rest, ctx)``, bound by ``bind``: a
kernel (1D: numerics/timeloop1d.py, compiled into its time loop) or a Python function (2D:
solvers/stepper2d.py, whose source step runs its orchestration in Python). The state
kernels below read any array of cells flat (U (rows, N) or (rows, NY, NX), rest (N) or
(NY, NX), C-contiguous), the interior given by the mask ``inner``.
"""

import numpy as np
from numba.core.registry import CPUDispatcher

from dilaflow.jit import clone, kernel, python_callees
from dilaflow.numerics.sources.cells import EPS_PHASE
from dilaflow.numerics.state import COMP, ROW_HF, ROW_M, ROW_MV, ROW_N, ROW_NU, ROW_QF

SPLITTINGS = ("lie", "strang", "strang2", "lagged")  # solver1d; solver2d: all but strang
LIE, STRANG, STRANG2, LAGGED = range(4)                # their codes in the 1D time loop
# counters of the scratch (source_step2): source steps that took S2, those that kept
# S(dt/2)^2, and the cells whose momenta kept S(dt/2)^2 in the former (stick/slip changes)
N_EXTRAPOLATED, N_KEPT, N_CELLS_KEPT = 0, 1, 2


def new_lag(U):
    """Arrays of the "lagged" splitting for states shaped as U: (J, the impulse rate kept;
    J of the step's last attempt; the amounts lag_in added; the input of the source
    step), lag_keep's and lag_in's."""
    return tuple(np.zeros_like(U) for _ in range(4))


LAG_SHARE = 0.1   # "lagged" acts where w |J| on the grains is >= this share of |m v|


@kernel
def lag_in(U, J, app, inner, w):
    """app := w J on the momentum rows of the interior cells where the grains' part of it
    is at least LAG_SHARE of their momentum (|w J_mv| >= LAG_SHARE |m v|, the norms over
    the components; at rest: wherever J_mv != 0), 0 elsewhere; U += app ("lagged",
    docs/convergence.md)."""
    nr = U.shape[0]
    nc = U.size // nr
    A, L, D, m = U.reshape((nr, nc)), J.reshape((nr, nc)), app.reshape((nr, nc)), \
        inner.reshape(inner.size)
    for k in range(nc):
        on = False
        if m[k] != 0:
            sa, su = 0.0, 0.0
            for r in range(ROW_MV, nr, COMP):           # the grains' rows m v (per axis)
                a = w * L[r, k]
                sa += a * a
                su += A[r, k] * A[r, k]
            on = sa > 0.0 and sa >= LAG_SHARE * LAG_SHARE * su
        for r in range(ROW_MV, nr):
            a = w * L[r, k] if on else 0.0
            D[r, k] = a
            if a != 0.0:
                A[r, k] += a


@kernel
def lag_out(U, app):
    """U -= app on the momentum rows: takes off what lag_in added."""
    nr = U.shape[0]
    nc = U.size // nr
    A, D = U.reshape((nr, nc)), app.reshape((nr, nc))
    for k in range(nc):
        for r in range(ROW_MV, nr):
            if D[r, k] != 0.0:
                A[r, k] -= D[r, k]


@kernel
def copy_rows(dst, src):
    """dst := src (every cell, every row)."""
    a, b = dst.reshape(dst.size), src.reshape(src.size)
    for k in range(a.size):
        a[k] = b[k]


@kernel
def lag_keep(J, U, U0, inner, dt, h_dry):
    """J := (U - U0)/dt on the momentum rows of the interior cells (U: the output of a
    source step, U0 its input), 0 elsewhere, in a dry mixture (m + n <= h_dry; the
    clean-up empties it) and on the row h_f u_f of an upper layer 0 <= h_f <= h_dry
    (there h_f u_f is moved into the pore momentum): the added momentum of a thin phase
    would be a large velocity."""
    nr = U.shape[0]
    nc = U.size // nr
    A, B, L, m = U.reshape((nr, nc)), U0.reshape((nr, nc)), J.reshape((nr, nc)), \
        inner.reshape(inner.size)
    for k in range(nc):
        wet = m[k] != 0 and A[ROW_M, k] + A[ROW_N, k] > h_dry
        thin_f = 0.0 <= A[ROW_HF, k] <= h_dry
        for r in range(ROW_MV, nr):
            keep = wet and not (thin_f and (r - ROW_MV) % COMP == ROW_QF - ROW_MV)
            L[r, k] = (A[r, k] - B[r, k]) / dt if keep else 0.0


def new_scratch(U, inner, ST):
    """Scratch of source_step2 for states shaped as U: (U0, Uf, r0, rf, inner, boxes, ST,
    counts); inner: 1 on the interior cells (int8, shaped as the rest flags); ST: the line
    scratch's state row (lines.LineScratch.st), whose boxes a diagnostics-only call would
    reset (source_step2)."""
    return (np.zeros_like(U), np.zeros_like(U), np.zeros(inner.shape, dtype=np.int8),
            np.zeros(inner.shape, dtype=np.int8), np.array(inner, dtype=np.int8),
            np.zeros(8, dtype=np.int64), ST, np.zeros(3, dtype=np.int64))


@kernel
def copy_state(U, rest, U_src, rest_src):
    """U := U_src, rest := rest_src (every cell)."""
    copy_rows(U, U_src)
    copy_rows(rest, rest_src)


@kernel
def extrapolate(U, Uf, U0, inner, rest, rest_f):
    """U := 2 U - Uf on the interior (U = S(dt/2) S(dt/2) U0 with rest flags rest, Uf =
    S(dt) U0 with rest_f) if every interior cell keeps the sign of h_f in U0, U and Uf and
    the result is admissible (module doc), the momentum rows only where rest == rest_f;
    else U is left as it is. Where h_f < 0 the pore momentum rows are written n u and h_f u
    with the u of their sum (cells.pore_fluid), as step._dilate writes them. Returns the
    number of interior cells whose momenta were kept, or -1 where U was left as it is."""
    nr = U.shape[0]
    nc = U.size // nr
    A, B, C, m = U.reshape((nr, nc)), Uf.reshape((nr, nc)), U0.reshape((nr, nc)), \
        inner.reshape(inner.size)
    ra, rb = rest.reshape(rest.size), rest_f.reshape(rest_f.size)
    for k in range(nc):
        if m[k] == 0:
            continue
        hf = 2.0 * A[ROW_HF, k] - B[ROW_HF, k]
        wet = C[ROW_HF, k] >= 0.0                 # saturated at the start
        if (A[ROW_HF, k] >= 0.0) != wet or (B[ROW_HF, k] >= 0.0) != wet or (hf >= 0.0) != wet:
            return -1
        gm, n = 2.0 * A[ROW_M, k] - B[ROW_M, k], 2.0 * A[ROW_N, k] - B[ROW_N, k]
        if gm < 0.0 or n + min(hf, 0.0) < 0.0 or (gm > 0.0 and n <= 0.0):
            return -1
    kept = 0
    for k in range(nc):
        if m[k] == 0:
            continue
        same = ra[k] == rb[k]
        kept += 0 if same else 1
        for r in range(nr if same else ROW_MV):    # the volumes, the momenta if same
            A[r, k] = 2.0 * A[r, k] - B[r, k]
        hf, n, gm = A[ROW_HF, k], A[ROW_N, k], A[ROW_M, k]
        na = n + hf
        if hf < 0.0 and na > EPS_PHASE * (gm + n):
            for o in range(0, nr - ROW_MV, COMP):  # one pore velocity: rows n u, h_f u
                u = (A[ROW_NU + o, k] + A[ROW_QF + o, k]) / na
                A[ROW_NU + o, k], A[ROW_QF + o, k] = n * u, hf * u
    return kept


@kernel
def keep_boxes(boxes, ST, save):
    """save: boxes := the source step's boxes in ST (rows 1-8: step._set_boxes); else
    back. A diagnostics-only call (dt = 0) sets them to the whole array, which would make
    every later source step run on it."""
    for k in range(8):
        if save:
            boxes[k] = ST[1 + k]
        else:
            ST[1 + k] = boxes[k]


@kernel(inline="always")
def source_step2(U, dt, diag, rest, sv, ctx):
    """S2(dt) on U in place where smooth, else S(dt/2) S(dt/2) (module doc); rest gets the
    rest flags and diag the diagnostics of the state it ends with. Returns whether it
    extrapolated (also counted in sv's counts)."""
    U0, Uf, r0, rf, inner, boxes, ST, counts = sv
    copy_state(U0, r0, U, rest)
    SOURCE(U, dt, diag, rest, ctx)                  # S(dt)
    copy_state(Uf, rf, U, rest)
    copy_state(U, rest, U0, r0)
    SOURCE(U, 0.5 * dt, diag, rest, ctx)            # S(dt/2) S(dt/2)
    SOURCE(U, 0.5 * dt, diag, rest, ctx)
    kept = extrapolate(U, Uf, U0, inner, rest, rf)
    if kept >= 0:
        keep_boxes(boxes, ST, True)
        SOURCE(U, 0.0, diag, r0, ctx)               # diag of the extrapolated state only
        keep_boxes(boxes, ST, False)
        counts[N_EXTRAPOLATED] += 1
        counts[N_CELLS_KEPT] += kept
        return True
    counts[N_KEPT] += 1
    return False


def SOURCE(U, dt, diag, rest, ctx):
    """Placeholder of the source step of a dimension (bind)."""
    raise NotImplementedError("splitting.source_step2 is used through splitting.bind")


def bind(core, source, suffix):
    """core (an orchestration kernel of this module) with its global SOURCE bound to
    source: a compiled twin of its own name (NAME_suffix, cached on disk as jit.serial's
    twins) where source is a kernel, else a Python function (jit.python_twin)."""
    f = core.py_func
    glob = dict(f.__globals__)
    glob["SOURCE"] = source
    if isinstance(source, CPUDispatcher):
        opts = dict(core.targetoptions)
        opts.pop("nopython", None)
        return kernel(**{k: v for k, v in opts.items() if k not in ("cache", "error_model")}
                      )(clone(f, glob, "_" + suffix))
    return clone(f, python_callees(f, glob))
