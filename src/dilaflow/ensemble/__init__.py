"""Ensembles: many runs of one case with uncertain parameters, on Dask distributed.

- :mod:`dilaflow.ensemble.spec`: the ensemble file, its validation, every member's case;
- :mod:`dilaflow.ensemble.keys`: the case keys (``initial.region[0].h_m``) and ``--set``;
- :mod:`dilaflow.ensemble.sampling`: the distributions and the sampling designs;
- :mod:`dilaflow.ensemble.member`: one member (the Dask task): run, reduce, write;
- :mod:`dilaflow.ensemble.runner`: the serial runner, the kernels' warm-up, the run;
- :mod:`dilaflow.ensemble.manifest`: the folder's manifest and the resume rule;
- :mod:`dilaflow.ensemble.cluster`: the Dask runner, the embedded cluster and its workers;
- :mod:`dilaflow.ensemble.progress`: the bar over members;
- :mod:`dilaflow.ensemble.report`: the gathered dataset, probabilities, sensitivity, plots;
- :mod:`dilaflow.ensemble.sensitivity`: Saltelli design, Sobol' indices, rank correlations;
- :mod:`dilaflow.ensemble.cli`: ``dilaflow ensemble`` and ``dilaflow ensemble-report``.

docs/ensembles.md describes the file format and the products.
"""
