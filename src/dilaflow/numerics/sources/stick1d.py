"""Stick/slip decision of the source step, taken before the coupling (docs/sources.md, step 2).

Backward Euler of drag + Model (II) stresses + Coulomb, for a cell whose grains end at rest
(v' = 0): the shear rate vanishes, so Phi = 0 and the friction threshold is the static one,
evaluated at the *end* state (q' = (1 - phi) u'); the grains' equation only fixes the
friction reaction

    tau dt = rho_s m v* + rho_f n_f (u* - u')            (the mixture impulse the fluid left)

and the cell sticks iff |tau| <= T(phi, h_m, v = 0, A', divq') with A' = q' d_x b,
divq' = d_x q' (centred, q' of the solve). The end pore velocity u' comes from the stage-A
solve (coupling.relative_solve) with the stuck grains held at v = 0: their pore
fluid has the mass rho_f n_f and sees only the fluid forces (drag against fixed grains,
Psi coupling), never the grain impulse that friction holds back.

Active set, removal only: every cell with grains starts stuck; solve, test, drop the cells
whose reaction exceeds the static threshold, repeat until no cell is dropped. Each pass
either confirms the set or shrinks it, so it ends (typically in 1-2 passes). The cells that
remain satisfy the stick condition for the solve of the final set: a fluid and a granular
mass at rest below threshold give u' = 0, q' = 0, p^e = 0 exactly.
"""

from dilaflow.jit import kernel
from dilaflow.model import closure_state, coulomb_threshold
from dilaflow.numerics.sources.cells1d import (S_H, S_PHI, S_V, S_U, S_Q, S_NF, S_STK, S_T,
    S_ACT, S_PIPHI, S_PBPHI, S_V0, S_U0, S_PIP0, S_PBP0, EPS_PHASE)
from dilaflow.numerics.sources.coupling import relative_solve

MAX_PASSES = 64     # removal passes (each drops >= 1 cell or ends); the rest stays held


@kernel
def _has_grains(U, S, i, P):
    h = S[S_H, i]
    return h > P.h_dry and U[0, i] > EPS_PHASE * h


@kernel
def _end_q(S, j, ng, srcL, sgnL, srcR, sgnR):
    """q' = (1 - phi)(u - v) of cell j after a solve; the first ghosts take that of the cell
    they copy (sign for a wall), an unmapped ghost its input (relaxed) q."""
    N = S.shape[1]
    src, sg = j, 1.0
    if j < ng or j >= N - ng:
        if j == ng - 1 and srcL >= 0:
            src, sg = srcL, sgnL
        elif j == N - ng and srcR >= 0:
            src, sg = srcR, sgnR
        else:
            return S[S_Q, j]
    return sg * (1.0 - S[S_PHI, src]) * (S[S_U, src] - S[S_V, src])


@kernel
def _restore(S, ng):
    """Input velocities and Phi-parts (copies in S_V0, S_U0, S_PIP0, S_PBP0) of the
    interior; Phi-parts zero where the grains are held (Phi = 0 at rest)."""
    N = S.shape[1]
    for i in range(ng, N - ng):
        S[S_V, i], S[S_U, i] = S[S_V0, i], S[S_U0, i]
        if S[S_STK, i] > 0.0:
            S[S_PIPHI, i], S[S_PBPHI, i] = 0.0, 0.0
        else:
            S[S_PIPHI, i], S[S_PBPHI, i] = S[S_PIP0, i], S[S_PBP0, i]


@kernel
def _map_phi_ghosts(S, ng, srcL, srcR):
    """First ghosts that copy a cell take its (current) Phi-parts."""
    N = S.shape[1]
    if ng == 0:
        return
    if srcL >= 0 and S[S_ACT, ng - 1] > 0.0:
        S[S_PIPHI, ng - 1], S[S_PBPHI, ng - 1] = S[S_PIPHI, srcL], S[S_PBPHI, srcL]
    if srcR >= 0 and S[S_ACT, N - ng] > 0.0:
        S[S_PIPHI, N - ng], S[S_PBPHI, N - ng] = S[S_PIPHI, srcR], S[S_PBPHI, srcR]


@kernel
def _test_pass(U, S, b, dx, dt, ng, P, srcL, sgnL, srcR, sgnR):
    """Stick test of every held cell at the solve in S; drops (S_STK = 0) the cells whose
    reaction exceeds the static threshold, stores T = T_static for the others.
    Returns the number of cells dropped."""
    N = U.shape[1]
    dropped = 0
    rs, rf = P.rho_s, P.rho_f
    for i in range(ng, N - ng):
        if S[S_STK, i] <= 0.0:
            continue
        q = _end_q(S, i, ng, srcL, sgnL, srcR, sgnR)
        qm = _end_q(S, i - 1, ng, srcL, sgnL, srcR, sgnR)
        qp = _end_q(S, i + 1, ng, srcL, sgnL, srcR, sgnR)
        A = q * (b[i + 1] - b[i - 1]) / (2.0 * dx)
        divq = (qp - qm) / (2.0 * dx)
        r = closure_state(S[S_PHI, i], S[S_H, i], 0.0, A, divq, P)
        T0 = coulomb_threshold(r[1], r[5], P)
        tau = rs * U[0, i] * S[S_V0, i] + rf * S[S_NF, i] * (S[S_U0, i] - S[S_U, i])
        if abs(tau) <= T0 * dt:
            S[S_T, i] = T0
        else:
            S[S_STK, i] = 0.0
            dropped += 1
    return dropped


@kernel
def stick_set(U, S, b, dx, dt, ng, P, srcL, sgnL, srcR, sgnR, lo, di, up, r, x):
    """Final stuck set in row S_STK (1 = the grains end at rest, T = T_static in S_T).

    Needs S from source_step1d._prepare (rows S_V0, S_U0, S_PIP0, S_PBP0 filled there). On return
    S_V, S_U are the input velocities again and the Phi-parts are those of the final set
    (zero in stuck cells; first ghosts mapped). lo, di, up, r, x: size-nx scratch.
    Returns the number of stuck cells."""
    N = U.shape[1]
    nstk = 0
    for i in range(ng, N - ng):
        S[S_STK, i] = 1.0 if _has_grains(U, S, i, P) else 0.0
        nstk += int(S[S_STK, i])
    for _ in range(MAX_PASSES):
        if nstk == 0:
            break
        _restore(S, ng)
        _map_phi_ghosts(S, ng, srcL, srcR)
        relative_solve(U, S, b, dx, dt, ng, P, srcL, sgnL, srcR, sgnR, lo, di, up, r, x)
        dropped = _test_pass(U, S, b, dx, dt, ng, P, srcL, sgnL, srcR, sgnR)
        nstk -= dropped
        if dropped == 0:
            break
    _restore(S, ng)
    _map_phi_ghosts(S, ng, srcL, srcR)
    return nstk
