"""Ghost cells, one code for 1D and 2D (docs/numerics.md §6, docs/numerics2d.md §1).

Codes per side: BC_PERIODIC, BC_WALL, BC_OUTFLOW, BC_INFLOW (the state from the side's
values). The fills work on arrays (nv, NY, NX); a 1D state (NV_1D, N) and a cell array
are views of that shape with NY = 1 (no y-ghosts) and nv = 1 for a cell array (no sign
change). In 2D the y-ghosts are filled first on the interior columns, then the x-ghosts
on every row, so the corners are defined too. Sign rules: the axis table of
numerics/state.py. The source step reads the patterns back (sources/line_layout.ghost_map;
a BC_INFLOW ghost matches none of them unless it equals a copy).

The side values BV (nsides, NBV) (sides left, right[, bottom, top]) hold, per side, the
entries BV_*; a negative discharge or depth is "not given". side_values sets BV at a time
from the side tables (times TT (nsides, K), values TV (nsides, NBV, K), linear in time,
the end values held outside the table).
"""
import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.numerics.state import AXIS_1D, AXIS_2D, COMP, ROW_HF, ROW_M, ROW_MV, ROW_N, \
    ROW_NU, ROW_QF, SCALAR

BC_PERIODIC = 0
BC_WALL = 1
BC_OUTFLOW = 2
BC_INFLOW = 3
BC_CODES = {"periodic": BC_PERIODIC, "wall": BC_WALL, "outflow": BC_OUTFLOW,
            "inflow": BC_INFLOW}
AXIS_CELL = np.array([SCALAR], dtype=np.int64)   # a cell array: a volume, never flipped
REST = -2                                        # sign rule of the rest flags
AXIS_REST = np.array([REST], dtype=np.int64)     # 0 in a BC_INFLOW ghost, else as a volume
# the entries of a side's values (docs/numerics.md §6): discharges per unit width into the
# domain (m^2/s), the inflowing mixture's phi, prescribed depths (m), g' and h_dry
BV_QM, BV_PHI, BV_QF, BV_HM, BV_HF, BV_GN, BV_HDRY = range(7)
NBV = 7
NO_VALUES = np.full((4, NBV), -1.0)              # the fills without side values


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


@kernel(forceinline=True)
def inflow_depth(h_in, q, h_given, g_n):
    """Depth of a layer's inflow ghost (docs/numerics.md §6, (6.1)): the prescribed depth
    (supercritical inflow), else the depth of the nearest interior cell (zero-order
    extrapolation: the outgoing characteristic of a subcritical inflow), at least the
    critical depth h_c = (q^2 / g')^(1/3) of the discharge q."""
    if h_given >= 0.0:
        return h_given
    return max(h_in, (q * q / g_n) ** (1.0 / 3.0))


@kernel(forceinline=True)
def depth_scale(h_in, h_given, h_dry):
    """Factor of a layer's copied rows in a ghost with the prescribed depth h_given and the
    interior's velocities and phi (docs/numerics.md §6, (6.2)); -1.0 where the interior
    layer is thinner than h_dry (the ghost layer is then at rest)."""
    return h_given / h_in if h_in > h_dry else -1.0


@kernel(forceinline=True)
def outflow_subcritical(h_in, q_in, g_n, h_dry):
    """A prescribed outflow depth applies (docs/numerics.md §6, (6.2)): the interior layer
    (depth h_in, normal discharge q_in) is subcritical, q_in^2 < g' h_in^3, or thinner than
    h_dry; a supercritical outflow takes no condition (the ghost is then a copy)."""
    return h_in <= h_dry or q_in * q_in < g_n * h_in * h_in * h_in


@kernel(inline="always")
def _at(A, r, line, c, a):
    return A[r, line, c] if a == 0 else A[r, c, line]


@kernel(inline="always")
def _put(A, r, line, c, a, v):
    if a == 0:
        A[r, line, c] = v
    else:
        A[r, c, line] = v


