"""A blown-up state stops the run with a clear error instead of crawling on with a CFL
step of 1e-18 s (record1d.dt_floor: 1e-5 of a cell's crossing time at the initial
celerity), in 1D (compiled and step-by-step loops) and 2D, naming t and the fastest cell.
t_end = 1e-9 s: without the floor these runs end normally after ~100 steps."""
import numpy as np
import pytest

from dilaflow.solvers import solver1d, solver2d
from dilaflow.model.params import make_params

P = make_params(closure="C", pressure_model="II")


def line(nx=32, fast=1e9):
    x = (np.arange(nx) + 0.5) / nx
    f = dict(phi=np.full(nx, 0.5), h_m=np.full(nx, 0.1), h_f=np.zeros(nx), v=np.zeros(nx),
             u=np.zeros(nx), u_f=np.zeros(nx))
    f["v"][10] = f["u"][10] = fast
    return x, f


@pytest.mark.parametrize("fused", [True, False])
def test_1d_blown_up_state_stops_at_once(monkeypatch, fused):
    x, f = line()
    if not fused:                                       # the step-by-step Python loop
        init = solver1d._Stepper.__init__

        def unfused(self, *args):
            init(self, *args)
            self.fused = False
        monkeypatch.setattr(solver1d._Stepper, "__init__", unfused)
    with pytest.raises(FloatingPointError,
                       match=rf"time step collapsed to .* at t = 0 s, x = {x[10]:.6g} m"):
        solver1d.solve(P, x, np.zeros_like(x), f, t_end=1e-9, times=[1e-9])


def test_1d_fast_but_finite_state_runs():
    x, f = line(fast=50.0)                  # 50 m/s against a celerity of 1 m/s: runs
    ds = solver1d.solve(P, x, np.zeros_like(x), f, t_end=1e-3, times=[1e-3])
    assert ds.attrs["n_steps"] >= 3 and np.isfinite(ds["h_m"].values).all()


def test_2d_blown_up_state_stops_at_once():
    nx, ny = 16, 12
    x, y = (np.arange(nx) + 0.5) / nx, (np.arange(ny) + 0.5) / ny
    f = {k: np.zeros((ny, nx)) for k in ("v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")}
    f.update(phi=np.full((ny, nx), 0.5), h_m=np.full((ny, nx), 0.1), h_f=np.zeros((ny, nx)))
    f["v_y"][7, 3] = f["u_y"][7, 3] = -1e9
    where = rf"\(x, y\) = \({x[3]:.6g}, {y[7]:.6g}\) m"
    with pytest.raises(FloatingPointError, match=rf"collapsed to .* at t = 0 s, {where}"):
        solver2d.solve(P, x, y, np.zeros((ny, nx)), f, bc=("wall",) * 4, t_end=1e-9,
                       times=[1e-9])
