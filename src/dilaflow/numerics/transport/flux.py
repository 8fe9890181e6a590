"""Pointwise face fluxes of the transport, one code for 1D and 2D (docs/numerics.md §2-§5):
the fluxes of one face from its two reconstructed sides, and the in-cell bed terms of one
cell (transport/stage.py loops over the faces and cells).

Hyperbolic part of docs/model.md §2/§5 handled here, per unit rho (volumetric momenta):

    m   : d_t m + d_x(m v) = 0               n : d_t n + d_x(n v) = 0
    h_f : d_t h_f + d_x(h_f u_f) = 0
    m v : d_t(m v) + d_x(m v^2 + Dl g' phi h_m^2/2) = -r g' m d_x eta~ - Dl g' m d_x b~
    n u : d_t(n u) + d_x(n v u) = -g' n d_x eta~
    h_f u_f : d_t(h_f u_f) + d_x(h_f u_f^2 + g' h_f^2/2) = -g' h_f d_x zeta~

r = rho_f/rho_s, Dl = 1 - r, b~ = b - x tan(theta) (downslope gravity as a bed term),
zeta~ = b~ + h_m, eta~ = zeta~ + h_f. Two HLL speed pairs per interface: the upper fluid's
rows (h_f, h_f u_f) and the time step take the external-mode bound (side_speeds), the
mixture rows (m, n, m v, n u), the missing fluid of an unsaturated side and the grain
pressure of a blocked face the waves of the mixture (mixture_speeds); mass fluxes at
hydrostatically reconstructed states (Audusse et al. 2004) of each layer on its own bed
(mixture on b~, upper fluid on zeta~, Bouchut & Morales de Luna 2008); the fluid-pressure
force on the mixture is the centred total -g' H d_x eta~ minus the upper fluid's share, so
total momentum is conserved on a flat bed.

Unsaturated columns (h_f < 0): the terms of docs/numerics.md §13 (face_column,
grain_pressure_jump, missing_flux, missing_momentum).
"""
import math

from dilaflow.jit import kernel


@kernel(forceinline=True)
def hll_coefficients(sL, sR):
    """(aL, aR, d): F = aL F(L) + aR F(R) + d (U_R - U_L); speeds clamped so sL <= 0 <= sR
    (this is exactly the upwind flux when both speeds have one sign)."""
    sL = min(sL, 0.0)
    sR = max(sR, 0.0)
    w = sR - sL
    if w <= 0.0:
        return 0.5, 0.5, 0.0
    return sR / w, -sL / w, sL * sR / w


@kernel(forceinline=True)
def side_speeds(hm, hf, v, uf, wf, g):
    """(lowest, highest) wave speed bound of one side: wet-layer velocities -/+ the external
    celerity sqrt(g' (h_m + h_f)) (docs/numerics.md §4, §13). A layer's velocity counts
    wherever its face thickness is > 0, even below h_dry (HLL keeps h >= 0 only if its
    speeds bound u); hf is the upper fluid h_f^+, wf: the fluid velocity uf counts (h_f^+
    > 0, or on an unsaturated side s > 0 with uf the pore velocity)."""
    c = math.sqrt(g * max(hm + hf, 0.0))
    wm = hm > 0.0
    if wm and wf:
        return min(v, uf) - c, max(v, uf) + c
    if wm:
        return v - c, v + c
    if wf:
        return uf - c, uf + c
    return -c, c


