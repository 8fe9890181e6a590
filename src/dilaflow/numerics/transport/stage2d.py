"""Explicit transport of the 2D two-layer system (docs/numerics2d.md §2), fused kernels.

State U (9, NY, NX), volumetric momenta (docs/model.md §1), NG ghost cells per side:
    0 m, 1 n, 2 h_f, 3 m v_x, 4 n u_x, 5 h_f u_f_x, 6 m v_y, 7 n u_y, 8 h_f u_f_y.

Unsplit finite volumes, one SSP-RK2 stage per call of :func:`stage`: a parallel loop over
blocks of rows reads the cell primitives W (:func:`primitives2d`) directly, reconstructs
each cell along x and along y (:func:`recon_cell`, the pointwise form of
muscl.reconstruct: surfaces with the chosen limiter and the order-1 fallback, phi and
velocities with minmod and a zero slope next to a dry neighbour), calls the 1D
stage1d.interface_flux (HLL, hydrostatic reconstruction, grains-at-rest rule) and
stage1d.cell_source per direction, and writes U_out = c0 U0 + c1 (U + dt/dx Dx +
dt/dy Dy) in the same loop. The x-fluxes of a row live in a row buffer; the y-fluxes of
the face below a row are kept from the previous row (one extra face row per block). The
tangential momenta are upwinded with the mass flux of their phase (m v_t with F_m, n u_t
with F_n, h_f u_f_t with F_hf) at the reconstructed tangential velocities (the normal
velocities' rule); the missing fluid's part of F_hf (unsaturated columns, docs/numerics.md
§13) carries u_t upwinded as n u_t. Same operations in the same order as the 1D kernels on a gathered line
(tests/solver2d/test_solver2d_fused.py: the stored line-gather reference, and y-invariant == 1D).
"""
import math

import numpy as np
from numba import int64, prange

from dilaflow.jit import kernel
from dilaflow.numerics.transport.muscl import (_surf, fluid_surface, layer_velocities, minmod,
                                               water_rise)
from dilaflow.numerics.sources.cells import one_velocity, widened_box, within
from dilaflow.numerics.transport.stage1d import (cell_source, external_depth, face_blocking,
    interface_flux)
from dilaflow.numerics.uindex import ONE, ix

NV = 9
NRC = 10            # reconstructed values: bt, zeta, eta, phi, v_n, u_n, uf_n, v_t, u_t, uf_t
NF = 12             # face: F_m, F_n, F_hf, mvL, mvR, nuL, nuR, qL, qR, tangential x3
# W (NY, NX, NV) (primitives2d), W[j, i, :]: 0 h_m, 1 eta - zeta (muscl.water_rise), 2 phi, 3-5 (v_x, u_x, u_f_x),
# 6-8 (v_y, u_y, u_f_y). The work arrays keep a cell's (a face's) values together, the
# cell (face) index before the value index: W[j, i, r], R[k, side, q], F[k, r]
# (about 25 % faster stages than planes of values, W[r, j, i])


