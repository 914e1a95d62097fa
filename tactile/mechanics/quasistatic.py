"""Quasi-static contact histories: the phase machine over a driving program.

:func:`sweep` follows a whisker from first contact through sliding, sticking, pull-off
and the tip phase until it leaves the obstacle, the program ends, or the motion is
blocked. Each phase is traced by pseudo-arclength continuation
(:mod:`tactile.mechanics.continuation`); phase changes and detachments are events located
on the branch. Energies are integrated along the traced path.

Event vocabulary (``StatePoint.event``):

``onset``, ``fold`` (slip-off), ``pull-off``, ``release`` (normal force reaches zero),
``stick`` (slip would reverse), ``slide+`` / ``slide-`` (stick reaches the friction cone),
``blocked-base`` (the obstacle reaches the whisker's base), ``base`` (the contact reaches
the base), ``lock`` (force beyond ``force_limit``: friction lock), ``wrap`` (the whisker
meets the obstacle a second time away from the contact: a two-point contact, not
modelled), ``tip-wrap`` (the whisker would cut into the disk behind its tip),
``tip-stick`` (the tip's slip would reverse), ``tip-pull`` (the force on the tip would pull:
the branch was lost, a failure), ``breakpoint``, ``end``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from tactile.errors import (
    TactileInputError,
    TactileTypeError,
    check_finite,
    check_nonnegative,
    check_positive,
    check_real,
)
from tactile.mechanics.contact import (
    POINT_RADIUS,
    Clearance,
    Loads,
    Slide,
    Stick,
    Tip,
    friction_chi,
    whisker_shape,
)
from tactile.mechanics.continuation import (
    EventFunction,
    Options,
    Point,
    correct,
    extrapolate,
    on_chord,
    trace,
)
from tactile.mechanics.drive import Drive, Translation

if TYPE_CHECKING:
    from tactile.mechanics.contact import Jacobian
    from tactile.mechanics.continuation import Vector

__all__ = [
    "ContactProblem", "StatePoint", "Detachment", "SweepResult", "sweep", "shape", "STATUS",
    "check_controls",
]  # fmt: skip

#: A contact phase: its residual over ``x = (unknowns, tau)`` and its loads.
_Phase = Slide | Stick | Tip
#: A history row: ``(state, x in its phase's layout, phase)``.
_Row = tuple["StatePoint", NDArray[np.float64], _Phase]
#: A run: ``(row index, x in the run's phase layout)`` of consecutive branch points.
_Run = list[tuple[int, NDArray[np.float64]]]

#: Termination status codes and their meaning (``SweepResult.status``).
STATUS = {
    0: "the program ran to its end or to detachment",
    1: "the motion is blocked, or meets a contact this model does not follow (see the message)",
    2: "the continuation failed to meet its tolerance",
}

#: Continuation settings used when none are given.
DEFAULT_OPTIONS = Options()

#: Load magnitude (``EI/L^2``) at or below which a slip that comes to rest is a release:
#: ten times the residual tolerance, so a load that is zero to the solver's accuracy (a
#: stick from it would have no friction cone to stay in) releases.
_UNLOADED = 10 * DEFAULT_OPTIONS.tol
#: Phase changes in a row that leave the path parameter where it was, past which the
#: sweep ends as a failure: each new phase ending at once where it starts (stick and
#: slide each giving way to the other) would otherwise alternate without end.
_STANDSTILL = 8

#: Loaded length (units of ``L``) beyond which continuation steps grow with it.
LONG_SCALE = 10.0


@dataclass(frozen=True)
class ContactProblem:
    """A uniform, straight whisker driven against one disk (nondimensional).

    Parameters
    ----------
    drive : Drive
        The driving program (also carries the obstacle radius ``m = R/L``).
    length : float
        Whisker length ``L_w / L``; must exceed 1 so that contact can happen.
    mu : float
        Coulomb friction coefficient, ``>= 0``.
    force_limit : float
        Contact force (units of ``EI/L^2``, ``> 0``) beyond which the motion is reported
        blocked by friction lock.

    Raises
    ------
    TypeError
        (:class:`tactile.errors.TactileTypeError`) if ``drive`` is not a :class:`Drive`
        or a number is not a real number (a bool, a string).
    TactileInputError
        For a value out of range.
    """

    drive: Drive
    length: float
    mu: float = 0.0
    force_limit: float = 1e6

    def __post_init__(self) -> None:
        if not isinstance(self.drive, Drive):
            raise TactileTypeError(
                f"drive: must be a Drive (Translation(radius), Rotation(radius), ...), "
                f"got {self.drive!r:.80}"
            )
        length = check_finite("length", self.length)
        if not length > 1.0:
            raise TactileInputError(
                f"length: L_w/L must be > 1 for contact to happen, got {self.length!r}"
            )
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "mu", check_nonnegative("mu", self.mu))
        object.__setattr__(self, "force_limit", check_positive("force_limit", self.force_limit))


class StatePoint(NamedTuple):
    """One state of the history.

    Attributes
    ----------
    path : float
        Monotonic path parameter ``tau``.
    control : float
        The drive's control at ``tau`` (``L`` or rad); rises and falls under reversal.
    phase : str
        ``"slide"``, ``"stick"`` or ``"tip"``.
    loads : Loads
        The physical state.
    event : str or None
        Event located at this point, if any.
    unknowns : tuple of float
        ``(P, s_c, chi_c)``: load magnitude, loaded arc length and loaded-point tangent
        from ``-F`` (see :mod:`tactile.mechanics.elastica`); enough to rebuild the shape.
    """

    path: float
    control: float
    phase: str
    loads: Loads
    event: str | None
    unknowns: tuple[float, float, float] = (0.0, 1.0, 0.0)


@dataclass(frozen=True)
class Detachment:
    """How the tangent contact ended.

    Attributes
    ----------
    kind : str
        ``"pull-off"`` (contact arc length reached ``L_w``), ``"slip-off"`` (the
        quasi-static branch folds), ``"blocked"`` or ``"none"``.
    control, contact_arc_length : float or None
        Where it happened.
    message : str or None
        Human-readable detail.
    """

    kind: str
    control: float | None = None
    contact_arc_length: float | None = None
    message: str | None = None


@dataclass(frozen=True, repr=False)
class SweepResult:
    """A quasi-static contact history and its outcome.

    Attributes
    ----------
    success : bool
        Every state meets the residual tolerance and the phase machine ended on a physical
        outcome. ``False`` means the solver stopped early; ``message`` says why.
    status : int
        Key into :data:`STATUS`.
    message : str
        Termination message.
    points : tuple of StatePoint
        The traced history, onset first.
    work, strain_energy, dissipated : ndarray, shape (n,)
        ``W``, ``U`` and ``U_f = W - U`` at each point (units of ``EI/L``); ``work`` and
        ``dissipated`` are ``None`` from a sweep with ``energies=False``.
    detachment : Detachment
        How the tangent contact ended.
    release_control : float or None
        Control at which contact is finally lost (end of the tip phase, slip-off with a
        clear path, or normal force reaching zero); ``None`` while still in contact.
    macro_friction : float or None
        Translation only: ``mu_macro = W / int |Fx| dd`` (paper Eq. 12); ``None`` without
        energies.
    nfev : int
        Residual evaluations.
    """

    success: bool
    status: int
    message: str
    points: tuple[StatePoint, ...]
    work: NDArray[np.float64] | None
    strain_energy: NDArray[np.float64]
    dissipated: NDArray[np.float64] | None
    detachment: Detachment
    release_control: float | None
    macro_friction: float | None
    nfev: int = 0

    def __repr__(self) -> str:
        return (f"SweepResult(success={self.success}, points={len(self.points)}, "
                f"detachment={self.detachment.kind!r}, release_control={self.release_control!r}, "
                f"message={self.message!r})")  # fmt: skip


class _Segment(NamedTuple):
    phase: _Phase
    points: list[Point]


def sweep(
    problem: ContactProblem,
    *,
    until: float | None = None,
    at: ArrayLike | None = None,
    options: Options = DEFAULT_OPTIONS,
    energies: bool = True,
) -> SweepResult:
    """Follow the contact from first touch until detachment, ``until`` or blocking.

    Parameters
    ----------
    problem : ContactProblem
        Whisker, obstacle, friction and drive.
    until : float, optional
        Stop when the path parameter reaches this value, finite and ``> 0`` (for the
        straight drives without reversal, the control). Ignored when the drive reverses
        (it ends at control 0).
    at : array_like, optional
        Control values to report exactly, shape (n,), finite and ``>= 0``, matched in
        order along the path (:func:`check_controls`: rising, or for a reversing drive
        rising and then falling); those the contact does not reach are left out. Without
        it the history holds every continuation point.
    options : Options
        Continuation settings.
    energies : bool
        Integrate the work (``work``, ``dissipation`` and ``macro_friction`` of the
        result). ``False`` leaves them ``None`` and skips what only they need: the drive's
        power jumps at every kink, so the work needs a state at every pose of a pose path
        (and at each one's midpoint), while the states need only the sharp corners,
        where the motion may reverse (:meth:`Drive.next_corner`), and the poses
        requested with ``at``. A scene sweep, which reports loads, uses ``False``.

    Returns
    -------
    SweepResult

    Raises
    ------
    TypeError
        (:class:`tactile.errors.TactileTypeError`) for an argument of the wrong type.
    TactileInputError
        For a bad ``until`` or ``at``.
    """
    if not isinstance(problem, ContactProblem):
        raise TactileTypeError(f"problem: must be a ContactProblem, got {problem!r:.80}")
    if not isinstance(options, Options):
        raise TactileTypeError(f"options: must be an Options, got {options!r:.80}")
    if not isinstance(energies, bool):
        raise TactileTypeError(f"energies: must be True or False, got {energies!r}")
    until = None if until is None else check_positive("until", until)
    drive = problem.drive
    tau_end = drive.path_end(until)
    targets = None if at is None else check_controls("at", at, drive.reverse_at)
    first = _first_step(drive, tau_end, targets)
    phase, x1, ok = _onset(problem, first)
    if not ok:
        empty = np.zeros(0)
        msg = f"no sliding state found at the first step (path parameter {first:g})"
        return SweepResult(False, 2, msg, (), empty, empty, empty, Detachment("none"), None, None)
    segments: list[_Segment] = []
    nfev = 0
    x = x1
    outcome = Detachment("none")
    release = None
    status, message = 0, "completed"
    still, tau_before = 0, float(x[-1])
    while True:
        events = _events(problem, phase)
        orient = np.zeros(len(x))
        orient[-1] = 1.0
        stop = _stop(drive, tau_end, float(x[-1]), energies)

        def residual(z: Vector, ph: _Phase = phase) -> Jacobian:
            return ph.residual(z, drive)

        res = trace(
            residual,
            x,
            orient,
            events,
            options,
            stop=stop,
            scale=_step_scale(problem, phase),
        )
        nfev += res.nfev
        segments.append(_Segment(phase, res.points))
        left = _left_branch(problem, phase, res.points, stop)
        if left is not None:
            status = 2
            message = (
                f"{phase.name} phase: the continuation left the branch at path "
                f"parameter {float(res.points[left].x[-1]):.10g}"
            )
            del res.points[left:]
            break
        if not res.success:
            status, message = 2, f"{phase.name} phase: {res.message}"
            break
        last = res.points[-1] = _onto_stop(res.points[-1], stop)
        ev = res.event
        tau = float(last.x[-1])
        still = still + 1 if abs(tau - tau_before) <= 1e-12 * max(1.0, abs(tau)) else 0
        tau_before = tau
        if still > _STANDSTILL:
            status = 2
            message = (
                f"{phase.name} phase: {still} phase changes in a row at path parameter "
                f"{tau:.10g}, each ending where it began ({ev} again)"
            )
            break
        loads = phase.loads(last.x, drive)
        lam = drive.control(float(last.x[-1]))[0]
        if ev == "end":
            unloaded = _released_at(phase, last, drive, options.tol)
            if unloaded is not None:
                # The load falls to zero at the program's end: the release event's root
                # is the end itself, on either side of it within the tolerance.
                res.points[-1] = last._replace(x=unloaded, event="release")
                release = lam
                if isinstance(phase, Tip):
                    message = "the tip leaves the obstacle (normal force reaches zero)"
                else:
                    outcome = Detachment(
                        "none", None, None, f"contact released as N -> 0 at control {lam:.10g}"
                    )
            break
        if ev == "breakpoint":
            new_phase, x = _after_kink(problem, phase, last.x)
            if isinstance(new_phase, Stick) and not isinstance(phase, Stick):
                # The motion reversed at the kink: the contact sticks from here on.
                res.points[-1] = last._replace(event="stick")
            phase = new_phase
            continue
        if ev == "fold":
            if isinstance(phase, Tip):
                release = lam
                message = f"the tip slips off the obstacle (fold) at control {lam:.10g}"
                break
            clear = _clears(problem, float(last.x[-1]))
            release = lam if clear else None
            outcome = Detachment(
                "slip-off",
                lam,
                loads.contact_arc_length,
                "the quasi-static branch folds (limit point)"
                + (
                    ""
                    if clear
                    else "; the undeformed whisker still meets the obstacle, so it "
                    "snaps dynamically to a state not tracked here"
                ),
            )
            break
        if ev == "pull-off":
            outcome = Detachment(
                "pull-off", lam, loads.contact_arc_length, "the contact reached the whisker's tip"
            )
            if drive.radius <= POINT_RADIUS:  # a point has no surface for the tip to follow
                release = lam
                break
            phase, x = Tip(problem.mu, problem.length), _tip_start(phase, last.x)
            continue
        if ev == "release":
            release = lam
            if isinstance(phase, Tip):
                message = "the tip leaves the obstacle (normal force reaches zero)"
            else:
                outcome = Detachment(
                    "none", None, None, f"contact released as N -> 0 at control {lam:.10g}"
                )
            break
        if ev == "stick" and math.sinh(abs(float(last.x[0]))) <= _UNLOADED:
            # The slip comes to rest as the load vanishes: the whisker leaves the
            # obstacle there (a stick with no normal force has no friction cone).
            release = lam
            outcome = Detachment(
                "none", None, None, f"contact released as N -> 0 at control {lam:.10g}"
            )
            res.points[-1] = last._replace(event="release")
            break
        if ev == "stick":  # an event of the slide phase
            phase, x = Stick(loads.slip_coordinate), _stick_start(cast(Slide, phase), last.x)
            continue
        if ev in ("slide+", "slide-"):
            mu_eff = problem.mu if ev == "slide+" else -problem.mu
            phase, x = Slide(mu_eff), np.delete(last.x, 2)
            continue
        if ev in ("blocked-base", "base", "lock"):
            why = {
                "blocked-base": "the obstacle reaches the whisker's base",
                "base": "the contact point reaches the whisker's base",
                "lock": f"the contact force exceeds {problem.force_limit:g} EI/L^2: "
                + (
                    "the obstacle pins the whisker against its base"
                    if loads.contact_arc_length < 0.5 or problem.mu == 0.0
                    else "friction lock"
                ),
            }[ev]
            outcome = Detachment("blocked", lam, loads.contact_arc_length, why)
            status, message = 1, why
            break
        if ev == "wrap":
            status, message = 1, _wrap_message(phase, last.x, drive)
            if isinstance(phase, Tip):  # the tangent contact ended in pull-off already
                outcome = Detachment(
                    outcome.kind, outcome.control, outcome.contact_arc_length, message
                )
            else:
                outcome = Detachment("blocked", lam, loads.contact_arc_length, message)
            break
        if ev == "tip-pull":
            status = 2
            message = (
                f"tip phase: the force on the tip turned to pull (N < 0) at control "
                f"{lam:.10g} without passing through zero: the continuation left the branch"
            )
            break
        if ev in ("tip-wrap", "tip-stick") and len(res.points) <= 2:
            # The tip branch is inadmissible from its first point: no quasi-static tip
            # contact exists, so the whisker springs free at pull-off (its control: the
            # tip phase's first point re-derives it from the tip's unknowns, to rounding).
            release = outcome.control
            message = (
                "no admissible tip contact after pull-off (the tip would "
                + ("cut into the obstacle" if ev == "tip-wrap" else "stick")
                + "): the whisker springs free"
            )
            break
        if ev in ("tip-wrap", "tip-stick"):
            status, message = (
                1,
                {
                    "tip-wrap": "the whisker would cut into the obstacle behind its tip",
                    "tip-stick": "the tip's slip reverses (tip stick is not modelled)",
                }[ev],
            )
            outcome = Detachment(outcome.kind, outcome.control, outcome.contact_arc_length, message)
            break
        status, message = 2, f"unexpected event {ev!r}"
        break
    return _assemble(problem, segments, targets, outcome, release, status, message, nfev, energies)


def shape(problem: ContactProblem, point: StatePoint, n: int = 65) -> NDArray[np.float64]:
    """The deformed whisker of a history state, world frame, shape ``(n or n+1, 2)``.

    Computed on request only: sweeps never build shapes themselves.
    """
    pose, _ = problem.drive.base_pose(point.path)
    P, s_c, chi = point.unknowns
    xy = whisker_shape(P, s_c, chi, pose, problem.length, n)
    if problem.drive.mirrored:
        xy[:, 1] *= -1.0
    return xy


def check_controls(name: str, at: object, reverse_at: float | None = None) -> NDArray[np.float64]:
    """Return requested controls as a float array that a sweep can match in order.

    A sweep matches each requested control at the first place along the path, after the
    previous one, where the drive's control takes that value. The control only grows,
    except under a reversal at ``reverse_at``, where it rises to ``reverse_at`` and falls
    back to 0; so the controls must be nondecreasing, or (with ``reverse_at``) at most
    ``reverse_at``, nondecreasing and then nonincreasing. Any other order would leave
    controls out silently.

    Parameters
    ----------
    name : str
        Argument name used in the message (``"at"``, ``"--at"``).
    at : array_like, shape (n,)
        The controls: finite real numbers ``>= 0``.
    reverse_at : float or None
        The drive's reversal (:attr:`Drive.reverse_at`).

    Returns
    -------
    ndarray, shape (n,)

    Raises
    ------
    TypeError
        (:class:`tactile.errors.TactileTypeError`) if ``at`` is not a sequence of real
        numbers.
    TactileInputError
        For a non-finite or negative control, or an order the path cannot match.
    """
    values = _reals(name, at)
    bad = ~np.isfinite(values) | (values < 0)
    if np.any(bad):
        raise TactileInputError(
            f"{name}: controls must be finite and >= 0, got {float(values[np.argmax(bad)])!r}"
        )
    steps = np.diff(values)
    if reverse_at is None:
        if np.any(steps < 0):
            k = int(np.argmax(steps < 0))
            raise TactileInputError(
                f"{name}: controls are matched in order along the path and the control only "
                f"grows, so they must be nondecreasing, got {float(values[k + 1])!r} after "
                f"{float(values[k])!r}"
            )
        return values
    if np.any(values > reverse_at):
        raise TactileInputError(
            f"{name}: controls beyond the reversal at {reverse_at!r} are never reached, got "
            f"{float(values[np.argmax(values > reverse_at)])!r}"
        )
    falling = np.flatnonzero(steps < 0)
    if falling.size and np.any(steps[falling[0] :] > 0):
        k = falling[0] + int(np.argmax(steps[falling[0] :] > 0))
        raise TactileInputError(
            f"{name}: controls are matched in order along the path, which rises to "
            f"{reverse_at!r} and falls back to 0, so they must rise and then fall, got "
            f"{float(values[k + 1])!r} after {float(values[k])!r}"
        )
    return values


def _reals(name: str, values: object) -> NDArray[np.float64]:
    """``values`` as a 1-D float array, or a TypeError naming ``name`` unless it is a
    1-D sequence of real numbers (no bools, strings or complex numbers)."""
    wrong = TactileTypeError(f"{name}: must be a 1-D sequence of real numbers, got {values!r:.80}")
    if isinstance(values, str | bytes) or (
        isinstance(values, list | tuple) and any(isinstance(v, bool | np.bool_) for v in values)
    ):
        raise wrong
    try:
        raw = np.asarray(values)
    except ValueError:  # a ragged nesting
        raise wrong from None
    if raw.ndim != 1 or raw.dtype.kind not in "iufO":
        raise wrong
    if raw.dtype.kind == "O":
        return np.array([check_real(f"{name}[{i}]", v) for i, v in enumerate(raw)], dtype=float)
    return raw.astype(float)


def _released_at(
    phase: _Phase, point: Point, drive: Drive, tol: float
) -> NDArray[np.float64] | None:
    """The unloaded state at ``point`` where the contact releases there, else ``None``.

    A release is located where the load ``P = sinh(x[0])`` crosses zero; where it reaches
    zero at the program's end (a reversal back to control 0 ends at the unloaded
    first-contact pose) the end point lands within the tolerance on either side of the
    root, and on the loaded side nothing fires. It releases there if the load falls along
    the branch and the state with ``P = 0`` at the same path parameter meets the residual
    tolerance. That residual is taken to first order in ``x[0]`` (the closed forms are
    ``0/0`` at ``P = 0`` itself).
    """
    if not point.t[0] < 0.0:
        return None
    r, jac = phase.residual(point.x, drive)
    z = float(point.x[0])
    if max(abs(ri - row[0] * z) for ri, row in zip(r, jac, strict=True)) > tol:
        return None
    x = np.array(point.x, dtype=float)
    x[0] = 0.0
    return x


def _first_step(drive: Drive, tau_end: float, targets: NDArray[np.float64] | None) -> float:
    """Path parameter of the first solved state: small, and not past anything requested
    (targets are controls: for a pose path, pose indices, not path parameters)."""
    first = 1e-3
    if targets is not None and np.any(targets > 0):
        first = min(first, 0.5 * drive.path_at(float(np.min(targets[targets > 0]))))
    return min(first, 0.5 * tau_end)


def _onset(problem: ContactProblem, tau: float) -> tuple[_Phase, NDArray[np.float64], bool]:
    """The sliding phase and its state at the first step, and whether it was solved.

    The contact slides outward (``T = +mu N``) unless its slip at the first step runs
    inward, as it does where the base drives the whisker along itself into an obstacle;
    then inward (``-mu``). A slide whose slip runs against its friction from its first
    point would never see its ``stick`` event (events fire on leaving the admissible
    side), and friction would push the wrong way for the whole episode. Where neither
    slide's slip agrees with its friction (the slip at rest) the outward one stands.
    """
    outward = Slide(problem.mu)
    x, ok = _onset_state(problem, tau, outward)
    if not ok or problem.mu == 0.0 or _slip_rate(outward, x, problem.drive) >= 0.0:
        return outward, x, ok
    inward = Slide(-problem.mu)
    x_in, ok_in = _onset_state(problem, tau, inward)
    if ok_in and _slip_rate(inward, x_in, problem.drive) > 0.0:
        return inward, x_in, ok_in
    return outward, x, ok


def _slip_rate(phase: Slide, x: NDArray[np.float64], drive: Drive) -> float:
    """The slip rate ``d xi / d tau`` along the slide branch at ``x``, signed by the
    phase's friction (positive where the slip agrees with it)."""
    from tactile.mechanics.continuation import tangent

    _, jac = phase.residual(x, drive)
    orient = np.zeros(len(x))
    orient[-1] = 1.0
    t = tangent(jac, orient)
    return math.copysign(1.0, phase.mu_eff) * float(phase.slip_gradient(x, drive) @ t)


