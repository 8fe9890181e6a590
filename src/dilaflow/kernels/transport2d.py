"""Explicit transport of the 2D two-layer system (docs/numerics2d.md §2-§3).

State U (9, NY, NX), volumetric momenta (MODEL.md §1), NG ghost cells per side:
    0 m, 1 n, 2 h_f, 3 m v_x, 4 n u_x, 5 h_f u_f_x, 6 m v_y, 7 n u_y, 8 h_f u_f_y.

Unsplit finite volumes: each grid line (a row for the x-fluxes, a column for the y-fluxes)
is gathered into a "line" buffer (9, N) whose rows 3-5 hold the momenta *normal* to the
faces and rows 6-8 the tangential ones; the 1D kernels (muscl1d.primitives/reconstruct,
transport1d.interface_flux/cell_source) act on rows 0-5 unchanged, so the normal fluxes are
exactly the 1D fluxes (hydrostatic reconstruction per direction, grains-at-rest rule per
interface). The tangential momenta are passively upwinded with the mass flux of their
phase (m v_t with F_m, n u_t with F_n, h_f u_f_t with F_hf) at MUSCL-reconstructed
tangential velocities (minmod, zero slope next to a dry neighbour, as 1D velocities).
The increments of the x- and y-lines are stored separately and combined in
:func:`update`: U_out = c0 U0 + c1 (U + dt/dx Dx + dt/dy Dy) (SSP-RK2 stage).
"""
import math

import numpy as np
from numba import njit, prange

from .muscl1d import (R_BT, R_ZETA, R_ETA, R_PHI, W_HM, W_HF, W_PHI, LIM_MINMOD,
                      cell_velocities, limited_slope)
from .transport1d import cell_source, compute_fluxes

NV = 9
PERM_X = (0, 1, 2, 3, 4, 5, 6, 7, 8)   # line row -> state row (x-lines)
PERM_Y = (0, 1, 2, 6, 7, 8, 3, 4, 5)   # y-lines: normal = y momenta


class LineWork:
    """Per-line work arrays of one sweep direction, allocated once per solve."""

    def __init__(self, nlines, N):
        from .muscl1d import NW, NR
        self.L = np.zeros((nlines, NV, N))
        self.bt = np.zeros((nlines, N))
        self.rest = np.zeros((nlines, N), dtype=np.int8)
        self.W = np.zeros((nlines, NW, N))
        self.Rm = np.zeros((nlines, NR, N))
        self.Rp = np.zeros((nlines, NR, N))
        self.FL = np.zeros((nlines, NV, N))
        self.FR = np.zeros((nlines, NV, N))
        self.Tm = np.zeros((nlines, 3, N))
        self.Tp = np.zeros((nlines, 3, N))
        self.S = np.zeros((nlines, 3, N))     # tangential cell velocities

    def args(self):
        return (self.L, self.bt, self.rest, self.W, self.Rm, self.Rp, self.FL, self.FR,
                self.Tm, self.Tp, self.S)


@njit(cache=True)
def tangential_cells(L, T, h_dry):
    """Cell tangential velocities (v_t, u_t, u_f_t) into row 0-2 of T (as 1D velocities)."""
    for i in range(L.shape[1]):
        v, u = cell_velocities(L[0, i], L[1, i], L[6, i], L[7, i], h_dry)
        T[0, i] = v
        T[1, i] = u
        T[2, i] = L[8, i] / L[2, i] if L[2, i] > h_dry else 0.0


@njit(cache=True)
def tangential_reconstruct(W, Tc, Tm, Tp, order, h_dry):
    """Tm/Tp of the tangential velocities from the cell values Tc (in Tm on entry is fine):
    minmod, zero slope next to a dry neighbour of that layer; order 1: cell values."""
    N = W.shape[1]
    for i in range(1, N - 1):
        for r in range(3):
            wrow = W_HF if r == 2 else W_HM
            s = 0.0
            if order == 2 and (W[wrow, i - 1] > h_dry and W[wrow, i] > h_dry
                               and W[wrow, i + 1] > h_dry):
                s = limited_slope(Tc[r, i] - Tc[r, i - 1], Tc[r, i + 1] - Tc[r, i],
                                  LIM_MINMOD)
            Tm[r, i] = Tc[r, i] - 0.5 * s
            Tp[r, i] = Tc[r, i] + 0.5 * s


@njit(cache=True)
def tangential_flux(FL, FR, Tm, Tp, k):
    """Upwinded tangential momentum fluxes (rows 6-8) at interface k from the mass fluxes."""
    for r in range(3):
        f = FL[r, k]
        w = Tp[r, k - 1] if f > 0.0 else Tm[r, k]
        FL[6 + r, k] = f * w
        FR[6 + r, k] = f * w


