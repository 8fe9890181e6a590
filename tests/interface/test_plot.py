"""Figures from saved datasets (0D, 1D): the panels hold the dataset's data, only for the
quantities the run has, dry cells masked, every text inside the frame; files are valid PNG/GIF."""
import numpy as np
import pytest
import xarray as xr
from PIL import Image

from dilaflow.cli import main
from dilaflow.errors import DilaflowError
from dilaflow.io.output import write_netcdf
from dilaflow.io.variables import annotate
from dilaflow.plot.dataset import DRY_DEFAULT, select_times
from dilaflow.plot.figures import figure_for, save_figure
from dilaflow.plot.movie1d import animate, animation_frames
from plot_helpers import LONG_TITLE, assert_texts_inside

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def dataset_0d() -> xr.Dataset:
    t = np.linspace(0.0, 2.0, 21)
    data = {"v": 0.1 * t, "u": 0.09 * t, "u_f": 0.01 * t, "p_e_base": -3 * t,
            "p_s_base": 40 - t, "phi": 0.56 - 0.001 * t, "energy": 14 - t, "dissipation": -t,
            "h_m": np.full_like(t, 5e-3)}
    return annotate(xr.Dataset({k: ("time", v) for k, v in data.items()},
                               coords={"time": t}, attrs={"title": "uniform layer"}))


def dataset_1d(nt: int = 6, nx: int = 30, h_f: float = 0.1) -> xr.Dataset:
    """A bump of mixture moving right (dry bed ahead and behind), under h_f of fluid."""
    t, x = np.linspace(0.0, 1.0, nt), np.linspace(0.0, 1.0, nx)
    tt, xx = np.meshgrid(t, x, indexing="ij")
    h_m = 0.05 * np.clip(1 - ((xx - 0.2 - 0.5 * tt) / 0.15) ** 2, 0, None)
    fields = {"h_m": h_m, "h_f": h_f + 0 * xx, "phi": 0.55 + 0.01 * tt + 0.01 * xx,
              "v": tt * xx, "u": 0.9 * tt * xx, "u_f": 0.1 * tt * (1 - xx),
              "p_e_base": -tt * xx}
    ds = xr.Dataset({k: (("time", "x"), v) for k, v in fields.items()},
                    coords={"time": t, "x": x}, attrs={"title": "bump"})
    ds["b"] = ("x", 0.01 * x)
    return annotate(ds)


def dataset_pure_fluid(nt: int = 5, nx: int = 40) -> xr.Dataset:
    """A dam break of fluid alone: h_m, phi, v, u, p_e_base are 0 everywhere (as the solver
    writes them for a phi = 0 run)."""
    t, x = np.linspace(0.0, 2.0, nt), np.linspace(-10.0, 10.0, nx)
    tt, xx = np.meshgrid(t, x, indexing="ij")
    h_f = np.where(xx < 2 * tt, 1.0 - 0.3 * np.clip(xx + 2 * tt, 0, None) / (1 + 4 * tt),
                   0.25)
    zero = 0 * xx
    fields = {"h_m": zero, "h_f": h_f, "phi": zero, "v": zero, "u": zero,
              "u_f": np.where(xx < 2 * tt, 1.5 * tt, 0.0) + 0.01 * xx * tt, "p_e_base": zero}
    ds = xr.Dataset({k: (("time", "x"), v) for k, v in fields.items()},
                    coords={"time": t, "x": x}, attrs={"title": "dam break, fluid alone"})
    ds["b"] = ("x", 0 * x)
    return annotate(ds)


def lines_by_label(ax) -> dict:
    return {line.get_label(): line for line in ax.lines}


def axes_by_title(fig) -> dict:
    return {ax.get_title(): ax for ax in fig.axes if ax.get_title()}


# ---------------------------------------------------------------------------- 0D
def test_0d_figure_has_four_panels_with_the_dataset_series():
    ds = dataset_0d()
    fig = figure_for(ds)
    axes = axes_by_title(fig)
    assert set(axes) == {"velocities", "basal pressures", "solid volume fraction", "energy"}
    velocity = lines_by_label(axes["velocities"])
    assert set(velocity) == {"v", "u", "u_f"}
    np.testing.assert_array_equal(velocity["u"].get_ydata(), ds["u"].values)
    np.testing.assert_array_equal(velocity["u"].get_xdata(), ds["time"].values)
    np.testing.assert_array_equal(lines_by_label(axes["basal pressures"])["p_s_base"]
                                  .get_ydata(), ds["p_s_base"].values)
    twin = [ax for ax in fig.axes if not ax.get_title()]
    np.testing.assert_array_equal(twin[0].lines[0].get_ydata(), ds["dissipation"].values)