def _onset_state(
    problem: ContactProblem, tau: float, phase: Slide
) -> tuple[NDArray[np.float64], bool]:
    """Solve the sliding state of ``phase`` at a small path parameter from the
    linear-beam guess.

    Returns the state and whether it meets the residual tolerance.
    """
    drive = problem.drive
    delta, _ = drive.offset(tau)
    depth = max(-float(delta[1]), 1e-300)
    normal = 3.0 * depth
    x = np.array([math.asinh(normal / abs(math.sin(phase.chi))), 1.0 + float(delta[0]), tau])
    r: Vector
    try:
        # An obstacle far beyond the scales the solver resolves (radius 1e15 L, say)
        # overflows or leaves the Jacobian singular: no onset state, not an exception.
        with np.errstate(all="ignore"):
            for _ in range(30):
                r, jac = (np.asarray(a) for a in phase.residual(x, drive))
                step = np.linalg.solve(jac[:, :2], -r)
                x[:2] += step
                x[0] = max(x[0], 1e-3 * normal)  # x[0] = asinh(P) ~ P here
                if np.max(np.abs(r)) < 1e-14 and np.max(np.abs(step)) < 1e-14 * (1 + x[0]):
                    break
            r, _ = phase.residual(x, drive)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError):
        return x, False
    return x, bool(np.isfinite(x).all() and max(map(abs, r)) <= DEFAULT_OPTIONS.tol)


