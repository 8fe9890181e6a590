"""The dilaflow command line: check, run (end to end when the solvers exist), errors, progress."""
import io
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w
import xarray as xr
from rich.console import Console

from case_data import valid
from dilaflow import __version__, api
from dilaflow.cli import SUBCOMMANDS, build_parser, main
from dilaflow.progress import ProgressBar


def write_case(tmp_path, case, name="case.toml"):
    path = tmp_path / name
    path.write_text(tomli_w.dumps(case))
    return path


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "dilaflow", *map(str, args)],
                          capture_output=True, text=True, timeout=1800)  # generous: a cold compile


def test_version(capsys):
    """--version (in this process; `python -m dilaflow` runs in a process of its own in
    test_2d_run_plot_animate_export_end_to_end)."""
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.strip() == f"dilaflow {__version__}"


def test_every_subcommand_is_registered():
    parser = build_parser()
    names = set(parser._subparsers._group_actions[0].choices)
    assert names == {"run", "check", "plot", "animate", "validate", "export", "ensemble",
                     "ensemble-report"}
    assert len(SUBCOMMANDS) == len(names)


def test_check_prints_the_resolved_case_as_loadable_toml(tmp_path, capsys):
    path = write_case(tmp_path, valid(0))
    assert main(["check", str(path), "--set", "physics.closure=B"]) == 0
    resolved = tomllib.loads(capsys.readouterr().out)
    assert resolved["physics"]["closure"] == "B"
    assert resolved["physics"]["pressure_model"] == "II"          # default filled
    assert resolved == api.load_case(path, ["physics.closure=B"]).resolved


@pytest.mark.parametrize("text,expected", [
    ("[case]\nname = \n", "TOML syntax error"),
    (None, "no such case file"),
])
def test_unreadable_case_files_exit_2_with_one_line(tmp_path, capsys, text, expected):
    path = tmp_path / "case.toml"
    if text is not None:
        path.write_text(text)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}: ") and expected in lines[0]


def test_set_on_unknown_key_suggests_the_right_one(tmp_path, capsys):
    path = write_case(tmp_path, valid(0))
    assert main(["check", str(path), "--set", "numerics.tend=3"]) == 2
    assert capsys.readouterr().err.strip() == (f'error: {path}: numerics.tend: unknown key; '
                                                'did you mean "t_end"?')


