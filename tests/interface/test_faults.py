"""Faults of a run: signals during the run and during the write, full disks, stale
temporaries, concurrent runs, output paths. The solver is replaced by a stand-in (plain
Python, no compiled kernels), so every test here is fast and independent of numba."""
import errno
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import tomli_w
import xarray as xr

from case_data import valid
from dilaflow import api
from dilaflow.cli import main
from dilaflow.io import faults, output
from dilaflow.io.faults import OutputLock, is_dilaflow_output, remove_stale_temporaries

TESTS = Path(__file__).resolve().parents[1]
SRC = TESTS.parent / "src"
WAIT = 120.0           # generous bound on "ends within seconds": catches hangs, not speed


def write_case(directory, case=None, name="case.toml"):
    path = Path(directory) / name
    path.write_text(tomli_w.dumps(case or valid(0)))
    return path


def fake_dataset(case, n=4000):
    """A stand-in for a solver result: n x len(times) values (written by the real writer)."""
    times = case.numerics.times
    return xr.Dataset({"h_m": (("time", "x"), np.random.default_rng(1).random((times.size, n)))},
                      coords={"time": times, "x": np.arange(n, dtype=float)})


# A run in a child process: the solve is a sleep loop ("solving" marker), or the write is
# slow ("writing" marker, written from inside the forked writer).
HELPER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    import numpy as np, xarray as xr
    from dilaflow import api, cli
    from dilaflow.io import output
    mode, marker, n = sys.argv[1], Path(sys.argv[2]), int(sys.argv[3])

    def solve(case, progress, checkpoint, restart):
        times = case.numerics.times
        if mode == "run":
            marker.write_text("solving")
            for _ in range(6000):
                time.sleep(0.01)
        return xr.Dataset({"h_m": (("time", "x"), np.random.default_rng(2).random(
            (times.size, n)))}, coords={"time": times, "x": np.arange(n, dtype=float)})

    real = output._to_netcdf
    def slow_write(ds, path):
        Path(path).write_bytes(b"CDF partial")
        marker.write_text("writing")
        time.sleep(60)
        real(ds, path)

    api.solve = solve
    if mode == "write":
        output._to_netcdf = slow_write
    if mode == "realwrite":
        marker.write_text("about to write")
    sys.exit(cli.main(sys.argv[4:]))