@kernel(forceinline=True)   # a kernel of its own: numba's inlining would copy it into every
def _given_ghost(A, line, g, src, wsrc, a, low, bv):  # fill (docs/performance.md, "First run")
    """Ghost g of a BC_INFLOW side of a state line from the nearest interior cell src (its
    mirror cell wsrc) and the side values bv, layer by layer (docs/numerics.md §6: a
    discharge, inflow_depth; a layer without one mirrored on an inflow side; a given
    outflow depth, depth_scale where outflow_subcritical; else the copy)."""
    nd = (A.shape[0] - ROW_MV) // COMP           # velocity components: 1 (1D), 2 (2D)
    into = 1.0 if low else -1.0
    inflow_side = bv[BV_QM] >= 0.0 or bv[BV_QF] >= 0.0
    for layer in range(2):
        fluid = layer == 1
        vols = (ROW_HF, ROW_HF) if fluid else (ROW_M, ROW_N)
        moms = (ROW_QF, ROW_QF) if fluid else (ROW_MV, ROW_NU)
        q = bv[BV_QF] if fluid else bv[BV_QM]
        h_given = bv[BV_HF] if fluid else bv[BV_HM]
        h_in = _at(A, ROW_HF, line, src, a) if fluid else \
            _at(A, ROW_M, line, src, a) + _at(A, ROW_N, line, src, a)
        nv = 1 if fluid else 2
        q_in = _at(A, ROW_QF + COMP * a, line, src, a) if fluid else \
            _at(A, ROW_MV + COMP * a, line, src, a) + _at(A, ROW_NU + COMP * a, line, src, a)
        if q > 0.0:
            h = inflow_depth(h_in, q, h_given, bv[BV_GN])
            vel = q / h if h > 0.0 else 0.0
            for k in range(nv):
                share = 1.0 if fluid else (bv[BV_PHI] if k == 0 else 1.0 - bv[BV_PHI])
                _put(A, vols[k], line, g, a, share * h)
                for c in range(nd):
                    _put(A, moms[k] + COMP * c, line, g, a,
                         into * share * h * vel if c == a else 0.0)
        elif not inflow_side and h_given >= 0.0 and \
                outflow_subcritical(h_in, q_in, bv[BV_GN], bv[BV_HDRY]):
            f = depth_scale(h_in, h_given, bv[BV_HDRY])
            for k in range(nv):
                if f >= 0.0:
                    _put(A, vols[k], line, g, a, f * _at(A, vols[k], line, src, a))
                    for c in range(nd):
                        r = moms[k] + COMP * c
                        _put(A, r, line, g, a, f * _at(A, r, line, src, a))
                else:                            # at rest, phi of the side values
                    share = 1.0 if fluid else (bv[BV_PHI] if k == 0 else 1.0 - bv[BV_PHI])
                    _put(A, vols[k], line, g, a, share * h_given)
                    for c in range(nd):
                        _put(A, moms[k] + COMP * c, line, g, a, 0.0)
        else:                                    # mirrored (inflow side) or copied
            c0 = wsrc if inflow_side else src
            for k in range(nv):
                _put(A, vols[k], line, g, a, _at(A, vols[k], line, c0, a))
                for c in range(nd):
                    r = moms[k] + COMP * c
                    sg = -1.0 if inflow_side and c == a else 1.0
                    _put(A, r, line, g, a, sg * _at(A, r, line, c0, a))


@kernel(inline="always")
def _copy_ghost(A, line, g, src, sgn, code, axes, a):
    """Ghost g of a line of A from cell src: rows whose sign-rule axis is a (the normal
    momenta) times sgn, the rest flags 0 in a BC_INFLOW ghost, the other rows copied."""
    for r in range(A.shape[0]):
        s = sgn if axes[r] == a else 1.0
        if code == BC_INFLOW and axes[r] == REST:
            s = 0.0
        if a == 0:
            A[r, line, g] = s * A[r, line, src]
        else:
            A[r, g, line] = s * A[r, src, line]


