"""A real cluster on this machine: ``dask scheduler`` and two ``dask worker`` processes
on free localhost ports, started and stopped here (nothing left running); a worker
killed mid-task; and Ctrl-C on a command running its own LocalCluster."""

import os
import pathlib
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

from tactile.cluster import ClusterError, Engine, map_tasks
from tests.cluster.checks import seeds_sweep_is_the_serial_one
from tests.cluster.tasks import die, slow_square

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow

ROOT = pathlib.Path(__file__).resolve().parents[2]
DASK = pathlib.Path(sys.executable).with_name("dask")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _group(pgid: int) -> list[int]:
    """The live processes of process group ``pgid`` (a zombie waiting to be reaped by
    whoever inherited it is not live)."""
    found = []
    for entry in pathlib.Path("/proc").iterdir():
        try:
            state, _, group = (entry / "stat").read_text().rsplit(")", 1)[1].split()[:3]
        except (OSError, ValueError):
            continue
        if int(group) == pgid and state != "Z":
            found.append(int(entry.name))
    return found


def _gone(pgid: int, timeout: float) -> bool:
    """Whether the process group ``pgid`` has no live process left (within ``timeout`` s)."""
    end = time.monotonic() + timeout
    while _group(pgid):
        if time.monotonic() > end:
            return False
        time.sleep(0.05)
    return True


def _start(*argv: str) -> subprocess.Popen:
    """``dask ARGV`` in a process group of its own (a worker's nanny and its child), the
    repository on its path, so that the tests' task functions import."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([str(DASK), *argv], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)  # fmt: skip


@pytest.fixture(scope="module")
def scheduler():  # type: ignore[no-untyped-def]
    """The address of a ``dask scheduler`` with two one-thread ``dask worker`` processes."""
    address = f"tcp://127.0.0.1:{_free_port()}"
    procs = []
    try:
        procs.append(_start("scheduler", "--host", "127.0.0.1", "--port",
                            address.rsplit(":", 1)[1], "--no-dashboard"))  # fmt: skip
        for _ in range(2):
            procs.append(_start("worker", address, "--nthreads", "1", "--no-dashboard",
                                "--memory-limit", "2GiB"))  # fmt: skip
        end = time.monotonic() + 60
        while True:  # the scheduler's port opens before it takes clients
            try:
                with Engine(address).open() as client:
                    client.wait_for_workers(2, timeout=60)
                break
            except ValueError:  # TactileInputError: not up yet
                if time.monotonic() > end:
                    raise
                time.sleep(0.2)
        yield address
    finally:  # each whole group (a nanny and its worker): nothing of theirs is kept
        for proc in procs:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
        assert all(_gone(proc.pid, 5) for proc in procs), "a dask process outlived the test"


def test_a_seeds_sweep_on_a_running_scheduler_is_the_serial_one(tmp_path, scheduler):
    seeds_sweep_is_the_serial_one(tmp_path, range(3), "--scheduler", scheduler)


def test_the_estimator_benchmark_on_a_running_scheduler_is_the_serial_one(tmp_path, scheduler):
    """The suite's sweeps made on the cluster are the serial ones, bit for bit; every
    run's estimates and scores, and every row, over TCP as in this process (the times
    aside; the workers warm up inside their runs): a single post whisked, one translated,
    one drive, the four built-ins."""
    import numpy as np

    from tactile.bench.estimator import estimator_benchmark
    from tactile.bench.suite import SuiteSpec, generate_sweeps, load_suite

    spec = SuiteSpec("tcp", distances=(0.5,), radii=(0.1,), mus=(0.2,), translations=1,
                     fields=0, tapers=0, curves=0, drives=1, levels=(0.01,), draws=1,
                     frames=(40, 40))  # fmt: skip
    with Engine(scheduler).open() as client:
        remote = generate_sweeps(spec, cluster=client)
    for a, b in zip(load_suite(spec, directory=tmp_path).sweeps, remote, strict=True):
        assert a.name == b.name and a.params == b.params
        for x, y in ((a.frames.loads, b.frames.loads), (a.frames.base, b.frames.base),
                     (a.truth, b.truth), (a.bound, b.bound)):  # fmt: skip
            assert x.tobytes() == y.tobytes() and not np.isnan(x).all()
    docs = [estimator_benchmark({}, suite=spec, directory=tmp_path, knobs={}, engine=engine)
            for engine in (None, Engine(scheduler))]  # fmt: skip

    def untimed(rows):  # type: ignore[no-untyped-def]
        return [{k: v for k, v in r.items() if not k.startswith("us_")} for r in rows]

    serial, tcp = docs
    assert len(serial["runs"]) == 3 * 4 and all(r["status"] == "ok" for r in serial["runs"])
    assert untimed(tcp["runs"]) == untimed(serial["runs"])
    assert untimed(tcp["rows"]) == untimed(serial["rows"])
    assert serial["warmup"] and not tcp["warmup"]


def test_a_worker_killed_mid_task_is_replaced_and_the_results_are_the_same(scheduler):
    killed: list[int] = []
    with Engine(scheduler).open() as client:
        pids = client.run(os.getpid)  # worker address -> its process

        def kill_a_busy_worker() -> None:
            end = time.monotonic() + 10
            while time.monotonic() < end:
                busy = [a for a, keys in client.processing().items() if keys and a in pids]
                if busy:
                    time.sleep(0.1)  # inside its task (0.5 s)
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    killed.append(pids[busy[0]])
                    return
                time.sleep(0.02)

        killer = threading.Thread(target=kill_a_busy_worker)
        killer.start()
        results = map_tasks(client, slow_square, list(range(6)), shared={"seconds": 0.5})
        killer.join()
        client.wait_for_workers(2, timeout=30)  # the nanny has started a new one
    assert [value for value, _ in results] == [i * i for i in range(6)]
    assert len(killed) == 1
    with pytest.raises(ProcessLookupError):
        os.kill(killed[0], 0)
    assert killed[0] not in {pid for _, pid in results}  # its tasks were run again


def test_ctrl_c_on_a_local_cluster_run_is_one_line_and_leaves_nothing(tmp_path):
    """SIGINT to the command's process group, its workers included, mid-run."""
    scene = (ROOT / "scenes" / "single_post_whisk.toml").read_text()
    (tmp_path / "s.toml").write_text(scene)
    proc = subprocess.Popen(
        [sys.executable, "-m", "tactile.cli", "sweep", str(tmp_path / "s.toml"), "--out",
         str(tmp_path / "o.csv"), "--seeds", "0:60", "--workers", "2"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    try:
        time.sleep(3.0)  # the cluster is up and sweeping (60 tasks take some 6 s)
        assert proc.poll() is None
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert (proc.returncode, err, out) == (130, "tactile: interrupted\n", "")
    assert _gone(proc.pid, 10), "a worker outlived the interrupted run"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


def test_a_task_whose_workers_keep_dying_is_a_cluster_error():
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with Engine("local", 1).open() as client, pytest.raises(ClusterError, match="dying"):
            map_tasks(client, die, [1])