@kernel(parallel=True)
def primitives2d(U, W, h_dry, ext, region):
    """Cell primitives of the cells of region = (j0, j1, i0, i1) (ghosts included where
    it holds them), as muscl.primitives per direction; ext[j] = (first, last) column of
    row j of the region with a cell of the region that is not empty (h_m + h_f > 0),
    (NX, -1) where there is none. The other cells of W and rows of ext are left as they
    are.
    stage on a box reads W and ext only within the box widened by STENCIL
    (stage_region), and its result does not change where ext spans only the region's
    part of a row: every cell outside a span it reads is still empty with empty
    neighbours."""
    j0, j1, i0, i1 = region
    for j in prange(j0, j1):
        lo, hi = U.shape[2], -1
        for i in range(ix(i0), ix(i1)):
            m, n, hf = U[0, j, i], U[1, j, i], U[2, j, i]
            h = m + n
            vx, ux, ufx = layer_velocities(m, n, hf, U[3, j, i], U[4, j, i], U[5, j, i],
                                           h_dry)
            vy, uy, ufy = layer_velocities(m, n, hf, U[6, j, i], U[7, j, i], U[8, j, i],
                                           h_dry)
            W[j, i, 0] = h
            W[j, i, 1] = water_rise(m, n, hf)
            W[j, i, 2] = m / h if h > 0.0 else 0.0
            W[j, i, 3], W[j, i, 4] = vx, ux
            W[j, i, 5] = ufx
            W[j, i, 6], W[j, i, 7] = vy, uy
            W[j, i, 8] = ufy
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
    direction a (neighbours (j -/+ dj, i -/+ di)); bt: the b~ of that direction. i, di
    unsigned (numerics/uindex)."""
    jl, il, jr, ir = j - dj, i - di, j + dj, i + di
    on, ot = 3 + 3 * a, 6 - 3 * a
    if order == 1:
        bc = bt[j, i]
        zc = bc + W[j, i, 0]
        R[k, 0, 0] = R[k, 1, 0] = bc
        R[k, 0, 1] = R[k, 1, 1] = zc
        R[k, 0, 2] = R[k, 1, 2] = fluid_surface(bc, W[j, i, 0], W[j, i, 1])
        R[k, 0, 3] = R[k, 1, 3] = W[j, i, 2]
        for q in range(3):
            R[k, 0, 4 + q] = R[k, 1, 4 + q] = W[j, i, on + q]
            R[k, 0, 7 + q] = R[k, 1, 7 + q] = W[j, i, ot + q]
        return
    bl, bc, br = bt[jl, il], bt[j, i], bt[jr, ir]
    hl, hc, hr = W[jl, il, 0], W[j, i, 0], W[jr, ir, 0]
    fl, fc, fr = W[jl, il, 1], W[j, i, 1], W[jr, ir, 1]
    bm, bp, zm, zp, em, ep = _surf(bl, bc, br, bl + hl, bc + hc, br + hr,
                                   fluid_surface(bl, hl, fl), fluid_surface(bc, hc, fc),
                                   fluid_surface(br, hr, fr), lim)
    R[k, 0, 0], R[k, 1, 0] = bm, bp
    R[k, 0, 1], R[k, 1, 1] = zm, zp
    R[k, 0, 2], R[k, 1, 2] = em, ep
    wet_m = hl > h_dry and hc > h_dry and hr > h_dry
    wet_f = fl > h_dry and fc > h_dry and fr > h_dry
    for q in range(7):                     # phi, normal (v, u, uf), tangential (v, u, uf)
        row = 2 if q == 0 else (on + q - 1 if q < 4 else ot + q - 4)
        wet = wet_f if (q == 3 or q == 6) else wet_m
        c = W[j, i, row]
        s = 0.5 * minmod(c - W[jl, il, row], W[jr, ir, row] - c) if wet else 0.0
        R[k, 0, 3 + q] = c - s
        R[k, 1, 3 + q] = c + s


@kernel(inline="always")
def face_flux(W, rest, jA, iA, jB, iB, RA, kA, RB, kB, F, kf, h_dry, P):
    """Fluxes of the face between cell A (upper side values RA[kA, 1, :]) and cell B (lower
    side values RB[kB, 0, :]) into F[kf, :]: stage1d.interface_flux and the upwinded
    tangential fluxes."""
    blocked, dryA, dryB = face_blocking(rest[jA, iA], rest[jB, iB], W[jA, iA, 0],
                                        W[jB, iB, 0], h_dry)
    f = interface_flux(RA[kA, 1, 0], RA[kA, 1, 1], RA[kA, 1, 2], RA[kA, 1, 3], RA[kA, 1, 4],
                       RA[kA, 1, 5], RA[kA, 1, 6], RB[kB, 0, 0], RB[kB, 0, 1], RB[kB, 0, 2],
                       RB[kB, 0, 3], RB[kB, 0, 4], RB[kB, 0, 5], RB[kB, 0, 6], blocked,
                       dryA, dryB, P)
    for r in range(9):
        F[kf, r] = f[r]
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
    between faces Flo[klo, :] and Fhi[khi, :], plus its cell source src (rows 3-5), as
    stage1d.euler_stage."""
    if r < 3:
        return -(Fhi[khi, r] - Flo[klo, r])
    if r >= 6:
        return -(Fhi[khi, 3 + r] - Flo[klo, 3 + r])
    q = 3 + 2 * (r - 3)
    return -(Fhi[khi, q] - Flo[klo, q + 1]) + src[r - 3]


