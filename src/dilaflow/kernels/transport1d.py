"""Explicit transport of the 1D two-layer system (docs/numerics.md §2-§5).

Hyperbolic part of ENERGY.md §1.1/§1.4 handled here, per unit rho (volumetric momenta):

    m   : d_t m + d_x(m v) = 0               n : d_t n + d_x(n v) = 0
    h_f : d_t h_f + d_x(h_f u_f) = 0
    m v : d_t(m v) + d_x(m v^2 + Dl g' phi h_m^2/2) = -r g' m d_x eta~ - Dl g' m d_x b~
    n u : d_t(n u) + d_x(n v u) = -g' n d_x eta~
    h_f u_f : d_t(h_f u_f) + d_x(h_f u_f^2 + g' h_f^2/2) = -g' h_f d_x zeta~

r = rho_f/rho_s, Dl = 1 - r, b~ = b - x tan(theta) (downslope gravity as a bed term),
zeta~ = b~ + h_m, eta~ = zeta~ + h_f. One HLL speed pair per interface (external-mode bound)
for all six components; mass fluxes at hydrostatically reconstructed states (Audusse et al.
2004) of each layer on its own bed (mixture on b~, upper fluid on zeta~, Bouchut & Morales de
Luna 2008); the fluid-pressure force on the mixture is the centred total -g' H d_x eta~ minus
the upper fluid's share, so total momentum is conserved on a flat bed.
"""
from numba import njit

from .muscl1d import (R_BT, R_ZETA, R_ETA, R_PHI, R_V, R_U, R_UF, W_HM, W_PHI,
                      primitives, reconstruct)


@njit(cache=True)
def hll_coefficients(sL, sR):
    """(aL, aR, d): F = aL F(L) + aR F(R) + d (U_R - U_L); speeds clamped so sL <= 0 <= sR
    (this is exactly the upwind flux when both speeds have one sign)."""
    sL = min(sL, 0.0)
    sR = max(sR, 0.0)
    w = sR - sL
    if w <= 0.0:
        return 0.5, 0.5, 0.0
    return sR / w, -sL / w, sL * sR / w


@njit(cache=True)
def side_speeds(hm, hf, v, uf, g, h_dry):
    """(lowest, highest) wave speed bound of one side: wet-layer velocities -/+ the external
    celerity sqrt(g' (h_m + h_f)) (docs/numerics.md §4)."""
    c = (g * (hm + hf)) ** 0.5
    lo, hi = 0.0, 0.0
    first = True
    for h, w in ((hm, v), (hf, uf)):
        if h > h_dry:
            lo = w - c if first else min(lo, w - c)
            hi = w + c if first else max(hi, w + c)
            first = False
    if first:
        return -c, c
    return lo, hi


@njit(cache=True)
def _side(R, i):
    """(bt, zeta, eta, h_m, h_f, phi, v, u, u_f) of one reconstructed interface value."""
    bt, z, e = R[R_BT, i], R[R_ZETA, i], R[R_ETA, i]
    return bt, z, e, z - bt, e - z, R[R_PHI, i], R[R_V, i], R[R_U, i], R[R_UF, i]


@njit(cache=True)
def _mixture_flux(k, F, aL, aR, d, mm, nm, mp, np_, vL, uL, vR, uR, pm, pp, blocked):
    """HLL fluxes of m, n, m v, n u (rows 0, 1, 3, 4 of F at interface k). At a blocked
    interface (both sides at rest after the Coulomb projection) only the grain pressure acts."""
    if blocked:
        F[0, k] = 0.0
        F[1, k] = 0.0
        F[3, k] = aL * pm + aR * pp
        F[4, k] = 0.0
        return
    F[0, k] = aL * mm * vL + aR * mp * vR + d * (mp - mm)
    F[1, k] = aL * nm * vL + aR * np_ * vR + d * (np_ - nm)
    F[3, k] = aL * (mm * vL * vL + pm) + aR * (mp * vR * vR + pp) + d * (mp * vR - mm * vL)
    F[4, k] = aL * nm * vL * uL + aR * np_ * vR * uR + d * (np_ * uR - nm * uL)


@njit(cache=True)
def _fluid_flux(k, F, aL, aR, d, hfm, ufL, hfp, ufR, g):
    """HLL fluxes of h_f, h_f u_f at the hydrostatically reconstructed states."""
    F[2, k] = aL * hfm * ufL + aR * hfp * ufR + d * (hfp - hfm)
    F[5, k] = (aL * (hfm * ufL * ufL + 0.5 * g * hfm * hfm)
               + aR * (hfp * ufR * ufR + 0.5 * g * hfp * hfp) + d * (hfp * ufR - hfm * ufL))


@njit(cache=True)
def mixture_share(eL, eR, HL, HR, hmL, hmR, hfm, hfp, g):
    """Force (per rho_f) of the fluid pressure on the mixture at one interface: the centred
    total -g' (H_L + H_R)/2 (eta_R - eta_L) minus the upper fluid's hydrostatic-reconstruction
    share -g'/2 (h_f+^2 - h_f-^2), bounded by g' |d eta| (h_mL + h_mR) (never engaged on a
    flat bed, see docs/numerics.md §5; it keeps a film on a bed step from taking the
    fluid's bed reaction)."""
    de = eR - eL
    total = -0.5 * g * (HL + HR) * de
    fluid = -0.5 * g * (hfp * hfp - hfm * hfm)
    bound = g * abs(de) * (hmL + hmR)
    return min(max(total - fluid, -bound), bound)


