"""Where an unloaded whisker's rest shape first touches a disk: closed forms for a
constant rest curvature (:class:`RestArc`), quadratures and Newton's method for a
sampled one (:class:`RestCurve`), behind one interface.

A whisker clamped at the origin with tangent ``+x`` and a constant rest curvature
``kappa`` (positive: it curls counter-clockwise, toward its left) rests on the arc

    p(s) = (sin(kappa s) / kappa, (1 - cos(kappa s)) / kappa),

tangent ``t = (cos(kappa s), sin(kappa s))`` and left normal
``nu = (-sin(kappa s), cos(kappa s))``; ``kappa = 0`` is the straight whisker
``p(s) = (s, 0)``. A disk of radius ``R`` on the whisker's left touching it at arc length
``s0`` has its centre one radius along the normal, which simplifies to

    q = p(s0) + R nu(kappa s0) = (0, R) + (1 - kappa R) p(s0)

(the centre of curvature is ``(0, 1/kappa)``). From ``q`` the first touch of each motion
follows in closed form:

* **rotation** about the base: the disk's centre keeps its distance ``rho`` from the
  base, and ``|q(s)|^2 = R^2 + 4 (1 - kappa R) sin^2(kappa s / 2) / kappa^2`` grows with
  ``s`` (for ``kappa s`` in ``[0, pi]``), so with the straight whisker's distance
  ``L = sqrt(rho^2 - R^2)``::

      sin(kappa s0 / 2) = kappa L / (2 sqrt(1 - kappa R));

* **translation** across the whisker (toward ``+y``): the centre keeps its coordinate
  along the clamp, ``q_x = (1 - kappa R) sin(kappa s0) / kappa``, which grows with ``s0``
  while ``|kappa s0| < pi / 2``.

An obstacle on the whisker's right is the mirror image (``y -> -y``) of one on the left
of the whisker of curvature ``-kappa``. Both inversions are written as ``asin(x) / x``,
exact as ``kappa -> 0``; where they have no solution (the disk reaches past a half turn
of the arc, a quarter turn in translation, or ``kappa R >= 1`` on the concave side) they
give NaN. Lengths are in any one unit, ``kappa`` in its inverse; arrays broadcast.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["arc", "touch_centre", "rotation_touch", "translation_touch", "rest_gap", "RestArc",
           "RestCurve"]  # fmt: skip

Array = NDArray[np.float64]


def _asin_ratio(x: Array) -> Array:
    """``asin(x) / x``, 1 at ``x = 0`` (NaN for ``|x| > 1``)."""
    small = np.abs(x) < 1e-4
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.arcsin(x) / np.where(small, 1.0, x)
    return np.where(small, 1.0 + x * x / 6.0, ratio)


def arc(kappa: ArrayLike, s: ArrayLike) -> tuple[Array, Array]:
    """The rest arc's point ``p(s)`` (module docstring), stable as ``kappa s -> 0``.

    Returns
    -------
    (x, y) : ndarrays
        ``s sinc(kappa s)`` and ``kappa s^2 sinc^2(kappa s / 2) / 2`` (``sinc(z) =
        sin(z) / z``).
    """
    k, s = np.asarray(kappa, dtype=float), np.asarray(s, dtype=float)
    a = k * s / np.pi
    return s * np.sinc(a), 0.5 * k * s * s * np.sinc(0.5 * a) ** 2


def touch_centre(kappa: ArrayLike, s0: ArrayLike, radius: ArrayLike) -> tuple[Array, Array]:
    """Centre ``q`` of a disk of ``radius`` on the left of the rest arc, touching it at
    arc length ``s0``: ``(0, R) + (1 - kappa R) p(s0)``."""
    k, r = np.asarray(kappa, dtype=float), np.asarray(radius, dtype=float)
    x, y = arc(k, s0)
    scale = 1.0 - k * r
    return scale * x, r + scale * y


def rotation_touch(kappa: ArrayLike, distance: ArrayLike, radius: ArrayLike) -> Array:
    """First-touch arc length ``s0`` of a disk met by the whisker turning about its base.

    Parameters
    ----------
    kappa : array_like
        Rest curvature, on the disk's side (the mirror image for a disk on the right).
    distance : array_like
        ``L = sqrt(rho^2 - R^2)``, ``rho`` the centre's distance from the base: the
        straight whisker's first-touch distance (``s0`` at ``kappa = 0``).
    radius : array_like
        ``R``.

    Returns
    -------
    ndarray
        ``s0 = L asin(x) / (x sqrt(1 - kappa R))``, ``x = kappa L / (2 sqrt(1 - kappa R))``.
    """
    k, L = np.asarray(kappa, dtype=float), np.asarray(distance, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(1.0 - k * np.asarray(radius, dtype=float))
        s0: Array = L / root * _asin_ratio(0.5 * k * L / root)
        return s0


def translation_touch(kappa: ArrayLike, along: ArrayLike, radius: ArrayLike) -> Array:
    """First-touch arc length ``s0`` of a disk met by the whisker moving across itself.

    Parameters
    ----------
    kappa : array_like
        Rest curvature on the disk's side.
    along : array_like
        The centre's coordinate along the clamp (``q_x``), ``> 0``.
    radius : array_like

    Returns
    -------
    ndarray
        ``s0 = a asin(y) / y`` with ``a = along / (1 - kappa R)`` and ``y = kappa a``.
    """
    k = np.asarray(kappa, dtype=float)
    scale = 1.0 - k * np.asarray(radius, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        a: Array = np.asarray(along, dtype=float) / np.where(scale > 0, scale, np.nan)
    return a * _asin_ratio(k * a)


def rest_gap(x: ArrayLike, y: ArrayLike, radius: float, length: float, kappa: float) -> Array:
    """Signed clearance of the rest arc ``p(s)``, ``s`` in ``[0, length]``, from disks.

    Parameters
    ----------
    x, y : array_like, shape (n,)
        Disk centres in the clamp's frame.
    radius, length, kappa : float
        Disk radius, whisker length and rest curvature (``|kappa length| < 2 pi``).

    Returns
    -------
    ndarray, shape (n,)
        Distance from each centre to the arc, less ``radius`` (negative: they overlap).
        The nearest point of the arc's circle is used when it lies on the arc, else the
        nearer end.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if kappa == 0.0:
        near = np.clip(x, 0.0, length)
        straight: Array = np.hypot(x - near, y) - radius
        return straight
    k = abs(kappa)
    y = y * np.sign(kappa)  # the mirror image: curling counter-clockwise
    # From the centre of curvature (0, 1/k), scaled by k: the circle's point nearest the
    # disk's centre, and its distance from the circle |v| - 1/k written without the
    # cancellation of a small k.
    vx, vy = k * x, k * y - 1.0
    turned = np.arctan2(vx, -vy) % (2.0 * np.pi)
    off = (k * (x * x + y * y) - 2.0 * y) / (np.hypot(vx, vy) + 1.0)
    tip = arc(k, length)
    ends = np.minimum(np.hypot(x, y), np.hypot(x - tip[0], y - tip[1]))
    gap: Array = np.where(turned <= k * length, np.abs(off), ends) - radius
    return gap


