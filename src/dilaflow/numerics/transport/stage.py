"""Explicit transport, one SSP-RK stage, one code for 1D and 2D, fused kernels (the
method: docs/numerics.md §2-§5, the loop: docs/numerics2d.md §2). State U (3 + 3 nd, NY,
NX), volumetric momenta (docs/model.md §1), ng ghost cells per side, rows
numerics/state.py; a 1D run is one row of cells through the one-row twins (stage1).
"""
import numpy as np
from numba import int64, prange

from dilaflow.jit import kernel, serial
from dilaflow.numerics.transport.muscl import (RECON_THICKNESS, _surf, _thick, fluid_surface,
                                               layer_velocities, minmod, water_rise)
from dilaflow.numerics.sources.cells import ONE_ROW, one_velocity
from dilaflow.numerics.state import COMP, NV_1D, NV_2D, ROW_HF, ROW_M, ROW_MV, ROW_N
from dilaflow.numerics.transport.flux import cell_source, face_blocking, interface_flux
from dilaflow.numerics.uindex import ONE, ix

NV = NV_2D          # cell primitives W[j, i, :] per cell (a 1D run uses its first 6)
NRC = 10            # reconstructed values: bt, zeta, eta, phi, v_n, u_n, uf_n, v_t, u_t, uf_t
NF = 12             # face: F_m, F_n, F_hf, mvL, mvR, nuL, nuR, qL, qR, tangential x3
# W (NY, NX, NV) (primitives), W[j, i, :]: 0 h_m, 1 eta - zeta (muscl.water_rise), 2 phi,
# 3-5 (v_x, u_x, u_f_x), 6-8 (v_y, u_y, u_f_y). The work arrays keep a cell's (a face's)
# values together, the cell (face) index before the value index: W[j, i, r], R[k, side, q],
# F[k, r] (about 25 % faster stages than planes of values, W[r, j, i])


@kernel(parallel=True)
def primitives(U, W, h_dry, ext, region):
    """Cell primitives of the cells of region = (j0, j1, i0, i1) (ghosts included where
    it holds them): muscl.layer_velocities per direction; ext[j] = (first, last) column of
    row j of the region with a cell of the region that is not empty (h_m + h_f > 0),
    (NX, -1) where there is none. The other cells of W and rows of ext are left as they
    are (stage on a box reads them within stage_region: docs/numerics2d.md §5)."""
    j0, j1, i0, i1 = region
    for j in prange(j0, j1):
        lo, hi = U.shape[2], -1
        for i in range(ix(i0), ix(i1)):
            m, n, hf = U[ROW_M, j, i], U[ROW_N, j, i], U[ROW_HF, j, i]
            h = m + n
            W[j, i, 0] = h
            W[j, i, 1] = water_rise(m, n, hf)
            W[j, i, 2] = m / h if h > 0.0 else 0.0
            for a in range(1 if ONE_ROW else 2):
                o = ROW_MV + COMP * a
                W[j, i, o], W[j, i, o + 1], W[j, i, o + 2] = layer_velocities(
                    m, n, hf, U[o, j, i], U[o + 1, j, i], U[o + 2, j, i], h_dry)
            if h != 0.0 or hf != 0.0:
                lo = min(lo, int64(i))
                hi = int64(i)
        ext[j, 0], ext[j, 1] = lo, hi


STENCIL = 4      # stage on a box reads W and ext within the box widened by 3 (rows j - 3
                 # .. j + 3 of _span, faces and reconstructions of the box's edge cells)


def stage_region(box, NY, NX):
    """The part of the array whose primitives a stage on box reads: the box widened by
    STENCIL (clipped to the array; the whole array for the whole interior)."""
    j0, j1, i0, i1 = box
    return (max(j0 - STENCIL, 0), min(j1 + STENCIL, NY), max(i0 - STENCIL, 0),
            min(i1 + STENCIL, NX))


@kernel(inline="always")
def _span(ext, j, NY):
    """Columns (a, b) outside which every cell of rows j - 1 .. j + 2 is empty and has
    only empty neighbours: the first/last non-empty column of rows j - 2 .. j + 3,
    widened by 2. What the row kernels of rows j and j + 1 compute outside it is never
    read (recon skipped, faces 0, update c0 U0 + c1 U), so they run on it only."""
    a, b = 1 << 30, -(1 << 30)
    for jj in range(max(j - 2, 0), min(j + 4, NY)):
        a = min(a, ext[jj, 0])
        b = max(b, ext[jj, 1])
    return a - 2, b + 2


