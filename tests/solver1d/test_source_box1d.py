"""The 1D source step on its box of mixture cells (cells.mixture_box: the cells that are not
a plain fluid, widened by cells.BOX_MARGIN, joined with the previous step's) against the
passes over the whole row (the switch lines.WHOLE_SOURCE_BOX): every output variable of
the compiled 1D time loop, bit for bit, with the box smaller than the row on most steps."""
import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.numerics.sources import lines
from dilaflow.numerics.sources import step as sstep
from dilaflow.solvers import solver1d

CONSTANTS = dict(phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)


def switched(monkeypatch, switches=0):
    """solver1d's row scratch with the given switches; the state rows it made."""
    made = []

    def new_row_scratch(N):
        sc = sstep.new_row_scratch(N)
        sc[1][7][lines.ST_SWITCHES] = switches
        made.append(sc[1][7])
        return sc
    monkeypatch.setattr(solver1d, "new_row_scratch", new_row_scratch)
    return made


def case(name):
    nx = 120
    x = (np.arange(nx) + 0.5) / nx
    z = np.zeros(nx)
    kw = dict(t_end=0.25, times=[0.0, 0.1, 0.25])
    if name in ("dam_break", "dam_break_simplified"):       # mixture at the left wall
        P = make_params(rho_s=2500.0, rho_f=1000.0, closure="C", pressure_model="II",
                        delta_deg=25.0, K=2.0, h_dry=1e-8,
                        simplified=(name == "dam_break_simplified"), **CONSTANTS)
        hm = np.where(x < 0.3, 0.1, 0.0)
        return P, x, z, dict(phi=0.58 + z, h_m=hm, h_f=0.15 - hm, v=z, u=z, u_f=z), kw
    # a mound in the middle of a lake on a bumpy slope, sliding; fluid to both ends
    P = make_params(rho_s=2500.0, rho_f=1010.0, theta_deg=8.0, closure="A52",
                    pressure_model="II" if name == "mound_II" else "I", delta_deg=20.0,
                    K=1.9, K_2=48.0, phi_stat=0.575, eta_f=0.0121, d=2.25e-4, h_dry=1e-6,
                    delta_c=1e-4, p_ref=1000.0)
    b = 0.01 * np.sin(2 * np.pi * x)                       # periodic
    hm = np.where(np.abs(x - 0.45) < 0.12, 0.05, 0.0)
    f = dict(phi=0.55 + z, h_m=hm, h_f=np.maximum(0.12 - b - hm, 0.0) + 0.002, v=z,
             u=z, u_f=z)
    bc = ("periodic", "periodic") if name == "mound_I" else ("outflow", "wall")
    return P, x, b, f, dict(kw, bc=bc, splitting="strang2" if name == "mound_I" else "lie",
                            shear_passes=3 if name == "mound_II" else 1)


@pytest.mark.parametrize("name", ["dam_break", "mound_II", "mound_I",
                                  "dam_break_simplified"])
def test_mixture_box_equals_whole_row(monkeypatch, name):
    P, x, b, f, kw = case(name)
    made = switched(monkeypatch)
    a = solver1d.solve(P, x, b, f, **kw)
    boxes = int(made[-1][lines.ST_SOURCE_BOXES])
    made = switched(monkeypatch, lines.WHOLE_SOURCE_BOX)
    c = solver1d.solve(P, x, b, f, **kw)
    assert int(made[-1][lines.ST_SOURCE_BOXES]) == 0
    if name == "dam_break_simplified":       # a plain fluid moves in the primitives: whole
        assert boxes == 0
    else:
        assert boxes > 0.8 * a.attrs["n_steps"]          # the box path did run
    assert float(np.nanmax(np.abs(a["v"]))) > 0.02       # the grains move
    assert a.attrs["n_steps"] == c.attrs["n_steps"]
    for v in a.variables:
        assert np.array_equal(a[v].values, c[v].values, equal_nan=True), v
