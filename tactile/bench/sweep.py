"""``tactile bench sweep``: the costs of scene sweeps side by side.

Everything is measured in one run (``time.perf_counter``; medians of repeats, the pairs
that are compared interleaved pass by pass, so a burst of load from other processes
spoils one repeat of both rather than every repeat of one). The contact core's evaluation
cache is cleared before every timed call. Speed is reported, never asserted.

Scenes (built here with :meth:`tactile.scene.Scene.from_dict`)
---------------------------------------------------------------
The whisker of ``scenes/single_post_whisk.toml`` (nitinol, 80 mm, ``EI = 2.3e-4 N m^2``,
``mu = 0.2``) at the origin, whisked at 1 Hz with an amplitude of 0.5 rad, sampled at
1 kHz, so 1000 frames are one whisking cycle:

* *whisking*: one post (centre (50, 15) mm, radius 2.5 mm, ``mu = 0.3``) that the whisker
  meets once per protraction: one contact episode per cycle;
* *free*: no post, only a field of posts at ``x`` in [0.2, 2.2] m, ``y`` in [-1, 1] m,
  radius 2-6 mm: beyond the whisker's reach (0.08 m) at every frame;
* *many obstacles*: the whisking post plus such a field, 10 or 10 000 obstacles in all
  (the post is the only one ever in reach).

In *free* and *many obstacles* the base also backs away from the post at 1 mm/s, so that
every frame has its own base point and makes its own pymunk query (the sweep queries a
base whisking in place only once: nothing in a static world changes between its frames).
*Whisking* whisks in place.

Rows
----
``free_frame``
    Sweep of the free scene divided by its frames (world construction and base poses
    included): the cost of a frame with no obstacle in reach. Goal <= 10 us/frame.
``long_sweep``
    The whisking scene over ``long_frames`` frames (``detail=False``). Goal <= 1 s for
    1e4 frames.
``many_obstacles``
    The same path with 10 000 obstacles against 10, per frame (world construction
    included). Goal: ratio <= 2.
``world_build``
    ``World.from_scene`` of those two scenes: the part of the row above that grows with
    the obstacles whatever the path (pymunk creates and indexes one shape per obstacle).
``recording``
    :func:`tactile.recording.write_recording` of the long sweep's detailed signals,
    divided by its frames (rerun already imported; its import is in ``skip_imports``).
    Goal <= 20 us/frame.
``recording_size``
    The file :func:`tactile.recording.write_recording` makes of ``scenes/array5.toml``
    (five whiskers) swept for 10,000 frames with its shapes, MB. Goal <= 50 MB.
``profile_taper``, ``profile_curved``
    :func:`profile_scene` with the rat preset (taper 15) and with a uniform whisker of the
    same length and base stiffness curved at 20/m, both solved frame by frame by
    shooting (:mod:`tactile.mechanics.multicontact`), against the uniform straight
    whisker on the closed-form core: time per frame in contact.
``profile_stiffness``
    The rat preset's taper given as 65 samples of a general ``EI(s)``
    (``Whisker.stiffness``, a cubic spline) against the taper's closed form.
``profile_sampled``
    The same with the curvature sampled as :data:`SAMPLED_CURVATURE` (25, 20 and 15 per
    metre, base to tip), against the constant 20/m of ``profile_curved``.
``profile_two_posts``
    :func:`two_post_scene`: a uniform whisker pressed on the ``profile_*`` post turns onto
    a second post near its base, and is solved frame by frame from there (the
    multi-contact solver), against the one-post uniform sweep on the closed-form core:
    time per frame in contact. Goal <= 0.5 ms.
``profile_taper_compiled``, ``profile_curved_compiled``
    ``profile_taper`` and ``profile_curved`` as they run (the multi-contact solver's
    segments in compiled log-radius steps, :mod:`tactile.mechanics.kernels`) against the
    same sweeps on the numpy paths (:func:`tactile.mechanics.kernels.numpy_paths`: the
    segments by collocation, as without numba).
``profile_table``
    The tapered lookup table's solver (:func:`tactile.mechanics.sliding.solve_sliding`)
    on ``table_configs`` seeded configurations of the rat preset (``L`` in
    ``[0.1, 0.9] L_w``, ``m`` and ``mu`` in ``[0, 1]``) whisked over 21 controls to 1 rad:
    the log-radius integration it uses against the same solver with collocation, time
    per sliding state solved.
``profile_table_compiled``
    ``profile_table``'s log-radius integration compiled against the same steps as numpy
    array arithmetic (its reference, and the path without numba).
``profile_table_sampled``
    The same configurations of the rat preset curved as :data:`SAMPLED_CURVATURE` (the
    log-radius integration evaluating the curvature's spline at every stage, and the rest
    curve's numerical first touches) against it curved at the constant 20/m (the same
    integration with a constant, and closed forms): a curved table's cost per state.
``skip_broad_phase``
    The free scene with the broad phase bypassed (``World.near``, the sweep's query,
    replaced for the duration by one that returns every obstacle, so each frame checks
    each obstacle's clearance) against the normal sweep, per frame.
``skip_shapes``
    The long sweep with shapes and contact tables (``detail=True``) against loads only.
``skip_recording``
    The long sweep as ``tactile sweep --rrd`` does it (``detail=True`` and the
    recording) against the sweep alone (``detail=False``).
``skip_imports``
    A new interpreter importing the whole stack (tactile's simulation, scipy, pymunk,
    rerun, matplotlib, and filterpy if installed) against ``python -m tactile.cli
    --help`` (which imports none of them).

In each row ``value`` is the case named ``case`` and ``versus_value`` the case named
``versus``; ``ratio = value / versus_value``. In the skip rows ``case`` is the work a
scene does not need and ``versus`` the sweep that skips it, so the ratio is what the
skip saves. Friction bookkeeping at ``mu = 0`` and point contact at ``m = 0`` are
properties of the contact core and are left to ``tactile bench contact``.

JSON document (``--json``), stable keys
---------------------------------------
::

    {"benchmark": "sweep", "version", "quick", "date", "machine": {...}, "config": {...},
     "rows": [{"key", "label", "case", "value", "versus", "versus_value", "unit",
               "ratio", "goal", "target", "target_of", "measured", "met"}]}

``unit`` is that of ``value`` and ``versus_value`` (``us/frame``, ``s`` or ``ms``).
``target_of`` is ``"value"`` or ``"ratio"`` (the figure the goal applies to, repeated as
``measured``), or ``null`` for rows without a goal (then ``goal``, ``target``, ``measured``
and ``met`` are ``null``). Values that could not be measured are ``null``.
"""

