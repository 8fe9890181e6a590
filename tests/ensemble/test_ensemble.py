"""Ensembles without Dask: the file, its validation, the sampling, the serial runner, the
manifest and resume, a member against ``dilaflow run``, failures, the report's products
against known answers, Sobol' indices (the Dask runs are in test_ensemble_dask.py)."""
import json
import os
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from dilaflow.cli import main
from dilaflow.ensemble.report import gather, products, write_report
from dilaflow.ensemble.runner import run_ensemble
from dilaflow.ensemble.sensitivity import rank_correlations, saltelli_rows, sobol_indices
from dilaflow.ensemble.spec import load_ensemble
from dilaflow.errors import DilaflowError

ROOT = Path(__file__).resolve().parents[2]
BASE = ROOT / "examples" / "collapse_loose.toml"
FIXED = '["domain.nx=50", "numerics.t_end=0.4", "numerics.n_output=9"]'
FIELDS = ("h_m_max", "speed_max", "p_e_base_max", "p_e_base_min", "arrival_time", "front")


def ens_file(tmp_path, params: str, head: str = 'members = 4\nsampling = "latin_hypercube"',
             extra: str = "", name="ens.toml") -> Path:
    path = tmp_path / name
    path.write_text(f'[ensemble]\nname = "t"\nbase = "{BASE}"\nseed = 3\n{head}\n'
                    f"set = {FIXED}\n\n{params}\n{extra}\n")
    return path


K_PHI = """
[parameters.K]
keys = "physics.K"
distribution = "uniform"
low = 1.0
high = 3.0

[parameters.phi0]
keys = ["initial.region[0].phi"]
distribution = "normal"
mean = 0.55
std = 0.01
low = 0.535
high = 0.565
"""
K_GRID = """
[parameters.K]
keys = "physics.K"
distribution = "values"
values = [1.5, 2.5]

[parameters.phi_bg]
keys = "initial.phi"
distribution = "values"
values = [0.54, 0.56]
"""


def same_bits(a: xr.Dataset, b: xr.Dataset, names) -> bool:
    return all(np.asarray(a[n].values).tobytes() == np.asarray(b[n].values).tobytes()
               for n in names)


# ------------------------------------------------------------------ sampling
def test_same_file_same_samples_and_latin_strata(tmp_path):
    path = ens_file(tmp_path, K_PHI, 'members = 16\nsampling = "latin_hypercube"')
    a, b = load_ensemble(path), load_ensemble(path)
    va = np.array([[m.values["K"], m.values["phi0"]] for m in a.members])
    vb = np.array([[m.values["K"], m.values["phi0"]] for m in b.members])
    assert va.tobytes() == vb.tobytes() and a.digest == b.digest
    # one sample of K in each of the 16 equal strata of [1, 3] (a Latin hypercube)
    strata = np.floor((va[:, 0] - 1.0) / 2.0 * 16).astype(int)
    assert sorted(strata) == list(range(16))
    # truncation respected, and the sample enters the member's case
    assert np.all((va[:, 1] >= 0.535) & (va[:, 1] <= 0.565))
    assert [m.raw["initial"]["region"][0]["phi"] for m in a.members] == list(va[:, 1])
    other = load_ensemble(path, ["ensemble.seed=4"])
    assert other.digest != a.digest


def test_grid_scale_and_dummy(tmp_path):
    params = K_GRID + """
[parameters.length]
keys = "initial.region[0].x_max"
distribution = "values"
op = "scale"
values = [1.0, 1.5]

[parameters.dummy]
keys = []
distribution = "uniform"
low = 0.0
high = 1.0
levels = 3
"""
    ens = load_ensemble(ens_file(tmp_path, params, 'sampling = "grid"'))
    assert len(ens.members) == 2 * 2 * 2 * 3
    x_max = {m.raw["initial"]["region"][0]["x_max"] for m in ens.members}
    assert x_max == {0.06, 0.06 * 1.5}
    assert {m.values["dummy"] for m in ens.members} == {0.0, 0.5, 1.0}


