"""Onset coordinates: an obstacle as its first touch with a whisker sees it.

The first contact frames of an episode fix where the undeformed whisker first touched
the obstacle (the distance ``L`` from the base and the control at that moment) long
before they fix the radius: in world parameters ``(x, y, R)`` the estimate lies in a
long, narrow valley along which the centre moves with the radius. Relative to an
*anchor* (a base pose and a motion), the coordinates

    u = (log(L / l), onset, log(m)[, mu]),     m = R / L,

straighten that valley (``L`` and the onset are then nearly independent of ``m``), so the
fits and the filter work in them (``l`` is the anchor's length scale, the whisker length).
``log L`` and ``log m`` keep both positive. With the anchor's base point ``b``, tangent
``t(a) = (cos a, sin a)``, left normal ``nu(a) = (-sin a, cos a)`` and side ``sigma``
(``+1``: the obstacle on the whisker's left),

* **rotation** about ``b`` (``onset`` is the base angle at first touch, rad):
  ``c = b + L t(onset) + sigma m L nu(onset)``;
* **translation** across the whisker at the fixed angle ``a0`` (``onset`` is the
  displacement along ``nu(a0)`` from the anchor pose to first touch, units of ``l``):
  ``c = b + onset l nu(a0) + L t(a0) + sigma m L nu(a0)``;

and ``R = m L``. A curved whisker rests on an arc (a constant rest curvature) or a curve
(a sampled one), and ``L`` is the arc length at first touch: the term ``L t + sigma m L
nu`` above becomes the rest shape's touching centre ``Q``, in the anchor's clamp frame
``(Q_x, sigma Q_y)`` of the mirrored shape's ``centre``
(:meth:`tactile.mechanics.touch.RestArc.centre`, the curvature ``sigma kappa0``),
turned by the angle (``onset``, or ``a0``). For a motion of the anchor's kind from the
anchor's base these are
exactly the lookup's onset quantities (:func:`tactile.estimation.model.onset_geometry`);
for any other frames they are a smooth reparametrisation of ``(x, y, R)``, valid
while ``L > 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError
from tactile.mechanics.touch import RestArc, RestCurve

if TYPE_CHECKING:
    from tactile.estimation.model import LookupModel, Motion
    from tactile.whisker import Whisker

__all__ = ["Anchor"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Anchor:
    """The pose and motion that onset coordinates are measured from (module docstring).

    Parameters
    ----------
    kind : {"rotation", "translation"}
        Which onset: a base angle, or a displacement across the whisker.
    side : int
        ``+1`` obstacle on the whisker's left, ``-1`` right.
    base : tuple of 3 float
        The anchor pose ``(x, y, angle)``: m, m, rad.
    scale : float
        ``l``, m (``> 0``).
    rest : RestArc or RestCurve
        The whisker's rest shape as the obstacle's side sees it
        (:meth:`tactile.whisker.Whisker.rest_shape` of ``side``, m). Default: straight.
    """

    kind: str
    side: int
    base: tuple[float, float, float]
    scale: float
    rest: RestArc | RestCurve = RestArc()

    def __post_init__(self) -> None:
        if self.kind not in ("rotation", "translation"):
            raise TactileInputError(f"kind: must be 'rotation' or 'translation', got {self.kind!r}")
        if self.side not in (1, -1):
            raise TactileInputError(f"side: must be +1 or -1, got {self.side!r}")
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise TactileInputError(f"scale: must be finite and > 0, got {self.scale!r}")

    def _frame(self, u: Array) -> tuple[Array, Array, Array, Array, Array]:
        """Origin (k, 2), the clamp's tangent (k, 2) and normal (k, 2) at first touch,
        ``L`` (k,) and ``m`` (k,)."""
        bx, by, a0 = self.base
        L = self.scale * np.exp(u[:, 0])
        m = np.exp(u[:, 2])
        origin = np.empty((len(u), 2))
        if self.kind == "rotation":
            t = np.stack([np.cos(u[:, 1]), np.sin(u[:, 1])], axis=1)
            origin[:, 0], origin[:, 1] = bx, by
        else:
            t = np.broadcast_to([math.cos(a0), math.sin(a0)], (len(u), 2))
            shift = u[:, 1] * self.scale
            origin[:, 0], origin[:, 1] = bx - shift * t[:, 1], by + shift * t[:, 0]
        nu = np.stack([-t[:, 1], t[:, 0]], axis=1)
        return origin, t, nu, L, m

    def _touch(self, L: Array, R: Array) -> tuple[Array, Array]:
        """The touching centre in the clamp frame at first touch, ``(Q_x, Q_y)``
        (module docstring)."""
        qx, qy = self.rest.centre(L, R)
        return qx, self.side * qy

    def to_world(self, u: ArrayLike) -> tuple[Array, Array]:
        """Centres and radii of onset coordinates.

        Parameters
        ----------
        u : array_like, shape (k, n) or (n,)
            Onset coordinates, ``n >= 3`` (the columns past the third, such as ``mu``,
            are not used).

        Returns
        -------
        centre : ndarray, shape (k, 2)
            m, world.
        radius : ndarray, shape (k,)
            m.
        """
        u = np.atleast_2d(np.asarray(u, dtype=float))
        origin, t, nu, L, m = self._frame(u)
        R = m * L
        qx, qy = self._touch(L, R)
        return origin + qx[:, None] * t + qy[:, None] * nu, R

    def from_world(self, centre: ArrayLike, radius: ArrayLike) -> Array:
        """Onset coordinates ``(log(L / l), onset, log m)`` of obstacles.

        Parameters
        ----------
        centre : array_like, shape (k, 2) or (2,)
            m, world.
        radius : array_like, shape (k,) or scalar
            m, ``> 0``.

        Returns
        -------
        ndarray, shape (k, 3)
            NaN where the obstacle has no first touch in the anchor's geometry (the base
            inside it for rotation, behind the base for translation, or beyond the
            rest arc's reach: :mod:`tactile.mechanics.touch`).
        """
        c = np.atleast_2d(np.asarray(centre, dtype=float))
        R = np.broadcast_to(np.asarray(radius, dtype=float), (len(c),))
        bx, by, a0 = self.base
        d = c - np.array([bx, by])
        with np.errstate(invalid="ignore", divide="ignore"):
            if self.kind == "rotation":
                L = self.rest.rotation_touch(np.sqrt(np.einsum("ki,ki->k", d, d) - R * R), R)
                qx, qy = self._touch(L, R)
                onset = np.arctan2(d[:, 1], d[:, 0]) - np.arctan2(qy, qx)
            else:
                ca, sa = math.cos(a0), math.sin(a0)
                along, across = ca * d[:, 0] + sa * d[:, 1], -sa * d[:, 0] + ca * d[:, 1]
                L = self.rest.translation_touch(np.where(along > 0, along, np.nan), R)
                onset = (across - self._touch(L, R)[1]) / self.scale
            return np.stack([np.log(L / self.scale), onset, np.log(R / L)], axis=1)

    def coordinates(self, base: Array) -> Array | None:
        """The frames' positions along the anchor's motion, when they move as it does (the
        same base point turning, or the same line crossed at the same angle;
        :data:`tactile.estimation.model.MOTION_TOL`), else ``None``.

        Parameters
        ----------
        base : ndarray, shape (b, 3)
            The frames' base poses (m, m, rad).

        Returns
        -------
        ndarray, shape (b,) or None
            The base angle (rad) for rotation; for translation the displacement ``d``
            along the anchor's normal ``nu(a0)`` (m).
        """
        from tactile.estimation.model import MOTION_TOL

        bx, by, a0 = self.base
        tol = MOTION_TOL * self.scale
        dx, dy = base[:, 0] - bx, base[:, 1] - by
        if self.kind == "rotation":
            if np.abs(dx).max() > tol or np.abs(dy).max() > tol:
                return None
            return base[:, 2]
        ca, sa = math.cos(a0), math.sin(a0)
        if np.abs(base[:, 2] - a0).max() > MOTION_TOL or np.abs(ca * dx + sa * dy).max() > tol:
            return None
        return -sa * dx + ca * dy

    def onset_at(self, u: Array, coordinates: Array) -> tuple[Array, Array, Array]:
        """The lookup's onset quantities of obstacles ``u`` at frames of the given
        :meth:`coordinates`.

        Parameters
        ----------
        u : ndarray, shape (s, n)
            Onset coordinates (sigma points).
        coordinates : ndarray, shape (b,)
            The frames' :meth:`coordinates`.

        Returns
        -------
        (L, m, control) : ndarrays, shapes (s,), (s,), (s, b)
            As :func:`tactile.estimation.model.onset_geometry` of :meth:`to_world`, with no
            detour through the world frame: ``control = side (angle - onset)`` for
            rotation, ``side (d - onset l) / L`` for translation.
        """
        L = self.scale * np.exp(u[:, 0])
        m = np.exp(u[:, 2])
        if self.kind == "rotation":
            return L, m, self.side * (coordinates[None, :] - u[:, 1:2])
        return L, m, self.side * (coordinates[None, :] - self.scale * u[:, 1:2]) / L[:, None]

    def lookup_onset(self, u: Array, base: Array) -> tuple[Array, Array, Array] | None:
        """:meth:`onset_at` the frames of poses ``base`` (b, 3), or ``None`` when they do
        not move as the anchor does (:meth:`coordinates`)."""
        along = self.coordinates(base)
        return None if along is None else self.onset_at(u, along)

    def lookup_loads(self, model: LookupModel, motion: Motion, u: Array, mu: Array, base: Array,
                     whisker: Whisker) -> Array | None:  # fmt: skip
        """The lookup's loads of obstacles ``u`` at frames moving as the anchor does.

        Parameters
        ----------
        model : tactile.estimation.model.LookupModel
        motion : tactile.estimation.model.Motion
            The frames' motion (it must be the anchor's kind and side).
        u : ndarray, shape (s, n)
            Onset coordinates.
        mu : ndarray, shape (s,)
            Friction coefficients.
        base : ndarray, shape (b, 3)
            The frames' base poses.
        whisker : tactile.whisker.Whisker

        Returns
        -------
        ndarray, shape (s, b, 3) or None
            As :meth:`~tactile.estimation.model.LookupModel.loads` of :meth:`to_world`
            (N, N, N·m); ``None`` when the frames do not move as the anchor does
            (:meth:`coordinates`).
        """
        if (motion.kind, motion.side) != (self.kind, self.side):
            return None
        along = self.coordinates(base)
        return None if along is None else self.loads_at(model, motion, u, mu, along, whisker)

    def loads_at(self, model: LookupModel, motion: Motion, u: Array, mu: Array,
                 coordinates: Array, whisker: Whisker) -> Array:  # fmt: skip
        """:meth:`lookup_loads` at frames of known :meth:`coordinates` (b,), of the
        anchor's motion (a fit's frames: found once, used at every iteration)."""
        b = len(coordinates)
        with np.errstate(invalid="ignore", divide="ignore"):
            L, m, control = self.onset_at(u, coordinates)
            h = model.loads_onset(motion, np.repeat(L, b), np.repeat(m, b), np.repeat(mu, b),
                                  control.ravel(), whisker)  # fmt: skip
        return h.reshape(len(u), b, 3)

    def jacobian(self, u: ArrayLike) -> Array:
        """``d(x, y, R[, mu]) / du`` at onset coordinates ``u`` (analytic).

        Parameters
        ----------
        u : array_like, shape (n,)
            One point, ``n = 3`` or 4 (a fourth column, ``mu``, maps to itself).

        Returns
        -------
        ndarray, shape (n, n)
            Rows ``x, y`` (m), ``R`` (m)[, ``mu``]; columns the coordinates.
        """
        u = np.asarray(u, dtype=float)
        n = len(u)
        _, ts, nus, Ls, ms = self._frame(u[None, :])
        t, nu, L, m = ts[0], nus[0], float(Ls[0]), float(ms[0])
        s, R = self.side, m * L
        # In the clamp frame at first touch, with the rest shape's tangent angle phi(L)
        # (sigma times the mirrored shape's) and kappa = sigma kappa0(L) the mirrored
        # shape's curvature there: dQ/dlog m = sigma R nu(phi) and dQ/dlog L =
        # L ((1 - kappa R) t(phi) + sigma m nu(phi)), as Q = p(L) + sigma R nu(phi(L)).
        phi = s * float(self.rest.angle(L))
        kappa = float(self.rest.curvature(L))
        tc, nc = math.cos(phi) * t + math.sin(phi) * nu, -math.sin(phi) * t + math.cos(phi) * nu
        qx, qy = (float(v[0]) for v in self._touch(np.array([L]), np.array([R])))
        J = np.zeros((n, n))
        J[:2, 0] = L * ((1.0 - kappa * R) * tc + s * m * nc)
        J[:2, 1] = qx * nu - qy * t if self.kind == "rotation" else self.scale * nu
        J[:2, 2] = s * R * nc
        J[2] = (R, 0.0, R) + (0.0,) * (n - 3)
        if n > 3:
            J[3:, 3:] = np.eye(n - 3)
        return J

    def covariance_to_world(self, u: ArrayLike, covariance: ArrayLike) -> Array:
        """A covariance of ``u`` mapped to ``(x, y, R[, mu])``, SI (first order)."""
        J = self.jacobian(u)
        with np.errstate(all="ignore"):
            world: Array = J @ np.asarray(covariance, dtype=float) @ J.T
            return world

    def covariance_from_world(self, u: ArrayLike, covariance: ArrayLike) -> Array:
        """A covariance of ``(x, y, R[, mu])`` (SI) mapped to ``u`` (first order)."""
        Jinv = np.linalg.inv(self.jacobian(u))
        with np.errstate(all="ignore"):
            onset: Array = Jinv @ np.asarray(covariance, dtype=float) @ Jinv.T
            return onset
