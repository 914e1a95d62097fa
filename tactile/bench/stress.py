"""Numerical-stability stress runs: one configuration solved, checked and classified.

A :class:`StressCase` is one configuration of the parameter box (mode, ``m = R/L``, ``mu``,
``L_w/L``, controls, an optional reversal and an optional SI scale). :func:`run_case`
solves it every way the library offers (a full sweep to detachment, a sweep reporting
requested controls, the same through the SI front end) under a wall-clock guard, checks
every returned state independently of the solver, and classifies the outcome:

``converged``
    Every solve succeeded and every state passed the checks.
``blocked``
    A solve ended on a typed blocked status (``detachment.kind == "blocked"`` or status 1)
    with a message; the states before it passed the checks.
``reported-failure``
    A solve returned ``success=False`` with a non-empty message.
``bad-state``
    A solve claimed success (or blocking) but a state fails a check, or results disagree
    (requested controls, detachment between runs, SI against nondimensional).
``nan``
    A non-finite number in any returned value.
``exception``
    A solve raised.
``hang``
    A solve exceeded the wall-clock guard.

The checks rebuild each contact from the reported loads alone (nondimensional,
``EI = 1``, ``L = 1``, disk centre ``(1, m)``; see docs/mechanics.md): the contact point
``b + chord`` lies on the disk, the whisker is tangent to it there (slide, stick),
``N >= 0`` and ``|T| <= mu N`` in the contact frame, ``N``, ``T`` and ``M`` are the
projections and moment of the reported force, and an independent DOP853 integration of
the elastica from the base with the reported ``F`` and ``M`` reaches the reported contact
point with the reported tangent and zero moment. Tiny controls must reproduce the linear
beam, ``M = -3 control`` (:data:`LINEAR_TOL`): no cancellation may eat the accuracy.
The loaded whisker must clear the disk away from the contact (sampled at a spacing of
``R/4``, at most :data:`GAP_POINTS_MAX` points per state): a returned state whose whisker
passes through the obstacle elsewhere is a bad state (the solver has to end such a branch
with a typed status, a second contact not being modelled). Point obstacles (``m = 0``)
are not checked for this.

``tactile bench stress`` runs :data:`FULL` (``--quick``: :data:`QUICK`) and prints each
outcome that is not converged and the counts table; :func:`stress_benchmark` runs any
:class:`StressConfig` (``StressConfig(500, hard=True)`` for a long run).
"""

from __future__ import annotations

import math
import re
import signal
import threading
import time
import warnings
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar, cast

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from tactile.mechanics.drive import MODES
from tactile.mechanics.quasistatic import ContactProblem, StatePoint, SweepResult, shape, sweep
from tactile.units import SIHistory, contact_history
from tactile.whisker import Whisker

__all__ = [
    "CATEGORIES",
    "StressCase",
    "Outcome",
    "Summary",
    "HARD_CASES",
    "random_cases",
    "run_case",
    "run_cases",
    "summarise",
    "check_states",
    "StressConfig",
    "FULL",
    "QUICK",
    "stress_benchmark",
    "format_report",
]

#: Outcome categories, from best to worst (a case takes the worst of its solves).
CATEGORIES = (
    "converged",
    "blocked",
    "reported-failure",
    "bad-state",
    "nan",
    "exception",
    "hang",
)

# -- the parameter box ------------------------------------------------------------------

#: Obstacle radius ``m = R/L``.
M_RANGE = (0.0, 5.0)
#: Friction coefficient.
MU_RANGE = (0.0, 2.0)
#: Whisker length ``L_w/L``, sampled log-uniformly on ``(1, 1e4]``.
LENGTH_RANGE = (1.0, 1e4)
#: Smallest control reported (``L`` or rad).
CONTROL_MIN = 1e-10
#: Bending stiffness for SI runs, N m^2 (log-uniform).
EI_RANGE = (1e-12, 1e3)
#: Base-to-contact distance ``L`` for SI runs, m (log-uniform).
L_SI_RANGE = (1e-4, 10.0)

# -- tolerances of the checks -------------------------------------------------------------

#: Contact point on the disk and tangency, units of ``L``.
GEOMETRY_TOL = 1e-9
#: ``N >= -NORMAL_TOL * max(1, |F|)``.
NORMAL_TOL = 1e-12
#: ``|T| <= mu N (1 + FRICTION_TOL) + NORMAL_TOL * max(1, |F|)``.
FRICTION_TOL = 1e-9
#: ``N``, ``T`` and ``M`` against the projections and moment of ``F``, relative to the
#: state's force (``|F|``) and moment (``|F| |chord|``) scales, so tiny loads are held
#: to the same relative accuracy.
LOADS_TOL = 1e-9
#: The integrated elastica against the reported contact, per unit of loaded length:
#: ``GEOMETRY_TOL * (1 + s_c)`` (the integration error grows with the length).
SHOOT_TOL = GEOMETRY_TOL
#: SI results against the nondimensional ones scaled (relative).
SI_TOL = 1e-10
#: Work: the quadrature's error control, relative to the sweep's largest ``|W|``
#: (:func:`tactile.mechanics.quasistatic.sweep`; docs/mechanics.md, "Energies").
WORK_QUADRATURE = 1e-9
#: Controls on the way back from a reversal, relative to the end control: a few ulps of
#: the path parameter they are computed from (their states' values scale with them).
RETURN_ROUNDING = 1e-15
#: Linear small-deflection moment ``M = -3 control`` at tiny controls (relative).
LINEAR_TOL = 1e-6
#: Controls up to which the linear-beam check applies.
LINEAR_MAX_CONTROL = 1e-8
#: SI states this close (relative) to the end of contact are not compared: at a fold the
#: ulp changes of the SI round trip are amplified by ``1/sqrt(distance to the fold)``.
SI_FOLD_GAP = 1e-4
#: States checked by integrating the elastica, per full sweep (all states of an ``at``
#: sweep are integrated).
SHOOT_SAMPLES = 10
#: Depth (units of ``L``) beyond which the loaded whisker counts as crossing the disk.
CROSSING_TOL = 1e-6
#: Points per state on the loaded whisker for the clearance check: at least
#: ``GAP_POINTS``, else spaced ``R/4``, at most ``GAP_POINTS_MAX``.
GAP_POINTS = 65
GAP_POINTS_MAX = 513
#: Default wall-clock guard per solve, seconds.
TIMEOUT = 20.0