def test_run_to_a_missing_directory_fails_before_solving(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(api, "solve", lambda *a: pytest.fail("solver must not start"))
    path = write_case(tmp_path, valid(0))
    out = tmp_path / "no_such_dir" / "out.nc"
    assert main(["run", str(path), "-o", str(out)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not out.parent.exists()


def test_restart_needs_an_existing_checkpoint_of_a_1d_or_2d_run(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(api, "solve", lambda *a: pytest.fail("solver must not start"))
    out = str(tmp_path / "o.nc")
    assert main(["run", str(write_case(tmp_path, valid(0))), "-o", out, "--restart", "c"]) == 2
    assert main(["run", str(write_case(tmp_path, valid(1), "d.toml")), "-o", out,
                 "--restart", str(tmp_path / "none.npz")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["error: --restart c: checkpoints exist for 1D and 2D runs only",
                   f"error: --restart {tmp_path / 'none.npz'}: no such checkpoint file"]


def test_checkpoint_interval_gives_the_solver_a_checkpoint_next_to_the_output(tmp_path,
                                                                               monkeypatch):
    seen = {}

    def solve(case, progress, checkpoint, restart):
        seen.update(checkpoint=checkpoint)
        raise ZeroDivisionError("stop here")
    monkeypatch.setattr(api, "solve", solve)
    out = tmp_path / "dam.nc"
    with pytest.raises(ZeroDivisionError):
        main(["run", str(write_case(tmp_path, valid(1))), "-o", str(out), "-q",
              "--set", "output.checkpoint_interval=0.25"])
    assert seen["checkpoint"] == (str(tmp_path / "dam.checkpoint.npz"), 0.25)


def test_dimension_3_is_refused_with_the_allowed_values(tmp_path, capsys):
    case = valid(0)
    case["case"]["dimension"] = 3
    assert main(["check", str(write_case(tmp_path, case))]) == 2
    assert "case.dimension = 3: must be one of 0, 1, 2" in capsys.readouterr().err


def test_unexpected_crash_propagates_and_leaves_no_output_file(tmp_path, monkeypatch):
    def crash(*args):
        raise ZeroDivisionError("a bug")
    monkeypatch.setattr(api, "solve", crash)
    path = write_case(tmp_path, valid(0))
    with pytest.raises(ZeroDivisionError, match="a bug"):
        main(["run", str(path), "-o", str(tmp_path / "out.nc"), "--quiet"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml"]


@pytest.mark.parametrize("error,text", [
    (RuntimeError, "the upper fluid layer is exhausted at t = 3 s"),
    (FloatingPointError, "positivity lost even after halving the time step 8 times"),
    (FloatingPointError, "non-finite state at t = 0.124 s, (x, y) = (1.6, 0.98) m"),
])
def test_solver_failure_is_one_line_exit_1_and_no_output(tmp_path, monkeypatch, capsys,
                                                         error, text):
    def stop(*args):
        raise error(text)
    monkeypatch.setattr(api, "solve", stop)
    path = write_case(tmp_path, valid(0))
    assert main(["run", str(path), "-o", str(tmp_path / "out.nc"), "--quiet"]) == 1
    assert capsys.readouterr().err == f"error: run failed: {text} (no output written)\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml"]


def fake_solver_output(case):
    return xr.Dataset({"phi": ("time", [case.init["phi"]] * case.numerics.times.size)},
                      coords={"time": case.numerics.times})


def test_run_writes_annotated_output_with_the_resolved_case(tmp_path, monkeypatch, capsys):
    seen = {}

    def solve(case, progress, checkpoint, restart):
        seen.update(progress=progress, t_end=case.numerics.t_end)
        return fake_solver_output(case)
    monkeypatch.setattr(api, "solve", solve)
    path = write_case(tmp_path, valid(0))
    out = tmp_path / "r.nc"
    assert main(["run", str(path), "-o", str(out), "--set", "numerics.t_end=4"]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out} (11 output times")
    with xr.open_dataset(out) as ds:
        assert ds.attrs["Conventions"] == "CF-1.8" and ds.attrs["dilaflow_version"] == __version__
        assert tomllib.loads(ds.attrs["case"])["numerics"]["t_end"] == 4.0
        assert ds["phi"].attrs["units"] == "1" and ds["time"].attrs["units"] == "s"
    assert seen["t_end"] == 4.0 and callable(seen["progress"])


def test_run_uses_the_case_output_path_by_default(tmp_path, monkeypatch):
    monkeypatch.setattr(api, "solve", lambda case, *a: fake_solver_output(case))
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(write_case(tmp_path, valid(0))), "-q"]) == 0
    assert (tmp_path / "loose.nc").is_file()      # [output] path = "loose.nc"


def test_progress_bar_appears_only_after_the_delay():
    stream = io.StringIO()
    console = Console(file=stream, force_terminal=True, width=100)
    with ProgressBar(10.0, "quick", delay=3600, enabled=True, console=console) as bar:
        bar(5.0)
    assert stream.getvalue() == ""
    with ProgressBar(10.0, "slow", delay=0.0, enabled=True, console=console) as bar:
        bar(5.0)
    assert "slow" in stream.getvalue() and "/ 10 s" in stream.getvalue()


def test_progress_bar_is_off_without_a_terminal():
    assert ProgressBar(1.0).enabled is False        # pytest captures stdout: not a tty


# ------------------------------------------------------------- with the solvers
# The 0D and 1D runs call main in this process; the 2D run below is `python -m dilaflow` in
# a process of its own (its exit status, stdout and stderr).
def test_0d_run_end_to_end_with_the_real_solver(tmp_path, capsys):
    pytest.importorskip("dilaflow.solvers.solver0d")
    case = valid(0)
    case["numerics"].update(t_end=0.5, n_output=6)
    out = tmp_path / "loose.nc"
    code = main(["run", str(write_case(tmp_path, case)), "-o", str(out), "--quiet"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert captured.out == "" and captured.err == ""           # quiet and not a terminal
    with xr.open_dataset(out) as ds:
        assert ds.sizes["time"] == 6 and float(ds["time"][-1]) == 0.5
        assert float(ds["phi"][0]) == pytest.approx(0.56)
        for name in ("h_m", "h_f", "phi", "v", "u", "u_f", "energy"):
            assert ds[name].attrs["units"], name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml", "loose.nc"]


def test_1d_run_end_to_end_with_the_real_solver(tmp_path, capsys):
    pytest.importorskip("dilaflow.solvers.solver1d")
    case = valid(1)
    case["numerics"].update(t_end=0.02, output_times=[0.0, 0.01, 0.02])
    out = tmp_path / "dam.nc"
    code = main(["run", str(write_case(tmp_path, case)), "-o", str(out), "--quiet"])
    assert code == 0, capsys.readouterr().err
    with xr.open_dataset(out) as ds:
        assert ds.sizes["x"] == 20 and ds.sizes["time"] == 3
        assert ds["h_m"].attrs["units"] == "m"
    movie = tmp_path / "dam.gif"
    assert main(["animate", str(out), "-o", str(movie)]) == 0 and movie.stat().st_size > 0


def test_the_reconstruction_key_reaches_the_1d_solver_and_the_output(tmp_path, capsys):
    """numerics.reconstruction through api.run: "thickness" is the solver keyword's run bit
    for bit and differs from the default "surfaces"; both are in the output's attributes,
    and a --set of the key in `dilaflow run` reaches the written file."""
    from dilaflow.solvers import solver1d
    case = valid(1)
    case["numerics"].update(t_end=0.1, output_times=[0.0, 0.05, 0.1])
    path = write_case(tmp_path, case)
    default = api.load_case(path)
    thick = api.load_case(path, ['numerics.reconstruction="thickness"'])
    a, b = api.run(default), api.run(thick)
    assert (a.attrs["reconstruction"], b.attrs["reconstruction"]) == ("surfaces", "thickness")
    num = thick.numerics
    kw = solver1d.solve(thick.params, thick.x, thick.b, dict(thick.fields), bc=thick.bc,
                        t_end=num.t_end, times=num.times, cfl=num.cfl, order=num.order,
                        shear_passes=num.source_passes, splitting=num.splitting,
                        reconstruction="thickness")
    for name in b.data_vars:
        assert np.array_equal(b[name].values, kw[name].values, equal_nan=True), name
    assert float(np.max(np.abs(a.h_m.values[-1] - b.h_m.values[-1]))) > 1e-5
    out = tmp_path / "thick.nc"
    assert main(["run", str(path), "-o", str(out), "-q",
                 "--set", 'numerics.reconstruction="thickness"']) == 0, capsys.readouterr().err
    with xr.open_dataset(out) as ds:
        assert ds.attrs["reconstruction"] == "thickness"
        assert tomllib.loads(ds.attrs["case"])["numerics"]["reconstruction"] == "thickness"


# ------------------------------------------------------------------- 2D end to end
def tiny_2d_case(tmp_path):
    """valid(2) on a GeoTIFF with a CRS (EPSG:32633), 8 x 6 cells, 3 outputs in 0.02 s."""
    rasterio = pytest.importorskip("rasterio")
    from rasterio.crs import CRS
    from rasterio.transform import Affine
    X, Y = np.meshgrid(0.05 + 0.1 * np.arange(20), 1.45 - 0.1 * np.arange(15))
    with rasterio.open(tmp_path / "dem.tif", "w", driver="GTiff", width=20, height=15,
                       count=1, dtype="float64", crs=CRS.from_epsg(32633),
                       transform=Affine(0.1, 0, 0.0, 0, -0.1, 1.5)) as dst:
        dst.write(0.1 * X - 0.05 * Y, 1)
    case = valid(2)
    case["bed"] = {"kind": "raster", "file": "dem.tif"}
    return write_case(tmp_path, case)


def test_2d_run_plot_animate_export_end_to_end(tmp_path):
    rasterio = pytest.importorskip("rasterio")
    out = tmp_path / "dem.nc"
    proc = run_cli("run", tiny_2d_case(tmp_path), "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"wrote {out} (3 output times")
    with xr.open_dataset(out) as ds:
        assert ds["h_m"].dims == ("time", "y", "x") and ds["h_m"].shape == (3, 6, 8)
        assert ds["v_y"].attrs["units"] == "m s-1" and ds["h_m_max"].dims == ("y", "x")
        assert ds["h_m"].attrs["grid_mapping"] == "crs"
        assert "UTM zone 33N" in ds["crs"].attrs["crs_wkt"]
        assert ds["x"].attrs["standard_name"] == "projection_x_coordinate"
        np.testing.assert_allclose(ds["solid_volume"], ds["solid_volume"][0], rtol=1e-10)
        assert float(ds["h_m"][0].max()) == pytest.approx(0.05)       # the rectangle
        h_m_max = ds["h_m_max"].values
        assert tomllib.loads(ds.attrs["case"])["case"]["dimension"] == 2
    assert main(["plot", str(out), "--times", "0,0.02"]) == 0     # in this process
    for name in ("dem.png", "dem_max.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    movie = tmp_path / "dem.gif"
    assert main(["animate", str(out), "-o", str(movie), "--fps", "4"]) == 0
    from PIL import Image
    with Image.open(movie) as gif:
        assert gif.n_frames == 3
    tif = tmp_path / "hmax.tif"
    assert main(["export", str(out), "h_m_max", "-o", str(tif)]) == 0
    with rasterio.open(tif) as src:
        assert src.crs.to_epsg() == 32633
        assert src.transform.to_gdal() == pytest.approx((0.2, 0.2, 0.0, 1.3, 0.0, -0.2))
        np.testing.assert_array_equal(src.read(1), h_m_max[::-1])      # north-up rows


def test_2d_progress_reports_the_simulated_time(tmp_path):
    pytest.importorskip("rasterio")
    case = api.load_case(tiny_2d_case(tmp_path), ["numerics.t_end=0.03",
                                                   "numerics.output_times=[0.0, 0.03]"])
    seen = []
    ds = api.run(case, progress=seen.append)
    assert seen and seen[-1] == pytest.approx(0.03) and seen == sorted(seen)
    assert ds.sizes["time"] == 2 and ds.attrs["n_steps"] >= 1


def test_help_lists_every_example_case_file():
    """`dilaflow --help` names each case file of examples/ (README's examples table too)."""
    from dilaflow.cli import EXAMPLES
    root = Path(__file__).resolve().parents[2]
    names = sorted(p.name for p in (root / "examples").glob("*.toml"))
    readme = (root / "README.md").read_text()
    assert names and all(n in EXAMPLES and f"examples/{n}" in readme for n in names), names
