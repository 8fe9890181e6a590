"""The thickness reconstruction of the transport (muscl._thick, RECON_THICKNESS:
docs/numerics.md §2): the well-balance, conservation and positivity tests of the surface
reconstruction (test_transport1d.py, test_unsaturated_transport.py) run with it, a fluid
held in h_m (phi = 0, h_f = 0) against an emerged shore, and its face values against the
formulas of Audusse et al. (2004, Sec. 2.3)."""
import numpy as np
import pytest

import test_transport1d as T1
import test_unsaturated_transport as TU
from dilaflow.model.params import make_params
from dilaflow.numerics.transport.muscl import (LIM_MC, LIM_MINMOD, RECON_THICKNESS, _surf,
                                               _thick, fluid_surface, limiter_code)
from dilaflow.solvers.record1d import NG, Grid, initial_state

I = slice(NG, -NG)
THICK = [(2, limiter_code("minmod", "thickness")), (2, limiter_code("mc", "thickness"))]


def test_limiter_codes():
    assert limiter_code("minmod", "surfaces") == LIM_MINMOD
    assert limiter_code("mc", "surfaces") == LIM_MC
    assert limiter_code("mc", "thickness") == LIM_MC + RECON_THICKNESS


def test_face_values_are_those_of_the_limited_thickness_column_and_surface():
    """One cell, minmod, a fluid over a mixture over a sloping bed: eta, h_m and H = eta -
    bt at the faces are the cell value -/+ half the minmod slope (to round-off), bt and
    zeta follow from them; the surface reconstruction's h_m at the faces is not that of
    the limited h_m."""
    bt = np.array([0.30, 0.20, 0.05])
    hm = np.array([0.10, 0.12, 0.20])
    hf = np.array([0.05, 0.10, 0.20])
    eta = bt + hm + hf
    H = hm + hf
    mm = lambda a, b: 0.0 if a * b <= 0 else (a if abs(a) < abs(b) else b)  # noqa: E731
    half = lambda v: 0.5 * mm(v[1] - v[0], v[2] - v[1])  # noqa: E731
    bm, bp, zm, zp, em, ep = _thick(bt[1], bt[1] + hm[1], *hm, *hf, *eta, LIM_MINMOD)
    for got, want in ((em, eta[1] - half(eta)), (ep, eta[1] + half(eta)),
                      (em - bm, H[1] - half(H)), (ep - bp, H[1] + half(H)),
                      (zm - bm, hm[1] - half(hm)), (zp - bp, hm[1] + half(hm))):
        assert abs(got - want) <= 1e-15, (got, want)
    sm = _surf(*bt, *(bt + hm), *eta, LIM_MINMOD)
    assert abs((sm[3] - sm[1]) - (hm[1] + half(hm))) > 1e-3


def test_a_flat_bed_stays_flat_at_the_faces():
    """bt = 0: eta == H bitwise, so bt is 0 at both faces exactly (§5's momentum argument),
    for random two-layer columns."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        hm, hf = rng.uniform(0, 1, 3), rng.uniform(0, 1, 3)
        eta = [fluid_surface(0.0, hm[k], hf[k]) for k in range(3)]
        bm, bp, *_ = _thick(0.0, hm[1], *hm, *hf, *eta, LIM_MINMOD)
        assert bm == 0.0 and bp == 0.0


@pytest.mark.parametrize("theta", [0.0, 12.0])
@pytest.mark.parametrize("order,lim", THICK)
def test_lake_at_rest_with_island(theta, order, lim):
    T1.test_lake_at_rest_with_island(theta, order, lim)


@pytest.mark.parametrize("order,lim", THICK)
def test_conservation_periodic_flat(order, lim):
    T1.test_conservation_periodic_flat(order, lim)


@pytest.mark.parametrize("order,lim", THICK)
def test_positivity_one_stage(order, lim):
    T1.test_positivity_one_stage(order, lim)


@pytest.mark.parametrize("lim", [lim for _, lim in THICK])
def test_fluid_at_rest_over_mass_at_rest(lim):
    """test_transport1d's mass at rest under a fluid at rest, with this reconstruction."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=8.0, h_dry=1e-10)
    nx, L = 100, 10.0
    x = (np.arange(nx) + 0.5) * L / nx
    grid = Grid(P, x, T1.bumpy(x), ("wall", "wall"))
    hm = np.where(np.abs(x - 5) < 1.5, 0.2 * np.cos((x - 5) * np.pi / 3) ** 2, 0.0)
    hf = 1.5 - 5.0 * np.tan(P.theta) - grid.bt[I] - hm
    z = np.zeros(nx)
    U = initial_state(grid, dict(phi=np.full(nx, 0.6), h_m=hm, h_f=hf, v=z, u=z, u_f=z))
    U1 = T1.stage(P, grid, U, 0.01, np.ones(grid.N, np.int8), 2, lim)
    assert np.array_equal(U1[:2, I], U[:2, I])
    assert np.max(np.abs(U1[2, I] - U[2, I])) <= 1e-14
    assert np.max(np.abs(U1[4:, I])) <= 1e-14
    assert np.max(np.abs(U1[3, I])) > 1e-6


