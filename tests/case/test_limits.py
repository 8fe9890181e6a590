"""What `check` accepts, a run can do: cost and range limits before any work, and the
run-time guards (collapsed 0D step, energy growth, speed bound) after. The reproducers of
the bad-input report are named regression tests; a hypothesis fuzz throws extreme values at
the validation (no solver runs)."""
import math
import os
from pathlib import Path

import numpy as np
import pytest
import tomli_w
import xarray as xr
from hypothesis import HealthCheck, given, settings, strategies as st

from case_data import valid
from dilaflow import api
from dilaflow.case import load, memory
from dilaflow.cli import main
from dilaflow.errors import CaseWarning


def check_line(tmp_path, capsys, case, *sets):
    """rc and the single stderr line of `dilaflow check`."""
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    args = ["check", str(path)] + [a for s in sets for a in ("--set", s)]
    rc = main(args)
    err = capsys.readouterr().err
    assert len(err.splitlines()) <= 1 and "Traceback" not in err, err
    return rc, err.removeprefix(f"error: {path}: ").strip()


@pytest.fixture
def memory_24g(monkeypatch):
    monkeypatch.setattr(memory, "machine_memory", lambda: 24 * 2**30)


@pytest.mark.parametrize("dim,setting,expected", [
    (1, "domain.nx=1000000000", "domain.nx = 1000000000: must lie in [4, 1e+08]"),
    (1, "domain.nx=9223372036854775807", "domain.nx = 9223372036854775807: must lie in [4, "),
    (1, "domain.nx=100000000000000000000", "domain.nx = 100000000000000000000: must lie in"),
    (1, "domain.nx=50000000", "domain.nx = 50000000: needs ~37.3 GiB for the grid (this machine has "
                              "24 GiB); lower domain.nx"),
    (0, "numerics.n_output=1000000000", "numerics.n_output = 1000000000: needs ~358 GiB for "
                                        "the outputs (this machine has 24 GiB); lower "
                                        "numerics.n_output"),
    (0, "physics.g=1e300", "physics.g = 1e+300: must lie in [0.001, 1000] m s-2"),
    (1, "physics.g=1e300", "physics.g = 1e+300: must lie in [0.001, 1000] m s-2"),
    (0, "initial.h_m=1e-300", "initial.h_m = 1e-300: must be >= 1e-06 m"),
    (0, "physics.eta_f=1e12", "physics.eta_f = 1000000000000.0: must lie in [1e-07, 1000] Pa s"),
    (0, "physics.K=1e29", "physics.K = 1e+29: must lie in [0, 1000]"),
    (2, "bed.offset=1e300", "bed.offset = 1e+300: must lie in [-100000, 100000] m"),
    (0, "numerics.h_dry=100", "numerics.h_dry = 100.0: must lie in [1e-14, 0.01] m"),
    (1, "numerics.h_dry=100", "numerics.h_dry = 100.0: must lie in [1e-14, 0.01] m"),
    (1, "initial.v=1e9", "initial.v = 1000000000.0: must lie in [-1000, 1000] m s-1"),
    (1, "numerics.t_end=1e300", "numerics.t_end = 1e+300: must lie in [0, 1e+08] s"),
])
def test_reproducers_are_refused_by_check_in_one_line(tmp_path, capsys, memory_24g, dim,
                                                      setting, expected):
    rc, line = check_line(tmp_path, capsys, valid(dim), setting)
    assert rc == 2 and line.startswith(expected), line


def test_h_m_at_or_below_h_dry_in_0d_is_refused(tmp_path, capsys):
    rc, line = check_line(tmp_path, capsys, valid(0), "numerics.h_dry=0.005")
    assert rc == 2 and line == ("initial.h_m = 0.0049: must be > numerics.h_dry = 0.005 "
                                "(else the layer is dry)")


def test_a_dry_grid_is_one_warning_line(tmp_path, capsys):
    case = valid(1)
    case["initial"] = {"phi": 0.55, "h_m": 0.0, "h_f": 0.0}
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(case))
    assert main(["check", str(path)]) == 0
    assert capsys.readouterr().err == ("warning: initial: every cell is dry (h_m and h_f <= "
                                       "numerics.h_dry = 1e-08 m): nothing will move; set a "
                                       "thickness, e.g. in an [[initial.region]]\n")
    with pytest.warns(CaseWarning):
        load.load_case(path)


def test_a_1d_region_that_sets_no_field_is_refused_as_in_2d(tmp_path, capsys):
    case = valid(1)
    case["initial"]["region"] = [{"x_min": 0.0, "x_max": 0.3}]
    rc, line = check_line(tmp_path, capsys, case)
    assert rc == 2 and line.startswith("initial.region[0]: sets no field; give at least one "
                                       "of phi, h_m")


# --------------------------------------------------------------------- run-time guards
def stand_in(ds_of_case):
    def solve(case, progress, checkpoint, restart):
        return ds_of_case(case)
    return solve


def series_0d(case, energy, v=None):
    t = case.numerics.times
    v = np.zeros(t.size) if v is None else v
    return xr.Dataset({"energy": ("time", energy), "v": ("time", v),
                       "energy_dissipated": ("time", np.zeros(t.size))}, coords={"time": t})


def run_line(tmp_path, capsys, monkeypatch, make, dim=0):
    monkeypatch.setattr(api, "solve", stand_in(make))
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(valid(dim)))
    rc = main(["run", str(path), "-o", str(tmp_path / "out.nc"), "-q"])
    return rc, capsys.readouterr().err


