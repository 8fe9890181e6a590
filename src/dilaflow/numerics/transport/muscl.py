"""Primitive variables and MUSCL reconstruction for the 1D transport (docs/numerics.md §2).

State rows of U (volumetric momenta): 0 m, 1 n, 2 h_f, 3 m v, 4 n u, 5 h_f u_f (docs/model.md §1).
Cell primitives W (NW, N): rows W_* below; bt is the inclined-frame bed b~ = b - x tan(theta).
Reconstructed interface values Rm (value at x_{i-1/2} seen from cell i) and Rp (at x_{i+1/2}),
shape (NR, N), rows R_*: the surface-type variables bt, zeta = bt + h_m, eta = zeta + h_f are
reconstructed (so a horizontal free surface stays exactly horizontal), thicknesses are their
differences; a cell whose reconstructed thicknesses would be negative falls back to order 1.
An unsaturated cell (h_f < 0, docs/model.md §11) has eta = bt + s, its water table
(s = saturated thickness), below zeta: W_HF is eta - zeta (= h_f where h_f >= 0, s - h_m
< 0 where h_f < 0), and its interface values keep bt <= eta <= zeta (docs/numerics.md §13).
"""
import numpy as np

from dilaflow.jit import kernel
from dilaflow.model.pressure import saturated_thickness
from dilaflow.numerics.sources.cells import pore_fluid

W_HM, W_HF, W_PHI, W_V, W_U, W_UF, W_BT, W_ZETA, W_ETA = 0, 1, 2, 3, 4, 5, 6, 7, 8
NW = 9
R_BT, R_ZETA, R_ETA, R_PHI, R_V, R_U, R_UF = 0, 1, 2, 3, 4, 5, 6
NR = 7
LIM_MINMOD = 0
LIM_MC = 1
EPS_PHASE = 1e-14   # a phase with volume <= EPS_PHASE h_m moves with the other one


@kernel(inline="always")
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


@kernel(inline="always")
def layer_velocities(m, n, hf, q_m, q_n, q_f, h_dry):
    """(v, u, u_f) of a cell from its masses m, n, h_f and momenta q_m = m v, q_n = n u,
    q_f = h_f u_f: the one reading of the state in the transport and the reductions
    (docs/numerics.md §13), its pore fluid that of the source step (cells.pore_fluid).
    h_f >= 0: cell_velocities, u_f = q_f / h_f (0 for an upper fluid thinner than h_dry).
    h_f < 0 (docs/model.md §11.2): the pore fluid n_a = n + h_f has the one velocity
    u = (q_n + q_f) / n_a (its momentum is the sum of both rows) and u_f := u; an absent
    phase (m or n_a <= EPS_PHASE h_m) moves with the other one; a dry mixture has 0."""
    if hf >= 0.0:
        v, u = cell_velocities(m, n, q_m, q_n, h_dry)
        return v, u, (q_f / hf if hf > h_dry else 0.0)
    h = m + n
    if h <= h_dry:
        return 0.0, 0.0, 0.0
    na, qa = pore_fluid(n, hf, q_n, q_f)      # the source step's reading of the pore fluid
    small = EPS_PHASE * h
    if m > small:
        v = q_m / m
        u = qa / na if na > small else v
    else:
        u = qa / na if na > small else 0.0
        v = u
    return v, u, u


@kernel(inline="always")
def water_rise(m, n, hf):
    """eta - zeta of a cell (zeta = bt + h_m the grain top, eta the fluid surface): h_f
    where h_f >= 0; s - h_m = h_f / (1 - phi) in [-h_m, 0) where h_f < 0 (eta = bt + s the
    water table, s = pressure.saturated_thickness, docs/model.md §11.1)."""
    if hf >= 0.0:
        return hf
    h = m + n
    if h <= 0.0:
        return 0.0
    if n + hf <= 0.0:                  # no pore fluid: s = 0 exactly
        return -h
    return saturated_thickness(m / h, h, hf) - h


@kernel(inline="always")
def fluid_surface(bt, h, w):
    """eta = bt + h_m + w of a cell (w = water_rise); an unsaturated column's as bt + (h_m + w),
    bt + s, so that a dry column (s = 0, w = -h_m) has eta = bt exactly: its water table on
    its bed (the reconstruction of a dry column then has no round-off slope of s)."""
    if w >= 0.0:
        return bt + h + w
    return bt + (h + w)


