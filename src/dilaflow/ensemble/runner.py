"""Run an ensemble's members on Dask distributed (or one after another), with a manifest.

Layout of an ensemble folder ``DIR``::

    DIR/manifest.json        status, parameters, wall time, host and error of every member
    DIR/members/m00000.nc    one NetCDF per finished member (written atomically)

The manifest is rewritten atomically after every member; only the client writes it. A
rerun of the same ensemble into the same folder resumes: a member whose file is there,
readable and stamped with the member's digest is done (whatever the manifest says, so a
client killed between a member's write and the manifest's is harmless); failed members
are retried (``retry_failed=False``: kept as failed); the rest run. A folder that holds
another design is refused.

Dask: one member is one task (``pure=False``, a key per member and design). Without
``scheduler`` or ``client`` an embedded ``LocalCluster`` of worker processes (one per core,
one thread each, ``NUMBA_NUM_THREADS=1``) is started and closed again. A worker that dies
mid-member is replaced by its nanny and the scheduler reruns the member elsewhere (up to
``distributed.scheduler.allowed-failures`` times, then the member is recorded as failed).
Before the workers start, the client runs the first member's case for a few steps so that
the numba kernels are compiled into the on-disk cache once (and reduces and writes that
run, to load the writer too). The embedded cluster forks its workers from the client where
that is safe (:func:`worker_start_method`), so they start with all of it loaded; spawned
workers load the kernels from the cache on their first member.

The manifest records where each member's time went (``phases``, ``start``, ``end``,
``nth``; docs/ensembles.md) and the run's ``timing``; bench/bench_ensemble.py reads them.
"""
from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from pathlib import Path

from dilaflow.ensemble.member import run_member
from dilaflow.ensemble.spec import Ensemble, member_digest
from dilaflow.errors import DilaflowError
from dilaflow.io.output import atomic_write

MANIFEST = "manifest.json"
MEMBERS = "members"
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1"}


# -------------------------------------------------------------------- manifest
def manifest_path(out: Path) -> Path:
    return Path(out) / MANIFEST


def read_manifest(out) -> dict | None:
    p = manifest_path(out)
    if not p.is_file():
        return None
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise DilaflowError(f"{p}: not a readable manifest ({exc})") from None


def write_manifest(out: Path, manifest: dict) -> None:
    """One line per member, with json's C encoder (``indent`` would turn it off): the
    manifest is rewritten after every member, 2.6 ms a rewrite at 64 members, fsyncs
    included, against 6 ms indented."""
    head = {k: v for k, v in manifest.items() if k != "members"}
    lines = [json.dumps(e, allow_nan=True) for e in manifest["members"]]
    text = (json.dumps(head, allow_nan=True)[:-1] + (", " if head else "")
            + '"members": [\n' + ",\n".join(lines) + "\n]}\n")
    atomic_write(manifest_path(out), lambda tmp: Path(tmp).write_text(text),
                 what="the ensemble manifest")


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


# ----------------------------------------------------------------------- jobs
def job_of(ens: Ensemble, member, out: Path) -> dict:
    return {"index": member.index, "raw": member.raw, "base_dir": str(ens.base_dir),
            "source": f"{ens.source}[{member.name}]", "keep": ens.keep,
            "path": str(out / MEMBERS / f"{member.name}.nc"), "values": member.values,
            "member_digest": member_digest(member), "ensemble_digest": ens.digest}


def warm_kernels(ens: Ensemble, member) -> None:
    """Compile (or load) the kernels a member needs, in this process, into the disk cache;
    then reduce the warm-up run and write it to a temporary folder, so that the first
    member of this process (or of a worker forked from it) does not pay the first imports
    of the reduction and of the NetCDF writer (0.2-0.7 s, 1.9 s on a loaded machine)."""
    import copy
    import tempfile
    from dilaflow import api
    from dilaflow.ensemble.member import case_of, reduce_member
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
            api.write(out, Path(tmp) / "warm.nc")
    except Exception:                    # noqa: BLE001  (the member itself will report it)
        pass