@pytest.mark.parametrize("params, key", [
    (K_PHI.replace("high = 0.565", "high = 1.2").replace("std = 0.01", "std = 0.3"),
     "initial.region[0].phi"),
    (K_PHI.replace('keys = "physics.K"', 'keys = "physics.KK"'), "physics.KK"),
])
def test_bad_member_is_one_line_naming_member_and_key(tmp_path, capsys, params, key):
    path = ens_file(tmp_path, params, 'members = 64\nsampling = "monte_carlo"')
    with pytest.raises(DilaflowError) as exc:
        load_ensemble(path)
    text = str(exc.value)
    assert "\n" not in text and "member " in text and key in text
    out = tmp_path / "out"
    assert main(["ensemble", str(path), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0] and not out.exists()


def test_bad_ensemble_key(tmp_path):
    path = ens_file(tmp_path, K_PHI.replace("std = 0.01", "std = -0.01"))
    with pytest.raises(DilaflowError, match=r"parameters\.phi0\.std = -0\.01: must be > 0"):
        load_ensemble(path)


# ------------------------------------------------------------- serial runs
@pytest.fixture(scope="module")
def grid_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("grid")
    path = ens_file(tmp, K_GRID, 'sampling = "grid"', '[keep]\npoints = {x10 = 0.1}')
    ens = load_ensemble(path)
    manifest = run_ensemble(ens, tmp / "out", serial=True, progress=False, log=lambda *a: 0)
    return ens, tmp / "out", manifest


def test_member_equals_dilaflow_run(grid_run, tmp_path):
    ens, out, manifest = grid_run
    assert [e["status"] for e in manifest["members"]] == ["done"] * 4
    m = ens.members[2]
    sets = ["domain.nx=50", "numerics.t_end=0.4", "numerics.n_output=9",
            f"physics.K={m.values['K']!r}", f"initial.phi={m.values['phi_bg']!r}"]
    target = tmp_path / "run.nc"
    args = ["run", str(BASE), "-o", str(target), "-q"]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 0
    with xr.open_dataset(target) as ref, xr.open_dataset(out / "members/m00002.nc") as got:
        assert same_bits(ref, got, FIELDS[:-1] + ("solid_volume", "energy"))
        h = ref["h_m"].values > ens.keep["h_threshold"]
        front = [ref.x.values[np.nonzero(r)[0][-1]] for r in h]
        assert np.array_equal(got["front"].values, front)
        assert float(got["arrival_x10"]) == float(ref["arrival_time"].sel(x=0.1,
                                                                          method="nearest"))


def test_resume_runs_only_missing_members(grid_run, tmp_path):
    ens, ref_out, _ = grid_run
    import shutil
    out = tmp_path / "out"
    shutil.copytree(ref_out, out)
    man = json.loads((out / "manifest.json").read_text())
    # the states an interrupted run leaves: member 0 written but not yet in the manifest
    # (client killed between the two), member 1 in the manifest but its file gone, a
    # temporary file of a killed writer, member 3 never started
    man["members"][0]["status"] = "pending"
    man["members"][3].update(status="pending", attempts=0)
    (out / "manifest.json").write_text(json.dumps(man))
    (out / "members/m00001.nc").unlink()
    (out / "members/m00003.nc").unlink()
    (out / "members/.m00002.nc.abc.tmp").write_text("partial")
    keep = {i: os.stat(out / f"members/m{i:05d}.nc").st_mtime_ns for i in (0, 2)}
    manifest = run_ensemble(ens, out, serial=True, progress=False, log=lambda *a: 0)
    assert [e["status"] for e in manifest["members"]] == ["done"] * 4
    assert [e["attempts"] for e in manifest["members"]] == [1, 2, 1, 1]
    assert {i: os.stat(out / f"members/m{i:05d}.nc").st_mtime_ns for i in (0, 2)} == keep
    assert sorted(p.name for p in (out / "members").iterdir()) == \
        [f"m{i:05d}.nc" for i in range(4)]
    a, b = gather(ref_out), gather(out)
    assert same_bits(a, b, FIELDS + ("runout", "param_K"))


def test_other_design_in_folder_is_refused(grid_run, tmp_path):
    ens, out, _ = grid_run
    other = load_ensemble(ens_file(tmp_path, K_GRID.replace("2.5]", "2.6]"), 'sampling = "grid"'))
    with pytest.raises(DilaflowError, match="holds another ensemble design"):
        run_ensemble(other, out, serial=True, progress=False)


def test_failing_member_is_recorded_and_others_complete(tmp_path, capsys, monkeypatch):
    """A member whose run fails (here the solver of the member with K = 2 stops with the
    error a non-finite state gives: every case that `check` accepts is meant to run, so
    the failure is injected) is recorded with its one-line error; the others complete."""
    from dilaflow import api
    real_run = api.run

    def failing_run(case, **kw):
        if case.params.K == 2.0:
            raise FloatingPointError("non-finite state at t = 0.01 s, x = 0.1 m")
        return real_run(case, **kw)
    monkeypatch.setattr(api, "run", failing_run)
    params = K_GRID.replace("values = [1.5, 2.5]", "values = [1.5, 2.0, 2.5]") \
        .replace("values = [0.54, 0.56]", "values = [0.55]")
    path = ens_file(tmp_path, params, 'sampling = "grid"')
    out = tmp_path / "out"
    assert main(["ensemble", str(path), "-o", str(out), "--serial", "-q"]) == 1
    man = json.loads((out / "manifest.json").read_text())
    status = [e["status"] for e in man["members"]]
    assert status == ["done", "failed", "done"]
    assert "non-finite state" in man["members"][1]["error"]
    assert not (out / "members/m00001.nc").exists()
    report = (out / "report.md").read_text()
    assert "## Failed members" in report and "| 1 | " in report
    with xr.open_dataset(out / "ensemble.nc") as ds:
        assert list(ds.status.values) == status
        assert np.isnan(ds.runout.values[1]) and np.all(np.isfinite(ds.runout.values[[0, 2]]))
        assert int(ds.attrs["n_done"]) == 2


def test_manifest_written_at_once_for_a_failure_and_at_the_end(tmp_path, monkeypatch):
    """Finished members reach the manifest at most once a second (MANIFEST_EVERY; here
    never before the end), a failed one at once; the manifest at the end, also of a run
    that an interrupt stops, holds every member the client recorded."""
    from dilaflow import api
    from dilaflow.ensemble import runner
    real_run = api.run
    monkeypatch.setattr(runner, "MANIFEST_EVERY", float("inf"))
    state = {"calls": 0}

    def run(case, **kw):
        state["calls"] += 1
        if state["calls"] == 2:
            raise FloatingPointError("non-finite state")
        if state["calls"] == 4:
            raise KeyboardInterrupt
        return real_run(case, **kw)
    monkeypatch.setattr(api, "run", run)
    path = ens_file(tmp_path, K_GRID, 'sampling = "grid"')
    out = tmp_path / "out"
    on_disk = []

    def log(*a):                         # called after a failed member is recorded
        man = json.loads((out / "manifest.json").read_text())
        on_disk.append([e["status"] for e in man["members"]])
    with pytest.raises(KeyboardInterrupt):
        run_ensemble(load_ensemble(path), out, serial=True, progress=False, log=log)
    # the first record writes (none was written for a second), the second is the failure
    assert on_disk == [["done", "failed", "pending", "pending"]]
    man = json.loads((out / "manifest.json").read_text())
    assert [e["status"] for e in man["members"]] == ["done", "failed", "done", "pending"]


def test_member_file_is_classic_netcdf_and_reads_back_as_netcdf4(tmp_path):
    """A member's file is NetCDF's classic 64-bit offset format and reads back as the
    NETCDF4 file of dilaflow's writer does (values, NaN, attributes); an integer beyond
    32 bits, which the classic format cannot hold, is written as NETCDF4."""
    from dilaflow import api
    from dilaflow.ensemble.member import write_member
    x = np.linspace(0.0, 1.0, 7)
    ds = xr.Dataset({"h_m_max": ("x", np.where(x > 0.5, np.nan, x)),
                     "runout": ((), 0.75), "front": ("time", [0.1, 0.2])},
                    coords={"x": x, "time": [0.0, 1.0]},
                    attrs={"case": "[case]\nname = \"t\"", "member": 3, "cfl": 0.45,
                           "flag": True, "param_K": 1.5})
    write_member(ds, tmp_path / "m.nc")
    api.write(ds, tmp_path / "n4.nc")
    assert (tmp_path / "m.nc").read_bytes()[:4] == b"CDF\x02"
    with xr.open_dataset(tmp_path / "m.nc", engine="netcdf4") as a, \
            xr.open_dataset(tmp_path / "n4.nc", engine="netcdf4") as b:
        assert a.identical(b)
        assert a["h_m_max"].attrs["units"] == "m"
    big = ds.assign(n_steps=((), np.int64(2 ** 40)))
    write_member(big, tmp_path / "big.nc")
    assert (tmp_path / "big.nc").read_bytes()[:4] == b"\x89HDF"
    with xr.open_dataset(tmp_path / "big.nc", engine="netcdf4") as c:
        assert int(c["n_steps"]) == 2 ** 40
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.nc", "m.nc", "n4.nc"]


# ----------------------------------------------------------------- products
def test_probabilities_and_percentiles_known_answers(grid_run):
    _, out, _ = grid_run
    ds = gather(out)
    big = float(ds.h_m_max.max()) * 2
    rep = {"thresholds": {"h_m_max": [1e-3, big], "speed_max": [0.0]},
           "percentiles": [0.0, 50.0, 100.0]}
    p = products(ds, rep)
    prob = p["P_h_m_max"]
    # inside the initial column every member is at least 4.8 cm thick: probability 1;
    # a threshold above every maximum: probability 0; far downstream nobody arrives
    assert np.all(prob.sel(threshold_h_m_max=1e-3).values[ds.x.values < 0.06] == 1.0)
    assert np.all(prob.sel(threshold_h_m_max=big).values == 0.0)
    assert prob.sel(threshold_h_m_max=1e-3).values[-1] == 0.0
    manual = np.mean([ds.h_m_max.values[i] > 1e-3 for i in range(4)], axis=0)
    assert np.array_equal(prob.sel(threshold_h_m_max=1e-3).values, manual)
    assert np.array_equal(p.h_m_max_percentile.sel(percentile=100.0).values,
                          ds.h_m_max.max("member").values)
    assert np.array_equal(p.h_m_max_percentile.sel(percentile=0.0).values,
                          ds.h_m_max.min("member").values)
    assert p.rank_correlation.dims == ("measure", "parameter")


def test_report_files(grid_run):
    _, out, _ = grid_run
    ds = write_report(out)
    assert {p.name for p in (out / "figures").iterdir()} == {
        "P_h_m_max.png", "front_fan.png", "scatter_runout.png", "sensitivity.png"}
    with xr.open_dataset(out / "ensemble.nc") as back:
        assert back.sizes["member"] == 4
        assert np.array_equal(back.P_h_m_max.values, ds.P_h_m_max.values)
    assert "| runout |" in (out / "report.md").read_text()


# --------------------------------------------------------------- sensitivity
def test_sobol_indices_of_ishigami_function():
    """Ishigami f = sin x1 + 7 sin^2 x2 + 0.1 x3^4 sin x1, x_i ~ U(-pi, pi): S1 = (0.3139,
    0.4424, 0), ST = (0.5576, 0.4424, 0.2437) (Saltelli et al. 2010)."""
    from scipy.stats import qmc
    d, n = 3, 2 ** 13
    ab = qmc.Sobol(d=2 * d, scramble=True, seed=1).random(n) * 2 * np.pi - np.pi
    x = saltelli_rows(ab[:, :d], ab[:, d:])
    y = np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])
    res = sobol_indices(y, d, n_boot=20)
    assert np.allclose(res["S1"], [0.3139, 0.4424, 0.0], atol=0.02)
    assert np.allclose(res["ST"], [0.5576, 0.4424, 0.2437], atol=0.02)


