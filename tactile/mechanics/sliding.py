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
whisker's left and the contact slides toward the tip (the slip coordinate grows, as it
does while a whisker is driven into a post). The unknowns are the normal force ``N``, the
contact arc length ``s_c`` and the tangent angle there ``theta_c``. They fix the contact
point ``r_c = c - R nu`` (``nu = (-sin theta_c, cos theta_c)``) and the force of the disk
on the whisker, ``F = N (-nu + mu t)`` (friction ``T = mu N`` toward the tip, against the
slip). Beyond the contact the whisker is unloaded, so the moment vanishes there; from
``(r_c, theta_c, m = 0)`` at ``s_c`` the elastica carrying ``F`` is integrated back to the
base, and the residual is the base's mismatch ``(x(0), y(0), theta(0))``. The base loads
are ``F`` (the force the whisker exerts on its base) and the moment ``M = m(0)``.

The Jacobian is taken by forward differences, each trial state and its three
perturbations in one batched integration (so they share the collocation steps and differ
smoothly). Natural-parameter marching cannot pass a fold, so states after slip-off (or
after the contact reached the tip: pull-off) are flagged, never returned as converged:
their status is that of :data:`tactile.mechanics.batch.BATCH_STATUS`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tactile.mechanics import conical
from tactile.mechanics.collocation import integrate
from tactile.mechanics.continuation import extrapolate
from tactile.mechanics.profile import Profile

__all__ = ["SlidingResult", "solve_sliding", "refine", "TOL"]

Array = NDArray[np.float64]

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
    contact_arc_length: Array
    contact_angle: Array
    residual: Array
    status: NDArray[np.int64]


def _normal(theta: Array) -> tuple[Array, Array]:
    return -np.sin(theta), np.cos(theta)


def _force(u: Array, mu: Array) -> Array:
    """``F = N (-nu + mu t)`` of states ``u = (N, s_c, theta_c)`` (3, B): shape (2, B)."""
    n, _, th = u
    c, s = np.cos(th), np.sin(th)
    return np.stack([n * (s + mu * c), n * (-c + mu * s)])


def _shoot(u: Array, centre: Array, radius: Array, mu: Array, profile: Profile) -> Array:
    """The base state ``(x, y, theta, m)`` (4, B) reached from the contact states ``u``
    (3, B) by integrating back to ``s = 0``; NaN where the integration failed.

    A linear taper (``profile.cone``) is integrated in the log-radius by
    :func:`tactile.mechanics.conical.integrate`, any other profile by collocation, in
    chunks of :data:`_CHUNK` members (consecutive members share the collocation steps,
    and one member that fails fails its chunk only).
    """
    n, s_c, th = u
    nx, ny = _normal(th)
    y0 = np.stack([centre[0] - radius * nx, centre[1] - radius * ny, th, np.zeros_like(th)])
    g = _force(u, mu)
    out = np.empty_like(y0)
    with np.errstate(all="ignore"):
        if profile.cone is not None:
            return conical.integrate(y0, s_c, np.zeros_like(s_c), g, *profile.cone)
        for a in range(0, u.shape[1], _CHUNK):
            c = slice(a, a + _CHUNK)
            out[:, c] = integrate(y0[:, c], s_c[c], -s_c[c], g[:, c], profile)
    return out


def _jacobian(
    u: Array, centre: Array, radius: Array, mu: Array, profile: Profile
) -> tuple[Array, Array]:
    """Base states at ``u`` (3, B) and the forward-difference Jacobian of the mismatch
    (B, 3, 3); each state's perturbations are integrated beside it (same steps)."""
    b = u.shape[1]
    h = _FD * (1.0 + np.abs(u))
    trial = np.repeat(u[:, :, None], 4, axis=2)  # (3, B, 4): the state, then 3 perturbed
    for j in range(3):
        trial[j, :, j + 1] += h[j]
    four = np.repeat(np.arange(b), 4)
    base = _shoot(trial.reshape(3, -1), centre[:, four], radius[four], mu[four], profile)
    base = base.reshape(4, b, 4)
    jac = (base[:3, :, 1:] - base[:3, :, :1]) / h.T[None]  # (residual, B, unknown)
    return base[:, :, 0], np.moveaxis(jac, 1, 0)


