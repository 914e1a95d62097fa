"""Sweeps of a scene: each whisker's base signals, frame by frame.

For every whisker the frames alternate between *free* (the undeformed whisker misses
every obstacle: zero loads, and the contact solver is skipped) and contacts. A
single-contact episode of a uniform, straight whisker starts at the exact time the
undeformed whisker first touches the obstacle (located on the motion program, between
frames) and the contact core traces the program from there
(:class:`tactile.mechanics.drive.TimedPath`, in units of the contact distance ``L`` at
onset) with its friction history (stick, reversed slip), detachment (pull-off,
slip-off, release) and blocking. Several contacts at once, a first touch at the tip or
the base, a snap onto an obstacle after a detachment, tapered and curved whiskers, and
whatever the contact core stops short of are solved frame by frame
(:mod:`tactile.mechanics.multicontact`) through the program's stations between frames.
A frame nothing solves is marked (:data:`UNSOLVED`), never stored as a plausible state.
Loads convert to SI through ``EI/L^2`` and ``EI/L``.

Signals follow the CSV contract of docs/cli.md: the force the whisker exerts on its
base in the base frame (``x`` along the clamped tangent, ``y`` 90 degrees
counter-clockwise), the moment about the base point (counter-clockwise positive), SI.
"""

from __future__ import annotations

import math
import os
import pathlib
import time
from bisect import bisect_left, bisect_right
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, TextIO, cast

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from tactile.errors import SolverStalled, TactileInputError
from tactile.scene import motion, program

if TYPE_CHECKING:
    from tactile.mechanics.multicontact import Disk, MultiResult, MultiState
    from tactile.mechanics.quasistatic import ContactProblem, StatePoint, SweepResult
    from tactile.progress import Progress
    from tactile.scene.schema import Scene
    from tactile.scene.world import World
    from tactile.sensing import Sensor

#: A point or pose as a tuple or an array (m, and rad for a pose's angle).
_Point = Sequence[float] | NDArray[np.float64]
#: An exact first touch: ``(t, base pose, obstacle centre, arc length)`` (s, m, rad).
_Onset = tuple[float, NDArray[np.float64], NDArray[np.float64], float]

__all__ = [
    "Event", "Signals", "ContactTable", "sweep_scene", "sweep_chunks", "join", "measured",
    "SweepSummary", "write_sweep", "sweep_csv", "COLUMNS", "CHUNK",
    "SHAPE_POINTS", "SOLVED", "UNSOLVED", "FRAME_BUDGET",
]  # fmt: skip

#: Columns of the signals CSV, in order (units: s, -, m, m, rad, N, N, N·m, -, -, m, m, -).
COLUMNS = (
    "t", "whisker", "base_x", "base_y", "base_angle", "fx", "fy", "m",
    "contact", "obstacle", "contact_x", "contact_y", "status",
)  # fmt: skip

#: ``status`` of a frame whose state was solved to tolerance.
SOLVED = 0
#: ``status`` of a frame that no solver could solve: its loads and contact point are NaN
#: (empty cells in the CSV), never numbers that look measured.
UNSOLVED = 1

#: Wall-clock seconds one frame of the frame-wise solver may take before the sweep fails
#: with :class:`tactile.errors.SolverStalled` (every solver loop is bounded in its
#: iterations as well; this is the guarantee that a sweep never spins).
FRAME_BUDGET = 10.0

#: Frames per chunk of a sweep (:func:`sweep_chunks`): what a sweep holds at once,
#: besides the frames of a contact that outlasts it.
CHUNK = 65536

#: Frames whose base poses are evaluated at once (vectorised) when a sweep needs them.
POSE_BLOCK = 4096


@dataclass(frozen=True)
class Event:
    """Something that happened during a sweep.

    Attributes
    ----------
    t : float
        Time, s.
    whisker : int
        Whisker index.
    obstacle : int
        Obstacle index (``-1`` if none).
    kind : str
        ``onset``, ``pull-off``, ``slip-off``, ``release``, ``blocked``, ``handover`` (the
        contact core stopped short and the frame-wise solver goes on from its last
        state), ``solver-failure`` (the first of a run of unsolved frames), or one of
        ``multi-contact``, ``tip-wrap``, ``base-touch``, ``tip-touch``, ``snap`` (a
        detachment onto a state the whisker reaches dynamically).
    message : str
        Detail.
    """

    t: float
    whisker: int
    obstacle: int
    kind: str
    message: str


@dataclass(frozen=True, repr=False)
class Signals:
    """Per-frame signals of every whisker (arrays of shape ``(n_frames * n_whiskers,)``).

    Rows are ordered by frame, then whisker. ``columns()`` gives them by CSV name.

    Attributes
    ----------
    t, base_x, base_y, base_angle, fx, fy, m, contact_x, contact_y : ndarray
        SI, as :data:`COLUMNS`. ``contact_x, contact_y`` are NaN without contact.
    whisker, contact, obstacle : ndarray of int
        Whisker index; 1 in contact, else 0; obstacle index or -1.
    status : ndarray of int
        :data:`SOLVED` or :data:`UNSOLVED` (loads and contact point NaN; ``contact`` 1
        and ``obstacle`` the obstacle the whisker meets).
    events : tuple of Event
        What happened, in time order per whisker.
    shapes : ndarray, shape (rows, SHAPE_POINTS, 2), or None
        With ``detail=True``: world positions (m) of points along each whisker, base to
        tip (the straight whisker on free frames).
    contacts : ContactTable or None
        With ``detail=True``: every contact of every row (several per row when a whisker
        touches several obstacles).
    """

    t: NDArray[np.float64]
    whisker: NDArray[np.int64]
    base_x: NDArray[np.float64]
    base_y: NDArray[np.float64]
    base_angle: NDArray[np.float64]
    fx: NDArray[np.float64]
    fy: NDArray[np.float64]
    m: NDArray[np.float64]
    contact: NDArray[np.int64]
    obstacle: NDArray[np.int64]
    contact_x: NDArray[np.float64]
    contact_y: NDArray[np.float64]
    status: NDArray[np.int64]
    events: tuple[Event, ...]
    shapes: NDArray[np.float64] | None = None
    contacts: ContactTable | None = None

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        n = len(self.t)
        span = f", t={self.t[0]:.6g}..{self.t[-1]:.6g} s" if n else ""
        detail = ", detail" if self.shapes is not None else ""
        unsolved = int((self.status != SOLVED).sum())
        return (f"Signals(rows={n}, whiskers={len(np.unique(self.whisker))}{span}, "
                f"contact={int(self.contact.sum())}, unsolved={unsolved}, "
                f"events={len(self.events)}{detail})")  # fmt: skip

    def columns(self) -> dict[str, NDArray[np.generic]]:
        """The signals as ``{column: array}`` in CSV order."""
        return {name: getattr(self, name) for name in COLUMNS}

    def to_csv(self, path: str | os.PathLike[str]) -> pathlib.Path:
        """Write the signals CSV (:data:`COLUMNS`, SI; unsolved loads as empty cells)
        atomically; returns the path."""
        from tactile.fileio import write_csv

        return write_csv(path, self.columns())


