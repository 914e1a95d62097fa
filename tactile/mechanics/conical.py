"""Fixed-step integration of a linearly tapered whisker under a constant force (batched).

A linear taper of the section radius, ``r(s) = 1 - a s`` (units of ``L_w``; ``a = 1 -
1/ratio``, :meth:`tactile.mechanics.profile.Profile.conical`), gives ``EI = r^4``: a
rat-like ratio of 15 makes the stiffness fall 5e4-fold, and polynomials in ``s``, which
see the pole of ``1/EI`` just past the tip, resolve the curvature only in many short
steps. In the log-radius ``sigma = -ln(r) / a`` (``sigma = s`` for ``a = 0``), where
``ds/dsigma = r = exp(-a sigma)``, the elastica with a constant rest curvature
``kappa0`` (or one that varies, ``kappa0(s)``) and a constant force ``G`` reads::

    dx/dsigma = r cos(theta),  dy/dsigma = r sin(theta),
    dtheta/dsigma = r kappa0 + m / r^3,  dm/dsigma = r (G_x sin(theta) - G_y cos(theta)),

whose coefficients are exponentials, with no singularity anywhere (a full cone's tip is
``sigma = inf``). A sampled stiffness (no taper, ``sigma = s``) replaces ``m`` by
``m / EI(s)`` there, its spline evaluated at every stage: a fixed step does not see the
spline's knots, and tests bound its error against collocation too.
:func:`integrate` takes ``steps`` equal steps of Dormand and Prince's
eighth-order Runge-Kutta method (the tableau of :class:`scipy.integrate.DOP853`) in
``sigma``, every member of a batch at once. Lookup tables need many millions of such
integrations (:mod:`tactile.mechanics.sliding`); a fixed step count keeps them in lockstep
as plain array arithmetic, and tests bound the error against the adaptive reference
(:mod:`tactile.mechanics.reference`) over the tables' range. A constant rest curvature
with the taper's stiffness (the tapered and curved presets) runs in a compiled kernel
where numba is installed (:func:`tactile.mechanics.kernels.conical_steps`, some 100
times faster); the array arithmetic of :func:`stepped` is its reference, and the
path without numba.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from tactile.mechanics.kernels import compiled

__all__ = ["STEPS", "compiles", "integrate", "log_radius", "stepped"]

Array = NDArray[np.float64]

#: Default steps over a segment; tests hold the error below 1e-11 with them over the
#: lookup tables' range (contacts up to 0.95 L_w, tapers up to a full cone).
STEPS = 48


def log_radius(s: Array, slope: float) -> Array:
    """``sigma(s) = -ln(1 - slope s) / slope`` (``s`` where ``slope = 0``)."""
    s = np.asarray(s, dtype=float)
    return s if slope == 0.0 else -np.log1p(-slope * s) / slope


@functools.lru_cache(maxsize=1)
def _tableau() -> tuple[Array, Array, Array]:
    from scipy.integrate import DOP853

    n = DOP853.n_stages
    return (np.ascontiguousarray(DOP853.A[:n, :n]), np.ascontiguousarray(DOP853.B),
            np.ascontiguousarray(DOP853.C[:n]))  # fmt: skip


def integrate(y0: Array, s0: Array, s1: Array, g: Array, slope: float,
              kappa0: float | Callable[[Array], Array],
              stiffness: Callable[[Array], Array] | None = None,
              steps: int = STEPS) -> Array:  # fmt: skip
    """Integrate a batch of segments of a linearly tapered whisker (or of a sampled
    stiffness).

    Parameters
    ----------
    y0 : ndarray, shape (4, B)
        ``(x, y, theta, m)`` at the segments' starts ``s0``.
    s0, s1 : ndarray, shape (B,)
        Start and end arc lengths (``L_w``; ``s1 < s0`` integrates backwards), both in
        ``[0, 1/slope)``.
    g : ndarray, shape (2, B)
        The force carried (``EI_0/L_w^2``).
    slope : float
        ``a`` in ``r(s) = 1 - a s``, in ``[0, 1]``.
    kappa0 : float or callable
        Rest curvature (``1/L_w``), or its function of ``s`` (arrays, ``L_w``): a
        sampled curvature's spline, evaluated at every stage.
    stiffness : callable, optional
        ``EI(s)/EI_0`` of an untapered profile (``slope = 0``, ``sigma = s``): a sampled
        stiffness's spline, evaluated at every stage. ``None``: the taper's ``r^4``.
    steps : int
        Equal steps in ``sigma``.

    Returns
    -------
    ndarray, shape (4, B)
        The states at ``s1``.
    """
    kernel = compiled("conical_steps")
    if kernel is None or callable(kappa0) or stiffness is not None:  # as compiles() says
        return stepped(y0, s0, s1, g, slope, kappa0, stiffness, steps)
    y0 = np.asarray(y0, dtype=float)
    size = (y0.shape[1],)
    sig0 = np.broadcast_to(log_radius(s0, slope), size).astype(float)
    h = np.broadcast_to((log_radius(s1, slope) - sig0) / steps, size).astype(float)
    g = np.broadcast_to(np.asarray(g, dtype=float), (2, *size))
    out = np.empty((4, *size))
    kernel(y0, sig0, h, g[0], g[1], float(slope), float(kappa0), steps, *_tableau(), out)
    return out


def compiles(kappa0: float | Callable[[Array], Array],
             stiffness: Callable[[Array], Array] | None) -> bool:
    """Whether :func:`integrate` runs the compiled kernel for these arguments: a constant
    rest curvature, the taper's own stiffness, and numba at hand."""
    return not callable(kappa0) and stiffness is None and compiled("conical_steps") is not None


