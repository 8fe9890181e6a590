"""Reductions of the 1D solver: CFL speed, clean-up, integrals, running maxima,
hyperbolicity check (docs/numerics.md §4, §7, §8)."""
import math

import numpy as np

from dilaflow.jit import kernel
from dilaflow.model.energy import energy_density
from dilaflow.numerics.transport.muscl import layer_velocities
from dilaflow.numerics.transport.flux import external_depth

GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)


@kernel
def wave_speed_bound(U, ng, P):
    """max over interior cells of max(|v|, |u_f|) + sqrt(g' (h_m + h_f^+)) (wet layers;
    u_f = u where h_f < 0: docs/numerics.md §4, §13)."""
    N = U.shape[1]
    smax = 0.0
    for i in range(ng, N - ng):
        m, n, hf = U[0, i], U[1, i], U[2, i]
        v, _, uf = layer_velocities(m, n, hf, U[3, i], U[4, i], U[5, i], P.h_dry)
        smax = max(smax, max(abs(v), abs(uf)) + math.sqrt(P.g_n * external_depth(m, n, hf)))
    return smax


@kernel(inline="always")
def _snap(x, tol):
    """(x, worst): a round-off negative x in [-tol, 0) -> 0; worst = x if x < -tol else 0."""
    if x < 0.0:
        if x >= -tol:
            return 0.0, 0.0
        return x, x
    return x, 0.0


@kernel(inline="always")
def clean_cell(U, j, i, nd, h_dry, tol, slave_pore):
    """Clean-up of one cell of U (3 + 3 nd, NY, NX), the one rule of 1D (NY = 1, nd = 1)
    and 2D: round-off negatives in [-tol, 0) of m, n and of the pore fluid
    n_a = n + min(h_f, 0) -> 0 (h_f may be negative down to -n: an unsaturated column,
    docs/model.md §11; h_f = -n is a dry one); momenta of a mixture thinner than h_dry -> 0,
    of an upper fluid in (0, h_dry] -> 0 (h_f <= 0: that row is the missing fluid's share of
    the pore momentum and is kept); slave_pore (rho_f = 0, limit 4: the pore volume has no
    momentum): u = v per component, n u = n v, and h_f u_f = h_f v where h_f < 0 (the pore
    momentum is the sum of both rows there, cells.pore_fluid). Returns the most negative
    of m, n, n_a left."""
    m, wm = _snap(U[0, j, i], tol)
    n, wn = _snap(U[1, j, i], tol)
    U[0, j, i], U[1, j, i] = m, n
    hf = U[2, j, i]
    wa = 0.0
    if hf < 0.0:
        na, wa = _snap(n + hf, tol)
        U[2, j, i] = na - n if na == 0.0 else hf
    if m + n <= h_dry:
        for a in range(nd):
            U[3 + 3 * a, j, i] = 0.0
            U[4 + 3 * a, j, i] = 0.0
    if 0.0 <= U[2, j, i] <= h_dry:
        for a in range(nd):
            U[5 + 3 * a, j, i] = 0.0
    if slave_pore and m > 0.0:
        hf = U[2, j, i]
        for a in range(nd):
            U[4 + 3 * a, j, i] = n * U[3 + 3 * a, j, i] / m
            if hf < 0.0:                   # the pore momentum is n u + h_f u_f: u = v
                U[5 + 3 * a, j, i] = hf * U[3 + 3 * a, j, i] / m
    return min(wm, wn, wa)


@kernel
def clean_up(U, ng, h_dry, tol, slave_pore):
    """clean_cell on every interior cell of a 1D state U (6, N); returns the most negative
    thickness left (< -tol means positivity was lost)."""
    N = U.shape[1]
    U3 = U.reshape(6, 1, N)
    worst = 0.0
    for i in range(ng, N - ng):
        worst = min(worst, clean_cell(U3, 0, i, 1, h_dry, tol, slave_pore))
    return worst


@kernel
def release(used, rest, ng):
    """Cells flagged at rest in ``used`` whose grains move after the source step
    (rest == 0): unflag them in ``used``; returns how many."""
    count = 0
    for i in range(ng, used.shape[0] - ng):
        if used[i] == 1 and rest[i] == 0:
            used[i] = 0
            count += 1
    return count


@kernel
def is_finite(U, ng):
    """Index of the first interior cell holding a NaN/inf, -1 if none."""
    N = U.shape[1]
    for i in range(ng, N - ng):
        for row in range(6):
            if not np.isfinite(U[row, i]):
                return i
    return -1