@kernel(inline="always")
def cell_src(R, k, phi, order, P):
    """stage1d.cell_source of the cell with reconstruction R[k, :, :] (0 at order 1)."""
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


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _row_x(W, btx, rest, j, NX, ng, R, F, order, lim, h_dry, P, a, b):
    """Reconstruction along x of row j (cells 1 .. NX-2) and its faces ng .. NX-ng, in
    columns a - 1 .. b + 1 (_span; empty cells with empty x-neighbours and faces between
    empty cells skipped)."""
    for i in range(ix(max(1, a - 1)), ix(max(1, a - 1, min(NX - 1, b + 2)))):
        if empty(W, j, i) and empty(W, j, i - ONE) and empty(W, j, i + ONE):
            continue
        recon_cell(W, btx, j, i, 0, ONE, 0, R, i, order, lim, h_dry)
    for k in range(ix(max(ng, a)), ix(max(ng, a, min(NX - ng + 1, b + 2)))):
        if empty(W, j, k - ONE) and empty(W, j, k):
            zero_face(F, k)
        else:
            face_flux(W, rest, j, k - ONE, j, k, R, k - ONE, R, k, F, k, h_dry, P)


@kernel(inline="always")
def _no_flux(U, U0, Uout, j, i, c0, c1):
    """U_out of a cell with zero fluxes and zero cell sources."""
    for s in range(NV):
        Uout[s, j, i] = c0 * U0[s, j, i] + c1 * U[s, j, i]


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _update_row(U, U0, Uout, W, j, ia, ib, RX, FX, RY, FYlo, FYhi, c0, c1, lamx, lamy,
                order, P, a, b):
    """U_out of row j in columns ia .. ib - 1 (a .. b: _span clipped to them); outside
    a .. b every cell is empty with empty neighbours: U_out = c0 U0 + c1 U there."""
    lo = min(max(ia, a), ib)
    hi = max(min(ib, b + 1), lo)
    for i in range(ix(ia), ix(lo)):
        _no_flux(U, U0, Uout, j, i, c0, c1)
    for i in range(ix(hi), ix(ib)):
        _no_flux(U, U0, Uout, j, i, c0, c1)
    for i in range(ix(lo), ix(hi)):
        e = empty(W, j, i)
        ex = e and empty(W, j, i - ONE) and empty(W, j, i + ONE)     # x-reconstruction skipped
        ey = e and empty(W, j - 1, i) and empty(W, j + 1, i)     # y-reconstruction skipped
        if ex and ey:
            _no_flux(U, U0, Uout, j, i, c0, c1)
            continue
        phi = W[j, i, 2]
        sx = (0.0, 0.0, 0.0) if ex else cell_src(RX, i, phi, order, P)
        sy = (0.0, 0.0, 0.0) if ey else cell_src(RY, i, phi, order, P)
        unsat = U[2, j, i] < 0.0 or (c0 != 0.0 and U0[2, j, i] < 0.0)   # Uout may be U
        for s in range(NV):
            ry = s if s < 3 else (s + 3 if s < 6 else s - 3)   # y-line row of state row s
            dx_ = cell_du(FX, i, FX, i + ONE, s, sx)
            dy_ = cell_du(FYlo, i, FYhi, i, ry, sy)
            Uout[s, j, i] = c0 * U0[s, j, i] + c1 * (U[s, j, i] + lamx * dx_ + lamy * dy_)
        if unsat and Uout[2, j, i] > 0.0:                 # refilled: cells.one_velocity
            for o in (3, 6):
                Uout[o + 1, j, i], Uout[o + 2, j, i] = one_velocity(
                    Uout[1, j, i], Uout[2, j, i], Uout[o + 1, j, i], Uout[o + 2, j, i], 0.0)


@kernel(inline="always")
def _clip(ab, ia, ib):
    """_span (a, b) clipped to the columns ia .. ib - 1 (a no-op on the whole interior:
    every loop of the row kernels already starts at ng and ends at NX - ng)."""
    return max(ab[0], ia), min(ab[1], ib - 1)


