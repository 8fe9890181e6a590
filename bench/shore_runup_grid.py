"""examples/shore_runup.toml (1D) at two grids and several CFL numbers: the front at 4 s,
the most cells unsaturated at once, the lowest h_f, or the error that stopped the run.

    PYTHONPATH=src .venv/bin/python bench/shore_runup_grid.py
"""
import re
import tempfile
from pathlib import Path

from dilaflow import api
from dilaflow.case.load import load_case

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "shore_runup.toml"


def run(nx, cfl, folder):
    text = re.sub(r"(?m)^nx = \d+", f"nx = {nx}", EXAMPLE.read_text())
    text = re.sub(r"(?m)^\[numerics\]", f"[numerics]\ncfl = {cfl}", text)
    path = Path(folder) / f"shore_{nx}_{cfl}.toml"
    path.write_text(text)
    try:
        ds = api.run(load_case(path))
    except Exception as exc:                      # a run that stops is a result here
        return f"nx {nx} cfl {cfl}: stopped: {str(exc)[:160]}"
    hm, hf = ds.h_m.values, ds.h_f.values
    front = float(ds.x[hm[-1] > 1e-4].max())
    return (f"nx {nx} cfl {cfl}: front {front:.3f} m, up to {int((hf < 0).sum(1).max())} "
            f"unsaturated cells, min h_f {hf.min():.3g} m, {ds.attrs['n_steps']} steps")


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as folder:
        for nx, cfl in ((200, 0.45), (200, 0.3), (200, 0.225), (400, 0.45), (400, 0.225)):
            print(run(nx, cfl, folder), flush=True)
