"""Levenberg-Marquardt for the fits' small bound-constrained problems.

The relinearisation of an episode (:func:`tactile.estimation.fit.refine`) minimises
``F(x) = |r(x)|^2 / 2`` over three or four box-bounded coordinates from a filter's
state, with the Jacobian read from the lookup table together with the residuals.
The bookkeeping of :func:`scipy.optimize.least_squares` (``trf``) per iteration on such
a problem costs about as much as one evaluation of the model on a few hundred frames;
these are the same damped Gauss-Newton steps at a fraction of that cost (BENCHMARKS.md,
"damped Gauss-Newton from near starts", has the times). The UKF's first inversion of a
track uses them too, from a rough start, where they may leave the minimum's basin for a
point at which the model holds no frame: a run that ends holding fewer frames than its
start did is redone by ``trf`` (:meth:`tactile.estimation.fit.Residuals.solve`); the
``lookup`` method's searches keep ``trf``.

Each iteration solves ``(J^T J + lam D) dx = -J^T r`` over the free coordinates, those
not held at a bound by the gradient (a coordinate at its bound that the gradient would
push outward stays there). ``D`` is Marquardt's metric as MINPACK keeps it, the largest
``diag(J^T J)`` seen so far, so each direction is damped relative to its own curvature;
one eigen-decomposition per point serves every ``lam`` tried there. A coordinate whose
step would leave the box stops most of the way to its bound, and lands on it only from
close by (:func:`_inside`). A step is taken when the cost falls, and
``lam`` follows Nielsen's gain-ratio rule (H. B. Nielsen, "Damping parameter in
Marquardt's method", IMM-REP-1999-05). The Jacobian is asked for only at points taken.

It stops by scipy's tests, with scipy's status codes: ``gtol`` on the largest free
component of the gradient times ``scale``; ``ftol`` when the undamped Gauss-Newton step
promises a fall of the cost below ``ftol`` times the cost (the remaining step is then
about ``sqrt(2 ftol F)`` posterior standard deviations: no further evaluation is spent to
confirm it); ``xtol`` on the step relative to the point, in units of ``scale``.

The result says whether it converged and why (:class:`LsqResult`); residuals that are
not finite at the start are a failure with its own status, never an exception. The
tests (``tests/estimation/test_lsq.py``) compare its minima with ``trf``'s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["LsqResult", "levenberg_marquardt", "STATUS"]

Array = NDArray[np.float64]

#: The meaning of :attr:`LsqResult.status` (scipy's codes, and ``-1``).
STATUS = {
    -1: "the residuals are not finite at the starting point",
    0: "the maximum number of function evaluations is exceeded",
    1: "`gtol` termination condition is satisfied",
    2: "`ftol` termination condition is satisfied",
    3: "`xtol` termination condition is satisfied",
}


@dataclass(frozen=True)
class LsqResult:
    """The outcome of :func:`levenberg_marquardt`.

    Attributes
    ----------
    x : ndarray, shape (n,)
        The last accepted point.
    cost : float
        ``|r(x)|^2 / 2``.
    fun : ndarray, shape (m,)
        The residuals at ``x``.
    jac : ndarray, shape (m, n)
        Their Jacobian at ``x``.
    status : int
        One of :data:`STATUS`: ``> 0`` converged.
    message : str
        :data:`STATUS`'s text.
    nfev, njev : int
        Residual and Jacobian evaluations.
    """

    x: Array
    cost: float
    fun: Array
    jac: Array
    status: int
    message: str
    nfev: int
    njev: int

    @property
    def success(self) -> bool:
        """Whether a termination condition was met."""
        return self.status > 0


def _done(x: Array, r: Array, J: Array, status: int, nfev: int, njev: int) -> LsqResult:
    return LsqResult(x, 0.5 * float(r @ r), r, J, status, STATUS[status], nfev, njev)


def levenberg_marquardt(
    fun: Callable[[Array], Array],
    jac: Callable[[Array, Array], Array],
    x0: Array,
    lower: Array,
    upper: Array,
    *,
    scale: Array,
    max_nfev: int = 100,
    xtol: float = 1e-10,
    ftol: float = 1e-10,
    gtol: float = 1e-10,
) -> LsqResult:
    """Minimise ``|fun(x)|^2 / 2`` for ``lower <= x <= upper`` (module docstring).

    Parameters
    ----------
    fun : callable
        ``fun(x) -> r``, ``x`` of shape (n,), ``r`` of shape (m,).
    jac : callable
        ``jac(x, r) -> J`` of shape (m, n), at a point ``fun`` was just evaluated at
        (``r`` its residuals).
    x0 : ndarray, shape (n,)
        Start (clipped into the box).
    lower, upper : ndarray, shape (n,)
        Bounds (``-inf``/``inf`` for none); ``lower < upper``.
    scale : ndarray, shape (n,)
        Typical size of each coordinate's change (``> 0``): the units of ``xtol`` and
        ``gtol``.
    max_nfev : int
        Most residual evaluations.
    xtol, ftol, gtol : float
        Tolerances (module docstring).

    Returns
    -------
    LsqResult
    """
    x = np.minimum(np.maximum(np.asarray(x0, dtype=float), lower), upper)
    r = np.asarray(fun(x), dtype=float)
    nfev, njev = 1, 0
    J = np.full((r.size, x.size), np.nan)
    if not np.all(np.isfinite(r)):
        return _done(x, r, J, -1, nfev, njev)
    J, njev = np.asarray(jac(x, r), dtype=float), 1
    cost = 0.5 * float(r @ r)
    lam, nu = 1e-3, 2.0
    metric = np.zeros_like(x)
    system = None
    while True:
        if system is None:  # at a new point: its gradient and the eigen-system
            g = J.T @ r
            A = J.T @ J
            # Marquardt's metric, as MINPACK keeps it: the largest curvature seen so
            # far per coordinate (every direction damped relative to its own; none
            # below 1e-12 of the largest, for one the residuals do not depend on).
            metric = np.maximum(metric, np.diag(A))
            free = ~(((x <= lower) & (g > 0)) | ((x >= upper) & (g < 0)))
            if not free.any() or float(np.abs(g * scale)[free].max()) <= gtol:
                return _done(x, r, J, 1, nfev, njev)
            system = _system(A, g, metric, free)
            if system.decrement <= ftol * cost:
                return _done(x, r, J, 2, nfev, njev)
        if nfev >= max_nfev:
            return _done(x, r, J, 0, nfev, njev)
        trial = _inside(x, system.step(lam), lower, upper, scale)
        dx = trial - x
        small = math.sqrt(_sq(dx / scale)) <= xtol * (xtol + math.sqrt(_sq(x / scale)))
        predicted = -(g @ dx + 0.5 * dx @ A @ dx)
        r_new = np.asarray(fun(trial), dtype=float)
        nfev += 1
        cost_new = 0.5 * float(r_new @ r_new) if np.all(np.isfinite(r_new)) else math.inf
        ratio = (cost - cost_new) / predicted if predicted > 0 else -1.0
        if ratio > 0:
            x, r, cost, system = trial, r_new, cost_new, None
            J, njev = np.asarray(jac(x, r), dtype=float), njev + 1
            lam *= max(1.0 / 3.0, 1.0 - (2.0 * ratio - 1.0) ** 3)
            nu = 2.0
        else:
            lam *= nu
            nu *= 2.0
        if small:
            return _done(x, r, J, 3, nfev, njev)


def _inside(x: Array, step: Array, lower: Array, upper: Array, scale: Array) -> Array:
    """``x + step`` with each coordinate that would leave the box stopped
    :data:`STEP_BACK` of the way to its bound, or on it once it is within
    :data:`SNAP` ``scale`` of it. Iterates approach a bound from inside, as scipy's
    ``trf`` keeps them (the model may not hold on it: a first touch at the very tip),
    and land on it only from close by; there the gradient holds the coordinate
    (:func:`levenberg_marquardt`) and the others' steps are solved without it."""
    trial = x + step
    low, high = trial < lower, trial > upper
    if low.any() or high.any():
        for out, bound in ((low, lower), (high, upper)):
            gap = bound - x
            trial = np.where(out, np.where(np.abs(gap) <= SNAP * scale, bound,
                                           x + STEP_BACK * gap), trial)  # fmt: skip
    return trial


