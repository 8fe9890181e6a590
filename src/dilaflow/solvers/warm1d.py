"""The 1D kernels that Python calls one by one, compiled by `make test` after the 1D
examples (Makefile, warm1d; docs/performance.md, "First run").

A 1D run compiles one kernel, the time loop `numerics/timeloop1d.advance`, with the
transport, the source step and the reductions inlined into it; these kernels are not in
numba's cache as kernels of their own until a caller reaches them from Python: the 1D
time loop in Python (`solvers/timeloop.TimeLoop`, taken where the source step is not the
compiled one: the test suite's stand-ins for it) reaches `timeloop1d.transport` and the
reductions `clean_up`, `release`, `is_finite`, `total_dissipation`,
`hyperbolicity_check`; one transport stage alone reaches `stage.stage1`. `compile_all`
runs each of them once on a small state, with the argument types of those callers, so
that numba compiles (or loads) the same signatures; the results are thrown away.

    python -m dilaflow.solvers.warm1d
"""
from __future__ import annotations

import numpy as np

#: the kernels compile_all reaches, as (module, name) pairs (tests/numerics/test_warm1d.py)
KERNELS = (("dilaflow.numerics.timeloop1d", "transport"),
           ("dilaflow.numerics.reductions", "clean_up"),
           ("dilaflow.numerics.reductions", "release"),
           ("dilaflow.numerics.reductions", "is_finite"),
           ("dilaflow.numerics.reductions", "total_dissipation"),
           ("dilaflow.numerics.reductions", "hyperbolicity_check"),
           ("dilaflow.numerics.reductions", "wave_speed_bound"),
           ("dilaflow.numerics.transport.stage", "stage1"))


def _no_source(U, b, dx, dt, ng, P, diag, rest, sc=None):
    """A source step that does nothing (the Python loop's signature of a source step)."""
    diag[:] = 0.0


def python_loop(P, nx=16):
    """A few steps of the 1D loop in Python (a source step other than the compiled one) on
    a small dam break with walls."""
    from dilaflow.solvers import solver1d
    x = (np.arange(nx) + 0.5) / nx
    hm = np.where(x < 0.5, 0.1, 0.0)
    z = np.zeros(nx)
    fields = dict(phi=0.58 + z, h_m=hm, h_f=0.15 - hm, v=z, u=z, u_f=z)
    load = solver1d.load_source_step
    solver1d.load_source_step = lambda: _no_source
    try:
        solver1d.solve(P, x, z, fields, t_end=1e-3, times=[0.0, 1e-3])
    finally:
        solver1d.load_source_step = load


def one_stage(P, nx=16):
    """One forward-Euler transport stage alone (stage.stage1) and the CFL bound."""
    from dilaflow.numerics.reductions import wave_speed_bound
    from dilaflow.numerics.transport.stage import StageWork, stage1
    from dilaflow.solvers.record1d import NG, Grid, initial_state
    x = (np.arange(nx) + 0.5) / nx
    z = np.zeros(nx)
    grid = Grid(P, x, z, ("wall", "wall"))
    hm = np.where(x < 0.5, 0.1, 0.0)
    U = initial_state(grid, dict(phi=0.58 + z, h_m=hm, h_f=0.15 - hm, v=z, u=z, u_f=z))
    rest = np.zeros(grid.N, dtype=np.int8)
    grid.fill(U, rest)
    dt = 0.4 * grid.dx / wave_speed_bound(U, NG, P)
    w = StageWork(1, grid.N, 1)
    stage1(U, U, U.copy(), grid.bt, rest, (w.W,) + w.args(), 0.0, 1.0, dt / grid.dx, NG,
           2, 0, P)


def compile_all():
    from dilaflow.model.params import make_params
    P = make_params(rho_s=2500.0, rho_f=1000.0, h_dry=1e-10)    # the kernels' types only
    python_loop(P)
    one_stage(P)


if __name__ == "__main__":
    compile_all()