@kernel(forceinline=True)
def mixture_speeds(hm, hf, s, phi, v, g, r):
    """(lowest, highest) speed of the waves the mixture rows (m, n, m v, n u) of one side
    carry, v -/+ c_x (docs/numerics.md §4):

        c_x = c_s + w (c_e - c_s),   w = (1 - phi) r / (phi + (1 - phi) r)

    c_s: the celerity of the mixture rows' own conservative flux (m v, m v^2 + P), P =
    g' phi (h_m^2 - r s^2)/2 with h_m and the saturated thickness s carried at v:
    c_s^2 = g' (h_m - r s^2/h_m), (1 - r) g' h_m saturated (s = h_m; it bounds the
    internal mode of the two-layer system), g' h_m where s = 0. c_e = sqrt(g' (h_m +
    h_f^+)): the external celerity, that of the fluid-pressure force -g' n d_x eta~ on the
    pore fluid, which the flux leaves centred (mixture_share). w: the fluid's share of the
    mixture's mass, rho_f (1 - phi) / (rho_f (1 - phi) + rho_s phi), i.e. of the momentum
    driven by that centred force alone once the drag holds u = v. phi -> 0 (w = 1: the
    mixture is fluid, moves with u and carries the external wave): the external pair;
    phi = 1 (w = 0, the two-layer limit): the grains' own pair; rho_f = 0 (r = 0):
    c_s = c_e. c_s <= c_x <= c_e, so the pair bounds v (m, n >= 0 under the time step of
    the external celerity) and lies inside the upper fluid's pair; continuous in h_f at
    h_f = 0 (s -> h_m). A side without mixture (h_m = 0) gives (0, 0)."""
    if hm <= 0.0:
        return 0.0, 0.0
    ce = math.sqrt(g * max(hm + hf, 0.0))
    if s >= hm:
        cs = math.sqrt((1.0 - r) * g * hm)
    else:
        cs = math.sqrt(g * max(hm - r * s * s / hm, 0.0))
    den = phi + (1.0 - phi) * r
    w = min(max((1.0 - phi) * r / den, 0.0), 1.0) if den > 0.0 else 1.0
    c = cs + w * (ce - cs)
    return v - c, v + c


@kernel(forceinline=True)
def external_depth(m, n, hf):
    """h_m + h_f^+ of a cell: the depth of the external celerity sqrt(g' (h_m + h_f^+))
    of the cell-based time-step bound (docs/numerics.md §4, §13: an unsaturated column's
    grains move with v +- sqrt(g' h_m))."""
    if hf >= 0.0:
        return max(m + n + hf, 0.0)
    return max(m + n, 0.0)


@kernel(forceinline=True)
def mixture_flux(aL, aR, d, mm, nm, mp, np_, vL, uL, vR, uR, pm, pp, blocked):
    """HLL fluxes (m, n, m v, n u). At a blocked interface (both sides at rest after the
    Coulomb projection, or dry) only the grain pressure acts (docs/numerics.md §5)."""
    if blocked:
        return 0.0, 0.0, aL * pm + aR * pp, 0.0
    return (aL * mm * vL + aR * mp * vR + d * (mp - mm),
            aL * nm * vL + aR * np_ * vR + d * (np_ - nm),
            aL * (mm * vL * vL + pm) + aR * (mp * vR * vR + pp) + d * (mp * vR - mm * vL),
            aL * nm * vL * uL + aR * np_ * vR * uR + d * (np_ * uR - nm * uL))


@kernel(forceinline=True)
def fluid_flux(aL, aR, d, hfm, ufL, hfp, ufR, g):
    """HLL fluxes (h_f, h_f u_f) at the hydrostatically reconstructed states."""
    return (aL * hfm * ufL + aR * hfp * ufR + d * (hfp - hfm),
            aL * (hfm * ufL * ufL + 0.5 * g * hfm * hfm)
            + aR * (hfp * ufR * ufR + 0.5 * g * hfp * hfp) + d * (hfp * ufR - hfm * ufL))


@kernel(forceinline=True)
def face_column(bt, z, e):
    """(h_m, h_f^+, s) of one reconstructed value from its bed bt, grain top z and fluid
    surface e (docs/model.md §11.1): saturated (e >= z): (z - bt, e - z, h_m); unsaturated
    (e < z, e the water table): (z - bt, 0, e - bt)."""
    hm = z - bt
    if e >= z:
        return hm, e - z, hm
    return hm, 0.0, max(e - bt, 0.0)