from __future__ import annotations

import contextlib
import functools
import importlib.util
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from tactile.bench.report import column, document, finished, heading, table
from tactile.bench.timing import progress_note, timed

__all__ = [
    "SweepConfig",
    "FULL",
    "QUICK",
    "whisk_scene",
    "profile_scene",
    "sweep_benchmark",
    "format_report",
]


@dataclass(frozen=True)
class SweepConfig:
    """What to measure.

    Parameters
    ----------
    free_frames : int
        Frames of the free sweep.
    free_obstacles : int
        Posts (all out of reach) in the free scene.
    forced_frames : int
        Frames of the free sweep with the broad phase bypassed (each frame checks every
        obstacle, so keep it small).
    long_frames : int
        Frames of the whisking sweep (1000 per whisking cycle).
    many_frames : int
        Frames of the many-obstacles comparison.
    many_obstacles : tuple of int
        Obstacle counts compared (the post plus a field).
    profile_frames : int
        Frames of the tapered, curved and uniform whiskers turned into a post.
    table_configs : int
        Configurations of the ``profile_table`` row.
    scenes : tuple of str
        Example scenes (``scenes/NAME.toml`` of a source checkout) swept at full length,
        and the built-in scene's frame-rate independence.
    repeats : int
        Timing repeats (medians are quoted).
    startup_repeats : int
        Interpreter start-ups timed per command.
    seed : int
        Seed of the obstacle fields.
    size_frames : int
        Frames of the ``recording_size`` row (``scenes/array5.toml``'s five whiskers
        stretched to them; 0: no such row).
    """

    free_frames: int
    free_obstacles: int
    forced_frames: int
    long_frames: int
    many_frames: int
    many_obstacles: tuple[int, int]
    profile_frames: int
    table_configs: int
    repeats: int
    startup_repeats: int
    seed: int = 2020
    scenes: tuple[str, ...] = ()
    size_frames: int = 0


