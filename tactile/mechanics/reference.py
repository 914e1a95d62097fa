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
:class:`tactile.errors.TactileInputError` (a :class:`ValueError`).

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
from typing import cast

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import quad, solve_ivp
from scipy.optimize import minimize_scalar, root

from tactile.errors import TactileInputError, check_finite, check_nonnegative, check_positive

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_RTOL",
    "MODES",
    "BranchStates",
    "FoldResult",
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
_XI_START = 0.05  # control up to which the xi-march is started by the control march

Profile = Callable[[float], float]

#: The right-hand side ``rhs(tau, z, s_c, Fx, Fy)`` of the shooting ODE in ``tau = s / s_c``.
_Rhs = Callable[[float, np.ndarray, float, float, float], list[float]]


# ----------------------------------------------------------------------------------------
# input checks (the scalar ones are tactile.errors.check_*)
# ----------------------------------------------------------------------------------------


def _check_side(side: int) -> int:
    if side not in (1, -1):
        raise TactileInputError(f"side: must be +1 or -1, got {side!r}")
    return int(side)


def _check_callable(name: str, f: Profile | None) -> Profile | None:
    if f is not None and not callable(f):
        raise TactileInputError(f"{name}: must be callable s -> float or None, got {f!r}")
    return f


def _check_rtol(rtol: float) -> float:
    r = check_positive("rtol", rtol)
    if r >= 1e-3:
        raise TactileInputError(f"rtol: must be < 1e-3 for a reference solve, got {rtol!r}")
    return r


def _check_coords(name: str, values: Sequence[float], n: int) -> tuple[float, ...]:
    """``n`` finite coordinates: a pose ``(x, y, theta)`` (n = 3) or a point ``(x, y)``."""
    form = "(x, y, theta)" if n == 3 else "(x, y)"
    try:
        vals = tuple(values)
    except TypeError:
        raise TactileInputError(f"{name}: must be {form}, got {values!r}") from None
    if len(vals) != n:
        raise TactileInputError(f"{name}: must be {form}, got {values!r}")
    return tuple(check_finite(f"{name}[{i}]", v) for i, v in enumerate(vals))


def _check_mode(mode: str) -> str:
    if mode not in MODES:
        raise TactileInputError(f"mode: must be one of {MODES}, got {mode!r}")
    return mode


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


class BranchStates(list[ReferenceState]):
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


def _make_rhs(stiffness: Profile | None, rest_curvature: Profile | None) -> _Rhs:
    """Right-hand side in ``tau = s / s_c``; checks that the profiles are callable."""
    _check_callable("stiffness", stiffness)
    _check_callable("rest_curvature", rest_curvature)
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
    rhs: _Rhs,
    base: Sequence[float],
    m0: float,
    fx: float,
    fy: float,
    s_end: float,
    rtol: float,
    t_eval: np.ndarray | None = None,
) -> np.ndarray:
    """Integrate from the base to ``s_end``.

    Returns the states, shape (5, k), at ``t_eval`` (default: at the solver's steps); the
    last column is the end state. All NaN if the integration failed.
    """
    z0 = np.array([base[0], base[1], base[2], m0, 0.0])
    n = 1 if t_eval is None else len(t_eval)
    if s_end == 0.0:
        return np.repeat(z0[:, None], n, axis=1)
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
        return np.full((5, n), np.nan)
    states: np.ndarray = sol.y
    return states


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
    base = _check_coords("base_pose", base_pose, 3)
    m0 = check_finite("base_moment", base_moment)
    fx, fy = _check_coords("force", force, 2)
    s_end = check_nonnegative("arc_length", arc_length)
    rtol = _check_rtol(rtol)
    rhs = _make_rhs(stiffness, rest_curvature)
    if n_points is None:
        return _integrate(rhs, base, m0, fx, fy, s_end, rtol)[:, -1].copy()
    if int(n_points) < 2:
        raise TactileInputError(f"n_points: must be >= 2, got {n_points!r}")
    tau = np.linspace(0.0, 1.0, int(n_points))
    return np.vstack([s_end * tau, _integrate(rhs, base, m0, fx, fy, s_end, rtol, t_eval=tau)])


# ----------------------------------------------------------------------------------------
# contact problems
# ----------------------------------------------------------------------------------------


def _nu(th: float) -> tuple[float, float]:
    return (-math.sin(th), math.cos(th))


@dataclass(frozen=True)
class _Setup:
    """Obstacle, whisker, friction and contact kind of a contact problem (internal).

    ``contact`` is ``"tangent"`` (last unknown ``s_c``) or ``"tip"`` (last unknown
    ``alpha``, contact at ``s = length``); ``law="stick"`` is for tangent contact only.
    """

    centre: tuple[float, ...]
    radius: float
    side: int
    length: float
    mu_eff: float
    rhs: _Rhs
    rtol: float
    contact: str = "tangent"
    law: str = "slide"
    xi_fixed: float = float("nan")


def _contact_forces(st: _Setup, fx: float, fy: float, ang: float) -> tuple[float, float]:
    """``(N, T)``: normal ``-side F . nu(ang)`` and tangential ``F . t(ang)`` force."""
    nx, ny = _nu(ang)
    return -st.side * (fx * nx + fy * ny), fx * math.cos(ang) + fy * math.sin(ang)