def test_0d_panels_only_for_the_series_in_the_file():
    ds = dataset_0d().drop_vars(["p_e_base", "p_s_base"])
    ds["u_f"][:] = np.nan                                     # a series the run did not fill
    fig = figure_for(ds)
    axes = axes_by_title(fig)
    assert set(axes) == {"velocities", "solid volume fraction", "energy"}
    assert set(lines_by_label(axes["velocities"])) == {"v", "u"}
    for ax in axes.values():                                  # every panel has data
        assert ax.lines and all(np.isfinite(ln.get_ydata()).any() for ln in ax.lines)
    # the panel above the empty slot of the 2 x 2 grid keeps its time axis
    assert axes["solid volume fraction"].get_xlabel() == "time [s]"
    assert axes["energy"].get_xlabel() == "time [s]"
    assert axes["velocities"].get_xlabel() == ""             # the energy panel is below it
    fig.canvas.draw()
    assert [t.get_text() for t in axes["solid volume fraction"].get_xticklabels()
            if t.get_visible() and t.get_text()]


def test_0d_long_title_is_wrapped_inside_the_figure():
    ds = dataset_0d()
    ds.attrs["title"] = LONG_TITLE
    fig = figure_for(ds)
    assert "\n" in fig._suptitle.get_text()
    assert fig._suptitle.get_text().replace("\n", " ") == LONG_TITLE
    assert_texts_inside(fig)


# ---------------------------------------------------------------------------- 1D
def test_1d_profiles_show_layers_over_the_bed_at_the_chosen_times():
    ds = dataset_1d()
    fig = figure_for(ds, times=[0.0, 0.55])
    axes = axes_by_title(fig)
    layers = lines_by_label(axes["layers: mixture top (-) and free surface (--)"])
    b = ds["b"].values
    np.testing.assert_allclose(layers["b"].get_ydata(), b)
    np.testing.assert_allclose(layers["b+h_m t=0.6"].get_ydata(), b + ds["h_m"].values[3])
    np.testing.assert_allclose(layers["eta t=0"].get_ydata(),
                               b + ds["h_m"].values[0] + ds["h_f"].values[0])
    velocities = next(ax for t, ax in axes.items() if t.startswith("velocities"))
    assert {"v t=0.6", "u t=0.6", "u_f t=0.6"} <= set(lines_by_label(velocities))
    xt = axes["x-t diagram of h_m (dry: blank)"]
    mesh = xt.collections[0]
    h_m = ds["h_m"].values
    np.testing.assert_array_equal(np.ma.getmaskarray(mesh.get_array()).ravel(),
                                  (h_m <= DRY_DEFAULT).ravel())
    np.testing.assert_allclose(np.ma.compressed(mesh.get_array()), h_m[h_m > DRY_DEFAULT])


def test_1d_dry_cells_are_gaps_in_phi_velocity_and_pressure():
    ds = dataset_1d()
    fig = figure_for(ds, times=[0.4])
    axes = axes_by_title(fig)
    dry = ds["h_m"].values[2] <= DRY_DEFAULT                   # t = 0.4
    assert dry.any() and (~dry).any()
    phi = lines_by_label(axes["solid volume fraction (dry bed blank)"])["phi t=0.4"]
    velocities = lines_by_label(next(ax for t, ax in axes.items()
                                     if t.startswith("velocities")))
    pressure = lines_by_label(axes["excess pore pressure at the bed"])["p_e_base t=0.4"]
    for line, name in ((phi, "phi"), (velocities["v t=0.4"], "v"),
                       (velocities["u t=0.4"], "u"), (pressure, "p_e_base")):
        y = np.asarray(line.get_ydata(), float)
        np.testing.assert_array_equal(np.isnan(y), dry, err_msg=name)
        np.testing.assert_allclose(y[~dry], ds[name].values[2][~dry])
    # u_f belongs to the upper fluid layer, wet everywhere here: no gap
    assert np.isfinite(velocities["u_f t=0.4"].get_ydata()).all()


def test_pure_fluid_1d_run_has_no_empty_grain_panels():
    ds = dataset_pure_fluid()
    fig = figure_for(ds)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles == ["layers: free surface (--)", "velocities (u_f :)",
                      "x-t diagram of h_f (dry: blank)"]
    for ax in fig.axes:
        for line in ax.lines:                                 # no line that is all NaN
            assert np.isfinite(np.asarray(line.get_ydata(), float)).any(), line.get_label()
    layers, velocities, xt = (axes_by_title(fig)[t] for t in titles)
    assert not [ln for ln in layers.lines if ln.get_label().startswith("b+h_m")]
    assert {ln.get_label().split()[0] for ln in velocities.lines} == {"u_f"}
    mesh = np.ma.masked_invalid(xt.collections[0].get_array())
    assert mesh.count() > 0 and np.ptp(mesh.compressed()) > 0     # not a constant image


