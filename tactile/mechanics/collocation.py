"""Gauss-Legendre collocation of whisker segments under fixed loads (batched).

Between two contacts the whisker carries a constant force ``G`` and obeys (nondimensional,
arc length ``s``, see :mod:`tactile.mechanics.multicontact`)::

    x' = cos(theta),  y' = sin(theta),  theta' = kappa0(s) + m / EI(s),
    m' = G_x sin(theta) - G_y cos(theta).

The moment is an integral of the position, ``m = m_a + G_x (y - y_a) - G_y (x - x_a)``, so
the tangent angles at the ``n`` Gauss-Legendre nodes ``tau_k`` of a step ``[s_a, s_a + H]``
are its only unknowns. The collocation equations (the ``n``-stage Gauss implicit
Runge-Kutta method)::

    theta_k = theta_a + H sum_j A_kj f_j,       f_j = kappa0(s_j) + m_j / EI(s_j),
    m_k = m_a + H sum_j A_kj (G_x sin theta_j - G_y cos theta_j),

with ``A_kj = int_0^tau_k l_j`` (``l_j`` the Lagrange polynomials of the nodes), are solved
by Newton's method with their exact ``n x n`` Jacobian, for every member of a batch at
once. The state at the step's end is the Gauss quadrature ``y_a + H sum_j b_j (...)_j``
(order ``2 n``); inside the step the collocation polynomial (degree ``n``) gives it.

**Accuracy and step size.** ``H`` times the two highest Legendre coefficients of
``theta'`` on a step (its *tail*) measures how well the polynomial resolves the solution:
the error inside the step is of the order of the tail, the error at its end (by
superconvergence) of the tail's square. A step is accepted when the tail is below
:data:`TOL` (1e-10: end states to round-off on smooth profiles, and to a few 1e-10 on
tabulated profiles, whose cubic splines' third derivatives jump at the samples) or,
when states inside are wanted, below :data:`DENSE_TOL` (1e-12). Each call first tries
the whole segment in one step of :data:`NODES` = 16 nodes, then the same step with 32
nodes (dense output starts there), then shorter steps (shrunk by the tail's decay,
``H^n``). A rest curvature or moderate
load needs one step of 16 nodes; a rat-like taper (``EI`` falling 15^4-fold) or a strong
load one of 32. Members of a batch share the steps (fractions of each member's segment),
so the finite-difference perturbations of one state (a Newton Jacobian's batch) are
integrated with the same discretisation and differ smoothly.

Profiles enter only through ``EI`` and ``kappa0`` at the nodes, one vectorised call each
per step. The nodes are interior, so the tip of a full cone (``EI(1) = 0``) is never
evaluated, and an unloaded stretch (``m = 0`` exactly) keeps its rest shape exactly.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple, cast

import numpy as np
from numpy.polynomial import legendre
from numpy.typing import ArrayLike, NDArray

from tactile.mechanics.profile import Profile

__all__ = ["DENSE_TOL", "NODES", "TOL", "integrate"]

Array = NDArray[np.float64]

#: Collocation nodes of a step's first try (then twice as many).
NODES = 16
#: Accepted tail of a step (``H`` times the top two Legendre coefficients of ``theta'``)
#: when only the end states are wanted (their error is of the tail's square).
TOL = 1e-10
#: Accepted tail when states inside the segment are wanted (dense output).
DENSE_TOL = 1e-12
#: Estimated error (rad) of the nodal angles that ends a step's Newton iteration.
_NEWTON_TOL = 1e-15
_MAX_NEWTON = 12
#: Smallest step, as a fraction of the segment; below it the integration has failed.
_MIN_STEP = 1e-6
#: A segment whose tangent turns by more than this (rad) has failed: no contact state
#: coils a whisker 16 times, but a trial state runs into a zero of ``EI`` that way (a
#: contact past the tip of a steep taper), where the steps would shrink without end.
_MAX_TURN = 100.0


class _Rule(NamedTuple):
    """Gauss-Legendre collocation tables on ``[0, 1]`` with ``n`` nodes.

    Attributes
    ----------
    nodes, weights : ndarray, shape (n,)
        ``tau_k`` and the quadrature weights ``b_k``.
    integral : ndarray, shape (n, n)
        ``A_kj = int_0^tau_k l_j``.
    modal : ndarray, shape (n, n)
        Nodal values to Legendre coefficients (on ``[0, 1]``).
    barycentric : ndarray, shape (n + 1,)
        Barycentric interpolation weights of the points ``(0, tau_1, ..., tau_n)``, where
        the states of a step are known (its start and nodes).
    """

    nodes: NDArray[np.float64]
    weights: NDArray[np.float64]
    integral: NDArray[np.float64]
    modal: NDArray[np.float64]
    barycentric: NDArray[np.float64]


def _integral_weights(tau: NDArray[np.float64], modal: NDArray[np.float64]) -> NDArray[np.float64]:
    """``int_0^tau l_j`` for the points ``tau`` (m,) in ``[0, 1]``: shape (m, n).

    Uses ``int_{-1}^x P_i = (P_{i+1}(x) - P_{i-1}(x)) / (2 i + 1)`` (``i >= 1``) for the
    Legendre polynomials ``P_i`` in ``x = 2 tau - 1``, then the nodal basis (``modal``).
    """
    n = modal.shape[0]
    x = 2.0 * np.asarray(tau, dtype=float) - 1.0
    p = legendre.legvander(x, n)
    i = np.arange(1, n)
    primitive = np.empty((len(x), n))
    primitive[:, 0] = x + 1.0
    primitive[:, 1:] = (p[:, 2:] - p[:, :-2]) / (2 * i + 1)
    return 0.5 * primitive @ modal


@lru_cache(maxsize=4)
def _rule(n: int) -> _Rule:
    """The tables of ``n``-node Gauss-Legendre collocation on ``[0, 1]``."""
    # numpy's stubs type these float64 arrays as floating[Any].
    x, w = cast("tuple[Array, Array]", legendre.leggauss(n))
    modal = cast(Array, np.linalg.inv(legendre.legvander(x, n - 1)))
    nodes = 0.5 * (x + 1.0)
    points = np.concatenate([[0.0], nodes])
    gaps = points[:, None] - points[None, :]
    np.fill_diagonal(gaps, 1.0)
    barycentric = 1.0 / np.prod(gaps, axis=1)
    return _Rule(nodes, 0.5 * w, _integral_weights(nodes, modal), modal,
                 barycentric / np.max(np.abs(barycentric)))  # fmt: skip


def _interpolation(tau: NDArray[np.float64], rule: _Rule) -> NDArray[np.float64]:
    """Weights (m, n + 1) that interpolate values at ``(0, tau_1, ..., tau_n)`` to the
    points ``tau`` (m,) (the barycentric formula; exact at the points themselves)."""
    points = np.concatenate([[0.0], rule.nodes])
    gaps = tau[:, None] - points[None, :]
    hit = gaps == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        terms: Array = rule.barycentric / gaps
        terms /= terms.sum(axis=1, keepdims=True)
    on = hit.any(axis=1)
    terms[on] = hit[on]
    return terms


class _Step(NamedTuple):
    """A solved collocation step of a batch of ``B`` members (``n`` nodes).

    Attributes
    ----------
    start : ndarray, shape (4, B)
        ``(x, y, theta, m)`` at the step's start.
    length : ndarray, shape (B,)
        ``H``, the step in arc length (negative: integrated backwards).
    rate : ndarray, shape (4, B, n)
        ``d/ds`` of ``(x, y, theta, m)`` at the nodes.
    tail : float
        ``max |H| (|c_{n-2}| + |c_{n-1}|)`` over the batch, ``c`` the Legendre
        coefficients of ``theta'``; NaN if Newton failed.
    """

    start: NDArray[np.float64]
    length: NDArray[np.float64]
    rate: NDArray[np.float64]
    tail: float

    def at(self, weights: NDArray[np.float64]) -> NDArray[np.float64]:
        """States at the points whose ``int_0^tau l_j`` are ``weights`` (m, n) (the
        quadrature weights for the end, ``A`` for the nodes), shape (4, B, m)."""
        return self.start[:, :, None] + self.length[None, :, None] * (self.rate @ weights.T)

    def dense(self, tau: NDArray[np.float64], rule: _Rule) -> NDArray[np.float64]:
        """States at fractions ``tau`` (m,) of the step, shape (4, B, m): the collocation
        polynomial (degree ``n``), interpolated from the start and the nodes."""
        known = np.concatenate([self.start[:, :, None], self.at(rule.integral)], axis=2)
        return known @ _interpolation(tau, rule).T


def _rates(theta: Array, g: Array, start: Array, length: Array, curvature: Array,
           flexibility: Array, rule: _Rule) -> tuple[Array, Array, Array, Array]:  # fmt: skip
    """Nodal ``d/ds`` of ``(x, y, theta, m)``: ``(cos, sin, bend, dm)``, each (B, n).

    Parameters
    ----------
    theta : ndarray, shape (B, n)
        Nodal tangent angles.
    g : ndarray, shape (2, B)
        The force carried.
    start : ndarray, shape (4, B)
        The state at the step's start.
    length : ndarray, shape (B,)
        The step ``H``.
    curvature, flexibility : ndarray, shape (B, n)
        ``kappa0`` and ``1/EI`` at the nodes.
    """
    cos, sin = np.cos(theta), np.sin(theta)
    dm = g[0][:, None] * sin - g[1][:, None] * cos
    moment = start[3][:, None] + length[:, None] * (dm @ rule.integral.T)
    return cos, sin, curvature + moment * flexibility, dm


def _coupling(length: Array, flexibility: Array, rule: _Rule) -> Array:
    """``H^2 A diag(1/EI) A`` (B, n, n): how the nodal curvatures depend on the nodal
    moment rates, the part of the Jacobian that does not change with the angles."""
    return (length**2)[:, None, None] * ((rule.integral * flexibility[:, None, :]) @ rule.integral)


def _system(
    theta: Array,
    rates: tuple[Array, Array, Array, Array],
    start: Array,
    length: Array,
    g: Array,
    coupling: Array,
    rule: _Rule,
) -> tuple[Array, Array]:
    """Residual (B, n) of the collocation equations at nodal angles ``theta`` (B, n), whose
    :func:`_rates` are ``rates``, and its exact Jacobian ``d residual / d theta`` (B, n, n),
    ``I - coupling diag(G_x cos theta + G_y sin theta)`` (``coupling`` from
    :func:`_coupling`)."""
    cos, sin, bend, _ = rates
    residual = theta - start[2][:, None] - length[:, None] * (bend @ rule.integral.T)
    lever = g[0][:, None] * cos + g[1][:, None] * sin
    return residual, np.eye(len(rule.nodes)) - coupling * lever[:, None, :]


def _step(start: Array, s0: Array, length: Array, g: Array, profile: Profile,
          rule: _Rule) -> _Step:  # fmt: skip
    """Solve one collocation step of a batch by Newton's method.

    The iteration stops when the error left after an update, estimated from quadratic
    convergence as ``|d_k|^3 / |d_(k-1)|^2``, is below :data:`_NEWTON_TOL`.

    Parameters
    ----------
    start : ndarray, shape (4, B)
        ``(x, y, theta, m)`` at arc lengths ``s0`` (B,).
    length : ndarray, shape (B,)
        Step lengths ``H``.
    g : ndarray, shape (2, B)
        The force carried.
    profile : Profile
        ``EI(s)`` and ``kappa0(s)``.
    rule : _Rule
        The nodes.

    Returns
    -------
    _Step
        The solved step (NaN rates and tail if Newton failed).
    """
    s = s0[:, None] + length[:, None] * rule.nodes
    curvature, flexibility = profile.kappa0(s), 1.0 / profile.ei(s)
    coupling = _coupling(length, flexibility, rule)
    # Start from the whisker bent by the start moment alone (exact without a force).
    bent = curvature + start[3][:, None] * flexibility
    theta = start[2][:, None] + length[:, None] * (bent @ rule.integral.T)
    previous = None
    for _ in range(_MAX_NEWTON):
        rates = _rates(theta, g, start, length, curvature, flexibility, rule)
        residual, jac = _system(theta, rates, start, length, g, coupling, rule)
        try:
            delta = np.linalg.solve(jac, -residual[..., None])[..., 0]
        except np.linalg.LinAlgError:
            break
        theta = theta + delta
        size = float(np.max(np.abs(delta)))
        if not np.isfinite(size):
            break
        if (size if previous is None else size**3 / previous**2) <= _NEWTON_TOL:
            rate = np.stack(_rates(theta, g, start, length, curvature, flexibility, rule))
            coeffs = rate[2] @ rule.modal.T
            tail = np.abs(length) * (np.abs(coeffs[:, -1]) + np.abs(coeffs[:, -2]))
            return _Step(start, length, rate, float(np.max(tail)))
        previous = size
    return _Step(start, length, np.full((4, *theta.shape), np.nan), np.nan)


def integrate(y0: ArrayLike, start: ArrayLike, length: ArrayLike, g: Array, profile: Profile,
              sigma: ArrayLike | None = None) -> Array:  # fmt: skip
    """Integrate a batch of segments.

    Parameters
    ----------
    y0 : ndarray, shape (4, B)
        ``(x, y, theta, m)`` at the segments' starts.
    start, length : ndarray, shape (B,)
        The segments' start arc lengths and lengths (a negative length integrates
        backwards).
    g : ndarray, shape (2, B)
        The force carried over each segment.
    profile : Profile
        ``EI(s)`` and ``kappa0(s)``.
    sigma : ndarray, shape (m,), optional
        Ascending fractions of the segment at which to return the states.

    Returns
    -------
    ndarray
        The end states, shape (4, B), or with ``sigma`` the states there, shape (4, B, m).
        NaN where the integration failed (Newton or the tolerance not met down to steps
        of ``1e-6`` of the segment, or the tangent turned by more than ``100`` rad).
    """
    y0, start, length = np.asarray(y0, float), np.asarray(start, float), np.asarray(length, float)
    points = None if sigma is None else np.asarray(sigma, dtype=float)
    if not np.any(length):
        return y0 if points is None else np.repeat(y0[:, :, None], len(points), axis=2)
    rules = (_rule(NODES), _rule(2 * NODES))
    # Inside a step the polynomial converges at half the order of the step's end: dense
    # output starts with twice the nodes.
    fine = int(points is not None)
    accept = TOL if points is None else DENSE_TOL
    out = None if points is None else np.empty((*y0.shape, len(points)))
    done, h, y = 0.0, 1.0, y0
    while h >= _MIN_STEP and not np.max(np.abs(y[2] - y0[2])) > _MAX_TURN:
        rule = rules[fine]
        h = min(h, 1.0 - done)
        step = _step(y, start + done * length, h * length, g, profile, rule)
        end = step.at(rule.weights[None, :])[:, :, 0]
        tol = accept * max(1.0, float(np.max(np.abs(end[2] - y[2]))))
        growth = _growth(step.tail, tol, len(rule.nodes))
        if step.tail <= tol:
            last = h >= 1.0 - done
            if points is not None and out is not None:  # both or neither
                pick = (points >= done) & ((points <= 1.0) if last else (points < done + h))
                out[:, :, pick] = step.dense((points[pick] - done) / h, rule)
            if last:
                return end if out is None else out
            y, done, h = end, done + h, growth * h
        elif not fine:  # first twice the nodes on the same step, then shorter steps
            fine = 1
        else:
            h *= min(growth, 0.5)
    return np.full(y0.shape if out is None else out.shape, np.nan)


def _growth(tail: float, tol: float, n: int) -> float:
    """Factor for the next step from a step's ``tail`` (which falls like ``H^n``): at most
    2, and 1/4 after a failed Newton iteration (NaN tail)."""
    if not np.isfinite(tail):
        return 0.25
    return 2.0 if tail == 0.0 else min(2.0, 0.9 * (tol / tail) ** (1.0 / n))
