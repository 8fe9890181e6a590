"""plot/maps2d.py: maps over the bed from a saved (time, y, x) dataset:
the maps the run has, dry cells masked, distance axes, bed contours, diverging maps centred
on 0, titles and time stamps inside the frame."""
import numpy as np
import pytest
import xarray as xr
from matplotlib.image import imread
from PIL import Image
from plot_helpers import LONG_TITLE, assert_texts_inside

from dilaflow.errors import DilaflowError
from dilaflow.plot import maps2d
from dilaflow.plot.dataset import DRY_DEFAULT
from dilaflow.plot.figures import figure_for, save_figure
from dilaflow.plot.maps2d import animate_maps, map_frames, save_maps

NX, NY = 24, 16
X, Y = 2.0 * (np.arange(NX) + 0.5), 2.0 * (np.arange(NY) + 0.5)
TIMES = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
X0, Y0 = 500000.0, 5100000.0                           # a UTM corner


def dataset_2d(x0: float = 0.0, y0: float = 0.0, cell: float = 2.0):
    """A mound of mixture moving east down a valley; the solver's max maps on (y, x)."""
    x, y = x0 + cell * (np.arange(NX) + 0.5), y0 + cell * (np.arange(NY) + 0.5)
    Xg, Yg = np.meshgrid(X, Y)
    b = 0.1 * (Xg - 24) ** 2 / 24 + 0.05 * Yg                   # a valley
    h = np.stack([np.clip(1 - ((Xg - 10 - 5 * t) ** 2 + (Yg - 16) ** 2) / 40, 0, None)
                  for t in TIMES])
    wet = h.max(axis=0) > 0
    speed = np.where(wet, 0.5 + 0.1 * Xg, 0.0)
    pe = np.where(wet, -200.0 - 10 * Xg, np.nan)                 # negative everywhere
    ds = xr.Dataset({"h_m": (("time", "y", "x"), h), "b": (("y", "x"), b),
                     "speed_max": (("y", "x"), speed),
                     "p_e_base_max": (("y", "x"), pe + 150.0 + 5 * Yg),
                     "p_e_base_min": (("y", "x"), pe),
                     "arrival_time": (("y", "x"), np.where(wet, 0.1 * Xg, np.nan))},
                    coords={"time": TIMES, "x": x, "y": y}, attrs={"title": "valley"})
    for name, units in (("h_m", "m"), ("speed_max", "m s-1"), ("p_e_base_max", "Pa"),
                        ("p_e_base_min", "Pa"), ("arrival_time", "s")):
        ds[name].attrs["units"] = units
    return ds


def dataset_pure_fluid():
    """Fluid alone spreading east over a dry bed: h_m, speed_max, p_e_base_* are 0 or NaN
    everywhere (as the solver writes them for a phi = 0 run)."""
    Xg, Yg = np.meshgrid(X, Y)
    h_f = np.stack([np.where(Xg < 10 + 8 * t, 1.0 - 0.02 * Xg, 0.0) for t in TIMES])
    zero = np.zeros((NY, NX))
    ds = xr.Dataset({"h_f": (("time", "y", "x"), h_f), "h_m": (("time", "y", "x"), 0 * h_f),
                     "u_f_x": (("time", "y", "x"), np.where(h_f > 0, 1.0 + 0.1 * Xg, 0.0)),
                     "u_f_y": (("time", "y", "x"), 0 * h_f),
                     "b": (("y", "x"), 0.02 * Xg), "h_m_max": (("y", "x"), zero),
                     "h_f_max": (("y", "x"), h_f.max(axis=0)),
                     "speed_max": (("y", "x"), zero),
                     "p_e_base_max": (("y", "x"), zero), "p_e_base_min": (("y", "x"), zero),
                     "arrival_time": (("y", "x"), zero + np.nan)},
                    coords={"time": TIMES, "x": X, "y": Y}, attrs={"title": "fluid"})
    return ds


def images(fig, label):
    return [im for ax in fig.axes for im in ax.get_images() if im.get_label() == label]


def field_images(fig):
    return {im.get_label(): im for ax in fig.axes for im in ax.get_images()
            if im.get_label() != "hillshade"}


def map_axes(fig):
    return [ax for ax in fig.axes if ax.get_images()]


# ------------------------------------------------------------------------ thickness
def test_thickness_maps_show_the_dataset():
    ds = dataset_2d()
    fig = maps2d.thickness_maps(ds, times=[0.4, 2.0])
    maps = [images(fig, f"h_m t={t:g}") for t in (0.5, 2.0)]       # nearest saved times
    assert [len(m) for m in maps] == [1, 1]
    for (im,), t in zip(maps, (0.5, 2.0)):
        data = im.get_array()
        expected = ds.h_m.sel(time=t).values
        np.testing.assert_array_equal(data.mask, expected <= DRY_DEFAULT)
        np.testing.assert_array_equal(data.compressed(), expected[expected > 1e-6])
        assert im.get_extent() == pytest.approx([0, 48, 0, 32])
        assert im.origin == "lower"
    assert len(images(fig, "hillshade")) == 2
    assert fig.axes[0].get_title() == "h_m, t = 0.5 s"


