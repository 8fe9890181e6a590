"""Pore flux, exchange and write-back of the source step (docs/sources.md, steps 6-7):
face pore fluxes G = n_a (u - v) (n_a: cells.pore_fluid), capped (line_layout.
content_capped) and donor-limited so that n_a >= 0, then the fluid momenta and dry cells.
Faces: Q[Q_W, j, i] is the x-face (j, i+1/2), Q[Q_W + 1, j, i] the y-face (j+1/2, i)
(none on one row: cells.ydim).
"""
import numpy as np
from numba import prange

from dilaflow.jit import kernel
from dilaflow.model.phases import one_fluid_velocity
from dilaflow.numerics.sources.line_layout import content_capped
from dilaflow.numerics.sources.cells import (Q_H, Q_V, Q_U, Q_UF, Q_G, Q_W, Q_ACT, Q_ALPHA,
    ghost_end, ghost_ends, line_range, ncomp, one_velocity, pos, within, ydim)
from dilaflow.numerics.state import AXIS_2D, COMP, ROW_HF, ROW_M, ROW_MV, ROW_N, ROW_NU, ROW_QF
from dilaflow.numerics.uindex import ONE, ix


@kernel
def fluid_momenta(n, u, uf, hf, hf2, nu0, dG, P):
    """Pore and upper-fluid momenta (n u, h_f u_f) after the pore flux: nu0 = n u minus the
    flux difference of G u; exchange rho_f (d_x G) u_I upwind on the sign of d_x G; u_f := u
    in a vanishing upper layer (momentum kept); where h_f2 < 0 one pore velocity, the rows
    n u, h_f u of the fluid's momentum (cells.pore_fluid; u_f = u where h_f <= 0 on entry);
    one fluid velocity in the simplified model."""
    uI = uf if dG > 0.0 else u
    nu = nu0 + dG * uI
    hfuf = hf * uf - dG * uI
    if hf2 < 0.0:                                              # unsaturated: u_f := u
        return one_velocity(n, hf2, nu, hfuf, u)
    if hf2 <= P.h_dry:                                         # vanishing upper layer
        up_ = nu / n                                           # u_f := u, momentum kept
        nu += hfuf - hf2 * up_
        hfuf = hf2 * up_
    if one_fluid_velocity(P):                                  # u_f = u (4.33)-(4.34)
        return one_velocity(n, hf2, nu, hfuf, u)
    return nu, hfuf


@kernel
def map_ghosts(Q, ng, GM):
    """First ghosts of every line take the updated velocities of the cell they copy
    (normal component times the ghost-map sign, tangential one unchanged)."""
    for t in range(ghost_ends(Q, ng)):
        axis, src, sgn, jg, ig, js, is_ = ghost_end(Q, GM, ng, t)
        if src < 0:
            continue
        for a in range(2):                           # (y rows of one row: 0)
            s = sgn if a == axis else 1.0
            Q[Q_V + a, jg, ig] = s * Q[Q_V + a, js, is_]
            Q[Q_U + a, jg, ig] = s * Q[Q_U + a, js, is_]
        Q[Q_ACT, jg, ig] = Q[Q_ACT, js, is_]


@kernel
def map_state_ghosts(U, ng, GM):
    """First ghosts of every line := the cell they copy (normal momenta times the sign),
    as diagnostics.diagnostics does before its centred differences."""
    for t in range(ghost_ends(U, ng)):
        axis, src, sgn, jg, ig, js, is_ = ghost_end(U, GM, ng, t)
        if src < 0:
            continue
        for r in range(U.shape[0]):
            normal = AXIS_2D[r] == axis
            U[r, jg, ig] = U[r, js, is_] * (sgn if normal else 1.0)


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _n_a(U, j, i):
    """The pore fluid present n_a = n + min(h_f, 0) of cell (j, i) (cells.pore_fluid)."""
    hf = U[ROW_HF, j, i]
    return U[ROW_N, j, i] + hf if hf < 0.0 else U[ROW_N, j, i]


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _n_source(U, GM, jj, ii, ng):
    """n_a of cell (j, i), or of the cell a mapped first ghost copies."""
    NY, NX = U.shape[1], U.shape[2]
    j, i = np.int64(jj), np.int64(ii)          # (a prange index is unsigned)
    gx = i == ng - 1 or i == NX - ng
    gy = ydim(U) and (j == ng - 1 or j == NY - ng)
    if gx == gy:
        return _n_a(U, j, i)
    axis, line, side = 0, j, 0
    if gx:
        side = 0 if i < ng else 1
    else:
        axis, line, side = 1, i, (0 if j < ng else 1)
    src = int(GM[axis, line, 2 * side])
    l0, nl, _ = line_range(axis, NY, NX, ng)
    if src < 0 or line < l0 or line >= l0 + nl:
        return _n_a(U, j, i)
    js, is_ = pos(axis, line, src)
    return _n_a(U, js, is_)


