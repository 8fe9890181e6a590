"""The transport of unsaturated columns (h_f < 0, docs/model.md §11, docs/numerics.md §13),
1D (stage.stage1: the 2D stage on one row) and 2D (stage.stage), without the source step:
the reading of the state (layer_velocities), well-balance of a water table inside a grain
column and of a lake beside a deposit, positivity of n_a = n + min(h_f, 0) and h_m under
the CFL, volumes through changes of sign of h_f in a closed domain, y-invariant 2D == 1D
bit for bit, and continuity at h_f = 0."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from dilaflow.model.params import make_params
from dilaflow.numerics.reductions import clean_up, wave_speed_bound
from dilaflow.numerics.transport.muscl import EPS_PHASE, cell_velocities, layer_velocities
from dilaflow.numerics.transport.stage import StageWork, primitives, stage as stage2d, \
    stage1 as row_stage
from dilaflow.solvers.defaults import DEFAULT_CFL
from dilaflow.solvers.record1d import NG, Grid, initial_state
from dilaflow.solvers.record2d import initial_state as initial_state2d
from dilaflow.solvers.grid2d import Grid2D
from dilaflow.solvers.stepper2d import n_blocks

P0 = make_params(rho_s=2500.0, rho_f=1000.0, h_dry=1e-10)
I = slice(NG, -NG)


def stage1(P, grid, U, dt, rest, order=2, lim=0, U0=None, c0=0.0, c1=1.0):
    """c0 U0 + c1 (U + dt L(U)) of one 1D transport stage (ghosts filled here)."""
    grid.fill(U, rest)
    w = StageWork(1, grid.N, 1)
    out = U.copy()
    row_stage(U, U if U0 is None else U0, out, grid.bt, rest, (w.W,) + w.args(), c0, c1,
              dt / grid.dx, NG, order, lim, P)
    return out


def stage2(P, g, U, dt, rest, order=2, lim=0, U0=None, c0=0.0, c1=1.0):
    """One 2D transport stage on the whole interior (ghosts filled here)."""
    g.fill(U, rest)
    w = StageWork(g.NY, g.NX, n_blocks(g.ny))
    primitives(U, w.W, P.h_dry, w.EXT, (0, g.NY, 0, g.NX))
    out = U.copy()
    stage2d(U, U if U0 is None else U0, out, w.W, g.btx, g.bty, rest, *w.args(), c0, c1,
            dt / g.dx, dt / g.dy, NG, order, lim, P, (NG, g.NY - NG, NG, g.NX - NG))
    return out


def rk2(P, grid, U, dt, rest, order=2):
    """One SSP-RK2 transport step (1D)."""
    U1 = stage1(P, grid, U, dt, rest, order)
    U2 = stage1(P, grid, U1, dt, rest, order, U0=U, c0=0.5, c1=0.5)
    return U2


def unsaturated_fields(phi, h_m, s, v=None, u=None):
    """Fields of a column with water table at s (0 <= s <= h_m): h_f = -(1 - phi)(h_m - s),
    u_f = u (the convention of docs/numerics.md §13)."""
    z = np.zeros_like(h_m)
    v = z if v is None else v
    u = z if u is None else u
    return dict(phi=phi, h_m=h_m, h_f=-(1.0 - phi) * (h_m - s), v=v, u=u, u_f=u)


def bumpy(x):
    return 0.3 * np.exp(-(x - 3) ** 2 / 0.3) + 0.5 * np.exp(-(x - 7) ** 2 / 0.5) \
        + 0.05 * np.sin(5 * x)


# --- the reading of the state ----------------------------------------------------------

def test_layer_velocities_reads_the_pore_momentum_as_the_sum_of_both_rows():
    """h_f < 0: u = (n u + h_f u_f) / n_a, u_f = u; n_a <= EPS_PHASE h_m: u = v; h_f >= 0:
    cell_velocities and u_f = q_f / h_f."""
    m, n, hf, v, u = 0.6, 0.4, -0.1, 1.5, -0.7
    qn, qf = n * u, hf * u
    assert layer_velocities(m, n, hf, m * v, qn, qf, 1e-10) == (v, (qn + qf) / (n + hf),
                                                                (qn + qf) / (n + hf))
    assert abs(layer_velocities(m, n, hf, m * v, 0.3 * u, 0.2 * u, 1e-10)[1]
               - 0.5 * u / 0.3) <= 1e-15
    na = 0.5 * EPS_PHASE
    assert layer_velocities(m, n, na - n, m * v, 0.3, -0.3, 1e-10) == (v, v, v)
    vv, uu = cell_velocities(m, n, m * v, qn, 1e-10)
    assert layer_velocities(m, n, 0.2, m * v, qn, 0.6, 1e-10) == (vv, uu, 0.6 / 0.2)
    assert layer_velocities(1e-11, 1e-11, -1e-11, 1.0, 1.0, 1.0, 1e-10) == (0.0, 0.0, 0.0)


# --- well-balance -----------------------------------------------------------------------

def held_stages(stage_fn, U, nstage, grain_rows):
    """nstage transport stages with the grains held (their momenta reset to 0 after each
    stage, as the Coulomb projection of the source step does for a resting mass); returns
    the largest |change| of the other rows and the largest grain force of the first stage."""
    U0 = U.copy()
    force = 0.0
    for k in range(nstage):
        U = stage_fn(U)
        if k == 0:
            force = max(float(np.max(np.abs(U[r]))) for r in grain_rows)
        for r in grain_rows:
            U[r] = 0.0
    return U, U0, force


def assert_held_1d(P, grid, f, order, lim, tol_hf):
    """200 stages of the 1D state of f flagged at rest (held_stages): m, n unchanged, h_f
    within tol_hf, the pore momenta at round-off (1e-13), a grain force > 1e-4."""
    rest = np.ones(grid.N, np.int8)
    U, U0, force = held_stages(lambda V: stage1(P, grid, V, 0.01, rest, order, lim),
                               initial_state(grid, f), 200, (3,))
    assert np.array_equal(U[:2, I], U0[:2, I])
    assert np.max(np.abs(U[2, I] - U0[2, I])) <= tol_hf
    assert np.max(np.abs(U[4:, I])) <= 1e-13
    assert force > 1e-4                           # the grain force is there


def deposit_1d(P, nx=120, L=10.0):
    """A grain column on a bumpy bed with a flat water table (in b~) inside it: dry crests
    (the quarter of the cells whose bed is above the table: s = 0), saturated bases, the
    column top everywhere above the table."""
    x = (np.arange(nx) + 0.5) * L / nx
    grid = Grid(P, x, bumpy(x), ("wall", "wall"))
    bt = grid.bt[I]
    level = np.quantile(bt, 0.75)
    top = np.maximum(level + 0.3 + 0.1 * np.cos(x), bt + 0.05)
    hm = top - bt
    s = np.clip(level - bt, 0.0, hm)
    phi = 0.55 + 0.05 * np.sin(3 * x)
    return grid, x, unsaturated_fields(phi, hm, s), s


@pytest.mark.parametrize("theta", [0.0, 8.0])
@pytest.mark.parametrize("order,lim", [(1, 0), (2, 0), (2, 1)])
def test_water_table_inside_a_resting_column_1d(theta, order, lim):
    """(a) A resting grain column (flagged at rest) over a bumpy bed whose water table is
    flat (in the inclined frame) inside it, dry crests and saturated bases: over 200
    stages the masses do not move and the pore momenta stay at round-off; the grains
    receive the physical force (held here as the Coulomb projection holds them)."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=theta, h_dry=1e-10)
    grid, x, f, s = deposit_1d(P)
    assert np.sum(s == 0.0) > 5 and np.sum((s > 0) & (s < f["h_m"])) > 20
    assert_held_1d(P, grid, f, order, lim, 1e-14)


