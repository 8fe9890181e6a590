"""Ghost cells of the 1D grid (docs/numerics.md §6).

Codes: BC_PERIODIC, BC_WALL (mirror, momenta negated), BC_OUTFLOW (copy of the nearest
interior cell). These are the patterns the source step reads back (line_layout.ghost_map).
"""
from dilaflow.jit import kernel
from dilaflow.numerics.state import AXIS_1D, NV_1D

BC_PERIODIC = 0
BC_WALL = 1
BC_OUTFLOW = 2
BC_CODES = {"periodic": BC_PERIODIC, "wall": BC_WALL, "outflow": BC_OUTFLOW}


@kernel
def ghost_source(N, ng, g, left, code):
    """(source cell, momentum sign) of ghost g."""
    lo, hi = ng, N - ng - 1
    k = ng - 1 - g if left else g - hi - 1
    if code == BC_PERIODIC:
        return (hi - k, 1.0) if left else (lo + k, 1.0)
    if code == BC_WALL:
        return (lo + k, -1.0) if left else (hi - k, -1.0)
    return (lo, 1.0) if left else (hi, 1.0)


@kernel
def fill_state(U, ng, bcL, bcR):
    """Fill the ghosts of the state U (NV_1D, N) in place, momenta times the sign."""
    N = U.shape[1]
    for k in range(ng):
        for left in (True, False):
            g = ng - 1 - k if left else N - ng + k
            src, sgn = ghost_source(N, ng, g, left, bcL if left else bcR)
            for row in range(NV_1D):                # sign rule: numerics/state.py
                U[row, g] = U[row, src] if AXIS_1D[row] < 0 else sgn * U[row, src]


@kernel
def fill_scalar(a, ng, bcL, bcR):
    """Fill the ghosts of a cell array (bed, rest flags) in place (no sign change)."""
    N = a.shape[0]
    for k in range(ng):
        for left in (True, False):
            g = ng - 1 - k if left else N - ng + k
            src, _ = ghost_source(N, ng, g, left, bcL if left else bcR)
            a[g] = a[src]
