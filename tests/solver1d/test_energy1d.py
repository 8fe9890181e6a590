"""Energy of the 1D solver (docs/model.md §8, §6): the discrete energy never increases for
Model (II) + closure (C) on a dam break and a collapse, the budget written to the output
(energy_dissipated = -int R dt) leaves a non-negative numerical dissipation, and a collapse
that stops ends at hydrostatic equilibrium (v, u, u_f -> 0, p_e_base -> 0)."""
import math

import numpy as np
import pytest

from dilaflow.solvers import solver1d
from dilaflow.model.params import make_params
from test_solver1d import fields, grid      # tests/solver1d is on sys.path (rootdir insertion)

# constants these tests were sized with (where they differ from model.params.DEFAULTS)
SIZED = dict(phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)

TOL = 1e-10          # per output interval, relative to the initial energy (datum z = 0)


def dam_break():
    """Mixture column (phi = 0.58, 0.1 m) under water (free surface 0.15 m), walls,
    0.5 s, an output every 1 ms (every step: the CFL step is ~3.7 ms)."""
    P = make_params(rho_s=2500.0, rho_f=1000.0, closure="C", pressure_model="II",
                    delta_deg=25.0, K=2.0, h_dry=1e-8, **SIZED)
    x = grid(100, 1.0)
    hm = np.where(x < 0.3, 0.1, 0.0)
    f = fields(100, phi=0.58, h_m=hm, h_f=0.15 - hm)
    return solver1d.solve(P, x, 0 * x, f, t_end=0.5, times=np.linspace(0, 0.5, 501))


def collapse(model="II", delta=22.27, phi=0.55, T=1.0, nout=201, closure="C", ramp=0.0):
    """examples/collapse_loose.toml, coarse (dx = 5 mm), shallower water (0.1 m), closure C.
    ramp > 0: the column's edge is a slope of that length (a mound instead of a step)."""
    P = make_params(rho_s=2500.0, rho_f=1010.0, closure=closure, pressure_model=model,
                    delta_deg=delta, K=1.92, eta_f=0.0121, d=2.25e-4, h_dry=1e-6,
                    p_ref=SIZED["p_ref"], phi_stat=SIZED["phi_stat"], delta_c=SIZED["delta_c"])
    x = grid(60, 0.3)
    hm = np.where(x < 0.06, 0.048, 0.0)
    if ramp > 0.0:
        hm = 0.048 * np.clip((0.06 + ramp - x) / ramp, 0.0, 1.0)
    f = fields(60, phi=phi, h_m=hm, h_f=0.1 - hm)
    return solver1d.solve(P, x, 0 * x, f, t_end=T, times=np.linspace(0, T, nout)), P


@pytest.fixture(scope="module")
def runs():
    return {"dam_break": dam_break(), "collapse": collapse()[0]}


@pytest.mark.parametrize("name", ["dam_break", "collapse"])
def test_energy_never_increases(runs, name):
    """E(t_{k+1}) - E(t_k) <= 1e-10 E(0) for every output interval (measured: the largest
    increment is negative, -6e-5 J/m for the dam break, -1.5e-6 J/m for the collapse)."""
    ds = runs[name]
    E = ds.energy.values
    assert np.all(np.isfinite(E))
    assert np.max(np.diff(E)) <= TOL * abs(E[0])
    assert float(ds.speed_max.max()) > 0.05                  # it did move


@pytest.mark.parametrize("name,lo,hi", [("dam_break", 2.0, 6.0), ("collapse", 1.5, 4.0)])
def test_energy_budget(runs, name, lo, hi):
    """energy_dissipated = -int R dt is non-decreasing and >= 0; the numerical dissipation
    -(E(t) - E(0)) - energy_dissipated(t) is >= -1e-10 E(0) at every output, and the total
    energy loss over the physical one lies in [lo, hi] (measured 3.9 for the dam break,
    2.2 for the collapse: the HLL scheme dissipates at the fronts as much again as R)."""
    ds = runs[name]
    E, D = ds.energy.values, ds.energy_dissipated.values
    assert D[0] == 0.0 and np.min(np.diff(D)) >= 0.0
    numerical = -(E - E[0]) - D
    assert np.min(numerical) >= -TOL * abs(E[0])
    ratio = -(E[-1] - E[0]) / D[-1]
    assert lo <= ratio <= hi, ratio