def _stop(drive: Drive, tau_end: float, tau0: float, kinks: bool) -> tuple[str, float] | None:
    """Where the next trace must land: the next kink of the drive (with ``kinks=False``
    only the next corner, see :meth:`Drive.next_corner`), or the program's end."""
    nxt = drive.next_breakpoint(tau0) if kinks else drive.next_corner(tau0)
    if nxt is not None:
        return "breakpoint", nxt
    return ("end", tau_end) if math.isfinite(tau_end) else None


def _onto_stop(point: Point, stop: tuple[str, float] | None) -> Point:
    """An event located within rounding of the trace's stop is at the stop.

    Event functions jump at a kink of the drive (a slip rate changes sign as the motion
    reverses), so Brent brackets such an event at the kink and returns a point a few
    ulps to either side of it. Short of it the drive still moves the old way, and the
    next phase would start heading backwards (a stick begun there, say, sees the
    protraction instead of the retraction); past it the point's power would be the
    reversed motion's, not the left limit that ends the work's run. The state is moved
    onto the stop (a change far below tolerance).
    """
    if stop is None or not abs(stop[1] - float(point.x[-1])) <= _KINK_SNAP:
        return point
    x = np.array(point.x, dtype=float)
    x[-1] = stop[1]
    return point._replace(x=x)


