"""The compiled 1D time loop returns to Python every 50 steps even without a progress
report (a quiet run, `dilaflow run -q`), so that Ctrl-C or SIGTERM is seen within 50 steps
and not only at the next output time."""
import numpy as np

from dilaflow.numerics import timeloop1d
from dilaflow.solvers import solver1d
from dilaflow.model.params import make_params


def test_quiet_run_returns_to_python_every_50_steps(monkeypatch):
    calls = []
    advance = timeloop1d.advance

    def counted(*args):
        code = advance(*args)
        calls.append(code)
        return code

    monkeypatch.setattr(solver1d.timeloop1d, "advance", counted)
    nx = 128
    x = (np.arange(nx) + 0.5) / nx
    f = dict(phi=np.zeros(nx), h_m=np.zeros(nx), h_f=np.where(x < 0.5, 0.2, 0.1),
             v=np.zeros(nx), u=np.zeros(nx), u_f=np.zeros(nx))
    ds = solver1d.solve(make_params(closure="C"), x, np.zeros(nx), f, t_end=1.5,
                        times=[0.0, 1.5], progress=None)
    steps = int(ds.attrs["n_steps"])
    assert steps > 200                                   # one output interval, many steps
    assert calls.count(timeloop1d.PROGRESS) >= steps // 50 - 1
