"""Write examples/valley_dem.tif: a small synthetic DEM for examples/dem_collapse.toml.

64 x 64 pixels of 1 m, north-up, float32, in UTM zone 33N (EPSG:32633), lower-left corner
at (500000 E, 5100000 N). The terrain is a valley draining to the east: a hillslope of
about 20 degrees in the west that flattens into a runout plain (a tanh profile along x),
with a parabolic cross-section (the thalweg at y = 5100032 m, 2 m higher at +-16 m) and
a small cone-shaped knoll on the plain that the flow has to go around.

    .venv/bin/python examples/make_dem.py          # -> examples/valley_dem.tif (about 3 kB)
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import rasterio
from rasterio.crs import CRS
from rasterio.transform import Affine

N, PIXEL = 64, 1.0
X0, Y0 = 500000.0, 5100000.0            # lower-left corner (m, UTM 33N)
EPSG = 32633


def elevation(x, y):
    """Elevation (m) at local coordinates x, y (m from the lower-left corner)."""
    along = 12.0 * (1.0 - np.tanh((x - 22.0) / 14.0))          # slope ~20 deg at x = 22 m
    across = 2.0 * ((y - 32.0) / 16.0) ** 2
    knoll = np.maximum(0.0, 1.5 * (1.0 - np.hypot(x - 46.0, y - 30.0) / 5.0))
    return 100.0 + along + across + knoll


def write(path: Path) -> Path:
    centres = (np.arange(N) + 0.5) * PIXEL
    X, Y = np.meshgrid(centres, centres[::-1])                   # first row: north
    z = elevation(X, Y).astype("float32")
    profile = dict(driver="GTiff", width=N, height=N, count=1, dtype="float32",
                   crs=CRS.from_epsg(EPSG),
                   transform=Affine(PIXEL, 0.0, X0, 0.0, -PIXEL, Y0 + N * PIXEL),
                   nodata=-9999.0, compress="deflate", predictor=3)
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(z, 1)
        dst.update_tags(description="dilaflow synthetic valley DEM (examples/make_dem.py)")
    return path


if __name__ == "__main__":
    out = write(Path(__file__).with_name("valley_dem.tif"))
    print(f"wrote {out} ({out.stat().st_size} bytes)")
