"""Report writer: markdown tables, figures and datasets, each written atomically."""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from dilaflow.io.output import atomic_write, write_netcdf  # noqa: E402


def _mkdir_for(path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temp file in the same folder, then os.replace)."""
    def write(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
    return atomic_write(_mkdir_for(path), write)


def save_figure(fig, path, dpi: int = 110) -> Path:
    """Save a matplotlib figure as PNG atomically and close it."""
    try:
        return atomic_write(_mkdir_for(path),
                            lambda tmp: fig.savefig(tmp, dpi=dpi, format="png"), "figure")
    finally:
        plt.close(fig)


def save_dataset(ds, path) -> Path:
    """Write an xarray Dataset as NetCDF atomically (io/output.py's writer)."""
    return write_netcdf(ds, _mkdir_for(path))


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
