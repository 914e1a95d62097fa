"""Multi-obstacle bookkeeping: contact episodes as they arrive, and tracks by gating.

Every built-in estimator sees the recording the same way. Frames are segmented into
contact episodes per whisker from the loads alone (:class:`tactile.estimation.signals.
Segmenter`); an episode is one whisker touching one obstacle. Each obstacle is a
*track*, and an episode joins the track whose centre it is compatible with, by the
Mahalanobis distance of the two centre estimates,

    d^2 = (c_e - c_t)^T (P_e + P_t)^{-1} (c_e - c_t) <= gate,

(the nearest such track), or starts a new one. Several whiskers touching one post, or
one whisker touching it on every whisk, so feed one track.

Tracks that prove to be one post are merged (:func:`merge_overlapping`): two rigid posts
cannot interpenetrate, so two estimates whose disks overlap are one post, however
confident each is. That catches what the gate splits when both estimates are so precise
(thousands of frames, micrometres of spread) that a model error of a few micrometres
exceeds it.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tactile.estimation.fit import Observation
from tactile.estimation.model import MOTION_TOL, Motion, classify_motion
from tactile.estimation.signals import Frame, Segmenter
from tactile.whisker import Whisker

__all__ = [
    "EpisodeFrames",
    "EpisodeFeed",
    "associate",
    "merge_overlapping",
    "continues",
    "lookup_observation",
    "observation",
    "TRACK_GATE",
    "LEAD_FRAMES",
    "Pose",
]

#: Gate on the centre's Mahalanobis distance squared (chi-square 99.9%, 2 degrees).
TRACK_GATE = 13.8

#: Free frames kept before each episode (:attr:`EpisodeFrames.lead`): the exact model
#: sweeps from the last of them before the first touch, which the loads cross the
#: contact threshold some frames after.
LEAD_FRAMES = 30

Array = NDArray[np.float64]

#: A base pose ``(x, y, angle)``: a row of an array, or a frame's tuple.
Pose = Array | tuple[float, float, float]


@dataclass
class EpisodeFrames:
    """The contact frames of one episode so far (a growing record).

    Attributes
    ----------
    whisker : int
        Whisker id.
    t : list of float
        Times, s.
    base : list of tuple
        Base poses (m, m, rad).
    loads : list of tuple
        Measured loads (N, N, N·m).
    closed : bool
        Whether the episode has ended.
    lead : tuple of Frame
        The whisker's frames just before the episode (at most :data:`LEAD_FRAMES`, free
        or bridged ones), oldest first.
    """

    whisker: int
    t: list[float] = field(default_factory=list)
    base: list[tuple[float, float, float]] = field(default_factory=list)
    loads: list[tuple[float, float, float]] = field(default_factory=list)
    closed: bool = False
    lead: tuple[Frame, ...] = ()

    def add(self, frame: Frame) -> None:
        """Append a contact frame."""
        self.t.append(frame.t)
        self.base.append(frame.base)
        self.loads.append(frame.loads)

    def arrays(self) -> tuple[Array, Array, Array]:
        """``(t, base, loads)`` as arrays of shape (n,), (n, 3), (n, 3)."""
        return np.asarray(self.t), np.asarray(self.base), np.asarray(self.loads)


class EpisodeFeed:
    """Frames in, episodes out: the segmentation every built-in estimator shares.

    Parameters
    ----------
    segmenter : Segmenter
        Contact detection.

    Attributes
    ----------
    episodes : list of EpisodeFrames
        Every episode so far, closed ones and the open one of each whisker.
    """

    def __init__(self, segmenter: Segmenter, *, lead: int = LEAD_FRAMES) -> None:
        self._segmenter = segmenter
        self._open: dict[int, EpisodeFrames] = {}
        self._row = 0
        self._lead = lead
        self._recent: dict[int, deque[Frame]] = {}
        self.episodes: list[EpisodeFrames] = []

    def push(self, frame: Frame) -> tuple[EpisodeFrames | None, EpisodeFrames | None]:
        """Feed a frame; returns ``(episode it joined, episode it closed)``."""
        added, closed = self._segmenter.push(self._row, frame.whisker, frame.loads)
        self._row += 1
        ended = None
        if closed is not None:
            ended = self._open.pop(frame.whisker)
            ended.closed = True
        if not added:
            recent = self._recent.get(frame.whisker)
            if recent is None:
                recent = self._recent[frame.whisker] = deque(maxlen=self._lead)
            recent.append(frame)
            return None, ended
        ep = self._open.get(frame.whisker)
        if ep is None:
            lead = tuple(self._recent.pop(frame.whisker, ()))
            ep = self._open[frame.whisker] = EpisodeFrames(frame.whisker, lead=lead)
            self.episodes.append(ep)
        ep.add(frame)
        return ep, ended


def lookup_observation(ep: EpisodeFrames, whisker: Whisker) -> tuple[Motion, Observation | None]:
    """The episode's motion, and its frames the lookup admits (``None`` if none)."""
    t, base, loads = ep.arrays()
    motion = classify_motion(base, whisker.length)
    if motion.kind == "path" or motion.usable == 0:
        return motion, None
    n = motion.usable
    return motion, Observation(motion, whisker, t[:n], base[:n], loads[:n])


