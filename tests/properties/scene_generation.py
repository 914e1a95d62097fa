"""Generated scenes and the invariants the scene property tests check on each
(tests/properties/test_scene_properties*.py): every sweep ends, every frame is solved or
marked, no shape enters an obstacle, the base loads balance the contact forces, and the
loads at common times agree between a scene's rate and three times it.

Each test module draws :data:`EXAMPLES` scenes of its families (two modules, so that
the default run's 200 scenes share the test workers), scene ``i`` from a
``random.Random`` seeded by the module, the seed and ``i``: the same scenes in any run,
whatever else the process ran (Hypothesis's derandomized draws are not: they mix in
constants from the source of every module loaded so far, so a scene set would change
with the test order and with tactile's own code). ``TACTILE_SCENE_EXAMPLES=2500`` draws
more per module, ``TACTILE_SCENE_SEED=N`` draws another set of scenes than the default
(``0``), so that a long run can be spread over several runs of distinct scenes, and
``TACTILE_SCENE_REPORT=FILE`` writes the counts (scenes, rows, solved, marked by cause,
frames off the sampling goal) there as JSON, per module and in total, after every scene,
so that a run that is stopped keeps the counts of the scenes it checked. A scene that
fails is named by its test id: ``test_...[17]`` is scene 17 of the module's set.
"""

from __future__ import annotations

import math
import os
import random
import time
from collections import Counter

from tactile.errors import SolverStalled
from tactile.scene.schema import Scene
from tactile.simulate import FRAME_BUDGET, sweep_scene
from tests.scene.scene_checks import at_rate, check_sweep, sampling_gap
from tests.strategies import add_to_report

EXAMPLES = int(os.environ.get("TACTILE_SCENE_EXAMPLES", "100"))
SEED = int(os.environ.get("TACTILE_SCENE_SEED", "0"))
#: Loads at common times agree to this fraction of each channel's full scale.
SAMPLING_TOL = 1e-6

COUNTS: Counter[str] = Counter()


def report(module: str) -> None:
    """Write :data:`COUNTS` to ``TACTILE_SCENE_REPORT`` (if set) under ``module``."""
    path = os.environ.get("TACTILE_SCENE_REPORT")
    if path:
        add_to_report(path, module, dict(sorted(COUNTS.items())))


def _whisker(rng: random.Random, name: str, kind: str, length: float, angle: float,
             offset: tuple[float, float]) -> dict:  # fmt: skip
    w = {"name": name, "length": length, "EI": rng.uniform(1e-5, 3e-4),
         "mu": rng.uniform(0.0, 1.0), "angle": angle, "offset": list(offset)}  # fmt: skip
    if kind == "tapered":
        w["taper"] = rng.uniform(1.5, 4.0)
    elif kind == "curved":
        w["rest_curvature"] = rng.uniform(-15.0, 15.0)
    return w


def _posts(rng: random.Random, count: int, reach: float, heading: float,
           moving: bool) -> list[dict]:  # fmt: skip
    """Posts within reach on either side of a whisker pointing along ``heading``."""
    posts = []
    for _ in range(count):
        d = rng.uniform(0.3, 0.9) * reach
        a = heading + rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 0.6)
        post = {"centre": [d * math.cos(a), d * math.sin(a)], "radius": rng.uniform(5e-4, 5e-3)}
        if moving:
            side = math.copysign(1.0, a - heading)
            post["velocity"] = [0.0, -side * rng.uniform(0.005, 0.05)]
        posts.append(post)
    return posts


