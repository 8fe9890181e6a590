"""Tests grouped by kind and dimension: model/ (pointwise physics, energy identities, the
architecture), numerics/ (kernels), solver0d/, solver1d/, solver2d/ (whole runs: exact
solutions, invariants, stored references), case/ (case files, DEMs, limits), interface/
(CLI, output files, faults, plots), validation/ (laboratory data), ensemble/ (Dask).
Shared helpers (case_data, plot_helpers, solver2d_ref_cases, sources1d_helpers) and data/
stay here, on sys.path for every test module.

Order. The files that take longest (LONGEST, longest first) are collected first, the
others after them in pytest's order. `make test` runs the suite in two pytest-xdist
workers that take whole files (--dist loadfile) in the order of the collection
(pytest_configure turns off xdist's reordering of the files by their number of tests,
which handed out the longest files, which have few tests, last: one worker ran them alone
at the end). Longest first, the small files fill in the time of the other worker.

Threads. In an xdist worker numba's parallel kernels run on one thread (NUMBA_NUM_THREADS,
unless given outside): two workers of two OpenMP threads each on two cores wait at every
parallel region's barrier for a thread the other worker holds (the 2D files ran 5 to 7
times slower)."""
import os
import sys
from pathlib import Path

if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

TESTS = Path(__file__).resolve().parent
sys.path.insert(0, str(TESTS))

# the default suite's longest files, longest first (seconds of their tests in one
# worker of `make test`: docs/performance.md, "First run")
LONGEST = ("numerics/test_jit_cache.py", "interface/test_signal_in_callback.py",
           "validation/test_validation.py", "interface/test_cli.py",
           "solver0d/test_unsaturated0d.py", "model/test_energy_identity2d.py",
           "interface/test_plot2d.py", "solver2d/test_solver2d_box.py",
           "ensemble/test_ensemble_dask.py")


def pytest_configure(config):
    if hasattr(config.option, "loadscopereorder"):      # pytest-xdist >= 3.6
        config.option.loadscopereorder = False


def rank(item):
    """Position of the item's file in LONGEST (len(LONGEST) for the others)."""
    try:
        name = Path(str(item.path)).resolve().relative_to(TESTS).as_posix()
    except ValueError:
        return len(LONGEST)
    return LONGEST.index(name) if name in LONGEST else len(LONGEST)


def pytest_collection_modifyitems(session, config, items):
    items.sort(key=rank)                  # stable: each file keeps its own order
