"""Grid set-up, run record, checkpoints and the output dataset of the 1D solver.

Everything that must survive a restart lives in one dict of numpy arrays (``RunRecord``), so
a checkpoint is ``np.savez`` of that dict and a restart continues bit-identically. The
checkpoint helpers (fingerprint of the settings, save, load) serve the 2D solver too.
"""
from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np
import xarray as xr

from dilaflow.numerics.ghosts import BC_CODES, fill_scalar, fill_state
from dilaflow.numerics.state import ROW_HF, ROW_M, ROW_N
from dilaflow.errors import DilaflowError
from dilaflow.io.output import atomic_write
from dilaflow.io.variables import annotate

NG = 2
FIELD_NAMES = ("h_m", "h_f", "phi", "v", "u", "u_f", "p_e_base", "p_s_base", "Phi",
               "tan_delta_eff")
SERIES_NAMES = ("energy", "dissipation", "solid_volume", "fluid_volume", "energy_dissipated")
MAX_NAMES = ("h_m_max", "h_f_max", "speed_max", "p_e_base_max", "p_e_base_min",
             "arrival_time")
DIAG_ROWS = {"p_e_base": 1, "p_s_base": 2, "Phi": 0, "tan_delta_eff": 3}
FP_PREFIX = "fp_"     # checkpoint entries of the settings fingerprint
# settings that checkpoints of earlier versions did not store, and the value they ran with
FP_ABSENT = {"source_passes": np.asarray(1), "splitting": np.asarray("lie")}
DT_FLOOR = 1e-5       # a CFL time step below DT_FLOOR x cell / sqrt(g' H0): blown up


class Grid:
    """Uniform grid with NG ghost cells per side; bt = b - x tan(theta) (the bed that carries
    the downslope gravity), ghosts filled by the boundary conditions (docs/numerics.md §6)."""

    def __init__(self, P, x, b, bc):
        x = np.asarray(x, dtype=float)
        if x.ndim != 1 or x.size < 4:
            raise ValueError(f"x: need a 1D array of at least 4 cell centres, got {x.shape}")
        dx = np.diff(x)
        if not np.allclose(dx, dx[0], rtol=1e-9, atol=0.0) or dx[0] <= 0.0:
            raise ValueError("x: cell centres must be uniform and increasing")
        self.nx, self.dx, self.x = x.size, float(dx[0]), x
        self.N = self.nx + 2 * NG
        self.bc = tuple(bc)
        codes = [BC_CODES.get(s) for s in self.bc]
        if None in codes or (("periodic" in self.bc) and self.bc[0] != self.bc[1]):
            raise ValueError(f"bc={bc!r}: each side 'wall'|'outflow'|'periodic' "
                             "(periodic on both sides)")
        self.bcL, self.bcR = codes
        self.xg = x[0] + self.dx * (np.arange(self.N) - NG)
        self.b = self._ghosted(np.asarray(b, dtype=float))
        self.bt = self._bed_tilde(P)

    def _ghosted(self, a):
        out = np.zeros(self.N)
        out[NG:-NG] = a
        fill_scalar(out, NG, self.bcL, self.bcR)
        return out

    def _bed_tilde(self, P):
        """Wall: mirror of b~ (a lake at rest is mirrored exactly); outflow, periodic: the
        ghost's b minus x_ghost tan(theta) (the plane continues)."""
        bt = self.b - self.xg * math.tan(P.theta)
        mirror = self._ghosted(bt[NG:-NG])
        for side, code in ((slice(0, NG), self.bcL), (slice(-NG, None), self.bcR)):
            if code == BC_CODES["wall"]:
                bt[side] = mirror[side]
        return bt

    def fill(self, U, rest=None):
        fill_state(U, NG, self.bcL, self.bcR)
        if rest is not None:
            fill_scalar(rest, NG, self.bcL, self.bcR)


def checked_fields(fields, names, shape) -> dict:
    """The named fields as float arrays of ``shape``; ValueError unless h_m >= 0, phi in
    [0, 1] where h_m > 0 and h_f >= -(1 - phi) h_m (h_f < 0: an unsaturated column, whose
    pore fluid n_a = (1 - phi) h_m + h_f is >= 0, docs/model.md §11; shared by the 1D and
    2D solvers)."""
    f = {k: np.broadcast_to(np.asarray(fields[k], dtype=float), shape) for k in names}
    if np.any(f["h_m"] < 0):
        raise ValueError(f"fields: h_m = {f['h_m'].min():g} m; allowed: h_m >= 0")
    wet = f["h_m"] > 0
    if np.any((f["phi"][wet] < 0) | (f["phi"][wet] > 1)):
        raise ValueError("fields: phi must lie in [0, 1] where h_m > 0")
    phi = np.where(wet, f["phi"], 0.0)
    na = (f["h_m"] - phi * f["h_m"]) + np.minimum(f["h_f"], 0.0)     # n as initial_state
    if np.any(na < -1e-14 * f["h_m"]):                 # round-off: initial_state snaps it
        k = np.unravel_index(int(np.argmin(na)), na.shape)
        raise ValueError(f"fields: h_f = {f['h_f'][k]:g} m where h_m = {f['h_m'][k]:g} m, "
                         f"phi = {phi[k]:g}; allowed: h_f >= -(1 - phi) h_m")
    return f


