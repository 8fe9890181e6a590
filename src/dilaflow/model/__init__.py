"""Pointwise physics of the Bouchut et al. (2016) model.

Every function here is a scalar, numba-compiled function of one state and the
:class:`dilaflow.model.params.Params` record; equation numbers in comments are the paper's
(see docs/model.md). Kernels call them per cell; tests call them directly.
"""
from dilaflow.model.laws import p_eq_c, phi_eq_c_of_p, skeleton_energy, drag_beta
from dilaflow.model.pressure import shear_rate, excess_pressure_coeffs, p_s_hydro
from dilaflow.model.closures import closure_state
from dilaflow.model.friction import tan_delta_eff, coulomb_threshold
from dilaflow.model import energy

__all__ = ["p_eq_c", "phi_eq_c_of_p", "skeleton_energy", "drag_beta", "shear_rate",
           "excess_pressure_coeffs", "p_s_hydro", "closure_state", "tan_delta_eff",
           "coulomb_threshold", "energy"]
