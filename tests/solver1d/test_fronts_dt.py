"""The dense Rondon collapse (1D, nx = 100) at the case-file defaults of cfl and of the
source step's coupled passes against cfl/4 (docs/convergence.md, "Runout and front
against cfl (1D)"): the runout of the stopped mass is converged in dt; the front at 2 s,
while the mass still creeps, is not (issue 20: within 2 % is the goal; it moves by
about 6 %), which the strict xfail records: it fails the suite once the front
converges, so that the marker goes."""
import functools

import numpy as np
import pytest

from dilaflow.case.validate import DEFAULT_SOURCE_PASSES
from dilaflow.solvers import solver1d
from dilaflow.solvers.defaults import DEFAULT_CFL
from dilaflow.validation import constants, metrics, rondon

pytestmark = [pytest.mark.slow,
              pytest.mark.filterwarnings("ignore::dilaflow.solvers.solver1d.HyperbolicityWarning")]

NX, T_FRONT, T_END = 100, 2.0, 6.0


@functools.lru_cache(maxsize=None)
def runouts(cfl):
    """Runout (front - L0, m) of the dense collapse at T_FRONT and T_END."""
    P = rondon.params("dense", constants.load())
    x, b, f = rondon.initial_fields("dense", NX)
    ds = solver1d.solve(P, x, b, f, bc=("wall", "wall"), t_end=T_END,
                        times=[0.0, T_FRONT, T_END], cfl=cfl,
                        shear_passes=DEFAULT_SOURCE_PASSES)
    L0 = rondon.D.RONDON_SETUP["L0"]
    return tuple(metrics.front_position(x, h, rondon.FRONT_H) - L0
                 for h in ds.h_m.values[1:])


def moved(k):
    """Relative change of runouts()[k] from cfl/4 to the default cfl."""
    a, b = runouts(DEFAULT_CFL[1])[k], runouts(DEFAULT_CFL[1] / 4)[k]
    return abs(a - b) / b


def test_runout_of_the_stopped_mass_is_converged_in_dt():
    assert moved(1) <= 0.01


@pytest.mark.xfail(strict=True, reason="issue 20: the dense collapse's early front moves "
                   "by ~6 % between the default cfl and cfl/4 (docs/convergence.md)")
def test_front_while_the_mass_creeps_is_converged_in_dt():
    assert moved(0) <= 0.02
