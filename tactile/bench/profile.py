"""Where the time goes: each general-path workload profiled, its time split by kind.

Each workload runs in a fresh interpreter (``python -m tactile.bench.profile NAME``) under
:mod:`cProfile`, twice: the first call pays the imports and first-use costs (numba's
cache load, lookup caches), the second is the warm call the other benchmarks time. Every
function's own time (cProfile's ``tottime``) goes to exactly one kind, so a row's shares
add up to its profiled time:

``imports``
    Module bodies and the import machinery.
``compiled``
    The numba kernels (:mod:`tactile.mechanics.kernels`, whose dispatchers report their
    calls to the profile).
``numpy``
    numpy's and scipy's functions and C methods, array construction aside.
``allocation``
    numpy's array construction: ``array``, ``asarray``, ``zeros``, ``empty``, ``full``,
    ``eye``, ``concatenate``, ``stack``, copies.
``tactile``
    tactile's own functions: the interpreter running them, and the numpy operators
    (``a + b``, indexing) inside them, which cProfile does not see apart.
``other``
    Everything else: the standard library, dataclasses, other packages.

``residual``, apart from that split, is the cumulative time inside the workload's
residual evaluations (the contact core's closed-form residuals; the integrations of the
elastica that the frame-wise Newton and the table's collocation ask for) and
``evaluations`` their count. The interpreter that runs a workload has imported numpy
already; its cold call's imports are those of the solvers and what they bring.

Rows (one per workload)
-----------------------
``key``, ``label``, ``units``
    The workload, what it is, and how many units its ``per_unit_ms`` divides by.
``cold_s``, ``warm_s``
    The first and second call under the profile, s (slower than without it).
``per_unit_ms``
    ``warm_s`` per unit, ms.
``cold_imports``
    The first call's share in imports.
``shares``
    The warm call's share of each kind above (fractions summing to 1).
``residual``, ``evaluations``
    The warm call's share of time in residual evaluations, and their count.

Speed is reported, never asserted.
"""

from __future__ import annotations

import cProfile
import json
import os
import pstats
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from tactile.bench.report import document, finished, heading, table
from tactile.bench.timing import progress_note

__all__ = ["FULL", "KINDS", "QUICK", "ProfileConfig", "format_report", "profile_benchmark"]

#: The kinds a workload's time is split into, in the table's order.
KINDS = ("tactile", "numpy", "allocation", "compiled", "imports", "other")

#: numpy's array constructors (the ``allocation`` kind), by function name.
_ALLOCATING = frozenset({
    "array", "asarray", "asanyarray", "ascontiguousarray", "zeros", "empty", "ones",
    "full", "zeros_like", "empty_like", "ones_like", "full_like", "eye", "identity",
    "concatenate", "stack", "hstack", "vstack", "column_stack", "copy", "tile", "repeat",
    "broadcast_to", "linspace", "arange",
})  # fmt: skip

#: The residual evaluations, as ``(file suffix, function name)``.
_RESIDUALS = (("mechanics/collocation.py", "integrate"), ("mechanics/conical.py", "integrate"),
              ("mechanics/conical.py", "stepped"), ("mechanics/contact.py", "residual"))


@dataclass(frozen=True)
class ProfileConfig:
    """What :func:`profile_benchmark` profiles.

    Attributes
    ----------
    frames : int
        Frames (200 Hz) of the tapered, curved and two-post scenes.
    whisk_frames : int
        Frames of the uniform whisking sweep (the contact core).
    table_configs : int
        Configurations (each over 21 controls) of the tapered table's states.
    """

    frames: int = 60
    whisk_frames: int = 2000
    table_configs: int = 40


FULL = ProfileConfig()
QUICK = ProfileConfig(frames=20, whisk_frames=200, table_configs=2)


def _scene_job(kind: str, config: ProfileConfig) -> tuple[Callable[[], Any], Callable[[Any], int]]:
    from tactile.bench.sweep import profile_scene, profile_whiskers, two_post_scene, whisk_scene
    from tactile.simulate import sweep_scene

    if kind == "whisk":
        scene = whisk_scene(config.whisk_frames)
    elif kind in ("taper", "curved"):
        scene = profile_scene(config.frames, profile_whiskers()[kind])
    else:
        scene = two_post_scene(config.frames)
    return (lambda: sweep_scene(scene)), (lambda sig: int(sig.contact.sum()))


def _table_job(config: ProfileConfig) -> tuple[Callable[[], Any], Callable[[Any], int]]:
    import numpy as np

    from tactile.bench.sweep import table_configurations
    from tactile.estimation.lookup import trace_from_rest
    from tactile.mechanics.profile import Profile

    d, m, mu, controls = table_configurations(config.table_configs, 0)
    return (lambda: trace_from_rest("rotation", Profile.conical(15.0), d, m, mu, controls)), (
        lambda res: int(np.sum(res.status == 0)))  # fmt: skip


#: Workloads: key -> (label, unit).
WORKLOADS = {
    "whisk": ("uniform whisker whisked into a post (contact core)", "contact frame"),
    "taper": ("tapered whisker turned into a post (frame-wise)", "contact frame"),
    "curved": ("curved whisker turned into a post (frame-wise)", "contact frame"),
    "two_posts": ("uniform whisker turned into two posts (frame-wise)", "contact frame"),
    "table": ("tapered table states (batched)", "state"),
}