#: The full benchmark (a minute or two on a quiet core).
FULL = SweepConfig(
    free_frames=10_000,
    free_obstacles=1000,
    forced_frames=300,
    long_frames=10_000,
    many_frames=2000,
    many_obstacles=(10, 10_000),
    profile_frames=60,
    table_configs=400,
    repeats=3,
    startup_repeats=5,
    scenes=(
        "array5",
        "moving_obstacle",
        "paper_rotation",
        "paper_translation",
        "post_field",
        "rat_array",
        "single_post_whisk",
    ),
    size_frames=10_000,
)

#: A tiny configuration for smoke tests (a few seconds).
QUICK = SweepConfig(
    free_frames=100,
    free_obstacles=20,
    forced_frames=20,
    long_frames=200,
    many_frames=50,
    many_obstacles=(10, 100),
    profile_frames=12,
    table_configs=4,
    repeats=1,
    startup_repeats=1,
)

#: Goals: key -> (description, target, the figure it applies to).
GOALS = {
    "free_frame": ("no obstacle in reach, per frame (us)", 10.0, "value"),
    "long_sweep": ("1e4-frame whisking sweep, one episode per cycle (s)", 1.0, "value"),
    "many_obstacles": ("1e4 obstacles / 10 obstacles, same path", 2.0, "ratio"),
    "recording": ("recording overhead per frame (us)", 20.0, "value"),
    "recording_size": ("10,000-frame recording of five whiskers, blueprint included (MB)",
                       50.0, "value"),
    "scene": ("example scene at full length, no unsolved frame (s)", 10.0, "value"),
    "profile_two_posts": ("frame-wise frame with two posts (ms)", 0.5, "value"),
    "sampling": (
        "built-in scene at 3x its rate, largest load difference (of full scale)",
        1e-6,
        "value",
    ),
}

_RATE = 1000.0  # Hz: frames per second of every benchmark scene
_POST = {"centre": [0.05, 0.015], "radius": 0.0025, "mu": 0.3}
_DRIFT = 1e-3  # m/s: the base's creep in the free and many-obstacle scenes


def whisk_scene(frames: int, *, post: bool = True, field: int = 0, seed: int = 2020,
                drift: float = 0.0) -> Any:  # fmt: skip
    """The benchmark's whisking scene (see the module docstring).

    Parameters
    ----------
    frames : int
        Frames at 1 kHz (1000 per whisking cycle).
    post : bool
        Whether the post met once per cycle is there (obstacle 0).
    field : int
        Posts out of reach (``x`` in [0.2, 2.2] m, ``y`` in [-1, 1] m), after the post.
    seed : int
        Seed of the field.
    drift : float
        Speed (m/s) at which the base backs away from the post (``-x``) while whisking:
        every frame then has its own base point and its own broad-phase query (a base
        whisking in place is queried once).

    Returns
    -------
    tactile.scene.Scene
    """
    from tactile.scene import Scene

    data: dict[str, Any] = {
        "name": f"bench whisk ({int(post) + field} obstacles)",
        "base": {"motion": [{"kind": "translation", "velocity": [-drift, 0.0]},
                            {"kind": "whisk", "frequency": 1.0, "amplitude": 0.5}]},
        "whiskers": [{"name": "C1", "length": 0.08, "youngs_modulus": 75e9,
                      "section_radius": 0.25e-3, "mu": 0.2}],
        "obstacles": [_POST] if post else [],
        "sensor": {"rate": _RATE, "frames": frames},
    }  # fmt: skip
    if field:
        data["obstacle_fields"] = [
            {"seed": seed, "count": field, "x": [0.2, 2.2], "y": [-1.0, 1.0],
             "radius": [0.002, 0.006]}
        ]  # fmt: skip
    return Scene.from_dict(data)


def _interleaved(jobs: dict[str, Callable[..., Any]], repeats: int) -> dict[str, tuple[float, Any]]:
    """Median wall time (s) and last result of each job (called with no arguments: a
    lambda may bind its inputs as defaults), the jobs interleaved per pass."""
    times: dict[str, list[float]] = {name: [] for name in jobs}
    last: dict[str, Any] = {}
    for r in range(max(1, repeats)):
        for name, job in jobs.items():
            progress_note(f"sweep: {name} (pass {r + 1} of {max(1, repeats)})")
            seconds, last[name] = timed(job, 1)
            times[name].append(seconds)
    return {name: (float(np.median(times[name])), last[name]) for name in jobs}


