"""The manifest of an ensemble folder (DIR/manifest.json, DIR/members/) and the resume rule
(:func:`reconcile`): docs/ensembles.md, "Manifest and resume"."""
from __future__ import annotations

import json
from pathlib import Path

from dilaflow.ensemble.spec import Ensemble, member_digest
from dilaflow.errors import DilaflowError
from dilaflow.io.output import write_text

MANIFEST = "manifest.json"
MEMBERS = "members"


def read_manifest(out) -> dict | None:
    p = Path(out) / MANIFEST
    if not p.is_file():
        return None
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise DilaflowError(f"{p}: not a readable manifest ({exc})") from None


def write_manifest(out: Path, manifest: dict) -> None:
    """One line per member, with json's C encoder (``indent`` would turn it off): 2.6 ms a
    rewrite at 64 members, fsyncs included, against 6 ms indented."""
    head = {k: v for k, v in manifest.items() if k != "members"}
    lines = [json.dumps(e, allow_nan=True) for e in manifest["members"]]
    text = (json.dumps(head, allow_nan=True)[:-1] + (", " if head else "")
            + '"members": [\n' + ",\n".join(lines) + "\n]}\n")
    write_text(Path(out) / MANIFEST, text, "the ensemble manifest")


def new_manifest(ens: Ensemble) -> dict:
    return {"ensemble": ens.name, "source": ens.source, "base": str(ens.base),
            "digest": ens.digest, "sampling": ens.sampling, "seed": ens.seed,
            "n_base": ens.n_base, "dimension": ens.dimension,
            "parameters": [p.name for p in ens.parameters],
            "members": [{"index": m.index, "name": m.name, "file": f"{MEMBERS}/{m.name}.nc",
                         "values": m.values, "digest": member_digest(m), "status": "pending",
                         "wall_s": None, "error": None, "host": None, "attempts": 0}
                        for m in ens.members]}


def member_file_ok(path: Path, digest: str) -> bool:
    """The file is a readable NetCDF stamped with the member's case digest."""
    import xarray as xr
    if not path.is_file():
        return False
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return str(ds.attrs.get("member_digest")) == digest
    except (OSError, ValueError):
        return False


def reconcile(ens: Ensemble, out: Path, retry_failed: bool) -> dict:
    """The manifest for ``out``: the old one checked against the files, or a new one."""
    old = read_manifest(out)
    if old is not None and old.get("digest") != ens.digest:
        raise DilaflowError(f"{out}: holds another ensemble design ({old.get('ensemble')!r}, "
                            f"from {old.get('source')}); use another -o folder or remove it")
    manifest = new_manifest(ens)
    before = {m["index"]: m for m in (old or {}).get("members", [])}
    for entry in manifest["members"]:
        prev = before.get(entry["index"], {})
        entry["attempts"] = prev.get("attempts", 0)
        if member_file_ok(out / entry["file"], entry["digest"]):
            entry.update(status="done", wall_s=prev.get("wall_s"), host=prev.get("host"))
        elif prev.get("status") == "failed" and not retry_failed:
            entry.update(status="failed", error=prev.get("error"), wall_s=prev.get("wall_s"))
    return manifest


def sweep_temporaries(members_dir: Path) -> int:
    """Remove the hidden temporary files a killed writer may have left (``.m*.nc.*.tmp``)."""
    n = 0
    for p in members_dir.glob(".m*.nc.*.tmp"):
        p.unlink(missing_ok=True)
        n += 1
    return n


def summary(manifest: dict) -> str:
    st = [e["status"] for e in manifest["members"]]
    walls = [e["wall_s"] for e in manifest["members"] if e.get("wall_s")]
    mean = f", mean member wall time {sum(walls) / len(walls):.2f} s" if walls else ""
    return (f"{st.count('done')} done, {st.count('failed')} failed, "
            f"{st.count('pending')} pending of {len(st)} members{mean}")