@dataclass(frozen=True)
class StressCase:
    """One configuration of the stress run (nondimensional unless stated).

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode.
    m : float
        Obstacle radius ``R/L``.
    mu : float
        Friction coefficient.
    length : float
        Whisker length ``L_w/L``.
    controls : tuple of float
        Controls to report exactly (``L`` or rad), absolute.
    fractions : tuple of float
        Controls to report given as fractions of the end control (the detachment control
        of the full sweep, or the last control it reached): ``1 - 1e-6`` is just before the
        fold or pull-off, ``1 + 1e-6`` just past it.
    n_log : int
        Log-spaced controls from :data:`CONTROL_MIN` to ``(1 - 1e-4)`` times the end control.
    reverse_fraction : float or None
        Reverse the drive at this fraction of the end control (then retract to 0).
    si : (float, float) or None
        ``(EI in N m^2, L in m)``: also run the SI front end and compare.
    name : str
        Label of a named case (empty for random ones).
    """

    mode: str
    m: float
    mu: float
    length: float
    controls: tuple[float, ...] = ()
    fractions: tuple[float, ...] = ()
    n_log: int = 6
    reverse_fraction: float | None = None
    si: tuple[float, float] | None = None
    name: str = ""

    def label(self) -> str:
        """Short identifier: the name, or the parameters."""
        core = f"{self.mode[:3]}-m{self.m:.4g}-mu{self.mu:.4g}-L{self.length:.4g}"
        if self.reverse_fraction is not None:
            core += f"-rev{self.reverse_fraction:.3g}"
        if self.si is not None:
            core += f"-EI{self.si[0]:.2g}-Lsi{self.si[1]:.2g}"
        return self.name or core

    def reproduction(self) -> str:
        """Python expression that builds the problem of the full sweep."""
        drive = {"translation": "Translation", "rotation": "Rotation"}[self.mode]
        return f"ContactProblem({drive}({self.m!r}), {self.length!r}, {self.mu!r})"


@dataclass(frozen=True)
class Outcome:
    """How one :class:`StressCase` went.

    Attributes
    ----------
    case : StressCase
        The configuration.
    category : str
        One of :data:`CATEGORIES`.
    message : str
        Why (the solver's message for typed outcomes, the failed check otherwise); for
        ``converged``, how the full sweep ended.
    solves : int
        Solves attempted.
    states : int
        States checked.
    elapsed : float
        Wall-clock seconds.
    detachment : str or None
        ``detachment.kind`` of the full sweep, when it returned.
    max_abs_angle : float
        Largest ``|contact_angle|`` met (world frame, radians): above ``pi/2`` the contact
        tangent passed through the vertical.
    max_force : float
        Largest ``|F|`` met (``EI/L^2``).
    min_gap : float
        Smallest clearance between the loaded whisker and the disk over the checked
        states (units of ``L``; ``inf`` for a point obstacle). Below
        ``-CROSSING_TOL`` the whisker passes through the obstacle: a bad state.
    warnings : tuple of str
        Distinct warnings raised while solving.
    """

    case: StressCase
    category: str
    message: str
    solves: int = 0
    states: int = 0
    elapsed: float = 0.0
    detachment: str | None = None
    max_abs_angle: float = 0.0
    max_force: float = 0.0
    min_gap: float = math.inf
    warnings: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """Converged, or a typed failure (blocked or reported)."""
        return self.category in ("converged", "blocked", "reported-failure")

    @property
    def crosses(self) -> bool:
        """Whether a checked state has the whisker passing through the obstacle."""
        return self.min_gap < -CROSSING_TOL


@dataclass(frozen=True)
class Summary:
    """Counts of a stress run.

    Attributes
    ----------
    total : int
        Configurations tried: each outcome summarised counts once, whatever its
        category.
    counts : tuple of (str, int)
        Per category, in the order of :data:`CATEGORIES`.
    reasons : tuple of (str, str, int)
        ``(category, reason, count)``: messages with numbers blanked, most common first.
    elapsed : float
        Total wall-clock seconds.
    crossing : int
        Configurations with a checked state whose whisker passes through the obstacle
        (:attr:`Outcome.crosses`; each is also a bad state).
    """

    total: int
    counts: tuple[tuple[str, int], ...]
    reasons: tuple[tuple[str, str, int], ...]
    elapsed: float = 0.0
    crossing: int = 0

    def count(self, category: str) -> int:
        """Configurations in ``category``."""
        return dict(self.counts).get(category, 0)

    def table(self) -> str:
        """Markdown table: configurations tried, then each category and its reasons."""
        lines = ["| outcome | configurations |", "|---|---:|", f"| tried | {self.total} |"]
        for cat, n in self.counts:
            lines.append(f"| **{cat}** | {n} |")
            for c, why, k in self.reasons:
                if c == cat:
                    lines.append(f"| &nbsp;&nbsp;{why} | {k} |")
        lines.append(f"| whisker passes through the obstacle (bad states) | {self.crossing} |")
        lines.append(f"\n{self.total} configurations in {self.elapsed:.1f} s")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


