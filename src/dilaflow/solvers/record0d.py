"""The 0D output (solvers/solver0d.py): the variables' units and long names, and the
dataset built from the solver's arrays (docs/architecture.md, "Output names")."""
import numpy as np
import xarray as xr

META = {   # name: (units, long_name)
    "h_m": ("m", "mixture layer thickness"),
    "h_f": ("m", "upper fluid layer thickness; negative: fluid missing from the pores of "
                 "the grain column (unsaturated)"),
    "s": ("m", "saturated thickness of the grain column (below the water table)"),
    "water_table": ("m", "height of the fluid surface above the bed: h_m + h_f, or s where "
                         "h_f < 0"),
    "phi": ("1", "depth-averaged solid volume fraction"),
    "v": ("m s-1", "depth-averaged solid velocity"),
    "v_surface": ("m s-1", "surface velocity of the grains, 1.5 v (semi-parabolic profile)"),
    "u": ("m s-1", "pore fluid velocity in the mixture"),
    "u_f": ("m s-1", "upper fluid layer velocity"),
    "p_e_base": ("Pa", "excess pore pressure at the base"),
    "p_s_base": ("Pa", "solid pressure at the base"),
    "Phi": ("s-1", "dilatancy rate (4.51)"),
    "tan_delta_eff": ("1", "effective friction coefficient tan delta + tan psi (4.50)"),
    "energy": ("J m-2", "0D energy E_0D = kinetic + normal potential + skeleton - work_driving"),
    "dissipation": ("W m-2", "dissipation rate R (<= 0)"),
    "energy_dissipated": ("J m-2", "energy dissipated since t = 0, -int_0^t R dt (>= 0)"),
    "work_driving": ("J m-2", "work of the downslope driving forces since t = 0"),
    "solid_volume": ("m", "solid volume per unit bed area, phi h_m"),
    "fluid_volume": ("m", "fluid volume per unit bed area, (1 - phi) h_m + h_f"),
    "stuck": ("1", "1 while the grains are at rest (stuck phase), else 0"),
}


def build_dataset(times, data, surface):
    """The Dataset of the 0D variables data (name: array over times), with units and
    long_name (META) and the solver's attributes."""
    ds = xr.Dataset({k: ("time", np.asarray(a)) for k, a in data.items()},
                    coords={"time": ("time", times, {"units": "s", "long_name": "time"})})
    for k, (un, ln) in META.items():
        ds[k].attrs.update(units=un, long_name=ln)
    ds.attrs.update(solver="dilaflow.solvers.solver0d", dimension=0, surface=surface,
                    integrator="scipy Radau with stick-slip and water-table events")
    return ds
