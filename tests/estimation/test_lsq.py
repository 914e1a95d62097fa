"""The fits' Levenberg-Marquardt against scipy's trust region, its bounds and statuses."""

import numpy as np
import pytest
from scipy.optimize import least_squares

from tactile.estimation.lsq import SNAP, STATUS, STEP_BACK, levenberg_marquardt

_T = np.linspace(0.0, 1.0, 60)
_Y = 2.0 * np.exp(-1.3 * _T) + 0.5 + 0.01 * np.random.default_rng(3).standard_normal(60)


def _decay(x):
    return x[0] * np.exp(-x[1] * _T) + x[2] - _Y


def _decay_jac(x, r=None):
    e = np.exp(-x[1] * _T)
    return np.stack([e, -x[0] * _T * e, np.ones_like(_T)], axis=1)


def _rosenbrock(x):
    return np.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]])


def _rosenbrock_jac(x, r=None):
    return np.array([[-20.0 * x[0], 10.0], [-1.0, 0.0]])


INF = np.inf
#: (residuals, Jacobian, start, lower, upper): the minimum inside, on a bound, at a corner.
PROBLEMS = {
    "decay, free": (_decay, _decay_jac, [1.0, 1.0, 0.0], [-INF, 0.0, -INF], [INF, 10.0, INF]),
    "decay, rate held": (
        _decay,
        _decay_jac,
        [1.0, 0.5, 0.0],
        [-INF, 0.0, -INF],
        [INF, 1.0, INF],
    ),  # fmt: skip
    "rosenbrock, free": (_rosenbrock, _rosenbrock_jac, [-1.2, 1.0], [-INF, -INF], [INF, INF]),
    "rosenbrock, corner": (
        _rosenbrock,
        _rosenbrock_jac,
        [-1.2, 0.1],
        [-2.0, -1.0],
        [0.5, 0.2],
    ),  # fmt: skip
}


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_it_reaches_the_trust_regions_minimum(name):
    fun, jac, x0, lo, hi = PROBLEMS[name]
    lo, hi = np.array(lo), np.array(hi)
    ours = levenberg_marquardt(fun, jac, np.array(x0), lo, hi, scale=np.ones(len(x0)),
                               xtol=1e-14, ftol=1e-14, gtol=1e-14)  # fmt: skip
    ref = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", xtol=1e-14,
                        ftol=1e-14, gtol=1e-14)  # fmt: skip
    assert ours.success, ours.message
    assert np.all((ours.x >= lo) & (ours.x <= hi))
    assert ours.cost <= ref.cost + 1e-12 * max(ref.cost, 1e-300) + 1e-24
    assert np.allclose(ours.x, ref.x, rtol=1e-6, atol=1e-7)
    assert ours.cost == pytest.approx(0.5 * float(fun(ours.x) @ fun(ours.x)), rel=1e-15)


@pytest.mark.parametrize("ftol", [1e-6, 1e-10, 1e-14])
def test_ftol_bounds_the_step_left_to_the_minimum(ftol):
    """For linear residuals the undamped Gauss-Newton step is exact, so stopping on its
    promised fall ``<= ftol F`` leaves ``|A (x - x*)| <= sqrt(2 ftol F)``."""
    rng = np.random.default_rng(1)
    A, b = rng.standard_normal((40, 4)), rng.standard_normal(40)
    sol = levenberg_marquardt(lambda x: A @ x - b, lambda x, r: A, np.zeros(4),
                              np.full(4, -INF), np.full(4, INF), scale=np.ones(4),
                              ftol=ftol, xtol=1e-300, gtol=1e-300)  # fmt: skip
    assert sol.status == 2, sol.message
    best = np.linalg.lstsq(A, b, rcond=None)[0]
    assert np.linalg.norm(A @ (sol.x - best)) <= np.sqrt(2.0 * ftol * sol.cost)
    assert sol.nfev <= 8, sol.nfev


def test_a_coordinate_the_gradient_pushes_out_stays_on_its_bound():
    """Starting on the bound ``x1 <= 1`` of ``(x0 - 1)^2 + (x1 - 3)^2``: ``x1`` is held
    there (never outside), ``x0`` still converges."""
    fun = lambda x: np.array([x[0] - 1.0, x[1] - 3.0])  # noqa: E731
    jac = lambda x, r: np.eye(2)  # noqa: E731
    sol = levenberg_marquardt(fun, jac, np.array([5.0, 1.0]), np.array([-INF, -INF]),
                              np.array([INF, 1.0]), scale=np.ones(2))  # fmt: skip
    assert sol.success
    assert sol.x[1] == 1.0
    assert abs(sol.x[0] - 1.0) <= np.sqrt(2.0 * 1e-10 * sol.cost)  # ftol's bound (above)


def test_a_bound_is_approached_from_inside_and_landed_on_from_close_by():
    """From inside, the same problem's first step stops short of the bound
    (:data:`STEP_BACK` of the way), later ones land on it once within :data:`SNAP`; no
    point tried is outside, and ``x0`` converges with ``x1`` held."""
    tried = []

    def fun(x):
        tried.append(x.copy())
        return np.array([x[0] - 1.0, x[1] - 3.0])

    sol = levenberg_marquardt(fun, lambda x, r: np.eye(2), np.array([5.0, 0.0]),
                              np.array([-INF, -INF]), np.array([INF, 1.0]),
                              scale=np.ones(2))  # fmt: skip
    assert sol.success
    assert tried[1][1] == pytest.approx(STEP_BACK, rel=1e-12)
    assert all(p[1] <= 1.0 for p in tried)
    first_on = next(k for k, p in enumerate(tried) if p[1] == 1.0)
    assert 1.0 - tried[first_on - 1][1] <= SNAP
    assert sol.x[1] == 1.0
    assert abs(sol.x[0] - 1.0) <= np.sqrt(2.0 * 1e-10 * sol.cost)


def test_a_step_into_non_finite_residuals_is_refused():
    """``x - 2`` is NaN past ``x = 1.5``: the full step is refused, shorter ones are
    taken, and the result is the best finite point, at the edge."""

    def fun(x):
        return np.array([x[0] - 2.0 if x[0] <= 1.5 else np.nan])

    sol = levenberg_marquardt(fun, lambda x, r: np.ones((1, 1)), np.array([0.0]),
                              np.array([-INF]), np.array([INF]), scale=np.ones(1),
                              max_nfev=200)  # fmt: skip
    assert np.isfinite(sol.cost) and 1.49 < sol.x[0] <= 1.5


def test_non_finite_residuals_at_the_start_are_a_failure_not_an_exception():
    sol = levenberg_marquardt(lambda x: np.array([np.nan, 1.0]), lambda x, r: np.eye(2),
                              np.zeros(2), np.full(2, -INF), np.full(2, INF),
                              scale=np.ones(2))  # fmt: skip
    assert sol.status == -1 and not sol.success
    assert sol.message == STATUS[-1] and sol.nfev == 1 and sol.njev == 0


def test_running_out_of_evaluations_is_not_success():
    sol = levenberg_marquardt(_rosenbrock, _rosenbrock_jac, np.array([-1.2, 1.0]),
                              np.full(2, -INF), np.full(2, INF), scale=np.ones(2),
                              max_nfev=3)  # fmt: skip
    assert sol.status == 0 and not sol.success
    assert sol.nfev == 3 and "maximum number of function evaluations" in sol.message
