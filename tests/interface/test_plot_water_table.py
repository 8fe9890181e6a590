"""Plots of 1D and 2D outputs with unsaturated grain columns (h_f < 0, docs/model.md §11),
from synthetic datasets: the 1D layers panel and movie draw the water table inside the
grains with the dataset's values and shade the dry part apart from the saturated part; a 2D
run gets water-table depth maps (h_m - s) with the dataset's values."""
import numpy as np
import pytest
import xarray as xr

from dilaflow.io.variables import annotate
from dilaflow.plot import figures, maps2d
from dilaflow.plot.dataset import bed_of, dry_threshold, select_times
from dilaflow.plot.figures import figure_for
from dilaflow.plot.movie1d import animation_frames
from dilaflow.plot.maps2d import save_maps
from dilaflow.solvers.record1d import saturation_fields
from plot_helpers import assert_texts_inside

T = np.linspace(0.0, 1.0, 5)


def dataset_1d(unsaturated=True, derived=True):
    """A bump of grains moving right over a sloping bed; its front dries out (h_f < 0,
    the water table sinks into the grains), its tail has fluid above (h_f > 0)."""
    x = np.linspace(0.0, 1.0, 41)
    tt, xx = np.meshgrid(T, x, indexing="ij")
    centre = 0.3 + 0.3 * tt
    h_m = 0.05 * np.clip(1 - ((xx - centre) / 0.2) ** 2, 0, None)
    phi = 0.58 + 0 * xx
    front = np.clip((xx - centre) / 0.2, 0, 1) * tt          # 0 .. 1 of the pores empty
    h_f = np.where(xx > centre, -(1 - phi) * h_m * front, 0.02 * (1 - xx))
    if not unsaturated:
        h_f = np.abs(h_f)
    b = 0.02 * x
    data = {"h_m": h_m, "h_f": h_f, "phi": phi, "v": 0.3 + 0 * xx, "u": 0.3 + 0 * xx,
            "u_f": 0 * xx, "p_e_base": -100 * tt * xx}
    if derived:
        s, eta = saturation_fields(h_m, h_f, phi, b)
        data.update(s=s, water_table=eta)
    ds = xr.Dataset({k: (("time", "x"), v) for k, v in data.items()},
                    coords={"time": T, "x": x}, attrs={"title": "front drying out"})
    ds["b"] = ("x", b)
    return annotate(ds)


def layers_axis(fig):
    return next(ax for ax in fig.axes if ax.get_title().startswith("layers"))


def lines(ax):
    return {ln.get_label(): ln.get_ydata() for ln in ax.lines}


def collection_with(ax, gid):
    return [c for c in ax.collections if c.get_gid() == gid]


def expected_table(ds, i):
    return np.where(ds.h_f.values[i] < 0, ds.water_table.values[i], np.nan)


def test_1d_layers_draw_the_water_table_of_the_dataset():
    ds = dataset_1d()
    fig = figure_for(ds)
    ax = layers_axis(fig)
    drawn = lines(ax)
    assert "water table in the grains" in ax.get_title()
    for i, t in enumerate(T):
        got = drawn[f"water table t={t:g}"]
        np.testing.assert_array_equal(got, expected_table(ds, i))
        inside = np.isfinite(got)
        top = ds.b.values + ds.h_m.values[i]
        assert (got[inside] <= top[inside]).all() and (got[inside] >= ds.b.values[inside]).all()
    assert np.isfinite(drawn[f"water table t={T[-1]:g}"]).sum() > 3
    assert_texts_inside(fig)


def test_1d_dry_part_shaded_apart_from_the_saturated_part():
    ds = dataset_1d()
    ax = layers_axis(figure_for(ds))
    dry, wet = collection_with(ax, "dry grains"), collection_with(ax, "saturated grains")
    assert len(dry) == 1 and len(wet) == 1 and not collection_with(ax, "grains")
    assert dry[0].get_facecolor()[0].tolist() != wet[0].get_facecolor()[0].tolist()
    b, last = ds.b.values, -1
    table, top = b + ds.s.values[last], b + ds.h_m.values[last]
    apart = top > table
    ys = np.concatenate([p.vertices[:, 1] for p in dry[0].get_paths()])
    np.testing.assert_allclose([ys.min(), ys.max()], [table[apart].min(), top[apart].max()])
    ys = np.concatenate([p.vertices[:, 1] for p in wet[0].get_paths()])
    np.testing.assert_allclose([ys.min(), ys.max()], [b.min(), table.max()])


