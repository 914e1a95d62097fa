"""The pymunk adapter: the scene's kinematics and the contact broad phase.

This is the only module of tactile that imports pymunk. A :class:`World` holds a
``pymunk.Space`` in which

* the base body is a kinematic body, posed and given its velocity at every
  :meth:`World.advance_to` from :mod:`tactile.scene.motion`;
* every moving obstacle is a kinematic body of its own, posed the same way;
* every fixed obstacle is a static circle on the space's static body.

Positions are set exactly from the motion program (the space is never stepped, so no
integration error accumulates). :meth:`World.candidates` is the broad phase: one pymunk
point query per whisker over the disk of radius ``L_w`` about the whisker's base, the
region an inextensible whisker of length ``L_w`` can reach, then an exact distance filter
(optionally a tighter sector, see :meth:`World.candidates`).

pymunk 7 pitfalls this module handles, each pinned by a test in tests/scene/test_world.py:

* a shape holds only a weak reference to its body (and a body only weak references to its
  shapes): the world keeps strong references to every body and shape it creates, and maps
  obstacles to bodies directly rather than through ``shape.body``;
* the spatial index is stale after a kinematic body is moved until the space is stepped
  or reindexed: :meth:`World.advance_to` reindexes the shapes of every body it moves;
* point queries keep shapes strictly closer than ``max_distance``, and a radius segment
  query is not a safe reach test (the whisker bends off its straight line): the broad
  phase queries a slightly padded disk and applies the exact test itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pymunk
from numpy.typing import NDArray

from tactile.errors import TactileInputError, check_finite
from tactile.scene import motion
from tactile.scene.schema import Scene

__all__ = ["World", "ObstacleState", "WhiskerBase"]

#: The broad phase's query filter: none, since the space holds only the obstacles' disks
#: (a category per shape would cost a pymunk attribute write per obstacle at build time).
_EVERY_SHAPE = pymunk.ShapeFilter()

#: Relative padding of the pymunk query radius; the exact test follows it.
_QUERY_PAD = 1e-6

Array = NDArray[np.float64]


class ObstacleState(NamedTuple):
    """An obstacle at the world's current time.

    Attributes
    ----------
    centre : ndarray, shape (2,)
        Centre of the disk, m.
    velocity : ndarray, shape (2,)
        Velocity of the centre, m/s (zero for a fixed post).
    radius : float
        m.
    mu : float or None
        Its own friction coefficient; ``None`` takes the whisker's (see
        :meth:`tactile.scene.schema.Scene.contact_mu`).
    """

    centre: Array
    velocity: Array
    radius: float
    mu: float | None


class WhiskerBase(NamedTuple):
    """A whisker's clamped base at the world's current time.

    Attributes
    ----------
    position : ndarray, shape (2,)
        m.
    velocity : ndarray, shape (2,)
        m/s.
    angle : float
        Clamped tangent angle: heading + mount angle + whisking, rad.
    angular_rate : float
        rad/s.
    """

    position: Array
    velocity: Array
    angle: float
    angular_rate: float


class World:
    """A scene's kinematic world at one time, with the contact broad phase.

    A mutable handle (it holds the pymunk space); build it with :meth:`from_scene` and
    move it with :meth:`advance_to`.

    Examples
    --------
    >>> from tactile.scene import default_scene
    >>> world = World.from_scene(default_scene())
    >>> world.advance_to(0.1)
    >>> world.candidates(0)
    array([0, 1])
    """

    def __init__(
        self,
        scene: Scene,
        space: pymunk.Space,
        base_body: pymunk.Body,
        bodies: tuple[pymunk.Body, ...],
        shapes: tuple[pymunk.Circle, ...],
    ) -> None:
        self._scene = scene
        self._space = space
        self._base_body = base_body
        # Strong references: pymunk shapes refer to their bodies only weakly.
        self._bodies = bodies
        self._shapes = shapes
        self._index: dict[pymunk.Shape, int] = {shape: i for i, shape in enumerate(shapes)}
        self._moving = tuple(i for i, o in enumerate(scene.obstacles) if o.kinematic)
        self._radii = np.array([o.radius for o in scene.obstacles], dtype=float)
        self._centres = motion.obstacle_centres(scene.obstacles, 0.0).reshape(-1, 2)
        self._velocities = np.zeros_like(self._centres)
        self._time = math.nan
        self._whisk: list[Array] = [np.zeros(len(scene.whiskers))] * 2
        self._table: dict[float, int] = {}
        self._cached: tuple[Array, ...] = ()

    @classmethod
    def from_scene(cls, scene: Scene) -> World:
        """Build the pymunk space of a scene, posed at ``t = 0``.

        Parameters
        ----------
        scene : Scene

        Returns
        -------
        World
        """
        space = pymunk.Space()
        base_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        static = space.static_body
        bodies: list[pymunk.Body] = []
        shapes: list[pymunk.Circle] = []
        for obstacle in scene.obstacles:
            if obstacle.kinematic:
                body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
                shape = pymunk.Circle(body, obstacle.radius)
            else:
                body = static
                shape = pymunk.Circle(body, obstacle.radius, obstacle.centre)
            bodies.append(body)
            shapes.append(shape)
        # One call for all: the space holds only the bodies and the obstacles' disks.
        space.add(base_body, *{id(b): b for b in bodies if b is not static}.values(), *shapes)
        world = cls(scene, space, base_body, tuple(bodies), tuple(shapes))
        world.advance_to(0.0)
        return world

    @property
    def scene(self) -> Scene:
        """The scene this world simulates."""
        return self._scene

    @property
    def moving(self) -> bool:
        """Whether any obstacle moves (else :meth:`near` needs no :meth:`advance_to`)."""
        return bool(self._moving)

    @property
    def time(self) -> float:
        """The current time, s."""
        return self._time

    @property
    def space(self) -> pymunk.Space:
        """The underlying pymunk space, for inspection and drawing only."""
        return self._space

    def prepare(self, times: NDArray[np.float64]) -> None:
        """Evaluate the motion program once, vectorised, at the times a sweep will visit.

        :meth:`advance_to` at one of these times then only copies the cached poses into
        the pymunk bodies (the program's scalar evaluation costs far more than the query).

        Parameters
        ----------
        times : ndarray, shape (n,)
            s.
        """
        times = np.asarray(times, dtype=float)
        scene = self._scene
        moving = [scene.obstacles[i] for i in self._moving]
        whisk = motion.whisking_offsets(scene.base, len(scene.whiskers), times)
        self._cached = (
            motion.body_pose(scene.base, times).reshape(-1, 3),
            motion.body_pose_rate(scene.base, times).reshape(-1, 3),
            motion.obstacle_centres(moving, times).reshape(len(times), -1, 2),
            motion.obstacle_velocities(moving, times).reshape(len(times), -1, 2),
            np.asarray(whisk[0]).reshape(len(times), -1),
            np.asarray(whisk[1]).reshape(len(times), -1),
        )
        self._table = {float(t): k for k, t in enumerate(times)}

    def _program(self, t: float) -> tuple[Array, ...]:
        """Base pose and rate, moving centres and velocities, whisking offsets at ``t``."""
        k = self._table.get(t)
        if k is not None:
            return tuple(a[k] for a in self._cached)
        scene = self._scene
        moving = [scene.obstacles[i] for i in self._moving]
        whisk = motion.whisking_offsets(scene.base, len(scene.whiskers), t)
        return (
            motion.body_pose(scene.base, t),
            motion.body_pose_rate(scene.base, t),
            motion.obstacle_centres(moving, t).reshape(-1, 2),
            motion.obstacle_velocities(moving, t).reshape(-1, 2),
            np.asarray(whisk[0]).ravel(),
            np.asarray(whisk[1]).ravel(),
        )

    def advance_to(self, t: float) -> None:
        """Pose the base body and the moving obstacles at time ``t``.

        Positions and velocities come exactly from the scene's motion program, so ``t``
        may go forward or back. The shapes of every moved body are reindexed, so queries
        see the new poses at once.

        Parameters
        ----------
        t : float
            s.
        """
        t = check_finite("t", t)
        if t == self._time:
            return
        pose, rate, centres, velocities, *self._whisk = self._program(t)
        body = self._base_body
        body.position = (float(pose[0]), float(pose[1]))
        body.angle = float(pose[2])
        body.velocity = (float(rate[0]), float(rate[1]))
        body.angular_velocity = float(rate[2])
        if self._moving:
            for k, i in enumerate(self._moving):
                body = self._bodies[i]
                body.position = (float(centres[k, 0]), float(centres[k, 1]))
                body.velocity = (float(velocities[k, 0]), float(velocities[k, 1]))
                self._space.reindex_shapes_for_body(body)
                self._centres[i] = tuple(body.position)
                self._velocities[i] = tuple(body.velocity)
        self._time = t

    def _check_whisker(self, whisker_index: int) -> int:
        return _check_index("whisker_index", whisker_index, len(self._scene.whiskers))

    def whisker_base(self, whisker_index: int) -> WhiskerBase:
        """The clamped base of a whisker now: the mount point carried by the base body.

        Parameters
        ----------
        whisker_index : int
            Index into ``scene.whiskers``.

        Returns
        -------
        WhiskerBase
            Position (m) and velocity (m/s) of the base point, clamped tangent angle
            (rad) and its rate (rad/s), in the world frame.
        """
        i = self._check_whisker(whisker_index)
        mounted = self._scene.whiskers[i]
        body = self._base_body
        position = body.local_to_world(mounted.offset)
        velocity = body.velocity_at_world_point(position)
        whisk, whisk_rate = self._whisk
        return WhiskerBase(
            position=np.array(position, dtype=float),
            velocity=np.array(velocity, dtype=float),
            angle=body.angle + mounted.angle + float(whisk[i]),
            angular_rate=body.angular_velocity + float(whisk_rate[i]),
        )

    def candidates(self, whisker_index: int, *, max_bend: float | None = None) -> NDArray[np.intp]:
        """Obstacles that could touch a whisker now (the broad phase).

        Without ``max_bend`` the whisker's reach is the disk of radius ``L_w`` about its
        base, which holds for any deflection (the whisker is inextensible). With
        ``max_bend = beta`` the caller asserts that the whisker's tangent stays within
        ``beta`` of its clamped angle ``theta_b`` everywhere; every point of the whisker
        is then a sum of unit vectors in that cone, so its reach is the sector of radius
        ``L_w`` and half-angle ``beta`` about ``theta_b`` (convex for ``beta <= pi/2``).

        Parameters
        ----------
        whisker_index : int
            Index into ``scene.whiskers``.
        max_bend : float, optional
            ``beta``, rad, in ``(0, pi/2]``.

        Returns
        -------
        ndarray of int, shape (k,)
            Sorted indices into ``scene.obstacles`` of every obstacle whose disk meets the
            reach region (touching included): ``|c - b| - R <= L_w`` for the disk.
        """
        i = self._check_whisker(whisker_index)
        if max_bend is not None:
            beta = check_finite("max_bend", max_bend)
            if not 0.0 < beta <= math.pi / 2:
                raise TactileInputError(f"max_bend: must be in (0, pi/2], got {max_bend!r}")
        reach = self._scene.whiskers[i].length
        base = self.whisker_base(i)
        found = self.near(base.position, reach)
        if max_bend is not None:
            offset = self._centres[found] - base.position
            found = found[_sector_distance(offset, base.angle, beta, reach) <= self._radii[found]]
        return found

    def near(self, point: Sequence[float] | Array, reach: float) -> NDArray[np.intp]:
        """Obstacles whose disk comes within ``reach`` of ``point`` (the broad phase of
        :meth:`candidates` at a given base point), by one pymunk point query.

        Parameters
        ----------
        point : pair of float or ndarray, shape (2,)
            m.
        reach : float
            m.

        Returns
        -------
        ndarray of int, shape (k,)
            Sorted obstacle indices with ``|c - point| - R <= reach``.
        """
        hits = self._space.point_query(
            (float(point[0]), float(point[1])), reach * (1.0 + _QUERY_PAD), _EVERY_SHAPE
        )
        if not hits:
            return np.empty(0, dtype=np.intp)
        found = np.array(sorted(self._index[h.shape] for h in hits), dtype=np.intp)
        offset = self._centres[found] - point
        keep = np.hypot(offset[:, 0], offset[:, 1]) - self._radii[found] <= reach
        near: NDArray[np.intp] = found[keep]
        return near

    def obstacle_state(self, obstacle_index: int) -> ObstacleState:
        """An obstacle's centre, velocity, radius and friction coefficient now.

        Parameters
        ----------
        obstacle_index : int
            Its place in ``scene.obstacles``: the ``[[obstacles]]`` in file order, then
            the posts of each ``[[obstacle_fields]]`` table.

        Returns
        -------
        ObstacleState
            Centre (m), velocity (m/s), radius (m), and its own ``mu`` or ``None``.
        """
        k = _check_index("obstacle_index", obstacle_index, len(self._scene.obstacles))
        o = self._scene.obstacles[k]
        return ObstacleState(
            centre=self._centres[k].copy(),
            velocity=self._velocities[k].copy(),
            radius=o.radius,
            mu=o.mu,
        )


def _check_index(name: str, value: int, count: int) -> int:
    """Return ``value`` as an int, or raise unless it is an integer in ``[0, count)``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TactileInputError(f"{name}: must be an integer, got {value!r}")
    if not 0 <= value < count:
        raise TactileInputError(f"{name}: must be in [0, {count}), got {value!r}")
    return int(value)


def _sector_distance(points: Array, angle: float, half_angle: float, radius: float) -> Array:
    """Distance from points to a circular sector with its apex at the origin.

    Parameters
    ----------
    points : ndarray, shape (k, 2)
        Relative to the apex, m.
    angle : float
        Direction of the sector's axis, rad.
    half_angle : float
        rad, in ``(0, pi/2]``.
    radius : float
        m.

    Returns
    -------
    ndarray, shape (k,)
        ``0`` inside. A point within the sector's angular range is nearest to the arc or
        inside; any other is nearest to one of the two straight edges.
    """
    c, s = math.cos(angle), math.sin(angle)
    x = c * points[:, 0] + s * points[:, 1]
    y = -s * points[:, 0] + c * points[:, 1]
    rho = np.hypot(x, y)
    within = np.abs(np.arctan2(y, x)) <= half_angle
    edges = []
    for side in (1.0, -1.0):
        ex, ey = math.cos(half_angle), side * math.sin(half_angle)
        along = np.clip(x * ex + y * ey, 0.0, radius)
        edges.append(np.hypot(x - along * ex, y - along * ey))
    return np.where(within, np.maximum(rho - radius, 0.0), np.minimum(*edges))
