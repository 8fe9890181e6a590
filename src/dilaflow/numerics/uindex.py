"""Unsigned cell indices for the inner loops of the 2D kernels.

numba gives a signed integer index Python's wrap-around (i < 0 means i + n) on every
array access that LLVM cannot prove to be >= 0, and for a loop that starts at a run-time
bound (a box, ng) it cannot: each access then carries a compare and a select, and the loop
is not vectorised: a 9-row copy of a 256^2 box takes about ten times as long with signed
indices as with unsigned ones (2 threads; docs/performance.md, "Rules of speed"). An
unsigned index has no wrap-around. Use

    for i in range(ix(i0), ix(i1)):
        ... Q[r, j, i - ONE] ... Q[r, j, i + ONE] ...

(a stop that may lie below the start clipped to it first: ``ix`` of a negative number is
close to 2^64), with ``i + ONE``, ``i - ONE`` for neighbours (``i + 1`` is int64 again),
and only where the index is >= 0: ``i - ONE`` at i = 0 is 2^64 - 1, and no bounds check
catches it. Results are bit for bit the same (only the index arithmetic changes).
The row index of a box loop stays signed: it is loop-invariant in the inner loop, and
LLVM hoists its check out of it.
"""
import numpy as np
from numba import uint64 as ix  # noqa: F401  (a cast inside compiled code)

ONE = np.uint64(1)