def test_1d_saturated_run_has_no_water_table():
    ax = layers_axis(figure_for(dataset_1d(unsaturated=False)))
    assert not [k for k in lines(ax) if k.startswith("water table")]
    assert collection_with(ax, "grains") and not collection_with(ax, "dry grains")


def test_1d_file_without_s_gets_the_same_water_table():
    ds, bare = dataset_1d(), dataset_1d(derived=False)
    a, b = lines(layers_axis(figure_for(ds))), lines(layers_axis(figure_for(bare)))
    for t in T:
        np.testing.assert_allclose(b[f"water table t={t:g}"], a[f"water table t={t:g}"],
                                   rtol=1e-14)


def test_a_water_table_drawn_wrong_is_caught(monkeypatch):
    """The check above fails when the line is the free surface b + h_m + h_f instead."""
    monkeypatch.setattr(figures, "water_table_inside", lambda ds, i: np.where(
        ds.h_f.values[i] < 0, bed_of(ds) + ds.h_m.values[i] + ds.h_f.values[i],
        np.nan))
    with pytest.raises(AssertionError):
        test_1d_layers_draw_the_water_table_of_the_dataset()


def test_1d_movie_frames_draw_the_water_table():
    ds = dataset_1d()
    fig, draw = animation_frames(ds)
    ax = next(a for a in fig.axes if "water table" in lines(a))
    for i in (0, 2, 4):
        artists = draw(i)
        np.testing.assert_array_equal(lines(ax)["water table"], expected_table(ds, i))
        dry = collection_with(ax, "dry grains")
        assert len(dry) == 1 and dry[0] in artists
    assert_texts_inside(fig)


# --------------------------------------------------------------------------------- 2D
def dataset_2d(unsaturated=True):
    x, y = np.arange(20) + 0.5, np.arange(12) + 0.5
    X, Y = np.meshgrid(x, y)
    b = 0.05 * X + 0.02 * Y
    h_m = np.stack([np.clip(1 - ((X - 6 - 4 * t) ** 2 + (Y - 6) ** 2) / 16, 0, None)
                    for t in T])
    phi = 0.58 + 0 * h_m
    h_f = np.stack([np.where(X > 6 + 4 * t, -(1 - 0.58) * h * min(t + 0.2, 1.0), 0.1)
                    for t, h in zip(T, h_m)])
    if not unsaturated:
        h_f = np.abs(h_f)
    s, eta = saturation_fields(h_m, h_f, phi, b)
    dims = ("time", "y", "x")
    ds = xr.Dataset({"h_m": (dims, h_m), "h_f": (dims, h_f), "phi": (dims, phi),
                     "s": (dims, s), "water_table": (dims, eta), "b": (("y", "x"), b),
                     "h_m_max": (("y", "x"), h_m.max(axis=0))},
                    coords={"time": T, "x": x, "y": y}, attrs={"title": "drying front"})
    return annotate(ds)


def test_2d_water_table_depth_maps_show_the_dataset():
    ds = dataset_2d()
    fig = maps2d.water_table_maps(ds)
    images = {im.get_label(): im for ax in fig.axes for im in ax.get_images()
              if im.get_label().startswith("water_table_depth")}
    chosen = [float(t) for t in T[select_times(ds, None, maps2d.N_DEFAULT_TIMES)]]
    assert sorted(images) == sorted(f"water_table_depth t={t:g}" for t in chosen)
    for t in chosen:
        i = int(np.argmin(np.abs(T - t)))
        data = images[f"water_table_depth t={t:g}"].get_array()
        grains = ds.h_m.values[i] > dry_threshold(ds)
        np.testing.assert_array_equal(data.mask, ~grains)
        np.testing.assert_allclose(data.data[grains],
                                   (ds.h_m.values[i] - ds.s.values[i])[grains], rtol=0)
    last = images[f"water_table_depth t={T[-1]:g}"].get_array()
    assert last.max() > 0 and last.min() == 0          # dry tops and saturated columns
    assert_texts_inside(fig)


def test_2d_save_maps_adds_the_water_table_figure_only_when_unsaturated(tmp_path):
    paths = save_maps(dataset_2d(), tmp_path / "run.png")
    assert [p.name for p in paths] == ["run.png", "run_max.png", "run_water_table.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
    paths = save_maps(dataset_2d(unsaturated=False), tmp_path / "sat.png")
    assert [p.name for p in paths] == ["sat.png", "sat_max.png"]
    with pytest.raises(Exception, match="no unsaturated grain column"):
        maps2d.water_table_maps(dataset_2d(unsaturated=False))
