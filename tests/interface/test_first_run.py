"""The first run of a dimension says, in one line, that it compiles the kernels."""
import numpy as np
import pytest
import tomli_w
import xarray as xr

from case_data import valid
from dilaflow import api
from dilaflow.cli import main
from dilaflow.progress import compiled_marker


@pytest.mark.parametrize("dim,seconds", [(0, 30), (1, 120)])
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
