"""Ensembles: many runs of one case with uncertain parameters, on Dask distributed
(docs/ensembles.md; its modules: docs/architecture.md).
"""
