"""Ensembles: many runs of one case with uncertain parameters, on Dask (docs/ensembles.md)."""