# -- cases ------------------------------------------------------------------------------------


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(10.0 ** rng.uniform(math.log10(lo), math.log10(hi)))


def random_cases(n: int, seed: int) -> list[StressCase]:
    """``n`` seeded configurations spread over the whole parameter box.

    ``m`` and ``mu`` are uniform (each exactly 0 one time in ten), ``L_w/L``
    log-uniform on ``(1, 1e4]``; every case reports log-spaced controls from
    :data:`CONTROL_MIN` and a few random fractions of the end control (half of them also
    ``1 - 1e-6``, just before detachment); a quarter reverse; three in ten also run in SI
    units with log-uniform ``EI`` and ``L``.

    Parameters
    ----------
    n : int
        Number of cases.
    seed : int
        Seed of :func:`numpy.random.default_rng`.

    Returns
    -------
    list of StressCase
    """
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        mode = ("translation", "rotation")[int(rng.integers(2))]
        m = 0.0 if rng.random() < 0.1 else float(rng.uniform(*M_RANGE))
        mu = 0.0 if rng.random() < 0.1 else float(rng.uniform(*MU_RANGE))
        length = max(_log_uniform(rng, *LENGTH_RANGE), math.nextafter(1.0, 2.0))
        fractions = tuple(float(f) for f in rng.uniform(0.0, 1.0, int(rng.integers(1, 4))))
        if rng.random() < 0.5:
            fractions += (1.0 - 1e-6,)
        reverse = float(rng.uniform(0.05, 0.95)) if rng.random() < 0.25 else None
        si = None
        if rng.random() < 0.3:
            si = (_log_uniform(rng, *EI_RANGE), _log_uniform(rng, *L_SI_RANGE))
        out.append(StressCase(mode, m, mu, length, (), fractions, 6, reverse, si))
    return out


def _named(name: str, mode: str, m: float, mu: float, length: float, **kw: Any) -> StressCase:
    return StressCase(mode, m, mu, length, name=name, **kw)


#: Hard cases by name: each names the difficulty it exercises.
HARD_CASES: dict[str, StressCase] = {
    c.name: c
    for c in (
        # near-fold states: just before the slip-off fold, and just past it (dropped)
        _named("near-fold-rotation", "rotation", 0.3, 0.2, 3.0, fractions=(1 - 1e-6, 1 + 1e-6)),
        _named("near-fold-rotation-mu0", "rotation", 0.1, 0.0, 3.0, fractions=(1 - 1e-6,)),
        _named("near-fold-big-disk", "rotation", 4.0, 0.5, 300.0, fractions=(1 - 1e-6,)),
        _named("past-fold-rotation", "rotation", 0.1, 0.2, 3.0, fractions=(1 + 1e-6,)),
        # contact at the tip: at pull-off, and into the tip phase up to its own fold
        _named(
            "tip-at-pull-off", "translation", 0.3, 0.2, 3.0, fractions=(1 - 1e-6, 1.0, 1 + 1e-6)
        ),
        _named("tip-fold-translation", "translation", 0.5, 0.2, 3.0, fractions=(1.0, 1.02)),
        _named("tip-inadmissible-at-pull-off", "rotation", 2.0, 2.0, 3.0),
        # the contact tangent passes through the vertical (|contact_angle| > pi/2)
        _named("tangent-through-vertical", "translation", 0.5, 0.0, 3.0, n_log=12),
        _named("tangent-through-vertical-mu", "translation", 0.5, 0.2, 3.0, n_log=12),
        # tiny loads: relative accuracy against the linear beam
        _named("tiny-loads-translation", "translation", 0.0, 0.0, 3.0, controls=(1e-10, 1e-8)),
        _named("tiny-loads-rotation", "rotation", 0.0, 0.0, 3.0, controls=(1e-10, 1e-8)),
        _named("tiny-loads-friction", "translation", 0.0, 2.0, 3.0, controls=(1e-10, 1e-8)),
        _named("tiny-loads-big-disk", "rotation", 5.0, 2.0, 3.0, controls=(1e-10, 1e-8)),
        # huge friction
        _named("huge-friction-translation", "translation", 0.5, 2.0, 3.0),
        _named("huge-friction-rotation", "rotation", 1.0, 2.0, 3.0),
        _named("huge-friction-winds-round-disk", "rotation", 0.2, 1.06, 68.8),
        _named("huge-friction-winds-round-point", "rotation", 0.0, 1.149, 37.74),
        # the whisker comes round to the obstacle a second time (wrap), or would pass
        # through it (a successful slip-off did, 0.54 L deep, before the wrap check)
        _named(
            "wrap-big-disk",
            "rotation",
            4.185235158600019,
            1.7769797738230004,
            335.7113844545133,
            fractions=(1 - 1e-6,),
        ),
        _named("wrap-small-disk", "rotation", 0.02, 1.5, 30.0),
        _named("wrap-after-reversal", "translation", 0.5882, 1.631, 7.384, reverse_fraction=0.746),
        # the obstacle reaches the base
        _named("obstacle-at-base-m2", "translation", 2.0, 0.2, 3.0),
        _named("obstacle-at-base-m5", "translation", 5.0, 0.5, 3.0),
        # very long whiskers
        _named("long-whisker-1e3", "translation", 0.0, 0.0, 1e3),
        _named("long-whisker-1e4", "translation", 0.1, 0.2, 1e4),
        _named("long-whisker-rotation-1e4", "rotation", 0.1, 0.2, 1e4),
        _named("long-whisker-tip-phase", "rotation", 4.86, 1.06, 2316.0),
        # reversal
        _named("reversal-mu2-rotation", "rotation", 0.1, 2.0, 3.0, reverse_fraction=0.5),
        _named("reversal-mu2-translation", "translation", 0.3, 2.0, 3.0, reverse_fraction=0.5),
        _named("reversal-mu0-translation", "translation", 0.0, 0.0, 3.0, reverse_fraction=0.1),
        _named("reversal-point-obstacle", "translation", 0.0, 0.2, 3.0, reverse_fraction=0.2098),
        # SI extremes
        _named("si-soft-small", "rotation", 0.1, 0.2, 3.0, si=(1e-12, 1e-4)),
        _named("si-stiff-large", "translation", 0.5, 0.2, 3.0, si=(1e3, 10.0)),
        _named("si-soft-large", "translation", 0.2, 1.0, 20.0, si=(1e-12, 10.0)),
        _named("si-stiff-small", "rotation", 1.0, 0.5, 1.5, si=(1e3, 1e-4)),
    )
}


