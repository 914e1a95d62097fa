"""Textbook solvers for the sliding tangent contact, for the contact benchmark only.

Two independent ways to solve the monotonic slide state (``T = mu N``) of the paper's
setups, written with numpy and scipy alone and sharing no code with the fast path
(:mod:`tactile.mechanics.contact`) or the reference (:mod:`tactile.mechanics.reference`).
They exist so that ``tactile bench contact`` can place the library's two solvers on a
run-time versus error front next to what one would write by hand.

Problem
-------
Disk of radius ``R = m`` centred at ``c = (1, m)``, on the whisker's left. The base pose
is ``(0, d, 0)`` in translation (control ``d``) and ``(0, 0, theta0)`` in rotation
(control ``theta0``). Between the base and the contact (arc length ``s_c``) the whisker
carries the contact force ``F = (Fx, Fy)`` (force on the whisker, world frame) and obeys

    x' = cos(theta),  y' = sin(theta),  theta' = m,  m' = Fx sin(theta) - Fy cos(theta),

with the conditions ``m(s_c) = 0``, tangent contact ``c = p + R nu(theta_c)`` (two
equations, ``p = r(s_c)``, ``nu(theta) = (-sin theta, cos theta)``) and sliding friction
``T = mu N`` with ``T = F . t(theta_c)``, ``N = -F . nu(theta_c)``. Everything is
nondimensional (``EI = 1``, ``L = 1``); loads are reported as in
:class:`tactile.mechanics.contact.Loads`: ``(Fx, Fy)`` the force the whisker exerts on its
base and ``M = m(0)`` the base moment.

Methods
-------
:func:`bvp_slide_state`
    Collocation with :func:`scipy.integrate.solve_bvp` on ``t = s / s_c`` in ``[0, 1]``,
    state ``(x, y, theta, m)`` and unknown parameters ``(Fx, Fy, s_c)``, with analytic
    Jacobians of the right-hand side and of the boundary conditions.
:func:`shooting_slide_state`
    The paper's integral formulation (its Eq. 8a--8c) solved by
    :func:`scipy.optimize.fsolve` for ``(Fx, Fy, theta_c)``: ``s_c``, ``x_c - x_b`` and
    ``y_c - y_b`` are integrals over the tangent angle of ``(1, cos theta, sin theta) /
    |theta'|``, with the *corrected* first integral
    ``theta'^2 / 2 = F . (t(theta_c) - t(theta))`` (see docs/mechanics.md: the paper's Eq. 8f
    is wrong with friction), by :func:`scipy.integrate.quad`.

    ``|theta'|`` vanishes like ``sqrt(theta - theta_c)`` at the contact, and also at the
    base if the base moment vanishes. Both endpoint singularities are integrable and are
    removed by the substitution ``theta = theta_c + Delta sin^2(phi)``, ``phi`` in
    ``[0, pi/2]``, ``Delta = theta_b - theta_c``, which makes the integrands smooth.
    The form needs ``theta`` monotonic from base to contact: a whisker with an inflection
    (``theta'`` changing sign) has no such parameterisation, and the solve fails (reported,
    never hidden).

Both return :class:`TextbookState`; non-convergence is reported in ``success`` and
``message``, never raised.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import quad, solve_bvp
from scipy.optimize import fsolve

from tactile.errors import TactileInputError

__all__ = ["TextbookState", "SlideCase", "bvp_slide_state", "shooting_slide_state"]

_BAD = 1e3  # residual returned where the integral formulation is undefined


class SlideCase(NamedTuple):
    """A paper setup: driving mode, ``m = R/L`` (disk at ``(1, m)``), ``mu``, ``L_w/L``.

    Any object with these four attributes may be passed where a ``SlideCase`` is expected.
    """

    mode: str
    radius: float
    mu: float
    length: float


class TextbookState(NamedTuple):
    """A slide state from a textbook solver (nondimensional, world frame).

    Attributes
    ----------
    success : bool
        The solver reported convergence and the state is admissible (``N > 0``,
        ``0 < s_c <= L_w``).
    message : str
        Solver message.
    Fx, Fy : float
        Force the whisker exerts on its base (= contact force on the whisker), ``EI/L^2``.
    M : float
        Base moment, counter-clockwise positive, ``EI/L``.
    contact_arc_length : float
        ``s_c``, units of ``L``.
    contact_angle : float
        Whisker tangent angle at the contact, rad.
    nfev : int
        Right-hand side calls (collocation, each over the whole mesh) or residual
        evaluations (shooting).
    warm : Any
        Opaque warm start for the next solve of the same method (pass it as ``guess``).
    """

    success: bool
    message: str
    Fx: float
    Fy: float
    M: float
    contact_arc_length: float
    contact_angle: float
    nfev: int
    warm: Any


def _base_pose(mode: str, control: float) -> tuple[float, float, float]:
    """Base pose ``(x_b, y_b, theta_b)`` of the paper's driving modes."""
    if mode == "translation":
        return 0.0, control, 0.0
    if mode == "rotation":
        return 0.0, 0.0, control
    raise TactileInputError(f"mode: must be 'rotation' or 'translation', got {mode!r}")


