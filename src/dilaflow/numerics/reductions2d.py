"""Reductions of the 2D solver (numerics/reductions1d per cell, vectors): clean-up, finite
check, integrals, running maxima, output primitives, hyperbolicity check."""
import math

import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.model.energy import energy_density
from dilaflow.numerics.reductions1d import clean_cell, two_layer_hyperbolic
from dilaflow.numerics.transport.muscl import layer_velocities
from dilaflow.numerics.sources.cells import ON, within
from dilaflow.numerics.transport.flux import external_depth
from dilaflow.numerics.uindex import ix


@kernel(parallel=True)
def clean_up2d(U, h_dry, tol, slave_pore, box):
    """reductions1d.clean_cell on the interior box = (j0, j1, i0, i1); returns the most
    negative thickness left. The
    clean-up of a cleaned cell changes nothing (a thickness it leaves negative is below
    -tol, and the caller rejects the state)."""
    NY = U.shape[1]
    j0, j1, i0, i1 = box
    worst = np.zeros(NY)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            worst[j] = min(worst[j], clean_cell(U, j, i, 2, h_dry, tol, slave_pore))
    return worst.min()


@kernel(parallel=True)
def is_finite2d(U, ng):
    """(j, i) of the first interior cell (row-major) holding a NaN/inf, (-1, -1) if none."""
    NY, NX = U.shape[1], U.shape[2]
    first = np.full(NY, -1, dtype=np.int64)
    for j in prange(ng, NY - ng):
        for i in range(ng, NX - ng):
            bad = False
            for row in range(9):
                if not np.isfinite(U[row, j, i]):
                    bad = True
            if bad:
                first[j] = i
                break
    for j in range(ng, NY - ng):
        if first[j] >= 0:
            return j, first[j]
    return -1, -1


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def velocities(U, j, i, h_dry):
    """(v_x, v_y, u_x, u_y, u_f_x, u_f_y) of a cell, as reductions1d (dry layers: 0;
    muscl.layer_velocities: u_f = u where h_f < 0)."""
    m, n, hf = U[0, j, i], U[1, j, i], U[2, j, i]
    vx, ux, ufx = layer_velocities(m, n, hf, U[3, j, i], U[4, j, i], U[5, j, i], h_dry)
    vy, uy, ufy = layer_velocities(m, n, hf, U[6, j, i], U[7, j, i], U[8, j, i], h_dry)
    return vx, vy, ux, uy, ufx, ufy


@kernel
def integrals2d(U, b2, xg, diag, ng, dx, dy, P):
    """(energy, dissipation, solid volume, fluid volume) over the interior (fluid volume
    n + h_f = n_a + h_f^+, docs/model.md §11.1)."""
    NY, NX = U.shape[1], U.shape[2]
    E, R, sv, fv = 0.0, 0.0, 0.0, 0.0
    for j in range(ng, NY - ng):
        for i in range(ng, NX - ng):
            m, n, hf = U[0, j, i], U[1, j, i], U[2, j, i]
            h = m + n
            vx, vy, ux, uy, ufx, ufy = velocities(U, j, i, P.h_dry)
            phi = m / h if h > 0.0 else 0.0
            E += energy_density(phi, h, hf, vx, ux, ufx, b2[j, i], xg[i], P)
            E += 0.5 * (P.rho_s * m * vy * vy + P.rho_f * n * uy * uy
                        + P.rho_f * hf * ufy * ufy)    # h_f < 0: n + h_f = n_a, u_f = u
            R += diag[4, j, i]
            sv += m
            fv += n + hf
    a = dx * dy
    return E * a, R * a, sv * a, fv * a


