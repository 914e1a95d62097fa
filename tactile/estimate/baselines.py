"""Baseline estimators' mathematics: the classic radial distance and the per-frame inversion.

Classic (Solomon & Hartmann, Nature 2006; small-deflection cantilever)
    A cantilever pushed sideways by ``delta`` at distance ``r`` carries the base moment
    ``M = 3 EI delta / r^2``. Turned about its base by ``theta`` against a point,
    ``delta = r theta``, so ``dM/dtheta = 3 EI / r`` and ``r = 3 EI / |dM/dtheta|`` at
    onset; translated across the whisker by ``d``, ``dM/dd = 3 EI / r^2``. The slope comes
    from a straight line fitted to the first contact frames, whose zero gives the onset,
    and the point is ``r`` along the whisker at onset. Position only.

Per-frame exact inversion
    The measured base loads fix the elastica completely: integrating
    ``EI theta'' = fx sin(theta) - fy cos(theta)`` (base frame, ``theta(0) = 0``,
    ``EI theta'(0) = M``; docs/mechanics.md, "The elastica") from the base out to where
    the bending moment vanishes gives the contact point ``p`` and the tangent there.
    The obstacle's centre lies one radius along the contact normal, ``c = p + R n``,
    for every frame: a linear least-squares problem in ``(c_x, c_y, R)`` over the
    frames (a circle fitted to the contact normals).

The integration is classical fourth-order Runge-Kutta on a fixed grid of the whisker's
arc length, vectorised over frames, with the moment's zero located by cubic Hermite
interpolation inside its step (both fourth order).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from tactile.units import Whisker

__all__ = [
    "ContactPoints",
    "contact_points",
    "circle_from_normals",
    "world_normals",
    "onset_line",
    "classic_point",
]

Array = NDArray[np.float64]


class ContactPoints(NamedTuple):
    """Contact points recovered from base loads (base frame).

    Attributes
    ----------
    point : ndarray, shape (n, 2)
        Contact point relative to the base, m, base frame.
    angle : ndarray, shape (n,)
        Whisker tangent at the contact relative to the clamp, rad.
    arc_length : ndarray, shape (n,)
        ``s_c``, m.
    ok : ndarray of bool, shape (n,)
        Whether the moment vanishes before the tip (otherwise: no tangent contact, and
        the other fields are NaN).
    """

    point: Array
    angle: Array
    arc_length: Array
    ok: NDArray[np.bool_]


def _rhs(state: Array, fx: Array, fy: Array) -> Array:
    x, y, th, k = state
    s, c = np.sin(th), np.cos(th)
    return np.stack([c, s, k, fx * s - fy * c])


def contact_points(loads: Array, whisker: Whisker, *, steps: int = 1000) -> ContactPoints:
    """Integrate the elastica from measured base loads to the moment's zero.

    Parameters
    ----------
    loads : ndarray, shape (n, 3)
        ``(fx, fy, m)`` in the base frame: N, N, N·m.
    whisker : Whisker
        Length (m) and ``EI`` (N·m²).
    steps : int
        Runge-Kutta steps over the whisker's length.

    Returns
    -------
    ContactPoints
    """
    L, EI = whisker.length, whisker.EI
    y = np.asarray(loads, dtype=float)
    n = len(y)
    fx, fy = y[:, 0] * L * L / EI, y[:, 1] * L * L / EI  # units of EI / L_w^2
    state = np.zeros((4, n))
    state[3] = y[:, 2] * L / EI
    h = 1.0 / steps
    found = np.zeros(n, dtype=bool)
    point = np.full((n, 2), np.nan)
    angle = np.full(n, np.nan)
    arc = np.full(n, np.nan)
    zero = state[3] == 0.0
    point[zero], angle[zero], arc[zero], found[zero] = 0.0, 0.0, 0.0, True
    d0 = _rhs(state, fx, fy)
    for i in range(steps):
        k1 = d0
        k2 = _rhs(state + 0.5 * h * k1, fx, fy)
        k3 = _rhs(state + 0.5 * h * k2, fx, fy)
        k4 = _rhs(state + h * k3, fx, fy)
        new = state + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        d1 = _rhs(new, fx, fy)
        cross = ~found & (state[3] * new[3] <= 0.0)
        if np.any(cross):
            u = _hermite_root(state[3, cross], d0[3, cross], new[3, cross], d1[3, cross], h)
            at = _hermite(state[:, cross], d0[:, cross], new[:, cross], d1[:, cross], h, u)
            point[cross] = at[:2].T * L
            angle[cross] = at[2]
            arc[cross] = (i + u) * h * L
            found |= cross
            if np.all(found):
                break
        state, d0 = new, d1
    return ContactPoints(point, angle, arc, found)


def _hermite(y0: Array, d0: Array, y1: Array, d1: Array, h: float, u: Array) -> Array:
    """Cubic Hermite interpolant on a step of length ``h`` at fraction ``u``."""
    u2, u3 = u * u, u * u * u
    return ((2 * u3 - 3 * u2 + 1) * y0 + (u3 - 2 * u2 + u) * h * d0
            + (-2 * u3 + 3 * u2) * y1 + (u3 - u2) * h * d1)  # fmt: skip


def _hermite_root(y0: Array, d0: Array, y1: Array, d1: Array, h: float) -> Array:
    """Zero in ``[0, 1]`` of the cubic Hermite interpolant (Newton from the secant)."""
    u = np.where(y0 != y1, y0 / (y0 - y1), 0.0)
    for _ in range(8):
        u2 = u * u
        f = _hermite(y0, d0, y1, d1, h, u)
        df = ((6 * u2 - 6 * u) * y0 + (3 * u2 - 4 * u + 1) * h * d0
              + (-6 * u2 + 6 * u) * y1 + (3 * u2 - 2 * u) * h * d1)  # fmt: skip
        u = np.clip(u - np.where(df != 0, f / df, 0.0), 0.0, 1.0)
    return u


def circle_from_normals(points: Array, normals: Array) -> tuple[Array, Array]:
    """Least-squares circle through contact points with known inward normals.

    Solves ``c = p_k + R n_k`` for ``(c_x, c_y, R)`` over all frames ``k``.

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        Contact points, m (world).
    normals : ndarray, shape (n, 2)
        Unit normals from the contact point toward the obstacle's centre.

    Returns
    -------
    solution : ndarray, shape (3,)
        ``(c_x, c_y, R)``, m.
    covariance : ndarray, shape (3, 3)
        From the residuals, ``s^2 (A^T A)^{-1}`` with ``s^2 = RSS / (2n - 3)``
        (infinite for fewer than 2 frames).
    """
    n = len(points)
    A = np.zeros((2 * n, 3))
    A[0::2, 0] = 1.0
    A[1::2, 1] = 1.0
    A[:, 2] = -normals.ravel()
    b = points.ravel()
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    if n < 2:
        return sol, np.full((3, 3), np.inf)
    rss = float(np.sum((A @ sol - b) ** 2))
    s2 = rss / max(2 * n - 3, 1)
    with np.errstate(all="ignore"):
        try:
            cov = s2 * np.linalg.inv(A.T @ A)
        except np.linalg.LinAlgError:
            cov = np.full((3, 3), np.inf)
    return sol, cov


def world_normals(
    base: Array, loads: Array, whisker: Whisker, *, snr: float, inv_sigma: Array,
    steps: int = 1000,
) -> tuple[Array, Array, NDArray[np.bool_]]:  # fmt: skip
    """Contact points and normals (world) of the well-loaded frames of an episode.

    Parameters
    ----------
    base : ndarray, shape (n, 3)
        Base poses (m, m, rad).
    loads : ndarray, shape (n, 3)
        Measured ``(fx, fy, m)`` in the base frame (N, N, N·m).
    whisker : Whisker
        Length and ``EI``.
    snr : float
        Frames whose whitened load norm is below this are not used (the contact point
        of a barely loaded whisker is ill-determined).
    inv_sigma : ndarray, shape (3,)
        Inverse noise standard deviations (1/N, 1/N, 1/(N·m)).
    steps : int
        Runge-Kutta steps over the whisker's length (:func:`contact_points`).

    Returns
    -------
    points : ndarray, shape (k, 2)
        Contact points, m (world).
    normals : ndarray, shape (k, 2)
        Unit normals from each point toward the obstacle's centre: the side is the
        moment's (``M < 0``, the whisker bent clockwise: the obstacle on its left).
    used : ndarray of bool, shape (n,)
        Which frames gave the points.
    """
    strong = np.sqrt(np.sum((loads * inv_sigma) ** 2, axis=1)) >= snr
    cp = contact_points(loads[strong], whisker, steps=steps)
    used = np.zeros(len(loads), dtype=bool)
    used[np.flatnonzero(strong)[cp.ok]] = True
    b, y = base[used], loads[used]
    th = b[:, 2]
    c, s = np.cos(th), np.sin(th)
    p = cp.point[cp.ok]
    world = b[:, :2] + np.stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1]], axis=1)
    tangent = th + cp.angle[cp.ok]
    side = -np.sign(y[:, 2])
    normals = side[:, None] * np.stack([-np.sin(tangent), np.cos(tangent)], axis=1)
    return world, normals, used


def onset_line(kind: str, base: Array, moment: Array) -> tuple[float, float, Array] | None:
    """Straight line ``M = slope (control - onset)`` through the first contact frames.

    Parameters
    ----------
    kind : {"rotation", "translation"}
        The episode's motion: the control is the base angle (rad), or the base's
        displacement across the whisker (m).
    base : ndarray, shape (n, 3)
        Base poses (m, m, rad), ``n >= 3``.
    moment : ndarray, shape (n,)
        Base moments, N·m.

    Returns
    -------
    (onset, slope, covariance) or None
        The control at which the line's moment vanishes, the slope (N·m per rad or per
        m), and the covariance of ``(onset, slope)`` from the residuals; ``None`` for a
        zero slope, fewer than 3 frames, or another kind of motion.
    """
    if kind == "rotation":
        control = base[:, 2]
    elif kind == "translation":
        th = float(base[0, 2])
        control = -math.sin(th) * base[:, 0] + math.cos(th) * base[:, 1]
    else:
        return None
    if len(control) < 3:
        return None
    X = np.stack([control, np.ones_like(control)], axis=1)
    coef, *_ = np.linalg.lstsq(X, moment, rcond=None)
    slope, icpt = coef
    if slope == 0.0:
        return None
    resid = moment - X @ coef
    s2 = float(resid @ resid) / (len(control) - 2)
    cov_coef = s2 * np.linalg.inv(X.T @ X)
    # d(onset, slope) / d(slope, icpt) with onset = -icpt / slope
    g = np.array([[icpt / slope**2, -1.0 / slope], [1.0, 0.0]])
    return float(-icpt / slope), float(slope), g @ cov_coef @ g.T


def classic_point(
    kind: str, base: Array, moment: Array, whisker: Whisker
) -> tuple[Array, Array] | None:
    """Solomon & Hartmann's contact point from the first contact frames.

    Parameters
    ----------
    kind : {"rotation", "translation"}
        The episode's motion.
    base : ndarray, shape (n, 3)
        Base poses of the frames (m, m, rad), ``n >= 3``.
    moment : ndarray, shape (n,)
        Measured base moments, N·m.
    whisker : Whisker
        ``EI`` (N·m²).

    Returns
    -------
    (point, covariance) or None
        The point (m, world) and its covariance from the line fit's uncertainty; ``None``
        where :func:`onset_line` has no line.
    """
    line = onset_line(kind, base, moment)
    if line is None:
        return None
    onset, slope, cov_line = line
    var_onset, var_slope = cov_line[0, 0], cov_line[1, 1]
    EI = whisker.EI
    if kind == "rotation":
        r = 3.0 * EI / abs(slope)
        var_r = r * r * var_slope / slope**2
        angle = onset
        origin = base[0, :2]
        across_var = r * r * var_onset
    else:
        angle = float(base[0, 2])
        r = math.sqrt(3.0 * EI / abs(slope))
        var_r = 0.25 * r * r * var_slope / slope**2
        nu = np.array([-math.sin(angle), math.cos(angle)])
        control0 = float(nu @ base[0, :2])
        origin = base[0, :2] + (onset - control0) * nu
        across_var = var_onset
    t = np.array([math.cos(angle), math.sin(angle)])
    nrm = np.array([-t[1], t[0]])
    point = origin + r * t
    cov = var_r * np.outer(t, t) + across_var * np.outer(nrm, nrm)
    return point, cov
