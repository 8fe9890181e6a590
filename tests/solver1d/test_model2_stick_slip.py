"""Model (II)'s excess pore pressure at the boundary of resting grains converges under
dx/2 (docs/convergence.md, "Model (II) under dx/2"; docs/sources.md, steps 4-5): the dense
Rondon collapse with closure (C), Model (II), to t = 0.3 s at nx = 100, 200, 400. With
stage A and stage B split (one A, then B's per-cell Coulomb projection) the peak
|p_e_base| doubled with each halving of dx (321, 537, 1004 Pa: 0.87, 1.46, 2.73 x the
lithostatic pressure); with the two iterated to their fixed point (step.friction_stages)
it stays below 1.5 x lithostatic (1.22, 1.44, 0.92; 1.06 and 1.26 at nx = 800 and 1600)
and does not grow from nx = 200 to 400. The peaks of nx = 100 to 400 are at the first
output (7.5 ms) beside the resting grains 1 cm behind the column's corner, a transient that
moves with the time step (1.19, 1.05, 0.89 at cfl 0.225): their increments are not a
convergence figure (docs/convergence.md, "Model (II) under dx/2")."""
import warnings

import numpy as np
import pytest

from dilaflow.model.params import CLOSURE_C, MODEL_II
from dilaflow.numerics.sources.lines import ST_FIXED_POINT
from dilaflow.solvers import solver1d
from dilaflow.validation import constants, rondon

T_END = 0.3


def spy_scratch(monkeypatch):
    """The scratches solver1d makes (their state row counts the fixed-point solves)."""
    made, orig = [], solver1d.new_row_scratch

    def spy(*a):
        made.append(orig(*a))
        return made[-1]
    monkeypatch.setattr(solver1d, "new_row_scratch", spy)
    return made


def collapse(nx, P):
    """(max |p_e_base| / lithostatic over space and 41 outputs, stage-A re-solves, steps)."""
    x, b, f = rondon.initial_fields("dense", nx)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=T_END,
                            times=np.linspace(0.0, T_END, 41), cfl=0.45)
    lith = (P.rho_s - P.rho_f) * P.g_n * np.nanmax(ds.phi.values * ds.h_m.values)
    return float(np.nanmax(np.abs(ds.p_e_base.values))) / lith, ds.attrs["n_steps"]


@pytest.fixture(scope="module")
def params():
    return rondon.params("dense", constants.load())


def test_model2_pore_pressure_bounded_under_dx_halving(params, monkeypatch):
    made = spy_scratch(monkeypatch)
    P = params._replace(closure=CLOSURE_C, pressure_model=MODEL_II)
    peaks = []
    for nx in (100, 200, 400):
        made.clear()
        r, nsteps = collapse(nx, P)
        peaks.append(r)
        assert sum(int(sc[1][7][ST_FIXED_POINT]) for sc in made) > 0    # it did iterate
    assert max(peaks) <= 1.5, peaks                    # split: 2.73 at nx = 400
    assert peaks[2] <= peaks[1], peaks                 # split: 1.46, then 2.73


def test_no_fixed_point_where_the_stresses_are_local(params, monkeypatch):
    """The validation's Model (I): no Psi coupling, so stage B after stage A is each cell's
    joint step already, and the step runs one A and one B per pass (bit for bit the
    split scheme: the stored references of tests/solver1d/test_step1d.py)."""
    made = spy_scratch(monkeypatch)
    collapse(100, params)
    assert params.pressure_model != MODEL_II
    assert sum(int(sc[1][7][ST_FIXED_POINT]) for sc in made) == 0