@kernel(inline="always")
def recon_cell(W, bt, j, i, dj, di, a, R, k, order, lim, h_dry):
    """Values of cell (j, i) at its lower (R[k, 0, :]) and upper (R[k, 1, :]) face of
    direction a (neighbours (j -/+ dj, i -/+ di)); bt: the b~ of that direction; lim:
    muscl.limiter_code (the limiter, plus RECON_THICKNESS: muscl._thick instead of
    muscl._surf). i, di unsigned (numerics/uindex)."""
    jl, il, jr, ir = j - dj, i - di, j + dj, i + di
    on, ot = ROW_MV + COMP * a, ROW_MV + COMP * (1 - a)   # W's normal, tangential v
    if order == 1:
        bc = bt[j, i]
        zc = bc + W[j, i, 0]
        R[k, 0, 0] = R[k, 1, 0] = bc
        R[k, 0, 1] = R[k, 1, 1] = zc
        R[k, 0, 2] = R[k, 1, 2] = fluid_surface(bc, W[j, i, 0], W[j, i, 1])
        R[k, 0, 3] = R[k, 1, 3] = W[j, i, 2]
        for q in range(3):
            R[k, 0, 4 + q] = R[k, 1, 4 + q] = W[j, i, on + q]
            if not ONE_ROW:
                R[k, 0, 7 + q] = R[k, 1, 7 + q] = W[j, i, ot + q]
        return
    bl, bc, br = bt[jl, il], bt[j, i], bt[jr, ir]
    hl, hc, hr = W[jl, il, 0], W[j, i, 0], W[jr, ir, 0]
    fl, fc, fr = W[jl, il, 1], W[j, i, 1], W[jr, ir, 1]
    el, ec = fluid_surface(bl, hl, fl), fluid_surface(bc, hc, fc)
    er = fluid_surface(br, hr, fr)
    if lim >= RECON_THICKNESS:
        bm, bp, zm, zp, em, ep = _thick(bc, bc + hc, hl, hc, hr, fl, fc, fr, el, ec, er,
                                        lim - RECON_THICKNESS)
    else:
        bm, bp, zm, zp, em, ep = _surf(bl, bc, br, bl + hl, bc + hc, br + hr, el, ec, er,
                                       lim)
    R[k, 0, 0], R[k, 1, 0] = bm, bp
    R[k, 0, 1], R[k, 1, 1] = zm, zp
    R[k, 0, 2], R[k, 1, 2] = em, ep
    wet_m = hl > h_dry and hc > h_dry and hr > h_dry
    wet_f = fl > h_dry and fc > h_dry and fr > h_dry
    for q in range(4 if ONE_ROW else 7):   # phi, normal (v, u, uf), tangential (v, u, uf)
        row = 2 if q == 0 else (on + q - 1 if q < 4 else ot + q - 4)
        wet = wet_f if (q == 3 or q == 6) else wet_m
        c = W[j, i, row]
        s = 0.5 * minmod(c - W[jl, il, row], W[jr, ir, row] - c) if wet else 0.0
        R[k, 0, 3 + q] = c - s
        R[k, 1, 3 + q] = c + s


@kernel(inline="always")
def face_flux(W, rest, jA, iA, jB, iB, RA, kA, RB, kB, F, kf, h_dry, P):
    """Fluxes of the face between cell A (upper side values RA[kA, 1, :]) and cell B (lower
    side values RB[kB, 0, :]) into F[kf, :]: flux.interface_flux and the upwinded
    tangential fluxes (none in one row)."""
    blocked, dryA, dryB = face_blocking(rest[jA, iA], rest[jB, iB], W[jA, iA, 0],
                                        W[jB, iB, 0], h_dry)
    f = interface_flux(RA[kA, 1, 0], RA[kA, 1, 1], RA[kA, 1, 2], RA[kA, 1, 3], RA[kA, 1, 4],
                       RA[kA, 1, 5], RA[kA, 1, 6], RB[kB, 0, 0], RB[kB, 0, 1], RB[kB, 0, 2],
                       RB[kB, 0, 3], RB[kB, 0, 4], RB[kB, 0, 5], RB[kB, 0, 6], blocked,
                       dryA, dryB, P)
    for r in range(9):
        F[kf, r] = f[r]
    if ONE_ROW:
        return
    for r in range(3):
        fm = f[r]
        F[kf, 9 + r] = fm * (RA[kA, 1, 7 + r] if fm > 0.0 else RB[kB, 0, 7 + r])
    fx = f[10]
    if fx != 0.0:        # the missing fluid's share of F_hf carries u_t with the pore fluid
        fu = f[2] - fx
        F[kf, 11] = (fu * (RA[kA, 1, 9] if fu > 0.0 else RB[kB, 0, 9])
                     + fx * (RA[kA, 1, 8] if f[1] > 0.0 else RB[kB, 0, 8]))