def stepped(y0: Array, s0: Array, s1: Array, g: Array, slope: float,
            kappa0: float | Callable[[Array], Array],
            stiffness: Callable[[Array], Array] | None = None,
            steps: int = STEPS) -> Array:  # fmt: skip
    """:func:`integrate` as array arithmetic over the batch (no compiled kernel): the
    reference of the compiled path, and the path of a varying curvature or stiffness."""
    A, B, C = _tableau()
    sig0 = log_radius(s0, slope)
    h = (log_radius(s1, slope) - sig0) / steps
    gx, gy = g
    y = np.array(y0, dtype=float)
    stages = len(B)
    k = np.empty((stages, *y.shape))
    flat = k.reshape(stages, -1)
    for i in range(steps):
        base = sig0 + i * h
        for j in range(stages):
            arg = y + h * (A[j, :j] @ flat[:j]).reshape(y.shape) if j else y
            _rates(arg, base + C[j] * h, gx, gy, slope, kappa0, stiffness, k[j])
        y = y + h * (B @ flat).reshape(y.shape)
    return y


def _rates(y: Array, sigma: Array, gx: Array, gy: Array, slope: float,
           kappa0: float | Array | Callable[[Array], Array],
           stiffness: Callable[[Array], Array] | None, out: Array) -> None:  # fmt: skip
    """Write ``d(x, y, theta, m)/dsigma`` at states ``y`` (4, B) and ``sigma`` (B,) into
    ``out`` (4, B)."""
    cos, sin = np.cos(y[2]), np.sin(y[2])
    if slope:
        r = np.exp(-slope * sigma)
        if callable(kappa0):  # at s = (1 - r) / slope
            kappa0 = kappa0(-np.expm1(-slope * sigma) / slope)
        np.multiply(r, cos, out=out[0])
        np.multiply(r, sin, out=out[1])
        out[2] = r * kappa0 + y[3] / (r * r * r)
        out[3] = r * (gx * sin - gy * cos)
    else:
        if callable(kappa0):
            kappa0 = kappa0(sigma)
        out[0], out[1] = cos, sin
        out[2] = kappa0 + (y[3] if stiffness is None else y[3] / stiffness(sigma))
        out[3] = gx * sin - gy * cos
