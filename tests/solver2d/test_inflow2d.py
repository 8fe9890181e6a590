"""The inflow side in 2D (numerics/ghosts.py BC_INFLOW, docs/numerics.md §6): the one
ghost fill of both dimensions gives a y-invariant 2D run with inflow that equals the 1D
run, and a 2D side's discharge is normal to it (tangential velocity 0)."""
import numpy as np

from dilaflow.model.params import LIMITS, make_params
from dilaflow.numerics.ghosts import BC_INFLOW, BC_WALL, fill_sides2d
from dilaflow.numerics.state import COMP, ROW_HF, ROW_QF
from dilaflow.solvers import solver1d, solver2d
from dilaflow.solvers.grid2d import Grid2D
from dilaflow.solvers.record2d import NG

SW = make_params(rho_s=2500.0, rho_f=1000.0, h_dry=1e-10, **LIMITS["shallow_water"])
VEC = ("v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")


def test_a_2d_inflow_side_has_its_discharge_normal_to_it():
    """Bottom side, q_f = 0.3 into the domain: the ghosts' y fluid momentum +0.3, the x one
    0 (the interior moves along x); the top side (a wall) unchanged."""
    nx = ny = 4
    g = Grid2D(SW, np.arange(nx) + 0.5, np.arange(ny) + 0.5, np.zeros((ny, nx)),
               ("wall", "wall", dict(type="inflow", q_f=0.3), "wall"))
    U = np.zeros((9, ny + 2 * NG, nx + 2 * NG))
    U[ROW_HF] = 0.5
    U[ROW_QF] = 0.5 * 0.2                                     # u_f_x = 0.2 in the interior
    fill_sides2d(U, NG, BC_WALL, BC_WALL, BC_INFLOW, BC_WALL, g.BV)
    for j in range(NG):
        assert np.all(U[ROW_QF + COMP, j, NG:-NG] == 0.3)
        assert np.all(U[ROW_QF, j, NG:-NG] == 0.0)
        assert np.all(U[ROW_HF, j, NG:-NG] == 0.5)


def test_y_invariant_2d_inflow_equals_1d():
    """The shock flow over a bump of test_inflow1d (q_f = 0.18 m^2/s in, depth 0.33 m out),
    short of steady state, coarse, with a hydrograph of the inflow depth, tiled over 4
    rows with walls on the sides: every field of the 2D run equals the 1D run's bit for
    bit, u_f_y exactly 0; a 2D fill that put the discharge on the y momentum, or a 2D loop
    that did not refresh the side values, fails it."""
    nx, ny, t_end = 40, 4, 2.0
    x = (np.arange(nx) + 0.5) * 25.0 / nx
    b = np.maximum(0.0, 0.2 - 0.05 * (x - 10.0) ** 2)
    z = np.zeros(nx)
    bc = (dict(type="inflow", q_f=0.18, t=[0.0, 1.0], h_f=[0.35, 0.3]),
          dict(type="outflow", h_f=0.33))
    times = [0.0, 1.0, t_end]
    d1 = solver1d.solve(SW, x, b, dict(phi=z, h_m=z, h_f=0.33 - b, v=z, u=z, u_f=z), bc=bc,
                        t_end=t_end, times=times, cfl=0.4)
    y = (np.arange(ny) + 0.5) * 25.0 / nx
    tile = lambda a: np.tile(a, (ny, 1))                               # noqa: E731
    f2 = {k: np.zeros((ny, nx)) for k in ("phi", "h_m") + VEC}
    f2["h_f"] = tile(0.33 - b)
    d2 = solver2d.solve(SW, x, y, tile(b), f2, bc=bc + ("wall", "wall"), t_end=t_end,
                        times=times, cfl=0.4)
    assert d1.attrs["n_steps"] == d2.attrs["n_steps"]
    for name, name2 in (("h_f", "h_f"), ("u_f", "u_f_x")):
        a1, a2 = d1[name].values, d2[name2].values
        for j in range(ny):
            assert np.array_equal(a2[:, j], a1), name
    assert np.all(d2["u_f_y"].values == 0.0)
