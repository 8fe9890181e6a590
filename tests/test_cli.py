"""The dilaflow command line: check, run (end to end when the solvers exist), errors, progress."""
import io
import subprocess
import sys
import tomllib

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
                          capture_output=True, text=True, timeout=120)


def test_version_via_python_m():
    proc = run_cli("--version")
    assert proc.returncode == 0 and proc.stdout.strip() == f"dilaflow {__version__}"


def test_every_subcommand_is_registered():
    parser = build_parser()
    names = set(parser._subparsers._group_actions[0].choices)
    assert names == {"run", "check", "plot", "animate", "validate", "export"}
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
def test_unreadable_case_files_exit_2_with_one_line(tmp_path, text, expected):
    path = tmp_path / "case.toml"
    if text is not None:
        path.write_text(text)
    proc = run_cli("check", path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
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


def test_restart_needs_an_existing_checkpoint_of_a_1d_run(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(api, "solve", lambda *a: pytest.fail("solver must not start"))
    out = str(tmp_path / "o.nc")
    assert main(["run", str(write_case(tmp_path, valid(0))), "-o", out, "--restart", "c"]) == 2
    assert main(["run", str(write_case(tmp_path, valid(1), "d.toml")), "-o", out,
                 "--restart", str(tmp_path / "none.npz")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["error: --restart c: checkpoints exist for 1D runs only",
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


def test_2d_cases_are_refused_as_not_available(tmp_path, capsys):
    case = valid(0)
    case["case"]["dimension"] = 2
    assert main(["check", str(write_case(tmp_path, case))]) == 2
    assert "case.dimension = 2: 2D cases are not available yet" in capsys.readouterr().err


def test_unexpected_crash_propagates_and_leaves_no_output_file(tmp_path, monkeypatch):
    def crash(*args):
        raise ZeroDivisionError("a bug")
    monkeypatch.setattr(api, "solve", crash)
    path = write_case(tmp_path, valid(0))
    with pytest.raises(ZeroDivisionError, match="a bug"):
        main(["run", str(path), "-o", str(tmp_path / "out.nc"), "--quiet"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml"]


def test_solver_failure_is_one_line_exit_1_and_no_output(tmp_path, monkeypatch, capsys):
    def stop(*args):
        raise RuntimeError("the upper fluid layer is exhausted at t = 3 s")
    monkeypatch.setattr(api, "solve", stop)
    path = write_case(tmp_path, valid(0))
    assert main(["run", str(path), "-o", str(tmp_path / "out.nc"), "--quiet"]) == 1
    assert capsys.readouterr().err == ("error: run failed: the upper fluid layer is exhausted "
                                       "at t = 3 s (no output written)\n")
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
def test_0d_run_end_to_end_with_the_real_solver(tmp_path):
    pytest.importorskip("dilaflow.solver0d")
    case = valid(0)
    case["numerics"].update(t_end=0.5, n_output=6)
    out = tmp_path / "loose.nc"
    proc = run_cli("run", write_case(tmp_path, case), "-o", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and proc.stderr == ""             # quiet and not a terminal
    with xr.open_dataset(out) as ds:
        assert ds.sizes["time"] == 6 and float(ds["time"][-1]) == 0.5
        assert float(ds["phi"][0]) == pytest.approx(0.56)
        for name in ("h_m", "h_f", "phi", "v", "u", "u_f", "energy"):
            assert ds[name].attrs["units"], name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml", "loose.nc"]


def test_1d_run_end_to_end_with_the_real_solver(tmp_path):
    pytest.importorskip("dilaflow.solver1d")
    case = valid(1)
    case["numerics"].update(t_end=0.02, output_times=[0.0, 0.01, 0.02])
    out = tmp_path / "dam.nc"
    proc = run_cli("run", write_case(tmp_path, case), "-o", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    with xr.open_dataset(out) as ds:
        assert ds.sizes["x"] == 20 and ds.sizes["time"] == 3
        assert ds["h_m"].attrs["units"] == "m"
    movie = tmp_path / "dam.gif"
    assert run_cli("animate", out, "-o", movie).returncode == 0 and movie.stat().st_size > 0
