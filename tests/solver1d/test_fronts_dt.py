"""The dense Rondon collapse (1D, nx = 100) at the case-file defaults where the grains
dilate (cfl, the source step's coupled passes and the splitting "lagged") against cfl/4
(docs/convergence.md, "Runout and front against cfl (1D)", "The lagged source impulse"):
the front at 2 s, while the mass creeps, and the runout of the stopped mass at 6 s are
converged in dt (issue 20: within 2 %; measured 3.572 against 3.565 cm, +0.2 %, and
4.272 against 4.269 cm, +0.07 %). With the Lie step (splitting "lie") the front at 2 s
moves by 8.4 % between the two (3.979 against 3.669 cm), which the last test checks, so
that the comparison measures something the splitting changes."""
import functools

import numpy as np
import pytest

from dilaflow.case.validate import DEFAULT_SOURCE_PASSES
from dilaflow.solvers import solver1d
from dilaflow.solvers.defaults import DEFAULT_CFL, DEFAULT_SPLITTING_DILATING
from dilaflow.validation import constants, metrics, rondon

pytestmark = [pytest.mark.slow,
              pytest.mark.filterwarnings("ignore::dilaflow.solvers.solver1d.HyperbolicityWarning")]

NX, T_FRONT, T_END = 100, 2.0, 6.0


@functools.lru_cache(maxsize=None)
def runouts(cfl, splitting=DEFAULT_SPLITTING_DILATING):
    """Runout (front - L0, m) of the dense collapse at T_FRONT and T_END."""
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", NX)
    ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=T_END,
                        times=[0.0, T_FRONT, T_END], cfl=cfl,
                        shear_passes=DEFAULT_SOURCE_PASSES, splitting=splitting)
    L0 = rondon.D.RONDON_SETUP["L0"]
    return tuple(metrics.front_position(x, h, rondon.FRONT_H) - L0
                 for h in ds.h_m.values[1:])


def moved(k, splitting=DEFAULT_SPLITTING_DILATING):
    """Relative change of runouts()[k] from cfl/4 to the default cfl."""
    a = runouts(DEFAULT_CFL[1], splitting)[k]
    b = runouts(DEFAULT_CFL[1] / 4, splitting)[k]
    return abs(a - b) / b


def test_runout_of_the_stopped_mass_is_converged_in_dt():
    assert moved(1) <= 0.01


def test_front_while_the_mass_creeps_is_converged_in_dt():
    assert moved(0) <= 0.02


def test_lie_front_is_not():
    assert moved(0, "lie") > 0.04
