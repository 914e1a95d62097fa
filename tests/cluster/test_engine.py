"""The engine without a cluster: the flags, the addresses refused and unreachable, the
serial map, and the CLI's one-line errors (no Dask cluster is started here)."""

import json
import pathlib
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from tactile.cluster import SERIAL, Engine, map_tasks, task_keys
from tactile.errors import TactileInputError
from tactile.progress import Progress
from tests.cluster.tasks import refuse_three, weighted
from tests.strategies import TINY_SCENE, run_cli

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(("workers", "scheduler", "engine"), [
    (None, None, SERIAL),
    (2, None, Engine("local", 2)),
    (None, "local", Engine("local")),
    (3, "local", Engine("local", 3)),
    (None, "tcp://127.0.0.1:8786", Engine("tcp://127.0.0.1:8786")),
    (None, "tcp://[::1]:8786", Engine("tcp://[::1]:8786")),
])  # fmt: skip
def test_the_flags_name_the_engine(workers, scheduler, engine):
    assert Engine.from_flags(workers, scheduler) == engine


@pytest.mark.parametrize(("workers", "scheduler", "flag"), [
    (0, None, "--workers"), (-1, "local", "--workers"), (True, "local", "--workers"),
    (2, "tcp://127.0.0.1:8786", "--workers"),
    (None, "serial-ish", "--scheduler"), (None, "tcp://host", "--scheduler"),
    (None, "tcp://host:0", "--scheduler"), (None, "tcp://host:99999", "--scheduler"),
    (None, "tcp://host:8786/path", "--scheduler"), (None, "http://host:8786", "--scheduler"),
    (None, "tcp://user@host:8786", "--scheduler"), (None, "tcp://:8786", "--scheduler"),
])  # fmt: skip
def test_bad_flags_are_refused_naming_the_flag(workers, scheduler, flag):
    with pytest.raises(TactileInputError, match=f"^{flag}: "):
        Engine.from_flags(workers, scheduler)


def test_the_serial_map_keeps_the_order_and_passes_the_shared_arguments():
    bar = Progress("test", 5, enabled=False)
    out = map_tasks(None, weighted, [3, 1, 4, 1, 5], shared={"weights": np.ones(4)},
                    progress=bar)  # fmt: skip
    assert out == [12.0, 4.0, 16.0, 4.0, 20.0]
    assert bar.done == 5


def test_the_serial_map_raises_a_task_s_error_as_it_was():
    with pytest.raises(TactileInputError, match="three is refused"):
        map_tasks(None, refuse_three, [1, 2, 3, 4])


def test_the_serial_engine_opens_no_cluster():
    with SERIAL.open() as cluster:
        assert cluster is None


def test_a_cluster_without_dask_installed_is_one_line_naming_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    with pytest.raises(TactileInputError, match=r"needs Dask.*tactile\[cluster\]"):
        with Engine("local", 2).open():
            pass


def test_task_keys_are_unique_per_call_and_ordered():
    a, b = task_keys(weighted, 3), task_keys(weighted, 3)
    assert not set(a) & set(b)
    assert [k.rsplit("-", 1)[1] for k in a] == ["0", "1", "2"]
    assert all(k.startswith("weighted-") for k in a)


# -- unreachable schedulers ---------------------------------------------------------------