@contextlib.contextmanager
def _without_broad_phase() -> Iterator[list[int]]:
    """Make the broad phase answer "every obstacle" for the duration; yields a call count.

    :meth:`tactile.scene.world.World.near`, the sweep's broad-phase query, is replaced. A
    count of 0 afterwards means the sweep did not ask it, and the comparison is void.
    """
    from tactile.scene.world import World

    original = World.near
    calls = [0]

    def every_obstacle(self: Any, *args: Any, **kwargs: Any) -> Any:
        calls[0] += 1
        return np.arange(len(self.scene.obstacles), dtype=np.intp)

    World.near = every_obstacle  # type: ignore[method-assign]
    try:
        yield calls
    finally:
        World.near = original  # type: ignore[method-assign]


def _row(key: str, label: str, case: str, value: float, unit: str, versus: str | None = None,
         versus_value: float | None = None) -> dict[str, Any]:  # fmt: skip
    """A table row, with its goal (if any) and verdict."""
    ratio = value / versus_value if versus_value else None
    goal, target, target_of = GOALS.get(key, (None, None, None))
    measured = None if target_of is None else (value if target_of == "value" else ratio)
    met = None
    if target is not None:
        met = measured is not None and math.isfinite(measured) and measured <= target
    return {
        "key": key, "label": label, "case": case, "value": value, "versus": versus,
        "versus_value": versus_value, "unit": unit, "ratio": ratio, "goal": goal,
        "target": target, "target_of": target_of, "measured": measured, "met": met,
    }  # fmt: skip


def _free_rows(config: SweepConfig) -> list[dict[str, Any]]:
    from tactile.simulate import sweep_scene

    free = whisk_scene(config.free_frames, post=False, field=config.free_obstacles,
                       seed=config.seed, drift=_DRIFT)  # fmt: skip
    forced_scene = whisk_scene(config.forced_frames, post=False, field=config.free_obstacles,
                               seed=config.seed, drift=_DRIFT)  # fmt: skip
    normal = _interleaved({"free": lambda: sweep_scene(free)}, config.repeats)["free"][0]
    with _without_broad_phase() as calls:
        forced = _interleaved({"forced": lambda: sweep_scene(forced_scene)}, config.repeats)
    forced_us = 1e6 * forced["forced"][0] / config.forced_frames if calls[0] else math.nan
    free_us = 1e6 * normal / config.free_frames
    n = config.free_obstacles
    return [
        _row("free_frame", "no obstacle in reach", f"{n} posts out of reach", free_us,
             "us/frame"),
        _row("skip_broad_phase", "skip: broad phase", f"every obstacle checked ({n} posts)",
             forced_us, "us/frame", "broad phase (pymunk query)", free_us),
    ]  # fmt: skip


def _long_rows(config: SweepConfig) -> list[dict[str, Any]]:
    from tactile.recording import write_recording
    from tactile.simulate import sweep_scene

    frames = config.long_frames
    scene = whisk_scene(frames, seed=config.seed)
    detailed = sweep_scene(scene, detail=True)
    with tempfile.TemporaryDirectory() as folder:
        path = pathlib.Path(folder) / "bench.rrd"
        out = _interleaved(
            {
                "loads": lambda: sweep_scene(scene, detail=False),
                "detail": lambda: sweep_scene(scene, detail=True),
                "recording": lambda: write_recording(path, scene, detailed),
            },
            config.repeats,
        )
    loads, detail, record = (out[k][0] for k in ("loads", "detail", "recording"))
    episodes = sum(e.kind == "onset" for e in out["loads"][1].events)

    def per_frame(seconds: float) -> float:
        return 1e6 * seconds / frames

    return [
        _row("long_sweep", "long whisking sweep",
             f"{frames} frames, {episodes} contact episode{'s' * (episodes != 1)}", loads, "s"),
        _row("recording", "recording overhead", f"write_recording, {frames} frames",
             per_frame(record), "us/frame"),
        _row("skip_shapes", "skip: shapes", "with shapes (detail=True)", per_frame(detail),
             "us/frame", "loads only (detail=False)", per_frame(loads)),
        _row("skip_recording", "skip: recording", "sweep and recording (--rrd)",
             per_frame(detail + record), "us/frame", "no recording", per_frame(loads)),
    ]  # fmt: skip