def _kind(key: tuple[str, int, str]) -> str:
    """The kind (:data:`KINDS`) of one profiled function, by cProfile's key."""
    from tactile.mechanics import kernels

    path, _, name = key
    if path.startswith("<frozen importlib") or name == "<module>":
        return "imports"
    if path.endswith(f"mechanics{os.sep}kernels.py") and not name.startswith("_") \
            and name not in kernels.__all__:  # fmt: skip
        return "compiled"  # numba's dispatchers report their calls to the profile
    builtin = path == "~"
    base = name.split(".")[-1].rstrip(">").split(" ")[0] if builtin else name
    if builtin and "numpy" in name or f"{os.sep}numpy{os.sep}" in path:
        return "allocation" if base in _ALLOCATING or "'copy'" in name else "numpy"
    if f"{os.sep}scipy{os.sep}" in path or (builtin and "scipy" in name):
        return "numpy"
    if f"{os.sep}tactile{os.sep}" in path:
        return "tactile"
    return "other"


def _is_residual(key: tuple[str, int, str]) -> bool:
    return any(key[0].endswith(suffix) and key[2] == name for suffix, name in _RESIDUALS)


def _split(stats: pstats.Stats) -> tuple[dict[str, float], float, int, float]:
    """``(seconds by kind, total s, residual evaluations, their cumulative s)``."""
    seconds = dict.fromkeys(KINDS, 0.0)
    residual, calls = 0.0, 0
    table = stats.stats  # type: ignore[attr-defined]
    for key, (_, ncalls, tottime, cumtime, callers) in table.items():
        seconds[_kind(key)] += tottime
        if _is_residual(key):
            calls += ncalls
            # Outermost calls only: an evaluation inside another is already counted.
            inner = sum(v[3] for k, v in callers.items() if _is_residual(k))
            residual += cumtime - min(inner, cumtime)
    return seconds, sum(seconds.values()), calls, residual


def profile_workload(key: str, config: ProfileConfig) -> dict[str, Any]:
    """One workload's row, profiled in this process (a cold call, then a warm one)."""
    job, units = _table_job(config) if key == "table" else _scene_job(key, config)
    runs = []
    for _ in range(2):
        profiler = cProfile.Profile()
        out = profiler.runcall(job)
        runs.append(_split(pstats.Stats(profiler)))
    (cold, cold_s, _, _), (warm, warm_s, calls, residual) = runs
    count = max(units(out), 1)
    label, unit = WORKLOADS[key]
    return {"key": key, "label": label, "units": f"{count} x {unit}", "cold_s": cold_s,
            "warm_s": warm_s, "per_unit_ms": 1e3 * warm_s / count,
            "cold_imports": cold["imports"] / cold_s,
            "shares": {k: v / warm_s for k, v in warm.items()},
            "residual": residual / warm_s, "evaluations": calls}  # fmt: skip


def profile_benchmark(config: ProfileConfig = FULL, *, quick: bool = False) -> dict[str, Any]:
    """Profile every workload (:data:`WORKLOADS`), each in a fresh interpreter.

    Returns
    -------
    dict
        :func:`tactile.bench.report.document`'s keys, then ``rows`` (module docstring).
    """
    doc = document("profile", config, quick)
    rows = []
    for key in WORKLOADS:
        progress_note(f"profile: {key}")
        argv = [sys.executable, "-m", "tactile.bench.profile", key,
                json.dumps([config.frames, config.whisk_frames, config.table_configs])]  # fmt: skip
        done = subprocess.run(argv, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
            raise RuntimeError(f"profile: workload {key} failed: {tail}")
        rows.append(json.loads(done.stdout.splitlines()[-1]))
    doc["rows"] = rows
    return finished(doc)


def format_report(doc: dict[str, Any]) -> str:
    """The breakdown table (plain text)."""

    def share(kind: str) -> Callable[[dict[str, Any]], str]:
        return lambda r: f"{100 * r['shares'][kind]:.0f}%"

    columns = [("workload", lambda r: r["key"], ""), ("units", lambda r: r["units"], ""),
               ("ms/unit", lambda r: r["per_unit_ms"], ".3g"),
               ("cold s", lambda r: r["cold_s"], ".3g"),
               ("cold imports", lambda r: f"{100 * r['cold_imports']:.0f}%", ""),
               *((k, share(k), "") for k in KINDS),
               ("in residual", lambda r: f"{100 * r['residual']:.0f}%", ""),
               ("evaluations", lambda r: r["evaluations"], "")]  # fmt: skip
    notes = ["Warm call's own time by kind (tactile: its functions and the numpy operators "
             "inside them; numpy: numpy and scipy functions; allocation: array construction; "
             "compiled: the numba kernels); 'in residual': inside the residual evaluations "
             "(the contact core's closed form, the elastica's integrations). Times are "
             "under cProfile, which slows Python calls: read the shares, not the ms.",
             *(f"{r['key']}: {r['label']}" for r in doc["rows"])]  # fmt: skip
    return "\n".join(heading(doc)) + table("Where the time goes (cProfile)", columns,
                                           doc["rows"], notes, text=2)  # fmt: skip


if __name__ == "__main__":  # one workload, in its own interpreter
    frames, whisk_frames, configs = json.loads(sys.argv[2])
    row = profile_workload(sys.argv[1], ProfileConfig(frames, whisk_frames, configs))
    print(json.dumps(row))
