"""Checkpoint/restart of the 2D solver (docs/numerics2d.md §6): a restart continues bit for
bit, a checkpoint of other settings is refused naming them, ``dilaflow run`` writes
OUT.checkpoint.npz and ``--restart`` reads it, and the file is replaced atomically."""
import errno

import numpy as np
import pytest
import tomli_w
import xarray as xr

from case_data import valid
from dilaflow.solvers import record1d, solver2d, stepper2d
from dilaflow.cli import main
from dilaflow.errors import OutputError
from dilaflow.model.params import make_params

pytestmark = pytest.mark.filterwarnings("ignore::dilaflow.solvers.solver1d.HyperbolicityWarning")

T = 0.15
INTERVAL = 0.4 * T                      # checkpoints after t = 0.06 and t = 0.12
FULL = dict(closure="C", pressure_model="II", theta_deg=10.0, delta_deg=20.0)
P = make_params(**FULL)
KW = dict(bc=("wall", "outflow", "wall", "wall"), t_end=T, times=np.linspace(0.0, T, 4))
NAMES = ("phi", "h_m", "h_f", "v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")


def collapse(nx=24, ny=20):
    """A granular column (Model II, closure C) collapsing under a fluid layer over a radial
    bump on a 10 deg slope: x, y, b, fields."""
    x = -0.6 + (np.arange(nx) + 0.5) * 1.2 / nx
    y = -0.5 + (np.arange(ny) + 0.5) * 1.0 / ny
    X, Y = np.meshgrid(x, y)
    r = np.hypot(X, Y)
    f = {k: np.zeros((ny, nx)) for k in NAMES}
    f.update(phi=np.full((ny, nx), 0.56), h_m=np.where(r < 0.25, 0.1, 0.0),
             h_f=np.where(r < 0.3, 0.03, 0.01))
    return x, y, 0.02 * np.cos(4.0 * r), f