def initial_state(grid, fields):
    """Conserved state (6, N) from primitive fields phi, h_m, h_f, v, u, u_f."""
    f = checked_fields(fields, ("phi", "h_m", "h_f", "v", "u", "u_f"), (grid.nx,))
    m = f["phi"] * f["h_m"]
    n = f["h_m"] - m
    hf = np.where(f["h_f"] < -n, -n, f["h_f"])   # n_a >= 0 exactly (checked_fields: round-off)
    U = np.zeros((6, grid.N))
    U[:, NG:-NG] = [m, n, hf, m * f["v"], n * f["u"], hf * f["u_f"]]
    return U


def new_record(U, rest, diag, ntimes, nx, next_ckpt):
    """Everything a restart needs, as numpy arrays."""
    maxima = np.zeros((len(MAX_NAMES), nx))
    maxima[3] = -np.inf
    maxima[4] = np.inf
    maxima[5] = np.nan
    return {"U": U, "rest": rest, "diag": diag, "t": np.float64(0.0), "nstep": np.int64(0),
            "out_idx": np.int64(0),
            "fields": np.full((ntimes, len(FIELD_NAMES), nx), np.nan),
            "series": np.full((ntimes, len(SERIES_NAMES)), np.nan), "maxima": maxima,
            "next_ckpt": np.float64(next_ckpt), "dissipated": np.float64(0.0),
            "hyp": np.array([0.0, np.nan, np.nan, 0.0])}   # steps, first t, first x, worst


def dt_floor(U, P, d):
    """The CFL time step below which a run stops instead of crawling on: DT_FLOOR times
    the time a wave of the initial celerity sqrt(g' H0) takes over a cell of size d, H0 =
    the largest h_m + h_f of the initial state (U, ghosts included). A CFL step that short
    means wave speeds 1e5 times the initial celerity (3e5 m/s for a 1 m deep initial state):
    a blown-up state."""
    H0 = float(np.max(U[ROW_M] + U[ROW_N] + U[ROW_HF]))
    return DT_FLOOR * d / math.sqrt(P.g_n * max(H0, P.h_dry))


def collapsed_error(dt, t, where):
    """The error of a run whose CFL step fell below dt_floor (``where``: ', x = .. m')."""
    return FloatingPointError(
        f"time step collapsed to {dt:.3g} s at t = {t:.6g} s{where} (below {DT_FLOOR:g} of "
        "a cell's crossing time at the initial celerity): the state has blown up there")


class CheckpointError(DilaflowError, ValueError):
    """A restart file that cannot be used: unreadable, or written with other settings."""


def fingerprint(P, grid, t_end, times, cfl, order, limiter, splitting, source_passes=1):
    """Settings a restart must share with the run that wrote the checkpoint (the number of
    coupled passes of the source step too: another number continues another scheme)."""
    return settings_fingerprint(P, grid=[grid.nx], extent=[grid.x[0], grid.dx], bc=grid.bc,
                                bed=grid.b[NG:-NG], t_end=t_end, times=times, cfl=cfl,
                                order=order, limiter=limiter, splitting=splitting,
                                source_passes=source_passes)


def settings_fingerprint(P, **settings) -> dict:
    """Name -> array of each setting and of each parameter (``params.NAME``); shared by the
    1D and 2D solvers."""
    fp = {name: np.asarray(value) for name, value in settings.items()}
    fp.update({f"params.{name}": np.asarray(float(v)) for name, v in zip(P._fields, P)})
    return fp


def save_checkpoint(path, rec, fp):
    """np.savez to a temporary file next to ``path``, then os.replace (atomic)."""
    def write(tmp):
        with open(tmp, "wb") as fh:
            np.savez(fh, **{FP_PREFIX + k: v for k, v in fp.items()}, **rec)
    atomic_write(path, write, "checkpoint")


