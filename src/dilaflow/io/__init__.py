"""Files in and out: CF NetCDF outputs and the atomic writer (``output``), DEM and raster
input (``dem``), GeoTIFF export of maps (``export``)."""