def lake_beside_deposit_1d(P, nx=120, L=10.0, level=0.6):
    """A lake (level `level`, a saturated mixture at its bottom) in x < 5 beside a deposit
    in x >= 5 whose top is above the lake and whose water table is at the lake level."""
    x = (np.arange(nx) + 0.5) * L / nx
    grid = Grid(P, x, 0.04 * x + 0.05 * np.sin(3 * x), ("wall", "wall"))
    bt = grid.bt[I]
    lake = x < 5.0
    hm = np.where(lake, 0.1 + 0.02 * np.cos(4 * x), level + 0.3 - bt)
    s = np.where(lake, hm, np.clip(level - bt, 0.0, hm))
    phi = np.full(nx, 0.6)
    f = unsaturated_fields(phi, hm, s)
    f["h_f"] = np.where(lake, level - bt - hm, f["h_f"])
    return grid, x, f


@pytest.mark.parametrize("order,lim", [(1, 0), (2, 0), (2, 1)])
def test_lake_beside_a_deposit_at_its_water_table_1d(order, lim):
    """(b) A lake at rest (h_f > 0) beside a deposit whose top is above the lake and whose
    water table is at the lake level: 200 stages, masses and fluid momenta at round-off."""
    grid, x, f = lake_beside_deposit_1d(P0)
    assert np.any(f["h_f"] > 0.1) and np.any(f["h_f"] < -0.05)
    assert_held_1d(P0, grid, f, order, lim, 1e-13)