def test_rank_correlation_of_monotone_and_independent():
    rng = np.random.default_rng(0)
    x = rng.random((200, 2))
    rho = rank_correlations(x, np.exp(3 * x[:, 0]))
    assert rho[0] == pytest.approx(1.0, abs=1e-12) and abs(rho[1]) < 0.2


def test_dummy_parameter_has_zero_sobol_indices(tmp_path):
    params = """
[parameters.K]
keys = "physics.K"
distribution = "uniform"
low = 1.0
high = 3.0

[parameters.dummy]
keys = []
distribution = "uniform"
low = 0.0
high = 1.0
"""
    path = ens_file(tmp_path, params, 'members = 4\nsampling = "saltelli"')
    ens = load_ensemble(path)
    assert len(ens.members) == 4 * (2 + 2)
    run_ensemble(ens, tmp_path / "out", serial=True, progress=False)
    ds = products(gather(tmp_path / "out"))
    j = list(ds.parameter.values).index("dummy")
    for m in ("runout", "p_e_base_peak", "speed_peak"):
        assert ds.sobol_S1.sel(measure=m).values[j] == 0.0
        assert ds.sobol_ST.sel(measure=m).values[j] == 0.0
    assert ds.sobol_ST.sel(measure="speed_peak", parameter="K") > 0.1


