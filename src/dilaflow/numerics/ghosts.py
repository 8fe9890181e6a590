"""Ghost cells, one code for 1D and 2D (docs/numerics.md §6, docs/numerics2d.md §4).

Codes: BC_PERIODIC (wrap), BC_WALL (mirror, the momenta normal to the wall negated: free
slip), BC_OUTFLOW (copy of the nearest interior cell), per side. The fills work on arrays
(nv, NY, NX); a 1D state (NV_1D, N) and a cell array are views of that shape with NY = 1
(no y-ghosts) and nv = 1 for a cell array (no sign change). In 2D the y-ghosts are filled
first on the interior columns, then the x-ghosts on every row, so the corners are defined
too. Sign rules: the axis table of numerics/state.py. These are the patterns the source
step reads back (sources/line_layout.ghost_map).
"""
import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.numerics.state import AXIS_1D, AXIS_2D, SCALAR

BC_PERIODIC = 0
BC_WALL = 1
BC_OUTFLOW = 2
BC_CODES = {"periodic": BC_PERIODIC, "wall": BC_WALL, "outflow": BC_OUTFLOW}
AXIS_CELL = np.array([SCALAR], dtype=np.int64)   # a cell array: a volume, never flipped


@kernel(forceinline=True)
def ghost_source(N, ng, g, low, code):
    """(source cell, momentum sign) of ghost g of a line of N cells (low: the ghost lies
    below the interior)."""
    lo, hi = ng, N - ng - 1
    k = ng - 1 - g if low else g - hi - 1
    if code == BC_PERIODIC:
        return (hi - k, 1.0) if low else (lo + k, 1.0)
    if code == BC_WALL:
        return (lo + k, -1.0) if low else (hi - k, -1.0)
    return (lo, 1.0) if low else (hi, 1.0)


@kernel(inline="always")
def _line_ghosts(A, line, ng, bc_lo, bc_hi, axes, a):
    """The ghosts of one line of A (nv, NY, NX) along axis a (0: row j = line, x-ghosts;
    1: column i = line, y-ghosts); rows whose sign-rule axis is a (the normal momenta) flip."""
    N = A.shape[2 - a]
    for k in range(ng):
        for low in (True, False):
            g = ng - 1 - k if low else N - ng + k
            src, sgn = ghost_source(N, ng, g, low, bc_lo if low else bc_hi)
            for r in range(A.shape[0]):
                s = sgn if axes[r] == a else 1.0
                if a == 0:
                    A[r, line, g] = s * A[r, line, src]
                else:
                    A[r, g, line] = s * A[r, src, line]


@kernel(parallel=True)
def fill_state2d(U, ng, bcL, bcR, bcB, bcT):
    """Fill the ghosts of U (NV_2D, NY, NX) in place."""
    NY, NX = U.shape[1], U.shape[2]
    for i in prange(ng, NX - ng):
        _line_ghosts(U, i, ng, bcB, bcT, AXIS_2D, 1)
    for j in prange(NY):
        _line_ghosts(U, j, ng, bcL, bcR, AXIS_2D, 0)


@kernel
def fill_scalar2d(a, ng, bcL, bcR, bcB, bcT):
    """Fill the ghosts of a cell array (NY, NX) (bed, rest flags) in place."""
    NY, NX = a.shape
    A = a.reshape(1, NY, NX)
    for i in range(ng, NX - ng):
        _line_ghosts(A, i, ng, bcB, bcT, AXIS_CELL, 1)
    for j in range(NY):
        _line_ghosts(A, j, ng, bcL, bcR, AXIS_CELL, 0)


@kernel
def fill_state(U, ng, bcL, bcR):
    """Fill the ghosts of a 1D state U (NV_1D, N) in place (one row of cells)."""
    _line_ghosts(U.reshape(U.shape[0], 1, U.shape[1]), 0, ng, bcL, bcR, AXIS_1D, 0)


@kernel
def fill_scalar(a, ng, bcL, bcR):
    """Fill the ghosts of a 1D cell array (bed, rest flags) in place."""
    _line_ghosts(a.reshape(1, 1, a.shape[0]), 0, ng, bcL, bcR, AXIS_CELL, 0)