@kernel(parallel=True)
def update_maxima2d(U, diag, t, ng, h_thr, P, mx, box):
    """Running maxima mx (6, ny, nx): h_m, h_f, |v|, p_e|b max, p_e|b min, arrival time,
    on the interior cells of box (ja, jb, ia, ib): outside the box of the last source
    step (step.source_step2d) the cells are empty with the diag of the empty state,
    and the update there, done at the cell's last pass, would change nothing."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(i0, i1):
            a, c = j - ng, i - ng
            h = U[0, j, i] + U[1, j, i]
            vx, vy, _, _, _, _ = velocities(U, j, i, P.h_dry)
            mx[0, a, c] = max(mx[0, a, c], h)
            mx[1, a, c] = max(mx[1, a, c], U[2, j, i])
            mx[2, a, c] = max(mx[2, a, c], math.hypot(vx, vy))
            mx[3, a, c] = max(mx[3, a, c], diag[1, j, i])
            mx[4, a, c] = min(mx[4, a, c], diag[1, j, i])
            if h > h_thr and np.isnan(mx[5, a, c]):
                mx[5, a, c] = t


@kernel(parallel=True)
def primitive_fields(U, ng, h_dry, out):
    """out (9, ny, nx) = h_m, h_f, phi, v_x, v_y, u_x, u_y, u_f_x, u_f_y of the interior."""
    NY, NX = U.shape[1], U.shape[2]
    for j in prange(ng, NY - ng):
        for i in range(ng, NX - ng):
            a, c = j - ng, i - ng
            m, n = U[0, j, i], U[1, j, i]
            h = m + n
            out[0, a, c] = h
            out[1, a, c] = U[2, j, i]
            out[2, a, c] = m / h if h > h_dry else 0.0
            vel = velocities(U, j, i, h_dry)
            for k in range(6):
                out[3 + k, a, c] = vel[k]


@kernel(parallel=True)
def hyperbolicity_check2d(U, ng, P):
    """reductions1d.hyperbolicity_check along the relative velocity u_f - v (the worst
    direction: the criterion depends on the velocity jump only). (count, j, i, worst):
    the worst is the first in row-major order, as a serial scan finds it."""
    NY, NX = U.shape[1], U.shape[2]
    cnt = np.zeros(NY, dtype=np.int64)
    wis = np.full(NY, -1, dtype=np.int64)
    wvals = np.zeros(NY)
    for j in prange(ng, NY - ng):
        for i in range(ng, NX - ng):
            m, n, hf = U[0, j, i], U[1, j, i], U[2, j, i]
            h = m + n
            if h <= P.h_dry or hf <= P.h_dry or P.rho_f <= 0.0:
                continue
            vx, vy, _, _, ufx, ufy = velocities(U, j, i, P.h_dry)
            du = math.hypot(ufx - vx, ufy - vy)
            r = P.rho_f / (P.rho_s * m / h + P.rho_f * n / h)
            if not two_layer_hyperbolic(hf, du, h, 0.0, r, P.g_n):
                cnt[j] += 1
                val = du / math.sqrt(P.g_n * (h + hf))
                if val > wvals[j]:
                    wis[j], wvals[j] = i, val
    count, wj, wi, wval = 0, -1, -1, 0.0
    for j in range(ng, NY - ng):
        count += cnt[j]
        if wvals[j] > wval:
            wj, wi, wval = j, wis[j], wvals[j]
    return count, wj, wi, wval


@kernel(inline="always")
def _whole(A):
    """The box of the whole 2D array A, four int64 (literal zeros: a compile of its own)."""
    return np.int64(0), A.shape[0], np.int64(0), A.shape[1]


@kernel(parallel=True)
def released(used, rest, ng, box, unflag):
    """Interior cells of box flagged at rest in ``used`` whose grains move after the
    source step (rest == 0): how many; unflagged in ``used`` if unflag."""
    NY, NX = used.shape[0], used.shape[1]
    cnt = np.zeros(NY, dtype=np.int64)
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            if used[j, i] == 1 and rest[j, i] == 0:
                if unflag:
                    used[j, i] = 0
                cnt[j] += 1
    return cnt.sum()


@kernel
def release2d(used, rest, ng):
    """reductions1d.release per cell: cells flagged at rest in ``used`` whose grains move
    after the source step (rest == 0) are unflagged in ``used``; returns how many."""
    return released(used, rest, ng, _whole(used), ON)   # int64 box, bool: one compile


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
