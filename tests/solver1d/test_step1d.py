"""The fused compiled time loop of solver1d against a reference stored from the step-by-step
Python loop of the present scheme (the two equal bit for bit): the final fields of two small
runs (dam_break, collapse_slope) must agree to 1e-14 (relative to each field's max
|value|). Regenerate (only after a deliberate change of the scheme):
    .venv/bin/python tests/solver1d/test_step1d.py"""
from pathlib import Path

import numpy as np
import pytest

from dilaflow.solvers import solver1d
from dilaflow.model.params import make_params

REF = Path(__file__).resolve().parents[1] / "data" / "solver1d_ref.npz"
NAMES = ("h_m", "h_f", "phi", "v", "u", "u_f", "p_e_base", "p_s_base", "energy",
         "energy_dissipated", "speed_max", "arrival_time")


# constants the stored reference runs were made with (where they differ from the defaults)
REF_CONSTANTS = dict(phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)


def case(name):
    nx = 100
    x = (np.arange(nx) + 0.5) / nx
    z = np.zeros(nx)
    if name == "dam_break":
        P = make_params(rho_s=2500.0, rho_f=1000.0, closure="C", pressure_model="II",
                        delta_deg=25.0, K=2.0, h_dry=1e-8, **REF_CONSTANTS)
        hm = np.where(x < 0.3, 0.1, 0.0)
        f = dict(phi=0.58 + z, h_m=hm, h_f=0.15 - hm, v=z, u=z, u_f=z)
        return P, x, z, f, dict(t_end=0.3, times=[0.0, 0.1, 0.3])
    P = make_params(rho_s=2500.0, rho_f=1010.0, theta_deg=5.0, closure="A52",
                    pressure_model="I", delta_deg=22.0, K=1.9, K_2=48.0, phi_stat=0.575,
                    eta_f=0.0121, d=2.25e-4, k_visc=90.0, h_dry=1e-6,
                    delta_c=REF_CONSTANTS["delta_c"], p_ref=REF_CONSTANTS["p_ref"])
    b = 0.01 * np.sin(6 * x)
    hm = np.where(x < 0.2, 0.05, 0.0)
    f = dict(phi=0.55 + z, h_m=hm, h_f=np.maximum(0.2 - b - hm, 0.0), v=z, u=z, u_f=z)
    return P, x, b, f, dict(bc=("wall", "outflow"), t_end=0.3, times=[0.0, 0.15, 0.3])


def run(name):
    P, x, b, f, kw = case(name)
    ds = solver1d.solve(P, x, b, f, **kw)
    out = {f"{name}:{k}": ds[k].values for k in NAMES}
    out[f"{name}:n_steps"] = np.array(ds.attrs["n_steps"])
    return out


@pytest.mark.parametrize("name", ["dam_break", "collapse_slope"])
def test_matches_stored_reference(name):
    with np.load(REF) as z:
        ref = {k: z[k] for k in z.files if k.startswith(name + ":")}
    new = run(name)
    assert int(new[f"{name}:n_steps"]) == int(ref[f"{name}:n_steps"])
    for k, a in ref.items():
        scale = max(float(np.nanmax(np.abs(a))), 1e-300)
        err = float(np.nanmax(np.abs(new[k] - a))) if a.size else 0.0
        assert np.array_equal(np.isnan(a), np.isnan(new[k])), k
        assert err <= 1e-14 * scale, (k, err, scale)


if __name__ == "__main__":
    data = {}
    for nm in ("dam_break", "collapse_slope"):
        data.update(run(nm))
    np.savez_compressed(REF, **data)
    print(REF, REF.stat().st_size, "bytes")
