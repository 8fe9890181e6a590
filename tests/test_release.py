"""The release rule (docs/numerics.md §5, "Release"): a cell at rest in a step's transport
whose static threshold the source step finds exceeded is held through that step and moves
from the next, in 1D and in 2D alike; no step is computed twice."""
import numpy as np

from dilaflow import solver1d, solver2d
from dilaflow.params import make_params

# dry grains on a 35 deg slope with delta = 25 deg: above threshold everywhere
P = make_params(rho_s=2500.0, rho_f=0.0, theta_deg=35.0, delta_deg=25.0, closure="A52",
                K=0.0, eta_f=0.0, h_dry=1e-10)
NX = 40


def column_1d():
    x = (np.arange(NX) + 0.5) * 0.05
    z = np.zeros(NX)
    f = dict(phi=z + 0.6, h_m=np.where(x < 1.0, 0.1, 0.0), h_f=z, v=z, u=z, u_f=z)
    return x, z, f


def momenta_1d(nsteps):
    x, b, f = column_1d()
    U, t = solver1d.run_steps(P, x, b, f, bc=("outflow", "outflow"), nsteps=nsteps)
    return U[3], U[0], t


def test_a_mass_released_from_rest_starts_one_step_late_without_a_redo(monkeypatch):
    """Flagged at rest at t = 0 (v = 0) above threshold: after one step the grains are
    still exactly at rest and their mass has not moved; after two they slide downslope.
    Each step calls the split step once (the former rule redid it)."""
    calls = []
    split = solver1d._Stepper._split
    monkeypatch.setattr(solver1d._Stepper, "_split",
                        lambda self, *a: calls.append(1) or split(self, *a))
    mv1, m1, t1 = momenta_1d(1)
    assert np.all(mv1 == 0.0) and t1 > 0.0
    _, _, f = column_1d()
    assert np.array_equal(m1, f["phi"] * f["h_m"])
    mv2, _, _ = momenta_1d(2)
    assert mv2.max() > 0.0 and mv2.min() >= 0.0
    assert len(calls) == 3                        # 1 + 2 steps, one split each


def test_2d_release_equals_1d():
    """The same column, invariant in y, in the 2D solver: held through the first step,
    moving after the second, equal to the 1D momenta."""
    x, b, f = column_1d()
    ny = 4
    f2 = {k: np.repeat(v[None, :], ny, 0) for k, v in f.items() if k in ("phi", "h_m", "h_f")}
    f2.update({k: np.zeros((ny, NX)) for k in ("v_x", "v_y", "u_x", "u_y", "u_f_x",
                                                "u_f_y")})
    y = (np.arange(ny) + 0.5) * 0.05
    for nsteps in (1, 2):
        U2, _ = solver2d.run_steps(P, x, y, np.zeros((ny, NX)), f2,
                                   bc=("outflow", "outflow", "wall", "wall"), nsteps=nsteps,
                                   cfl=0.45)
        mv1, _, _ = momenta_1d(nsteps)
        scale = max(np.abs(mv1).max(), 1e-300)
        for j in range(ny):
            assert np.abs(U2[3, j] - mv1).max() <= 1e-12 * scale
        assert np.all(U2[6] == 0.0)
        assert (mv1.max() > 0.0) == (nsteps == 2)
