"""Report pieces: markdown tables (of the validation and ensemble reports), the pressure
panel of the validation figures."""
from __future__ import annotations

import math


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


def pressure_panel(ax, data, t, p, label: str) -> None:
    """Measured (points) and model (line) basal excess pore pressure against time."""
    ax.plot(data.x, data.y, "o", ms=4, label="data")
    ax.plot(t, p, "-", label=label)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set(xlabel="t (s)", ylabel="basal excess pore pressure (Pa)")
    ax.legend(fontsize=8)
