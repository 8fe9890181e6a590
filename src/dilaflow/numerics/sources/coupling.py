"""Interphase coupling of the source step along one line: stage A, the implicit drag +
Model (II) stresses for w = u - v, F = (1 - phi)(d_x Pi + p^e|b d_x b), Pi = h pbar^e
((4.15)/(4.16); drag (4.10b), docs/model.md §5), as the SPD tridiagonal system of the
discrete dissipation potential Psi (Thomas; a periodic line cyclic, Sherman-Morrison), h
the saturated thickness s (row S_H; docs/model.md §11.3-§11.4); the Psi coefficients
(stress_coeffs), the reduced mass mu (reduced_mass). Derivation,
boundaries, stuck cells, stage B: docs/sources.md, steps 4 and 5.
"""
from numba import int64

from dilaflow.jit import kernel
from dilaflow.model import excess_pressure_coeffs
from dilaflow.model.phases import drag_is_rigid
from dilaflow.numerics.sources.line_layout import (S_H, S_PHI, S_V, S_U, S_Q, S_BETA, S_ACT, S_A,
    S_B, S_C, S_PIPHI, S_PBPHI, S_NF, S_STK, S_V2, S_U2, LEFT, RIGHT)
from dilaflow.numerics.state import ROW_M
from dilaflow.numerics.uindex import ONE, ix


@kernel
def stress_coeffs(phi, h, beta, Phi, P):
    """(a, b, c, Pi_Phi, pb_Phi): the Psi coefficients and the Phi-parts of Pi, p^e|b.

    From the affine maps p^e|b = eb0(A, divq) + eb1 Phi, pbar^e = em0(A, divq) + em1 Phi
    (model.pressure): a = d p^e|b/dA, b = d Pi/dA - d p^e|b/d(divq), c = -d Pi/d(divq).
    """
    e0b, e1b, e0m, e1m = excess_pressure_coeffs(phi, h, beta, 0.0, 0.0, P)
    aAb, _, aAm, _ = excess_pressure_coeffs(phi, h, beta, 1.0, 0.0, P)
    aDb, _, aDm, _ = excess_pressure_coeffs(phi, h, beta, 0.0, 1.0, P)
    a = aAb - e0b
    b = h * (aAm - e0m) - (aDb - e0b)
    c = -h * (aDm - e0m)
    return a, b, c, h * (e0m + e1m * Phi), e0b + e1b * Phi


@kernel
def reduced_mass(m, nf, P):
    """mu = rho_s m rho_f nf / (rho_s m + rho_f nf) (0 if either phase is absent)."""
    ms, mf = P.rho_s * m, P.rho_f * nf
    if ms <= 0.0 or mf <= 0.0:
        return 0.0
    return ms * mf / (ms + mf)


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def thomas(lo, di, up, r, x, r2, x2, two):
    """Solve the tridiagonal system (lo: sub, di: diagonal, up: super) in place into x,
    and if two for a second right-hand side r2 into x2 (each bit for bit as alone: the
    same operations; the two back substitutions interleave). di is overwritten. SPD
    systems need no pivoting."""
    n = di.size
    for k in range(1, n):
        f = lo[k] / di[k - 1]
        di[k] -= f * up[k - 1]
        r[k] -= f * r[k - 1]
        if two:
            r2[k] -= f * r2[k - 1]
    x[n - 1] = r[n - 1] / di[n - 1]
    if two:
        x2[n - 1] = r2[n - 1] / di[n - 1]
    for k in range(n - 2, -1, -1):
        x[k] = (r[k] - up[k] * x[k + 1]) / di[k]
        if two:
            x2[k] = (r2[k] - up[k] * x2[k + 1]) / di[k]


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def thomas_lockstep(T, s, G, nn, two):
    """thomas on the G systems of T[s] .. T[s + G - 1] (rows lo, di, up, r, x, r2, x2;
    sizes nn[s + g], 0: none) stepped together: row k of every system, then row k + 1.
    Each system gets the operations of thomas in its order, so it comes out bit for bit
    as solved alone; the G recurrences are independent, so the core overlaps their
    divisions (one system's chain of divisions runs at ~12 ns a row)."""
    nmax = 0
    for g in range(G):
        nmax = max(nmax, nn[s + g])
    for k in range(ONE, ix(nmax)):               # unsigned indices: numerics/uindex
        km = k - ONE
        for g in range(ix(G)):
            c = ix(s) + g
            if k < ix(nn[c]):
                f = T[c, 0, k] / T[c, 1, km]
                T[c, 1, k] -= f * T[c, 2, km]
                T[c, 3, k] -= f * T[c, 3, km]
                if two:
                    T[c, 5, k] -= f * T[c, 5, km]
    for g in range(ix(G)):
        c = ix(s) + g
        if nn[c] > 0:
            n1 = ix(nn[c] - 1)
            T[c, 4, n1] = T[c, 3, n1] / T[c, 1, n1]
            if two:
                T[c, 6, n1] = T[c, 5, n1] / T[c, 1, n1]
    for kk in range(nmax - 2, -1, -1):
        k = ix(kk)
        kp = k + ONE
        for g in range(ix(G)):
            c = ix(s) + g
            if kk < nn[c] - 1:
                T[c, 4, k] = (T[c, 3, k] - T[c, 2, k] * T[c, 4, kp]) / T[c, 1, k]
                if two:
                    T[c, 6, k] = (T[c, 5, k] - T[c, 2, k] * T[c, 6, kp]) / T[c, 1, k]


