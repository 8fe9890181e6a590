"""Run an ensemble's members on Dask distributed (or one after another) into a folder, after
compiling the kernels once in the client (:func:`warm_kernels`); docs/ensembles.md,
"Running"."""
from __future__ import annotations

import time
from pathlib import Path

from dilaflow.ensemble.cluster import run_dask
from dilaflow.ensemble.manifest import MEMBERS, reconcile, sweep_temporaries, write_manifest
from dilaflow.ensemble.member import run_member
from dilaflow.ensemble.progress import MemberProgress
from dilaflow.ensemble.spec import Ensemble, member_digest
from dilaflow.io.output import make_folder


def job_of(ens: Ensemble, member, out: Path) -> dict:
    return {"index": member.index, "raw": member.raw, "base_dir": str(ens.base_dir),
            "source": f"{ens.source}[{member.name}]", "keep": ens.keep,
            "path": str(out / MEMBERS / f"{member.name}.nc"), "values": member.values,
            "member_digest": member_digest(member), "ensemble_digest": ens.digest}


def warm_kernels(ens: Ensemble, member) -> None:
    """Compile (or load) the kernels a member needs, in this process, and reduce and write
    a short run of it (to a temporary folder): a worker forked from here has all of it."""
    import copy
    import tempfile
    from dilaflow import api
    from dilaflow.ensemble.member import case_of, reduce_member, write_member
    raw = copy.deepcopy(member.raw)
    num = raw.setdefault("numerics", {})
    num.pop("output_times", None)
    num["t_end"] = 1e-6
    num["n_output"] = 2
    raw.pop("output", None)
    try:
        case = case_of(raw, ens.base_dir, "warm-up")
        out = reduce_member(api.run(case), ens.keep, case.dimension)
        with tempfile.TemporaryDirectory(prefix="dilaflow-warm-") as tmp:
            write_member(out, Path(tmp) / "warm.nc")
    except Exception:                    # noqa: BLE001  (the member itself will report it)
        pass


# --------------------------------------------------------------------- running
def run_ensemble(ens: Ensemble, out, *, scheduler: str | None = None, client=None,
                 serial: bool = False, n_workers: int | None = None,
                 retry_failed: bool = True, progress: bool = True, log=print) -> dict:
    """Run the members of ``ens`` that are not done yet into ``out``; return the manifest."""
    out = make_folder(out, "ensemble folder")
    make_folder(out / MEMBERS, "members folder")
    timing = {"started": time.time()}
    manifest = reconcile(ens, out, retry_failed)
    manifest["timing"] = timing
    sweep_temporaries(out / MEMBERS)
    write_manifest(out, manifest)
    todo = [ens.members[e["index"]] for e in manifest["members"] if e["status"] == "pending"]
    n_done = sum(e["status"] == "done" for e in manifest["members"])
    if n_done:
        log(f"{out}: {n_done} of {len(ens.members)} members already done, "
            f"{len(todo)} to run")
    if todo:
        jobs = [job_of(ens, m, out) for m in todo]
        bar = MemberProgress(len(ens.members), manifest, enabled=progress)

        def record(res: dict) -> None:
            entry = manifest["members"][res["index"]]
            entry.update(status=res["status"], wall_s=res.get("wall_s"),
                         solve_s=res.get("solve_s"),
                         error=res.get("error"), host=res.get("host"),
                         attempts=entry["attempts"] + 1, measures=res.get("measures", {}),
                         pid=res.get("pid"), nth=res.get("nth"),
                         phases=res.get("phases", {}), start=res.get("start"),
                         end=res.get("end"), received=time.time())
            if res["status"] == "failed" or time.time() - written[0] >= MANIFEST_EVERY:
                write_manifest(out, manifest)
                written[0] = time.time()
            bar.update()
            if res["status"] == "failed":
                log(f"member {res['index']} failed: {res['error']}")

        written = [0.0]
        try:
            with bar:
                if serial:
                    run_serial(jobs, record, bar)
                else:
                    if client is None:
                        warm_kernels(ens, todo[0])
                    timing["warmed"] = time.time()
                    run_dask(jobs, record, bar, scheduler=scheduler, client=client,
                             n_workers=n_workers, log=log, timing=timing)
            sweep_temporaries(out / MEMBERS)
            timing["ended"] = time.time()
        finally:                         # also on an interrupt: what the client recorded
            write_manifest(out, manifest)
    return manifest


MANIFEST_EVERY = 1.0     # s: the most often the manifest is rewritten for finished members


def run_serial(jobs, record, bar) -> None:
    try:
        import numba
        threads = numba.get_num_threads()
        numba.set_num_threads(1)         # the workers' setting: same reductions, same bits
    except (ImportError, ValueError):
        threads = None
    try:
        for job in jobs:
            bar.running = 1
            record(run_member(job))
    finally:
        if threads is not None:
            numba.set_num_threads(threads)

