"""Independent high-accuracy reference solver for whisker--disk contact (shooting method).

This module is the *oracle* that the fast closed-form path of :mod:`tactile.mechanics` is
tested against. It shares no code with that path on purpose: it integrates the planar
elastica numerically from the base and closes the contact conditions with a nonlinear
root finder, so that an error in the elliptic-function algebra cannot be reproduced here.

Method
------
The whisker is clamped at its base pose ``(x_b, y_b, theta_b)``. Between the base and the
contact (arc length ``s_c``) it carries the constant contact force ``F = (Fx, Fy)`` (the
force the obstacle exerts *on* the whisker, world frame); beyond the contact it is unloaded.
Along ``s`` the state ``(x, y, theta, m, u)`` obeys::

    x' = cos(theta),  y' = sin(theta),  theta' = kappa0(s) + m / EI(s),
    m' = Fx sin(theta) - Fy cos(theta),  u' = m**2 / (2 EI(s)),

where ``m(s) = EI(s) (theta'(s) - kappa0(s))`` is the internal bending moment and ``u`` the
strain energy accumulated from the base. The system is integrated with
``scipy.integrate.solve_ivp(method="DOP853")`` over the normalised coordinate
``tau = s / s_c`` in ``[0, 1]`` so that ``s_c`` enters only as a parameter.

Tangent contact, unknowns ``(m0, Fx, Fy, s_c)`` with ``m0 = m(0)`` the base moment::

    m(s_c) = 0,
    p + side R nu(theta_c) - c = 0          (2 equations, p = r(s_c)),
    T - mu_eff N = 0     (slide)   or   xi - xi_fixed = 0     (stick),

with ``nu(theta) = (-sin theta, cos theta)``, ``t_c = t(theta_c)``, ``N = -side F . nu(theta_c)``,
``T = F . t_c`` and the slip coordinate ``xi = s_c - side R theta_c``.

Tip contact (after pull-off, the tip ``s = L_w`` rests on the disk), unknowns
``(m0, Fx, Fy, alpha)`` where ``alpha`` is the disk tangent angle at the contact point
``c - side R nu(alpha)``::

    m(L_w) = 0,   r(L_w) = c - side R nu(alpha),   T - mu_eff N = 0,

with ``N = -side F . nu(alpha)`` and ``T = F . t(alpha)``.

The equations are solved with ``scipy.optimize.root`` (``hybr``, falling back to ``lm``).
Non-convergence never raises: every solver returns a frozen result with ``success``,
``message`` and the final max-norm ``residual``. Invalid input raises
:class:`ReferenceInputError` (a :class:`ValueError`).

Units
-----
Everything is nondimensional: bending stiffness ``EI = 1`` (unless ``stiffness`` is given,
then in units of the reference ``EI``), lengths in units of ``L`` (base to first contact),
forces in ``EI / L**2``, moments, work and energies in ``EI / L``, angles in radians
(except the tip slope returned by :func:`cantilever_tip_load`, in degrees).

Driving modes
-------------
The paper's setup: disk centre ``c = (1, m)``, radius ``R = m`` (``m = R / L``), ``side = +1``;
the undeformed whisker lies along ``+x`` from the origin and first touches the disk at
``(1, 0)``. The control ``lambda >= 0`` is measured from first contact:

* ``"translation"``: base pose ``(0, d, 0)``, ``lambda = d``;
* ``"rotation"``: base pose ``(0, 0, theta0)``, ``lambda = theta0``.

States are the monotonic slide branch (``mu_eff = +mu``), followed from first contact
(small-deflection guess ``P = 3 lambda``, ``s_c = 1``) with adaptive, warm-started steps.
Folds (slip-off) and pull-off are located on the branch parameterised by the slip
coordinate ``xi``, which grows monotonically in outward slide; ``s_c`` is *not* monotonic
for ``m > 0`` (it first decreases as the contact rolls toward the base).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import quad, solve_ivp
from scipy.optimize import minimize_scalar, root

from tactile.errors import TactileInputError

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_RTOL",
    "MODES",
    "BranchStates",
    "FoldResult",
    "ReferenceInputError",
    "ReferenceState",
    "WorkResult",
    "cantilever_tip_load",
    "integrate_whisker",
    "mode_base_pose",
    "reference_branch",
    "reference_fold",
    "reference_pulloff",
    "reference_state",
    "reference_tip_state",
    "reference_work",
    "solve_tangent_contact",
    "solve_tip_contact",
]

DEFAULT_RTOL = 1e-12
"""Default relative tolerance of the DOP853 integration."""

DEFAULT_ATOL = 1e-14
"""Absolute tolerance of the DOP853 integration."""

MODES = ("translation", "rotation")
"""Driving modes understood by the mode-level functions."""

# Max-norm residual (nondim) below which a solve counts as converged. Converged solves reach
# ~1e-15; the bound is kept tight because just beyond a fold the residual minimum is only
# ~|dr/dlambda| * (lambda - lambda_fold), so a loose bound would accept non-solutions there.
_SUCCESS_RESIDUAL = 1e-12
_BAD_RESIDUAL = 1e3  # residual returned for non-finite / failed integrations
_PENETRATION_TOL = 1e-9  # L; clearance below -this marks a penetrating (inadmissible) state
_N_CLEARANCE = 129  # samples of the loaded whisker used for the clearance check
_FORCE_CAP = 1e6  # guesses with |F| above this are rejected (integration would crawl)
# iterates with sqrt(|F|) * |s_c| above this (hundreds of pendulum wavelengths: far from any
# physical state) are rejected before integrating, to keep a wandering solver cheap
_COST_CAP = 500.0

Profile = Callable[[float], float]


class ReferenceInputError(TactileInputError):
    """Invalid input to the reference solver; the message names the argument and value."""


# ----------------------------------------------------------------------------------------
# input checks
# ----------------------------------------------------------------------------------------


def _finite(name: str, value: float) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ReferenceInputError(f"{name}: must be a real number, got {value!r}") from None
    if not math.isfinite(x):
        raise ReferenceInputError(f"{name}: must be finite, got {value!r}")
    return x


def _nonneg(name: str, value: float) -> float:
    x = _finite(name, value)
    if x < 0:
        raise ReferenceInputError(f"{name}: must be >= 0, got {value!r}")
    return x


def _positive(name: str, value: float) -> float:
    x = _finite(name, value)
    if x <= 0:
        raise ReferenceInputError(f"{name}: must be > 0, got {value!r}")
    return x


def _check_side(side: int) -> int:
    if side not in (1, -1):
        raise ReferenceInputError(f"side: must be +1 or -1, got {side!r}")
    return int(side)


def _check_callable(name: str, f: Profile | None) -> Profile | None:
    if f is not None and not callable(f):
        raise ReferenceInputError(f"{name}: must be callable s -> float or None, got {f!r}")
    return f


def _check_rtol(rtol: float) -> float:
    r = _positive("rtol", rtol)
    if r >= 1e-3:
        raise ReferenceInputError(f"rtol: must be < 1e-3 for a reference solve, got {rtol!r}")
    return r


def _check_pose(name: str, pose: Sequence[float]) -> tuple[float, float, float]:
    try:
        vals = tuple(pose)
    except TypeError:
        raise ReferenceInputError(f"{name}: must be (x, y, theta), got {pose!r}") from None
    if len(vals) != 3:
        raise ReferenceInputError(f"{name}: must be (x, y, theta), got {pose!r}")
    return (
        _finite(f"{name}[0]", vals[0]),
        _finite(f"{name}[1]", vals[1]),
        _finite(f"{name}[2]", vals[2]),
    )


def _check_point(name: str, point: Sequence[float]) -> tuple[float, float]:
    try:
        vals = tuple(point)
    except TypeError:
        raise ReferenceInputError(f"{name}: must be (x, y), got {point!r}") from None
    if len(vals) != 2:
        raise ReferenceInputError(f"{name}: must be (x, y), got {point!r}")
    return (_finite(f"{name}[0]", vals[0]), _finite(f"{name}[1]", vals[1]))


def _check_mode(mode: str) -> str:
    if mode not in MODES:
        raise ReferenceInputError(f"mode: must be one of {MODES}, got {mode!r}")
    return mode


def _check_mode_args(
    mode: str, radius: float, mu: float, length: float, stiffness: Profile | None
) -> tuple[str, float, float, float]:
    mode = _check_mode(mode)
    radius = _nonneg("radius", radius)
    mu = _nonneg("mu", mu)
    length = _finite("length", length)
    if length < 1.0:
        raise ReferenceInputError(
            f"length: must be >= 1 (the first contact is at s = L = 1), got {length!r}"
        )
    _check_callable("stiffness", stiffness)
    return mode, radius, mu, length


# ----------------------------------------------------------------------------------------
# results
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ReferenceState:
    """One quasi-static contact state from the reference solver (all nondimensional).

    Attributes
    ----------
    success : bool
        True when the root finder converged (``residual`` at most ``1e-12``) *and* the
        state is admissible (``0 < s_c <= L_w``, ``N >= 0``, no penetration).
    message : str
        Human-readable status: solver message, or why the state is not admissible.
    residual : float
        Final max-norm residual of the contact equations (lengths in ``L``, moments in
        ``EI / L``, forces in ``EI / L**2``).
    Fx, Fy : float
        Contact force on the whisker in the world frame, ``EI / L**2``; this is also the
        force the whisker exerts on its base.
    M : float
        Base moment ``m(0) = EI theta'(0)`` (counter-clockwise positive), ``EI / L``.
    moment_arm_check : float
        ``((p - b) x F)_z`` computed from the integrated contact point ``p``; equals ``M``
        by moment balance, ``EI / L``.
    normal_force : float
        ``N = -side F . nu``, ``>= 0`` when the disk pushes the whisker, ``EI / L**2``.
    friction_force : float
        ``T = F . t`` (positive toward the tip), ``EI / L**2``.
    contact_arc_length : float
        Arc length ``s_c`` of the contact from the base, ``L``.
    contact_angle : float
        World angle of the disk tangent at the contact, rad. For tangent contact this is
        ``theta(s_c)``; for tip contact it is ``alpha``.
    whisker_angle : float
        Whisker tangent angle ``theta(s_c)`` at the contact, rad.
    strain_energy : float
        ``U = int_0^{s_c} m**2 / (2 EI) ds``, ``EI / L``.
    contact_point : tuple of float
        Integrated contact point ``p = r(s_c)``, ``L``.
    slip_coordinate : float
        ``xi = s_c - side R contact_angle``, ``L``.
    base_pose : tuple of float
        ``(x_b, y_b, theta_b)`` used (``L``, ``L``, rad).
    control : float or None
        Drive control ``lambda`` (``L`` for translation, rad for rotation), if any.
    mode : str or None
        Driving mode, if the state came from a mode-level function.
    contact : str
        ``"tangent"`` or ``"tip"``.
    law : str
        ``"slide"`` or ``"stick"``.
    mu_eff : float
        Signed friction coefficient used in the slide law (nan for stick).
    unknowns : tuple of float
        Solved unknown vector ``(m0, Fx, Fy, s_c)`` (tangent) or ``(m0, Fx, Fy, alpha)``
        (tip), usable as a warm-start ``guess``.
    nfev : int
        Number of residual evaluations (each one integration).
    clearance : float
        ``min |r(s) - c| - R`` over ``s`` in ``[0, s_c]`` (129 samples), ``L``: about 0 at
        an admissible state (the contact itself), negative if the loaded part of the
        whisker penetrates the disk (then ``success`` is False). The unloaded straight
        part beyond a tangent contact cannot penetrate. NaN if not evaluated.
    """

    success: bool
    message: str
    residual: float
    Fx: float
    Fy: float
    M: float
    moment_arm_check: float
    normal_force: float
    friction_force: float
    contact_arc_length: float
    contact_angle: float
    whisker_angle: float
    strain_energy: float
    contact_point: tuple[float, float]
    slip_coordinate: float
    base_pose: tuple[float, float, float]
    control: float | None = None
    mode: str | None = None
    contact: str = "tangent"
    law: str = "slide"
    mu_eff: float = float("nan")
    unknowns: tuple[float, ...] = ()
    nfev: int = 0
    clearance: float = float("nan")


class BranchStates(list):
    """List of :class:`ReferenceState` along a branch, with how the march ended.

    Attributes
    ----------
    controls : tuple of float
        The controls that were requested.
    detachment : str or None
        ``None`` if every control was reached, ``"pull-off"`` if ``s_c`` would exceed
        ``L_w``, ``"slip-off"`` if no nearby solution exists beyond a limit point, or
        ``"failure"`` if the march failed for another reason.
    detachment_control : float or None
        Control at which the detachment happens: exact (to solver accuracy) for pull-off;
        the last control reached for slip-off (use :func:`reference_fold` for the exact
        limit point).
    detachment_state : ReferenceState or None
        The state at ``detachment_control`` (for pull-off: the state with ``s_c = L_w``).
    message : str
        Description of how the march ended.
    """

    controls: tuple[float, ...] = ()
    detachment: str | None = None
    detachment_control: float | None = None
    detachment_state: ReferenceState | None = None
    message: str = ""


@dataclass(frozen=True)
class FoldResult:
    """Limit point of the monotonic slide branch (slip-off), or pull-off if none.

    Attributes
    ----------
    success : bool
        True when the branch was followed and the maximum located.
    message : str
        Status text.
    detachment : str
        ``"slip-off"`` (interior maximum of ``lambda(s_c)``: a fold before ``s_c = L_w``)
        or ``"pull-off"`` (``lambda`` still increasing at ``s_c = L_w``).
    folds : bool
        ``detachment == "slip-off"``.
    control : float
        Control at the fold (slip-off) or at pull-off (``L`` or rad). The value is
        accurate to the solver tolerance; ``contact_arc_length`` only to about the square
        root of it, since ``lambda`` is stationary there.
    contact_arc_length : float
        ``s_c`` at the fold, or ``L_w`` for pull-off, ``L``.
    fold_control : float or None
        ``control`` if the branch folds, else ``None``.
    fold_contact_arc_length : float or None
        ``contact_arc_length`` if the branch folds, else ``None``.
    state : ReferenceState or None
        The contact state at the fold / pull-off.
    """

    success: bool
    message: str
    detachment: str
    folds: bool
    control: float
    contact_arc_length: float
    fold_control: float | None
    fold_contact_arc_length: float | None
    state: ReferenceState | None


@dataclass(frozen=True)
class WorkResult:
    """External work done by the drive from first contact to a control.

    Attributes
    ----------
    success : bool
        True when every integrand state converged and the quadrature met its tolerance.
    message : str
        Status text.
    work : float
        ``W = int_0^lambda -Fy dd`` (translation) or ``int_0^lambda -M dtheta0``
        (rotation), ``EI / L``.
    abserr : float
        Quadrature error estimate from :func:`scipy.integrate.quad`, ``EI / L``.
    strain_energy : float
        Strain energy ``U`` at the final control, ``EI / L``.
    dissipation : float
        ``W - U``: energy dissipated by friction, ``EI / L``.
    state : ReferenceState
        The state at the final control.
    neval : int
        Number of integrand evaluations.
    """

    success: bool
    message: str
    work: float
    abserr: float
    strain_energy: float
    dissipation: float
    state: ReferenceState
    neval: int


# ----------------------------------------------------------------------------------------
# the integrator
# ----------------------------------------------------------------------------------------


def _rhs_uniform(tau: float, z: np.ndarray, sc: float, fx: float, fy: float) -> list[float]:
    th = z[2]
    m = z[3]
    c = math.cos(th)
    s = math.sin(th)
    return [sc * c, sc * s, sc * m, sc * (fx * s - fy * c), 0.5 * sc * m * m]


def _make_rhs(stiffness: Profile | None, rest_curvature: Profile | None):
    if stiffness is None and rest_curvature is None:
        return _rhs_uniform
    ei_f = stiffness if stiffness is not None else (lambda s: 1.0)
    k0_f = rest_curvature if rest_curvature is not None else (lambda s: 0.0)

    def rhs(tau: float, z: np.ndarray, sc: float, fx: float, fy: float) -> list[float]:
        s_arc = sc * tau
        ei = float(ei_f(s_arc))
        k0 = float(k0_f(s_arc))
        th = z[2]
        m = z[3]
        c = math.cos(th)
        s = math.sin(th)
        return [sc * c, sc * s, sc * (k0 + m / ei), sc * (fx * s - fy * c), 0.5 * sc * m * m / ei]

    return rhs


def _integrate(
    rhs,
    base: tuple[float, float, float],
    m0: float,
    fx: float,
    fy: float,
    s_end: float,
    rtol: float,
    t_eval: np.ndarray | None = None,
):
    """Integrate from the base to ``s_end``; return the end state (5,) (nan on failure)."""
    z0 = np.array([base[0], base[1], base[2], m0, 0.0])
    if s_end == 0.0:
        return z0 if t_eval is None else (z0, np.repeat(z0[:, None], len(t_eval), axis=1))
    sol = solve_ivp(
        rhs,
        (0.0, 1.0),
        z0,
        method="DOP853",
        rtol=rtol,
        atol=DEFAULT_ATOL,
        args=(s_end, fx, fy),
        t_eval=t_eval,
    )
    if sol.status != 0 or not np.all(np.isfinite(sol.y[:, -1])):
        bad = np.full(5, np.nan)
        return bad if t_eval is None else (bad, np.full((5, len(t_eval)), np.nan))
    end = sol.y[:, -1]
    return end if t_eval is None else (end, sol.y)


def integrate_whisker(
    base_pose: Sequence[float],
    base_moment: float,
    force: Sequence[float],
    arc_length: float,
    *,
    stiffness: Profile | None = None,
    rest_curvature: Profile | None = None,
    rtol: float = DEFAULT_RTOL,
    n_points: int | None = None,
) -> np.ndarray:
    """Integrate the loaded whisker from its clamp to a given arc length (initial value).

    Parameters
    ----------
    base_pose : sequence of 3 float
        ``(x_b, y_b, theta_b)``: base point (``L``) and clamp angle (rad).
    base_moment : float
        ``m(0)``, internal bending moment at the base, ``EI / L``.
    force : sequence of 2 float
        Constant contact force ``(Fx, Fy)`` on the whisker carried on ``[0, arc_length]``,
        ``EI / L**2``.
    arc_length : float
        Arc length ``s_end >= 0`` to integrate to, ``L``.
    stiffness : callable, optional
        ``EI(s) > 0`` relative to the reference ``EI``; default 1.
    rest_curvature : callable, optional
        ``kappa0(s)`` in ``1 / L``; default 0.
    rtol : float, optional
        Relative tolerance of DOP853 (``atol`` is ``1e-14``).
    n_points : int, optional
        If given, also sample the state at ``n_points`` evenly spaced arc lengths.

    Returns
    -------
    numpy.ndarray
        End state ``(x, y, theta, m, u)`` of shape (5,), or, if ``n_points`` is given, an
        array of shape (6, n_points) with rows ``(s, x, y, theta, m, u)``. NaN if the
        integration failed.
    """
    base = _check_pose("base_pose", base_pose)
    m0 = _finite("base_moment", base_moment)
    fx, fy = _check_point("force", force)
    s_end = _nonneg("arc_length", arc_length)
    rtol = _check_rtol(rtol)
    rhs = _make_rhs(
        _check_callable("stiffness", stiffness), _check_callable("rest_curvature", rest_curvature)
    )
    if n_points is None:
        return np.array(_integrate(rhs, base, m0, fx, fy, s_end, rtol))
    if int(n_points) < 2:
        raise ReferenceInputError(f"n_points: must be >= 2, got {n_points!r}")
    tau = np.linspace(0.0, 1.0, int(n_points))
    _, ys = _integrate(rhs, base, m0, fx, fy, s_end, rtol, t_eval=tau)
    return np.vstack([s_end * tau, ys])


# ----------------------------------------------------------------------------------------
# contact problems
# ----------------------------------------------------------------------------------------


def _nu(th: float) -> tuple[float, float]:
    return (-math.sin(th), math.cos(th))


def _t(th: float) -> tuple[float, float]:
    return (math.cos(th), math.sin(th))


@dataclass(frozen=True)
class _Setup:
    """Obstacle, whisker and friction data of a contact problem (internal)."""

    centre: tuple[float, float]
    radius: float
    side: int
    length: float
    mu_eff: float
    law: str
    xi_fixed: float
    rhs: Callable
    rtol: float


def _tangent_residual(st: _Setup, base, m0, fx, fy, sc) -> tuple[np.ndarray, np.ndarray]:
    if (
        not (math.isfinite(m0) and math.isfinite(fx) and math.isfinite(fy) and math.isfinite(sc))
        or math.hypot(fx, fy) > _FORCE_CAP
        or abs(sc) > 2.0 * st.length + 1.0
        or math.sqrt(math.hypot(fx, fy)) * abs(sc) > _COST_CAP
    ):
        return np.full(4, _BAD_RESIDUAL), np.full(5, np.nan)
    end = _integrate(st.rhs, base, m0, fx, fy, sc, st.rtol)
    if not np.all(np.isfinite(end)):
        return np.full(4, _BAD_RESIDUAL), end
    x, y, th, m = end[0], end[1], end[2], end[3]
    nx, ny = _nu(th)
    r = np.empty(4)
    r[0] = m
    r[1] = x + st.side * st.radius * nx - st.centre[0]
    r[2] = y + st.side * st.radius * ny - st.centre[1]
    if st.law == "slide":
        tx, ty = _t(th)
        normal = -st.side * (fx * nx + fy * ny)
        tang = fx * tx + fy * ty
        r[3] = tang - st.mu_eff * normal
    else:
        r[3] = (sc - st.side * st.radius * th) - st.xi_fixed
    return r, end


def _tip_residual(st: _Setup, base, m0, fx, fy, alpha) -> tuple[np.ndarray, np.ndarray]:
    if (
        not (math.isfinite(m0) and math.isfinite(fx) and math.isfinite(fy) and math.isfinite(alpha))
        or math.hypot(fx, fy) > _FORCE_CAP
        or math.sqrt(math.hypot(fx, fy)) * st.length > _COST_CAP
    ):
        return np.full(4, _BAD_RESIDUAL), np.full(5, np.nan)
    end = _integrate(st.rhs, base, m0, fx, fy, st.length, st.rtol)
    if not np.all(np.isfinite(end)):
        return np.full(4, _BAD_RESIDUAL), end
    nx, ny = _nu(alpha)
    tx, ty = _t(alpha)
    r = np.empty(4)
    r[0] = end[3]
    r[1] = end[0] - (st.centre[0] - st.side * st.radius * nx)
    r[2] = end[1] - (st.centre[1] - st.side * st.radius * ny)
    normal = -st.side * (fx * nx + fy * ny)
    tang = fx * tx + fy * ty
    r[3] = tang - st.mu_eff * normal
    return r, end


def _root(fun: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, *, fallback: bool = True):
    """hybr (always run, to polish), then lm from the better point if hybr missed.

    Returns ``(x, residual, message, nfev)``. With ``fallback=False`` (used inside
    continuation, where a failed step is simply halved) only a short hybr run is made.
    """
    x0 = np.asarray(x0, dtype=float)
    counter = [0]

    def f(x):
        counter[0] += 1
        return fun(x)

    best_x = x0
    with np.errstate(all="ignore"):
        r0 = f(x0)
    best_r = float(np.max(np.abs(r0))) if np.all(np.isfinite(r0)) else math.inf
    message = "initial guess"
    attempts = [("hybr", {"xtol": 1e-14, "maxfev": 400 if fallback else 40})]
    if fallback:
        attempts.append(("lm", {"xtol": 1e-15, "ftol": 1e-15, "gtol": 0.0, "maxiter": 250}))
    for k, (method, opts) in enumerate(attempts):
        if k > 0 and best_r <= _SUCCESS_RESIDUAL:
            break
        try:
            with np.errstate(all="ignore"):
                sol = root(f, best_x, method=method, options=opts)
        except (ValueError, ArithmeticError) as exc:  # pragma: no cover - defensive
            message = f"{method}: {exc}"
            continue
        rx = np.asarray(sol.x, dtype=float)
        with np.errstate(all="ignore"):
            rr = f(rx)
        res = float(np.max(np.abs(rr))) if np.all(np.isfinite(rr)) else math.inf
        if res < best_r:
            best_x, best_r = rx, res
            message = f"{method}: {sol.message}"
    return best_x, best_r, message, counter[0]


def _finish(
    st: _Setup, base, z, residual, message, nfev, *, contact, control=None, mode=None, end=None
) -> ReferenceState:
    m0, fx, fy, last = (float(v) for v in z)
    sc = last if contact == "tangent" else st.length
    clearance = float("nan")
    if end is None or not np.all(np.isfinite(end)):
        if math.isfinite(sc) and 0 < sc <= 1e3 and math.hypot(fx, fy) <= _FORCE_CAP:
            end, ys = _integrate(
                st.rhs, base, m0, fx, fy, sc, st.rtol, t_eval=np.linspace(0.0, 1.0, _N_CLEARANCE)
            )
            gap = np.hypot(ys[0] - st.centre[0], ys[1] - st.centre[1]) - st.radius
            if np.all(np.isfinite(gap)):
                clearance = float(np.min(gap))
        else:
            end = np.full(5, np.nan)
    else:
        clearance = 0.0
    x, y, th_w, u = (float(end[0]), float(end[1]), float(end[2]), float(end[4]))
    if contact == "tangent":
        ang = th_w
    elif math.isfinite(th_w):  # alpha is defined mod 2 pi: report the one nearest theta_tip
        ang = th_w + math.remainder(last - th_w, 2.0 * math.pi)
        z = (m0, fx, fy, ang)
    else:
        ang = last
    nx, ny = _nu(ang)
    tx, ty = _t(ang)
    normal = -st.side * (fx * nx + fy * ny)
    tang = fx * tx + fy * ty
    arm = (x - base[0]) * fy - (y - base[1]) * fx
    ok = bool(np.isfinite(residual) and residual <= _SUCCESS_RESIDUAL)
    if not ok:
        msg = f"not converged (residual {residual:.3e}); {message}"
    elif sc > st.length * (1 + 1e-12):
        ok = False
        msg = f"contact arc length s_c = {sc:.12g} exceeds L_w = {st.length:.12g} (pull-off)"
    elif sc <= 0:
        ok = False
        msg = f"contact arc length s_c = {sc:.12g} is not positive"
    elif normal < -1e-12:
        ok = False
        msg = f"normal force N = {normal:.6g} < 0 (contact in tension)"
    elif clearance < -_PENETRATION_TOL:
        ok = False
        msg = f"whisker penetrates the disk (min clearance {clearance:.3e}); state not admissible"
    elif contact == "tip" and st.side * math.sin(th_w - ang) < -_PENETRATION_TOL:
        ok = False
        msg = (
            f"whisker penetrates the disk next to the tip (theta_tip - alpha = "
            f"{th_w - ang:.3e} has the wrong sign); state not admissible"
        )
    else:
        msg = f"converged (residual {residual:.3e}); {message}"
    return ReferenceState(
        success=ok,
        message=msg,
        residual=float(residual),
        Fx=fx,
        Fy=fy,
        M=m0,
        moment_arm_check=arm,
        normal_force=normal,
        friction_force=tang,
        contact_arc_length=sc,
        contact_angle=ang,
        whisker_angle=th_w,
        strain_energy=u,
        contact_point=(x, y),
        slip_coordinate=sc - st.side * st.radius * ang,
        base_pose=tuple(float(b) for b in base),
        control=control,
        mode=mode,
        contact=contact,
        law=st.law,
        mu_eff=st.mu_eff if st.law == "slide" else float("nan"),
        unknowns=tuple(float(v) for v in z),
        nfev=int(nfev),
        clearance=clearance,
    )


def _make_setup(
    centre, radius, side, length, mu_eff, law, xi_fixed, stiffness, rest_curvature, rtol
) -> _Setup:
    return _Setup(
        centre=centre,
        radius=radius,
        side=side,
        length=length,
        mu_eff=mu_eff,
        law=law,
        xi_fixed=xi_fixed,
        rhs=_make_rhs(stiffness, rest_curvature),
        rtol=rtol,
    )


def _guess_vector(guess, name: str = "guess") -> np.ndarray:
    if isinstance(guess, ReferenceState):
        g = np.array(guess.unknowns, dtype=float)
    else:
        try:
            g = np.array(guess, dtype=float).ravel()
        except (TypeError, ValueError):
            raise ReferenceInputError(
                f"{name}: must be a ReferenceState or 4 floats, got {guess!r}"
            ) from None
    if g.shape != (4,) or not np.all(np.isfinite(g)):
        raise ReferenceInputError(f"{name}: must hold 4 finite floats, got {guess!r}")
    return g


def solve_tangent_contact(
    base_pose: Sequence[float],
    centre: Sequence[float],
    radius: float,
    length: float,
    guess,
    *,
    side: int = 1,
    mu_eff: float = 0.0,
    law: str = "slide",
    xi_fixed: float | None = None,
    stiffness: Profile | None = None,
    rest_curvature: Profile | None = None,
    rtol: float = DEFAULT_RTOL,
) -> ReferenceState:
    """Solve a tangent whisker--disk contact for a given base pose (shooting method).

    Parameters
    ----------
    base_pose : sequence of 3 float
        Clamp pose ``(x_b, y_b, theta_b)``, ``L``, ``L``, rad.
    centre : sequence of 2 float
        Disk centre ``c``, ``L``.
    radius : float
        Disk radius ``R >= 0``, ``L``.
    length : float
        Whisker length ``L_w > 0``, ``L``.
    guess : ReferenceState or sequence of 4 float
        Starting point ``(m0, Fx, Fy, s_c)`` (``EI/L``, ``EI/L**2``, ``EI/L**2``, ``L``).
    side : {+1, -1}, optional
        ``+1`` when the disk lies on the whisker's left (``+nu`` side).
    mu_eff : float, optional
        Signed friction coefficient of the slide law ``T = mu_eff N``.
    law : {"slide", "stick"}, optional
        Friction closure.
    xi_fixed : float, optional
        Frozen slip coordinate ``xi = s_c - side R theta_c`` for ``law="stick"``, ``L``.
    stiffness, rest_curvature : callable, optional
        ``EI(s)`` (relative) and ``kappa0(s)`` (``1/L``); defaults 1 and 0.
    rtol : float, optional
        DOP853 relative tolerance.

    Returns
    -------
    ReferenceState
        Never raises for non-convergence; see ``success``, ``message``, ``residual``.
    """
    base = _check_pose("base_pose", base_pose)
    c = _check_point("centre", centre)
    radius = _nonneg("radius", radius)
    length = _positive("length", length)
    side = _check_side(side)
    mu_eff = _finite("mu_eff", mu_eff)
    if law not in ("slide", "stick"):
        raise ReferenceInputError(f"law: must be 'slide' or 'stick', got {law!r}")
    if law == "stick":
        if xi_fixed is None:
            raise ReferenceInputError("xi_fixed: required for law='stick', got None")
        xi = _finite("xi_fixed", xi_fixed)
    else:
        xi = float("nan")
    rtol = _check_rtol(rtol)
    st = _make_setup(
        c,
        radius,
        side,
        length,
        mu_eff,
        law,
        xi,
        _check_callable("stiffness", stiffness),
        _check_callable("rest_curvature", rest_curvature),
        rtol,
    )
    return _solve_tangent(st, base, _guess_vector(guess))


def _solve_tangent(
    st: _Setup, base, g, control=None, mode=None, *, fallback: bool = True
) -> ReferenceState:
    def fun(z):
        return _tangent_residual(st, base, z[0], z[1], z[2], z[3])[0]

    z, res, msg, nfev = _root(fun, g, fallback=fallback)
    return _finish(st, base, z, res, msg, nfev, contact="tangent", control=control, mode=mode)


def solve_tip_contact(
    base_pose: Sequence[float],
    centre: Sequence[float],
    radius: float,
    length: float,
    guess,
    *,
    side: int = 1,
    mu_eff: float = 0.0,
    stiffness: Profile | None = None,
    rest_curvature: Profile | None = None,
    rtol: float = DEFAULT_RTOL,
) -> ReferenceState:
    """Solve a tip contact: the whisker tip ``s = L_w`` rests on the disk (not tangent).

    Parameters
    ----------
    base_pose : sequence of 3 float
        Clamp pose ``(x_b, y_b, theta_b)``, ``L``, ``L``, rad.
    centre : sequence of 2 float
        Disk centre ``c``, ``L``.
    radius : float
        Disk radius ``R >= 0``, ``L``.
    length : float
        Whisker length ``L_w > 0`` (the contact arc length), ``L``.
    guess : ReferenceState or sequence of 4 float
        Starting point ``(m0, Fx, Fy, alpha)``; ``alpha`` is the disk tangent angle (rad)
        at the contact point ``c - side R nu(alpha)``. A tangent state at pull-off is a
        good guess (its ``contact_angle`` is used as ``alpha``).
    side : {+1, -1}, optional
        Disk side.
    mu_eff : float, optional
        Signed friction coefficient, ``T = mu_eff N`` with ``N = -side F . nu(alpha)``,
        ``T = F . t(alpha)``.
    stiffness, rest_curvature : callable, optional
        ``EI(s)`` and ``kappa0(s)``; defaults 1 and 0.
    rtol : float, optional
        DOP853 relative tolerance.

    Returns
    -------
    ReferenceState
        With ``contact="tip"``, ``contact_angle = alpha`` and ``whisker_angle`` the tip
        tangent angle.
    """
    base = _check_pose("base_pose", base_pose)
    c = _check_point("centre", centre)
    radius = _nonneg("radius", radius)
    length = _positive("length", length)
    side = _check_side(side)
    mu_eff = _finite("mu_eff", mu_eff)
    rtol = _check_rtol(rtol)
    st = _make_setup(
        c,
        radius,
        side,
        length,
        mu_eff,
        "slide",
        float("nan"),
        _check_callable("stiffness", stiffness),
        _check_callable("rest_curvature", rest_curvature),
        rtol,
    )
    if isinstance(guess, ReferenceState):
        g = np.array([guess.M, guess.Fx, guess.Fy, guess.contact_angle])
    else:
        g = _guess_vector(guess)
    return _solve_tip(st, base, g)


def _solve_tip(
    st: _Setup, base, g, control=None, mode=None, *, fallback: bool = True
) -> ReferenceState:
    def fun(z):
        return _tip_residual(st, base, z[0], z[1], z[2], z[3])[0]

    z, res, msg, nfev = _root(fun, g, fallback=fallback)
    return _finish(st, base, z, res, msg, nfev, contact="tip", control=control, mode=mode)


# ----------------------------------------------------------------------------------------
# driving modes
# ----------------------------------------------------------------------------------------


def mode_base_pose(mode: str, control: float) -> tuple[float, float, float]:
    """Base pose of a driving mode at a control value.

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode.
    control : float
        ``d`` (``L``) for translation, ``theta0`` (rad) for rotation.

    Returns
    -------
    tuple of float
        ``(x_b, y_b, theta_b)``: ``(0, d, 0)`` or ``(0, 0, theta0)``.
    """
    mode = _check_mode(mode)
    lam = _finite("control", control)
    return _pose(mode, lam)


def _pose(mode: str, lam: float) -> tuple[float, float, float]:
    return (0.0, lam, 0.0) if mode == "translation" else (0.0, 0.0, lam)


def _mode_setup(radius, mu, length, stiffness, rtol, law="slide") -> _Setup:
    return _make_setup(
        (1.0, radius), radius, 1, length, mu, law, float("nan"), stiffness, None, rtol
    )


def _onset_guess(mode: str, radius: float, mu: float, lam: float) -> np.ndarray:
    """Small-deflection guess: cantilever of length 1 with tip deflection ``lam``."""
    p = 3.0 * lam
    slope_rel = 1.5 * lam  # clockwise slope change at the load point
    th_c = -slope_rel if mode == "translation" else lam - slope_rel
    sc = 1.0 + radius * th_c
    return np.array([-p, mu * p + p * th_c, -p, sc])


def _trivial_state(mode: str, radius: float, mu: float, length: float) -> ReferenceState:
    st = _mode_setup(radius, mu, length, None, DEFAULT_RTOL)
    base = _pose(mode, 0.0)
    z = np.array([0.0, 0.0, 0.0, 1.0])
    end = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    return _finish(
        st,
        base,
        z,
        0.0,
        "first contact (no load)",
        0,
        contact="tangent",
        control=0.0,
        mode=mode,
        end=end,
    )


def _state_ok(
    s: ReferenceState, prev: ReferenceState | None, length: float, allow_beyond: bool
) -> bool:
    """Converged, compressive, and continuous with the previous state."""
    if s.residual > _SUCCESS_RESIDUAL or s.normal_force < -1e-12 or s.contact_arc_length <= 0:
        return False
    if not allow_beyond and s.contact_arc_length > length * (1 + 1e-12):
        return False
    if prev is not None:
        if abs(s.contact_arc_length - prev.contact_arc_length) > 0.25:
            return False
        if abs(s.whisker_angle - prev.whisker_angle) > 0.35:
            return False
    return True


def _extrapolate(hist: list[tuple[float, np.ndarray]], t: float) -> np.ndarray:
    if len(hist) == 1:
        return hist[-1][1].copy()
    (t1, z1), (t2, z2) = hist[-2], hist[-1]
    if t2 == t1:
        return z2.copy()
    return z2 + (z2 - z1) * ((t - t2) / (t2 - t1))


class _LambdaMarch:
    """Adaptive continuation in the control with secant predictor (internal)."""

    def __init__(self, mode, radius, mu, length, stiffness, rtol):
        self.mode, self.radius, self.mu, self.length = mode, radius, mu, length
        self.st = _mode_setup(radius, mu, length, stiffness, rtol)
        self.hist: list[tuple[float, np.ndarray]] = []
        self.state: ReferenceState | None = None
        self.prev_state: ReferenceState | None = None
        self.lam = 0.0

    def solve_at(self, lam: float, g: np.ndarray, *, fallback: bool = False) -> ReferenceState:
        return _solve_tangent(
            self.st, _pose(self.mode, lam), g, control=lam, mode=self.mode, fallback=fallback
        )

    def start(self, lam_target: float) -> bool:
        lam0 = min(lam_target, 1e-3)
        while lam0 > 1e-12:
            s = self.solve_at(
                lam0, _onset_guess(self.mode, self.radius, self.mu, lam0), fallback=True
            )
            if _state_ok(s, None, self.length, allow_beyond=True):
                self.hist = [(0.0, np.array([0.0, 0.0, 0.0, 1.0])), (lam0, np.array(s.unknowns))]
                self.state, self.lam = s, lam0
                return True
            lam0 *= 0.1
        return False

    def advance(
        self, lam_target: float, *, h_max: float = 0.08, h_min: float = 1e-6
    ) -> tuple[str, ReferenceState | None]:
        """March to ``lam_target``; return (status, state) with status in
        {"ok", "pull-off", "fold", "failure"}."""
        if self.state is None and not self.start(lam_target):
            return "failure", None
        h = min(h_max, max(self.lam, 1e-3))
        rejected = False  # no step growth right after a rejection (bisection near a fold)
        while self.lam < lam_target:
            h_step = min(h, lam_target - self.lam)
            lam_new = lam_target if h_step >= lam_target - self.lam else self.lam + h_step
            pred = _extrapolate(self.hist, lam_new)
            s = self.solve_at(lam_new, pred)
            if _state_ok(s, self.state, self.length, allow_beyond=True):
                step_change = np.max(np.abs(np.array(s.unknowns) - self.hist[-1][1]))
                pred_err = np.max(np.abs(np.array(s.unknowns) - pred))
                self.hist = [self.hist[-1], (lam_new, np.array(s.unknowns))]
                self.prev_state = self.state
                self.state, self.lam = s, lam_new
                if s.contact_arc_length > self.length:
                    return "pull-off", s
                grow = 2.0 if pred_err < 0.02 * step_change + 1e-13 else 1.3
                h = min(h_max, h_step * (1.0 if rejected else grow))
                rejected = False
            else:
                h = 0.5 * h_step
                rejected = True
                if h < h_min * max(1.0, self.lam):
                    return "fold", self.state
        return "ok", self.state


def _solve_fixed_sc(st: _Setup, mode: str, sc: float, g: np.ndarray) -> ReferenceState:
    """Slide state with prescribed contact arc length; unknowns (m0, Fx, Fy, lambda)."""

    def fun(z):
        return _tangent_residual(st, _pose(mode, z[3]), z[0], z[1], z[2], sc)[0]

    z, res, msg, nfev = _root(fun, g)
    lam = float(z[3])
    return _finish(
        st,
        _pose(mode, lam),
        np.array([z[0], z[1], z[2], sc]),
        res,
        msg,
        nfev,
        contact="tangent",
        control=lam,
        mode=mode,
    )


def _solve_fixed_xi(
    st: _Setup, mode: str, xi: float, g: np.ndarray, *, fallback: bool = True
) -> ReferenceState:
    """Slide state with prescribed slip coordinate ``xi = s_c - side R theta_c``.

    Unknowns ``(m0, Fx, Fy, s_c, lambda)``; the fifth equation is
    ``s_c - side R theta_c - xi = 0``.
    """

    def fun(z):
        r4, end = _tangent_residual(st, _pose(mode, z[4]), z[0], z[1], z[2], z[3])
        th = end[2]
        r5 = z[3] - st.side * st.radius * th - xi if math.isfinite(th) else _BAD_RESIDUAL
        return np.append(r4, r5)

    z, res, msg, nfev = _root(fun, g, fallback=fallback)
    lam = float(z[4])
    return _finish(
        st,
        _pose(mode, lam),
        np.array(z[:4]),
        res,
        msg,
        nfev,
        contact="tangent",
        control=lam,
        mode=mode,
    )


def _vec5(s: ReferenceState) -> np.ndarray:
    return np.array([s.M, s.Fx, s.Fy, s.contact_arc_length, s.control])


def _interp_sc(a: ReferenceState, b: ReferenceState, sc: float) -> np.ndarray:
    """Guess ``(m0, Fx, Fy, lambda)`` at ``s_c = sc`` by interpolating two states in s_c."""
    va, vb = _vec5(a), _vec5(b)
    ds = vb[3] - va[3]
    w = (sc - va[3]) / ds if ds != 0 else 1.0
    v = va + (vb - va) * w
    return np.array([v[0], v[1], v[2], v[4]])


def _pulloff_between(st: _Setup, mode: str, a: ReferenceState, b: ReferenceState) -> ReferenceState:
    """Solve ``s_c = L_w`` given states on either side of it (or just before it)."""
    return _solve_fixed_sc(st, mode, st.length, _interp_sc(a, b, st.length))


class _XiMarch:
    """Continuation of the slide branch parameterised by the slip coordinate xi (internal).

    In monotonic slide ``xi`` increases along the branch by construction (``d xi > 0`` is
    what makes ``mu_eff = +mu`` the right law), whereas ``s_c`` first *decreases* for a
    finite disk (the contact rolls toward the base), so ``xi`` is the regular parameter.
    """

    def __init__(self, mode, radius, mu, length, stiffness, rtol):
        self.mode, self.length = mode, length
        self.st = _mode_setup(radius, mu, length, stiffness, rtol)
        self.lm = _LambdaMarch(mode, radius, mu, length, stiffness, rtol)
        self.points: list[tuple[float, ReferenceState]] = []  # sorted by xi
        self.pulloff: ReferenceState | None = None
        self.passed_max = False  # lambda(xi) decreased somewhere: beyond a fold

    def begin(self, lam_start: float = 0.05) -> tuple[str, ReferenceState | None]:
        """Follow the control from first contact to ``lam_start`` (or detachment)."""
        prev = None
        status, s = self.lm.advance(min(lam_start, 1e-3))
        if s is not None and status == "ok":
            prev = s
            status, s = self.lm.advance(lam_start)
        if s is None:
            return "failure", None
        if status == "pull-off":
            a = self.lm.prev_state if self.lm.prev_state is not None else s
            self.pulloff = _pulloff_between(self.st, self.mode, a, s)
            return "pull-off", self.pulloff
        if prev is not None and prev.slip_coordinate < s.slip_coordinate:
            self.points.append((prev.slip_coordinate, prev))
        self.points.append((s.slip_coordinate, s))
        return status, s

    def guess_at(self, xi: float) -> np.ndarray:
        pts = self.points
        if len(pts) == 1:
            return _vec5(pts[0][1])
        xs = np.array([p[0] for p in pts])
        i = int(np.clip(np.searchsorted(xs, xi), 1, len(pts) - 1))
        (x1, a), (x2, b) = pts[i - 1], pts[i]
        va, vb = _vec5(a), _vec5(b)
        return va + (vb - va) * ((xi - x1) / (x2 - x1))

    def solve(
        self, xi: float, g: np.ndarray | None = None, *, fallback: bool = True
    ) -> ReferenceState:
        return _solve_fixed_xi(
            self.st, self.mode, xi, self.guess_at(xi) if g is None else g, fallback=fallback
        )

    def add(self, s: ReferenceState) -> None:
        self.points.append((s.slip_coordinate, s))
        self.points.sort(key=lambda p: p[0])

    def march(
        self,
        *,
        stop_after_max: bool,
        h_max: float = 0.15,
        h_min: float = 1e-6,
        xi_max: float | None = None,
    ) -> str:
        """March xi upward until pull-off, a bracketed maximum of lambda, or failure.

        Returns ``"pull-off"`` (``self.pulloff`` set), ``"max"`` or ``"failure"``.
        """
        xi, s = self.points[-1]
        hist = [(xi, _vec5(s))]
        if len(self.points) > 1:
            hist.insert(0, (self.points[-2][0], _vec5(self.points[-2][1])))
        best = s.control
        # near onset lambda ~ sqrt(xi - 1): start with a step comparable to xi - 1
        h = min(0.02, max(1e-6, 2.0 * (xi - 1.0)))
        xi_cap = xi_max if xi_max is not None else 10.0 * self.length + 10.0
        while xi < xi_cap:
            xi_new = xi + h
            pred = _extrapolate(hist, xi_new)
            new = self.solve(xi_new, pred, fallback=False)
            ok = (
                new.residual <= _SUCCESS_RESIDUAL
                and new.normal_force >= -1e-12
                and new.contact_arc_length > 0
                and abs(new.control - s.control) <= 0.25 * max(1.0, abs(s.control))
                and abs(new.contact_arc_length - s.contact_arc_length) <= 0.25
                and abs(new.whisker_angle - s.whisker_angle) <= 0.35
            )
            if not ok:
                h *= 0.5
                if h < h_min:
                    return "failure"
                continue
            pred_err = np.max(np.abs(_vec5(new) - pred))
            step_change = np.max(np.abs(_vec5(new) - hist[-1][1]))
            if new.contact_arc_length >= self.length:
                self.pulloff = _pulloff_between(self.st, self.mode, s, new)
                return "pull-off"
            hist = [hist[-1], (xi_new, _vec5(new))]
            self.add(new)
            xi, s = xi_new, new
            grow = 2.0 if pred_err < 0.02 * step_change + 1e-13 else 1.3
            h = min(h_max, h * grow)
            if new.control > best:
                best = new.control
            elif new.control < best:
                self.passed_max = True
                if stop_after_max:
                    return "max"
        return "failure"


def reference_state(
    mode: str,
    radius: float,
    mu: float,
    length: float,
    control: float,
    *,
    guess=None,
    rtol: float = DEFAULT_RTOL,
    stiffness: Profile | None = None,
) -> ReferenceState:
    """Monotonic slide state (``mu_eff = +mu``, tangent contact) at a control value.

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode (see module docstring).
    radius : float
        Disk radius ``m = R / L >= 0`` (disk centre at ``(1, m)``), ``L``.
    mu : float
        Friction coefficient ``>= 0`` (dimensionless).
    length : float
        Whisker length ``L_w / L >= 1``.
    control : float
        ``d >= 0`` (``L``, translation) or ``theta0 >= 0`` (rad, rotation) from first
        contact.
    guess : ReferenceState or sequence of 4 float, optional
        Warm start ``(m0, Fx, Fy, s_c)``. Without it the branch is followed from first
        contact with adaptive steps (slower but robust).
    rtol : float, optional
        DOP853 relative tolerance (default ``1e-12``; ``atol = 1e-14``).
    stiffness : callable, optional
        ``EI(s)`` relative to the reference ``EI`` (default 1).

    Returns
    -------
    ReferenceState
        ``success`` is False (never an exception) if the solve failed, if the contact would
        lie beyond the tip (``s_c > L_w``: pull-off happened before ``control``), or if the
        branch folds before ``control`` (slip-off).
    """
    mode, radius, mu, length = _check_mode_args(mode, radius, mu, length, stiffness)
    lam = _nonneg("control", control)
    rtol = _check_rtol(rtol)
    if lam == 0.0:
        return _trivial_state(mode, radius, mu, length)
    if guess is not None:
        g = _guess_vector(guess)
        st = _mode_setup(radius, mu, length, stiffness, rtol)
        s = _solve_tangent(st, _pose(mode, lam), g, control=lam, mode=mode)
        if s.residual <= _SUCCESS_RESIDUAL:
            return s
    march = _LambdaMarch(mode, radius, mu, length, stiffness, rtol)
    status, s = march.advance(lam)
    if s is None:
        st = _mode_setup(radius, mu, length, stiffness, rtol)
        return _solve_tangent(
            st, _pose(mode, lam), _onset_guess(mode, radius, mu, lam), control=lam, mode=mode
        )
    if status == "fold":
        return replace(
            s,
            success=False,
            message=(
                f"no slide state continuous from first contact at control {lam:.12g}: the branch "
                f"folds (slip-off) near control {s.control:.12g}"
            ),
        )
    if status == "pull-off" and s.control < lam:
        # keep following the (unphysical) tangent continuation to the requested control
        status2, s2 = march.advance(lam)
        if s2 is not None and s2.control == lam:
            return s2
    return s


def reference_branch(
    mode: str,
    radius: float,
    mu: float,
    length: float,
    controls: Sequence[float],
    *,
    rtol: float = DEFAULT_RTOL,
    stiffness: Profile | None = None,
) -> BranchStates:
    """Follow the monotonic slide branch through increasing controls (warm starts).

    Extra internal substeps are inserted adaptively (from a small-deflection guess at
    control ``1e-3`` onward). The march stops at pull-off (``s_c`` would exceed ``L_w``)
    or when no continuous solution exists (slip-off at a fold).

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode.
    radius : float
        Disk radius ``m = R / L >= 0``.
    mu : float
        Friction coefficient ``>= 0``.
    length : float
        Whisker length ``L_w / L >= 1``.
    controls : sequence of float
        Nondecreasing controls ``>= 0`` (``L`` or rad).
    rtol : float, optional
        DOP853 relative tolerance.
    stiffness : callable, optional
        ``EI(s)`` relative to the reference ``EI``.

    Returns
    -------
    BranchStates
        A list with one :class:`ReferenceState` per control reached (fewer than
        ``len(controls)`` if the contact detached), plus ``detachment``,
        ``detachment_control``, ``detachment_state`` and ``message``.
    """
    mode, radius, mu, length = _check_mode_args(mode, radius, mu, length, stiffness)
    rtol = _check_rtol(rtol)
    try:
        lams = np.asarray(controls, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ReferenceInputError(
            f"controls: must be a sequence of floats, got {controls!r}"
        ) from None
    if lams.size and (
        not np.all(np.isfinite(lams)) or np.any(lams < 0) or np.any(np.diff(lams) < 0)
    ):
        raise ReferenceInputError(
            f"controls: must be finite, >= 0 and nondecreasing, got {controls!r}"
        )
    out = BranchStates()
    out.controls = tuple(float(v) for v in lams)
    out.message = "all controls reached"
    march = _LambdaMarch(mode, radius, mu, length, stiffness, rtol)
    for lam in lams:
        if lam == 0.0:
            out.append(_trivial_state(mode, radius, mu, length))
            continue
        status, s = march.advance(float(lam))
        if status == "ok" and s is not None:
            out.append(s)
            continue
        if status == "pull-off":
            prev = march.prev_state if march.prev_state is not None else s
            po = _pulloff_between(march.st, mode, prev, s)
            out.detachment = "pull-off"
            out.detachment_control = po.control
            out.detachment_state = po
            out.message = (
                f"pull-off: s_c reaches L_w = {length:.6g} at control "
                f"{po.control:.12g} ({po.message})"
            )
        elif status == "fold":
            out.detachment = "slip-off"
            out.detachment_control = march.lam
            out.detachment_state = s
            out.message = (
                f"slip-off: no continuous slide state beyond control "
                f"{march.lam:.12g} (fold; see reference_fold)"
            )
        else:
            out.detachment = "failure"
            out.message = "could not start the branch from first contact"
        break
    return out


def reference_fold(
    mode: str,
    radius: float,
    mu: float,
    length: float,
    *,
    rtol: float = DEFAULT_RTOL,
    stiffness: Profile | None = None,
    xatol: float = 1e-10,
) -> FoldResult:
    """Slip-off control: the limit point of the monotonic slide branch, or pull-off.

    The branch is parameterised by the slip coordinate ``xi = s_c - R theta_c``: for
    fixed ``xi`` the unknowns are ``(m0, Fx, Fy, s_c, lambda)``. (``s_c`` itself is not a
    valid parameter for a finite disk: it first decreases from 1 as the contact rolls
    toward the base; ``xi`` grows monotonically in monotonic slide, and equals ``s_c`` for
    ``m = 0``.) ``lambda(xi)`` is followed from control 0.05 until it first decreases or
    ``s_c`` reaches ``L_w``; an interior maximum is refined with
    ``scipy.optimize.minimize_scalar(method="bounded")``. No pseudo-arclength
    continuation is used.

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode.
    radius : float
        Disk radius ``m = R / L >= 0``.
    mu : float
        Friction coefficient ``>= 0``.
    length : float
        Whisker length ``L_w / L >= 1``.
    rtol : float, optional
        DOP853 relative tolerance.
    stiffness : callable, optional
        ``EI(s)`` relative to the reference ``EI``.
    xatol : float, optional
        Absolute tolerance on ``xi`` for the bounded maximisation, ``L``.

    Returns
    -------
    FoldResult
        ``detachment="slip-off"`` with the fold control and ``s_c``, or
        ``detachment="pull-off"`` (``fold_control is None``) if ``lambda`` is still
        increasing when ``s_c`` reaches ``L_w``.
    """
    mode, radius, mu, length = _check_mode_args(mode, radius, mu, length, stiffness)
    rtol = _check_rtol(rtol)
    xatol = _positive("xatol", xatol)
    nan = float("nan")
    xm = _XiMarch(mode, radius, mu, length, stiffness, rtol)
    status, s0 = xm.begin()
    if s0 is None or status == "failure":
        return FoldResult(
            False,
            "could not start the branch from first contact",
            "failure",
            False,
            nan,
            nan,
            None,
            None,
            s0,
        )
    if status == "fold":
        return FoldResult(
            False,
            f"branch folds below control 0.05 (near {s0.control:.6g}); not resolved",
            "failure",
            False,
            nan,
            nan,
            None,
            None,
            s0,
        )
    if status == "pull-off":
        po = xm.pulloff
        return FoldResult(
            po.success,
            f"pull-off before control 0.05; {po.message}",
            "pull-off",
            False,
            po.control,
            length,
            None,
            None,
            po,
        )
    mstat = xm.march(stop_after_max=True)
    if mstat == "pull-off":
        po = xm.pulloff
        return FoldResult(
            po.success,
            f"pull-off: control still increasing when s_c reaches "
            f"L_w = {length:.6g}, at control {po.control:.14g}; {po.message}",
            "pull-off",
            False,
            po.control,
            length,
            None,
            None,
            po,
        )
    pts = xm.points
    lams = np.array([p[1].control for p in pts])
    i = int(np.argmax(lams))
    if mstat == "failure" or i == 0 or i == len(pts) - 1:
        s_last = pts[-1][1]
        return FoldResult(
            False,
            f"branch lost at xi = {pts[-1][0]:.6g} (s_c = "
            f"{s_last.contact_arc_length:.6g}) before a maximum of the control "
            "was bracketed",
            "failure",
            False,
            s_last.control,
            s_last.contact_arc_length,
            None,
            None,
            s_last,
        )
    lo, hi = pts[i - 1][0], pts[i + 1][0]
    cache: dict[float, ReferenceState] = {}

    def neg_lambda(xi: float) -> float:
        s = xm.solve(float(xi))
        cache[float(xi)] = s
        if s.residual > _SUCCESS_RESIDUAL:
            return -float(lams[i]) + 1.0  # a failed solve is treated as far from the top
        xm.add(s)
        return -s.control

    opt = minimize_scalar(
        neg_lambda, bounds=(lo, hi), method="bounded", options={"xatol": xatol, "maxiter": 200}
    )
    xi_f = float(opt.x)
    s_f = cache[xi_f] if xi_f in cache else xm.solve(xi_f)
    ok = bool(
        s_f.residual <= _SUCCESS_RESIDUAL
        and opt.success
        and s_f.normal_force >= -1e-12
        and s_f.contact_arc_length <= length
    )
    sc_f = s_f.contact_arc_length
    msg = (
        f"slip-off: fold at xi = {xi_f:.10g}, s_c = {sc_f:.10g} < L_w = {length:.6g}, "
        f"control {s_f.control:.14g}; minimize_scalar: {opt.message}; "
        f"state: {s_f.message}"
    )
    s_f = replace(s_f, success=ok)
    return FoldResult(ok, msg, "slip-off", True, s_f.control, sc_f, s_f.control, sc_f, s_f)


def reference_pulloff(
    mode: str,
    radius: float,
    mu: float,
    length: float,
    *,
    rtol: float = DEFAULT_RTOL,
    stiffness: Profile | None = None,
) -> ReferenceState:
    """State at which the tangent contact reaches the tip (``s_c = L_w``): pull-off.

    Solves the slide state with ``s_c = L_w`` fixed and the control unknown, warm-started
    by following the branch (parameterised by the slip coordinate ``xi``) from first
    contact. If the branch folds before ``s_c = L_w`` (slip-off), the march continues on
    the unstable part of the branch, which is not reached quasi-statically: a state found
    there says so in its ``message``, and the march may also fail there (``xi`` can turn
    back), giving ``success=False``. Check with :func:`reference_fold`.

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode.
    radius : float
        Disk radius ``m = R / L >= 0``.
    mu : float
        Friction coefficient ``>= 0``.
    length : float
        Whisker length ``L_w / L >= 1``.
    rtol : float, optional
        DOP853 relative tolerance.
    stiffness : callable, optional
        ``EI(s)`` relative to the reference ``EI``.

    Returns
    -------
    ReferenceState
        Its ``control`` is the pull-off control (``L`` or rad); ``contact_arc_length`` is
        ``L_w``. ``success`` is False if the branch could not be followed to ``s_c = L_w``.
    """
    mode, radius, mu, length = _check_mode_args(mode, radius, mu, length, stiffness)
    rtol = _check_rtol(rtol)
    xm = _XiMarch(mode, radius, mu, length, stiffness, rtol)
    status, s0 = xm.begin()
    if s0 is None or status == "failure":
        return replace(
            _trivial_state(mode, radius, mu, length),
            success=False,
            message="could not start the branch from first contact",
        )
    if status == "pull-off":
        return xm.pulloff
    mstat = xm.march(stop_after_max=False)
    if mstat == "pull-off":
        po = xm.pulloff
        if xm.passed_max:
            po = replace(
                po,
                message=(
                    "on the unstable part of the branch: the control passed a maximum "
                    "(slip-off fold) before s_c reached L_w, so this pull-off is not reached "
                    f"quasi-statically; {po.message}"
                ),
            )
        return po
    last = xm.points[-1][1]
    return replace(
        last,
        success=False,
        message=(
            f"branch lost at xi = {last.slip_coordinate:.6g} (s_c = "
            f"{last.contact_arc_length:.6g}) before s_c reached L_w = {length:.6g}"
            + (
                " (past a slip-off fold, on the unstable part of the branch, where xi "
                "itself can turn back)"
                if xm.passed_max
                else ""
            )
        ),
    )


def reference_work(
    mode: str,
    radius: float,
    mu: float,
    length: float,
    control: float,
    *,
    rtol: float = DEFAULT_RTOL,
    stiffness: Profile | None = None,
    epsabs: float = 1e-11,
    epsrel: float = 1e-11,
) -> WorkResult:
    """External work done by the drive from first contact to ``control``.

    Translation: ``W = int_0^d -Fy dd'``; rotation: ``W = int_0^theta0 -M dtheta0'``
    (``dW = -F . db - M dtheta_b``), evaluated with :func:`scipy.integrate.quad` over
    warm-started reference slide states.

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode.
    radius : float
        Disk radius ``m = R / L >= 0``.
    mu : float
        Friction coefficient ``>= 0``.
    length : float
        Whisker length ``L_w / L >= 1``.
    control : float
        Final control ``>= 0`` (``L`` or rad); must be reached before detachment.
    rtol : float, optional
        DOP853 relative tolerance.
    stiffness : callable, optional
        ``EI(s)`` relative to the reference ``EI``.
    epsabs, epsrel : float, optional
        Quadrature tolerances (``EI / L`` and relative).

    Returns
    -------
    WorkResult
        ``work``, ``strain_energy`` at ``control`` and ``dissipation = W - U`` (all
        ``EI / L``). With ``mu = 0`` the contact is conservative and ``W = U``.
    """
    mode, radius, mu, length = _check_mode_args(mode, radius, mu, length, stiffness)
    lam = _nonneg("control", control)
    rtol = _check_rtol(rtol)
    if lam == 0.0:
        s0 = _trivial_state(mode, radius, mu, length)
        return WorkResult(True, "zero control", 0.0, 0.0, 0.0, 0.0, s0, 0)
    grid = np.linspace(0.0, lam, 9)
    branch = reference_branch(mode, radius, mu, length, grid, rtol=rtol, stiffness=stiffness)
    if len(branch) < len(grid) or not all(s.success for s in branch):
        last = branch[-1] if len(branch) else _trivial_state(mode, radius, mu, length)
        return WorkResult(
            False,
            f"branch does not reach control {lam:.12g}: {branch.message}",
            float("nan"),
            float("nan"),
            float("nan"),
            float("nan"),
            last,
            0,
        )
    st = _mode_setup(radius, mu, length, stiffness, rtol)
    known_l = [float(s.control) for s in branch]
    known_z = [np.array(s.unknowns) for s in branch]
    failures: list[float] = []
    neval = [0]

    def integrand(x: float) -> float:
        neval[0] += 1
        if x <= 0.0:
            return 0.0
        j = int(np.clip(np.searchsorted(known_l, x), 1, len(known_l) - 1))
        l1, l2 = known_l[j - 1], known_l[j]
        g = known_z[j - 1] + (known_z[j] - known_z[j - 1]) * ((x - l1) / (l2 - l1))
        s = _solve_tangent(st, _pose(mode, x), g, control=x, mode=mode)
        if s.residual > _SUCCESS_RESIDUAL:
            failures.append(x)
        return -s.Fy if mode == "translation" else -s.M

    w, err = quad(integrand, 0.0, lam, epsabs=epsabs, epsrel=epsrel, limit=200)
    final = branch[-1]
    ok = not failures and err <= max(epsabs, epsrel * abs(w)) * 10
    msg = "converged" if ok else f"quad error {err:.3e}; {len(failures)} integrand solves failed"
    return WorkResult(
        ok,
        msg,
        float(w),
        float(err),
        final.strain_energy,
        float(w) - final.strain_energy,
        final,
        neval[0],
    )


def reference_tip_state(
    mode: str,
    radius: float,
    mu: float,
    length: float,
    control: float,
    *,
    guess=None,
    rtol: float = DEFAULT_RTOL,
    stiffness: Profile | None = None,
) -> ReferenceState:
    """Tip-contact slide state (after pull-off: the tip rests on the disk) at a control.

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode.
    radius : float
        Disk radius ``m = R / L >= 0``.
    mu : float
        Friction coefficient ``>= 0`` (``mu_eff = +mu``).
    length : float
        Whisker length ``L_w / L >= 1``.
    control : float
        Control (``L`` or rad), normally beyond the pull-off control.
    guess : ReferenceState or sequence of 4 float, optional
        Warm start ``(m0, Fx, Fy, alpha)``; a tangent state is converted using its
        ``contact_angle``. Default: the pull-off state, then continuation in the control.
    rtol : float, optional
        DOP853 relative tolerance.
    stiffness : callable, optional
        ``EI(s)`` relative to the reference ``EI``.

    Returns
    -------
    ReferenceState
        With ``contact="tip"``; ``contact_angle`` is the disk tangent angle ``alpha``.
    """
    mode, radius, mu, length = _check_mode_args(mode, radius, mu, length, stiffness)
    lam = _finite("control", control)
    rtol = _check_rtol(rtol)
    st = _mode_setup(radius, mu, length, stiffness, rtol)
    if guess is not None:
        if isinstance(guess, ReferenceState):
            g = np.array([guess.M, guess.Fx, guess.Fy, guess.contact_angle])
        else:
            g = _guess_vector(guess)
        return _solve_tip(st, _pose(mode, lam), g, control=lam, mode=mode)
    po = reference_pulloff(mode, radius, mu, length, rtol=rtol, stiffness=stiffness)
    lam0 = float(po.control)
    z = np.array([po.M, po.Fx, po.Fy, po.contact_angle])
    hist = [(lam0, z)]
    cur = lam0
    h = 0.02
    s = _finish(
        st,
        _pose(mode, lam0),
        z,
        po.residual,
        po.message,
        po.nfev,
        contact="tip",
        control=lam0,
        mode=mode,
    )
    direction = 1.0 if lam >= lam0 else -1.0
    while direction * (lam - cur) > 0:
        step = min(h, abs(lam - cur))
        nxt = lam if step >= abs(lam - cur) else cur + direction * step
        pred = _extrapolate(hist, nxt)
        new = _solve_tip(st, _pose(mode, nxt), pred, control=nxt, mode=mode, fallback=False)
        if new.residual <= _SUCCESS_RESIDUAL and abs(new.contact_angle - s.contact_angle) < 0.3:
            hist = [hist[-1], (nxt, np.array(new.unknowns))]
            s, cur = new, nxt
            h = min(0.1, 1.5 * step)
        else:
            h = 0.5 * step
            if h < 1e-8 * max(1.0, abs(cur)):
                return replace(
                    s,
                    success=False,
                    message=(
                        f"no tip-contact state continuous from pull-off (control {lam0:.12g}) "
                        f"beyond control {cur:.12g}: the tip-contact branch folds there "
                        f"(detachment); last solve: {new.message}"
                    ),
                )
    return s


def cantilever_tip_load(alpha: float, *, rtol: float = DEFAULT_RTOL) -> tuple[float, float, float]:
    """Bisshopp--Drucker cantilever under a dead tip load perpendicular to its axis.

    A uniform cantilever of length 1 clamped at the origin along ``+x`` carries the dead
    load ``(0, alpha)`` at its tip, ``alpha = P L**2 / EI``. Solved with the same shooting
    integrator (unknown base moment only, ``m(1) = 0``).

    Parameters
    ----------
    alpha : float
        Load parameter ``P L**2 / EI >= 0`` (dimensionless).
    rtol : float, optional
        DOP853 relative tolerance.

    Returns
    -------
    tuple of float
        ``(tip slope in degrees, x_tip / L, y_tip / L)``.

    Raises
    ------
    ReferenceInputError
        If ``alpha`` is negative or not finite.
    """
    a = _nonneg("alpha", alpha)
    rtol = _check_rtol(rtol)
    if a == 0.0:
        return (0.0, 1.0, 0.0)
    base = (0.0, 0.0, 0.0)
    n = max(1, int(math.ceil(a / 0.5)))
    m0 = 0.0
    end = None
    for k in range(1, n + 1):
        ak = a * k / n

        def fun(z, ak=ak):
            e = _integrate(_rhs_uniform, base, z[0], 0.0, ak, 1.0, rtol)
            return np.array([e[3] if np.isfinite(e[3]) else _BAD_RESIDUAL])

        guess = m0 if k > 1 else ak
        z, _, _, _ = _root(fun, np.array([guess]))
        m0 = float(z[0])
    end = _integrate(_rhs_uniform, base, m0, 0.0, a, 1.0, rtol)
    return (math.degrees(float(end[2])), float(end[0]), float(end[1]))
