"""Where an unloaded whisker of constant rest curvature first touches a disk.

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

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["arc", "touch_centre", "rotation_touch", "translation_touch", "rest_gap"]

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
        return L / root * _asin_ratio(0.5 * k * L / root)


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
        a = np.asarray(along, dtype=float) / np.where(scale > 0, scale, np.nan)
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
        return np.hypot(x - near, y) - radius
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
    return np.where(turned <= k * length, np.abs(off), ends) - radius
