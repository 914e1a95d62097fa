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
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from tactile.errors import TactileInputError

__all__ = ["Event", "Signals", "sweep_scene", "measured", "write_signals", "COLUMNS"]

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

    def columns(self) -> dict[str, NDArray[np.generic]]:
        """The signals as ``{column: array}`` in CSV order."""
        return {name: getattr(self, name) for name in COLUMNS}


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


class _Whisker:
    """The sweep of one whisker: frames, episodes and the output columns."""

    def __init__(self, scene, w: int, times, poses, world) -> None:  # type: ignore[no-untyped-def]
        self.scene, self.w, self.times, self.poses, self.world = scene, w, times, poses, world
        mounted = scene.whiskers[w]
        self.length, self.EI = mounted.length, mounted.EI
        n = len(times)
        self.load = np.zeros((n, 3))
        self.contact = np.zeros(n, dtype=np.int64)
        self.obstacle = np.full(n, -1, dtype=np.int64)
        self.point = np.full((n, 2), np.nan)
        self.events: list[Event] = []
        self.ignored: set[int] = set()  # obstacles in an unmodelled state until they clear

    def _event(self, t: float, j: int, kind: str, message: str) -> None:
        self.events.append(Event(float(t), self.w, j, kind, message))

    def _centres(self, j: int, frames: slice) -> NDArray[np.float64]:
        from tactile.scene import motion

        obstacle = self.scene.obstacles[j]
        return motion.obstacle_centres([obstacle], self.times[frames])[:, 0, :]

    def run(self) -> None:
        i, n = 0, len(self.times)
        while i < n:
            self.world.advance_to(float(self.times[i]))
            touching = self._touching(i)
            if not touching:
                i += 1
                continue
            j, gap_now = touching[0]
            if len(touching) > 1:
                self._event(self.times[i], j, "multi-contact",
                            f"obstacles {[k for k, _ in touching]} touch at once; "
                            f"only obstacle {j} is solved")  # fmt: skip
            i = self._episode(i, j, gap_now)

    def _touching(self, i: int) -> list[tuple[int, float]]:
        """Obstacles the undeformed whisker meets at frame ``i``, deepest first."""
        found = []
        for j in self.world.candidates(self.w):
            j = int(j)
            state = self.world.obstacle_state(j)
            gap, _ = _gap(self.poses[i], state.centre, state.radius, self.length)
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

    def _episode(self, i: int, j: int, gap_now: float) -> int:
        """Solve one contact episode starting before frame ``i``; return the next free frame."""
        from tactile.mechanics.drive import PosePath
        from tactile.mechanics.quasistatic import ContactProblem, sweep

        t = self.times
        onset = self._onset(i, j) if i > 0 else None
        if onset is None:
            self._event(t[i], j, "snap", "the undeformed whisker already meets the obstacle "
                        "(after a detachment or at the start); not modelled")  # fmt: skip
            self.ignored.add(j)
            return i + 1
        f, pose0, centre0, s0 = onset
        t0 = t[i - 1] + f * (t[i] - t[i - 1])
        if not 0.0 < s0 < self.length:
            kind = "tip-touch" if s0 >= self.length else "base-touch"
            self._event(t0, j, kind, f"first touch at arc length {s0:.6g} m: not modelled")
            self.ignored.add(j)
            return i + 1
        scale_l = s0
        centres = self._centres(j, slice(i, None))
        rel = np.concatenate([[pose0[:2] - centre0], self.poses[i:, :2] - centres]) / scale_l
        angles = np.concatenate([[pose0[2]], self.poses[i:, 2]])
        poses = tuple(zip(rel[:, 0], rel[:, 1], angles, strict=True))
        obstacle = self.scene.obstacles[j]
        radius = obstacle.radius / scale_l
        drive = PosePath(radius, poses=poses, center=(0.0, 0.0))
        mu = self.scene.contact_mu(self.w, j)
        problem = ContactProblem(drive, self.length / scale_l, mu)
        res = sweep(problem, at=np.arange(1, len(poses)))
        self._event(t0, j, "onset", f"contact at arc length {s0:.6g} m")
        self._store(i, j, res.points, scale_l, drive)
        end = i + len(res.points)
        self._report_end(res, j, i, scale_l)
        return end

    def _store(self, i: int, j: int, points, scale_l: float, drive) -> None:  # type: ignore[no-untyped-def]
        force, moment = self.EI / scale_l**2, self.EI / scale_l
        for k, p in enumerate(points):
            row = i + k
            th = self.poses[row, 2]
            c, s = math.cos(th), math.sin(th)
            fx, fy = p.loads.Fx * force, p.loads.Fy * force
            self.load[row] = (c * fx + s * fy, -s * fx + c * fy, p.loads.M * moment)
            self.contact[row], self.obstacle[row] = 1, j
            self.point[row] = self.poses[row, :2] + np.asarray(p.loads.chord) * scale_l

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


def sweep_scene(scene, *, frames: int | None = None) -> Signals:  # type: ignore[no-untyped-def]
    """Sweep every whisker of a scene through its frames and return the clean signals.

    Parameters
    ----------
    scene : tactile.scene.Scene
        The scene (see docs/scenes.md).
    frames : int, optional
        Use only the first ``frames`` frames of the sensor's schedule.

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
    runs = []
    for w in range(len(scene.whiskers)):
        sim = _Whisker(scene, w, times, poses[:, w, :], world)
        sim.run()
        runs.append(sim)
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
    )  # fmt: skip


def measured(signals: Signals, sensor, rng: np.random.Generator | None = None) -> Signals:  # type: ignore[no-untyped-def]
    """The sensor's reading of clean signals (bias, noise, quantisation; see
    :func:`tactile.sensing.measure`), reproducible from ``sensor.seed`` by default."""
    from dataclasses import replace

    from tactile.sensing import measure

    noisy = measure(np.stack([signals.fx, signals.fy, signals.m], axis=1), sensor, rng)
    return replace(signals, fx=noisy[:, 0], fy=noisy[:, 1], m=noisy[:, 2])


def write_signals(path, signals: Signals):  # type: ignore[no-untyped-def]
    """Write the signals CSV (:data:`COLUMNS`, SI) atomically; returns the path."""
    from tactile.fileio import write_csv

    return write_csv(path, signals.columns())