@dataclass(frozen=True, repr=False)
class ContactTable:
    """Every contact of a sweep, one entry per (row, obstacle) in contact.

    Attributes
    ----------
    row : ndarray of int, shape (c,)
        Index into the rows of :class:`Signals`.
    obstacle : ndarray of int, shape (c,)
        Obstacle index.
    x, y : ndarray, shape (c,)
        Contact point, world frame, m.
    fx, fy : ndarray, shape (c,)
        Force the obstacle exerts on the whisker there, world frame, N. Per row they sum
        to the force the whisker exerts on its base.
    """

    row: NDArray[np.int64]
    obstacle: NDArray[np.int64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    fx: NDArray[np.float64]
    fy: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.row)

    def __repr__(self) -> str:
        return f"ContactTable(contacts={len(self.row)}, rows={len(np.unique(self.row))})"


def _gap(pose: _Point, centre: _Point, radius: float, length: float) -> tuple[float, float]:
    """Signed clearance of the undeformed whisker from a disk, and the nearest arc length.

    ``pose`` is ``(x_b, y_b, theta_b)``; the whisker is the segment from the base along
    ``theta_b`` of length ``length``. Returns ``(distance - radius, s)``.
    """
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rx, ry = centre[0] - pose[0], centre[1] - pose[1]
    along, across = c * rx + s * ry, -s * rx + c * ry
    near = min(max(along, 0.0), length)
    return math.hypot(along - near, across) - radius, near


#: Points per whisker shape in :attr:`Signals.shapes`.
SHAPE_POINTS = 65


def _clearance(points: NDArray[np.float64], centre: _Point, radius: float) -> float:
    """Signed clearance of a polyline ``points`` (k, 2) from a disk (exact per segment)."""
    a, b = points[:-1], points[1:]
    d = b - a
    rel = np.asarray(centre) - a
    lsq = np.einsum("ij,ij->i", d, d)
    f = np.clip(np.einsum("ij,ij->i", rel, d) / np.where(lsq > 0, lsq, 1.0), 0.0, 1.0)
    off = rel - f[:, None] * d
    return float(np.sqrt(np.min(np.einsum("ij,ij->i", off, off))) - radius)


