"""The implicit source step of the 1D solver (docs/sources.md, "Source step").

    source_step(U, b, dx, dt, ng, P, diag, rest) -> number of fluid-limited cells

U (6, N): rows m = phi h_m, n = (1 - phi) h_m, h_f, m v, n u, h_f u_f; ghosts filled by the
transport step. Updated in place on the interior [ng, N - ng). Everything except the
transport part (mass fluxes m v, n v, h_f u_f; momentum fluxes; hydrostatic/bed terms and
downslope gravity) happens here, in this order:

  1. closure at the input state with the drag-relaxed q (local implicit drag of
     u - v; _relaxed_q), A = q d_x b, divq = d_x q (centred): model.closures.closure_state -> Phi,
     pressures; T = coulomb_threshold.
  2. stick/slip decision before any coupling (stick1d.stick_set: active set on the
     stage-A solve with the stuck grains held at v = 0, static threshold at the end-state
     q'); cells that slide get the implicit phi update (dilatancy.dilatancy_update_f0)
     at the input shear rate, limited by the available upper fluid; n += h_m Phi dt,
     h_f -= h_m Phi dt with the exchange momentum (upwind); T re-evaluated at the dilated state.
  3. stage A: implicit drag + Model (II) excess-pressure stresses for w = u - v, mixture
     momentum unchanged (coupling.relative_solve; SPD (cyclic) tridiagonal).
  4. stage B: Coulomb friction (+ k_visc) jointly with the implicit drag (coulomb_stage);
     A followed by B is exactly backward Euler of drag + friction per cell.
  5. pore flux G = n (u - v) (new velocities) at interfaces, limited so h_f >= 0, its
     momentum G u (upwind) and the exchange rho_f (d_x G) u_I (upwind) between pore and
     upper fluid; write-back, dry cells, u_f of a vanishing upper layer, simplified merge.
  6. diag at the output state (centred differences, first ghosts from the cells they copy).

b: bed elevation at the cell centres (ghosts included), the perturbation b(x) of the
reference plane (without the - x tan(theta) of the slope).
Scratch: one (NS, N) array and five nx arrays are allocated per call (no per-cell
allocation); the cost is negligible next to the closure evaluations.
"""
import math

import numpy as np

from dilaflow.jit import kernel
from dilaflow.model import closure_state, coulomb_threshold, drag_beta, tan_delta_eff
from dilaflow.model.energy import dissipation
from dilaflow.model.phases import drag_is_rigid, fluid_at_pore_velocity, one_fluid_velocity
from dilaflow.numerics.sources.cells1d import (NS, S_H, S_PHI, S_V, S_U, S_UF, S_Q, S_BETA,
    S_ACT, S_PHI0, S_T, S_A, S_B, S_C, S_PIPHI, S_PBPHI, S_W, S_G, S_ALPHA, S_NF, S_DIVQ, S_AQ,
    S_STK, S_V0, S_U0, S_PIP0, S_PBP0, EPS_PHASE, content_capped, primitives, ghost_map)
from dilaflow.numerics.sources.coupling import (stress_coeffs, relative_solve, coulomb_stage,
    reduced_mass)
from dilaflow.numerics.sources.dilatancy import dilatancy_update_f0
from dilaflow.numerics.sources.stick1d import stick_set

DIAG_PHI, DIAG_PE_BASE, DIAG_PS_BASE, DIAG_TAN_DELTA_EFF, DIAG_R, DIAG_V = range(6)
NDIAG = 6


@kernel
def _relaxed_q(U, j, S, dt, P):
    """Predictor of q = (1 - phi)(u - v) for the closure inputs A, divq: the relative
    velocity after the local implicit drag, w* mu / (mu + dt beta h) (0 for rigid drag).
    The transport hands over w* with the grains' unshared gravity impulse; with stiff drag
    the relaxed value is the Darcy one, so the excess pressures (4.16) do not see the
    transient. A function of the cell alone: ghosts get the same value as their source."""
    if drag_is_rigid(P):
        return 0.0
    w = S[S_U, j] - S[S_V, j]
    mu = reduced_mass(U[0, j], S[S_NF, j], P) if S[S_ACT, j] > 0.0 else 0.0
    if mu > 0.0 and dt > 0.0:
        w *= mu / (mu + dt * S[S_BETA, j] * S[S_H, j])
    return (1.0 - S[S_PHI, j]) * w


