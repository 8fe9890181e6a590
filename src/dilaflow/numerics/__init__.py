"""Compiled hot loops (numba: module-level ``@kernel`` functions only, dilaflow.jit, which
is ``numba.njit`` with cache=True and error_model="numpy").

Transport: ``transport`` (primitives, face fluxes, one RK stage, one code for 1D and 2D);
``ghosts`` (ghost cells, 1D and 2D), ``reductions`` (CFL bound, clean-up, integrals,
maxima, hyperbolicity; 1D and 2D). Source step: ``sources`` and its helpers
(see that module).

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

Rules of compile time (docs/performance.md, "First run"; bench/compile_profile.py):

- Where it goes (the cold compile of a 2D run): about half in numba's front end (typing,
  the parfor passes and lowering of the ``parallel=True`` kernels, lowering to LLVM IR),
  half in LLVM (function and module passes, machine code), ~2 % in cache writes.
- Every kernel's module holds the code of its whole call tree, optimised again at that
  kernel's level: the code of a kernel that only compiled code calls never runs from
  its own module. Those kernels compile at LLVM level 1 (``jit.COLD_OPT``): the
  ``forceinline`` helpers, the row and line kernels without refcounts (``_nrt=False``)
  and the one-row twins of the 1D path (dilaflow.jit); a kernel that Python calls keeps
  numba's level 3 (or ``@kernel(cold=True)`` where its speed does not matter).
- A parallel kernel compiles each ``prange`` body as a function of its own and two
  wrappers around it, each module with the body's code again: a pass with little work
  per call (the boxes of the release redo, the bookkeeping of the stick set and of
  stage A, the control of the coupled passes, the finiteness check) is serial, its
  ``prange`` a ``range``; 0.4-0.7 s of CPU less each.
- ``parallel=True`` is ``jit.PARALLEL``: numba's conversion of the ``prange`` loops only.
  numba's other parfor passes (array expressions, numpy calls such as ``np.zeros`` or
  ``.sum()``, slice assignments, the fusion of adjacent parallel loops) would find
  nothing the kernels need in parallel and cost compile time; a parallel kernel
  parallelises an explicit ``prange`` over rows, and an array it allocates or reduces
  (``np.zeros(NY)``, ``cnt.sum()``) is a serial call.
- numba's own inlining (``inline="always"``) runs the helper's front end again at every
  call site and types and lowers its copy inside the caller. A helper of scalars (and
  tuples, ``Params``) is ``@kernel(forceinline=True)`` instead: one kernel of its own,
  compiled once per signature, that LLVM inlines into each caller (``alwaysinline``), so
  it costs nothing per call (the transport's face fluxes and slopes, ``muscl``,
  ``hyperbolic``, the cell helpers of ``sources.cells``, ``ghosts.ghost_source``).
  ``inline="always"`` stays for the helpers that take arrays (an array argument of a
  call that is not inlined by numba costs its reference counting, Rules of speed), for
  the orchestration (``jit.python_twin`` runs those in Python in 2D) and for the box
  helper ``cells.within``, which its callers give literal ints (a signature each
  otherwise).
- A first 2D run compiles in two processes at once: the run, and a helper that runs its
  first source step meanwhile (solvers/warm2d.py), each kernel's compile under its file
  lock (``jit.compile_locks``), so each compiles once. Two processes that meet the
  kernels in one order wait on each other at each, so they take the work from opposite
  ends: the run first compiles the passes its source step reaches last
  (``warm2d.source_tail``), the helper after its source step the kernels the run
  reaches after it, the last first (``warm2d.step_tail``; both by ``jit.compile_for``,
  without running them). A pass added to the end of the source step, or a kernel to the
  release redo, belongs in those lists (bench/compile_profile.py --timeline shows the
  waits).

- numba compiles a kernel once per type signature of its arguments, and a constant
  argument in compiled code (a module-level int, ``True``) is typed as a literal, a
  signature of its own: that kernel and its call tree compile again. Flags that need not
  be compile-time constants are passed as ``cells.ON`` / ``cells.OFF`` (typed bool), the
  whole-array box as ``cells.whole_box`` (four int64), the 1D ghost width as an int64
  (``timeloop1d.NG``), the type the Python callers pass; so are the rows and axes of the
  stage-A line passes (``cells.R_*``, ``cells.AX_X`` / ``AX_Y``), the rows of
  ``line_solve._cross_shift`` (``line_layout.RS_*``) and the side of a line
  (``line_layout.LEFT`` / ``RIGHT``). In a 2D run the kernels of dilaflow compile once
  each, except ``cells.pos`` (int64 and uint64 positions).
- The compiled module of a kernel holds its whole call tree, optimised and turned into
  machine code again: a thin wrapper called from compiled code is ``inline="always"``
  (it then has no module of its own). A kernel of real work stays a kernel of its own
  even with one call site: numba's inlining types and lowers it again inside the
  caller, which costs more than its module (inlining the line solve's helpers into
  ``line_solve._group`` made the 2D compile ~6 s longer). Conversely a helper inlined at
  several call sites of one kernel is compiled at each: a copy over several rows is one
  call in a loop over the rows (``line_gather._build``, ``line_gather._scatter``).
- The 2D source step runs its orchestration in Python (``jit.python_twin`` of
  ``step.source_step_core``, ``step.source_step2d``): each pass is a kernel called from
  Python, compiled when a run first reaches it, and no kernel holds the whole source
  step once more.
- The 1D source step and transport stage are the one-row twins of the 2D ones
  (``jit.serial(..., one_row=True)``): there the y passes, written ``if not ONE_ROW and
  ydim(U):`` (``if not ONE_ROW:`` in the transport), are pruned before typing.
"""
