"""How the velocities of the phases are tied: the velocity model ((4.33)-(4.34),
docs/model.md §5) and the rigid drag (limit 3, §6), the switches of Params that the
numerical scheme asks these functions about, never reads (docs/architecture.md, "Layers").
"""
from dilaflow.jit import kernel


@kernel
def one_fluid_velocity(P):
    """True in the simplified model (4.33)-(4.34): one fluid velocity, u_f = u, so the
    momentum N u of all the fluid is the unknown and no exchange acts between the layers."""
    return P.simplified == 1


@kernel
def drag_is_rigid(P):
    """True with rigid drag (beta -> infinity, limit 3): u = v, q = (1 - phi)(u - v) = 0,
    so the drag has no relative velocity to act on and dissipates nothing."""
    return P.rigid_drag == 1


@kernel
def fluid_at_pore_velocity(n, h_f, P):
    """N_f, the fluid thickness that moves with the pore-fluid velocity u: the pore fluid
    n = (1 - phi) h_m, plus the upper layer h_f in the simplified model (4.33)-(4.34)."""
    return n + (h_f if P.simplified == 1 else 0.0)


@kernel
def fluid_share_of_grain_impulse(dt, beta, h_m, n_f, P):
    """c in [0, 1]: the part of a change of the grain velocity over dt that the pore fluid
    follows through the implicit drag (stage B, docs/sources.md): with bh = dt beta h_m,
    c = bh / (rho_f N_f + bh); c = 1 with rigid drag (u = v, limit 3). h_m is the drag
    thickness: the saturated thickness s of an unsaturated column (docs/model.md §11.3)."""
    if P.rigid_drag == 1:
        return 1.0
    bh = dt * beta * h_m
    return bh / (P.rho_f * n_f + bh) if bh > 0.0 else 0.0