#: The sampled rest curvature of the ``profile_sampled`` rows, 1/m from base to tip.
SAMPLED_CURVATURE = (25.0, 20.0, 15.0)


def profile_scene(frames: int, whisker: dict[str, Any]) -> Any:
    """A whisker turned at 2 rad/s into a post 15 mm out (3 mm to its left, radius 1 mm),
    200 frames a second: the scene of the ``profile_*`` rows.

    Parameters
    ----------
    frames : int
        Frames at 200 Hz.
    whisker : dict
        The whisker's scene keys besides ``name`` and ``mu`` (e.g. ``{"preset": "rat"}``).

    Returns
    -------
    tactile.scene.Scene
    """
    from tactile.scene import Scene

    return Scene.from_dict({
        "name": "bench whisker profile",
        "base": {"motion": [{"kind": "rotation", "rate": 2.0}]},
        "whiskers": [{"name": "C2", "mu": 0.2, **whisker}],
        "obstacles": [{"centre": [0.015, 0.003], "radius": 0.001}],
        "sensor": {"rate": 200.0, "frames": frames},
    })  # fmt: skip


def two_post_scene(frames: int) -> Any:
    """:func:`profile_scene`'s uniform whisker with a second post near its base: pressed
    on the first post, it turns onto the second (frames with both in contact), and is
    solved frame by frame from there: the scene of the ``profile_two_posts`` row."""
    from tactile.scene import Scene

    return Scene.from_dict({
        "name": "bench two posts",
        "base": {"motion": [{"kind": "rotation", "rate": 2.0}]},
        "whiskers": [{"name": "C2", "mu": 0.2, "length": 0.03, "EI": 1e-6}],
        "obstacles": [{"centre": [0.015, 0.003], "radius": 0.001},
                      {"centre": [0.008, 0.0022], "radius": 0.001}],
        "sensor": {"rate": 200.0, "frames": frames},
    })  # fmt: skip


def profile_whiskers() -> dict[str, dict[str, Any]]:
    """The whiskers of the ``profile_*`` rows (scene keys besides ``name`` and ``mu``), by
    name: the rat preset (``taper``), a uniform whisker of its length and base stiffness,
    the taper as 65 samples of ``EI(s)``, the uniform one curved at 20/m, and curved as
    :data:`SAMPLED_CURVATURE`."""
    from tactile.whisker import Whisker

    rat = Whisker.preset("rat")
    uniform = {"length": rat.length, "EI": rat.EI}
    a = 1.0 - 1.0 / rat.taper
    ei = [(1.0 - a * s) ** 4 for s in np.linspace(0.0, 1.0, 65)]  # the taper, sampled
    return {"taper": {"preset": "rat"}, "uniform": uniform,
            "stiffness": {**uniform, "stiffness": ei},
            "curved": {**uniform, "rest_curvature": 20.0},
            "sampled": {**uniform, "rest_curvature": list(SAMPLED_CURVATURE)}}  # fmt: skip


