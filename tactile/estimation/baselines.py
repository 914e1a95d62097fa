"""Baseline estimators' mathematics: the classic radial distance and the per-frame inversion.

SI at the interface (m, N, N·m, N·m²); inside, lengths are in units of the whisker length
``L_w``, stiffnesses in the base stiffness ``EI_0``, forces in ``EI_0 / L_w^2`` and moments
in ``EI_0 / L_w``. ``EI(s)`` and ``kappa0(s)`` are the whisker's
:attr:`tactile.whisker.Whisker.profile`.

Classic (Solomon & Hartmann, Nature 2006; small-deflection cantilever)
    A force ``F`` at distance ``d`` deflects a cantilever there by ``w = F C(d)``, with
    the compliance ``C(d) = int_0^d (d - s)^2 / EI(s) ds``. Turned about its base by
    ``theta`` against a point, ``w = d theta`` and ``M = F d``, so
    ``dM/dtheta = d^2 / C(d)``; translated across the whisker by ``u``, ``w = u`` and
    ``dM/du = d / C(d)``. For the linear taper ``EI(s) = EI_0 (1 - a s / L_w)^4``,
    ``a = 1 - 1/taper``, the integral is ``C(d) = d^3 / (3 EI_0 (1 - a d / L_w))``, so

    * rotation: ``dM/dtheta = 3 EI_0 (1 - a d / L_w) / d``;
    * translation: ``dM/du = 3 EI_0 (1 - a d / L_w) / d^2``

    (uniform, ``a = 0``: ``3 EI / d`` and ``3 EI / d^2``; a cone to a point, ``a = 1``:
    ``3 EI_0 (L_w - d) / (L_w d)`` in rotation). The slope comes from a straight line
    fitted to the first contact frames, whose zero gives the onset; inverting the
    stiffness for ``d`` (in closed form, :func:`onset_distance`) gives the point ``d``
    along the whisker at onset. Position only, and straight whiskers only.

Per-frame exact inversion
    The measured base loads fix the elastica completely: integrating
    ``theta' = kappa0(s) + m / EI(s)``, ``m' = fx sin(theta) - fy cos(theta)`` (base
    frame, ``theta(0) = 0``, ``m(0) = M``; docs/mechanics.md, "The elastica") from the
    base out to where the bending moment ``m`` vanishes gives the contact point ``p`` and
    the tangent there. The obstacle's centre lies one radius along the contact normal,
    ``c = p + R n``, for every frame: a linear least-squares problem in
    ``(c_x, c_y, R)`` over the frames (a circle fitted to the contact normals).

The integration is classical fourth-order Runge-Kutta on a fixed grid of the whisker's
arc length, vectorised over frames, with the moment's zero located by cubic Hermite
interpolation inside its step (both fourth order).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from tactile.errors import TactileInputError
from tactile.whisker import Whisker

__all__ = [
    "ContactPoints",
    "contact_points",
    "circle_from_normals",
    "world_normals",
    "onset_line",
    "onset_distance",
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


def _rhs(state: Array, fx: Array, fy: Array, bending: Array | None) -> Array:
    """Elastica rates ``(x', y', theta', m')``, shape (4, n), at one arc length.

    ``bending`` is ``(kappa0, EI_0/EI)`` there (1/L_w, dimensionless), or ``None`` for the
    uniform, straight whisker (``theta' = m``, without the arithmetic).
    """
    x, y, theta, m = state
    sin, cos = np.sin(theta), np.cos(theta)
    bend = m if bending is None else bending[0] + bending[1] * m
    return np.stack([cos, sin, bend, fx * sin - fy * cos])


def _bending(whisker: Whisker, steps: int) -> tuple[int, Array | None]:
    """Runge-Kutta steps to take, and the profile at their stages.

    Parameters
    ----------
    whisker : Whisker
        Its :attr:`~tactile.whisker.Whisker.profile` is evaluated unless it is uniform.
    steps : int
        Steps of ``h = 1/steps`` (L_w) over the whisker's length.

    Returns
    -------
    taken : int
        ``steps``, or ``steps - 1`` when the stiffness vanishes at the tip (a cone to a
        point): the last step's end stage would need ``EI_0/EI(1)``.
    bending : ndarray, shape (2, 2 taken + 1), or None
        ``kappa0(s)`` (1/L_w) and ``EI_0/EI(s)`` at the stages ``s = j h / 2`` (L_w);
        ``None`` for the uniform, straight whisker.
    """
    if whisker.uniform:
        return steps, None
    profile = whisker.profile
    taken = steps if profile.ei(np.array(1.0)) > 0.0 else steps - 1
    s: Array = np.arange(2 * taken + 1) * (0.5 / steps)  # type: ignore[assignment]
    return taken, np.stack([profile.kappa0(s), 1.0 / profile.ei(s)])


def contact_points(loads: Array, whisker: Whisker, *, steps: int = 1000) -> ContactPoints:
    """Integrate the elastica from measured base loads to the moment's zero.

    With ``s`` in units of ``L_w``, forces in ``EI_0/L_w^2`` and moments in ``EI_0/L_w``,
    the state ``(x, y, theta, m)`` obeys ``x' = cos(theta)``, ``y' = sin(theta)``,
    ``theta' = kappa0(s) + m / EI(s)``, ``m' = fx sin(theta) - fy cos(theta)`` from
    ``(0, 0, 0, M)``; the contact is the first zero of ``m``.

    Parameters
    ----------
    loads : ndarray, shape (n, 3)
        ``(fx, fy, m)`` in the base frame: N, N, N·m.
    whisker : Whisker
        Length (m), base ``EI`` (N·m²), taper and rest curvature (1/m).
    steps : int
        Runge-Kutta steps over the whisker's length. For a cone to a point
        (``taper = inf``, ``EI(L_w) = 0``) the stiffness is never evaluated at the tip:
        the last step is not taken, and a moment still nonzero ``L_w / steps`` before the
        tip counts as no contact (``ok`` false).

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
    taken, bending = _bending(whisker, steps)

    def rates(at: Array, stage: int) -> Array:
        return _rhs(at, fx, fy, None if bending is None else bending[:, stage])

    found = np.zeros(n, dtype=bool)
    point = np.full((n, 2), np.nan)
    angle = np.full(n, np.nan)
    arc = np.full(n, np.nan)
    zero = state[3] == 0.0
    point[zero], angle[zero], arc[zero], found[zero] = 0.0, 0.0, 0.0, True
    d0 = rates(state, 0)
    for i in range(taken):
        k1 = d0
        k2 = rates(state + 0.5 * h * k1, 2 * i + 1)
        k3 = rates(state + 0.5 * h * k2, 2 * i + 1)
        k4 = rates(state + h * k3, 2 * i + 2)
        new = state + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        d1 = rates(new, 2 * i + 2)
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
        return sol, np.full((3, 3), np.inf)  # type: ignore[return-value]
    rss = float(np.sum((A @ sol - b) ** 2))
    s2 = rss / max(2 * n - 3, 1)
    with np.errstate(all="ignore"):
        try:
            cov = s2 * np.linalg.inv(A.T @ A)
        except np.linalg.LinAlgError:
            cov = np.full((3, 3), np.inf)
    return sol, cov  # type: ignore[return-value]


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


def _check_straight(whisker: Whisker) -> None:
    """Refuse a curved whisker: the classic stiffness is a straight cantilever's."""
    if whisker.rest_curvature != 0.0:
        raise TactileInputError(
            "whisker.rest_curvature: the classic estimate assumes a straight whisker, "
            f"got {whisker.rest_curvature!r} 1/m"
        )


def _sampled_onset_distance(kind: str, slope: float, var_slope: float,
                            whisker: Whisker) -> tuple[float, float] | None:  # fmt: skip
    """:func:`onset_distance` of a sampled stiffness: the root in ``(0, L_w]`` of
    ``q(d) = 1/|k|`` with ``q = C(d) / d^p`` (``p = 2`` rotation, ``1`` translation;
    nondimensional, increasing in ``d``) by Brent's method, ``C`` and ``C' = 2 int_0^d
    (d - s) / EI`` by adaptive quadrature, and the variance through ``dk/dd = -q'/q^2``;
    ``None`` where ``q(L_w) < 1/|k|`` (beyond the tip)."""
    from scipy.integrate import quad
    from scipy.optimize import brentq

    ei = whisker.profile.ei
    p = 2 if kind == "rotation" else 1
    scale = whisker.EI / whisker.length ** (3 - p)  # of k: C(d) ~ d^3 / EI
    k = abs(slope) / scale

    def moments(d: float) -> tuple[float, float]:
        c = quad(lambda s: (d - s) ** 2 / float(ei(np.asarray(s))), 0.0, d, epsabs=0.0,
                 epsrel=1e-13, limit=200)[0]  # fmt: skip
        dc = quad(lambda s: 2.0 * (d - s) / float(ei(np.asarray(s))), 0.0, d, epsabs=0.0,
                  epsrel=1e-13, limit=200)[0]  # fmt: skip
        return c, dc

    def excess(d: float) -> float:
        return moments(d)[0] / d**p - 1.0 / k

    if excess(1.0) < 0.0:
        return None
    d = brentq(excess, 1e-9, 1.0, xtol=1e-14, rtol=1e-14)
    c, dc = moments(d)
    q, dq = c / d**p, dc / d**p - p * c / d ** (p + 1)
    dk_dd = -dq / (q * q) * scale / whisker.length  # N·m/rad or N per m
    return d * whisker.length, var_slope / dk_dd**2


def onset_distance(
    kind: str, slope: float, var_slope: float, whisker: Whisker
) -> tuple[float, float] | None:
    """Contact distance of a small-deflection onset slope, and its variance.

    The slope ``k`` is inverted through the small-deflection stiffness of the linear
    taper (module docstring), ``a = 1 - 1/taper``; a sampled stiffness
    (``Whisker.stiffness``) numerically (:func:`_sampled_onset_distance`). With the
    uniform whisker's distance ``d_0`` (Solomon & Hartmann):

    * rotation, ``k = 3 EI_0 (1 - a d / L_w) / d``: ``d_0 = 3 EI_0 / |k|`` and
      ``d = d_0 / (1 + a d_0 / L_w)``;
    * translation, ``k = 3 EI_0 (1 - a d / L_w) / d^2``: ``d_0 = sqrt(3 EI_0 / |k|)``
      and ``d = d_0 / (b + sqrt(1 + b^2))`` with ``b = a d_0 / (2 L_w)`` (the positive
      root of ``|k| d^2 + 3 EI_0 a d / L_w - 3 EI_0 = 0``, without cancellation).

    For the uniform whisker (``a = 0``) both are exactly ``d = d_0``. The variance is the
    slope's through ``dd/dk``: ``var_d = (dd/dd_0)^2 var_d0`` with
    ``var_d0 = (d_0 / k)^2 var_k`` (rotation) or ``(d_0 / (2 k))^2 var_k`` (translation),
    and ``dd/dd_0 = (d / d_0)^2`` (rotation) or ``(d / d_0)^2 / sqrt(1 + b^2)``
    (translation).

    Parameters
    ----------
    kind : {"rotation", "translation"}
        The control: the base angle, or the base's displacement across the whisker.
    slope : float
        ``k = dM/dtheta`` (N·m/rad) or ``dM/du`` (N), nonzero (either sign).
    var_slope : float
        Its variance, (N·m/rad)² or N².
    whisker : Whisker
        Length (m), base ``EI`` (N·m²) and taper; straight (``rest_curvature = 0``).

    Returns
    -------
    (distance, variance) or None
        ``d`` (m) and its variance (m²); ``None`` for a tapered whisker whose slope is at
        most the stiffness of a contact at the tip (``3 EI_0 / (taper L_w)`` in rotation,
        ``3 EI_0 / (taper L_w^2)`` in translation), where ``d >= L_w``: beyond the tip.
        The uniform whisker's ``d`` is returned as Solomon & Hartmann's formula gives it,
        beyond the tip too.

    Raises
    ------
    TactileInputError
        For another ``kind``, or a whisker with a rest curvature.
    """
    _check_straight(whisker)
    if kind not in ("rotation", "translation"):
        raise TactileInputError(f"kind: must be 'rotation' or 'translation', got {kind!r}")
    if whisker.stiffness:
        return _sampled_onset_distance(kind, slope, var_slope, whisker)
    EI, L = whisker.EI, whisker.length
    a = 1.0 - 1.0 / whisker.taper  # EI(s) = EI_0 (1 - a s / L_w)^4
    if kind == "rotation":
        r0 = 3.0 * EI / abs(slope)
        var_r0 = r0 * r0 * var_slope / slope**2
        r = r0 / (1.0 + a * r0 / L)
        dr_dr0 = (r / r0) ** 2
    else:
        r0 = math.sqrt(3.0 * EI / abs(slope))
        var_r0 = 0.25 * r0 * r0 * var_slope / slope**2
        b = 0.5 * a * r0 / L
        root = math.sqrt(1.0 + b * b)
        r = r0 / (b + root)
        dr_dr0 = (r / r0) ** 2 / root
    if a > 0.0 and r >= L:
        return None
    return r, dr_dr0 * dr_dr0 * var_r0


def classic_point(
    kind: str, base: Array, moment: Array, whisker: Whisker
) -> tuple[Array, Array] | None:
    """Solomon & Hartmann's contact point from the first contact frames.

    The line of :func:`onset_line` gives the onset and the slope, the slope the distance
    ``d`` (:func:`onset_distance`, a uniform or linearly tapered straight whisker), and
    the point is ``d`` along the whisker at onset.

    Parameters
    ----------
    kind : {"rotation", "translation"}
        The episode's motion.
    base : ndarray, shape (n, 3)
        Base poses of the frames (m, m, rad), ``n >= 3``.
    moment : ndarray, shape (n,)
        Measured base moments, N·m.
    whisker : Whisker
        Length (m), base ``EI`` (N·m²) and taper; straight (``rest_curvature = 0``).

    Returns
    -------
    (point, covariance) or None
        The point (m, world) and its covariance from the line fit's uncertainty; ``None``
        where :func:`onset_line` has no line or :func:`onset_distance` no distance (a
        tapered whisker's point beyond its tip).

    Raises
    ------
    TactileInputError
        For a whisker with a rest curvature.
    """
    _check_straight(whisker)
    line = onset_line(kind, base, moment)
    if line is None:
        return None
    onset, slope, cov_line = line
    distance = onset_distance(kind, slope, cov_line[1, 1], whisker)
    if distance is None:
        return None
    r, var_r = distance
    var_onset = cov_line[0, 0]
    if kind == "rotation":
        angle = onset
        origin = base[0, :2]
        across_var = r * r * var_onset
    else:
        angle = float(base[0, 2])
        nu = np.array([-math.sin(angle), math.cos(angle)])
        control0 = float(nu @ base[0, :2])
        origin = base[0, :2] + (onset - control0) * nu
        across_var = var_onset
    t = np.array([math.cos(angle), math.sin(angle)])
    nrm = np.array([-t[1], t[0]])
    point = origin + r * t
    cov = var_r * np.outer(t, t) + across_var * np.outer(nrm, nrm)
    return point, cov
