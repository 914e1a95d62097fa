"""Pseudo-arclength continuation of a quasi-static branch, with event location.

The branch is the curve ``r(x) = 0`` in ``x = (u, tau)``, ``r: R^(n+1) -> R^n``. Steps are
taken along the curve's unit tangent (the null vector of the Jacobian), and Newton
corrects on the hyperplane orthogonal to it, so the branch is followed through limit
points (folds) where natural-parameter stepping in ``tau`` breaks down.

Events are scalar functions ``g(x, t)`` of a point and its tangent, written so that the
branch is admissible while ``g >= 0`` (the fold is ``g = t_tau``). An event fires when
``g`` goes negative between two accepted points, and is located by Brent's method on the
corrected curve between them. A point that starts on an event boundary (``g`` zero to
round-off) does not fire it unless the branch moves to the wrong side.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

__all__ = [
    "Options", "EventFunction", "Point", "TraceResult", "correct", "extrapolate", "solve_small",
    "tangent", "trace",
]  # fmt: skip

#: A point ``x``: a plain sequence of floats (the hot loop's lists) or a float64 array.
Vector = Sequence[float] | NDArray[np.float64]

#: ``fun(x) -> (r, jac)``: ``x`` a sequence of ``n+1`` floats; ``r`` ``n`` floats and ``jac``
#: ``n`` rows of ``n+1`` floats (plain sequences: the hot loop avoids numpy overhead).
Residual = Callable[[Vector], tuple[Sequence[float], Sequence[Sequence[float]]]]


@dataclass(frozen=True)
class Options:
    """Tunables of the continuation (all keyword arguments have working defaults).

    Parameters
    ----------
    step : float
        Initial arclength step.
    step_max, step_min : float
        Bounds of the adaptive step; a step below ``step_min`` ends the trace as a failure.
    tol : float
        Residual tolerance (max norm, nondimensional) that every accepted point meets.
    max_newton : int
        Newton iterations per correction.
    max_steps : int
        Hard cap on accepted steps, so a trace can never hang.
    event_xtol : float
        Brent tolerance on the arclength of an event.
    turn : float
        Target turn of the tangent per step (radians): steps shrink where the branch
        bends, e.g. approaching a fold.
    """

    step: float = 0.01
    step_max: float = 0.03
    step_min: float = 1e-11
    tol: float = 1e-10
    max_newton: int = 12
    max_steps: int = 200_000
    event_xtol: float = 1e-13
    turn: float = 0.03


class EventFunction(NamedTuple):
    """A scalar event function along the branch.

    Attributes
    ----------
    name : str
        Identifier reported back in :class:`TraceResult`.
    fun : callable
        ``g(x, t) -> float``; admissible while ``g >= 0``, the event fires where ``g``
        becomes negative.
    terminal : bool
        Stop the trace at the event (``True``) or record it and go on.
    """

    name: str
    fun: Callable[[NDArray[np.float64], NDArray[np.float64]], float]
    terminal: bool = True


class Point(NamedTuple):
    """An accepted branch point: ``x``, unit tangent ``t``, and the event name if any."""

    x: NDArray[np.float64]
    t: NDArray[np.float64]
    event: str | None


class TraceResult(NamedTuple):
    """Outcome of :func:`trace`.

    Attributes
    ----------
    points : list of Point
        Accepted points in order, the start point first, event points included.
    event : str or None
        Name of the terminal event that stopped the trace, or ``None``.
    success : bool
        ``False`` when the trace stopped without meeting its tolerance.
    message : str
        Why it stopped.
    nfev : int
        Residual evaluations.
    """

    points: list[Point]
    event: str | None
    success: bool
    message: str
    nfev: int


def solve_small(a: Sequence[Vector], b: Vector) -> list[float]:
    """Solve ``a x = b`` for the small bordered systems of continuation.

    Works on plain lists: 3x3 systems (two unknowns plus the path parameter, the common
    case) use Cramer's rule written out, several times faster than
    :func:`numpy.linalg.solve`, whose per-call overhead dominates at this size; larger ones
    go to LAPACK.

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``a`` is singular to working precision.
    """
    if len(b) != 3:
        return [float(v) for v in np.linalg.solve(np.asarray(a, float), np.asarray(b, float))]
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    # Equilibrate the columns, so that the singularity test does not depend on the units of
    # the unknowns (a load column can be 1e7 times the others on a long whisker).
    d0 = max(abs(a00), abs(a10), abs(a20))
    d1 = max(abs(a01), abs(a11), abs(a21))
    d2 = max(abs(a02), abs(a12), abs(a22))
    if not (d0 > 0.0 and d1 > 0.0 and d2 > 0.0):
        raise np.linalg.LinAlgError("singular matrix")
    a00, a10, a20 = a00 / d0, a10 / d0, a20 / d0
    a01, a11, a21 = a01 / d1, a11 / d1, a21 / d1
    a02, a12, a22 = a02 / d2, a12 / d2, a22 / d2
    b0, b1, b2 = b
    c0 = a11 * a22 - a12 * a21
    c1 = a12 * a20 - a10 * a22
    c2 = a10 * a21 - a11 * a20
    det = a00 * c0 + a01 * c1 + a02 * c2
    if not (abs(det) > 1e-14) or not math.isfinite(det):
        raise np.linalg.LinAlgError("singular matrix")
    x0 = b0 * c0 + a01 * (a12 * b2 - b1 * a22) + a02 * (b1 * a21 - a11 * b2)
    x1 = a00 * (b1 * a22 - a12 * b2) + b0 * c1 + a02 * (a10 * b2 - b1 * a20)
    x2 = a00 * (a11 * b2 - b1 * a21) + a01 * (b1 * a20 - a10 * b2) + b0 * c2
    return [x0 / (det * d0), x1 / (det * d1), x2 / (det * d2)]


def tangent(jac: Sequence[Vector], orient: Vector) -> NDArray[np.float64]:
    """Unit null vector of ``jac`` (``n`` rows of ``n+1``) with ``t . orient > 0``.

    Solves the bordered system ``[jac; orient] t = [0; 1]``.
    """
    n = len(jac)
    t = solve_small([*(list(row) for row in jac), list(orient)], [0.0] * n + [1.0])
    norm = math.sqrt(sum(v * v for v in t))
    return np.array([v / norm for v in t])


def correct(
    fun: Residual, x_pred: NDArray[np.float64], t: NDArray[np.float64], tol: float, max_newton: int
) -> tuple[NDArray[np.float64], Sequence[Sequence[float]], NDArray[np.float64], bool, int]:
    """Newton on ``[r(x); t . (x - x_pred)] = 0``.

    The loop runs on plain floats: at this size numpy's per-call overhead would cost more
    than the residual itself.

    Returns
    -------
    x : ndarray, shape (n+1,)
        Corrected point.
    jac : sequence
        Jacobian at ``x`` (``n`` rows of ``n+1``).
    t_new : ndarray, shape (n+1,)
        Unit tangent at ``x`` oriented like ``t`` (``t`` itself on failure).
    ok : bool
        Whether ``max |r| <= tol`` at ``x``.
    nfev : int
        Residual evaluations used.
    """
    xp = [float(v) for v in x_pred]
    tl = [float(v) for v in t]
    x = list(xp)
    n = len(x) - 1
    jac: Sequence[Sequence[float]] = ()
    for k in range(1, max_newton + 1):
        try:
            r, jac = fun(x)
        except (ValueError, ZeroDivisionError, FloatingPointError, OverflowError):
            return np.array(x), jac, t, False, k
        rows = [*jac, tl]
        res = max(map(abs, r))
        # One sum carries any NaN or infinity of the Jacobian (inf - inf is NaN too).
        if not (math.isfinite(res) and math.isfinite(sum(map(sum, jac)))):
            return np.array(x), jac, t, False, k
        try:
            if k > 1 and res <= tol:
                # The point returned is the one evaluated, so it meets the tolerance as
                # stated; the tangent there comes from the same bordered matrix.
                tn = solve_small(rows, [0.0] * n + [1.0])
                norm = math.sqrt(sum(v * v for v in tn))
                return np.array(x), jac, np.array([v / norm for v in tn]), True, k
            g = [-v for v in r]
            g.append(-sum(ti * (xi - pi) for ti, xi, pi in zip(tl, x, xp, strict=True)))
            dx = solve_small(rows, g)
        except np.linalg.LinAlgError:
            return np.array(x), jac, t, False, k
        x = [xi + di for xi, di in zip(x, dx, strict=True)]
    return np.array(x), jac, t, False, max_newton


def trace(
    fun: Residual,
    x0: NDArray[np.float64],
    orient: NDArray[np.float64],
    events: Sequence[EventFunction],
    options: Options | None = None,
    *,
    stop: tuple[str, float] | None = None,
    scale: Callable[[NDArray[np.float64]], NDArray[np.float64] | None] | None = None,
) -> TraceResult:
    """Follow the branch through ``x0`` until a terminal event.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> (r, jac)``, see :data:`Residual`.
    x0 : ndarray, shape (n+1,)
        A point on the branch (``|r(x0)| <= tol``).
    orient : ndarray, shape (n+1,)
        Direction to start in; the first tangent has ``t . orient > 0``.
    events : sequence of EventFunction
        Event functions; at least one should be terminal (or the trace runs to
        ``max_steps``).
    options : Options
        Step and tolerance settings.
    stop : (str, float), optional
        A path parameter the trace must land on exactly and stop at, reported as a
        terminal event with that name (the end of the program, or a kink of the drive,
        past which the branch is not smooth and must not be stepped over).
    scale : callable, optional
        ``scale(x) -> w``, positive per-coordinate scales, shape (n+1,), or ``None`` for
        unit scales: arclength, steps, the predictor and the turn of the tangent are
        measured in ``x / w``, with ``w`` taken at each accepted point. A branch that grows
        self-similarly (a loaded length of thousands of ``L``) is then traced in a number
        of steps that grows only with the logarithm of its size. Default: unit scales
        (where ``w`` is ``None`` the arithmetic is exactly the unscaled one).

    Returns
    -------
    TraceResult
    """
    options = options or Options()
    nfev = 1
    try:
        _, jac0 = fun(x0)
        t0 = tangent(jac0, orient)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        start = Point(np.asarray(x0, dtype=float), np.asarray(orient, dtype=float), None)
        return TraceResult([start], None, False, f"no tangent at the start point: {exc}", nfev)
    points = [Point(np.asarray(x0, dtype=float), t0, None)]
    g_prev = np.array([ev.fun(x0, t0) for ev in events])
    h = options.step
    x, t = points[0].x, t0
    e_tau = np.zeros(len(x0))
    e_tau[-1] = 1.0
    bend = np.zeros(len(x0))  # d t / d s from the last step: the predictor's curvature term
    w = None if scale is None else scale(x)
    tw = t if w is None else _unit(t / w)  # the tangent in the scaled coordinates x / w
    for _ in range(options.max_steps):
        # Second-order predictor: x + h t + h^2/2 dt/ds, so that one Newton step usually
        # reaches the tolerance.
        move = h * tw + (0.5 * h * h) * bend
        x_pred = x + (move if w is None else w * move)
        landing = stop is not None and x_pred[-1] >= stop[1] and t[-1] > 0
        if stop is not None and landing:  # landing implies a stop
            # Land exactly on the stop: Newton at fixed tau from the predictor.
            x_pred[-1] = stop[1]
            x_new, jac, _, ok, k = correct(fun, x_pred, e_tau, options.tol, options.max_newton)
            # The stop is a kink: the Jacobian there already sees the motion beyond it, so
            # its tangent belongs to the next trace. Arriving, the branch still heads along
            # ``t`` (a fold must not be read into the kink).
            t_new = t
        else:
            plane = tw if w is None else tw / w  # orthogonal to tw in the scaled metric
            x_new, jac, t_new, ok, k = correct(fun, x_pred, plane, options.tol, options.max_newton)
        nfev += k
        tw_new = t_new if w is None else _unit(t_new / w)
        if not ok or (not landing and tw_new @ tw < 0.9):
            h *= 0.5
            if h < options.step_min:
                return TraceResult(
                    points,
                    None,
                    False,
                    f"continuation step fell below {options.step_min:g} at tau={x[-1]:.10g}",
                    nfev,
                )
            continue
        g_new = np.array([ev.fun(x_new, t_new) for ev in events])
        if (
            stop is not None  # landing implies a stop
            and landing
            and not np.any([_fires(a, b) for a, b in zip(g_prev, g_new, strict=True)])
        ):
            points.append(Point(x_new, t_new, stop[0]))
            return TraceResult(points, stop[0], True, stop[0], nfev)
        crossed = [i for i in range(len(events)) if _fires(g_prev[i], g_new[i])]
        if crossed:
            located = sorted(
                ((_locate(fun, events[i], x, x_new, options), i) for i in crossed),
                key=lambda item: item[0][0],  # by arclength only: ties must not compare arrays
            )
            for (_s, x_ev, t_ev, n_ev), i in located:
                nfev += n_ev
                points.append(Point(x_ev, t_ev, events[i].name))
                if events[i].terminal:
                    return TraceResult(points, events[i].name, True, events[i].name, nfev)
        points.append(Point(x_new, t_new, None))
        # Steer the step by the turn of the tangent (curvature) and by Newton's effort.
        turn = math.acos(min(1.0, float(tw_new @ tw)))
        dx = x_new - x
        bend = (tw_new - tw) / float(np.linalg.norm(dx if w is None else dx / w))
        x, t, g_prev = x_new, t_new, g_new
        w = None if scale is None else scale(x)
        tw = t if w is None else _unit(t / w)
        factor = 1.5 if turn < 1e-12 else min(1.5, max(0.5, options.turn / turn))
        if k >= 6:
            factor = min(factor, 0.6)
        h = min(h * factor, options.step_max)
        if h < options.step_min:
            # Accepted steps that keep shrinking (a tangent that turns by as much however
            # short the step: a corner of the branch) would make no progress.
            return TraceResult(
                points,
                None,
                False,
                f"continuation step fell below {options.step_min:g} at tau={x[-1]:.10g} "
                "(the tangent turns at a corner of the branch)",
                nfev,
            )
    return TraceResult(points, None, False, f"no terminal event in {options.max_steps} steps", nfev)


_START_SLACK = 1e-9


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return v / float(np.linalg.norm(v))


def _fires(a: float, b: float) -> bool:
    """``g`` went from admissible (``>= 0``, up to round-off slack) to negative."""
    return b < 0.0 and a >= -_START_SLACK


def on_chord(
    fun: Residual,
    xa: NDArray[np.float64],
    unit: NDArray[np.float64],
    s: float,
    tol: float,
    max_newton: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64], bool, int]:
    """The branch point on the hyperplane orthogonal to ``unit`` through ``xa + s unit``.

    Between two accepted points this parameterises the branch smoothly (folds included),
    and reproduces both ends exactly. Returns the point, its tangent, whether it meets
    ``tol``, and the residual evaluations used.
    """
    x, _, t, ok, k = correct(fun, xa + s * unit, unit, tol, max_newton)
    return x, t, ok, k


def _locate(
    fun: Residual,
    event: EventFunction,
    x: NDArray[np.float64],
    x_new: NDArray[np.float64],
    options: Options,
) -> tuple[float, NDArray[np.float64], NDArray[np.float64], int]:
    """Where ``event`` fires between accepted points ``x`` and ``x_new``, and the point.

    Brent's method on the chord parameter; the chord's ends are the two points, so the
    signs that triggered the event are reproduced.
    """
    count = [0]
    chord = x_new - x
    length = float(np.linalg.norm(chord))
    unit = chord / length

    def on_branch(s: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        xs, ts, _, k = on_chord(fun, x, unit, s, options.tol, options.max_newton)
        count[0] += k
        return xs, ts

    def g(s: float) -> float:
        return event.fun(*on_branch(s))

    g0, g1 = g(0.0), g(length)
    if g0 <= 0.0:
        s_root = 0.0
    elif g1 >= 0.0:  # the crossing was within round-off of the far end
        s_root = length
    else:
        s_root = brentq(g, 0.0, length, xtol=options.event_xtol, rtol=4 * np.finfo(float).eps)
    xs, ts = on_branch(s_root)
    return s_root, xs, ts, count[0]


def extrapolate(ts: Sequence[float], values: Sequence[NDArray[np.float64]],
                t: float) -> NDArray[np.float64]:  # fmt: skip
    """The polynomial through ``values`` at the distinct parameters ``ts``, at ``t``.

    A Newton start along a branch from its last few solved points (Lagrange form; one
    point gives a constant, two a secant, three a parabola).

    Parameters
    ----------
    ts : sequence of float
        Distinct path parameters of the points.
    values : sequence of ndarray
        The points, all of one shape.
    t : float
        Where to evaluate.

    Returns
    -------
    ndarray
        Of the points' shape.
    """
    out = np.zeros_like(values[0])
    for i, (ti, v) in enumerate(zip(ts, values, strict=True)):
        out += math.prod((t - tj) / (ti - tj) for j, tj in enumerate(ts) if j != i) * v
    return out