def grid2d_of(P, x, y, b, bc=("wall", "wall", "wall", "wall")):
    return Grid2D(P, x, y, b, bc)


@pytest.mark.parametrize("order,lim", [(1, 0), (2, 0), (2, 1)])
def test_water_table_inside_a_resting_column_2d(order, lim):
    """(a) in 2D over a bed and a column varying in x and y (dry crests, saturated
    bases, a flat water table): 100 stages, masses exact, pore momenta (x and y) round-off."""
    P = P0
    nx, ny = 40, 32
    x = (np.arange(nx) + 0.5) * 10.0 / nx
    y = (np.arange(ny) + 0.5) * 8.0 / ny
    X, Y = np.meshgrid(x, y)
    b = 0.6 * np.exp(-((X - 4) ** 2 + (Y - 4) ** 2) / 3.0) + 0.05 * np.sin(2 * Y)
    level = 0.45
    top = np.maximum(level + 0.3 + 0.1 * np.cos(X) * np.sin(Y), b + 0.05)
    hm = top - b
    s = np.clip(level - b, 0.0, hm)
    assert np.sum(s == 0.0) > 20 and np.sum((s > 0) & (s < hm)) > 200
    phi = 0.55 + 0.05 * np.sin(X + Y)
    z = np.zeros_like(X)
    f = dict(phi=phi, h_m=hm, h_f=-(1 - phi) * (hm - s), v_x=z, v_y=z, u_x=z, u_y=z,
             u_f_x=z, u_f_y=z)
    g = grid2d_of(P, x, y, b)
    U = initial_state2d(g, f)
    rest = np.ones((g.NY, g.NX), np.int8)
    U, U0, force = held_stages(lambda V: stage2(P, g, V, 0.01, rest, order, lim), U, 100,
                               (3, 6))
    assert np.array_equal(U[:2, I, I], U0[:2, I, I])
    assert np.max(np.abs(U[2, I, I] - U0[2, I, I])) <= 1e-14
    for r in (4, 5, 7, 8):
        assert np.max(np.abs(U[r, I, I])) <= 1e-13, r
    assert force > 1e-4


