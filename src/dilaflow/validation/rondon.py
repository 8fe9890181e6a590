"""Granular column collapse in a viscous fluid, Rondon, Pouliquen & Aussillous (2011): 1D.

The setup is data.RONDON_SETUP, RONDON_CASES; the choices not in the data (the constants
below, k = b_visc eta_f / H0): docs/validation.md, "Rondon set-up choices".
"""
from __future__ import annotations

import math

import numpy as np

from dilaflow.case.fields1d import centres
from dilaflow.validation.constants import lab_params
from dilaflow.validation import data as D
from dilaflow.validation import metrics as M

ETA0 = 0.20          # m, free-surface level of the fluid above the bed
X_MAX = 0.40         # m, tank length in the model (loose runout 0.21 m)
X_PROBE = 0.03       # m, where the basal excess pressure is read (middle of the column)
FRONT_H = 1e-3       # m, front = last x where h_m > FRONT_H
EARLY_T = 3.0        # s, "first seconds" for the sign of p_e_base
T_END = dict(loose=20.0, dense=60.0)
T_END_QUICK = dict(loose=6.0, dense=12.0)
NX = 400             # full resolution: dx = 1 mm
NX_QUICK = 200       # --quick: dx = 2 mm


def params(kind: str, consts: dict):
    """Params of the Rondon case ``kind`` with the calibrated constants held fixed."""
    return lab_params(consts, D.RONDON_SETUP, D.RONDON_CASES[kind]["H0"], h_dry=1e-6)


def initial_fields(kind: str, nx: int):
    """Cell centres, flat bed and the initial fields: column [0, L0) x [0, H0] at phi0."""
    case = D.RONDON_CASES[kind]
    x = centres(0.0, X_MAX, nx)
    col = x < D.RONDON_SETUP["L0"]
    h_m = np.where(col, case["H0"], 0.0)
    zero = np.zeros(nx)
    fields = dict(phi=np.full(nx, case["phi0"]), h_m=h_m, h_f=ETA0 - h_m,
                  v=zero.copy(), u=zero.copy(), u_f=zero.copy())
    return x, np.zeros(nx), fields


def output_times(kind: str, t_end: float) -> np.ndarray:
    """Every 0.1 s, plus the profile times of the data (within t_end)."""
    base = np.round(np.arange(0.0, t_end + 1e-9, 0.1), 10)
    snaps = [p.time for p in D.rondon_profiles(kind) if p.time <= t_end]
    return np.unique(np.concatenate([base, snaps, [t_end]]))


def run(kind: str, consts: dict, *, quick: bool = False, progress=None):
    """The 1D solution of one Rondon case (solver1d contract, docs/architecture.md), at the
    case-file defaults of cfl, order, splitting and the source step's coupled passes (the
    grains dilate: the lagged splitting)."""
    from dilaflow.case.validate import DEFAULT_SOURCE_PASSES
    from dilaflow.solvers import solver1d
    from dilaflow.solvers.defaults import DEFAULT_CFL, DEFAULT_ORDER, DEFAULT_SPLITTING_DILATING
    nx = NX_QUICK if quick else NX
    t_end = (T_END_QUICK if quick else T_END)[kind]
    x, b, fields = initial_fields(kind, nx)
    ds = solver1d.solve(params(kind, consts), x, b, fields, bc=solver1d.WALLS,
                        t_end=t_end, times=output_times(kind, t_end), cfl=DEFAULT_CFL[1],
                        order=DEFAULT_ORDER, progress=progress,
                        shear_passes=DEFAULT_SOURCE_PASSES, splitting=DEFAULT_SPLITTING_DILATING)
    ds.attrs.update(case=f"rondon2011_{kind}", nx=nx, eta0=ETA0, x_probe=X_PROBE)
    return ds


def model_front(ds) -> tuple[np.ndarray, np.ndarray]:
    """(t, front position) of the model, m."""
    x = ds.x.values
    h = ds.h_m.values
    return ds.time.values, np.array([M.front_position(x, hk, FRONT_H) for hk in h])


def model_probe(ds) -> tuple[np.ndarray, np.ndarray]:
    """(t, p_e_base at X_PROBE), Pa."""
    return ds.time.values, ds.p_e_base.sel(x=X_PROBE, method="nearest").values


def _nearest(ds, t):
    i = int(np.argmin(np.abs(ds.time.values - t)))
    return i, float(ds.time.values[i])


