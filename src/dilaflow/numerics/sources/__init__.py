"""The implicit source step, one code for 1D and 2D: its driver (``step``; a 1D run is
one row of cells, through the one-row twins of the kernels), the cell passes
(``stages``), the diagnostics (``diagnostics``), the scratch layout and per-cell
primitives (``cells``), the stick/slip decision (``stick``), the dilatancy root
(``dilatancy``), stage A (``stage_a``: the line solves of ``line_solve``, the line
assembly of ``line_gather``, the scratch and active region of ``lines``), the tridiagonal
solve of one line (``coupling``, in the layout ``line_layout``), and the pore flux and
write-back (``pore_flux``)."""