def _residual(
    st: _Setup, base: Sequence[float], m0: float, fx: float, fy: float, last: float
) -> tuple[np.ndarray, np.ndarray]:
    """Contact equations (4,) and end state (5,) for the unknowns ``(m0, Fx, Fy, last)``.

    ``last`` is ``s_c`` (tangent contact) or ``alpha`` (tip contact, ``s_c = L_w``).
    """
    sc = st.length if st.contact == "tip" else last
    if (
        not (math.isfinite(m0) and math.isfinite(fx) and math.isfinite(fy) and math.isfinite(last))
        or math.hypot(fx, fy) > _FORCE_CAP
        or abs(sc) > 2.0 * st.length + 1.0
        or math.sqrt(math.hypot(fx, fy)) * abs(sc) > _COST_CAP
    ):
        return np.full(4, _BAD_RESIDUAL), np.full(5, np.nan)
    end = _integrate(st.rhs, base, m0, fx, fy, sc, st.rtol)[:, -1]
    if not np.all(np.isfinite(end)):
        return np.full(4, _BAD_RESIDUAL), end
    ang = last if st.contact == "tip" else end[2]  # disk tangent angle at the contact
    nx, ny = _nu(ang)
    r = np.empty(4)
    r[0] = end[3]
    r[1] = end[0] + st.side * st.radius * nx - st.centre[0]
    r[2] = end[1] + st.side * st.radius * ny - st.centre[1]
    if st.law == "slide":
        normal, tang = _contact_forces(st, fx, fy, ang)
        r[3] = tang - st.mu_eff * normal
    else:
        r[3] = (sc - st.side * st.radius * ang) - st.xi_fixed
    return r, end


def _root(
    fun: Callable[[np.ndarray], np.ndarray], x0: ArrayLike, *, fallback: bool = True
) -> tuple[np.ndarray, float, str, int]:
    """hybr (always run, to polish), then lm from the better point if hybr missed.

    Returns ``(x, residual, message, nfev)``. With ``fallback=False`` (used inside
    continuation, where a failed step is simply halved) only a short hybr run is made.
    """
    x0 = np.asarray(x0, dtype=float)
    nfev = 0

    def f(x: np.ndarray) -> np.ndarray:
        nonlocal nfev
        nfev += 1
        with np.errstate(all="ignore"):
            return fun(x)

    def max_abs(r: np.ndarray) -> float:
        return float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else math.inf

    best_x, best_r = x0, max_abs(f(x0))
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
        res = max_abs(f(rx))
        if res < best_r:
            best_x, best_r = rx, res
            message = f"{method}: {sol.message}"
    return best_x, best_r, message, nfev


def _finish(
    st: _Setup,
    base: Sequence[float],
    z: Sequence[float] | np.ndarray,
    residual: float,
    message: str,
    nfev: int,
    *,
    control: float | None = None,
    mode: str | None = None,
    end: np.ndarray | None = None,
) -> ReferenceState:
    """Build the state from solved unknowns ``z``; ``end`` only for the unloaded state."""
    m0, fx, fy, last = (float(v) for v in z)
    tip = st.contact == "tip"
    sc = st.length if tip else last
    clearance = float("nan")
    if end is not None:
        clearance = 0.0
    elif math.isfinite(sc) and 0 < sc <= 1e3 and math.hypot(fx, fy) <= _FORCE_CAP:
        ys = _integrate(
            st.rhs, base, m0, fx, fy, sc, st.rtol, t_eval=np.linspace(0.0, 1.0, _N_CLEARANCE)
        )
        end = ys[:, -1]
        gap = np.hypot(ys[0] - st.centre[0], ys[1] - st.centre[1]) - st.radius
        if np.all(np.isfinite(gap)):
            clearance = float(np.min(gap))
    else:
        end = np.full(5, np.nan)
    x, y, th_w, u = (float(end[0]), float(end[1]), float(end[2]), float(end[4]))
    if not tip:
        ang = th_w
    elif math.isfinite(th_w):  # alpha is defined mod 2 pi: report the one nearest theta_tip
        ang = th_w + math.remainder(last - th_w, 2.0 * math.pi)
        z = (m0, fx, fy, ang)
    else:
        ang = last
    normal, tang = _contact_forces(st, fx, fy, ang)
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
    elif tip and st.side * math.sin(th_w - ang) < -_PENETRATION_TOL:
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
        base_pose=cast("tuple[float, float, float]", tuple(float(b) for b in base)),
        control=control,
        mode=mode,
        contact=st.contact,
        law=st.law,
        mu_eff=st.mu_eff if st.law == "slide" else float("nan"),
        unknowns=tuple(float(v) for v in z),
        nfev=int(nfev),
        clearance=clearance,
    )


def _solve(
    st: _Setup,
    base: Sequence[float],
    g: np.ndarray,
    control: float | None = None,
    mode: str | None = None,
    *,
    fallback: bool = True,
) -> ReferenceState:
    z, res, msg, nfev = _root(lambda z: _residual(st, base, *z)[0], g, fallback=fallback)
    return _finish(st, base, z, res, msg, nfev, control=control, mode=mode)


