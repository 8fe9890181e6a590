"""The coupled passes of the source step (shear_passes > 1, docs/convergence.md): the
dilatancy, stage A and stage B redone from the same input with the shear rate of the last
pass's output, towards the fixed point where the dilatancy's shear rate is that of the
step's output state. One pass is the default scheme, bit for bit; more passes keep the
volumes to round-off and do iterate."""
import numpy as np
import pytest

from dilaflow.solvers import solver1d
from dilaflow.numerics.sources import step
from dilaflow.validation import constants, rondon

pytestmark = pytest.mark.filterwarnings("ignore::dilaflow.solvers.solver1d.HyperbolicityWarning")


def dense(nx=100, t_end=1.0, **kw):
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", nx)
    return solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=t_end,
                          times=[0.0, 0.5 * t_end, t_end], **kw)


def test_one_pass_is_the_default_scheme_bit_for_bit():
    a, c = dense(), dense(shear_passes=1)
    for name in a.variables:
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name


def test_coupled_passes_conserve_and_iterate(monkeypatch):
    made = []
    orig = solver1d.new_row_scratch

    def spy(N):
        made.append(orig(N))
        return made[-1]
    monkeypatch.setattr(solver1d, "new_row_scratch", spy)
    one, many = dense(), dense(shear_passes=8)
    st = made[-1][1][7]                                # LineScratch state of the last run
    assert st[step.ST_SHEAR_PASSES] == 8
    assert st[step.ST_PASSES] > 1.5 * many.attrs["n_steps"]   # passes beyond the first
    for ds in (one, many):
        sv, fv = ds.solid_volume.values, ds.fluid_volume.values
        assert abs(sv[-1] - sv[0]) <= 1e-12 * sv[0]
        assert abs(sv[-1] + fv[-1] - sv[0] - fv[0]) <= 1e-12 * (sv[0] + fv[0])
    assert float(np.max(np.abs(many.h_m.values[-1] - one.h_m.values[-1]))) > 1e-6  # it acts