#: How near a trace's stop an event counts as at it (path parameter).
_KINK_SNAP = 1e-12


def _step_scale(
    problem: ContactProblem, phase: _Phase
) -> Callable[[NDArray[np.float64]], NDArray[np.float64] | None] | None:
    """Per-coordinate scales of the continuation (:func:`trace`'s ``scale``), or ``None``.

    Far from the obstacle a long whisker's state is self-similar in its loaded length
    ``s_c`` (``P ~ 1/s_c^2``, the control of a translation ``~ s_c``), so a fixed step
    would make the number of steps grow with ``L_w`` (``L_w = 1e4`` needed more than
    ``2e5``). Beyond :data:`LONG_SCALE` the lengths ``s_c`` and a translation's control
    ``d`` are measured in units of ``s_c / LONG_SCALE``; ``z = asinh P``, ``chi_c`` and
    rotation angles keep unit scale. Below it, and for whiskers no longer than
    :data:`LONG_SCALE`, the steps are exactly the unscaled ones (``None``). In the tip
    phase ``s_c = L_w``.
    """
    if problem.length <= LONG_SCALE:
        return None
    lengthy = isinstance(problem.drive, Translation)  # its control is a length too
    if isinstance(phase, Tip):
        grow = problem.length / LONG_SCALE
        w_tip = np.array([1.0, 1.0, grow if lengthy else 1.0])
        return lambda x: w_tip
    tail = (1.0,) if isinstance(phase, Stick) else ()  # chi_c in the stick layout

    def scale(x: NDArray[np.float64]) -> NDArray[np.float64] | None:
        grow = float(x[1]) / LONG_SCALE
        if grow <= 1.0:  # unit scales: step exactly as a short whisker does
            return None
        return np.array([1.0, grow, *tail, grow if lengthy else 1.0])

    return scale


def _left_branch(
    problem: ContactProblem, phase: _Phase, points: list[Point], stop: tuple[str, float] | None
) -> int | None:
    """Index of the first traced point outside the physical domain, or None.

    A corrector that converges far from its predictor can land on a solution of the
    residual that is no contact state (a contact point beyond the tip or behind the base,
    a load past the lock limit, a path parameter past the trace's ``stop``). Such a point
    ends the sweep as a failure, never as a state or an event.
    """
    z_limit = math.asinh(problem.force_limit) + 1.0
    tol = 1e-9 * problem.length
    beyond = math.inf if stop is None else stop[1] + 1e-9 * (1.0 + abs(stop[1]))
    for k, p in enumerate(points):
        x = p.x
        if not np.all(np.isfinite(x)) or abs(float(x[0])) > z_limit or float(x[-1]) > beyond:
            return k
        if not isinstance(phase, Tip) and not -tol <= float(x[1]) <= problem.length + tol:
            return k
    return None


