"""Compiled hot loops (numba: module-level ``@kernel`` functions only, dilaflow.jit, which
is ``numba.njit`` with cache=True and error_model="numpy").

1D transport: ``muscl`` (primitives, reconstruction), ``stage1d`` (fluxes, RK stage),
``ghosts1d`` (ghost cells), ``reductions1d`` (CFL bound, integrals, maxima, hyperbolicity).
Source step: ``sources`` and its helpers (see that module).

Rules of speed, measured with numba 0.68 (docs/performance.md, "What costs time"):

- A per-cell helper that takes arrays costs ~5 ns per call in numba's reference counting
  (NRT incref/decref of each array argument), inlined (``inline="always"``) or not, and a
  non-inlined one ~25 ns; helpers of scalars cost nothing (LLVM inlines them). A cell loop
  with three such helpers runs at ~17 ns per cell instead of ~3.
- Hence the serial row and line kernels that allocate nothing are compiled with
  ``_nrt=False`` (numba's flag for code without reference counting; it applies to their
  callees too, so nothing they call may allocate: ``coupling.cyclic_solve`` works
  in place for that reason). Results are bit-identical either way (the stored references
  of tests/solver2d/test_solver2d_fused.py and tests/solver1d/test_step1d.py).
- A signed index that LLVM cannot prove >= 0 (a loop from a run-time bound) costs a
  wrap-around select per access and blocks vectorisation: the inner loops of the 2D
  kernels index with uint64 (``uindex``).
- numba's default error model tests every float divisor and raises ZeroDivisionError: a
  compare and a branch per division, and no vectorisation. ``dilaflow.jit.kernel``
  compiles with ``error_model="numpy"`` (inf or nan, as numpy; the finiteness checks
  report them), bit-identical wherever no divisor is zero.
"""
