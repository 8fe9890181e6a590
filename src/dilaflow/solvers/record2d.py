"""Initial state, run record, checkpoint fingerprint and the output dataset of the 2D
solver (names of docs/architecture.md on (time, y, x); metadata from io/variables.py)."""
from __future__ import annotations

import numpy as np

from dilaflow.numerics import reductions as dg
from dilaflow.numerics.state import NV_2D
from dilaflow.solvers import record1d
from dilaflow.solvers.record1d import NG, DIAG_ROWS, checked_fields, conserved_rows, \
    empty_maxima, record_dataset, run_limits, settings_fingerprint

SERIES_NAMES = record1d.SERIES_NAMES[:4]     # no energy_dissipated
PRIM_NAMES = ("h_m", "h_f", "phi", "v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")
FIELD_NAMES = PRIM_NAMES + tuple(DIAG_ROWS)
INPUT_NAMES = ("phi", "h_m", "h_f", "v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")


def initial_state(grid, fields):
    """Conserved state (9, NY, NX) from the primitive fields (ny, nx)."""
    missing = [k for k in INPUT_NAMES if k not in fields]
    if missing:
        raise ValueError(f"fields: missing {missing}")
    f = checked_fields(fields, INPUT_NAMES, (grid.ny, grid.nx))
    U = np.zeros((NV_2D, grid.NY, grid.NX))
    U[:, NG:-NG, NG:-NG] = conserved_rows(f, ("_x", "_y"))
    return U


def new_record(U, rest, diag, ntimes, grid, P, next_ckpt=np.inf):
    """Everything a restart needs (saved whole by record1d.save_checkpoint)."""
    return {"U": U, "rest": rest, "diag": diag, "t": 0.0, "nstep": 0, "out_idx": 0,
            "fields": np.full((ntimes, len(FIELD_NAMES), grid.ny, grid.nx), np.nan),
            "series": np.full((ntimes, len(SERIES_NAMES)), np.nan),
            "maxima": empty_maxima((grid.ny, grid.nx)),
            "hyp": np.array([0.0, np.nan, np.nan, 0.0]), "next_ckpt": float(next_ckpt),
            **run_limits(U, P, min(grid.dx, grid.dy))}


def fingerprint(P, grid, t_end, times, cfl, order, limiter, source_passes, splitting,
                reconstruction):
    """Settings a restart must share with the run that wrote the checkpoint (as
    record1d.fingerprint)."""
    return settings_fingerprint(P, grid=[grid.nx, grid.ny],
                                extent=[grid.x[0], grid.dx, grid.y[0], grid.dy], bc=grid.bc,
                                bc_values=grid.bc_values,
                                bed=grid.b[NG:-NG, NG:-NG], t_end=t_end, times=times,
                                cfl=cfl, order=order, limiter=limiter,
                                source_passes=source_passes, splitting=splitting,
                                reconstruction=reconstruction)


def record_output(rec, grid, P, prim):
    k, U, diag = rec["out_idx"], rec["U"], rec["diag"]
    dg.primitive_fields(U, NG, P.h_dry, prim)
    out = rec["fields"][k]
    out[:len(PRIM_NAMES)] = prim
    for j, row in enumerate(DIAG_ROWS.values()):
        out[len(PRIM_NAMES) + j] = diag[row, NG:-NG, NG:-NG]
    rec["series"][k] = dg.volume_integrals(U, grid.b, grid.xg, diag, NG, grid.dx, grid.dy, P)
    rec["out_idx"] = k + 1


def build_dataset(rec, grid, times, attrs):
    """The 2D dataset of a run record (record1d.record_dataset)."""
    return record_dataset(rec, FIELD_NAMES, SERIES_NAMES, grid.b[NG:-NG, NG:-NG],
                          {"time": np.asarray(times, float), "y": grid.y, "x": grid.x},
                          ("y", "x"), attrs)
