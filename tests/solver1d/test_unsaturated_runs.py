"""Whole runs of the public solvers with unsaturated columns (h_f < 0, docs/model.md §11,
docs/numerics.md §13), transport and source step together, 1D and 2D: a fully dry column
is the rho_f = 0 run of the same case; volumes through changes of sign of h_f in a closed
domain (Model II + closure C) and an energy that never rises there; a dense column
saturated to its top (h_f = 0, no water above) collapsing: its water table drops."""
import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.solvers import solver1d, solver2d
from test_solver1d import fields as fields1d, grid   # tests/solver1d is on sys.path

SIZED = dict(phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)
TOL = 1e-10                  # energy rise per output interval, relative to E(0)


def params(rho_f=1000.0, **kw):
    return make_params(rho_s=2500.0, rho_f=rho_f, closure="C", pressure_model="II",
                       delta_deg=25.0, K=2.0, h_dry=1e-8, **SIZED, **kw)


def fields2d(shape, **kw):
    f = {k: np.zeros(shape) for k in solver2d_inputs()}
    f.update({k: np.broadcast_to(np.asarray(v, float), shape).copy() for k, v in kw.items()})
    return f


def solver2d_inputs():
    return ("phi", "h_m", "h_f", "v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")


def n_a(ds, h_dry=1e-8):
    """The pore fluid (1 - phi) h_m + min(h_f, 0) of the output cells with grains (the
    output phi of a mixture thinner than h_dry is 0)."""
    return ((1 - ds.phi) * ds.h_m + np.minimum(ds.h_f, 0.0)).where(ds.h_m > h_dry, 0.0)


def dry_params(rho_f):
    """Coulomb friction without dilatancy (K = 0), the case of the rho_f = 0 tests of
    tests/solver1d/test_solver1d.py, on a 35 deg slope with delta = 25 deg."""
    return make_params(rho_s=2500.0, rho_f=rho_f, theta_deg=35.0, delta_deg=25.0,
                       closure="A52", K=0.0, eta_f=0.0, h_dry=1e-8)


# --- a dry column is the rho_f = 0 model ---------------------------------------------------

def dry_column_1d(rho_f):
    x = grid(80, 1.0)
    hm = np.where(x < 0.3, 0.1, 0.0)
    phi = 0.58
    hf = -(hm - phi * hm) if rho_f > 0.0 else 0.0 * hm
    P = dry_params(rho_f)
    return solver1d.solve(P, x, 0.02 * np.sin(6 * x), fields1d(80, phi=phi, h_m=hm, h_f=hf),
                          t_end=0.3, times=np.linspace(0.0, 0.3, 7))


def test_dry_column_1d_is_the_rho_f_zero_run():
    """h_f = -(1 - phi) h_m everywhere (no pore fluid) on a 35 deg bumpy slope (dry_params):
    h_m, phi, v of the run equal those of the rho_f = 0 run to round-off (1e-12 of their
    largest value; measured 3e-15), the column stays dry (n_a <= 1e-12 m) and it moved."""
    a, c = dry_column_1d(1000.0), dry_column_1d(0.0)
    for k in ("h_m", "phi", "v"):
        scale = float(np.abs(c[k]).max())
        assert float(np.abs(a[k] - c[k]).max()) <= 1e-12 * scale, k
    assert float(np.abs(n_a(a)).max()) <= 1e-12
    assert float(np.abs(c.v).max()) > 0.1


def dry_column_2d(rho_f, nsteps=None):
    """A round dry column on a 35 deg bumpy slope (rho_f > 0: h_f = -n, no fluid at all;
    rho_f = 0: the same grains in the rho_f = 0 model); to t = 0.2 s, or nsteps steps
    (then (U, t))."""
    nx, ny = 24, 12
    x, y = grid(nx, 1.2), grid(ny, 0.6)
    X, Y = np.meshgrid(x, y)
    hm = np.where((X - 0.3) ** 2 + (Y - 0.3) ** 2 < 0.04, 0.1, 0.0)
    phi = 0.58
    hf = -(hm - phi * hm) if rho_f > 0.0 else 0.0 * hm
    P = dry_params(rho_f)
    args = (P, x, y, 0.02 * np.sin(5 * X + 3 * Y), fields2d(X.shape, phi=phi, h_m=hm, h_f=hf))
    bc = ("wall", "outflow", "wall", "wall")
    if nsteps is not None:
        return solver2d.run_steps(*args, bc=bc, nsteps=nsteps)
    return solver2d.solve(*args, bc=bc, t_end=0.2, times=np.linspace(0.0, 0.2, 5))