def _newton(u, centre, radius, mu, profile, tol):  # type: ignore[no-untyped-def]
    """Chord-Newton from ``u`` (3, B) on the base mismatch.

    The Jacobian is taken at the start and again only where an iteration did not cut the
    residual four-fold: from a good extrapolation the chord steps converge about as
    fast as Newton's, at a quarter of the integrations.

    Returns
    -------
    u : ndarray, shape (3, B)
        The last iterate.
    moment : ndarray, shape (B,)
        The base moment ``m(0)`` at it.
    residual : ndarray, shape (B,)
        The max norm of its mismatch.
    ok : ndarray of bool, shape (B,)
        Whether the residual met ``tol`` (with ``N >= 0`` and ``s_c > 0``).
    """
    u = u.copy()
    base, jac = _jacobian(u, centre, radius, mu, profile)
    res = np.max(np.abs(base[:3]), axis=0)
    res[~np.isfinite(res)] = np.inf
    moment = base[3].copy()
    active = res > tol
    for _ in range(_MAX_NEWTON):
        idx = np.flatnonzero(active & np.isfinite(res))
        if not idx.size:
            break
        with np.errstate(all="ignore"):
            usable = np.isfinite(jac[idx]).all(axis=(1, 2))
            usable[usable] = np.abs(np.linalg.det(jac[idx[usable]])) > 0
        idx = idx[usable]
        active[:] = False
        if not idx.size:
            break
        delta = np.linalg.solve(jac[idx], -base[:3, idx].T[..., None])[..., 0]
        u[:, idx] += delta.T
        new = _shoot(u[:, idx], centre[:, idx], radius[idx], mu[idx], profile)
        new_res = np.max(np.abs(new[:3]), axis=0)
        new_res[~np.isfinite(new_res)] = np.inf
        slow = (new_res > 0.25 * res[idx]) & (new_res > tol) & np.isfinite(new_res)
        base[:, idx], moment[idx], res[idx] = new, new[3], new_res
        if np.any(slow):
            again = idx[slow]
            base[:, again], jac[again] = _jacobian(u[:, again], centre[:, again],
                                                   radius[again], mu[again], profile)  # fmt: skip
        active[idx] = new_res > tol
    ok = (res <= tol) & (u[0] >= 0) & (u[1] > 0)
    return u, moment, res, ok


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
    radius, mu : ndarray, shape (B,)
    tol : float

    Returns
    -------
    Fx, Fy, M, s_c : ndarray, shape (B,)
        As :class:`SlidingResult`; NaN where the residual did not meet ``tol``.
    """
    u, moment, _, ok = _newton(np.asarray(guess, dtype=float), centre, radius, mu, profile, tol)
    keep = np.where(ok, 1.0, np.nan)
    force = _force(u, mu) * keep
    return force[0], force[1], moment * keep, u[1] * keep


def solve_sliding(
    profile: Profile,
    centre: Callable[[float, Array], Array],
    radius: Array,
    mu: Array,
    onset: Array,
    controls: Array,
    *,
    step: float = 0.05,
    tol: float = TOL,
    progress: Any = None,
) -> SlidingResult:
    """Trace the monotonic sliding state of many configurations over their controls.

    Parameters
    ----------
    profile : Profile
        The whisker's ``EI(s)`` and rest curvature (``s`` in ``L_w``).
    centre : callable
        ``centre(lam, rows)`` -> (2, len(rows)): the disk centres (base frame, ``L_w``)
        of the configurations ``rows`` (int array) at the control ``lam``.
    radius, mu : ndarray, shape (n,)
        Disk radii (``L_w``) and friction coefficients.
    onset : ndarray, shape (n, 2)
        Each configuration's contact arc length and tangent angle at first touch (the
        control 0, where the disk touches the unloaded whisker).
    controls : ndarray, shape (k,)
        Increasing controls ``>= 0``, the same for every configuration.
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
    names = ("Fx", "Fy", "M", "normal_force", "contact_arc_length", "contact_angle", "residual")
    fields = {name: np.full((n, k), np.nan) for name in names}
    status = np.zeros((n, k), dtype=np.int64)
    state = _March(profile, centre, radius, mu, tol, status)
    u = np.stack([np.zeros(n), onset[:, 0], onset[:, 1]])
    moment = np.zeros(n)
    hist: list[tuple[float, Array]] = [(0.0, u.copy())]
    alive = np.ones(n, dtype=bool)
    lam = 0.0
    for j, target in enumerate(controls):
        start, gap = lam, float(target) - lam
        substeps = math.ceil(gap / step - 1e-9) if gap > 0 else 0
        for i in range(1, substeps + 1):
            if not alive.any():
                break
            lam_new = float(target) if i == substeps else start + gap * i / substeps
            u, moment, alive = state.advance(u, moment, hist, alive, lam, lam_new, j)
            lam = lam_new
            hist = [*hist[-2:], (lam, u.copy())]
        past = alive & (u[1] >= 1.0)
        status[past, j:] = 2
        alive &= ~past
        rows = np.flatnonzero(alive)
        force = _force(u[:, rows], mu[rows])
        for name, value in (("Fx", force[0]), ("Fy", force[1]), ("M", moment[rows]),
                            ("normal_force", u[0, rows]), ("contact_arc_length", u[1, rows]),
                            ("contact_angle", u[2, rows])):  # fmt: skip
            fields[name][rows, j] = value
        fields["residual"][rows, j] = state.residual[rows]
        if progress is not None:
            progress.advance(1)
    return SlidingResult(**fields, status=status)