def compare(kind: str, ds) -> dict:
    """Front, runout, profiles and pressure metrics of one case."""
    L0 = D.RONDON_SETUP["L0"]
    fd, pd = D.rondon_front(kind), D.rondon_pressure(kind)
    tm, xf = model_front(ds)
    tp, pm = model_probe(ds)
    t_last = float(fd.x[-1])
    xf_last_model = float(np.interp(t_last, tm, xf)) if t_last <= tm[-1] else math.nan
    run_d, run_m = float(fd.y[-1]) - L0, float(xf[-1]) - L0
    _, p_dp = M.signed_peak(pd.x, pd.y)
    _, p_mp = M.signed_peak(tp, pm)
    early = tp <= EARLY_T
    foot = ds.p_e_base.values[:, ds.x.values < L0]          # under the initial column
    k_f = np.unravel_index(int(np.argmax(np.abs(foot))), foot.shape)
    fe = foot[early]
    early_foot = float(fe.flat[int(np.argmax(np.abs(fe)))]) if fe.size else math.nan
    prof = {}
    for p in D.rondon_profiles(kind):
        if p.time <= tm[-1] + 1e-9:
            i, _ = _nearest(ds, p.time)
            prof[p.time] = M.profile_rms(p.x, p.y, ds.x.values, ds.h_m.values[i])
    return dict(
        kind=kind, t_end=float(tm[-1]), nx=int(ds.x.size),
        front_rms=M.rms_error(fd.x, fd.y, tm, xf),
        front_last_data=float(fd.y[-1]), front_last_model=xf_last_model,
        front_last_err=xf_last_model - float(fd.y[-1]),
        front_last_err_pct=M.rel_error(xf_last_model, float(fd.y[-1])),
        runout_data=run_d, runout_model=run_m, runout_err=run_m - run_d,
        runout_err_pct=M.rel_error(run_m, run_d),
        peak_p_data=p_dp, peak_p_model=p_mp,
        peak_p_err=p_mp - p_dp, peak_p_err_pct=M.rel_error(p_mp, p_dp),
        rms_p=M.rms_error(pd.x, pd.y, tp, pm),
        peak_p_footprint=float(foot[k_f]), t_peak_p_footprint=float(tp[k_f[0]]),
        x_peak_p_footprint=float(ds.x.values[k_f[1]]), early_p_footprint=early_foot,
        early_p_mean=float(np.mean(pm[early])) if early.any() else math.nan,
        profile_rms=prof,
    )


def figure(kind: str, ds, path):
    """Front, free-surface profiles and basal excess pressure: data points over model lines."""
    from dilaflow.plot.canvas import new_figure, save_figure
    from dilaflow.validation.report import pressure_panel
    fig = new_figure(14.0, 4.0)
    ax = fig.subplots(1, 3)
    fd, pd = D.rondon_front(kind), D.rondon_pressure(kind)
    tm, xf = model_front(ds)
    ax[0].plot(fd.x, fd.y * 100, "o", ms=4, label="Rondon et al. 2011")
    ax[0].plot(tm, xf * 100, "-", label=f"dilaflow 1D (h_m > {FRONT_H * 1e3:g} mm)")
    ax[0].set(xlabel="t (s)", ylabel="front position (cm)", xlim=(0, max(fd.x[-1], 1) * 1.3))
    ax[0].legend(fontsize=8)
    for k, p in enumerate(D.rondon_profiles(kind)):
        if p.time > tm[-1] + 1e-9:
            continue
        col = f"C{k}"
        i, ti = _nearest(ds, p.time)
        ax[1].plot(p.x * 100, p.y * 100, "o", ms=3, color=col)
        ax[1].plot(ds.x.values * 100, ds.h_m.values[i] * 100, "-", color=col,
                      label=f"t = {ti:g} s")
    ax[1].plot(ds.x.values * 100, ds.h_m.values[0] * 100, "k:", lw=1, label="t = 0")
    ax[1].set(xlabel="x (cm)", ylabel="h_m (cm)", xlim=(0, 30))
    ax[1].legend(fontsize=7)
    tp, pm = model_probe(ds)
    pressure_panel(ax[2], pd, tp, pm, f"model, x = {X_PROBE * 100:g} cm")
    fig.suptitle(f"Rondon 2011 {kind} column (prediction)")
    return save_figure(fig, path)