def test_0d_base_is_refused(tmp_path):
    path = ens_file(tmp_path, K_PHI)
    path.write_text(path.read_text().replace(str(BASE), str(BASE.parent /
                                                            "uniform_layer_loose.toml")))
    with pytest.raises(DilaflowError, match="ensemble.base: ensembles need a 1D or 2D"):
        load_ensemble(path)


@pytest.mark.slow
def test_2d_probability_of_reach_geotiff_in_dem_crs(tmp_path):
    import rasterio
    path = ROOT / "examples" / "ensemble_dem_collapse.toml"
    out = tmp_path / "dem"
    assert main(["ensemble", str(path), "-o", str(out), "--serial", "-q",
                 "--set", "ensemble.members=2",
                 "--set", 'ensemble.set=["numerics.t_end=0.2", "numerics.n_output=3"]']) == 0
    with rasterio.open(ROOT / "examples" / "valley_dem.tif") as dem:
        crs = dem.crs
    with rasterio.open(out / "maps" / "P_h_m_max_gt_0.01.tif") as tif:
        assert tif.crs == crs
        prob = tif.read(1)[::-1]                     # north-up rows -> ascending y
    with xr.open_dataset(out / "ensemble.nc") as ds:
        assert np.array_equal(prob, ds.P_h_m_max.sel(threshold_h_m_max=0.01).values)
        # the release disc (h_m = 1.5 m at t = 0) is reached by every member
        first = xr.open_dataset(out / "members/m00000.nc")
        inside = first.h_m_max.values > 1.0
        assert inside.any() and np.all(prob[inside] == 1.0)
        first.close()