@dataclass
class _March:
    """The fixed inputs of a march and its per-configuration residuals."""

    profile: Profile
    centre: Callable[[float, Array], Array]
    radius: Array
    mu: Array
    tol: float
    status: NDArray[np.int64]

    def __post_init__(self) -> None:
        self.residual = np.zeros(len(self.radius))

    def solve(self, guess: Array, lam: float, rows: Array, *, extrapolated: bool):  # type: ignore[no-untyped-def]
        """Newton for configurations ``rows`` at control ``lam``; from an
        ``extrapolated`` guess, a solution far from it is a jump to another branch and
        counts as failed (the first step from the onset has nothing to jump from)."""
        new, moment, res, ok = _newton(guess, self.centre(lam, rows), self.radius[rows],
                                       self.mu[rows], self.profile, self.tol)  # fmt: skip
        if extrapolated:
            ok &= np.max(np.abs(new - guess) / (1.0 + np.abs(guess)), axis=0) <= _JUMP
        self.residual[rows[ok]] = res[ok]
        return new, moment, ok

    def advance(self, u, moment, hist, alive, lam, lam_new, j):  # type: ignore[no-untyped-def]
        """One control step of the live configurations. One that fails is retried from
        its last state in 2, ..., 2^:data:`_MAX_HALVINGS` substeps; what still fails is
        past its fold (status 1), or past the tip (2)."""
        rows = np.flatnonzero(alive)
        u, moment = u.copy(), moment.copy()
        new, m0, ok = self.solve(_extrapolate(hist, lam_new)[:, rows], lam_new, rows,
                                 extrapolated=len(hist) > 1)  # fmt: skip
        u[:, rows[ok]], moment[rows[ok]] = new[:, ok], m0[ok]
        bad = rows[~ok]
        for halving in range(1, _MAX_HALVINGS + 1):
            if not bad.size:
                break
            cur = prev = u[:, bad].copy()
            m_cur = moment[bad].copy()
            good = np.ones(len(bad), dtype=bool)
            for i in range(1, 2**halving + 1):
                at = lam + (lam_new - lam) * i / 2**halving
                guess = 2 * cur - prev if i > 1 else _extrapolate(hist, at)[:, bad]
                sol, m0, fine = self.solve(guess, at, bad, extrapolated=i > 1 or len(hist) > 1)
                good &= fine
                prev, cur = cur, np.where(fine, sol, cur)
                m_cur = np.where(fine, m0, m_cur)
            u[:, bad[good]], moment[bad[good]] = cur[:, good], m_cur[good]
            bad = bad[~good]
        alive = alive.copy()
        alive[bad] = False
        self.status[bad, j:] = np.where(u[1, bad] >= 1.0, 2, 1)[:, None]
        return u, moment, alive


def _extrapolate(hist: list[tuple[float, Array]], lam: float) -> Array:
    """The states (3, n) extrapolated to ``lam`` through the solved controls of ``hist``
    (up to 3)."""
    return extrapolate([t for t, _ in hist], [u for _, u in hist], lam)