@kernel(parallel=True)
def face_fluxes(U, Q, ng, GM, box, dt, dx, dy):
    """G = n_a (u - v) per cell (0 where inactive); face means between active cells, capped
    by the thinner side's pore fluid (line_layout.content_capped, as in 1D), on the
    box."""
    NY, NX = U.shape[1], U.shape[2]
    two_d, nd = ydim(U), ncomp(U)
    jlo = ng if two_d else 0                         # the first row of x-faces
    j0, j1, i0, i1 = within(box, 0, 0, NY, NX)
    for j in prange(j0, j1):
        for i in range(i0, i1):
            n = _n_source(U, GM, j, i, ng)
            for a in range(nd):                      # (the y rows of one row stay 0)
                Q[Q_G + a, j, i] = (n * (Q[Q_U + a, j, i] - Q[Q_V + a, j, i])
                                    if Q[Q_ACT, j, i] > 0.0 else 0.0)
                Q[Q_W + a, j, i] = 0.0
            Q[Q_ALPHA, j, i] = 1.0
    lx, ly = dt / dx, dt / dy
    j0, j1, i0, i1 = within(box, ng - 1, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(i0, i1):
            act = Q[Q_ACT, j, i] > 0.0
            if j >= jlo and act and Q[Q_ACT, j, i + 1] > 0.0:
                Q[Q_W, j, i] = content_capped(0.5 * (Q[Q_G, j, i] + Q[Q_G, j, i + 1]),
                                              _n_source(U, GM, j, i, ng),
                                              _n_source(U, GM, j, i + 1, ng), lx)
            if two_d and i >= ng and act and Q[Q_ACT, j + 1, i] > 0.0:
                Q[Q_W + 1, j, i] = content_capped(
                    0.5 * (Q[Q_G + 1, j, i] + Q[Q_G + 1, j + 1, i]),
                    _n_source(U, GM, j, i, ng), _n_source(U, GM, j + 1, i, ng), ly)


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _outflow(Q, j, i, a):
    """Volume leaving cell (j, i) through its two faces of direction a (per unit dt/d)."""
    dj, di = (0, 1) if a == 0 else (1, 0)
    out = 0.0
    if j - dj >= 0 and i - di >= 0:
        out += max(Q[Q_W + a, j, i], 0.0) + max(-Q[Q_W + a, j - dj, i - di], 0.0)
    return out


@kernel(parallel=True)
def limit_faces(U, Q, dx, dy, dt, ng, GM, box):
    """Donor limiter (the outflow at most the fluid n + h_f after dilatancy: n_a >= 0),
    first ghosts from the cell they copy, then face fluxes times the donor's alpha (on
    the box)."""
    NY, NX = U.shape[1], U.shape[2]
    two_d = ydim(U)
    j0, j1, i0, i1 = within(box, ng - 1, ng - 1, NY, NX)
    for j in prange(j0, j1):
        for i in range(i0, i1):
            gx = i < ng or i >= NX - ng
            gy = two_d and (j < ng or j >= NY - ng)
            if gx and gy:
                continue
            out = 0.0 if gy else _outflow(Q, j, i, 0) * (dt / dx)
            if two_d:
                out += 0.0 if gx else _outflow(Q, j, i, 1) * (dt / dy)
            avail = U[ROW_N, j, i] + U[ROW_HF, j, i]        # n + h_f: upper layer, then pores
            if out > avail:
                Q[Q_ALPHA, j, i] = max(avail / out * (1.0 - 1e-14), 0.0)
    for t in range(ghost_ends(U, ng)):
        _, src, _, jg, ig, js, is_ = ghost_end(U, GM, ng, t)
        if src >= 0:
            Q[Q_ALPHA, jg, ig] = Q[Q_ALPHA, js, is_]
    j0, j1, i0, i1 = within(box, ng - 1, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(i0, i1):
            G = Q[Q_W, j, i]
            Q[Q_W, j, i] = G * (Q[Q_ALPHA, j, i] if G > 0.0 else Q[Q_ALPHA, j, i + 1])
            if not two_d:
                continue
            G = Q[Q_W + 1, j, i]
            Q[Q_W + 1, j, i] = G * (Q[Q_ALPHA, j, i] if G > 0.0 else Q[Q_ALPHA, j + 1, i])


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _dry_cell(U, j, i, P):
    """Dry mixture: no grains move, their momentum is kept by the fluid."""
    for a in range(ncomp(U)):
        rmv, rnu, rqf = ROW_MV + COMP * a, ROW_NU + COMP * a, ROW_QF + COMP * a
        M = P.rho_s * U[rmv, j, i] + P.rho_f * U[rnu, j, i]
        U[rmv, j, i] = 0.0
        U[rnu, j, i] = 0.0
        if U[ROW_HF, j, i] > P.h_dry and P.rho_f > 0.0:
            U[rqf, j, i] += M / P.rho_f
        elif U[ROW_HF, j, i] <= P.h_dry:
            U[rqf, j, i] = 0.0


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _pore_momentum(Q, j, i, a, lx, ly):
    """Flux difference of G u_a (upwind u_a) through the four faces of cell (j, i)."""
    u = Q[Q_U + a, j, i]
    Gp, Gm = Q[Q_W, j, i], Q[Q_W, j, i - ONE]
    fx = Gp * (u if Gp > 0.0 else Q[Q_U + a, j, i + ONE]) - Gm * (Q[Q_U + a, j, i - ONE]
                                                              if Gm > 0.0 else u)
    if not ydim(Q):
        return lx * fx, 0.0
    Gp, Gm = Q[Q_W + 1, j, i], Q[Q_W + 1, j - 1, i]
    fy = Gp * (u if Gp > 0.0 else Q[Q_U + a, j + 1, i]) - Gm * (Q[Q_U + a, j - 1, i]
                                                              if Gm > 0.0 else u)
    return lx * fx, ly * fy


@kernel(parallel=True)
def write_back(U, Q, dx, dy, dt, ng, P, box):
    """New state of the interior of the box: pore flux with its momentum, exchange, dry
    cells."""
    NY, NX = U.shape[1], U.shape[2]
    lx, ly = dt / dx, dt / dy
    two_d, nd = ydim(U), ncomp(U)
    j0, j1, i0, i1 = within(box, ng, ng, NY, NX)
    for j in prange(j0, j1):
        for i in range(ix(i0), ix(i1)):
            if Q[Q_H, j, i] <= P.h_dry:
                _dry_cell(U, j, i, P)
                continue
            n, hf = U[ROW_N, j, i], U[ROW_HF, j, i]
            dG = lx * (Q[Q_W, j, i] - Q[Q_W, j, i - ONE])
            if two_d:
                dG += ly * (Q[Q_W + 1, j, i] - Q[Q_W + 1, j - 1, i])
            hf2 = max(hf - dG, -n)                             # (div G) dt; n_a >= 0
            for a in range(nd):
                rmv, rnu, rqf = ROW_MV + COMP * a, ROW_NU + COMP * a, ROW_QF + COMP * a
                u = Q[Q_U + a, j, i]
                uf = Q[Q_UF + a, j, i] if hf >= 0.0 else u     # h_f < 0: u_f := u
                fx, fy = _pore_momentum(Q, j, i, a, lx, ly)
                nu, hfuf = fluid_momenta(n, u, uf, hf, hf2, n * u - fx - fy, dG, P)
                U[rmv, j, i] = U[ROW_M, j, i] * Q[Q_V + a, j, i]
                U[rnu, j, i] = nu
                U[rqf, j, i] = hfuf
            U[ROW_HF, j, i] = hf2
