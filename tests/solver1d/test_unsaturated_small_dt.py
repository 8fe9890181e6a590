"""A granular film beside a thick shearing cell on a sloping bed: one 1D source step.

The state is a row of examples/dem_collapse.toml after its second transport step at
cfl 0.0625 (closure C, K_p = 1e-4, critical-state p_eq, Kozeny-Carman drag, phi = 0.57,
saturated to its surface, a dry DEM sloping at 0.8 m/m along x): a 2.8 cm cell sliding at
1.29 m/s, and beside it, downslope, a film of 1.9e-6 m that the transport has just wetted.
Stage A's explicit Phi-parts at a face are the means of the two cells, so the thick
cell's basal Phi-pressure p_Phi|b (a dilating cell: suction) acts on the film's pore fluid
through the bed slope, and in Model (I) nothing but the film's own drag beta s holds it
(Model (II)'s Psi coupling ties the film's q to its neighbour's): in the run (dt = 0.01 s)
the film's pore fluid left the step at -978 m/s and, the mixture momentum kept, its grains
at 296 m/s; from the same state its grains left at 81-249 m/s at dt from 6e-4 to 4e-2 s. Such films are thinner the smaller dt (the transport wets
a cell by a flux times dt), which is why the 2D example blew up at cfl 0.0625 and not at
0.25 (docs/sources.md, step 4, "Phi-forces beside a film"; docs/convergence.md, "2D").
A face passes its Phi-force to a side whose drag is under a quarter of the other side's
in proportion to it (coupling.phi_force_share)."""
import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.numerics.sources.step import NDIAG, source_step

PHYS = dict(rho_s=2500.0, rho_f=1000.0, g=9.81, theta_deg=0.0, delta_deg=28.0, closure="C",
            K=1.0, K_p=1e-4, phi_stat=0.58, eta_f=1e-3, p_ref=1e4, phi_ref=0.58, lam=0.02,
            d=1e-3, kc=150.0, h_dry=1e-6)
NG = 2
# interior cells: the mass, its sheared edge, the film, then dry bed
H_M = [1.5, 1.473, 1.446, 2.812e-2, 1.909e-6, 0.0, 0.0, 0.0]
V = [0.0686, 0.0743, 0.125, 1.29, 1.15, 0.0, 0.0, 0.0]
U_PORE = [0.06, 0.06, 0.11, 0.191, 0.0, 0.0, 0.0, 0.0]
FILM = NG + 4


def state():
    """Conserved 1D state (6, N) with wall ghosts (mirrored, momenta negated: no pore
    flux through them), and the bed b (N): the DEM's slope of -0.8 m/m."""
    h = np.array(H_M)
    phi = np.where(h > 0.0, 0.57, 0.0)
    m, n = phi * h, (1.0 - phi) * h
    U = np.array([m, n, np.zeros_like(h), m * np.array(V), n * np.array(U_PORE),
                  np.zeros_like(h)])
    sgn = np.array([1.0, 1.0, 1.0, -1.0, -1.0, -1.0])[:, None]
    U = np.concatenate([sgn * U[:, NG - 1::-1], U, sgn * U[:, :-NG - 1:-1]], axis=1)
    b = 117.3 - 0.8 * (np.arange(U.shape[1]) - NG)
    b[:NG], b[-NG:] = b[2 * NG - 1:NG - 1:-1], b[-NG - 1:-2 * NG - 1:-1]
    return U, b


def speeds(U, i):
    """(v, u) of cell i: u the pore fluid's (rows n u + h_f u_f over n_a where h_f < 0)."""
    m, n, hf = U[0, i], U[1, i], U[2, i]
    na = n + min(hf, 0.0)
    nu = U[4, i] + (U[5, i] if hf < 0.0 else 0.0)
    return U[3, i] / m, nu / na


@pytest.mark.parametrize("model", ["I", "II"])
@pytest.mark.parametrize("dt", [4e-2, 1e-2, 2.5e-3])
def test_film_beside_a_thick_cell_keeps_its_speed(model, dt):
    """The film and the thick cell leave the step at speeds of the flow (|v|, |u| < 3 m/s;
    the input speeds are <= 1.29 m/s): without the share the Model (I) film left at
    |v| = 199-296 m/s, |u| = 655-978 m/s. The film dilates and turns unsaturated (its
    shear rate |v|/h_m ~ 6e5 1/s), n_a >= 0, and m and the fluid n + h_f of the row are
    kept."""
    P = make_params(pressure_model=model, **PHYS)
    U, b = state()
    U0 = U.copy()
    diag = np.zeros((NDIAG, U.shape[1]))
    rest = np.zeros(U.shape[1], dtype=np.int8)
    source_step(U, b, 1.0, dt, NG, P, diag, rest)
    assert np.isfinite(U).all()
    for i in (FILM - 1, FILM):
        v, u = speeds(U, i)
        assert abs(v) < 3.0 and abs(u) < 3.0, (i, v, u)
    assert U[2, FILM] < 0.0                                   # unsaturated
    assert U[1, FILM] + U[2, FILM] >= 0.0                     # n_a >= 0
    inner = slice(NG, U.shape[1] - NG)
    assert np.array_equal(U[0, inner], U0[0, inner])
    tot, tot0 = (U[1] + U[2])[inner].sum(), (U0[1] + U0[2])[inner].sum()
    assert abs(tot - tot0) <= 1e-14 * tot0
