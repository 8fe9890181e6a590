"""Unit tests of the 1D transport kernels (one RK stage, no source step): conservation,
well-balance, positivity, wall flux, HLL limits, the hyperbolicity criterion."""
import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.numerics.ghosts import BC_CODES, fill_rest
from dilaflow.numerics.hyperbolic import two_layer_hyperbolic
from dilaflow.numerics.reductions import wave_speed_bound
from dilaflow.numerics.transport.flux import hll_coefficients
from dilaflow.numerics.transport.stage import StageWork, stage1
from dilaflow.solvers.defaults import DEFAULT_CFL
from dilaflow.solvers.record1d import NG, Grid, initial_state

P0 = make_params(rho_s=2500.0, rho_f=1000.0, h_dry=1e-10)
I = slice(NG, -NG)


def stage(P, grid, U, dt, rest, order=2, lim=0):
    """One forward-Euler transport stage (the 2D stage on one row of cells); returns the
    new state (ghosts as U)."""
    grid.fill(U, rest)
    w = StageWork(1, grid.N, 1)
    U1 = U.copy()
    stage1(U, U, U1, grid.bt, rest, (w.W,) + w.args(), 0.0, 1.0, dt / grid.dx, NG, order,
           lim, P)
    return U1


def random_fields(rng, nx, dry=0.2):
    wet_m = rng.random(nx) > dry
    wet_f = rng.random(nx) > dry
    return dict(phi=rng.uniform(0.3, 0.7, nx), h_m=rng.uniform(0, 1, nx) * wet_m,
                h_f=rng.uniform(0, 1, nx) * wet_f, v=rng.normal(0, 1, nx),
                u=rng.normal(0, 1, nx), u_f=rng.normal(0, 1, nx))


def momentum(P, U):
    return float(np.sum(P.rho_s * U[3, I] + P.rho_f * (U[4, I] + U[5, I])))


def test_hll_coefficients_upwind_and_symmetric():
    assert hll_coefficients(0.5, 2.0) == (1.0, 0.0, 0.0)      # all waves to the right
    assert hll_coefficients(-2.0, -0.5) == (0.0, 1.0, 0.0)
    aL, aR, d = hll_coefficients(-1.0, 1.0)
    assert (aL, aR, d) == (0.5, 0.5, -0.5)


def plateaus(f, at_rest):
    """Each run of adjacent resting cells (periodic) takes the h_m and phi of its first
    cell, so that the two sides of every blocked interface are equal (their reconstructed
    values too: a limited slope is 0 beside an equal neighbour)."""
    nx = at_rest.size
    s = int(np.argmin(at_rest))                  # a moving cell (the tests have one)
    for k in range(1, nx + 1):
        i, j = (s + k) % nx, (s + k - 1) % nx
        if at_rest[i] and at_rest[j]:
            f["h_m"][i], f["phi"][i] = f["h_m"][j], f["phi"][j]


@pytest.mark.parametrize("order,lim", [(1, 0), (2, 0), (2, 1)])
def test_conservation_periodic_flat(order, lim):
    """m, h_m + h_f and total momentum rho_s m v + rho_f (n u + h_f u_f): flux form on a
    flat periodic bed -> round-off (1e-14 relative), with wet/dry cells and random rest.
    At a blocked interface the grain-pressure force is paired only where neither side is
    pushed harder than the contact bound allows (flux.blocked_contact: a dry side,
    or a film beside a thicker column, receives less than the other side gives,
    test_blocked_interface_bounds_the_force_on_a_film): so no resting cell is beside a dry
    cell, and each run of resting cells is a plateau (its blocked faces have equal sides,
    where the pair is exact)."""
    rng = np.random.default_rng(7)
    nx = 64
    x = (np.arange(nx) + 0.5) / nx
    blocked = 0
    for _ in range(10):
        grid = Grid(P0, x, np.zeros(nx), ("periodic", "periodic"))
        f = random_fields(rng, nx)
        wet = f["h_m"] > 0.0
        beside_wet = wet & np.roll(wet, 1) & np.roll(wet, -1)
        at_rest = (rng.random(nx) > 0.5) & beside_wet
        blocked += int(np.sum(at_rest & np.roll(at_rest, 1)))
        plateaus(f, at_rest)
        U = initial_state(grid, f)
        rest = np.zeros(grid.N, np.int8)
        rest[I] = at_rest
        fill_rest(rest, NG, 0, 0)
        U1 = stage(P0, grid, U, 1e-3, rest, order, lim)
        vol = U[:3, I].sum()
        assert abs(U1[0, I].sum() - U[0, I].sum()) <= 1e-14 * vol
        assert abs(U1[:3, I].sum() - vol) <= 1e-14 * vol
        scale = np.sum(np.abs([P0.rho_s * U[3, I], P0.rho_f * U[4, I], P0.rho_f * U[5, I]]))
        assert abs(momentum(P0, U1) - momentum(P0, U)) <= 1e-14 * scale
    assert blocked >= 10                          # the runs had blocked interfaces


