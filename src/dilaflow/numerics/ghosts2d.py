"""Ghost cells of the 2D grid (docs/numerics2d.md §4): the 1D rules (numerics/ghosts1d) per
direction. A wall mirrors the state and negates the momenta *normal* to it (free slip);
outflow copies the nearest interior cell; periodic wraps. y-ghosts are filled first on the
interior columns, then x-ghosts on every row, so the corners are defined too."""
from numba import prange

from dilaflow.jit import kernel
from dilaflow.numerics.ghosts1d import ghost_source
from dilaflow.numerics.state import AXIS_2D, NV_2D


@kernel(parallel=True)
def fill_state2d(U, ng, bcL, bcR, bcB, bcT):
    """Fill the ghosts of U (NV_2D, NY, NX) in place; codes of numerics/ghosts1d, sign rules
    of numerics/state.py."""
    NY, NX = U.shape[1], U.shape[2]
    for i in prange(ng, NX - ng):
        for k in range(ng):
            for low in (True, False):
                g = ng - 1 - k if low else NY - ng + k
                src, sgn = ghost_source(NY, ng, g, low, bcB if low else bcT)
                for r in range(NV_2D):              # momenta along y flip
                    s = sgn if AXIS_2D[r] == 1 else 1.0
                    U[r, g, i] = s * U[r, src, i]
    for j in prange(NY):
        for k in range(ng):
            for low in (True, False):
                g = ng - 1 - k if low else NX - ng + k
                src, sgn = ghost_source(NX, ng, g, low, bcL if low else bcR)
                for r in range(NV_2D):              # momenta along x flip
                    s = sgn if AXIS_2D[r] == 0 else 1.0
                    U[r, j, g] = s * U[r, j, src]


@kernel
def fill_scalar2d(a, ng, bcL, bcR, bcB, bcT):
    """Ghosts of a cell array (NY, NX) (bed, rest flags), no sign change."""
    NY, NX = a.shape
    for i in range(ng, NX - ng):
        for k in range(ng):
            for low in (True, False):
                g = ng - 1 - k if low else NY - ng + k
                src, _ = ghost_source(NY, ng, g, low, bcB if low else bcT)
                a[g, i] = a[src, i]
    for j in range(NY):
        for k in range(ng):
            for low in (True, False):
                g = ng - 1 - k if low else NX - ng + k
                src, _ = ghost_source(NX, ng, g, low, bcL if low else bcR)
                a[j, g] = a[j, src]