""")


def start_helper(tmp_path, mode, out, n=100):
    case = write_case(tmp_path)
    marker = tmp_path / "marker"
    marker.unlink(missing_ok=True)
    return start_child(tmp_path, [HELPER, mode, marker, n, "run", case, "-o", out, "-q"],
                       marker)


def start_child(tmp_path, argv, marker):
    """`python -c argv...` in tmp_path (dilaflow and tests/ importable), once it has
    written marker."""
    env = dict(os.environ, PYTHONPATH=f"{SRC}{os.pathsep}{TESTS}")
    proc = subprocess.Popen([sys.executable, "-c", *map(str, argv)], env=env, cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + WAIT
    while not marker.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the helper never started"
        time.sleep(0.02)
    return proc


def leftovers(directory, keep=("case.toml", "marker", "out.nc")):
    return sorted(p.name for p in Path(directory).iterdir() if p.name not in keep)


def old_output(tmp_path):
    """An earlier dilaflow output at tmp_path/out.nc (its bytes are compared afterwards)."""
    out = tmp_path / "out.nc"
    ds = xr.Dataset({"h_m": ("time", [1.0, 2.0])}, coords={"time": [0.0, 1.0]},
                    attrs={"dilaflow_version": "0"})
    output.write_netcdf(ds, out)
    return out, out.read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["run", "write"])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_during_the_run_or_the_write_ends_it_cleanly(tmp_path, mode, sig):
    out, before = old_output(tmp_path)
    for delay in ((0.0, 0.3) if sig != signal.SIGHUP else (0.1,)):
        proc = start_helper(tmp_path, mode, out)
        time.sleep(delay)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=WAIT)
        assert proc.returncode == 128 + sig, err
        assert err == (f"error: interrupted ({signal.Signals(sig).name}); no output "
                       "written, an earlier output file is kept as it was\n")
        assert leftovers(tmp_path) == [] and out.read_bytes() == before


@pytest.mark.slow
def test_ctrl_c_during_a_real_netcdf_write_never_hangs(tmp_path):
    """The real netCDF4 writer, interrupted at several moments of a ~40 MB write."""
    out, before = old_output(tmp_path)
    finished = 0
    for delay in (0.0, 0.02, 0.05, 0.1, 0.2, 0.4, 0.8):
        proc = start_helper(tmp_path, "realwrite", out, n=500_000)
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=WAIT)
        assert "Traceback" not in err and len(err.splitlines()) <= 1, err
        # -SIGINT: the signal came after main had returned 0, while the interpreter shut
        # down (Python puts SIGINT back to its default action there): the run was done
        assert proc.returncode in (0, 130, -signal.SIGINT), err
        assert leftovers(tmp_path) == []
        if proc.returncode == 130:
            assert out.read_bytes() == before
        else:                                         # the write won the race: a whole file
            finished += 1
            assert xr.open_dataset(out).sizes["x"] == 500_000
            out.write_bytes(before)
    assert finished < 7                               # at least one interrupt hit the run


def test_stale_temporaries_of_the_same_output_are_removed_on_the_next_run(tmp_path,
                                                                          monkeypatch):
    monkeypatch.setattr(api, "solve", lambda case, *a: fake_dataset(case, 10))
    monkeypatch.chdir(tmp_path)
    stale = [".out.nc.abcd_123.tmp", ".out.checkpoint.npz.zz9y8x7w.tmp"]
    kept = [".other.nc.abcd1234.tmp", ".out.nc.notours", "out.nc.abcd1234.tmp"]
    for name in stale + kept:
        (tmp_path / name).write_bytes(b"left by a killed run")
    case = write_case(tmp_path, None)
    assert main(["run", str(case), "-o", "out.nc", "-q"]) == 0
    # a 0D run has no checkpoint: its temporaries are the 1D/2D runs' business
    assert sorted(leftovers(tmp_path, ("case.toml", "out.nc"))) == sorted(kept + stale[1:])
    remove_stale_temporaries(tmp_path / "out.checkpoint.npz")
    assert sorted(leftovers(tmp_path, ("case.toml", "out.nc"))) == sorted(kept)


def test_a_second_run_on_a_locked_output_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(api, "solve", lambda *a: pytest.fail("solver must not start"))
    out = tmp_path / "out.nc"
    with OutputLock(out):
        assert main(["run", str(write_case(tmp_path)), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {out}: another dilaflow run is writing this output")
    assert len(err.splitlines()) == 1 and not out.exists()
    assert not (tmp_path / ".out.nc.lock").exists()        # released and removed


@pytest.mark.parametrize("moment", ["acquire", "release"])
def test_a_signal_while_the_lock_is_taken_or_given_back_leaves_no_lock_file(
        tmp_path, monkeypatch, moment):
    """The command line's signal handler (faults.deliver_signal) firing inside the lock's
    own system calls: the Interrupted comes out, the lock file does not stay."""
    from dilaflow.errors import Interrupted
    out = tmp_path / "out.nc"
    lock = OutputLock(out)
    if moment == "acquire":
        real = os.ftruncate

        def ftruncate(fd, n):                   # the file exists, the fd is not kept yet
            faults.deliver_signal(Interrupted(signal.SIGINT))
            return real(fd, n)
        monkeypatch.setattr(os, "ftruncate", ftruncate)
        with pytest.raises(Interrupted):
            lock.acquire()
    else:
        lock.acquire()
        real = faults.shielded
        calls = []

        def shielded():                          # lands before the shield of release is up
            if not calls:
                calls.append(1)
                faults.deliver_signal(Interrupted(signal.SIGINT))
            return real()
        monkeypatch.setattr(faults, "shielded", shielded)
        with pytest.raises(Interrupted):
            lock.release()
    assert leftovers(tmp_path) == [] and lock.fd is None


@pytest.mark.slow
def test_two_concurrent_runs_on_one_output_one_is_refused(tmp_path):
    out = tmp_path / "out.nc"
    first = start_helper(tmp_path, "run", out)
    env = dict(os.environ, PYTHONPATH=f"{SRC}{os.pathsep}{TESTS}")
    second = subprocess.run([sys.executable, "-m", "dilaflow", "run",
                             str(write_case(tmp_path, name="b.toml")), "-o", str(out)],
                            env=env, capture_output=True, text=True, timeout=WAIT)
    first.send_signal(signal.SIGTERM)
    first.communicate(timeout=WAIT)
    assert second.returncode == 2 and "another dilaflow run is writing" in second.stderr


# ----------------------------------------------------------------------- write errors
def rescue_folder(tmp_path, monkeypatch) -> Path:
    """The folder (TMPDIR) that the command line saves a result to when its output
    cannot be written."""
    rescue_dir = tmp_path / "rescue"
    rescue_dir.mkdir()
    monkeypatch.setenv("TMPDIR", str(rescue_dir))
    monkeypatch.setattr("tempfile.tempdir", None)
    return rescue_dir


def test_enospc_is_named_and_the_result_is_saved_elsewhere(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(api, "solve", lambda case, *a: fake_dataset(case, 10))
    real = output._to_netcdf

    def full_disk(ds, path):
        if Path(path).parent == tmp_path:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(ds, path)
    monkeypatch.setattr(output, "_to_netcdf", full_disk)
    rescue_dir = rescue_folder(tmp_path, monkeypatch)
    out = tmp_path / "out.nc"
    assert main(["run", str(write_case(tmp_path)), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    rescue = rescue_dir / f"loose_layer-{os.getpid()}.nc"
    assert err == (f"error: {out}: cannot write (no space left on device); the result was "
                   f"saved to {rescue} instead\n")
    assert leftovers(tmp_path) == ["rescue"]
    with xr.open_dataset(rescue) as ds:
        assert ds.sizes == {"time": 11, "x": 10} and ds.attrs["case_name"] == "loose_layer"


def test_an_hdf_error_on_a_full_folder_is_reported_as_no_space(tmp_path, monkeypatch):
    def hdf_error(ds, path):
        raise RuntimeError("NetCDF: HDF error")
    monkeypatch.setattr(output, "_to_netcdf", hdf_error)
    monkeypatch.setattr(faults, "free_bytes", lambda d: 4096)
    ds = xr.Dataset({"h_m": ("time", [1.0])}, coords={"time": [0.0]})
    with pytest.raises(output.OutputError, match=r"out.nc: cannot write \(no space left on "
                       r"device \(4096 bytes free in "):
        output.write_netcdf(ds, tmp_path / "out.nc", isolate=True)
    assert list(tmp_path.iterdir()) == []


def test_a_crashing_writer_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setattr(output, "_to_netcdf", lambda ds, path: os.kill(os.getpid(),
                                                                       signal.SIGKILL))
    ds = xr.Dataset({"h_m": ("time", [1.0])}, coords={"time": [0.0]})
    with pytest.raises(output.OutputError, match=r"cannot write \(the writer died of SIGKILL\)"):
        output.write_netcdf(ds, tmp_path / "out.nc", isolate=True)
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def small_tmpfs(tmp_path):
    mnt = tmp_path / "small"
    mnt.mkdir()
    try:
        proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)],
                              capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError) as exc:
        pytest.skip(f"cannot mount a tmpfs here ({exc})")
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip() or proc.returncode}")
    yield mnt
    subprocess.run(["umount", str(mnt)], capture_output=True, timeout=60)


def test_a_full_disk_is_one_line_and_the_result_is_kept(small_tmpfs, tmp_path, monkeypatch,
                                                         capsys):
    """A real full disk: a 256 KiB tmpfs and a ~700 KB result."""
    monkeypatch.setattr(api, "solve", lambda case, *a: fake_dataset(case, 8000))
    rescue_dir = rescue_folder(tmp_path, monkeypatch)
    out = small_tmpfs / "out.nc"
    assert main(["run", str(write_case(tmp_path)), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith(f"error: {out}: cannot write (no space left on device")
    assert list(small_tmpfs.iterdir()) == []
    rescue = rescue_dir / f"loose_layer-{os.getpid()}.nc"
    assert err.endswith(f"the result was saved to {rescue} instead\n")
    with xr.open_dataset(rescue) as ds:
        assert ds.sizes["x"] == 8000


# ----------------------------------------------------------------------- output paths
@pytest.mark.parametrize("path", ["../x.nc", "../../../x.txt", "/tmp/x.nc", "a/../../x.nc",
                                  "~/x.nc", "", "C:\\x.nc"])
def test_a_case_output_path_must_stay_in_the_working_directory(tmp_path, capsys, path):
    case = valid(0)
    case["output"]["path"] = path
    assert main(["check", str(write_case(tmp_path, case))]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {tmp_path / 'case.toml'}: output.path = ")
    assert err.endswith("must be a relative path that stays inside the working directory "
                        "(-o may name any path)\n")


def test_a_case_output_path_through_a_link_out_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(api, "solve", lambda *a: pytest.fail("solver must not start"))
    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir(), elsewhere.mkdir()
    (work / "link").symlink_to(elsewhere)
    case = valid(0)
    case["output"]["path"] = "link/x.nc"
    monkeypatch.chdir(work)
    assert main(["run", str(write_case(work, case)), "-q"]) == 2
    assert "leads outside the working directory" in capsys.readouterr().err
    assert list(elsewhere.iterdir()) == []


def test_inside_paths_and_o_anywhere_are_accepted(tmp_path, monkeypatch):
    monkeypatch.setattr(api, "solve", lambda case, *a: fake_dataset(case, 3))
    work = tmp_path / "work"
    (work / "sub").mkdir(parents=True)
    case = valid(0)
    case["output"]["path"] = "sub/../sub/r.nc"
    monkeypatch.chdir(work)
    path = write_case(work, case)
    assert main(["run", str(path), "-q"]) == 0 and (work / "sub" / "r.nc").is_file()
    assert main(["run", str(path), "-q", "-o", str(tmp_path / "far.nc")]) == 0
    assert is_dilaflow_output(tmp_path / "far.nc")


def test_a_file_that_is_not_a_dilaflow_output_is_kept_without_force(tmp_path, monkeypatch,
                                                                    capsys):
    monkeypatch.setattr(api, "solve", lambda case, *a: fake_dataset(case, 3))
    text = tmp_path / "notes.txt"
    text.write_text("my notes")
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("t", [1.0])}).to_netcdf(foreign)
    case = write_case(tmp_path)
    for target in (text, foreign):
        before = target.read_bytes()
        assert main(["run", str(case), "-o", str(target), "-q"]) == 2
        assert capsys.readouterr().err == (f"error: {target}: exists and is not a dilaflow "
                                           "output; it is kept (choose another output, or "
                                           "pass --force to replace it)\n")
        assert target.read_bytes() == before
    assert main(["run", str(case), "-o", str(text), "-q", "--force"]) == 0
    assert is_dilaflow_output(text)
    assert main(["run", str(case), "-o", str(text), "-q"]) == 0       # ours now: replaced


def test_o_to_a_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(api, "solve", lambda case, *a: fake_dataset(case, 3))
    case = write_case(tmp_path)
    assert main(["run", str(case), "-o", str(tmp_path / "newdir") + "/", "-q"]) == 2
    assert capsys.readouterr().err == (f"error: -o {tmp_path / 'newdir'}/: no such folder "
                                       "(create it first, or name a file)\n")
    assert not (tmp_path / "newdir").exists()
    (tmp_path / "newdir").mkdir()
    for option in (str(tmp_path / "newdir") + "/", str(tmp_path / "newdir")):
        assert main(["run", str(case), "-o", option, "-q"]) == 0
        assert is_dilaflow_output(tmp_path / "newdir" / "loose_layer.nc")


# A signal that lands while os.fork() runs the parent's at-fork callbacks (logging
# registers one): Python would print the handler's exception there and drop it.
FORK_SIGNAL = textwrap.dedent("""
    import os, signal, sys
    from dilaflow.cli import install_signal_handlers
    from dilaflow.errors import Interrupted
    from dilaflow.io.output import write_in_child
    armed = [True]
    def after_fork_in_parent():
        if armed[0]:
            armed[0] = False
            os.kill(os.getpid(), signal.SIGINT)   # the handler runs inside this callback
    os.register_at_fork(after_in_parent=after_fork_in_parent)
    install_signal_handlers()
    done = sys.argv[1]
    try:
        write_in_child(lambda tmp: open(done, "w").close(), sys.argv[2], ".")
    except Interrupted:
        print("interrupted")
    else:
        print("not interrupted")
""")


def test_a_signal_during_the_writers_fork_is_raised_not_dropped(tmp_path):
    """write_in_child shields its fork: the interrupt is raised once fork returns (no
    'Exception ignored' traceback on stderr, the run does not go on as if nothing came)."""
    env = dict(os.environ, PYTHONPATH=f"{SRC}{os.pathsep}{TESTS}")
    done = tmp_path / "written"
    proc = subprocess.run([sys.executable, "-c", FORK_SIGNAL, str(done), str(tmp_path / "t")],
                          env=env, cwd=tmp_path, capture_output=True, text=True,
                          timeout=WAIT)
    assert proc.stdout.split() == ["interrupted"], (proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr, \
        proc.stderr
