"""The 0D figure of an unsaturated layer draws the water table inside the grain column."""
import numpy as np
import xarray as xr

from dilaflow.plot.figures import plot_0d


def series(h_f, h_m=0.05):
    t = np.linspace(0.0, 1.0, 11)
    h_f = np.asarray(h_f, float) * np.ones_like(t)
    s = np.where(h_f < 0, h_m + h_f / 0.4, h_m)
    data = {"h_m": np.full_like(t, h_m), "h_f": h_f, "s": s,
            "water_table": np.where(h_f < 0, s, h_m + h_f), "v": t, "u": t,
            "phi": 0.6 - 0.01 * t, "p_e_base": -100 * t, "p_s_base": 400 + t,
            "energy": 10 - t, "dissipation": -np.ones_like(t)}
    return xr.Dataset({k: ("time", v) for k, v in data.items()}, coords={"time": t},
                      attrs={"title": "layer"})


def titles(fig):
    return [ax.get_title() for ax in fig.axes]


def test_water_table_panel_when_the_column_is_unsaturated():
    ds = series(np.linspace(0.0, -0.004, 11))
    fig = plot_0d(ds)
    assert "grain column and water table" in titles(fig)
    ax = fig.axes[titles(fig).index("grain column and water table")]
    lines = {ln.get_label(): ln.get_ydata() for ln in ax.lines}
    np.testing.assert_array_equal(lines["water_table"], ds.water_table.values)
    assert np.all(lines["water_table"][1:] < lines["h_m"][1:])     # inside the grains


def test_no_water_table_panel_for_a_still_deep_fluid_surface():
    fig = plot_0d(series(0.05))                                     # saturated, constant
    assert "grain column and water table" not in titles(fig)
