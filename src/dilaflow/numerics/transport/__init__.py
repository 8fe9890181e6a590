"""Transport step, one code for 1D and 2D: pointwise cell primitives and MUSCL slopes
(``muscl``), pointwise face fluxes (``flux``), one SSP-RK stage (``stage``: a 1D run is
its one-row twin), the box kernels of the 2D release redo (``boxes``)."""