@kernel
def integrals(U, b, x, diag, ng, dx, P):
    """(energy, dissipation, solid volume, fluid volume) integrated over the interior
    (fluid volume n + h_f = n_a + h_f^+, docs/model.md §11.1)."""
    N = U.shape[1]
    E, R, sv, fv = 0.0, 0.0, 0.0, 0.0
    for i in range(ng, N - ng):
        m, n, hf = U[0, i], U[1, i], U[2, i]
        h = m + n
        v, u, uf = layer_velocities(m, n, hf, U[3, i], U[4, i], U[5, i], P.h_dry)
        phi = m / h if h > 0.0 else 0.0
        E += energy_density(phi, h, hf, v, u, uf, b[i], x[i], P)
        R += diag[4, i]
        sv += m
        fv += n + hf
    return E * dx, R * dx, sv * dx, fv * dx


@kernel
def total_dissipation(diag, ng, dx):
    """R integrated over the interior (diag row 4), W per unit width."""
    N = diag.shape[1]
    R = 0.0
    for i in range(ng, N - ng):
        R += diag[4, i]
    return R * dx


@kernel
def update_maxima(U, diag, t, ng, h_thr, P, hm_max, hf_max, sp_max, pe_max, pe_min, arrival):
    """Running maxima per interior cell (arrays of length nx); arrival: first t with
    h_m > h_thr (NaN before)."""
    N = U.shape[1]
    for i in range(ng, N - ng):
        j = i - ng
        m, n = U[0, i], U[1, i]
        v, _, _ = layer_velocities(m, n, U[2, i], U[3, i], U[4, i], U[5, i], P.h_dry)
        hm_max[j] = max(hm_max[j], m + n)
        hf_max[j] = max(hf_max[j], U[2, i])
        sp_max[j] = max(sp_max[j], abs(v))
        pe_max[j] = max(pe_max[j], diag[1, i])
        pe_min[j] = min(pe_min[j], diag[1, i])
        if m + n > h_thr and np.isnan(arrival[j]):
            arrival[j] = t


@kernel
def _quartic(lam, u1, c1, u2, c2):
    a = lam - u1
    b = lam - u2
    return (a * a - c1 * c1) * (b * b - c2 * c2)


@kernel
def _middle_two(x0, x1, x2, x3):
    """2nd and 3rd smallest of four finite numbers (np.sort's, without an array)."""
    lo1, hi1 = min(x0, x1), max(x0, x1)
    lo2, hi2 = min(x2, x3), max(x2, x3)
    p, q = max(lo1, lo2), min(hi1, hi2)
    return min(p, q), max(p, q)


@kernel
def two_layer_hyperbolic(h1, u1, h2, u2, r, g):
    """Are the four eigenvalues of the two-layer system real? Characteristic polynomial
    ((l-u1)^2 - g h1)((l-u2)^2 - g h2) = r g^2 h1 h2 (layer 1 the upper fluid): the product
    f1 f2 is positive between its 2nd and 3rd roots, and the inner pair is real iff its
    maximum there reaches C = r g^2 h1 h2 (golden-section search, f1 f2 unimodal there)."""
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


@kernel
def hyperbolicity_check(U, ng, P):
    """(count, worst cell, worst |v - u_f| / sqrt(g' (h_m + h_f))) of the interior cells where
    the fluid-over-mixture two-layer system (mixture density rho_s phi + rho_f (1 - phi),
    the drag-equilibrium system of limit 3) has complex eigenvalues."""
    N = U.shape[1]
    count, worst, wval = 0, -1, 0.0
    for i in range(ng, N - ng):
        m, n, hf = U[0, i], U[1, i], U[2, i]
        h = m + n
        if h <= P.h_dry or hf <= P.h_dry or P.rho_f <= 0.0:
            continue
        v, _, uf = layer_velocities(m, n, hf, U[3, i], U[4, i], U[5, i], P.h_dry)
        r = P.rho_f / (P.rho_s * m / h + P.rho_f * n / h)
        if not two_layer_hyperbolic(hf, uf, h, v, r, P.g_n):
            count += 1
            val = abs(v - uf) / math.sqrt(P.g_n * (h + hf))
            if val > wval:
                worst, wval = i, val
    return count, worst, wval


@kernel
def primitive_rows(U, ng, h_dry, out):
    """out (6, nx) = h_m, h_f, phi, v, u, u_f of the interior (dry layers: phi = 0, velocity 0;
    u_f = u where h_f < 0)."""
    N = U.shape[1]
    for i in range(ng, N - ng):
        j = i - ng
        m, n, hf = U[0, i], U[1, i], U[2, i]
        h = m + n
        v, u, uf = layer_velocities(m, n, hf, U[3, i], U[4, i], U[5, i], h_dry)
        out[0, j] = h
        out[1, j] = hf
        out[2, j] = m / h if h > h_dry else 0.0
        out[3, j] = v
        out[4, j] = u
        out[5, j] = uf