@pytest.mark.parametrize("along", ["x", "y"])
def test_lake_beside_a_deposit_at_its_water_table_2d(along):
    """(b) in 2D: the 1D lake-beside-deposit laid along x or along y (a shore varying in the
    other direction too), 100 stages at order 2: masses and fluid momenta round-off."""
    grid1, x, f1 = lake_beside_deposit_1d(P0, nx=40)
    ny = 24
    y = (np.arange(ny) + 0.5) * 6.0 / ny
    wob = 0.03 * np.sin(np.pi * y / 3.0)[:, None]                   # y-varying bed
    b = grid1.b[I][None, :] + wob
    f = {k: np.repeat(v[None, :], ny, axis=0) for k, v in f1.items()}
    f["h_f"] = np.where(f["h_f"] > 0, f["h_f"] - wob, f["h_f"])     # lake level stays
    lake = f["h_f"] > 0
    deposit_top = b + f["h_m"]
    s = np.clip(0.6 - b, 0.0, f["h_m"])
    f["h_f"] = np.where(lake, f["h_f"], -(1 - f["phi"]) * (f["h_m"] - s))
    assert np.all(deposit_top[~lake] > 0.6)
    z = np.zeros_like(b)
    f2 = dict(phi=f["phi"], h_m=f["h_m"], h_f=f["h_f"], v_x=z, v_y=z, u_x=z, u_y=z,
              u_f_x=z, u_f_y=z)
    if along == "y":
        b = b.T.copy()
        f2 = {k: v.T.copy() for k, v in f2.items()}
        x, y = y, x
    g = grid2d_of(P0, x, y, b)
    U = initial_state2d(g, f2)
    rest = np.ones((g.NY, g.NX), np.int8)
    U, U0, force = held_stages(lambda V: stage2(P0, g, V, 0.01, rest), U, 100, (3, 6))
    assert np.array_equal(U[:2, NG:-NG, NG:-NG], U0[:2, NG:-NG, NG:-NG])
    assert np.max(np.abs(U[2, NG:-NG, NG:-NG] - U0[2, NG:-NG, NG:-NG])) <= 1e-13
    for r in (4, 5, 7, 8):
        assert np.max(np.abs(U[r, NG:-NG, NG:-NG])) <= 1e-13, r
    assert force > 1e-4


@pytest.mark.parametrize("order,lim", [(1, 0), (2, 0), (2, 1)])
def test_a_dry_column_moves_as_the_grains_of_the_rho_f_zero_model(order, lim):
    """Fully dry columns (h_f = -(1 - phi) h_m, s = 0) on a bumpy bed, rho_f = 1000: the
    grain pressure is g' phi h_m^2/2 and no fluid force acts, so one stage gives the m, n,
    m v of the rho_f = 0 model (h_f = 0) to round-off, and the columns stay dry to
    round-off (n + h_f = 0: the missing fluid moves with the grains)."""
    rng = np.random.default_rng(17)
    nx = 60
    x = (np.arange(nx) + 0.5) * 0.1
    b = bumpy(x * 1.6)
    hm = rng.uniform(0.0, 0.5, nx) * (rng.random(nx) > 0.2)
    phi = rng.uniform(0.4, 0.7, nx)
    v = rng.normal(0.0, 1.0, nx)
    out = {}
    for rho_f in (1000.0, 0.0):
        P = make_params(rho_s=2500.0, rho_f=rho_f, h_dry=1e-10)
        grid = Grid(P, x, b, ("wall", "wall"))
        hf = -(hm - phi * hm) if rho_f > 0.0 else np.zeros(nx)     # -n
        U = initial_state(grid, dict(phi=phi, h_m=hm, h_f=hf, v=v, u=v, u_f=v))
        out[rho_f] = stage1(P, grid, U, 2e-3, np.zeros(grid.N, np.int8), order, lim)
    a, c = out[1000.0], out[0.0]
    for r in (0, 1, 3):
        assert np.max(np.abs(a[r, I] - c[r, I])) <= 1e-13 * np.max(np.abs(c[r, I])), r
    assert np.max(np.abs(a[1, I] + a[2, I])) <= 1e-16
    assert np.max(np.abs(a[3, I])) > 1e-3