def test_dry_column_2d_steps_are_the_rho_f_zero_steps_to_round_off():
    """The 2D dry column and the rho_f = 0 run, 12 steps (t = 0.124 s): the same time
    steps, m, n and the momenta equal to 1e-14 of their largest value (measured 1e-16).
    At step 14 one cell's momentum (h_m = 2.7 cm) differs by 3e-6 relative: a discrete
    decision of the step flips on the round-off difference, and the runs then part at
    that level (the slow whole-run test below)."""
    (Ua, ta), (Uc, tc) = dry_column_2d(1000.0, 12), dry_column_2d(0.0, 12)
    assert ta == tc
    for r in (0, 1, 3, 6):
        assert float(np.abs(Ua[r] - Uc[r]).max()) <= 1e-14 * float(np.abs(Uc[r]).max()), r
    assert float(np.abs(Uc[3]).max()) > 1e-3                    # it moves


@pytest.mark.slow
def test_dry_column_2d_is_the_rho_f_zero_run():
    """The dry-column test in 2D (a round column on a 35 deg bumpy slope): phi to
    round-off, h_m, v_x, v_y to 1e-4 of their largest value (measured 2.2e-6, 4.4e-6,
    4.0e-5: equal to round-off for 13 steps, then a discrete decision flips on a round-off
    difference, see the test above)."""
    a, c = dry_column_2d(1000.0), dry_column_2d(0.0)
    for k, tol in (("h_m", 1e-4), ("phi", 1e-12), ("v_x", 1e-4), ("v_y", 1e-4)):
        scale = float(np.abs(c[k]).max())
        assert float(np.abs(a[k] - c[k]).max()) <= tol * scale, k
    assert float(np.abs(n_a(a)).max()) <= 1e-12
    assert float(np.abs(c.v_x).max()) > 0.1


# --- closed domain, full model, through changes of sign of h_f ------------------------------

def closed_1d():
    """A dense column (phi = 0.62 > phi_eq: it dilates) saturated to 2/3 of its height beside
    a loose one (phi = 0.54, contracts) with water on top, walls, bumpy bed, 1.5 s."""
    nx = 80
    x = grid(nx, 0.8)
    hm = np.where(x < 0.3, 0.08, np.where(x < 0.5, 0.04, 0.0))
    phi = np.where(x < 0.3, 0.62, 0.54)
    hf = np.where(x < 0.3, -(1 - phi) * hm / 3.0, np.where(x < 0.5, 0.01, 0.0))
    P = params(1000.0)
    ds = solver1d.solve(P, x, 0.01 * np.cos(8 * x), fields1d(nx, phi=phi, h_m=hm, h_f=hf),
                        t_end=1.5, times=np.linspace(0.0, 1.5, 151))
    return ds


@pytest.fixture(scope="module")
def closed():
    return closed_1d()


def test_volumes_through_changes_of_sign_closed_1d(closed):
    """Walls, Model II + C: solid and fluid volumes (fluid n_a + h_f^+) to 1e-12 relative
    at every output (measured 9e-16, 1.3e-15), h_f changes sign in some cells (11),
    n_a >= 0 everywhere."""
    ds = closed
    for k in ("solid_volume", "fluid_volume"):
        v = ds[k].values
        assert np.max(np.abs(v - v[0])) <= 1e-12 * v[0], k
    hf = ds.h_f.values
    flips = np.any(np.sign(hf[1:]) * np.sign(hf[:1]) < 0, axis=0)
    assert np.sum(flips) >= 1
    assert float(n_a(ds).min()) >= -1e-12


def test_energy_never_rises_closed_1d(closed):
    """E(t_{k+1}) - E(t_k) <= 1e-10 E(0) in the closed domain of the volume test (measured:
    the largest increment is -3.7e-6 E(0))."""
    E = closed.energy.values
    assert np.all(np.isfinite(E))
    assert np.max(np.diff(E)) <= TOL * abs(E[0])
    assert float(closed.speed_max.max()) > 0.01


