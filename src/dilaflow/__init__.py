"""dilaflow: two-phase two-layer thin-layer flows with dilatancy (Bouchut et al. 2016); the
Python API is :mod:`dilaflow.api` (README.md)."""
__version__ = "0.1.0"

__all__ = ["__version__", "ensemble", "load_case", "run", "write"]


def __getattr__(name):
    """The API functions, imported on first use (dilaflow.api loads numpy, xarray and the
    solvers, ~3 s): the command line imports this package first and installs its signal
    handlers before any of that, so a Ctrl-C while it starts is one line too."""
    if name in __all__[1:]:
        from dilaflow import api
        return getattr(api, name)
    raise AttributeError(f"module 'dilaflow' has no attribute {name!r}")
