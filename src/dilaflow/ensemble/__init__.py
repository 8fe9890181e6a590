"""Ensembles: many runs of one case with uncertain parameters, on Dask distributed.

- :mod:`dilaflow.ensemble.spec`: the ensemble file, its validation and the sampling;
- :mod:`dilaflow.ensemble.member`: one member (the Dask task): run, reduce, write;
- :mod:`dilaflow.ensemble.runner`: the manifest, resume, the serial and Dask runners;
- :mod:`dilaflow.ensemble.report`: the gathered dataset, probabilities, sensitivity, plots;
- :mod:`dilaflow.ensemble.sensitivity`: Saltelli design, Sobol' indices, rank correlations;
- :mod:`dilaflow.ensemble.cli`: ``dilaflow ensemble`` and ``dilaflow ensemble-report``.

docs/ensembles.md describes the file format and the products.
"""