@pytest.mark.slow
def test_volumes_and_energy_closed_2d():
    """The closed-domain test in 2D (walls all round, a bed varying in x and y)."""
    nx, ny = 24, 12
    x, y = grid(nx, 0.8), grid(ny, 0.4)
    X, Y = np.meshgrid(x, y)
    hm = np.where(X < 0.3, 0.08, np.where(X < 0.5, 0.04, 0.0)) * (1 + 0.2 * np.cos(6 * Y))
    phi = np.where(X < 0.3, 0.62, 0.54)
    hf = np.where(X < 0.3, -(1 - phi) * hm / 3.0, np.where(X < 0.5, 0.01, 0.0))
    P = params(1000.0)
    ds = solver2d.solve(P, x, y, 0.01 * np.cos(8 * X) * np.cos(5 * Y),
                        fields2d(X.shape, phi=phi, h_m=hm, h_f=hf),
                        bc=("wall", "wall", "wall", "wall"), t_end=1.5,
                        times=np.linspace(0.0, 1.5, 76))
    for k in ("solid_volume", "fluid_volume"):
        v = ds[k].values
        assert np.max(np.abs(v - v[0])) <= 1e-12 * v[0], k
    hf = ds.h_f.values
    assert np.sum(np.any(np.sign(hf[1:]) * np.sign(hf[:1]) < 0, axis=0)) >= 1
    assert float(n_a(ds).min()) >= -1e-12
    E = ds.energy.values
    assert np.max(np.diff(E)) <= TOL * abs(E[0])


# --- a dense column saturated to its top collapses -------------------------------------------

def test_dense_saturated_column_collapses_and_its_water_table_drops():
    """A dense column (phi = 0.62), h_f = 0 (saturated to its top, no water above), walls,
    flat bed, 1 s, Model II + C: it runs (finite), h_f < 0 somewhere (the dilating grains
    draw the water table into the column; measured min h_f = -3.1 mm), n_a >= 0, volumes
    to 1e-12 (measured 7e-16), E never rises, and it spreads (front 0.2 -> 0.315 m)."""
    nx = 80
    x = grid(nx, 0.8)
    hm = np.where(x < 0.2, 0.1, 0.0)
    P = params(1000.0)
    ds = solver1d.solve(P, x, 0 * x, fields1d(nx, phi=0.62, h_m=hm, h_f=0.0),
                        t_end=1.0, times=np.linspace(0.0, 1.0, 21))
    assert np.all(np.isfinite(ds.h_m.values)) and np.all(np.isfinite(ds.energy.values))
    assert float(ds.h_f.min()) < -1e-6
    assert float(n_a(ds).min()) >= -1e-12
    for k in ("solid_volume", "fluid_volume"):
        v = ds[k].values
        assert np.max(np.abs(v - v[0])) <= 1e-12 * v[0], k
    E = ds.energy.values
    assert np.max(np.diff(E)) <= TOL * abs(E[0])
    assert float(ds.x[ds.h_m[-1] > 1e-4].max()) > 0.25         # it spread


def test_dense_column_without_fluid_mass_keeps_its_pores_with_the_grains():
    """A dense column (phi = 0.62, the shore runup's physics: closure C, K_p = 1e-4 1/Pa,
    phi_eq = 0.58 at 1 kPa) in the rho_f = 0 model (the pore volume has no mass, limit 4),
    35 deg slope, 0.3 s: dilating, it draws its pore volume below its top (h_f < 0;
    measured min h_f = -4.1 mm), and the pore volume moves with the grains, u = v to 1e-12
    of max |v| (measured 4e-16), in every cell with pore volume: the clean-up's rule, n u
    = n v and, where h_f < 0, h_f u_f = h_f v. With h_f u_f left alone the pore momentum
    n u + h_f u_f drifted, and on the dry variant of examples/shore_runup.toml the pore
    velocity grew by x(-2.8) a step until the time step collapsed at t = 0.095 s."""
    nx = 80
    x = grid(nx, 0.8)
    hm = np.where(x < 0.2, 0.1, 0.0)
    P = make_params(rho_s=2650.0, rho_f=0.0, eta_f=0.0, closure="C", pressure_model="II",
                    theta_deg=35.0, delta_deg=20.0, K=1.0, K_p=1e-4, phi_stat=0.58,
                    p_ref=1e3, phi_ref=0.58, h_dry=1e-8)
    ds = solver1d.solve(P, x, 0 * x, fields1d(nx, phi=0.62, h_m=hm, h_f=0.0),
                        t_end=0.3, times=np.linspace(0.0, 0.3, 7))
    assert float(ds.h_f.min()) < -1e-3
    wet = (n_a(ds) > 1e-12 * ds.h_m.max()).values
    v, u = ds.v.values, ds.u.values
    assert np.abs(v).max() > 1.0                                 # it slides
    assert np.abs(u - v)[wet].max() <= 1e-12 * np.abs(v).max()
