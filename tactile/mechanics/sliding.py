"""Batched sliding contacts of a tapered or curved whisker: many configurations at once.

The closed-form batch (:mod:`tactile.mechanics.batch`) serves the uniform, straight
whisker. For a whisker with a :class:`tactile.mechanics.profile.Profile` the lookup
tables need the same thing: the monotonic sliding state of many configurations at many
controls. :func:`solve_sliding` marches every configuration along its own controls at
once, with vectorised Newton on a shooting residual, warm started by quadratic
extrapolation in the control. A linear taper is integrated in its log-radius
(:mod:`tactile.mechanics.conical`), any other profile by Gauss-Legendre collocation
(:mod:`tactile.mechanics.collocation`).

Formulation (nondimensional: ``EI_0 = 1``, lengths in units of the whisker length
``L_w``, as :mod:`tactile.mechanics.multicontact`). The base is clamped at the origin with
tangent angle 0 (the base frame). One disk of centre ``c`` and radius ``R`` lies on the
whisker's left. While the contact slides, the unknowns are the normal force ``N``, the
contact arc length ``s_c`` and the tangent angle there ``theta_c``. They fix the contact
point ``r_c = c - R nu`` (``nu = (-sin theta_c, cos theta_c)``) and the force of the disk
on the whisker, ``F = N (-nu + f t)``, with the friction ratio ``f = +mu`` while the
contact slides toward the tip (its slip coordinate :func:`slip_coordinate` grows) and
``f = -mu`` toward the base. While it sticks, ``f`` replaces ``s_c`` as an unknown and
``s_c`` follows from the slip coordinate it sticks at. Beyond the contact the whisker is
unloaded, so the moment vanishes there; from ``(r_c, theta_c, m = 0)`` at ``s_c`` the
elastica carrying ``F`` is integrated back to the base, and the residual is the base's
mismatch ``(x(0), y(0), theta(0))``. The base loads are ``F`` (the force the whisker
exerts on its base) and the moment ``M = m(0)``.

The Jacobian is taken by forward differences, each trial state and its three
perturbations in one batched integration (so they share the collocation steps and differ
smoothly). Natural-parameter marching cannot pass a fold, so states after slip-off (or
after the contact reached the tip: pull-off) are flagged, never returned as converged:
their status is that of :data:`tactile.mechanics.batch.BATCH_STATUS`.

Friction modes follow the rules of :mod:`tactile.mechanics.multicontact`. On the first
step from first touch each configuration tries sliding toward the tip; if its slip then
runs the other way, sticking at the first-touch slip coordinate; if that has no
equilibrium near or needs more than ``mu N``, sliding toward the base. On every later
step a state whose mode does not hold (its slip turned against its friction) ends its
branch: status 3. With ``fixed`` one law ``T = mu N`` is kept throughout, unchecked
(docs/mechanics.md, "Curved whiskers in the tables").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, cast

import numpy as np
from numpy.typing import NDArray

from tactile.mechanics import conical
from tactile.mechanics.collocation import integrate
from tactile.mechanics.continuation import extrapolate
from tactile.mechanics.profile import Profile

__all__ = ["SlidingResult", "solve_sliding", "refine", "slip_coordinate", "TOL"]

Array = NDArray[np.float64]
Index = NDArray[np.intp]
Mask = NDArray[np.bool_]

#: Residual tolerance (max norm, units of ``L_w`` and rad).
TOL = 1e-11
_FD = 1e-7
#: Members per batched collocation (their steps are shared).
_CHUNK = 256
_MAX_NEWTON = 8
#: Halvings of a failed control step before a configuration counts as past its fold:
#: one loses 0.8% of the states next to folds against four, at 1/8 of the cost (the
#: lost nodes are NaN, never wrong; docs/mechanics.md).
_MAX_HALVINGS = 1
#: Halvings of a failed first step from the unloaded onset, whose guess is the onset
#: itself: a large disk near the tip loads its contact so fast that a table's first
#: step of 0.04 fails from there, and one halving left its whole branch NaN (docs/
#: mechanics.md). Only the rows that fail retry, once per branch.
_FIRST_HALVINGS = 4
#: A converged state whose unknowns moved farther than this from the extrapolation
#: (relative to ``1 + |u|``) jumped to another branch: treated as not converged.
_JUMP = 0.2


@dataclass(frozen=True)
class SlidingResult:
    """Sliding states of ``n`` configurations at ``k`` controls each (units of ``L_w``).

    All arrays have shape ``(n, k)``; entries whose ``status`` is not 0 are NaN.

    Attributes
    ----------
    Fx, Fy, M : ndarray
        Base loads in the base frame: force of the whisker on its base (``EI_0/L_w^2``)
        and moment about the base point (``EI_0/L_w``, counter-clockwise positive).
    normal_force : ndarray
        ``N >= 0`` (``EI_0/L_w^2``).
    friction : ndarray
        The friction ratio ``f = T/N`` in ``[-mu, mu]`` (``+-mu`` while sliding).
    contact_arc_length, contact_angle : ndarray
        ``s_c`` (``L_w``) and the tangent angle there (rad, base frame).
    residual : ndarray
        Final max-norm residual of each solve.
    status : ndarray of int
        Keys into :data:`tactile.mechanics.batch.BATCH_STATUS`.
    """

    Fx: Array
    Fy: Array
    M: Array
    normal_force: Array
    friction: Array
    contact_arc_length: Array
    contact_angle: Array
    residual: Array
    status: NDArray[np.int64]


def _normal(theta: Array) -> tuple[Array, Array]:
    return -np.sin(theta), np.cos(theta)


class _Law(NamedTuple):
    """The friction law of each member of a batch (shapes (B,)).

    ``mode`` is ``+1`` or ``-1`` while sliding (``T = mode mu N``: the slip coordinate
    grows, or shrinks) and ``0`` while sticking at the slip coordinate ``xi0``
    (``s_c = xi0 + R (theta_c - turn)``, the friction ratio ``f = T/N`` unknown);
    ``turn`` is the disk's orientation in the base frame at the control solved for
    (:func:`slip_coordinate`).
    """

    mode: NDArray[np.int64]
    mu: Array
    xi0: Array
    turn: Array

    def take(self, idx: Index) -> _Law:
        return _Law(self.mode[idx], self.mu[idx], self.xi0[idx], self.turn[idx])


def slip_coordinate(s_c: Array, theta_c: Array, radius: Array, turn: Array | float) -> Array:
    """The slip coordinate ``xi = s_c - R (theta_c - turn)`` of contacts at arc lengths
    ``s_c`` with tangent angles ``theta_c`` (base frame) against disks of ``radius`` turned
    by ``turn`` in the base frame: ``theta_c - turn`` is the contact's angle on the disk,
    so ``xi`` changes only while the contact slides (:mod:`tactile.mechanics.
    multicontact`'s, in the world). Arrays broadcast."""
    return s_c - radius * (theta_c - turn)


def _physical(v: Array, law: _Law, radius: Array) -> tuple[Array, Array]:
    """The states ``u = (N, s_c, theta_c)`` (3, B) and friction ratios ``f = T/N`` (B,)
    of unknowns ``v``: ``(N, s_c, theta_c)`` while sliding, ``(N, f, theta_c)`` while
    sticking."""
    stick = law.mode == 0
    s_c = np.where(stick, law.xi0 + radius * (v[2] - law.turn), v[1])
    f = np.where(stick, v[1], law.mode * law.mu)
    return np.stack([v[0], s_c, v[2]]), f


def _unknowns(x: Array, law: _Law) -> Array:
    """The Newton unknowns of states ``x = (N, s_c, theta_c, f)`` (4, B) under ``law``."""
    return np.stack([x[0], np.where(law.mode == 0, x[3], x[1]), x[2]])


def _force(u: Array, f: Array) -> Array:
    """``F = N (-nu + f t)`` of states ``u = (N, s_c, theta_c)`` (3, B) with friction
    ratios ``f``: shape (2, B)."""
    n, _, th = u
    c, s = np.cos(th), np.sin(th)
    return np.stack([n * (s + f * c), n * (-c + f * s)])


def _shoot(v: Array, centre: Array, radius: Array, law: _Law, profile: Profile) -> Array:
    """The base state ``(x, y, theta, m)`` (4, B) reached from the contact by integrating
    back to ``s = 0``, for unknowns ``v`` (3, B) under ``law``; NaN where the
    integration failed.

    A linear taper (``profile.cone``) is integrated in the log-radius by
    :func:`tactile.mechanics.conical.integrate`, any other profile by collocation, in
    chunks of :data:`_CHUNK` members (consecutive members share the collocation steps,
    and one member that fails fails its chunk only).
    """
    u, f = _physical(v, law, radius)
    n, s_c, th = u
    nx, ny = _normal(th)
    y0 = np.stack([centre[0] - radius * nx, centre[1] - radius * ny, th, np.zeros_like(th)])
    g = _force(u, f)
    out = np.empty_like(y0)
    with np.errstate(all="ignore"):
        if profile.cone is not None:
            return conical.integrate(y0, s_c, np.zeros_like(s_c), g, *profile.cone)
        for a in range(0, v.shape[1], _CHUNK):
            c = slice(a, a + _CHUNK)
            out[:, c] = integrate(y0[:, c], s_c[c], -s_c[c], g[:, c], profile)
    return out


def _jacobian(
    v: Array, centre: Array, radius: Array, law: _Law, profile: Profile
) -> tuple[Array, Array]:
    """Base states at ``v`` (3, B) and the forward-difference Jacobian of the mismatch
    (B, 3, 3); each state's perturbations are integrated beside it (same steps)."""
    b = v.shape[1]
    h = _FD * (1.0 + np.abs(v))
    trial = np.repeat(v[:, :, None], 4, axis=2)  # (3, B, 4): the state, then 3 perturbed
    for j in range(3):
        trial[j, :, j + 1] += h[j]
    four = np.repeat(np.arange(b), 4)
    base = _shoot(trial.reshape(3, -1), centre[:, four], radius[four], law.take(four), profile)
    base = base.reshape(4, b, 4)
    jac = (base[:3, :, 1:] - base[:3, :, :1]) / h.T[None]  # (residual, B, unknown)
    return base[:, :, 0], np.moveaxis(jac, 1, 0)


def _newton(v: Array, centre: Array, radius: Array, law: _Law, profile: Profile,
            tol: float) -> tuple[Array, Array, Array, Mask]:  # fmt: skip
    """Chord-Newton from unknowns ``v`` (3, B) under ``law`` on the base mismatch.

    The Jacobian is taken at the start and again only where an iteration did not cut the
    residual four-fold: from a good extrapolation the chord steps converge about as
    fast as Newton's, at a quarter of the integrations.

    Returns
    -------
    x : ndarray, shape (4, B)
        The last iterate's state ``(N, s_c, theta_c, f)``.
    moment : ndarray, shape (B,)
        The base moment ``m(0)`` at it.
    residual : ndarray, shape (B,)
        The max norm of its mismatch.
    ok : ndarray of bool, shape (B,)
        Whether the residual met ``tol`` (with ``N >= 0`` and ``s_c > 0``).
    """
    v = v.copy()
    base, jac = _jacobian(v, centre, radius, law, profile)
    res = np.max(np.abs(base[:3]), axis=0)
    res[~np.isfinite(res)] = np.inf
    moment = base[3].copy()
    active = res > tol
    for _ in range(_MAX_NEWTON):
        idx = np.flatnonzero(active & np.isfinite(res))
        if not idx.size:
            break
        with np.errstate(all="ignore"):
            # numpy's stubs give all() over some axes as "bool_ or array".
            usable = cast(Mask, np.isfinite(jac[idx]).all(axis=(1, 2)))
            usable[usable] = np.abs(np.linalg.det(jac[idx[usable]])) > 0
        idx = idx[usable]
        active[:] = False
        if not idx.size:
            break
        delta = np.linalg.solve(jac[idx], -base[:3, idx].T[..., None])[..., 0]
        v[:, idx] += delta.T
        sub = law.take(idx)
        new = _shoot(v[:, idx], centre[:, idx], radius[idx], sub, profile)
        new_res = np.max(np.abs(new[:3]), axis=0)
        new_res[~np.isfinite(new_res)] = np.inf
        slow = (new_res > 0.25 * res[idx]) & (new_res > tol) & np.isfinite(new_res)
        base[:, idx], moment[idx], res[idx] = new, new[3], new_res
        if np.any(slow):
            again = idx[slow]
            base[:, again], jac[again] = _jacobian(v[:, again], centre[:, again], radius[again],
                                                   law.take(again), profile)  # fmt: skip
        active[idx] = new_res > tol
    u, f = _physical(v, law, radius)
    ok = (res <= tol) & (u[0] >= 0) & (u[1] > 0)
    return np.concatenate([u, f[None]]), moment, res, ok


def _inconsistent(x: Array, before: Array, turned: Array | float, law: _Law,
                  radius: Array) -> NDArray[np.int64]:  # fmt: skip
    """The friction mode each solved state ``x`` (4, B) should switch to, from the state
    ``before`` it (4, B; the disk turned by ``turned`` then), or 2 where its mode holds
    (the rules of :mod:`tactile.mechanics.multicontact`): a sliding contact whose slip
    went against its friction sticks (none without friction); a sticking one whose
    friction left the cone slides along it."""
    out = np.full(len(law.mode), 2)
    slipped = (slip_coordinate(x[1], x[2], radius, law.turn)
               - slip_coordinate(before[1], before[2], radius, turned))  # fmt: skip
    back = (law.mode != 0) & (law.mu > 0) & (law.mode * slipped < -TOL)
    out[back] = 0
    past = (law.mode == 0) & (np.abs(x[3]) * x[0] > law.mu * x[0] * (1.0 + 1e-9) + TOL)
    out[past] = np.where(x[3, past] > 0, 1, -1)
    return out


def refine(profile: Profile, guess: Array, centre: Array, radius: Array, mu: Array,
           tol: float = TOL) -> tuple[Array, Array, Array, Array]:  # fmt: skip
    """Newton from approximate sliding states to the solver's tolerance (a table's polish).

    Parameters
    ----------
    profile : Profile
    guess : ndarray, shape (3, B)
        ``(N, s_c, theta_c)`` near the solutions (``EI_0/L_w^2``, ``L_w``, rad).
    centre : ndarray, shape (2, B)
        Disk centres, base frame (``L_w``).
    radius : ndarray, shape (B,)
    mu : ndarray, shape (B,)
        The friction ratio of the sliding: ``T = mu N``, negative for a contact sliding
        toward the base.
    tol : float

    Returns
    -------
    Fx, Fy, M, s_c : ndarray, shape (B,)
        As :class:`SlidingResult`; NaN where the residual did not meet ``tol``.
    """
    law = _Law(np.ones(len(mu), dtype=np.int64), mu, np.full(len(mu), np.nan), np.zeros(len(mu)))
    x, moment, _, ok = _newton(np.asarray(guess, dtype=float), centre, radius, law, profile, tol)
    keep = np.where(ok, 1.0, np.nan)
    force = _force(x[:3], x[3]) * keep
    return force[0], force[1], moment * keep, x[1] * keep


def solve_sliding(
    profile: Profile,
    centre: Callable[[Any, Index], Array],
    radius: Array,
    mu: Array,
    onset: Array,
    controls: Array,
    *,
    spin: float = 0.0,
    fixed: bool = False,
    step: float = 0.05,
    tol: float = TOL,
    progress: Any = None,
) -> SlidingResult:
    """Trace the monotonic contact state of many configurations over their controls.

    Parameters
    ----------
    profile : Profile
        The whisker's ``EI(s)`` and rest curvature (``s`` in ``L_w``).
    centre : callable
        ``centre(lam, rows)`` -> (2, len(rows)): the disk centres (base frame, ``L_w``)
        of the configurations ``rows`` (int array) at the controls ``lam`` (a float, or
        one per row).
    radius, mu : ndarray, shape (n,)
        Disk radii (``L_w``) and friction coefficients.
    onset : ndarray, shape (n, 2)
        Each configuration's contact arc length and tangent angle at first touch (the
        control 0, where the disk touches the unloaded whisker).
    controls : ndarray, shape (k,)
        Increasing controls ``>= 0``, the same for every configuration.
    spin : float
        The disks' turn in the base frame per unit control (rad): ``-1`` when the base
        turns by the control (rotation), ``0`` when it moves without turning. It enters
        the slip coordinate, and so the friction modes.
    fixed : bool
        Keep the friction law ``T = mu N`` throughout, unchecked (a negative ``mu``
        slides toward the base): a branch of one friction mode, followed past where it
        stops holding. By default the mode is chosen on the first step and checked on
        every later one (module docstring).
    step : float
        Largest control increment between solves (substeps are inserted).
    tol : float
        Residual tolerance (max norm).
    progress : tactile.progress.Progress, optional
        Advanced by one per control.

    Returns
    -------
    SlidingResult
        At control 0 the unloaded onset (zero loads).
    """
    n, k = len(radius), len(controls)
    names = ("Fx", "Fy", "M", "normal_force", "friction", "contact_arc_length",
             "contact_angle", "residual")  # fmt: skip
    fields = {name: np.full((n, k), np.nan) for name in names}
    status = np.zeros((n, k), dtype=np.int64)
    law = _Law(np.ones(n, dtype=np.int64), mu, np.full(n, np.nan), np.zeros(n))
    state = _March(profile, centre, radius, law, spin, fixed, tol, status)
    x = np.stack([np.zeros(n), onset[:, 0], onset[:, 1], mu.astype(float)])
    moment = np.zeros(n)
    hist: list[tuple[float, Array]] = [(0.0, x.copy())]
    alive = np.ones(n, dtype=bool)
    lam = 0.0
    for j, target in enumerate(controls):
        start, gap = lam, float(target) - lam
        substeps = math.ceil(gap / step - 1e-9) if gap > 0 else 0
        for i in range(1, substeps + 1):
            if not alive.any():
                break
            lam_new = float(target) if i == substeps else start + gap * i / substeps
            x, moment, alive = state.advance(x, moment, hist, alive, lam, lam_new, j)
            lam = lam_new
            hist = [*hist[-2:], (lam, x.copy())]
        past = alive & (x[1] >= 1.0)
        status[past, j:] = 2
        alive &= ~past
        rows = np.flatnonzero(alive)
        force = _force(x[:3, rows], x[3, rows])
        for name, value in (("Fx", force[0]), ("Fy", force[1]), ("M", moment[rows]),
                            ("normal_force", x[0, rows]), ("friction", x[3, rows]),
                            ("contact_arc_length", x[1, rows]),
                            ("contact_angle", x[2, rows])):  # fmt: skip
            fields[name][rows, j] = value
        fields["residual"][rows, j] = state.residual[rows]
        if progress is not None:
            progress.advance(1)
    return SlidingResult(**fields, status=status)


@dataclass
class _March:
    """The fixed inputs of a march, its members' friction laws (chosen on the first
    step) and their residuals."""

    profile: Profile
    centre: Callable[[Any, Index], Array]
    radius: Array
    law: _Law
    spin: float
    fixed: bool
    tol: float
    status: NDArray[np.int64]

    def __post_init__(self) -> None:
        self.residual = np.zeros(len(self.radius))

    def solve(self, guess: Array, lam: float, rows: Index, before: Array, lam_before: float,
              *, first: bool, extrapolated: bool) -> tuple[Array, Array, Mask, Mask]:  # fmt: skip
        """Newton for configurations ``rows`` at control ``lam`` from ``guess`` (4, r), the
        states ``before`` (4, r) at the last control solved (``lam_before``).

        On the ``first`` step from the onset the friction mode is chosen (module
        docstring): sliding toward the tip, else sticking, else (or where it cannot
        stick anywhere near: Newton fails) sliding toward the base; a switched state
        starts from its solution in the old mode (loaded, so that the friction ratio has
        an effect). On later steps a state whose mode does not hold has *changed* (the
        end of its branch). From an ``extrapolated`` guess, a solution far from it is a
        jump to another branch and counts as failed.

        Returns
        -------
        new, moment, ok, changed
            States (4, r), base moments (r,), which converged in a mode that holds, and
            which converged in one that does not (later steps only).
        """
        new, moment = np.full_like(guess, np.nan), np.full(len(rows), np.nan)
        ok, changed = np.zeros(len(rows), dtype=bool), np.zeros(len(rows), dtype=bool)
        todo = np.arange(len(rows))
        other = np.zeros(len(rows), dtype=np.int64)  # the slide to try if sticking fails
        for _ in range(3):  # slide toward the tip, stick, slide toward the base
            r = rows[todo]
            law = self.law.take(r)._replace(turn=np.full(len(r), self.spin * lam))
            x, m0, res, good = _newton(_unknowns(guess[:, todo], law), self.centre(lam, r),
                                       self.radius[r], law, self.profile, self.tol)  # fmt: skip
            if extrapolated:
                change = np.abs(x[:3] - guess[:3, todo]) / (1.0 + np.abs(guess[:3, todo]))
                good &= np.max(change, axis=0) <= _JUMP
            switch = _inconsistent(x, before[:, todo], self.spin * lam_before, law, self.radius[r])
            if self.fixed:
                switch[:] = 2
            held = good & (switch == 2)
            new[:, todo[held]], moment[todo[held]], ok[todo[held]] = x[:, held], m0[held], True
            self.residual[r[held]] = res[held]
            flip = good & (switch != 2)
            if not first:
                changed[todo[flip]] = True
                break
            retry = ~good & (other[todo] != 0)
            if not (flip.any() or retry.any()):
                break
            self.law.mode[r[retry]] = other[todo[retry]]
            self.law.xi0[r[retry]] = np.nan
            other[todo] = np.where(flip & (switch == 0), -law.mode, 0)
            self.law.mode[r[flip]] = switch[flip]
            start = before[:, todo[flip]]
            self.law.xi0[r[flip]] = np.where(switch[flip] == 0, slip_coordinate(
                start[1], start[2], self.radius[r[flip]], 0.0), np.nan)  # fmt: skip
            guess = guess.copy()
            guess[:, todo[flip]] = x[:, flip]
            todo = todo[flip | retry]
        return new, moment, ok, changed

    def advance(self, x: Array, moment: Array, hist: list[tuple[float, Array]], alive: Mask,
                lam: float, lam_new: float, j: int) -> tuple[Array, Array, Mask]:  # fmt: skip
        """One control step of the live configurations. One that fails is retried from
        its last state in 2, ..., 2^:data:`_MAX_HALVINGS` substeps (the first step from
        the onset in up to 2^:data:`_FIRST_HALVINGS`); what still fails is
        past its fold (status 1), or past the tip (2); one whose friction mode changed
        ends its branch (status 3)."""
        rows = np.flatnonzero(alive)
        x, moment = x.copy(), moment.copy()
        first = len(hist) == 1
        new, m0, ok, changed = self.solve(_extrapolate(hist, lam_new)[:, rows], lam_new, rows,
                                          x[:, rows], lam, first=first,
                                          extrapolated=not first)  # fmt: skip
        x[:, rows[ok]], moment[rows[ok]] = new[:, ok], m0[ok]
        ended = rows[changed]
        bad = rows[~ok & ~changed]
        for halving in range(1, (_FIRST_HALVINGS if first else _MAX_HALVINGS) + 1):
            if not bad.size:
                break
            cur = prev = x[:, bad].copy()
            m_cur = moment[bad].copy()
            good, turned = np.ones(len(bad), dtype=bool), np.zeros(len(bad), dtype=bool)
            for i in range(1, 2**halving + 1):
                at = lam + (lam_new - lam) * i / 2**halving
                guess = 2 * cur - prev if i > 1 else _extrapolate(hist, at)[:, bad]
                last = lam + (lam_new - lam) * (i - 1) / 2**halving
                sol, m0, fine, ch = self.solve(guess, at, bad, cur, last, first=first and i == 1,
                                               extrapolated=i > 1 or not first)  # fmt: skip
                good &= fine
                turned |= ch
                prev, cur = cur, np.where(fine, sol, cur)
                m_cur = np.where(fine, m0, m_cur)
            x[:, bad[good]], moment[bad[good]] = cur[:, good], m_cur[good]
            ended = np.concatenate([ended, bad[turned & ~good]])
            bad = bad[~good & ~turned]
        alive = alive.copy()
        alive[bad] = alive[ended] = False
        self.status[bad, j:] = np.where(x[1, bad] >= 1.0, 2, 1)[:, None]
        self.status[ended, j:] = 3
        return x, moment, alive


def _extrapolate(hist: list[tuple[float, Array]], lam: float) -> Array:
    """The states (4, n) extrapolated to ``lam`` through the solved controls of ``hist``
    (up to 3)."""
    return extrapolate([t for t, _ in hist], [u for _, u in hist], lam)
