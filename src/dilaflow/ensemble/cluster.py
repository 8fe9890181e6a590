"""Run members on Dask distributed, one task a member: an external cluster (``scheduler``,
``client``) as it is, else an embedded ``LocalCluster`` under :data:`CLUSTER_CONFIG`, its
workers forked where that is safe (docs/ensembles.md, "Running")."""
from __future__ import annotations

import contextlib
import os
import time

from dilaflow.ensemble.member import run_member
from dilaflow.errors import DilaflowError

WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1"}

# The embedded cluster's dask settings, read while it starts (why each: docs/ensembles.md)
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


def run_dask(jobs, record, bar, *, scheduler, client, n_workers, log, timing) -> None:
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
    """How the embedded cluster starts its workers: ``fork`` where this process can be
    copied safely (the platform has it, numba's thread pool is not started here: it does
    not survive a fork), so that they inherit the kernels it has loaded; else ``spawn``."""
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