def _refused_port() -> int:
    """A port on this machine where nothing listens (bound, then closed)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _tactile(argv: list[str]) -> tuple[int, list[str], float]:
    """``tactile ARGV`` in a process of its own: status, stderr lines, seconds."""
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "tactile.cli", *argv], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    return proc.returncode, proc.stderr.splitlines(), time.monotonic() - start


@pytest.mark.parametrize("address", [
    "tcp://127.0.0.1:{refused}", "tcp://no-such-host.invalid:8786", "tcp://127.0.0.1",
    "tcp//127.0.0.1:8786",
])  # fmt: skip
def test_a_bad_scheduler_is_one_line_and_exit_2_within_10_s(tmp_path, address):
    address = address.format(refused=_refused_port())
    (tmp_path / "s.toml").write_text(TINY_SCENE)
    start = time.monotonic()
    status, _, text = run_cli(["sweep", str(tmp_path / "s.toml"), "--out",
                               str(tmp_path / "o.csv"), "--seeds", "0:2",
                               "--scheduler", address])  # fmt: skip
    seconds = time.monotonic() - start
    err = text.splitlines()
    assert status == 2
    assert len(err) == 1 and err[0].startswith("tactile: error: --scheduler: ")
    assert repr(address) in err[0]
    assert seconds < 10
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


@pytest.mark.slow
def test_a_listener_that_is_no_scheduler_times_out_within_10_s(tmp_path):
    """Something listens but never answers Dask's handshake: the connect timeout ends it."""
    (tmp_path / "s.toml").write_text(TINY_SCENE)
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen()
        address = f"tcp://127.0.0.1:{silent.getsockname()[1]}"
        status, err, seconds = _tactile(["reproduce", "--out", str(tmp_path / "r"),
                                         "--scheduler", address])  # fmt: skip
    assert (status, len(err)) == (2, 1)
    assert err[0] == (f"tactile: error: --scheduler: no Dask scheduler answered at "
                      f"{address!r} within 5 s: timed out")  # fmt: skip
    assert seconds < 10


# -- the CLI's flags ----------------------------------------------------------------------


@pytest.mark.parametrize(("argv", "flag"), [
    (["--workers", "2"], "--workers"),
    (["--scheduler", "local"], "--scheduler"),
    (["--seeds", "3:3"], "--seeds"), (["--seeds", "4:2"], "--seeds"),
    (["--seeds", "-1:2"], "--seeds"), (["--seeds", "a:b"], "--seeds"),
    (["--seeds", "2"], "--seeds"),
    (["--seeds", "0:2", "--no-noise"], "--no-noise"),
    (["--seeds", "0:2", "--rrd", "x.rrd"], "--rrd"),
    (["--seeds", "0:2", "--workers", "0"], "--workers"),
])  # fmt: skip
def test_sweep_refuses_bad_engine_and_seed_flags_in_one_line(tmp_path, monkeypatch, argv, flag):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text(TINY_SCENE)
    status, out, err = run_cli(["sweep", "s.toml", "--out", "o.csv", *argv])
    assert (status, out) == (2, "")
    assert err.count("\n") == 1 and err.startswith("tactile: error: ") and f" {flag}: " in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


def test_reproduce_takes_jobs_or_workers_not_both(tmp_path):
    status, _, err = run_cli(["reproduce", "--out", str(tmp_path / "r"), "--jobs", "2",
                              "--workers", "2"])  # fmt: skip
    assert status == 2 and err.startswith("tactile: error: --jobs: ")


def test_a_seeds_sweep_in_this_process_writes_one_csv_per_seed(tmp_path, monkeypatch):
    """Seed 1 of ``--seeds`` is the scene's own sweep (its sensor seed is 1), byte for byte."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text(TINY_SCENE)
    assert run_cli(["sweep", "s.toml", "--out", "own.csv"])[0] == 0
    status, out, _ = run_cli(["sweep", "s.toml", "--out", "o.csv", "--seeds", "0:3"])
    assert status == 0
    names = ["o-seed0.csv", "o-seed1.csv", "o-seed2.csv"]
    assert '"out": ' + str(names).replace("'", '"') in out
    texts = [(tmp_path / n).read_bytes() for n in names]
    assert texts[1] == (tmp_path / "own.csv").read_bytes()
    assert len(set(texts)) == 3  # the noise differs by seed


def test_several_scenes_write_one_csv_each_the_bytes_of_their_own_sweeps(tmp_path, monkeypatch):
    """Each scene's CSV is its sweep alone (with ``--no-noise`` too), whatever its place in
    the call; with ``--seeds``, one per scene and seed, scene by scene."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a.toml").write_text(TINY_SCENE)
    (tmp_path / "b.toml").write_text(TINY_SCENE.replace("seed = 1", "seed = 5"))
    for flags in ([], ["--no-noise"]):
        for name in "ab":
            assert run_cli(["sweep", f"{name}.toml", "--out", f"own-{name}.csv", *flags])[0] == 0
        status, out, err = run_cli(["sweep", "b.toml", "a.toml", "--out", "o.csv", *flags])
        assert (status, err) == (0, "")
        assert json.loads(out)["out"] == ["o-b.csv", "o-a.csv"]
        for name in "ab":
            assert (tmp_path / f"o-{name}.csv").read_bytes() == (
                tmp_path / f"own-{name}.csv").read_bytes()
    status, out, _ = run_cli(["sweep", "a.toml", "b.toml", "--out", "s.csv", "--seeds", "0:2"])
    assert status == 0
    assert json.loads(out)["out"] == ["s-a-seed0.csv", "s-a-seed1.csv", "s-b-seed0.csv",
                                      "s-b-seed1.csv"]  # fmt: skip
    # Seed 1 of scene a is its own sensor seed; seed 0 of a and of b are the same scene.
    assert (tmp_path / "s-a-seed1.csv").read_bytes() != (tmp_path / "s-a-seed0.csv").read_bytes()
    assert (tmp_path / "s-a-seed0.csv").read_bytes() == (tmp_path / "s-b-seed0.csv").read_bytes()