@njit(cache=True)
def line_increment(L, bt, rest, W, Rm, Rp, FL, FR, Tm, Tp, S, ng, order, lim, P):
    """Fluxes of one gathered line (transport1d.compute_fluxes on rows 0-5, then the
    tangential rows); the increment du = -(F_{i+1/2} - F_{i-1/2}) + S_i (as
    transport1d.euler_stage) is left in FL[:, i] for the interior cells."""
    N = L.shape[1]
    compute_fluxes(L, bt, W, Rm, Rp, FL, FR, rest, ng, order, lim, P)
    tangential_cells(L, S, P.h_dry)
    tangential_reconstruct(W, S, Tm, Tp, order, P.h_dry)
    for k in range(ng, N - ng + 1):
        tangential_flux(FL, FR, Tm, Tp, k)
    for i in range(ng, N - ng):                 # in place: FL[:, i] is no longer needed
        s_mv, s_nu, s_q = 0.0, 0.0, 0.0
        if order == 2:
            s_mv, s_nu, s_q = cell_source(Rm[R_BT, i], Rm[R_ZETA, i], Rm[R_ETA, i],
                                          Rm[R_PHI, i], Rp[R_BT, i], Rp[R_ZETA, i],
                                          Rp[R_ETA, i], Rp[R_PHI, i], W[W_PHI, i], P)
        for row in range(NV):
            du = -(FL[row, i + 1] - FR[row, i])
            if row == 3:
                du += s_mv
            elif row == 4:
                du += s_nu
            elif row == 5:
                du += s_q
            FL[row, i] = du
    return 0.0


@njit(cache=True)
def _gather_row(U, bt2, rest2, j, L, bt, rest):
    for r in range(NV):
        for i in range(U.shape[2]):
            L[r, i] = U[r, j, i]
    for i in range(U.shape[2]):
        bt[i] = bt2[j, i]
        rest[i] = rest2[j, i]


@njit(cache=True)
def _gather_col(U, bt2, rest2, i, L, bt, rest, perm):
    for r in range(NV):
        pr = perm[r]
        for j in range(U.shape[1]):
            L[r, j] = U[pr, j, i]
    for j in range(U.shape[1]):
        bt[j] = bt2[i, j]
        rest[j] = rest2[j, i]


@njit(cache=True, parallel=True)
def sweep_x(U, btx, rest2, L, bt, rl, W, Rm, Rp, FL, FR, Tm, Tp, S, D, ng, order, lim, P):
    """x-fluxes of every interior row j: D[:, j, i] = du of the x-line (per dx)."""
    NY, NX = U.shape[1], U.shape[2]
    for k in prange(NY - 2 * ng):
        j = ng + k
        _gather_row(U, btx, rest2, j, L[k], bt[k], rl[k])
        line_increment(L[k], bt[k], rl[k], W[k], Rm[k], Rp[k], FL[k], FR[k], Tm[k], Tp[k],
                       S[k], ng, order, lim, P)
        for r in range(NV):
            for i in range(ng, NX - ng):
                D[r, j, i] = FL[k, r, i]


@njit(cache=True, parallel=True)
def sweep_y(U, bty, rest2, L, bt, rl, W, Rm, Rp, FL, FR, Tm, Tp, S, D, ng, order, lim, P):
    """y-fluxes of every interior column i (line rows permuted: normal = y momenta)."""
    NY, NX = U.shape[1], U.shape[2]
    perm = np.array(PERM_Y)
    for k in prange(NX - 2 * ng):
        i = ng + k
        _gather_col(U, bty, rest2, i, L[k], bt[k], rl[k], perm)
        line_increment(L[k], bt[k], rl[k], W[k], Rm[k], Rp[k], FL[k], FR[k], Tm[k], Tp[k],
                       S[k], ng, order, lim, P)
        for r in range(NV):
            pr = perm[r]
            for j in range(ng, NY - ng):
                D[pr, j, i] = FL[k, r, j]


@njit(cache=True, parallel=True)
def update(U, U0, Uout, Dx, Dy, c0, c1, lamx, lamy, ng):
    """Uout = c0 U0 + c1 (U + lamx Dx + lamy Dy) on the interior (SSP-RK2 stage)."""
    NY, NX = U.shape[1], U.shape[2]
    for j in prange(ng, NY - ng):
        for r in range(NV):
            for i in range(ng, NX - ng):
                Uout[r, j, i] = c0 * U0[r, j, i] + c1 * (U[r, j, i] + lamx * Dx[r, j, i]
                                                        + lamy * Dy[r, j, i])


@njit(cache=True, parallel=True)
def wave_speeds(U, ng, P):
    """(s_x, s_y): max over interior cells of max(|v_d|, |u_f_d|) + sqrt(g' (h_m + h_f)),
    d = x, y (diagnostics1d.wave_speed_bound per direction)."""
    NY, NX = U.shape[1], U.shape[2]
    sx = np.zeros(NY)
    sy = np.zeros(NY)
    for j in prange(ng, NY - ng):
        for i in range(ng, NX - ng):
            m, n, hf = U[0, j, i], U[1, j, i], U[2, j, i]
            c = math.sqrt(P.g_n * max(m + n + hf, 0.0))
            vx, _ = cell_velocities(m, n, U[3, j, i], U[4, j, i], P.h_dry)
            vy, _ = cell_velocities(m, n, U[6, j, i], U[7, j, i], P.h_dry)
            ufx = U[5, j, i] / hf if hf > P.h_dry else 0.0
            ufy = U[8, j, i] / hf if hf > P.h_dry else 0.0
            sx[j] = max(sx[j], max(abs(vx), abs(ufx)) + c)
            sy[j] = max(sy[j], max(abs(vy), abs(ufy)) + c)
    return sx.max(), sy.max()