@kernel
def _prepare(U, b, dx, dt, ng, P, S, srcL, srcR):
    """Primitive rows of every cell, closure of the interior (relaxed q), Psi coefficients."""
    N = U.shape[1]
    for j in range(N):
        h, phi, v, u, uf = primitives(U, j, P)
        S[S_H, j], S[S_PHI, j], S[S_V, j], S[S_U, j], S[S_UF, j] = h, phi, v, u, uf
        S[S_BETA, j] = drag_beta(phi, P)
        S[S_NF, j] = fluid_at_pore_velocity(U[1, j], U[2, j], P)
        sm = EPS_PHASE * h
        S[S_ACT, j] = 1.0 if (h > P.h_dry and U[0, j] > sm and U[1, j] > sm) else 0.0
        S[S_STK, j] = 0.0
        S[S_V0, j], S[S_U0, j] = v, u
        S[S_Q, j] = _relaxed_q(U, j, S, dt, P)
    for i in range(ng, N - ng):
        A = S[S_Q, i] * (b[i + 1] - b[i - 1]) / (2.0 * dx)
        divq = (S[S_Q, i + 1] - S[S_Q, i - 1]) / (2.0 * dx)
        S[S_AQ, i], S[S_DIVQ, i] = A, divq
        if S[S_H, i] <= P.h_dry:                   # closure: Phi = 0 (gamma = tan psi = 0);
            S[S_PHI0, i], S[S_T, i] = 0.0, 0.0      # T is never read for a dry cell
            continue
        r = closure_state(S[S_PHI, i], S[S_H, i], S[S_V, i], A, divq, P)
        S[S_PHI0, i], S[S_T, i] = r[0], coulomb_threshold(r[1], r[5], P)
    # Phi of the ghosts: that of the cell they copy (else of the nearest interior cell)
    gL, gR = ng - 1, N - ng
    if ng > 0:
        S[S_PHI0, gL] = S[S_PHI0, srcL if srcL >= 0 else ng]
        S[S_PHI0, gR] = S[S_PHI0, srcR if srcR >= 0 else N - ng - 1]
    for j in range(max(ng - 1, 0), min(N - ng + 1, N)):
        a, bb, c, piP, pbP = 0.0, 0.0, 0.0, 0.0, 0.0   # no coupling in an inactive cell
        if S[S_ACT, j] > 0.0:
            a, bb, c, piP, pbP = stress_coeffs(S[S_PHI, j], S[S_H, j], S[S_BETA, j],
                                               S[S_PHI0, j], P)
        S[S_A, j], S[S_B, j], S[S_C, j], S[S_PIPHI, j], S[S_PBPHI, j] = a, bb, c, piP, pbP
        S[S_PIP0, j], S[S_PBP0, j] = piP, pbP


@kernel
def _map_phi_parts(S, ng, srcL, srcR):
    """First ghosts take the Phi-parts of Pi, p^e|b of the cell they copy (after the stick
    test zeroed them in resting cells)."""
    N = S.shape[1]
    if ng == 0:
        return
    for g, src in ((ng - 1, srcL), (N - ng, srcR)):
        if src >= 0 and S[S_ACT, g] > 0.0:
            S[S_PIPHI, g] = S[S_PIPHI, src]
            S[S_PBPHI, g] = S[S_PBPHI, src]


@kernel
def _map_ghosts(S, ng, srcL, sgnL, srcR, sgnR):
    """First ghosts take the updated velocities of the cell they copy (signs for walls)."""
    N = S.shape[1]
    for g, src, sg in ((ng - 1, srcL, sgnL), (N - ng, srcR, sgnR)):
        if src >= 0:
            S[S_V, g] = sg * S[S_V, src]
            S[S_U, g] = sg * S[S_U, src]
            S[S_ACT, g] = S[S_ACT, src]