@dataclass(frozen=True)
class RestArc:
    """A rest shape of constant curvature ``kappa`` (any length unit, ``kappa`` in its
    inverse; ``0``: straight): the closed forms above, behind the interface that
    :class:`RestCurve` shares.

    Every method takes the disk on the whisker's left; :meth:`side` mirrors the shape
    for a disk on its right.
    """

    kappa: float = 0.0

    @property
    def straight(self) -> bool:
        """Whether the shape is straight (``kappa = 0``)."""
        return self.kappa == 0.0

    def side(self, sigma: int) -> RestArc:
        """The shape as a disk on side ``sigma`` sees it (``+1`` left; ``-1``: the mirror
        image, curvature ``-kappa``)."""
        return RestArc(sigma * self.kappa)

    def angle(self, s: ArrayLike) -> Array:
        """The tangent angle ``phi(s) = kappa s``, rad."""
        phi: Array = self.kappa * np.asarray(s, dtype=float)
        return phi

    def curvature(self, s: ArrayLike) -> Array:
        """``kappa0(s)``: ``kappa`` everywhere."""
        return np.full(np.shape(s), self.kappa)

    def centre(self, s0: ArrayLike, radius: ArrayLike) -> tuple[Array, Array]:
        """:func:`touch_centre`."""
        return touch_centre(self.kappa, s0, radius)

    def rotation_touch(self, distance: ArrayLike, radius: ArrayLike) -> Array:
        """:func:`rotation_touch`."""
        return rotation_touch(self.kappa, distance, radius)

    def translation_touch(self, along: ArrayLike, radius: ArrayLike) -> Array:
        """:func:`translation_touch`."""
        return translation_touch(self.kappa, along, radius)

    def gap(self, x: ArrayLike, y: ArrayLike, radius: float, length: float) -> Array:
        """:func:`rest_gap` over ``[0, length]``."""
        return rest_gap(x, y, radius, length, self.kappa)


