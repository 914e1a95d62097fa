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
from dataclasses import dataclass, field
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from tactile.mechanics.drive import Drive
from tactile.mechanics.elastica import segment

__all__ = [
    "Loads",
    "Slide",
    "Stick",
    "Tip",
    "clear_cache",
    "friction_chi",
    "tangent_terms",
    "whisker_shape",
]

_FD_STEP = 1e-7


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


class _Tangent(NamedTuple):
    """Tangent-contact terms at ``(P, s_c, chi_c)`` shared by the phases."""

    residual: tuple[float, float]  # D - delta
    d_dP: tuple[float, float]
    d_ds: tuple[float, float]
    theta: float  # Theta = theta_c - theta_b
    moment: float
    energy: float
    chord: tuple[float, float]  # base frame
    dtheta_dP: float
    dtheta_ds: float


_NAN = float("nan")
_UNDEFINED = _Tangent(
    (_NAN, _NAN), (_NAN, _NAN), (_NAN, _NAN), _NAN, _NAN, _NAN, (_NAN, _NAN), _NAN, _NAN
)


@lru_cache(maxsize=4096)
def _tangent_terms(P: float, s_c: float, chi_c: float, radius: float, delta) -> _Tangent:  # type: ignore[no-untyped-def]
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


def tangent_terms(P, s_c, chi_c, radius, delta) -> _Tangent:  # type: ignore[no-untyped-def]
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

    def residual(
        self, x: NDArray[np.float64], drive: Drive
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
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

    def residual(
        self, x: NDArray[np.float64], drive: Drive
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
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

    def _terms(self, z: float, chi: float, tau: float, drive: Drive):  # type: ignore[no-untyped-def]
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

    def residual(
        self, x: NDArray[np.float64], drive: Drive
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Residual (2 floats) and forward-difference Jacobian (2 rows of 3)."""
        x = [float(v) for v in x]
        r0 = self._terms(*x, drive)[0]
        cols = []
        for j in range(3):
            h = _FD_STEP * (1.0 + abs(x[j]))
            xh = list(x)
            xh[j] += h
            rh = self._terms(*xh, drive)[0]
            cols.append(((rh[0] - r0[0]) / h, (rh[1] - r0[1]) / h))
        return r0, tuple(zip(*cols, strict=True))

    def penetration(self, x: NDArray[np.float64], drive: Drive) -> float:
        """``t_tip . n_disk``: must stay ``<= 0`` or the whisker cuts into the disk."""
        _, t, (nx, ny) = self._terms(float(x[0]), float(x[1]), float(x[2]), drive)
        return math.cos(t.theta) * nx + math.sin(t.theta) * ny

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


def whisker_shape(
    P: float,
    s_c: float,
    chi_c: float,
    base: tuple[float, float, float],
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
        v = p * (s_c - s)
        seg = segment(v, np.full_like(v, chi_c))
        full = segment(p * s_c, chi_c)
        theta_c = float(full.theta)
        c, sn = math.cos(theta_c), math.sin(theta_c)
        # r(s) = r(s_c) - Rot(Theta_c) A_hat(v) / p, with r(s_c) the chord to the contact.
        ax = (seg.chord_dev[0] + v) / p
        ay = seg.chord_dev[1] / p
        cx = ((full.chord_dev[0] + p * s_c) * c - full.chord_dev[1] * sn) / p
        cy = ((full.chord_dev[0] + p * s_c) * sn + full.chord_dev[1] * c) / p
        local = np.stack([cx - (c * ax - sn * ay), cy - (sn * ax + c * ay)], axis=1)
    if s_c < length:
        tip = local[-1] + (length - s_c) * np.array([math.cos(theta_c), math.sin(theta_c)])
        local = np.vstack([local, tip])
    cb, sb = math.cos(base[2]), math.sin(base[2])
    world = np.empty_like(local)
    world[:, 0] = base[0] + cb * local[:, 0] - sb * local[:, 1]
    world[:, 1] = base[1] + sb * local[:, 0] + cb * local[:, 1]
    return world
