"""Run every validation case and write DIR/report.md, DIR/figures/*.png, DIR/netcdf/*.nc."""
from __future__ import annotations

import platform
import time
from pathlib import Path

from dilaflow import __version__
from dilaflow.io.output import write_netcdf, write_text
from dilaflow.validation import constants as C
from dilaflow.validation import data as D
from dilaflow.validation import pailha


def role_of(phi0: float, consts: dict) -> str:
    """Whether the constants were calibrated on the Pailha layer ``phi0`` (calibrated.toml)."""
    calibrated = consts["calibration"].get("phi0", ())
    return "calibration" if any(abs(phi0 - float(p)) < 5e-4 for p in calibrated) \
        else "prediction"


def run_pailha(out: Path, consts: dict, log=print) -> list[dict]:
    rows = []
    for phi0 in D.PAILHA_PHI0:
        t0 = time.time()
        ds = pailha.run(phi0, consts)
        r = pailha.compare(phi0, ds)
        r["role"] = role_of(phi0, consts)
        r["objective"] = pailha.objective(phi0, ds)
        tag = f"pailha_{round(phi0 * 1000):03d}"
        write_netcdf(ds, out / "netcdf" / f"{tag}.nc")
        r["figure"] = pailha.figure(phi0, ds, out / "figures" / f"{tag}.png", r["role"]).name
        r["seconds"] = time.time() - t0
        log(f"pailha phi0 = {phi0:.3f}: {r['seconds']:.1f} s")
        rows.append(r)
    pailha.delay_figure(rows, out / "figures" / "pailha_delay.png")
    return rows


def run_rondon(out: Path, consts: dict, quick: bool, log=print) -> tuple[list[dict], str]:
    """Rondon cases; returns (rows, note): the note names the cases whose run failed."""
    from dilaflow.validation import rondon
    rows, notes = [], []
    for kind in ("loose", "dense"):
        t0 = time.time()
        try:
            ds = rondon.run(kind, consts, quick=quick)
        except Exception as exc:   # reported as a failed case, the rest of the report stands
            notes.append(f"{kind}: the 1D run failed ({type(exc).__name__}: {exc})")
            log(f"rondon {kind}: FAILED ({exc})")
            continue
        r = rondon.compare(kind, ds)
        write_netcdf(ds, out / "netcdf" / f"rondon_{kind}.nc")
        r["figure"] = rondon.figure(kind, ds, out / "figures" / f"rondon_{kind}.png").name
        r["seconds"] = time.time() - t0
        log(f"rondon {kind}: {r['seconds']:.1f} s")
        rows.append(r)
    return rows, "; ".join(notes)


def validate(out, *, quick: bool = False, pailha_only: bool = False, log=print) -> dict:
    """Run the cases, write the report; return {'pailha': rows, 'rondon': rows, ...}."""
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "netcdf").mkdir(parents=True, exist_ok=True)
    consts = C.load()
    t0 = time.time()
    prow = run_pailha(out, consts, log)
    if pailha_only:
        rrow, note = [], "not run (--pailha-only)"
    else:
        rrow, note = run_rondon(out, consts, quick, log)
    res = dict(pailha=prow, rondon=rrow, rondon_note=note, consts=consts, quick=quick,
               seconds=time.time() - t0)
    from dilaflow.validation.report_text import report_markdown
    write_text(out / "report.md", report_markdown(res))
    return res


def environment() -> str:
    return f"dilaflow {__version__}, Python {platform.python_version()}, {platform.machine()}"
