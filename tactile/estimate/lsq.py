"""Bounded nonlinear least squares for the fits' small problems: Levenberg-Marquardt.

The fits (:mod:`tactile.estimate.fit`) minimise ``0.5 |r(x)|^2`` over three or four
box-bounded parameters with an analytic Jacobian, from starts close to the minimum,
a few hundred times per benchmark run. :func:`scipy.optimize.least_squares` (``trf``)
solves them in 4-9 iterations, but spends about 0.3 ms per iteration on its own
bookkeeping, more than the model costs (BENCHMARKS.md, "Session 6"). This is the
textbook method for such problems, with the same conventions:

* the variables are scaled by ``x_scale`` (the problem is solved in ``x / x_scale``);
* each step solves ``(J^T J + lam I) dz = -J^T r`` in the scaled variables over the
  parameters not held at a bound (a parameter at a bound whose gradient points out of
  the box is held there), and is then clipped to the box;
* a step is taken when it lowers the cost; ``lam`` then shrinks by Nielsen's rule
  (``max(1/3, 1 - (2 rho - 1)^3)``, ``rho`` the actual over the predicted decrease),
  else it grows by a factor that doubles with every refusal (Nielsen 1999, "Damping
  parameter in Marquardt's method", IMM-REP-1999-05);
* it stops by scipy's tests, with scipy's status codes and messages: ``gtol`` on the
  scaled free gradient, ``ftol`` on the cost's decrease, ``xtol`` on the step.

It never fails silently: running out of evaluations is status 0, not success.
:func:`scipy.optimize.least_squares` stays the reference; the tests check that both
find the same minimum of the fits' problems.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import OptimizeResult

__all__ = ["levenberg_marquardt", "MESSAGES"]

Array = NDArray[np.float64]
LAM0 = 1e-6

#: Messages of the status codes, scipy's (:func:`scipy.optimize.least_squares`).
MESSAGES = {
    0: "The maximum number of function evaluations is exceeded.",
    1: "`gtol` termination condition is satisfied.",
    2: "`ftol` termination condition is satisfied.",
    3: "`xtol` termination condition is satisfied.",
    4: "Both `ftol` and `xtol` termination conditions are satisfied.",
}


def levenberg_marquardt(
    fun: Callable[[Array], Array], jac: Callable[[Array], Array], x0: Array, *,
    lower: Array, upper: Array, x_scale: Array, max_nfev: int, tol: float,
) -> OptimizeResult:  # fmt: skip
    """Minimise ``0.5 |fun(x)|^2`` over ``lower <= x <= upper`` (module docstring).

    Parameters
    ----------
    fun : callable
        Residuals ``r(x)``, shape (m,), finite.
    jac : callable
        Their Jacobian at a point ``fun`` was last called at, shape (m, n); asked only
        at the points taken.
    x0 : ndarray, shape (n,)
        Start (clipped to the box).
    lower, upper : ndarray, shape (n,)
        Bounds (``-inf``/``inf`` for none).
    x_scale : ndarray, shape (n,)
        Characteristic size of each variable's change.
    max_nfev : int
        Most evaluations of ``fun``.
    tol : float
        ``ftol``, ``xtol`` and ``gtol`` alike, as scipy's.

    Returns
    -------
    scipy.optimize.OptimizeResult
        ``x``, ``cost`` (``0.5 |r|^2``), ``fun``, ``jac`` (at ``x``), ``status`` (0-4,
        :data:`MESSAGES`), ``message``, ``success`` (``status > 0``), ``nfev``, ``njev``.
    """
    x = np.clip(np.asarray(x0, dtype=float), lower, upper)
    r = fun(x)
    J = jac(x)
    nfev = njev = 1
    cost = 0.5 * float(r @ r)
    lam, grow, status = -1.0, 2.0, 0
    while nfev < max_nfev:
        g = J.T @ r
        free = ~(((x <= lower) & (g > 0)) | ((x >= upper) & (g < 0)))
        Js = J[:, free] * x_scale[free]
        gs = g[free] * x_scale[free]
        if not gs.size or np.abs(gs).max() < tol:
            status = 1
            break
        A = Js.T @ Js
        if lam < 0:
            lam = LAM0 * float(np.diag(A).max())
        dz = np.linalg.solve(A + lam * np.eye(len(A)), -gs)
        trial = x.copy()
        trial[free] += dz * x_scale[free]
        trial = np.clip(trial, lower, upper)
        step = trial - x
        r_new = fun(trial)
        nfev += 1
        cost_new = 0.5 * float(r_new @ r_new)
        Jstep = J @ step
        predicted = -float(g @ step) - 0.5 * float(Jstep @ Jstep)
        actual = cost - cost_new
        small = np.linalg.norm(step / x_scale) < tol * (tol + np.linalg.norm(x / x_scale))
        if actual > 0.0 and np.isfinite(cost_new):
            rho = actual / predicted if predicted > 0.0 else 1.0
            flat = actual < tol * cost and rho > 0.25
            x, r, cost = trial, r_new, cost_new
            J = jac(x)
            njev += 1
            lam *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            grow = 2.0
            status = 4 if flat and small else 2 if flat else 3 if small else 0
            if status:
                break
        else:
            if small:
                status = 3
                break
            lam *= grow
            grow *= 2.0
    return OptimizeResult(x=x, cost=cost, fun=r, jac=J, status=status,
                          message=MESSAGES[status], success=status > 0, nfev=nfev,
                          njev=njev)  # fmt: skip