def _guess_vector(guess: ReferenceState | ArrayLike, contact: str = "tangent") -> np.ndarray:
    """Unknowns to start from; a state given to a tip solve lends its ``contact_angle``."""
    if isinstance(guess, ReferenceState) and contact == "tip":
        return np.array([guess.M, guess.Fx, guess.Fy, guess.contact_angle])
    try:
        g = np.array(guess.unknowns if isinstance(guess, ReferenceState) else guess, dtype=float)
    except (TypeError, ValueError):
        raise TactileInputError(
            f"guess: must be a ReferenceState or 4 floats, got {guess!r}"
        ) from None
    g = g.ravel()
    if g.shape != (4,) or not np.all(np.isfinite(g)):
        raise TactileInputError(f"guess: must hold 4 finite floats, got {guess!r}")
    return g


def _contact_setup(
    centre: Sequence[float],
    radius: float,
    length: float,
    side: int,
    mu_eff: float,
    law: str,
    xi_fixed: float | None,
    stiffness: Profile | None,
    rest_curvature: Profile | None,
    rtol: float,
) -> _Setup:
    """Check the arguments of a single (tangent) contact solve and build its setup."""
    c = _check_coords("centre", centre, 2)
    radius = check_nonnegative("radius", radius)
    length = check_positive("length", length)
    side = _check_side(side)
    mu_eff = check_finite("mu_eff", mu_eff)
    if law not in ("slide", "stick"):
        raise TactileInputError(f"law: must be 'slide' or 'stick', got {law!r}")
    xi = float("nan")
    if law == "stick":
        if xi_fixed is None:
            raise TactileInputError("xi_fixed: required for law='stick', got None")
        xi = check_finite("xi_fixed", xi_fixed)
    rtol = _check_rtol(rtol)
    rhs = _make_rhs(stiffness, rest_curvature)
    return _Setup(c, radius, side, length, mu_eff, rhs, rtol, law=law, xi_fixed=xi)


