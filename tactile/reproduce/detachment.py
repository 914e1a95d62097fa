"""Figures 10, 11 and 13 of the seed paper: length-dependent detachment (Sec. 3.3).

A whisker detaches by **pull-off** when the contact reaches its tip (``s_c = L_w``) or by
**slip-off** when the quasi-static slide branch folds. The slide branch does not depend on
``L_w`` (beyond the contact the whisker is straight and unloaded), so one traced branch
answers every length: a whisker of length ``L_w`` pulls off at the first control where the
branch's contact arc length ``s_c`` reaches ``L_w``, unless the branch folds first. The
pull-off to slip-off **transition length** is therefore the contact arc length at the fold,
``s_c,fold``; Fig. 11 checks this against a bisection on ``L_w`` with one full sweep per
trial length.

Every history is the fast path (:func:`tactile.mechanics.quasistatic.sweep`). Points on
the branch at a prescribed ``s_c`` are refined by Newton's method on the same slide
residual (:class:`tactile.mechanics.contact.Slide`), so the critical controls are exact to
the solver tolerance, not interpolated.

Very long whiskers in translation. Past ``d = 10`` the branch is continued here in the
scale-invariant variables ``(ln P, ln s_c, ln d)`` with the residual divided by ``s_c``
(the same slide residual, only rescaled), up to ``d = 10^6``, far beyond what a library
sweep is run to. Pull-off controls there are checked against the library sweep (whose
continuation steps grow with the loaded length, docs/mechanics.md) at
:data:`LONG_LENGTHS`. (The library sweep once stopped near ``d = 325-375``; since its
steps are measured in units that grow with the loaded length it follows the branch to
pull-off there.)

Units: lengths and displacements in ``L``, angles in rad, forces in ``EI/L^2``.
Cantilever buckling load (Figs. 12-13): ``P_cr = pi^2 EI / (4 l^2)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple, cast

import numpy as np

from tactile.reproduce import Claim, Figure

if TYPE_CHECKING:
    from tactile.mechanics.continuation import Residual, Vector

__all__ = [
    "Branch",
    "Transition",
    "FIGURES",
    "compute_branch",
    "compute_transition",
    "buckling_load",
    "slipoff_forces",
]

#: A figure's claims function: per-case results to REPRODUCTION.md rows.
_Claims = Callable[[list[dict[str, Any]]], list[Claim]]

MODES = ("translation", "rotation")
#: The paper's obstacle sizes and friction coefficients.
RADII = (0.1, 0.5)
FRICTIONS = (0.0, 0.2)
#: Fig. 10: whisker lengths ``L_w / L`` of the curves (from just above 1 to 10).
FIG10_LENGTHS = tuple(float(x) for x in np.geomspace(1.01, 10.0, 48))
#: Fig. 10: lengths also run as separate full sweeps, to check the branch-derived curve;
#: rotation adds much longer whiskers (cheap there: the sweep ends at the fold).
DIRECT_LENGTHS = (1.1, 1.5, 2.0, 3.0, 5.0, 10.0)
ROTATION_LONG_LENGTHS = (100.0, 1000.0)
#: Length of the whisker whose branch gives the Fig. 10 curves (past the plotted range).
BRANCH_LENGTH = 12.0
#: Translation: library sweeps of long whiskers (coarser continuation steps, see
#: :data:`LONG_STEP_MAX`), to report what the solver says.
LONG_LENGTHS = (30.0, 100.0, 300.0, 1000.0)
#: Largest continuation step for :data:`LONG_LENGTHS` (the default 0.03 costs ~40 steps
#: per unit of ``L_w``; events are located to 1e-13 regardless).
LONG_STEP_MAX = 3.0
#: Translation: where the scale-invariant continuation starts and ends (control ``d``),
#: and the lengths at which it reports the pull-off control.
SCALE_FREE_START = 10.0
SCALE_FREE_END = 1.0e6
SCALE_FREE_LENGTHS = (30.0, 100.0, 300.0, 1.0e3, 1.0e4, 1.0e5, 3.0e5, 1.0e6)
#: Fig. 11: obstacle sizes (rotation; translation stops at 0.9: at ``m >= 1`` the post
#: reaches the base and translation is blocked).
TRANSITION_RADII = tuple(round(0.1 * k, 10) for k in range(11))
TRANSLATION_RADII = TRANSITION_RADII[:-1]
#: Rotation: whisker length of the sweep that finds the fold (longer than any transition).
FOLD_LENGTH = 20.0
#: Bisection on ``L_w`` for the transition: bracket and tolerance (units of ``L``).
BISECT_BRACKET = (1.0 + 1e-6, 4.0)
BISECT_TOL = 1e-4
#: Rotation: the one case whose fold is also located by the reference path (about 2 s).
REFERENCE_CASE = (0.5, 0.2)
#: Fig. 13, translation: the length at whose pull-off the loads are shown (no slip-off).
PULLOFF_LENGTH = 10.0
#: The paper's numbers quoted by the claims.
PAPER_TRANSLATION_BOUND = 3.0e5
PAPER_ROTATION_RANGE = (1.0, 2.5)
PAPER_FRICTION_INCREASE = 0.20
PAPER_BUCKLING_TOL = 0.20

_NEWTON_TOL = 1e-13


class Branch(NamedTuple):
    """One slide branch of Fig. 10: driving mode, obstacle size ``m = R / L``, friction.

    Attributes
    ----------
    mode : {"translation", "rotation"}
        Driving mode.
    radius, mu : float
        Obstacle size ``m`` and Coulomb friction coefficient.
    """

    mode: str
    radius: float
    mu: float


class Transition(NamedTuple):
    """One point of Fig. 11 (and, in rotation, of Fig. 13).

    Attributes
    ----------
    mode, radius, mu
        As in :class:`Branch`.
    bisect : bool
        Rotation: also locate the transition by bisection on ``L_w`` (one sweep per trial).
    reference : bool
        Rotation: also locate the fold with the independent reference path
        (:func:`tactile.mechanics.reference.reference_fold`, about 1.5 s).
    """

    mode: str
    radius: float
    mu: float
    bisect: bool = False
    reference: bool = False


# -- the slide branch and points on it -------------------------------------------------------


def _problem(mode: str, radius: float, mu: float, length: float) -> Any:
    from tactile.mechanics.drive import MODES as DRIVES
    from tactile.mechanics.quasistatic import ContactProblem

    return ContactProblem(DRIVES[mode](radius), length, mu)


class _Traced(NamedTuple):
    """The monotonic slide branch of a sweep, up to (and including) its detachment."""

    result: Any  # SweepResult
    drive: Any
    x: np.ndarray  # (n, 3): (asinh P, s_c, tau) per point
    control: np.ndarray
    contact_arc_length: np.ndarray
    phase: Any  # the Slide phase of the branch
    end: int  # index of the detachment point (or the last point)


def _trace(
    mode: str, radius: float, mu: float, length: float, until: float | None = None
) -> _Traced:
    """Sweep and keep the slide branch up to the first detachment event.

    Raises
    ------
    RuntimeError
        If the branch is not one outward slide (a stick or inward slide would need the
        phase machine, not one residual).
    """
    from tactile.mechanics.contact import Slide
    from tactile.mechanics.quasistatic import sweep

    problem = _problem(mode, radius, mu, length)
    res = sweep(problem, until=until)
    pts = res.points
    end = next((i for i, p in enumerate(pts) if p.event in ("pull-off", "fold")), len(pts) - 1)
    phase = Slide(mu)
    if any(p.phase != "slide" for p in pts[1 : end + 1]) or any(
        abs(p.unknowns[2] - phase.chi) > 1e-12 for p in pts[1 : end + 1]
    ):
        raise RuntimeError(f"{mode} m={radius:g} mu={mu:g}: the branch is not one outward slide")
    x = np.array([[math.asinh(p.unknowns[0]), p.unknowns[1], p.path] for p in pts[: end + 1]])
    control = np.array([p.control for p in pts[: end + 1]])
    arc = np.array([p.loads.contact_arc_length for p in pts[: end + 1]])
    return _Traced(res, problem.drive, x, control, arc, phase, end)


def _newton_fixed(
    fun: Callable[[np.ndarray], tuple[Any, Any]], y: np.ndarray, fixed: int
) -> tuple[np.ndarray, bool]:
    """Solve ``fun(y) = 0`` (two equations, three unknowns) with ``y[fixed]`` held.

    Returns the point and whether ``max |r| <= 1e-13`` was met.
    """
    y = np.array(y, dtype=float)
    free = [j for j in range(3) if j != fixed]
    for _ in range(40):
        r, jac = fun(y)
        r, jac = np.asarray(r, dtype=float), np.asarray(jac, dtype=float)
        if np.max(np.abs(r)) <= _NEWTON_TOL:
            return y, True
        try:
            y[free] -= np.linalg.solve(jac[:, free], r)
        except np.linalg.LinAlgError:
            return y, False
    r, _ = fun(y)
    return y, bool(np.max(np.abs(np.asarray(r))) <= _NEWTON_TOL)


def _at_contact_arc_length(traced: _Traced, s_target: float) -> tuple[float, Any]:
    """Control and loads where the branch's ``s_c`` first rises to ``s_target``.

    Returns ``(nan, None)`` if the branch detaches before.
    """
    arc = traced.contact_arc_length
    up = np.flatnonzero((arc[:-1] < s_target) & (arc[1:] >= s_target))
    if len(up) == 0:
        return math.nan, None
    k = int(up[0])
    w = (s_target - arc[k]) / (arc[k + 1] - arc[k])
    guess = (1.0 - w) * traced.x[k] + w * traced.x[k + 1]
    guess[1] = s_target
    drive = traced.drive
    x, ok = _newton_fixed(lambda z: traced.phase.residual(z, drive), guess, 1)
    if not ok:
        return math.nan, None
    return float(drive.control(float(x[2]))[0]), traced.phase.loads(x, drive)


# -- the scale-invariant continuation (translation, very long whiskers) ----------------------


def _scaled_residual(phase: Any, drive: Any) -> Residual:
    """The slide residual in ``y = (ln P, ln s_c, ln d)``, divided by ``s_c``.

    With ``x = (asinh P, s_c, d)``: ``r_y = r_x / s_c`` and, by the chain rule,
    ``dr_y/dy = [r_P P, r_s s_c - r, r_d d] / s_c`` (columns), all of order one for large
    ``s_c`` where the unscaled columns differ by a factor ``~ s_c^2``.
    """

    def fun(y: Vector) -> tuple[Sequence[float], Sequence[Sequence[float]]]:
        P, s, d = (math.exp(v) for v in y)
        r, jac = phase.residual(np.array([math.asinh(P), s, d]), drive)
        r, jac = np.asarray(r, dtype=float), np.asarray(jac, dtype=float)
        dz = P / math.sqrt(1.0 + P * P)
        scaled = np.column_stack([jac[:, 0] * dz, jac[:, 1] * s - r, jac[:, 2] * d]) / s
        return tuple(r / s), tuple(map(tuple, scaled))

    return fun


def _x_of(y: np.ndarray) -> np.ndarray:
    P, s, d = np.exp(y)
    return np.array([math.asinh(P), s, d])


def _scale_free(traced: _Traced, d_end: float) -> dict[str, Any]:
    """Continue a translation slide branch from its last point to ``d = d_end``.

    The trace stops at a fold (``d ln d / d arclength`` changes sign) or, with friction, if
    the slip would reverse (stick); neither happens in practice, which is the point.
    """
    from tactile.mechanics.continuation import EventFunction, Options, trace

    drive = traced.drive
    P0 = math.sinh(traced.x[-1, 0])
    y0 = np.log([P0, traced.x[-1, 1], traced.x[-1, 2]])
    fun = _scaled_residual(traced.phase, drive)
    events = [EventFunction("fold", lambda y, t: t[-1])]
    if traced.phase.mu_eff > 0:

        def slip(y: Any, t: Any) -> float:
            y, t = np.asarray(y, dtype=float), np.asarray(t, dtype=float)
            P, s, d = np.exp(y)
            tx = np.array([t[0] * P / math.sqrt(1.0 + P * P), t[1] * s, t[2] * d])
            return float(np.asarray(traced.phase.slip_gradient(_x_of(y), drive)) @ tx)

        events.append(EventFunction("stick", slip))
    tr = trace(
        fun,
        y0,
        np.array([0.0, 0.0, 1.0]),
        events,
        Options(step_max=0.1),
        stop=("end", math.log(d_end)),
    )
    ys = np.array([np.asarray(p.x, dtype=float) for p in tr.points])
    ts = np.array([np.asarray(p.t, dtype=float) for p in tr.points])
    # d ln d / d ln s_c along the branch: a fold needs it to reach 0 (it starts near 1).
    slope = ts[:, 2] / ts[:, 1]
    lengths, controls = [], []
    for L in SCALE_FREE_LENGTHS:
        ls = ys[:, 1]
        if not ls[0] < math.log(L) <= ls[-1]:
            continue
        guess = np.array([np.interp(math.log(L), ls, ys[:, j]) for j in range(3)])
        y, ok = _newton_fixed(fun, guess, 1)
        lengths.append(L)
        controls.append(math.exp(y[2]) if ok else math.nan)
    return {
        "scale_free_event": tr.event or "none",
        "scale_free_success": bool(tr.success),
        "scale_free_message": tr.message,
        "scale_free_fold": tr.event == "fold",
        "scale_free_checked_to": float(math.exp(ys[-1, 1])),
        "scale_free_control_end": float(math.exp(ys[-1, 2])),
        "scale_free_min_slope": float(np.min(slope)),
        "scale_free_ratio_end": float(math.exp(ys[-1, 2] - ys[-1, 1])),
        "scale_free_length": np.array(lengths),
        "scale_free_control": np.array(controls),
        "scale_free_state": _x_of(ys[-1]),
    }


# -- Fig. 10 -------------------------------------------------------------------------------


def compute_branch(case: Branch) -> dict[str, Any]:
    """Critical control vs whisker length for one mode, obstacle and friction (Fig. 10).

    Parameters
    ----------
    case : Branch
        Mode, obstacle size and friction.

    Returns
    -------
    dict
        ``length`` (:data:`FIG10_LENGTHS`), ``critical`` (the control at detachment: ``d``
        in ``L`` or ``theta_0`` in rad) and ``kind`` per length, from the branch;
        ``fold_control``, ``fold_contact_arc_length`` (NaN if the branch of a
        :data:`BRANCH_LENGTH` whisker does not fold); ``direct_*`` arrays: full sweeps at
        :data:`DIRECT_LENGTHS` (``kind``, ``control``, ``contact_arc_length``,
        ``release``, ``success``) and ``direct_branch`` (the branch's value there). In
        translation also ``long_*`` (library sweeps at :data:`LONG_LENGTHS`, with
        ``message``) and ``scale_free_*`` (the scale-invariant continuation to
        ``d = 10^6``, see the module docstring).
    """
    from tactile.mechanics.continuation import Options
    from tactile.mechanics.quasistatic import sweep

    mode, m, mu = case
    traced = _trace(mode, m, mu, BRANCH_LENGTH)
    det = traced.result.detachment
    folds = det.kind == "slip-off"
    fold_control = float(det.control) if folds else math.nan
    fold_arc = float(det.contact_arc_length) if folds else math.nan

    def critical(length: float) -> tuple[float, str]:
        if folds and length >= fold_arc:
            return fold_control, "slip-off"
        return _at_contact_arc_length(traced, length)[0], "pull-off"

    crit = [critical(L) for L in FIG10_LENGTHS]
    out: dict[str, Any] = {
        "mode": mode,
        "radius": float(m),
        "mu": float(mu),
        "length": np.array(FIG10_LENGTHS),
        "critical": np.array([c for c, _ in crit]),
        "kind": np.array([k for _, k in crit]),
        "fold_control": fold_control,
        "fold_contact_arc_length": fold_arc,
        "branch_kind": det.kind,
    }
    lengths = DIRECT_LENGTHS + (ROTATION_LONG_LENGTHS if mode == "rotation" else ())
    direct = [sweep(_problem(mode, m, mu, L)) for L in lengths]
    out["direct_length"] = np.array(lengths)
    out["direct_kind"] = np.array([r.detachment.kind for r in direct])
    out["direct_control"] = np.array([_num(r.detachment.control) for r in direct])
    out["direct_contact_arc_length"] = np.array(
        [_num(r.detachment.contact_arc_length) for r in direct]
    )
    out["direct_release"] = np.array([_num(r.release_control) for r in direct])
    out["direct_success"] = np.array([bool(r.success) for r in direct])
    out["direct_branch"] = np.array(
        [critical(L)[0] if L < BRANCH_LENGTH or folds else math.nan for L in lengths]
    )
    if mode == "translation":
        opts = Options(step_max=LONG_STEP_MAX)
        long = [sweep(_problem(mode, m, mu, L), options=opts) for L in LONG_LENGTHS]
        out["long_length"] = np.array(LONG_LENGTHS)
        out["long_kind"] = np.array([r.detachment.kind for r in long])
        out["long_control"] = np.array([_num(r.detachment.control) for r in long])
        out["long_success"] = np.array([bool(r.success) for r in long])
        out["long_message"] = np.array([r.message for r in long])
        start = _trace(mode, m, mu, 1e9, until=SCALE_FREE_START)
        out.update(_scale_free(start, SCALE_FREE_END))
    return out


def _num(x: float | None) -> float:
    return math.nan if x is None else float(x)


# -- Figs. 11 and 13 ---------------------------------------------------------------------


def buckling_load(length: float | np.ndarray) -> float | np.ndarray:
    """Cantilever (clamped-free) Euler buckling load ``P_cr = pi^2 EI / (4 l^2)``, ``EI = 1``.

    Parameters
    ----------
    length : float or ndarray
        Column length ``l`` (units of ``L``).

    Returns
    -------
    float or ndarray
        ``P_cr`` in units of ``EI / L^2``.

    Examples
    --------
    >>> round(buckling_load(1.0), 6)
    2.467401
    """
    load: float | np.ndarray = math.pi**2 / (4.0 * np.asarray(length, dtype=float) ** 2) * 1.0
    return load


def slipoff_forces(
    Fx: float, Fy: float, base_angle: float, chord: Sequence[float]
) -> dict[str, float]:
    """Axial and shear components of the contact force on the whisker (Fig. 12).

    Two axes are physically meaningful: the clamped base tangent
    ``t_b = (cos theta_b, sin theta_b)`` and the base-to-contact chord ``c = p - b``. The
    axial component is compressive-positive, ``-F . e``, and the shear is ``e x F``
    (``z`` component; positive when ``F`` points to the left of ``e``).

    Parameters
    ----------
    Fx, Fy : float
        Contact force on the whisker (tactile's base loads), ``EI/L^2``.
    base_angle : float
        Base tangent angle ``theta_b`` (rad): ``theta_0`` in rotation, 0 in translation.
    chord : sequence of float
        ``p - b`` in the world frame, units of ``L``.

    Returns
    -------
    dict of float
        ``axial_base``, ``shear_base``, ``axial_chord``, ``shear_chord`` (``EI/L^2``) and
        ``chord_length`` (``L``).
    """
    ex, ey = math.cos(base_angle), math.sin(base_angle)
    cl = math.hypot(chord[0], chord[1])
    cx, cy = chord[0] / cl, chord[1] / cl
    return {
        "axial_base": -(Fx * ex + Fy * ey),
        "shear_base": ex * Fy - ey * Fx,
        "axial_chord": -(Fx * cx + Fy * cy),
        "shear_chord": cx * Fy - cy * Fx,
        "chord_length": cl,
    }


def _state(prefix: str, control: float, loads: Any, base_angle: float) -> dict[str, float]:
    """Loads of one state and their axial/shear components, keys ``prefix + name``."""
    out = {
        "control": control,
        "Fx": loads.Fx,
        "Fy": loads.Fy,
        "M": loads.M,
        "normal_force": loads.normal_force,
        "friction_force": loads.friction_force,
        "contact_arc_length": loads.contact_arc_length,
        **slipoff_forces(loads.Fx, loads.Fy, base_angle, loads.chord),
    }
    return {prefix + k: float(v) for k, v in out.items()}


def _kind(mode: str, radius: float, mu: float, length: float) -> str:
    from tactile.mechanics.quasistatic import sweep

    # Only the kind is used: a NaN in the work of an inadmissible tip phase (a library
    # quirk next to the transition) is irrelevant here.
    with np.errstate(invalid="ignore"):
        return str(sweep(_problem(mode, radius, mu, length)).detachment.kind)


def _bisect(mode: str, radius: float, mu: float) -> tuple[float, int]:
    """Transition length by bisection on ``L_w`` (pull-off below, slip-off above).

    Returns ``(length, sweeps)``; the length is the bracket's lower end if even the
    shortest whisker slips off, NaN if even the longest pulls off.
    """
    lo, hi = BISECT_BRACKET
    if _kind(mode, radius, mu, lo) == "slip-off":
        return lo, 1
    if _kind(mode, radius, mu, hi) != "slip-off":
        return math.nan, 2
    n = 2
    while hi - lo > BISECT_TOL:
        mid = 0.5 * (lo + hi)
        n += 1
        if _kind(mode, radius, mu, mid) == "slip-off":
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi), n


def compute_transition(case: Transition) -> dict[str, Any]:
    """Pull-off to slip-off transition length for one mode, obstacle and friction (Fig. 11).

    Rotation: the transition is ``s_c`` at the fold of a :data:`FOLD_LENGTH` whisker
    (optionally checked by bisection on ``L_w`` and by the reference path); the fold state
    gives the slip-off forces of Fig. 13. Translation: the branch is continued to
    ``d = 10^6`` (scale-invariant continuation) looking for a fold; the loads at the
    pull-off of a :data:`PULLOFF_LENGTH` whisker and at the end of the branch are kept.

    Parameters
    ----------
    case : Transition
        Mode, obstacle size, friction and which checks to run.

    Returns
    -------
    dict
        ``transition_length`` (``L``; NaN when no fold is found), ``fold_control``,
        ``checked_to`` (the longest whisker examined), ``always_slip`` (``s_c,fold <= 1``:
        every whisker slips off), ``bisection`` and ``bisection_sweeps``,
        ``reference_transition`` and ``reference_control`` (NaN when not run), and the
        state loads with prefix ``state_`` (the fold in rotation, the pull-off at
        ``L_w = 10`` in translation) and, in translation, ``end_`` (``d = 10^6``) and the
        ``scale_free_*`` keys of :func:`compute_branch`.
    """
    mode, m, mu, bisect, reference = case
    out: dict[str, Any] = {
        "mode": mode,
        "radius": float(m),
        "mu": float(mu),
        "bisection": math.nan,
        "bisection_sweeps": 0,
        "reference_transition": math.nan,
        "reference_control": math.nan,
    }
    if mode == "rotation":
        traced = _trace(mode, m, mu, FOLD_LENGTH)
        det = traced.result.detachment
        if det.kind != "slip-off":
            raise RuntimeError(f"rotation m={m:g} mu={mu:g}: no fold ({det.kind})")
        point = traced.result.points[traced.end]
        out["transition_length"] = float(det.contact_arc_length)
        out["fold_control"] = float(det.control)
        out["checked_to"] = FOLD_LENGTH
        out["always_slip"] = bool(det.contact_arc_length <= 1.0)
        out.update(_state("state_", point.control, point.loads, point.control))
        if bisect:
            out["bisection"], out["bisection_sweeps"] = _bisect(mode, m, mu)
        if reference:
            from tactile.mechanics.reference import reference_fold

            fold = reference_fold(mode, m, mu, BISECT_BRACKET[1])
            if fold.success and fold.folds:  # with its fold's control and arc length
                out["reference_transition"] = float(cast(float, fold.fold_contact_arc_length))
                out["reference_control"] = float(cast(float, fold.fold_control))
        return out
    start = _trace(mode, m, mu, 1e9, until=SCALE_FREE_START)
    sf = _scale_free(start, SCALE_FREE_END)
    out.update(sf)
    out["transition_length"] = math.nan
    out["fold_control"] = math.nan
    out["checked_to"] = sf["scale_free_checked_to"] if not sf["scale_free_fold"] else math.nan
    out["always_slip"] = False
    control, loads = _at_contact_arc_length(start, PULLOFF_LENGTH)
    out.update(_state("state_", control, loads, 0.0))
    end = sf.pop("scale_free_state")
    out.pop("scale_free_state")
    out.update(_state("end_", float(end[2]), start.phase.loads(end, start.drive), 0.0))
    return out


# -- helpers for tables, plots and claims --------------------------------------------------


class _MissingCase(LookupError):
    """A claim needs a case that this (reduced) run did not compute."""


def _pick(results: list[dict[str, Any]], mode: str, radius: float, mu: float) -> dict[str, Any]:
    found = [r for r in results if (r["mode"], r["radius"], r["mu"]) == (mode, radius, mu)]
    if not found:
        raise _MissingCase(f"{mode} m={radius:g} mu={mu:g}")
    return found[0]


def _guard(section: str, quote: str) -> Callable[[_Claims], _Claims]:
    """A claims function of a reduced run that lacks a case returns one n/a row."""

    def wrap(fn: _Claims) -> _Claims:
        def claims(results: list[dict[str, Any]]) -> list[Claim]:
            try:
                return fn(results)
            except _MissingCase as exc:
                return [Claim(section, quote, "not computed", None, f"no case {exc}")]

        claims.__doc__ = fn.__doc__
        claims.__name__ = fn.__name__
        return claims

    return wrap


def _rows(results: list[dict[str, Any]], prefix: str, keys: Sequence[str]) -> dict[str, list[Any]]:
    """One row per case: ``mode, m, mu`` and ``keys`` (array-valued keys are skipped)."""
    table: dict[str, list[Any]] = {"mode": [], "m": [], "mu": []}
    for r in results:
        table["mode"].append(r["mode"])
        table["m"].append(r["radius"])
        table["mu"].append(r["mu"])
        for k in keys:
            table.setdefault(k, []).append(r.get(prefix + k, math.nan))
    return table


def _stack(results: list[dict[str, Any]], keys: dict[str, str]) -> dict[str, list[Any]]:
    """Stack per-case arrays (``{column: result key}``) into one long table."""
    table: dict[str, list[Any]] = {"mode": [], "m": [], "mu": []}
    for col in keys:
        table[col] = []
    for r in results:
        n = len(r[next(iter(keys.values()))])
        for col, key in (("mode", "mode"), ("m", "radius"), ("mu", "mu")):
            table[col].extend([r[key]] * n)
        for col, key in keys.items():
            table[col].extend(np.asarray(r[key]).tolist())
    return table


def _control_label(mode: str) -> str:
    return "d_critical / L" if mode == "translation" else "theta_critical (rad)"


def _g(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}"


# -- Fig. 10: tables, plot, claims -----------------------------------------------------------


def _fig10_tables(results: list[dict[str, Any]]) -> dict[str, Any]:
    direct = _stack(
        results,
        {
            "L_w": "direct_length",
            "kind": "direct_kind",
            "control": "direct_control",
            "contact_arc_length": "direct_contact_arc_length",
            "release": "direct_release",
            "success": "direct_success",
            "branch_control": "direct_branch",
        },
    )
    direct["difference"] = list(np.subtract(direct["control"], direct["branch_control"]))
    long_rows: dict[str, list[Any]] = {
        k: []
        for k in ("m", "mu", "L_w", "source", "kind", "control", "ratio", "success", "message")
    }
    for r in (x for x in results if x["mode"] == "translation"):
        rows = [
            ("library sweep", L, k, c, ok, msg)
            for L, k, c, ok, msg in zip(
                r["long_length"],
                r["long_kind"],
                r["long_control"],
                r["long_success"],
                r["long_message"],
                strict=True,
            )
        ] + [
            (
                "scale-invariant continuation",
                L,
                "pull-off",
                c,
                bool(np.isfinite(c)),
                r["scale_free_message"],
            )
            for L, c in zip(r["scale_free_length"], r["scale_free_control"], strict=True)
        ]
        for source, L, kind, c, ok, msg in rows:
            for col, v in zip(
                long_rows,
                (r["radius"], r["mu"], L, source, kind, c, c / L, ok, msg),
                strict=True,
            ):
                long_rows[col].append(v)
    return {
        "fig10_critical": _stack(
            results, {"L_w": "length", "critical_control": "critical", "kind": "kind"}
        ),
        "fig10_direct": direct,
        "fig10_translation_long": long_rows,
    }


def _fig10_plot(results: list[dict[str, Any]], figs: Any) -> None:
    panels: list[dict[str, Any]] = []
    letters = iter("abcd")
    for mu in FRICTIONS:
        for mode in MODES:
            series = []
            for k, r in enumerate(x for x in results if x["mode"] == mode and x["mu"] == mu):
                color = f"C{k}"
                series.append(
                    {
                        "x": r["length"],
                        "y": r["critical"],
                        "color": color,
                        "label": f"m = {r['radius']:g}",
                    }
                )
                near = r["direct_length"] <= FIG10_LENGTHS[-1]
                series.append(
                    {
                        "x": r["direct_length"][near],
                        "y": r["direct_control"][near],
                        "fmt": "o",
                        "color": color,
                    }
                )
                if np.isfinite(r["fold_contact_arc_length"]):
                    lt = r["fold_contact_arc_length"]
                    series.append(
                        {
                            "x": [lt, lt],
                            "y": [0.0, r["fold_control"]],
                            "fmt": ":",
                            "color": color,
                            "label": f"transition L_w = {lt:.3f}",
                        }
                    )
            kind = "frictional" if mu else "frictionless"
            panels.append(
                {
                    "series": series,
                    "xlabel": "whisker length L_w / L",
                    "ylabel": _control_label(mode),
                    "title": f"({next(letters)}) {kind} {mode} (mu = {mu:g})",
                }
            )
    series = []
    for k, r in enumerate(x for x in results if x["mode"] == "translation"):
        color = f"C{k}"
        label = f"m = {r['radius']:g}, mu = {r['mu']:g}"
        x = np.concatenate([r["length"], r["scale_free_length"]])
        y = np.concatenate([r["critical"], r["scale_free_control"]]) / x
        series.append({"x": x, "y": y, "color": color, "label": label})
        series.append(
            {
                "x": r["long_length"],
                "y": r["long_control"] / r["long_length"],
                "fmt": "s",
                "color": color,
            }
        )
    panels.append(
        {
            "series": series,
            "xlabel": "whisker length L_w / L",
            "ylabel": "d_critical / L_w",
            "title": "(e) translation up to L_w = 1e6: always pull-off (squares: library)",
            "logx": True,
        }
    )
    figs.panel_plot(
        "fig10.png",
        panels,
        "Fig. 10: control at detachment vs whisker length (lines: branch; dots: full sweeps)",
        ncols=2,
    )


_FIG10_CONSTANT = (
    "when the slip-off occurs, d_critical, as well as theta_critical, remains constant no "
    "matter how long the whisker length is"
)


@_guard("3.3.1", _FIG10_CONSTANT)
def _fig10_claims(results: list[dict[str, Any]]) -> list[Claim]:
    spreads, longest = [], 0.0
    for mu in FRICTIONS:
        for m in RADII:
            r = _pick(results, "rotation", m, mu)
            slip = r["direct_kind"] == "slip-off"
            c = r["direct_control"][slip]
            spreads.append(float(np.max(c) - np.min(c)) if len(c) else math.nan)
            longest = max(longest, float(np.max(r["direct_length"][slip], initial=0.0)))
    trans = [r for r in results if r["mode"] == "translation"]
    n_slip = sum(int(np.sum(r["direct_kind"] == "slip-off")) for r in trans)
    worst = max(spreads)
    holds = bool(np.isfinite(worst) and worst < 1e-9)
    rows = [
        Claim(
            "3.3.1",
            _FIG10_CONSTANT,
            f"rotation: theta_critical identical for every slipping whisker up to L_w = "
            f"{longest:g} (spread {worst:.1e} rad, 4 cases); translation: no slip-off "
            f"({n_slip} of {sum(len(r['direct_kind']) for r in trans)} full sweeps)",
            holds,
            "the slide branch does not depend on L_w beyond the contact, so the fold control "
            "cannot" + ("" if holds else " (but it varies here!)"),
        )
    ]
    monotone = all(
        np.all(np.diff((r["kind"] == "slip-off").astype(int)) >= 0)
        and np.array_equal(
            r["direct_kind"][r["direct_length"] <= FIG10_LENGTHS[-1]],
            np.where(
                r["direct_length"][r["direct_length"] <= FIG10_LENGTHS[-1]]
                >= r["fold_contact_arc_length"],
                "slip-off",
                "pull-off",
            ),
        )
        for r in results
    )
    rows.append(
        Claim(
            "3.3.1",
            "before the beam length reaches a certain value, the detachment type is always "
            "pull-off; when the beam length is larger than this value, it is slip-off",
            "rotation: pull-off for L_w < s_c,fold, slip-off beyond, in all 4 cases and in "
            "every full sweep; translation: pull-off at every length"
            if monotone
            else "the detachment kind is not monotone in L_w in some case",
            monotone,
            "the full sweeps at separate lengths agree with the branch-derived kind",
        )
    )
    return rows


# -- Fig. 11: tables, plot, claims -----------------------------------------------------------

_FIG11_KEYS = (
    "transition_length",
    "fold_control",
    "checked_to",
    "always_slip",
    "bisection",
    "bisection_sweeps",
    "reference_transition",
    "reference_control",
    "scale_free_min_slope",
    "scale_free_ratio_end",
)


def _fig11_tables(results: list[dict[str, Any]]) -> dict[str, Any]:
    return {"fig11_transition": _rows(results, "", _FIG11_KEYS)}


def _series_vs_m(
    results: list[dict[str, Any]], mode: str, key: str, **style: Any
) -> list[dict[str, Any]]:
    """One series per friction: ``key`` against ``m`` (NaN points dropped)."""
    out = []
    for k, mu in enumerate(FRICTIONS):
        rs = sorted(
            (r for r in results if r["mode"] == mode and r["mu"] == mu), key=lambda r: r["radius"]
        )
        x = np.array([r["radius"] for r in rs])
        y = np.array([r.get(key, math.nan) for r in rs], dtype=float)
        ok = np.isfinite(y)
        if ok.any():
            out.append(
                {
                    "x": x[ok],
                    "y": y[ok],
                    "color": f"C{k}",
                    **style,
                    "label": style.get("label", "").format(mu=mu),
                }
            )
    return out


def _fig11_plot(results: list[dict[str, Any]], figs: Any) -> None:
    lo, hi = PAPER_ROTATION_RANGE
    rotation = {
        "series": _series_vs_m(
            results, "rotation", "transition_length", label="s_c at the fold, mu = {mu:g}"
        )
        + _series_vs_m(
            results, "rotation", "bisection", fmt="o", label="bisection on L_w, mu = {mu:g}"
        )
        + _series_vs_m(
            results,
            "rotation",
            "reference_transition",
            fmt="x",
            label="reference path, mu = {mu:g}",
        ),
        "xlabel": "obstacle size m = R / L",
        "ylabel": "transition length L_w / L",
        "title": "(b) rotation",
        "hlines": [(lo, "paper's range 1.0-2.5"), (hi, "")],
    }
    translation = {
        "series": _series_vs_m(
            results,
            "translation",
            "checked_to",
            fmt="o-",
            label="no slip-off up to this L_w, mu = {mu:g}",
        ),
        "xlabel": "obstacle size m = R / L",
        "ylabel": "transition length L_w / L (lower bound)",
        "title": "(a) translation: the branch never folds",
        "hlines": [(PAPER_TRANSLATION_BOUND, "paper: more than 3e5")],
        "logy": True,
    }
    figs.panel_plot(
        "fig11.png",
        [translation, rotation],
        "Fig. 11: pull-off to slip-off transition length",
        ncols=2,
    )


_FIG11_TRANSLATION = (
    "for the translation mode, the transition length is more than 3e5 times the initial "
    "contact length L, for different obstacle sizes and friction coefficients"
)
_FIG11_RANGE = "the predicted transition whisker length in rotation mode is in the range 1.0-2.5 L"
_FIG11_FRICTION = (
    "the transition length increases by approximately 20%, as the friction coefficient "
    "increases from 0.0 to 0.2 in the rotation mode"
)


def _fig11_claims(results: list[dict[str, Any]]) -> list[Claim]:
    return [*_translation_claim(results), *_range_claim(results), *_friction_claim(results)]


@_guard("3.3.1", _FIG11_TRANSLATION)
def _translation_claim(results: list[dict[str, Any]]) -> list[Claim]:
    trans = [r for r in results if r["mode"] == "translation"]
    if not trans:
        raise _MissingCase("translation")
    folds = [r for r in trans if r["scale_free_fold"] or not r["scale_free_success"]]
    checked = min(r["checked_to"] for r in trans)
    slope = min(r["scale_free_min_slope"] for r in trans)
    ratios = {mu: [r["scale_free_ratio_end"] for r in trans if r["mu"] == mu] for mu in FRICTIONS}
    radii = sorted({r["radius"] for r in trans})
    holds = not folds and checked > PAPER_TRANSLATION_BOUND
    ours = (
        f"no transition at all: pull-off at every L_w up to {checked:.2g} L for m = "
        f"{radii[0]:g}-{radii[-1]:g}, mu = 0, 0.2 (d ln d / d ln s_c >= {slope:.2f} along "
        "the branch; a fold needs 0); d_critical/L_w -> "
        + ", ".join(f"{np.mean(v):.3f} (mu={mu:g})" for mu, v in ratios.items() if v)
        if not folds
        else f"the branch folds or is lost in {len(folds)} case(s)"
    )
    return [
        Claim(
            "3.3.1",
            _FIG11_TRANSLATION,
            ours,
            holds,
            "stronger than the paper: at large d the solution is self-similar (s_c/d -> "
            "const), so no fold can appear; past d = 10 the branch is continued "
            "scale-invariantly to d = 1e6, checked against library sweeps of "
            "L_w = 30-1000 L, which reach the same pull-off (fig10_translation_long.csv)",
        )
    ]


def _rotation_transitions(results: list[dict[str, Any]], mu: float) -> dict[float, float]:
    return {
        r["radius"]: r["transition_length"]
        for r in results
        if r["mode"] == "rotation" and r["mu"] == mu
    }


@_guard("3.3.1", _FIG11_RANGE)
def _range_claim(results: list[dict[str, Any]]) -> list[Claim]:
    lo, hi = PAPER_ROTATION_RANGE
    paper = {(m, mu): _pick(results, "rotation", m, mu) for m in RADII for mu in FRICTIONS}
    values = {k: r["transition_length"] for k, r in paper.items()}
    bisect = [
        abs(r["bisection"] - r["transition_length"])
        for r in paper.values()
        if np.isfinite(r["bisection"])
    ]
    allv = {mu: _rotation_transitions(results, mu) for mu in FRICTIONS}
    first = {mu: min((m for m, v in d.items() if v <= lo), default=None) for mu, d in allv.items()}
    ours = "; ".join(
        f"m={m:g}: {values[(m, 0.0)]:.3f} (mu=0), {values[(m, 0.2)]:.3f} (mu=0.2)" for m in RADII
    )
    span = [v for d in allv.values() for v in d.values()]
    ours += f"; over m = 0-{max(allv[0.0]):g}: {min(span):.3f}-{max(span):.3f}"
    if bisect:
        ours += f"; bisection on L_w agrees to {max(bisect):.0e}"
    note = "transition = s_c at the fold of a long whisker"
    below = [f"m >= {m:g} (mu={mu:g})" for mu, m in first.items() if m is not None]
    if below:
        note += "; every whisker slips off (the fold comes at s_c < L) for " + ", ".join(below)
    holds = all(lo <= v <= hi for v in values.values())
    return [Claim("3.3.1", _FIG11_RANGE, ours, holds, note)]


@_guard("3.3.1", _FIG11_FRICTION)
def _friction_claim(results: list[dict[str, Any]]) -> list[Claim]:
    rise = {
        m: _pick(results, "rotation", m, 0.2)["transition_length"]
        / _pick(results, "rotation", m, 0.0)["transition_length"]
        - 1.0
        for m in RADII
    }
    a, b = _rotation_transitions(results, 0.0), _rotation_transitions(results, 0.2)
    every = [b[m] / a[m] - 1.0 for m in a if m in b]
    mean = float(np.mean(list(rise.values())))
    holds = abs(mean - PAPER_FRICTION_INCREASE) <= 0.05
    return [
        Claim(
            "3.3.1",
            _FIG11_FRICTION,
            ", ".join(f"+{100 * v:.1f}% (m={m:g})" for m, v in rise.items())
            + f"; +{100 * min(every):.0f}% to +{100 * max(every):.0f}% over m = 0-{max(a):g}",
            holds,
            "read as 20% +- 5 points on average over the paper's m = 0.1, 0.5; the rise grows "
            "with m (the paper also calls the effect of friction 'little')",
        )
    ]


# -- Fig. 13: slip-off forces against cantilever buckling ---------------------------------------

_FIG13_KEYS = (
    "control",
    "contact_arc_length",
    "chord_length",
    "Fx",
    "Fy",
    "M",
    "axial_base",
    "shear_base",
    "axial_chord",
    "shear_chord",
)
#: The four readings of "axial force / buckling load": (axis, column length).
_LENGTH_NAME = {"chord_length": "|p - b|", "contact_arc_length": "s_c"}
READINGS = (
    ("chord", "chord_length"),
    ("chord", "contact_arc_length"),
    ("base", "chord_length"),
    ("base", "contact_arc_length"),
)


def _ratio(r: dict[str, Any], prefix: str, axis: str, length: str) -> float:
    return float(r[f"{prefix}axial_{axis}"] / buckling_load(r[f"{prefix}{length}"]))


def _fig13_tables(results: list[dict[str, Any]]) -> dict[str, Any]:
    tables = {}
    for name, prefix, mode in (
        ("fig13_slipoff_forces", "state_", "rotation"),
        ("fig13_translation_pulloff", "state_", "translation"),
    ):
        rs = [r for r in results if r["mode"] == mode]
        table = _rows(rs, prefix, _FIG13_KEYS)
        for axis, length in READINGS:
            table[f"axial_{axis}_over_Pcr_{length}"] = [_ratio(r, prefix, axis, length) for r in rs]
        tables[name] = table
    return tables


def _by_mu(
    results: list[dict[str, Any]], mode: str
) -> list[tuple[float, np.ndarray, list[dict[str, Any]]]]:
    """``(mu, m, cases)`` per friction, cases sorted by ``m``."""
    out = []
    for mu in FRICTIONS:
        rs = sorted(
            (r for r in results if r["mode"] == mode and r["mu"] == mu), key=lambda r: r["radius"]
        )
        out.append((mu, np.array([r["radius"] for r in rs]), rs))
    return out


def _fig13_plot(results: list[dict[str, Any]], figs: Any) -> None:
    forces: list[dict[str, Any]] = []
    panels: list[dict[str, Any]] = [
        {
            "series": forces,
            "xlabel": "obstacle size m",
            "ylabel": "force (EI/L^2)",
            "title": "(a) rotation: forces at slip-off",
        }
    ]
    for k, (mu, m, rs) in enumerate(_by_mu(results, "rotation")):
        color = f"C{k}"

        def col(key: str, rs: list[dict[str, Any]] = rs) -> np.ndarray:
            return np.array([r["state_" + key] for r in rs])

        forces += [
            {"x": m, "y": col("axial_chord"), "color": color, "label": f"axial, mu={mu:g}"},
            {
                "x": m,
                "y": np.abs(col("shear_chord")),
                "fmt": "--",
                "color": color,
                "label": f"|shear|, mu={mu:g}",
            },
            {
                "x": m,
                "y": buckling_load(col("chord_length")),
                "fmt": ":",
                "color": color,
                "label": f"P_cr(|p - b|), mu={mu:g}",
            },
        ]
        ratios = [
            {
                "x": m,
                "y": np.abs([_ratio(r, "state_", axis, length) for r in rs]),
                "color": f"C{j}",
                "label": f"{axis} axis, l = {_LENGTH_NAME[length]}",
            }
            for j, (axis, length) in enumerate(READINGS)
        ]
        panels.append(
            {
                "series": ratios,
                "xlabel": "obstacle size m",
                "ylabel": "|axial| / P_cr",
                "title": f"({'bc'[k]}) rotation, mu = {mu:g}: axial at slip-off / P_cr",
                "hlines": [(1.0 - PAPER_BUCKLING_TOL, "1 +- 20%"), (1.0 + PAPER_BUCKLING_TOL, "")],
                "logy": True,
            }
        )
    pulloff = []
    for k, (mu, m, rs) in enumerate(_by_mu(results, "translation")):
        pulloff += [
            {
                "x": m,
                "y": [_ratio(r, "state_", "chord", "chord_length") for r in rs],
                "color": f"C{k}",
                "label": f"chord axial / P_cr(|p - b|), mu={mu:g}",
            },
            {
                "x": m,
                "y": [abs(r["state_shear_chord"] / r["state_axial_chord"]) for r in rs],
                "fmt": "--",
                "color": f"C{k}",
                "label": f"|shear| / axial, mu={mu:g}",
            },
        ]
    panels.append(
        {
            "series": pulloff,
            "xlabel": "obstacle size m",
            "ylabel": "ratio",
            "title": f"(d) translation never slips off: at pull-off, L_w = {PULLOFF_LENGTH:g}",
        }
    )
    figs.panel_plot(
        "fig13.png",
        panels,
        "Fig. 13: force at slip-off along the base-to-contact chord (or base tangent) vs "
        "P_cr = pi^2 EI / (4 l^2)",
        ncols=2,
    )


_FIG13_ROTATION = (
    "the instability of buckling provides a nice prediction of slip-off in the rotation mode; "
    "the buckling theory shows a prediction with a deviation of less than 20%"
)
_FIG13_TRANSLATION = (
    "the instability of buckling is not proper for the prediction of slip-off in the "
    "translation mode"
)


def _reading(reading: tuple[str, str]) -> str:
    axis = "chord" if reading[0] == "chord" else "base tangent"
    return f"({axis}, l = {_LENGTH_NAME[reading[1]]})"


@_guard("3.3.2", _FIG13_ROTATION)
def _fig13_claims(results: list[dict[str, Any]]) -> list[Claim]:
    paper = [_pick(results, "rotation", m, mu) for mu in FRICTIONS for m in RADII]
    ratio = {reading: [_ratio(r, "state_", *reading) for r in paper] for reading in READINGS}
    best = min(ratio, key=lambda k: max(abs(v - 1.0) for v in ratio[k]))
    dev = [abs(v - 1.0) for v in ratio[best]]
    others = [
        f"{_reading(k)} x{np.exp(np.mean(np.log(np.abs(ratio[k])))):.2g}"
        for k in READINGS
        if k != best
    ]
    within = [d <= PAPER_BUCKLING_TOL for d in dev]
    worst = int(np.argmax(dev))
    rows = [
        Claim(
            "3.3.2",
            _FIG13_ROTATION,
            f"axial force at slip-off / P_cr, best reading {_reading(best)}: "
            + ", ".join(f"{v:.2f}" for v in ratio[best])
            + " (m=0.1, 0.5 at mu=0, then at mu=0.2); other readings (geometric mean): "
            + ", ".join(others),
            all(within),
            f"{sum(within)} of {len(within)} paper cases within 20%, worst "
            f"{100 * dev[worst]:.0f}% (m={paper[worst]['radius']:g}, "
            f"mu={paper[worst]['mu']:g}); the paper does not say which axis and length it uses",
        )
    ]
    trans = [r for r in results if r["mode"] == "translation" and r["radius"] in RADII]
    if trans:
        fold = [_ratio(r, "state_", "chord", "chord_length") for r in paper]
        pull = [_ratio(r, "state_", "chord", "chord_length") for r in trans]
        end = [_ratio(r, "end_", "chord", "chord_length") for r in trans]
        shear = [abs(r["state_shear_chord"] / r["state_axial_chord"]) for r in trans]
        never = not any(r["scale_free_fold"] for r in trans)
        overlap = max(pull + end) >= min(fold)
        rows.append(
            Claim(
                "3.3.2",
                _FIG13_TRANSLATION,
                f"translation never slips off{'' if never else ' (except here!)'}, yet its "
                f"chord axial force reaches {min(pull):.2f}-{max(pull):.2f} P_cr(|p - b|) at "
                f"pull-off (L_w = {PULLOFF_LENGTH:g}) and {min(end):.2f}-{max(end):.2f} P_cr at "
                f"d = {SCALE_FREE_END:.0e}, inside the range where rotation folds "
                f"({min(fold):.2f}-{max(fold):.2f}); |shear| / axial = "
                f"{min(shear):.2f}-{max(shear):.2f}",
                never and overlap,
                "the buckling load does not mark translation's detachment (there is none); the "
                "shear is indeed comparable with the axial force, as the paper says",
            )
        )
    return rows


# -- the registry -----------------------------------------------------------------------------

_TRANSITION_CASES = tuple(
    Transition("rotation", m, mu, bisect=m in RADII, reference=(m, mu) == REFERENCE_CASE)
    for mu in FRICTIONS
    for m in TRANSITION_RADII
) + tuple(Transition("translation", m, mu) for mu in FRICTIONS for m in TRANSLATION_RADII)

_BRANCH_CASES = tuple(Branch(mode, m, mu) for mu in FRICTIONS for mode in MODES for m in RADII)
_TITLES = {
    "fig10": "Control at detachment vs whisker length (pull-off / slip-off)",
    "fig11": "Pull-off to slip-off transition length vs obstacle size",
    "fig13": "Axial and shear force at slip-off vs cantilever buckling",
}
_FIG10 = (_fig10_tables, _fig10_plot, _fig10_claims)
_FIG11 = (_fig11_tables, _fig11_plot, _fig11_claims)
_FIG13 = (_fig13_tables, _fig13_plot, _fig13_claims)

FIGURES = [
    Figure("fig10", _TITLES["fig10"], _BRANCH_CASES, compute_branch, *_FIG10),
    Figure("fig11", _TITLES["fig11"], _TRANSITION_CASES, compute_transition, *_FIG11),
    Figure("fig13", _TITLES["fig13"], _TRANSITION_CASES, compute_transition, *_FIG13),
]
