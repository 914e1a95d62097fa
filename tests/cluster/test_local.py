"""On a 2-worker ``LocalCluster``: the same results as in this process, bit for bit and
byte for byte (the map, a seeds sweep, a reproduction, a tapered table's traces), a
task's error raised as it was, and the cluster left with nothing of a run."""

import dataclasses
import time
import warnings

import numpy as np
import pytest

from tactile.cluster import Engine, map_tasks
from tactile.errors import TactileInputError
from tactile.estimation import lookup
from tactile.reproduce import loads, runner
from tests.cluster.checks import seeds_sweep_is_the_serial_one
from tests.cluster.tasks import first_filter, refuse_three, weighted


@pytest.fixture(scope="module")
def cluster():  # type: ignore[no-untyped-def]
    """A LocalCluster of 2 workers for the module, and its client."""
    with Engine("local", 2).open() as client:
        yield client


@pytest.fixture(scope="module")
def address(cluster) -> str:  # type: ignore[no-untyped-def]
    """The fixture cluster's scheduler, as ``--scheduler`` takes it."""
    return str(cluster.scheduler.address)


def _forgotten(cluster) -> bool:  # type: ignore[no-untyped-def]
    """Whether the scheduler has released every task and datum (within 5 s)."""
    end = time.monotonic() + 5
    while cluster.run_on_scheduler(_task_count) and time.monotonic() < end:
        time.sleep(0.05)
    return cluster.run_on_scheduler(_task_count) == 0


def _task_count(dask_scheduler) -> int:  # type: ignore[no-untyped-def]
    return len(dask_scheduler.tasks)


def test_the_map_is_the_serial_map_in_input_order(cluster):
    items = [5, 3, 8, 1, 9, 2, 7]
    weights = np.linspace(0.0, 1.0, 500_000)  # 4 MB, scattered to both workers once
    on_cluster = map_tasks(cluster, weighted, items, shared={"weights": weights})
    assert on_cluster == map_tasks(None, weighted, items, shared={"weights": weights})
    assert _forgotten(cluster)


def test_the_tasks_filter_warnings_as_the_client_does(cluster):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # as tactile.cli.main does
        assert map_tasks(cluster, first_filter, [1, 2, 3]) == ["ignore"] * 3
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert map_tasks(cluster, first_filter, [1]) == ["error"]


def test_a_task_s_error_is_raised_as_it_was_and_the_run_leaves_nothing(cluster):
    with pytest.raises(TactileInputError, match="three is refused"):
        map_tasks(cluster, refuse_three, list(range(8)))
    assert _forgotten(cluster)


def _report_on_the_loop(cluster) -> None:  # type: ignore[no-untyped-def]
    """What asyncio does with a task that failed unseen, on the cluster's event loop."""
    loop = cluster.loop.asyncio_loop
    loop.call_soon_threadsafe(loop.call_exception_handler, {
        "message": "Task exception was never retrieved", "exception": KeyError("tcp://x")})
    time.sleep(0.2)


def test_what_the_cluster_s_event_loop_would_print_is_silenced(cluster, caplog):
    """A task of the loop's that failed unseen (a scatter cut short by Ctrl-C while the
    cluster closes) would print a traceback under the run's one line."""
    _report_on_the_loop(cluster)
    assert not [r for r in caplog.records if r.name == "asyncio"]
    handler = cluster.loop.asyncio_loop.get_exception_handler()
    cluster.loop.asyncio_loop.set_exception_handler(None)
    try:  # asyncio's own handler logs it: the check above can fail
        _report_on_the_loop(cluster)
        assert [r.levelname for r in caplog.records if r.name == "asyncio"] == ["ERROR"]
    finally:
        cluster.loop.asyncio_loop.set_exception_handler(handler)


def test_a_tapered_table_s_traces_in_chunks_are_the_serial_ones_bit_for_bit(cluster):
    spec = dataclasses.replace(lookup.TableSpec.shaped("rotation", taper=3.0, curvature=5.0),
                               control_nodes=4, control_max=0.3)  # fmt: skip
    rows = (np.array([0.2, 0.6]), np.array([0.05, 0.1]), np.array([0.1, 0.3]))
    whole = lookup._traced(spec, rows, None, None, 1)
    chunked = lookup._traced(spec, rows, None, cluster, 2)
    for f in dataclasses.fields(whole):
        assert np.array_equal(getattr(whole, f.name), getattr(chunked, f.name), equal_nan=True)


def test_a_seeds_sweep_on_the_cluster_is_the_serial_one_byte_for_byte(tmp_path, address):
    seeds_sweep_is_the_serial_one(tmp_path, range(4, 7), "--scheduler", address)


def test_a_reproduction_on_the_cluster_is_the_serial_one_byte_for_byte(tmp_path, address):
    fig = next(f for f in loads.FIGURES if f.name == "fig09")
    fig = dataclasses.replace(fig, cases=tuple(loads.HistoryCase("translation", m, 0.2)
                                               for m in (0.1, 0.3, 0.5)))  # fmt: skip
    serial = runner.run_reproduction(tmp_path / "one", figures=[fig])
    distributed = runner.run_reproduction(tmp_path / "two", figures=[fig],
                                          engine=Engine(address))  # fmt: skip
    assert serial.success and distributed.success
    names = sorted(p.name for p in serial.files if p.suffix in (".csv", ".md"))
    assert names == sorted(p.name for p in distributed.files if p.suffix in (".csv", ".md"))
    assert "fig09_macro_friction.csv" in names
    for name in names:
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "two" / name).read_bytes()


def test_the_cli_starts_and_closes_a_local_cluster_of_its_own(tmp_path):
    """``--workers 2``: a LocalCluster of the command's own, the same files as serially."""
    seeds_sweep_is_the_serial_one(tmp_path, range(3), "--workers", "2")