def test_progress_bar_counts_done_failed_running():
    import io
    from rich.console import Console
    from dilaflow.ensemble.progress import MemberProgress
    manifest = {"members": [{"status": s} for s in ("done", "done", "failed", "pending")]}
    buf = io.StringIO()
    bar = MemberProgress(4, manifest, console=Console(file=buf, width=150))
    with bar:
        bar.running = 1
        manifest["members"][3]["status"] = "done"
        bar.update()
    text = buf.getvalue()
    assert "done 3  failed 1  running 1" in text and "4/4" in text


def test_progress_bar_paused_while_workers_fork():
    """The bar's live display (and with it its refresh thread) is stopped while the
    cluster forks its workers, and runs again afterwards."""
    import io
    import threading
    from rich.console import Console
    from dilaflow.ensemble.progress import MemberProgress
    manifest = {"members": [{"status": "pending"}]}
    bar = MemberProgress(1, manifest, console=Console(file=io.StringIO(), width=150))

    def refreshing() -> int:
        threads = [t for t in threading.enumerate() if type(t).__name__ == "_RefreshThread"]
        for t in threads:
            t.join(timeout=0.5)                # a stopped one ends within one refresh
        return sum(t.is_alive() for t in threads)

    with bar:
        before = (bar.bar.live.is_started, refreshing())
        with bar.paused():
            paused = (bar.bar.live.is_started, refreshing())
        after = bar.bar.live.is_started
    assert before == (True, 1) and paused == (False, 0) and after
