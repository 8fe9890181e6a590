"""Reductions of the solvers, one code for 1D and 2D (docs/numerics.md §4, §7;
docs/architecture.md, "One source step, one transport, one set of reductions"): CFL wave
speeds, clean-up, finiteness, integrals, running maxima, output primitives, release of
resting cells, on U (3 + 3 nd, NY, NX) and cell arrays (NY, NX) with ng ghosts per side
(none in y where NY = 1); the 1D entry points at the end call the one-row twins."""
import math

import numpy as np
from numba import prange

from dilaflow.jit import kernel, serial
from dilaflow.model.energy import energy_density
from dilaflow.numerics.sources.cells import ON, ONE_ROW, whole_box, within
from dilaflow.numerics.sources.diagnostics import DIAG_PE_BASE, DIAG_R
from dilaflow.numerics.state import COMP, ROW_HF, ROW_M, ROW_MV, ROW_N, ROW_NU, ROW_QF
from dilaflow.numerics.hyperbolic import hyperbolicity_cells, hyperbolicity_check  # noqa: F401
from dilaflow.numerics.transport.flux import external_depth
from dilaflow.numerics.transport.muscl import velocities
from dilaflow.numerics.uindex import ix


@kernel(forceinline=True)
def _snap(x, tol):
    """(x, worst): a round-off negative x in [-tol, 0) -> 0; worst = x if x < -tol else 0."""
    if x < 0.0:
        if x >= -tol:
            return 0.0, 0.0
        return x, x
    return x, 0.0


@kernel(inline="always")
def clean_cell(U, j, i, nd, h_dry, tol, slave_pore):
    """Clean-up of one cell of U (3 + 3 nd, NY, NX): round-off negatives in [-tol, 0) of
    m, n and of the pore fluid n_a = n + min(h_f, 0) -> 0 (h_f >= -n: an unsaturated
    column, docs/model.md §11); the momenta of a mixture thinner than h_dry -> 0, with the
    row h_f u_f where h_f < 0 (the missing fluid's share of the pore momentum n_a u = n u
    + h_f u_f, cells.pore_fluid), and those of an upper fluid in (0, h_dry]; slave_pore
    (rho_f = 0, limit 4): u = v per component in both rows of the pore momentum. Returns
    the most negative of m, n, n_a left."""
    m, wm = _snap(U[ROW_M, j, i], tol)
    n, wn = _snap(U[ROW_N, j, i], tol)
    U[ROW_M, j, i], U[ROW_N, j, i] = m, n
    hf = U[ROW_HF, j, i]
    wa = 0.0
    if hf < 0.0:
        na, wa = _snap(n + hf, tol)
        U[ROW_HF, j, i] = na - n if na == 0.0 else hf
    if m + n <= h_dry:
        for a in range(nd):
            U[ROW_MV + COMP * a, j, i] = 0.0
            U[ROW_NU + COMP * a, j, i] = 0.0
            if U[ROW_HF, j, i] < 0.0:      # the missing fluid's share of the pore momentum
                U[ROW_QF + COMP * a, j, i] = 0.0
    if 0.0 <= U[ROW_HF, j, i] <= h_dry:
        for a in range(nd):
            U[ROW_QF + COMP * a, j, i] = 0.0
    if slave_pore and m > 0.0:
        hf = U[ROW_HF, j, i]
        for a in range(nd):
            U[ROW_NU + COMP * a, j, i] = n * U[ROW_MV + COMP * a, j, i] / m
            if hf < 0.0:                   # the pore momentum is n u + h_f u_f: u = v
                U[ROW_QF + COMP * a, j, i] = hf * U[ROW_MV + COMP * a, j, i] / m
    return min(wm, wn, wa)


