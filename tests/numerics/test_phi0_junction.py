"""A grain-free mixture layer (phi = 0, water in the lower layer) running into a granular
film, in 1D and 2D.

At the junction a film of h_m ~ 1e-8-1e-7 m (h_dry = 1e-8) sits beside cells a thousand
times thicker. The face pore flux W = (G_L + G_R)/2, G = n (u - v), is set by the thick
side, and in one step it can move up to ~100 times the film's own pore fluid through the
film's faces; the explicit upwind update of the film's pore momentum is then not a convex
combination: the film's pore velocity flips sign and grows ~6x per step, and the state goes
non-finite (2D) or the time step collapses (1D). A face therefore carries at most a quarter
of the thinner side's pore fluid per step (line_layout.content_capped, docs/sources.md): both
runs finish, with speeds of ~1 m/s and the total volume kept to round-off."""
import numpy as np
import pytest

from dilaflow.solvers import solver1d, solver2d
from dilaflow.model.params import make_params

NAMES = ("phi", "h_m", "h_f", "v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")


@pytest.mark.filterwarnings("ignore::dilaflow.solvers.solver1d.HyperbolicityWarning")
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
    ds = solver2d.solve(P, x, y, b, f, bc=("wall",) * 4, t_end=0.25, times=[0.0, 0.25],
                        order=2)
    assert all(np.isfinite(ds[k].values).all() for k in NAMES)
    speed = max(float(np.nanmax(np.hypot(ds[f"{w}_x"], ds[f"{w}_y"]))) for w in ("v", "u", "u_f"))
    assert speed < 3.0                               # ~1.2 m/s; ~1e40 without the cap
    vol = (ds["h_m"] + ds["h_f"]).sum(("x", "y")).values
    assert abs(vol[1] - vol[0]) <= 1e-12 * vol[0]    # walls: the total volume is kept


@pytest.mark.filterwarnings("ignore::dilaflow.solvers.solver1d.HyperbolicityWarning")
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
                        t_end=0.3, times=[0.0, 0.3])
    assert all(np.isfinite(ds[k].values).all() for k in ("h_m", "h_f", "v", "u", "u_f"))
    assert max(float(np.nanmax(np.abs(ds[k].values))) for k in ("v", "u", "u_f")) < 3.0
    vol = (ds["h_m"] + ds["h_f"]).sum("x").values
    assert abs(vol[1] - vol[0]) <= 1e-12 * vol[0]