@njit(cache=True)
def interface_flux(Rp, Rm, k, blocked, P, FL, FR):
    """Fluxes seen by the left (FL) and right (FR) cell of interface k (cells k-1 | k)."""
    g, h_dry = P.g_n, P.h_dry
    r = P.rho_f / P.rho_s
    dl = 1.0 - r
    btL, zL, eL, hmL, hfL, phiL, vL, uL, ufL = _side(Rp, k - 1)
    btR, zR, eR, hmR, hfR, phiR, vR, uR, ufR = _side(Rm, k)
    bs = max(btL, btR)                       # hydrostatic reconstruction, mixture on b~
    hmm, hmp = max(0.0, zL - bs), max(0.0, zR - bs)
    zs = max(zL, zR)                         # upper fluid on zeta~
    hfm, hfp = max(0.0, eL - zs), max(0.0, eR - zs)
    loL, hiL = side_speeds(hmL, hfL, vL, ufL, g, h_dry)
    loR, hiR = side_speeds(hmR, hfR, vR, ufR, g, h_dry)
    aL, aR, d = hll_coefficients(min(loL, loR), max(hiL, hiR))
    pm = 0.5 * dl * g * phiL * hmm * hmm
    pp = 0.5 * dl * g * phiR * hmp * hmp
    _mixture_flux(k, FL, aL, aR, d, phiL * hmm, (1.0 - phiL) * hmm, phiR * hmp,
                  (1.0 - phiR) * hmp, vL, uL, vR, uR, pm, pp, blocked)
    _fluid_flux(k, FL, aL, aR, d, hfm, ufL, hfp, ufR, g)
    for row in range(6):
        FR[row, k] = FL[row, k]
    FL[3, k] += 0.5 * dl * g * phiL * (hmL * hmL - hmm * hmm)
    FR[3, k] += 0.5 * dl * g * phiR * (hmR * hmR - hmp * hmp)
    FL[5, k] += 0.5 * g * (hfL * hfL - hfm * hfm)
    FR[5, k] += 0.5 * g * (hfR * hfR - hfp * hfp)
    nc = mixture_share(eL, eR, hmL + hfL, hmR + hfR, hmL, hmR, hfm, hfp, g)
    if hmL + hmR > 0.0:
        fl = nc * hmL / (hmL + hmR)
        fr = nc - fl
        FL[3, k] -= r * phiL * fl            # a force received by the left cell
        FL[4, k] -= (1.0 - phiL) * fl
        FR[3, k] += r * phiR * fr
        FR[4, k] += (1.0 - phiR) * fr
    return max(-min(loL, loR), max(hiL, hiR))


@njit(cache=True)
def cell_source(Rm, Rp, W, i, P, S):
    """Second-order in-cell bed/pressure terms of Audusse et al. (2004) for cell i, written on
    the reconstructed values (zero at order 1); same splitting as at the interfaces."""
    g = P.g_n
    r = P.rho_f / P.rho_s
    btm, zm, em, hmm, hfm, phim, _, _, _ = _side(Rm, i)
    btp, zp, ep, hmp, hfp, phip, _, _, _ = _side(Rp, i)
    S[0] = 0.0
    S[1] = 0.0
    S[2] = 0.0
    S[5] = -0.5 * g * (hfm + hfp) * (zp - zm)
    S[3] = -0.5 * (1.0 - r) * g * (phim * hmm + phip * hmp) * (btp - btm)
    f = -0.5 * g * (hmm + hmp) * (ep - em)
    phi = W[W_PHI, i]
    S[3] += r * phi * f
    S[4] = (1.0 - phi) * f


@njit(cache=True)
def _blocked(W, rest, k, h_dry):
    a = rest[k - 1] == 1 or W[W_HM, k - 1] <= h_dry
    b = rest[k] == 1 or W[W_HM, k] <= h_dry
    return a and b


@njit(cache=True)
def compute_fluxes(U, bt, W, Rm, Rp, FL, FR, rest, ng, order, lim, P):
    """Primitives, reconstruction and all interface fluxes k = ng .. N-ng; returns the
    largest |wave speed| used."""
    N = U.shape[1]
    primitives(U, bt, W, P.h_dry)
    reconstruct(W, Rm, Rp, order, lim, P.h_dry)
    smax = 0.0
    for k in range(ng, N - ng + 1):
        s = interface_flux(Rp, Rm, k, _blocked(W, rest, k, P.h_dry), P, FL, FR)
        smax = max(smax, s)
    return smax


@njit(cache=True)
def euler_stage(U, U0, Uout, c0, c1, dt, dx, bt, W, Rm, Rp, FL, FR, S, rest, ng, order,
                lim, P):
    """Uout = c0 U0 + c1 (U + dt L(U)) on interior cells (SSP-RK2 stage); ghosts of U
    must be filled. Returns the largest wave speed used."""
    N = U.shape[1]
    smax = compute_fluxes(U, bt, W, Rm, Rp, FL, FR, rest, ng, order, lim, P)
    lam = dt / dx
    for i in range(ng, N - ng):
        if order == 2:
            cell_source(Rm, Rp, W, i, P, S)
        else:
            S[:] = 0.0
        for row in range(6):
            du = -(FL[row, i + 1] - FR[row, i]) + S[row]
            Uout[row, i] = c0 * U0[row, i] + c1 * (U[row, i] + lam * du)
    return smax
