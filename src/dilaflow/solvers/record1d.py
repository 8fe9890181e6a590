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

from dilaflow.model.params import name_of
from dilaflow.numerics.ghosts import BC_CODES, BC_INFLOW, BC_OUTFLOW, BC_PERIODIC, BC_WALL, \
    BV_GN, BV_HDRY, NBV, fill_rest, fill_scalar, fill_sides, side_values
from dilaflow.numerics.splitting import LIE, SPLITTINGS
from dilaflow.numerics.transport.muscl import RECON_SURFACES, RECONSTRUCTIONS
from dilaflow.numerics.sources.diagnostics import DIAG_PE_BASE, DIAG_PHI, DIAG_PS_BASE, \
    DIAG_TAN_DELTA_EFF
from dilaflow.numerics.state import NV_1D, ROW_HF, ROW_M, ROW_N
from dilaflow.errors import DilaflowError
from dilaflow.io.output import atomic_write
from dilaflow.io.variables import annotate

NG = 2
FIELD_NAMES = ("h_m", "h_f", "phi", "v", "u", "u_f", "p_e_base", "p_s_base", "Phi",
               "tan_delta_eff")
SERIES_NAMES = ("energy", "dissipation", "solid_volume", "fluid_volume", "energy_dissipated")
MAX_NAMES = ("h_m_max", "h_f_max", "speed_max", "p_e_base_max", "p_e_base_min",
             "arrival_time")
DIAG_ROWS = {"p_e_base": DIAG_PE_BASE, "p_s_base": DIAG_PS_BASE, "Phi": DIAG_PHI,
             "tan_delta_eff": DIAG_TAN_DELTA_EFF}
FP_PREFIX = "fp_"     # checkpoint entries of the settings fingerprint
# settings that checkpoints of earlier versions did not store, and the value they ran with
FP_ABSENT = {"source_passes": np.asarray(1), "splitting": np.asarray(SPLITTINGS[LIE]),
             "bc_values": np.zeros(0),
             "reconstruction": np.asarray(name_of(RECONSTRUCTIONS, RECON_SURFACES))}
INFLOW, OUTFLOW = name_of(BC_CODES, BC_INFLOW), name_of(BC_CODES, BC_OUTFLOW)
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
        sides = [side_table(s, P, k) for k, s in enumerate(bc)]
        self.bc = tuple(s[0] for s in sides)
        periodic = BC_PERIODIC in (s[1] for s in sides)
        if len(self.bc) != 2 or (periodic and self.bc[0] != self.bc[1]):
            raise ValueError(f"bc={bc!r}: two sides, each 'wall'|'outflow'|'periodic'|"
                             "'inflow' (periodic on both sides)")
        self.bcL, self.bcR = (s[1] for s in sides)
        self.TT, self.TV, self.BV, self.bc_values = side_arrays(sides)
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
            if code == BC_WALL:
                bt[side] = mirror[side]
        return bt

    def fill(self, U, rest=None):
        fill_sides(U, NG, self.bcL, self.bcR, self.BV)
        if rest is not None:
            fill_rest(rest, NG, self.bcL, self.bcR)

    def set_time(self, t):
        """The side values at time t (the hydrographs, docs/numerics.md §6)."""
        side_values(self.TT, self.TV, float(t), self.BV)


# the values of a side with values (bc entry a dict), in the order of ghosts.BV_QM ..
# BV_HF; discharges per unit width into the domain, depths, each a number or a list (a
# hydrograph: one value per entry of its "t")
SIDE_VALUES = ("q_m", "phi", "q_f", "h_m", "h_f")
SIDE_NAMES = ("left", "right", "bottom", "top")