# --- positivity ------------------------------------------------------------------------

def random_signed_fields(rng, nx, dry=0.3):
    """phi, h_m (some dry cells), h_f of both signs (admissible: n_a >= 0, some fully dry
    columns), velocities; u_f = u where h_f < 0."""
    phi = rng.uniform(0.3, 0.7, nx)
    hm = rng.uniform(0.0, 1.0, nx) * (rng.random(nx) > dry)
    kind = rng.integers(0, 4, nx)            # 0 upper fluid, 1 partly, 2 fully dry, 3 h_f = 0
    sat = rng.uniform(0.0, 1.0, nx)
    hf = np.where(kind == 0, rng.uniform(0.0, 1.0, nx),
                  np.where(kind == 1, -(1 - phi) * hm * sat,
                           np.where(kind == 2, -(1 - phi) * hm, 0.0)))
    hf = np.where((hm == 0.0) & (hf < 0.0), 0.0, hf)
    u = rng.normal(0, 1, nx)
    uf = np.where(hf < 0.0, u, rng.normal(0, 1, nx))
    return dict(phi=phi, h_m=hm, h_f=hf, v=rng.normal(0, 1, nx), u=u, u_f=uf)


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2 ** 31 - 1), order=st.sampled_from([1, 2]),
       lim=st.sampled_from([0, 1]))
def test_positivity_with_signed_h_f_one_stage(seed, order, lim):
    """Random states with h_f of both signs, dry cells and fully dry columns on a random
    bed, dt at the 1D solver's CFL number (DEFAULT_CFL) on the cell speed bound it uses:
    m, n, h_m and n_a = n + min(h_f, 0) >= 0 after the stage (docs/numerics.md §13)."""
    rng = np.random.default_rng(seed)
    nx = 40
    x = (np.arange(nx) + 0.5) / nx
    grid = Grid(P0, x, rng.uniform(0.0, 0.5, nx), ("wall", "outflow"))
    f = random_signed_fields(rng, nx)
    U = initial_state(grid, f)
    rest = np.zeros(grid.N, np.int8)
    grid.fill(U, rest)
    dt = DEFAULT_CFL[1] * grid.dx / wave_speed_bound(U, NG, P0)
    U1 = stage1(P0, grid, U, dt, rest, order, lim)
    m, n, hf = U1[0, I], U1[1, I], U1[2, I]
    assert m.min() >= -1e-15 and n.min() >= -1e-15
    assert (n + np.minimum(hf, 0.0)).min() >= -1e-15


def test_a_cell_receives_no_upper_fluid_from_an_unsaturated_neighbour():
    """Order 1, a fully dry column beside a dry bed cell: after a stage the dry bed cell
    receives grains and their missing fluid (h_f < 0 there, n_a = 0), no upper fluid."""
    nx = 8
    x = (np.arange(nx) + 0.5) * 0.1
    hm = np.where(x < 0.4, 0.5, 0.0)
    phi = np.full(nx, 0.6)
    f = unsaturated_fields(phi, hm, np.zeros(nx), v=np.where(x < 0.4, 1.0, 0.0),
                           u=np.where(x < 0.4, 1.0, 0.0))
    grid = Grid(P0, x, np.zeros(nx), ("wall", "wall"))
    U = initial_state(grid, f)
    U1 = stage1(P0, grid, U, 0.01, np.zeros(grid.N, np.int8), order=1)
    k = NG + 4                                    # the first cell of the bed
    assert U1[1, k] > 1e-4
    assert U1[2, k] < 0.0
    assert abs(U1[1, k] + U1[2, k]) <= 1e-15       # n_a = 0: the grains came dry


# --- conservation through changes of sign ----------------------------------------------

