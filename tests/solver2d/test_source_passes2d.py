"""numerics.source_passes in 2D: the case-file key reaches solver2d (1: the keyword run
with one pass, bit for bit; the default where the grains dilate: the coupled passes, an
answer of its own) and is recorded in the output's attributes."""
import numpy as np
import pytest
import tomli_w

from case_data import valid
from dilaflow import api
from dilaflow.case.validate import DEFAULT_SOURCE_PASSES
from dilaflow.solvers import solver2d

pytestmark = pytest.mark.filterwarnings("ignore::dilaflow.solvers.solver1d.HyperbolicityWarning")


def test_the_key_reaches_solver2d_and_the_default_passes_act(tmp_path):
    case = valid(2)
    case["numerics"].update(t_end=0.1, output_times=[0.0, 0.05, 0.1])
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    one, default = api.load_case(path, ["numerics.source_passes=1"]), api.load_case(path)
    assert default.numerics.source_passes == DEFAULT_SOURCE_PASSES
    a, b = api.run(one), api.run(default)
    assert (a.attrs["source_passes"], b.attrs["source_passes"]) == (1, DEFAULT_SOURCE_PASSES)
    num = one.numerics
    kw = dict(bc=one.bc, t_end=num.t_end, times=num.times, cfl=num.cfl, order=num.order,
              splitting=num.splitting)
    ref = solver2d.solve(one.params, one.x, one.y, one.b, dict(one.fields), shear_passes=1,
                         **kw)
    assert set(a.data_vars) >= set(ref.data_vars)
    for name in ref.data_vars:
        assert np.array_equal(a[name].values, ref[name].values, equal_nan=True), name
    assert float(np.max(np.abs(a.phi.values[-1] - b.phi.values[-1]))) > 1e-6
