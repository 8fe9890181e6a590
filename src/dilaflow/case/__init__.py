"""Case files: reading and ``--set`` overrides (``load``), the schema as data (``schema``,
walked by ``keys``; ``ranges``), validation (``validate``, ``memory``, ``domain2d``), and the
:class:`~dilaflow.case.build.Case` built from the resolved case (``build``, with the 1D and 2D
grids, beds and initial fields of ``fields1d`` and ``fields2d``)."""
