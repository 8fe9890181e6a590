"""Compiled hot loops (numba: module-level ``@kernel`` functions only, dilaflow.jit, which
is ``numba.njit`` with cache=True and error_model="numpy"); its modules:
docs/architecture.md, "Modules".

The kernels follow the rules of docs/performance.md, "Rules of speed" and "First run:
compiling the kernels", where each is measured:

- Rules of speed: the serial row and line kernels that allocate nothing are compiled
  with ``_nrt=False`` (no reference counting, ~5 ns per array argument of a per-cell
  helper; nothing they call may allocate); the inner loops of the 2D kernels index with
  uint64 (``uindex``); ``error_model="numpy"``. None of these changes a result.
- Rules of compile time: a kernel only compiled code calls compiles at ``jit.COLD_OPT``;
  a pass with little work per call is serial (a parallel kernel compiles its ``prange``
  body and two wrappers); ``parallel=True`` is ``jit.PARALLEL`` (the ``prange``
  conversion only); a helper of scalars is ``@kernel(forceinline=True)``, one of arrays
  or an orchestration ``inline="always"``; flags, boxes, rows and axes passed in compiled
  code are typed values (``cells.ON`` / ``OFF``, ``cells.whole_box``, ``cells.R_*``,
  ``cells.AX_X`` / ``AX_Y``, ``line_layout.LEFT`` / ``RIGHT``, ``line_layout.RS_*``,
  ``timeloop1d.NG``), never literals, so that each kernel compiles once; a kernel of real
  work stays a kernel of its own; the 2D source step runs its orchestration in Python
  (``jit.python_twin``), the 1D one is the one-row twin of the 2D one (``jit.serial(...,
  one_row=True)``, its y passes pruned before typing); a first 2D run compiles in two
  processes under the kernels' file locks (solvers/warm2d.py: a pass added to the end
  of the source step, or a kernel to the release redo, belongs in its lists).
"""
