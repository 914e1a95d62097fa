"""Sweeps of a scene: each whisker's base signals, frame by frame.

For every whisker the frames alternate between *free* (the undeformed whisker misses
every obstacle: zero loads, and the contact solver is skipped) and *contact episodes*
with one obstacle. An episode starts at the exact time the undeformed whisker first
touches the obstacle (located between frames by Brent's method); from there the base's
motion relative to the obstacle, in units of the contact distance ``L`` at onset, is a
:class:`tactile.mechanics.drive.PosePath` through the remaining frames, and the contact
core traces it with its friction history (stick, reversed slip), detachment (pull-off,
slip-off, release) and blocking. Loads convert to SI through ``EI/L^2`` and ``EI/L``.

What is not modelled yet, and reported as an event instead of being guessed:

* a second obstacle touching a whisker that is already in contact (multi-contact);
* a first touch at the very tip (no tangent contact to start from) or at the base;
* an undeformed whisker that still meets the obstacle right after a detachment (a snap
  onto the obstacle's other side).

Signals follow the CSV contract of the README: the force the whisker exerts on its base
in the base frame (``x`` along the clamped tangent, ``y`` 90 degrees counter-clockwise),
the moment about the base point (counter-clockwise positive), SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from tactile.errors import TactileInputError

__all__ = [
    "Event", "Signals", "ContactTable", "sweep_scene", "measured", "write_signals", "COLUMNS",
    "SHAPE_POINTS",
]  # fmt: skip

#: Columns of the signals CSV, in order (units: s, -, m, m, rad, N, N, N·m, -, -, m, m).
COLUMNS = (
    "t", "whisker", "base_x", "base_y", "base_angle", "fx", "fy", "m",
    "contact", "obstacle", "contact_x", "contact_y",
)  # fmt: skip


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
        ``onset``, ``pull-off``, ``slip-off``, ``release``, ``blocked``, ``solver-failure``,
        or one of the unmodelled situations ``multi-contact``, ``tip-touch``,
        ``base-touch``, ``snap``.
    message : str
        Detail.
    """

    t: float
    whisker: int
    obstacle: int
    kind: str
    message: str