def collapse_dataset() -> xr.Dataset:
    """A 5 cm collapse under 0.3 m of fluid: the free surface is far above the mixture."""
    ds = dataset_1d(h_f=0.3)
    ds["h_f"] = (ds["h_f"] - ds["h_m"] + 0.002 * ds["x"] * ds["time"]).transpose("time", "x")
    return ds


def test_1d_layers_panel_is_scaled_to_the_mixture_with_the_free_surface_apart():
    ds = collapse_dataset()
    fig = figure_for(ds)
    axes = axes_by_title(fig)
    layers = axes["layers: mixture top (-)"]
    surface = next(ax for t, ax in axes.items() if t.startswith("free surface"))
    top = (ds["b"] + ds["h_m"]).values.max()
    eta = (ds["b"] + ds["h_m"] + ds["h_f"]).transpose("time", "x").values
    lo, hi = layers.get_ylim()
    assert top <= hi < top + 0.2 * top and lo <= 0.0            # the mixture fills the panel
    assert not [ln for ln in layers.lines if ln.get_label().startswith("eta")]
    eta_lines = lines_by_label(surface)
    assert len(eta_lines) == 5
    np.testing.assert_allclose(eta_lines["eta t=1"].get_ydata(), eta[-1])
    s_lo, s_hi = surface.get_ylim()
    assert s_lo <= eta.min() and eta.max() <= s_hi and s_lo > hi  # its own scale, above
    assert fig.axes.index(surface) < fig.axes.index(layers)


def test_a_field_constant_over_the_run_is_a_note_not_a_panel():
    ds = dataset_1d()
    ds["phi"][:] = 0.6
    ds["p_e_base"][:] = 0.0                                   # a dry granular run
    fig = figure_for(ds)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert not [t for t in titles if "solid volume fraction" in t or "pore" in t]
    (note,) = [t for ax in fig.axes for t in ax.texts if t.get_gid() == "constants"]
    assert note.get_text() == "phi = 0.6 throughout; p_e_base = 0 throughout"


def test_1d_long_title_and_every_label_inside_the_figure():
    ds = collapse_dataset()
    ds.attrs["title"] = LONG_TITLE
    assert_texts_inside(figure_for(ds))


def test_select_times_defaults_and_nearest():
    ds = dataset_1d(nt=11)
    assert list(select_times(ds)) == [0, 2, 5, 8, 10]
    assert list(select_times(ds, [0.31, 1.0])) == [3, 10]
    with pytest.raises(DilaflowError, match=r"--times 2: outside the saved times \[0, 1\]"):
        select_times(ds, [2.0])


# ------------------------------------------------------------------------ movies
def test_movie_frame_title_and_time_stamp_are_inside_the_frame():
    ds = collapse_dataset()
    ds.attrs["title"] = LONG_TITLE
    fig, draw = animation_frames(ds)
    draw(3)
    (stamp,) = [t for ax in fig.axes for t in ax.texts if t.get_gid() == "time"]
    assert stamp.get_text() == "t = 0.6 s"
    assert stamp.axes is fig.axes[0]                           # inside the top panel
    assert_texts_inside(fig)
    renderer = fig.canvas.get_renderer()
    assert stamp.axes.bbox.contains(*stamp.get_window_extent(renderer).p0)
    assert stamp.axes.bbox.contains(*stamp.get_window_extent(renderer).p1)


def test_movie_frames_mask_the_dry_bed_and_skip_missing_quantities():
    ds = dataset_1d()
    fig, draw = animation_frames(ds)
    draw(2)
    lines = {ln.get_label(): ln for ax in fig.axes for ln in ax.lines}
    dry = ds["h_m"].values[2] <= DRY_DEFAULT
    for name in ("phi", "v", "u"):
        np.testing.assert_array_equal(np.isnan(lines[name].get_ydata()), dry)
    fig, draw = animation_frames(dataset_pure_fluid())
    draw(1)
    labels = {ln.get_label() for ax in fig.axes for ln in ax.lines}
    assert labels == {"eta", "u_f"} and len(fig.axes) == 2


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


# ------------------------------------------------------------------------- files
def test_saved_figure_is_a_nonempty_png(tmp_path):
    path = save_figure(figure_for(dataset_0d()), tmp_path / "fig.png")
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 10_000
    assert Image.open(path).size[0] > 500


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