#: The share of the way to a bound a step that would cross it goes (:func:`_inside`).
STEP_BACK = 0.995

#: Within this many ``scale`` of a bound, a step that would cross it lands on it.
SNAP = 1e-6


def _sq(v: Array) -> float:
    return float(v @ v)


@dataclass(frozen=True)
class _System:
    """The damped normal equations at one point, diagonalised once for every ``lam``:
    over the free coordinates, ``A + lam D = D^(1/2) V (W + lam) V^T D^(1/2)``."""

    free: NDArray[np.bool_]
    root: Array  # D^(-1/2), (f,)
    V: Array  # (f, f)
    w: Array  # (f,)
    b: Array  # V^T D^(-1/2) g, (f,)

    @property
    def decrement(self) -> float:
        """The fall of the cost the undamped Gauss-Newton step promises, ``g^T A^-1 g / 2``
        (``inf`` where ``A`` is singular)."""
        w = self.w  # ascending
        if not w[0] > 1e-14 * w[-1]:
            return math.inf
        return 0.5 * float(self.b @ (self.b / w))

    def step(self, lam: float) -> Array:
        """The damped step ``-(A + lam D)^-1 g``, zero on the held coordinates."""
        out = np.zeros(len(self.free))
        out[self.free] = -self.root * (self.V @ (self.b / (self.w + lam)))
        return out


def _system(A: Array, g: Array, metric: Array, free: NDArray[np.bool_]) -> _System:
    d = metric[free]
    root = 1.0 / np.sqrt(np.maximum(d, 1e-12 * max(float(d.max()), 1e-300)))
    Af = A[free][:, free] if not free.all() else A
    w, V = np.linalg.eigh(root[:, None] * Af * root[None, :])
    return _System(free, root, V, w, V.T @ (root * g[free]))
