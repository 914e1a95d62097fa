"""Equilibrium of a whisker against one round obstacle: the residuals of each contact phase.

Each phase is a frozen object with a residual ``r(x)`` over its unknowns plus the path
parameter, ``x = (u, tau)``, and its Jacobian, which
:mod:`tactile.mechanics.continuation` traces. The load magnitude enters as
``z = asinh(P)``: linear in ``P`` for small loads (onset), logarithmic for large ones, so
continuation steps stay relative when a load diverges (pinching, friction lock).

The obstacle lies on the whisker's left; loads are nondimensional (``EI = 1``, ``L = 1``).
See docs/mechanics.md for the derivation.

Phases
------
:class:`Slide`
    Tangent contact sliding with ``T = mu_eff N``; unknowns ``(z, s_c)``.
:class:`Stick`
    Tangent contact rolling without slip, slip coordinate ``xi = s_c - R theta_c`` frozen;
    unknowns ``(z, s_c, chi_c)``.
:class:`Tip`
    After pull-off: the tip rests on the disk (not tangent) and slides with
    ``T = mu_eff N``; unknowns ``(z, chi_c)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING, Any, Generic, NamedTuple, TypeVar, cast, overload

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar
from scipy.special import ellipk, ellipkinc

from tactile.mechanics.drive import Drive
from tactile.mechanics.elastica import segment

if TYPE_CHECKING:
    from tactile.mechanics.continuation import Vector

__all__ = [
    "Clearance",
    "Loads",
    "POINT_RADIUS",
    "Slide",
    "Stick",
    "Tip",
    "clear_cache",
    "clearance",
    "friction_chi",
    "tangent_terms",
    "whisker_shape",
]

_FD_STEP = 1e-7

#: A Python float (one state) or an array of them (a batch: :mod:`tactile.mechanics.batch`).
_F = TypeVar("_F", float, NDArray[np.float64])

#: ``(r, jac)`` of a phase: ``r`` ``n`` floats, ``jac`` ``n`` rows of ``n + 1`` floats.
Jacobian = tuple[Sequence[float], Sequence[Sequence[float]]]


def friction_chi(mu_eff: float) -> float:
    """Tangent angle at the contact measured from ``-F`` when ``T = mu_eff N`` (radians)."""
    return -(0.5 * math.pi + math.atan(mu_eff))


class Loads(NamedTuple):
    """Physical state at one point of a branch (nondimensional, world frame).

    Attributes
    ----------
    Fx, Fy : float
        Force the whisker exerts on its base (= contact force on the whisker), ``EI/L^2``.
    M : float
        Moment about the base point, counter-clockwise positive, ``EI/L``.
    normal_force, friction_force : float
        ``N >= 0`` and ``T`` (positive toward the tip along the contact tangent), ``EI/L^2``.
    contact_arc_length : float
        ``s_c``, units of ``L``.
    contact_angle : float
        Whisker tangent angle at the contact in the world frame, radians.
    strain_energy : float
        ``U``, units of ``EI/L``.
    slip_coordinate : float
        ``xi = s_c - R theta_disk``, the contact's position measured along the disk
        (units of ``L``); it changes only while the contact slides.
    chord : tuple of float
        Contact point minus base point in the world frame, units of ``L``.
    """

    Fx: float
    Fy: float
    M: float
    normal_force: float
    friction_force: float
    contact_arc_length: float
    contact_angle: float
    strain_energy: float
    slip_coordinate: float
    chord: tuple[float, float]


class _Tangent(NamedTuple, Generic[_F]):
    """Tangent-contact terms at ``(P, s_c, chi_c)`` shared by the phases (floats, or arrays
    of a batch's shape)."""

    residual: tuple[_F, _F]  # D - delta
    d_dP: tuple[_F, _F]
    d_ds: tuple[_F, _F]
    theta: _F  # Theta = theta_c - theta_b
    moment: _F
    energy: _F
    chord: tuple[_F, _F]  # base frame
    dtheta_dP: _F
    dtheta_ds: _F


_NAN = float("nan")
_UNDEFINED: _Tangent[float] = _Tangent(
    (_NAN, _NAN), (_NAN, _NAN), (_NAN, _NAN), _NAN, _NAN, _NAN, (_NAN, _NAN), _NAN, _NAN
)


@lru_cache(maxsize=4096)
def _tangent_terms(
    P: float, s_c: float, chi_c: float, radius: float, delta: Sequence[float]
) -> _Tangent[float]:
    """:func:`tangent_terms` for scalars, for either sign of ``P``.

    Cached: the events at an accepted point, and the loads assembled after the trace,
    reuse the residual's evaluation there.
    """
    if P == 0.0:  # the unloaded state: the closed form is 0/0 there (undefined tangent)
        return _UNDEFINED
    if P < 0.0:
        # A pulling force is a pushing one along the opposite direction: F = -P t(gamma)
        # = |P| t(gamma) = -|P| t(gamma + pi). Evaluating it this way keeps the residual
        # smooth through P = 0, where the contact releases.
        t = _tangent_terms(-P, s_c, _wrap(chi_c + math.pi), radius, delta)
        return t._replace(d_dP=(-t.d_dP[0], -t.d_dP[1]), dtheta_dP=-t.dtheta_dP)
    return tangent_terms(P, s_c, chi_c, radius, delta)


def clear_cache() -> None:
    """Forget memoised residual evaluations (for timing runs that must not reuse them)."""
    _tangent_terms.cache_clear()


@overload
def tangent_terms(
    P: float, s_c: float, chi_c: float, radius: float, delta: Sequence[float]
) -> _Tangent[float]: ...
@overload
def tangent_terms(
    P: NDArray[np.float64],
    s_c: NDArray[np.float64],
    chi_c: NDArray[np.float64],
    radius: NDArray[np.float64],
    delta: Sequence[NDArray[np.float64]],
) -> _Tangent[NDArray[np.float64]]: ...
def tangent_terms(P: Any, s_c: Any, chi_c: Any, radius: Any, delta: Any) -> Any:
    """Centre mismatch of a tangent contact and its partials in ``(P, s_c)``.

    The modelled centre is ``c = r(s_c) + R nu(theta_c)``; it is compared with the drive's
    centre ``(1, R) + delta`` as ``D(P, s_c) - delta`` where
    ``D = Delta/p + (s_c - 1, 0) + R (-sin Theta, cos Theta - 1)`` and
    ``Delta = Rot(Theta) A_hat - (q, 0)`` is formed from cancellation-free pieces.

    Parameters
    ----------
    P, s_c, chi_c, radius : float or ndarray, shape (n,)
        Load magnitude ``> 0`` (``EI/L^2``), contact arc length (``L``), ``chi_c`` (rad)
        and obstacle radius (``L``).
    delta : pair of float or ndarray
        The drive's centre deviation in the base frame (``L``).

    Returns
    -------
    _Tangent
        Fields of the inputs' shape (scalars stay scalars).
    """
    scalar = isinstance(P, float)
    p = math.sqrt(P) if scalar else np.sqrt(P)
    q = p * s_c
    seg = segment(q, chi_c)
    hs, hc = seg.half_sin, seg.half_cos
    sin_t, cos_t1 = 2.0 * hs * hc, -2.0 * hs * hs
    cos_t = 1.0 + cos_t1
    dev1, dev2 = seg.chord_dev
    d1 = cos_t * dev1 - sin_t * dev2 + q * cos_t1
    d2 = sin_t * dev1 + cos_t * dev2 + q * sin_t
    big_dx = d1 / p + (s_c - 1.0) - radius * sin_t
    big_dy = d2 / p + radius * cos_t1
    mh = seg.moment_hat
    jx, jy = -d2, d1 + q
    d_ds = (1.0 + mh * (jx - p * radius * cos_t), mh * (jy - p * radius * sin_t))
    d_dp = (
        (-d1 / (p * p) + s_c * mh * (jx / p - radius * cos_t)) / (2.0 * p),
        (-d2 / (p * p) + s_c * mh * (jy / p - radius * sin_t)) / (2.0 * p),
    )
    return _Tangent(
        (big_dx - delta[0], big_dy - delta[1]),
        d_dp,
        d_ds,
        2.0 * (math.atan2(hs, hc) if scalar else np.arctan2(hs, hc)),
        p * mh,
        p * seg.energy_hat,
        ((d1 + q) / p, d2 / p),
        mh * s_c / (2.0 * p),
        mh * p,
    )


def _wrap(angle: float) -> float:
    """Angle wrapped into ``(-pi, pi]``."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


def _world_loads(
    drive: Drive,
    tau: float,
    P: float,
    chi_c: float,
    theta: float,
    moment: float,
    energy: float,
    chord: tuple[float, float],
    s_c: float,
    normal_dir: float,
) -> Loads:
    """Assemble :class:`Loads` from base-frame quantities.

    ``normal_dir`` is the angle (base frame) of the whisker tangent at the contact for
    tangent contact, or of the disk tangent for tip contact: ``N`` and ``T`` are measured
    in that frame.
    """
    pose, _ = drive.base_pose(tau)
    th_b = float(pose[2])
    # Force on the whisker: F = -P t(gamma), gamma = Theta - chi_c in the base frame.
    gamma = th_b + theta - chi_c
    fx, fy = -P * math.cos(gamma), -P * math.sin(gamma)
    a = th_b + normal_dir
    friction = fx * math.cos(a) + fy * math.sin(a)
    normal = fx * math.sin(a) - fy * math.cos(a)
    c, s = math.cos(th_b), math.sin(th_b)
    chord_w = (c * chord[0] - s * chord[1], s * chord[0] + c * chord[1])
    xi = s_c - drive.radius * (th_b + normal_dir)
    return Loads(fx, fy, moment, normal, friction, s_c, th_b + theta, energy, xi, chord_w)


@dataclass(frozen=True)
class Slide:
    """Tangent contact sliding with ``T = mu_eff N``. Unknowns ``x = (z, s_c, tau)``.

    Parameters
    ----------
    mu_eff : float
        ``+mu`` while the contact slides outward along the whisker (``d xi > 0``),
        ``-mu`` inward.
    """

    mu_eff: float
    #: Fixed ``chi_c`` of the phase (radians), from :func:`friction_chi`.
    chi: float = field(init=False)
    name = "slide"
    n = 2

    def __post_init__(self) -> None:
        object.__setattr__(self, "chi", friction_chi(self.mu_eff))

    def residual(self, x: Vector, drive: Drive) -> Jacobian:
        """Residual (2 floats) and Jacobian (2 rows of 3) at ``x = (z, s_c, tau)``."""
        z, s_c, tau = x
        delta, ddelta = drive.offset(tau)
        t = _tangent_terms(math.sinh(z), s_c, self.chi, drive.radius, delta)
        dz = math.cosh(z)
        jac = (
            (t.d_dP[0] * dz, t.d_ds[0], -ddelta[0]),
            (t.d_dP[1] * dz, t.d_ds[1], -ddelta[1]),
        )
        return t.residual, jac

    def slip_gradient(self, x: NDArray[np.float64], drive: Drive) -> NDArray[np.float64]:
        """Gradient of the slip coordinate ``xi`` with respect to ``x``, shape (3,)."""
        z, s_c, tau = x
        return _xi_gradient(z, s_c, self.chi, tau, drive)

    def loads(self, x: NDArray[np.float64], drive: Drive) -> Loads:
        """Physical state at ``x``."""
        z, s_c, tau = x
        return _tangent_loads(math.sinh(z), s_c, self.chi, tau, drive)

    def clearance(self, x: NDArray[np.float64], drive: Drive) -> Clearance:
        """:func:`clearance` of the state at ``x``."""
        z, s_c, tau = x
        return _tangent_clearance(math.sinh(z), s_c, self.chi, tau, drive)


def _unloaded(s_c: float, tau: float, drive: Drive) -> Loads:
    """The straight, unloaded whisker touching at ``s_c`` (where the contact releases)."""
    th = drive.base_pose(tau)[0][2]
    chord = (s_c * math.cos(th), s_c * math.sin(th))
    return Loads(0.0, 0.0, 0.0, 0.0, 0.0, s_c, th, 0.0, s_c - drive.radius * th, chord)


def _tangent_loads(P: float, s_c: float, chi: float, tau: float, drive: Drive) -> Loads:
    if P == 0.0:
        return _unloaded(s_c, tau, drive)
    delta, _ = drive.offset(tau)
    t = _tangent_terms(P, s_c, chi, drive.radius, delta)
    return _world_loads(drive, tau, P, chi, t.theta, t.moment, t.energy, t.chord, s_c, t.theta)


def _tangent_clearance(P: float, s_c: float, chi: float, tau: float, drive: Drive) -> Clearance:
    delta, _ = drive.offset(tau)
    t = _tangent_terms(P, s_c, chi, drive.radius, delta)
    centre = (1.0 + delta[0], drive.radius + delta[1])
    normal = (math.sin(t.theta), -math.cos(t.theta))
    return clearance(P, s_c, chi, t.theta, t.chord, centre, drive.radius, normal)


def _xi_gradient(z: float, s_c: float, chi: float, tau: float, drive: Drive) -> NDArray[np.float64]:
    """``d xi / d(z, s_c, tau)`` for ``xi = s_c - R (theta_b + Theta(sqrt(P) s_c))``."""
    delta, _ = drive.offset(tau)
    t = _tangent_terms(math.sinh(z), s_c, chi, drive.radius, delta)
    r = drive.radius
    _, dpose = drive.base_pose(tau)
    return np.array([-r * t.dtheta_dP * math.cosh(z), 1.0 - r * t.dtheta_ds, -r * dpose[2]])


@dataclass(frozen=True)
class Stick:
    """Tangent contact rolling without slip. Unknowns ``x = (z, s_c, chi_c, tau)``.

    Parameters
    ----------
    xi : float
        The frozen slip coordinate ``s_c - R theta_c`` (``theta_c`` in the world frame).
    """

    xi: float
    name = "stick"
    n = 3

    def residual(self, x: Vector, drive: Drive) -> Jacobian:
        """Residual (3 floats) and Jacobian (3 rows of 4) at ``x = (z, s_c, chi_c, tau)``."""
        z, s_c, chi, tau = x
        P, dz = math.sinh(z), math.cosh(z)
        delta, ddelta = drive.offset(tau)
        pose, dpose = drive.base_pose(tau)
        r = drive.radius
        t = _tangent_terms(P, s_c, chi, r, delta)
        h = _FD_STEP * (1.0 + abs(chi))
        th = _tangent_terms(P, s_c, chi + h, r, delta)
        res = (*t.residual, s_c - r * (pose[2] + t.theta) - self.xi)
        jac = (
            (t.d_dP[0] * dz, t.d_ds[0], (th.residual[0] - t.residual[0]) / h, -ddelta[0]),
            (t.d_dP[1] * dz, t.d_ds[1], (th.residual[1] - t.residual[1]) / h, -ddelta[1]),
            (
                -r * t.dtheta_dP * dz,
                1.0 - r * t.dtheta_ds,
                -r * (th.theta - t.theta) / h,
                -r * dpose[2],
            ),
        )
        return res, jac

    def loads(self, x: NDArray[np.float64], drive: Drive) -> Loads:
        """Physical state at ``x``."""
        z, s_c, chi, tau = x
        return _tangent_loads(math.sinh(z), s_c, chi, tau, drive)

    def clearance(self, x: NDArray[np.float64], drive: Drive) -> Clearance:
        """:func:`clearance` of the state at ``x``."""
        z, s_c, chi, tau = x
        return _tangent_clearance(math.sinh(z), s_c, chi, tau, drive)


@dataclass(frozen=True)
class Tip:
    """Tip contact after pull-off, sliding with ``T = mu_eff N`` along the disk.

    Unknowns ``x = (z, chi_c, tau)``, where ``chi_c`` is the tip tangent measured from
    ``-F``. ``N`` and ``T`` refer to the disk's normal and tangent at the contact point.

    Parameters
    ----------
    mu_eff : float
        Signed friction coefficient, as for :class:`Slide`.
    length : float
        Whisker length ``L_w`` (units of ``L``): the contact sits at the tip.
    """

    mu_eff: float
    length: float
    name = "tip"
    n = 2

    def _terms(
        self, z: float, chi: float, tau: float, drive: Drive
    ) -> tuple[tuple[float, float], _Tangent[float], tuple[float, float]]:
        delta, _ = drive.offset(tau)
        t = _tangent_terms(math.sinh(z), self.length, chi, 0.0, (0.0, 0.0))
        # Tip position relative to the disk centre (1, R) + delta, in the base frame.
        dx = t.chord[0] - 1.0 - delta[0]
        dy = t.chord[1] - drive.radius - delta[1]
        dist = math.hypot(dx, dy)
        nx, ny = dx / dist, dy / dist
        gamma = t.theta - chi
        fx, fy = -math.cos(gamma), -math.sin(gamma)
        res = (dist - drive.radius, (-ny * fx + nx * fy) - self.mu_eff * (nx * fx + ny * fy))
        return res, t, (nx, ny)

    def residual(self, x: Vector, drive: Drive) -> Jacobian:
        """Residual (2 floats) and Jacobian (2 rows of 3) at ``x = (z, chi_c, tau)``.

        The ``z`` and ``tau`` columns are analytic (from the segment's partials in ``P``
        and the drive's rate); only ``chi_c``, an angle of order one, is differenced. A
        difference in ``z`` would not do: on a long whisker the tip moves by ``1e5`` per
        unit of ``z`` at ``P ~ 1e-4``, and a step of ``1e-7`` already changes the
        Jacobian by 10 % where its rows are nearly dependent.
        """
        z, chi, tau = (float(v) for v in x)
        P, dz = math.sinh(z), math.cosh(z)
        _, ddelta = drive.offset(tau)
        res, t, (nx, ny) = self._terms(z, chi, tau, drive)
        h = _FD_STEP * (1.0 + abs(chi))
        th = _tangent_terms(P, self.length, chi + h, 0.0, (0.0, 0.0))
        # Per unknown: (d tip_x, d tip_y, d theta) and the centre's motion (d delta).
        rates = (
            ((t.d_dP[0] * dz, t.d_dP[1] * dz), t.dtheta_dP * dz, (0.0, 0.0)),
            (((th.chord[0] - t.chord[0]) / h, (th.chord[1] - t.chord[1]) / h),
             (th.theta - t.theta) / h, (0.0, 0.0)),
            ((0.0, 0.0), 0.0, ddelta),
        )  # fmt: skip
        dist = res[0] + drive.radius
        gamma = t.theta - chi
        fx, fy = -math.cos(gamma), -math.sin(gamma)
        mu = self.mu_eff
        rows: tuple[list[float], list[float]] = ([], [])
        for j, (dtip, dtheta, dcentre) in enumerate(rates):
            ddx, ddy = dtip[0] - dcentre[0], dtip[1] - dcentre[1]
            ddist = nx * ddx + ny * ddy
            dnx, dny = (ddx - nx * ddist) / dist, (ddy - ny * ddist) / dist
            dgamma = dtheta - (1.0 if j == 1 else 0.0)
            dfx, dfy = -fy * dgamma, fx * dgamma
            cross = dnx * fy - dny * fx + nx * dfy - ny * dfx
            dot = dnx * fx + dny * fy + nx * dfx + ny * dfy
            rows[0].append(ddist)
            rows[1].append(cross - mu * dot)
        return res, (tuple(rows[0]), tuple(rows[1]))

    def penetration(self, x: NDArray[np.float64], drive: Drive) -> float:
        """``t_tip . n_disk``: must stay ``<= 0`` or the whisker cuts into the disk."""
        _, t, (nx, ny) = self._terms(float(x[0]), float(x[1]), float(x[2]), drive)
        return math.cos(t.theta) * nx + math.sin(t.theta) * ny

    def push(self, x: NDArray[np.float64], drive: Drive) -> float:
        """``n_disk . f``: the direction of the force on the tip along the disk's outward
        normal. The friction residual holds for ``f`` and ``-f`` alike; ``> 0`` is the disk
        pushing (``N > 0`` for ``P > 0``). On a continuous branch it cannot reach 0 while
        ``P > 0`` (``N = 0`` would make ``T = mu N = 0`` and the force vanish)."""
        z, chi, tau = (float(v) for v in x)
        _, t, (nx, ny) = self._terms(z, chi, tau, drive)
        gamma = t.theta - chi
        return -(nx * math.cos(gamma) + ny * math.sin(gamma))

    def clearance(self, x: NDArray[np.float64], drive: Drive) -> Clearance:
        """:func:`clearance` of the state at ``x`` (the whole whisker is loaded)."""
        z, chi, tau = (float(v) for v in x)
        _, t, normal = self._terms(z, chi, tau, drive)
        delta, _ = drive.offset(tau)
        centre = (1.0 + delta[0], drive.radius + delta[1])
        return clearance(
            math.sinh(z), self.length, chi, t.theta, t.chord, centre, drive.radius, normal
        )

    def disk_angle(self, x: NDArray[np.float64], drive: Drive) -> float:
        """Angle of the disk tangent at the contact point in the base frame (radians)."""
        _, _, (nx, ny) = self._terms(float(x[0]), float(x[1]), float(x[2]), drive)
        return math.atan2(nx, -ny)

    def loads(self, x: NDArray[np.float64], drive: Drive) -> Loads:
        """Physical state at ``x``; ``contact_angle`` is the whisker's tip angle."""
        z, chi, tau = x.tolist()
        if z == 0.0:
            return _unloaded(self.length, tau, drive)
        _, t, _ = self._terms(z, chi, tau, drive)
        alpha = self.disk_angle(x, drive)
        return _world_loads(
            drive, tau, math.sinh(z), chi, t.theta, t.moment, t.energy, t.chord, self.length, alpha
        )


class Clearance(NamedTuple):
    """How the loaded whisker lies relative to the obstacle away from the contact point.

    Attributes
    ----------
    gap : float
        A lower bound on ``min |r(s) - c| - R`` over the loaded part outside the contact's
        own neighbourhood (units of ``L``); ``inf`` when the shape is certified clear, or
        for a point obstacle. It is the exact minimum (to about 1e-15) whenever it is
        smaller than the sampling resolution, in particular whenever it is negative: then
        the whisker passes through the obstacle there.
    arc_length : float or None
        Arc length from the base of the point closest to the obstacle found (units of
        ``L``); ``None`` when certified without sampling the shape.
    winding : float
        The angle (rad) that the whisker sweeps, seen from the disk centre, from its base to
        the contact. It changes continuously along a branch except where the whisker
        crosses the centre, where it jumps by ``2 pi``; ``|winding| > pi`` means that the
        whisker has crossed the obstacle (also between two states that each clear it, as
        a small disk can be passed over in one step) or wraps more than half round it.
    """

    gap: float
    arc_length: float | None
    winding: float


#: Obstacles at most this small (units of ``L``) are points: no surface for a tip to slide
#: on, and no interior for the whisker to enter (only to sweep across).
POINT_RADIUS = 1e-9

#: Arc-length samples of the loaded part when the cheap certificate does not apply.
_CLEARANCE_SAMPLES = 64

#: Local minima of the samples refined by Brent's method, closest first.
_CLEARANCE_REFINE = 4

#: Slack on ``-t . n >= 0`` at the contact in the certificate: zero for tangent contact
#: up to the residual tolerance (1e-10), kept by the tip-wrap event in the tip phase.
_ANGLE_SLACK = 1e-8


def clearance(
    P: float,
    s_c: float,
    chi_c: float,
    theta_c: float,
    chord: Sequence[float],
    centre: Sequence[float],
    radius: float,
    normal: Sequence[float],
) -> Clearance:
    """Where the loaded whisker lies relative to the disk, away from the contact point.

    The single-contact model knows nothing of the disk except at the contact: a state can
    meet every equation while the whisker passes through the obstacle elsewhere, which is
    physically a second contact with the same obstacle. The straight part beyond a tangent
    contact cannot do so (a tangent line touches a circle once), nor does the tip phase
    have one, so only the loaded part ``0 <= s <= s_c`` is checked, cheapest first:

    1. **Certificate, no sampling.** For ``v = sqrt(P) (s_c - s)`` below ``2K(k)`` the
       curvature keeps one sign (the pendulum's turning points are ``v = 2 j K``), so with
       total turning ``|Theta_c| <= pi`` the loaded part is a convex arc inside the
       triangle of its chord and end tangents, hence inside the cone at the contact ``p``
       spanned by ``-t(theta_c)`` and ``b - p``. When both directions point out of the
       disk (``n . (b - p) >= 0`` and ``-t . n >= 0``, ``n`` the disk's outward normal at
       ``p``) the cone, and the arc, miss the open disk; the cone is convex, so the winding
       is the principal angle between ``b - c`` and ``p - c``. A convex arc turning by up
       to ``2 pi`` is split into two halves, certified the same way
       (:func:`_convex_winding`). This covers ordinary states.
    2. **Bound from samples.** Within arc distance ``u0`` of the contact the curvature is at
       most ``P u`` (the moment is the force times a lever arm of at most ``u``), so the
       tangent turns by at most ``P u^2 / 2`` and the curve moves toward the centre by at
       most ``P u^3 / 6`` while moving ``u cos(1/2)`` along; for ``u <= u0 = min(1/sqrt(P),
       2 / (R P))`` this keeps it outside. Points with ``s <= |b - c| - R`` are outside by
       the triangle inequality. The rest is sampled at :data:`_CLEARANCE_SAMPLES` points;
       between samples ``h`` apart, ``|r(s) - c| >= rho = (d_i + d_(i+1) - h) / 2``
       (arc length bounds distance), a rigorous lower bound, and the angle swept there is at
       most ``h / rho``, so the winding is the sum of principal differences (an interval
       where ``h / rho`` is not below ``pi`` is sampled again, finer).
    3. **Exact minimum.** Where the bound is not positive, the sampled local minima
       (at most :data:`_CLEARANCE_REFINE`) are refined by bounded Brent minimisation of
       ``|r(s) - c| - R`` on the two intervals around each.

    A point obstacle (``radius <= POINT_RADIUS``) cannot be entered, but the whisker can still sweep
    across it: ``gap`` is then ``inf`` and the crossing shows in ``winding``.

    Parameters
    ----------
    P, s_c, chi_c : float
        Load magnitude (``EI/L^2``, either sign), loaded arc length (``L``) and ``chi_c``
        (rad), as in :func:`tactile.mechanics.elastica.segment`.
    theta_c : float
        Tangent angle at the loaded point relative to the base tangent, ``Theta_c`` (rad).
    chord : pair of float
        The loaded point ``r(s_c)`` in the base frame (base at the origin, clamped tangent
        along ``x``), units of ``L``.
    centre : pair of float
        Disk centre in the base frame, units of ``L``.
    radius : float
        Disk radius ``R >= 0``, units of ``L``; at most :data:`POINT_RADIUS` is a point.
    normal : pair of float
        The disk's outward unit normal at the contact, base frame (for tangent contact
        ``(sin Theta_c, -cos Theta_c)``, exact where ``p - c`` is not, for a tiny disk).

    Returns
    -------
    Clearance
    """
    cx, cy = centre
    px, py = chord
    tx, ty = math.cos(theta_c), math.sin(theta_c)
    if radius <= POINT_RADIUS:
        # The whisker reaches a point along -t: that is its direction seen from the point.
        radius, normal = 0.0, (-tx, -ty)
    n = normal
    end = math.atan2(n[1], n[0])
    start = math.atan2(-cy, -cx)
    if P == 0.0:  # straight: it touches the disk at p only, arriving from outside
        return Clearance(math.inf, None, _wrap(end - start))
    if P < 0.0:  # a pulling force, as a pushing one of opposite direction
        P, chi_c = -P, _wrap(chi_c + math.pi)
    p = math.sqrt(P)
    if -(tx * n[0] + ty * n[1]) >= -_ANGLE_SLACK:
        winding = _convex_winding(p, s_c, chi_c, theta_c, chord, centre, radius, n, start)
        if winding is not None:
            return Clearance(math.inf, None, winding)
    s_lo = max(0.0, math.hypot(cx, cy) - radius)
    near = min(s_c, 1.0 / p, math.inf if radius == 0.0 else 2.0 / (radius * P))
    s_hi = max(s_c - near, s_lo)
    s = np.linspace(s_lo, s_hi, _CLEARANCE_SAMPLES)

    def distance(s: float | NDArray[np.float64]) -> tuple[Any, Any]:
        x, y = _loaded_points(p, s_c, chi_c, s, theta_c, chord)
        return np.hypot(x - cx, y - cy), np.arctan2(y - cy, x - cx)

    dc, angle = distance(s)
    h = float(s[1] - s[0])
    rho = 0.5 * (dc[:-1] + dc[1:] - h)
    steps = _wrap_array(np.diff(angle))
    coarse = np.flatnonzero(h >= math.pi * rho)
    for i in coarse:  # the curve passes close to the centre: finer samples there
        _, fine = distance(np.linspace(s[i], s[i + 1], 17))
        steps[i] = float(np.sum(_wrap_array(np.diff(fine))))
    winding = _wrap(angle[0] - start) + float(np.sum(steps)) + _wrap(end - angle[-1])
    if radius == 0.0 or s_lo >= s_hi:
        return Clearance(math.inf, float(s[int(np.argmin(dc))]), winding)
    d = dc - radius
    bound = rho - radius
    lowest = int(np.argmin(bound))
    if bound[lowest] > 0.0:
        return Clearance(float(bound[lowest]), float(s[lowest]), winding)
    # Sampled local minima next to an interval whose bound is not positive.
    padded = np.concatenate([[np.inf], d, [np.inf]])
    local = (padded[1:-1] <= padded[:-2]) & (padded[1:-1] <= padded[2:])
    flagged = np.zeros(len(d), dtype=bool)
    flagged[:-1] |= bound <= 0.0
    flagged[1:] |= bound <= 0.0
    picks = np.flatnonzero(local & flagged)
    if picks.size == 0:  # ties: fall back on the lowest sample
        picks = np.array([int(np.argmin(d))])
    picks = picks[np.argsort(d[picks])][:_CLEARANCE_REFINE]
    best = (float(d[picks[0]]), float(s[picks[0]]))
    for j in picks:
        lo, hi = float(s[max(int(j) - 1, 0)]), float(s[min(int(j) + 1, len(s) - 1)])
        opt = minimize_scalar(
            lambda v: float(distance(float(v))[0]) - radius,
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-10 * (1.0 + s_c)},
        )
        if opt.fun < best[0]:
            best = (float(opt.fun), float(opt.x))
    return Clearance(best[0], best[1], winding)


def _convex_winding(
    p: float,
    s_c: float,
    chi_c: float,
    theta_c: float,
    chord: Sequence[float],
    centre: Sequence[float],
    radius: float,
    n: Sequence[float],
    start: float,
) -> float | None:
    """Stage 1 of :func:`clearance`: the winding if the loaded part is certified clear.

    Needs the arc convex (``q = p s_c <= 2K``). With ``|Theta_c| <= pi`` the arc lies in
    the cone at ``p`` spanned by ``-t(theta_c)`` and ``b - p``. With
    ``pi < |Theta_c| < 2 pi`` it is split where its tangent has turned halfway,
    ``theta_m = Theta_c / 2`` (there ``chi = (chi_c + chi(q)) / 2``, so
    ``sin(chi/2) = k_s cd(v_m)`` gives ``v_m = K - F(asin(cd v_m))``): the half next to
    the contact lies in the cone at ``p`` spanned by ``-t`` and ``r_m - p``, the half at the
    base in the triangle of ``b``, ``r_m`` and the intersection of their tangents. Each
    piece lies in a convex set that misses the disk (for a point, its interior misses it),
    so its winding is a principal angle difference.

    ``n`` is the disk's outward normal at ``p`` (``-t`` for a point obstacle, ``radius``
    then 0) and ``start`` the angle of ``b - c``. Returns ``None`` when the certificate
    does not apply.
    """
    cx, cy = centre
    px, py = chord
    q = p * s_c
    ks = math.sin(0.5 * chi_c)
    m = ks * ks
    if q > math.pi and not (m < 1.0 and q <= 2.0 * float(ellipk(m))):
        return None
    end = math.atan2(n[1], n[0])
    if abs(theta_c) <= math.pi:
        if radius > 0.0 and px * n[0] + py * n[1] > 0.0:
            return None
        return _wrap(end - start)
    if abs(theta_c) >= 2.0 * math.pi - 0.1:  # the base half's triangle is unbounded
        return None
    chi_m = chi_c - 0.5 * theta_c
    ratio = min(1.0, max(-1.0, math.sin(0.5 * chi_m) / ks))
    v_m = float(ellipk(m)) - float(ellipkinc(math.asin(ratio), m))
    xm, ym = _loaded_points(p, s_c, chi_c, s_c - v_m / p, theta_c, chord)
    if radius > 0.0 and (xm - px) * n[0] + (ym - py) * n[1] < 0.0:
        return None
    th_m = 0.5 * theta_c
    # The tangent at the base (along x) meets the tangent at r_m at (xm - along cos, 0).
    along = ym / math.sin(th_m)
    corner = (xm - along * math.cos(th_m), 0.0)
    if not (along >= 0.0 and corner[0] >= 0.0):
        return None
    if not _triangle_distance(centre, (0.0, 0.0), (xm, ym), corner) > radius:
        return None
    middle = math.atan2(ym - cy, xm - cx)
    return _wrap(end - middle) + _wrap(middle - start)


def _wrap_array(angle: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`_wrap` for arrays."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


def _triangle_distance(
    c: Sequence[float], a: Sequence[float], b: Sequence[float], d: Sequence[float]
) -> float:
    """Distance from point ``c`` to the closed triangle ``a, b, d`` (0 inside)."""

    def cross(o: Sequence[float], u: Sequence[float], v: Sequence[float]) -> float:
        return (u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0])

    signs = (cross(a, b, c), cross(b, d, c), cross(d, a, c))
    if all(v >= 0.0 for v in signs) or all(v <= 0.0 for v in signs):
        return 0.0
    return min(_segment_distance(c, a, b), _segment_distance(c, b, d), _segment_distance(c, d, a))


def _segment_distance(c: Sequence[float], a: Sequence[float], b: Sequence[float]) -> float:
    """Distance from point ``c`` to the segment ``a b``."""
    ux, uy = b[0] - a[0], b[1] - a[1]
    wx, wy = c[0] - a[0], c[1] - a[1]
    length2 = ux * ux + uy * uy
    f = 0.0 if length2 == 0.0 else min(1.0, max(0.0, (wx * ux + wy * uy) / length2))
    return math.hypot(wx - f * ux, wy - f * uy)


@overload
def _loaded_points(
    p: float, s_c: float, chi_c: float, s: float, theta_c: float, chord: Sequence[float]
) -> tuple[float, float]: ...
@overload
def _loaded_points(
    p: float,
    s_c: float,
    chi_c: float,
    s: NDArray[np.float64],
    theta_c: float,
    chord: Sequence[float],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
def _loaded_points(p: float, s_c: float, chi_c: float, s: float | NDArray[np.float64],
                   theta_c: float, chord: Sequence[float]) -> tuple[Any, Any]:  # fmt: skip
    """Base-frame points ``r(s)`` of the loaded part, ``0 <= s <= s_c`` (units of ``L``).

    ``r(s) = r(s_c) - Rot(Theta_c) A_hat(v) / p`` with ``v = p (s_c - s)`` and
    ``p = sqrt(P) > 0`` (docs/mechanics.md): ``theta_c`` is ``Theta_c`` and ``chord`` is
    ``r(s_c)``, both in the base frame. ``s`` is a float (the scalar, faster path of
    :func:`~tactile.mechanics.elastica.segment`) or an array of shape ``(n,)``; the
    result is a pair of the same shape.
    """
    v = p * (s_c - s)
    seg = segment(v, chi_c if isinstance(v, float) else np.full_like(v, chi_c))
    ax = (seg.chord_dev[0] + v) / p
    ay = seg.chord_dev[1] / p
    c, sn = math.cos(theta_c), math.sin(theta_c)
    return chord[0] - (c * ax - sn * ay), chord[1] - (sn * ax + c * ay)


def whisker_shape(
    P: float,
    s_c: float,
    chi_c: float,
    base: Sequence[float],
    length: float,
    n: int = 65,
) -> NDArray[np.float64]:
    """Points along the deformed whisker, base to tip, in the world frame.

    Parameters
    ----------
    P, s_c, chi_c : float
        Load magnitude (``EI/L^2``), loaded arc length (``L``) and ``chi_c`` (rad) of the
        state, as in :func:`tactile.mechanics.elastica.segment`.
    base : tuple of float
        Base pose ``(x_b, y_b, theta_b)`` (``L``, ``L``, rad).
    length : float
        Whisker length ``L_w`` (``L``); beyond ``s_c`` the whisker is straight.
    n : int
        Points on the loaded part (the straight part adds its tip).

    Returns
    -------
    ndarray, shape (n + 1, 2) or (n, 2)
        Positions in units of ``L``; the tip point is added when ``s_c < L_w``.
    """
    if P < 0.0:
        P, chi_c = -P, _wrap(chi_c + math.pi)
    s = np.linspace(0.0, s_c, n)
    if P == 0.0:
        local = np.stack([s, np.zeros_like(s)], axis=1)
        theta_c = 0.0
    else:
        p = math.sqrt(P)
        full = segment(p * s_c, chi_c)
        theta_c = float(full.theta)
        c, sn = math.cos(theta_c), math.sin(theta_c)
        cx = ((full.chord_dev[0] + p * s_c) * c - full.chord_dev[1] * sn) / p
        cy = ((full.chord_dev[0] + p * s_c) * sn + full.chord_dev[1] * c) / p
        # The scalar path of segment gives floats.
        chord = cast("tuple[float, float]", (cx, cy))
        local = np.stack(_loaded_points(p, s_c, chi_c, s, theta_c, chord), axis=1)
    if s_c < length:
        tip = local[-1] + (length - s_c) * np.array([math.cos(theta_c), math.sin(theta_c)])
        local = np.vstack([local, tip])
    cb, sb = math.cos(base[2]), math.sin(base[2])
    world = np.empty_like(local)
    world[:, 0] = base[0] + cb * local[:, 0] - sb * local[:, 1]
    world[:, 1] = base[1] + sb * local[:, 0] + cb * local[:, 1]
    return world
