"""The numerical defaults of the 1D and 2D solvers, read by their keywords and by the case
file (case/validate.py, case/schema.py), so that a call and a case file run alike."""
from dilaflow.numerics.splitting import LAGGED, LIE, SPLITTINGS, STRANG2

# cfl by dimension; 2D: cfl <= 0.25 keeps dt (s_x/dx + s_y/dy) <= 0.5, the 1D positivity bound
DEFAULT_CFL = {1: 0.45, 2: 0.25}
DEFAULT_ORDER = 2      # MUSCL reconstruction and SSP-RK2 (1: first order, forward Euler)
# the splittings both dimensions run (a case file's numerics.splitting; solver1d also
# takes "strang"), their names from numerics/splitting.py
SPLITTINGS_BOTH = (SPLITTINGS[LIE], SPLITTINGS[STRANG2], SPLITTINGS[LAGGED])
DEFAULT_SPLITTING = SPLITTINGS[LIE]     # the solvers' keyword; a case file where nothing dilates
# a case file's numerics.splitting where the grains dilate (case/validate.py): the creeping
# front converged in dt at the default cfl (docs/convergence.md, "The lagged source impulse")
DEFAULT_SPLITTING_DILATING = SPLITTINGS[LAGGED]