def observation(ep: EpisodeFrames, whisker: Whisker) -> tuple[Motion, Observation | None]:
    """The episode as a fit sees it: its lookup frames, or for a general base path
    (``motion.kind == "path"``) all its frames after its lead frames, for the exact model.
    """
    motion, obs = lookup_observation(ep, whisker)
    if motion.kind != "path":
        return motion, obs
    t, base, loads = ep.arrays()
    if ep.lead:
        t = np.concatenate([[f.t for f in ep.lead], t])
        base = np.concatenate([[f.base for f in ep.lead], base])
        loads = np.concatenate([[f.loads for f in ep.lead], loads])
    return motion, Observation(motion, whisker, t, base, loads, lead=len(ep.lead))


def continues(motion: Motion, first: Pose, last: Pose, new: Pose, length: float) -> bool:
    """Whether pose ``new`` continues an episode's lookup-admissible motion.

    Parameters
    ----------
    motion : Motion
        The motion of the episode so far.
    first, last, new : ndarray or tuple, shape (3,)
        The episode's first and latest admitted base poses, and the new one.
    length : float
        Whisker length (m), the position tolerance's scale.

    Notes
    -----
    Scalar arithmetic throughout: it runs on every contact frame of the filter.
    """
    x0, y0, a0 = (float(v) for v in first)
    x, y, a = (float(v) for v in new)
    if motion.kind == "rotation":
        still = math.hypot(x - x0, y - y0) <= MOTION_TOL * length
        return still and motion.side * (a - float(last[2])) >= 0
    if motion.kind == "translation":
        if abs(a - a0) > MOTION_TOL:
            return False
        c, s = math.cos(a0), math.sin(a0)
        along = abs(c * (x - x0) + s * (y - y0))
        step = -s * (x - float(last[0])) + c * (y - float(last[1]))
        return along <= MOTION_TOL * length and motion.side * step >= 0
    return False


def associate(
    centre: Array, covariance: Array, tracks: list[tuple[Array, Array]], gate: float = TRACK_GATE
) -> int | None:
    """The index of the nearest compatible track, or ``None`` (module docstring).

    Parameters
    ----------
    centre : ndarray, shape (2,)
        The new estimate's centre, m.
    covariance : ndarray, shape (2, 2)
        Its covariance.
    tracks : list of (ndarray (2,), ndarray (2, 2))
        Each track's centre and covariance.
    gate : float
        Largest Mahalanobis distance squared.

    Returns
    -------
    int or None
    """
    best, best_d2 = None, gate
    for i, (c, P) in enumerate(tracks):
        e = np.asarray(centre) - np.asarray(c)
        S = np.asarray(covariance) + np.asarray(P)
        try:
            d2 = float(e @ np.linalg.solve(S, e))
        except np.linalg.LinAlgError:
            continue
        if np.isfinite(d2) and d2 <= best_d2:
            best, best_d2 = i, d2
    return best


def merge_overlapping(estimates: list[Any]) -> list[Any]:
    """Fuse the valid estimates whose disks overlap into one (module docstring).

    Parameters
    ----------
    estimates : list of ObstacleEstimate
        Valid ones with a radius and a covariance of the same components are merged
        (the rest pass through): the fused state is the inverse-covariance weighted mean
        (``P = (P1^-1 + P2^-1)^-1``), the frames are pooled, the times span both, the
        models are joined. Merging repeats until no two overlap.

    Returns
    -------
    list of ObstacleEstimate
        In the order of the first of each merged group.
    """
    out = list(estimates)
    merged = True
    while merged:
        merged = False
        for i, a in enumerate(out):
            for k in range(i + 1, len(out)):
                fused = _fused(a, out[k])
                if fused is not None:
                    out[i] = fused
                    del out[k]
                    merged = True
                    break
            if merged:
                break
    return out


def _fused(a: Any, b: Any) -> Any:
    """``a`` and ``b`` as one estimate if their disks overlap (else ``None``)."""
    mergeable = all(e.valid and e.radius is not None and e.covariance is not None
                    for e in (a, b))  # fmt: skip
    if not mergeable or np.shape(a.covariance) != np.shape(b.covariance):
        return None
    if math.hypot(a.x - b.x, a.y - b.y) >= a.radius + b.radius:
        return None
    n = len(a.covariance)
    xa = np.array([a.x, a.y, a.radius, a.mu if a.mu is not None else 0.0])[:n]
    xb = np.array([b.x, b.y, b.radius, b.mu if b.mu is not None else 0.0])[:n]
    try:
        ia, ib = np.linalg.inv(a.covariance), np.linalg.inv(b.covariance)
        P = np.linalg.inv(ia + ib)
    except np.linalg.LinAlgError:
        return None
    x = P @ (ia @ xa + ib @ xb)
    P = 0.5 * (P + P.T)
    models = "+".join(sorted(set(a.model.split("+")) | set(b.model.split("+"))))
    return replace(a, x=float(x[0]), y=float(x[1]), radius=float(x[2]),
                   mu=float(x[3]) if n > 3 else a.mu, covariance=P,
                   frames=a.frames + b.frames, t_first=min(a.t_first, b.t_first),
                   t_last=max(a.t_last, b.t_last), model=models).checked()  # fmt: skip
