"""The memory a run needs, against this machine's: a case that cannot fit is refused
before it starts."""
from __future__ import annotations

import os

from dilaflow.errors import CaseError

# What a run holds in memory, per cell: the solver's state and work arrays (~970 B/cell
# measured in 2D, docs/performance.md), and the values saved per cell and output time
# (fields and diagnostics; kept twice while the dataset is assembled).
BYTES_PER_CELL = {0: 0, 1: 800, 2: 1000}
SAVED_PER_CELL = {0: 24, 1: 12, 2: 16}


def machine_memory() -> int:
    """Physical memory of this machine in bytes (0 where unknown: no check)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 0


def human_bytes(n: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.3g} {unit}"
        n /= 1024


def check_memory(out: dict) -> None:
    """Refuse a case whose grid or requested outputs cannot fit in this machine's memory."""
    dim = out["case"]["dimension"]
    dom = out.get("domain", {})
    cells = 1 if dim == 0 else dom["nx"] * (dom["ny"] if dim == 2 else 1)
    num = out["numerics"]
    n_times = len(num["output_times"]) if "output_times" in num else num["n_output"]
    grid = cells * BYTES_PER_CELL[dim]
    outputs = 2 * 8 * n_times * cells * SAVED_PER_CELL[dim]
    total = machine_memory()
    if not total:
        return
    have = f"this machine has {human_bytes(total)}"
    if grid > total:
        key = "domain.nx" if dim == 1 else "domain.nx * domain.ny"
        raise CaseError(key, f"needs ~{human_bytes(grid)} for the grid ({have}); lower "
                        f"{'domain.nx' if dim == 1 else 'domain.nx or domain.ny'}", cells)
    if grid + outputs > total:
        key = "numerics.output_times" if "output_times" in num else "numerics.n_output"
        raise CaseError(key, f"needs ~{human_bytes(outputs)} for the outputs ({have}); "
                        f"lower {key}", num.get("n_output", num.get("output_times")))

