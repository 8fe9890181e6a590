"""Figures from saved datasets: panels hold the dataset's data; files are valid PNG/GIF."""
import numpy as np
import pytest
import xarray as xr
from PIL import Image

from dilaflow.cli import main
from dilaflow.errors import DilaflowError
from dilaflow.io.output import annotate, write_netcdf
from dilaflow.plot.figures import animate, figure_for, save_figure, select_times

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def dataset_0d() -> xr.Dataset:
    t = np.linspace(0.0, 2.0, 21)
    data = {"v": 0.1 * t, "u": 0.09 * t, "u_f": 0.01 * t, "p_e_base": -3 * t,
            "p_s_base": 40 - t, "phi": 0.56 - 0.001 * t, "energy": 14 - t, "dissipation": -t,
            "h_m": np.full_like(t, 5e-3)}
    return annotate(xr.Dataset({k: ("time", v) for k, v in data.items()},
                               coords={"time": t}, attrs={"title": "uniform layer"}))


def dataset_1d(nt: int = 6, nx: int = 30) -> xr.Dataset:
    t, x = np.linspace(0.0, 1.0, nt), np.linspace(0.0, 1.0, nx)
    tt, xx = np.meshgrid(t, x, indexing="ij")
    fields = {"h_m": 0.05 * np.exp(-((xx - 0.2 - 0.5 * tt) / 0.1) ** 2), "h_f": 0.1 + 0 * xx,
              "phi": 0.55 + 0.01 * tt, "v": tt * xx, "u": 0.9 * tt * xx, "u_f": 0 * xx,
              "p_e_base": -tt * xx}
    ds = xr.Dataset({k: (("time", "x"), v) for k, v in fields.items()},
                    coords={"time": t, "x": x})
    ds["b"] = ("x", 0.01 * x)
    return annotate(ds)


def lines_by_label(ax) -> dict:
    return {line.get_label(): line for line in ax.lines}


def test_0d_figure_has_four_panels_with_the_dataset_series():
    ds = dataset_0d()
    fig = figure_for(ds)
    axes = {ax.get_title(): ax for ax in fig.axes if ax.get_title()}
    assert set(axes) == {"velocities", "basal pressures", "solid volume fraction", "energy"}
    velocity = lines_by_label(axes["velocities"])
    assert set(velocity) == {"v", "u", "u_f"}
    np.testing.assert_array_equal(velocity["u"].get_ydata(), ds["u"].values)
    np.testing.assert_array_equal(velocity["u"].get_xdata(), ds["time"].values)
    np.testing.assert_array_equal(lines_by_label(axes["basal pressures"])["p_s_base"]
                                  .get_ydata(), ds["p_s_base"].values)
    twin = [ax for ax in fig.axes if not ax.get_title()]
    np.testing.assert_array_equal(twin[0].lines[0].get_ydata(), ds["dissipation"].values)


def test_1d_profiles_show_layers_over_the_bed_at_the_chosen_times():
    ds = dataset_1d()
    fig = figure_for(ds, times=[0.0, 0.55])
    layers = lines_by_label(fig.axes[0])
    b = ds["b"].values
    np.testing.assert_allclose(layers["b"].get_ydata(), b)
    np.testing.assert_allclose(layers["b+h_m t=0.6"].get_ydata(), b + ds["h_m"].values[3])
    np.testing.assert_allclose(layers["eta t=0"].get_ydata(),
                               b + ds["h_m"].values[0] + ds["h_f"].values[0])
    assert {"v t=0.6", "u t=0.6", "u_f t=0.6"} <= set(lines_by_label(fig.axes[2]))
    mesh = fig.axes[4].collections[0]
    np.testing.assert_allclose(np.asarray(mesh.get_array()).ravel(), ds["h_m"].values.ravel())
    assert fig.axes[4].get_title() == "x-t diagram of h_m"


def test_select_times_defaults_and_nearest():
    ds = dataset_1d(nt=11)
    assert list(select_times(ds)) == [0, 2, 5, 8, 10]
    assert list(select_times(ds, [0.31, 1.0])) == [3, 10]
    with pytest.raises(DilaflowError, match=r"--times 2: outside the saved times \[0, 1\]"):
        select_times(ds, [2.0])


def test_saved_figure_is_a_nonempty_png(tmp_path):
    path = save_figure(figure_for(dataset_0d()), tmp_path / "fig.png")
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 10_000
    assert Image.open(path).size[0] > 500


def test_animate_writes_one_gif_frame_per_saved_time(tmp_path):
    path = animate(dataset_1d(nt=4), tmp_path / "movie.gif", fps=5)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames == 4


def test_animate_refuses_0d_outputs_and_unknown_formats(tmp_path):
    with pytest.raises(DilaflowError, match="needs a 1D output"):
        animate(dataset_0d(), tmp_path / "m.gif")
    with pytest.raises(DilaflowError, match="must be .gif or .mp4"):
        animate(dataset_1d(), tmp_path / "m.avi")
    assert list(tmp_path.iterdir()) == []


def test_cli_plot_writes_png_next_to_the_output(tmp_path, capsys):
    nc = write_netcdf(dataset_1d(), tmp_path / "run.nc")
    assert main(["plot", str(nc), "--times", "0,1"]) == 0
    assert (tmp_path / "run.png").read_bytes()[:8] == PNG_MAGIC
    assert capsys.readouterr().out.strip() == f"wrote {tmp_path / 'run.png'}"


def test_cli_plot_errors_exit_2(tmp_path, capsys):
    nc = write_netcdf(dataset_0d(), tmp_path / "run0.nc")
    assert main(["plot", str(nc), "--times", "1"]) == 2
    assert main(["plot", str(tmp_path / "missing.nc")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("error: --times applies to 1D and 2D outputs only")
    assert err[1] == f"error: {tmp_path / 'missing.nc'}: no such output file"
    assert not (tmp_path / "run0.png").exists()