def solve_tangent_contact(
    base_pose: Sequence[float],
    centre: Sequence[float],
    radius: float,
    length: float,
    guess: ReferenceState | ArrayLike,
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
    base = _check_coords("base_pose", base_pose, 3)
    st = _contact_setup(
        centre, radius, length, side, mu_eff, law, xi_fixed, stiffness, rest_curvature, rtol
    )
    return _solve(st, base, _guess_vector(guess))


def solve_tip_contact(
    base_pose: Sequence[float],
    centre: Sequence[float],
    radius: float,
    length: float,
    guess: ReferenceState | ArrayLike,
    *,
    side: int = 1,
    mu_eff: float = 0.0,
    stiffness: Profile | None = None,
    rest_curvature: Profile | None = None,
    rtol: float = DEFAULT_RTOL,
) -> ReferenceState:
    """Solve a tip contact: the whisker tip ``s = L_w`` rests on the disk (not tangent).

    The slide law ``T = mu_eff N`` holds with ``N = -side F . nu(alpha)`` and
    ``T = F . t(alpha)``, where ``alpha`` is the disk tangent angle at the contact.

    Parameters
    ----------
    base_pose, centre, radius, side, mu_eff, stiffness, rest_curvature, rtol
        As for :func:`solve_tangent_contact`.
    length : float
        Whisker length ``L_w > 0`` (the contact arc length), ``L``.
    guess : ReferenceState or sequence of 4 float
        Starting point ``(m0, Fx, Fy, alpha)``; ``alpha`` (rad) locates the contact point
        ``c - side R nu(alpha)``. A tangent state at pull-off is a good guess (its
        ``contact_angle`` is used as ``alpha``).

    Returns
    -------
    ReferenceState
        With ``contact="tip"``, ``contact_angle = alpha`` and ``whisker_angle`` the tip
        tangent angle.
    """
    base = _check_coords("base_pose", base_pose, 3)
    st = _contact_setup(
        centre, radius, length, side, mu_eff, "slide", None, stiffness, rest_curvature, rtol
    )
    return _solve(replace(st, contact="tip"), base, _guess_vector(guess, "tip"))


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
    return _pose(_check_mode(mode), check_finite("control", control))


def _pose(mode: str, lam: float) -> tuple[float, float, float]:
    return (0.0, lam, 0.0) if mode == "translation" else (0.0, 0.0, lam)


def _mode_setup(
    mode: str,
    radius: float,
    mu: float,
    length: float,
    stiffness: Profile | None,
    rtol: float,
    contact: str = "tangent",
) -> _Setup:
    """Check the mode-level arguments; the paper's setup ``c = (1, m)``, ``R = m``, side +1."""
    _check_mode(mode)
    radius = check_nonnegative("radius", radius)
    mu = check_nonnegative("mu", mu)
    length = check_finite("length", length)
    if length < 1.0:
        raise TactileInputError(
            f"length: must be >= 1 (the first contact is at s = L = 1), got {length!r}"
        )
    rhs = _make_rhs(stiffness, None)
    return _Setup((1.0, radius), radius, 1, length, mu, rhs, _check_rtol(rtol), contact)


def _onset_guess(mode: str, radius: float, mu: float, lam: float) -> np.ndarray:
    """Small-deflection guess: cantilever of length 1 with tip deflection ``lam``."""
    p = 3.0 * lam
    slope_rel = 1.5 * lam  # clockwise slope change at the load point
    th_c = -slope_rel if mode == "translation" else lam - slope_rel
    sc = 1.0 + radius * th_c
    return np.array([-p, mu * p + p * th_c, -p, sc])


def _trivial_state(st: _Setup, mode: str) -> ReferenceState:
    """The unloaded state at first contact (control 0)."""
    z = np.array([0.0, 0.0, 0.0, 1.0])
    end = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    msg = "first contact (no load)"
    return _finish(st, _pose(mode, 0.0), z, 0.0, msg, 0, control=0.0, mode=mode, end=end)


def _state_ok(s: ReferenceState, prev: ReferenceState | None) -> bool:
    """Converged, compressive, and continuous with the previous state."""
    return (
        s.residual <= _SUCCESS_RESIDUAL
        and s.normal_force >= -1e-12
        and s.contact_arc_length > 0
        and (
            prev is None
            or (
                abs(s.contact_arc_length - prev.contact_arc_length) <= 0.25
                and abs(s.whisker_angle - prev.whisker_angle) <= 0.35
            )
        )
    )


def _extrapolate(hist: list[tuple[float, np.ndarray]], t: float) -> np.ndarray:
    if len(hist) == 1:
        return hist[-1][1].copy()
    (t1, z1), (t2, z2) = hist[-2], hist[-1]
    if t2 == t1:
        return z2.copy()
    z: np.ndarray = z2 + (z2 - z1) * ((t - t2) / (t2 - t1))
    return z


def _interpolate(ts: Sequence[float], vs: Sequence[np.ndarray], t: float) -> np.ndarray:
    """Linear interpolation of ``vs`` at ``t`` in the bracketing (else the end) interval of
    the increasing ``ts`` (at least two)."""
    i = int(np.clip(np.searchsorted(ts, t), 1, len(ts) - 1))
    v: np.ndarray = vs[i - 1] + (vs[i] - vs[i - 1]) * ((t - ts[i - 1]) / (ts[i] - ts[i - 1]))
    return v


def _step_growth(new: np.ndarray, pred: np.ndarray, last: np.ndarray) -> float:
    """Step factor after an accepted step: 2 if the secant predicted it well, else 1.3."""
    pred_err = np.max(np.abs(new - pred))
    step_change = np.max(np.abs(new - last))
    return 2.0 if pred_err < 0.02 * step_change + 1e-13 else 1.3


class _LambdaMarch:
    """Adaptive continuation in the control with secant predictor (internal)."""

    H_MAX = 0.08
    H_MIN = 1e-6

    def __init__(self, st: _Setup, mode: str):
        self.st, self.mode = st, mode
        self.hist: list[tuple[float, np.ndarray]] = []
        self.state: ReferenceState | None = None
        self.prev_state: ReferenceState | None = None
        self.lam = 0.0

    def solve_at(self, lam: float, g: np.ndarray, *, fallback: bool = False) -> ReferenceState:
        pose = _pose(self.mode, lam)
        return _solve(self.st, pose, g, control=lam, mode=self.mode, fallback=fallback)

    def start(self, lam_target: float) -> bool:
        lam0 = min(lam_target, 1e-3)
        while lam0 > 1e-12:
            g = _onset_guess(self.mode, self.st.radius, self.st.mu_eff, lam0)
            s = self.solve_at(lam0, g, fallback=True)
            if _state_ok(s, None):
                self.hist = [(0.0, np.array([0.0, 0.0, 0.0, 1.0])), (lam0, np.array(s.unknowns))]
                self.state, self.lam = s, lam0
                return True
            lam0 *= 0.1
        return False

    def advance(self, lam_target: float) -> tuple[str, ReferenceState | None]:
        """March to ``lam_target``; return ``(status, state)``.

        ``status`` is ``"ok"``, ``"pull-off"`` (``s_c`` passed ``L_w``), ``"fold"`` (the
        step fell below ``H_MIN``) or ``"failure"`` (no start; the state is None).
        """
        if self.state is None and not self.start(lam_target):
            return "failure", None
        h = min(self.H_MAX, max(self.lam, 1e-3))
        rejected = False  # no step growth right after a rejection (bisection near a fold)
        while self.lam < lam_target:
            h_step = min(h, lam_target - self.lam)
            lam_new = lam_target if h_step >= lam_target - self.lam else self.lam + h_step
            pred = _extrapolate(self.hist, lam_new)
            s = self.solve_at(lam_new, pred)
            if _state_ok(s, self.state):
                z = np.array(s.unknowns)
                grow = _step_growth(z, pred, self.hist[-1][1])
                self.hist = [self.hist[-1], (lam_new, z)]
                self.prev_state = self.state
                self.state, self.lam = s, lam_new
                if s.contact_arc_length > self.st.length:
                    return "pull-off", s
                h = min(self.H_MAX, h_step * (1.0 if rejected else grow))
                rejected = False
            else:
                h = 0.5 * h_step
                rejected = True
                if h < self.H_MIN * max(1.0, self.lam):
                    return "fold", self.state
        return "ok", self.state


def _at_control(
    st: _Setup,
    mode: str,
    z: Sequence[float] | np.ndarray,
    lam: float,
    res: float,
    msg: str,
    nfev: int,
) -> ReferenceState:
    return _finish(st, _pose(mode, lam), z, res, msg, nfev, control=lam, mode=mode)


def _solve_fixed_sc(st: _Setup, mode: str, sc: float, g: np.ndarray) -> ReferenceState:
    """Slide state with prescribed contact arc length; unknowns (m0, Fx, Fy, lambda)."""

    def fun(z: np.ndarray) -> np.ndarray:
        return _residual(st, _pose(mode, z[3]), z[0], z[1], z[2], sc)[0]

    z, res, msg, nfev = _root(fun, g)
    return _at_control(st, mode, (z[0], z[1], z[2], sc), float(z[3]), res, msg, nfev)


def _solve_fixed_xi(
    st: _Setup, mode: str, xi: float, g: np.ndarray, *, fallback: bool = True
) -> ReferenceState:
    """Slide state with prescribed slip coordinate ``xi = s_c - side R theta_c``.

    Unknowns ``(m0, Fx, Fy, s_c, lambda)``; the fifth equation is
    ``s_c - side R theta_c - xi = 0``.
    """

    def fun(z: np.ndarray) -> np.ndarray:
        r4, end = _residual(st, _pose(mode, z[4]), z[0], z[1], z[2], z[3])
        th = end[2]
        r5 = z[3] - st.side * st.radius * th - xi if math.isfinite(th) else _BAD_RESIDUAL
        return np.append(r4, r5)

    z, res, msg, nfev = _root(fun, g, fallback=fallback)
    return _at_control(st, mode, z[:4], float(z[4]), res, msg, nfev)


def _vec5(s: ReferenceState) -> np.ndarray:
    return np.array([s.M, s.Fx, s.Fy, s.contact_arc_length, s.control])


def _pulloff_between(st: _Setup, mode: str, a: ReferenceState, b: ReferenceState) -> ReferenceState:
    """Solve ``s_c = L_w`` from states on either side of it (or just before it).

    The guess ``(m0, Fx, Fy, lambda)`` interpolates the two states linearly in ``s_c``.
    """
    va, vb = _vec5(a), _vec5(b)
    ds = vb[3] - va[3]
    v = va + (vb - va) * ((st.length - va[3]) / ds if ds != 0 else 1.0)
    return _solve_fixed_sc(st, mode, st.length, np.array([v[0], v[1], v[2], v[4]]))


class _XiMarch:
    """Continuation of the slide branch parameterised by the slip coordinate xi (internal).

    In monotonic slide ``xi`` increases along the branch by construction (``d xi > 0`` is
    what makes ``mu_eff = +mu`` the right law), whereas ``s_c`` first *decreases* for a
    finite disk (the contact rolls toward the base), so ``xi`` is the regular parameter.
    """

    H_MAX = 0.15
    H_MIN = 1e-6

    def __init__(self, st: _Setup, mode: str):
        self.st, self.mode = st, mode
        self.lm = _LambdaMarch(st, mode)
        self.points: list[tuple[float, ReferenceState]] = []  # sorted by xi
        self.pulloff: ReferenceState | None = None
        self.passed_max = False  # lambda(xi) decreased somewhere: beyond a fold

    def begin(self) -> tuple[str, ReferenceState | None]:
        """Follow the control from first contact to ``_XI_START`` (or detachment)."""
        prev = None
        status, s = self.lm.advance(min(_XI_START, 1e-3))
        if s is not None and status == "ok":
            prev = s
            status, s = self.lm.advance(_XI_START)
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
        vs = [_vec5(p[1]) for p in self.points]
        return vs[0] if len(vs) == 1 else _interpolate([p[0] for p in self.points], vs, xi)

    def solve(
        self, xi: float, g: np.ndarray | None = None, *, fallback: bool = True
    ) -> ReferenceState:
        g = self.guess_at(xi) if g is None else g
        return _solve_fixed_xi(self.st, self.mode, xi, g, fallback=fallback)

    def add(self, s: ReferenceState) -> None:
        self.points.append((s.slip_coordinate, s))
        self.points.sort(key=lambda p: p[0])

    def march(self, *, stop_after_max: bool) -> str:
        """March xi upward until pull-off, a bracketed maximum of lambda, or failure.

        Returns ``"pull-off"`` (``self.pulloff`` set), ``"max"`` or ``"failure"``.
        """
        xi, s = self.points[-1]
        hist = [(xi, _vec5(s))]
        if len(self.points) > 1:
            hist.insert(0, (self.points[-2][0], _vec5(self.points[-2][1])))
        best = cast(float, s.control)  # every marched state has its control
        # near onset lambda ~ sqrt(xi - 1): start with a step comparable to xi - 1
        h = min(0.02, max(1e-6, 2.0 * (xi - 1.0)))
        while xi < 10.0 * self.st.length + 10.0:
            xi_new = xi + h
            pred = _extrapolate(hist, xi_new)
            new = self.solve(xi_new, pred, fallback=False)
            lam_new, lam_old = cast(float, new.control), cast(float, s.control)
            if not (_state_ok(new, s) and abs(lam_new - lam_old) <= 0.25 * max(1.0, abs(lam_old))):
                h *= 0.5
                if h < self.H_MIN:
                    return "failure"
                continue
            grow = _step_growth(_vec5(new), pred, hist[-1][1])
            if new.contact_arc_length >= self.st.length:
                self.pulloff = _pulloff_between(self.st, self.mode, s, new)
                return "pull-off"
            hist = [hist[-1], (xi_new, _vec5(new))]
            self.add(new)
            xi, s = xi_new, new
            h = min(self.H_MAX, h * grow)
            if lam_new > best:
                best = lam_new
            elif lam_new < best:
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
    guess: ReferenceState | ArrayLike | None = None,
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
    st = _mode_setup(mode, radius, mu, length, stiffness, rtol)
    lam = check_nonnegative("control", control)
    if lam == 0.0:
        return _trivial_state(st, mode)
    s: ReferenceState | None
    if guess is not None:
        s = _solve(st, _pose(mode, lam), _guess_vector(guess), control=lam, mode=mode)
        if s.residual <= _SUCCESS_RESIDUAL:
            return s
    march = _LambdaMarch(st, mode)
    status, s = march.advance(lam)
    if s is None:
        g = _onset_guess(mode, st.radius, st.mu_eff, lam)
        return _solve(st, _pose(mode, lam), g, control=lam, mode=mode)
    if status == "fold":
        return replace(
            s,
            success=False,
            message=(
                f"no slide state continuous from first contact at control {lam:.12g}: the branch "
                f"folds (slip-off) near control {s.control:.12g}"
            ),
        )
    if status == "pull-off" and cast(float, s.control) < lam:
        # keep following the (unphysical) tangent continuation to the requested control
        _, s2 = march.advance(lam)
        if s2 is not None and s2.control == lam:
            return s2
    return s


def reference_branch(
    mode: str,
    radius: float,
    mu: float,
    length: float,
    controls: ArrayLike,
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
    mode, radius, mu, length, rtol, stiffness
        As for :func:`reference_state`.
    controls : sequence of float
        Nondecreasing controls ``>= 0`` (``L`` or rad).

    Returns
    -------
    BranchStates
        A list with one :class:`ReferenceState` per control reached (fewer than
        ``len(controls)`` if the contact detached), plus ``detachment``,
        ``detachment_control``, ``detachment_state`` and ``message``.
    """
    st = _mode_setup(mode, radius, mu, length, stiffness, rtol)
    try:
        lams = np.asarray(controls, dtype=float).ravel()
    except (TypeError, ValueError):
        raise TactileInputError(
            f"controls: must be a sequence of floats, got {controls!r}"
        ) from None
    if lams.size and (
        not np.all(np.isfinite(lams)) or np.any(lams < 0) or np.any(np.diff(lams) < 0)
    ):
        raise TactileInputError(
            f"controls: must be finite, >= 0 and nondecreasing, got {controls!r}"
        )
    out = BranchStates()
    out.controls = tuple(float(v) for v in lams)
    out.message = "all controls reached"
    march = _LambdaMarch(st, mode)
    for lam in lams:
        if lam == 0.0:
            out.append(_trivial_state(st, mode))
            continue
        status, s = march.advance(float(lam))
        if status == "ok" and s is not None:
            out.append(s)
            continue
        if status == "pull-off":  # with its state
            s = cast(ReferenceState, s)
            prev = march.prev_state if march.prev_state is not None else s
            s = _pulloff_between(st, mode, prev, s)
            at, kind = s.control, "pull-off"
            msg = f"pull-off: s_c reaches L_w = {st.length:.6g} at control {at:.12g} ({s.message})"
        elif status == "fold":
            at, kind = march.lam, "slip-off"
            msg = (
                f"slip-off: no continuous slide state beyond control {at:.12g} "
                "(fold; see reference_fold)"
            )
        else:  # no start: s is None
            at, kind, msg = None, "failure", "could not start the branch from first contact"
        out.detachment, out.detachment_control, out.detachment_state = kind, at, s
        out.message = msg
        break
    return out


def _no_fold(
    message: str, state: ReferenceState | None, control: float = math.nan, sc: float = math.nan
) -> FoldResult:
    """A :class:`FoldResult` for a failed search (no fold or pull-off located)."""
    return FoldResult(False, message, "failure", False, control, sc, None, None, state)


def _pulloff_fold(message: str, po: ReferenceState) -> FoldResult:
    """A :class:`FoldResult` for pull-off (no fold before ``s_c = L_w``)."""
    sc = po.contact_arc_length
    control = cast(float, po.control)  # a pull-off state's control is solved for
    return FoldResult(po.success, message, "pull-off", False, control, sc, None, None, po)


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
    mode, radius, mu, length, rtol, stiffness
        As for :func:`reference_state`.
    xatol : float, optional
        Absolute tolerance on ``xi`` for the bounded maximisation, ``L``.

    Returns
    -------
    FoldResult
        ``detachment="slip-off"`` with the fold control and ``s_c``, or
        ``detachment="pull-off"`` (``fold_control is None``) if ``lambda`` is still
        increasing when ``s_c`` reaches ``L_w``.
    """
    st = _mode_setup(mode, radius, mu, length, stiffness, rtol)
    xatol = check_positive("xatol", xatol)
    xm = _XiMarch(st, mode)
    status, s0 = xm.begin()
    if s0 is None:
        return _no_fold("could not start the branch from first contact", None)
    if status == "fold":
        return _no_fold(
            f"branch folds below control {_XI_START} (near {s0.control:.6g}); not resolved", s0
        )
    if status == "pull-off":
        po = cast(ReferenceState, xm.pulloff)  # set with "pull-off"
        return _pulloff_fold(f"pull-off before control {_XI_START}; {po.message}", po)
    mstat = xm.march(stop_after_max=True)
    if mstat == "pull-off":
        po = cast(ReferenceState, xm.pulloff)  # set with "pull-off"
        return _pulloff_fold(
            f"pull-off: control still increasing when s_c reaches "
            f"L_w = {st.length:.6g}, at control {po.control:.14g}; {po.message}",
            po,
        )
    pts = xm.points
    lams = np.array([p[1].control for p in pts])
    i = int(np.argmax(lams))
    if mstat == "failure" or i == 0 or i == len(pts) - 1:
        last = pts[-1][1]
        return _no_fold(
            f"branch lost at xi = {pts[-1][0]:.6g} (s_c = "
            f"{last.contact_arc_length:.6g}) before a maximum of the control "
            "was bracketed",
            last,
            cast(float, last.control),
            last.contact_arc_length,
        )
    cache: dict[float, ReferenceState] = {}

    def neg_lambda(xi: float) -> float:
        s = xm.solve(float(xi))
        cache[float(xi)] = s
        if s.residual > _SUCCESS_RESIDUAL:
            return -float(lams[i]) + 1.0  # a failed solve is treated as far from the top
        xm.add(s)
        return -cast(float, s.control)

    opt = minimize_scalar(
        neg_lambda,
        bounds=(pts[i - 1][0], pts[i + 1][0]),
        method="bounded",
        options={"xatol": xatol, "maxiter": 200},
    )
    xi_f = float(opt.x)
    s_f = cache[xi_f] if xi_f in cache else xm.solve(xi_f)
    ok = bool(
        s_f.residual <= _SUCCESS_RESIDUAL
        and opt.success
        and s_f.normal_force >= -1e-12
        and s_f.contact_arc_length <= st.length
    )
    sc_f = s_f.contact_arc_length
    msg = (
        f"slip-off: fold at xi = {xi_f:.10g}, s_c = {sc_f:.10g} < L_w = {st.length:.6g}, "
        f"control {s_f.control:.14g}; minimize_scalar: {opt.message}; "
        f"state: {s_f.message}"
    )
    s_f = replace(s_f, success=ok)
    lam_f = cast(float, s_f.control)
    return FoldResult(ok, msg, "slip-off", True, lam_f, sc_f, lam_f, sc_f, s_f)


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
    mode, radius, mu, length, rtol, stiffness
        As for :func:`reference_state`.

    Returns
    -------
    ReferenceState
        Its ``control`` is the pull-off control (``L`` or rad); ``contact_arc_length`` is
        ``L_w``. ``success`` is False if the branch could not be followed to ``s_c = L_w``.
    """
    st = _mode_setup(mode, radius, mu, length, stiffness, rtol)
    xm = _XiMarch(st, mode)
    status, s0 = xm.begin()
    if s0 is None:
        return replace(
            _trivial_state(st, mode),
            success=False,
            message="could not start the branch from first contact",
        )
    if status == "pull-off":
        return cast(ReferenceState, xm.pulloff)  # set with "pull-off"
    if xm.march(stop_after_max=False) == "pull-off":
        po = cast(ReferenceState, xm.pulloff)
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
            f"{last.contact_arc_length:.6g}) before s_c reached L_w = {st.length:.6g}"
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
    mode, radius, mu, length, rtol, stiffness
        As for :func:`reference_state`.
    control : float
        Final control ``>= 0`` (``L`` or rad); must be reached before detachment.
    epsabs, epsrel : float, optional
        Quadrature tolerances (``EI / L`` and relative).

    Returns
    -------
    WorkResult
        ``work``, ``strain_energy`` at ``control`` and ``dissipation = W - U`` (all
        ``EI / L``). With ``mu = 0`` the contact is conservative and ``W = U``.
    """
    st = _mode_setup(mode, radius, mu, length, stiffness, rtol)
    lam = check_nonnegative("control", control)
    if lam == 0.0:
        return WorkResult(True, "zero control", 0.0, 0.0, 0.0, 0.0, _trivial_state(st, mode), 0)
    grid = np.linspace(0.0, lam, 9)
    branch = reference_branch(mode, radius, mu, length, grid, rtol=rtol, stiffness=stiffness)
    if len(branch) < len(grid) or not all(s.success for s in branch):
        last = branch[-1] if len(branch) else _trivial_state(st, mode)
        nan = math.nan
        msg = f"branch does not reach control {lam:.12g}: {branch.message}"
        return WorkResult(False, msg, nan, nan, nan, nan, last, 0)
    known_l = [float(cast(float, s.control)) for s in branch]
    known_z = [np.array(s.unknowns) for s in branch]
    failures: list[float] = []
    neval = 0

    def integrand(x: float) -> float:
        nonlocal neval
        neval += 1
        if x <= 0.0:
            return 0.0
        g = _interpolate(known_l, known_z, x)
        s = _solve(st, _pose(mode, x), g, control=x, mode=mode)
        if s.residual > _SUCCESS_RESIDUAL:
            failures.append(x)
        return -s.Fy if mode == "translation" else -s.M

    w, err = quad(integrand, 0.0, lam, epsabs=epsabs, epsrel=epsrel, limit=200)
    w, err, u = float(w), float(err), branch[-1].strain_energy
    ok = not failures and err <= max(epsabs, epsrel * abs(w)) * 10
    msg = "converged" if ok else f"quad error {err:.3e}; {len(failures)} integrand solves failed"
    return WorkResult(ok, msg, w, err, u, w - u, branch[-1], neval)


def reference_tip_state(
    mode: str,
    radius: float,
    mu: float,
    length: float,
    control: float,
    *,
    guess: ReferenceState | ArrayLike | None = None,
    rtol: float = DEFAULT_RTOL,
    stiffness: Profile | None = None,
) -> ReferenceState:
    """Tip-contact slide state (after pull-off: the tip rests on the disk) at a control.

    The slide law uses ``mu_eff = +mu``.

    Parameters
    ----------
    mode, radius, mu, length, rtol, stiffness
        As for :func:`reference_state`.
    control : float
        Control (``L`` or rad), normally beyond the pull-off control.
    guess : ReferenceState or sequence of 4 float, optional
        Warm start ``(m0, Fx, Fy, alpha)``; a tangent state is converted using its
        ``contact_angle``. Default: the pull-off state, then continuation in the control.

    Returns
    -------
    ReferenceState
        With ``contact="tip"``; ``contact_angle`` is the disk tangent angle ``alpha``.
    """
    st = _mode_setup(mode, radius, mu, length, stiffness, rtol, contact="tip")
    lam = check_finite("control", control)
    if guess is not None:
        return _solve(st, _pose(mode, lam), _guess_vector(guess, "tip"), control=lam, mode=mode)
    po = reference_pulloff(mode, radius, mu, length, rtol=rtol, stiffness=stiffness)
    cur = float(cast(float, po.control))
    z = np.array([po.M, po.Fx, po.Fy, po.contact_angle])
    hist = [(cur, z)]
    s = _at_control(st, mode, z, cur, po.residual, po.message, po.nfev)
    h = 0.02
    direction = 1.0 if lam >= cur else -1.0
    while direction * (lam - cur) > 0:
        step = min(h, abs(lam - cur))
        nxt = lam if step >= abs(lam - cur) else cur + direction * step
        pred = _extrapolate(hist, nxt)
        new = _solve(st, _pose(mode, nxt), pred, control=nxt, mode=mode, fallback=False)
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
                        f"no tip-contact state continuous from pull-off (control "
                        f"{po.control:.12g}) beyond control {cur:.12g}: the tip-contact branch "
                        f"folds there (detachment); last solve: {new.message}"
                    ),
                )
    return s


