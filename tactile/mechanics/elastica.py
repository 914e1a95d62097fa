"""Closed-form elastica segment of a uniform, straight whisker loaded by one point force.

Between the clamp and a point force the whisker is a piece of Euler's elastica that ends
where the bending moment vanishes. With the force written as ``F = -P t(gamma)`` and the
tangent angle ``theta = gamma + chi``, the shape obeys the pendulum equation
``chi'' = -P sin(chi)`` with its turning point (``chi' = 0``) at the loaded point. Measuring
``v = sqrt(P) (s_c - s)`` from the loaded point back to the base (``v = q = sqrt(P) s_c``
there) the solution is, in Jacobi elliptic functions of parameter ``k^2 = sin^2(chi_c/2)``,

    sin(chi / 2) = k_s cd(v),    cos(chi / 2) = k' nd(v),

with ``k_s = sin(chi_c / 2)``, ``k' = cos(chi_c / 2)`` (see docs/mechanics.md).

Every quantity returned here is a function of ``q`` and ``chi_c`` only; the load magnitude
enters through ``p = sqrt(P)`` by exact scaling, which the callers apply:
chord ``= chord_hat / p``, base moment ``= p * moment_hat``, strain energy
``= p * energy_hat``.

The formulas are written so that no quantity is a difference of nearly equal numbers:
for ``q >= Q_SPLIT`` the closed forms (incomplete elliptic integral of the second kind)
lose at most a few ulps, and below it the same integrals come from Gauss-Legendre
quadrature of cancellation-free integrands, so relative accuracy holds as ``P -> 0``.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import ellipeinc, ellipj

__all__ = ["Q_SPLIT", "Segment", "segment"]

#: Below this value of ``q = sqrt(P) s_c`` the integrals use quadrature, not closed forms.
Q_SPLIT = 0.1

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)

#: A Python float or an array of them: the closed forms run on either (plain floats are
#: faster for one point).
_Real = TypeVar("_Real", float, NDArray[np.float64])


class Segment(NamedTuple):
    """Shape functions of an elastica segment, all of shape ``broadcast(q, chi_c)``.

    Attributes
    ----------
    half_sin, half_cos : ndarray
        ``sin(Theta/2)`` and ``cos(Theta/2)``, where ``Theta = theta_c - theta_b`` is the
        tangent angle at the loaded point relative to the clamp (radians).
    chord_dev : tuple of ndarray
        ``(A1 - q, A2)``: the scaled chord ``sqrt(P) * (r(s_c) - r(0))`` written in the frame
        of the tangent at the loaded point, minus the straight-whisker chord ``(q, 0)``.
    moment_hat : ndarray
        ``M / sqrt(P)`` where ``M = EI theta'(0)`` is the base moment; also ``dTheta/dq``.
    energy_hat : ndarray
        ``U / sqrt(P)``, the strain energy ``int theta'^2/2 ds`` scaled.
    energy_rate : ndarray
        ``d energy_hat / dq``.
    """

    half_sin: NDArray[np.float64]
    half_cos: NDArray[np.float64]
    chord_dev: tuple[NDArray[np.float64], NDArray[np.float64]]
    moment_hat: NDArray[np.float64]
    energy_hat: NDArray[np.float64]
    energy_rate: NDArray[np.float64]

    @property
    def sin_theta(self) -> NDArray[np.float64]:
        """``sin(Theta)``."""
        return 2.0 * self.half_sin * self.half_cos

    @property
    def cos_theta(self) -> NDArray[np.float64]:
        """``cos(Theta)``."""
        return 1.0 - 2.0 * self.half_sin**2

    @property
    def theta(self) -> NDArray[np.float64]:
        """``Theta`` itself, radians, in ``(-2 pi, 2 pi)``."""
        return 2.0 * np.arctan2(self.half_sin, self.half_cos)


def _one_minus_cn(sn: _Real, cn: _Real) -> _Real:
    """``1 - cn`` without cancellation near ``cn = 1`` (scalars or arrays)."""
    if isinstance(cn, float):
        return sn * sn / (1.0 + cn) if cn >= 0.0 else 1.0 - cn
    with np.errstate(divide="ignore", invalid="ignore"):
        small = sn * sn / (1.0 + cn)
    return np.where(cn >= 0.0, small, 1.0 - cn)


def _quadrature(
    q: ArrayLike, ks: ArrayLike, kp: ArrayLike, m: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Chord deviation and energy by Gauss-Legendre quadrature over ``v in [0, q]``.

    Inputs have one shape ``(n,)`` (or are scalars); outputs match it.
    """
    q, ks, kp, m = (np.asarray(a, dtype=float)[..., None] for a in (q, ks, kp, m))
    half = 0.5 * q
    sn, cn, dn, _ = ellipj(half * (1.0 + _GL_X), m)
    s2 = -ks * kp * _one_minus_cn(sn, cn) / dn  # sin(phi/2)
    c2 = (kp * kp + m * cn) / dn  # cos(phi/2)
    dev1 = (s2 * s2) @ (-2.0 * _GL_W) * half[..., 0]
    dev2 = (s2 * c2) @ (2.0 * _GL_W) * half[..., 0]
    sd2 = (sn / dn) ** 2 @ _GL_W * half[..., 0]
    return dev1, dev2, 2.0 * m[..., 0] * kp[..., 0] ** 2 * sd2


