"""The coupled passes of the source step (shear_passes > 1, docs/convergence.md): the
dilatancy, stage A and stage B redone from the same input with the shear rate of the last
pass's output, towards the fixed point where the dilatancy's shear rate is that of the
step's output state. One pass is the solvers' default scheme, bit for bit; more passes
keep the volumes to round-off and do iterate, and change nothing without dilatancy. The
case-file key numerics.source_passes reaches the solver, the output file and the restart
fingerprint."""
import numpy as np
import pytest
import tomli_w
import xarray as xr

from case_data import valid
from dilaflow import api
from dilaflow.case.validate import DEFAULT_SOURCE_PASSES
from dilaflow.cli import main
from dilaflow.model.params import CLOSURE_NONE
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


# ------------------------------------------- the case-file key numerics.source_passes
def case_file(tmp_path, **numerics):
    case = valid(1)
    case["numerics"].update(numerics)
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    return path


def keyword_run(case, n):
    num = case.numerics
    return solver1d.solve(case.params, case.x, case.b, dict(case.fields), bc=case.bc,
                          t_end=num.t_end, times=num.times, cfl=num.cfl, order=num.order,
                          shear_passes=n, splitting=num.splitting)


def assert_same_data(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        assert np.array_equal(a[name].values, b[name].values, equal_nan=True), name


def test_the_key_reaches_the_solver_and_the_default_passes_act(tmp_path):
    """source_passes = 1 is the keyword run with one pass, bit for bit; the default (the
    coupled passes: closure A52 dilates) is the keyword run with as many, and differs."""
    path = case_file(tmp_path)
    one = api.load_case(path, ["numerics.source_passes=1"])
    default = api.load_case(path)
    assert default.numerics.source_passes == DEFAULT_SOURCE_PASSES
    a, b = api.run(one), api.run(default)
    assert (a.attrs["source_passes"], b.attrs["source_passes"]) == (1, DEFAULT_SOURCE_PASSES)
    assert_same_data(a, keyword_run(one, 1))
    assert_same_data(b, keyword_run(default, DEFAULT_SOURCE_PASSES))
    assert float(np.max(np.abs(a.phi.values[-1] - b.phi.values[-1]))) > 1e-6


def test_cli_set_passes_reach_the_output_file(tmp_path):
    path, out = case_file(tmp_path), tmp_path / "o.nc"
    assert main(["run", str(path), "-o", str(out), "-q",
                 "--set", "numerics.source_passes=3"]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["source_passes"] == 3
        assert "source_passes = 3" in ds.attrs["case"]        # the resolved case
    assert main(["run", str(path), "-o", str(out), "-q"]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["source_passes"] == DEFAULT_SOURCE_PASSES


@pytest.mark.parametrize("bad", [0, -1, 2.0, True])
def test_the_solver_keyword_refuses_what_is_not_a_count(bad):
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", 20)
    with pytest.raises(ValueError) as info:
        solver1d.solve(P, x, b, f, t_end=0.1, times=[0.0, 0.1], shear_passes=bad)
    assert str(info.value) == f"shear_passes={bad!r}: must be an integer >= 1"


def test_restart_continues_only_the_same_number_of_passes(tmp_path):
    """A checkpoint of a run with n passes restarts bit for bit with n passes; another
    number continues another scheme and is refused naming source_passes. A checkpoint
    without the entry (written before the setting existed) ran one pass."""
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", 60)
    kw = dict(bc=("wall", "wall"), t_end=0.3, times=np.linspace(0.0, 0.3, 4))
    ck = tmp_path / "run.checkpoint.npz"
    full = solver1d.solve(P, x, b, f, checkpoint=(ck, 0.1), shear_passes=4, **kw)
    with np.load(ck) as z:
        assert 0.2 <= float(z["t"]) < 0.3 and int(z["fp_source_passes"]) == 4
        stored = {k: z[k] for k in z.files}
    again = solver1d.solve(P, x, b, f, restart=ck, shear_passes=4, **kw)
    assert_same_data(full, again)
    assert (again.attrs["n_steps"], again.attrs["source_passes"]) == \
        (full.attrs["n_steps"], 4)
    with pytest.raises(ValueError) as info:
        solver1d.solve(P, x, b, f, restart=ck, shear_passes=1, **kw)
    assert str(info.value) == (f"{ck}: checkpoint written with different settings: "
                               "source_passes (4 in the checkpoint, 1 now)")
    old = tmp_path / "old.checkpoint.npz"
    np.savez(old, **{k: v for k, v in stored.items() if k != "fp_source_passes"})
    with pytest.raises(ValueError, match=r"source_passes \(1 in the checkpoint, 4 now\)"):
        solver1d.solve(P, x, b, f, restart=old, shear_passes=4, **kw)
    assert solver1d.solve(P, x, b, f, restart=old, shear_passes=1, **kw).attrs[
        "source_passes"] == 1


def test_without_dilatancy_the_passes_change_nothing():
    """Closure none (the two_layer limit): the passes find the first pass's state again,
    bit for bit (the case file's default there is one pass: they would only cost)."""
    P = rondon.params("dense", constants.load())._replace(closure=CLOSURE_NONE)
    x, b, f = rondon.initial_fields("dense", 60)
    kw = dict(bc=("wall", "wall"), t_end=0.5, times=[0.0, 0.25, 0.5])
    one = solver1d.solve(P, x, b, f, shear_passes=1, **kw)
    many = solver1d.solve(P, x, b, f, shear_passes=12, **kw)
    assert float(np.nanmax(one.speed_max.values)) > 1e-2              # the mass slides
    assert_same_data(one, many)
