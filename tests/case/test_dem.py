"""io/dem.py: rasters (GeoTIFF, ESRI ASCII grid) onto the run's cell-centre grid; shapes."""
import numpy as np
import pytest

rasterio = pytest.importorskip("rasterio")
from rasterio.crs import CRS  # noqa: E402
from rasterio.transform import from_origin  # noqa: E402

from dilaflow.io import dem  # noqa: E402
from dilaflow.errors import DilaflowError  # noqa: E402

UTM = CRS.from_epsg(32632)
# raster: 41 x 31 pixels of 10 m, north-up, upper-left corner (500000, 4000300)
X0, Y_TOP, RES, NX_R, NY_R = 500000.0, 4000300.0, 10.0, 41, 31


def plane(x, y):
    return 100.0 + 0.05 * (x - X0) - 0.02 * (y - Y_TOP)


def paraboloid(x, y):
    return 1e-3 * ((x - X0 - 200.0) ** 2 + 2.0 * (y - Y_TOP + 150.0) ** 2)


def pixel_centres():
    xc = X0 + RES * (np.arange(NX_R) + 0.5)
    yc = Y_TOP - RES * (np.arange(NY_R) + 0.5)       # row 0 at the top
    return np.meshgrid(xc, yc)


def write_tif(path, f, *, nodata=None, crs=UTM, dtype="float64", hole=None):
    X, Y = pixel_centres()
    data = f(X, Y).astype(dtype)
    if hole is not None:
        data[hole] = nodata
    with rasterio.open(path, "w", driver="GTiff", width=NX_R, height=NY_R, count=1,
                       dtype=dtype, crs=crs, transform=from_origin(X0, Y_TOP, RES, RES),
                       nodata=nodata) as dst:
        dst.write(data, 1)
    return path


def write_asc(path, f, *, nodata=-9999.0, hole=None):
    X, Y = pixel_centres()
    data = f(X, Y)
    if hole is not None:
        data[hole] = nodata
    header = (f"ncols {NX_R}\nnrows {NY_R}\nxllcorner {X0}\n"
              f"yllcorner {Y_TOP - NY_R * RES}\ncellsize {RES}\nNODATA_value {nodata}\n")
    rows = "\n".join(" ".join(f"{v:.12f}" for v in row) for row in data)
    path.write_text(header + rows + "\n")
    return path


def run_grid(x0=500050.0, x1=500350.0, nx=37, y0=4000020.0, y1=4000260.0, ny=23):
    """Cell centres of nx x ny uniform cells covering [x0, x1] x [y0, y1]."""
    dx, dy = (x1 - x0) / nx, (y1 - y0) / ny
    return x0 + dx * (np.arange(nx) + 0.5), y0 + dy * (np.arange(ny) + 0.5)


@pytest.fixture
def tif_plane(tmp_path):
    return write_tif(tmp_path / "plane.tif", plane)


# ---------------------------------------------------------------- resampling
@pytest.mark.parametrize("writer", [write_tif, write_asc], ids=["geotiff", "asc"])
def test_plane_is_exact_at_cell_centres(tmp_path, writer):
    """Bilinear interpolation reproduces a plane to round-off: 1e-9 m from float64 GeoTIFF;
    GDAL reads .asc as float32, so there half a float32 ulp at |b| < 128 m (7.7e-6 m)."""
    path = writer(tmp_path / ("bed.tif" if writer is write_tif else "bed.asc"), plane)
    x, y = run_grid()
    bed = dem.read_bed(path, x, y)
    X, Y = np.meshgrid(x, y)
    assert bed.b.shape == (len(y), len(x))
    atol = 1e-9 if writer is write_tif else 0.5 * 128 * 2.0 ** -23
    np.testing.assert_allclose(bed.b, plane(X, Y), rtol=0, atol=atol)


def test_plane_exact_up_to_raster_edge(tmp_path, tif_plane):
    """A run covering the whole raster (cells finer than pixels, centres in the outer
    half-pixel border) still gets the plane exactly (linear extension of the edge pixels)."""
    x, y = run_grid(X0, X0 + NX_R * RES, 82, Y_TOP - NY_R * RES, Y_TOP, 62)
    b = dem.read_bed(tif_plane, x, y).b
    np.testing.assert_allclose(b, plane(*np.meshgrid(x, y)), rtol=0, atol=1e-9)


def test_paraboloid_second_order(tmp_path):
    """Bilinear error on a paraboloid is <= (h^2/8) max|f''| per direction = 0.075 m here,
    and is exact at pixel centres."""
    path = write_tif(tmp_path / "p.tif", paraboloid)
    x, y = run_grid()
    err = dem.read_bed(path, x, y).b - paraboloid(*np.meshgrid(x, y))
    assert np.abs(err).max() <= RES ** 2 / 8 * (2e-3 + 4e-3) + 1e-9
    assert np.abs(err).max() > 1e-4          # not trivially exact: interpolation happened
    xc, yc = X0 + RES * (np.arange(5, 30) + 0.5), Y_TOP - RES * (np.arange(25, 4, -1) + 0.5)
    at_pixels = dem.read_bed(path, xc, yc).b
    np.testing.assert_allclose(at_pixels, paraboloid(*np.meshgrid(xc, yc)), atol=1e-9)


