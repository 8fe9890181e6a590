"""Case files: the TOML schema as data (``schema``), its validation and the resolved
:class:`~dilaflow.case.load.Case` (``load``), the 1D and 2D grids, beds and initial fields
(``fields1d``, ``domain2d``, ``fields2d``)."""