@kernel
def primitives(U, bt, W, h_dry):
    """Fill W from U for every cell (ghosts included)."""
    for i in range(U.shape[1]):
        m, n, hf = U[0, i], U[1, i], U[2, i]
        h = m + n
        v, u, uf = layer_velocities(m, n, hf, U[3, i], U[4, i], U[5, i], h_dry)
        w = water_rise(m, n, hf)
        W[W_HM, i] = h
        W[W_HF, i] = w
        W[W_PHI, i] = m / h if h > 0.0 else 0.0
        W[W_V, i] = v
        W[W_U, i] = u
        W[W_UF, i] = uf
        W[W_BT, i] = bt[i]
        W[W_ZETA, i] = bt[i] + h
        W[W_ETA, i] = fluid_surface(bt[i], h, w)


@kernel(inline="always")
def minmod(a, b):
    if a * b <= 0.0:
        return 0.0
    return a if abs(a) < abs(b) else b


@kernel(inline="always")
def limited_slope(a, b, lim):
    """Limited slope (per cell) from the left and right differences a, b."""
    if lim == LIM_MINMOD or a * b <= 0.0:
        return minmod(a, b)
    s = min(2.0 * abs(a), 2.0 * abs(b), 0.5 * abs(a + b))   # monotonised centred
    return s if a > 0.0 else -s


@kernel(inline="always")
def _slope(wl, wc, wr, lim):
    return limited_slope(wc - wl, wr - wc, lim)


@kernel(inline="always")
def _surf(bl, bc, br, zl, zc, zr, el, ec, er, lim):
    sb = 0.5 * _slope(bl, bc, br, lim)
    sz = 0.5 * _slope(zl, zc, zr, lim)
    se = 0.5 * _slope(el, ec, er, lim)
    bm, bp, zm, zp, em, ep = bc - sb, bc + sb, zc - sz, zc + sz, ec - se, ec + se
    if zm < bm or zp < bp:
        return bc, bc, zc, zc, ec, ec
    if ec >= zc:                          # saturated: an upper fluid >= 0 at both faces
        if em < zm or ep < zp:
            return bc, bc, zc, zc, ec, ec
    elif em < bm or ep < bp or em > zm or ep > zp:   # unsaturated: bt <= eta <= zeta
        return bc, bc, zc, zc, ec, ec
    return bm, bp, zm, zp, em, ep


@kernel
def reconstruct(W, Rm, Rp, order, lim, h_dry):
    """Interface values of cells 1 .. N-2 (the ghosts 0 and N-1 are never needed):
    surface-type variables with the chosen limiter (order 1 fallback against negative
    thicknesses); phi and velocities with minmod, zero slope next to a dry neighbour."""
    N = W.shape[1]
    for i in range(1, N - 1):
        if order == 1:
            for k in range(3):
                Rm[R_BT + k, i] = Rp[R_BT + k, i] = W[W_BT + k, i]
            for k in range(4):
                Rm[R_PHI + k, i] = Rp[R_PHI + k, i] = W[W_PHI + k, i]
            continue
        bm, bp, zm, zp, em, ep = _surf(
            W[W_BT, i - 1], W[W_BT, i], W[W_BT, i + 1], W[W_ZETA, i - 1], W[W_ZETA, i],
            W[W_ZETA, i + 1], W[W_ETA, i - 1], W[W_ETA, i], W[W_ETA, i + 1], lim)
        Rm[R_BT, i], Rp[R_BT, i] = bm, bp
        Rm[R_ZETA, i], Rp[R_ZETA, i] = zm, zp
        Rm[R_ETA, i], Rp[R_ETA, i] = em, ep
        wet_m = W[W_HM, i - 1] > h_dry and W[W_HM, i] > h_dry and W[W_HM, i + 1] > h_dry
        wet_f = W[W_HF, i - 1] > h_dry and W[W_HF, i] > h_dry and W[W_HF, i + 1] > h_dry
        for k in range(4):                    # phi, v, u (mixture), u_f (upper fluid)
            wet = wet_f if k == 3 else wet_m
            c = W[W_PHI + k, i]
            s = 0.5 * minmod(c - W[W_PHI + k, i - 1], W[W_PHI + k, i + 1] - c) if wet else 0.0
            Rm[R_PHI + k, i] = c - s
            Rp[R_PHI + k, i] = c + s


def new_work(N):
    """Work arrays (W, Rm, Rp) for N cells, allocated once per run."""
    return np.zeros((NW, N)), np.zeros((NR, N)), np.zeros((NR, N))