def assert_identical(a, b):
    assert set(a.variables) == set(b.variables)
    for name in a.variables:
        assert np.array_equal(a[name].values, b[name].values, equal_nan=True), name


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The full run with checkpoints; the times at which each checkpoint was saved."""
    ck = tmp_path_factory.mktemp("ck") / "run.checkpoint.npz"
    saved = []
    save = record1d.save_checkpoint

    def recording(path, rec, fp):
        saved.append(float(rec["t"]))
        save(path, rec, fp)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(record1d, "save_checkpoint", recording)
        ds = solver2d.solve(P, *collapse(), checkpoint=(str(ck), INTERVAL), **KW)
    return ds, ck, saved


def test_restart_is_bit_identical_and_only_does_the_remaining_steps(uninterrupted,
                                                                    monkeypatch):
    full, ck, saved = uninterrupted
    assert len(saved) == 2 and INTERVAL <= saved[0] < 2 * INTERVAL <= saved[1] < T
    assert [p.name for p in ck.parent.iterdir()] == [ck.name]      # no temporary left
    with np.load(ck) as z:
        t_ck, n_ck = float(z["t"]), int(z["nstep"])
    assert t_ck == saved[1] and 0 < n_ck < full.attrs["n_steps"]
    assert np.nanmax(np.hypot(full["v_x"], full["v_y"])) > 0.1      # the mass moves
    steps = []
    step = stepper2d.Stepper2D.step
    monkeypatch.setattr(stepper2d.Stepper2D, "step",
                        lambda self, *a: steps.append(1) or step(self, *a))
    again = solver2d.solve(P, *collapse(), restart=ck, **KW)
    assert len(steps) == full.attrs["n_steps"] - n_ck
    assert_identical(full, again)
    assert again.attrs == full.attrs


@pytest.mark.parametrize("named,change", [
    ("cfl", dict(cfl=0.2)),
    ("order", dict(order=1)),
    ("limiter", dict(limiter="mc")),
    ("bc", dict(bc=("wall",) * 4)),
    ("times", dict(times=np.linspace(0.0, T, 5))),
    ("t_end", dict(t_end=2 * T)),
    ("grid", dict(grid=(23, 20))),
    (r"source_passes \(1 in the checkpoint, 4 now\)", dict(shear_passes=4)),
    (r"reconstruction \(surfaces in the checkpoint, thickness now\)",
     dict(reconstruction="thickness")),
    ("params.tan_delta", dict(P=make_params(**{**FULL, "delta_deg": 21.0}))),
])
def test_restart_with_other_settings_is_refused_naming_them(uninterrupted, named, change):
    _, ck, _ = uninterrupted
    change = dict(change)
    params, grid = change.pop("P", P), change.pop("grid", (24, 20))
    with pytest.raises(ValueError, match="different settings: " + named) as info:
        solver2d.solve(params, *collapse(*grid), restart=ck, **{**KW, **change})
    assert "\n" not in str(info.value) and str(info.value).startswith(f"{ck}: ")


# ---------------------------------------------------------------- command line
def case_file(tmp_path):
    case = valid(2)
    case["domain"].update(nx=16, ny=12)
    case["numerics"].update(t_end=0.2, output_times=[0.0, 0.1, 0.2])
    case["output"] = {"checkpoint_interval": 0.07}
    path = tmp_path / "domain2d.toml"
    path.write_text(tomli_w.dumps(case))
    return path


def test_cli_writes_a_checkpoint_and_restart_reproduces_the_output(tmp_path, capsys):
    case = case_file(tmp_path)
    out, again = tmp_path / "out.nc", tmp_path / "again.nc"
    assert main(["run", str(case), "-o", str(out), "-q"]) == 0
    ck = tmp_path / "out.checkpoint.npz"
    with np.load(ck) as z:
        assert 0.14 <= float(z["t"]) < 0.2
    assert main(["run", str(case), "-o", str(again), "-q", "--restart", str(ck)]) == 0
    err = capsys.readouterr().err                  # warnings only (hyperbolicity)
    assert "error" not in err and "Traceback" not in err
    with xr.open_dataset(out) as a, xr.open_dataset(again) as b:
        assert_identical(a, b)
        assert np.nanmax(a["speed_max"]) > 0.0
        drop = lambda attrs: {k: v for k, v in attrs.items() if k != "history"}
        assert drop(a.attrs) == drop(b.attrs)


@pytest.mark.parametrize("content,message", [
    (None, "no such checkpoint file"),
    (b"PK\x03\x04 not really a zip", "not a readable checkpoint file (not an .npz"),
    (b"", "not a readable checkpoint file (not an .npz"),
])
def test_cli_missing_or_garbled_checkpoint_is_one_line_exit_2(tmp_path, capsys, content,
                                                             message):
    case, out, ck = case_file(tmp_path), tmp_path / "out.nc", tmp_path / "bad.npz"
    if content is not None:
        ck.write_bytes(content)
    assert main(["run", str(case), "-o", str(out), "-q", "--restart", str(ck)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and message in err
    assert "Traceback" not in err and not out.exists()
    assert not (tmp_path / "out.checkpoint.npz").exists()


def test_cli_checkpoint_of_other_settings_is_one_line_exit_2(tmp_path, capsys):
    case, out = case_file(tmp_path), tmp_path / "out.nc"
    assert main(["run", str(case), "-o", str(out), "-q", "--set",
                 "numerics.output_times=[0.0, 0.1]", "--set", "numerics.t_end=0.1"]) == 0
    out.unlink()
    ck = tmp_path / "out.checkpoint.npz"
    assert main(["run", str(case), "-o", str(out), "-q", "--restart", str(ck)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "different settings: t_end (0.1 in the checkpoint, " \
        "0.2 now); times" in err
    assert not out.exists()


# ---------------------------------------------------------------- atomic write
@pytest.mark.parametrize("failure", [OSError(errno.ENOSPC, "No space left on device"),
                                     KeyboardInterrupt()])
def test_checkpoint_replaced_atomically(tmp_path, monkeypatch, failure):
    """A checkpoint write that fails half-way leaves the previous checkpoint as it was and
    no temporary file (output.atomic_write)."""
    ck = tmp_path / "run.checkpoint.npz"
    ck.write_bytes(b"old")

    def broken(fh, **arrays):
        fh.write(b"PK partial")
        raise failure
    monkeypatch.setattr(np, "savez", broken)
    expected = OutputError if isinstance(failure, OSError) else KeyboardInterrupt
    with pytest.raises(expected) as info:
        solver2d.solve(P, *collapse(), checkpoint=(str(ck), INTERVAL), **KW)
    if expected is OutputError:
        assert str(info.value) == (f"{ck}: cannot write checkpoint (no space left on "
                                   "device)")
    assert ck.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == [ck.name]
