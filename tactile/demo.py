"""``tactile demo``: sweep the built-in scene, estimate its posts, compare with the truth.

The README's main job. On :func:`tactile.scene.default_scene` (a nitinol robot whisker
whisked at 2 Hz between two posts, sampled at 500 Hz with realistic noise and 16-bit
quantisation) it

1. sweeps the scene (:func:`tactile.simulate.sweep_scene`) and applies the sensor;
2. runs every built-in estimator on the measured signals only (base pose and loads; no
   ground-truth column is read);
3. matches each method's obstacles to the true posts (minimum total centre distance,
   :func:`tactile.estimation.scoring.match` without a gate) and tabulates the errors;
4. writes a rerun recording of the sweep (``demo.rrd``; :mod:`tactile.recording`) with
   each method's tracks over time (:func:`tactile.beliefs.sample_beliefs`, a second pass
   that is not timed) beside the true posts, and a figure (``demo.png``;
   :func:`tactile.figures.estimate_figure`): the posts and the final estimates seen from
   above, and the measured signals.

Errors are reported in mm and as a percentage of the whisker length ``L_w`` (centre) or of
the true radius (radius). Friction is fitted, not taken from the scene: the robot does
not know its obstacles' friction.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Sequence

    from tactile.estimation.protocol import ObstacleEstimate

__all__ = ["DemoRow", "DemoResult", "run_demo", "format_table", "demo_json"]

#: The built-in methods, in the order the table lists them.
METHODS = ("ukf", "lookup", "inverse", "classic")


@dataclass(frozen=True)
class DemoRow:
    """One method's estimate of one true post (or a spurious estimate).

    Attributes
    ----------
    method : str
        Estimator name.
    obstacle : int
        Index of the true post, ``-1`` for an estimate matched to none (spurious), ``-2``
        for a track the method could not estimate (``valid`` false: no numbers).
    x, y, radius : float
        The estimate, m (``radius`` NaN for a position-only method, all NaN for a post
        the method missed).
    centre_error : float
        Distance from the true centre, m (NaN if missed or spurious).
    radius_error : float
        ``|R_est - R| / R`` (NaN where there is no radius).
    frames : int
        Frames behind the estimate.
    """

    method: str
    obstacle: int
    x: float
    y: float
    radius: float
    centre_error: float
    radius_error: float
    frames: int


@dataclass(frozen=True)
class DemoResult:
    """What :func:`run_demo` did.

    Attributes
    ----------
    rows : tuple of DemoRow
        Per method, per true post (then spurious estimates).
    truth : tuple of (x, y, radius)
        The true posts, m.
    length : float
        Whisker length ``L_w``, m.
    seconds : dict
        Wall time of the sweep and of each method's own work, s.
    setup_seconds : dict
        Each method's one-time costs (building it, its imports, its tables), s.
    frames : int
        Signal rows fed to each estimator.
    recording : str or None
        Path of the recording written.
    figure : str or None
        Path of the figure written.
    """

    rows: tuple[DemoRow, ...]
    truth: tuple[tuple[float, float, float], ...]
    length: float
    seconds: dict[str, float]
    setup_seconds: dict[str, float]
    frames: int
    recording: str | None
    figure: str | None = None


def _rows(
    method: str,
    truth: tuple[tuple[float, float, float], ...],
    estimates: Sequence[ObstacleEstimate],
) -> list[DemoRow]:
    from tactile.estimation.scoring import match

    # No gate: every estimate may take any post.
    matched = match(np.array(truth, dtype=float).reshape(-1, 3), estimates, math.inf)
    pairs = {i: j for i, j, _ in matched}
    out = []
    for j, (x, y, r) in enumerate(truth):
        if j not in pairs:
            out.append(DemoRow(method, j, *(math.nan,) * 5, 0))
            continue
        e = estimates[pairs[j]]
        radius = math.nan if e.radius is None else e.radius
        out.append(DemoRow(method, j, e.x, e.y, radius, math.hypot(e.x - x, e.y - y),
                           abs(radius - r) / r, e.frames))  # fmt: skip
    for k in sorted(set(range(len(estimates))) - set(pairs.values())):
        e = estimates[k]
        radius = math.nan if e.radius is None else e.radius
        out.append(DemoRow(method, -1 if e.valid else -2, e.x, e.y, radius, math.nan, math.nan,
                           e.frames))  # fmt: skip
    return out


def run_demo(
    out: str | os.PathLike[str] | None = "demo.rrd",
    *,
    scene: Any = None,
    methods: tuple[str, ...] = METHODS,
    figure: str | os.PathLike[str] | None = None,
) -> DemoResult:
    """Sweep, estimate with every method, compare, record and draw.

    Parameters
    ----------
    out : path-like or None
        Recording to write (``.rrd``); ``None`` for none.
    figure : path-like or None
        Figure to write (PNG, :func:`tactile.figures.estimate_figure`); ``None`` for none.
    scene : tactile.scene.Scene, optional
        Default :func:`tactile.scene.default_scene`.
    methods : tuple of str
        Built-in estimators to run (:data:`METHODS`).

    Returns
    -------
    DemoResult
    """
    from tactile.estimation.command import setup_for
    from tactile.estimation.methods import factory, make
    from tactile.estimation.protocol import run_factory
    from tactile.estimation.signals import INPUTS, Frames
    from tactile.scene import default_scene
    from tactile.simulate import measured, sweep_scene

    if out is not None:
        from tactile.recording import check_recording_path

        check_recording_path(out, name="--out")
    scene = default_scene() if scene is None else scene
    t0 = time.perf_counter()
    signals = measured(sweep_scene(scene, detail=out is not None), scene.sensor)
    seconds = {"sweep": time.perf_counter() - t0}
    setup_seconds: dict[str, float] = {}
    columns = signals.columns()
    frames = Frames.from_columns({name: columns[name] for name in (*INPUTS, "status")})
    setup, frames = setup_for(frames, scene=scene)
    truth = tuple((float(o.centre[0]), float(o.centre[1]), float(o.radius))
                  for o in scene.obstacles)  # fmt: skip
    rows: list[DemoRow] = []
    final = {}
    for name in methods:
        res = run_factory(factory(name), setup, frames)
        seconds[name] = res.seconds
        setup_seconds[name] = res.setup_seconds
        rows.extend(_rows(name, truth, res.obstacles))
        final[name] = [e for e in res.obstacles if e.valid]
    recording = drawn = None
    if out is not None:
        from tactile.beliefs import sample_beliefs
        from tactile.recording import write_recording

        beliefs = [b for name in methods for b in sample_beliefs(make(name, setup), frames)]
        recording = os.fspath(write_recording(out, scene, signals, beliefs=beliefs))
    if figure is not None:
        from tactile.figures import estimate_figure

        drawn = os.fspath(estimate_figure(figure, frames, estimates=final, truth=truth,
                                          names=[w.name for w in scene.whiskers]))  # fmt: skip
    return DemoResult(tuple(rows), truth, float(scene.whiskers[0].length), seconds,
                      setup_seconds, len(frames), recording, drawn)  # fmt: skip


def format_table(result: DemoResult) -> str:
    """The truth-vs-estimate table as text (mm; % of ``L_w``; % of the true radius)."""

    def mm(v: float) -> str:
        return "-" if math.isnan(v) else f"{1e3 * v:.3f}"

    def pct(v: float) -> str:
        return "-" if math.isnan(v) else f"{100 * v:.2f}"

    head = ("method", "post", "x mm", "y mm", "R mm", "centre err mm", "% L_w", "R err %",
            "frames", "setup s", "us/frame")  # fmt: skip
    lines = [head]
    for j, (x, y, r) in enumerate(result.truth):
        lines.append(("truth", str(j), mm(x), mm(y), mm(r), "", "", "", "", "", ""))
    for row in result.rows:
        per = 1e6 * result.seconds[row.method] / max(result.frames, 1)
        post = {-1: "spurious", -2: "invalid"}.get(row.obstacle, str(row.obstacle))
        lines.append((row.method, post,
                      mm(row.x), mm(row.y), mm(row.radius), mm(row.centre_error),
                      pct(row.centre_error / result.length), pct(row.radius_error),
                      str(row.frames), f"{result.setup_seconds[row.method]:.2f}",
                      f"{per:.0f}"))  # fmt: skip
    widths = [max(len(line[i]) for line in lines) for i in range(len(head))]
    text = ["  ".join(c.rjust(w) for c, w in zip(line, widths, strict=True)) for line in lines]
    text.insert(1, "  ".join("-" * w for w in widths))
    foot = f"sweep {result.seconds['sweep']:.2f} s for {result.frames} frames"
    if result.recording:
        foot += f"; recording: {result.recording} (open with: tactile view {result.recording})"
    if result.figure:
        foot += f"; figure: {result.figure}"
    return "\n".join([*text, "", foot])


def demo_json(result: DemoResult) -> dict[str, Any]:
    """The demo's result as JSON (SI: m, s; NaN as null)."""

    def num(v: float) -> float | None:
        return None if math.isnan(v) else v

    rows = [
        {"method": r.method, "obstacle": r.obstacle, "x": num(r.x), "y": num(r.y),
         "radius": num(r.radius), "centre_error": num(r.centre_error),
         "radius_error": num(r.radius_error), "frames": r.frames}
        for r in result.rows
    ]  # fmt: skip
    truth = [{"x": x, "y": y, "radius": r} for x, y, r in result.truth]
    return {
        "truth": truth, "estimates": rows, "whisker_length": result.length,
        "frames": result.frames, "seconds": result.seconds,
        "setup_seconds": result.setup_seconds, "recording": result.recording,
        "figure": result.figure,
    }  # fmt: skip
