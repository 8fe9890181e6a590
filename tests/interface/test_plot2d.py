"""plot/maps2d.py: maps over a hillshade from a saved (time, y, x) dataset."""
import numpy as np
import pytest
import xarray as xr
from matplotlib.image import imread

from dilaflow.plot import maps2d
from dilaflow.errors import DilaflowError

NX, NY = 24, 16
X, Y = 2.0 * (np.arange(NX) + 0.5), 2.0 * (np.arange(NY) + 0.5)
TIMES = np.array([0.0, 0.5, 1.0, 1.5, 2.0])


def dataset_2d():
    Xg, Yg = np.meshgrid(X, Y)
    b = 0.1 * (Xg - 24) ** 2 / 24 + 0.05 * Yg                   # a valley
    h = np.stack([np.clip(1 - ((Xg - 10 - 5 * t) ** 2 + (Yg - 16) ** 2) / 40, 0, None)
                  for t in TIMES])
    ds = xr.Dataset({"h_m": (("time", "y", "x"), h), "b": (("y", "x"), b),
                     "speed_max": (("y", "x"), 2.0 + 0 * b)},
                    coords={"time": TIMES, "x": X, "y": Y}, attrs={"title": "valley"})
    ds["h_m"].attrs["units"] = "m"
    return ds


def images(fig, label):
    return [im for ax in fig.axes for im in ax.get_images() if im.get_label() == label]


def test_thickness_maps_show_the_dataset():
    ds = dataset_2d()
    fig = maps2d.thickness_maps(ds, times=[0.4, 2.0])
    maps = [images(fig, f"h_m t={t:g}") for t in (0.5, 2.0)]       # nearest saved times
    assert [len(m) for m in maps] == [1, 1]
    for (im,), t in zip(maps, (0.5, 2.0)):
        data = im.get_array()
        expected = ds.h_m.sel(time=t).values
        np.testing.assert_array_equal(data.mask, expected <= maps2d.DRY_DEFAULT)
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


def test_hillshade_orientation():
    """Light from the north-west (y is north): a slope facing north-west (bed rising to the
    east and to the south) is lit more than the opposite slope."""
    x = np.arange(20.0)
    Xg, Yg = np.meshgrid(x, x)
    lit = maps2d.hillshade(0.5 * (Xg - Yg), 1.0, 1.0)        # rises to the east and south
    dark = maps2d.hillshade(-0.5 * (Xg - Yg), 1.0, 1.0)
    assert lit.mean() > dark.mean() + 0.2
    assert 0 <= lit.min() and lit.max() <= 1


def test_max_maps_from_file_and_computed():
    ds = dataset_2d()
    fig = maps2d.max_maps(ds)
    (h_max,), (speed,) = images(fig, "h_m_max"), images(fig, "speed_max")
    expected = ds.h_m.max("time").values
    np.testing.assert_array_equal(h_max.get_array().compressed(), expected[expected > 1e-6])
    np.testing.assert_array_equal(speed.get_array().mask, expected <= 1e-6)
    assert [ax.get_title() for ax in fig.axes if ax.get_title()] == ["h_m_max", "speed_max"]


def test_png_is_valid(tmp_path):
    path = maps2d.save_png(maps2d.max_maps(dataset_2d()), tmp_path / "max.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = imread(path)
    assert pixels.shape[0] > 300 and pixels.shape[2] == 4
    assert pixels[..., :3].std() > 0.05                          # not a blank canvas
    assert [p.name for p in tmp_path.iterdir()] == ["max.png"]


def test_errors():
    one_d = xr.Dataset({"h_m": (("time", "x"), np.zeros((2, 3)))},
                       coords={"time": [0, 1], "x": [0, 1, 2]})
    with pytest.raises(DilaflowError, match="need dims \\(time, y, x\\)"):
        maps2d.thickness_maps(one_d)
    with pytest.raises(DilaflowError, match="no field 'phi'"):
        maps2d.thickness_maps(dataset_2d(), var="phi")
    with pytest.raises(DilaflowError, match="no max maps"):
        maps2d.max_maps(dataset_2d().drop_vars(["h_m", "speed_max"]))
