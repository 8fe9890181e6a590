"""Pointwise cell primitives and MUSCL slopes of the transport, one code for 1D and 2D
(transport/stage.py reconstructs each cell along each direction with them): the
surface-type variables bt, zeta, eta limited (_surf) or, on request, the thickness h_m,
the column H and eta (_thick), with the order-1 fallback (_admissible): docs/numerics.md
§2; unsaturated cells (h_f < 0): §13.
"""
from dilaflow.jit import kernel
from dilaflow.model.pressure import saturated_thickness
from dilaflow.numerics.sources.cells import EPS_PHASE, pore_fluid
from dilaflow.numerics.state import COMP, ROW_HF, ROW_M, ROW_MV, ROW_N

LIM_MINMOD = 0
LIM_MC = 1
RECON_SURFACES = 0      # added to the limiter code (limiter_code): the reconstruction
RECON_THICKNESS = 2
LIMITERS = {"minmod": LIM_MINMOD, "mc": LIM_MC}
RECONSTRUCTIONS = {"surfaces": RECON_SURFACES, "thickness": RECON_THICKNESS}


def limiter_code(limiter, reconstruction):
    """The integer `lim` of the transport kernels: the limiter of the slopes plus the
    reconstructed variables (docs/numerics.md §2; defaults: solvers/defaults.py)."""
    return LIMITERS[limiter] + RECONSTRUCTIONS[reconstruction]


@kernel(forceinline=True)
def cell_velocities(m, n, q_m, q_n, h_dry):
    """(v, u) of a mixture cell; a dry mixture has v = u = 0, an absent phase moves with
    the other one (phi -> 0: the mixture mass moves with u; phi -> 1: u = v)."""
    h = m + n
    if h <= h_dry:
        return 0.0, 0.0
    small = EPS_PHASE * h
    if m > small and n > small:
        return q_m / m, q_n / n
    if m > small:
        return q_m / m, q_m / m
    return q_n / n, q_n / n


@kernel(forceinline=True)
def layer_velocities(m, n, hf, q_m, q_n, q_f, h_dry):
    """(v, u, u_f) of a cell from its masses m, n, h_f and momenta q_m = m v, q_n = n u,
    q_f = h_f u_f: the one reading of the state in the transport and the reductions
    (docs/numerics.md §13), its pore fluid that of the source step (cells.pore_fluid).
    h_f >= 0: cell_velocities, u_f = q_f / h_f (0 for an upper fluid thinner than h_dry);
    h_f < 0: u = u_f = (q_n + q_f) / n_a; an absent phase (m or n_a <= EPS_PHASE h_m)
    moves with the other one; a dry mixture has 0."""
    if hf >= 0.0:
        v, u = cell_velocities(m, n, q_m, q_n, h_dry)
        return v, u, (q_f / hf if hf > h_dry else 0.0)
    h = m + n
    if h <= h_dry:
        return 0.0, 0.0, 0.0
    na, qa = pore_fluid(n, hf, q_n, q_f)      # the source step's reading of the pore fluid
    small = EPS_PHASE * h
    if m > small:
        v = q_m / m
        u = qa / na if na > small else v
    else:
        u = qa / na if na > small else 0.0
        v = u
    return v, u, u


@kernel(inline="always")   # array arguments: a call costs ~25 ns
def velocities(U, j, i, a, h_dry):
    """(v, u, u_f) of component a of cell (j, i) of a state U (layer_velocities: dry
    layers 0, u_f = u where h_f < 0)."""
    o = ROW_MV + COMP * a
    return layer_velocities(U[ROW_M, j, i], U[ROW_N, j, i], U[ROW_HF, j, i], U[o, j, i],
                            U[o + 1, j, i], U[o + 2, j, i], h_dry)


