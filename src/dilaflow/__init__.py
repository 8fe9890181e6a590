"""dilaflow: two-phase two-layer thin-layer flows with dilatancy (Bouchut et al. 2016).

Python API (see README.md)::

    import dilaflow
    case = dilaflow.load_case("case.toml", overrides=["numerics.t_end=2"])
    ds = dilaflow.run(case)
    dilaflow.write(ds, "out.nc")
"""
__version__ = "0.1.0"

from dilaflow.api import ensemble, load_case, run, write  # noqa: E402  (needs __version__ defined first)

__all__ = ["__version__", "ensemble", "load_case", "run", "write"]
