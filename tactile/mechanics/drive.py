"""Driving programs: how the whisker's base moves relative to the obstacle.

A drive maps a monotonic path parameter ``tau`` to the base pose and to the obstacle
centre seen from the base. The contact solver only needs the centre in the base frame
(``x`` along the clamped tangent), written as a nominal point ``(a, R)`` plus a deviation
``delta(tau)``, with ``a = 1`` (first contact at arc length 1). Translation and rotation
compute ``delta`` without cancellation, so tiny controls keep their relative accuracy; a
general pose path computes it directly.

All lengths are in units of ``L`` (the distance from the base to the first contact),
angles in radians. The obstacle lies on the whisker's left (``+y`` of the base frame):
:mod:`tactile.mechanics.quasistatic` mirrors problems with the obstacle on the right.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from typing import Any, Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

from tactile.errors import TactileInputError, check_finite, check_nonnegative

__all__ = [
    "Drive",
    "Translation",
    "Rotation",
    "PosePath",
    "TimedPath",
    "MODES",
    "OFFSETS",
    "translation_offset",
    "rotation_offset",
]

Vec = tuple[float, ...]

#: A Python float or an array of them: the straight drives' offsets run on either (plain
#: floats for one solve, arrays for :mod:`tactile.mechanics.batch`).
_Real = TypeVar("_Real", float, NDArray[np.float64])


class Motion(Protocol):
    """``motion(t, left=False) -> (pose, rate)``: a relative pose and its time derivative
    (:class:`TimedPath`)."""

    def __call__(self, t: float, left: bool = False, /) -> tuple[Vec, Vec]: ...


@dataclass(frozen=True)
class Drive:
    """Base class: a single monotonic path parameter drives the base.

    Parameters
    ----------
    radius : float
        Obstacle radius ``m = R / L``.
    reverse_at : float or None
        For the straight drives, the control at which the motion reverses (protraction
        then retraction back toward 0). ``None`` drives monotonically.

    Notes
    -----
    Subclasses implement :meth:`_pose` and :meth:`_offset` in terms of the *control*
    ``lam``; the base class maps ``tau -> lam`` (identity, or up-then-down when
    ``reverse_at`` is set).
    """

    radius: float
    reverse_at: float | None = None

    #: Whether the drive stores its path reflected (obstacle on the whisker's right).
    mirrored = False

    def __post_init__(self) -> None:
        check_nonnegative("radius", self.radius)
        if self.reverse_at is not None:
            x = check_finite("reverse_at", self.reverse_at)
            if x <= 0:
                raise TactileInputError(f"reverse_at: must be > 0, got {self.reverse_at!r}")

    # -- path parameter -> control ---------------------------------------------------
    def control(self, tau: float, left: bool = False) -> tuple[float, float]:
        """Return the control ``lam(tau)`` and ``d lam / d tau``.

        At the reversal itself the rate is the one after it (so a trace that restarts there
        heads the right way), or the one before it with ``left=True``.
        """
        x = self.reverse_at
        if x is None or tau < x or (left and tau == x):
            return tau, 1.0
        return 2.0 * x - tau, -1.0

    def next_breakpoint(self, tau: float) -> float | None:
        """The first kink of the motion after ``tau`` (the reversal), or ``None``."""
        x = self.reverse_at
        return x if x is not None and x > tau + 1e-9 else None

    def next_corner(self, tau: float) -> float | None:
        """The first kink after ``tau`` that a continuation must stop at even where only
        the states are wanted (not the work): one where the motion may reverse.

        The states of a contact phase depend on the pose alone, not on the path that led
        there, and the phase's events are located exactly wherever they fall; so a trace
        may step across a kink where the path turns by little (a finely sampled smooth
        motion) and land on requested controls afterwards. The work may not: the drive's
        power jumps at every kink. For the straight drives every kink is the reversal.
        """
        return self.next_breakpoint(tau)

    def is_breakpoint(self, tau: float) -> bool:
        """Whether ``tau`` is a kink of the motion (to 1e-12)."""
        return self.reverse_at is not None and abs(tau - self.reverse_at) < 1e-12

    def path_at(self, control: float) -> float:
        """The first path parameter at which the control reaches ``control`` (its rise
        starts at ``tau = control`` for the straight drives)."""
        return control

    def path_in(self, control: float, lo: float, hi: float) -> float:
        """The path parameter in ``[lo, hi]`` at which the control is ``control``.

        The control must be monotonic on ``[lo, hi]`` and reach ``control`` there, as it
        does between two points of one trace (a trace ends at every reversal). For the
        straight drives it is linear there too.
        """
        c0, c1 = self.control(lo)[0], self.control(hi, left=True)[0]
        return lo + (control - c0) / (c1 - c0) * (hi - lo)

    def path_end(self, until: float | None) -> float:
        """Path parameter at which the program ends (``inf`` when it runs to detachment)."""
        if self.reverse_at is not None:
            return 2.0 * self.reverse_at
        return math.inf if until is None else until

    # -- kinematics ------------------------------------------------------------------
    def base_pose(self, tau: float, left: bool = False) -> tuple[Vec, Vec]:
        """Base pose ``(x_b, y_b, theta_b)`` in the world frame and its ``tau`` derivative.

        ``left=True`` takes the derivative's left limit at a kink.
        """
        lam, rate = self.control(tau, left)
        pose, dpose = self._pose(lam)
        return pose, (dpose[0] * rate, dpose[1] * rate, dpose[2] * rate)

    def offset(self, tau: float) -> tuple[Vec, Vec]:
        """Centre deviation ``delta = c_base - (1, R)`` and ``d delta / d tau`` (2-tuples).

        Memoised per drive (the residual, the events and the loads at a point all ask for
        it); the memo is keyed by ``tau`` only, never by the drive's fields, whose hash
        would cost as much as a long pose path.
        """
        memo: dict[float, tuple[Vec, Vec]] = self.__dict__.setdefault("_memo", {})
        hit = memo.get(tau)
        if hit is None:
            if len(memo) > 512:
                memo.clear()
            lam, rate = self.control(tau)
            d, dd = self._offset(lam)
            hit = memo[tau] = (d, (dd[0] * rate, dd[1] * rate))
        return hit

    def _pose(self, lam: float) -> tuple[Vec, Vec]:
        raise NotImplementedError

    def _offset(self, lam: float) -> tuple[Vec, Vec]:
        raise NotImplementedError


@dataclass(frozen=True)
class Translation(Drive):
    """The base moves by ``d`` along ``+y`` (toward the obstacle), ``theta_b = 0``.

    The obstacle centre is at ``(1, m)``; the control is ``d`` in units of ``L``.
    """

    def _pose(self, lam: float) -> tuple[Vec, Vec]:
        return (0.0, lam, 0.0), (0.0, 1.0, 0.0)

    def _offset(self, lam: float) -> tuple[Vec, Vec]:
        return translation_offset(lam, self.radius)


@dataclass(frozen=True)
class Rotation(Drive):
    """The base turns by ``theta_0`` counter-clockwise about its own point.

    The obstacle centre is at ``(1, m)``; the control is ``theta_0`` in radians.
    """

    def _pose(self, lam: float) -> tuple[Vec, Vec]:
        return (0.0, 0.0, lam), (0.0, 0.0, 1.0)

    def _offset(self, lam: float) -> tuple[Vec, Vec]:
        return rotation_offset(lam, self.radius)


@dataclass(frozen=True)
class PosePath(Drive):
    """A prescribed sequence of base poses, linearly interpolated.

    Parameters
    ----------
    radius : float
        Obstacle radius ``R`` (units of ``L``).
    poses : ndarray, shape (n, 3)
        Base poses ``(x_b, y_b, theta_b)`` in the world frame (``L``, ``L``, rad). The
        control runs from 0 to ``n - 1`` through them (the pose index); ``until`` and
        ``at`` of a sweep refer to it.
    center : ndarray, shape (2,)
        Obstacle centre in the world frame (units of ``L``).

    Notes
    -----
    Lengths are in units of ``L``, so the first pose must be the first-contact pose: the
    undeformed whisker touches the obstacle at arc length 1, i.e. the centre sits at
    ``(1, R)`` in the base frame (obstacle on the left) or ``(1, -R)`` (on the right).
    Finding that pose (onset) belongs to the scene layer.

    An obstacle on the right is solved as the mirror image (``y -> -y``, angles negated):
    the path is stored reflected and :attr:`mirrored` is set, and the sweep reflects its
    results back, so both sides share one solver.
    """

    poses: tuple[tuple[float, float, float], ...] = ()
    center: tuple[float, float] = (1.0, 0.0)
    mirrored: bool = field(default=False, init=False)
    #: Path parameter at each pose: the cumulative motion ``sqrt(dx^2 + dy^2 + dtheta^2)``
    #: (units of ``L`` and rad), so a continuation step is a step of physical motion
    #: however finely the poses sample it. The control is the (fractional) pose index.
    knots: tuple[float, ...] = field(default=(), init=False)
    #: Path parameters of the interior poses where the path turns by more than
    #: :data:`SHARP_TURN` (a reversal, a waypoint's corner): the kinks a continuation
    #: stops at even where only the states are wanted (:meth:`Drive.next_corner`).
    corners: tuple[float, ...] = field(default=(), init=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        p = np.asarray(self.poses, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2:
            raise TactileInputError(f"poses: must have shape (n >= 2, 3), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise TactileInputError("poses: must be finite")
        object.__setattr__(self, "poses", tuple(map(tuple, p.tolist())))
        object.__setattr__(self, "center", (float(self.center[0]), float(self.center[1])))
        knots = _knots(p)
        object.__setattr__(self, "knots", tuple(knots.tolist()))
        object.__setattr__(self, "corners", tuple(knots[1:-1][_sharp(p)].tolist()))
        (_, dy), (_, rate) = self._offset(0.0)
        # The obstacle is on the right if its centre is (R > 0), or, for a point obstacle on
        # the whisker itself, if it approaches from the right (centre moving to +y).
        if (dy < -self.radius) if self.radius > 0 else (rate > 0):
            object.__setattr__(self, "poses", tuple((x, -y, -t) for x, y, t in self.poses))
            object.__setattr__(self, "center", (self.center[0], -self.center[1]))
            object.__setattr__(self, "mirrored", True)
        gap = self._offset(0.0)[0]
        if not (abs(gap[0]) <= 1e-9 and abs(gap[1]) <= 1e-9):
            raise TactileInputError(
                "poses[0]: the undeformed whisker must touch the obstacle at arc length 1 "
                f"(centre at (1, R) in the base frame), off by {gap}"
            )

    def _segment(self, tau: float, left: bool = False) -> int:
        """Index of the pose segment holding ``tau`` (the one ending there if ``left``)."""
        k = self.knots
        i = min(max(bisect_right(k, tau) - 1, 0), len(k) - 2)
        if left and i > 0 and tau == k[i]:
            i -= 1
        return i

    def next_breakpoint(self, tau: float) -> float | None:
        """The next interior pose after ``tau``: every one is a kink of the path."""
        j = bisect_right(self.knots, tau + 1e-9)
        return self.knots[j] if j < len(self.knots) - 1 else None

    def next_corner(self, tau: float) -> float | None:
        """The next sharp corner of the path after ``tau`` (see :attr:`corners`)."""
        j = bisect_right(self.corners, tau + 1e-9)
        return self.corners[j] if j < len(self.corners) else None

    def is_breakpoint(self, tau: float) -> bool:
        """Whether ``tau`` is an interior pose (to 1e-12)."""
        j = bisect_right(self.knots, tau + 1e-12) - 1
        return 0 < j < len(self.knots) - 1 and abs(tau - self.knots[j]) < 1e-12

    def path_end(self, until: float | None) -> float:
        """The path ends at its last pose, or earlier where the pose index reaches ``until``."""
        end = self.knots[-1]
        if until is None or until >= len(self.poses) - 1:
            return end
        i = int(max(math.floor(until), 0))
        return self.knots[i] + (until - i) * (self.knots[i + 1] - self.knots[i])

    def path_at(self, control: float) -> float:
        """The path parameter at the fractional pose index ``control``."""
        return self.path_end(control)

    def path_in(self, control: float, lo: float, hi: float) -> float:
        """The path parameter at the fractional pose index ``control`` (the control of a
        pose path only grows, so ``lo`` and ``hi`` are not needed)."""
        return self.path_at(control)

    def control(self, tau: float, left: bool = False) -> tuple[float, float]:
        """The fractional pose index at ``tau`` and its rate ``d index / d tau``."""
        i = self._segment(tau, left)
        h = self.knots[i + 1] - self.knots[i]
        return i + (tau - self.knots[i]) / h, 1.0 / h

    def base_pose(self, tau: float, left: bool = False) -> tuple[Vec, Vec]:
        """Interpolated pose; ``left=True`` uses the segment ending at an interior pose."""
        i = self._segment(tau, left)
        lam, rate = self.control(tau, left)
        pose, slope = self._pose(lam, i)
        return pose, (slope[0] * rate, slope[1] * rate, slope[2] * rate)

    def _pose(self, lam: float, segment: int | None = None) -> tuple[Vec, Vec]:
        p = self.poses
        i = int(min(max(math.floor(lam), 0), len(p) - 2)) if segment is None else segment
        a, b = p[i], p[i + 1]
        slope = (b[0] - a[0], b[1] - a[1], b[2] - a[2])
        f = lam - i
        return (a[0] + f * slope[0], a[1] + f * slope[1], a[2] + f * slope[2]), slope

    def _offset(self, lam: float) -> tuple[Vec, Vec]:
        return _centre_offset(*self._pose(lam), self.center, self.radius)


def _centre_offset(pose: Vec, dpose: Vec, center: Vec, radius: float) -> tuple[Vec, Vec]:
    """The deviation ``delta = c_base - (1, R)`` of a world-frame ``center`` seen from the
    base ``pose``, and its derivative along ``dpose`` (the pose's rate)."""
    th, dth = pose[2], dpose[2]
    c, s = math.cos(th), math.sin(th)
    rx, ry = center[0] - pose[0], center[1] - pose[1]
    cbx, cby = c * rx + s * ry, -s * rx + c * ry
    # d/dtau of Rot(-th) (c - b) = Rot(-th) (-db) - dth J^T Rot(-th)(c - b)
    dcx = -(c * dpose[0] + s * dpose[1]) + dth * cby
    dcy = -(-s * dpose[0] + c * dpose[1]) - dth * cbx
    return (cbx - 1.0, cby - radius), (dcx, dcy)


@dataclass(frozen=True)
class TimedPath(Drive):
    """The base pose relative to the obstacle as a function of time, traced as written.

    Parameters
    ----------
    radius : float
        Obstacle radius ``R`` (units of ``L``).
    motion : callable
        ``motion(t, left=False) -> ((x_b, y_b, theta_b), (dx_b, dy_b, dtheta_b))``: the
        base pose relative to the obstacle's centre at time ``t`` (``L``, ``L``, rad) and
        its time derivative (per s; ``left=True``: the left limit at a kink). The
        obstacle's centre is the origin, so it may translate but not turn.
    start : float
        Time of first contact, s: the undeformed whisker touches the obstacle at arc
        length 1 there.
    end : float
        Time at which the program ends, s (``inf``: it runs to detachment).
    speed : float
        Path parameter per second, ``> 0``: a step scale, about the largest rate of the
        relative motion (``L/s`` and rad/s), so that a continuation step is a step of
        physical motion. The states do not depend on it.
    kinks : tuple of float
        Times after ``start`` at which the motion's velocity jumps (a waypoint's corner):
        the continuation stops at each and chooses the friction phase afresh.

    Notes
    -----
    The control is the time since first contact, ``t - start`` (s), and the path
    parameter ``tau = speed (t - start)``. A turning point of the motion (a whisk's peak)
    is no kink: the slip rate passes through zero there and the continuation's ``stick``
    event locates it on the branch, so the state at any time depends on the motion alone,
    not on which times are requested. An obstacle on the right is solved as the mirror
    image, as for :class:`PosePath`.
    """

    # Required: the default only lets it follow Drive's defaulted fields, and
    # __post_init__ refuses anything not callable.
    motion: Motion = None  # type: ignore[assignment]
    start: float = 0.0
    end: float = math.inf
    speed: float = 1.0
    kinks: tuple[float, ...] = ()
    mirrored: bool = field(default=False, init=False)
    #: Path parameters of the :attr:`kinks` between ``start`` and ``end``, sorted.
    breaks: tuple[float, ...] = field(default=(), init=False)
    #: Those of :attr:`breaks` where the motion turns by more than :data:`SHARP_TURN`
    #: (or starts or stops): where it may reverse, so a continuation stops there even
    #: when only the states are wanted (:meth:`Drive.next_corner`).
    corners: tuple[float, ...] = field(default=(), init=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not callable(self.motion):
            raise TactileInputError(f"motion: must be callable, got {self.motion!r}")
        check_finite("start", self.start)
        if not self.speed > 0 or not math.isfinite(self.speed):
            raise TactileInputError(f"speed: must be finite and > 0, got {self.speed!r}")
        if not self.end > self.start:
            raise TactileInputError(f"end: must be after start {self.start!r}, got {self.end!r}")
        taus = sorted(self.speed * (k - self.start) for k in self.kinks
                      if self.start < k < self.end)  # fmt: skip
        object.__setattr__(self, "breaks", tuple(taus))
        object.__setattr__(self, "corners", tuple(k for k in taus if self._turns(k)))
        (_, dy), (_, rate) = self._offset(0.0)
        if (dy < -self.radius) if self.radius > 0 else (rate > 0):
            object.__setattr__(self, "mirrored", True)
        gap = self._offset(0.0)[0]
        # The rounding of ``start`` moves the pose by up to ``speed`` times it.
        tol = 1e-9 + 1e-14 * self.speed * (1.0 + abs(self.start))
        if not (abs(gap[0]) <= tol and abs(gap[1]) <= tol):
            raise TactileInputError(
                "start: the undeformed whisker must touch the obstacle at arc length 1 "
                f"(centre at (1, R) in the base frame), off by {gap}"
            )

    def control(self, tau: float, left: bool = False) -> tuple[float, float]:
        """The time since first contact at ``tau``, s, and its rate ``1 / speed``."""
        return tau / self.speed, 1.0 / self.speed

    def next_breakpoint(self, tau: float) -> float | None:
        """The next kink of the motion after ``tau``."""
        j = bisect_right(self.breaks, tau + 1e-9)
        return self.breaks[j] if j < len(self.breaks) else None

    def next_corner(self, tau: float) -> float | None:
        """The next of :attr:`corners` after ``tau``."""
        j = bisect_right(self.corners, tau + 1e-9)
        return self.corners[j] if j < len(self.corners) else None

    def _turns(self, tau: float) -> bool:
        """Whether the relative motion turns by more than :data:`SHARP_TURN` at ``tau``."""
        t = self.start + tau / self.speed
        a = np.asarray(self.motion(t, True)[1], dtype=float)
        b = np.asarray(self.motion(t)[1], dtype=float)
        na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
        if na == 0.0 or nb == 0.0:
            return True
        return float(a @ b) / (na * nb) < math.cos(SHARP_TURN)

    def is_breakpoint(self, tau: float) -> bool:
        """Whether ``tau`` is a kink (to 1e-12)."""
        j = bisect_right(self.breaks, tau + 1e-12) - 1
        return j >= 0 and abs(tau - self.breaks[j]) < 1e-12

    def path_end(self, until: float | None) -> float:
        """The path ends with the program, or where the time since contact is ``until``."""
        span = self.end - self.start
        return self.speed * (span if until is None else min(until, span))

    def path_at(self, control: float) -> float:
        """The path parameter at ``control`` seconds after first contact."""
        return self.speed * control

    def path_in(self, control: float, lo: float, hi: float) -> float:
        """As :meth:`path_at`: time only grows."""
        return self.path_at(control)

    def base_pose(self, tau: float, left: bool = False) -> tuple[Vec, Vec]:
        """The relative pose at ``tau`` and its ``tau`` derivative."""
        pose, rate = self._pose(tau / self.speed, left)
        k = 1.0 / self.speed
        return pose, (rate[0] * k, rate[1] * k, rate[2] * k)

    def _pose(self, lam: float, left: bool = False) -> tuple[Vec, Vec]:
        pose, rate = self.motion(self.start + lam, left)
        if self.mirrored:
            return (pose[0], -pose[1], -pose[2]), (rate[0], -rate[1], -rate[2])
        return pose, rate

    def _offset(self, lam: float) -> tuple[Vec, Vec]:
        return _centre_offset(*self._pose(lam), (0.0, 0.0), self.radius)


#: Turn of a pose path (radians, in the metric of :attr:`PosePath.knots`) above which an
#: interior pose is a corner (:attr:`PosePath.corners`).
SHARP_TURN = 0.1


def _knots(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cumulative motion at each of the poses ``p``, shape (n, 3) -> (n,)."""
    steps = np.maximum(np.linalg.norm(np.diff(p, axis=0), axis=1), 1e-12)
    return np.concatenate([[0.0], np.cumsum(steps)])


def _sharp(p: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether the path through poses ``p`` turns by more than :data:`SHARP_TURN` at each
    interior pose, shape (n, 3) -> (n - 2,) bool (a pose repeated counts as a corner)."""
    d = np.diff(p, axis=0)
    norm = np.linalg.norm(d, axis=1)
    ok: NDArray[np.bool_] = norm > 1e-12
    u = np.where(ok[:, None], d / np.where(ok, norm, 1.0)[:, None], 0.0)
    cos: NDArray[np.float64] = np.einsum("ij,ij->i", u[:-1], u[1:])
    return ~(ok[:-1] & ok[1:]) | (cos < math.cos(SHARP_TURN))


def translation_offset(
    lam: _Real, radius: _Real
) -> tuple[tuple[_Real, _Real], tuple[_Real, _Real]]:
    """Centre deviation and its rate for translation by ``lam`` (scalars or arrays)."""
    return (0.0 * lam, -lam), (0.0 * lam, -1.0 + 0.0 * lam)


def rotation_offset(lam: _Real, radius: _Real) -> tuple[tuple[_Real, _Real], tuple[_Real, _Real]]:
    """Centre deviation ``Rot(-lam) (1, R) - (1, R)`` and its rate (scalars or arrays).

    Uses ``cos - 1 = -2 sin^2(lam/2)`` so tiny angles keep their relative accuracy.
    """
    trig: Any = math if isinstance(lam, float) else np  # math is much faster on plain floats
    s, c = trig.sin(lam), trig.cos(lam)
    c1 = -2.0 * trig.sin(0.5 * lam) ** 2
    return (c1 + radius * s, -s + radius * c1), (-s + radius * c, -c - radius * s)


#: The straight drives by mode name, as the CLI spells them.
MODES: dict[str, type[Drive]] = {"translation": Translation, "rotation": Rotation}

#: Centre-offset functions of the straight drives, for batched solves.
OFFSETS = {"translation": translation_offset, "rotation": rotation_offset}
