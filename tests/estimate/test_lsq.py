"""The fits' Levenberg-Marquardt against scipy's least_squares (the reference)."""

import numpy as np
import pytest
from scipy.optimize import least_squares

from tactile.estimate.lsq import MESSAGES, levenberg_marquardt

INF = np.inf


def _both(fun, jac, x0, lower, upper, x_scale, tol=1e-10, max_nfev=200):
    ours = levenberg_marquardt(fun, jac, np.asarray(x0, float), lower=np.asarray(lower, float),
                               upper=np.asarray(upper, float),
                               x_scale=np.asarray(x_scale, float), max_nfev=max_nfev,
                               tol=tol)  # fmt: skip
    ref = least_squares(fun, x0, jac=jac, bounds=(lower, upper), method="trf",
                        x_scale=x_scale, xtol=tol, ftol=tol, gtol=tol,
                        max_nfev=max_nfev)  # fmt: skip
    return ours, ref


def _rosenbrock(u):
    return np.array([10.0 * (u[1] - u[0] ** 2), 1.0 - u[0]])


def _rosenbrock_jac(u):
    return np.array([[-20.0 * u[0], 10.0], [-1.0, 0.0]])


def test_rosenbrock_from_far_reaches_scipys_minimum():
    ours, ref = _both(_rosenbrock, _rosenbrock_jac, [-1.2, 1.0], [-INF, -INF], [INF, INF],
                      [1.0, 1.0])  # fmt: skip
    assert ours.success and ours.status in (1, 2, 3, 4)
    np.testing.assert_allclose(ours.x, [1.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(ours.x, ref.x, atol=1e-6)
    assert ours.cost <= ref.cost + 1e-12
    assert ours.message == MESSAGES[ours.status]


def test_a_bound_holds_where_the_free_minimum_lies_outside_the_box():
    """Minimum of ``|x - (2, -3)|^2`` in ``[0, 1] x [-1, 1]``: the corner ``(1, -1)``, both
    parameters held at a bound."""

    def fun(u):
        return u - np.array([2.0, -3.0])

    def jac(u):
        return np.eye(2)

    ours, ref = _both(fun, jac, [0.5, 0.0], [0.0, -1.0], [1.0, 1.0], [1.0, 0.1])
    assert ours.success
    np.testing.assert_allclose(ours.x, [1.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(ours.x, ref.x, atol=1e-8)
    np.testing.assert_allclose(ours.cost, 0.5 * (1.0 + 4.0), rtol=1e-12)


def test_a_parameter_without_effect_stays_put():
    """A zero Jacobian column (the fits' friction at its bound ``mu = 0``) is no
    singularity: the damped step leaves it where it is."""
    rng = np.random.default_rng(0)
    A = rng.normal(size=(30, 2))
    y = A @ [0.3, -0.7] + 0.01 * rng.normal(size=30)

    def fun(u):
        return A @ u[:2] - y

    def jac(u):
        return np.column_stack([A, np.zeros(30)])

    ours, ref = _both(fun, jac, [0.0, 0.0, 0.25], [-INF, -INF, 0.0], [INF, INF, 1.0],
                      [1.0, 1.0, 1.0])  # fmt: skip
    assert ours.success and ours.x[2] == 0.25
    np.testing.assert_allclose(ours.x[:2], np.linalg.lstsq(A, y, rcond=None)[0], atol=1e-9)
    np.testing.assert_allclose(ours.x[:2], ref.x[:2], atol=1e-8)


def test_running_out_of_evaluations_is_reported_not_success():
    ours = levenberg_marquardt(_rosenbrock, _rosenbrock_jac, np.array([-1.2, 1.0]),
                               lower=np.full(2, -INF), upper=np.full(2, INF),
                               x_scale=np.ones(2), max_nfev=3, tol=1e-12)  # fmt: skip
    assert ours.status == 0 and not ours.success and ours.nfev <= 3
    assert "maximum number of function evaluations" in ours.message


@pytest.mark.parametrize("seed", range(6))
def test_random_bounded_curve_fits_agree_with_scipy(seed):
    """``y = a exp(-b t) + c`` with noise, bounds that bind for some seeds: the same
    minimum as scipy's trust-region reflective, in cost and place."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 4.0, 40)
    truth = rng.uniform([0.5, 0.3, -0.5], [2.0, 2.0, 0.5])
    y = truth[0] * np.exp(-truth[1] * t) + truth[2] + 0.02 * rng.normal(size=len(t))

    def fun(u):
        return u[0] * np.exp(-u[1] * t) + u[2] - y

    def jac(u):
        e = np.exp(-u[1] * t)
        return np.column_stack([e, -u[0] * t * e, np.ones_like(t)])

    lower, upper = [0.0, 0.0, -0.2], [3.0, 1.2, 0.2]
    ours, ref = _both(fun, jac, [1.0, 1.0, 0.0], lower, upper, [0.1, 0.1, 0.05])
    assert ours.success
    assert np.all(ours.x >= lower) and np.all(ours.x <= upper)
    assert abs(ours.cost - ref.cost) <= 1e-8 * ref.cost
    np.testing.assert_allclose(ours.x, ref.x, atol=1e-5)
    np.testing.assert_allclose(ours.jac, jac(ours.x), rtol=1e-15)
