"""Stick/slip decision of the source step before the coupling (numerics/sources/stick.py,
docs/sources.md step 2): a mass held by friction leaves its pore fluid at rest."""
import math

import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.numerics.ghosts import BC_WALL, NO_VALUES, fill_sides
from dilaflow.numerics.sources.diagnostics import DIAG_PE_BASE
from dilaflow.numerics.sources.step import source_step
from sources1d_helpers import to_conserved, from_conserved

# constants these tests were sized with (where they differ from model.params.DEFAULTS)
SIZED = dict(phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)

NG = 2


def momentum(U, P):
    return P.rho_s * U[3] + P.rho_f * (U[4] + U[5])


@pytest.mark.parametrize("closure", ["C", "A52"])
@pytest.mark.parametrize("model", ["I", "II"])
def test_held_column_gives_no_pore_flow(closure, model):
    """A submerged column (4.8 cm, phi = 0.6, walls) whose grains got the transport step's
    pressure-gradient push at the edge (v* = 2e-2 m/s in the last cell, 3e-4 in the one
    before, fluid at rest): friction holds it (delta = 30 deg; closure C: its dilatancy
    angle, A52: a steeper friction, tan delta = 2), so backward Euler gives v = u = u_f = 0
    and p^e = 0 (docs/sources.md step 2; with a local stick test after the coupling, Model
    II gives |u| ~ 2e-4 m/s next to the edge here). Bounds: v == 0 exactly,
    |u| <= 1e-12 m/s, |p_e_base| <= 1e-9 Pa, phi unchanged, n + h_f per cell to 1e-15."""
    delta = 30.0 if closure == "C" else math.degrees(math.atan(2.0))
    P = make_params(rho_s=2500.0, rho_f=1010.0, closure=closure, pressure_model=model,
                    delta_deg=delta, K=1.92, eta_f=0.0121, d=2.25e-4, h_dry=1e-6,
                    p_ref=SIZED["p_ref"], phi_stat=SIZED["phi_stat"], delta_c=SIZED["delta_c"])
    nx, dx, dt = 24, 0.005, 2.27e-3
    hm = np.where(np.arange(nx) < 12, 0.048, 0.0)
    v = np.zeros(nx)
    v[11], v[10] = 2e-2, 3e-4
    U = np.zeros((6, nx + 2 * NG))
    U[:, NG:-NG] = to_conserved(0.6, hm, 0.1 - hm, v, 0.0, 0.0)
    fill_sides(U, NG, BC_WALL, BC_WALL, NO_VALUES[:2])   # the 1D solver's fill
    U0 = U.copy()
    diag = np.zeros((6, U.shape[1]))
    rest = np.zeros(U.shape[1], dtype=np.int8)
    source_step(U, np.zeros(U.shape[1]), dx, dt, NG, P, diag, rest)
    i = slice(NG, -NG)
    phi, h, hf, v1, u1, uf1 = from_conserved(U[:, i], P.h_dry)
    assert np.all(U[3, i] == 0.0) and np.all(rest[i][:12] == 1)
    assert np.max(np.abs(u1)) <= 1e-12 and np.max(np.abs(uf1)) <= 1e-12
    assert np.max(np.abs(diag[DIAG_PE_BASE, i])) <= 1e-9
    assert np.all(U[0, i] == U0[0, i]) and np.all(U[1, i] == U0[1, i])
    assert np.max(np.abs(U[1, i] + U[2, i] - U0[1, i] - U0[2, i])) <= 1e-15


def test_stick_set_releases_a_pushed_edge():
    """The same column with a push above threshold at the edge (v* = 1 m/s, tan delta = 0.3):
    the edge cell slides (v > 0, its momentum drops by at most T dt), the interior stays held
    (v == 0 exactly in the first 10 cells), and the total momentum does not grow."""
    P = make_params(rho_s=2500.0, rho_f=1010.0, closure="C", pressure_model="II",
                    delta_deg=math.degrees(math.atan(0.3)), K=1.92, eta_f=0.0121,
                    d=2.25e-4, h_dry=1e-6)
    nx, dx, dt = 24, 0.005, 2.27e-3
    hm = np.where(np.arange(nx) < 12, 0.048, 0.0)
    v = np.zeros(nx)
    v[11] = 1.0
    U = np.zeros((6, nx + 2 * NG))
    U[:, NG:-NG] = to_conserved(0.6, hm, 0.1 - hm, v, 0.0, 0.0)
    fill_sides(U, NG, BC_WALL, BC_WALL, NO_VALUES[:2])   # the 1D solver's fill
    M0 = momentum(U, P)[NG:-NG].sum()
    diag = np.zeros((6, U.shape[1]))
    rest = np.zeros(U.shape[1], dtype=np.int8)
    source_step(U, np.zeros(U.shape[1]), dx, dt, NG, P, diag, rest)
    vv = U[3, NG:-NG] / np.maximum(U[0, NG:-NG], 1e-300)
    assert vv[11] > 0.5 and rest[NG + 11] == 0
    assert np.all(U[3, NG:NG + 10] == 0.0)
    assert 0.0 < momentum(U, P)[NG:-NG].sum() <= M0