def _profile_rows(config: SweepConfig) -> list[dict[str, Any]]:
    """Frame-wise solver (tapered, curved, sampled stiffness and curvature) against the
    closed-form core (uniform)."""
    from tactile.simulate import sweep_scene

    scenes = {k: profile_scene(config.profile_frames, w) for k, w in profile_whiskers().items()}
    jobs: dict[str, Callable[[], Any]] = {k: functools.partial(sweep_scene, s)
                                          for k, s in scenes.items()}  # fmt: skip
    jobs.update({f"{k}-numpy": _numpy_steps(jobs[k]) for k in ("taper", "curved")})
    jobs["two_posts"] = functools.partial(sweep_scene, two_post_scene(config.profile_frames))
    out = _interleaved(jobs, config.repeats)
    ms = {k: 1e3 * t / max(int(np.sum(sig.contact)), 1) for k, (t, sig) in out.items()}
    case = "ms per contact frame, {} frames"
    return [
        _row("profile_taper", "tapered whisker (frame-wise)",
             f"rat preset, taper 15; {case.format(config.profile_frames)}", ms["taper"],
             "ms/frame", "uniform (closed-form core)", ms["uniform"]),
        _row("profile_stiffness", "sampled EI(s) (frame-wise)",
             f"rat preset's taper as 65 samples; {case.format(config.profile_frames)}",
             ms["stiffness"], "ms/frame", "the taper's closed-form EI(s)", ms["taper"]),
        _row("profile_curved", "curved whisker (frame-wise)",
             f"kappa0 = 20/m; {case.format(config.profile_frames)}", ms["curved"],
             "ms/frame", "uniform (closed-form core)", ms["uniform"]),
        _row("profile_sampled", "sampled curvature (frame-wise)",
             f"kappa0 = 25, 20, 15 /m base to tip; {case.format(config.profile_frames)}",
             ms["sampled"], "ms/frame", "constant kappa0 = 20/m", ms["curved"]),
        _row("profile_two_posts", "two posts (frame-wise)",
             f"uniform whisker; {case.format(config.profile_frames)}", ms["two_posts"],
             "ms/frame", "one post (closed-form core)", ms["uniform"]),
        _row("profile_taper_compiled", "tapered whisker, compiled steps",
             f"rat preset; {case.format(config.profile_frames)}", ms["taper"], "ms/frame",
             "collocation (no numba)", ms["taper-numpy"]),
        _row("profile_curved_compiled", "curved whisker, compiled steps",
             f"kappa0 = 20/m; {case.format(config.profile_frames)}", ms["curved"], "ms/frame",
             "collocation (no numba)", ms["curved-numpy"]),
    ]  # fmt: skip


def _numpy_steps(job: Callable[[], Any]) -> Callable[[], Any]:
    """``job`` on the numpy paths (:func:`tactile.mechanics.kernels.numpy_paths`)."""
    from tactile.mechanics.kernels import numpy_paths

    def run() -> Any:
        with numpy_paths():
            return job()

    return run


def table_configurations(n: int, seed: int) -> tuple[np.ndarray, ...]:
    """The ``profile_table`` rows' configurations: ``n`` seeded ``(L, m, mu)`` (``L`` in
    ``[0.1, 0.9] L_w``, ``m`` and ``mu`` in ``[0, 1]``), each of shape (n,), and the 21
    controls (0 to 1 rad) they are whisked over."""
    rng = np.random.default_rng(seed)
    d, m, mu = rng.uniform(0.1, 0.9, n), rng.uniform(0.0, 1.0, n), rng.uniform(0.0, 1.0, n)
    return d, m, mu, np.linspace(0.0, 1.0, 21)


def _table_rows(config: SweepConfig) -> list[dict[str, Any]]:
    """The tapered table's sliding solver: log-radius DOP853 against collocation; and a
    curved table's: a sampled curvature against the constant one."""
    from dataclasses import replace

    from tactile.estimation.lookup import trace_from_rest
    from tactile.mechanics.profile import Profile

    n = config.table_configs
    d, m, mu, controls = table_configurations(n, config.seed)
    rat = Profile.conical(15.0)

    def solve(profile: Profile) -> Any:
        return trace_from_rest("rotation", profile, d, m, mu, controls)

    k = 0.03 * np.array(SAMPLED_CURVATURE)  # per L_w of the rat preset's 30 mm
    out = _interleaved({"log-radius": lambda: solve(rat),
                        "log-radius-numpy": _numpy_steps(lambda: solve(rat)),
                        "collocation": lambda: solve(replace(rat, cone=None)),
                        "constant": lambda: solve(Profile.conical(15.0, float(k[1]))),
                        "sampled": lambda: solve(Profile.conical(15.0, tuple(k)))},
                       config.repeats)  # fmt: skip
    ms = {k: 1e3 * t / max(int(np.sum(res.status == 0)), 1) for k, (t, res) in out.items()}
    return [
        _row("profile_table", "tapered table states (batched)",
             f"rat preset, {n} configurations x 21 controls; log-radius DOP853",
             ms["log-radius"], "ms/state", "collocation", ms["collocation"]),
        _row("profile_table_compiled", "tapered table states, compiled steps",
             f"rat preset, {n} configurations x 21 controls", ms["log-radius"], "ms/state",
             "numpy steps", ms["log-radius-numpy"]),
        _row("profile_table_sampled", "curved table states (batched)",
             f"rat preset, kappa0 = 25, 20, 15 /m; {n} configurations x 21 controls",
             ms["sampled"], "ms/state", "constant kappa0 = 20/m", ms["constant"]),
    ]  # fmt: skip


