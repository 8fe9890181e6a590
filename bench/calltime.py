"""Timing of single kernel calls for the 1D step benches (bench/source_step1d.py,
bench/step_parts1d.py): each call of a compiled pass repeated in a compiled loop on fresh
copies of its arguments, its fastest per-call time kept by name."""
import time

import numpy as np
from numba import njit


@njit
def rep(K, f, args):
    for _ in range(K):
        f(*args)


def cp(a):
    """A copy of the arrays in a (tuples of them too; namedtuples such as Params as they are)."""
    if isinstance(a, np.ndarray):
        return a.copy()
    if isinstance(a, tuple) and not hasattr(a, "_fields"):
        return tuple(cp(v) for v in a)
    return a


def timed(name, fn, times, reps, calls=50):
    """fn wrapped: each call first times `calls` calls of fn on copies of its arguments,
    reps times, and appends the fastest per-call time (us) to times[name]; then runs fn."""
    def w(*args):
        rep(1, fn, cp(args))
        ts = []
        for _ in range(reps):
            a2 = cp(args)
            t0 = time.perf_counter()
            rep(calls, fn, a2)
            ts.append((time.perf_counter() - t0) / calls * 1e6)
        times.setdefault(name, []).append(min(ts))
        return fn(*args)
    return w


def instrumented(core, times, reps, wrap=lambda c: c, **extra_globals):
    """A Python copy of the compiled kernel `core` in which every compiled callee (wrap(c):
    e.g. its one-row twin) is timed alone on each call (timed), into times."""
    import types
    from numba.core.registry import CPUDispatcher
    glob = dict(core.py_func.__globals__)
    for name in core.py_func.__code__.co_names:
        c = glob.get(name)
        if isinstance(c, CPUDispatcher):
            glob[name] = timed(name, wrap(c), times, reps)
    glob.update(extra_globals)
    return types.FunctionType(core.py_func.__code__, glob, "instrumented")