class _Whisker:
    """The sweep of one whisker: frames, episodes and the output columns.

    Frames are free (no solve), single-contact episodes traced by the contact core along
    the motion program itself (:class:`tactile.mechanics.drive.TimedPath`), or solved one
    by one by :mod:`tactile.mechanics.multicontact` (several contacts, a first touch at
    the tip or the base, a snap onto an obstacle, tapered and curved whiskers, and
    whatever the contact core hands over). A frame that no solver can solve is marked
    unsolved (:attr:`status`), never stored as a plausible state.
    """

    def __init__(self, scene: Scene, w: int, n: int, world: World, detail: bool,
                 reach: tuple[float, float]) -> None:  # fmt: skip
        self.scene, self.w, self.n, self.world = scene, w, n, world
        self.rate = scene.sensor.rate
        self._pose_blocks: dict[int, NDArray[np.float64]] = {}
        mounted = scene.whiskers[w]
        self.length, self.EI = mounted.length, mounted.EI
        self.uniform = mounted.whisker.uniform
        self.profile = mounted.whisker.profile
        self.rest_shape = mounted.whisker.rest_shape()
        self.program = program.whisker_program(scene, w)
        self.kinks = program.kinks(scene)
        self.reach = reach  # (largest base speed m/s, largest turn rate rad/s)
        self._obstacle_programs: dict[int, program.CentreProgram] = {}
        # The unloaded shape in the clamp's frame, m (straight unless curved).
        if self.rest_shape.straight:
            s = np.linspace(0.0, self.length, SHAPE_POINTS)
            self.rest = np.stack([s, np.zeros_like(s)], axis=1)
        else:
            from tactile.mechanics.multicontact import free_state

            self.rest = free_state((0.0, 0.0, 0.0), self.profile).shape(SHAPE_POINTS) * self.length
        # The output rows held, [lo, lo + len(self.load)): a sweep releases them in
        # chunks (:meth:`take`), so memory is bounded by a chunk, not by the frame count.
        self.detail = detail
        self.lo = 0
        self.load = np.zeros((0, 3))
        self.contact = np.zeros(0, dtype=np.int64)
        self.obstacle = np.zeros(0, dtype=np.int64)
        self.status = np.zeros(0, dtype=np.int64)
        self.point = np.zeros((0, 2))
        self.shapes: NDArray[np.float64] | None = np.zeros((0, SHAPE_POINTS, 2)) if detail else None
        self.touches: list[tuple[float, ...]] = []  # (row, obstacle, x, y, fx, fy)
        self.events: list[Event] = []
        self._last_near: tuple[tuple[float, float], NDArray[np.intp]] | None = None
        self._progress: Progress | None = None
        self._span = (0, n)

    def _t(self, row: int) -> float:
        """Time of frame ``row``, s (the sensor's schedule: ``row / rate``)."""
        return row / self.rate

    def _times(self, a: int, b: int) -> NDArray[np.float64]:
        """Times of frames ``a`` to ``b - 1``, s."""
        return np.arange(a, b, dtype=float) / self.rate

    def _pose(self, row: int) -> NDArray[np.float64]:
        """The base pose ``(x, y, angle)`` at frame ``row`` (m, m, rad), from the motion
        program evaluated in blocks of :data:`POSE_BLOCK` frames at once."""
        k, at = divmod(row, POSE_BLOCK)
        block = self._pose_blocks.get(k)
        if block is None:
            if len(self._pose_blocks) >= 4:
                self._pose_blocks.pop(next(iter(self._pose_blocks)))
            times = self._times(k * POSE_BLOCK, min(self.n, (k + 1) * POSE_BLOCK))
            block = self._pose_blocks[k] = motion.whisker_base_poses(self.scene, times)[:, self.w]
        pose: NDArray[np.float64] = block[at]
        return pose

    def _slot(self, row: int) -> int:
        """Index of frame ``row`` in the held output arrays, growing them to hold it
        (frames not written are free: no load, no contact, the unloaded shape)."""
        k = row - self.lo
        held = len(self.load)
        if k >= held:
            grow = max(k + 1 - held, min(max(held, 64), self.n - self.lo - held))
            rows = np.arange(self.lo + held, self.lo + held + grow)
            self.load = np.concatenate([self.load, np.zeros((grow, 3))])
            self.contact = np.concatenate([self.contact, np.zeros(grow, dtype=np.int64)])
            self.obstacle = np.concatenate([self.obstacle, np.full(grow, -1, dtype=np.int64)])
            self.status = np.concatenate([self.status, np.zeros(grow, dtype=np.int64)])
            self.point = np.concatenate([self.point, np.full((grow, 2), np.nan)])
            if self.shapes is not None:
                self.shapes = np.concatenate([self.shapes, self._rest_shapes(rows)])
        return k

    def take(self, b: int) -> dict[str, Any]:
        """Release the output of frames up to ``b - 1`` (from the first held one), with
        the contacts and events found so far; the last frame taken stays held, since the
        next frame looks back at it."""
        self._slot(b - 1)
        k = b - self.lo
        out: dict[str, Any] = {"lo": self.lo} | {
            name: getattr(self, name)[:k].copy()
            for name in ("load", "contact", "obstacle", "status", "point")
        }
        out["shapes"] = None if self.shapes is None else self.shapes[:k].copy()
        out["touches"] = [e for e in self.touches if e[0] < b]
        out["events"] = self.events
        self.touches = [e for e in self.touches if e[0] >= b]
        self.events = []
        keep = k - 1
        for name in ("load", "contact", "obstacle", "status", "point", "shapes"):
            if getattr(self, name) is not None:
                setattr(self, name, getattr(self, name)[keep:].copy())
        self.lo = b - 1
        return out

    def _rest_shapes(self, rows: NDArray[np.intp]) -> NDArray[np.float64]:
        """Unloaded whisker shapes at frames ``rows``, shape (len(rows), K, 2), m."""
        p = np.array([self._pose(int(r)) for r in rows]).reshape(-1, 3)
        c, s = np.cos(p[:, None, 2]), np.sin(p[:, None, 2])
        x, y = self.rest[None, :, 0], self.rest[None, :, 1]
        return np.stack([p[:, None, 0] + c * x - s * y, p[:, None, 1] + s * x + c * y], axis=2)

    def _event(self, t: float, j: int, kind: str, message: str) -> None:
        self.events.append(Event(float(t), self.w, j, kind, message))

    def _centres(self, j: int, frames: slice) -> NDArray[np.float64]:
        obstacle = self.scene.obstacles[j]
        return motion.obstacle_centres([obstacle], self._times(frames.start, frames.stop))[:, 0, :]

    def _centre_at(self, j: int, t: float) -> tuple[float, float]:
        """Obstacle ``j``'s centre at time ``t`` (between frames too), m."""
        prog = self._obstacle_programs.get(j)
        if prog is None:
            prog = self._obstacle_programs[j] = program.obstacle_program(self.scene.obstacles[j])
        return prog(t)[0]

    def run(self, i: int, until: int, progress: Progress | None = None) -> int:
        """Sweep from frame ``i`` (a frame the whisker meets free of any contact state)
        to at least frame ``until - 1``; return the next frame to look at, where the
        whisker again carries no contact state (``until`` or later, or the end)."""
        self._progress, self._span = progress, (i, min(until, self.n))
        n = self.n
        while i < min(until, n):
            self._tick(i)
            near = self._near(i)
            if not near.size:  # nothing in reach: a free frame, no solver
                i += 1
                continue
            hits = self._touching(i, near) + self._crossed(i, near)
            if not hits:
                i += 1
                continue
            if not self.uniform:  # tapered or curved: no closed form, every contact by shooting
                i = self._multi(i, None)
                continue
            first = self._first_touch(i, hits)
            if first is not None and 0.0 < first[1][3] < self.length:
                i = self._episode(i, *first)
            else:
                # A first touch at the tip or the base, or an obstacle the whisker already
                # meets (a snap after a detachment, or at the start): frame by frame.
                if first is not None:
                    j, onset = first
                    end = "base" if onset[3] <= 0.0 else "tip"
                    self._event(onset[0], j, f"{end}-touch", "the obstacle first touches the "
                                f"whisker at its {end}")  # fmt: skip
                i = self._multi(i, None)
        return i

    def _tick(self, row: int) -> None:
        """Report frame ``row`` to the progress display, if any."""
        if self._progress is not None:
            a, b = self._span
            done = len(self.scene.whiskers) * a + self.w * (b - a) + min(row, b) - a
            self._progress.update(done, f"whisker {self.w}")

    def _near(self, row: int) -> NDArray[np.intp]:
        """Obstacles in reach of the whisker at frame ``row`` (the broad phase: one pymunk
        query at the frame's base point). The world moves only if anything in it does;
        if nothing does, a base point queried last time (a whisker whisking in place)
        has the same answer."""
        pose = self._pose(row)
        point = (float(pose[0]), float(pose[1]))
        if self.world.moving:
            self.world.advance_to(self._t(row))
        elif self._last_near is not None and self._last_near[0] == point:
            return self._last_near[1]
        found = self.world.near(point, self.length)
        self._last_near = (point, found)
        return found

    def _rest_gap(self, pose: _Point, centre: _Point, radius: float) -> float:
        """Signed clearance of the undeformed whisker at base ``pose`` from a disk, m (a
        curved whisker's rest shape exactly: :meth:`tactile.mechanics.touch.RestArc.gap`
        or :meth:`tactile.mechanics.touch.RestCurve.gap`; its sampled shape's chords would
        meet a post on the concave side early)."""
        if self.rest_shape.straight:
            return _gap(pose, centre, radius, self.length)[0]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        dx, dy = centre[0] - pose[0], centre[1] - pose[1]
        return float(self.rest_shape.gap(c * dx + s * dy, -s * dx + c * dy, radius, self.length))

    def _touching(self, i: int, near: NDArray[np.intp]) -> list[tuple[int, float]]:
        """Obstacles of ``near`` the undeformed whisker meets at frame ``i``, deepest first,
        each with the frame's time."""
        found = []
        for j in near:
            state = self.world.obstacle_state(int(j))
            gap = self._rest_gap(self._pose(i), state.centre, state.radius)
            if gap < 0:
                found.append((gap, int(j)))
        return [(j, self._t(i)) for _, j in sorted(found)]

    def _across(self, j: int, t: float) -> float:
        """Signed distance of obstacle ``j``'s centre from the undeformed straight
        whisker's line at time ``t`` (positive on its left), m."""
        (x, y, a), _ = self.program(t)
        cx, cy = self._centre_at(j, t)
        return -math.sin(a) * (cx - x) + math.cos(a) * (cy - y)

    def _crossings(self, ta: float, tb: float, ids: Iterable[int] | NDArray[np.intp]
                   ) -> list[tuple[float, int]]:  # fmt: skip
        """Obstacles of ``ids`` that the undeformed straight whisker sweeps across between
        times ``ta`` and ``tb`` (a fast whisk past a thin post), as ``(t, obstacle)`` with
        a time at which it meets each, earliest first.

        The obstacle's centre changes sides of the whisker's line; where the line passes
        it, the whisker meets the disk unless that is beyond the tip or behind the base.
        """
        found = []
        for j in map(int, ids):
            if self._across(j, ta) * self._across(j, tb) >= 0.0:
                continue
            t = brentq(lambda t, j=j: self._across(j, t), ta, tb, xtol=1e-15, rtol=1e-15,
                       disp=False)  # fmt: skip
            radius = self.scene.obstacles[j].radius
            if _gap(self.program(t)[0], self._centre_at(j, t), radius, self.length)[0] < 0:
                found.append((t, j))
        return sorted(found)

    def _crossed(self, i: int, near: NDArray[np.intp]) -> list[tuple[int, float]]:
        """:meth:`_crossings` between frames ``i - 1`` and ``i`` of a straight whisker
        free at both, as ``(obstacle, t)``."""
        before = self._slot(i - 1) if i > 0 else 0
        if i == 0 or not self.rest_shape.straight or self.contact[before] or self.status[before]:
            return []
        found = self._crossings(self._t(i - 1), self._t(i), near)
        return [(j, t) for t, j in found]

    def _first_touch(self, i: int, hits: list[tuple[int, float]]) -> tuple[int, _Onset] | None:
        """The earliest first touch between frames ``i - 1`` and ``i`` among ``hits``
        (``(obstacle, t)``: the undeformed whisker meets the obstacle at ``t``), as
        ``(obstacle, onset)`` with :meth:`_onset`'s tuple; ``None`` at the first frame or
        if any of them is met at frame ``i - 1`` already (no first touch to start from).

        Obstacles met later in the frame are the episode's to find: the deformed whisker
        meets them or not.
        """
        if i == 0:
            return None
        meet: dict[int, float] = {}
        for j, t in hits:
            meet[j] = min(t, meet.get(j, t))
        first: tuple[int, _Onset] | None = None
        for j, t in meet.items():
            onset = self._onset(j, self._t(i - 1), t)
            if onset is None:
                return None
            if first is None or onset[0] < first[1][0]:
                first = (j, onset)
        return first

    def _onset(self, j: int, ta: float, tb: float) -> _Onset | None:
        """Exact first touch of obstacle ``j`` in ``[ta, tb]`` along the motion program,
        given that the undeformed whisker meets it at ``tb``: ``(t, pose, centre, s)``, or
        ``None`` if it met it at ``ta`` already (no first touch to start from)."""
        radius = self.scene.obstacles[j].radius

        def at(
            t: float,
        ) -> tuple[tuple[float, float, float], tuple[float, float], tuple[float, float]]:
            pose = self.program(t)[0]
            centre = self._centre_at(j, t)
            return pose, centre, _gap(pose, centre, radius, self.length)

        g0 = at(ta)[2][0]
        if g0 < -1e-12 * self.length:
            return None
        t = ta
        if g0 > 0.0:
            t = brentq(lambda t: at(t)[2][0], ta, tb, xtol=1e-16, rtol=1e-15, disp=False)
        pose, centre, (_, s) = at(t)
        return t, np.asarray(pose), np.asarray(centre), s

    def _speed(self, j: int, scale_l: float) -> float:
        """A bound on the relative motion's rate in units of ``scale_l`` (``L/s`` plus
        rad/s): the continuation's path parameter per second (a step scale only)."""
        base, turn = self.reach
        obstacle = self.scene.obstacles[j]
        mover = 0.0
        if obstacle.velocity is not None:
            mover = math.hypot(*obstacle.velocity)
        elif obstacle.path is not None:
            p = np.asarray(obstacle.path.values)
            mover = float(np.max(np.hypot(*np.diff(p, axis=0).T) / np.diff(obstacle.path.times)))
        return max((base + mover) / scale_l + turn, 1e-9)

    def _episode(self, i: int, j: int, onset: _Onset) -> int:
        """Trace one single-contact episode that starts before frame ``i`` along the
        motion program; return the next frame to look at (always past ``i``). Hands over
        to :meth:`_multi` where the deformed whisker meets another obstacle, and where the
        contact core stops short (a continuation that fails, a contact it does not model).
        """
        from tactile.mechanics.drive import TimedPath
        from tactile.mechanics.quasistatic import ContactProblem, sweep

        t0, _, _, s0 = onset
        scale_l = s0
        drive = TimedPath(
            self.scene.obstacles[j].radius / scale_l,
            motion=program.relative_program(self.scene, self.w, j, scale_l),
            start=t0,
            end=self._t(self.n - 1),
            speed=self._speed(j, scale_l),
            kinks=program.kinks(self.scene, j),
        )
        problem = ContactProblem(drive, self.length / scale_l, self.scene.contact_mu(self.w, j))
        # The frames requested from the core, a block at a time: a contact that outlasts
        # the block is traced again with four times as many (the core's history does not
        # depend on what is requested past its first frame, so the states are the same).
        span = CHUNK
        while True:
            stop = min(self.n, i + span)
            res = sweep(problem, at=self._times(i, stop) - t0, energies=False)
            if len(res.points) < stop - i or stop == self.n:
                break
            span *= 4
        centres = self._centres(j, slice(i, i + len(res.points)))
        self._event(t0, j, "onset", f"contact at arc length {s0:.6g} m")
        points = res.points
        for k, p in enumerate(points):
            row = i + k
            others = self._others(row, j)
            shape = None
            if self.shapes is not None or others:
                shape = self._episode_shape(problem, p, centres[k], scale_l)
            if others and self._hit(others, cast("NDArray[np.float64]", shape)):  # set if others
                start = None
                if k > 0:
                    start = self._handover(
                        points[k - 1], problem, centres[k - 1], scale_l, j, row - 1
                    )
                return self._multi(row, start)
            self._store_single(row, j, p, scale_l, shape)
        self._report_end(res, j, t0)
        row = i + len(points)
        if res.status == 0 and (points or not self._touching_now(i)):
            # To the program's end or to a detachment: the frames after it are looked
            # at afresh (none solved: the contact began and ended before frame ``i``).
            return row if points else i + 1
        # The core stopped short of its frames: frame by frame from its last state.
        start = None
        if points:
            start = self._handover(points[-1], problem, centres[len(points) - 1], scale_l, j,
                                   row - 1)  # fmt: skip
        if row < self.n:
            self._event(self._t(row), j, "handover",
                        f"frame-wise solver from here: {res.message}")  # fmt: skip
        return self._multi(row, start)

    def _others(self, row: int, j: int) -> list[int]:
        """Obstacles other than ``j`` within reach of the whisker at frame ``row``."""
        return [int(k) for k in self._near(row) if k != j]

    def _hit(self, others: list[int], shape: NDArray[np.float64]) -> bool:
        """Whether the deformed ``shape`` penetrates any of the obstacles ``others``."""
        for k in others:
            state = self.world.obstacle_state(k)
            if _clearance(shape, state.centre, state.radius) < -1e-12 * self.length:
                return True
        return False

    def _episode_shape(self, problem: ContactProblem, p: StatePoint, centre: _Point,
                       scale_l: float) -> NDArray[np.float64]:  # fmt: skip
        from tactile.mechanics.quasistatic import shape

        n = SHAPE_POINTS - 1 if p.unknowns[1] < problem.length else SHAPE_POINTS
        points: NDArray[np.float64] = np.asarray(centre) + shape(problem, p, n) * scale_l
        return points

    def _store_single(self, row: int, j: int, p: StatePoint, scale_l: float,
                      shape: NDArray[np.float64] | None) -> None:  # fmt: skip
        force, moment = self.EI / scale_l**2, self.EI / scale_l
        fx, fy = p.loads.Fx * force, p.loads.Fy * force
        point = self._pose(row)[:2] + np.asarray(p.loads.chord) * scale_l
        self._store(row, (fx, fy), p.loads.M * moment, [(j, point, (fx, fy))], shape)

    def _store(self, row: int, force: tuple[float, float], moment: float,
               touches: list[tuple[int, NDArray[np.float64], tuple[float, float]]],
               shape: NDArray[np.float64] | None) -> None:  # fmt: skip
        """Frame ``row``: world force on the base, moment, and ``(obstacle, point, force)``
        per contact (innermost first)."""
        angle = self._pose(row)[2]
        c, s = math.cos(angle), math.sin(angle)
        k = self._slot(row)
        self.load[k] = (c * force[0] + s * force[1], -s * force[0] + c * force[1], moment)
        if touches:
            self.contact[k] = 1
            self.obstacle[k] = min(j for j, _, _ in touches)
            self.point[k] = touches[-1][1]
        self.touches.extend((row, j, *pt, *f) for j, pt, f in touches)
        if self.shapes is not None and shape is not None:
            self.shapes[k] = shape

    def _unsolved(self, row: int, j: int) -> None:
        """Mark frame ``row`` unsolved: no loads, no contact point, no shape."""
        k = self._slot(row)
        self.status[k] = UNSOLVED
        self.load[k] = np.nan
        self.contact[k] = 1
        self.obstacle[k] = j
        self.point[k] = np.nan
        if self.shapes is not None:
            self.shapes[k] = np.nan

    def _handover(self, p: StatePoint, problem: ContactProblem, centre: _Point, scale_l: float,
                  j: int, row: int) -> MultiState:  # fmt: skip
        """The single-contact state ``p`` (frame ``row``) as a multi-contact state."""
        from tactile.mechanics import multicontact as mc

        lw = self.length
        loads = p.loads
        side = -1 if problem.drive.mirrored else 1
        if p.phase == "tip":
            kind, arc = "tip", 1.0
        else:
            kind, arc = "tangent", loads.contact_arc_length * scale_l / lw
        slide = "slide+" if loads.friction_force >= 0 else "slide-"
        mode = "stick" if p.phase == "stick" else slide
        ratio = lw / scale_l
        force = (loads.Fx * ratio**2, loads.Fy * ratio**2)
        pose = self._pose(row)
        base = (pose[0] / lw, pose[1] / lw, float(pose[2]))
        contact = mc.Contact(j, kind, side, mode, arc, force)
        state = mc.MultiState(base, loads.M * ratio, (contact,))
        x, y, th, _ = mc.shape_at(state, np.array([arc]))[0]
        radius = self.scene.obstacles[j].radius / lw
        if kind == "tip":
            slip = math.atan2(y - centre[1] / lw, x - centre[0] / lw)
        else:
            slip = arc - side * radius * th
        return mc.MultiState(base, state.base_moment, (replace(contact, slip=slip),))

    def _disk(self, k: int, centre: _Point) -> Disk:
        from tactile.mechanics.multicontact import Disk

        lw = self.length
        return Disk((centre[0] / lw, centre[1] / lw), self.scene.obstacles[k].radius / lw,
                    self.scene.contact_mu(self.w, k))  # fmt: skip

    def _disks(self, row: int, keep: Iterable[int]) -> dict[int, Disk]:
        """Disks in reach at frame ``row`` (plus ``keep``), nondimensional by ``L_w``."""
        ids = {int(k) for k in self._near(row)} | set(keep)
        return {k: self._disk(k, self.world.obstacle_state(k).centre) for k in sorted(ids)}

    def _stations(self, ta: float, tb: float, state: MultiState, ids: Iterable[int]) -> list[float]:
        """Times strictly between frames ``ta`` and ``tb`` that the frame-wise solver
        visits on the motion program: its kinks (waypoints), the turning points of the
        whisker's angle (a whisk's peak: where a sliding contact comes to rest and sticks)
        and, for a free whisker, the times it meets an obstacle it sweeps across."""
        times = set(_within(self.kinks, ta, tb))
        for k in ids:
            path = self.scene.obstacles[k].path
            if path is not None:
                times.update(_within(path.times, ta, tb))

        def rate(t: float) -> float:
            return self.program(t)[1][2]

        if rate(ta) * rate(tb) < 0.0:
            times.add(brentq(rate, ta, tb, xtol=1e-15, rtol=1e-15, disp=False))
        if not state.contacts and self.rest_shape.straight:
            times.update(t for t, _ in self._crossings(ta, tb, ids))
        return sorted(times)

    def _advance(self, state: MultiState, row: int, disks: dict[int, Disk],
                 before: dict[int, Disk], *, first: bool = False) -> MultiResult:  # fmt: skip
        """Frame-wise solve from ``state`` (at frame ``row - 1``, with disks ``before``) to
        frame ``row`` (``disks``), through the program's :meth:`_stations` between them;
        if ``first`` (or at the first frame), ``state`` is at frame ``row`` itself."""
        from tactile.mechanics import multicontact as mc

        lw = self.length
        p = self._pose(row)
        pose = (p[0] / lw, p[1] / lw, float(p[2]))
        if row == 0 or first:
            return mc.advance(state, pose, disks, start_disks=before)
        ta, tb = self._t(row - 1), self._t(row)
        events: list[str] = []
        nfev = 0
        for t in self._stations(ta, tb, state, disks):
            (x, y, a), _ = self.program(t)
            here = {k: self._disk(k, self._centre_at(k, t)) for k in disks}
            res = mc.advance(state, (x / lw, y / lw, a), here, start_disks=before)
            if not res.success:
                return res
            events.extend(res.events)
            nfev += res.nfev
            state, before = res.state, here
        res = mc.advance(state, pose, disks, start_disks=before)
        return replace(res, events=(*events, *res.events), nfev=nfev + res.nfev)

    def _multi(self, row: int, state: MultiState | None) -> int:
        """Solve frames one by one from ``row`` until the whisker is free; return the next
        frame (always past ``row``, or the end). ``state`` is the equilibrium at
        ``row - 1`` (``None``: the free whisker).

        A frame that no equilibrium is found for is marked unsolved, and the next one is
        tried from the last state solved, until one is solved or the undeformed whisker
        is clear of every obstacle (it is then free). A whisker that starts inside an
        obstacle has no state solved before it: until one is, each frame is solved from
        the free whisker at its own pose, as the first frame is.
        """
        from tactile.mechanics import multicontact as mc

        lw = self.length
        n = self.n
        start = max(row - 1, 0)

        def free_at(k: int) -> MultiState:
            p = self._pose(k)
            return mc.free_state((p[0] / lw, p[1] / lw, float(p[2])), self.profile)

        if state is None:
            state = free_at(start)
        before = self._disks(start, [c.disk for c in state.contacts])
        snapped = state.contacts == () and row > 0 and self._touching_now(row - 1)
        failing = False
        unborn = row == 0  # no state solved yet, from a start inside an obstacle
        while row < n:
            self._tick(row)
            disks = self._disks(row, [c.disk for c in state.contacts])
            if unborn and row > 0:
                state, before = free_at(row), disks
            clock = time.perf_counter()
            res = self._advance(state, row, disks, before, first=unborn)
            if time.perf_counter() - clock > FRAME_BUDGET:
                involved = [c.disk for c in res.state.contacts] or list(disks)
                raise SolverStalled(
                    f"whisker {self.w}, frame {row} (t = {self._t(row):.6g} s), obstacle "
                    f"{involved[0] if involved else -1}: one frame took more than "
                    f"{FRAME_BUDGET:g} s to solve"
                )
            if not res.success:
                involved = [c.disk for c in res.state.contacts] or list(disks)
                j = involved[0] if involved else -1
                if not failing:
                    self._event(self._t(row), j, "solver-failure", f"unsolved: {res.message}")
                failing = True
                self._unsolved(row, j)
                row += 1
                if row < n and not self._touching_now(row):
                    break  # the undeformed whisker is clear: free from here
                continue  # the next frame, from the last state solved
            failing = unborn = False
            self._multi_events(row, state, res, snapped)
            snapped = False
            state, before = res.state, disks
            self._store_multi(row, state)
            row += 1
            if not state.contacts:
                break
        return row

    def _touching_now(self, row: int) -> bool:
        return bool(self._touching(row, self._near(row)))

    def _multi_events(self, row: int, old: MultiState, res: MultiResult, snapped: bool) -> None:
        t = self._t(row)
        kinds = {"add": "snap" if snapped else "onset", "release": "release",
                 "tip": "pull-off", "wrap": "tip-wrap", "slip-off": "slip-off"}  # fmt: skip
        for e in res.events:
            word, j = e.split()
            if word in kinds:
                self._event(t, int(j), kinds[word], f"multi-contact solver: {e}")
        now = [c.disk for c in res.state.contacts]
        if len(now) > 1 and len(old.contacts) <= 1:
            self._event(t, now[0], "multi-contact", f"obstacles {now} touch the whisker at once")

    def _store_multi(self, row: int, state: MultiState) -> None:
        lw, force, moment = self.length, self.EI / self.length**2, self.EI / self.length
        touches = [(c.disk, np.asarray(c.point) * lw, (c.force[0] * force, c.force[1] * force))
                   for c in state.contacts]  # fmt: skip
        shape = state.shape(SHAPE_POINTS) * lw if self.shapes is not None else None
        total = state.force
        self._store(row, (total[0] * force, total[1] * force), state.moment * moment, touches,
                    shape)  # fmt: skip

    def _report_end(self, res: SweepResult, j: int, t0: float) -> None:
        """Events for how the episode that began at ``t0`` ended (controls are the time
        since ``t0``)."""

        def time_of(control: float | None) -> float:
            return float("nan") if control is None else t0 + control

        det = res.detachment
        if det.kind in ("pull-off", "slip-off", "blocked"):
            self._event(time_of(det.control), j, det.kind, det.message or "")
        if res.release_control is not None:
            self._event(time_of(res.release_control), j, "release", res.message)