# -- the wall-clock guard ------------------------------------------------------------------

T = TypeVar("T")


class _Stop(BaseException):
    """Ends a case early (not an ``Exception``, so no ``except Exception`` in the library
    can swallow it)."""


class _Hang(_Stop):
    """Raised by the alarm inside a solve that outran its guard."""


def _guarded(fn: Callable[[], T], timeout: float) -> T:
    """Call ``fn()``; raise :class:`_Hang` if it runs longer than ``timeout`` seconds.

    In the main thread a ``SIGALRM`` timer interrupts the solve itself; elsewhere the solve
    runs in a daemon thread that is abandoned (left to finish) on timeout.
    """
    if threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):

        def alarm(signum: int, frame: object) -> None:
            raise _Hang

        previous = signal.signal(signal.SIGALRM, alarm)
        signal.setitimer(signal.ITIMER_REAL, timeout)
        try:
            return fn()
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, previous)
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - re-raised in the caller's thread
            box["error"] = exc

    worker = threading.Thread(target=work, daemon=True)
    worker.start()
    worker.join(timeout)
    if worker.is_alive():
        raise _Hang
    if "error" in box:
        raise box["error"]
    value: T = box["value"]
    return value


# -- independent checks -------------------------------------------------------------------------


def _finite(*values: object) -> bool:
    for v in values:
        if v is None:
            continue
        if not np.all(np.isfinite(np.asarray(v, dtype=float))):
            return False
    return True


def _base(mode: str, control: float) -> tuple[float, float, float]:
    """Base pose ``(x_b, y_b, theta_b)`` of the straight drives at ``control``."""
    return (0.0, control, 0.0) if mode == "translation" else (0.0, 0.0, control)


def _shoot(
    fx: float, fy: float, moment: float, base: tuple[float, float, float], s_c: float
) -> NDArray[np.float64]:
    """Integrate ``theta'' = Fx sin(theta) - Fy cos(theta)`` from the clamp to ``s_c``.

    Returns ``(theta, theta', x, y)`` at ``s_c`` (DOP853, ``rtol = 1e-12``).
    """

    def rhs(s: float, y: NDArray[np.float64]) -> list[float]:
        th = y[0]
        c, s_ = math.cos(th), math.sin(th)
        return [y[1], fx * s_ - fy * c, c, s_]

    sol = solve_ivp(
        rhs,
        (0.0, s_c),
        [base[2], moment, base[0], base[1]],
        method="DOP853",
        rtol=1e-12,
        atol=1e-13,
    )
    return np.asarray(sol.y[:, -1], dtype=float)


