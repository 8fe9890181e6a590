"""Primitive variables and MUSCL reconstruction for the 1D transport (docs/numerics.md §2).

State rows of U (volumetric momenta): 0 m, 1 n, 2 h_f, 3 m v, 4 n u, 5 h_f u_f (MODEL.md §1).
Cell primitives W (NW, N): rows W_* below; bt is the inclined-frame bed b~ = b - x tan(theta).
Reconstructed interface values Rm (value at x_{i-1/2} seen from cell i) and Rp (at x_{i+1/2}),
shape (NR, N), rows R_*: the surface-type variables bt, zeta = bt + h_m, eta = zeta + h_f are
reconstructed (so a horizontal free surface stays exactly horizontal), thicknesses are their
differences; a cell whose reconstructed thicknesses would be negative falls back to order 1.
"""
import numpy as np
from numba import njit

W_HM, W_HF, W_PHI, W_V, W_U, W_UF, W_BT, W_ZETA, W_ETA = 0, 1, 2, 3, 4, 5, 6, 7, 8
NW = 9
R_BT, R_ZETA, R_ETA, R_PHI, R_V, R_U, R_UF = 0, 1, 2, 3, 4, 5, 6
NR = 7
LIM_MINMOD = 0
LIM_MC = 1
EPS_PHASE = 1e-14   # a phase with volume <= EPS_PHASE h_m moves with the other one


@njit(cache=True)
def cell_velocities(m, n, q_m, q_n, h_dry):
    """(v, u) of a mixture cell; a dry mixture has v = u = 0, an absent phase moves with
    the other one (phi -> 0: the mixture mass moves with u; phi -> 1: u = v)."""
    h = m + n
    if h <= h_dry:
        return 0.0, 0.0
    small = EPS_PHASE * h
    if m > small and n > small:
        return q_m / m, q_n / n
    if m > small:
        return q_m / m, q_m / m
    return q_n / n, q_n / n


@njit(cache=True)
def primitives(U, bt, W, h_dry):
    """Fill W from U for every cell (ghosts included)."""
    for i in range(U.shape[1]):
        m, n, hf = U[0, i], U[1, i], U[2, i]
        h = m + n
        v, u = cell_velocities(m, n, U[3, i], U[4, i], h_dry)
        W[W_HM, i] = h
        W[W_HF, i] = hf
        W[W_PHI, i] = m / h if h > 0.0 else 0.0
        W[W_V, i] = v
        W[W_U, i] = u
        W[W_UF, i] = U[5, i] / hf if hf > h_dry else 0.0
        W[W_BT, i] = bt[i]
        W[W_ZETA, i] = bt[i] + h
        W[W_ETA, i] = bt[i] + h + hf


@njit(cache=True)
def minmod(a, b):
    if a * b <= 0.0:
        return 0.0
    return a if abs(a) < abs(b) else b


@njit(cache=True)
def limited_slope(a, b, lim):
    """Limited slope (per cell) from the left and right differences a, b."""
    if lim == LIM_MINMOD or a * b <= 0.0:
        return minmod(a, b)
    s = min(2.0 * abs(a), 2.0 * abs(b), 0.5 * abs(a + b))   # monotonised centred
    return s if a > 0.0 else -s


@njit(cache=True)
def _slope(W, row, i, lim):
    return limited_slope(W[row, i] - W[row, i - 1], W[row, i + 1] - W[row, i], lim)


@njit(cache=True)
def _first_order_cell(W, Rm, Rp, i):
    Rm[R_BT, i] = Rp[R_BT, i] = W[W_BT, i]
    Rm[R_ZETA, i] = Rp[R_ZETA, i] = W[W_ZETA, i]
    Rm[R_ETA, i] = Rp[R_ETA, i] = W[W_ETA, i]


@njit(cache=True)
def _surfaces(W, Rm, Rp, i, lim):
    """Surface-type variables of cell i; order 1 where a thickness would turn negative."""
    sb = _slope(W, W_BT, i, lim)
    sz = _slope(W, W_ZETA, i, lim)
    se = _slope(W, W_ETA, i, lim)
    Rm[R_BT, i] = W[W_BT, i] - 0.5 * sb
    Rp[R_BT, i] = W[W_BT, i] + 0.5 * sb
    Rm[R_ZETA, i] = W[W_ZETA, i] - 0.5 * sz
    Rp[R_ZETA, i] = W[W_ZETA, i] + 0.5 * sz
    Rm[R_ETA, i] = W[W_ETA, i] - 0.5 * se
    Rp[R_ETA, i] = W[W_ETA, i] + 0.5 * se
    for R in (Rm, Rp):
        if R[R_ZETA, i] < R[R_BT, i] or R[R_ETA, i] < R[R_ZETA, i]:
            _first_order_cell(W, Rm, Rp, i)
            return


@njit(cache=True)
def _wet3(W, row, i, h_dry):
    return W[row, i - 1] > h_dry and W[row, i] > h_dry and W[row, i + 1] > h_dry


@njit(cache=True)
def _bounded(W, Rm, Rp, i, wrow, rrow, wet):
    """phi and velocities: minmod, zero slope next to a dry neighbour of that layer."""
    s = _slope(W, wrow, i, LIM_MINMOD) if wet else 0.0
    Rm[rrow, i] = W[wrow, i] - 0.5 * s
    Rp[rrow, i] = W[wrow, i] + 0.5 * s


@njit(cache=True)
def reconstruct(W, Rm, Rp, order, lim, h_dry):
    """Interface values of cells 1 .. N-2 (the ghosts 0 and N-1 are never needed)."""
    N = W.shape[1]
    for i in range(1, N - 1):
        if order == 1:
            _first_order_cell(W, Rm, Rp, i)
            for wrow, rrow in ((W_PHI, R_PHI), (W_V, R_V), (W_U, R_U), (W_UF, R_UF)):
                Rm[rrow, i] = Rp[rrow, i] = W[wrow, i]
            continue
        _surfaces(W, Rm, Rp, i, lim)
        wet_m = _wet3(W, W_HM, i, h_dry)
        _bounded(W, Rm, Rp, i, W_PHI, R_PHI, wet_m)
        _bounded(W, Rm, Rp, i, W_V, R_V, wet_m)
        _bounded(W, Rm, Rp, i, W_U, R_U, wet_m)
        _bounded(W, Rm, Rp, i, W_UF, R_UF, _wet3(W, W_HF, i, h_dry))


def new_work(N):
    """Work arrays (W, Rm, Rp) for N cells, allocated once per run."""
    return np.zeros((NW, N)), np.zeros((NR, N)), np.zeros((NR, N))