def cantilever_tip_load(alpha: float, *, rtol: float = DEFAULT_RTOL) -> tuple[float, float, float]:
    """Bisshopp--Drucker cantilever under a dead tip load perpendicular to its axis.

    A uniform cantilever of length 1 clamped at the origin along ``+x`` carries the dead
    load ``(0, alpha)`` at its tip, ``alpha = P L**2 / EI``. Solved with the same shooting
    integrator (unknown base moment only, ``m(1) = 0``), loading in steps of at most 0.5.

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
    TactileInputError
        If ``alpha`` is negative or not finite.
    """
    a = check_nonnegative("alpha", alpha)
    rtol = _check_rtol(rtol)
    if a == 0.0:
        return (0.0, 1.0, 0.0)
    base = (0.0, 0.0, 0.0)
    n = max(1, int(math.ceil(a / 0.5)))
    m0 = a / n  # first guess; then the previous load step's base moment
    for k in range(1, n + 1):
        ak = a * k / n

        def fun(z: np.ndarray, ak: float = ak) -> np.ndarray:
            e = _integrate(_rhs_uniform, base, z[0], 0.0, ak, 1.0, rtol)[:, -1]
            return np.array([e[3] if np.isfinite(e[3]) else _BAD_RESIDUAL])

        m0 = float(_root(fun, np.array([m0]))[0][0])
    end = _integrate(_rhs_uniform, base, m0, 0.0, a, 1.0, rtol)[:, -1]
    return (math.degrees(float(end[2])), float(end[0]), float(end[1]))
