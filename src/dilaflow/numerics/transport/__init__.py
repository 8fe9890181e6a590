"""Transport step: primitives and MUSCL reconstruction (``muscl``), the interface fluxes
and one SSP-RK stage in 1D (``stage1d``) and 2D (``stage2d``)."""
