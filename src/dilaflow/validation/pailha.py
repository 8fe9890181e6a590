"""Uniform underwater avalanche, Pailha, Nicolas & Pouliquen (2008): the 0D cases.

The setup is data.PAILHA_SETUP (ambient fluid at rest: ``surface="horizontal"``); the
model/data conversions (v_surface = 1.5 v, k = b_visc eta_f / h_m0, the delay, the model
sampled at the data's times): docs/validation.md.
"""
from __future__ import annotations

import math

import numpy as np

from dilaflow.solvers import solver0d
from dilaflow.validation.constants import lab_params
from dilaflow.validation import data as D
from dilaflow.validation import metrics as M

DELAY_FRAC = 0.5        # delay = first time v_surface >= DELAY_FRAC * max over the window
EARLY_FRAC = 0.1        # early sign of p_e: mean over the first EARLY_FRAC of the window
H_F0 = 0.05             # fluid depth above the layer (m); irrelevant with a horizontal surface


def params(consts: dict):
    """Params of the Pailha layer with the calibrated constants ``consts``."""
    return lab_params(consts, D.PAILHA_SETUP, D.PAILHA_SETUP["h_m"])


def window(phi0: float) -> float:
    """Observation window (s): up to the last data sample of either series."""
    return float(max(D.pailha_velocity(phi0).x[-1], D.pailha_pressure(phi0).x[-1]))


EARLY_SAMPLES = 400     # output times spaced geometrically from 1e-6 of the window


def output_times(t_end: float, dt: float, early: bool = True) -> np.ndarray:
    """Every ``dt`` s and, if early, EARLY_SAMPLES times spaced geometrically from 1e-6
    t_end: the delay (first crossing of DELAY_FRAC max v, interpolated between samples) of
    a layer that accelerates within its first output interval is resolved too (the loose
    layers reach it in under a millisecond: at dt = 1 s their delay would read ~0.5 dt)."""
    uniform = np.linspace(0.0, t_end, int(round(t_end / dt)) + 1)
    return np.union1d(uniform, np.geomspace(1e-6 * t_end, t_end, EARLY_SAMPLES)) if early \
        else uniform


def run(phi0: float, consts: dict, *, dt: float = 1.0, early: bool = True, rtol=1e-7,
        atol=1e-11):
    """The 0D solution for one initial volume fraction at :func:`output_times`."""
    t_end = math.ceil(window(phi0))
    times = output_times(t_end, dt, early)
    init = dict(phi=phi0, h_m=D.PAILHA_SETUP["h_m"], h_f=H_F0, v=0.0, u=0.0, u_f=0.0)
    ds = solver0d.solve(params(consts), init, t_end=float(t_end), times=times,
                        surface="horizontal", rtol=rtol, atol=atol)
    ds.attrs.update(case=f"pailha2008_phi{round(phi0 * 1000):03d}", phi0=phi0)
    return ds


def early_sign(t, p, t_win: float) -> int:
    """Sign of the mean excess pressure over the first EARLY_FRAC of the window."""
    t = np.asarray(t)
    keep = t <= EARLY_FRAC * t_win
    if keep.sum() < 1:
        keep = np.arange(t.size) < 2
    return int(np.sign(np.mean(np.asarray(p)[keep])))


def compare(phi0: float, ds) -> dict:
    """Metrics of one case: RMS errors, delays, peak and early sign of p_e_base."""
    vd, pd = D.pailha_velocity(phi0), D.pailha_pressure(phi0)
    t = ds.time.values
    vm, pm = ds.v_surface.values, ds.p_e_base.values
    tw = window(phi0)
    _, p_dp = M.signed_peak(pd.x, pd.y)
    # the model's pressure on the data's abscissae: its peak and early sign are taken on
    # the sampling of the measurement (a sub-millisecond transient of the model at the
    # release is not a peak the gauge could record)
    p_on = np.interp(pd.x, t, pm)
    _, p_mp = M.signed_peak(pd.x, p_on, t_max=tw)
    tv = float(vd.x[-1])                     # the velocity record's own window
    d_data = M.delay_time(vd.x, vd.y, DELAY_FRAC, t_max=tv)
    d_model = M.delay_time(t, vm, DELAY_FRAC, t_max=tv)
    return dict(
        phi0=phi0, rms_v=M.rms_error(vd.x, vd.y, t, vm), vmax_data=float(vd.y.max()),
        rms_p=M.rms_error(pd.x, pd.y, t, pm), pmax_data=float(np.abs(pd.y).max()),
        delay_data=d_data, delay_model=d_model,
        delay_ratio=d_model / d_data if d_data > 0 else math.nan, peak_p_data=p_dp,
        peak_p_model=p_mp, peak_p_err=p_mp - p_dp, peak_p_err_pct=M.rel_error(p_mp, p_dp),
        sign_data=early_sign(pd.x, pd.y, tw), sign_model=early_sign(pd.x, p_on, tw),
    )


def objective(phi0: float, ds) -> float:
    """Calibration objective: RMS(v)/max v_data + RMS(p)/max |p_data| (dimensionless)."""
    r = compare(phi0, ds)
    return r["rms_v"] / r["vmax_data"] + r["rms_p"] / r["pmax_data"]


def figure(phi0: float, ds, path, role: str):
    """Data points over model curves: surface velocity and basal excess pressure."""
    from dilaflow.plot.canvas import new_figure, save_figure
    from dilaflow.validation.report import pressure_panel
    vd, pd = D.pailha_velocity(phi0), D.pailha_pressure(phi0)
    fig = new_figure(10.0, 3.8)
    ax = fig.subplots(1, 2)
    t = ds.time.values
    ax[0].plot(vd.x, vd.y * 1e3, "o", ms=4, label="Pailha et al. 2008")
    ax[0].plot(t, ds.v_surface.values * 1e3, "-", label="dilaflow 0D (1.5 v)")
    ax[0].set(xlabel="t (s)", ylabel="surface velocity (mm/s)")
    ax[0].legend(fontsize=8)
    pressure_panel(ax[1], pd, t, ds.p_e_base.values, "model")
    fig.suptitle(f"Pailha 2008, phi0 = {phi0:.3f} ({role})")
    return save_figure(fig, path)


def delay_figure(rows: list[dict], path):
    """Delay before acceleration against phi0, data vs model."""
    from dilaflow.plot.canvas import new_figure, save_figure
    fig = new_figure(5.5, 3.8)
    ax = fig.subplots()
    phi = [r["phi0"] for r in rows]
    ax.semilogy(phi, [r["delay_data"] for r in rows], "o", label="data")
    ax.semilogy(phi, [r["delay_model"] for r in rows], "s-", mfc="none", label="model")
    ax.set(xlabel="phi0", ylabel=f"delay to {DELAY_FRAC:g} max v_surface (s)")
    ax.legend()
    return save_figure(fig, path)
