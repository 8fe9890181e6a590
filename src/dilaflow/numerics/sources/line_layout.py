"""The layout of one grid line, in which stage A solves its tridiagonal systems
(line_gather gathers each line into it, coupling.relative_solve_n solves it), and the ghost
map of a line. The line's U has the rows of a 1D state (numerics/state.py, the momenta
along the line); the rows of its scratch S (NS, N) are named below.
"""

import numpy as np

from dilaflow.jit import kernel
from dilaflow.numerics.ghosts import BC_WALL, ghost_source
from dilaflow.numerics.state import AXIS_1D, NV_1D

# scratch rows (one column per cell, ghosts included); S_H holds the drag thickness, the
# saturated thickness s of the cell (h_m where h_f >= 0: docs/model.md §11)
S_H, S_PHI, S_V, S_U, S_Q, S_BETA, S_ACT, S_NF, S_STK = 0, 1, 2, 3, 4, 5, 6, 7, 8
S_A, S_B, S_C, S_PIPHI, S_PBPHI = 9, 10, 11, 12, 13         # Psi coefficients, Phi-parts
S_V2, S_U2 = 14, 15     # a second (v, u) solved with the same matrix (line_solve._prepare_line)
S_XP, S_XB, S_XP2, S_XB2 = 16, 17, 18, 19   # lagged cross terms Pi^c, p^c|b (stage_a)
NS = 20
# the two sides of a line and _cross_shift's rows of the layout (line_solve._prepare_line),
# typed (docs/performance.md, "First run")
LEFT, RIGHT = np.True_, np.False_
RS_XP, RS_V, RS_U, RS_XP2, RS_V2, RS_U2 = (np.int64(r) for r in (S_XP, S_V, S_U, S_XP2, S_V2,
                                                                  S_U2))


@kernel
def _same(U, a, b, sgn):
    """Column a equals column b, momenta multiplied by sgn (exact comparison)."""
    for r in range(NV_1D):
        if U[r, a] != (U[r, b] if AXIS_1D[r] < 0 else sgn * U[r, b]):
            return False
    return True


@kernel
def _side_source(U, ng, left):
    """(source, sign) of the first ghost of one side: the first pattern every ghost of the
    side follows, of the fills' BC_PERIODIC, BC_WALL (mirror, momenta negated), BC_OUTFLOW
    (copy of the nearest interior cell) (ghosts.ghost_source) and pattern 3, the mirror
    with the momenta kept; (-1, 1.0) where none matches."""
    for pattern in range(4):
        code = BC_WALL if pattern == 3 else pattern
        ok = True
        for k in range(ng):
            g = ng - 1 - k if left else U.shape[1] - ng + k
            src, sgn = ghost_source(U.shape[1], ng, g, left, code)
            ok = ok and _same(U, g, src, 1.0 if pattern == 3 else sgn)
        if ok:
            return ghost_source(U.shape[1], ng, ng - 1 if left else U.shape[1] - ng, left,
                                code)[0], (-1.0 if pattern == BC_WALL else 1.0)
    return -1, 1.0


@kernel
def ghost_map(U, ng):
    """Source cell and velocity sign of the first ghost on each side, read off the ghosts
    the transport filled, for the updated velocities the source step gives a ghost (the
    pore flux and Model (II) stresses through a boundary interface): the patterns of
    _side_source, in its order. Returns (srcL, sgnL, srcR, sgnR); src = -1 where no
    pattern matches: that ghost then keeps its own (input) values."""
    if ng == 0:
        return -1, 1.0, -1, 1.0
    srcL, sgnL = _side_source(U, ng, LEFT)
    srcR, sgnR = _side_source(U, ng, RIGHT)
    return srcL, sgnL, srcR, sgnR


CONTENT_SHARE = 0.25        # of the thinner side's pore fluid that one face may carry per step


@kernel(forceinline=True)
def content_capped(W, nA, nB, lam):
    """Face pore flux W (volume per unit width and time) capped so that lam |W| <=
    CONTENT_SHARE min(nA, nB), lam = dt/dx (docs/sources.md, step 6, "Pore flux beside a
    film"). Shared by the 1D and 2D source steps."""
    cap = CONTENT_SHARE * min(nA, nB) / lam
    if W > cap:
        return cap
    if W < -cap:
        return -cap
    return W