@kernel(forceinline=True)
def hr_saturated(e, z, bs, hs, sat):
    """Saturated thickness of the hydrostatic reconstruction of a column on the face bed
    bs: its grain column is hs = max(0, z - bs), its water table e stays (Audusse et al.
    2004, each surface on its own): min(max(0, e - bs), hs); hs where saturated."""
    if sat:
        return hs
    return min(max(0.0, e - bs), hs)


@kernel(forceinline=True)
def grain_pressure_jump(phi, h, s, hs, ss, sat, dl, g, r):
    """P(h, s) - P(hs, ss) of the grain pressure P = g' phi (h_m^2 - r s^2)/2 per unit
    rho_s (docs/model.md §11.3, P_s^h / rho_s; = Dl g' phi h_m^2/2 where saturated): the
    hydrostatic-reconstruction correction of one side, i.e. the bed term
    -(g' phi h_m - r g' phi s) d_x b~ of §11.4 (Audusse et al. 2004, eq. 2.12)."""
    if sat:
        return 0.5 * dl * g * phi * (h * h - hs * hs)
    return 0.5 * g * phi * ((h * h - r * s * s) - (hs * hs - r * ss * ss))


@kernel(forceinline=True)
def grain_pressure(phi, hs, ss, sat, dl, g, r):
    """P(hs, ss) = g' phi (h_m^2 - r s^2)/2 of a reconstructed side (grain_pressure_jump)."""
    if sat:
        return 0.5 * dl * g * phi * hs * hs
    return 0.5 * g * phi * (hs * hs - r * ss * ss)


@kernel(forceinline=True)
def missing_flux(aL, aR, d, qL, qR, vL, uL, vR, uR):
    """HLL fluxes (h_f, h_f u_f) of the missing fluid h_f^- = -(1 - phi)(h_m - s) <= 0 of
    the hydrostatically reconstructed sides qL, qR (0 on a saturated side): it moves with
    the grains, so that n_a = n + h_f^- is carried as (1 - phi) s with the speed v, and its
    momentum row h_f u_f with h_f^- v u (u_f := u); this keeps 0 <= n_a <= n under the CFL
    condition (docs/numerics.md §13, "Positivity")."""
    return (aL * qL * vL + aR * qR * vR + d * (qR - qL),
            aL * qL * vL * uL + aR * qR * vR * uR + d * (qR * uR - qL * uL))


@kernel(forceinline=True)
def missing_momentum(Fx, Fqx, qL, qR, satL, satR, ufL, ufR):
    """(qL, qR, dnL, dnR): the momentum flux Fqx of the missing fluid added to the h_f u_f
    rows of both sides, except on a saturated side (upper fluid that fills the arriving
    empty pores): there the h_f u_f row carries Fx uf and the n u row the rest, Fqx - Fx uf
    (dnL, dnR), the sum n u + h_f u_f the same on both sides (docs/numerics.md §13)."""
    dnL, dnR = 0.0, 0.0
    if satL:
        qL += Fx * ufL
        dnL = Fqx - Fx * ufL
    else:
        qL += Fqx
    if satR:
        qR += Fx * ufR
        dnR = Fqx - Fx * ufR
    else:
        qR += Fqx
    return qL, qR, dnL, dnR


@kernel(forceinline=True)
def mixture_share(eL, eR, bs, HL, HR, hmL, hmR, hfm, hfp, g):
    """Force (per rho_f) of the fluid pressure on the mixture at one interface
    (docs/numerics.md §5): the centred total -g' (H_L + H_R)/2 (eta*_R - eta*_L) minus the
    upper fluid's hydrostatic-reconstruction share -g'/2 (h_f+^2 - h_f-^2), bounded by
    g' |d eta*| (h_mL + h_mR); eta* = max(eta, bs) on the face bed bs = max(b~_L, b~_R)
    (Audusse et al. 2004: a column that ends below the other side's bed pushes nothing
    across). Unsaturated (§13): eta~ is the water table, H = s, the bound reads s."""
    de = max(eR, bs) - max(eL, bs)
    total = -0.5 * g * (HL + HR) * de
    fluid = -0.5 * g * (hfp * hfp - hfm * hfm)
    bound = g * abs(de) * (hmL + hmR)
    return min(max(total - fluid, -bound), bound)


