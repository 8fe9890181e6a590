"""The implicit source step: its driver in 1D (``source_step1d``) and 2D
(``source_step2d``), per-cell primitives and scratch layouts (``cells1d``, ``cells2d``),
stick/slip decision (``stick1d``, ``stick2d``), dilatancy root (``dilatancy``), interphase
coupling (``coupling``: stage A line solve, stage B Coulomb), the 2D line passes of stage A
(``lines2d``) and the 2D pore flux and write-back (``pore_flux2d``)."""