def side_table(side, P, k):
    """(name, code, times (K,), values (NBV, K) or None) of one bc entry: a name, or a
    dict {"type": "inflow" | "outflow", "t": [...], SIDE_VALUES ...} (docs/numerics.md §6);
    ValueError naming the side, the field and what is allowed."""
    if isinstance(side, str):
        if side == INFLOW:
            raise ValueError(f"bc {SIDE_NAMES[k]}: 'inflow' needs its values: "
                             "dict(type='inflow', q_f=..., or q_m=... with phi=...)")
        if side not in BC_CODES:
            raise ValueError(f"bc {SIDE_NAMES[k]} = {side!r}: allowed 'wall', 'outflow', "
                             "'periodic', or a dict(type='inflow' | 'outflow', ...)")
        return side, BC_CODES[side], None, None
    where = f"bc {SIDE_NAMES[k]}"
    spec = dict(side)
    kind = spec.pop("type", None)
    if kind not in (INFLOW, OUTFLOW):
        raise ValueError(f"{where}: type = {kind!r}; allowed 'inflow', 'outflow' (a side "
                         "with values)")
    times = spec.pop("t", None)
    unknown = sorted(set(spec) - set(SIDE_VALUES))
    if unknown:
        raise ValueError(f"{where}: unknown field {unknown[0]!r}; allowed t, "
                         + ", ".join(SIDE_VALUES))
    lists = [n for n in SIDE_VALUES if np.ndim(spec.get(n, 0.0)) > 0]
    if times is None and lists:
        raise ValueError(f"{where}: {lists[0]} is a list (a hydrograph) but t is missing; "
                         "give t, the times of its values")
    t = np.asarray([0.0] if times is None else times, dtype=float)
    if t.ndim != 1 or t.size < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"{where}: t = {times!r}; allowed: a list of strictly increasing "
                         "finite times (s)")
    vals = np.full((NBV, t.size), -1.0)
    for e, name in enumerate(SIDE_VALUES):
        if name not in spec:
            continue
        v = np.asarray(spec[name], dtype=float)
        if v.ndim > 1 or (v.ndim == 1 and v.size != t.size):
            raise ValueError(f"{where}: {name} has {v.size} values, t has {t.size}; "
                             "allowed: a number or one value per time")
        lo, hi = (0.0, 1.0) if name == "phi" else (0.0, np.inf)
        if not np.all(np.isfinite(v)) or np.any(v < lo) or np.any(v > hi):
            what = "in [0, 1]" if name == "phi" else (
                ">= 0 (into the domain)" if name.startswith("q") else ">= 0")
            raise ValueError(f"{where}: {name} = {spec[name]!r}; allowed: {what}")
        vals[e] = v
    given = [n for n in SIDE_VALUES if n in spec]
    q_given = [n for n in ("q_m", "q_f") if n in spec]
    if kind == INFLOW and not q_given:
        raise ValueError(f"{where}: an inflow side needs q_f or q_m (m^2/s); given: "
                         + (", ".join(given) or "none"))
    if kind == OUTFLOW and (q_given or not {"h_m", "h_f"} & set(spec)):
        raise ValueError(f"{where}: an outflow side with values takes h_m and/or h_f (a "
                         "prescribed depth) only; given: " + (", ".join(given) or "none"))
    if ("q_m" in spec or "h_m" in spec) and "phi" not in spec:
        raise ValueError(f"{where}: {'q_m' if 'q_m' in spec else 'h_m'} needs phi, the "
                         "solid fraction of the mixture at the side")
    for layer, q in (("h_m", "q_m"), ("h_f", "q_f")):
        if kind == INFLOW and layer in spec and q not in spec:
            raise ValueError(f"{where}: {layer} (a prescribed inflow depth) needs {q}")
    vals[BV_GN] = P.g_n
    vals[BV_HDRY] = P.h_dry
    return kind, BC_INFLOW, t, vals


def side_arrays(sides):
    """(TT (ns, K), TV (ns, NBV, K), BV (ns, NBV), fingerprint values) of the side tables
    (side_table), K the longest table; a shorter table repeats its last entry (held)."""
    K = max([1] + [s[2].size for s in sides if s[2] is not None])
    TT, TV = np.zeros((len(sides), K)), np.full((len(sides), NBV, K), -1.0)
    fp = []
    for k, (_, _, t, vals) in enumerate(sides):
        if t is None:
            continue
        TT[k, :t.size], TT[k, t.size:] = t, t[-1]
        TV[k, :, :t.size], TV[k, :, t.size:] = vals, vals[:, -1:]
        fp += [float(k), float(t.size), *t, *vals[:BV_GN].ravel()]
    BV = np.zeros((len(sides), NBV))
    side_values(TT, TV, 0.0, BV)
    return TT, TV, BV, np.asarray(fp)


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


def conserved_rows(f, comps):
    """The conserved rows m, n, h_f, then m v, n u, h_f u_f of each velocity component
    (the field names' suffixes comps) from the primitive fields f (checked_fields); 1D
    and 2D."""
    m = f["phi"] * f["h_m"]
    n = f["h_m"] - m
    hf = np.where(f["h_f"] < -n, -n, f["h_f"])   # n_a >= 0 exactly (checked_fields: round-off)
    return [m, n, hf] + [w * f[k + c] for c in comps for w, k in ((m, "v"), (n, "u"),
                                                                  (hf, "u_f"))]


def initial_state(grid, fields):
    """Conserved state (6, N) from primitive fields phi, h_m, h_f, v, u, u_f."""
    f = checked_fields(fields, ("phi", "h_m", "h_f", "v", "u", "u_f"), (grid.nx,))
    U = np.zeros((NV_1D, grid.N))
    U[:, NG:-NG] = conserved_rows(f, ("",))
    return U


def positivity_tol(U, P):
    """The clean-up's tolerance of a run from its initial state U: round-off negatives
    above -tol are set to 0 (reductions.clean_cell)."""
    return 1e-12 * max(float(np.max(U[ROW_M] + U[ROW_N] + U[ROW_HF])), P.h_dry)