@pytest.mark.parametrize(("argv", "flag"), [
    (["a.toml", "sub/a.toml"], "scene"),
    (["a.toml", "b.toml", "--rrd", "x.rrd"], "--rrd"),
    (["a.toml", "missing.toml"], "scene"),
])  # fmt: skip
def test_several_scenes_refuse_what_would_collide_or_is_missing(tmp_path, monkeypatch, argv,
                                                                flag):  # fmt: skip
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    for name in ("a.toml", "b.toml", "sub/a.toml"):
        (tmp_path / name).write_text(TINY_SCENE)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    status, out, err = run_cli(["sweep", *argv, "--out", "o.csv"])
    assert (status, out) == (2, "")
    assert err.count("\n") == 1 and err.startswith("tactile: error: ")
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_importing_the_adapter_and_the_cli_imports_no_dask():
    code = ("import sys, tactile.cluster, tactile.cli, tactile.reproduce.runner; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout  # fmt: skip
    assert out.strip() == "[]"


@pytest.mark.parametrize(("argv", "line"), [
    (["bench", "contact", "--workers", "2"], "--workers: only for 'bench estimator'"),
    (["bench", "sweep", "--scheduler", "local"], "--scheduler: only for 'bench estimator'"),
    (["bench", "estimator", "--workers", "0"], "--workers: must be a positive integer, got 0"),
    (["bench", "estimator", "--scheduler", "tcp://x"], "--scheduler: must be 'local' or "
     "tcp://HOST:PORT, got 'tcp://x'"),
])  # fmt: skip
def test_bench_takes_the_engine_flags_for_the_estimator_only(argv, line):
    assert run_cli(argv) == (2, "", f"tactile: error: {line}\n")


def test_bench_estimator_hands_its_engine_to_the_benchmark(monkeypatch):
    import tactile.bench.estimator

    given = {}

    class Handed(Exception):
        pass

    def benchmark(*args, **kwargs):  # type: ignore[no-untyped-def]
        given.update(kwargs)
        raise Handed

    monkeypatch.setattr(tactile.bench.estimator, "estimator_benchmark", benchmark)
    with pytest.raises(Handed):
        run_cli(["bench", "estimator", "--quick", "--workers", "3"])
    assert given["engine"] == Engine("local", 3)
    with pytest.raises(Handed):
        run_cli(["bench", "estimator", "--quick"])
    assert given["engine"] == SERIAL


def test_a_cluster_that_fails_a_run_is_one_line_and_exit_1(tmp_path, monkeypatch):
    import tactile.cluster

    def fail(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise tactile.cluster.ClusterError("a task's workers kept dying: KilledWorker")

    monkeypatch.setattr(tactile.cluster, "map_tasks", fail)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text(TINY_SCENE)
    assert run_cli(["sweep", "s.toml", "--out", "o.csv", "--seeds", "0:2"]) == (
        1, "", "tactile: cluster: a task's workers kept dying: KilledWorker\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]