def _many_rows(config: SweepConfig) -> list[dict[str, Any]]:
    from tactile.scene import World
    from tactile.simulate import sweep_scene

    few, many = config.many_obstacles
    scenes = {
        n: whisk_scene(config.many_frames, field=n - 1, seed=config.seed, drift=_DRIFT)
        for n in (few, many)
    }
    out = _interleaved({str(n): (lambda s=s: sweep_scene(s)) for n, s in scenes.items()},
                       config.repeats)  # fmt: skip
    us = {n: 1e6 * out[str(n)][0] / config.many_frames for n in scenes}
    build = _interleaved({str(n): (lambda s=s: World.from_scene(s)) for n, s in scenes.items()},
                         config.repeats)  # fmt: skip
    ms = {n: 1e3 * build[str(n)][0] for n in scenes}
    return [
        _row("many_obstacles", "many obstacles", f"{many} obstacles, {config.many_frames} "
             "frames", us[many], "us/frame", f"{few} obstacles", us[few]),
        _row("world_build", "world build (in the row above)", f"{many} obstacles",
             ms[many], "ms", f"{few} obstacles", ms[few]),
    ]  # fmt: skip


def _size_rows(config: SweepConfig) -> list[dict[str, Any]]:
    """The size of a long recording of several whiskers: ``scenes/array5.toml`` (five
    whiskers on a driving robot) for ``config.size_frames`` frames, with its shapes,
    poses, events and layout."""
    from dataclasses import replace

    from tactile.recording import write_recording
    from tactile.scene import load_scene
    from tactile.simulate import sweep_scene

    path = pathlib.Path(__file__).resolve().parents[2] / "scenes" / "array5.toml"
    if not config.size_frames or not path.is_file():
        return []
    progress_note(f"sweep: recording size, array5 for {config.size_frames} frames")
    scene = load_scene(path)
    scene = replace(scene, sensor=replace(scene.sensor, frames=config.size_frames))
    signals = sweep_scene(scene, detail=True)
    with tempfile.TemporaryDirectory() as folder:
        size = write_recording(pathlib.Path(folder) / "size.rrd", scene, signals).stat().st_size
    return [_row("recording_size", "recording size",
                 f"array5, {config.size_frames} frames x {len(scene.whiskers)} whiskers",
                 size / 1e6, "MB")]  # fmt: skip


def _scene_rows(config: SweepConfig) -> list[dict[str, Any]]:
    """Each example scene swept at full length (its time, and its unsolved rows in the
    case column: a scene with any has no time that meets the goal); and the built-in
    scene against three times its frame rate."""
    from dataclasses import replace

    from tactile.scene import default_scene, load_scene
    from tactile.simulate import sweep_scene

    folder = pathlib.Path(__file__).resolve().parents[2] / "scenes"
    rows = []
    for name in config.scenes:
        path = folder / f"{name}.toml"
        if not path.is_file():
            continue
        progress_note(f"sweep: scenes/{name}.toml")
        scene = load_scene(path)
        t0 = time.perf_counter()
        s = sweep_scene(scene)
        took = time.perf_counter() - t0
        unsolved = int((s.status != 0).sum())
        rows.append(_row("scene", f"scenes/{name}.toml", f"{scene.sensor.frames} frames x "
                         f"{len(scene.whiskers)}, {unsolved} unsolved",
                         took if not unsolved else math.inf, "s"))  # fmt: skip
    if config.scenes:
        scene = default_scene()
        fine = replace(scene, sensor=replace(scene.sensor, rate=3 * scene.sensor.rate,
                                             frames=3 * (scene.sensor.frames - 1) + 1))  # fmt: skip
        a, b = sweep_scene(scene), sweep_scene(fine)
        la = np.stack([a.fx, a.fy, a.m], axis=1)
        lb = np.stack([b.fx, b.fy, b.m], axis=1)[::3]
        gap = float(np.max(np.abs(la - lb) / np.max(np.abs(la), axis=0)))
        rows.append(_row("sampling", "frame-rate independence", "built-in scene, 500 vs "
                         "1500 Hz", gap, "of full scale"))  # fmt: skip
    return rows