@kernel(forceinline=True)
def face_blocking(restL, restR, hmL, hmR, h_dry):
    """(blocked, dryL, dryR) of a face from the rest flags and mixture thicknesses of its
    two cells: dry means h_m <= h_dry; the face is blocked where each side is at rest or
    dry (docs/numerics.md §5). The one rule of every face (stage.py)."""
    dryL, dryR = hmL <= h_dry, hmR <= h_dry
    return (restL == 1 or dryL) and (restR == 1 or dryR), dryL, dryR


@kernel(forceinline=True)
def blocked_contact(mvL, mvR, aL, aR, pm, pp, hmm, hmp, phiL, phiR, dryL, dryR, c):
    """Grain-pressure forces (mvL, mvR) of a blocked interface (docs/numerics.md §5): each
    side its own face pressure plus the HLL share of the pressure difference (aR (pp - pm)
    pushes L away, aL (pm - pp) pushes R); the pushing side keeps its full share, the pushed
    side receives at most the contact force c phi_o h (h_o - h) (c = (1 - r) g', h, h_o the
    hydrostatically reconstructed mixture thicknesses), a dry side (h_m <= h_dry) nothing."""
    return (_pushed_side(mvL, dryL, pp > pm, aR * (pp - pm), c * phiR * hmm, hmp - hmm),
            _pushed_side(mvR, dryR, pm > pp, aL * (pm - pp), c * phiL * hmp, hmm - hmp))


@kernel(forceinline=True)
def _pushed_side(mv, dry, pushed, share, c_h, excess_h):
    """One side of blocked_contact: 0 if dry; if pushed, its HLL share reduced to the
    contact force c_h max(excess_h, 0) where the share is larger."""
    if dry:
        return 0.0
    if pushed:
        over = share - c_h * max(excess_h, 0.0)
        if over > 0.0:
            return mv - over
    return mv