def sweep_scene(
    scene: Scene, *, frames: int | None = None, detail: bool = False,
    progress: Progress | None = None,
) -> Signals:  # fmt: skip
    """Sweep every whisker of a scene through its frames and return the clean signals.

    Parameters
    ----------
    scene : tactile.scene.Scene
        The scene (see docs/scenes.md).
    frames : int, optional
        Use only the first ``frames`` frames of the sensor's schedule.
    detail : bool
        Also return every whisker's shape per frame and every contact's point and force
        (:attr:`Signals.shapes`, :attr:`Signals.contacts`), e.g. for recordings.
    progress : tactile.progress.Progress, optional
        Advanced by one per whisker per frame (its ``total`` is set here).

    Returns
    -------
    Signals
        Noise-free loads; apply :func:`tactile.sensing.measure` for the sensor's reading.
        The same rows as the chunks of :func:`sweep_chunks`, joined.
    """
    return join(list(sweep_chunks(scene, frames=frames, detail=detail, progress=progress)))


def sweep_chunks(
    scene: Scene, *, frames: int | None = None, detail: bool = False,
    progress: Progress | None = None, chunk: int | None = None,
) -> Iterator[Signals]:  # fmt: skip
    """:func:`sweep_scene` in chunks of consecutive frames, so that memory is bounded by
    a chunk (plus the longest contact), not by the frame count.

    Each whisker is swept to at least the chunk's last frame and on to where it again
    carries no contact state, so the chunks are exactly the whole sweep's rows, cut; a
    chunk ends at the first frame some whisker has not reached. Events come with the
    chunk in which they are found (in time order per whisker).

    Parameters
    ----------
    scene, frames, detail, progress
        As :func:`sweep_scene`.
    chunk : int, optional
        Frames per chunk, at least 1; default :data:`CHUNK`.

    Yields
    ------
    Signals
        Consecutive rows (frame, then whisker), at least one frame each.
    """
    from tactile.scene import World
    from tactile.scene.schema import check_sweep_arguments

    frames = check_sweep_arguments(scene, frames=frames, detail=detail, progress=progress)
    chunk = CHUNK if chunk is None else chunk
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise TactileInputError(f"chunk: must be an integer >= 1, got {chunk!r}")
    sensor = scene.sensor
    n, nw = min(sensor.frames, frames or sensor.frames), len(scene.whiskers)
    world = World.from_scene(scene)
    reach = _reach(scene, (n - 1) / sensor.rate)
    sims = [_Whisker(scene, w, n, world, detail, reach[w]) for w in range(nw)]
    if progress is not None:
        progress.total = n * nw
    nxt, done = [0] * nw, 0
    while done < n:
        until = min(n, done + chunk)
        world.prepare(np.arange(done, min(n, until + chunk), dtype=float) / sensor.rate)
        nxt = [sim.run(i, until, progress) for sim, i in zip(sims, nxt, strict=True)]
        upto = min(nxt)
        yield _rows(scene, sims, done, upto, detail)
        done = upto
    if progress is not None:
        progress.close()


