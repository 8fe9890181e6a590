"""A Rondon validation case (validation/rondon.py, the case-file defaults) at another nx and
cfl (and, with ``passes=N``, N coupled passes of the source step): the figures of
docs/validation.md under dt/2 and dx/2. Not a test: it prints one line.

    PYTHONPATH=src .venv/bin/python bench/validation_convergence.py dense 400 0.225
    PYTHONPATH=src .venv/bin/python bench/validation_convergence.py dense 800 0.45
    PYTHONPATH=src .venv/bin/python bench/validation_convergence.py dense 400 0.45 passes=1
"""
import sys
import time
import warnings

import dilaflow.case.validate as case_validate
import dilaflow.solvers.defaults as defaults
from dilaflow.validation import constants, rondon

warnings.simplefilter("ignore")
kind, nx, cfl = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
rondon.NX = nx                                    # rondon.run reads both at the call
defaults.DEFAULT_CFL = {**defaults.DEFAULT_CFL, 1: cfl}
for arg in sys.argv[4:]:
    name, value = arg.split("=")
    if name != "passes":
        raise SystemExit(f"unknown option {arg!r} (passes=N)")
    case_validate.DEFAULT_SOURCE_PASSES = int(value)   # rondon.run reads it at the call
t0 = time.process_time()
r = rondon.compare(kind, rondon.run(kind, constants.load()))
print(f"{kind} nx {nx} cfl {cfl} {' '.join(sys.argv[4:])}: runout "
      f"{100 * r['runout_model']:.3f} cm, probe peak {r['peak_p_model']:.2f} Pa, extremum "
      f"under the column {r['peak_p_footprint']:.1f} Pa, "
      f"front RMS {100 * r['front_rms']:.3f} cm, CPU {time.process_time() - t0:.0f} s")