def _onset_guess(mode: str, control: float) -> tuple[float, float, float]:
    """Small-deflection guess ``(N, theta_c, s_c)``: a unit cantilever deflected by the control.

    The tip deflection ``control`` of a linear cantilever of length 1 needs ``N = 3 control``
    and turns its end by ``-1.5 control`` relative to the base.
    """
    theta_b = _base_pose(mode, control)[2]
    return 3.0 * control, theta_b - 1.5 * control, 1.0


def _force(normal: float, mu: float, theta_c: float) -> tuple[float, float]:
    """Contact force ``F = N (-nu(theta_c) + mu t(theta_c))`` of a sliding contact."""
    c, s = math.cos(theta_c), math.sin(theta_c)
    return normal * (s + mu * c), normal * (-c + mu * s)


# ----------------------------------------------------------------------------------------
# collocation (scipy.integrate.solve_bvp)
# ----------------------------------------------------------------------------------------


def _bvp_rhs(
    t: NDArray[np.float64], y: NDArray[np.float64], p: NDArray[np.float64]
) -> NDArray[np.float64]:
    fx, fy, sc = p
    c, s = np.cos(y[2]), np.sin(y[2])
    rates: NDArray[np.float64] = sc * np.vstack([c, s, y[3], fx * s - fy * c])
    return rates