#: Intervals per whisker length of :class:`RestCurve`'s node table.
_CURVE_INTERVALS = 512
#: Gauss-Legendre rule of :class:`RestCurve`'s quadratures (within one interval).
_GAUSS = np.polynomial.legendre.leggauss(8)


@dataclass(frozen=True, eq=False)
class RestCurve:
    """A rest shape of any curvature ``kappa0(s)``: a sampled or callable one.

    The tangent angle ``phi(s) = int_0^s kappa0`` and the point ``p(s) = int_0^s
    (cos phi, sin phi)`` are Gauss-Legendre quadratures (8 nodes) over intervals of
    ``1/512`` of the length, from a table of their values at the intervals' ends: exact
    to rounding for a smooth ``kappa0`` and to about 1e-13 for a cubic spline's
    (:func:`tactile.mechanics.profile.spline`; its third derivative jumps at the
    samples). A first touch is the first arc length at which the touching centre's
    distance from the base (rotation) or its coordinate along the clamp (translation)
    reaches the disk's, found among the table's nodes and then by Newton's method inside
    that interval (:func:`_first_root`): the touch itself while that distance grows with
    the arc length, as for the closed forms (the shape turning less than a half, or a
    quarter, turn and ``kappa0 R < 1``). Past the tip the shape goes on as the arc of the
    tip's curvature, up to twice the length (the onset coordinates' Jacobians and trial
    points may reach there); beyond, NaN.

    Parameters
    ----------
    kappa0 : callable
        The relative curvature ``kappa0 * length`` as a function of an array of
        relative arc lengths ``s / length`` in ``[0, 1]``: a
        :class:`tactile.mechanics.profile.Profile`'s ``kappa0``.
    length : float
        The whisker's length, in the unit of every other length here.
    """

    kappa0: Callable[[Array], Array]
    length: float = 1.0

    straight = False

    def side(self, sigma: int) -> RestCurve:
        """The shape as a disk on side ``sigma`` sees it (``-1``: curvature ``-kappa0``)."""
        if sigma == 1:
            return self
        return RestCurve(lambda s: -np.asarray(self.kappa0(s)), self.length)

    def _kappa(self, u: Array) -> Array:
        """The relative curvature at relative arc lengths ``u``, the tip's past it."""
        return np.asarray(self.kappa0(np.minimum(u, 1.0)), dtype=float)

    def _integral(self, f: Callable[[Array], Array], a: Array, u: Array) -> Array:
        """``int_a^u f`` by the Gauss-Legendre rule, ``f`` of (..., 8) arrays of relative
        arc lengths returning (..., 8) or (2, ..., 8) values; ``u - a`` within one
        interval."""
        x, w = _GAUSS
        half = 0.5 * (u - a)
        nodes = (a + half)[..., None] + half[..., None] * x
        integral: Array = np.sum(f(nodes) * w, axis=-1) * half
        return integral

    def _tangent(self, nodes: Array) -> Array:
        phi = self._angle(nodes)
        return np.stack([np.cos(phi), np.sin(phi)])

    @cached_property
    def _nodes(self) -> Array:
        """The intervals' ends (n,), relative arc lengths up to 2."""
        return np.linspace(0.0, 2.0, 2 * _CURVE_INTERVALS + 1)

    @cached_property
    def _phi_nodes(self) -> Array:
        """``phi`` (n,) at :attr:`_nodes`."""
        u = self._nodes
        return np.concatenate([[0.0], np.cumsum(self._integral(self._kappa, u[:-1], u[1:]))])

    @cached_property
    def _p_nodes(self) -> Array:
        """``p`` (2, n) at :attr:`_nodes`, relative."""
        u = self._nodes
        steps = self._integral(self._tangent, u[:-1], u[1:])
        return np.concatenate([np.zeros((2, 1)), np.cumsum(steps, axis=1)], axis=1)

    def _start(self, u: Array) -> tuple[Array, NDArray[np.intp]]:
        """The node at or before each ``u`` (clipped to the table; NaN: the first) and its
        index."""
        j = np.clip(np.floor(np.nan_to_num(u) * _CURVE_INTERVALS), 0,
                    2 * _CURVE_INTERVALS - 1).astype(int)  # fmt: skip
        return j / _CURVE_INTERVALS, j

    def _angle(self, u: Array) -> Array:
        """``phi`` at relative arc lengths ``u``."""
        a, j = self._start(u)
        return self._phi_nodes[j] + self._integral(self._kappa, a, u)

    def _point(self, s: ArrayLike) -> tuple[Array, Array, Array, Array]:
        """``p`` (2, ...), ``phi``, ``kappa0`` (inverse unit) at arc lengths ``s``
        (``length``), and the relative ``u``; NaN past twice the length."""
        u = np.asarray(s, dtype=float) / self.length
        u = np.where((u >= 0) & (u <= 2.0), u, np.nan)
        a, j = self._start(u)
        point = (self._p_nodes[:, j] + self._integral(self._tangent, a, u)) * self.length
        return point, self._angle(u), self._kappa(u) / self.length, u

    def angle(self, s: ArrayLike) -> Array:
        """The tangent angle ``phi(s)``, rad."""
        return self._point(s)[1]

    def curvature(self, s: ArrayLike) -> Array:
        """``kappa0(s)``, in the inverse of the length's unit."""
        return self._point(s)[2]

    def centre(self, s0: ArrayLike, radius: ArrayLike) -> tuple[Array, Array]:
        """Centre ``q = p(s0) + R nu(phi(s0))`` of a disk of ``radius`` on the left of
        the rest shape touching it at arc length ``s0``."""
        p, phi, _, _ = self._point(s0)
        r = np.asarray(radius, dtype=float)
        return p[0] - r * np.sin(phi), p[1] + r * np.cos(phi)

    def _node_centres(self, radius: Array) -> tuple[Array, Array]:
        """Touching centres ``q`` (k, n) at the table's nodes for radii (k,)."""
        r, phi = radius[:, None], self._phi_nodes
        p = self._p_nodes * self.length
        return p[0] - r * np.sin(phi), p[1] + r * np.cos(phi)

    def rotation_touch(self, distance: ArrayLike, radius: ArrayLike) -> Array:
        """First-touch arc length of a disk met by the whisker turning about its base:
        the first ``s0`` with ``|q(s0)|^2 = L^2 + R^2`` (:func:`rotation_touch`'s ``L``),
        by Newton on ``d|q|^2/ds = 2 (1 - kappa0 R) p . t``."""
        L, r = _flat(distance, radius)

        def f(s: Array) -> tuple[Array, Array]:
            p, phi, k, _ = self._point(s)
            qx, qy = p[0] - r * np.sin(phi), p[1] + r * np.cos(phi)
            slope = 2.0 * (1.0 - k * r) * (p[0] * np.cos(phi) + p[1] * np.sin(phi))
            return qx * qx + qy * qy, slope

        qx, qy = self._node_centres(r)
        s0 = _first_root(f, qx * qx + qy * qy, L * L + r * r, self._nodes * self.length)
        return s0.reshape(np.broadcast_shapes(np.shape(distance), np.shape(radius)))

    def translation_touch(self, along: ArrayLike, radius: ArrayLike) -> Array:
        """First-touch arc length of a disk met by the whisker moving across itself: the
        first ``s0`` with ``q_x(s0) = along``, by Newton on ``dq_x/ds = (1 - kappa0 R)
        cos phi``."""
        a, r = _flat(along, radius)

        def f(s: Array) -> tuple[Array, Array]:
            p, phi, k, _ = self._point(s)
            return p[0] - r * np.sin(phi), (1.0 - k * r) * np.cos(phi)

        s0 = _first_root(f, self._node_centres(r)[0], a, self._nodes * self.length)
        return s0.reshape(np.broadcast_shapes(np.shape(along), np.shape(radius)))

    def gap(self, x: ArrayLike, y: ArrayLike, radius: float, length: float) -> Array:
        """Distance from disk centres (any shape) to the rest shape over ``[0, length]``,
        less ``radius`` (negative: they overlap): Newton on ``(p - c) . t = 0`` from the
        nearest of 513 points, or the nearer end."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        c = np.stack([x.ravel(), y.ravel()])
        grid = np.linspace(0.0, length, 513)
        p, _, _, _ = self._point(grid)
        near = np.argmin(np.hypot(p[0][:, None] - c[0], p[1][:, None] - c[1]), axis=0)
        s = grid[near]
        for _ in range(_GAP_NEWTON):
            q, phi, k, _ = self._point(s)
            dx, dy = q[0] - c[0], q[1] - c[1]
            t, n = (np.cos(phi), np.sin(phi)), (-np.sin(phi), np.cos(phi))
            s = np.clip(s - (dx * t[0] + dy * t[1]) / (1.0 + k * (dx * n[0] + dy * n[1])),
                        0.0, length)  # fmt: skip
        q = self._point(s)[0]
        ends = [np.hypot(e[0] - c[0], e[1] - c[1]) for e in self._point([0.0, length])[0].T]
        gap: Array = np.minimum(np.hypot(q[0] - c[0], q[1] - c[1]), np.minimum(*ends)) - radius
        return gap.reshape(x.shape)


#: Newton steps of :meth:`RestCurve.gap` from the nearest point of its grid.
_GAP_NEWTON = 6


def _flat(a: ArrayLike, b: ArrayLike) -> tuple[Array, Array]:
    """``a`` and ``b`` broadcast together and flattened, as floats."""
    x, y = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return x.ravel(), y.ravel()


def _first_root(f: Callable[[Array], tuple[Array, Array]], values: Array, target: Array,
                nodes: Array) -> Array:  # fmt: skip
    """The first ``s`` (k,) where ``f`` (returning values and slopes, (k,)) reaches
    ``target`` (k,), from its ``values`` (k, n) at ``nodes`` (n,): Newton's method inside
    the first interval whose end reaches it (a step out of the interval bisects), to
    ``1e-15`` of the nodes' span; NaN where no node past the first reaches it."""
    above = values >= target[:, None]
    j = np.argmax(above, axis=1)
    ok = above[np.arange(len(j)), j] & (j > 0)
    lo, hi = nodes[np.maximum(j - 1, 0)], nodes[j]
    tol = 1e-15 * nodes[-1]
    s = 0.5 * (lo + hi)
    with np.errstate(invalid="ignore", divide="ignore"):
        for _ in range(_ROOT_STEPS):
            value, slope = f(s)
            below = value < target
            lo, hi = np.where(below, s, lo), np.where(below, hi, s)
            step = s - (value - target) / slope
            done = ~ok | (np.abs(step - s) <= tol)
            s = np.where((step >= lo) & (step <= hi), step, 0.5 * (lo + hi))
            if np.all(done):
                break
    return np.where(ok, s, np.nan)


#: Most steps of :func:`_first_root` (bisection of an interval alone needs about 40).
_ROOT_STEPS = 60