def run_limits(U, P, d):
    """The clean-up tolerance (positivity_tol), the arrival threshold h_thr of the maxima
    and the CFL floor (dt_floor, cells of size d) of a run from its initial state U."""
    h_thr = max(10.0 * P.h_dry, 1e-3 * float(np.max(U[ROW_M] + U[ROW_N])))
    return {"tol": np.float64(positivity_tol(U, P)), "h_thr": np.float64(h_thr),
            "dt_min": np.float64(dt_floor(U, P, d))}


def empty_maxima(shape):
    """The running maxima MAX_NAMES of the cells (shape) before the first step: 0, the
    p_e|b max -inf and min +inf, no arrival time (NaN); 1D and 2D."""
    maxima = np.zeros((len(MAX_NAMES),) + tuple(shape))
    maxima[3] = -np.inf
    maxima[4] = np.inf
    maxima[5] = np.nan
    return maxima


def new_record(U, rest, diag, ntimes, nx, next_ckpt):
    """Everything a restart needs, as numpy arrays."""
    return {"U": U, "rest": rest, "diag": diag, "t": np.float64(0.0), "nstep": np.int64(0),
            "out_idx": np.int64(0),
            "fields": np.full((ntimes, len(FIELD_NAMES), nx), np.nan),
            "series": np.full((ntimes, len(SERIES_NAMES)), np.nan),
            "maxima": empty_maxima((nx,)),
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


def fingerprint(P, grid, t_end, times, cfl, order, limiter, splitting, source_passes,
                reconstruction):
    """Settings a restart must share with the run that wrote the checkpoint (the number of
    coupled passes of the source step too: another number continues another scheme)."""
    return settings_fingerprint(P, grid=[grid.nx], extent=[grid.x[0], grid.dx], bc=grid.bc,
                                bc_values=grid.bc_values,
                                bed=grid.b[NG:-NG], t_end=t_end, times=times, cfl=cfl,
                                order=order, limiter=limiter, splitting=splitting,
                                source_passes=source_passes,
                                reconstruction=reconstruction)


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


def checkpoint_spec(checkpoint, fp):
    """checkpoint_if_due's ckpt of a solver's keyword checkpoint=(path, interval): None
    without one or where the interval is <= 0."""
    if checkpoint is None or float(checkpoint[1]) <= 0.0:
        return None
    return checkpoint[0], float(checkpoint[1]), fp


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
    """(s, water_table) of arrays of h_m, h_f (signed), phi and the bed b (broadcast): the
    rule of model.pressure.saturated_thickness vectorised, and b + h_m + h_f where h_f >=
    0, else b + s (docs/model.md §11.1). Shared by the 1D and 2D outputs; NaN stays NaN."""
    h_m, h_f, phi, b = (np.asarray(a, float) for a in (h_m, h_f, phi, b))
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = np.minimum(np.maximum(h_m + h_f / (1.0 - phi), 0.0), h_m)
    inside = np.where(phi >= 1.0, 0.0, inside)
    unsaturated = h_f < 0.0
    s = np.where(unsaturated, inside, h_m)
    return s, np.where(unsaturated, b + s, b + h_m + h_f)


def build_dataset(rec, grid, times, attrs):
    """The 1D dataset of a run record (:func:`record_dataset`)."""
    return record_dataset(rec, FIELD_NAMES, SERIES_NAMES, grid.b[NG:-NG],
                          {"time": np.asarray(times, float), "x": grid.x}, ("x",), attrs)


def record_dataset(rec, field_names, series_names, b, coords, space, attrs):
    """xarray.Dataset of a run record, 1D and 2D, with the names of docs/architecture.md
    (metadata from io/variables.py): the fields on (time, *space), s and water_table from
    the saved h_m, h_f, phi (:func:`saturation_fields`: not part of the run record, so
    checkpoints do not hold them), the series on time, the maxima and the bed b on space
    (an unset p_e|b maximum or minimum NaN)."""
    dims = ("time",) + space
    data = {name: (dims, rec["fields"][:, k]) for k, name in enumerate(field_names)}
    s, eta = saturation_fields(*(rec["fields"][:, field_names.index(k)]
                                 for k in ("h_m", "h_f", "phi")), b)
    data.update(s=(dims, s), water_table=(dims, eta))
    data.update({name: ("time", rec["series"][:, k]) for k, name in enumerate(series_names)})
    mx = rec["maxima"].copy()
    mx[3:5][~np.isfinite(mx[3:5])] = np.nan
    data.update({name: (space, mx[k]) for k, name in enumerate(MAX_NAMES)})
    data["b"] = (space, b.copy())
    return annotate(xr.Dataset(data, coords=coords, attrs=attrs))
