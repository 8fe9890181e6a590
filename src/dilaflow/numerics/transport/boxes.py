"""Box kernels of the 2D transport's release redo (solvers/stepper2d.py, docs/numerics2d.md
§5): the box of the cells whose rest flags changed, copies of a box or of its outside, and
the cells a redo changed."""
import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.numerics.sources.cells import widened_box
from dilaflow.numerics.uindex import ix


@kernel   # serial: little work per call (docs/performance.md, "First run")
def changed_box(a, b, ng, w):
    """Interior box (j0, j1, i0, i1) of the cells where the flags a and b differ, widened
    by w; the whole interior where none differs or where the widened box would reach a
    ghost cell (cells.widened_box)."""
    NY, NX = a.shape[0], a.shape[1]
    lo = np.full(NY, NX, dtype=np.int64)
    hi = np.full(NY, -1, dtype=np.int64)
    for j in prange(ng, NY - ng):
        for i in range(ng, NX - ng):
            if a[j, i] != b[j, i]:
                lo[j] = min(lo[j], i)
                hi[j] = max(hi[j], i)
    box = widened_box(lo, hi, ng, w, NY, NX)
    if box == (0, NY, 0, NX):
        return (ng, NY - ng, ng, NX - ng)
    return box


@kernel   # serial: little work per call (docs/performance.md, "First run")
def copy_box(dst, src, box):
    """dst = src on the box (all rows of the state)."""
    j0, j1, i0, i1 = box
    for j in prange(j0, j1):
        for r in range(dst.shape[0]):
            for i in range(ix(i0), ix(i1)):
                dst[r, j, i] = src[r, j, i]


@kernel   # serial: little work per call (docs/performance.md, "First run")
def copy_outside(dst, src, box, inner):
    """dst = src on the cells of box that are not in inner."""
    j0, j1, i0, i1 = box
    k0, k1, l0, l1 = inner
    for j in prange(j0, j1):
        inside = k0 <= j < k1
        for r in range(dst.shape[0]):
            for i in range(ix(i0), ix(i1)):
                if not (inside and l0 <= i < l1):
                    dst[r, j, i] = src[r, j, i]


@kernel   # serial: little work per call (docs/performance.md, "First run")
def keep_changed(kept, U, box, inner, changed):
    """changed := 1 in the cells of inner where some row of U differs from kept, 0 in the
    rest of box; then kept = U on inner."""
    j0, j1, i0, i1 = box
    k0, k1, l0, l1 = inner
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            c = 0
            if k0 <= j < k1 and l0 <= i < l1:
                for r in range(U.shape[0]):
                    if U[r, j, i] != kept[r, j, i]:
                        c = 1
                    kept[r, j, i] = U[r, j, i]
            changed[j, i] = c