def closed_run_1d(nx=80, nsteps=300, seed=4):
    rng = np.random.default_rng(seed)
    x = (np.arange(nx) + 0.5) * 0.05
    grid = Grid(P0, x, 0.2 * np.sin(2 * np.pi * x / 4.0), ("wall", "wall"))
    f = random_signed_fields(rng, nx, dry=0.2)
    f["v"] *= 0.3
    U = initial_state(grid, f)
    rest = np.zeros(grid.N, np.int8)
    return grid, U, rest


def test_volumes_through_changes_of_sign_closed_1d():
    """Walls, bumpy bed, h_f of both signs, 300 SSP-RK2 steps at cfl 0.4 (with the
    clean-up of the solvers): grain volume sum m and fluid volume sum (n_a + h_f^+)
    = sum(n + h_f) conserved to 1e-12 relative, cells change the sign of h_f, n_a stays
    >= 0."""
    grid, U, rest = closed_run_1d()
    sv0, fv0 = U[0, I].sum(), (U[1, I] + U[2, I]).sum()
    sign0 = np.sign(U[2, I])
    flips = np.zeros(grid.nx, bool)
    for _ in range(300):
        dt = 0.4 * grid.dx / wave_speed_bound(U, NG, P0)
        U = rk2(P0, grid, U, dt, rest)
        worst = clean_up(U, NG, P0.h_dry, 1e-13, False)
        assert worst >= -1e-13
        flips |= np.sign(U[2, I]) * sign0 < 0
    assert np.sum(flips) >= 5
    assert abs(U[0, I].sum() - sv0) <= 1e-12 * sv0
    assert abs((U[1, I] + U[2, I]).sum() - fv0) <= 1e-12 * fv0
    assert (U[1, I] + np.minimum(U[2, I], 0.0)).min() >= 0.0


def test_volumes_through_changes_of_sign_closed_2d():
    """The closed-domain volume test in 2D (walls, a bed and a state varying in x and
    y), 100 Euler/RK2 steps at cfl 0.2."""
    from dilaflow.numerics.reductions import clean_up_box
    from dilaflow.numerics.reductions import wave_speeds
    rng = np.random.default_rng(9)
    nx, ny = 24, 20
    x = (np.arange(nx) + 0.5) * 0.05
    y = (np.arange(ny) + 0.5) * 0.05
    X, Y = np.meshgrid(x, y)
    b = 0.1 * np.sin(2 * np.pi * X) * np.cos(2 * np.pi * Y)
    f1 = [random_signed_fields(rng, nx, dry=0.2) for _ in range(ny)]
    f = {k: np.array([r[k] for r in f1]) for k in f1[0]}
    f2 = dict(phi=f["phi"], h_m=f["h_m"], h_f=f["h_f"], v_x=0.3 * f["v"],
              v_y=0.3 * rng.normal(0, 1, (ny, nx)), u_x=f["u"], u_y=f["u"][::-1],
              u_f_x=f["u_f"], u_f_y=np.where(f["h_f"] < 0, f["u"][::-1], 0.1))
    g = grid2d_of(P0, x, y, b)
    U = initial_state2d(g, f2)
    rest = np.zeros((g.NY, g.NX), np.int8)
    J = (slice(NG, -NG), slice(NG, -NG))
    sv0, fv0 = U[0][J].sum(), (U[1] + U[2])[J].sum()
    sign0 = np.sign(U[2][J])
    flips = np.zeros((ny, nx), bool)
    whole = (NG, g.NY - NG, NG, g.NX - NG)
    for _ in range(100):
        sx, sy = wave_speeds(U, NG, P0, whole)
        dt = 0.2 / (sx / g.dx + sy / g.dy)
        U1 = stage2(P0, g, U, dt, rest)
        U = stage2(P0, g, U1, dt, rest, U0=U, c0=0.5, c1=0.5)
        assert clean_up_box(U, P0.h_dry, 1e-13, False, whole) >= -1e-13
        flips |= np.sign(U[2][J]) * sign0 < 0
    assert np.sum(flips) >= 5
    assert abs(U[0][J].sum() - sv0) <= 1e-12 * sv0
    assert abs((U[1] + U[2])[J].sum() - fv0) <= 1e-12 * fv0
    assert (U[1] + np.minimum(U[2], 0.0))[J].min() >= 0.0