def test_default_times_span_the_run():
    fig = maps2d.thickness_maps(dataset_2d())
    labels = sorted(im.get_label() for ax in fig.axes for im in ax.get_images())
    assert [s for s in labels if s.startswith("h_m")] == [
        "h_m t=0", "h_m t=0.5", "h_m t=1.5", "h_m t=2"]


def test_pure_fluid_run_is_mapped_by_h_f():
    fig = figure_for(dataset_pure_fluid())
    labels = set(field_images(fig))
    assert labels == {"h_f t=0", "h_f t=0.5", "h_f t=1.5", "h_f t=2"}


# ------------------------------------------------------------------- axes and bed
def test_axes_are_distances_from_the_domain_corner_not_utm_offsets():
    ds = dataset_2d(X0, Y0)
    fig = maps2d.max_maps(ds)
    fig.canvas.draw()
    for ax in map_axes(fig):
        assert ax.get_xlabel() == "distance from x = 500000 m [m]"
        assert ax.get_ylabel() == "distance from y = 5100000 m [m]"
        for im in ax.get_images():
            assert im.get_extent() == pytest.approx([0, 48, 0, 32])
        for axis, top in ((ax.xaxis, 48), (ax.yaxis, 32)):
            assert axis.get_offset_text().get_text() == ""
            ticks = [float(t.get_text().replace("\u2212", "-"))
                     for t in axis.get_ticklabels() if t.get_text()]
            assert ticks and min(ticks) >= 0 and max(ticks) <= top + 10


def test_a_domain_of_kilometres_is_drawn_in_km():
    ds = dataset_2d(X0, Y0, cell=500.0)                     # 12 km x 8 km
    fig = maps2d.thickness_maps(ds, times=[0.0])
    (ax,) = map_axes(fig)
    assert ax.get_xlabel() == "distance from x = 500000 m [km]"
    assert ax.get_images()[0].get_extent() == pytest.approx([0, 12, 0, 8])


def test_the_bed_is_drawn_as_labelled_contours():
    ds = dataset_2d(X0, Y0)
    fig = maps2d.max_maps(ds)
    b = ds["b"].values
    for ax in map_axes(fig):
        (contours,) = [c for c in ax.collections if c.get_gid() == "bed contours"]
        levels = np.asarray(contours.levels)
        assert levels.size >= 3 and b.min() < levels.min() and levels.max() < b.max()
        labels = [float(t.get_text()) for t in contours.labelTexts]
        assert labels and set(labels) <= set(levels.round(10))
        (note,) = [t for t in ax.texts if t.get_gid() == "bed scale"]
        assert note.get_text() == f"bed contours every {np.diff(levels).min():g} m"


def test_a_flat_bed_has_no_contours_but_says_its_elevation():
    ds = dataset_2d()
    ds["b"][:] = 3.0
    fig = maps2d.thickness_maps(ds, times=[0.0])
    (ax,) = map_axes(fig)
    assert not [c for c in ax.collections if c.get_gid() == "bed contours"]
    assert [t.get_text() for t in ax.texts if t.get_gid() == "bed scale"] == [
        "flat bed, b = 3 m"]


def test_a_dataset_without_a_bed_gets_no_bed_claims():
    fig = maps2d.thickness_maps(dataset_2d().drop_vars("b"), times=[0.0])
    (ax,) = map_axes(fig)
    assert not [c for c in ax.collections if c.get_gid() == "bed contours"]
    assert not [t for t in ax.texts if t.get_gid() == "bed scale"]


def test_hillshade_orientation():
    """Light from the north-west (y is north): a slope facing north-west (bed rising to the
    east and to the south) is lit more than the opposite slope."""
    x = np.arange(20.0)
    Xg, Yg = np.meshgrid(x, x)
    lit = maps2d.hillshade(0.5 * (Xg - Yg), 1.0, 1.0)        # rises to the east and south
    dark = maps2d.hillshade(-0.5 * (Xg - Yg), 1.0, 1.0)
    assert lit.mean() > dark.mean() + 0.2
    assert 0 <= lit.min() and lit.max() <= 1


# ----------------------------------------------------------------------- max maps
def test_max_maps_from_file_and_computed():
    ds = dataset_2d().drop_vars(["p_e_base_max", "p_e_base_min", "arrival_time"])
    fig = maps2d.max_maps(ds)
    (h_max,), (speed,) = images(fig, "h_m_max"), images(fig, "speed_max")
    expected = ds.h_m.max("time").values
    np.testing.assert_array_equal(h_max.get_array().compressed(), expected[expected > 1e-6])
    np.testing.assert_array_equal(speed.get_array().mask, expected <= 1e-6)
    assert [ax.get_title() for ax in fig.axes if ax.get_title()] == [
        "maximum mixture thickness", "maximum solid speed |v|"]