def test_rows_follow_ascending_y(tif_plane):
    """Row j of b is at y[j] (y ascending): b decreases along rows for db/dy = -0.02."""
    x, y = run_grid()
    b = dem.read_bed(tif_plane, x, y).b
    np.testing.assert_allclose(np.diff(b, axis=0), -0.02 * np.diff(y)[0], atol=1e-9)


def test_crop_reads_only_needed_window(tif_plane, monkeypatch):
    """The window read covers the run extent plus at most one pixel on each side."""
    seen = []
    original = rasterio.io.DatasetReader.read

    def spy(self, *args, **kwargs):
        seen.append(kwargs["window"])
        return original(self, *args, **kwargs)

    monkeypatch.setattr(rasterio.io.DatasetReader, "read", spy)
    x, y = run_grid(500100.0, 500200.0, 10, 4000100.0, 4000150.0, 5)
    dem.read_bed(tif_plane, x, y)
    w = seen[0]
    assert (w.col_off, w.width) == (10, 11)     # cell centres on pixel centres 10 .. 19
    assert (w.row_off, w.height) == (15, 6)     # rows 15 .. 19 (+1 for the stencil)


# ----------------------------------------------------------------------- CRS
def test_crs_and_geotransform(tif_plane):
    x, y = run_grid()
    bed = dem.read_bed(tif_plane, x, y)
    assert CRS.from_wkt(bed.crs_wkt) == UTM
    assert bed.geotransform == pytest.approx(
        (500050.0, 300 / 37, 0.0, 4000260.0, 0.0, -240 / 23), abs=1e-6)


def test_raster_without_crs(tmp_path):
    path = write_tif(tmp_path / "nocrs.tif", plane, crs=None)
    x, y = run_grid()
    assert dem.read_bed(path, x, y).crs_wkt is None


# -------------------------------------------------------------------- errors
def one_line_error(func, *args, match, **kwargs):
    with pytest.raises(dem.DemError, match=match) as info:
        func(*args, **kwargs)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, DilaflowError)
    return str(info.value)


def test_missing_file(tmp_path):
    msg = one_line_error(dem.read_bed, tmp_path / "nope.tif", *run_grid(), match="no such")
    assert "nope.tif" in msg


def test_unreadable_file(tmp_path):
    bad = tmp_path / "bad.tif"
    bad.write_bytes(b"this is not a raster\n" * 10)
    msg = one_line_error(dem.read_bed, bad, *run_grid(), match="not a readable raster")
    assert "bad.tif" in msg


@pytest.mark.parametrize("grid", [
    dict(x0=499990.0), dict(x1=500420.0), dict(y0=3999980.0), dict(y1=4000310.0)])
def test_grid_outside_raster(tif_plane, grid):
    one_line_error(dem.read_bed, tif_plane, *run_grid(**grid), match="not inside the raster")


@pytest.mark.parametrize("writer,suffix", [(write_tif, "tif"), (write_asc, "asc")])
def test_nodata_inside_domain(tmp_path, writer, suffix):
    hole = (slice(10, 12), slice(15, 17))       # pixels ~150-170 m east, 100-120 m down
    path = writer(tmp_path / f"hole.{suffix}", plane, nodata=-9999.0, hole=hole)
    msg = one_line_error(dem.read_bed, path, *run_grid(), match="nodata inside the run")
    assert f"hole.{suffix}" in msg


def test_nodata_outside_domain_is_fine(tmp_path):
    path = write_tif(tmp_path / "edge.tif", plane, nodata=-9999.0,
                     hole=(slice(0, 2), slice(0, 41)))          # top two rows
    x, y = run_grid()                                            # stops 40 m below the top
    np.testing.assert_allclose(dem.read_bed(path, x, y).b, plane(*np.meshgrid(x, y)),
                               atol=1e-9)


def test_nan_pixels_are_nodata(tmp_path):
    """A NaN pixel in a raster without a nodata value is refused like nodata."""
    path = write_tif(tmp_path / "nan.tif", plane, nodata=None, hole=(12, 20))   # NaN
    with rasterio.open(path) as src:
        assert src.nodata is None and np.isnan(src.read(1)[12, 20])
    one_line_error(dem.read_bed, path, *run_grid(), match="nodata")


def test_geographic_crs_refused(tmp_path):
    path = write_tif(tmp_path / "ll.tif", plane, crs=CRS.from_epsg(4326))
    one_line_error(dem.read_bed, path, *run_grid(), match="geographic CRS")