def _bvp_rhs_jac(
    t: NDArray[np.float64], y: NDArray[np.float64], p: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    fx, fy, sc = p
    c, s = np.cos(y[2]), np.sin(y[2])
    n = y.shape[1]
    dy = np.zeros((4, 4, n))
    dy[0, 2] = -sc * s
    dy[1, 2] = sc * c
    dy[2, 3] = sc
    dy[3, 2] = sc * (fx * c + fy * s)
    dp = np.zeros((4, 3, n))
    dp[3, 0] = sc * s
    dp[3, 1] = -sc * c
    dp[:, 2] = np.vstack([c, s, y[3], fx * s - fy * c])
    return dy, dp


class _BvpConditions:
    """Boundary conditions of the collocation problem and their Jacobians."""

    def __init__(self, base: tuple[float, float, float], radius: float, mu: float) -> None:
        self.base, self.radius, self.mu = base, radius, mu

    def __call__(
        self, ya: NDArray[np.float64], yb: NDArray[np.float64], p: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        fx, fy, _ = p
        r = self.radius
        c, s = math.cos(yb[2]), math.sin(yb[2])
        tang = fx * c + fy * s
        normal = fx * s - fy * c
        return np.array(
            [
                ya[0] - self.base[0],
                ya[1] - self.base[1],
                ya[2] - self.base[2],
                yb[3],
                yb[0] - r * s - 1.0,
                yb[1] + r * c - r,
                tang - self.mu * normal,
            ]
        )

    def jac(
        self, ya: NDArray[np.float64], yb: NDArray[np.float64], p: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        fx, fy, _ = p
        r, mu = self.radius, self.mu
        c, s = math.cos(yb[2]), math.sin(yb[2])
        da = np.zeros((7, 4))
        da[0, 0] = da[1, 1] = da[2, 2] = 1.0
        db = np.zeros((7, 4))
        db[3, 3] = 1.0
        db[4, 0], db[4, 2] = 1.0, -r * c
        db[5, 1], db[5, 2] = 1.0, -r * s
        # d/dtheta of T = fx c + fy s and of N = fx s - fy c
        db[6, 2] = (-fx * s + fy * c) - mu * (fx * c + fy * s)
        dp = np.zeros((7, 3))
        dp[6, 0] = c - mu * s
        dp[6, 1] = s + mu * c
        return da, db, dp


def _bvp_initial(
    mode: str, mu: float, control: float, nodes: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Mesh, state and parameters of the small-deflection guess."""
    xb, yb, thb = _base_pose(mode, control)
    normal, theta_c, sc = _onset_guess(mode, control)
    t = np.linspace(0.0, 1.0, nodes)
    theta = thb + (theta_c - thb) * t * (2.0 - t)  # cantilever slope, quadratic in s
    y = np.vstack(
        [
            xb + sc * t * math.cos(thb),
            yb + sc * t * math.sin(thb),
            theta,
            -normal * sc * (1.0 - t),
        ]
    )
    return t, y, np.array([*_force(normal, mu, theta_c), sc])


def bvp_slide_state(
    case: SlideCase,
    control: float,
    *,
    guess: Any = None,
    tol: float = 1e-6,
    nodes: int = 11,
    max_nodes: int = 20_000,
) -> TextbookState:
    """Slide state at one control by collocation (:func:`scipy.integrate.solve_bvp`).

    Parameters
    ----------
    case : SlideCase
        Mode, disk radius, friction and whisker length.
    control : float
        ``d`` (``L``) or ``theta0`` (rad) from first contact, ``> 0``.
    guess : Any, optional
        ``warm`` of a previous state (its solution, re-sampled on ``nodes`` points and
        used as the initial mesh); without it the small-deflection guess.
    tol : float
        ``solve_bvp`` tolerance (relative collocation residual; also ``bc_tol``).
    nodes : int
        Initial mesh nodes on ``[0, 1]``.
    max_nodes : int
        Mesh cap of ``solve_bvp``.

    Returns
    -------
    TextbookState
        ``success`` requires ``solve_bvp``'s success and an admissible state. ``warm``
        is the ``solve_bvp`` solution object.
    """
    base = _base_pose(case.mode, control)
    if guess is None:
        t, y0, p0 = _bvp_initial(case.mode, case.mu, control, nodes)
    else:
        t = np.linspace(0.0, 1.0, nodes)
        y0, p0 = guess.sol(t), np.array(guess.p)
    bc = _BvpConditions(base, case.radius, case.mu)
    count = [0]

    def rhs(
        t: NDArray[np.float64], y: NDArray[np.float64], p: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        count[0] += 1
        return _bvp_rhs(t, y, p)

    sol = solve_bvp(
        rhs,
        bc,
        t,
        y0,
        p0,
        fun_jac=_bvp_rhs_jac,
        bc_jac=bc.jac,
        tol=tol,
        bc_tol=tol,
        max_nodes=max_nodes,
    )
    fx, fy, sc = (float(v) for v in sol.p)
    loads = (fx, fy, float(sol.y[3, 0]), sc, float(sol.y[2, -1]))
    return _state(case, bool(sol.success), sol.message, loads, count[0], sol)


def _state(
    case: SlideCase,
    converged: bool,
    message: str,
    loads: tuple[float, float, float, float, float],
    nfev: int,
    warm: Any,
) -> TextbookState:
    """A :class:`TextbookState` from ``(Fx, Fy, M, s_c, theta_c)``, checked for admissibility."""
    fx, fy, _, sc, theta_c = loads
    normal = fx * math.sin(theta_c) - fy * math.cos(theta_c)
    admissible = normal > 0.0 and 0.0 < sc <= case.length
    if converged and not admissible:
        message = (
            f"inadmissible state: N = {normal:.3g}, s_c = {sc:.6g} (need N > 0, 0 < s_c <= L_w)"
        )
    return TextbookState(converged and admissible, message, *loads, nfev, warm)


# ----------------------------------------------------------------------------------------
# paper-style shooting on the integral formulation (scipy.optimize.fsolve + quad)
# ----------------------------------------------------------------------------------------


class _Integrals:
    """``theta'^2`` and the Eq. 8 integrals for one force and contact angle."""

    def __init__(self, fx: float, fy: float, theta_c: float, delta: float) -> None:
        self.fx, self.fy, self.theta_c, self.delta = fx, fy, theta_c, delta

    def curvature_sq(self, w: float) -> float:
        """``theta'^2`` at ``theta = theta_c + w``: ``2 F . (t(theta_c) - t(theta))``.

        Written as ``-4 sin(w/2) F . nu(theta_c + w/2)`` so that it keeps its relative
        accuracy as ``w -> 0``.
        """
        a = self.theta_c + 0.5 * w
        f_nu = -self.fx * math.sin(a) + self.fy * math.cos(a)
        return -4.0 * math.sin(0.5 * w) * f_nu

    def weight(self, phi: float) -> float:
        """``dw / |theta'|`` per ``dphi`` with ``w = Delta sin^2(phi)``."""
        w = self.delta * math.sin(phi) ** 2
        k2 = self.curvature_sq(w)
        if not k2 > 0.0:
            raise _Undefined
        return self.delta * math.sin(2.0 * phi) / math.sqrt(k2)

    def integrate(self, which: int, epsabs: float) -> float:
        """``int (1, cos theta, sin theta)[which] ds`` from base to contact."""

        def f(phi: float) -> float:
            g = self.weight(phi)
            if which == 0:
                return g
            th = self.theta_c + self.delta * math.sin(phi) ** 2
            return g * (math.cos(th) if which == 1 else math.sin(th))

        val, _ = quad(f, 0.0, 0.5 * math.pi, epsabs=epsabs, epsrel=epsabs, limit=200)
        return float(val)


class _Undefined(Exception):
    """``theta'^2 <= 0`` inside the interval: the monotone-angle form does not apply."""


class _Shooting:
    """Residual of the integral formulation in the unknowns ``(Fx, Fy, theta_c)``."""

    def __init__(self, base: tuple[float, float, float], radius: float, mu: float, eps: float):
        self.base, self.radius, self.mu, self.eps = base, radius, mu, eps
        self.nfev = 0

    def __call__(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        self.nfev += 1
        out = self.evaluate(z)
        return np.full(3, _BAD) if out is None else out[0]

    def evaluate(self, z: NDArray[np.float64]) -> tuple[NDArray[np.float64], float, float] | None:
        """Residual, ``s_c`` and base moment at ``z``; ``None`` where the form is undefined."""
        fx, fy, theta_c = (float(v) for v in z)
        xb, yb, thb = self.base
        delta = thb - theta_c
        if not (delta > 0.0 and math.isfinite(fx) and math.isfinite(fy)):
            return None
        ints = _Integrals(fx, fy, theta_c, delta)
        try:
            sc, dx, dy = (ints.integrate(i, self.eps) for i in range(3))
            k2_base = ints.curvature_sq(delta)
        except _Undefined:
            return None
        r, c, s = self.radius, math.cos(theta_c), math.sin(theta_c)
        tang = fx * c + fy * s
        normal = fx * s - fy * c
        res = np.array([xb + dx - r * s - 1.0, yb + dy + r * c - r, tang - self.mu * normal])
        # theta decreases from base to contact, so theta'(0) = -|theta'(0)|.
        return res, sc, -math.sqrt(max(k2_base, 0.0))


def shooting_slide_state(
    case: SlideCase, control: float, *, guess: Any = None, tol: float = 1e-9
) -> TextbookState:
    """Slide state at one control from the paper's integral formulation (``fsolve`` + ``quad``).

    Parameters
    ----------
    case, control : SlideCase, float
        As in :func:`bvp_slide_state`.
    guess : Any, optional
        ``warm`` of a previous state, the unknowns ``(Fx, Fy, theta_c)``; without it the
        small-deflection guess.
    tol : float
        Both ``quad``'s ``epsabs`` (and ``epsrel``) and ``fsolve``'s ``xtol``.

    Returns
    -------
    TextbookState
        ``success`` requires ``fsolve``'s ``ier == 1``, a defined residual and an
        admissible state. ``warm`` is the solved ``(Fx, Fy, theta_c)``.
    """
    if guess is None:
        normal, theta_c, _ = _onset_guess(case.mode, control)
        z0 = np.array([*_force(normal, case.mu, theta_c), theta_c])
    else:
        z0 = np.array(guess, dtype=float)
    fun = _Shooting(_base_pose(case.mode, control), case.radius, case.mu, tol)
    z, _, ier, msg = fsolve(fun, z0, xtol=tol, full_output=True)
    out = fun.evaluate(z)
    fx, fy, theta_c = (float(v) for v in z)
    if out is None:
        msg = "theta' vanishes inside the interval: no monotone-angle parameterisation"
        return TextbookState(False, msg, fx, fy, math.nan, math.nan, theta_c, fun.nfev, z)
    _, sc, moment = out
    return _state(case, ier == 1, str(msg), (fx, fy, moment, sc, theta_c), fun.nfev, z)
