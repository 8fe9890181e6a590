"""Known limits of the solvers, kept as strict expected failures: each turns into a plain
failure (XPASS, strict) the day it is fixed, and must then become an ordinary test.

A grain-free mixture layer (phi = 0, lower-layer water) running into a granular film: at
the junction a film of h_m ~ 1e-7 m (h_dry = 1e-8) gets a pore velocity u ~ 400 m/s from
the transport step, the dilatancy step then drains its pore fluid (n -> 1e-20), the
write-back divides by it and the state goes non-finite (t = 0.124 s here). Present since
the 2D solver landed (same failure at 7588eb7). The 1D solver has it too: the same column
next to a phi = 0 layer on a 96-cell line crawled at t = 0.150 s (dt ~ 1e-18; films of
h_m ~ 3e-7 with u ~ 1.5e3 m/s, trace grains (phi ~ 1e-8) in the water at v ~ 20 m/s); it
now stops there (solver1d_io.dt_floor).
The supported way to put water next to a granular mass is the upper layer h_f."""
import numpy as np
import pytest

from dilaflow import solver1d, solver2d
from dilaflow.params import make_params

NAMES = ("phi", "h_m", "h_f", "v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")


@pytest.mark.xfail(raises=FloatingPointError, strict=True,
                   reason="thin-film pore velocity at a phi = 0 / granular junction")
@pytest.mark.filterwarnings("ignore::dilaflow.solver1d.HyperbolicityWarning")
def test_grain_free_mixture_layer_meets_granular_film():
    nx, ny = 48, 40
    x = (np.arange(nx) + 0.5) * 2.4 / nx
    y = (np.arange(ny) + 0.5) * 2.0 / ny
    X, Y = np.meshgrid(x, y)
    r = np.hypot(X - 1.1, Y - 0.95)
    water = (X > 1.8) & (Y < 1.0)
    f = {k: np.zeros((ny, nx)) for k in NAMES}
    f.update(phi=np.where(water, 0.0, 0.58),
             h_m=np.where(r < 0.3, 0.12, np.where(water, 0.05, 0.0)),
             h_f=np.where(r < 0.35, 0.03, 0.0))
    b = 0.02 * np.sin(5.0 * X) * np.cos(4.0 * Y) - 0.05 * X
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0)
    ds = solver2d.solve(P, x, y, b, f, bc=("wall",) * 4, t_end=0.25, times=[0.25], order=2)
    assert np.isfinite(ds["h_m"].values).all()
    assert float(np.nanmax(np.hypot(ds["u_x"], ds["u_y"]))) < 10.0


@pytest.mark.xfail(raises=FloatingPointError, strict=True,
                   reason="thin-film and trace-grain velocities at a phi = 0 junction")
@pytest.mark.filterwarnings("ignore::dilaflow.solver1d.HyperbolicityWarning")
def test_1d_grain_free_mixture_layer_meets_granular_film():
    nx = 96
    x = (np.arange(nx) + 0.5) * 2.4 / nx
    col, water = np.abs(x - 1.1) < 0.3, x > 1.8
    f = dict(phi=np.where(water, 0.0, 0.58),
             h_m=np.where(col, 0.12, np.where(water, 0.05, 0.0)),
             h_f=np.where(np.abs(x - 1.1) < 0.35, 0.03, 0.0), v=np.zeros(nx), u=np.zeros(nx),
             u_f=np.zeros(nx))
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0)
    ds = solver1d.solve(P, x, 0.02 * np.sin(5.0 * x) - 0.05 * x, f, bc=("wall", "wall"),
                        t_end=0.3, times=[0.3])
    assert float(np.nanmax(np.abs(ds["u"].values))) < 10.0