# --------------------------------------------------------------------- running
def run_ensemble(ens: Ensemble, out, *, scheduler: str | None = None, client=None,
                 serial: bool = False, n_workers: int | None = None,
                 retry_failed: bool = True, progress: bool = True, log=print) -> dict:
    """Run the members of ``ens`` that are not done yet into ``out``; return the manifest."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise DilaflowError(f"{out}: the ensemble output must be a folder, not a file")
    try:
        (out / MEMBERS).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DilaflowError(f"{out}: cannot create the ensemble folder ({exc.strerror})") \
            from None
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
            write_manifest(out, manifest)
            bar.update()
            if res["status"] == "failed":
                log(f"member {res['index']} failed: {res['error']}")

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
        write_manifest(out, manifest)
    return manifest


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


def run_dask(jobs, record, bar, *, scheduler, client, n_workers, log, timing=None) -> None:
    timing = {} if timing is None else timing
    from distributed import Client, LocalCluster, as_completed
    own_cluster = own_client = None
    try:
        if client is None:
            if scheduler:
                try:
                    own_client = client = Client(scheduler, timeout="30s")
                except (OSError, TimeoutError) as exc:
                    raise DilaflowError(f"--scheduler {scheduler}: cannot connect "
                                        f"({str(exc).splitlines()[0]})") from None
            else:
                import dask
                method = worker_start_method()
                timing["start_method"] = method
                with bar.paused(), forking_workers(method == "fork"), \
                        dask.config.set({"distributed.worker.multiprocessing-method": method}):
                    own_cluster = LocalCluster(
                        n_workers=n_workers or default_workers(), threads_per_worker=1,
                        processes=True, env=dict(WORKER_ENV),
                        dashboard_address=":0" if has_dashboard() else None)
                own_client = client = Client(own_cluster)
        link = getattr(client, "dashboard_link", None)
        if link and has_dashboard():
            log(f"Dask dashboard: {link}")
        timing["workers_ready"] = time.time()
        futures = {}
        for job in jobs:
            key = f"dilaflow-member-{job['ensemble_digest'][:12]}-{job['index']:05d}"
            futures[client.submit(run_member, job, key=key, pure=False)] = job
        bar.client = client
        for fut in as_completed(list(futures)):
            job = futures[fut]
            try:
                res = fut.result()
            except Exception as exc:     # noqa: BLE001  (KilledWorker, lost data, ...)
                from dilaflow.ensemble.member import one_line
                res = {"index": job["index"], "status": "failed", "error": one_line(exc),
                       "wall_s": None, "host": None}
            record(res)
            fut.release()
    finally:
        bar.client = None
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def worker_start_method() -> str:
    """How the embedded cluster starts its worker processes: ``fork`` where this process
    can be copied safely, so that the workers inherit its imports and the kernels it has
    loaded (``warm_kernels``) instead of paying both again (1.9-2.7 s per worker on a quiet
    machine, 8-12 s on a loaded one); else dask's ``spawn``. Unsafe: no ``fork`` on the
    platform, or numba's thread pool already started here (a 2D ensemble's parallel
    kernels: an OpenMP or workqueue pool does not survive a fork). A worker that a nanny
    restarts later is spawned (the setting holds only while the cluster starts)."""
    import multiprocessing
    if "fork" not in multiprocessing.get_all_start_methods():
        return "spawn"
    try:
        import numba
        numba.threading_layer()          # ValueError: no thread pool started in this process
    except ValueError:
        return "fork"
    except ImportError:
        pass
    return "spawn"


_FORK = {"workers": False}


@contextlib.contextmanager
def forking_workers(on: bool):
    """While the embedded cluster forks its workers: each child drops the command line's
    signal handlers (SIGINT back to KeyboardInterrupt, SIGTERM and SIGHUP to the default
    action, as in a spawned worker, so that its nanny can stop it) and counts its members
    from zero."""
    _FORK["workers"] = on
    try:
        yield
    finally:
        _FORK["workers"] = False


def _after_fork_in_child() -> None:
    if not _FORK["workers"]:
        return
    _FORK["workers"] = False
    import signal
    from dilaflow.ensemble import member
    member._IN_PROCESS["members"] = 0
    signal.signal(signal.SIGINT, signal.default_int_handler)
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def has_dashboard() -> bool:
    try:
        import bokeh  # noqa: F401
        return True
    except ImportError:
        return False


# -------------------------------------------------------------------- progress
class MemberProgress:
    """A bar over members: done / failed / running, time left (a terminal only)."""

    def __init__(self, total: int, manifest: dict, enabled: bool = True, *,
                 console=None):
        from dilaflow.progress import terminal_attached
        self.total = total
        self.manifest = manifest
        self.console = console        # a rich Console: shown there whatever the terminal
        self.enabled = enabled and (console is not None or terminal_attached())
        self.bar = self.task = self.client = None
        self.running = 0

    def counts(self) -> tuple[int, int]:
        st = [e["status"] for e in self.manifest["members"]]
        return st.count("done"), st.count("failed")

    def running_now(self) -> int:
        if self.client is not None:
            try:
                return sum(len(v) for v in self.client.processing().values())
            except Exception:            # noqa: BLE001  (a display detail)
                return 0
        return self.running

    def update(self) -> None:
        if self.bar is None:
            return
        done, failed = self.counts()
        self.bar.update(self.task, completed=done + failed,
                        status=f"done {done}  failed {failed}  running {self.running_now()}")

    def __enter__(self):
        if self.enabled:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, \
                TimeElapsedColumn, TimeRemainingColumn
            self.bar = Progress(TextColumn("members"), BarColumn(), MofNCompleteColumn(),
                                TextColumn("{task.fields[status]}"), TimeElapsedColumn(),
                                TimeRemainingColumn(),
                                console=self.console or Console(file=sys.stderr))
            done, failed = self.counts()
            self.task = self.bar.add_task("members", total=self.total,
                                          completed=done + failed, status="")
            self.bar.start()
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.update()
            self.bar.stop()

    @contextlib.contextmanager
    def paused(self):
        """The bar stopped (no refresh thread, stdout and stderr not redirected) while the
        cluster forks its workers: a fork copies the locks such a thread may hold in the
        middle of a write, and a worker would hang at its first line on stderr."""
        if self.bar is None:
            yield
            return
        live = self.bar.live
        transient, live.transient = live.transient, True     # erased, drawn again after
        try:
            self.bar.stop()
        finally:
            live.transient = transient
        try:
            yield
        finally:
            self.bar.start()


def summary(manifest: dict) -> str:
    st = [e["status"] for e in manifest["members"]]
    walls = [e["wall_s"] for e in manifest["members"] if e.get("wall_s")]
    mean = f", mean member wall time {sum(walls) / len(walls):.2f} s" if walls else ""
    return (f"{st.count('done')} done, {st.count('failed')} failed, "
            f"{st.count('pending')} pending of {len(st)} members{mean}")


def elapsed(t0: float) -> float:
    return time.perf_counter() - t0