def _closed(q: Any, ks: Any, kp: Any, m: Any) -> tuple[Any, ...]:
    """All segment functions from the closed forms (scalars or arrays of one shape)."""
    sn, cn, dn, ph = ellipj(q, m)
    if isinstance(q, float):  # plain floats: arithmetic on them is faster than on numpy's
        sn, cn, dn, ph = float(sn), float(cn), float(dn), float(ph)
    sd = sn / dn
    half_sin = ks * kp * _one_minus_cn(sn, cn) / dn
    half_cos = (kp * kp + m * cn) / dn
    moment_hat = 2.0 * ks * kp * sd
    e_am = ellipeinc(ph, m) if not isinstance(ph, float) else float(ellipeinc(ph, m))
    snc = m * sn * cn / dn
    x1 = 2.0 * (e_am - snc) - q
    cos_chi = kp * kp - m
    sin_chi = 2.0 * ks * kp
    dev1 = cos_chi * x1 + sin_chi * moment_hat - q
    dev2 = -sin_chi * x1 + cos_chi * moment_hat
    energy_hat = 2.0 * (e_am - kp * kp * q - snc)
    energy_rate = 2.0 * m * kp * kp * sd * sd
    return half_sin, half_cos, dev1, dev2, moment_hat, energy_hat, energy_rate


def segment(q: ArrayLike, chi_c: ArrayLike) -> Segment:
    """Evaluate the elastica segment between the clamp and a point force.

    Parameters
    ----------
    q : array_like
        ``sqrt(P) * s_c >= 0``: load magnitude ``P`` (units of ``EI/L^2``) and arc length
        ``s_c`` of the loaded point (units of ``L``) combined; dimensionless.
    chi_c : array_like
        Angle of the whisker tangent at the loaded point measured from ``-F``, radians, in
        ``(-pi, pi)``. In sliding contact it is fixed by friction,
        ``chi_c = -(pi/2 + atan(mu_eff))`` for an obstacle on the whisker's left.

    Returns
    -------
    Segment
        Shape functions, broadcast over the inputs.

    Notes
    -----
    With ``u = K - v`` the textbook solution ``sin(chi/2) = k_s sn(u)`` becomes the
    reflected form used here via ``sn(K - v) = cd v``, ``cn(K - v) = k' sd v`` and
    ``E(K) - E(K - v) = E(am v) - k^2 sn v cd v``.

    Examples
    --------
    Frictionless small load: the base moment is ``P s_c`` (lever arm times force).

    >>> s = segment(1e-4, -np.pi / 2)
    >>> round(float(s.moment_hat) / 1e-4, 6)
    -1.0
    """
    if isinstance(q, float | int) and isinstance(chi_c, float | int):
        q = float(q)
        ks, kp = math.sin(0.5 * float(chi_c)), math.cos(0.5 * float(chi_c))
        out = list(_closed(q, ks, kp, ks * ks))
        if q < Q_SPLIT:
            d1, d2, e = _quadrature(q, ks, kp, ks * ks)
            out[2], out[3], out[5] = d1[()], d2[()], e[()]
    else:
        q, chi_c = np.broadcast_arrays(np.asarray(q, float), np.asarray(chi_c, float))
        ks, kp = np.sin(0.5 * chi_c), np.cos(0.5 * chi_c)
        out = list(_closed(q, ks, kp, ks * ks))
        small = q < Q_SPLIT
        if np.any(small):
            d1, d2, e = _quadrature(q[small], ks[small], kp[small], ks[small] ** 2)
            for i, val in zip((2, 3, 5), (d1, d2, e), strict=True):
                out[i] = np.array(out[i], copy=True)
                out[i][small] = val
    hs, hc, dev1, dev2, mh, eh, er = out
    return Segment(hs, hc, (dev1, dev2), mh, eh, er)
