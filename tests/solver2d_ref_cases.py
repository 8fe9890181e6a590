"""Small 2D cases whose end states are stored in tests/data/solver2d_ref.npz, for
tests/solver2d/test_solver2d_fused.py: the phi = 0 dam break on a dry bed (swe_dry), two full-model
cases (full_mixed, full_walls) and a Model (I) case at order 1 (model1_order1). The stored
states are those of the present scheme; the history of each regeneration is in git.

    .venv/bin/python tests/solver2d_ref_cases.py   # rewrites the reference (do not, unless
                                                   # the scheme is meant to change)
"""
from pathlib import Path

import numpy as np

REF = Path(__file__).parent / "data" / "solver2d_ref.npz"
VEC = ("v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")


def _fields(shape, **kw):
    f = {k: np.zeros(shape) for k in ("phi", "h_m", "h_f") + VEC}
    f.update({k: np.broadcast_to(np.asarray(v, float), shape).copy() for k, v in kw.items()})
    return f


def _collapse(ny, nx, seed):
    """Off-centre granular column under a fluid layer over a bumpy bed, random velocities."""
    rng = np.random.default_rng(seed)
    x = (np.arange(nx) + 0.5) * 1.0 / nx - 0.5
    y = (np.arange(ny) + 0.5) * 0.8 / ny - 0.4
    X, Y = np.meshgrid(x, y)
    r = np.hypot(X - 0.1, Y + 0.05)
    b = 0.02 * np.cos(4.0 * r) + 0.01 * X * Y
    hm = np.where(r < 0.25, 0.1, 0.0) + 0.004 * (X + 0.5)
    f = _fields((ny, nx), phi=0.56 + 0.02 * np.sin(5 * X), h_m=hm,
                h_f=np.where(r < 0.3, 0.03, 0.0) + 0.004 * (Y + 0.4))
    for k in VEC:
        f[k] = np.where(hm > 0.05, 0.2 * rng.uniform(-1, 1, (ny, nx)), 0.0)
    return x, y, b, f


def _dam_swe(n):
    """phi = 0 limit: a water column over a partly dry flat bed (bench/problem.py, small)."""
    x = (np.arange(n) + 0.5) * 100.0 / n
    X, Y = np.meshgrid(x, x)
    h = np.where((X - 40) ** 2 + (Y - 55) ** 2 <= 20.0 ** 2, 1.0, 0.0)
    return x, x, np.zeros((n, n)), _fields((n, n), phi=0.0, h_m=h, h_f=0.0)


def cases():
    """name -> (params kwargs, (x, y, b, fields), run_steps kwargs)."""
    full = dict(closure="C", pressure_model="II", theta_deg=10.0, delta_deg=20.0)
    return {
        "full_mixed": (full, _collapse(14, 18, 1),
                       dict(bc=("wall", "outflow", "periodic", "periodic"), nsteps=12)),
        "full_walls": ({**full, "theta_deg": 3.0}, _collapse(16, 12, 2),
                       dict(bc=("wall",) * 4, nsteps=12)),
        "model1_order1": (dict(closure="A52", pressure_model="I", theta_deg=15.0),
                          _collapse(12, 12, 3),
                          dict(bc=("outflow", "wall", "wall", "outflow"), nsteps=10,
                               order=1)),
        "swe_dry": (dict(theta_deg=0.0, pressure_model="II", closure="C"), _dam_swe(20),
                    dict(bc=("wall",) * 4, nsteps=12)),
    }


# constants the stored reference runs were made with (where they differ from the defaults;
# a case's own keywords win)
REF_CONSTANTS = dict(phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)


def run(name):
    from dilaflow.solvers import solver2d
    from dilaflow.model.params import make_params
    kw, (x, y, b, f), rk = cases()[name]
    return solver2d.run_steps(make_params(**{**REF_CONSTANTS, **kw}), x, y, b, f, **rk)


if __name__ == "__main__":
    out = {}
    for name in cases():
        U, t = run(name)
        out[name + "_U"], out[name + "_t"] = U, np.array(t)
    np.savez_compressed(REF, **out)
    print(REF, REF.stat().st_size, "bytes")