@kernel(parallel=True)
def stage(U, U0, Uout, W, btx, bty, rest, RX, FX, RY, FY, EXT, c0, c1, lamx, lamy, ng,
          order, lim, P, box):
    """Uout = c0 U0 + c1 (U + lamx Dx + lamy Dy) on the interior cells of box = (j0, j1,
    i0, i1) (rows j0 .. j1 - 1, columns i0 .. i1 - 1; Uout elsewhere untouched); W =
    primitives2d(U), ghosts of U filled; Uout may be U or U0 (only W is read off the cell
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
        a, b = _clip(_span(EXT, ja - 1, NY), i0, i1)
        _row_y(W, bty, ja - 1, NX, ng, ry[0], order, lim, h_dry, a, b)
        _row_y(W, bty, ja, NX, ng, ry[1], order, lim, h_dry, a, b)
        _faces_y(W, rest, ja - 1, NX, ng, ry[0], ry[1], fy[0], h_dry, P, a, b)
        for j in range(ja, jb):
            c, nx_ = (j - ja + 1) % 2, (j - ja) % 2        # slots of rows j and j + 1
            lo, hi = (j - ja) % 2, (j - ja + 1) % 2        # faces j - 1/2 and j + 1/2
            a, b = _clip(_span(EXT, j, NY), i0, i1)
            _row_y(W, bty, j + 1, NX, ng, ry[nx_], order, lim, h_dry, a, b)
            _faces_y(W, rest, j, NX, ng, ry[c], ry[nx_], fy[hi], h_dry, P, a, b)
            a, b = _clip(_span(EXT, j - 1, NY), i0, i1)     # rows j - 3 .. j + 2
            _row_x(W, btx, rest, j, NX, ng, rx, fx, order, lim, h_dry, P, a, b)
            _update_row(U, U0, Uout, W, j, i0, i1, rx, fx, ry[c], fy[lo], fy[hi], c0, c1,
                        lamx, lamy, order, P, a, b)


class StageWork:
    """Work arrays of :func:`stage` for nb row blocks (allocated once per solve)."""

    def __init__(self, NY, NX, nb):
        self.W = np.zeros((NY, NX, NV))
        self.RX = np.zeros((nb, NX, 2, NRC))
        self.FX = np.zeros((nb, NX + 1, NF))
        self.RY = np.zeros((nb, 2, NX, 2, NRC))
        self.FY = np.zeros((nb, 2, NX, NF))
        self.EXT = np.zeros((NY, 2), dtype=np.int64)

    def args(self):
        return self.RX, self.FX, self.RY, self.FY, self.EXT


@kernel(parallel=True)
def wave_speeds(U, ng, P, box):
    """(s_x, s_y): max over the interior cells of box of max(|v_d|, |u_f_d|) + sqrt(g'
    (h_m + h_f^+)), d = x, y (reductions1d.wave_speed_bound per direction). An empty cell
    has the speed 0: a box that holds every cell that is not empty gives the max over
    the interior."""
    NY, NX = U.shape[1], U.shape[2]
    sx = np.zeros(NY)
    sy = np.zeros(NY)
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            m, n, hf = U[0, j, i], U[1, j, i], U[2, j, i]
            c = math.sqrt(P.g_n * external_depth(m, n, hf))
            vx, _, ufx = layer_velocities(m, n, hf, U[3, j, i], U[4, j, i], U[5, j, i],
                                          P.h_dry)
            vy, _, ufy = layer_velocities(m, n, hf, U[6, j, i], U[7, j, i], U[8, j, i],
                                          P.h_dry)
            sx[j] = max(sx[j], max(abs(vx), abs(ufx)) + c)
            sy[j] = max(sy[j], max(abs(vy), abs(ufy)) + c)
    return sx.max(), sy.max()


@kernel(parallel=True)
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


@kernel(parallel=True)
def copy_box(dst, src, box):
    """dst = src on the box (all rows of the state)."""
    j0, j1, i0, i1 = box
    for j in prange(j0, j1):
        for r in range(dst.shape[0]):
            for i in range(ix(i0), ix(i1)):
                dst[r, j, i] = src[r, j, i]


@kernel(parallel=True)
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


@kernel(parallel=True)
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