def _rows(scene: Scene, sims: list[_Whisker], a: int, b: int, detail: bool) -> Signals:
    """The signals of frames ``a`` to ``b - 1``, released from each whisker's sweep."""
    parts = [sim.take(b) for sim in sims]
    nw, n = len(sims), b - a
    skip = [a - p["lo"] for p in parts]

    def interleave(name: str) -> NDArray[Any]:  # the column's dtype
        cols = [p[name][k:] for p, k in zip(parts, skip, strict=True)]
        return np.stack(cols, axis=1).reshape(n * nw, *cols[0].shape[1:])

    times = np.arange(a, b, dtype=float) / scene.sensor.rate
    pose = motion.whisker_base_poses(scene, times).reshape(n * nw, 3)
    load, point = interleave("load"), interleave("point")
    contacts = None
    if detail:
        rows = [((frame - a) * nw + w, *rest) for w, p in enumerate(parts)
                for frame, *rest in p["touches"] if frame >= a]  # fmt: skip
        contacts = _contact_table(rows)
    return Signals(
        t=np.repeat(times, nw),
        whisker=np.tile(np.arange(nw), n),
        base_x=pose[:, 0], base_y=pose[:, 1], base_angle=pose[:, 2],
        fx=load[:, 0], fy=load[:, 1], m=load[:, 2],
        contact=interleave("contact"), obstacle=interleave("obstacle"),
        contact_x=point[:, 0], contact_y=point[:, 1],
        status=interleave("status"),
        events=tuple(e for p in parts for e in p["events"]),
        shapes=interleave("shapes") if detail else None,
        contacts=contacts,
    )  # fmt: skip


