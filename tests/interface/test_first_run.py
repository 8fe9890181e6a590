"""The first run of a dimension says, in one line, that it compiles the kernels; the first
2D run compiles in a second process too (solvers/warm2d.py)."""
from pathlib import Path

import numpy as np
import pytest
import tomli_w
import xarray as xr

from case_data import valid
from dilaflow import api
from dilaflow.cli import main
from dilaflow.progress import COMPILE_SECONDS, compiled_marker


@pytest.mark.parametrize("dim,seconds", [(0, COMPILE_SECONDS[0]), (1, COMPILE_SECONDS[1])])
def test_the_compile_notice_comes_once_per_dimension(tmp_path, monkeypatch, capsys, dim,
                                                     seconds):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    order = []

    def solve(case, progress, checkpoint, restart):
        order.append("solve")
        if progress is not None:
            progress(0.0)
        t = case.numerics.times
        return xr.Dataset({"energy": ("time", np.zeros(t.size))}, coords={"time": t})
    monkeypatch.setattr(api, "solve", solve)
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(valid(dim)))
    line = (f"compiling the solver kernels for this machine, once: about {seconds} s (more "
            "on a busy machine)\n")
    assert not compiled_marker(dim).exists()
    assert main(["run", str(path), "-o", str(tmp_path / "a.nc")]) == 0
    assert capsys.readouterr().err == line and compiled_marker(dim).exists()
    assert main(["run", str(path), "-o", str(tmp_path / "b.nc")]) == 0
    assert capsys.readouterr().err == ""                   # compiled: no notice
    assert main(["run", str(path), "-o", str(tmp_path / "c.nc"), "-q"]) == 0
    assert order == ["solve"] * 3


def test_the_first_2d_run_starts_the_compile_helper_and_ends_it(tmp_path, monkeypatch):
    """api.run: the helper process (solvers/warm2d.py) on the first 2D run only, not in
    1D, not once the kernels are compiled, not with DILAFLOW_COMPILE_HELPER=0; the run
    compiles the last passes of its source step first, the last first, and at the end
    ends the helper and removes its argument file."""
    from dilaflow.case.load import load_case
    from dilaflow.solvers import warm2d
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("DILAFLOW_COMPILE_HELPER", raising=False)
    useful = warm2d.Helper.useful
    monkeypatch.setattr(warm2d.Helper, "useful", staticmethod(lambda: True))
    started = []

    class Proc:
        def __init__(self, cmd, **kw):
            started.append((cmd, kw["env"]))
            self.ended = False

        def poll(self):
            return None

        def terminate(self):
            self.ended = True

        def wait(self):
            started.append(("ended", self.ended))
    monkeypatch.setattr(warm2d.subprocess, "Popen", Proc)
    compiled = []                  # what the run compiles first (warm2d.source_tail)
    monkeypatch.setattr(warm2d, "compile_all", lambda pairs: compiled.append(
        [k.py_func.__name__ for k, _ in pairs]))
    monkeypatch.setattr(api, "solve", lambda case, *a: xr.Dataset(
        {"energy": ("time", np.zeros(case.numerics.times.size))},
        coords={"time": case.numerics.times}))
    cases = {}
    for dim in (1, 2):
        path = tmp_path / f"case{dim}.toml"
        path.write_text(tomli_w.dumps(valid(dim)))
        cases[dim] = load_case(str(path))
    assert api.first_run_helper(cases[1]).needed is False
    helper = api.first_run_helper(cases[2])
    assert helper.needed
    with helper:
        cmd, env = started[0]
        assert cmd[1:3] == ["-m", "dilaflow.solvers.warm2d"]
        assert env["NUMBA_NUM_THREADS"] == "1"
        assert env["DILAFLOW_COMPILE_LOCKS"] == "1"            # both processes lock
        args_file = Path(cmd[3])
        assert args_file.exists()
        assert compiled == [["write_back", "limit_faces", "face_fluxes", "map_ghosts",
                             "coulomb", "dilatancy_stage"]]
    assert started[1] == ("ended", True) and not args_file.exists()
    monkeypatch.setenv("DILAFLOW_COMPILE_HELPER", "0")
    assert not useful()
    monkeypatch.delenv("DILAFLOW_COMPILE_HELPER")
    compiled_marker(2).parent.mkdir(parents=True, exist_ok=True)
    compiled_marker(2).touch()
    assert api.first_run_helper(cases[2]).needed is False


HELPER_RUN = """
import json, sys
from dilaflow.case.load import load_case
from dilaflow.numerics.sources import diagnostics, line_solve, pore_flux, stages
from dilaflow.numerics.transport import stage
from dilaflow.solvers import solver2d, warm2d
case = load_case(sys.argv[1])
num = case.numerics
warm2d.compile_source_step(case.params, case.x, case.y, case.b, dict(case.fields), case.bc,
                           num.order, "minmod", num.cfl, num.source_passes)
ks = (stages.prepare, stages.closures, stages.dilatancy_stage, diagnostics.diagnostics,
      line_solve.lines, pore_flux.face_fluxes, pore_flux.limit_faces, pore_flux.write_back,
      stage.stage)
sigs = {k.py_func.__name__: len(k.signatures) for k in ks}
P = case.params
warm2d.compile_all(warm2d.source_tail(P))           # what the run compiles first
tails = warm2d.source_tail(P) + warm2d.step_tail(P)
solver2d.run_steps(P, case.x, case.y, case.b, dict(case.fields), bc=case.bc, nsteps=2,
                   order=num.order, cfl=num.cfl, shear_passes=num.source_passes)
print(json.dumps(dict(sigs=sigs, tails={k.py_func.__name__: len(k.signatures)
                                         for k, _ in tails})))
"""


@pytest.mark.slow
def test_the_compile_helper_runs_the_source_step_of_a_first_step(tmp_path):
    """solvers/warm2d.compile_source_step on a small 2D case, in a process of its own,
    runs without error (its errors are silent in the helper process) and reaches the
    passes of a source step (each has a signature afterwards), not the transport; the
    kernels that the run (source_tail) and the helper (step_tail) compile before they
    reach them get the signature of the calls of the solver: two steps of it after
    them compile none of them again."""
    import json
    import subprocess
    import sys
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(valid(2)))
    out = subprocess.run([sys.executable, "-c", HELPER_RUN, str(path)], capture_output=True,
                         text=True, check=True).stdout.strip().splitlines()[-1]
    res = json.loads(out)
    sigs, tails = res["sigs"], res["tails"]
    assert sigs.pop("stage") == 0
    assert all(n == 1 for n in sigs.values()), sigs
    assert len(tails) == 14 and all(n == 1 for n in tails.values()), tails


def test_the_2d_compile_notice_says_whether_a_second_process_helps(monkeypatch):
    """The first-run line of a 2D run: the figure of two compiling processes where the
    helper runs, of one where it cannot (one core, DILAFLOW_COMPILE_HELPER=0)."""
    from dilaflow.progress import COMPILE_SECONDS, COMPILE_SECONDS_ALONE_2D, CompileNotice
    from dilaflow.solvers import warm2d
    monkeypatch.setattr(warm2d.Helper, "useful", staticmethod(lambda: True))
    assert f"about {COMPILE_SECONDS[2]} s" in CompileNotice(2, True, enabled=False).line
    monkeypatch.setattr(warm2d.Helper, "useful", staticmethod(lambda: False))
    assert f"about {COMPILE_SECONDS_ALONE_2D} s" in CompileNotice(2, True, enabled=False).line
    assert COMPILE_SECONDS[2] < COMPILE_SECONDS_ALONE_2D