@kernel(inline="always")
def _line_ghosts(A, line, ng, bc_lo, bc_hi, axes, a, BV, s_lo, s_hi):
    """The ghosts of one line of a state A (nv, NY, NX) along axis a (0: row j = line,
    x-ghosts; 1: column i = line, y-ghosts): _copy_ghost, and on a BC_INFLOW side the
    state from the side values BV[s_lo], BV[s_hi] (_given_ghost)."""
    N = A.shape[2 - a]
    for k in range(ng):
        for low in (True, False):
            g = ng - 1 - k if low else N - ng + k
            code = bc_lo if low else bc_hi
            src, sgn = ghost_source(N, ng, g, low, code)
            if code == BC_INFLOW:
                wsrc = ghost_source(N, ng, g, low, BC_WALL)[0]
                _given_ghost(A, line, g, src, wsrc, a, low, BV[s_lo if low else s_hi])
            else:
                _copy_ghost(A, line, g, src, sgn, code, axes, a)


@kernel(inline="always")
def _cell_line_ghosts(A, line, ng, bc_lo, bc_hi, axes, a):
    """_line_ghosts of a cell array A (1, NY, NX) (the bed, the rest flags): every side
    by _copy_ghost (a BC_INFLOW side: the copy, rest flags 0), so that the cell arrays'
    fills do not compile the inflow code."""
    N = A.shape[2 - a]
    for k in range(ng):
        for low in (True, False):
            g = ng - 1 - k if low else N - ng + k
            code = bc_lo if low else bc_hi
            src, sgn = ghost_source(N, ng, g, low, code)
            _copy_ghost(A, line, g, src, sgn, code, axes, a)


@kernel   # serial: a few cells per row (parallel loops of the inflow code cost ~10 s to compile)
def fill_sides2d(U, ng, bcL, bcR, bcB, bcT, BV):
    """Fill the ghosts of U (NV_2D, NY, NX) in place, BC_INFLOW sides from the side values
    BV (4, NBV)."""
    NY, NX = U.shape[1], U.shape[2]
    for i in prange(ng, NX - ng):
        _line_ghosts(U, i, ng, bcB, bcT, AXIS_2D, 1, BV, 2, 3)
    for j in prange(NY):
        _line_ghosts(U, j, ng, bcL, bcR, AXIS_2D, 0, BV, 0, 1)


@kernel(inline="always")
def _fill_cells2d(a, ng, bcL, bcR, bcB, bcT, axes):
    """Fill the ghosts of a cell array a (NY, NX) in place (_cell_line_ghosts)."""
    NY, NX = a.shape
    A = a.reshape(1, NY, NX)
    for i in range(ng, NX - ng):
        _cell_line_ghosts(A, i, ng, bcB, bcT, axes, 1)
    for j in range(NY):
        _cell_line_ghosts(A, j, ng, bcL, bcR, axes, 0)


@kernel
def fill_scalar2d(a, ng, bcL, bcR, bcB, bcT):
    """Fill the ghosts of a cell array (NY, NX) (the bed) in place."""
    _fill_cells2d(a, ng, bcL, bcR, bcB, bcT, AXIS_CELL)


@kernel
def fill_rest2d(a, ng, bcL, bcR, bcB, bcT):
    """Fill the ghosts of the rest flags (NY, NX) in place (0 in a BC_INFLOW ghost)."""
    _fill_cells2d(a, ng, bcL, bcR, bcB, bcT, AXIS_REST)


@kernel
def fill_sides(U, ng, bcL, bcR, BV):
    """Fill the ghosts of a 1D state U (NV_1D, N) in place (one row of cells), BC_INFLOW
    sides from the side values BV (2, NBV)."""
    _line_ghosts(U.reshape(U.shape[0], 1, U.shape[1]), 0, ng, bcL, bcR, AXIS_1D, 0, BV, 0,
                 1)


@kernel
def fill_scalar(a, ng, bcL, bcR):
    """Fill the ghosts of a 1D cell array (the bed) in place."""
    _cell_line_ghosts(a.reshape(1, 1, a.shape[0]), 0, ng, bcL, bcR, AXIS_CELL, 0)