@dataclass(frozen=True)
class Signals:
    """Per-frame signals of every whisker (arrays of shape ``(n_frames * n_whiskers,)``).

    Rows are ordered by frame, then whisker. ``columns()`` gives them by CSV name.

    Attributes
    ----------
    t, base_x, base_y, base_angle, fx, fy, m, contact_x, contact_y : ndarray
        SI, as :data:`COLUMNS`. ``contact_x, contact_y`` are NaN without contact.
    whisker, contact, obstacle : ndarray of int
        Whisker index; 1 in contact, else 0; obstacle index or -1.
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
    events: tuple[Event, ...]
    shapes: NDArray[np.float64] | None = None
    contacts: ContactTable | None = None

    def columns(self) -> dict[str, NDArray[np.generic]]:
        """The signals as ``{column: array}`` in CSV order."""
        return {name: getattr(self, name) for name in COLUMNS}


@dataclass(frozen=True)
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

    Frames are free (no solve), single-contact episodes traced by the contact core, or
    multi-contact frames solved one by one by :mod:`tactile.mechanics.multicontact`
    (which also takes first touches at the tip and snaps onto an obstacle).
    """

    def __init__(self, scene, w: int, times, poses, world, detail: bool) -> None:  # type: ignore[no-untyped-def]
        self.scene, self.w, self.times, self.poses, self.world = scene, w, times, poses, world
        mounted = scene.whiskers[w]
        self.length, self.EI = mounted.length, mounted.EI
        self.uniform = mounted.whisker.uniform
        self.profile = mounted.whisker.profile
        self.rest_shape = mounted.whisker.rest_shape()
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
        self.point = np.full((n, 2), np.nan)
        self.shapes = self._rest_shapes(np.arange(n)) if detail else None
        self.touches: list[tuple[int, int, float, float, float, float]] = []
        self.events: list[Event] = []
        self.ignored: set[int] = set()  # obstacles in a failed state until they clear
        self._last_near: tuple[tuple[float, float], NDArray[np.intp]] | None = None

    def _rest_shapes(self, rows: NDArray[np.intp]) -> NDArray[np.float64]:
        """Unloaded whisker shapes at frames ``rows``, shape (len(rows), K, 2), m."""
        p = self.poses[rows]
        c, s = np.cos(p[:, None, 2]), np.sin(p[:, None, 2])
        x, y = self.rest[None, :, 0], self.rest[None, :, 1]
        return np.stack([p[:, None, 0] + c * x - s * y, p[:, None, 1] + s * x + c * y], axis=2)

    def _event(self, t: float, j: int, kind: str, message: str) -> None:
        self.events.append(Event(float(t), self.w, j, kind, message))

    def _centres(self, j: int, frames: slice) -> NDArray[np.float64]:
        from tactile.scene import motion

        obstacle = self.scene.obstacles[j]
        return motion.obstacle_centres([obstacle], self.times[frames])[:, 0, :]

    def run(self, progress=None) -> None:  # type: ignore[no-untyped-def]
        i, n = 0, len(self.times)
        while i < n:
            if progress is not None:
                progress.update(self.w * n + i, f"whisker {self.w}")
            near = self._near(i)
            if not near.size:  # nothing in reach: a free frame, no solver
                self.ignored.clear()
                i += 1
                continue
            touching = self._touching(i, near)
            if not touching:
                i += 1
                continue
            j, _ = touching[0]
            if not self.uniform:  # tapered or curved: no closed form, every contact by shooting
                i = self._multi(i, None)
                continue
            onset = self._onset(i, j) if i > 0 and len(touching) == 1 else None
            if onset is not None and 0.0 < onset[3] < self.length:
                i = self._episode(i, j, onset)
            elif onset is not None and onset[3] <= 0.0:
                message = "the obstacle first touches the whisker at its base: not modelled"
                self._event(self.times[i], j, "base-touch", message)
                self.ignored.add(j)
                i += 1
            else:
                # A first touch at the tip, several obstacles at once, or an obstacle the
                # whisker already meets (a snap after a detachment, or at the start).
                i = self._multi(i, None)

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

    def _touching(self, i: int, near) -> list[tuple[int, float]]:  # type: ignore[no-untyped-def]
        """Obstacles of ``near`` the undeformed whisker meets at frame ``i``, deepest first
        (a curved whisker's rest shape exactly: :meth:`tactile.mechanics.touch.RestArc.gap`
        or :meth:`tactile.mechanics.touch.RestCurve.gap`; its sampled shape's chords would
        meet a post on the concave side early)."""
        found = []
        pose = self.poses[i]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        for j in near:
            j = int(j)
            state = self.world.obstacle_state(j)
            if self.rest_shape.straight:
                gap, _ = _gap(pose, state.centre, state.radius, self.length)
            else:
                dx, dy = state.centre[0] - pose[0], state.centre[1] - pose[1]
                gap = float(self.rest_shape.gap(c * dx + s * dy, -s * dx + c * dy,
                                                state.radius, self.length))  # fmt: skip
            if gap < 0:
                found.append((j, gap))
            else:
                self.ignored.discard(j)
        found = [(j, g) for j, g in found if j not in self.ignored]
        return sorted(found, key=lambda jg: jg[1])

    def _onset(self, i: int, j: int):  # type: ignore[no-untyped-def]
        """Exact first touch between frames ``i - 1`` and ``i``: (fraction, pose, centre, s)."""
        radius = self.scene.obstacles[j].radius
        c = self._centres(j, slice(i - 1, i + 1))
        p = self.poses[i - 1 : i + 1]

        def at(f: float):  # type: ignore[no-untyped-def]
            pose = p[0] + f * (p[1] - p[0])
            centre = c[0] + f * (c[1] - c[0])
            return pose, centre, _gap(pose, centre, radius, self.length)

        g0 = at(0.0)[2][0]
        if g0 < -1e-12 * self.length:
            return None  # already inside at the previous frame: no first touch to start from
        f = 0.0 if g0 <= 0.0 else brentq(lambda f: at(f)[2][0], 0.0, 1.0, xtol=1e-15, rtol=1e-15)
        pose, centre, (_, s) = at(f)
        return f, pose, centre, s

    def _episode(self, i: int, j: int, onset) -> int:  # type: ignore[no-untyped-def]
        """Trace one single-contact episode starting before frame ``i``; return the next
        frame to look at. Hands over to :meth:`_multi` where the deformed whisker meets
        another obstacle."""
        from tactile.mechanics.drive import PosePath
        from tactile.mechanics.quasistatic import ContactProblem, sweep

        t = self.times
        f, pose0, centre0, s0 = onset
        t0 = t[i - 1] + f * (t[i] - t[i - 1])
        scale_l = s0
        centres = self._centres(j, slice(i, None))
        rel = np.concatenate([[pose0[:2] - centre0], self.poses[i:, :2] - centres]) / scale_l
        angles = np.concatenate([[pose0[2]], self.poses[i:, 2]])
        poses = tuple(zip(rel[:, 0], rel[:, 1], angles, strict=True))
        radius = self.scene.obstacles[j].radius / scale_l
        drive = PosePath(radius, poses=poses, center=(0.0, 0.0))
        problem = ContactProblem(drive, self.length / scale_l, self.scene.contact_mu(self.w, j))
        res = sweep(problem, at=np.arange(1, len(poses)), energies=False)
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
        self._report_end(res, j, i, scale_l)
        return i + len(points)

    def _others(self, row: int, j: int) -> list[int]:
        """Obstacles other than ``j`` within reach of the whisker at frame ``row``."""
        return [int(k) for k in self._near(row) if k != j and k not in self.ignored]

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

    def _disks(self, row: int, keep) -> dict:  # type: ignore[no-untyped-def]
        """Disks in reach at frame ``row`` (plus ``keep``), nondimensional by ``L_w``."""
        from tactile.mechanics.multicontact import Disk

        ids = {int(k) for k in self._near(row)} - self.ignored | set(keep)
        out = {}
        for k in sorted(ids):
            st = self.world.obstacle_state(k)
            out[k] = Disk((st.centre[0] / self.length, st.centre[1] / self.length),
                          st.radius / self.length, self.scene.contact_mu(self.w, k))  # fmt: skip
        return out

    def _multi(self, row: int, state) -> int:  # type: ignore[no-untyped-def]
        """Solve frames one by one from ``row`` until the whisker is free; return the next
        frame. ``state`` is the equilibrium at ``row - 1`` (``None``: the free whisker)."""
        from tactile.mechanics import multicontact as mc

        lw = self.length
        n = len(self.times)

        def base(r: int) -> tuple[float, float, float]:
            return (self.poses[r, 0] / lw, self.poses[r, 1] / lw, float(self.poses[r, 2]))

        start = max(row - 1, 0)
        if state is None:
            state = mc.free_state(base(start), self.profile)
        before = self._disks(start, [c.disk for c in state.contacts])
        snapped = state.contacts == () and row > 0 and self._touching_now(row - 1)
        while row < n:
            disks = self._disks(row, [c.disk for c in state.contacts])
            res = mc.advance(state, base(row), disks, start_disks=before)
            if not res.success:
                involved = [c.disk for c in res.state.contacts] or list(disks)
                self._event(self.times[row], involved[0] if involved else -1, "solver-failure",
                            f"multi-contact: {res.message}")  # fmt: skip
                self.ignored.update(involved)
                return row + 1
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

    def _report_end(self, res, j: int, i: int, scale_l: float) -> None:  # type: ignore[no-untyped-def]
        """Events for how the episode ended (frames index from ``i``)."""

        def time_of(control: float | None) -> float:
            if control is None:
                return float("nan")
            k = min(max(control - 1.0, 0.0), len(self.times) - 1 - i)
            lo = i + int(math.floor(k))
            hi = min(lo + 1, len(self.times) - 1)
            return float(self.times[lo] + (k - math.floor(k)) * (self.times[hi] - self.times[lo]))

        det = res.detachment
        if not res.success:
            self._event(time_of(res.points[-1].control if res.points else None), j,
                        "solver-failure", res.message)  # fmt: skip
        elif det.kind in ("pull-off", "slip-off", "blocked"):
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
    from tactile.scene import World, motion

    times = scene.sensor.times()
    if frames is not None:
        if not (isinstance(frames, int) and frames >= 1):
            raise TactileInputError(f"frames: must be a positive integer, got {frames!r}")
        times = times[:frames]
    poses = motion.whisker_base_poses(scene, times)  # (n, w, 3)
    world = World.from_scene(scene)
    world.prepare(times)
    runs = []
    if progress is not None:
        progress.total = len(times) * len(scene.whiskers)
    for w in range(len(scene.whiskers)):
        sim = _Whisker(scene, w, times, poses[:, w, :], world, detail)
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
        events=tuple(e for r in runs for e in r.events),
        shapes=interleave(lambda r: r.shapes) if detail else None,
        contacts=_contact_table(runs, nw) if detail else None,
    )  # fmt: skip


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


def write_signals(path, signals: Signals):  # type: ignore[no-untyped-def]
    """Write the signals CSV (:data:`COLUMNS`, SI) atomically; returns the path."""
    from tactile.fileio import write_csv

    return write_csv(path, signals.columns())
