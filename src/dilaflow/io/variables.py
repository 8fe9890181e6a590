"""Output variables: units, long_name and CF standard_name of every name a solver writes
(docs/architecture.md, "Output names"; 2D components such as ``v_x`` take their base's
entry); :func:`annotate` fills the missing attributes of a dataset."""
from __future__ import annotations

from typing import NamedTuple

import xarray as xr


class Var(NamedTuple):
    long_name: str
    units: str | tuple      # one string, or (0D, 1D, 2D) for domain-integrated quantities
    standard_name: str | None = None


VARIABLES: dict[str, Var] = {
    # coordinates
    "time": Var("time", "s", "time"),
    "x": Var("downslope coordinate x1 (slope-attached frame)", "m"),
    "y": Var("cross-slope coordinate x2 (slope-attached frame)", "m"),
    # fields
    "h_m": Var("mixture layer thickness h_m", "m"),
    "h_f": Var("upper fluid layer thickness h_f (negative: fluid missing from the pores of "
               "an unsaturated grain column)", "m"),
    "s": Var("saturated thickness of the grain column s = h_m + min(h_f, 0)/(1 - phi) "
             "(below the water table)", "m"),
    "water_table": Var("elevation of the fluid surface eta in the frame of b: b + h_m + h_f "
                       "where h_f >= 0, the water table b + s inside an unsaturated grain "
                       "column (0D: above the bed)", "m"),
    "phi": Var("solid volume fraction of the mixture (phi bar)", "1"),
    "v": Var("solid velocity in the mixture v", "m s-1"),
    "u": Var("fluid velocity in the mixture u", "m s-1"),
    "u_f": Var("velocity of the upper fluid layer u_f", "m s-1"),
    "b": Var("bed elevation b above the reference plane", "m"),
    "p_e_base": Var("excess pore fluid pressure at the bed p^e_fm|b", "Pa"),
    "p_s_base": Var("solid pressure at the bed p_s|b", "Pa"),
    "Phi": Var("dilatancy rate Phi bar (4.51)", "s-1"),
    "tan_delta_eff": Var("effective friction coefficient tan delta_eff (4.50)", "1"),
    # time series, integrated over the domain (per unit area in 0D)
    "energy": Var("total energy E", ("J m-2", "J m-1", "J")),
    "dissipation": Var("dissipation rate R (integrated over the domain)",
                       ("W m-2", "W m-1", "W")),
    "solid_volume": Var("solid volume (integral of phi h_m)", ("m", "m2", "m3")),
    "fluid_volume": Var("fluid volume (integral of (1 - phi) h_m + h_f)",
                        ("m", "m2", "m3")),
    "v_surface": Var("surface velocity of the grains, 1.5 v (semi-parabolic profile)",
                     "m s-1"),
    "energy_dissipated": Var("energy dissipated since t = 0 (integral of -R)",
                             ("J m-2", "J m-1", "J")),
    "work_driving": Var("work of the downslope driving forces since t = 0",
                        ("J m-2", "J m-1", "J")),
    "stuck": Var("1 while the grains are at rest (stuck phase), else 0", "1"),
    # maxima over time, per cell
    "h_m_max": Var("maximum over time of h_m", "m"),
    "h_f_max": Var("maximum over time of h_f", "m"),
    "speed_max": Var("maximum over time of the solid speed |v|", "m s-1"),
    "p_e_base_max": Var("maximum over time of p^e_fm|b", "Pa"),
    "p_e_base_min": Var("minimum over time of p^e_fm|b", "Pa"),
    "arrival_time": Var("first time h_m exceeds the dry threshold", "s"),
}
VECTOR_BASES = ("v", "u", "u_f")
# the per-cell maxima of the mixture: the max maps of a 2D run, an ensemble's kept fields
MAX_FIELDS = ("h_m_max", "speed_max", "p_e_base_max", "p_e_base_min", "arrival_time")
AXES = {"time": "T", "x": "X", "y": "Y"}


def spatial_dimension(ds: xr.Dataset) -> int:
    return 2 if "y" in ds.dims else 1 if "x" in ds.dims else 0


def metadata(name: str, dimension: int) -> dict:
    """attrs for ``name`` (also 2D components such as ``v_x``); {} for unknown names."""
    base, _, comp = name.rpartition("_")
    if name not in VARIABLES and base in VECTOR_BASES and comp in ("x", "y"):
        var = VARIABLES[base]
        var = var._replace(long_name=f"{var.long_name} ({comp} component)")
    elif name in VARIABLES:
        var = VARIABLES[name]
    else:
        return {}
    units = var.units[dimension] if isinstance(var.units, tuple) else var.units
    attrs = {"long_name": var.long_name, "units": units}
    if var.standard_name:
        attrs["standard_name"] = var.standard_name
    if name in AXES:
        attrs["axis"] = AXES[name]
    return attrs


def annotate(ds: xr.Dataset) -> xr.Dataset:
    """Fill missing ``units``/``long_name``/``standard_name`` of known variables (in place)."""
    dimension = spatial_dimension(ds)
    for name in list(ds.variables):
        for key, value in metadata(str(name), dimension).items():
            ds[name].attrs.setdefault(key, value)
    return ds