@kernel(parallel=True)
def clean_up_box(U, h_dry, tol, slave_pore, box):
    """clean_cell on the interior box = (j0, j1, i0, i1); returns the most negative
    thickness left (< -tol: positivity was lost; a second clean-up changes nothing)."""
    NY = U.shape[1]
    j0, j1, i0, i1 = box
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        return _clean_row(U, j0, i0, i1, h_dry, tol, slave_pore)
    worst = np.zeros(NY)
    for j in prange(j0, j1):
        worst[j] = _clean_row(U, j, i0, i1, h_dry, tol, slave_pore)
    return worst.min()


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of clean_up_box
def _clean_row(U, j, i0, i1, h_dry, tol, slave_pore):
    """clean_cell on row j, columns i0 .. i1 - 1; the most negative thickness left (0 if
    none)."""
    worst = 0.0
    for i in range(ix(i0), ix(i1)):
        worst = min(worst, clean_cell(U, j, i, 1 if ONE_ROW else 2, h_dry, tol, slave_pore))
    return worst


@kernel   # serial: little work per call (docs/performance.md, "First run")
def nonfinite_cell(U, ng):
    """(j, i) of the first interior cell (row-major) holding a NaN/inf, (-1, -1) if none."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(whole_box(U), ng, ng, NY, NX)
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        i = _nonfinite_row(U, j0, i0, i1)
        return (j0, i) if i >= 0 else (-1, -1)
    first = np.full(NY, -1, dtype=np.int64)
    for j in prange(j0, j1):
        first[j] = _nonfinite_row(U, j, i0, i1)
    for j in range(j0, j1):
        if first[j] >= 0:
            return j, first[j]
    return -1, -1


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of nonfinite_cell
def _nonfinite_row(U, j, i0, i1):
    """The first column in i0 .. i1 - 1 of row j holding a NaN/inf, -1 if none."""
    for i in range(i0, i1):
        for row in range(U.shape[0]):
            if not np.isfinite(U[row, j, i]):
                return i
    return -1


@kernel(parallel=True)
def wave_speeds(U, ng, P, box):
    """(s_x, s_y): max over the interior cells of box of max(|v_d|, |u_f_d|) + sqrt(g'
    (h_m + h_f^+)), d = x, y (docs/numerics.md §4, §13; s_y = 0 in one row); an empty
    cell's speed is 0, so a box of all the cells that are not empty suffices."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        return _speeds_row(U, j0, i0, i1, P)
    sx = np.zeros(NY)
    sy = np.zeros(NY)
    for j in prange(j0, j1):
        sx[j], sy[j] = _speeds_row(U, j, i0, i1, P)
    return sx.max(), sy.max()


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of wave_speeds
def _speeds_row(U, j, i0, i1, P):
    """(s_x, s_y) of wave_speeds over row j, columns i0 .. i1 - 1 (0 where none)."""
    sx, sy = 0.0, 0.0
    for i in range(ix(i0), ix(i1)):
        c = math.sqrt(P.g_n * external_depth(U[ROW_M, j, i], U[ROW_N, j, i],
                                             U[ROW_HF, j, i]))
        vx, _, ufx = velocities(U, j, i, 0, P.h_dry)
        sx = max(sx, max(abs(vx), abs(ufx)) + c)
        if not ONE_ROW:
            vy, _, ufy = velocities(U, j, i, 1, P.h_dry)
            sy = max(sy, max(abs(vy), abs(ufy)) + c)
    return sx, sy


