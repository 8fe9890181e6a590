"""2D case files: grid, beds (gaussian, raster = the analytic function at the cell centres),
shapes as cell masks, raster fields, relative paths, exact error messages; the examples."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from case_data import valid
from dilaflow.case.load import load_case
from dilaflow.errors import CaseError, shorten, show

rasterio = pytest.importorskip("rasterio")
from rasterio.crs import CRS  # noqa: E402
from rasterio.transform import Affine  # noqa: E402

X0, Y0, PIX, NCOL, NROW = 500000.0, 5100000.0, 0.5, 40, 30     # 20 m x 15 m, UTM 33N


def bilinear_bed(x, y):
    """Reproduced exactly by bilinear interpolation (span of 1, x, y, xy)."""
    return 1.0 + 0.1 * (x - X0) - 0.05 * (y - Y0) + 0.02 * (x - X0) * (y - Y0)


def write_tif(path, values_of=bilinear_bed, nodata=None):
    xc = X0 + PIX * (np.arange(NCOL) + 0.5)
    yc = Y0 + NROW * PIX - PIX * (np.arange(NROW) + 0.5)          # first row: north
    X, Y = np.meshgrid(xc, yc)
    profile = dict(driver="GTiff", width=NCOL, height=NROW, count=1, dtype="float64",
                   crs=CRS.from_epsg(32633), nodata=nodata,
                   transform=Affine(PIX, 0.0, X0, 0.0, -PIX, Y0 + NROW * PIX))
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(values_of(X, Y), 1)
    return path


def case_2d(tmp_path, **domain):
    """valid(2) on the UTM raster tmp_path/dem.tif, named relative to the case file."""
    write_tif(tmp_path / "dem.tif")
    case = valid(2)
    case["domain"].update({"x_min": X0 + 1.0, "x_max": X0 + 19.0, "nx": 12, "y_min": Y0 + 0.5,
                           "y_max": Y0 + 14.5, "ny": 7, **domain})
    case["bed"] = {"kind": "raster", "file": "dem.tif"}
    case["initial"] = {"phi": 0.55}
    return case


def load(tmp_path, case, name="case.toml", **kw):
    path = tmp_path / name
    path.write_text(tomli_w.dumps(case))
    return load_case(path, **kw)


def region(**kw):
    return {"h_m": 0.5, **kw}


# ------------------------------------------------------------------ grid and beds
def test_grid_centres_boundaries_and_raster_bed_equal_the_function(tmp_path, monkeypatch):
    case = case_2d(tmp_path)
    monkeypatch.chdir("/")                  # "dem.tif" is read from the case's folder
    c = load(tmp_path, case)
    np.testing.assert_allclose(c.x, X0 + 1.0 + 1.5 * (np.arange(12) + 0.5), rtol=0, atol=1e-9)
    np.testing.assert_allclose(c.y, Y0 + 0.5 + 2.0 * (np.arange(7) + 0.5), rtol=0, atol=1e-9)
    X, Y = np.meshgrid(c.x, c.y)
    assert c.b.shape == (7, 12)
    np.testing.assert_allclose(c.b, bilinear_bed(X, Y), rtol=0, atol=1e-9)
    assert c.bc == ("wall", "outflow", "wall", "wall")
    assert CRS.from_wkt(c.crs_wkt).to_epsg() == 32633
    assert c.params.theta == 0.0 and c.resolved["physics"]["theta_deg"] == 0.0    # DEM
    assert c.resolved["bed"]["file"] == str((tmp_path / "dem.tif").resolve())
    assert c.numerics.cfl == 0.25                       # the 2D default
    assert set(c.fields) == {"phi", "h_m", "h_f", "v_x", "v_y", "u_x", "u_y", "u_f_x",
                             "u_f_y"}
    assert all(f.shape == (7, 12) for f in c.fields.values())


def test_raster_bed_scale_offset_and_explicit_theta(tmp_path):
    case = case_2d(tmp_path)
    case["bed"].update(scale=2.0, offset=-1.0)
    case["physics"]["theta_deg"] = 5.0                  # the raster is in a sloping frame
    c = load(tmp_path, case)
    X, Y = np.meshgrid(c.x, c.y)
    np.testing.assert_allclose(c.b, 2.0 * bilinear_bed(X, Y) - 1.0, rtol=0, atol=1e-9)
    assert c.params.theta == pytest.approx(np.radians(5.0))


def test_gaussian_bed_and_flat_default(tmp_path):
    case = case_2d(tmp_path)
    case["bed"] = {"kind": "gaussian", "amplitude": 0.3, "center_x": X0 + 8.0,
                   "center_y": Y0 + 6.0, "width": 2.0}
    case["physics"]["theta_deg"] = 0.0
    c = load(tmp_path, case)
    X, Y = np.meshgrid(c.x, c.y)
    r2 = (X - X0 - 8.0) ** 2 + (Y - Y0 - 6.0) ** 2
    np.testing.assert_allclose(c.b, 0.3 * np.exp(-r2 / 8.0), rtol=1e-12)
    assert c.crs_wkt is None
    del case["bed"]
    assert np.all(load(tmp_path, case).b == 0.0)


# ------------------------------------------------------------------------ shapes
def test_shapes_set_exactly_the_cells_whose_centre_is_inside(tmp_path):
    case = case_2d(tmp_path)
    x0, y0 = X0 + 1.0, Y0 + 0.5                       # domain corner; cells 1.5 x 2 m
    case["initial"].update(h_m=0.0, region=[
        region(shape="rectangle", x_min=x0, x_max=x0 + 4.5, y_min=y0, y_max=y0 + 4.0),
        region(shape="disc", center_x=x0 + 9.0, center_y=y0 + 7.0, radius=3.0, h_m=0.7),
        region(shape="ellipse", center_x=x0 + 14.0, center_y=y0 + 11.0, radius_x=4.0,
               radius_y=1.5, h_m=0.9, v_y=-0.2),
        region(shape="polygon", x=[x0, x0 + 6.0, x0], y=[y0 + 8.0, y0 + 14.0, y0 + 14.0],
               h_m=0.3, phi=0.6)])
    c = load(tmp_path, case)
    X, Y = np.meshgrid(c.x - x0, c.y - y0)
    rect = (X <= 4.5) & (Y <= 4.0)
    disc = (X - 9.0) ** 2 + (Y - 7.0) ** 2 <= 9.0
    ellipse = ((X - 14.0) / 4.0) ** 2 + ((Y - 11.0) / 1.5) ** 2 <= 1.0
    triangle = Y - 8.0 > X                          # below the hypotenuse, inside the box
    for mask in (rect, disc, ellipse, triangle):
        assert 0 < mask.sum() < mask.size
    expected = np.select([triangle, ellipse, disc, rect], [0.3, 0.9, 0.7, 0.5], 0.0)
    np.testing.assert_array_equal(c.fields["h_m"], expected)
    np.testing.assert_array_equal(c.fields["v_y"], np.where(ellipse & ~triangle, -0.2, 0.0))
    np.testing.assert_array_equal(c.fields["phi"], np.where(triangle, 0.6, 0.55))


def test_raster_field_then_regions_and_eta(tmp_path):
    write_tif(tmp_path / "release.tif", lambda x, y: 0.1 * (x - X0))
    case = case_2d(tmp_path)
    case["initial"].update(eta=2.0, raster=[{"field": "h_m", "file": "release.tif",
                                              "scale": 0.5}],
                           region=[region(shape="rectangle", x_min=X0 + 1.0, x_max=X0 + 5.0,
                                          y_min=Y0 + 0.5, y_max=Y0 + 14.5, h_m=0.0)])
    c = load(tmp_path, case)
    X, _ = np.meshgrid(c.x, c.y)
    h_m = np.where(X - X0 <= 5.0, 0.0, 0.05 * (X - X0))
    np.testing.assert_allclose(c.fields["h_m"], h_m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(c.fields["h_f"], np.maximum(2.0 - c.b - h_m, 0.0), atol=1e-12)


def test_simplified_velocities_copy_u_into_u_f(tmp_path):
    case = case_2d(tmp_path)
    case["physics"]["velocity_model"] = "simplified"
    case["initial"].update(u_x=0.3, u_y=-0.1)
    c = load(tmp_path, case)
    assert np.all(c.fields["u_f_x"] == 0.3) and np.all(c.fields["u_f_y"] == -0.1)


# ------------------------------------------------------------------------ errors
def message(tmp_path, case) -> str:
    with pytest.raises(CaseError) as info:
        load(tmp_path, case)
    text = str(info.value)
    assert "\n" not in text and text.startswith(f"{tmp_path / 'case.toml'}: ")
    return text.split(": ", 1)[1]


def test_exact_messages_for_shapes(tmp_path):
    case = case_2d(tmp_path)
    case["initial"]["region"] = [region(shape="hexagon")]
    assert message(tmp_path, case) == ('initial.region[0].shape = "hexagon": must be one of '
                                       '"rectangle", "disc", "ellipse", "polygon"')
    case["initial"]["region"] = [region(shape="polygon", x=[X0 + 2, X0 + 3], y=[Y0 + 2,
                                                                              Y0 + 3])]
    assert message(tmp_path, case) == ("initial.region[0].x = [500002.0, 500003.0]: a "
                                       "polygon needs at least 3 vertices")
    case["initial"]["region"] = [region(shape="disc", center_x=X0 + 30.0, center_y=Y0 + 2,
                                        radius=1.0)]
    assert message(tmp_path, case) == (
        "initial.region[0].center_x = 500030.0: must lie in the domain: domain.x_min = "
        "500001.0 <= x <= domain.x_max = 500019.0")
    case["initial"]["region"] = [region(shape="disc", center_x=X0 + 2.0, center_y=Y0 + 2,
                                        radius=0.1)]
    assert message(tmp_path, case).startswith("initial.region[0]: the disc contains no cell "
                                              "centre (cells 1.5 x 2 m)")
    case["initial"]["region"] = [{"shape": "rectangle", "x_min": X0 + 2, "x_max": X0 + 3,
                                  "y_min": Y0 + 2, "y_max": Y0 + 3}]
    assert message(tmp_path, case).startswith("initial.region[0]: sets no field")


def test_exact_messages_for_rasters(tmp_path):
    case = case_2d(tmp_path, x_max=X0 + 25.0)
    dem = shorten(show(str((tmp_path / "dem.tif").resolve())))   # long under pytest-xdist
    assert message(tmp_path, case) == (
        f'bed.file = {dem}: run extent x [500001, 500025], '
        "y [5.1e+06, 5.10001e+06] is not inside the raster extent x [500000, 500020], "
        "y [5.1e+06, 5.10002e+06]")
    case = case_2d(tmp_path)
    case["bed"]["file"] = "valley.tif"
    assert message(tmp_path, case) == (
        f'bed.file = "valley.tif": no such raster file (relative paths are read from the case '
        f"file's folder {tmp_path.resolve()}); a GeoTIFF or ESRI ASCII grid is allowed")
    write_tif(tmp_path / "holes.tif", lambda x, y: np.where(x > X0 + 10, -9999.0, 0.1),
              nodata=-9999.0)
    case = case_2d(tmp_path)
    case["initial"]["raster"] = [{"field": "h_m", "file": "holes.tif"}]
    assert "initial.raster[0].file = " in message(tmp_path, case)
    assert "nodata inside the run domain" in message(tmp_path, case)
    case["initial"]["raster"][0]["fill"] = 0.0           # nodata -> 0: accepted
    assert load(tmp_path, case).fields["h_m"].max() == pytest.approx(0.1)
    case["initial"]["raster"][0].update(scale=-1.0)
    assert "h_m from this raster (times scale, plus offset) must be >= 0" in \
        message(tmp_path, case)


# ---------------------------------------------------------------------- examples
ROOT = Path(__file__).resolve().parents[2]


def test_shipped_dem_is_what_make_dem_writes_and_the_case_reads_it(tmp_path):
    spec = importlib.util.spec_from_file_location("make_dem", ROOT / "examples" / "make_dem.py")
    make_dem = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_dem)
    fresh = make_dem.write(tmp_path / "valley.tif")
    with rasterio.open(fresh) as a, rasterio.open(ROOT / "examples" / "valley_dem.tif") as b:
        np.testing.assert_array_equal(a.read(1), b.read(1))
        assert a.crs == b.crs and a.transform == b.transform
    assert (ROOT / "examples" / "valley_dem.tif").stat().st_size < 100_000
    c = load_case(ROOT / "examples" / "dem_collapse.toml")
    X, Y = np.meshgrid(c.x - make_dem.X0, c.y - make_dem.Y0)
    np.testing.assert_allclose(c.b, make_dem.elevation(X, Y), atol=2e-5)   # float32 pixels
    assert CRS.from_wkt(c.crs_wkt).to_epsg() == 32633 and c.params.theta == 0.0


def test_dem_example_flows_downhill_conserving_grains():
    c = load_case(ROOT / "examples" / "dem_collapse.toml",
                  ["numerics.t_end=1.0", "numerics.n_output=2"])
    from dilaflow import api
    ds = api.run(c)
    m = (ds["phi"] * ds["h_m"]).fillna(0.0)
    centroid = [float((m[k] * ds["x"]).sum() / m[k].sum()) for k in (0, 1)]
    assert centroid[1] > centroid[0] + 1.0                      # eastwards, down the valley
    np.testing.assert_allclose(ds["solid_volume"], ds["solid_volume"][0], rtol=1e-10)
    assert ds["crs"].attrs["crs_wkt"] == c.crs_wkt


def test_dam_break_example_is_a_pure_fluid_on_a_partly_dry_bed():
    c = load_case(ROOT / "examples" / "dam_break_2d.toml")
    h_f = c.fields["h_f"]
    assert np.all(c.fields["phi"] == 0) and np.all(c.fields["h_m"] == 0)
    assert h_f.max() == 1.0 and 0.2 < (h_f == 0).mean() < 0.9     # wet and dry cells
    assert c.b.max() == pytest.approx(0.4, rel=0.05)


def test_a_long_value_keeps_its_head_and_its_tail():
    path = show("/a/very/long/folder/" * 8 + "valley_dem.tif")
    text = shorten(path)
    assert len(text) <= 80 and text.startswith('"/a/very/long/')
    assert text.endswith('valley_dem.tif" (176 characters)'), text
    assert shorten("short") == "short"