def join(chunks: Sequence[Signals]) -> Signals:
    """The chunks of :func:`sweep_chunks` as one :class:`Signals` (events by whisker,
    each whisker's in time order)."""
    first = chunks[0]
    if len(chunks) == 1:
        return first

    def cat(name: str) -> NDArray[Any]:  # the column's dtype
        return np.concatenate([getattr(c, name) for c in chunks])

    events = sorted((e for c in chunks for e in c.events), key=lambda e: e.whisker)
    contacts = None
    if first.contacts is not None:
        tables = [cast(ContactTable, c.contacts) for c in chunks]  # all or none have them
        offsets = np.cumsum([0, *(len(c.t) for c in chunks[:-1])])
        rows = np.concatenate([t.row + k for t, k in zip(tables, offsets, strict=True)])
        contacts = ContactTable(rows, *(np.concatenate([getattr(t, f) for t in tables])
                                        for f in ("obstacle", "x", "y", "fx", "fy")))  # fmt: skip
    return Signals(
        **{name: cat(name) for name in COLUMNS},
        events=tuple(events),
        shapes=cat("shapes") if first.shapes is not None else None,
        contacts=contacts,
    )


def _within(times: tuple[float, ...], ta: float, tb: float) -> tuple[float, ...]:
    """The sorted ``times`` strictly between ``ta`` and ``tb``."""
    return times[bisect_right(times, ta) : bisect_left(times, tb)]


