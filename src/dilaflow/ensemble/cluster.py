"""Run members on Dask distributed: one member is one task (``pure=False``, a key per member
and design). Without ``scheduler`` or ``client`` an embedded ``LocalCluster`` of worker
processes (one per core, one thread each, ``NUMBA_NUM_THREADS=1``) is started under
:data:`CLUSTER_CONFIG` (:func:`embedded_cluster`) and closed again; an external cluster
(``scheduler``, ``client``) keeps its own settings. A worker that dies mid-member is
replaced by its nanny and the scheduler reruns the member elsewhere (up to
``distributed.scheduler.allowed-failures`` times, then the member is recorded as failed).
The embedded cluster forks its workers from the client where that is
safe (:func:`worker_start_method`), so they start with all the client has loaded; spawned
workers load the kernels from the cache on their first member.
"""
from __future__ import annotations

import contextlib
import os
import time

from dilaflow.ensemble.member import run_member
from dilaflow.errors import DilaflowError

WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1"}

# The embedded cluster's dask settings (they hold while it starts: its scheduler, nannies
# and workers read them then). A member is one long task with no inputs, a small result
# and no dashboard page to feed, so the periodic work of distributed's servers that serves
# none of that is off or slowed down: it takes CPU from the members on a machine whose
# every core runs one (docs/ensembles.md, "Throughput", for what each cost).
CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,         # a 10 ms poll of the task's stack
    "distributed.admin.tick.interval": "1s",             # event-loop ticks, 20 ms a server
    "distributed.admin.system-monitor.interval": "2s",   # 0.5 s: host CPU, memory, I/O
    "distributed.worker.memory.monitor-interval": "1s",  # 0.1 s, in each worker and nanny
    "distributed.scheduler.work-stealing": False,        # the scheduler queues the members
    "distributed.scheduler.active-memory-manager.start": False,   # no replicated data
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.diagnostics.nvml": False,
}


def run_dask(jobs, record, bar, *, scheduler, client, n_workers, log, timing=None) -> None:
    timing = {} if timing is None else timing
    from distributed import Client, as_completed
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
                method = worker_start_method()
                timing["start_method"] = method
                with bar.paused():
                    own_cluster, own_client = embedded_cluster(n_workers, method)
                client = own_client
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


def embedded_cluster(n_workers: int | None, method: str):
    """Start the embedded ``LocalCluster`` (``n_workers`` worker processes, default one per
    core, one thread each, started by ``method``: ``fork`` or ``spawn``) under
    :data:`CLUSTER_CONFIG`, and a client of it; return both (the caller closes them)."""
    import dask
    from distributed import Client, LocalCluster
    config = {**CLUSTER_CONFIG, "distributed.worker.multiprocessing-method": method}
    with forking_workers(method == "fork"), dask.config.set(config):
        cluster = LocalCluster(n_workers=n_workers or default_workers(), threads_per_worker=1,
                               processes=True, env=dict(WORKER_ENV),
                               dashboard_address=":0" if has_dashboard() else None)
        try:
            return cluster, Client(cluster)
        except BaseException:
            cluster.close()
            raise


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