def check_states(
    mode: str,
    m: float,
    mu: float,
    length: float,
    points: Sequence[StatePoint],
    shoot: Sequence[int] = (),
) -> list[str]:
    """Independent checks of reported states; the failures found (empty when all pass).

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode (gives the base pose from the control).
    m, mu, length : float
        Obstacle radius, friction coefficient and whisker length (nondimensional).
    points : sequence of StatePoint
        The states (the onset row, with zero load, is skipped).
    shoot : sequence of int
        Indices of ``points`` also checked by integrating the elastica from the base.

    Returns
    -------
    list of str
        One line per failed check, naming the state and the numbers.
    """
    bad: list[str] = []
    for i, p in enumerate(points):
        ld = p.loads
        if p.event == "onset" and p.control == 0.0:
            continue
        where = f"state {i} ({p.phase}, control={p.control!r})"
        xb, yb, tb = _base(mode, p.control)
        px, py = xb + ld.chord[0], yb + ld.chord[1]
        fx, fy = ld.Fx, ld.Fy
        force = math.hypot(fx, fy)
        th = ld.contact_angle
        ox, oy = px - 1.0, py - m  # contact point from the disk centre
        gap = math.hypot(ox, oy) - m
        if abs(gap) > GEOMETRY_TOL:
            bad.append(f"{where}: contact point off the disk by {gap:.3e}")
        if p.phase == "tip":
            if abs(ld.contact_arc_length - length) > GEOMETRY_TOL * length:
                bad.append(f"{where}: tip contact at s_c={ld.contact_arc_length!r} != L_w")
            r = math.hypot(ox, oy)
            nx, ny = (ox / r, oy / r) if r > 0 else (math.sin(th), -math.cos(th))
            cut = math.cos(th) * nx + math.sin(th) * ny
            if cut > GEOMETRY_TOL:
                bad.append(f"{where}: the tip cuts into the disk (t . n = {cut:.3e})")
        else:
            # Tangent contact: centre = contact point + R * left normal of the tangent.
            tx, ty = -ox + m * math.sin(th), -oy - m * math.cos(th)
            miss = math.hypot(tx, ty)
            if miss > GEOMETRY_TOL:
                bad.append(f"{where}: not tangent to the disk (centre off by {miss:.3e})")
            nx, ny = math.sin(th), -math.cos(th)
        normal = fx * nx + fy * ny
        friction = -fx * ny + fy * nx
        f_scale = max(1.0, force)
        if abs(normal - ld.normal_force) > LOADS_TOL * force:
            bad.append(f"{where}: N={ld.normal_force!r} but F . n = {normal!r}")
        if abs(friction - ld.friction_force) > LOADS_TOL * force:
            bad.append(f"{where}: T={ld.friction_force!r} but F . t = {friction!r}")
        arm = math.hypot(*ld.chord)
        moment = ld.chord[0] * fy - ld.chord[1] * fx
        if abs(moment - ld.M) > LOADS_TOL * force * arm:
            bad.append(f"{where}: M={ld.M!r} but chord x F = {moment!r}")
        if ld.normal_force < -NORMAL_TOL * f_scale:
            bad.append(f"{where}: negative normal force N={ld.normal_force!r}")
        cone = mu * max(ld.normal_force, 0.0) * (1.0 + FRICTION_TOL) + NORMAL_TOL * f_scale
        if abs(ld.friction_force) > cone:
            bad.append(
                f"{where}: |T|={abs(ld.friction_force)!r} outside the friction cone "
                f"mu N={mu * ld.normal_force!r}"
            )
        if i in shoot and force > 0.0 and ld.contact_arc_length > 0.0:
            bad.extend(_shoot_check(where, ld, (xb, yb, tb), px, py, force))
    return bad


def _shoot_check(
    where: str, ld: Any, base: tuple[float, float, float], px: float, py: float, force: float
) -> list[str]:
    """The elastica integrated from the clamp with the reported ``F``, ``M`` reaches the
    reported contact point with the reported tangent and zero moment."""
    s_c = float(ld.contact_arc_length)
    th, kappa, x, y = _shoot(ld.Fx, ld.Fy, ld.M, base, s_c)
    tol = SHOOT_TOL * (1.0 + s_c)
    out = []
    miss = math.hypot(x - px, y - py)
    if miss > tol:
        out.append(f"{where}: the integrated elastica misses the contact point by {miss:.3e}")
    if abs(th - ld.contact_angle) > tol:
        out.append(f"{where}: integrated tangent {th!r} != contact_angle {ld.contact_angle!r}")
    if abs(kappa) > tol * max(1.0, math.sqrt(force)):
        out.append(f"{where}: moment at the contact {kappa:.3e} != 0")
    return out


# -- one case ------------------------------------------------------------------------------------


@dataclass
class _Run:
    """Mutable record of a case while it runs."""

    case: StressCase
    timeout: float
    category: str = "converged"
    messages: list[str] = field(default_factory=list)
    solves: int = 0
    states: int = 0
    max_abs_angle: float = 0.0
    max_force: float = 0.0
    min_gap: float = math.inf
    detachment: str | None = None

    def note(self, category: str, message: str) -> None:
        if CATEGORIES.index(category) > CATEGORIES.index(self.category):
            self.category, self.messages = category, [message]
        elif category == self.category and category != "converged":
            self.messages.append(message)

    def solve(self, label: str, fn: Callable[[], T]) -> T:
        self.solves += 1
        try:
            return _guarded(fn, self.timeout)
        except _Hang:
            self.note("hang", f"{label}: no result within {self.timeout:g} s")
            raise _Stop from None
        except Exception as exc:
            self.note("exception", f"{label}: {type(exc).__name__}: {exc}")
            raise _Stop from exc

    def judge(self, label: str, res: SweepResult, problem: ContactProblem, shoot_all: bool) -> bool:
        """Classify a sweep result; return whether its states may be used further."""
        c = self.case
        pts = res.points
        if not _finite(
            *[(*p.loads[:9], *p.loads.chord, *p.unknowns, p.control, p.path) for p in pts],
            res.work,
            res.strain_energy,
            res.dissipated,
            res.detachment.control,
            res.release_control,
            res.macro_friction,
        ):
            self.note("nan", f"{label}: non-finite value in the result ({res.message})")
            return False
        for p in pts:
            self.max_abs_angle = max(self.max_abs_angle, abs(p.loads.contact_angle))
            self.max_force = max(self.max_force, math.hypot(p.loads.Fx, p.loads.Fy))
        if not res.success:
            if res.message:
                self.note("reported-failure", f"{label}: {res.message}")
            else:
                self.note("bad-state", f"{label}: success=False with an empty message")
            return False
        blocked = res.detachment.kind == "blocked" or res.status == 1
        if blocked and not (res.detachment.message or res.message):
            self.note("bad-state", f"{label}: blocked without a message")
        shoot = range(len(pts)) if shoot_all else _sample(pts)
        self.states += len(pts)
        bad = check_states(c.mode, problem.drive.radius, c.mu, c.length, pts, shoot)
        if bad:
            more = f" (+{len(bad) - 1} more)" if len(bad) > 1 else ""
            self.note("bad-state", f"{label}: {bad[0]}{more}")
            return False
        if c.m > 0.0:
            gap, where = _clearance(problem, pts)
            self.min_gap = min(self.min_gap, gap)
            if gap < -CROSSING_TOL:
                p = pts[where]
                self.note(
                    "bad-state",
                    f"{label}: state {where} ({p.phase}, control={p.control!r}): the whisker "
                    f"passes through the obstacle (depth {-gap:.3e})",
                )
                return False
        if blocked:
            self.note("blocked", f"{label}: {res.detachment.message or res.message}")
        return True


