"""Compiled hot loops (numba, module-level ``@njit(cache=True)`` functions only).

1D transport: ``muscl1d`` (primitives, reconstruction), ``transport1d`` (fluxes, RK stage),
``bc1d`` (ghost cells), ``diagnostics1d`` (CFL bound, integrals, maxima, hyperbolicity).
Source step: ``sources`` and its helpers (see that module).
"""
