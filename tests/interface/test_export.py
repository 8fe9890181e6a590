"""io/export.py: 2D maps of an output dataset as GeoTIFF (values, CRS, transform, atomicity)."""

import numpy as np
import pytest
import xarray as xr

rasterio = pytest.importorskip("rasterio")
from rasterio.crs import CRS  # noqa: E402

from dilaflow.io import export  # noqa: E402
from dilaflow.errors import DilaflowError, OutputError  # noqa: E402
from dilaflow.io.output import read_dataset, write_netcdf  # noqa: E402

UTM = CRS.from_epsg(32633)
NX, NY, DX, DY = 12, 7, 5.0, 4.0
X = 350000.0 + DX * (np.arange(NX) + 0.5)
Y = 5100000.0 + DY * (np.arange(NY) + 0.5)             # ascending, as the solvers write it


def output_dataset(crs=UTM):
    rng = np.random.default_rng(3)
    times = np.array([0.0, 1.0, 2.0])
    ds = xr.Dataset(
        {"h_m": (("time", "y", "x"), rng.random((3, NY, NX))),
         "h_m_max": (("y", "x"), rng.random((NY, NX))),
         "arrival_time": (("y", "x"), np.where(rng.random((NY, NX)) > 0.3, 1.5, np.nan)),
         "energy": (("time",), [3.0, 2.0, 1.0])},
        coords={"time": times, "x": X, "y": Y})
    ds["h_m_max"].attrs["units"] = "m"
    return export.with_crs(ds, crs.to_wkt() if crs else None)


def read_tif(path):
    with rasterio.open(path) as src:
        return src.read(1), src.crs, src.transform, src.tags()


def test_round_trip_values_crs_transform(tmp_path):
    ds = output_dataset()
    path = export.export_geotiff(ds, "h_m_max", tmp_path / "h.tif")
    data, crs, transform, tags = read_tif(path)
    assert crs == UTM
    assert transform.to_gdal() == pytest.approx(
        (350000.0, DX, 0.0, 5100000.0 + NY * DY, 0.0, -DY), abs=1e-9)
    np.testing.assert_array_equal(data, ds.h_m_max.values[::-1])      # north-up rows
    assert tags["variable"] == "h_m_max" and tags["units"] == "m"


def test_pixel_centres_are_the_cell_centres(tmp_path):
    """The value at pixel (row, col) is the cell whose centre rasterio maps it to."""
    ds = output_dataset()
    path = export.export_geotiff(ds, "h_m_max", tmp_path / "h.tif")
    with rasterio.open(path) as src:
        for (i, j) in [(0, 0), (NX - 1, NY - 1), (4, 2)]:
            row, col = src.index(X[i], Y[j])
            assert src.read(1)[row, col] == ds.h_m_max.values[j, i]


def test_nan_is_nodata(tmp_path):
    ds = output_dataset()
    path = export.export_geotiff(ds, "arrival_time", tmp_path / "t.tif")
    with rasterio.open(path) as src:
        masked = src.read(1, masked=True)
        assert np.isnan(src.nodata)
    np.testing.assert_array_equal(masked.mask, np.isnan(ds.arrival_time.values[::-1]))


def test_through_netcdf_file(tmp_path):
    """CF grid mapping survives the NetCDF writer, and the CLI handler exports from it."""
    from dilaflow.cli import build_parser
    nc = write_netcdf(output_dataset(), tmp_path / "out.nc")
    assert read_dataset(nc).h_m_max.attrs["grid_mapping"] == "crs"
    args = build_parser().parse_args(["export", str(nc), "h_m", "--time", "0.9",
                              "-o", str(tmp_path / "h1.tif")])
    assert args.handler(args) == 0
    data, crs, _, tags = read_tif(tmp_path / "h1.tif")
    assert crs == UTM and float(tags["time_s"]) == 1.0
    np.testing.assert_array_equal(data, output_dataset().h_m.values[1, ::-1])


def test_no_crs_gives_plain_geotiff(tmp_path):
    path = export.export_geotiff(output_dataset(crs=None), "h_m_max", tmp_path / "h.tif")
    data, crs, transform, _ = read_tif(path)
    assert crs is None and transform.a == DX


def test_descending_y_is_not_flipped(tmp_path):
    ds = output_dataset().isel(y=slice(None, None, -1))
    data = read_tif(export.export_geotiff(ds, "h_m_max", tmp_path / "h.tif"))[0]
    np.testing.assert_array_equal(data, ds.h_m_max.values)


@pytest.mark.parametrize("var,time,match", [
    ("nope", None, "no variable 'nope'; maps on \\(y, x\\): h_m, h_m_max, arrival_time"),
    ("h_m", None, "depends on time"),
    ("h_m_max", 1.0, "does not depend on time"),
    ("energy", None, "depends on time"),
])
def test_bad_requests(tmp_path, var, time, match):
    with pytest.raises(DilaflowError, match=match) as info:
        export.export_geotiff(output_dataset(), var, tmp_path / "h.tif", time=time,
                              source="out.nc")
    assert str(info.value).startswith("out.nc: ") and "\n" not in str(info.value)
    assert not (tmp_path / "h.tif").exists()


def test_non_uniform_x_refused(tmp_path):
    ds = output_dataset().assign_coords(x=X ** 1.01)
    with pytest.raises(DilaflowError, match="uniform"):
        export.export_geotiff(ds, "h_m_max", tmp_path / "h.tif")


def test_atomic_on_failure(tmp_path, monkeypatch):
    """A write that fails half-way leaves the old file intact and no temporary file."""
    target = tmp_path / "h.tif"
    target.write_bytes(b"old")

    def broken_write(self, *args, **kwargs):
        raise rasterio.errors.RasterioIOError("disk full (simulated)")

    monkeypatch.setattr(rasterio.io.DatasetWriter, "write", broken_write)
    with pytest.raises(OutputError, match="h.tif: cannot write GeoTIFF .*disk full"):
        export.export_geotiff(output_dataset(), "h_m_max", target)
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["h.tif"]


def test_interrupt_leaves_no_temp(tmp_path, monkeypatch):
    def interrupted(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(rasterio.io.DatasetWriter, "write", interrupted)
    with pytest.raises(KeyboardInterrupt):
        export.export_geotiff(output_dataset(), "h_m_max", tmp_path / "h.tif")
    assert list(tmp_path.iterdir()) == []


def test_missing_directory(tmp_path):
    with pytest.raises(OutputError, match="does not exist"):
        export.export_geotiff(output_dataset(), "h_m_max", tmp_path / "no" / "h.tif")