@kernel
def _dilatancy_stage(U, S, dt, ng, P):
    """(4.6) implicit per cell (input shear rate), n += h_m Phi dt, h_f -= h_m Phi dt, and
    the exchange momentum rho_f (h_m Phi) u_I (upwind on the sign of h_m Phi); then the state
    rows of S (h_m, phi, beta, coupled fluid, velocities) and the friction threshold T at
    the dilated state, and the Phi-parts of stage A scaled to the dilated state's Phi (not
    where the upper fluid limited the dilation). Cells that stick (S_STK,
    stick1d.stick_set) are left alone.
    Returns the number of fluid-limited cells."""
    N = U.shape[1]
    nlim = 0
    for i in range(ng, N - ng):
        m, n, hf = U[0, i], U[1, i], U[2, i]
        if S[S_H, i] <= P.h_dry:
            continue
        if S[S_STK, i] > 0.0:                          # held by friction: phi kept
            continue
        n1, hf1, lim = dilatancy_update_f0(m, n, hf, S[S_V, i], S[S_AQ, i], S[S_DIVQ, i],
                                           dt, S[S_PHI0, i], P)      # Phi0: same closure
        nlim += lim
        dn = n1 - n
        if dn != 0.0:
            uI = S[S_UF, i] if dn > 0.0 else S[S_U, i]
            U[1, i], U[2, i] = n1, hf1
            U[4, i] += dn * uI
            U[5, i] -= dn * uI
            if not one_fluid_velocity(P):              # (simplified: N u is unchanged)
                S[S_U, i] = U[4, i] / n1
                if hf1 > P.h_dry:
                    S[S_UF, i] = U[5, i] / hf1
            h = m + n1
            phi = m / h
            S[S_H, i], S[S_PHI, i] = h, phi
            S[S_BETA, i] = drag_beta(phi, P)
            S[S_NF, i] = fluid_at_pore_velocity(n1, hf1, P)
            r = closure_state(phi, h, S[S_V, i], S[S_AQ, i], S[S_DIVQ, i], P)
            S[S_T, i] = coulomb_threshold(r[1], r[5], P)
            if lim == 0:                # stage A's Phi-parts at the dilated state's rate
                f = r[0] / S[S_PHI0, i]                 # (docs/sources.md step 4)
                S[S_PIPHI, i] *= f
                S[S_PBPHI, i] *= f
    return nlim


@kernel(inline="always")
def _mapped(j, N, ng, srcL, srcR):
    """Index whose n cell j uses: a mapped first ghost takes its source's."""
    if ng > 0 and j == ng - 1 and srcL >= 0:
        return srcL
    if ng > 0 and j == N - ng and srcR >= 0:
        return srcR
    return j


@kernel
def _pore_flux(U, S, dx, dt, ng, P, srcL, srcR):
    """Interface pore fluxes G_{j+1/2} = (G_j + G_{j+1})/2, G = n (u - v) with the updated
    velocities (row S_W, index j = left cell), zero next to a cell without both phases;
    capped by the thinner side's pore fluid (cells1d.content_capped); limited by
    the donor's upper fluid (the cell whose upper layer refills the pore space the flux
    leaves) so that h_f >= 0."""
    N = U.shape[1]
    for j in range(N):
        jn = _mapped(j, N, ng, srcL, srcR)
        S[S_G, j] = U[1, jn] * (S[S_U, j] - S[S_V, j]) if S[S_ACT, j] > 0.0 else 0.0
        S[S_W, j] = 0.0
        S[S_ALPHA, j] = 1.0
    lo = max(ng - 1, 0)
    lam = dt / dx
    for j in range(lo, N - ng):
        if S[S_ACT, j] > 0.0 and S[S_ACT, j + 1] > 0.0:
            S[S_W, j] = content_capped(0.5 * (S[S_G, j] + S[S_G, j + 1]),
                                       U[1, _mapped(j, N, ng, srcL, srcR)],
                                       U[1, _mapped(j + 1, N, ng, srcL, srcR)], lam)
    for i in range(lo, min(N - ng + 1, N)):                    # donor limiter
        out = 0.0
        if i < N - 1:
            out += max(S[S_W, i], 0.0)
        if i > 0:
            out += max(-S[S_W, i - 1], 0.0)
        out *= dt / dx
        if out > U[2, i]:
            S[S_ALPHA, i] = max(U[2, i] / out * (1.0 - 1e-14), 0.0)
    if ng > 0:
        if srcL >= 0:
            S[S_ALPHA, ng - 1] = S[S_ALPHA, srcL]
        if srcR >= 0:
            S[S_ALPHA, N - ng] = S[S_ALPHA, srcR]
    for j in range(lo, N - ng):
        G = S[S_W, j]
        S[S_W, j] = G * (S[S_ALPHA, j] if G > 0.0 else S[S_ALPHA, j + 1])


