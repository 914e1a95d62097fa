"""The Dask adapter: where independent tasks run.

This is the only module of tactile that imports dask and distributed (the optional extra
``tactile[cluster]``), and only when a run asks for a cluster. An :class:`Engine` says
where a run's tasks go:

* ``serial``: in this process, one after the other (no Dask);
* ``local``: a ``distributed.LocalCluster`` started by :meth:`Engine.open`, of
  ``workers`` processes with one thread each (tactile's tasks hold the GIL in numpy
  and Python), closed when the run ends;
* ``tcp://HOST:PORT``: a running ``dask scheduler`` and whatever ``dask worker``
  processes joined it (docs/cluster.md).

:func:`map_tasks` runs a pure, top-level function over a list of task items and returns
the results in input order, whatever the engine: a task's result depends on its item
alone, so the serial and the distributed runs give the same results.

Dask behaviours this module relies on or works around:

* a task whose worker dies (killed, out of memory, its machine lost) is rescheduled by
  the scheduler on another worker, up to ``distributed.scheduler.allowed-failures``
  times (3 by default), then fails with ``KilledWorker`` (raised here as
  :class:`ClusterError`); ``retries=`` (:data:`RETRIES`) re-runs a task that raised;
* ``Client.map`` names a task by a hash of its function and arguments unless told
  otherwise; the tasks get explicit keys instead (:func:`task_keys`: the function's
  name, a random token per call, the item's place in the list), unique even when other
  clients share the scheduler, which Dask requires of keys set by hand;
* an argument of ``Client.map`` is pickled into every task; the arrays every task reads
  (``shared=``) are scattered to every worker once (``broadcast=True``) and passed as
  futures, which the workers resolve locally;
* a worker may receive a numpy array unaligned (a view at any offset of the message it
  came in), where numpy's reductions round differently; a task is given aligned copies
  (:func:`_aligned`), so that it computes what it would in this process, and runs under
  this process's warning filters (:func:`_on_worker`);
* a ``Client`` pointed at a port where something that is not a scheduler listens waits
  forever for its handshake, whatever its ``timeout``: :meth:`Engine.open` first
  completes the handshake itself within :data:`CONNECT_TIMEOUT`;
* an interrupt or an error cancels every task of the run, and the client (and the
  ``LocalCluster``, with its worker processes) is closed on every way out; Ctrl-C
  reaches the ``LocalCluster``'s worker processes too (one process group), which ignore
  it (:func:`_forked_workers`); the ``LocalCluster``'s logs are silenced (a cancelled
  task logs a warning, the workers' death an error), since what a run needs to say it
  raises; so is what its event loop reports of its own tasks (a scatter interrupted
  while the cluster closes fails in the scheduler, whose asyncio task then prints
  "Task exception was never retrieved" and a traceback).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import signal
import socket
import threading
import uuid
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar
from urllib.parse import urlsplit

from tactile.errors import TactileInputError

if TYPE_CHECKING:
    from distributed import Client

    from tactile.progress import Progress

__all__ = ["Engine", "ClusterError", "SERIAL", "map_tasks", "task_keys", "CONNECT_TIMEOUT",
           "RETRIES"]  # fmt: skip

#: Seconds to reach a ``tcp://`` scheduler and complete its handshake.
CONNECT_TIMEOUT = 5.0

#: Times a task that raised is run again (Dask's ``retries=``); a task whose worker died
#: is rescheduled by the scheduler regardless (module docstring).
RETRIES = 2

_T = TypeVar("_T")


class ClusterError(RuntimeError):
    """A run failed for a reason of the cluster's, not of its tasks: a task whose workers
    kept dying, a scheduler that went away. The message says which."""


@dataclass(frozen=True)
class Engine:
    """Where a run's tasks go.

    Parameters
    ----------
    scheduler : str
        ``"serial"`` (this process), ``"local"`` (a ``LocalCluster`` started for the
        run) or ``"tcp://HOST:PORT"`` (a running ``dask scheduler``).
    workers : int, optional
        ``local`` only: worker processes (default ``os.cpu_count()``). A running
        scheduler has the workers that joined it.

    Raises
    ------
    TactileInputError
        Naming ``--scheduler`` or ``--workers`` and the value.
    """

    scheduler: str = "serial"
    workers: int | None = None

    def __post_init__(self) -> None:
        if self.scheduler not in ("serial", "local"):
            _check_address(self.scheduler)
        if self.workers is None:
            return
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1:
            raise TactileInputError(f"--workers: must be a positive integer, got {self.workers!r}")
        if self.scheduler != "local":
            raise TactileInputError(f"--workers: only with --scheduler local (a running "
                                    f"scheduler has the workers that joined it), got "
                                    f"--scheduler {self.scheduler}")  # fmt: skip

    @classmethod
    def from_flags(cls, workers: int | None, scheduler: str | None) -> Engine:
        """The engine of the flags ``--workers`` and ``--scheduler``: neither is
        ``serial``, ``--workers`` alone is ``local``."""
        if scheduler is None:
            return cls() if workers is None else cls("local", workers)
        return cls(scheduler, workers)

    @contextlib.contextmanager
    def open(self) -> Iterator[Client | None]:
        """Start or reach the cluster; within, its client (``None`` for ``serial``).

        Raises
        ------
        TactileInputError
            If Dask is not installed, or a ``tcp://`` scheduler does not answer within
            :data:`CONNECT_TIMEOUT` (naming ``--scheduler`` and the address).
        """
        if self.scheduler == "serial":
            yield None
            return
        distributed = _import_distributed(self.scheduler)
        if self.scheduler != "local":
            _handshake(self.scheduler)
            try:
                client = distributed.Client(self.scheduler, timeout=CONNECT_TIMEOUT,
                                            set_as_default=False)  # fmt: skip
            except OSError as exc:
                raise _unreachable(self.scheduler, exc) from None
            with client:
                yield client
            return
        with _forked_workers(distributed), contextlib.ExitStack() as stack:
            with _signals_held():  # a cluster half started cannot be closed
                # The scheduler's HTTP server on a free local port: by default it takes
                # 8787, and a second cluster on the machine warns that it is in use.
                local = stack.enter_context(distributed.LocalCluster(
                    n_workers=self.workers or os.cpu_count() or 1, threads_per_worker=1,
                    processes=True, dashboard_address="127.0.0.1:0",
                    silence_logs=logging.CRITICAL,
                ))  # fmt: skip
                client = stack.enter_context(distributed.Client(local, set_as_default=False))
                local.loop.asyncio_loop.set_exception_handler(_to_silenced_log)
            try:
                yield client
            finally:
                with _signals_held():  # nor one half closed
                    stack.close()


SERIAL = Engine()


def _to_silenced_log(loop: asyncio.AbstractEventLoop, context: dict[str, Any]) -> None:
    """A ``LocalCluster`` event loop's exception handler: what the loop would print
    goes to distributed's log, which the cluster silences."""
    logging.getLogger("distributed").debug("event loop: %s", context.get("message"),
                                           exc_info=context.get("exception"))  # fmt: skip


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Within: SIGINT and SIGTERM wait in this thread, and for good in the threads
    started within (Dask's event loop and its helpers); on the way out this thread
    takes those that came meanwhile (an interrupt is then raised, as it would have been).
    """
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)


@contextlib.contextmanager
def _forked_workers(distributed: Any) -> Iterator[None]:
    """Within: a ``LocalCluster``'s worker processes are forked from a fork server that
    ignores SIGINT, and so ignore it too, from their first instruction.

    Ctrl-C sends SIGINT to the whole process group, where each worker process would
    print a traceback; the client, which it interrupts, cancels their tasks and closes
    them instead. A worker spawned afresh (Dask's default) could not ignore it before
    its own code runs. The fork server starts, once per process, with SIGINT ignored
    for the moment it takes to start (only the main thread can set a signal handler;
    elsewhere it starts as it is); it imports distributed once for every worker.

    The workers also run without Dask's statistical profiler, which samples every
    thread's stack every 10 ms and so competes with tactile's tasks for the GIL (30
    sweeps of the built-in scene on one worker: 1.41 times the serial time with it, 1.26
    without).
    """
    import multiprocessing.forkserver

    import dask

    with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver",
                          "distributed.worker.profile.enabled": False}):
        distributed.utils.get_mp_context()  # the fork server's imports
        if threading.current_thread() is threading.main_thread():
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                multiprocessing.forkserver.ensure_running()
            finally:
                signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)
        yield


def _check_address(address: str) -> None:
    """Refuse a scheduler that is neither ``local`` nor ``tcp://HOST:PORT``."""
    expected = "must be 'local' or tcp://HOST:PORT"
    try:
        parts = urlsplit(address)
        port = parts.port
    except ValueError as exc:  # a port out of range or not a number
        raise TactileInputError(f"--scheduler: {expected} ({exc}), got {address!r}") from None
    if (parts.scheme != "tcp" or not parts.hostname or not port or parts.path
            or parts.query or parts.fragment or parts.username is not None):  # fmt: skip
        raise TactileInputError(f"--scheduler: {expected}, got {address!r}")


def _import_distributed(scheduler: str) -> Any:
    try:
        import distributed
    except ImportError:
        raise TactileInputError(f"--scheduler {scheduler}: needs Dask, which is not "
                                f"installed: pip install 'tactile[cluster]'") from None  # fmt: skip
    return distributed


def _unreachable(address: str, exc: OSError) -> TactileInputError:
    reason = "timed out" if isinstance(exc, TimeoutError) else exc.strerror or str(exc)
    return TactileInputError(f"--scheduler: no Dask scheduler answered at {address!r} within "
                             f"{CONNECT_TIMEOUT:g} s: {reason}")  # fmt: skip


def _handshake(address: str) -> None:
    """Connect to ``address`` and complete Dask's handshake within
    :data:`CONNECT_TIMEOUT`, or raise :class:`TactileInputError`.

    A plain socket first: Dask's own connect retries a refused connection or an unknown
    host until its timeout, where the socket fails at once with the reason.
    """
    from distributed.comm.core import connect

    async def shake() -> None:
        comm = await asyncio.wait_for(connect(address, timeout=CONNECT_TIMEOUT),
                                      CONNECT_TIMEOUT)  # fmt: skip
        await comm.close()

    parts = urlsplit(address)
    try:
        socket.create_connection((parts.hostname, parts.port), CONNECT_TIMEOUT).close()
        asyncio.run(shake())
    except OSError as exc:  # asyncio's TimeoutError and socket.gaierror among them
        raise _unreachable(address, exc) from None


def _on_worker(item: Any, fn: Callable[..., _T], context: tuple[list[Any], dict[str, Any]]
               ) -> _T:  # fmt: skip
    """``fn(item, **shared)`` on a worker, ``context`` being ``(filters, shared)``: under
    the client's warning filters (its ``warnings.filters``, which a worker process does
    not inherit), with aligned copies of the numpy arrays that arrived unaligned
    (:func:`_aligned`)."""
    filters, shared = context
    with warnings.catch_warnings():
        warnings.filters[:] = filters  # type: ignore[index]  # a list, typed a Sequence
        return fn(_aligned(item), **{name: _aligned(value) for name, value in shared.items()})


def _aligned(value: Any) -> Any:
    """``value``, or an aligned copy of it if it is a numpy array that is not aligned;
    a plain tuple or list of such values element by element.

    Dask hands a worker the arrays it deserialises as views of the message's buffer, at
    any byte offset, and numpy reduces an unaligned float array along another loop than
    an aligned one: ``sum`` of the same values then differs in the last bit, and a task
    would not give the serial run's result.
    """
    if type(value) in (tuple, list):  # not a named tuple: its fields are its own
        return type(value)(_aligned(v) for v in value)
    flags = getattr(value, "flags", None)
    if flags is not None and not getattr(flags, "aligned", True):
        return value.copy()
    return value


def task_keys(fn: Callable[..., Any], count: int) -> list[str]:
    """Dask keys of ``count`` tasks of ``fn``: ``NAME-TOKEN-INDEX``, a random token per
    call, so that runs sharing a scheduler never share a key."""
    token = uuid.uuid4().hex[:12]
    name = getattr(fn, "__name__", "task")
    return [f"{name}-{token}-{i}" for i in range(count)]


def map_tasks(
    cluster: Client | None,
    fn: Callable[..., _T],
    items: Sequence[Any],
    *,
    shared: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
) -> list[_T]:
    """``[fn(item, **shared) for item in items]``, on the cluster or in this process.

    Parameters
    ----------
    cluster : distributed.Client or None
        The client of :meth:`Engine.open`; ``None`` runs the tasks here, in order.
    fn : callable
        A pure function defined at the top level of a module the workers can import
        (Dask pickles it by reference): its result depends on its arguments alone.
    items : sequence
        One picklable item per task.
    shared : mapping of str, optional
        Keyword arguments of every task (large arrays, tables): scattered to every
        worker once, not pickled per task.
    progress : tactile.progress.Progress, optional
        Advanced by one per completed task (its ``total`` is the caller's).

    Returns
    -------
    list
        The results, in the order of ``items``.

    Raises
    ------
    Exception
        The first exception a task raised (after :data:`RETRIES` runs), as it was raised;
        the other tasks are cancelled.
    ClusterError
        A task whose workers kept dying, or a scheduler lost mid-run.
    """
    shared = dict(shared or {})
    if cluster is None:
        results = []
        for item in items:
            results.append(fn(item, **shared))
            if progress is not None:
                progress.advance(1)
        return results
    from distributed import as_completed
    from distributed.client import FutureCancelledError
    from distributed.scheduler import KilledWorker

    context: list[Any] = []
    futures: list[Any] = []
    try:
        # One datum, the shared values and the warning filters, on every worker; a list
        # of one, since scatter spreads the elements of a list it is given.
        context = cluster.scatter([(list(warnings.filters), shared)], broadcast=True,
                                  hash=False)  # fmt: skip
        futures = cluster.map(_on_worker, items, fn=fn, context=context[0],
                              key=task_keys(fn, len(items)), retries=RETRIES)  # fmt: skip
        for future in as_completed(futures, loop=cluster.loop):
            if future.status != "finished":
                future.result()  # raises the task's exception
            if progress is not None:
                progress.advance(1)
        return list(cluster.gather(futures))  # in one batch, not a round trip each
    except KilledWorker as exc:
        raise ClusterError(f"a task's workers kept dying: {exc}") from None
    except FutureCancelledError as exc:
        raise ClusterError(f"the cluster was lost mid-run: {exc}") from None
    finally:  # the run's tasks and data leave the cluster, on every way out
        with contextlib.suppress(Exception):
            cluster.cancel([*futures, *context], force=True)