def checkpoint_if_due(ckpt, rec):
    """``ckpt = (path, interval, fp)`` or None: save ``rec`` once t reaches
    ``rec["next_ckpt"]``, which then moves past t by whole intervals."""
    if ckpt is None or float(rec["t"]) < float(rec["next_ckpt"]):
        return
    path, interval, fp = ckpt
    while float(rec["next_ckpt"]) <= float(rec["t"]):
        rec["next_ckpt"] = np.float64(float(rec["next_ckpt"]) + interval)
    save_checkpoint(path, rec, fp)


def load_checkpoint(path, fp):
    """The run record stored in ``path`` (scalars as numpy scalars); CheckpointError (a
    ValueError) if it cannot be read or was written with other settings (named)."""
    if not Path(path).is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        if not zipfile.is_zipfile(path):
            raise ValueError("not an .npz archive")
        with np.load(path) as z:
            stored = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        reason = getattr(exc, "strerror", None) or str(exc).splitlines()[0]
        raise CheckpointError(f"{path}: not a readable checkpoint file ({reason})") from None
    old = {k: stored.get(FP_PREFIX + k, FP_ABSENT.get(k)) for k in fp}
    differ = [_difference(k, old[k], v) for k, v in fp.items() if not _same(old[k], v)]
    if differ:
        shown = differ[:4] + ([f"... ({len(differ)} settings)"] if len(differ) > 4 else [])
        raise CheckpointError(f"{path}: checkpoint written with different settings: "
                              + "; ".join(shown))
    return {k: v[()] if v.ndim == 0 else v for k, v in stored.items()
            if not k.startswith(FP_PREFIX)}


def _same(old, new) -> bool:
    if old is None or old.shape != new.shape or (old.dtype.kind in "US") != (
            new.dtype.kind in "US"):
        return False
    return bool(np.array_equal(old, new, equal_nan=new.dtype.kind == "f"))


def _difference(name, old, new) -> str:
    """``name``, with both values where they are scalars (``cfl (0.25 in the checkpoint,
    0.2 now)``)."""
    if old is None or old.ndim or new.ndim:
        return name
    return f"{name} ({old[()]} in the checkpoint, {new[()]} now)"


def saturation_fields(h_m, h_f, phi, b):
    """(s, water_table) of arrays of h_m, h_f (signed), phi and the bed b (broadcast), the
    rule of model.pressure.saturated_thickness vectorised (docs/model.md §11.1):

        s   = h_m + min(h_f, 0)/(1 - phi), within [0, h_m]        (h_m where h_f >= 0)
        eta = b + h_m + h_f  (h_f >= 0),   b + s  (h_f < 0)        water_table

    in the frame of b (the fluid surface over the grains, else the water table inside them;
    b alone on a bare bed). Shared by the 1D and 2D outputs; NaN stays NaN."""
    h_m, h_f, phi, b = (np.asarray(a, float) for a in (h_m, h_f, phi, b))
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = np.minimum(np.maximum(h_m + h_f / (1.0 - phi), 0.0), h_m)
    inside = np.where(phi >= 1.0, 0.0, inside)
    unsaturated = h_f < 0.0
    s = np.where(unsaturated, inside, h_m)
    return s, np.where(unsaturated, b + s, b + h_m + h_f)


def build_dataset(rec, grid, times, attrs):
    """xarray.Dataset with the names of docs/architecture.md (metadata from io/variables.py);
    s and water_table from the saved h_m, h_f, phi (:func:`saturation_fields`: not part of
    the run record, so checkpoints do not hold them)."""
    coords = {"time": np.asarray(times, float), "x": grid.x}
    data = {name: (("time", "x"), rec["fields"][:, k]) for k, name in enumerate(FIELD_NAMES)}
    data.update(saturation_data(rec["fields"], FIELD_NAMES, grid.b[NG:-NG], ("time", "x")))
    data.update({name: ("time", rec["series"][:, k]) for k, name in enumerate(SERIES_NAMES)})
    mx = rec["maxima"].copy()
    mx[3:5][~np.isfinite(mx[3:5])] = np.nan
    data.update({name: ("x", mx[k]) for k, name in enumerate(MAX_NAMES)})
    data["b"] = ("x", grid.b[NG:-NG].copy())
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    return annotate(ds)


def saturation_data(fields, names, b, dims) -> dict:
    """{"s": (dims, ...), "water_table": (dims, ...)} from saved fields (time, field, ...)."""
    h_m, h_f, phi = (fields[:, names.index(k)] for k in ("h_m", "h_f", "phi"))
    s, eta = saturation_fields(h_m, h_f, phi, b)
    return {"s": (dims, s), "water_table": (dims, eta)}
