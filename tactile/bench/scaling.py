"""Scaling of one task list: in this process, and on local Dask clusters of 1 and 2 workers.

The tasks are those of ``tactile sweep --seeds``
(:func:`tactile.simulate.sweep_csv`): the built-in scene
(:func:`tactile.scene.default_scene`, 501 frames) swept once per seed, ``seeds`` tasks
in all, mapped with :func:`tactile.cluster.map_tasks` on each :class:`ScalingConfig`
engine. Every repeat starts from a cold state: each cluster is started afresh, and
every process that sweeps (this one for the serial engine, each worker for a cluster)
first sweeps one task untimed, to import what sweeping needs (this process has it
imported already), then clears its caches (:func:`tactile.bench.timing.clear_caches`),
so no engine reuses another's or an earlier repeat's work, and the map times the same
work on every engine. The workers' warm-up counts in their start-up. Speed is reported,
never asserted.

Rows (one per engine)
---------------------
``engine``, ``workers``
    ``serial`` (no Dask) or ``local``, and its worker processes.
``map_s``
    Median wall time of the map alone, the cluster running, s.
``start_s``
    Median wall time to start, warm and close the cluster, s (the serial engine's
    warm-up alone).
``per_task_ms``
    ``map_s`` per task, ms.
``vs_serial``
    ``map_s`` over the serial engine's: above 1 is slower (a 1-worker cluster's is its
    overhead), below 1 faster.
``speedup``
    The 1-worker cluster's ``map_s`` over this one's (strong scaling).
``identical``
    Every task's result (the CSV text and its summary) equals the serial run's.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tactile.bench.report import column, document, finished, heading, table
from tactile.bench.timing import clear_caches, progress_note

__all__ = ["ScalingConfig", "FULL", "QUICK", "scaling_benchmark", "format_report"]


@dataclass(frozen=True)
class ScalingConfig:
    """What :func:`scaling_benchmark` measures.

    Attributes
    ----------
    seeds : int
        Tasks: the seeds ``0 .. seeds - 1``.
    workers : tuple of int
        The local clusters' worker counts, besides the serial engine.
    repeats : int
        Timed repeats per engine (medians).
    """

    seeds: int = 40
    workers: tuple[int, ...] = (1, 2)
    repeats: int = 3


#: The full configuration.
FULL = ScalingConfig()
#: A smoke test's.
QUICK = ScalingConfig(seeds=8, repeats=1)


def _warm(task: tuple[int, int], scenes: tuple[Any, ...]) -> None:
    """One task, untimed, then the caches cleared: what a process imports to sweep is
    imported, and the map starts from cold caches."""
    from tactile.simulate import sweep_csv

    sweep_csv(task, scenes=scenes)
    clear_caches()


def _run(engine: Any, tasks: Sequence[int], scene: Any) -> tuple[float, float, list[Any]]:
    """One cold repeat: seconds of the map, seconds to start the cluster (its workers
    warmed: :func:`_warm`) and close it, and the results."""
    from tactile.cluster import map_tasks
    from tactile.simulate import sweep_csv

    t0 = time.perf_counter()
    with engine.open() as cluster:
        if cluster is None:
            _warm((0, tasks[0]), (scene,))
        else:
            cluster.run(_warm, (0, tasks[0]), (scene,))
        t1 = time.perf_counter()
        results = map_tasks(cluster, sweep_csv, [(0, seed) for seed in tasks],
                            shared={"scenes": (scene,)})  # fmt: skip
        t2 = time.perf_counter()
    t3 = time.perf_counter()
    return t2 - t1, (t1 - t0) + (t3 - t2), results


def scaling_benchmark(config: ScalingConfig = FULL, *, quick: bool = False) -> dict[str, Any]:
    """Time one task list on the serial engine and on each local cluster of ``config``.

    Returns
    -------
    dict
        :func:`tactile.bench.report.document`'s keys, then ``tasks`` and ``rows`` (module
        docstring).
    """
    from tactile.cluster import SERIAL, Engine
    from tactile.scene import default_scene

    doc = document("scaling", config, quick)
    scene = default_scene()
    tasks = list(range(config.seeds))
    engines = [SERIAL, *(Engine("local", n) for n in config.workers)]
    timings: dict[Engine, list[tuple[float, float]]] = {e: [] for e in engines}
    outputs: dict[Engine, list[Any]] = {}
    for k in range(config.repeats):  # interleaved: a burst of load spoils one of each
        for engine in engines:
            progress_note(f"scaling: {engine.scheduler} {engine.workers or ''} "
                          f"repeat {k + 1}/{config.repeats}")  # fmt: skip
            mapped, started, outputs[engine] = _run(engine, tasks, scene)
            timings[engine].append((mapped, started))
    serial = float(np.median([m for m, _ in timings[SERIAL]]))
    one = next((e for e in engines if e.workers == 1), None)
    rows = []
    for engine in engines:
        mapped = float(np.median([m for m, _ in timings[engine]]))
        rows.append({
            "engine": engine.scheduler, "workers": engine.workers or 1, "map_s": mapped,
            "start_s": float(np.median([s for _, s in timings[engine]])),
            "per_task_ms": 1e3 * mapped / len(tasks), "vs_serial": mapped / serial,
            "speedup": None if one is None or engine is SERIAL
            else float(np.median([m for m, _ in timings[one]])) / mapped,
            "identical": outputs[engine] == outputs[SERIAL],
        })  # fmt: skip
    doc["tasks"] = len(tasks)
    doc["rows"] = rows
    return finished(doc)


def format_report(doc: dict[str, Any]) -> str:
    """The scaling table (plain text)."""
    columns = [column("engine", "engine"), column("workers", "workers"),
               column("map s", "map_s"), column("start+close s", "start_s"),
               column("ms/task", "per_task_ms"), column("vs serial", "vs_serial"),
               column("speed-up vs 1 worker", "speedup"),
               column("identical", "identical")]  # fmt: skip
    notes = [f"{doc['tasks']} tasks (tactile sweep --seeds of the built-in scene); medians of "
             f"{doc['config']['repeats']} cold repeats; 'vs serial' is map s over the serial "
             f"run's."]  # fmt: skip
    return "\n".join(heading(doc)) + table("Scaling on local Dask clusters", columns,
                                           doc["rows"], notes, text=1)  # fmt: skip
