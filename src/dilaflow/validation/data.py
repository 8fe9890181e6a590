"""Loaders for the two digitized laboratory data sets (read-only; the folder: :func:`data_root`).

Every loader returns SI values (s, m, m/s, Pa), rows sorted by the abscissa, and the
source file name; the quirks of the files it handles (units, row order, time origins) and
the setups :data:`PAILHA_SETUP`, :data:`RONDON_SETUP` (from the data README):
docs/validation.md.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dilaflow.errors import DilaflowError

#: Pailha, Nicolas & Pouliquen (2008), from the data set's README
PAILHA_SETUP = dict(d=160e-6, rho_s=2500.0, h_m=4.9e-3, rho_f=1041.0, nu=9.22e-5,
                    eta_f=1041.0 * 9.22e-5, theta_deg=25.0)
PAILHA_PHI0 = (0.562, 0.571, 0.578, 0.588, 0.592)

#: Rondon, Pouliquen & Aussillous (2011), from the data set's README
RONDON_SETUP = dict(d=225e-6, rho_s=2500.0, rho_f=1010.0, nu=1.2e-5,
                    eta_f=1010.0 * 1.2e-5, L0=0.06, theta_deg=0.0)
RONDON_CASES = {
    "loose": dict(H0=0.048, phi0=0.55, stem="RondonLooseL6H4.8"),
    "dense": dict(H0=0.042, phi0=0.60, stem="RondonDenseL6H4.2"),
}


class DataError(DilaflowError):
    """A laboratory data file is missing or malformed."""


@dataclass(frozen=True)
class Series:
    """A digitized curve y(x), SI units, sorted by x."""
    x: np.ndarray
    y: np.ndarray
    source: str
    time: float | None = None    # for free-surface profiles: the time of the snapshot (s)


def data_root() -> Path:
    """The data folder: $DILAFLOW_DATA, else the first ``shared/data`` folder found beside or
    above the package."""
    root = os.environ.get("DILAFLOW_DATA")
    if root is not None:
        p = Path(root)
        if not p.is_dir():
            raise DataError(f"data folder {str(p)!r} does not exist")
        return p
    here = Path(__file__).resolve()
    for parent in here.parents:
        for cand in (parent / "shared" / "data", parent.parent / "shared" / "data"):
            if (cand / "pailha2008").is_dir():
                return cand
    raise DataError("laboratory data not found: set DILAFLOW_DATA to the shared/data folder")


def read_table(path: Path, ncol: int = 2) -> tuple[np.ndarray, list[str]]:
    """Read a tab-separated table with one header line; rows sorted by the first column."""
    if not path.is_file():
        raise DataError(f"data file {str(path)!r} not found")
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip().split("\t")
        try:
            a = np.loadtxt(fh, ndmin=2)
        except ValueError as exc:
            raise DataError(f"{path}: not a numeric table ({exc})") from None
    if a.shape[1] != ncol or a.shape[0] < 2 or not np.all(np.isfinite(a)):
        raise DataError(f"{path}: expected >= 2 finite rows of {ncol} columns, got {a.shape}")
    a = a[np.argsort(a[:, 0], kind="stable")]
    return a, header


def _series(path: Path, xs: float, ys: float, time=None):
    a, _ = read_table(path)
    return Series(a[:, 0] * xs, a[:, 1] * ys, path.name, time)


def _check_phi0(phi0: float) -> str:
    if not any(abs(phi0 - p) < 5e-4 for p in PAILHA_PHI0):
        raise DataError(f"Pailha phi0 = {phi0!r}: allowed {PAILHA_PHI0}")
    return f"{round(phi0 * 1000):03d}"


def pailha_velocity(phi0: float) -> Series:
    """Surface velocity of the layer (m/s; the file is in mm/s) against time (s)."""
    return _series(data_root() / "pailha2008" / f"v_t_exp_{_check_phi0(phi0)}.tsv", 1.0, 1e-3)


def pailha_pressure(phi0: float) -> Series:
    """Basal excess pore pressure (Pa) against time (s)."""
    return _series(data_root() / "pailha2008" / f"p_t_exp_{_check_phi0(phi0)}.tsv", 1.0, 1.0)


def _rondon_stem(kind: str) -> str:
    if kind not in RONDON_CASES:
        raise DataError(f"Rondon case {kind!r}: allowed {sorted(RONDON_CASES)}")
    return RONDON_CASES[kind]["stem"]


def rondon_front(kind: str) -> Series:
    """Front position from the back wall (m; the file is in cm) against time (s)."""
    return _series(data_root() / "rondon2011" / f"{_rondon_stem(kind)}_FRONT.tsv", 1.0, 1e-2)


def rondon_pressure(kind: str) -> Series:
    """Basal excess pore pressure under the column (Pa) against time (s, stored origin)."""
    return _series(data_root() / "rondon2011" / f"{_rondon_stem(kind)}_Pressure.tsv", 1.0, 1.0)


_PROFILE = re.compile(r"_T([0-9.]+)s(_cm)?\.tsv$")


def rondon_profiles(kind: str) -> list[Series]:
    """Free-surface profiles Y(X) (m) of the pile, one per snapshot, sorted by time."""
    stem = _rondon_stem(kind)
    folder = data_root() / "rondon2011"
    out = []
    for path in sorted(folder.glob(f"{stem}_T*s*.tsv")):
        m = _PROFILE.search(path.name)
        if m is None:
            continue
        scale = 1e-2 if m.group(2) else 1.0
        out.append(_series(path, scale, scale, time=float(m.group(1))))
    if not out:
        raise DataError(f"no free-surface profiles {stem}_T*s.tsv in {folder}")
    return sorted(out, key=lambda s: s.time)
