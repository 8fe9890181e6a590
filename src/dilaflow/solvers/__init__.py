"""Solvers: the uniform layer (``solver0d``, scipy), the 1D and 2D finite-volume time
loops (``solver1d``, ``solver2d``) and their run records, checkpoints and datasets
(``record1d``, ``record2d``)."""