@kernel(inline="always")
def cell_du(Flo, klo, Fhi, khi, r, src):
    """Increment of line row r (0-2 masses, 3-5 normal, 6-8 tangential momenta) of a cell
    between faces Flo[klo, :] and Fhi[khi, :], plus its cell source src (rows 3-5)."""
    if r < 3:
        return -(Fhi[khi, r] - Flo[klo, r])
    if r >= 6:
        return -(Fhi[khi, 3 + r] - Flo[klo, 3 + r])
    q = 3 + 2 * (r - 3)
    return -(Fhi[khi, q] - Flo[klo, q + 1]) + src[r - 3]


@kernel(inline="always")
def cell_src(R, k, phi, order, P):
    """flux.cell_source of the cell with reconstruction R[k, :, :] (0 at order 1)."""
    if order != 2:
        return 0.0, 0.0, 0.0
    return cell_source(R[k, 0, 0], R[k, 0, 1], R[k, 0, 2], R[k, 0, 3], R[k, 1, 0],
                       R[k, 1, 1], R[k, 1, 2], R[k, 1, 3], phi, P)


@kernel(inline="always")
def empty(W, j, i):
    """No mixture and no upper fluid at all (h_m = h_f = 0 exactly)."""
    return W[j, i, 0] == 0.0 and W[j, i, 1] == 0.0


@kernel(inline="always")
def zero_face(F, kf):
    """The flux of a face between two empty cells: exactly 0 (HR thicknesses 0, no
    pressure, no share, speeds 0), written without evaluating it."""
    for r in range(NF):
        F[kf, r] = 0.0


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _row_y(W, bty, j, NX, ng, R, order, lim, h_dry, a, b):
    """Reconstruction along y of row j (columns a .. b, _span); skipped where the cell
    and both y-neighbours are empty (those values are read by no computed face and by no
    cell source)."""
    for i in range(ix(max(ng, a)), ix(max(ng, a, min(NX - ng, b + 1)))):
        if empty(W, j, i) and empty(W, j - 1, i) and empty(W, j + 1, i):
            continue
        recon_cell(W, bty, j, i, 1, ix(0), 1, R, i, order, lim, h_dry)


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _faces_y(W, rest, j, NX, ng, RA, RB, F, h_dry, P, a, b):
    """Faces (j + 1/2, i) of the interior columns a .. b (_span)."""
    for i in range(ix(max(ng, a)), ix(max(ng, a, min(NX - ng, b + 1)))):
        if empty(W, j, i) and empty(W, j + 1, i):
            zero_face(F, i)
        else:
            face_flux(W, rest, j, i, j + 1, i, RA, i, RB, i, F, i, h_dry, P)


@kernel(inline="always")
def _recon_x(W, btx, j, i, R, order, lim, h_dry):
    """Reconstruction along x of cell (j, i) into R[i] (skipped where the cell and both
    x-neighbours are empty: no computed face and no cell source reads it)."""
    if not (empty(W, j, i) and empty(W, j, i - ONE) and empty(W, j, i + ONE)):
        recon_cell(W, btx, j, i, 0, ONE, 0, R, i, order, lim, h_dry)


@kernel(inline="always")
def _face_x(W, rest, j, k, R, F, h_dry, P):
    """Face (j, k - 1/2) into F[k] (0 between empty cells, not evaluated)."""
    if empty(W, j, k - ONE) and empty(W, j, k):
        zero_face(F, k)
    else:
        face_flux(W, rest, j, k - ONE, j, k, R, k - ONE, R, k, F, k, h_dry, P)


@kernel(inline="always")
def _no_flux(U, U0, Uout, j, i, c0, c1):
    """U_out of a cell with zero fluxes and zero cell sources."""
    for s in range(NV_1D if ONE_ROW else NV):
        Uout[s, j, i] = c0 * U0[s, j, i] + c1 * U[s, j, i]