def kinetic_window(ds, P, t0, t1):
    """max over outputs in [t0, t1] of the kinetic energy (J/m) of the three phases."""
    sel = ds.sel(time=slice(t0, t1))
    m, n = sel.phi * sel.h_m, (1 - sel.phi) * sel.h_m
    ke = 0.5 * (P.rho_s * m * sel.v ** 2 + P.rho_f * n * sel.u ** 2
                + P.rho_f * sel.h_f * sel.u_f ** 2)
    return float(ke.sum("x").max()) * float(ds.x[1] - ds.x[0])


def test_collapse_stops_at_hydrostatic_equilibrium():
    """Model (I) + (C), loose column, delta = 25 deg: it spreads 6 -> ~10 cm and stops
    within 1 s. Over the last 0.2 s of a 2.5 s run: |v| <= 2e-4 m/s (measured 1e-5: the water
    sloshing in the closed tank restarts a margin cell now and then) and v == 0 exactly in
    >= 90 % of the wet cells at the end (measured 95 %); |p_e_base| <= 2e-2 of the largest
    hydrostatic solid pressure (measured 5e-4; 0 exactly at rest, Phi = 0); at the end
    |u| <= 5e-4 m/s (1.3e-4), |u_f| <= 0.03 m/s (6.6e-3, sloshing); the kinetic energy over
    [2, 2.5] s (measured 1.0e-3 J/m) is below that over [0.5, 1] s (1.4e-3 J/m)."""
    ds, P = collapse(model="I", delta=25.0, T=2.5, nout=126)
    end = ds.isel(time=-1)
    p_hydro = float(((P.rho_s - P.rho_f) * end.phi * P.g_n * end.h_m).max())
    assert float(ds.x[ds.h_m[-1] > 1e-4].max()) > 0.08              # it collapsed
    vmax = np.abs(ds.v[-10:].values).max(axis=1)
    wet = end.h_m.values > 1e-4
    assert vmax.max() <= 2e-4 and np.mean(end.v.values[wet] == 0.0) >= 0.9, vmax
    assert float(np.abs(ds.p_e_base[-10:]).max()) <= 2e-2 * p_hydro
    assert float(np.abs(end.u).max()) <= 5e-4
    assert float(np.abs(end.u_f).max()) <= 0.03
    assert kinetic_window(ds, P, 2.0, 2.5) < kinetic_window(ds, P, 0.5, 1.0)


@pytest.mark.parametrize("closure,tan_delta,ramp", [("C", math.tan(math.radians(30.0)), 0.0),
                                                    ("A52", 3.0, 0.0), ("A52", 3.0, 0.16)])
def test_model_ii_column_at_rest_has_no_excess_pressure(closure, tan_delta, ramp):
    """Model (II): the mass is held by friction from the start (closure C, delta = 30 deg:
    the 4.8 cm step of the collapse, its dilatancy angle holds it; A52 at phi = phi_stat has
    tan delta_eff = tan delta, so tan delta = 3 for the step, and a 16 cm ramp), hence the
    grains, the pore fluid and the water stay at rest and p^e vanishes (docs/model.md §6; the
    stick/slip decision precedes the coupling, docs/sources.md step 2). Bounds over 1 s:
    v == 0 exactly at every output, |u|, |u_f| <= 1e-12 m/s, |p_e_base| <= 1e-9 Pa
    (measured 0, 6e-17 m/s, 0 on the steps; 1e-18, 1.2e-15, 4e-13 on the ramp. Before the
    fix the two steps moved within 1 s, with |u| ~ 4e-5 / 4e-3 m/s, |p_e_base| ~ 1e2 Pa)."""
    ds, P = collapse(model="II", delta=math.degrees(math.atan(tan_delta)), phi=0.6, T=1.0,
                     nout=11, closure=closure, ramp=ramp)
    assert float(ds.time[-1]) == 1.0
    assert np.all(ds.v.values == 0.0)
    assert float(np.abs(ds.u).max()) <= 1e-12
    assert float(np.abs(ds.u_f).max()) <= 1e-12
    assert float(np.abs(ds.p_e_base).max()) <= 1e-9
