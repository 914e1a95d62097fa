"""Batched quasi-static march: a uniform straight whisker against many disks, frame by frame.

The estimators' exact measurement model needs the base loads of many candidate obstacles
(finite-difference columns, sigma points) along one episode's base poses.
:func:`march` carries every candidate through the frames at once, with vectorised Newton
on the closed-form residual of the contact core
(:func:`tactile.mechanics.contact.tangent_terms`), and each candidate's own friction
state from frame to frame, as :func:`tactile.mechanics.quasistatic.sweep` follows it on
the same path (the base pose moving linearly between frames, as
:meth:`tactile.scene.schema.Scene.along_poses` drives it):

* the whisker first touches a disk when its undeformed shape meets it; the contact then
  slides outward (``T = mu N``, the sweep's first phase) to the end of that interval;
* a slide sticks where its slip rate ``d xi / d tau`` reaches zero: inside a frame
  interval (located by bisection on the rate along the slide branch) or at a frame,
  where the pose path kinks and the rate just after it is reversed;
* a stick, its slip coordinate ``xi = s_c - R theta_c`` frozen, slides again where the
  contact force reaches the edge of the friction cone, toward that edge's side;
* the contact releases where its load falls to zero (or slips off, the undeformed
  whisker clear of the disk), and the whisker is free;
* a contact that passes the tip (pull-off) goes on with the tip sliding on the disk
  (``T = +mu N`` along it, :class:`tactile.mechanics.contact.Tip`) until it leaves it.

Whatever else happens is not followed here, and the candidate is **flagged** (its loads
from then on NaN): a first touch at the tip, a tip that would stick, cut into the disk
or pull, a fold the whisker does not clear, the contact reaching the whisker's base, a
Newton solve that fails after refinement (:data:`FLAGS`). The caller hands flagged
candidates to the simulator (:func:`tactile.estimation.model.exact_loads`). A second
contact with the same disk (the core's ``wrap``) is not looked for.

Units: lengths in ``L_w`` (the whisker length), forces in ``EI/L_w^2``, moments in
``EI/L_w``. The whisker's base frame has the whisker along ``+x``; loads are given in it,
with the signs of :class:`tactile.mechanics.contact.Loads`. A disk first touched with its
centre at ``y < 0`` in the base frame (on the whisker's right) is solved as its mirror
image (``y -> -y``, angles negated) and its ``fy`` and ``m`` negated back.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError
from tactile.mechanics.contact import tangent_terms

__all__ = ["MarchResult", "march", "FLAGS"]

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]

#: Residual tolerance of every solve (max norm, nondimensional). Tighter than the
#: contact core's 1e-11: a stick's anchor is the slip coordinate of the slide state where
#: it began, and its force is sensitive to it (at 1e-11 a stick frame's force is off by
#: ~1e-8 of full scale).
TOL = 1e-12
#: Newton iterations per solve (warm-started: two or three converge).
NEWTON = 12
#: Bisection steps that locate a stick inside a frame interval (its anchor is at the
#: extremum of ``xi``, so an error ``e`` in the path parameter moves it by ``~e^2``).
BISECTIONS = 40
#: Substeps of a retried interval whose Newton solve failed (2, 4, ..., 2**REFINE).
REFINE = 5

#: Largest stick Newton step in ``z = asinh P`` and ``chi_c`` (and a tenth of it in
#: ``s_c``): a light load leaves ``chi_c`` poorly determined, and a full step overshoots.
STICK_STEP = 0.5

#: Why a candidate was flagged, by code (:attr:`MarchResult.flag`; 0: not flagged).
FLAGS = {
    0: "followed to the last frame",
    1: "the tip on the disk would stick, cut into it or pull",
    2: "a solve failed (a fold, i.e. slip-off, or a state the march cannot reach)",
    3: "the contact reached the whisker's base",
    4: "the undeformed whisker meets the disk at the first frame",
    5: "the first touch is at the tip (the simulator's frame-wise case)",
}

_FREE, _SLIDE, _STICK, _DEAD, _TIP = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class MarchResult:
    """The loads of ``k`` candidates at ``n`` frames.

    Attributes
    ----------
    fx, fy, m : ndarray, shape (k, n)
        Base loads in the base frame (``EI/L_w^2``, ``EI/L_w``); NaN from a flagged
        candidate's flagging frame on.
    phase : ndarray of int, shape (k, n)
        0 free, 1 sliding, 2 sticking, 3 flagged, 4 the tip on the disk (after pull-off).
    flag : ndarray of int, shape (k,)
        Keys into :data:`FLAGS`.
    flagged_at : ndarray of int, shape (k,)
        The first frame whose loads are NaN (``n`` when not flagged).
    """

    fx: Array
    fy: Array
    m: Array
    phase: NDArray[np.int64]
    flag: NDArray[np.int64]
    flagged_at: NDArray[np.int64]


@dataclass
class _State:
    """Per-candidate state between frames (arrays of shape (k,))."""

    phase: NDArray[np.int64]
    z: Array  # asinh(P)
    s: Array  # contact arc length
    chi: Array  # chi_c: the slide's cone edge, or the stick's unknown
    xi: Array  # the stick's anchor
    direction: Array  # +1 sliding outward, -1 inward
    #: The sign of the tip residual's Jacobian determinant (it changes across the tip's
    #: fold, where it slips off the disk).
    tip_fold: Array = field(default_factory=lambda: np.zeros(0))
    #: The live rows at the last frame and their terms there (what the next interval
    #: starts from: the same states at the same pose).
    last: tuple[NDArray[np.intp], _Terms] | None = None
    #: Each row's ``(z, s_c, chi_c)`` one frame earlier (the predictor's second point),
    #: and whether the row kept its phase (and slide direction) through both frames.
    earlier: tuple[Array, Array, Array] = field(
        default_factory=lambda: (np.zeros(0), np.zeros(0), np.zeros(0)))
    steady: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))

    def before(self, path: _Path, j: int, rows: NDArray[np.intp]) -> _Terms:
        """The terms of sliding ``rows`` at frame ``j - 1``, at the start of interval
        ``j`` (from the last frame's terms: no residual evaluation)."""
        if self.last is None:
            raise RuntimeError("march: no terms at the last frame")  # not reachable
        done, terms = self.last
        at = np.searchsorted(done, rows)
        zeros = np.zeros(rows.size)
        return _Terms(path, j, zeros, rows, self.z[rows], self.s[rows], self.chi[rows],
                      known=terms.take(at))  # fmt: skip


#: ``(delta, delta rate, base angle, its rate)`` of rows at a path parameter: the centre's
#: deviation from ``(1, R)`` in the base frame and its rate (``L_w`` per unit path
#: parameter), the base angle and its rate (rad), mirrored for the rows on the right.
_Relative = tuple[tuple[Array, Array], tuple[Array, Array], Array, Array]


class _Path:
    """The candidates' disks relative to the base along the linearly interpolated poses."""

    def __init__(self, base: Array, centre: Array, radius: Array) -> None:
        self.base, self.centre, self.radius = base, centre, radius
        self.side = np.ones(len(centre))

    def at(self, j: int | NDArray[np.intp], w: Array, rows: NDArray[np.intp]) -> _Relative:
        """At path parameter ``j - 1 + w`` (``w`` in [0, 1] per row; ``j`` one frame, or
        one per row): the centre deviation ``delta`` from ``(1, R)`` and its rate, the
        base angle and its rate, mirrored."""
        b0 = self.base[np.asarray(j) - 1]
        db = self.base[j] - b0
        x, y, th = (b0[..., i] + w * db[..., i] for i in range(3))
        dx, dy, dth = db[..., 0], db[..., 1], db[..., 2]
        c = self.centre[rows]
        vx, vy = c[:, 0] - x, c[:, 1] - y
        cos, sin = np.cos(th), np.sin(th)
        cx, cy = cos * vx + sin * vy, -sin * vx + cos * vy
        dcx = -(cos * dx + sin * dy) + dth * cy
        dcy = -(-sin * dx + cos * dy) - dth * cx
        side = self.side[rows]
        r = self.radius[rows]
        delta = (cx - 1.0, side * cy - r)
        return delta, (dcx, side * dcy), side * th, side * dth

    def gap(self, j: int | NDArray[np.intp], w: Array, rows: NDArray[np.intp]) -> Array:
        """Clearance of the undeformed whisker from each row's disk at ``j - 1 + w``
        (negative where they overlap)."""
        (dx, dy), _, _, _ = self.at(j, w, rows)
        r = self.radius[rows]
        cx, cy = dx + 1.0, dy + r
        gap: Array = np.hypot(cx - np.clip(cx, 0.0, 1.0), cy) - r
        return gap


def march(
    base: ArrayLike, centre: ArrayLike, radius: ArrayLike, mu: ArrayLike
) -> MarchResult:
    """March ``k`` candidate disks along the base poses of one whisker.

    Parameters
    ----------
    base : array_like, shape (n, 3)
        Base poses ``(x, y, angle)`` at the frames, lengths in ``L_w``, rad; the pose
        moves linearly between consecutive frames.
    centre : array_like, shape (k, 2)
        Disk centres, world frame, ``L_w``.
    radius, mu : array_like, shape (k,) or scalar
        Disk radii (``L_w``, ``> 0``) and friction coefficients (``>= 0``).

    Returns
    -------
    MarchResult

    Examples
    --------
    >>> import numpy as np
    >>> angles = np.linspace(0.0, 0.3, 31)
    >>> base = np.stack([0 * angles, 0 * angles, angles], axis=1)
    >>> res = march(base, [[0.6, 0.12]], 0.05, 0.2)
    >>> bool(res.m[0, -1] > 0), int(res.flag[0])
    (True, 0)
    """
    b = np.asarray(base, dtype=float)
    c = np.asarray(centre, dtype=float)
    if b.ndim != 2 or b.shape[1] != 3 or len(b) < 1 or not np.isfinite(b).all():
        raise TactileInputError(f"base: must be finite with shape (n >= 1, 3), got {b.shape}")
    if c.ndim != 2 or c.shape[1] != 2 or not np.isfinite(c).all():
        raise TactileInputError(f"centre: must be finite with shape (k, 2), got {c.shape}")
    k = len(c)
    r = np.broadcast_to(np.asarray(radius, dtype=float), (k,)).copy()
    mu_a = np.broadcast_to(np.asarray(mu, dtype=float), (k,)).copy()
    if not (np.isfinite(r).all() and (r > 0).all()):
        raise TactileInputError(f"radius: must be finite and > 0, got {r.min() if k else r}")
    if not (np.isfinite(mu_a).all() and (mu_a >= 0).all()):
        raise TactileInputError(f"mu: must be finite and >= 0, got {mu_a.min() if k else mu_a}")
    n = len(b)
    out = np.zeros((3, k, n))
    phase = np.zeros((k, n), dtype=np.int64)
    flag = np.zeros(k, dtype=np.int64)
    flagged_at = np.full(k, n, dtype=np.int64)
    path = _Path(b, c, r)
    st = _State(np.zeros(k, dtype=np.int64), np.zeros(k), np.zeros(k), np.zeros(k),
                np.zeros(k), np.ones(k))  # fmt: skip
    every = np.arange(k)
    if n > 1:
        _flag(st, flag, flagged_at, every[path.gap(1, np.zeros(k), every) < 0], 4, 0)
    st.earlier, st.steady = (np.zeros(k), np.zeros(k), np.zeros(k)), np.zeros(k, dtype=bool)
    st.tip_fold = np.zeros(k)
    j, size, wait = 1, BLOCK, 0
    while j < n:
        took = 0 if wait else _block(path, st, mu_a, j, min(size, n - j), out, phase)
        if took:
            j += took
            size = min(2 * size, MAX_BLOCK) if took == size else BLOCK
            continue
        # Frame by frame through what ends a block, and a few frames past it.
        wait = COOLDOWN if not wait else wait - 1
        size = BLOCK
        was = (st.z.copy(), st.s.copy(), st.chi.copy(), st.phase.copy(), st.direction.copy())
        _advance(path, st, mu_a, j, flag, flagged_at)
        phase[:, j] = st.phase
        live = np.flatnonzero(_loaded(st))
        if live.size:
            terms = _Terms(path, j, np.ones(live.size), live, st.z[live], st.s[live],
                           st.chi[live])  # fmt: skip
            st.last = (live, terms)
            out[:, live, j] = _loads(path, st, live, terms)
        st.steady = ((was[3] == _SLIDE) & (st.phase == _SLIDE) & (was[4] == st.direction)) | (
            (was[3] == _STICK) & (st.phase == _STICK))
        st.earlier = (was[0], was[1], was[2])
        j += 1
    dead = np.arange(n)[None, :] >= flagged_at[:, None]
    out[:, dead] = np.nan
    phase[dead] = _DEAD
    return MarchResult(out[0], out[1], out[2], phase, flag, flagged_at)


#: Frames a block of steady frames starts with (:func:`_block`), and the most it grows
#: to (doubling while whole blocks hold).
BLOCK, MAX_BLOCK = 8, 128
#: Frames stepped one by one after a block could not start, before the next try.
COOLDOWN = 3


def _block(path: _Path, st: _State, mu: Array, j: int, size: int, out: Array,
           phase: NDArray[np.int64]) -> int:  # fmt: skip
    """Frames ``j, j + 1, ...`` (at most ``size``) solved at once while every row is free,
    sliding steadily or sticking steadily; returns how many were taken (0: step frame by
    frame).

    Within a slide the state at a pose depends on the pose alone, and within a stick on
    the pose and the stick's anchor: the frames of a run are independent solves, one
    vectorised Newton over every (row, frame) pair, from the secant through the two
    frames before. A frame is taken while, for every row, the frame-by-frame rules would
    keep it as it is: a free row's undeformed whisker clears its disk; a solve converged
    with a load, inside the whisker, short of the lock; a slide stays on the same side of
    a fold and its slip agrees with its friction at both ends of the interval; a stick's
    force stays well inside the cone (as :func:`_stick_interval`'s single step). The
    first frame where one does not ends the block there.
    """
    slide = np.flatnonzero(st.phase == _SLIDE)
    stick = np.flatnonzero(st.phase == _STICK)
    free = np.flatnonzero(st.phase == _FREE)
    live = np.concatenate([slide, stick])
    if size < 2 or not st.steady[live].all() or np.any(st.phase == _TIP):
        return 0
    frames = j + np.arange(size)
    if free.size:  # no onset inside the block
        f_rows, f_frames = np.repeat(free, size), np.tile(frames, free.size)
        overlap = (path.gap(f_frames, np.ones(f_rows.size), f_rows) < 0).reshape(free.size, size)
        if overlap.any():
            size = int(np.argmax(overlap.any(axis=0)))
            frames = frames[:size]
        if size < 2:
            return 0
    if not live.size:  # every row free (or flagged) throughout: nothing to solve
        phase[:, j : j + size] = st.phase[:, None]
        return size
    good = np.ones(size, dtype=bool)
    runs = []
    for rows_of, solve in ((slide, _slide_run), (stick, _stick_run)):
        if rows_of.size:
            run = solve(path, st, mu, j, frames, rows_of)
            good &= run[-1]
            runs.append((rows_of, run))
    take = size if good.all() else int(np.argmin(good))
    if not take:
        return 0
    earlier = (st.z.copy(), st.s.copy(), st.chi.copy())
    terms = []
    for rows_of, (z, s, chi, t, _) in runs:
        m = rows_of.size
        at = np.arange(m) * size
        last, before_last = at + take - 1, at + take - 2
        if take > 1:  # else the frame before the block is the one before
            for arr, val in zip(earlier, (z, s, chi), strict=True):
                arr[rows_of] = val[before_last]
        st.z[rows_of], st.s[rows_of], st.chi[rows_of] = z[last], s[last], chi[last]
        terms.append((rows_of, t.take(last)))
        sel = (at[:, None] + np.arange(take)[None, :]).ravel()
        rows = np.repeat(rows_of, take)
        jj = np.tile(frames[:take], m)
        out[:, rows, jj] = _loads_of(path, rows, z[sel], chi[sel], _Terms(
            path, jj, np.ones(sel.size), rows, z[sel], s[sel], chi[sel], known=t.take(sel)))
    st.earlier = earlier
    order = np.argsort(live)
    live_sorted = live[order]
    known = _concat_terms([t for _, t in terms], order)
    st.last = (live_sorted, _Terms(path, j + take - 1, np.ones(live.size), live_sorted,
                                   st.z[live_sorted], st.s[live_sorted], st.chi[live_sorted],
                                   known=known))  # fmt: skip
    phase[:, j : j + take] = st.phase[:, None]
    return take


def _concat_terms(parts: list[Any], order: NDArray[np.intp]) -> Any:
    """Tangent terms of several row groups as one, rows taken in ``order``."""
    first = parts[0]
    fields: list[Any] = []
    for i, v in enumerate(first):
        if isinstance(v, tuple):
            fields.append(tuple(np.concatenate([p[i][c] for p in parts])[order]
                                for c in range(len(v))))
        else:
            fields.append(np.concatenate([p[i] for p in parts])[order])
    return type(first)(*fields)


#: A run's solution over a block: ``(z, s_c, chi_c, terms, frames it holds)``; the
#: arrays row-major over (row, frame), the last of shape (frames,).
_Run = tuple[Array, Array, Array, "_Terms", Mask]


def _extrapolated(st: _State, rows: NDArray[np.intp],
                  size: int) -> tuple[NDArray[np.intp], Array, Array, Array]:  # fmt: skip
    """Each (row, frame) pair's row, and the secant's ``(z, s_c, chi_c)`` there."""
    pairs = np.repeat(rows, size)
    ahead = np.tile(np.arange(1, size + 1, dtype=float), rows.size)
    z, s, chi = (a[pairs] + ahead * (a[pairs] - e[pairs])
                 for a, e in zip((st.z, st.s, st.chi), st.earlier, strict=True))  # fmt: skip
    return pairs, z, s, chi


def _slide_run(path: _Path, st: _State, mu: Array, j: int, frames: NDArray[np.intp],
               slide: NDArray[np.intp]) -> _Run:  # fmt: skip
    """The slide of ``slide`` rows at ``frames``, and which frames hold for all of them."""
    size, m = frames.size, slide.size
    rows, z0, s0, _ = _extrapolated(st, slide, size)
    jj = np.tile(frames, m)
    chi, d = st.chi[rows], st.direction[rows]
    (z, s, _, ok), t = _slide_newton(path, jj, np.ones(rows.size), rows, z0, s0, chi)
    fold = t.fold_sign()
    first = st.before(path, j, slide)
    # Each frame's state at the start of its interval: the frame before's (the first
    # frame's is the state the rows hold).
    prev = np.arange(rows.size) - 1
    start = np.arange(rows.size) % size == 0
    prev[start] = 0
    kt = _Terms(path, jj, np.zeros(rows.size), rows, z[prev], s[prev], chi,
                known=t.take(prev))  # fmt: skip
    rate_before = kt.slip_rate()
    rate_before[start] = first.slip_rate()
    fold_before = fold[prev]
    fold_before[start] = first.fold_sign()
    friction = mu[rows] > 0
    good = ok & (z > 0) & (s >= 0) & (s <= 1) & (np.abs(z) <= np.arcsinh(LOCK))
    good &= fold == fold_before
    good &= ~friction | ((d * rate_before > 0) & (d * t.slip_rate() > 0))
    return z, s, chi, t, good.reshape(m, size).all(axis=0)


def _stick_run(path: _Path, st: _State, mu: Array, j: int, frames: NDArray[np.intp],
               stick: NDArray[np.intp]) -> _Run:  # fmt: skip
    """The stick of ``stick`` rows at ``frames`` (each at its anchor), and which frames
    hold for all of them."""
    size, m = frames.size, stick.size
    rows, z0, s0, c0 = _extrapolated(st, stick, size)
    jj = np.tile(frames, m)
    z, s, chi, ok = _stick_solve(path, jj, np.ones(rows.size), rows, z0, s0, c0, st.xi[rows])
    t = _Terms(path, jj, np.ones(rows.size), rows, z, s, chi)
    prev = np.arange(rows.size) - 1
    start = np.arange(rows.size) % size == 0
    prev[start] = 0
    chi_before = chi[prev]
    chi_before[start] = st.chi[stick]
    good = ok & (z > 0) & (s >= 0) & (s <= 1) & (np.abs(z) <= np.arcsinh(LOCK))
    good &= _inside(chi, chi_before, mu[rows])
    return z, s, chi, t, good.reshape(m, size).all(axis=0)


def _inside(chi: Array, before: Array, mu: Array) -> Mask:
    """Whether a stick's ``chi_c`` stays inside the friction cone over an interval it
    crossed from ``before`` to ``chi``: inside at the end by more than it moved (so also
    throughout, unless it turned within the interval), and moved by less than a quarter
    of the cone's width (a solve that jumps that far may have left the stick's branch)."""
    lo, hi = friction_chi_array(mu), friction_chi_array(-mu)
    moved = np.abs(chi - before)
    inside: Mask = (np.minimum(chi - lo, hi - chi) > moved) & (moved < 0.25 * (hi - lo))
    return inside


def _flag(st: _State, flag: NDArray[np.int64], at: NDArray[np.int64],
          rows: NDArray[np.intp], code: int, j: int) -> None:  # fmt: skip
    """Flag ``rows`` (the first reason given stands) from frame ``j`` on."""
    fresh = rows[flag[rows] == 0]
    flag[fresh], at[fresh] = code, j
    st.phase[rows] = _DEAD


#: The contact core's lock limit (:class:`tactile.mechanics.quasistatic.ContactProblem`'s
#: default ``force_limit``, ``EI/L^2``), applied here in ``EI/L_w^2``: beyond it, flagged.
LOCK = 1e6


def _advance(path: _Path, st: _State, mu: Array, j: int, flag: NDArray[np.int64],
             at: NDArray[np.int64]) -> None:  # fmt: skip
    """Carry every row from frame ``j - 1`` to frame ``j``."""
    free = np.flatnonzero(st.phase == _FREE)
    slide = np.flatnonzero(st.phase == _SLIDE)
    stick = np.flatnonzero(st.phase == _STICK)
    tip = np.flatnonzero(st.phase == _TIP)
    if free.size:
        onset = free[path.gap(j, np.ones(free.size), free) < 0]
        if onset.size:
            _touch(path, st, mu, j, onset, flag, at)
    if slide.size:
        _slide_interval(path, st, mu, j, slide, flag, at)
    if stick.size:
        _stick_interval(path, st, mu, j, stick, np.zeros(stick.size), flag, at)
    if tip.size:
        _tip_interval(path, st, mu, j, tip, flag, at)
    tangent = np.flatnonzero((st.phase == _SLIDE) | (st.phase == _STICK))
    passed = tangent[st.s[tangent] > 1.0]
    if passed.size:  # pull-off inside the interval: the tip on the disk at j
        _pull_off(path, st, mu, j, passed, flag, at)
    _flag(st, flag, at, tangent[st.s[tangent] < 0.0], 3, j)
    live = np.flatnonzero(_loaded(st))
    _flag(st, flag, at, live[np.abs(st.z[live]) > np.arcsinh(LOCK)], 2, j)


def _loaded(st: _State) -> Mask:
    """The rows in contact (sliding, sticking, or the tip on the disk)."""
    loaded: Mask = (st.phase == _SLIDE) | (st.phase == _STICK) | (st.phase == _TIP)
    return loaded


class _TipTerms:
    """The tip-contact residual of rows at frame ``j`` (:class:`tactile.mechanics.contact.
    Tip`, vectorised): the tip on the disk, and ``T = mu N`` along it."""

    def __init__(self, path: _Path, j: int, rows: NDArray[np.intp], z: Array, chi: Array,
                 mu: Array) -> None:  # fmt: skip
        ones = np.ones(rows.size)
        (d0, d1), _, theta_b, _ = path.at(j, ones, rows)
        r = path.radius[rows]
        self.z, self.chi, self.mu = z, chi, mu
        with np.errstate(all="ignore"):
            P: Array = np.sinh(z)
            zeros = np.zeros(rows.size)
            self.t = tangent_terms(P, ones, chi, zeros, (zeros, zeros))
            t = self.t
            dx, dy = t.chord[0] - 1.0 - d0, t.chord[1] - r - d1
            self.dist = np.hypot(dx, dy)
            self.n = (dx / self.dist, dy / self.dist)
            gamma = t.theta - chi
            self.f = (-np.cos(gamma), -np.sin(gamma))
        nx, ny = self.n
        fx, fy = self.f
        self.residual = (self.dist - r, (-ny * fx + nx * fy) - mu * (nx * fx + ny * fy))
        self.r, self.theta_b = r, theta_b

    @property
    def size(self) -> Array:
        out: Array = np.maximum(np.abs(self.residual[0]), np.abs(self.residual[1]))
        return out

    def disk_angle(self) -> Array:
        """The world angle of the disk's tangent at the contact (rad, mirrored)."""
        out: Array = np.arctan2(self.n[0], -self.n[1]) + self.theta_b
        return out

    def penetration(self) -> Array:
        """``t_tip . n_disk`` (``> 0``: the whisker would cut into the disk)."""
        out: Array = np.cos(self.t.theta) * self.n[0] + np.sin(self.t.theta) * self.n[1]
        return out

    def push(self) -> Array:
        """``n_disk . f`` (``> 0``: the disk pushes)."""
        out: Array = self.n[0] * self.f[0] + self.n[1] * self.f[1]
        return out

    def jacobian(self, path: _Path, j: int, rows: NDArray[np.intp]) -> Array:
        """The residual's Jacobian in ``(z, chi_c)``, shape (rows, 2, 2): ``z`` analytic,
        ``chi_c`` by a forward difference (as :meth:`Tip.residual`)."""
        t, (nx, ny), (fx, fy) = self.t, self.n, self.f
        cz = np.cosh(self.z)
        h = 1e-7 * (1.0 + np.abs(self.chi))
        th = _TipTerms(path, j, rows, self.z, self.chi + h, self.mu).t
        columns = (((t.d_dP[0] * cz, t.d_dP[1] * cz), t.dtheta_dP * cz, 0.0),
                   (((th.chord[0] - t.chord[0]) / h, (th.chord[1] - t.chord[1]) / h),
                    (th.theta - t.theta) / h, 1.0))  # fmt: skip
        jac = np.empty((rows.size, 2, 2))
        for k, ((ddx, ddy), dtheta, dchi) in enumerate(columns):
            ddist = nx * ddx + ny * ddy
            dnx, dny = (ddx - nx * ddist) / self.dist, (ddy - ny * ddist) / self.dist
            dgamma = dtheta - dchi
            dfx, dfy = -fy * dgamma, fx * dgamma
            cross = dnx * fy - dny * fx + nx * dfy - ny * dfx
            dot = dnx * fx + dny * fy + nx * dfx + ny * dfy
            jac[:, 0, k] = ddist
            jac[:, 1, k] = cross - self.mu * dot
        return jac


def _tip_solve(path: _Path, j: int, rows: NDArray[np.intp], z: Array, chi: Array,
               mu: Array) -> tuple[Array, Array, Mask, _TipTerms]:  # fmt: skip
    """Newton on the tip residual at frame ``j`` from ``(z, chi_c)``."""
    t = _TipTerms(path, j, rows, z, chi, mu)
    for _ in range(NEWTON):
        if not np.any(t.size > TOL):
            break
        step = _newton_steps(t.jacobian(path, j, rows), np.stack(t.residual, axis=1))
        z, chi = z + step[:, 0], chi + step[:, 1]
        t = _TipTerms(path, j, rows, z, chi, mu)
    res = t.size
    return z, chi, np.isfinite(res) & (res <= TOL), t


def _pull_off(path: _Path, st: _State, mu: Array, j: int, rows: NDArray[np.intp],
              flag: NDArray[np.int64], at: NDArray[np.int64]) -> None:  # fmt: skip
    """Rows whose contact passed the tip inside the interval ending at ``j``: the tip
    slides on the disk (``T = +mu N`` along it, the sweep's tip phase), solved at ``j``
    from the tangent state (the tip slide's state depends on the pose alone)."""
    z, chi, ok, t = _tip_solve(path, j, rows, st.z[rows], st.chi[rows], mu[rows])
    held = ok & (z > 0.0) & (t.penetration() <= 0.0) & (t.push() > 0.0)
    st.phase[rows[held]] = _TIP
    st.z[rows[held]], st.chi[rows[held]], st.s[rows[held]] = z[held], chi[held], 1.0
    st.xi[rows[held]] = t.disk_angle()[held]  # the tip's place on the disk, for its slip
    st.tip_fold[rows[held]] = _fold_sign(t, path, j, rows)[held]
    _flag(st, flag, at, rows[~held], 1, j)


def _fold_sign(t: _TipTerms, path: _Path, j: int, rows: NDArray[np.intp]) -> Array:
    out: Array = np.sign(np.linalg.det(t.jacobian(path, j, rows)))
    return out


def _tip_interval(path: _Path, st: _State, mu: Array, j: int, rows: NDArray[np.intp],
                  flag: NDArray[np.int64], at: NDArray[np.int64]) -> None:  # fmt: skip
    """Rows with the tip on the disk from ``j - 1`` to ``j``: on, or released (the load
    fell to zero, or the tip slipped off with the whisker clear of the disk); flagged
    where the tip would stick (its slip along the disk reversing, with friction), cut
    into the disk, or pull."""
    z, chi, ok, t = _tip_solve(path, j, rows, st.z[rows], st.chi[rows], mu[rows])
    with np.errstate(all="ignore"):
        fold = _fold_sign(t, path, j, rows)
    ok &= fold == st.tip_fold[rows]  # past the fold: the tip slipped off (below)
    angle = t.disk_angle()
    released = ok & (z <= 0.0)
    st.phase[rows[released]] = _FREE
    slipping = (mu[rows] == 0.0) | (angle < st.xi[rows])  # outward: the angle falls
    held = ok & ~released & slipping & (t.penetration() <= 0.0) & (t.push() > 0.0)
    st.z[rows[held]], st.chi[rows[held]], st.xi[rows[held]] = z[held], chi[held], angle[held]
    lost = ~ok
    _release_or_flag(path, st, j, rows[lost], flag, at)
    _flag(st, flag, at, rows[~held & ~released & ~lost], 1, j)


class _Terms:
    """The tangent-contact terms of rows at a path parameter, and what follows from them."""

    def __init__(self, path: _Path, j: int | NDArray[np.intp], w: Array, rows: NDArray[np.intp],
                 z: Array, s: Array, chi: Array, known: Any = None) -> None:  # fmt: skip
        self.delta, self.rate, self.theta_b, self.theta_rate = path.at(j, w, rows)
        self.r = path.radius[rows]
        self.z, self.s, self.chi = z, s, chi
        if known is not None:  # the terms at this very state (the same pose), reused
            self.t = known
            return
        with np.errstate(all="ignore"):
            P: Array = np.sinh(z)
            self.t = tangent_terms(P, s, chi, self.r, self.delta)

    def take(self, sel: NDArray[np.intp]) -> Any:
        """The tangent terms of the rows ``sel`` (positions in this object's rows)."""
        t = self.t
        return type(t)(*(tuple(f[sel] for f in v) if isinstance(v, tuple) else v[sel]
                         for v in t))  # fmt: skip

    @property
    def residual(self) -> Array:
        r0, r1 = self.t.residual
        out: Array = np.maximum(np.abs(r0), np.abs(r1))
        return out

    def slide_matrix(self) -> tuple[Array, Array, Array, Array]:
        """The slide residual's Jacobian in ``(z, s_c)``, row-major."""
        cz = np.cosh(self.z)
        return self.t.d_dP[0] * cz, self.t.d_ds[0], self.t.d_dP[1] * cz, self.t.d_ds[1]

    def xi(self) -> Array:
        """The slip coordinate ``s_c - R theta_c`` (``theta_c`` the world tangent angle)."""
        out: Array = self.s - self.r * (self.theta_b + self.t.theta)
        return out

    def slip_rate(self) -> Array:
        """``d xi / d tau`` along the slide branch through this state."""
        a, b, c, d = self.slide_matrix()
        with np.errstate(all="ignore"):
            det = a * d - b * c
            dz = (d * self.rate[0] - b * self.rate[1]) / det
            ds = (-c * self.rate[0] + a * self.rate[1]) / det
            cz = np.cosh(self.z)
            t = self.t
            out: Array = ds - self.r * (self.theta_rate + t.dtheta_dP * cz * dz
                                        + t.dtheta_ds * ds)  # fmt: skip
        return out

    def fold_sign(self) -> Array:
        """The sign of the slide Jacobian's determinant (it changes across a fold)."""
        a, b, c, d = self.slide_matrix()
        out: Array = np.sign(a * d - b * c)
        return out


#: A solve's outcome: ``(z, s_c, chi_c, converged)`` per row.
_Solved = tuple[Array, Array, Array, Mask]


def _slide_solve(path: _Path, j: int, w: Array, rows: NDArray[np.intp], z: Array, s: Array,
                 chi: Array) -> _Solved:  # fmt: skip
    """Newton on the slide residual at ``j - 1 + w`` from ``(z, s)``."""
    return _slide_newton(path, j, w, rows, z, s, chi)[0]


def _slide_newton(path: _Path, j: int | NDArray[np.intp], w: Array, rows: NDArray[np.intp],
                  z: Array, s: Array, chi: Array) -> tuple[_Solved, _Terms]:  # fmt: skip
    """:func:`_slide_solve`, and the terms at the rows' last iterate (at the solution
    where it converged)."""
    t = _Terms(path, j, w, rows, z, s, chi)
    for _ in range(NEWTON):
        if not np.any(t.residual > TOL):
            break
        a, b, c, d = t.slide_matrix()
        r0, r1 = t.t.residual
        with np.errstate(all="ignore"):
            det = a * d - b * c
            z = z - (d * r0 - b * r1) / det
            s = s - (-c * r0 + a * r1) / det
        t = _Terms(path, j, w, rows, z, s, chi)
    res = t.residual
    ok = np.isfinite(res) & (res <= TOL)
    return (z, s, chi, ok), t


def _stick_solve(path: _Path, j: int | NDArray[np.intp], w: Array, rows: NDArray[np.intp],
                 z: Array, s: Array, chi: Array, xi: Array) -> _Solved:  # fmt: skip
    """Newton on the stick residual (the slide's, and ``xi`` held) in ``(z, s_c, chi_c)``,
    its ``chi_c`` column by a forward difference (as :class:`~tactile.mechanics.contact.
    Stick` does)."""
    res = np.full(rows.size, np.inf)
    for _ in range(NEWTON):
        t = _Terms(path, j, w, rows, z, s, chi)
        r0, r1 = t.t.residual
        r2 = t.xi() - xi
        res = np.maximum(t.residual, np.abs(r2))
        if not np.any(res > TOL):
            break
        step = _newton_steps(_stick_jacobian(path, j, w, rows, t), np.stack([r0, r1, r2], axis=1))
        with np.errstate(all="ignore"):  # at most STICK_STEP in z or chi_c, a tenth in s_c
            big = np.max(np.abs(step) / np.array([1.0, 0.1, 1.0]), axis=1) / STICK_STEP
            step /= np.maximum(big, 1.0)[:, None]
        z, s, chi = z + step[:, 0], s + step[:, 1], chi + step[:, 2]
    ok = np.isfinite(res) & (res <= TOL)
    return z, s, chi, ok


def _newton_steps(jac: Array, residual: Array) -> Array:
    """Each row's Newton step ``-J^-1 r`` (``jac`` (rows, n, n), ``residual`` (rows, n));
    NaN for a row whose system is not finite or is singular."""
    with np.errstate(all="ignore"):
        finite = np.all(np.isfinite(jac), axis=(1, 2)) & np.all(np.isfinite(residual), axis=1)
        det = np.linalg.det(np.where(finite[:, None, None], jac, 1.0))
        good = np.asarray(finite & (np.abs(det) > 1e-300), dtype=bool)
    step = np.full(residual.shape, np.nan)
    if np.any(good):
        step[good] = np.linalg.solve(jac[good], -residual[good, :, None])[..., 0]
    return step


def _stick_jacobian(path: _Path, j: int | NDArray[np.intp], w: Array, rows: NDArray[np.intp],
                    t: _Terms) -> Array:  # fmt: skip
    """The stick residual's Jacobian in ``(z, s_c, chi_c)`` at ``t``'s state, shape
    (rows, 3, 3); the ``chi_c`` column by a forward difference."""
    z, s, chi = t.z, t.s, t.chi
    h = 1e-7 * (1.0 + np.abs(chi))
    th = _Terms(path, j, w, rows, z, s, chi + h)
    cz = np.cosh(z)
    r0, r1 = t.t.residual
    jac = np.empty((rows.size, 3, 3))
    jac[:, 0] = np.stack([t.t.d_dP[0] * cz, t.t.d_ds[0], (th.t.residual[0] - r0) / h], 1)
    jac[:, 1] = np.stack([t.t.d_dP[1] * cz, t.t.d_ds[1], (th.t.residual[1] - r1) / h], 1)
    jac[:, 2] = np.stack([-t.r * t.t.dtheta_dP * cz, 1.0 - t.r * t.t.dtheta_ds,
                          -t.r * (th.t.theta - t.t.theta) / h], 1)  # fmt: skip
    return jac


def friction_chi_array(mu_eff: Array) -> Array:
    """:func:`tactile.mechanics.contact.friction_chi` of an array."""
    out: Array = -(0.5 * np.pi + np.arctan(mu_eff))
    return out


def _beam_guess(path: _Path, j: int, w: Array, rows: NDArray[np.intp],
                chi: Array) -> tuple[Array, Array]:  # fmt: skip
    """``(z, s_c)`` of the linear cantilever pressed by the overlap at ``j - 1 + w``."""
    (dx, dy), _, _, _ = path.at(j, w, rows)
    s = np.clip(1.0 + dx, 1e-3, 1.0)
    depth = np.maximum(-dy, 1e-300)
    return np.arcsinh(3.0 * depth / (s**3 * np.abs(np.sin(chi)))), s


def _touch_point(path: _Path, j: int, rows: NDArray[np.intp]) -> Array:
    """Where in the interval ending at ``j`` the undeformed whisker first meets each
    row's disk (bisection on the clearance), as ``w``."""
    lo, hi = np.zeros(rows.size), np.ones(rows.size)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        inside = path.gap(j, mid, rows) < 0
        hi, lo = np.where(inside, mid, hi), np.where(inside, lo, mid)
    return hi


#: A solve at ``j - 1 + w`` of rows (indices into the caller's rows) from ``(z, s, chi)``.
_Solve = Callable[[Array, NDArray[np.intp], Array, Array, Array], _Solved]


def _continued(j: int, w0: Array, start: tuple[Array, Array, Array],
               solve: _Solve) -> _Solved:  # fmt: skip
    """The state at ``j`` by continuation from ``j - 1 + w0`` (the state ``start``) in 2,
    4, ... ``2**REFINE`` substeps: each row's first depth that converges throughout."""
    k = len(w0)
    best = (np.full(k, np.nan), np.full(k, np.nan), np.full(k, np.nan))
    done = np.zeros(k, dtype=bool)
    for depth in range(1, REFINE + 1):
        m = 2**depth
        todo = np.flatnonzero(~done)
        good = np.ones(todo.size, dtype=bool)
        z, s, chi = (a[todo] for a in start)
        for i in range(1, m + 1):
            w = w0[todo] + (1.0 - w0[todo]) * (i / m)
            zn, sn, cn, ok = solve(w, todo, z, s, chi)
            good &= ok
            z, s, chi = np.where(ok, zn, z), np.where(ok, sn, s), np.where(ok, cn, chi)
        for arr, val in zip(best, (z, s, chi), strict=True):
            arr[todo[good]] = val[good]
        done[todo[good]] = True
        if done.all():
            break
    return *best, done


def _put(st: _State, rows: NDArray[np.intp], solved: _Solved) -> None:
    z, s, chi, ok = solved
    st.z[rows[ok]], st.s[rows[ok]], st.chi[rows[ok]] = z[ok], s[ok], chi[ok]


def _touch(path: _Path, st: _State, mu: Array, j: int, rows: NDArray[np.intp],
           flag: NDArray[np.int64], at: NDArray[np.int64]) -> None:  # fmt: skip
    """First touch inside the interval ending at ``j``: slide outward, solved at ``j``
    (by continuation from the touch where one Newton solve from the linear beam fails)."""
    ones = np.ones(rows.size)
    (_, dy), _, _, _ = path.at(j, ones, rows)  # unmirrored: side is still +1
    path.side[rows] = np.where(dy + path.radius[rows] >= 0.0, 1.0, -1.0)
    chi = friction_chi_array(mu[rows])
    z, s = _beam_guess(path, j, ones, rows, chi)
    z, s, chi, ok = _slide_solve(path, j, ones, rows, z, s, chi)
    if not ok.all():
        bad = rows[~ok]
        w0 = _touch_point(path, j, bad)
        # The first substep starts from the linear beam at its own overlap.
        guess = _beam_guess(path, j, w0 + (1.0 - w0) * 1e-3, bad, chi[~ok])

        def solve(w: Array, i: NDArray[np.intp], z: Array, s: Array, c: Array) -> _Solved:
            return _slide_solve(path, j, w, bad[i], z, s, c)

        zb, sb, _, okb = _continued(j, w0, (*guess, chi[~ok]), solve)
        z[~ok], s[~ok], ok[~ok] = zb, sb, okb
    st.phase[rows] = _SLIDE
    st.direction[rows] = 1.0
    _put(st, rows, (z, s, chi, ok))
    _flag(st, flag, at, rows[~ok], 2, j)
    _flag(st, flag, at, rows[ok & (s > 1.0)], 5, j)
    rows = rows[ok & (s <= 1.0)]
    # Inward where the outward slide's slip runs inward and the inward one's agrees
    # (the sweep's first phase: :func:`tactile.mechanics.quasistatic._onset`).
    rows = rows[mu[rows] > 0]
    out = _Terms(path, j, ones[: rows.size], rows, st.z[rows], st.s[rows], st.chi[rows])
    turn = rows[~(out.slip_rate() >= 0)]
    if turn.size:
        chi_in = friction_chi_array(-mu[turn])
        z, s, _, ok = _slide_solve(path, j, ones[: turn.size], turn, st.z[turn], st.s[turn],
                                   chi_in)  # fmt: skip
        rate = _Terms(path, j, ones[: turn.size], turn, z, s, chi_in).slip_rate()
        inward = ok & (rate < 0)
        st.direction[turn[inward]] = -1.0
        _put(st, turn, (z, s, chi_in, inward))


def _slide_interval(path: _Path, st: _State, mu: Array, j: int, rows: NDArray[np.intp],
                    flag: NDArray[np.int64], at: NDArray[np.int64]) -> None:  # fmt: skip
    """Sliding rows from ``j - 1`` to ``j``: a stick at the kink, or inside the interval,
    or sliding on."""
    zeros, ones = np.zeros(rows.size), np.ones(rows.size)
    d = st.direction[rows]
    friction = mu[rows] > 0
    before = st.before(path, j, rows)
    kink = friction & ~(d * before.slip_rate() > 0)
    if kink.any():
        _to_stick(st, rows[kink], before.xi()[kink])
        _stick_interval(path, st, mu, j, rows[kink], zeros[kink], flag, at)
    go = np.flatnonzero(~kink)
    if not go.size:
        return
    sub = rows[go]
    # Secant predictor from the two frames before where the row slid through both.
    steady = st.steady[sub]
    z0 = np.where(steady, 2.0 * st.z[sub] - st.earlier[0][sub], st.z[sub])
    s0 = np.where(steady, 2.0 * st.s[sub] - st.earlier[1][sub], st.s[sub])
    (z, s, chi, ok), last = _slide_newton(path, j, ones[go], sub, z0, s0, st.chi[sub])
    # No state at j and the undeformed whisker clear of the disk: released inside the
    # interval (the load fell to zero, or the contact slipped off).
    gone = ~ok & (path.gap(j, ones[go], sub) >= 0.0)
    st.phase[sub[gone]] = _FREE
    if not (ok | gone).all():
        bad = sub[~ok & ~gone]

        def solve(w: Array, i: NDArray[np.intp], z: Array, s: Array, c: Array) -> _Solved:
            return _slide_solve(path, j, w, bad[i], z, s, c)

        zb, sb, _, okb = _continued(j, zeros[: bad.size], (st.z[bad], st.s[bad], st.chi[bad]),
                                    solve)  # fmt: skip
        retried = ~ok & ~gone
        z[retried], s[retried], ok[retried] = zb, sb, okb
        last = _Terms(path, j, ones[go], sub, z, s, chi)
    after = last  # the terms at the solutions (where the rows converged)
    folded = ok & (after.fold_sign() != before.fold_sign()[go])
    _release_or_flag(path, st, j, sub[(~ok & ~gone) | folded], flag, at)
    ok &= ~folded
    released = ok & (z <= 0.0)
    st.phase[sub[released]] = _FREE
    reversed_ = ok & ~released & friction[go] & ~(d[go] * after.slip_rate() > 0)
    keep = ok & ~released & ~reversed_
    _put(st, sub, (z, s, chi, keep))
    if reversed_.any():
        _stick_inside(path, st, mu, j, sub[reversed_], flag, at)


def _stick_inside(path: _Path, st: _State, mu: Array, j: int, rows: NDArray[np.intp],
                  flag: NDArray[np.int64], at: NDArray[np.int64],
                  lo: Array | None = None) -> None:  # fmt: skip
    """Rows whose slip rate is reversed at ``j``: locate the turn by bisection along the
    slide branch between ``j - 1 + lo`` (the frame before, or the first touch) and ``j``
    (the rows' states), stick there, and carry the stick to ``j``."""
    lo = np.zeros(rows.size) if lo is None else lo.copy()
    hi = np.ones(rows.size)
    z, s, chi = st.z[rows].copy(), st.s[rows].copy(), st.chi[rows]
    d = st.direction[rows]
    ok = np.ones(rows.size, dtype=bool)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        zm, sm, _, good = _slide_solve(path, j, mid, rows, z, s, chi)
        ok &= good
        t = _Terms(path, j, mid, rows, zm, sm, chi)
        on = good & (d * t.slip_rate() > 0)
        lo, hi = np.where(on, mid, lo), np.where(on, hi, mid)
        z, s = np.where(good, zm, z), np.where(good, sm, s)
    zs, ss, _, good = _slide_solve(path, j, lo, rows, z, s, chi)
    good &= ok
    _release_or_flag(path, st, j, rows[~good], flag, at)
    rows, lo, zs, ss, chi = rows[good], lo[good], zs[good], ss[good], chi[good]
    t = _Terms(path, j, lo, rows, zs, ss, chi)
    st.z[rows], st.s[rows] = zs, ss
    unloaded = np.sinh(zs) <= UNLOADED
    st.phase[rows[unloaded]] = _FREE
    go = ~unloaded
    _to_stick(st, rows[go], t.xi()[go])
    _stick_interval(path, st, mu, j, rows[go], lo[go], flag, at)


#: A slip that comes to rest with the load below this (``EI/L^2``) releases the contact
#: (:data:`tactile.mechanics.quasistatic._UNLOADED`'s rule).
UNLOADED = 1e-9


def _release_or_flag(path: _Path, st: _State, j: int, rows: NDArray[np.intp],
                     flag: NDArray[np.int64], at: NDArray[np.int64]) -> None:  # fmt: skip
    """Rows whose contact has no state at ``j``: released where the undeformed whisker
    clears the disk there (a release or a slip-off inside the interval leaves it free, as
    the sweep does), else flagged."""
    clear = path.gap(j, np.ones(rows.size), rows) >= 0.0
    st.phase[rows[clear]] = _FREE
    _flag(st, flag, at, rows[~clear], 2, j)


def _to_stick(st: _State, rows: NDArray[np.intp], xi: Array) -> None:
    st.phase[rows] = _STICK
    st.xi[rows] = xi


def _stick_interval(path: _Path, st: _State, mu: Array, j: int, rows: NDArray[np.intp],
                    w0: Array, flag: NDArray[np.int64], at: NDArray[np.int64]) -> None:  # fmt: skip
    """Sticking rows from ``j - 1 + w0`` to ``j``: still sticking, released, or sliding
    again toward the edge of the cone their force leaves it by (followed in
    :data:`STICK_SUBSTEPS` substeps, so that the stick is not carried past the edge).

    A row whose single solve at ``j`` stays inside the cone (:func:`_inside`) sticks on
    without substeps; one whose solve converged near its start but lands outside the cone
    slides from there toward the edge it crossed, and one whose load fell to zero is
    released. Only the rest (a failed solve, a jump, a force that ends just inside an
    edge it may have crossed) take the substeps.
    """
    if not rows.size:
        return
    z, s, chi, ok = _stick_solve(path, j, np.ones(rows.size), rows, st.z[rows], st.s[rows],
                                 st.chi[rows], st.xi[rows])  # fmt: skip
    held = ok & (z > 0.0) & _inside(chi, st.chi[rows], mu[rows])
    st.z[rows[held]], st.s[rows[held]], st.chi[rows[held]] = z[held], s[held], chi[held]
    lo, hi = friction_chi_array(mu[rows]), friction_chi_array(-mu[rows])
    steady = ok & (np.abs(chi - st.chi[rows]) < 0.25 * (hi - lo))
    released = steady & ~held & (z <= 0.0)
    st.phase[rows[released]] = _FREE
    out = steady & ~released & ((chi < lo) | (chi > hi))
    if out.any():  # left the cone by one edge: the slide that way (path independent)
        _slide_from(path, st, mu, j, rows[out], w0[out], np.where(chi[out] > hi[out], -1.0, 1.0),
                    flag, at)  # fmt: skip
    rest = ~held & ~released & ~out
    rows, w0 = rows[rest], w0[rest]
    w_prev = w0.copy()
    for i in range(1, STICK_SUBSTEPS + 1):
        if not rows.size:
            return
        w = w0 + (1.0 - w0) * (i / STICK_SUBSTEPS)
        z, s, chi, ok = _stick_solve(path, j, w, rows, st.z[rows], st.s[rows], st.chi[rows],
                                     st.xi[rows])  # fmt: skip
        if not ok.all():
            bad = rows[~ok]
            wb = w_prev[~ok]

            def solve(v: Array, k: NDArray[np.intp], z: Array, s: Array, c: Array,
                      bad: NDArray[np.intp] = bad, wb: Array = wb,
                      wt: Array = w[~ok]) -> _Solved:  # fmt: skip
                # substeps of [wb, wt] mapped onto the continuation's [wb, 1]
                frac = (v - wb[k]) / np.where(1.0 - wb[k] > 0, 1.0 - wb[k], 1.0)
                return _stick_solve(path, j, wb[k] + frac * (wt[k] - wb[k]), bad[k], z, s, c,
                                    st.xi[bad[k]])  # fmt: skip

            zb, sb, cb, okb = _continued(j, wb, (st.z[bad], st.s[bad], st.chi[bad]), solve)
            z[~ok], s[~ok], chi[~ok], ok[~ok] = zb, sb, cb, okb
        lo, hi = friction_chi_array(mu[rows]), friction_chi_array(-mu[rows])
        released = ok & (z <= 0.0)
        st.phase[rows[released]] = _FREE
        leave = ~released & ((~ok) | (chi < lo) | (chi > hi))
        # A stick that fails or leaves the cone slides from its last state inside it.
        direction = np.where(ok & (chi > hi), -1.0, 1.0)
        direction = np.where(~ok, np.where(st.chi[rows] > 0.5 * (lo + hi), -1.0, 1.0),
                             direction)  # fmt: skip
        stay = ok & ~released & ~leave
        st.z[rows[stay]], st.s[rows[stay]], st.chi[rows[stay]] = z[stay], s[stay], chi[stay]
        if leave.any():
            _slide_from(path, st, mu, j, rows[leave], w_prev[leave], direction[leave], flag, at)
        rows, w_prev, w0 = rows[stay], w[stay], w0[stay]


#: Substeps in which a stick is followed across a frame interval.
STICK_SUBSTEPS = 4


def _slide_from(path: _Path, st: _State, mu: Array, j: int, rows: NDArray[np.intp],
                w0: Array, direction: Array, flag: NDArray[np.int64],
                at: NDArray[np.int64]) -> None:  # fmt: skip
    """Rows that slide (``direction``) from their stick state at ``j - 1 + w0`` on: the
    slide at ``j`` (path independent), by continuation where one solve fails."""
    chi = friction_chi_array(direction * mu[rows])
    ones = np.ones(rows.size)
    z, s, _, ok = _slide_solve(path, j, ones, rows, st.z[rows], st.s[rows], chi)
    if not ok.all():
        bad = rows[~ok]

        def solve(w: Array, k: NDArray[np.intp], z: Array, s: Array, c: Array) -> _Solved:
            return _slide_solve(path, j, w, bad[k], z, s, c)

        zb, sb, _, okb = _continued(j, w0[~ok], (st.z[bad], st.s[bad], chi[~ok]), solve)
        z[~ok], s[~ok], ok[~ok] = zb, sb, okb
    st.phase[rows] = _SLIDE
    st.direction[rows] = direction
    _put(st, rows, (z, s, chi, ok))
    released = ok & (z <= 0.0)
    st.phase[rows[released]] = _FREE
    _release_or_flag(path, st, j, rows[~ok], flag, at)


def _loads(path: _Path, st: _State, rows: NDArray[np.intp], t: _Terms) -> Array:
    """``(fx, fy, m)`` in the base frame of ``rows`` from their terms ``t``, shape
    (3, rows)."""
    return _loads_of(path, rows, st.z[rows], st.chi[rows], t)


def _loads_of(path: _Path, rows: NDArray[np.intp], z: Array, chi: Array, t: _Terms) -> Array:
    """``(fx, fy, m)`` in the base frame at states ``(z, chi)`` with terms ``t``."""
    P = np.sinh(z)
    gamma = t.t.theta - chi
    side = path.side[rows]
    return np.stack([-P * np.cos(gamma), -side * P * np.sin(gamma), side * t.t.moment])