@kernel(inline="always")
def _update_cell(U, U0, Uout, W, j, i, RX, FX, RY, FYlo, FYhi, c0, c1, lamx, lamy, order,
                 P):
    """U_out of cell (j, i) from its faces (FX[i], FX[i + 1]; FYlo[i], FYhi[i]) and its
    cell sources (reconstructions RX[i], RY[i])."""
    e = empty(W, j, i)
    ex = e and empty(W, j, i - ONE) and empty(W, j, i + ONE)     # x-reconstruction skipped
    ey = ONE_ROW or (e and empty(W, j - 1, i) and empty(W, j + 1, i))   # y-recon. skipped
    if ex and ey:
        _no_flux(U, U0, Uout, j, i, c0, c1)
        return
    phi = W[j, i, 2]
    sx = (0.0, 0.0, 0.0) if ex else cell_src(RX, i, phi, order, P)
    unsat = U[ROW_HF, j, i] < 0.0 or (c0 != 0.0 and U0[ROW_HF, j, i] < 0.0)   # Uout may be U
    if ONE_ROW:
        for s in range(NV_1D):
            Uout[s, j, i] = c0 * U0[s, j, i] + c1 * (
                U[s, j, i] + lamx * cell_du(FX, i, FX, i + ONE, s, sx))
    else:
        sy = (0.0, 0.0, 0.0) if ey else cell_src(RY, i, phi, order, P)
        for s in range(NV):
            ry = s if s < ROW_MV else (s + COMP if s < ROW_MV + COMP else s - COMP)  # y row
            dx_ = cell_du(FX, i, FX, i + ONE, s, sx)
            dy_ = cell_du(FYlo, i, FYhi, i, ry, sy)
            Uout[s, j, i] = c0 * U0[s, j, i] + c1 * (U[s, j, i] + lamx * dx_ + lamy * dy_)
    if unsat and Uout[ROW_HF, j, i] > 0.0:            # refilled: cells.one_velocity
        for a in range(1 if ONE_ROW else 2):
            o = ROW_MV + COMP * a
            Uout[o + 1, j, i], Uout[o + 2, j, i] = one_velocity(
                Uout[ROW_N, j, i], Uout[ROW_HF, j, i], Uout[o + 1, j, i],
                Uout[o + 2, j, i], 0.0)


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _row_x(U, U0, Uout, W, btx, rest, j, NX, ng, ia, ib, RX, FX, RY, FYlo, FYhi, c0, c1,
           lamx, lamy, order, lim, h_dry, P, a, b):
    """The x pass of row j and its update, in one sweep: the reconstructions along x of
    cells 1 .. NX-2 and the faces ng .. NX-ng in columns a - 1 .. b + 1 (_span), and U_out
    of columns ia .. ib - 1, of which those outside a .. b (every cell there empty with
    empty neighbours) get U_out = c0 U0 + c1 U. At column k the sweep reconstructs cell
    k, computes face k - 1/2 and updates cell k - 1: each value is computed once from W
    and rest only (Uout may be U or U0: a cell reads only its own values of U, U0), so
    the result is that of the three loops one after the other, with the row's work
    arrays read while they are in cache."""
    r0 = max(1, a - 1)                               # reconstructions r0 .. r1 - 1
    r1 = max(r0, min(NX - 1, b + 2))
    f0 = max(ng, a)                                  # faces f0 .. f1 - 1
    f1 = max(f0, min(NX - ng + 1, b + 2))
    lo = min(max(ia, a), ib)                         # updates with fluxes: lo .. hi - 1
    hi = max(min(ib, b + 1), lo)
    for i in range(ix(ia), ix(lo)):
        _no_flux(U, U0, Uout, j, i, c0, c1)
    for i in range(ix(hi), ix(ib)):
        _no_flux(U, U0, Uout, j, i, c0, c1)
    for k in range(min(r0, f0, lo + 1), max(r1, f1, hi + 1)):
        ku = ix(k)                                   # k >= 1: indices unsigned (uindex)
        if r0 <= k < r1:
            _recon_x(W, btx, j, ku, RX, order, lim, h_dry)
        if f0 <= k < f1:
            _face_x(W, rest, j, ku, RX, FX, h_dry, P)
        if lo < k <= hi:
            _update_cell(U, U0, Uout, W, j, ku - ONE, RX, FX, RY, FYlo, FYhi, c0, c1, lamx,
                         lamy, order, P)


@kernel(forceinline=True)
def _clip(ab, ia, ib):
    """_span (a, b) clipped to the columns ia .. ib - 1 (a no-op on the whole interior:
    every loop of the row kernels already starts at ng and ends at NX - ng)."""
    return max(ab[0], ia), min(ab[1], ib - 1)