#: What "the full stack" imports (filterpy is added when installed).
_FULL_STACK = (
    "tactile.cli", "tactile.simulate", "tactile.scene.world", "tactile.mechanics.quasistatic",
    "tactile.mechanics.reference", "tactile.recording", "scipy.optimize", "scipy.integrate",
    "rerun", "matplotlib.pyplot",
)  # fmt: skip


def _startup_seconds(argv: list[str], repeats: int) -> float:
    """Median wall time of a new interpreter running ``argv`` (after ``python``)."""
    times = []
    env = {**os.environ, "MPLBACKEND": "Agg"}
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *argv], check=True, capture_output=True, env=env)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def _startup_rows(config: SweepConfig) -> list[dict[str, Any]]:
    progress_note("sweep: interpreter start-up")
    modules = [*_FULL_STACK, *(["filterpy"] if importlib.util.find_spec("filterpy") else [])]
    full = _startup_seconds(["-c", "import " + ", ".join(modules)], config.startup_repeats)
    bare = _startup_seconds(["-m", "tactile.cli", "--help"], config.startup_repeats)
    return [
        _row("skip_imports", "skip: heavy imports", "import the full stack", 1e3 * full, "ms",
             "tactile --help", 1e3 * bare),
    ]  # fmt: skip


def _warm_up() -> None:
    """One short sweep with a contact episode and its recording, untimed: the imports
    (pymunk, the contact core, rerun) are not charged to the first timed row."""
    from tactile.recording import write_recording
    from tactile.simulate import sweep_scene

    scene = whisk_scene(150)
    signals = sweep_scene(scene, detail=True)
    with tempfile.TemporaryDirectory() as folder:
        write_recording(pathlib.Path(folder) / "warm.rrd", scene, signals)


def sweep_benchmark(config: SweepConfig | None = None, *, quick: bool = False) -> dict[str, Any]:
    """Run every row of the sweep benchmark and return the JSON document.

    Parameters
    ----------
    config : SweepConfig, optional
        What to measure; default :data:`QUICK` if ``quick`` else :data:`FULL`.
    quick : bool
        Recorded in the document (``"quick"``), and picks the default configuration.

    Returns
    -------
    dict
        The document described in the module docstring (NaN where not measured;
        :func:`tactile.bench.run_bench` maps it to ``null``).
    """
    config = config or (QUICK if quick else FULL)
    doc = document("sweep", config, quick)
    _warm_up()
    rows = [*_free_rows(config), *_long_rows(config), *_many_rows(config),
            *_profile_rows(config), *_table_rows(config), *_scene_rows(config),
            *_size_rows(config), *_startup_rows(config)]  # fmt: skip
    order = ["free_frame", "long_sweep", "many_obstacles", "world_build", "recording",
             "recording_size",
             "scene", "sampling",
             "profile_taper", "profile_stiffness", "profile_curved", "profile_sampled",
             "profile_two_posts", "profile_taper_compiled", "profile_curved_compiled",
             "profile_table", "profile_table_compiled",
             "profile_table_sampled",
             "skip_broad_phase", "skip_shapes", "skip_recording", "skip_imports"]  # fmt: skip
    doc["rows"] = sorted(rows, key=lambda r: order.index(r["key"]))
    return finished(doc)


def _goal_cell(row: dict[str, Any]) -> str:
    if row["target_of"] is None:
        return "-"
    unit = "x" if row["target_of"] == "ratio" else f" {row['unit']}"
    return f"<= {row['target']:g}{unit}"


def format_report(doc: dict[str, Any]) -> str:
    """Render the document as a plain-text table (the default output)."""
    text = table(
        "Scene sweeps: costs side by side (medians; ratio = value / versus)",
        [
            column("row", "label"),
            column("case", "case"),
            column("value", "value"),
            column("unit", "unit"),
            ("versus", lambda r: r["versus"] or "-", ""),
            column("value", "versus_value"),
            column("ratio", "ratio"),
            ("goal", _goal_cell, ""),
            ("met", lambda r: {None: "-", True: "met", False: "MISSED"}[r["met"]], ""),
        ],
        doc["rows"],
        [
            "skip rows: 'case' does work the scene does not need, 'versus' skips it; the ratio "
            "is what the skip saves.",
            "mu = 0 (no friction bookkeeping) and m = 0 (point contact) are contact-core "
            "properties: see tactile bench contact.",
        ],
        text=2,
    )
    return "\n".join([*heading(doc), text])