#: Samples of the motion program over a sweep's span for :func:`_reach` (independent of
#: the frame rate, so that no step of a sweep depends on it).
_REACH_SAMPLES = 4097


def _reach(scene: Scene, end: float) -> list[tuple[float, float]]:
    """Per whisker, the largest speed of its base (m/s) and turn rate (rad/s) over
    ``[0, end]``, from the program on a fixed grid: the continuation's step scale."""
    grid = np.linspace(0.0, max(end, 0.0), _REACH_SAMPLES)
    rates = motion.whisker_base_rates(scene, grid)  # (k, w, 3)
    speed = np.max(np.hypot(rates[..., 0], rates[..., 1]), axis=0)
    turn = np.max(np.abs(rates[..., 2]), axis=0)
    return [(float(v), float(r)) for v, r in zip(speed, turn, strict=True)]


def _contact_table(rows: list[tuple[float, ...]]) -> ContactTable:
    """Contacts ``(row, obstacle, x, y, fx, fy)`` as a table in row order."""
    rows = sorted(rows, key=lambda e: e[0])
    a = np.array(rows, dtype=float).reshape(-1, 6)
    return ContactTable(a[:, 0].astype(np.int64), a[:, 1].astype(np.int64), a[:, 2], a[:, 3],
                        a[:, 4], a[:, 5])  # fmt: skip