def _events(problem: ContactProblem, phase: _Phase) -> list[EventFunction]:
    """The event functions that apply in ``phase``."""
    drive = problem.drive
    evs: list[EventFunction] = []
    evs.append(EventFunction("fold", lambda x, t: t[-1]))
    evs.append(EventFunction("release", lambda x, t: x[0]))
    z_limit = math.asinh(problem.force_limit)
    evs.append(EventFunction("lock", lambda x, t: z_limit - abs(x[0])))
    evs.append(EventFunction("wrap", lambda x, t: _wrap_margin(phase.clearance(x, drive))))
    if isinstance(phase, Tip):
        evs.append(EventFunction("tip-wrap", lambda x, t: -phase.penetration(x, drive)))
        evs.append(EventFunction("tip-pull", lambda x, t: phase.push(x, drive)))
        if problem.mu > 0:
            evs.append(EventFunction("tip-stick", lambda x, t: _tip_slip_rate(phase, x, t, drive)))
        return evs
    r = drive.radius

    def base_gap(x: NDArray[np.float64], t: NDArray[np.float64]) -> float:
        delta, _ = drive.offset(float(x[-1]))
        return math.hypot(1.0 + delta[0], r + delta[1]) - r

    evs.append(EventFunction("blocked-base", base_gap))
    evs.append(EventFunction("base", lambda x, t: x[1]))
    evs.append(EventFunction("pull-off", lambda x, t: problem.length - x[1]))
    if isinstance(phase, Slide) and problem.mu > 0:
        sign = math.copysign(1.0, phase.mu_eff)
        # A 1-D @ 1-D product is a scalar; numpy's stubs say an array.
        evs.append(EventFunction("stick", lambda x, t: sign * (phase.slip_gradient(x, drive) @ t)))  # type: ignore[arg-type, return-value]
    if isinstance(phase, Stick):
        lo, hi = friction_chi(problem.mu), friction_chi(-problem.mu)
        evs.append(EventFunction("slide+", lambda x, t: x[2] - lo))
        evs.append(EventFunction("slide-", lambda x, t: hi - x[2]))
    return evs


def _wrap_margin(cl: Clearance) -> float:
    """The ``wrap`` event: the gap to the disk, or ``pi - |winding|`` if smaller.

    Clipped at 1: only its sign matters away from the obstacle (the gap is ``inf`` where
    certified).
    """
    return min(cl.gap, math.pi - abs(cl.winding), 1.0)


def _wrap_message(phase: _Phase, x: NDArray[np.float64], drive: Drive) -> str:
    """What ended the branch at a ``wrap`` event at ``x``: where the second touch is."""
    cl = phase.clearance(x, drive)
    at = "" if cl.arc_length is None else f" at s = {cl.arc_length:.6g}"
    if cl.gap <= math.pi - abs(cl.winding):
        how = f"meets the obstacle a second time{at}"
    elif abs(abs(cl.winding) - math.pi) < 0.1:
        how = f"wraps half round the obstacle (closest{at})"
    else:  # the winding jumps by 2 pi: it sweeps across the obstacle's centre
        how = f"sweeps across the obstacle{at}"
    s_c = phase.loads(x, drive).contact_arc_length
    return (
        f"wrap: the whisker {how}, the contact being at s = {s_c:.6g}; a second contact "
        "with the same obstacle is not modelled"
    )


def _tip_slip_rate(
    phase: Tip, x: NDArray[np.float64], t: NDArray[np.float64], drive: Drive
) -> float:
    """Outward slip of the tip along the disk: ``-d alpha_world / ds`` (finite difference)."""
    h = 1e-6
    a0 = phase.disk_angle(x, drive) + drive.base_pose(float(x[-1]))[0][2]
    xh = x + h * t
    a1 = phase.disk_angle(xh, drive) + drive.base_pose(float(xh[-1]))[0][2]
    return -(a1 - a0) / h


#: Residual tolerance of the fast landing on a requested control (near rounding).
_POLISH_TOL = 1e-14


def _between(
    phase: _Phase,
    xa: NDArray[np.float64],
    xb: NDArray[np.float64],
    tau: float,
    drive: Drive,
    guess: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], bool]:
    """The branch point at path parameter ``tau`` between traced points ``xa`` and ``xb``.

    First Newton at fixed ``tau`` from ``guess`` (default: the chord's interpolant; one
    correction in the common case); where that fails or lands off the chord,
    pseudo-arclength correction on the hyperplanes orthogonal to the chord, with Brent on
    the chord's parameter: robust next to a fold, where Newton at fixed ``tau`` is not.

    Returns
    -------
    x : ndarray
        The point (same layout as ``xa`` and ``xb``).
    ok : bool
        Whether it meets the residual tolerance and lands on ``tau`` (to 1e-10).
    """
    opts = DEFAULT_OPTIONS
    xa, xb = np.asarray(xa, dtype=float), np.asarray(xb, dtype=float)
    chord = xb - xa
    length = float(np.linalg.norm(chord))
    if length == 0.0:
        return xb, True
    unit = chord / length
    fun = lambda z: phase.residual(z, drive)  # noqa: E731
    e_tau = np.zeros(len(xa))
    e_tau[-1] = 1.0
    lo, hi = float(xa[-1]) - tau, float(xb[-1]) - tau  # the ends are on the branch already
    if lo * hi < 0.0:
        # Fast path: Newton at fixed ``tau`` from the chord's linear interpolant. Accepted
        # only if it lands where the interpolant says along the chord (the same piece of
        # branch); folds are traced points, so a chord does not straddle one.
        g = lo / (lo - hi)
        if guess is None:
            guess = xa + g * chord
        guess = np.array(guess, dtype=float)
        guess[-1] = tau
        # Converged to the rounding floor, as the slow path's final polish is (Newton is
        # quadratic there), so the state does not depend on which path found it.
        x_fast, _, _, fixed, _ = correct(fun, guess, e_tau, _POLISH_TOL, opts.max_newton)
        if fixed and abs(float(np.dot(x_fast - xa, unit)) / length - g) <= 0.1:
            return x_fast, True

    def on_branch(s: float) -> tuple[NDArray[np.float64], bool]:
        x, _, ok, _ = on_chord(fun, xa, unit, s, opts.tol, opts.max_newton)
        return x, ok

    def miss(s: float) -> float:
        if s <= 0.0 or s >= length:
            return lo if s <= 0.0 else hi
        return float(on_branch(s)[0][-1]) - tau

    if lo == 0.0 or hi == 0.0 or lo * hi > 0:
        s_root = 0.0 if abs(lo) <= abs(hi) else length
    else:
        s_root = brentq(miss, 0.0, length, xtol=1e-15 * (1.0 + length))
    x, ok = on_branch(s_root)
    # Polish at exactly ``tau`` (Newton from a point this close converges even by a fold).
    x_tau = np.array(x, dtype=float)
    x_tau[-1] = tau
    x_fixed, _, _, fixed, _ = correct(fun, x_tau, e_tau, opts.tol, opts.max_newton)
    if fixed:
        return x_fixed, True
    return x, bool(ok and abs(float(x[-1]) - tau) <= 1e-10)


