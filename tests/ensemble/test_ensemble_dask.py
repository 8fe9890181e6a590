"""Ensembles on real Dask processes: a LocalCluster of 2 worker processes (forked from a
fresh client) gives the serial run's members bit for bit; forked workers drop the command
line's signal handlers; a member's NetCDF write in a worker takes no distributed lock; a
worker killed mid-member is replaced and the member rerun; a
client killed mid-ensemble resumes; a scheduler and a worker started as separate processes
(on 127.0.0.1, free ports) are used through --scheduler."""
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from dilaflow.cli import main
from dilaflow.ensemble.report import gather
from dilaflow.ensemble.cluster import WORKER_ENV
from dilaflow.ensemble.runner import run_ensemble
from dilaflow.ensemble.spec import load_ensemble

from test_ensemble import FIELDS, K_PHI, ens_file, same_bits

SRC = Path(__file__).resolve().parents[2] / "src"
COMPARED = FIELDS + ("runout", "p_e_base_peak", "phi_final", "solid_volume", "param_K")


def env_with_src() -> dict:
    env = dict(os.environ, **WORKER_ENV)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def start_ensemble(path: Path, out: Path) -> subprocess.Popen:
    """`dilaflow ensemble path -o out` on 2 workers of its own cluster, in a new session."""
    return subprocess.Popen([sys.executable, "-m", "dilaflow", "ensemble", str(path), "-o",
                             str(out), "--workers", "2", "-q", "--no-report"],
                            env=env_with_src(), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def members_equal(a: Path, b: Path, n: int) -> bool:
    for i in range(n):
        with xr.open_dataset(a / f"members/m{i:05d}.nc") as x, \
                xr.open_dataset(b / f"members/m{i:05d}.nc") as y:
            if not same_bits(x, y, [v for v in x.data_vars]):
                return False
    return True


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The serial run of a 6-member Latin hypercube ensemble."""
    tmp = tmp_path_factory.mktemp("ref")
    path = ens_file(tmp, K_PHI, 'members = 6\nsampling = "latin_hypercube"')
    run_ensemble(load_ensemble(path), tmp / "serial", serial=True, progress=False)
    return path, tmp / "serial", gather(tmp / "serial")


def test_local_cluster_equals_serial_bit_for_bit(reference, tmp_path):
    """In a fresh client process (numba's thread pool not started) the embedded cluster
    forks its workers: they give the serial members bit for bit, and each process's
    first member is counted from zero."""
    path, serial, ref = reference
    out = tmp_path / "cluster"
    subprocess.run([sys.executable, "-m", "dilaflow", "ensemble", str(path), "-o", str(out),
                    "--workers", "2", "-q"], env=env_with_src(), check=True, timeout=600)
    assert members_equal(serial, out, 6)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["timing"]["start_method"] == "fork"
    pids = {e["pid"] for e in manifest["members"]}
    assert os.getpid() not in pids
    assert sorted(e["nth"] for e in manifest["members"] if e["nth"] == 0) == [0] * len(pids)
    assert all(set(e["phases"]) == {"case", "solve", "reduce", "write"}
               and e["start"] < e["end"] for e in manifest["members"])
    with xr.open_dataset(out / "ensemble.nc") as ds:
        assert same_bits(ref, ds, COMPARED)


def test_forked_worker_gets_default_signal_handlers_and_counts_from_zero():
    """A child forked while the cluster starts drops the command line's handlers and
    the parent's member count; another fork keeps both."""
    from dilaflow.cli import install_signal_handlers
    from dilaflow.ensemble import member
    from dilaflow.ensemble.cluster import forking_workers

    def child_state() -> int:
        pid = os.fork()
        if pid == 0:
            ok = (signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
                  and signal.getsignal(signal.SIGHUP) is signal.SIG_DFL
                  and signal.getsignal(signal.SIGINT) is signal.default_int_handler
                  and member._IN_PROCESS["members"] == 0)
            os._exit(0 if ok else 3)
        return os.WEXITSTATUS(os.waitpid(pid, 0)[1])

    previous = install_signal_handlers()
    count = member._IN_PROCESS["members"]
    member._IN_PROCESS["members"] = 5
    try:
        with forking_workers(True):
            as_worker = child_state()
        other = child_state()
    finally:
        member._IN_PROCESS["members"] = count
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    assert (as_worker, other) == (0, 3)


def test_member_write_in_a_worker_takes_no_distributed_lock(tmp_path, monkeypatch):
    """Inside a Dask task xarray would lock each NetCDF write through the scheduler
    (distributed.Lock, a round trip per acquisition); the writer uses a local lock."""
    import distributed
    from distributed import Client, LocalCluster
    from dilaflow.io.output import write_netcdf
    taken = []
    acquire = distributed.Lock.acquire
    monkeypatch.setattr(distributed.Lock, "acquire",
                        lambda self, *a, **k: taken.append(self.name) or acquire(self, *a, **k))
    ds = xr.Dataset({"h_m": ("x", np.arange(4.0))}, coords={"x": np.arange(4.0)})
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.submit(write_netcdf, ds, tmp_path / "a.nc", pure=False).result()
        client.submit(lambda p: ds.to_netcdf(p, engine="netcdf4"), tmp_path / "b.nc",
                      pure=False).result()
    assert [Path(n).name for n in taken] == ["b.nc"] * len(taken) and taken
    with xr.open_dataset(tmp_path / "a.nc") as back:
        assert back["h_m"].values.tolist() == [0.0, 1.0, 2.0, 3.0]


def test_embedded_cluster_runs_without_what_members_do_not_need():
    """The embedded cluster starts under CLUSTER_CONFIG: no work stealing, no active
    memory manager, no statistical profiler in the workers, event-loop ticks once a
    second in the scheduler, the nannies and the workers (dask's default: every 20 ms),
    the memory monitor once a second (0.1 s)."""
    from dilaflow.ensemble.cluster import embedded_cluster

    def worker_state(dask_worker):
        return (sorted(dask_worker.periodic_callbacks), dask_worker._tick_interval,
                dask_worker.periodic_callbacks["memory_monitor"].callback_time)

    def scheduler_state(dask_scheduler):
        return (sorted(dask_scheduler.extensions), dask_scheduler._tick_interval,
                dask_scheduler.extensions["amm"].running)
    cluster, client = embedded_cluster(1, "spawn")
    try:
        workers = list(client.run(worker_state).values())
        extensions, tick, amm = client.run_on_scheduler(scheduler_state)
        nannies = [(n._tick_interval, n.periodic_callbacks["memory_monitor"].callback_time)
                   for n in cluster.workers.values()]
    finally:
        client.close()
        cluster.close()
    assert len(workers) == 1
    callbacks, worker_tick, memory = workers[0]
    assert "profile" not in callbacks and "profile-cycle" not in callbacks
    assert (worker_tick, memory) == (1.0, 1000)
    assert "stealing" not in extensions and "amm" in extensions and not amm
    assert tick == 1.0
    assert nannies == [(1.0, 1000)]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_worker_killed_mid_member_is_replaced(reference, tmp_path):
    from distributed import Client, LocalCluster
    path, serial, ref = reference
    ens = load_ensemble(path)
    out = tmp_path / "fault"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, env=dict(WORKER_ENV),
                      dashboard_address=None, host="127.0.0.1") as cluster, \
            Client(cluster) as client:
        before = client.run(os.getpid)
        box = {}
        thread = threading.Thread(target=lambda: box.update(manifest=run_ensemble(
            ens, out, client=client, progress=False)))
        thread.start()
        victim = None
        while victim is None and thread.is_alive():     # the first member a worker runs
            busy = [w for w, keys in client.processing().items() if keys]
            victim = busy[0] if busy else None
            time.sleep(0.01)
        assert victim is not None
        os.kill(before[victim], signal.SIGKILL)
        thread.join()
        after = client.run(os.getpid)
    assert before[victim] not in after.values()          # the worker died and was replaced
    manifest = box["manifest"]
    assert [e["status"] for e in manifest["members"]] == ["done"] * 6
    assert sorted(p.name for p in (out / "members").iterdir()) == \
        [f"m{i:05d}.nc" for i in range(6)]
    assert members_equal(serial, out, 6)


@pytest.mark.slow
def test_forked_worker_killed_is_replaced(reference, tmp_path):
    """A worker of the embedded cluster (forked from the client) killed once it has
    finished a member: the ensemble still completes, bit for bit."""
    path, serial, ref = reference
    out = tmp_path / "forked"
    proc = start_ensemble(path, out)
    victim = None
    try:
        while proc.poll() is None and victim is None:
            try:
                man = json.loads((out / "manifest.json").read_text())
                done = [e for e in man["members"] if e["status"] == "done"]
                victim = done[0]["pid"] if done else None
            except (OSError, ValueError):
                pass
            time.sleep(0.01)
        assert victim is not None and man["timing"]["start_method"] == "fork"
        os.kill(victim, signal.SIGKILL)
        assert proc.wait(timeout=600) == 0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    manifest = json.loads((out / "manifest.json").read_text())
    assert [e["status"] for e in manifest["members"]] == ["done"] * 6
    assert not list((out / "members").glob(".*"))
    assert members_equal(serial, out, 6)


@pytest.mark.slow
def test_killed_client_resumes(reference, tmp_path):
    path, serial, ref = reference
    out = tmp_path / "resume"
    proc = start_ensemble(path, out)
    try:
        done = []
        while proc.poll() is None and not done:
            try:
                man = json.loads((out / "manifest.json").read_text())
                done = [e["index"] for e in man["members"] if e["status"] == "done"]
            except (OSError, ValueError):
                pass
            time.sleep(0.01)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)         # the client and its cluster
        proc.wait()
    assert done
    stamps = {i: os.stat(out / f"members/m{i:05d}.nc").st_mtime_ns for i in done}
    manifest = run_ensemble(load_ensemble(path), out, serial=True, progress=False)
    assert [e["status"] for e in manifest["members"]] == ["done"] * 6
    assert {i: os.stat(out / f"members/m{i:05d}.nc").st_mtime_ns for i in done} == stamps
    assert not list((out / "members").glob(".*"))
    assert same_bits(ref, gather(out), COMPARED)


@pytest.mark.slow
def test_external_scheduler_and_worker(reference, tmp_path):
    path, serial, ref = reference
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = []
    try:
        procs.append(subprocess.Popen(dask + ["--host", "127.0.0.1", "--port", str(port),
                                              "--no-dashboard"], env=env_with_src(),
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
             "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"],
            env=env_with_src(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        with Client(address, timeout="120s") as c:
            c.wait_for_workers(1, timeout=120)
        out = tmp_path / "external"
        assert main(["ensemble", str(path), "-o", str(out), "--scheduler", address,
                     "-q"]) == 0
        assert members_equal(serial, out, 6)
        with xr.open_dataset(out / "ensemble.nc") as ds:
            assert same_bits(ref, ds, COMPARED)
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()
