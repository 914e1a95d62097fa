"""The motion program evaluated at one time: exact poses between frames.

:mod:`tactile.scene.motion` evaluates the program over arrays of frame times. A contact
solver that traces the motion between frames asks for one time at a time, thousands of
times per episode, so this module evaluates the same formulas on Python floats (``math``,
no arrays: a call costs microseconds, not the tens that numpy's per-call overhead would).
Both follow docs/scenes.md; tests/scene/test_program.py holds them equal to rounding.

A program is piecewise smooth: whisking is a sinusoid, translations and rotations are
linear in time, and waypoint paths are linear between waypoints. Velocities jump at a
path's waypoints (and where it starts and stops holding); :func:`kinks` lists those
times, and every function takes ``left=True`` for the rate just before such a time.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from typing import Protocol, cast

from tactile.scene.motion import BasePath, BaseRotation, BaseTranslation, Waypoints
from tactile.scene.schema import Obstacle, Scene

__all__ = ["Pose", "whisker_program", "obstacle_program", "relative_program", "kinks"]

#: ``(pose, rate)``: a pose ``(x, y, heading)`` (m, m, rad) and its time derivative.
Pose = tuple[tuple[float, float, float], tuple[float, float, float]]


class PoseProgram(Protocol):
    """``f(t, left=False) -> (pose, rate)``: a :data:`Pose` as a function of time."""

    def __call__(self, t: float, left: bool = False, /) -> Pose: ...


def _waypoint(path: Waypoints, t: float, left: bool) -> tuple[list[float], list[float]]:
    """Linear interpolation of ``path`` at ``t`` and its slope (held outside the span).

    At a waypoint the slope is the segment's that starts there, or with ``left`` the one
    that ends there.
    """
    times, values = path.times, path.values
    n = len(times)
    i = bisect_right(times, t) - 1
    if left and 0 <= i < n and t == times[i]:
        i -= 1
    if i < 0:
        return list(values[0]), [0.0] * len(values[0])
    if i >= n - 1:
        return list(values[-1]), [0.0] * len(values[-1])
    a, b = values[i], values[i + 1]
    h = times[i + 1] - times[i]
    f = (t - times[i]) / h
    return [x + f * (y - x) for x, y in zip(a, b, strict=True)], [
        (y - x) / h for x, y in zip(a, b, strict=True)
    ]


def _compose(a: Pose, b: Pose) -> Pose:
    """SE(2) composition ``a o b`` and its rate (:func:`tactile.scene.motion.compose`)."""
    (ax, ay, ah), (avx, avy, aw) = a
    (bx, by, bh), (bvx, bvy, bw) = b
    c, s = math.cos(ah), math.sin(ah)
    rx, ry = c * bx - s * by, s * bx + c * by
    pose = (ax + rx, ay + ry, ah + bh)
    rate = (avx + c * bvx - s * bvy - aw * ry, avy + s * bvx + c * bvy + aw * rx, aw + bw)
    return pose, rate


def whisker_program(scene: Scene, w: int) -> PoseProgram:
    """Whisker ``w``'s base pose and rate as a function of time.

    Parameters
    ----------
    scene : Scene
    w : int
        Index into ``scene.whiskers``.

    Returns
    -------
    callable
        ``f(t, left=False) -> ((x, y, angle), (vx, vy, rate))``: the clamped base of the
        whisker, world frame, m, m, rad and their time derivatives; ``left`` takes the
        rates' left limits at a kink.
    """
    base = scene.base
    mounted = scene.whiskers[w]
    whisks = [
        (2.0 * math.pi * k.frequency, k.amplitude, k.setpoint, k.phase)
        for k in base.whisking
        if w in k.whiskers
    ]
    motions = base.motions
    start: Pose = (
        cast("tuple[float, float, float]", tuple(map(float, base.pose))),
        (0.0, 0.0, 0.0),
    )
    ox, oy = (float(v) for v in mounted.offset)
    angle = float(mounted.angle)

    def program(t: float, left: bool = False) -> Pose:
        body = start
        for m in motions:
            if isinstance(m, BaseTranslation):
                vx, vy = m.velocity
                step = ((vx * t, vy * t, 0.0), (vx, vy, 0.0))
            elif isinstance(m, BaseRotation):
                step = ((0.0, 0.0, m.rate * t), (0.0, 0.0, m.rate))
            else:
                p, r = _waypoint(m.waypoints, t, left)
                step = ((p[0], p[1], p[2]), (r[0], r[1], r[2]))
            body = _compose(body, step)
        a, rate = angle, 0.0
        for omega, amp, setpoint, phase in whisks:
            arg = omega * t + phase
            a += setpoint + amp * math.sin(arg)
            rate += omega * amp * math.cos(arg)
        return _compose(body, ((ox, oy, a), (0.0, 0.0, rate)))

    return program


#: ``(centre, velocity)``: an obstacle's centre ``(x, y)`` (m) and its velocity (m/s).
Centre = tuple[tuple[float, float], tuple[float, float]]


class CentreProgram(Protocol):
    """``f(t, left=False) -> (centre, velocity)``: a :data:`Centre` as a function of time."""

    def __call__(self, t: float, left: bool = False, /) -> Centre: ...


def obstacle_program(obstacle: Obstacle) -> CentreProgram:
    """An obstacle's centre and velocity as a function of time.

    Returns
    -------
    callable
        ``f(t, left=False) -> ((x, y), (vx, vy))``: m and m/s, world frame.
    """
    cx, cy = (float(v) for v in obstacle.centre)
    if obstacle.path is not None:
        path = obstacle.path

        def on_path(t: float, left: bool = False) -> Centre:
            p, r = _waypoint(path, t, left)
            return (p[0], p[1]), (r[0], r[1])

        return on_path
    vx, vy = obstacle.velocity or (0.0, 0.0)
    return lambda t, left=False: ((cx + vx * t, cy + vy * t), (vx, vy))


def relative_program(scene: Scene, w: int, j: int, scale: float) -> PoseProgram:
    """Whisker ``w``'s base pose relative to obstacle ``j``'s centre, lengths over ``scale``.

    The obstacle translates without turning, so the relative pose is
    ``((x_b - x_c) / scale, (y_b - y_c) / scale, angle)``, with its rate likewise: the
    driving program of :class:`tactile.mechanics.drive.TimedPath`.
    """
    base = whisker_program(scene, w)
    centre = obstacle_program(scene.obstacles[j])

    def program(t: float, left: bool = False) -> Pose:
        (x, y, a), (vx, vy, rate) = base(t, left)
        (cx, cy), (cvx, cvy) = centre(t, left)
        return ((x - cx) / scale, (y - cy) / scale, a), (
            (vx - cvx) / scale,
            (vy - cvy) / scale,
            rate,
        )

    return program


def kinks(scene: Scene, j: int | None = None) -> tuple[float, ...]:
    """Times at which the motion of the whiskers' bases, or of obstacle ``j``, has a kink.

    The waypoints of every base path (the body carries every whisker) and, with ``j``, of
    obstacle ``j``'s path: its velocity jumps there. Translations, rotations and whisking
    are smooth.

    Returns
    -------
    tuple of float
        Sorted, distinct, s.
    """
    times: set[float] = set()
    for m in scene.base.motions:
        if isinstance(m, BasePath):
            times.update(m.waypoints.times)
    if j is not None:
        path = scene.obstacles[j].path
        if path is not None:
            times.update(path.times)
    return tuple(sorted(times))