@kernel
def volume_integrals(U, b2, xg, diag, ng, dx, dy, P):
    """(energy, dissipation, solid volume, fluid volume) over the interior, b2 (NY, NX),
    xg (NX,) (fluid volume n + h_f = n_a + h_f^+, docs/model.md §11.1)."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(whole_box(U), ng, ng, NY, NX)
    E, R, sv, fv = 0.0, 0.0, 0.0, 0.0
    for j in range(j0, j1):
        for i in range(i0, i1):
            m, n, hf = U[ROW_M, j, i], U[ROW_N, j, i], U[ROW_HF, j, i]
            h = m + n
            vx, ux, ufx = velocities(U, j, i, 0, P.h_dry)
            phi = m / h if h > 0.0 else 0.0
            E += energy_density(phi, h, hf, vx, ux, ufx, b2[j, i], xg[i], P)
            if not ONE_ROW:
                vy, uy, ufy = velocities(U, j, i, 1, P.h_dry)
                E += 0.5 * (P.rho_s * m * vy * vy + P.rho_f * n * uy * uy
                            + P.rho_f * hf * ufy * ufy)    # h_f < 0: n + h_f = n_a, u_f = u
            R += diag[DIAG_R, j, i]
            sv += m
            fv += n + hf
    a = dx * dy
    return E * a, R * a, sv * a, fv * a


@kernel(parallel=True)
def update_maxima_box(U, diag, t, ng, h_thr, P, mx, box):
    """Running maxima mx (6, ny, nx): h_m, h_f, |v|, p_e|b max, p_e|b min, arrival time
    (first t with h_m > h_thr, NaN before), on the interior cells of box (ja, jb, ia, ib)
    (outside the box of the last source step the cells are empty and would change
    nothing)."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    gy = ng if NY > 1 else ng - ng   # ghost rows below the interior: none in one row
    for j in prange(j0, j1):
        for i in range(i0, i1):
            a, c = j - gy, i - ng
            h = U[ROW_M, j, i] + U[ROW_N, j, i]
            vx, _, _ = velocities(U, j, i, 0, P.h_dry)
            if ONE_ROW:
                speed = abs(vx)
            else:
                speed = math.hypot(vx, velocities(U, j, i, 1, P.h_dry)[0])
            mx[0, a, c] = max(mx[0, a, c], h)
            mx[1, a, c] = max(mx[1, a, c], U[ROW_HF, j, i])
            mx[2, a, c] = max(mx[2, a, c], speed)
            mx[3, a, c] = max(mx[3, a, c], diag[DIAG_PE_BASE, j, i])
            mx[4, a, c] = min(mx[4, a, c], diag[DIAG_PE_BASE, j, i])
            if h > h_thr and np.isnan(mx[5, a, c]):
                mx[5, a, c] = t


@kernel(parallel=True)
def primitive_fields(U, ng, h_dry, out):
    """out (3 + 3 nd, ny, nx) = h_m, h_f, phi, then v, u, u_f by component (v_x, v_y,
    u_x, u_y, u_f_x, u_f_y in 2D) of the interior (dry layers: phi = 0, velocity 0;
    u_f = u where h_f < 0)."""
    NY, NX = U.shape[1], U.shape[2]
    j0, j1, i0, i1 = within(whole_box(U), ng, ng, NY, NX)
    nd = 1 if ONE_ROW else 2
    for j in prange(j0, j1):
        for i in range(i0, i1):
            a, c = j - j0, i - i0
            m, n = U[ROW_M, j, i], U[ROW_N, j, i]
            h = m + n
            out[0, a, c] = h
            out[1, a, c] = U[ROW_HF, j, i]
            out[2, a, c] = m / h if h > h_dry else 0.0
            for d in range(nd):
                vel = velocities(U, j, i, d, h_dry)
                for k in range(3):
                    out[3 + nd * k + d, a, c] = vel[k]


@kernel(inline="always")
def _whole(A):
    """The box of the whole cell array A (NY, NX), four int64 (cells.whole_box)."""
    return np.int64(0), A.shape[0], np.int64(0), A.shape[1]


@kernel   # serial: little work per call (docs/performance.md, "First run")
def released(used, rest, ng, box, unflag):
    """Interior cells of box flagged at rest in ``used`` whose grains move after the
    source step (rest == 0): how many; unflagged in ``used`` if unflag."""
    NY, NX = used.shape[0], used.shape[1]
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    if ONE_ROW:                      # one row (j0 = 0, j1 = 1): nothing allocated per call
        return _released_row(used, rest, j0, i0, i1, unflag)
    cnt = np.zeros(NY, dtype=np.int64)
    for j in prange(j0, j1):
        cnt[j] = _released_row(used, rest, j, i0, i1, unflag)
    return cnt.sum()