@kernel(parallel=True)
def stage(U, U0, Uout, W, btx, bty, rest, RX, FX, RY, FY, EXT, c0, c1, lamx, lamy, ng,
          order, lim, P, box):
    """Uout = c0 U0 + c1 (U + lamx Dx + lamy Dy) on the interior cells of box = (j0, j1,
    i0, i1) (rows j0 .. j1 - 1, columns i0 .. i1 - 1; Uout elsewhere untouched); W =
    primitives(U), ghosts of U filled; Uout may be U or U0 (only W is read off the cell
    itself). A cell's value does not depend on the box: it reads W and rest only, and
    computes its own faces. RX (nb, NX, 2, NRC), FX (nb, NX + 1, NF), RY (nb, 2, NX, 2,
    NRC), FY (nb, 2, NX, NF): work of the nb row blocks; EXT (NY, 2): the non-empty
    columns of each row (primitives2d)."""
    NY = U.shape[1]
    NX = U.shape[2]
    j0, j1, i0, i1 = box
    nb, nint = RX.shape[0], j1 - j0
    h_dry = P.h_dry
    for blk in prange(nb):
        ja, jb = j0 + blk * nint // nb, j0 + (blk + 1) * nint // nb
        if jb <= ja:
            continue
        rx, fx, ry, fy = RX[blk], FX[blk], RY[blk], FY[blk]
        if not ONE_ROW:
            a, b = _clip(_span(EXT, ja - 1, NY), i0, i1)
            _row_y(W, bty, ja - 1, NX, ng, ry[0], order, lim, h_dry, a, b)
            _row_y(W, bty, ja, NX, ng, ry[1], order, lim, h_dry, a, b)
            _faces_y(W, rest, ja - 1, NX, ng, ry[0], ry[1], fy[0], h_dry, P, a, b)
        for j in range(ja, jb):
            c = (j - ja + 1) % 2                           # slot of row j
            lo, hi = (j - ja) % 2, (j - ja + 1) % 2        # faces j - 1/2 and j + 1/2
            if not ONE_ROW:
                nx_ = (j - ja) % 2                         # slot of row j + 1
                a, b = _clip(_span(EXT, j, NY), i0, i1)
                _row_y(W, bty, j + 1, NX, ng, ry[nx_], order, lim, h_dry, a, b)
                _faces_y(W, rest, j, NX, ng, ry[c], ry[nx_], fy[hi], h_dry, P, a, b)
            a, b = _clip(_span(EXT, j - 1, NY), i0, i1)     # rows j - 3 .. j + 2
            _row_x(U, U0, Uout, W, btx, rest, j, NX, ng, i0, i1, rx, fx, ry[c], fy[lo],
                   fy[hi], c0, c1, lamx, lamy, order, lim, h_dry, P, a, b)


class StageWork:
    """Work arrays of :func:`stage` for nb row blocks (allocated once per solve); one row
    (NY = 1: a 1D run) has no y-face work (RY, FY of one cell, never read)."""

    def __init__(self, NY, NX, nb):
        ny = NX if NY > 1 else 1
        self.W = np.zeros((NY, NX, NV))
        self.RX = np.zeros((nb, NX, 2, NRC))
        self.FX = np.zeros((nb, NX + 1, NF))
        self.RY = np.zeros((nb, 2, ny, 2, NRC))
        self.FY = np.zeros((nb, 2, ny, NF))
        self.EXT = np.zeros((NY, 2), dtype=np.int64)

    def args(self):
        return self.RX, self.FX, self.RY, self.FY, self.EXT


# The one-row twins of a 1D run (jit.serial: made after the last kernel of this module).
stage_row = serial(stage, one_row=True)
primitives_row = serial(primitives, one_row=True)


@kernel(inline="always")   # compiled into its caller (timeloop1d.transport)
def stage1(U, U0, Uout, bt, rest, work, c0, c1, lam, ng, order, lim, P):
    """:func:`stage` on a 1D state U (NV_1D, N) as one row of cells: Uout = c0 U0 + c1
    (U + lam D) on the interior (lam = dt/dx), ghosts of U filled; bt, rest (N,); work:
    StageWork(1, N, 1).args() with its W first."""
    W, RX, FX, RY, FY, EXT = work
    N = U.shape[1]
    box = (np.int64(0), np.int64(1), ng, N - ng)
    U3 = U.reshape(U.shape[0], 1, N)
    bt2 = bt.reshape(1, N)
    primitives_row(U3, W, P.h_dry, EXT, (np.int64(0), np.int64(1), np.int64(0), N))
    stage_row(U3, U0.reshape(U.shape[0], 1, N), Uout.reshape(U.shape[0], 1, N), W, bt2,
              bt2, rest.reshape(1, N), RX, FX, RY, FY, EXT, c0, c1, lam, 0.0, ng, order,
              lim, P, box)
