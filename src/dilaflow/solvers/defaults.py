"""The numerical defaults of the solvers (0D: its tolerances; 1D and 2D), read by their
keywords and by the case file (case/validate.py, case/schema.py), so that a call and a case
file run alike; the check of the settings both solvers take."""
import numpy as np

from dilaflow.model.params import name_of
from dilaflow.numerics.splitting import LAGGED, LIE, SPLITTINGS, STRANG2
from dilaflow.numerics.transport.muscl import LIM_MINMOD, LIMITERS, RECON_SURFACES, \
    RECONSTRUCTIONS

# cfl by dimension; 2D: cfl <= 0.25 keeps dt (s_x/dx + s_y/dy) <= 0.5, the 1D positivity bound
DEFAULT_CFL = {1: 0.45, 2: 0.25}
DEFAULT_ORDER = 2      # MUSCL reconstruction and SSP-RK2 (1: first order, forward Euler)
DEFAULT_LIMITER = name_of(LIMITERS, LIM_MINMOD)     # of the MUSCL slopes
DEFAULT_RECONSTRUCTION = name_of(RECONSTRUCTIONS, RECON_SURFACES)   # the variables limited
DEFAULT_SHEAR_PASSES = 1   # coupled passes of the source step: the input shear rate only
DEFAULT_RTOL_0D, DEFAULT_ATOL_0D = 1e-8, 1e-12   # the 0D solver's Radau tolerances
# the splittings both dimensions run (a case file's numerics.splitting; solver1d also
# takes "strang"), their names from numerics/splitting.py
SPLITTINGS_BOTH = (SPLITTINGS[LIE], SPLITTINGS[STRANG2], SPLITTINGS[LAGGED])
DEFAULT_SPLITTING = SPLITTINGS[LIE]     # the solvers' keyword; a case file where nothing dilates
# a case file's numerics.splitting where the grains dilate (case/validate.py): the creeping
# front converged in dt at the default cfl (docs/convergence.md, "The lagged source impulse")
DEFAULT_SPLITTING_DILATING = SPLITTINGS[LAGGED]


def check_reconstruction(reconstruction):
    """reconstruction: a name of muscl.RECONSTRUCTIONS (ValueError naming it otherwise)."""
    if not isinstance(reconstruction, str) or reconstruction not in RECONSTRUCTIONS:
        raise ValueError(f"reconstruction={reconstruction!r}: must be one of "
                         + ", ".join(map(repr, RECONSTRUCTIONS)))


def check_settings(order, cfl, splitting, splittings, shear_passes, reconstruction):
    """ValueError naming the setting unless order is 1 or 2, 0 < cfl < 1, splitting one of
    splittings (those of the solver), shear_passes an integer >= 1 and reconstruction a
    name of muscl.RECONSTRUCTIONS."""
    if order not in (1, 2) or not 0.0 < cfl < 1.0 or splitting not in splittings:
        raise ValueError(f"order={order!r} (1|2), cfl={cfl!r} (0, 1), splitting="
                         f"{splitting!r} ({'|'.join(map(repr, splittings))})")
    if (isinstance(shear_passes, bool) or not isinstance(shear_passes, (int, np.integer))
            or shear_passes < 1):
        raise ValueError(f"shear_passes={shear_passes!r}: must be an integer >= 1")
    check_reconstruction(reconstruction)
