"""The 0D output (solvers/solver0d.py): the dataset built from the solver's arrays, with the
units and long names of io/variables.py (docs/architecture.md, "Output names")."""
import numpy as np
import xarray as xr

from dilaflow.io.variables import annotate


def build_dataset(times, data, surface):
    """The Dataset of the 0D variables data (name: array over times), annotated, with the
    solver's attributes."""
    ds = xr.Dataset({k: ("time", np.asarray(a)) for k, a in data.items()},
                    coords={"time": ("time", times)})
    ds.attrs.update(solver="dilaflow.solvers.solver0d", dimension=0, surface=surface,
                    integrator="scipy Radau with stick-slip and water-table events")
    return annotate(ds)