@pytest.mark.parametrize("theta", [0.0, 12.0])
@pytest.mark.parametrize("order,lim", [(2, 0), (2, 1)] + THICK)
def test_a_fluid_held_in_h_m_against_an_emerged_shore_stays_at_rest(theta, order, lim):
    """A lake in the mixture layer with phi = 0 (zeta flat, h_f = 0) over the bumpy bed
    with an island (dry cells): every increment <= 1e-14 with either reconstruction."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=theta, h_dry=1e-10)
    nx, L = 200, 10.0
    x = (np.arange(nx) + 0.5) * L / nx
    grid = Grid(P, x, T1.bumpy(x), ("wall", "wall"))
    hm = np.maximum(0.6 - 5.0 * np.tan(P.theta) - grid.bt[I], 0.0)
    assert np.sum(hm == 0.0) > 5
    z = np.zeros(nx)
    U = initial_state(grid, dict(phi=z, h_m=hm, h_f=z, v=z, u=z, u_f=z))
    U1 = T1.stage(P, grid, U, 0.01, np.zeros(grid.N, np.int8), order, lim)
    assert np.max(np.abs(U1[:, I] - U[:, I])) <= 1e-14


@pytest.mark.parametrize("theta", [0.0, 8.0])
@pytest.mark.parametrize("order,lim", THICK)
def test_water_table_inside_a_resting_column_1d(theta, order, lim):
    TU.test_water_table_inside_a_resting_column_1d(theta, order, lim)


@pytest.mark.parametrize("order,lim", THICK)
def test_lake_beside_a_deposit_at_its_water_table_1d(order, lim):
    TU.test_lake_beside_a_deposit_at_its_water_table_1d(order, lim)


@pytest.mark.parametrize("order,lim", THICK)
def test_water_table_inside_a_resting_column_2d(order, lim):
    TU.test_water_table_inside_a_resting_column_2d(order, lim)


@pytest.mark.xfail(strict=True, reason="a dry column (H = s = 0) has the limited bt at its "
                   "faces, the rho_f = 0 model's column (H = h_m) bt = zeta - h_m "
                   "(docs/numerics.md §2)")
@pytest.mark.parametrize("order,lim", THICK)
def test_a_dry_column_moves_as_the_grains_of_the_rho_f_zero_model(order, lim):
    TU.test_a_dry_column_moves_as_the_grains_of_the_rho_f_zero_model(order, lim)


@pytest.mark.parametrize("order,lim", THICK)
def test_y_invariant_2d_stage_equals_1d_with_signed_h_f(order, lim):
    TU.test_y_invariant_2d_stage_equals_1d_with_signed_h_f(order, lim)


@pytest.mark.parametrize("lim", [lim for _, lim in THICK])
def test_positivity_with_signed_h_f_one_stage(lim):
    """test_unsaturated_transport's random signed-h_f states (60 seeds, both orders)."""
    rng = np.random.default_rng(17)
    for seed in rng.integers(0, 2 ** 31 - 1, 60):
        for order in (1, 2):
            TU.test_positivity_with_signed_h_f_one_stage.hypothesis.inner_test(
                int(seed), order, lim)
