"""The hyperbolicity criterion of the fluid-over-mixture two-layer system, pointwise, and
its check of every cell of a state, one code for 1D and 2D (docs/numerics.md §8)."""
import math

import numpy as np
from numba import prange

from dilaflow.jit import kernel, serial
from dilaflow.numerics.sources.cells import ONE_ROW, whole_box, within
from dilaflow.numerics.state import ROW_HF, ROW_M, ROW_N
from dilaflow.numerics.transport.muscl import velocities

GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)


@kernel(forceinline=True)
def _quartic(lam, u1, c1, u2, c2):
    a = lam - u1
    b = lam - u2
    return (a * a - c1 * c1) * (b * b - c2 * c2)


@kernel(forceinline=True)
def _middle_two(x0, x1, x2, x3):
    """2nd and 3rd smallest of four finite numbers (np.sort's, without an array)."""
    lo1, hi1 = min(x0, x1), max(x0, x1)
    lo2, hi2 = min(x2, x3), max(x2, x3)
    p, q = max(lo1, lo2), min(hi1, hi2)
    return min(p, q), max(p, q)


@kernel
def two_layer_hyperbolic(h1, u1, h2, u2, r, g):
    """Are the four eigenvalues of the two-layer system real (layer 1 the upper fluid)?
    The golden-section test of docs/numerics.md §8 against C = r g^2 h1 h2."""
    c1, c2 = math.sqrt(g * h1), math.sqrt(g * h2)
    C = r * g * g * h1 * h2
    a, b = _middle_two(u1 - c1, u1 + c1, u2 - c2, u2 + c2)
    if _quartic(0.5 * (a + b), u1, c1, u2, c2) >= C:
        return True
    x1 = b - GOLDEN * (b - a)
    x2 = a + GOLDEN * (b - a)
    f1, f2 = _quartic(x1, u1, c1, u2, c2), _quartic(x2, u1, c1, u2, c2)
    for _ in range(60):
        if f1 >= C or f2 >= C:
            return True
        if f1 < f2:
            a, x1, f1 = x1, x2, f2
            x2 = a + GOLDEN * (b - a)
            f2 = _quartic(x2, u1, c1, u2, c2)
        else:
            b, x2, f2 = x2, x1, f1
            x1 = b - GOLDEN * (b - a)
            f1 = _quartic(x1, u1, c1, u2, c2)
    return max(f1, f2) >= C * (1.0 - 1e-10)


@kernel(parallel=True)
def hyperbolicity_cells(U, ng, P):
    """(count, j, i, worst |u_f - v| / sqrt(g' (h_m + h_f))) of the interior cells where
    the fluid-over-mixture two-layer system (limit 3, docs/numerics.md §8) has complex
    eigenvalues along the relative velocity u_f - v (the worst direction; in one row the
    velocities themselves). The worst is the first in row-major order."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(whole_box(U), ng, ng, NY, NX)
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        count, wi, wval = _hyperbolicity_row(U, j0, i0, i1, P)   # wi = -1 where wval = 0
        return count, (j0 if wval > 0.0 else -1), wi, wval
    cnt = np.zeros(NY, dtype=np.int64)
    wis = np.full(NY, -1, dtype=np.int64)
    wvals = np.zeros(NY)
    for j in prange(j0, j1):
        cnt[j], wis[j], wvals[j] = _hyperbolicity_row(U, j, i0, i1, P)
    count, wj, wi, wval = 0, -1, -1, 0.0
    for j in range(j0, j1):
        count += cnt[j]
        if wvals[j] > wval:
            wj, wi, wval = j, wis[j], wvals[j]
    return count, wj, wi, wval


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of
def _hyperbolicity_row(U, j, i0, i1, P):   # hyperbolicity_cells
    """(count, first worst column (-1: none), worst ratio) of hyperbolicity_cells over row
    j, columns i0 .. i1 - 1."""
    cnt, wi, wval = 0, -1, 0.0
    for i in range(i0, i1):
        m, n, hf = U[ROW_M, j, i], U[ROW_N, j, i], U[ROW_HF, j, i]
        h = m + n
        if h <= P.h_dry or hf <= P.h_dry or P.rho_f <= 0.0:
            continue
        vx, _, ufx = velocities(U, j, i, 0, P.h_dry)
        r = P.rho_f / (P.rho_s * m / h + P.rho_f * n / h)
        if ONE_ROW:
            du = abs(vx - ufx)
            ok = two_layer_hyperbolic(hf, ufx, h, vx, r, P.g_n)
        else:
            vy, _, ufy = velocities(U, j, i, 1, P.h_dry)
            du = math.hypot(ufx - vx, ufy - vy)
            ok = two_layer_hyperbolic(hf, du, h, 0.0, r, P.g_n)
        if not ok:
            cnt += 1
            val = du / math.sqrt(P.g_n * (h + hf))
            if val > wval:
                wi, wval = i, val
    return cnt, wi, wval


hyperbolicity_row = serial(hyperbolicity_cells, one_row=True)   # after the last kernel


@kernel(inline="always")
def hyperbolicity_check(U, ng, P):
    """hyperbolicity_cells of a 1D state: (count, worst cell, worst ratio)."""
    count, _, i, val = hyperbolicity_row(U.reshape(U.shape[0], 1, U.shape[1]), ng, P)
    return count, i, val
