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
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from tactile.errors import SolverStalled
from tactile.scene import motion, program

__all__ = [
    "Event", "Signals", "ContactTable", "sweep_scene", "measured", "COLUMNS",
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


def _gap(pose: NDArray[np.float64], centre: NDArray[np.float64], radius: float,
         length: float) -> tuple[float, float]:  # fmt: skip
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


def _clearance(points: NDArray[np.float64], centre, radius: float) -> float:  # type: ignore[no-untyped-def]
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

    def __init__(self, scene, w: int, times, poses, world, detail: bool, reach) -> None:  # type: ignore[no-untyped-def]
        self.scene, self.w, self.times, self.poses, self.world = scene, w, times, poses, world
        mounted = scene.whiskers[w]
        self.length, self.EI = mounted.length, mounted.EI
        self.uniform = mounted.whisker.uniform
        self.profile = mounted.whisker.profile
        self.rest_shape = mounted.whisker.rest_shape()
        self.program = program.whisker_program(scene, w)
        self.kinks = program.kinks(scene)
        self.reach = reach  # (largest base speed m/s, largest turn rate rad/s)
        self._obstacle_programs: dict[int, object] = {}
        # The unloaded shape in the clamp's frame, m (straight unless curved).
        if self.rest_shape.straight:
            s = np.linspace(0.0, self.length, SHAPE_POINTS)
            self.rest = np.stack([s, np.zeros_like(s)], axis=1)
        else:
            from tactile.mechanics.multicontact import free_state

            self.rest = free_state((0.0, 0.0, 0.0), self.profile).shape(SHAPE_POINTS) * self.length
        n = len(times)
        self.load = np.zeros((n, 3))
        self.contact = np.zeros(n, dtype=np.int64)
        self.obstacle = np.full(n, -1, dtype=np.int64)
        self.status = np.zeros(n, dtype=np.int64)
        self.point = np.full((n, 2), np.nan)
        self.shapes = self._rest_shapes(np.arange(n)) if detail else None
        self.touches: list[tuple[int, int, float, float, float, float]] = []
        self.events: list[Event] = []
        self._last_near: tuple[tuple[float, float], NDArray[np.intp]] | None = None
        self._progress = None

    def _rest_shapes(self, rows: NDArray[np.intp]) -> NDArray[np.float64]:
        """Unloaded whisker shapes at frames ``rows``, shape (len(rows), K, 2), m."""
        p = self.poses[rows]
        c, s = np.cos(p[:, None, 2]), np.sin(p[:, None, 2])
        x, y = self.rest[None, :, 0], self.rest[None, :, 1]
        return np.stack([p[:, None, 0] + c * x - s * y, p[:, None, 1] + s * x + c * y], axis=2)

    def _event(self, t: float, j: int, kind: str, message: str) -> None:
        self.events.append(Event(float(t), self.w, j, kind, message))

    def _centres(self, j: int, frames: slice) -> NDArray[np.float64]:
        obstacle = self.scene.obstacles[j]
        return motion.obstacle_centres([obstacle], self.times[frames])[:, 0, :]

    def _centre_at(self, j: int, t: float) -> tuple[float, float]:
        """Obstacle ``j``'s centre at time ``t`` (between frames too), m."""
        prog = self._obstacle_programs.get(j)
        if prog is None:
            prog = self._obstacle_programs[j] = program.obstacle_program(self.scene.obstacles[j])
        return prog(t)[0]  # type: ignore[operator]

    def run(self, progress=None) -> None:  # type: ignore[no-untyped-def]
        self._progress = progress
        i, n = 0, len(self.times)
        while i < n:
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

    def _tick(self, row: int) -> None:
        """Report frame ``row`` to the progress display, if any."""
        if self._progress is not None:
            self._progress.update(self.w * len(self.times) + row, f"whisker {self.w}")

    def _near(self, row: int) -> NDArray[np.intp]:
        """Obstacles in reach of the whisker at frame ``row`` (the broad phase: one pymunk
        query at the frame's base point). The world moves only if anything in it does;
        if nothing does, a base point queried last time (a whisker whisking in place)
        has the same answer."""
        point = (float(self.poses[row, 0]), float(self.poses[row, 1]))
        if self.world.moving:
            self.world.advance_to(float(self.times[row]))
        elif self._last_near is not None and self._last_near[0] == point:
            return self._last_near[1]
        found = self.world.near(point, self.length)
        self._last_near = (point, found)
        return found

    def _rest_gap(self, pose, centre, radius: float) -> float:  # type: ignore[no-untyped-def]
        """Signed clearance of the undeformed whisker at base ``pose`` from a disk, m (a
        curved whisker's rest shape exactly: :meth:`tactile.mechanics.touch.RestArc.gap`
        or :meth:`tactile.mechanics.touch.RestCurve.gap`; its sampled shape's chords would
        meet a post on the concave side early)."""
        if self.rest_shape.straight:
            return _gap(pose, centre, radius, self.length)[0]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        dx, dy = centre[0] - pose[0], centre[1] - pose[1]
        return float(self.rest_shape.gap(c * dx + s * dy, -s * dx + c * dy, radius, self.length))

    def _touching(self, i: int, near) -> list[tuple[int, float]]:  # type: ignore[no-untyped-def]
        """Obstacles of ``near`` the undeformed whisker meets at frame ``i``, deepest first,
        each with the frame's time."""
        found = []
        for j in near:
            state = self.world.obstacle_state(int(j))
            gap = self._rest_gap(self.poses[i], state.centre, state.radius)
            if gap < 0:
                found.append((gap, int(j)))
        return [(j, float(self.times[i])) for _, j in sorted(found)]

    def _across(self, j: int, t: float) -> float:
        """Signed distance of obstacle ``j``'s centre from the undeformed straight
        whisker's line at time ``t`` (positive on its left), m."""
        (x, y, a), _ = self.program(t)
        cx, cy = self._centre_at(j, t)
        return -math.sin(a) * (cx - x) + math.cos(a) * (cy - y)

    def _crossings(self, ta: float, tb: float, ids) -> list[tuple[float, int]]:  # type: ignore[no-untyped-def]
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

    def _crossed(self, i: int, near) -> list[tuple[int, float]]:  # type: ignore[no-untyped-def]
        """:meth:`_crossings` between frames ``i - 1`` and ``i`` of a straight whisker
        free at both, as ``(obstacle, t)``."""
        if i == 0 or not self.rest_shape.straight or self.contact[i - 1] or self.status[i - 1]:
            return []
        found = self._crossings(float(self.times[i - 1]), float(self.times[i]), near)
        return [(j, t) for t, j in found]

    def _first_touch(self, i: int, hits: list[tuple[int, float]]):  # type: ignore[no-untyped-def]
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
        first = None
        for j, t in meet.items():
            onset = self._onset(j, float(self.times[i - 1]), t)
            if onset is None:
                return None
            if first is None or onset[0] < first[1][0]:
                first = (j, onset)
        return first

    def _onset(self, j: int, ta: float, tb: float):  # type: ignore[no-untyped-def]
        """Exact first touch of obstacle ``j`` in ``[ta, tb]`` along the motion program,
        given that the undeformed whisker meets it at ``tb``: ``(t, pose, centre, s)``, or
        ``None`` if it met it at ``ta`` already (no first touch to start from)."""
        radius = self.scene.obstacles[j].radius

        def at(t: float):  # type: ignore[no-untyped-def]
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

    def _episode(self, i: int, j: int, onset) -> int:  # type: ignore[no-untyped-def]
        """Trace one single-contact episode that starts before frame ``i`` along the
        motion program; return the next frame to look at (always past ``i``). Hands over
        to :meth:`_multi` where the deformed whisker meets another obstacle, and where the
        contact core stops short (a continuation that fails, a contact it does not model).
        """
        from tactile.mechanics.drive import TimedPath
        from tactile.mechanics.quasistatic import ContactProblem, sweep

        t0, _, _, s0 = onset
        scale_l = s0
        centres = self._centres(j, slice(i, None))
        drive = TimedPath(
            self.scene.obstacles[j].radius / scale_l,
            motion=program.relative_program(self.scene, self.w, j, scale_l),
            start=t0,
            end=float(self.times[-1]),
            speed=self._speed(j, scale_l),
            kinks=program.kinks(self.scene, j),
        )
        problem = ContactProblem(drive, self.length / scale_l, self.scene.contact_mu(self.w, j))
        res = sweep(problem, at=self.times[i:] - t0, energies=False)
        self._event(t0, j, "onset", f"contact at arc length {s0:.6g} m")
        points = res.points
        for k, p in enumerate(points):
            row = i + k
            others = self._others(row, j)
            shape = None
            if self.shapes is not None or others:
                shape = self._episode_shape(problem, p, centres[k], scale_l)
            if others and self._hit(others, shape):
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
        if row < len(self.times):
            self._event(self.times[row], j, "handover",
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

    def _episode_shape(self, problem, p, centre, scale_l: float) -> NDArray[np.float64]:  # type: ignore[no-untyped-def]
        from tactile.mechanics.quasistatic import shape

        n = SHAPE_POINTS - 1 if p.unknowns[1] < problem.length else SHAPE_POINTS
        return np.asarray(centre) + shape(problem, p, n) * scale_l

    def _store_single(self, row: int, j: int, p, scale_l: float, shape) -> None:  # type: ignore[no-untyped-def]
        force, moment = self.EI / scale_l**2, self.EI / scale_l
        fx, fy = p.loads.Fx * force, p.loads.Fy * force
        point = self.poses[row, :2] + np.asarray(p.loads.chord) * scale_l
        self._store(row, (fx, fy), p.loads.M * moment, [(j, point, (fx, fy))], shape)

    def _store(self, row: int, force, moment: float, touches, shape) -> None:  # type: ignore[no-untyped-def]
        """Frame ``row``: world force on the base, moment, and ``(obstacle, point, force)``
        per contact (innermost first)."""
        c, s = math.cos(self.poses[row, 2]), math.sin(self.poses[row, 2])
        self.load[row] = (c * force[0] + s * force[1], -s * force[0] + c * force[1], moment)
        if touches:
            self.contact[row] = 1
            self.obstacle[row] = min(k for k, _, _ in touches)
            self.point[row] = touches[-1][1]
        self.touches.extend((row, k, *pt, *f) for k, pt, f in touches)
        if self.shapes is not None and shape is not None:
            self.shapes[row] = shape

    def _unsolved(self, row: int, j: int) -> None:
        """Mark frame ``row`` unsolved: no loads, no contact point, no shape."""
        self.status[row] = UNSOLVED
        self.load[row] = np.nan
        self.contact[row] = 1
        self.obstacle[row] = j
        self.point[row] = np.nan
        if self.shapes is not None:
            self.shapes[row] = np.nan

    def _handover(self, p, problem, centre, scale_l: float, j: int, row: int):  # type: ignore[no-untyped-def]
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
        base = (self.poses[row, 0] / lw, self.poses[row, 1] / lw, float(self.poses[row, 2]))
        contact = mc.Contact(j, kind, side, mode, arc, force)
        state = mc.MultiState(base, loads.M * ratio, (contact,))
        x, y, th, _ = mc.shape_at(state, np.array([arc]))[0]
        radius = self.scene.obstacles[j].radius / lw
        if kind == "tip":
            slip = math.atan2(y - centre[1] / lw, x - centre[0] / lw)
        else:
            slip = arc - side * radius * th
        return mc.MultiState(base, state.base_moment, (replace(contact, slip=slip),))

    def _disk(self, k: int, centre) -> object:  # type: ignore[no-untyped-def]
        from tactile.mechanics.multicontact import Disk

        lw = self.length
        return Disk((centre[0] / lw, centre[1] / lw), self.scene.obstacles[k].radius / lw,
                    self.scene.contact_mu(self.w, k))  # fmt: skip

    def _disks(self, row: int, keep) -> dict:  # type: ignore[no-untyped-def]
        """Disks in reach at frame ``row`` (plus ``keep``), nondimensional by ``L_w``."""
        ids = {int(k) for k in self._near(row)} | set(keep)
        return {k: self._disk(k, self.world.obstacle_state(k).centre) for k in sorted(ids)}

    def _stations(self, ta: float, tb: float, state, ids) -> list[float]:  # type: ignore[no-untyped-def]
        """Times strictly between frames ``ta`` and ``tb`` that the frame-wise solver
        visits on the motion program: its kinks (waypoints), the turning points of the
        whisker's angle (a whisk's peak: where a sliding contact comes to rest and sticks)
        and, for a free whisker, the times it meets an obstacle it sweeps across."""
        times = set(_within(self.kinks, ta, tb))
        for k in ids:
            path = self.scene.obstacles[k].path
            if path is not None:
                times.update(_within(path.times, ta, tb))
        rate = lambda t: self.program(t)[1][2]  # noqa: E731
        if rate(ta) * rate(tb) < 0.0:
            times.add(brentq(rate, ta, tb, xtol=1e-15, rtol=1e-15, disp=False))
        if not state.contacts and self.rest_shape.straight:
            times.update(t for t, _ in self._crossings(ta, tb, ids))
        return sorted(times)

    def _advance(self, state, row: int, disks, before):  # type: ignore[no-untyped-def]
        """Frame-wise solve from ``state`` (at frame ``row - 1``, with disks ``before``) to
        frame ``row`` (``disks``), through the program's :meth:`_stations` between them."""
        from tactile.mechanics import multicontact as mc

        lw = self.length
        pose = (self.poses[row, 0] / lw, self.poses[row, 1] / lw, float(self.poses[row, 2]))
        if row == 0:
            return mc.advance(state, pose, disks, start_disks=before)
        ta, tb = float(self.times[row - 1]), float(self.times[row])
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

    def _multi(self, row: int, state) -> int:  # type: ignore[no-untyped-def]
        """Solve frames one by one from ``row`` until the whisker is free; return the next
        frame (always past ``row``, or the end). ``state`` is the equilibrium at
        ``row - 1`` (``None``: the free whisker).

        A frame that no equilibrium is found for is marked unsolved, and the next one is
        tried from the last state solved, until one is solved or the undeformed whisker
        is clear of every obstacle (it is then free).
        """
        from tactile.mechanics import multicontact as mc

        lw = self.length
        n = len(self.times)
        start = max(row - 1, 0)
        if state is None:
            p = self.poses[start]
            state = mc.free_state((p[0] / lw, p[1] / lw, float(p[2])), self.profile)
        before = self._disks(start, [c.disk for c in state.contacts])
        snapped = state.contacts == () and row > 0 and self._touching_now(row - 1)
        failing = False
        while row < n:
            self._tick(row)
            disks = self._disks(row, [c.disk for c in state.contacts])
            clock = time.perf_counter()
            res = self._advance(state, row, disks, before)
            if time.perf_counter() - clock > FRAME_BUDGET:
                involved = [c.disk for c in res.state.contacts] or list(disks)
                raise SolverStalled(
                    f"whisker {self.w}, frame {row} (t = {self.times[row]:.6g} s), obstacle "
                    f"{involved[0] if involved else -1}: one frame took more than "
                    f"{FRAME_BUDGET:g} s to solve"
                )
            if not res.success:
                involved = [c.disk for c in res.state.contacts] or list(disks)
                j = involved[0] if involved else -1
                if not failing:
                    self._event(self.times[row], j, "solver-failure", f"unsolved: {res.message}")
                failing = True
                self._unsolved(row, j)
                row += 1
                if row < n and not self._touching_now(row):
                    break  # the undeformed whisker is clear: free from here
                continue  # the next frame, from the last state solved
            failing = False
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

    def _multi_events(self, row: int, old, res, snapped: bool) -> None:  # type: ignore[no-untyped-def]
        t = self.times[row]
        kinds = {"add": "snap" if snapped else "onset", "release": "release",
                 "tip": "pull-off", "wrap": "tip-wrap", "slip-off": "slip-off"}  # fmt: skip
        for e in res.events:
            word, j = e.split()
            if word in kinds:
                self._event(t, int(j), kinds[word], f"multi-contact solver: {e}")
        now = [c.disk for c in res.state.contacts]
        if len(now) > 1 and len(old.contacts) <= 1:
            self._event(t, now[0], "multi-contact", f"obstacles {now} touch the whisker at once")

    def _store_multi(self, row: int, state) -> None:  # type: ignore[no-untyped-def]
        lw, force, moment = self.length, self.EI / self.length**2, self.EI / self.length
        touches = [(c.disk, np.asarray(c.point) * lw, (c.force[0] * force, c.force[1] * force))
                   for c in state.contacts]  # fmt: skip
        shape = state.shape(SHAPE_POINTS) * lw if self.shapes is not None else None
        total = state.force
        self._store(row, (total[0] * force, total[1] * force), state.moment * moment, touches,
                    shape)  # fmt: skip

    def _report_end(self, res, j: int, t0: float) -> None:  # type: ignore[no-untyped-def]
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
    scene, *, frames: int | None = None, detail: bool = False, progress=None
) -> Signals:  # type: ignore[no-untyped-def]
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
    """
    from tactile.scene import World
    from tactile.scene.schema import check_sweep_arguments

    frames = check_sweep_arguments(scene, frames=frames, detail=detail, progress=progress)
    sensor = scene.sensor
    times = np.arange(min(sensor.frames, frames or sensor.frames), dtype=float) / sensor.rate
    poses = motion.whisker_base_poses(scene, times)  # (n, w, 3)
    world = World.from_scene(scene)
    world.prepare(times)
    reach = _reach(scene, float(times[-1]))
    runs = []
    if progress is not None:
        progress.total = len(times) * len(scene.whiskers)
    for w in range(len(scene.whiskers)):
        sim = _Whisker(scene, w, times, poses[:, w, :], world, detail, reach[w])
        sim.run(progress)
        runs.append(sim)
    if progress is not None:
        progress.close()
    n, nw = len(times), len(runs)

    def interleave(get) -> NDArray[np.generic]:  # type: ignore[no-untyped-def]
        return np.stack([get(r) for r in runs], axis=1).reshape(n * nw, *get(runs[0]).shape[1:])

    load = interleave(lambda r: r.load)
    point = interleave(lambda r: r.point)
    pose = np.asarray(poses).reshape(n * nw, 3)
    return Signals(
        t=np.repeat(times, nw),
        whisker=np.tile(np.arange(nw), n),
        base_x=pose[:, 0], base_y=pose[:, 1], base_angle=pose[:, 2],
        fx=load[:, 0], fy=load[:, 1], m=load[:, 2],
        contact=interleave(lambda r: r.contact),
        obstacle=interleave(lambda r: r.obstacle),
        contact_x=point[:, 0], contact_y=point[:, 1],
        status=interleave(lambda r: r.status),
        events=tuple(e for r in runs for e in r.events),
        shapes=interleave(lambda r: r.shapes) if detail else None,
        contacts=_contact_table(runs, nw) if detail else None,
    )  # fmt: skip


def _within(times: tuple[float, ...], ta: float, tb: float) -> tuple[float, ...]:
    """The sorted ``times`` strictly between ``ta`` and ``tb``."""
    return times[bisect_right(times, ta) : bisect_left(times, tb)]


#: Samples of the motion program over a sweep's span for :func:`_reach` (independent of
#: the frame rate, so that no step of a sweep depends on it).
_REACH_SAMPLES = 4097


def _reach(scene, end: float) -> list[tuple[float, float]]:  # type: ignore[no-untyped-def]
    """Per whisker, the largest speed of its base (m/s) and turn rate (rad/s) over
    ``[0, end]``, from the program on a fixed grid: the continuation's step scale."""
    grid = np.linspace(0.0, max(end, 0.0), _REACH_SAMPLES)
    rates = motion.whisker_base_rates(scene, grid)  # (k, w, 3)
    speed = np.max(np.hypot(rates[..., 0], rates[..., 1]), axis=0)
    turn = np.max(np.abs(rates[..., 2]), axis=0)
    return [(float(v), float(r)) for v, r in zip(speed, turn, strict=True)]


def _contact_table(runs, nw: int) -> ContactTable:  # type: ignore[no-untyped-def]
    """Merge the whiskers' contact lists, with rows in the interleaved order."""
    rows = [(frame * nw + r.w, *rest) for r in runs for frame, *rest in r.touches]
    rows.sort(key=lambda e: e[0])
    a = np.array(rows, dtype=float).reshape(-1, 6)
    return ContactTable(a[:, 0].astype(np.int64), a[:, 1].astype(np.int64), a[:, 2], a[:, 3],
                        a[:, 4], a[:, 5])  # fmt: skip


def measured(signals: Signals, sensor, rng: np.random.Generator | None = None) -> Signals:  # type: ignore[no-untyped-def]
    """The sensor's reading of clean signals (bias, noise, quantisation; see
    :func:`tactile.sensing.measure`), reproducible from ``sensor.seed`` by default."""
    from tactile.sensing import measure

    noisy = measure(np.stack([signals.fx, signals.fy, signals.m], axis=1), sensor, rng)
    return replace(signals, fx=noisy[:, 0], fy=noisy[:, 1], m=noisy[:, 2])