def measured(signals: Signals, sensor: Sensor, rng: np.random.Generator | None = None) -> Signals:
    """The sensor's reading of clean signals (bias, noise, quantisation; see
    :func:`tactile.sensing.measure`), reproducible from ``sensor.seed`` by default."""
    from tactile.sensing import measure

    noisy = measure(np.stack([signals.fx, signals.fy, signals.m], axis=1), sensor, rng)
    return replace(signals, fx=noisy[:, 0], fy=noisy[:, 1], m=noisy[:, 2])


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep written as a signals CSV held (:func:`write_sweep`).

    Attributes
    ----------
    rows : int
        Rows written (frames x whiskers).
    unsolved : int
        Rows whose ``status`` is :data:`UNSOLVED`.
    events : dict of str to int
        How many events of each kind (:class:`Event`), by kind in alphabetical order.
    failure : Event or None
        The earliest ``solver-failure`` event.
    """

    rows: int
    unsolved: int
    events: dict[str, int]
    failure: Event | None


def write_sweep(
    scene: Scene, stream: TextIO, *, frames: int | None = None, noise: bool = True,
    detail: bool = False, progress: Progress | None = None,
    each: Callable[[Signals], None] | None = None,
) -> SweepSummary:  # fmt: skip
    """Sweep ``scene`` chunk by chunk (:func:`sweep_chunks`) into the signals CSV on
    ``stream``, header first, so that memory is bounded by a chunk.

    Parameters
    ----------
    scene : tactile.scene.Scene
        The scene.
    stream : text file
        Where the CSV goes (:data:`COLUMNS`, SI).
    frames, detail, progress
        As :func:`sweep_chunks`.
    noise : bool
        Write the sensor's reading (:func:`measured`, one noise stream over the chunks
        from ``scene.sensor.seed``, the same as one sweep's); else the clean loads.
    each : callable, optional
        Called with every chunk as written (the reading, with ``noise``).

    Returns
    -------
    SweepSummary
    """
    from tactile.fileio import write_table

    rng = scene.sensor.rng()
    rows = unsolved = 0
    kinds: dict[str, int] = {}
    failure = None
    for signals in sweep_chunks(scene, frames=frames, detail=detail, progress=progress):
        if noise:
            signals = measured(signals, scene.sensor, rng)
        write_table(stream, signals.columns(), header=rows == 0)
        rows += len(signals.t)
        unsolved += int((signals.status != SOLVED).sum())
        for e in signals.events:
            kinds[e.kind] = kinds.get(e.kind, 0) + 1
            if e.kind == "solver-failure" and (failure is None or e.t < failure.t):
                failure = e
        if each is not None:
            each(signals)
    return SweepSummary(rows, unsolved, dict(sorted(kinds.items())), failure)


def sweep_csv(
    item: tuple[int, int | None], *, scenes: Sequence[Scene], frames: int | None = None,
    noise: bool = True,
) -> tuple[str, SweepSummary]:
    """The signals CSV (text) of one scene, its sensor's noise drawn from a given seed:
    one task of ``tactile sweep`` over several scenes or seeds
    (:func:`tactile.cluster.map_tasks`).

    Parameters
    ----------
    item : (int, int or None)
        The scene's index in ``scenes``, and the seed that replaces its
        ``sensor.seed`` (``None``: its own).
    scenes : sequence of tactile.scene.Scene
        The scenes.
    frames : int, optional
        As :func:`sweep_chunks`.
    noise : bool
        As :func:`write_sweep`.

    Returns
    -------
    text : str
        The CSV, as :func:`write_sweep` writes it.
    summary : SweepSummary
    """
    import io

    index, seed = item
    scene = scenes[index]
    if seed is not None:
        scene = replace(scene, sensor=replace(scene.sensor, seed=seed))
    text = io.StringIO()
    summary = write_sweep(scene, text, frames=frames, noise=noise)
    return text.getvalue(), summary
