"""Tests grouped by kind and dimension: model/ (pointwise physics, energy identities, the
architecture), numerics/ (kernels), solver0d/, solver1d/, solver2d/ (whole runs: exact
solutions, invariants, stored references), case/ (case files, DEMs, limits), interface/
(CLI, output files, faults, plots), validation/ (laboratory data), ensemble/ (Dask).
Shared helpers (case_data, plot_helpers, solver2d_ref_cases, sources1d_helpers) and data/
stay here, on sys.path for every test module."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