@pytest.mark.parametrize("order", [1, 2])
def test_blocked_interface_bounds_the_force_on_a_film(order):
    """A resting column (h_c = 0.5 m, flagged) beside a resting film (1 mm, flagged) with a
    dry bed beyond, flat, no fluid, one stage. The column keeps the full HLL share of the
    pressure difference, aR (p_c - p_f) towards the film (the driving force the source
    step tests); the film receives only the contact force c phi h_f (h_c - h_f) of the
    column's stress over its own height (flux.blocked_contact), plus its own
    share towards the dry side: its velocity stays ~ g h_c dt / dx (given the HLL share it
    would be ~60 m/s)."""
    P = make_params(rho_s=2500.0, rho_f=0.0, h_dry=1e-10)
    nx, dx, dt, phi, hc, hf = 12, 0.1, 0.01, 0.6, 0.5, 1e-3
    x = (np.arange(nx) + 0.5) * dx
    h = np.where(x < 0.6, hc, 0.0)                # column: cells 0-5
    h[6] = hf                                     # the film; cells 7-11 dry
    z = 0 * x
    grid = Grid(P, x, z, ("wall", "wall"))
    U = initial_state(grid, dict(phi=np.full(nx, phi), h_m=h, h_f=z, v=z, u=z, u_f=z))
    rest = np.zeros(grid.N, np.int8)
    rest[NG:NG + 7] = 1
    fill_rest(rest, NG, 0, 0)
    U1 = stage(P, grid, U, dt, rest, order)
    g = P.g_n
    p = lambda hm: 0.5 * g * phi * hm ** 2        # grain pressure (rho_f = 0)
    hl, hr = (hf, hf) if order == 1 else (1.5 * hf, 0.5 * hf)   # the film's face values
    k = NG + 6                                    # the film
    assert np.all(U1[0, NG:NG + 12] == U[0, NG:NG + 12])     # no mass moved
    column = dt / dx * 0.5 * (p(hc) - p(hl))      # aL = aR = 1/2: speeds +-sqrt(g h_c)
    assert abs(U1[3, k - 1] - column) <= 1e-12 * column
    assert np.all(U1[3, NG:k - 1] == 0.0)         # plateau: nothing inside the column
    film = dt / dx * (p(hl) + g * phi * hl * (hc - hl) - 0.5 * p(hr))   # film | dry: 1/2
    assert abs(U1[3, k] - film) <= 1e-12 * film
    v_film = U1[3, k] / U1[0, k]
    assert 0.0 < v_film <= 2.0 * g * hc * dt / dx


@pytest.mark.parametrize("order", [1, 2])
def test_blocked_interface_gives_a_dry_cell_no_grain_force(order):
    """A resting layer (flagged) beside a dry cell that a moving film wets within the same
    stage: the dry side of the blocked interface gets no grain-pressure force (with the
    resting layer's HLL-weighted pressure and no mass it would make 1e3 m/s films), and the
    new film's grain velocity stays within the speeds of its neighbours."""
    P = make_params(rho_s=2500.0, rho_f=0.0, h_dry=1e-10)
    nx = 12
    x = (np.arange(nx) + 0.5) * 0.1
    h = np.where(x < 0.5, 0.03, 0.0)           # resting layer, cells 0-4
    h[6:] = 1e-4                                 # thin film moving towards it
    v = np.where(x > 0.6, -0.2, 0.0)
    grid = Grid(P, x, np.zeros(nx), ("wall", "wall"))
    U = initial_state(grid, dict(phi=np.full(nx, 0.6), h_m=h, h_f=0 * x, v=v, u=v,
                                 u_f=0 * x))
    rest = np.zeros(grid.N, np.int8)
    rest[NG:NG + 5] = 1
    fill_rest(rest, NG, 0, 0)
    U1 = stage(P, grid, U, 0.01, rest, order)
    k = NG + 5                                   # the dry cell
    assert U1[0, k] > 1e-7                       # the film reached it
    assert abs(U1[3, k] / U1[0, k]) <= 0.2 + np.sqrt(P.g_n * 1e-4)
    assert np.all(U1[0, NG:k] == U[0, NG:k])     # the resting layer kept its mass


def bumpy(x):
    return 0.3 * np.exp(-(x - 3) ** 2 / 0.3) + 0.8 * np.exp(-(x - 7) ** 2 / 0.2) \
        + 0.05 * np.sin(5 * x)