@kernel(_nrt=False)   # no refcounts (numerics/__init__.py): the cell loop of released
def _released_row(used, rest, j, i0, i1, unflag):
    """released on row j, columns i0 .. i1 - 1."""
    cnt = 0
    for i in range(ix(i0), ix(i1)):
        if used[j, i] == 1 and rest[j, i] == 0:
            if unflag:
                used[j, i] = 0
            cnt += 1
    return cnt


@kernel
def release_all(used, rest, ng):
    """Cells flagged at rest in ``used`` whose grains move after the source step
    (rest == 0) are unflagged in ``used``; returns how many."""
    return released(used, rest, ng, _whole(used), ON)   # int64 box, bool: one compile


# The one-row twins (jit.serial: made after the last kernel of this module).
clean_up_row = serial(clean_up_box, one_row=True)
nonfinite_row = serial(nonfinite_cell, one_row=True)
wave_speeds_row = serial(wave_speeds, one_row=True)
integrals_row = serial(volume_integrals, one_row=True)
maxima_row = serial(update_maxima_box, one_row=True)
primitives_row = serial(primitive_fields, one_row=True)
released_row = serial(released, one_row=True)


# 1D entry points: a 1D array (rows, N) as one row of cells (rows, 1, N).
@kernel(inline="always")
def _row(A):
    return A.reshape(A.shape[0], 1, A.shape[1])


@kernel(inline="always")
def wave_speed_bound(U, ng, P):
    """max over the interior cells of a 1D state of max(|v|, |u_f|) + sqrt(g' (h_m +
    h_f^+)) (wave_speeds)."""
    U3 = _row(U)
    return wave_speeds_row(U3, ng, P, whole_box(U3))[0]


@kernel(inline="always")
def clean_up(U, ng, h_dry, tol, slave_pore):
    """clean_cell on every interior cell of a 1D state U (6, N); returns the most negative
    thickness left (< -tol means positivity was lost)."""
    return clean_up_row(_row(U), h_dry, tol, slave_pore,
                        (np.int64(0), np.int64(1), ng, U.shape[1] - ng))


@kernel(inline="always")
def release(used, rest, ng):
    """release_all on the 1D rest flags (N,)."""
    u2 = used.reshape(1, used.shape[0])
    return released_row(u2, rest.reshape(1, rest.shape[0]), ng, _whole(u2), ON)


@kernel(inline="always")
def is_finite(U, ng):
    """Index of the first interior cell of a 1D state holding a NaN/inf, -1 if none."""
    return nonfinite_row(_row(U), ng)[1]


@kernel(inline="always")
def integrals(U, b, x, diag, ng, dx, P):
    """volume_integrals of a 1D state (per unit width)."""
    return integrals_row(_row(U), b.reshape(1, b.shape[0]), x, _row(diag), ng, dx, 1.0, P)


@kernel
def total_dissipation(diag, ng, dx):
    """R (diag row DIAG_R) integrated over the interior of a 1D run, W per unit width."""
    R = 0.0
    for i in range(ng, diag.shape[1] - ng):
        R += diag[DIAG_R, i]
    return R * dx


@kernel(inline="always")
def update_maxima(U, diag, t, ng, h_thr, P, mx):
    """update_maxima_box on every interior cell of a 1D state, mx (6, nx)."""
    U3 = _row(U)
    maxima_row(U3, _row(diag), t, ng, h_thr, P, _row(mx), whole_box(U3))


@kernel(inline="always")
def primitive_rows(U, ng, h_dry, out):
    """out (6, nx) = h_m, h_f, phi, v, u, u_f of the interior of a 1D state."""
    primitives_row(_row(U), ng, h_dry, _row(out))