def test_bad_band(tif_plane):
    one_line_error(dem.read_bed, tif_plane, *run_grid(), band=2, match="band 2")


def test_non_uniform_grid_refused(tif_plane):
    x, y = run_grid()
    x[3] += 1.0
    with pytest.raises(DilaflowError, match="uniform"):
        dem.read_bed(tif_plane, x, y)


# ------------------------------------------------- initial fields, release areas
def test_read_field_with_fill(tmp_path):
    """Nodata filled with 0 (e.g. thickness outside a deposit), values kept elsewhere."""
    hole = (slice(0, 31), slice(0, 20))                # western half is nodata
    path = write_tif(tmp_path / "h.tif", lambda X, Y: 0 * X + 2.5, nodata=-1.0, hole=hole)
    x, y = run_grid()
    h = dem.read_field(path, x, y, method="nearest", fill=0.0)
    X, _ = np.meshgrid(x, y)
    assert set(np.unique(h)) == {0.0, 2.5}
    assert (h[X < X0 + 195] == 0).all() and (h[X > X0 + 205] == 2.5).all()
    with pytest.raises(dem.DemError, match="nodata"):
        dem.read_field(path, x, y)


def test_nearest_pixels_make_a_release_mask(tmp_path):
    def release(X, Y):
        return ((X - X0 > 100) & (X - X0 < 200) & (Y_TOP - Y > 100) & (Y_TOP - Y < 200)) * 1.0
    path = write_tif(tmp_path / "rel.tif", release, dtype="uint8", nodata=255)
    x, y = run_grid(500050.0, 500350.0, 30, 4000020.0, 4000260.0, 24)   # 10 m cells
    mask = dem.read_field(path, x, y, method="nearest", fill=0.0) > 0
    X, Y = np.meshgrid(x, y)
    np.testing.assert_array_equal(mask, release(X, Y) > 0)
    assert mask.sum() == 100


# --------------------------------------------------------------------- shapes
XS, YS = np.arange(20) + 0.5, np.arange(10) + 0.5       # unit cells on [0, 20] x [0, 10]


def test_rectangle_mask():
    m = dem.rectangle_mask(XS, YS, (2, 6), (7, 3))
    assert m.shape == (10, 20) and m.sum() == 4 * 4
    assert m[3, 2] and m[6, 5] and not m[7, 5] and not m[3, 6]


def test_disc_mask_area():
    x = y = (np.arange(400) + 0.5) * 0.05
    m = dem.disc_mask(x, y, (10.0, 10.0), 6.0)
    assert abs(m.sum() * 0.05 ** 2 - np.pi * 36) < 0.01 * np.pi * 36


def test_rotated_ellipse():
    m = dem.ellipse_mask(XS, YS, (10, 5), (8, 1.5), angle_deg=90)
    X, Y = np.meshgrid(XS, YS)
    assert m[np.abs(X - 10) > 1.5].sum() == 0          # long axis now along y
    assert m[:, 9].sum() == 10 and m[:, 10].sum() == 10
    with pytest.raises(DilaflowError, match="semi_axes"):
        dem.ellipse_mask(XS, YS, (0, 0), (1, 0))


def test_polygon_mask_triangle():
    m = dem.polygon_mask(XS, YS, [(0, 0), (20, 0), (0, 10)])
    X, Y = np.meshgrid(XS, YS)
    np.testing.assert_array_equal(m, X / 20 + Y / 10 < 1)
    with pytest.raises(DilaflowError, match="3 points"):
        dem.polygon_mask(XS, YS, [(0, 0), (1, 1)])


def test_polygon_matches_rectangle():
    poly = dem.polygon_mask(XS, YS, [(2.2, 3.1), (6.7, 3.1), (6.7, 8.9), (2.2, 8.9)])
    np.testing.assert_array_equal(poly, dem.rectangle_mask(XS, YS, (2.2, 6.7), (3.1, 8.9)))


def test_infinite_pixel_is_nodata_without_numpy_warnings(tmp_path):
    """An inf pixel inside the domain is refused like nodata, in one error and with no
    numpy RuntimeWarning on the way (bilinear weights of 0 times inf)."""
    import warnings
    X, Y = pixel_centres()
    data = plane(X, Y)
    data[12, 20] = np.inf
    path = tmp_path / "inf.tif"
    with rasterio.open(path, "w", driver="GTiff", width=NX_R, height=NY_R, count=1,
                       dtype="float64", crs=UTM, transform=from_origin(X0, Y_TOP, RES, RES)
                       ) as dst:
        dst.write(data, 1)
    # cells of 10 m centred on pixel centres: bilinear weights of exactly 0 and 1
    grid = run_grid(x0=500100.0, x1=500300.0, nx=20, y0=4000000.0, y1=4000200.0, ny=20)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        one_line_error(dem.read_bed, path, *grid, match="nodata inside the run")