@kernel
def fluid_momenta(n, u, uf, hf, hf2, nu0, dG, P):
    """Pore and upper-fluid momenta (n u, h_f u_f) after the pore flux: nu0 = n u minus the
    flux difference of G u; exchange rho_f (d_x G) u_I upwind on the sign of d_x G; u_f := u
    in a vanishing upper layer (momentum kept); one fluid velocity in the simplified model.
    Shared by the 1D and 2D source steps."""
    uI = uf if dG > 0.0 else u
    nu = nu0 + dG * uI
    hfuf = hf * uf - dG * uI
    if hf2 <= P.h_dry:                                         # vanishing upper layer
        up_ = nu / n                                           # u_f := u, momentum kept
        nu += hfuf - hf2 * up_
        hfuf = hf2 * up_
    if one_fluid_velocity(P):                                  # u_f = u (4.33)-(4.34)
        uc = (nu + hfuf) / (n + hf2)
        nu, hfuf = n * uc, hf2 * uc
    return nu, hfuf


@kernel
def _write_back(U, S, dx, dt, ng, P):
    """New state of the interior: pore flux with its momentum G u (upwind) and the exchange
    rho_f (d_x G) u_I (upwind on the sign of d_x G), dry cells, u_f of a vanishing upper
    layer, simplified-model merge."""
    N = U.shape[1]
    rs, rf = P.rho_s, P.rho_f
    for i in range(ng, N - ng):
        m, n, hf = U[0, i], U[1, i], U[2, i]
        if S[S_H, i] <= P.h_dry:                               # dry mixture: no grains move
            M = rs * U[3, i] + rf * U[4, i]
            U[3, i] = 0.0
            U[4, i] = 0.0
            if hf > P.h_dry and rf > 0.0:
                U[5, i] += M / rf                              # momentum kept by the fluid
            elif hf <= P.h_dry:
                U[5, i] = 0.0
            continue
        v, u, uf = S[S_V, i], S[S_U, i], S[S_UF, i]
        Gp, Gm = S[S_W, i], S[S_W, i - 1]
        uup_p = u if Gp > 0.0 else S[S_U, i + 1]
        uup_m = S[S_U, i - 1] if Gm > 0.0 else u
        dG = dt / dx * (Gp - Gm)                               # (d_x G) dt
        hf2 = max(hf - dG, 0.0)
        nu, hfuf = fluid_momenta(n, u, uf, hf, hf2, n * u - dt / dx * (Gp * uup_p - Gm * uup_m),
                                 dG, P)
        U[2, i] = hf2
        U[3, i] = m * v
        U[4, i] = nu
        U[5, i] = hfuf


@kernel
def _diag_cell(phi, h, v, u, uf, A, divq, dGdx, P):
    """The diag column (rows DIAG_*) of one state."""
    Phi, tpsi, peb, pem, ps, psb = closure_state(phi, h, v, A, divq, P)
    T = coulomb_threshold(tpsi, psb, P)
    V = h * Phi + dGdx
    R = dissipation(phi, h, v, u, uf, V, Phi, ps, T, drag_beta(phi, P), A, divq, P)
    return Phi, peb, psb, tan_delta_eff(tpsi, P), R, V


