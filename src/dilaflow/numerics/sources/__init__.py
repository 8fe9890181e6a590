"""The implicit source step, one code for 1D and 2D: its driver (``step``: a 1D run is one
row of cells, through the serial twins of the kernels), the scratch layout and per-cell
primitives (``cells``), the stick/slip decision (``stick``), the dilatancy root
(``dilatancy``), the interphase coupling (``coupling``: the tridiagonal line solve of stage A
in the layout of one line, ``line_layout``), the line passes of stage A (``lines``) and the
pore flux and write-back (``pore_flux``)."""