# --- 2D == 1D, continuity --------------------------------------------------------------

@pytest.mark.parametrize("order,lim", [(1, 0), (2, 0), (2, 1)])
def test_y_invariant_2d_stage_equals_1d_with_signed_h_f(order, lim):
    """A y-invariant 2D state (rows of one random 1D state with h_f of both signs, random
    rest flags, walls in x, periodic in y) gives after one stage the 1D stage bit for bit
    in every row, and no y-momentum."""
    rng = np.random.default_rng(21)
    nx, ny = 40, 6
    x = (np.arange(nx) + 0.5) * 0.1
    b1 = rng.uniform(0.0, 0.3, nx)
    f = random_signed_fields(rng, nx)
    grid = Grid(P0, x, b1, ("wall", "wall"))
    U = initial_state(grid, f)
    rest = np.zeros(grid.N, np.int8)
    rest[I] = (rng.random(nx) > 0.6) & (f["h_m"] > 0)
    U1 = stage1(P0, grid, U, 2e-3, rest, order, lim)
    y = (np.arange(ny) + 0.5) * 0.1
    z = np.zeros((ny, nx))
    rep = lambda a: np.repeat(a[None, :], ny, axis=0)
    f2 = dict(phi=rep(f["phi"]), h_m=rep(f["h_m"]), h_f=rep(f["h_f"]), v_x=rep(f["v"]),
              u_x=rep(f["u"]), u_f_x=rep(f["u_f"]), v_y=z, u_y=z, u_f_y=z)
    g = Grid2D(P0, x, y, rep(b1), ("wall", "wall", "periodic", "periodic"))
    U2 = initial_state2d(g, f2)
    rest2 = np.repeat(rest[None, :], g.NY, axis=0).astype(np.int8)
    V = stage2(P0, g, U2, 2e-3, rest2, order, lim)
    for j in range(NG, g.NY - NG):
        for r in range(6):
            assert np.array_equal(V[r, j, I], U1[r, I]), (j, r)
        assert np.all(V[6:, j, I] == 0.0)
    assert np.any(U1[2, I] < 0.0)


@pytest.mark.parametrize("order", [1, 2])
def test_continuity_at_h_f_zero(order):
    """States with h_f = +eps and h_f = -eps everywhere (u_f = u; uniform phi so that the
    surfaces keep their slopes) differ after one stage by O(eps) in every row."""
    rng = np.random.default_rng(13)
    nx = 50
    x = (np.arange(nx) + 0.5) * 0.1
    grid = Grid(P0, x, 0.3 * np.sin(x), ("wall", "wall"))
    hm = rng.uniform(0.2, 1.0, nx)
    u = rng.normal(0, 1, nx)
    base = dict(phi=np.full(nx, 0.6), h_m=hm, v=rng.normal(0, 1, nx), u=u, u_f=u)
    out = {}
    for eps in (1e-6, -1e-6, 1e-8, -1e-8):
        U = initial_state(grid, dict(base, h_f=np.full(nx, eps)))
        out[eps] = stage1(P0, grid, U, 5e-3, np.zeros(grid.N, np.int8), order)
    for eps in (1e-6, 1e-8):
        d = np.max(np.abs(out[eps][:, I] - out[-eps][:, I]))
        assert d <= 50.0 * eps, (eps, d)
    d6 = np.max(np.abs(out[1e-6][:, I] - out[-1e-6][:, I]))
    d8 = np.max(np.abs(out[1e-8][:, I] - out[-1e-8][:, I]))
    assert d8 <= 0.05 * d6                    # it vanishes with eps
