"""Figures from saved outputs only (xarray datasets read back from NetCDF): 1D profiles,
0D and 1D time series and movies (``figures``), 2D maps (``maps2d``) over a hillshade with
their movies (``hillshade``)."""