def test_pore_pressure_maps_are_centred_on_zero():
    fig = maps2d.max_maps(dataset_2d())
    for name in ("p_e_base_max", "p_e_base_min"):
        (im,) = images(fig, name)
        vmin, vmax = im.get_clim()
        assert vmin == -vmax and vmax == pytest.approx(np.abs(im.get_array()).max())
        assert im.get_cmap().name == "RdBu_r"
    (im,) = images(fig, "p_e_base_min")
    assert im.get_array().max() < 0                  # one sign only: still centred on 0
    (h_max,) = images(fig, "h_m_max")
    assert h_max.get_clim()[0] >= 0


def test_pure_fluid_max_maps_show_the_fluid_not_empty_grain_maps():
    ds = dataset_pure_fluid()
    fig = maps2d.max_maps(ds, var="h_f")
    maps = field_images(fig)
    assert set(maps) == {"h_f_max", "fluid_speed_max", "fluid_arrival_time"}
    for name, im in maps.items():                        # no all-NaN nor constant image
        values = im.get_array()
        assert values.count() > 0 and np.ptp(values.compressed()) > 0, name
        lo, hi = im.get_clim()
        assert hi - lo > 0.2, name                       # no dummy +-0.1 colour bar
    wet = ds["h_f"].values > DRY_DEFAULT
    first = np.where(wet.any(axis=0), TIMES[np.argmax(wet, axis=0)], np.nan)
    arrival = maps["fluid_arrival_time"].get_array()
    np.testing.assert_array_equal(arrival.mask, ~wet.any(axis=0))
    np.testing.assert_array_equal(arrival.compressed(), first[wet.any(axis=0)])
    speed = np.where(wet, ds["u_f_x"].values, -np.inf).max(axis=0)
    np.testing.assert_allclose(maps["fluid_speed_max"].get_array().compressed(),
                               speed[wet.any(axis=0)])


def test_save_maps_of_a_pure_fluid_run(tmp_path):
    paths = save_maps(dataset_pure_fluid(), tmp_path / "fluid.png")
    assert [p.name for p in paths] == ["fluid.png", "fluid_max.png"]
    assert all(imread(p)[..., :3].std() > 0.05 for p in paths)


def test_png_is_valid(tmp_path):
    path = save_figure(maps2d.max_maps(dataset_2d()), tmp_path / "max.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = imread(path)
    assert pixels.shape[0] > 300 and pixels.shape[2] == 4
    assert pixels[..., :3].std() > 0.05                          # not a blank canvas
    assert [p.name for p in tmp_path.iterdir()] == ["max.png"]


def test_map_titles_and_labels_stay_inside_the_figure():
    ds = dataset_2d(X0, Y0)
    ds.attrs["title"] = LONG_TITLE
    assert_texts_inside(maps2d.max_maps(ds))
    assert_texts_inside(maps2d.thickness_maps(ds))


# ------------------------------------------------------------------------- movies
def test_map_movie_frame_has_its_time_stamp_inside_the_map():
    ds = dataset_2d(X0, Y0)
    ds.attrs["title"] = LONG_TITLE
    fig, draw = map_frames(ds)
    draw(3)
    (ax,) = map_axes(fig)
    (stamp,) = [t for t in ax.texts if t.get_gid() == "time"]
    assert stamp.get_text() == "t = 1.5 s"
    assert_texts_inside(fig)
    box = stamp.get_window_extent(fig.canvas.get_renderer())
    assert ax.bbox.contains(*box.p0) and ax.bbox.contains(*box.p1)
    (image,) = images(fig, "h_m")
    np.testing.assert_array_equal(image.get_array().mask,
                                  ds["h_m"].values[3] <= DRY_DEFAULT)


def test_animate_maps_writes_one_frame_per_saved_time(tmp_path):
    path = animate_maps(dataset_pure_fluid(), tmp_path / "fluid.gif", fps=4)
    with Image.open(path) as gif:
        assert gif.n_frames == len(TIMES)


def test_errors():
    one_d = xr.Dataset({"h_m": (("time", "x"), np.zeros((2, 3)))},
                       coords={"time": [0, 1], "x": [0, 1, 2]})
    with pytest.raises(DilaflowError, match="need dims \\(time, y, x\\)"):
        maps2d.thickness_maps(one_d)
    with pytest.raises(DilaflowError, match="no field 'phi'"):
        maps2d.thickness_maps(dataset_2d(), var="phi")
    with pytest.raises(DilaflowError, match="no max maps"):
        maps2d.max_maps(dataset_2d().drop_vars(["h_m", "speed_max", "p_e_base_max",
                                                "p_e_base_min", "arrival_time"]))