@kernel
def _diagnostics(U, b, dx, ng, P, diag, srcL, sgnL, srcR, sgnR):
    """diag at the state in U (the output state of the step): centred q, A, divq, G with
    the first ghosts taken from the cells they copy (temporarily written, then restored)."""
    N = U.shape[1]
    gL, gR = ng - 1, N - ng
    keepL, keepR = U[:, gL].copy(), U[:, gR].copy()
    for g, src, sg in ((gL, srcL, sgnL), (gR, srcR, sgnR)):
        if src >= 0:
            for r_ in range(6):
                U[r_, g] = U[r_, src] * (sg if r_ >= 3 else 1.0)
    q = np.zeros(N)
    G = np.zeros(N)
    for j in range(gL, gR + 1):
        h, phi, v, u, uf = primitives(U, j, P)
        q[j] = (1.0 - phi) * (u - v)
        G[j] = U[1, j] * (u - v)
    e = _diag_cell(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, P)    # an empty, quiet cell
    for i in range(ng, N - ng):
        h, phi, v, u, uf = primitives(U, i, P)
        if (h == 0.0 and v == 0.0 and u == 0.0 and q[i - 1] == 0.0 and q[i] == 0.0
                and q[i + 1] == 0.0 and G[i - 1] == 0.0 and G[i + 1] == 0.0):
            r = e                        # the same values (u_f enters R only times V = 0)
        else:
            A = q[i] * (b[i + 1] - b[i - 1]) / (2.0 * dx)
            divq = (q[i + 1] - q[i - 1]) / (2.0 * dx)
            r = _diag_cell(phi, h, v, u, uf, A, divq, (G[i + 1] - G[i - 1]) / (2.0 * dx), P)
        for k in range(NDIAG):
            diag[k, i] = r[k]
    U[:, gL] = keepL
    U[:, gR] = keepR


@kernel
def source_step(U, b, dx, dt, ng, P, diag, rest):
    """One implicit source step of length dt on the interior (in place); see module doc.

    diag (6, N) gets Phi, p_e|b, p_s|b, tan delta_eff, R, V at the *output* state; rest (N,)
    int8 gets 1 where v == 0.0 after the Coulomb projection. Returns the number of cells in
    which dilation was limited by the available upper fluid. dt <= 0: diag and rest only,
    U untouched.
    """
    N = U.shape[1]
    nx = N - 2 * ng
    S = np.empty((NS, N))
    srcL, sgnL, srcR, sgnR = ghost_map(U, ng)
    if dt <= 0.0:                                   # diagnostics of the state only
        _diagnostics(U, b, dx, ng, P, diag, srcL, sgnL, srcR, sgnR)
        for i in range(ng, N - ng):
            rest[i] = 1 if U[3, i] == 0.0 else 0
        return 0
    _prepare(U, b, dx, dt, ng, P, S, srcL, srcR)
    lo, di, up, r, x = np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx)
    stick_set(U, S, b, dx, dt, ng, P, srcL, sgnL, srcR, sgnR, lo, di, up, r, x)
    nlim = _dilatancy_stage(U, S, dt, ng, P)
    _map_phi_parts(S, ng, srcL, srcR)
    relative_solve(U, S, b, dx, dt, ng, P, srcL, sgnL, srcR, sgnR, lo, di, up, r, x)  # A
    coulomb_stage(U, S, dt, ng, P, rest)                                            # B
    if one_fluid_velocity(P):
        for i in range(ng, N - ng):
            S[S_UF, i] = S[S_U, i]
    _map_ghosts(S, ng, srcL, sgnL, srcR, sgnR)
    _pore_flux(U, S, dx, dt, ng, P, srcL, srcR)
    _write_back(U, S, dx, dt, ng, P)
    _diagnostics(U, b, dx, ng, P, diag, srcL, sgnL, srcR, sgnR)
    return nlim
