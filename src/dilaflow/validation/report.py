"""Report writer: markdown tables, figures and datasets, each written atomically."""
from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def _tmp_beside(path: Path, suffix: str) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    return tmp


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temp file in the same folder, then os.replace)."""
    path = Path(path)
    tmp = _tmp_beside(path, ".tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def save_figure(fig, path, dpi: int = 110) -> Path:
    """Save a matplotlib figure as PNG atomically and close it."""
    path = Path(path)
    tmp = _tmp_beside(path, ".png")
    try:
        fig.savefig(tmp, dpi=dpi, format="png")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    finally:
        plt.close(fig)
    return path


def save_dataset(ds, path) -> Path:
    """Write an xarray Dataset as NetCDF atomically (output.py's writer when available)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        from ..output import write_netcdf
    except ImportError:
        write_netcdf = None
    if write_netcdf is not None:
        return write_netcdf(ds, path)
    tmp = _tmp_beside(path, ".nc")
    try:
        ds.to_netcdf(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def fmt(x, digits: int = 3) -> str:
    """A number for a table: significant digits, 'n/a' for nan/None."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    if isinstance(x, str):
        return x
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    return f"{x:.{digits}g}"


def md_table(headers, rows, digits: int = 3) -> str:
    """A GitHub-markdown table from a header list and rows of values."""
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for r in rows:
        if len(r) != len(headers):
            raise ValueError(f"row {r!r} has {len(r)} cells, headers {len(headers)}")
        out.append("| " + " | ".join(fmt(c, digits) for c in r) + " |")
    return "\n".join(out) + "\n"


def new_figure(nrows: int = 1, ncols: int = 2, width: float = 10.0, height: float = 3.8):
    """A figure with a grid of axes (always a 2-D array of axes)."""
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height * nrows), squeeze=False)
    return fig, axes