def test_growing_energy_in_0d_stops_the_run_in_one_line(tmp_path, capsys, monkeypatch):
    rc, err = run_line(tmp_path, capsys, monkeypatch,
                       lambda c: series_0d(c, 14.0 * np.geomspace(1, 5.6e13, c.numerics.times.size)))
    assert rc == 1 and err == ("error: run failed: the energy grows from 14 to 7.84e+14 (t = 2 "
                               "s) in a dissipative 0D run (no output written)\n")
    assert not (tmp_path / "out.nc").exists()


def test_round_off_energy_wiggles_pass(tmp_path, capsys, monkeypatch):
    e = 14.0 * (1 + 1e-9 * np.sin(np.arange(11)))
    rc, err = run_line(tmp_path, capsys, monkeypatch, lambda c: series_0d(c, e))
    assert rc == 0 and err == ""


def test_speeds_beyond_the_physical_bound_are_one_warning_line(tmp_path, capsys, monkeypatch):
    v = np.linspace(0, 1.3e7, 11)
    rc, err = run_line(tmp_path, capsys, monkeypatch,
                       lambda c: series_0d(c, np.full(11, 14.0), v))
    bound = api.speed_bound(api.load_case(tmp_path / "case.toml"))
    assert 10 * 9.81 * 2.0 < bound < 1e4
    assert rc == 0 and err == (f"warning: speeds up to 1.3e+07 m/s, beyond any physical "
                               f"flow of this case (bound {bound:.3g} m/s): check the result "
                               "(thin films?)\n")
    assert (tmp_path / "out.nc").is_file()


def test_non_finite_energy_stops_the_run(tmp_path, capsys, monkeypatch):
    e = np.full(11, 1.0)
    e[4] = np.nan
    rc, err = run_line(tmp_path, capsys, monkeypatch, lambda c: series_0d(c, e))
    assert rc == 1 and err == "error: run failed: non-finite energy at t = 0.8 s (no output written)\n"


def test_the_stall_guard_catches_a_collapsed_step_and_forwards_progress():
    seen = []
    guard = api.StallGuard(seen.append, t_end=10.0)
    for t in np.linspace(0, 10, 50):
        guard(t)
    assert len(seen) == 50
    with pytest.raises(FloatingPointError, match=r"the time step collapsed at t = 3 s"):
        for _ in range(api.StallGuard.STALLED_CALLS + 1):
            guard(3.0 + 1e-15)
    with pytest.raises(FloatingPointError, match="non-finite time"):
        api.StallGuard(None, 1.0)(math.nan)


@pytest.mark.slow
@pytest.mark.parametrize("setting", ["physics.K=1000", "physics.eta_f=1000", "physics.g=1000",
                                     "initial.h_m=1e-6"])
def test_0d_runs_at_the_limits_end_cleanly_or_in_one_line(tmp_path, setting):
    """The real 0D solver at the edge of what check accepts."""
    import subprocess
    import sys
    example = Path(__file__).resolve().parents[2] / "examples" / "uniform_layer_loose.toml"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2] / "src"))
    proc = subprocess.run([sys.executable, "-m", "dilaflow", "run", str(example), "-o",
                           str(tmp_path / "o.nc"), "-q", "--set", setting], env=env,
                          capture_output=True, text=True, timeout=1800)
    assert "Traceback" not in proc.stderr
    if proc.returncode == 0:
        with xr.open_dataset(tmp_path / "o.nc") as ds:
            e = ds["energy"].values
            assert np.all(np.isfinite(e)) and np.max(e - e[0]) <= 1e-6 * abs(e[0]) + 1e-9
    else:
        assert proc.returncode == 1 and proc.stderr.startswith("error: run failed: ")
        assert len(proc.stderr.splitlines()) == 1


# ------------------------------------------------------------------------------ fuzz
EXTREMES = st.sampled_from([0, -1, 1e-300, -1e-300, 1e300, -1e300, 1e20, 2**63 - 1, 2**31,
                            1e9, 1e29, 1e12, 100, 0.5, True, "x", [], [1e300], {}])
KEYS = {
    0: ["physics.g", "physics.K", "physics.eta_f", "physics.rho_s", "physics.rho_f",
        "physics.p_eq.p_ref", "physics.drag.d", "numerics.t_end", "numerics.n_output",
        "numerics.h_dry", "numerics.rtol", "numerics.atol", "initial.h_m", "initial.h_f",
        "initial.v", "initial.phi"],
    1: ["domain.nx", "domain.x_min", "domain.x_max", "physics.g", "physics.drag.beta",
        "numerics.t_end", "numerics.cfl", "numerics.h_dry", "bed.amplitude", "bed.width",
        "initial.eta", "initial.v", "initial.region", "output.checkpoint_interval"],
    2: ["domain.nx", "domain.ny", "domain.y_max", "bed.offset", "bed.scale",
        "numerics.output_times", "initial.h_m", "initial.v_x", "physics.g"],
}


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(dim=st.sampled_from([0, 1, 2]), data=st.data())
def test_fuzz_extreme_values_give_one_line_and_write_nothing(tmp_path, capsys, monkeypatch,
                                                             dim, data):
    monkeypatch.setattr(api, "solve", lambda *a: pytest.fail("check must not solve"))
    picks = data.draw(st.lists(st.tuples(st.sampled_from(KEYS[dim]), EXTREMES), min_size=1,
                               max_size=3))
    case = valid(dim)
    for key, value in picks:
        *path, name = key.split(".")
        table = case
        for p in path:
            table = table.setdefault(p, {})
        table[name] = value
    work = tmp_path / f"fuzz{os.getpid()}"
    work.mkdir(exist_ok=True)
    monkeypatch.chdir(work)
    before = sorted(os.listdir(work))
    rc, line = check_line(tmp_path, capsys, case)
    assert rc in (0, 2)
    if rc == 2:
        assert line and "\n" not in line
    assert sorted(os.listdir(work)) == before