def _clearance(problem: ContactProblem, points: Sequence[StatePoint]) -> tuple[float, int]:
    """Smallest distance from the loaded part of the whisker to the disk, minus ``R``, and
    the index of the state where it occurs (-1 if none is checked)."""
    r = problem.drive.radius
    gap, where = math.inf, -1
    for i, p in enumerate(points):
        if p.event == "onset" and p.control == 0.0:
            continue
        n = int(min(GAP_POINTS_MAX, max(GAP_POINTS, 4.0 * p.loads.contact_arc_length / r)))
        xy = shape(problem, p, n)[:n]
        g = float(np.min(np.hypot(xy[:, 0] - 1.0, xy[:, 1] - r))) - r
        if g < gap:
            gap, where = g, i
    return gap, where


def _sample(points: Sequence[StatePoint]) -> list[int]:
    """Indices to integrate: the events, the last state, and evenly spaced ones."""
    n = len(points)
    picks = {i for i, p in enumerate(points) if p.event not in (None, "onset")}
    picks.update(int(i) for i in np.linspace(1, n - 1, min(SHOOT_SAMPLES, n)).round())
    return sorted(i for i in picks if 0 < i < n)


def _end_control(res: SweepResult) -> float | None:
    """Control at which the tangent contact ended, or the last one reached."""
    if res.detachment.control is not None:
        return float(res.detachment.control)
    controls = [p.control for p in res.points]
    top = max(controls) if controls else 0.0
    return top if top > 0 else None


def _targets(case: StressCase, end: float) -> list[float]:
    """The monotonic requested controls of a case, ascending, without repeats."""
    values = list(case.controls) + [f * end for f in case.fractions]
    if case.n_log > 0 and end * (1 - 1e-4) > CONTROL_MIN:
        values += list(np.geomspace(CONTROL_MIN, end * (1 - 1e-4), case.n_log))
    return sorted({float(v) for v in values if v > 0})


def run_case(case: StressCase, timeout: float = TIMEOUT) -> Outcome:
    """Solve one configuration every way, check every state, classify the outcome.

    Solves, each under a wall-clock guard of ``timeout`` seconds: the full sweep to
    detachment; with ``reverse_fraction``, the reversed full sweep, which must not detach
    before its reversal (the monotonic sweep does not); a sweep reporting the
    requested controls (``at``), whose states must come back at exactly those controls,
    dropping only values past the end of contact, and whose detachment must match the full
    sweep's; with ``si``, :func:`tactile.units.contact_history` at the same controls,
    whose results must equal the nondimensional ones scaled (:data:`SI_TOL`).

    Parameters
    ----------
    case : StressCase
        The configuration.
    timeout : float
        Seconds allowed per solve before it counts as a hang.

    Returns
    -------
    Outcome
    """
    run = _Run(case, timeout)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            _run(run)
        except _Stop:
            pass
    text = "; ".join(run.messages) if run.messages else f"detachment: {run.detachment}"
    return Outcome(
        case,
        run.category,
        text,
        run.solves,
        run.states,
        time.perf_counter() - t0,
        run.detachment,
        run.max_abs_angle,
        run.max_force,
        run.min_gap,
        tuple(sorted({f"{w.category.__name__}: {w.message}" for w in caught})),
    )


def _run(run: _Run) -> None:
    """The solves of :func:`run_case`."""
    c = run.case
    problem = ContactProblem(MODES[c.mode](c.m), c.length, c.mu)
    full = run.solve("full sweep", lambda: sweep(problem))
    run.detachment = full.detachment.kind
    good = run.judge("full sweep", full, problem, shoot_all=False)
    end = _end_control(full)
    if end is None:
        return
    targets = _targets(c, end)
    reverse_at = None
    if c.reverse_fraction is not None:
        reverse_at = c.reverse_fraction * end
        rev = ContactProblem(MODES[c.mode](c.m, reverse_at=reverse_at), c.length, c.mu)
        res = run.solve("reversed sweep", lambda: sweep(rev))
        if run.judge("reversed sweep", res, rev, shoot_all=False):
            _check_before_reversal(run, res, reverse_at)
        up = [t for t in targets if t < reverse_at]
        targets = up + [reverse_at] + up[::-1]
        problem = rev
    at = np.array(targets)
    res = run.solve("at sweep", lambda: sweep(problem, at=at))
    if run.judge("at sweep", res, problem, shoot_all=True):
        _check_requested(run, res, at, reverse_at is not None)
        if good and reverse_at is None:
            _check_same_detachment(run, full, res)
        _check_linear(run, res)
    if c.si is not None:
        EI, L = c.si
        unit = L if c.mode == "translation" else 1.0
        si = run.solve(
            "SI front end",
            lambda: contact_history(
                c.mode,
                Whisker(c.length * L, EI),
                contact_distance=L,
                obstacle_radius=c.m * L,
                mu=c.mu,
                at=at * unit,
                reverse_at=None if reverse_at is None else reverse_at * unit,
            ),
        )
        _check_si(run, si, res, EI, L, unit, end)