DRAG_SHARE_RATIO = 4.0   # a face's Phi-force on a side whose drag beta s is below 1/4 of the
# other side's is scaled by that side's share (phi_force_share)


@kernel(forceinline=True)
def phi_force_share(drag_k, drag_o):
    """The share of a face's Phi-force (its explicit Phi-parts of Pi and p^e|b, the
    interface means of the two cells) that acts on side k, from the drag coefficients
    beta s of side k (drag_k) and of the other side (drag_o): 1, unless drag_k <
    drag_o / DRAG_SHARE_RATIO; then DRAG_SHARE_RATIO drag_k / drag_o (docs/sources.md,
    step 4, "Phi-forces beside a film")."""
    if DRAG_SHARE_RATIO * drag_k >= drag_o:
        return 1.0
    return DRAG_SHARE_RATIO * drag_k / drag_o


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def _interface(S, b, dx, j):
    """Hessian entries (hLL, hRR, hLR) of Psi_{j+1/2}/dx in q, and the Phi-forces on L, R
    (each side's share of them: phi_force_share; j unsigned: numerics/uindex)."""
    L, R = j, j + ONE
    ab = 0.5 * (S[S_A, L] + S[S_A, R])
    bb = 0.5 * (S[S_B, L] + S[S_B, R])
    cb = 0.5 * (S[S_C, L] + S[S_C, R])
    db = (b[R] - b[L]) / dx
    al, de = 0.5 * db, 1.0 / dx
    hLL = ab * al * al + bb * al * de + cb * de * de
    hRR = ab * al * al - bb * al * de + cb * de * de
    hLR = ab * al * al - cb * de * de
    piP = 0.5 * (S[S_PIPHI, L] + S[S_PIPHI, R])
    pbP = 0.5 * (S[S_PBPHI, L] + S[S_PBPHI, R])
    fL = piP / dx + 0.5 * pbP * db          # (d_x Pi + p^e|b d_x b) on L, Phi-part
    fR = -piP / dx + 0.5 * pbP * db
    dL, dR = S[S_BETA, L] * S[S_H, L], S[S_BETA, R] * S[S_H, R]   # drag beta s of each side
    if DRAG_SHARE_RATIO * dL < dR:
        fL *= phi_force_share(dL, dR)
    elif DRAG_SHARE_RATIO * dR < dL:
        fR *= phi_force_share(dR, dL)
    return hLL, hRR, hLR, fL, fR


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def cyclic_solve(lo, di, up, cl, cu, r, x, r2, x2, two):
    """Periodic tridiagonal system (corners: A[n-1, 0] = cl, A[0, n-1] = cu), Sherman-Morrison
    on top of :func:`thomas` (n >= 3): T' y = r (and r2) by thomas, then T' z = u (u = (gam,
    0, .., 0, cl)) with the eliminated diagonal, z kept in lo (each lo[k] is read before z[k]
    is written), no allocation. lo, di, up, r (r2) are overwritten."""
    n = di.size
    gam = -di[0]
    di[0] -= gam
    di[n - 1] -= cl * cu / gam
    thomas(lo, di, up, r, x, r2, x2, two)
    lo[0] = gam
    for k in range(1, n):
        f = lo[k] / di[k - 1]
        lo[k] = (cl if k == n - 1 else 0.0) - f * lo[k - 1]
    lo[n - 1] = lo[n - 1] / di[n - 1]
    for k in range(n - 2, -1, -1):
        lo[k] = (lo[k] - up[k] * lo[k + 1]) / di[k]
    den = 1.0 + lo[0] + cu * lo[n - 1] / gam
    fac = (x[0] + cu * x[n - 1] / gam) / den
    for k in range(n):
        x[k] -= fac * lo[k]
    if two:
        fac2 = (x2[0] + cu * x2[n - 1] / gam) / den
        for k in range(n):
            x2[k] -= fac2 * lo[k]


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def _boundary(S, b, dx, j, inner_is_left, src, sgn, di, r, kin, r2, two):
    """Boundary interface j+1/2 (one side a ghost). Returns the corner coefficient for a
    periodic seam (src = the far interior cell), else folds the ghost into the row of the
    interior cell kin: implicit when the ghost copies that very cell (wall, copy, mirror,
    and the diagonal stays >= 0), else lagged with the ghost's input q (Dirichlet-like).
    The right-hand side terms go to r, and to r2 as well if two. j unsigned
    (numerics/uindex)."""
    L, R = j, j + ONE
    hLL, hRR, hLR, fL, fR = _interface(S, b, dx, j)
    i, g = (L, R) if inner_is_left else (R, L)
    si = 1.0 - S[S_PHI, i]
    hii = hLL if inner_is_left else hRR
    di[kin] += si * si * hii
    t = si * (fL if inner_is_left else fR)
    r[kin] -= t
    if two:
        r2[kin] -= t
    if src >= 0 and src != i:                          # periodic seam: a corner entry
        return si * (1.0 - S[S_PHI, src]) * hLR
    if src == i and hii + sgn * hLR >= 0.0:            # ghost = sgn * this cell
        di[kin] += si * si * sgn * hLR
    else:
        t = si * hLR * S[S_Q, g]
        r[kin] -= t
        if two:
            r2[kin] -= t
    return 0.0


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def relative_solve_n(U, S, b, N, dx, dt, ng, P, srcL, sgnL, srcR, sgnR, lo, di, up, r, x,
                     r2, x2, two, defer=False):
    """relative_solve on the first N cells of the rows of U, S, b: a line in the first N
    places of whole line buffers (line_solve._prepare_line), whose C layout lets the
    compiler use their strides as constants (a slice of them has run-time strides). If
    two, the second (v, u) of rows S_V2, S_U2 as well (scratch r2, x2), with the same
    matrix: each bit for bit as solved alone (the matrix depends on neither). Returns 0;
    if defer, a non-cyclic system is only assembled, and its size is returned: the
    caller eliminates it (thomas_lockstep, with other lines: line_solve._group), then
    calls relative_update_n."""
    if drag_is_rigid(P):
        rigid_update_n(U, S, N, ng, P, two)
        return 0
    cl, cu, cyc = relative_assemble_n(U, S, b, N, dx, dt, ng, P, srcL, sgnL, srcR, sgnR,
                                      lo, di, up, r, r2, two)
    if cyc:
        cyclic_solve(lo, di, up, cl, cu, r, x, r2, x2, two)
    elif defer:
        return N - 2 * ng
    else:
        thomas(lo, di, up, r, x, r2, x2, two)
    relative_update_n(U, S, N, ng, P, x, x2, two)
    return 0


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def rigid_update_n(U, S, N, ng, P, two):
    """Rigid drag (limit 3): u = v = the centre-of-mass velocity of the first N cells'
    interior (stuck cells: both 0)."""
    rs, rf = P.rho_s, P.rho_f
    for i in range(ng, N - ng):
        m, nf = U[ROW_M, i], S[S_NF, i]
        for sv, su in ((S_V, S_U), (S_V2, S_U2)):
            if sv == S_V2 and not two:
                break
            if S[S_STK, i] > 0.0:                  # stuck: the locked fluid rests too
                S[sv, i] = 0.0
                S[su, i] = 0.0
            elif rs * m + rf * nf > 0.0:
                vc = (rs * m * S[sv, i] + rf * nf * S[su, i]) / (rs * m + rf * nf)
                S[sv, i] = vc
                S[su, i] = vc


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def relative_assemble_n(U, S, b, N, dx, dt, ng, P, srcL, sgnL, srcR, sgnR, lo, di, up, r,
                        r2, two):
    """The tridiagonal system of relative_solve_n in lo, di, up, r (r2 if two): returns
    (cl, cu, cyc), the corners of a periodic seam and whether the system is cyclic
    (cyclic_solve); otherwise (thomas) a seam of two cells is folded in here."""
    nx = N - 2 * ng
    rf = P.rho_f
    ung = ix(ng)                                     # unsigned indices: numerics/uindex
    for k in range(ix(nx)):                          # local terms: mu/dt + beta h
        i = ung + k
        lo[k] = 0.0
        up[k] = 0.0
        if S[S_STK, i] > 0.0:                        # stuck grains (stick test): v = 0,
            S[S_V, i] = 0.0                          # the friction takes the reaction,
            if two:
                S[S_V2, i] = 0.0
            mu = rf * S[S_NF, i] if S[S_ACT, i] > 0.0 else 0.0   # only the fluid moves
        else:
            mu = reduced_mass(U[ROW_M, i], S[S_NF, i], P) if S[S_ACT, i] > 0.0 else 0.0
        w0 = S[S_U, i] - S[S_V, i]
        w2 = S[S_U2, i] - S[S_V2, i] if two else 0.0
        if mu > 0.0:
            di[k] = mu / dt + S[S_BETA, i] * S[S_H, i]
            r[k] = mu / dt * w0
            if two:
                r2[k] = mu / dt * w2
        else:                                        # no coupling (a phase or rho_f absent)
            S[S_ACT, i] = 0.0
            di[k] = 1.0
            r[k] = w0
            if two:
                r2[k] = w2
    cl, cu = 0.0, 0.0
    for j in range(ix(ng - 1), ix(N - ng)):          # interfaces j+1/2 (ng >= 1)
        L, R = j, j + ONE
        if S[S_ACT, L] <= 0.0 or S[S_ACT, R] <= 0.0:
            continue
        kL = int64(j) - ng
        kR = kL + 1
        if kL < 0:
            cu = _boundary(S, b, dx, j, RIGHT, srcL, sgnL, di, r, kR, r2, two)
            continue
        if kR >= nx:
            cl = _boundary(S, b, dx, j, LEFT, srcR, sgnR, di, r, kL, r2, two)
            continue
        hLL, hRR, hLR, fL, fR = _interface(S, b, dx, j)
        sL, sR = 1.0 - S[S_PHI, L], 1.0 - S[S_PHI, R]    # w-units: q = (1 - phi) w
        ul = ix(kL)
        ur = ul + ONE
        di[ul] += sL * sL * hLL
        r[ul] -= sL * fL
        up[ul] = sL * sR * hLR
        di[ur] += sR * sR * hRR
        r[ur] -= sR * fR
        lo[ur] = sL * sR * hLR
        if two:
            r2[ul] -= sL * fL
            r2[ur] -= sR * fR
    cyc = (cl != 0.0 or cu != 0.0) and nx >= 3
    if not cyc and nx == 2:                          # the seam doubles the off-diagonal
        up[0] += cu
        lo[1] += cl
    return cl, cu, cyc


@kernel(_nrt=False)   # no refcounts: numerics/__init__.py
def relative_update_n(U, S, N, ng, P, x, x2, two):
    """New v, u of the interior of the first N cells from the solved w = x (x2 if two):
    the mixture momentum kept per cell; stuck cells: only u."""
    nx = N - 2 * ng
    rs, rf = P.rho_s, P.rho_f
    ung = ix(ng)
    for k in range(ix(nx)):
        i = ung + k
        if S[S_ACT, i] <= 0.0:
            continue
        if S[S_STK, i] > 0.0:
            S[S_U, i] = x[k]
            if two:
                S[S_U2, i] = x2[k]
            continue
        m, nf = U[ROW_M, i], S[S_NF, i]
        Mx = rs * m * S[S_V, i] + rf * nf * S[S_U, i]
        v = (Mx - rf * nf * x[k]) / (rs * m + rf * nf)
        S[S_V, i] = v
        S[S_U, i] = v + x[k]
        if two:
            Mx = rs * m * S[S_V2, i] + rf * nf * S[S_U2, i]
            v = (Mx - rf * nf * x2[k]) / (rs * m + rf * nf)
            S[S_V2, i] = v
            S[S_U2, i] = v + x2[k]