@kernel
def fill_rest(a, ng, bcL, bcR):
    """Fill the ghosts of the 1D rest flags in place (0 in a BC_INFLOW ghost)."""
    _cell_line_ghosts(a.reshape(1, 1, a.shape[0]), 0, ng, bcL, bcR, AXIS_REST, 0)


@kernel
def side_values(TT, TV, t, BV):
    """BV[s, k] = the side table (TT[s], TV[s, k]) at time t: linear between the table
    times, the first (last) value before (after) them (docs/numerics.md §6)."""
    K = TT.shape[1]
    for s in range(TV.shape[0]):
        for e in range(TV.shape[1]):
            if K == 1 or t <= TT[s, 0]:
                BV[s, e] = TV[s, e, 0]
            elif t >= TT[s, K - 1]:
                BV[s, e] = TV[s, e, K - 1]
            else:
                k = 0
                while TT[s, k + 1] < t:
                    k += 1
                w = (t - TT[s, k]) / (TT[s, k + 1] - TT[s, k])
                BV[s, e] = (1.0 - w) * TV[s, e, k] + w * TV[s, e, k + 1]


@kernel(forceinline=True)
def ghost_cell_speed(h_m, q_m, h_f, q_f, g_n, h_dry):
    """max(|v_n|, |u_f,n|) + sqrt(g' (h_m + h_f^+)) of a ghost cell (the CFL speed of
    docs/numerics.md §4, for the state an inflow side lets in)."""
    hf = max(h_f, 0.0)
    v = abs(q_m) / h_m if h_m > h_dry else 0.0
    u = abs(q_f) / hf if hf > h_dry else 0.0
    return max(v, u) + (g_n * (h_m + hf)) ** 0.5


@kernel(inline="always")
def _side_speed(A, line, ng, bc_lo, bc_hi, a, BV, s_lo, s_hi):
    N = A.shape[2 - a]
    s = 0.0
    for k in range(ng):
        for low in (True, False):
            if (bc_lo if low else bc_hi) != BC_INFLOW:
                continue
            g = ng - 1 - k if low else N - ng + k
            bv = BV[s_lo if low else s_hi]
            s = max(s, ghost_cell_speed(
                _at(A, ROW_M, line, g, a) + _at(A, ROW_N, line, g, a),
                _at(A, ROW_MV + COMP * a, line, g, a) + _at(A, ROW_NU + COMP * a, line, g, a),
                _at(A, ROW_HF, line, g, a), _at(A, ROW_QF + COMP * a, line, g, a),
                bv[BV_GN], bv[BV_HDRY]))
    return s


@kernel
def side_speeds2d(U, ng, bcL, bcR, bcB, bcT, BV):
    """(s_x, s_y): the largest CFL speed of the ghosts of the BC_INFLOW sides of x and of y
    (0 without one): the time step also bounds the state an inflow lets into an empty
    interior, whose own speeds are 0 (docs/numerics.md §6)."""
    NY, NX = U.shape[1], U.shape[2]
    sx, sy = 0.0, 0.0
    if bcL == BC_INFLOW or bcR == BC_INFLOW:
        for j in range(ng if NY > 1 else 0, NY - ng if NY > 1 else NY):
            sx = max(sx, _side_speed(U, j, ng, bcL, bcR, 0, BV, 0, 1))
    if bcB == BC_INFLOW or bcT == BC_INFLOW:
        for i in range(ng, NX - ng):
            sy = max(sy, _side_speed(U, i, ng, bcB, bcT, 1, BV, 2, 3))
    return sx, sy


@kernel
def side_speed(U, ng, bcL, bcR, BV):
    """side_speeds2d's s_x of a 1D state U (NV_1D, N) (one row of cells)."""
    s = 0.0
    if bcL == BC_INFLOW or bcR == BC_INFLOW:
        s = _side_speed(U.reshape(U.shape[0], 1, U.shape[1]), 0, ng, bcL, bcR, 0, BV, 0, 1)
    return s