def _check_requested(run: _Run, res: SweepResult, at: NDArray[np.float64], rev: bool) -> None:
    """States come back at the requested controls, in order; only values past the end of
    contact may be dropped."""
    for i, p in enumerate(res.points):
        if abs(p.control - at[i]) > 1e-12 * max(1.0, abs(at[i])):
            run.note("bad-state", f"at sweep: state {i} at control {p.control!r} != {at[i]!r}")
            return
    n = len(res.points)
    if n < len(at) and not rev:
        end = res.release_control
        if end is None:
            end = res.detachment.control
        if end is not None and at[n] < end * (1 - 1e-9):
            run.note(
                "bad-state",
                f"at sweep: control {at[n]!r} dropped before the end of contact {end!r}",
            )


#: Events that end the tangent contact (or the motion).
_DETACHING = ("fold", "pull-off", "release", "lock", "blocked-base", "base")


def _check_before_reversal(run: _Run, res: SweepResult, reverse_at: float) -> None:
    """Up to the reversal the drive is the monotonic one, which does not detach before
    its end control (``reverse_at`` is a fraction of it): nothing may detach there."""
    for i, p in enumerate(res.points):
        if p.event in _DETACHING and p.path <= reverse_at * (1 + 1e-12):
            run.note(
                "bad-state",
                f"reversed sweep: {p.event} at control {p.control!r} (state {i}), at or before "
                f"the reversal at {reverse_at!r}, where the monotonic sweep does not detach",
            )
            return


def _check_same_detachment(run: _Run, full: SweepResult, res: SweepResult) -> None:
    """The detachment must not depend on the controls requested."""
    a, b = full.detachment, res.detachment
    same = a.kind == b.kind and (
        a.control == b.control
        or (
            a.control is not None
            and b.control is not None
            and abs(a.control - b.control) <= 1e-8 * max(1.0, abs(a.control))
        )
    )
    if not same:
        run.note(
            "bad-state",
            f"detachment depends on the requested controls: {a.kind} at {a.control!r} "
            f"(full sweep) vs {b.kind} at {b.control!r} (at sweep)",
        )


def _check_linear(run: _Run, res: SweepResult) -> None:
    """Tiny control on the way in: the linear cantilever loaded at ``s = 1``,
    ``M = -3 control``.

    Exact in the limit for a point obstacle; for ``m > 0`` and friction the corrections are
    ``O((1 + m)(1 + mu) control)``, below ``1e-7`` at the largest control checked.
    """
    for p in res.points:
        # Only on the way in: after a reversal friction can hold the whisker loaded.
        if 0.0 < p.control <= LINEAR_MAX_CONTROL and p.path == p.control:
            ref = -3.0 * p.control
            if abs(p.loads.M - ref) > LINEAR_TOL * abs(ref):
                run.note(
                    "bad-state",
                    f"at sweep: tiny control {p.control!r}: M={p.loads.M!r}, linear beam {ref!r}",
                )


def _check_si(
    run: _Run,
    si: SIHistory,
    nd: SweepResult,
    EI: float,
    L: float,
    unit: float,
    end: float,
) -> None:
    """SI results equal the nondimensional ones scaled (relative to the state's scales)."""
    label = f"SI front end (EI={EI:.3g}, L={L:.3g})"
    values = [getattr(si, f) for f in ("Fx", "Fy", "M", "normal_force", "friction_force")]
    if not _finite(si.control, *values, si.contact_arc_length, si.contact_angle, si.work):
        run.note("nan", f"{label}: non-finite value")
        return
    if si.success != nd.success or len(si.control) != len(nd.points):
        run.note(
            "bad-state",
            f"{label}: {len(si.control)} states, success={si.success} vs nondimensional "
            f"{len(nd.points)} states, success={nd.success}",
        )
        return
    if not si.success:
        return
    force, moment = EI / L**2, EI / L
    # The work is an integral: it is accurate to its quadrature's control (1e-9 of max |W|
    # per interval), not relative to each state's own, tiny early on. A control on the way
    # back from a reversal is 2 x - tau, known to the path parameter's rounding, and so is
    # every value of that state relative to the control (they vanish with it).
    work = cast("NDArray[np.float64]", nd.work)  # a sweep with its energies
    work_floor = WORK_QUADRATURE / SI_TOL * float(np.max(np.abs(work), initial=0.0))
    for k, p in enumerate(nd.points):
        if abs(p.control - end) <= SI_FOLD_GAP * end or p.event == "onset":
            continue
        ld = p.loads
        f = math.hypot(ld.Fx, ld.Fy)
        th_b = _base(run.case.mode, p.control)[2]
        returning = p.path > p.control
        stretch = 1.0 + (RETURN_ROUNDING / SI_TOL * end / abs(p.control) if returning else 0.0)
        pairs = [
            ("control", si.control[k] / unit, p.control, abs(p.control)),
            ("Fx", si.Fx[k] / force, ld.Fx, f),
            ("Fy", si.Fy[k] / force, ld.Fy, f),
            ("normal_force", si.normal_force[k] / force, ld.normal_force, f),
            ("friction_force", si.friction_force[k] / force, ld.friction_force, f),
            ("M", si.M[k] / moment, ld.M, f * ld.contact_arc_length),
            ("s_c", si.contact_arc_length[k] / L, ld.contact_arc_length, ld.contact_arc_length),
            ("contact_angle", si.contact_angle[k], ld.contact_angle, abs(ld.contact_angle) + th_b),
            ("work", si.work[k] / moment, work[k], abs(work[k]) + work_floor),
        ]
        for name, got, want, scale in pairs:
            if abs(got - want) > SI_TOL * scale * stretch:
                run.note(
                    "bad-state",
                    f"{label}: state {k} {name}: SI/scale={got!r} vs nondimensional {want!r}",
                )
                return
    if si.detachment_kind != nd.detachment.kind:
        run.note("bad-state", f"{label}: detachment {si.detachment_kind} vs {nd.detachment.kind}")