@kernel(forceinline=True)
def interface_flux(btL, zL, eL, phiL, vL, uL, ufL, btR, zR, eR, phiR, vR, uR, ufR,
                   blocked, dryL, dryR, P):
    """Fluxes of one interface from its left/right reconstructed values: (F_m, F_n, F_hf,
    left and right F_mv, left and right F_nu, left and right F_q), the largest |speed|,
    and the missing fluid's part of F_hf (missing_flux; 0 between saturated sides).
    Left/right differ by the hydrostatic-reconstruction corrections and the fluid-pressure
    force on the mixture (a force received by a cell is written as minus/plus a flux).
    dryL, dryR: that cell's mixture is thinner than h_dry (at a blocked interface it
    receives no grain-pressure force, blocked_contact, docs/numerics.md §5). An unsaturated
    side (eta~ < zeta~) has no upper fluid; its terms read s (docs/numerics.md §13)."""
    g = P.g_n
    r = P.rho_f / P.rho_s
    dl = 1.0 - r
    hmL, hfL, sL = face_column(btL, zL, eL)
    hmR, hfR, sR = face_column(btR, zR, eR)
    satL, satR = eL >= zL, eR >= zR
    bs = max(btL, btR)                       # hydrostatic reconstruction, mixture on b~
    hmm, hmp = max(0.0, zL - bs), max(0.0, zR - bs)
    smm, smp = hr_saturated(eL, zL, bs, hmm, satL), hr_saturated(eR, zR, bs, hmp, satR)
    zs = max(zL, zR)                         # upper fluid on zeta~
    hfm, hfp = max(0.0, eL - zs), max(0.0, eR - zs)
    loL, hiL = side_speeds(hmL, hfL, vL, ufL if satL else uL, hfL > 0.0 if satL else sL > 0.0,
                           g)
    loR, hiR = side_speeds(hmR, hfR, vR, ufR if satR else uR, hfR > 0.0 if satR else sR > 0.0,
                           g)
    aL, aR, d = hll_coefficients(min(loL, loR), max(hiL, hiR))
    mloL, mhiL = mixture_speeds(hmL, hfL, sL, phiL, vL, g, r)
    mloR, mhiR = mixture_speeds(hmR, hfR, sR, phiR, vR, g, r)
    bL, bR, e = hll_coefficients(min(mloL, mloR), max(mhiL, mhiR))
    pm = grain_pressure(phiL, hmm, smm, satL, dl, g, r)
    pp = grain_pressure(phiR, hmp, smp, satR, dl, g, r)
    Fm, Fn, Fmv, Fnu = mixture_flux(bL, bR, e, phiL * hmm, (1.0 - phiL) * hmm, phiR * hmp,
                                    (1.0 - phiR) * hmp, vL, uL, vR, uR, pm, pp, blocked)
    Fh, Fq = fluid_flux(aL, aR, d, hfm, ufL, hfp, ufR, g)
    mvL = Fmv + grain_pressure_jump(phiL, hmL, sL, hmm, smm, satL, dl, g, r)
    mvR = Fmv + grain_pressure_jump(phiR, hmR, sR, hmp, smp, satR, dl, g, r)
    qL = Fq + 0.5 * g * (hfL * hfL - hfm * hfm)
    qR = Fq + 0.5 * g * (hfR * hfR - hfp * hfp)
    Fx, dnL, dnR = 0.0, 0.0, 0.0
    if not (satL and satR or blocked):
        qmL = 0.0 if satL else -(1.0 - phiL) * (hmm - smm)
        qmR = 0.0 if satR else -(1.0 - phiR) * (hmp - smp)
        Fx, Fqx = missing_flux(bL, bR, e, qmL, qmR, vL, uL, vR, uR)
        Fh += Fx
        qL, qR, dnL, dnR = missing_momentum(Fx, Fqx, qL, qR, satL, satR, ufL, ufR)
    if blocked:
        mvL, mvR = blocked_contact(mvL, mvR, bL, bR, pm, pp, hmm, hmp, phiL, phiR, dryL,
                                   dryR, dl * g)
    nuL, nuR = Fnu, Fnu
    if not (satL and satR or blocked):
        nuL += dnL
        nuR += dnR
    if sL + sR > 0.0:
        nc = mixture_share(eL, eR, bs, sL + hfL, sR + hfR, sL, sR, hfm, hfp, g)
        fl = nc * sL / (sL + sR)
        fr = nc - fl
        mvL -= r * phiL * fl
        nuL -= (1.0 - phiL) * fl
        mvR += r * phiR * fr
        nuR += (1.0 - phiR) * fr
    smax = max(-min(loL, loR), max(hiL, hiR))
    return Fm, Fn, Fh, mvL, mvR, nuL, nuR, qL, qR, smax, Fx


@kernel(forceinline=True)
def cell_source(btm, zm, em, phim, btp, zp, ep, phip, phi, P):
    """Second-order in-cell bed/pressure terms of Audusse et al. (2004) for one cell from its
    reconstructed values at x_{i-1/2} (m) and x_{i+1/2} (p): (S_mv, S_nu, S_q); zero at
    order 1; same splitting as at the interfaces. Unsaturated (docs/model.md §11.4): the
    grains' bed term -(g' phi h_m - r g' phi s) d_x b~, the fluid force -g' s d_x eta~ over
    the saturated thickness, no upper fluid."""
    g = P.g_n
    r = P.rho_f / P.rho_s
    hmm, hfm, sm = face_column(btm, zm, em)
    hmp, hfp, sp = face_column(btp, zp, ep)
    s_q = -0.5 * g * (hfm + hfp) * (zp - zm)
    if em >= zm and ep >= zp:
        s_mv = -0.5 * (1.0 - r) * g * (phim * hmm + phip * hmp) * (btp - btm)
    else:
        s_mv = -0.5 * g * (phim * (hmm - r * sm) + phip * (hmp - r * sp)) * (btp - btm)
    f = -0.5 * g * (sm + sp) * (ep - em)
    return s_mv + r * phi * f, (1.0 - phi) * f, s_q