def _extrapolate(points: list[NDArray[np.float64]], tau: float) -> NDArray[np.float64] | None:
    """The polynomial through the last (up to three) solved ``points`` of a branch, at
    path parameter ``tau`` (their last coordinate): a start for Newton at the next
    requested control that is a frame away, far closer than the interpolant of a chord
    spanning many frames. ``None`` with fewer than two points."""
    taus = [float(p[-1]) for p in points]
    if len(set(taus)) < max(len(taus), 2):  # too few, or a control requested twice
        return None
    return extrapolate(taus, points, tau)


def _after_kink(
    problem: ContactProblem, phase: _Phase, x: NDArray[np.float64]
) -> tuple[_Phase, NDArray[np.float64]]:
    """Choose the phase that is consistent just after a kink of the drive."""
    if not isinstance(phase, Slide) or problem.mu == 0.0:
        return phase, x
    drive = problem.drive
    after = x.copy()
    after[-1] += 1e-12
    if _slip_rate(phase, after, drive) > 0:
        return phase, x
    return Stick(phase.loads(x, drive).slip_coordinate), _stick_start(phase, x)


def _stick_start(phase: Slide, x: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([x[0], x[1], phase.chi, x[2]])


def _tip_start(phase: _Phase, x: NDArray[np.float64]) -> NDArray[np.float64]:
    chi = phase.chi if isinstance(phase, Slide) else float(x[2])
    return np.array([x[0], chi, x[-1]])


def _clears(problem: ContactProblem, tau: float) -> bool:
    """Whether the undeformed whisker at ``tau`` misses the obstacle."""
    delta, _ = problem.drive.offset(tau)
    r = problem.drive.radius
    cx, cy = 1.0 + delta[0], r + delta[1]
    nearest = min(max(cx, 0.0), problem.length)
    return math.hypot(cx - nearest, cy) > r


def _assemble(
    problem: ContactProblem,
    segments: list[_Segment],
    targets: NDArray[np.float64] | None,
    outcome: Detachment,
    release: float | None,
    status: int,
    message: str,
    nfev: int,
    energies: bool,
) -> SweepResult:
    """Turn traced segments into the history, with energies and requested samples."""
    drive = problem.drive
    # Each row: (state, x in its phase's layout, phase).
    rows: list[_Row] = [
        (StatePoint(0.0, 0.0, "slide", _ZERO_LOADS, "onset"), _ONSET_X, segments[0].phase)
    ]
    # A run is a list of (row index, x in the run's phase layout): the point shared by two
    # phases appears in both, each time in its own layout.
    runs: list[_Run] = []
    for n_seg, seg in enumerate(segments):
        run = [(0, _ONSET_X)] if n_seg == 0 else []
        for k, pt in enumerate(seg.points):
            x = np.asarray(pt.x, dtype=float)
            if k == 0 and n_seg > 0:
                run.append((len(rows) - 1, x))
                continue
            rows.append((_row(seg.phase, x, drive, pt.event), x, seg.phase))
            run.append((len(rows) - 1, x))
        runs.extend(_split_run(run, rows, drive))
    if targets is not None:
        rows, runs, keep, missed = _insert_targets(problem, rows, runs, targets)
        if missed and status == 0:
            status, message = 2, (f"could not solve the requested control {missed[0]:.10g}: the "
                                  f"history stops before it ({len(missed)} requested control(s) "
                                  "left out)")  # fmt: skip
    else:
        keep = list(range(len(rows)))
    out = [_mirror(rows[i][0]) if drive.mirrored else rows[i][0] for i in keep]
    u = np.array([r.loads.strain_energy for r in out])
    w = macro = None
    if energies:
        work = _work(drive, rows, runs)
        w = work[keep]
        if isinstance(drive, Translation) and drive.reverse_at is None and len(runs):
            taus = np.array([r[0].path for r in rows])
            fx = np.array([abs(r[0].loads.Fx) for r in rows])
            denom = float(np.trapezoid(fx, taus))
            macro = float(work[-1] / denom) if denom > 0 else None
    success = status in (0, 1)
    return SweepResult(
        success,
        status,
        message,
        tuple(out),
        w,
        u,
        None if w is None else w - u,
        outcome,
        release,
        macro,
        nfev,
    )


def _work(drive: Drive, rows: list[_Row], runs: list[_Run]) -> NDArray[np.float64]:
    """The work done by the drive up to each row, integrated run by run (error-controlled,
    see :func:`_cumulative_work`)."""
    power = np.array([_power(drive, r[0]) for r in rows])
    ends = {run[-1][0] for run in runs[:-1]}  # a run's last point takes the left limit
    smooth = [_work_run(run, rows, power, ends, drive) for run in runs if len(run) >= 2]
    first = [_interval_work(r.power, r.tau, r.xs) for r in smooth]
    tol = _WORK_RTOL * _work_scale(first)
    work = np.zeros(len(rows))
    for r, f in zip(smooth, first, strict=True):
        work[r.rows] = work[r.rows[0]] + _cumulative_work(r, f, tol, drive)
    return work


def _mirror(row: StatePoint) -> StatePoint:
    """Reflect a state of the mirrored problem back (``y -> -y``, angles negated).

    ``N``, ``T``, ``s_c``, energies and the slip coordinate are invariant.
    """
    ld = row.loads
    loads = ld._replace(
        Fy=-ld.Fy, M=-ld.M, contact_angle=-ld.contact_angle, chord=(ld.chord[0], -ld.chord[1])
    )
    return row._replace(loads=loads)


def _row(phase: _Phase, x: NDArray[np.float64], drive: Drive, event: str | None) -> StatePoint:
    """A history row for branch point ``x`` of ``phase``."""
    tau = float(x[-1])
    return StatePoint(
        tau, drive.control(tau)[0], phase.name, phase.loads(x, drive), event, _unknowns(phase, x)
    )


def _unknowns(phase: _Phase, x: NDArray[np.float64]) -> tuple[float, float, float]:
    """``(P, s_c, chi_c)`` of a branch point in any phase layout."""
    if isinstance(phase, Slide):
        return math.sinh(x[0]), float(x[1]), phase.chi
    if isinstance(phase, Stick):
        return math.sinh(x[0]), float(x[1]), float(x[2])
    return math.sinh(x[0]), phase.length, float(x[1])


_ZERO_LOADS = Loads(0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, (1.0, 0.0))


#: The unloaded state at first contact, in the first (slide) phase's layout (z, s_c, tau).
_ONSET_X = np.array([0.0, 1.0, 0.0])


def _split_run(run: _Run, rows: list[_Row], drive: Drive) -> list[_Run]:
    """Split a run where the drive has a kink; the kink point belongs to both halves."""
    out, cur = [], [run[0]]
    for item in run[1:]:
        cur.append(item)
        if drive.is_breakpoint(rows[item[0]][0].path):
            out.append(cur)
            cur = [item]
    out.append(cur)
    return out


def _power(drive: Drive, row: StatePoint, left: bool = False) -> float:
    """``dW/dtau = -F . db/dtau - M dtheta_b/dtau``: what the drive does on the whisker."""
    _, dpose = drive.base_pose(row.path, left)
    ld = row.loads
    return -(ld.Fx * dpose[0] + ld.Fy * dpose[1]) - ld.M * dpose[2]


#: Tolerance of the work quadrature: each interval's error estimate is held below this
#: times the sweep's largest ``|W|``.
_WORK_RTOL = 1e-9

#: Refinement rounds of the work quadrature (a run of fewer than five points spends one
#: on reaching five).
_WORK_ROUNDS = 4

#: Most pieces one interval is cut into per refinement round.
_WORK_CUTS = 8


def _gauss(deg: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``deg``-point Gauss-Legendre on ``[0, 1]``, exact for the product of a degree-``deg``
    polynomial and the derivative of another: the matrices that take monomial coefficients
    to values and to derivatives at the nodes, and the weights."""
    x, w = np.polynomial.legendre.leggauss(deg)
    g = 0.5 * (1.0 + x)
    powers = np.arange(deg + 1)[:, None]
    return g**powers, powers * g ** np.maximum(powers - 1, 0), 0.5 * w


#: :func:`_gauss` by degree.
_GAUSS = {deg: _gauss(deg) for deg in range(1, 5)}


class _WorkRun(NamedTuple):
    """A smooth run of branch points, ready for the work integral.

    ``rows`` are the run's history rows in order; ``xs``, ``tau`` and ``power`` hold its
    distinct points (a control requested twice repeats a row) and ``where`` maps each row
    to its point.
    """

    phase: _Phase
    rows: list[int]
    xs: NDArray[np.float64]
    tau: NDArray[np.float64]
    power: NDArray[np.float64]
    where: NDArray[np.intp]


def _work_run(
    run: _Run,
    rows: list[_Row],
    power: NDArray[np.float64],
    ends: set[int],
    drive: Drive,
) -> _WorkRun:
    """Collect a run of at least two points; at a kink (``ends``) the power's left limit."""
    idx = [i for i, _ in run]
    xs = np.array([x for _, x in run])
    pw = power[idx].copy()
    if idx[-1] in ends:
        pw[-1] = _power(drive, rows[idx[-1]][0], left=True)
    tau = np.array([rows[i][0].path for i in idx])
    distinct = np.concatenate([[True], np.linalg.norm(np.diff(xs, axis=0), axis=1) > 0.0])
    phase = rows[idx[-1]][2]
    return _WorkRun(phase, idx, xs[distinct], tau[distinct], pw[distinct], np.cumsum(distinct) - 1)


def _work_scale(first: list[tuple[NDArray[np.float64], NDArray[np.float64]]]) -> float:
    """``max |W|`` over the sweep from the runs' first-pass integrals (the runs chain)."""
    pieces = np.concatenate([np.zeros(1), *(p for p, _ in first)])
    return float(np.max(np.abs(np.cumsum(pieces))))


def _cumulative_work(
    run: _WorkRun,
    first: tuple[NDArray[np.float64], NDArray[np.float64]],
    tol: float,
    drive: Drive,
) -> NDArray[np.float64]:
    """Cumulative ``int power dtau`` along a smooth run, each interval's estimated error
    held below ``tol``.

    ``power`` and ``tau`` are smooth functions of the branch's arclength, but not of
    ``tau`` near a fold (``dP/dtau`` blows up there), so each interval is integrated in
    the chord-length parameter, folds included (:func:`_interval_work`: the mean of two
    quartic interpolations, with an error estimate). Intervals whose estimate exceeds
    ``tol`` are cut into ``k`` pieces, ``k`` from the ``h^5`` law of the estimate (at most
    :data:`_WORK_CUTS`), by branch points solved to the continuation's tolerance on the
    hyperplanes orthogonal to the interval's chord at equal fractions of it (the
    correction :func:`_between` falls back to: no search in ``tau``, robust by a fold),
    and the run is integrated again, for at most :data:`_WORK_ROUNDS` rounds. A run of
    fewer than five points has no estimate: its intervals are cut until it has five (a
    lone step between two kinks gets three interior points), unless an interval cannot
    hold ``tol`` worth of work at all.

    The added points serve the quadrature only: the history keeps its rows. A point that
    cannot be solved is left out and refinement of the run stops there, so its interval
    keeps the coarser integral (the trapezoid rule for a lone step). Where the rounds run
    out, the integral is left as it stands, its estimate above ``tol``, without a flag:
    the work is a derived quantity that no state depends on, and the tests' ``W = U`` and
    ``W - U = int mu N |d xi|`` identities are what would show such a case.

    Parameters
    ----------
    run : _WorkRun
        The run's points, their path parameters and power.
    first : tuple of ndarray
        :func:`_interval_work` of the run as given.
    tol : float
        Largest accepted error estimate per interval (units of ``EI/L``).
    drive : Drive
        The drive (for the power of added points).

    Returns
    -------
    ndarray, shape (len(run.rows),)
        The integral from the run's first row to each of its rows.
    """
    xs, tau, power = run.xs, run.tau, run.power
    node = np.arange(len(tau))  # where the run's own points sit among the refined ones
    pieces, err = first
    for _ in range(_WORK_ROUNDS):
        cuts = _cuts(err, tol)
        if np.all(cuts == 1):
            break
        xs, tau, power, at, solved = _refine(run.phase, drive, xs, tau, power, cuts)
        node = at[node]
        pieces, err = _interval_work(power, tau, xs)
        if not solved:
            break
    return np.concatenate([[0.0], np.cumsum(pieces)])[node][run.where]


def _cuts(err: NDArray[np.float64], tol: float) -> NDArray[np.intp]:
    """Pieces to cut each interval whose ``err`` exceeds ``tol`` into: enough for
    ``err / k^5 <= tol`` (at most :data:`_WORK_CUTS`), or, in a run too short for an
    estimate (fewer than four intervals), enough for five points."""
    if len(err) < 4:
        k = np.full(len(err), 4.0 if len(err) == 1 else 2.0)
    else:
        k = np.ceil(np.minimum(err / max(tol, np.finfo(float).tiny), _WORK_CUTS**5) ** 0.2)
    return np.where(err > tol, np.maximum(k, 2), 1).astype(np.intp)


def _refine(
    phase: _Phase,
    drive: Drive,
    xs: NDArray[np.float64],
    tau: NDArray[np.float64],
    power: NDArray[np.float64],
    cuts: NDArray[np.intp],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.intp], bool]:
    """Cut interval ``i`` of a run into ``cuts[i]`` pieces by solved branch points.

    Returns the new points, path parameters and power, the positions of the old points
    among the new, and whether every added point was solved (an unsolved one is left out).
    """
    fun = lambda z: phase.residual(z, drive)  # noqa: E731
    opts = DEFAULT_OPTIONS
    new_x, new_tau, new_power, at = [xs[0]], [tau[0]], [power[0]], [0]
    solved = True
    for i, k in enumerate(cuts.tolist()):
        if k > 1:
            chord = xs[i + 1] - xs[i]
            length = float(np.linalg.norm(chord))
            for j in range(1, k):
                s = j / k * length
                x, _, ok, _ = on_chord(fun, xs[i], chord / length, s, opts.tol, opts.max_newton)
                solved = solved and ok
                if ok:
                    new_x.append(x)
                    new_tau.append(float(x[-1]))
                    new_power.append(_power(drive, _row(phase, x, drive, None)))
        at.append(len(new_x))
        new_x.append(xs[i + 1])
        new_tau.append(tau[i + 1])
        new_power.append(power[i + 1])
    return np.array(new_x), np.array(new_tau), np.array(new_power), np.array(at), solved


def _interval_work(
    power: NDArray[np.float64], tau: NDArray[np.float64], xs: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``int power dtau`` over each interval of a run of distinct points, and its error.

    ``power`` and ``tau`` are interpolated in the chord-length parameter and their product
    integrated exactly. Each interval takes the mean of the quartic interpolations over
    the two five-point stencils that start one and two points before it: their leading
    error terms are mirror images and cancel. Their difference estimates the error; where
    the run's end leaves a single stencil (the two intervals at either end), the
    difference between it and the cubic over four points. A run of fewer than five points
    gets the polynomial through all of them (at most a cubic) and no estimate. The
    estimate is capped by what the interval can hold, ``max |power| |delta tau|`` at its
    ends (``tau`` is monotone between two traced points): that keeps a pair of nearly
    coincident points (a requested control next to a traced one) from being refined for
    ever, and is all that a short run has.

    Returns
    -------
    pieces, err : ndarray, shape (n - 1,)
    """
    rho = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xs, axis=0), axis=1))])
    n = len(tau)
    if n < 2:
        return np.zeros(0), np.zeros(0)
    reach = np.maximum(np.abs(power[:-1]), np.abs(power[1:])) * np.abs(np.diff(tau))
    deg = min(3, n - 1)
    cubic = _stencil_work(power, tau, rho, _stencil_starts(n, deg, 1), deg)
    if n < 5:
        return cubic, reach
    left, right = _stencil_starts(n, 4, 2), _stencil_starts(n, 4, 1)
    b = _stencil_work(power, tau, rho, right, 4)
    a = b if np.array_equal(left, right) else _stencil_work(power, tau, rho, left, 4)
    err = np.abs(np.where(left == right, b - cubic, b - a))
    return 0.5 * (a + b), np.minimum(err, reach)


def _stencil_starts(n: int, deg: int, back: int) -> NDArray[np.intp]:
    """First point of each interval's ``deg + 1``-point stencil: ``back`` points before the
    interval, shifted to fit in a run of ``n`` points."""
    return np.clip(np.arange(n - 1) - back, 0, n - 1 - deg)


def _stencil_work(
    power: NDArray[np.float64],
    tau: NDArray[np.float64],
    rho: NDArray[np.float64],
    lo: NDArray[np.intp],
    deg: int,
) -> NDArray[np.float64]:
    """Per interval, ``int p tau' drho`` of the degree-``deg`` interpolants of ``power``
    and ``tau`` in ``rho`` over the stencils starting at ``lo``."""
    sten = lo[:, None] + np.arange(deg + 1)  # (n-1, deg+1) node indices per interval
    h = np.diff(rho)
    nodes = (rho[sten] - rho[:-1, None]) / h[:, None]  # interval mapped to [0, 1]
    vander = nodes[:, :, None] ** np.arange(deg + 1)  # (n-1, deg+1, deg+1)
    coef = np.linalg.solve(vander, np.stack([power[sten], tau[sten]], axis=-1))
    value, slope, w = _GAUSS[deg]
    # power and d tau / d(normalised rho) at the Gauss points
    return ((coef[:, :, 0] @ value) * (coef[:, :, 1] @ slope)) @ w


#: Relative rounding within which a requested control counts as equal to a traced one.
_CONTROL_ROUNDING = 1e-14


def _insert_targets(
    problem: ContactProblem, rows: list[_Row], runs: list[_Run], targets: NDArray[np.float64]
) -> tuple[list[_Row], list[_Run], list[int], list[float]]:
    """Add exact states at the requested controls, matched in order along the path.

    A target that falls on a traced point (a corner of a pose path, say) reuses it; one
    between two points is solved at fixed path parameter in the phase of that interval,
    warm from its right end. Returns the new rows and runs, and the indices of the
    requested states, and the controls that could not be solved to tolerance.
    """
    drive = problem.drive
    keep_old: list[tuple[int, float | None]] = []  # (right node, tau to solve or None)
    j, before = 1, -math.inf  # the interval searched from, and the last target's tau
    for a in targets:
        while j < len(rows):
            c0, c1 = rows[j - 1][0].control, rows[j][0].control
            t0, t1 = rows[j - 1][0].path, rows[j][0].path
            # A control requested at a traced one but rounded past it (the peak of a
            # reversal given in other units, say) is that control, not beyond the path.
            slack = _CONTROL_ROUNDING * max(abs(c0), abs(c1))
            if c0 != c1 and min(c0, c1) - slack <= a <= max(c0, c1) + slack:
                tau = min(max(drive.path_in(a, t0, t1), t0), t1)
                # Not behind the previous target: after a reversal the same control
                # comes again, on the way back.
                if tau >= before - 1e-12:
                    break
            j += 1
        if j >= len(rows):
            break
        before = tau
        if abs(tau - t1) < 1e-12 or abs(tau - t0) < 1e-12:
            keep_old.append((j if abs(tau - t1) < 1e-12 else j - 1, None))
        else:
            keep_old.append((j, tau))
    # The left end of each interval in the layout of the interval's phase (from the runs).
    left = {k: xa for run in runs for (_, xa), (k, _) in zip(run, run[1:], strict=False)}
    extra: dict[int, list[_Row]] = {}
    missed: list[float] = []
    solved: list[NDArray[np.float64]] = []  # the last targets solved in phase ``current``
    current: _Phase | None = None
    for n_done, (j, solve_at) in enumerate(keep_old):
        if solve_at is not None:
            _, x_right, phase = rows[j]
            if phase is not current:
                solved, current = [], phase
            x, ok = _between(phase, left[j], x_right, solve_at, drive,
                             _extrapolate(solved, solve_at))  # fmt: skip
            if not ok:
                # No state at this control: the history stops before it (a point that
                # missed its tolerance is no state, and may be far off the branch).
                missed = [drive.control(rows[k][0].path if t is None else t)[0]
                          for k, t in keep_old[n_done:]]  # fmt: skip
                keep_old = keep_old[:n_done]
                break
            solved = [*solved[-2:], x]
            extra.setdefault(j, []).append((_row(phase, x, drive, None), x, phase))
    new_rows: list[_Row] = []
    old_to_new: dict[int, int] = {}
    inserted: dict[int, list[int]] = {}
    for i, r in enumerate(rows):
        for e in extra.get(i, []):
            inserted.setdefault(i, []).append(len(new_rows))
            new_rows.append(e)
        old_to_new[i] = len(new_rows)
        new_rows.append(r)
    keep, taken = [], dict.fromkeys(inserted, 0)
    for j, solve_at in keep_old:
        if solve_at is None:
            keep.append(old_to_new[j])
        else:
            keep.append(inserted[j][taken[j]])
            taken[j] += 1
    new_runs = []
    for run in runs:
        items = [(old_to_new[run[0][0]], run[0][1])]
        for i, x in run[1:]:
            items.extend((k, new_rows[k][1]) for k in range(old_to_new[i - 1] + 1, old_to_new[i]))
            items.append((old_to_new[i], x))
        new_runs.append(items)
    return new_rows, new_runs, keep, missed