# -- many cases --------------------------------------------------------------------------------


def run_cases(
    cases: Sequence[StressCase],
    timeout: float = TIMEOUT,
    progress: Callable[[Outcome], None] | None = None,
) -> list[Outcome]:
    """:func:`run_case` over ``cases``; ``progress`` is called with each outcome."""
    out = []
    for case in cases:
        o = run_case(case, timeout)
        if progress is not None:
            progress(o)
        out.append(o)
    return out


_NUMBER = re.compile(r"(?<![\w^.])[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _reason(outcome: Outcome) -> str:
    """The first message of an outcome with numbers blanked, for grouping."""
    if outcome.category == "converged":
        return f"detachment: {outcome.detachment}"
    first = outcome.message.split("; ")[0]
    return _NUMBER.sub("#", first).replace("(+# more)", "").strip()


def summarise(outcomes: Sequence[Outcome], elapsed: float | None = None) -> Summary:
    """Counts per category and per reason.

    Parameters
    ----------
    outcomes : sequence of Outcome
        The run.
    elapsed : float, optional
        Wall-clock seconds of the run (default: the sum over the outcomes).

    Returns
    -------
    Summary
    """
    counts = Counter(o.category for o in outcomes)
    reasons = Counter((o.category, _reason(o)) for o in outcomes)
    ordered = sorted(reasons.items(), key=lambda kv: (CATEGORIES.index(kv[0][0]), -kv[1]))
    return Summary(
        len(outcomes),
        tuple((c, counts.get(c, 0)) for c in CATEGORIES),
        tuple((c, why, n) for (c, why), n in ordered),
        sum(o.elapsed for o in outcomes) if elapsed is None else elapsed,
        sum(o.crosses for o in outcomes),
    )


# -- the benchmark target ------------------------------------------------------------------


@dataclass(frozen=True)
class StressConfig:
    """What ``tactile bench stress`` runs.

    Parameters
    ----------
    n : int
        Seeded random configurations (:func:`random_cases`).
    seed : int
        Their seed.
    timeout : float
        Wall-clock guard of one solve, s.
    hard : bool
        Also run the named hard cases (:data:`HARD_CASES`).
    """

    n: int
    seed: int = 0
    timeout: float = TIMEOUT
    hard: bool = False


#: The run of ``tactile bench stress``: 60 random configurations.
FULL = StressConfig(60)

#: ``tactile bench stress --quick``: a few configurations (a smoke test).
QUICK = StressConfig(6)


def stress_benchmark(config: StressConfig | None = None, *, quick: bool = False) -> dict[str, Any]:
    """Run seeded random configurations (and, if asked, the named hard cases) and return
    the results document.

    Parameters
    ----------
    config : StressConfig, optional
        What to run; default :data:`QUICK` if ``quick`` else :data:`FULL`.
    quick : bool
        Recorded in the document (``"quick"``), and picks the default configuration.

    Returns
    -------
    dict
        The keys every benchmark document starts with (:func:`tactile.bench.report.
        document`), then ``"ok"`` (every outcome converged, blocked or a reported
        failure), ``"summary"`` (:class:`Summary`'s fields: ``total``, ``counts`` by
        category, ``reasons`` as ``[category, reason, count]``, ``elapsed`` in s,
        ``crossing``) and ``"failures"``: ``{"category", "case", "elapsed", "message"}``
        of each outcome that is not ``converged``, in run order.
    """
    from tactile.bench.report import document, finished
    from tactile.bench.timing import progress_note

    config = config or (QUICK if quick else FULL)
    doc = document("stress", config, quick)
    cases = random_cases(config.n, config.seed)
    if config.hard:
        cases += list(HARD_CASES.values())

    def note(o: Outcome) -> None:
        progress_note(f"stress: {o.case.label()}: {o.category}")

    t0 = time.perf_counter()
    outcomes = run_cases(cases, config.timeout, note)
    summary = summarise(outcomes, time.perf_counter() - t0)
    doc["ok"] = all(o.ok for o in outcomes)
    doc["summary"] = {
        "total": summary.total,
        "counts": dict(summary.counts),
        "reasons": [list(r) for r in summary.reasons],
        "elapsed": summary.elapsed,
        "crossing": summary.crossing,
    }
    doc["failures"] = [
        {"category": o.category, "case": o.case.label(), "elapsed": o.elapsed, "message": o.message}
        for o in outcomes
        if o.category != "converged"
    ]
    return finished(doc)


def format_report(doc: dict[str, Any]) -> str:
    """The document as text: each outcome that is not ``converged``, then the counts
    table (:meth:`Summary.table`)."""
    from tactile.bench.report import heading

    lines = [
        f"{f['category']:16s} {f['case']:45s} {f['elapsed']:6.2f}s  {f['message']}"
        for f in doc["failures"]
    ]
    return "\n".join([*heading(doc), *lines, "", _summary(doc).table(), ""])


def format_summary(doc: dict[str, Any]) -> str:
    """The document's counts table alone (:meth:`Summary.table`), for BENCHMARKS.md."""
    from tactile.bench.report import heading

    return "\n".join([*heading(doc), _summary(doc).table(), ""])


def _summary(doc: dict[str, Any]) -> Summary:
    s = doc["summary"]
    return Summary(
        s["total"],
        tuple((c, s["counts"].get(c, 0)) for c in CATEGORIES),
        tuple((c, why, k) for c, why, k in s["reasons"]),
        s["elapsed"],
        s["crossing"],
    )
