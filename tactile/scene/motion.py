"""The base's motions, and scene kinematics as pure functions of time: base body, whisker
bases, obstacles.

The motions (:class:`BaseTranslation`, :class:`BaseRotation`, :class:`BasePath` through
:class:`Waypoints`) are frozen value types; :mod:`tactile.scene.schema` validates them
and builds scenes from them.

Poses are ``(x, y, heading)`` rows in m, m, rad (world frame, counter-clockwise angles).
Every function takes times of any shape ``(...)`` (a scalar, or ``(n,)`` frame times)
and returns arrays with the times' shape first, e.g. ``(n,) -> (n, 3)`` for the body pose
and ``(n,) -> (n, w, 3)`` for ``w`` whiskers. Rates are the exact time derivatives of
the poses; at a waypoint they are the rates of the segment that starts there (right
derivatives), and outside a path's time span the path holds still.

SE(2) composition, ``a o b``: pose ``b`` expressed in the frame of pose ``a``,

    a o b = (p_a + R(h_a) p_b,  h_a + h_b),
    d/dt (a o b) = (v_a + R(h_a) v_b + w_a J R(h_a) p_b,  w_a + w_b),

with ``R`` the rotation matrix, ``J = [[0, -1], [1, 0]]``, ``v`` velocities and ``w``
angular rates. The base body's pose is ``base.pose o motions[0] o motions[1] o ...``; a
whisker's base pose is ``body o (offset, angle + whisking(t))``. numpy only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # annotations only: the schema builds scenes from these motions
    from tactile.scene.schema import BaseProgram, Obstacle, Scene

__all__ = [
    "Waypoints",
    "BaseTranslation",
    "BaseRotation",
    "BasePath",
    "BaseMotion",
    "compose",
    "interpolate",
    "whisking_angle",
    "whisking_offsets",
    "body_pose",
    "body_pose_rate",
    "whisker_base_poses",
    "whisker_base_rates",
    "obstacle_centres",
    "obstacle_velocities",
]

Array = NDArray[np.float64]


# -- the base's motions ------------------------------------------------------------------


@dataclass(frozen=True)
class Waypoints:
    """A piecewise-linear path through knots, held constant outside its time span.

    Parameters
    ----------
    times : tuple of float
        Knot times, s, strictly increasing, at least two.
    values : tuple of tuple of float
        The value at each knot (one row per time): ``(x, y, heading)`` in m, m, rad for a
        base path, ``(x, y)`` in m for an obstacle path.
    """

    times: tuple[float, ...]
    values: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class BaseTranslation:
    """The base body moves at a constant velocity.

    Parameters
    ----------
    velocity : tuple of 2 float
        m/s, in the frame left by the motions before it (the world frame when it comes
        first and ``base.pose`` has heading 0).
    """

    velocity: tuple[float, float]


@dataclass(frozen=True)
class BaseRotation:
    """The base body turns about its own origin at a constant rate.

    Parameters
    ----------
    rate : float
        rad/s, counter-clockwise positive.
    """

    rate: float


@dataclass(frozen=True)
class BasePath:
    """The base body follows waypoints ``(t, x, y, heading)``, linearly interpolated.

    Parameters
    ----------
    waypoints : Waypoints
        Values ``(x, y, heading)`` in m, m, rad, in the frame left by the motions before it.
    """

    waypoints: Waypoints


#: A motion of the base body, one component of :attr:`BaseProgram.motions`.
BaseMotion = BaseTranslation | BaseRotation | BasePath


# -- kinematics ----------------------------------------------------------------------------


def compose(
    a: ArrayLike, a_rate: ArrayLike, b: ArrayLike, b_rate: ArrayLike
) -> tuple[Array, Array]:
    """SE(2) composition ``a o b`` and its time derivative (module docstring).

    Parameters
    ----------
    a, b : array_like, shape (..., 3)
        Poses ``(x, y, heading)``: m, m, rad; ``b`` is expressed in ``a``'s frame.
    a_rate, b_rate : array_like, shape (..., 3)
        Their time derivatives: m/s, m/s, rad/s.

    Returns
    -------
    pose, rate : ndarray, shape (..., 3)
        ``a o b`` in ``a``'s parent frame, and its time derivative.

    Examples
    --------
    >>> compose([1.0, 0.0, np.pi / 2], [0, 0, 0], [1.0, 0.0, 0.0], [0, 0, 0])[0].round(12)
    array([1.        , 1.        , 1.57079633])
    """
    a, a_rate, b, b_rate = (np.asarray(v, dtype=float) for v in (a, a_rate, b, b_rate))
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    bx = c * b[..., 0] - s * b[..., 1]
    by = s * b[..., 0] + c * b[..., 1]
    pose = np.stack([a[..., 0] + bx, a[..., 1] + by, a[..., 2] + b[..., 2]], axis=-1)
    w = a_rate[..., 2]
    rate = np.stack(
        [
            a_rate[..., 0] + c * b_rate[..., 0] - s * b_rate[..., 1] - w * by,
            a_rate[..., 1] + s * b_rate[..., 0] + c * b_rate[..., 1] + w * bx,
            w + b_rate[..., 2],
        ],
        axis=-1,
    )
    return pose, rate


def interpolate(
    times: ArrayLike, knot_times: ArrayLike, knot_values: ArrayLike
) -> tuple[Array, Array]:
    """Piecewise-linear interpolation through knots, held constant outside them.

    Parameters
    ----------
    times : array_like, shape (...)
        s.
    knot_times : array_like, shape (m,)
        Strictly increasing, s, ``m >= 2``.
    knot_values : array_like, shape (m, d)
        One row per knot.

    Returns
    -------
    values : ndarray, shape (..., d)
    rates : ndarray, shape (..., d)
        Right derivatives: the slope of the segment ``[t_k, t_k+1)`` that contains the
        time, zero before the first knot and from the last knot on.
    """
    t = np.asarray(times, dtype=float)
    tk = np.asarray(knot_times, dtype=float)
    vk = np.asarray(knot_values, dtype=float)
    values = np.stack([np.interp(t, tk, vk[:, j]) for j in range(vk.shape[1])], axis=-1)
    slopes = np.diff(vk, axis=0) / np.diff(tk)[:, None]
    segment = np.searchsorted(tk, t, side="right") - 1
    inside = (segment >= 0) & (segment < len(tk) - 1)
    rates = np.where(inside[..., None], slopes[np.clip(segment, 0, len(tk) - 2)], 0.0)
    return values, rates


def whisking_angle(
    times: ArrayLike, frequency: float, amplitude: float, setpoint: float, phase: float
) -> tuple[Array, Array]:
    """Whisking angle offset ``setpoint + amplitude sin(2 pi f t + phase)`` and its rate.

    Parameters
    ----------
    times : array_like, shape (...)
        s.
    frequency : float
        ``f``, Hz.
    amplitude, setpoint, phase : float
        rad.

    Returns
    -------
    angle, rate : ndarray, shape (...)
        rad and rad/s (``2 pi f amplitude cos(2 pi f t + phase)``).
    """
    omega = 2.0 * np.pi * frequency
    arg = omega * np.asarray(times, dtype=float) + phase
    return setpoint + amplitude * np.sin(arg), omega * amplitude * np.cos(arg)


def _motion_state(motion: object, t: Array) -> tuple[Array, Array]:
    zero = np.zeros_like(t)
    if isinstance(motion, BaseTranslation):
        vx, vy = motion.velocity
        pose = np.stack([vx * t, vy * t, zero], axis=-1)
        return pose, np.broadcast_to([vx, vy, 0.0], pose.shape)
    if isinstance(motion, BaseRotation):
        pose = np.stack([zero, zero, motion.rate * t], axis=-1)
        return pose, np.broadcast_to([0.0, 0.0, motion.rate], pose.shape)
    if isinstance(motion, BasePath):
        return interpolate(t, motion.waypoints.times, motion.waypoints.values)
    raise TypeError(f"not a base motion: {motion!r}")


def _body_state(base: BaseProgram, times: ArrayLike) -> tuple[Array, Array]:
    t = np.asarray(times, dtype=float)
    pose = np.broadcast_to(np.asarray(base.pose, dtype=float), (*t.shape, 3))
    rate = np.zeros_like(pose)
    for motion in base.motions:
        pose, rate = compose(pose, rate, *_motion_state(motion, t))
    return np.array(pose), np.array(rate)


def body_pose(base: BaseProgram, times: ArrayLike) -> Array:
    """Pose of the base body.

    Parameters
    ----------
    base : BaseProgram
        The scene's base program.
    times : array_like, shape (...)
        s.

    Returns
    -------
    ndarray, shape (..., 3)
        ``(x, y, heading)``: m, m, rad.
    """
    return _body_state(base, times)[0]


def body_pose_rate(base: BaseProgram, times: ArrayLike) -> Array:
    """Time derivative of :func:`body_pose`, shape (..., 3): m/s, m/s, rad/s."""
    return _body_state(base, times)[1]


def whisking_offsets(base: BaseProgram, count: int, times: ArrayLike) -> tuple[Array, Array]:
    """Total whisking offset of each whisker's mount angle, and its rate.

    Parameters
    ----------
    base : BaseProgram
        Its :attr:`~BaseProgram.whisking` components add up per whisker.
    count : int
        Number of whiskers ``w``.
    times : array_like, shape (...)
        s.

    Returns
    -------
    angle, rate : ndarray, shape (..., w)
        rad and rad/s (zero for a whisker no component drives).
    """
    t = np.asarray(times, dtype=float)
    angle = np.zeros((*t.shape, count))
    rate = np.zeros((*t.shape, count))
    for whisk in base.whisking:
        a, r = whisking_angle(t, whisk.frequency, whisk.amplitude, whisk.setpoint, whisk.phase)
        for i in whisk.whiskers:
            angle[..., i] += a
            rate[..., i] += r
    return angle, rate


def _whisker_states(scene: Scene, times: ArrayLike) -> tuple[Array, Array]:
    t = np.asarray(times, dtype=float)
    body, body_rate = _body_state(scene.base, t)
    n = len(scene.whiskers)
    whisk, whisk_rate = whisking_offsets(scene.base, n, t)
    mount = np.zeros((*t.shape, n, 3))
    mount[..., :, 0] = [w.offset[0] for w in scene.whiskers]
    mount[..., :, 1] = [w.offset[1] for w in scene.whiskers]
    mount[..., :, 2] = np.array([w.angle for w in scene.whiskers]) + whisk
    mount_rate = np.zeros_like(mount)
    mount_rate[..., :, 2] = whisk_rate
    return compose(body[..., None, :], body_rate[..., None, :], mount, mount_rate)


def whisker_base_poses(scene: Scene, times: ArrayLike) -> Array:
    """Pose of each whisker's base: its position and clamped tangent angle.

    Position is the body pose applied to the mount offset; the angle is
    ``heading + mount angle + sum of the whisking offsets`` driving that whisker.

    Parameters
    ----------
    scene : Scene
    times : array_like, shape (...)
        s.

    Returns
    -------
    ndarray, shape (..., w, 3)
        ``(x, y, angle)`` per whisker, in scene order: m, m, rad.
    """
    return _whisker_states(scene, times)[0]


def whisker_base_rates(scene: Scene, times: ArrayLike) -> Array:
    """Time derivative of :func:`whisker_base_poses`, shape (..., w, 3): m/s, m/s, rad/s."""
    return _whisker_states(scene, times)[1]


def _obstacle_states(obstacles: Sequence[Obstacle], times: ArrayLike) -> tuple[Array, Array]:
    t = np.asarray(times, dtype=float)[..., None, None]
    centre = np.array([o.centre for o in obstacles], dtype=float).reshape(-1, 2)
    velocity = np.array([o.velocity or (0.0, 0.0) for o in obstacles], dtype=float).reshape(-1, 2)
    centres = centre + velocity * t
    velocities = np.broadcast_to(velocity, centres.shape).copy()
    for k, o in enumerate(obstacles):
        if o.path is not None:
            centres[..., k, :], velocities[..., k, :] = interpolate(
                t[..., 0, 0], o.path.times, o.path.values
            )
    return centres, velocities


def obstacle_centres(obstacles: Sequence[Obstacle], times: ArrayLike) -> Array:
    """Centres of obstacles: fixed, ``centre + velocity t``, or interpolated on a path.

    Parameters
    ----------
    obstacles : sequence of Obstacle
        ``k`` obstacles.
    times : array_like, shape (...)
        s.

    Returns
    -------
    ndarray, shape (..., k, 2)
        m.
    """
    return _obstacle_states(obstacles, times)[0]


def obstacle_velocities(obstacles: Sequence[Obstacle], times: ArrayLike) -> Array:
    """Velocities of the obstacles' centres, shape (..., k, 2), m/s (path: right slopes)."""
    return _obstacle_states(obstacles, times)[1]