@pytest.mark.parametrize("theta", [0.0, 12.0])
@pytest.mark.parametrize("order,lim", [(1, 0), (2, 0), (2, 1)])
def test_lake_at_rest_with_island(theta, order, lim):
    """Horizontal free surface (in the inclined frame, b~ = b - x tan theta) over a bed
    that emerges (dry cells): every increment <= 1e-14 (round-off)."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=theta, h_dry=1e-10)
    nx, L = 200, 10.0
    x = (np.arange(nx) + 0.5) * L / nx
    b = bumpy(x)
    grid = Grid(P, x, b, ("wall", "wall"))
    hf = np.maximum(0.6 - 5.0 * np.tan(P.theta) - grid.bt[I], 0.0)
    assert np.sum(hf == 0.0) > 5
    z = np.zeros(nx)
    U = initial_state(grid, dict(phi=z, h_m=z, h_f=hf, v=z, u=z, u_f=z))
    U1 = stage(P, grid, U, 0.01, np.zeros(grid.N, np.int8), order, lim)
    assert np.max(np.abs(U1[:, I] - U[:, I])) <= 1e-14


@pytest.mark.parametrize("order", [1, 2])
def test_fluid_at_rest_over_mass_at_rest(order):
    """Mass at rest (rest flags set) under a fluid at rest over a bumpy bed: the mixture
    masses do not move at all, fluid and pore momenta stay at round-off; the grain momentum
    is the physical force (pressure + bed) that the Coulomb projection must hold."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=8.0, h_dry=1e-10)
    nx, L = 100, 10.0
    x = (np.arange(nx) + 0.5) * L / nx
    grid = Grid(P, x, bumpy(x), ("wall", "wall"))
    hm = np.where(np.abs(x - 5) < 1.5, 0.2 * np.cos((x - 5) * np.pi / 3) ** 2, 0.0)
    hf = 1.5 - 5.0 * np.tan(P.theta) - grid.bt[I] - hm
    z = np.zeros(nx)
    U = initial_state(grid, dict(phi=np.full(nx, 0.6), h_m=hm, h_f=hf, v=z, u=z, u_f=z))
    rest = np.ones(grid.N, np.int8)
    U1 = stage(P, grid, U, 0.01, rest, order)
    assert np.array_equal(U1[:2, I], U[:2, I])
    assert np.max(np.abs(U1[2, I] - U[2, I])) <= 1e-14
    assert np.max(np.abs(U1[4:, I])) <= 1e-14
    assert np.max(np.abs(U1[3, I])) > 1e-6          # the force is there


@pytest.mark.parametrize("order,lim", [(1, 0), (2, 0), (2, 1)])
def test_positivity_one_stage(order, lim):
    """Random states with dry cells, dt at the 1D solver's CFL number (DEFAULT_CFL) on the
    cell speed bound it uses: thicknesses >= 0 and phi in (0, 1) where the mixture is wet."""
    rng = np.random.default_rng(3)
    nx = 50
    x = (np.arange(nx) + 0.5) / nx
    for _ in range(20):
        b = rng.uniform(0.0, 0.5, nx)
        grid = Grid(P0, x, b, ("wall", "outflow"))
        U = initial_state(grid, random_fields(rng, nx, dry=0.4))
        rest = np.zeros(grid.N, np.int8)
        grid.fill(U, rest)
        dt = DEFAULT_CFL[1] * grid.dx / wave_speed_bound(U, NG, P0)
        U1 = stage(P0, grid, U, dt, rest, order, lim)
        assert U1[:3, I].min() >= -1e-15
        h = U1[0, I] + U1[1, I]
        wet = h > 1e-12
        phi = U1[0, I][wet] / h[wet]
        assert phi.min() > 0.0 and phi.max() < 1.0


def test_wall_has_zero_mass_flux():
    rng = np.random.default_rng(5)
    nx = 20
    x = (np.arange(nx) + 0.5) / nx
    grid = Grid(P0, x, rng.uniform(0, 0.1, nx), ("wall", "wall"))
    U = initial_state(grid, random_fields(rng, nx, dry=0.0))
    U1 = stage(P0, grid, U, 1e-3, np.zeros(grid.N, np.int8))
    for row in range(3):
        assert abs(U1[row, I].sum() - U[row, I].sum()) <= 1e-14 * U[row, I].sum()


def test_two_layer_criterion_matches_quartic_roots():
    """The real-eigenvalue test agrees with numpy's roots of the characteristic quartic."""
    rng = np.random.default_rng(11)
    g, agree, flips = 9.81, 0, 0
    for _ in range(400):
        h1, h2 = rng.uniform(0.05, 1.0, 2)
        u1, u2 = rng.uniform(-4.0, 4.0, 2)
        r = rng.uniform(0.2, 0.95)
        poly = np.polymul(np.poly([u1 - np.sqrt(g * h1), u1 + np.sqrt(g * h1)]),
                          np.poly([u2 - np.sqrt(g * h2), u2 + np.sqrt(g * h2)]))
        poly[-1] -= r * g * g * h1 * h2
        roots = np.roots(poly)
        real = np.max(np.abs(roots.imag)) < 1e-6 * np.max(np.abs(roots))
        agree += real == two_layer_hyperbolic(h1, u1, h2, u2, r, g)
        flips += not real
    assert agree >= 398 and flips > 20


def test_bc_codes():
    assert set(BC_CODES) == {"periodic", "wall", "outflow", "inflow"}