def drawn_scene(module: str, index: int, families: tuple[str, ...]) -> tuple[Scene, str]:
    """Scene ``index`` of ``module``'s set (:data:`SEED`): a generated scene of one of
    ``families`` (``whisk``, ``moving``, ``drive``, ``array``, ``shaped``) and the name
    of its family."""
    rng = random.Random(f"{module}:{SEED}:{index}")
    family = rng.choice(families)
    length = rng.uniform(0.04, 0.1)
    motions: list[dict] = []
    frequency = rng.uniform(1.0, 6.0)
    whisk = {"kind": "whisk", "frequency": frequency, "amplitude": rng.uniform(0.15, 0.6),
             "phase": rng.uniform(0.0, 2 * math.pi)}  # fmt: skip
    # The whisk's peaks on, near or between frames: a rate of k or k + 1/2 frames per
    # half cycle, or a random one.
    per_half = rng.randint(6, 30) + rng.choice([0.0, 0.5, 1e-6, 0.37])
    rate = 2.0 * frequency * per_half
    frames = rng.randint(12, 30)
    kinds = ["uniform"]
    nw = 1
    moving = False
    if family == "whisk":
        motions = [whisk]
    elif family == "moving":
        moving, rate = True, rng.uniform(50.0, 400.0)
    elif family == "drive":
        speed = rng.uniform(0.005, 0.05)
        motions = [{"kind": "translation", "velocity": [speed, 0.0]}, whisk]
    elif family == "array":
        motions, nw = [whisk], rng.randint(2, 5)
        frames = rng.randint(8, 14)
    else:
        motions, kinds = [whisk], [rng.choice(["tapered", "curved"])]
        frames = rng.randint(5, 8)
    whiskers = []
    for k in range(nw):
        angle = (k - (nw - 1) / 2) * 0.5
        offset = (0.0, 0.01 * (k - (nw - 1) / 2))
        whiskers.append(_whisker(rng, f"w{k}", kinds[0], length, angle, offset))
    posts = _posts(rng, rng.randint(1, 4 if nw == 1 else 2), length, 0.0, moving)
    doc = {"base": {"motion": motions}, "whiskers": whiskers, "obstacles": posts,
           "sensor": {"rate": rate, "frames": frames}}  # fmt: skip
    return Scene.from_dict(doc), f"{family}-{kinds[0]}"


def _sweep(scene, **kwargs):  # type: ignore[no-untyped-def]
    """The sweep, or ``None`` if a frame went over :data:`FRAME_BUDGET` (a typed error
    that names the frame and the obstacle: counted, not a failure of the invariants)."""
    clock = time.perf_counter()
    try:
        s = sweep_scene(scene, **kwargs)
    except SolverStalled as exc:
        assert "frame" in str(exc) and "obstacle" in str(exc)
        COUNTS["sweeps stopped by the frame budget"] += 1
        return None
    # A sweep that spins would not end: every frame within the budget.
    assert time.perf_counter() - clock <= FRAME_BUDGET * scene.sensor.frames * len(scene.whiskers)
    return s


def check_generated(module: str, index: int, families: tuple[str, ...]) -> None:
    """Sweep scene ``index`` of ``module`` (:func:`drawn_scene`), check its invariants, count
    what was seen and report the counts under ``module``."""
    try:
        _check(*drawn_scene(module, index, families))
    except Exception:
        COUNTS["scenes that failed an invariant"] += 1
        raise
    finally:
        report(module)


def _check(scene: Scene, family: str) -> None:
    s = _sweep(scene, detail=True)
    COUNTS["scenes"] += 1
    COUNTS[f"scenes {family}"] += 1
    if s is None:
        return
    counts = check_sweep(scene, s)
    COUNTS["rows"] += counts["rows"]
    COUNTS["rows marked unsolved"] += counts["unsolved"]
    COUNTS[f"rows marked unsolved: {family}"] += counts["unsolved"]
    for e in s.events:
        if e.kind == "solver-failure":
            COUNTS[f"unsolved runs: {e.message.split(':')[1].strip()[:60]}"] += 1
    if not s.contact.any() or family.endswith(("tapered", "curved")):
        return
    fine = _sweep(at_rate(scene, 3))
    if fine is None:
        return
    gap, per_frame = sampling_gap(scene, 3, (s, fine))
    COUNTS["rows compared at 3x"] += len(per_frame)
    # Frames solved one by one: after a handover, with several contacts, a snap, or a
    # contact the frame-wise solver began (one present at the first frame, at a tip).
    framewise = {e.t for e in (*s.events, *fine.events)
                 if e.kind in ("handover", "multi-contact", "snap")
                 or e.message.startswith("multi-contact solver")}  # fmt: skip
    if not framewise:
        # The contact core alone (no frame solved frame by frame): exact at any rate.
        COUNTS["rows off the sampling goal (contact core)"] += int((per_frame > SAMPLING_TOL).sum())
        assert gap <= SAMPLING_TOL, (family, gap)
    else:
        # Frames solved one by one follow the program through its stations, but locate a
        # slip reversal, a slip-off or a new contact only to a sub-step, and two posts
        # closing on the whisker from both sides have no unique quasi-static outcome:
        # counted, not asserted (docs/mechanics.md, "frame-wise frames").
        COUNTS["scenes with frame-wise frames"] += 1
        COUNTS["rows off the sampling goal (frame-wise)"] += int((per_frame > SAMPLING_TOL).sum())
        COUNTS["scenes with frame-wise frames off by more than 1e-2"] += int(gap > 1e-2)