@kernel(forceinline=True)
def water_rise(m, n, hf):
    """eta - zeta of a cell (zeta = bt + h_m the grain top, eta the fluid surface): h_f
    where h_f >= 0; s - h_m = h_f / (1 - phi) in [-h_m, 0) where h_f < 0 (eta = bt + s the
    water table, s = pressure.saturated_thickness, docs/model.md §11.1)."""
    if hf >= 0.0:
        return hf
    h = m + n
    if h <= 0.0:
        return 0.0
    if n + hf <= 0.0:                  # no pore fluid: s = 0 exactly
        return -h
    return saturated_thickness(m / h, h, hf) - h


@kernel(forceinline=True)
def fluid_surface(bt, h, w):
    """eta = bt + h_m + w of a cell (w = water_rise); an unsaturated column's as bt + (h_m + w),
    bt + s, so that a dry column (s = 0, w = -h_m) has eta = bt exactly: its water table on
    its bed (the reconstruction of a dry column then has no round-off slope of s)."""
    if w >= 0.0:
        return bt + h + w
    return bt + (h + w)


@kernel(forceinline=True)
def minmod(a, b):
    if a * b <= 0.0:
        return 0.0
    return a if abs(a) < abs(b) else b


@kernel(forceinline=True)
def limited_slope(a, b, lim):
    """Limited slope (per cell) from the left and right differences a, b."""
    if lim == LIM_MINMOD or a * b <= 0.0:
        return minmod(a, b)
    s = min(2.0 * abs(a), 2.0 * abs(b), 0.5 * abs(a + b))   # monotonised centred
    return s if a > 0.0 else -s


@kernel(forceinline=True)
def _slope(wl, wc, wr, lim):
    return limited_slope(wc - wl, wr - wc, lim)


@kernel(forceinline=True)
def _admissible(bc, zc, ec, bm, bp, zm, zp, em, ep):
    """The face values (bm, bp, zm, zp, em, ep) of a cell, or its cell values (order 1)
    where a face thickness would be negative: h_m < 0, a saturated cell's (eta >= zeta)
    upper fluid < 0, or an unsaturated cell's face outside bt <= eta <= zeta."""
    if zm < bm or zp < bp:
        return bc, bc, zc, zc, ec, ec
    if ec >= zc:                          # saturated: an upper fluid >= 0 at both faces
        if em < zm or ep < zp:
            return bc, bc, zc, zc, ec, ec
    elif em < bm or ep < bp or em > zm or ep > zp:   # unsaturated: bt <= eta <= zeta
        return bc, bc, zc, zc, ec, ec
    return bm, bp, zm, zp, em, ep


@kernel(forceinline=True)
def _surf(bl, bc, br, zl, zc, zr, el, ec, er, lim):
    """RECON_SURFACES: bt, zeta, eta limited, the thicknesses their differences."""
    sb = 0.5 * _slope(bl, bc, br, lim)
    sz = 0.5 * _slope(zl, zc, zr, lim)
    se = 0.5 * _slope(el, ec, er, lim)
    return _admissible(bc, zc, ec, bc - sb, bc + sb, zc - sz, zc + sz, ec - se, ec + se)


@kernel(forceinline=True)
def _thick(bc, zc, hl, hc, hr, wl, wc, wr, el, ec, er, lim):
    """RECON_THICKNESS: the thickness h_m, the column H = h_m + w = eta - bt (w =
    water_rise) and the fluid surface eta limited, bt = eta - H and zeta = eta - (H - h_m)
    at each face (Audusse et al. 2004, Sec. 2.3; what stays flat at rest:
    docs/numerics.md §2)."""
    Hl, Hc, Hr = hl + wl, hc + wc, hr + wr
    sh = 0.5 * _slope(hl, hc, hr, lim)
    sH = 0.5 * _slope(Hl, Hc, Hr, lim)
    se = 0.5 * _slope(el, ec, er, lim)
    em, ep = ec - se, ec + se
    Hm, Hp = Hc - sH, Hc + sH
    return _admissible(bc, zc, ec, em - Hm, ep - Hp, em - (Hm - (hc - sh)),
                       ep - (Hp - (hc + sh)), em, ep)
