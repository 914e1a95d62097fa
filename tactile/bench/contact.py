"""``tactile bench contact``: the contact solvers side by side.

Everything is measured in one run on the machine at hand (``time.perf_counter``, medians
of repeats or of many warm-started states), so the ratios between methods are meaningful
even where the absolute times are noisy. Speed is reported, never asserted.

Sections
--------
``fast_steps``
    The fast path (:func:`tactile.mechanics.quasistatic.sweep`): time of a whole sweep of
    each case divided by its states (every accepted continuation point, events
    included), and the time of single predictor-corrector steps: the accepted calls to
    :func:`tactile.mechanics.continuation.correct` that one
    :func:`tactile.mechanics.continuation.trace` of the slide branch makes are recorded
    and replayed one by one.
``pareto``
    Run time against error at the same controls for four methods and their accuracy
    knobs: the fast path (continuation ``step_max``), the reference
    (:mod:`tactile.mechanics.reference`, DOP853 ``rtol``), collocation with
    :func:`scipy.integrate.solve_bvp` (``tol`` and initial mesh ``nodes``) and the
    paper-style integral formulation with ``fsolve`` and ``quad`` (``tol``), the last two
    from :mod:`tactile.bench.textbook_solvers`. "Truth" is the reference at ``rtol=1e-12``.
``batch``
    Throughput of :func:`tactile.mechanics.batch.solve_batch` on seeded random
    configurations, and its agreement with the sequential sweep on a sample: the first
    configurations plus some of those the batch flagged (not converged), so that a state
    flagged although the sweep solves it shows as ``missed``.
``fold``
    Slip-off control of the fast sweep against :func:`reference_fold`.
``goals``
    The project's targets, each with the measured value and whether it is met.

Definitions
-----------
* A method's *time per state* is the median over warm-started states (each solved from
  the previous control's solution; the first, cold, state of each case is not timed).
  For the fast path it is the median over cases of (sweep time / states of the sweep).
* *Time per control* is the total time to deliver the requested controls divided by
  their number: for the fast path, ``sweep(problem, at=controls)`` (it traces the whole
  branch to detachment); for the others, the sum of the warm-started solves.
* ``x_fast`` and ``x_reference`` are time per state divided by that of the fast path at
  the default ``step_max`` and of the reference at ``rtol=1e-12``: above 1 is slower.
* *Error* is ``max |load - truth| / max |load over the sweep|`` over the states, the
  components ``(Fx, Fy, M)`` (each scaled by its own maximum along the case's full fast
  sweep) and the cases, taken over states that both the method and the truth solved.
* *Failures* are controls a method did not solve by its own convergence criterion.
* The fast path's evaluation cache is cleared before every timed call, so a repeat is
  never served from the previous one.

JSON document (``--json``), stable keys
---------------------------------------
::

    {"benchmark": "contact", "version", "quick", "date", "machine": {...},
     "config": {...},
     "fast_steps": {"cases": [{"case", "mode", "radius", "mu", "length", "states",
                               "sweep_ms", "us_per_state", "pc_steps", "pc_us",
                               "pc_newton"}],
                    "us_per_state", "pc_us"},
     "pareto": {"truth", "rows": [{"method", "knob", "label", "us_per_state",
                                   "us_per_control", "x_fast", "x_reference",
                                   "max_error", "failures", "states"}]},
     "batch": {"rows": [{"mode", "n", "k", "seconds", "solves_per_s",
                         "converged_fraction", "flagged_configs", "sample", "compared",
                         "max_error", "missed", "extra"}]},
     "fold": {"rows": [{"case", "mode", "radius", "mu", "length", "fast_kind",
                        "fast_control", "fast_ms", "reference_kind",
                        "reference_control", "reference_ms", "difference"}]},
     "skips": {"rows": [{"skip", "what", "with_skip", "without", "with_skip_ms",
                         "without_ms", "ratio", "states"}]},
     "goals": [{"key", "goal", "target", "measured", "met"}]}

Times are in the units their keys name (``_us``: microseconds, ``_ms``: milliseconds,
``seconds``). Values that could not be measured are ``null``. Nondimensional loads
(``EI = 1``, ``L = 1``) throughout; controls in ``L`` (translation) or rad (rotation).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from tactile.bench.report import cell, column, document, finished, heading, table
from tactile.bench.timing import clear_caches, progress_note, timed

if TYPE_CHECKING:
    from tactile.mechanics.contact import Jacobian
    from tactile.mechanics.continuation import Residual, Vector
    from tactile.mechanics.quasistatic import ContactProblem

__all__ = [
    "ContactCase",
    "ContactConfig",
    "FULL",
    "QUICK",
    "GOALS",
    "contact_benchmark",
    "format_report",
]


@dataclass(frozen=True)
class ContactCase:
    """One paper setup: driving mode, ``m = R/L``, ``mu`` and ``L_w/L``."""

    mode: str
    radius: float
    mu: float
    length: float = 3.0

    @property
    def label(self) -> str:
        """Short name, e.g. ``rot m=0.1 mu=0.2`` (the length is 3 in every paper case)."""
        short = {"rotation": "rot", "translation": "trans"}.get(self.mode, self.mode)
        return f"{short} m={self.radius:g} mu={self.mu:g}"


@dataclass(frozen=True)
class ContactConfig:
    """What to measure.

    Parameters
    ----------
    cases : tuple of ContactCase
        Cases of the fast-step and Pareto tables.
    controls : int
        Controls per case in the Pareto table, evenly spaced from 0.02 to 0.9 of the
        case's detachment control.
    repeats : int
        Timing repeats of the fast path (sweeps and single steps); medians are quoted.
    step_max, rtol, shooting : tuple of float
        Knob values of the fast path, the reference and the fsolve/quad baseline.
    bvp : tuple of (float, int)
        ``(tol, nodes)`` pairs of the solve_bvp baseline.
    batch_n, batch_k, batch_sample, batch_repeats : int
        Batch size, controls, configurations compared with the sweep (the first ones,
        plus up to as many of those with flagged states), timing repeats.
    fold_cases : tuple of ContactCase
        Cases of the fold table.
    seed : int
        Seed of the random batch configurations.
    """

    cases: tuple[ContactCase, ...]
    controls: int
    repeats: int
    step_max: tuple[float, ...]
    rtol: tuple[float, ...]
    bvp: tuple[tuple[float, int], ...]
    shooting: tuple[float, ...]
    batch_n: int
    batch_k: int
    batch_sample: int
    batch_repeats: int
    fold_cases: tuple[ContactCase, ...]
    seed: int = 2020


_PAPER = tuple(
    ContactCase(mode, m, mu)
    for mode in ("rotation", "translation")
    for m in (0.1, 0.5)
    for mu in (0, 0.2)
)

#: The full benchmark (about a minute or two).
FULL = ContactConfig(
    cases=_PAPER,
    controls=24,
    repeats=7,
    step_max=(0.1, 0.03, 0.01),
    rtol=(1e-6, 1e-8, 1e-10, 1e-12),
    bvp=((1e-4, 9), (1e-4, 33), (1e-6, 9), (1e-6, 33), (1e-8, 9), (1e-8, 33)),
    shooting=(1e-6, 1e-9, 1e-12),
    batch_n=2000,
    batch_k=50,
    batch_sample=20,
    batch_repeats=5,
    fold_cases=tuple(ContactCase("rotation", m, mu) for m in (0.0, 0.1, 0.5) for mu in (0.0, 0.2)),
)

#: A tiny configuration for smoke tests (a few seconds).
QUICK = ContactConfig(
    cases=(ContactCase("rotation", 0.1, 0.2),),
    controls=4,
    repeats=2,
    step_max=(0.03,),
    rtol=(1e-8, 1e-12),
    bvp=((1e-6, 9),),
    shooting=(1e-9,),
    batch_n=40,
    batch_k=5,
    batch_sample=2,
    batch_repeats=1,
    fold_cases=(ContactCase("rotation", 0.5, 0.0),),
)

TRUTH_RTOL = 1e-12
FIRST_CONTROL = 0.02
#: Goals of the project: (key, description, target, "max" if the value must not exceed it).
GOALS = (
    ("fast_step_us", "median predictor-corrector step of the fast path (us)", 50.0, "max"),
    ("fast_state_us", "median fast sweep time per state (us)", 50.0, "max"),
    ("speedup_per_state", "reference (rtol 1e-12) / fast, time per state", 200.0, "min"),
    (
        "speedup_per_control",
        "reference (rtol 1e-12) / fast, time per requested control",
        200.0,
        "min",
    ),
    ("batch_solves_per_s", "batched solves per second, slowest mode", 1e5, "min"),
    ("load_error", "fast-path loads vs reference, relative to the sweep's max", 1e-9, "max"),
    ("fold_difference", "|fast - reference| fold control", 1e-6, "max"),
)

Loads3 = tuple[float, float, float]
Solver = Callable[[float, Any], tuple[bool, Loads3, Any]]


# ----------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------


def _problem(case: ContactCase) -> ContactProblem:
    from tactile.mechanics.drive import MODES
    from tactile.mechanics.quasistatic import ContactProblem

    return ContactProblem(MODES[case.mode](case.radius), case.length, case.mu)


def _loads(points: Sequence[Any]) -> np.ndarray:
    """``(n, 3)`` array of ``(Fx, Fy, M)`` of sweep points."""
    return np.array([[p.loads.Fx, p.loads.Fy, p.loads.M] for p in points]).reshape(-1, 3)


def _scale(points: Sequence[Any]) -> np.ndarray:
    """Per-component max ``|load|`` of a sweep's history (never zero)."""
    scale: np.ndarray = np.maximum(np.max(np.abs(_loads(points)), axis=0), np.finfo(float).tiny)
    return scale


def _match(points: Sequence[Any], controls: np.ndarray, phase: str | None = None) -> list[Any]:
    """The sweep point at each control (``None`` where the sweep has none)."""
    out: list[Any] = [None] * len(controls)
    for p in points:
        if phase is not None and p.phase != phase:
            continue
        j = np.flatnonzero(np.abs(controls - p.control) <= 1e-12 * max(1.0, abs(p.control)))
        if j.size and out[j[0]] is None:
            out[j[0]] = p
    return out


def _error(values: np.ndarray, ok: np.ndarray, truth: np.ndarray, scale: np.ndarray) -> float:
    """Max scaled error over the states where ``ok`` (NaN if there are none)."""
    if not np.any(ok):
        return float("nan")
    return float(np.max(np.abs(values[ok] - truth[ok]) / scale))


def _median(values: Sequence[float] | NDArray[Any]) -> float:
    return float(np.median(values)) if len(values) else float("nan")


# ----------------------------------------------------------------------------------------
# 1. fast path: time per step
# ----------------------------------------------------------------------------------------


def _replay_steps(
    case: ContactCase, problem: Any, res: Any
) -> tuple[Callable[..., Any], list[Any]]:
    """The slide residual and the accepted corrector calls of a real trace, to replay.

    The slide branch is traced without events up to 0.95 of the detachment control by
    :func:`tactile.mechanics.continuation.trace`, with ``continuation.correct`` wrapped for
    the duration so that every call it makes is recorded as it was made: the predicted
    point, the tangent, the tolerance and the Newton cap. The accepted ones (one per
    step; rejected, halved steps are left out) are returned for replay, so the replay
    times exactly the library's own predictor-corrector steps, whatever its predictor.
    """
    from tactile.mechanics import continuation
    from tactile.mechanics.contact import Slide

    phase, drive = Slide(case.mu), problem.drive
    first = res.points[1]
    p, s_c, _ = first.unknowns
    x0 = np.array([math.asinh(p), s_c, first.path])
    end = 0.95 * (res.detachment.control or res.points[-1].control)

    def fun(x: Vector) -> Jacobian:
        return phase.residual(x, drive)

    calls: list[Any] = []
    original = continuation.correct

    def recording(
        fun: Residual,
        x_pred: NDArray[np.float64],
        t: NDArray[np.float64],
        tol: float,
        max_newton: int,
    ) -> tuple[NDArray[np.float64], Sequence[Sequence[float]], NDArray[np.float64], bool, int]:
        args = (np.array(x_pred, dtype=float), np.array(t, dtype=float), tol, max_newton)
        out = original(fun, x_pred, t, tol, max_newton)
        if out[3]:
            calls.append(args)
        return out

    continuation.correct = recording
    try:
        continuation.trace(fun, x0, np.array([0.0, 0.0, 1.0]), [], stop=("end", end))
    finally:
        continuation.correct = original
    return fun, calls


def _fast_steps(config: ContactConfig) -> dict[str, Any]:
    """Whole-sweep time per state and replayed step times, repeats interleaved over cases.

    Each pass times every case once (and every step once), so a burst of load from other
    processes spoils one repeat of many cases rather than every repeat of one.
    """
    from tactile.mechanics.continuation import correct
    from tactile.mechanics.quasistatic import sweep

    repeats = max(1, config.repeats)
    problems = [_problem(case) for case in config.cases]
    results = [sweep(p) for p in problems]
    replays = [_replay_steps(*args) for args in zip(config.cases, problems, results, strict=True)]
    sweep_s = np.empty((repeats, len(problems)))
    step_s = [np.empty((repeats, len(steps))) for _, steps in replays]
    newton: list[list[int]] = [[] for _ in replays]
    for r in range(repeats):
        progress_note(f"fast steps: pass {r + 1} of {repeats}")
        for i, problem in enumerate(problems):
            sweep_s[r, i] = timed(lambda p=problem: sweep(p), 1)[0]
            fun, steps = replays[i]
            for j, args in enumerate(steps):
                clear_caches()
                t0 = time.perf_counter()
                out = correct(fun, *args)
                step_s[i][r, j] = time.perf_counter() - t0
                if r == 0:
                    newton[i].append(int(out[4]))
    rows = []
    for i, case in enumerate(config.cases):
        states = len(results[i].points) - 1
        t_sweep = float(np.median(sweep_s[:, i]))
        rows.append(
            {
                "case": case.label,
                **asdict(case),
                "states": states,
                "sweep_ms": 1e3 * t_sweep,
                "us_per_state": 1e6 * t_sweep / states,
                "pc_steps": step_s[i].shape[1],
                "pc_us": 1e6 * _median(np.median(step_s[i], axis=0)),
                "pc_newton": _median(newton[i]),
            }
        )
    pooled = np.concatenate([np.median(t, axis=0) for t in step_s])
    return {
        "cases": rows,
        "us_per_state": _median([r["us_per_state"] for r in rows]),
        "pc_us": 1e6 * _median(pooled),
    }


# ----------------------------------------------------------------------------------------
# 2. run time vs error
# ----------------------------------------------------------------------------------------


def _chain(solve: Solver, controls: np.ndarray) -> tuple[list[float], np.ndarray, np.ndarray]:
    """Warm-started solves along ``controls``.

    Returns the times (s) of the warm states (the first, cold, solve is not timed), the
    loads ``(k, 3)`` and the success flags ``(k,)``. Each solve starts from the last
    successful state.
    """
    warm, times = None, []
    loads = np.full((len(controls), 3), np.nan)
    ok = np.zeros(len(controls), dtype=bool)
    for j, c in enumerate(controls):
        t0 = time.perf_counter()
        success, val, nxt = solve(float(c), warm)
        if j > 0:
            times.append(time.perf_counter() - t0)
        loads[j], ok[j] = val, success
        if success:
            warm = nxt
    return times, loads, ok


def _reference_solver(case: ContactCase, rtol: float) -> Solver:
    from tactile.mechanics.reference import mode_base_pose, reference_state, solve_tangent_contact

    def solve(c: float, warm: Any) -> tuple[bool, Loads3, Any]:
        if warm is None:
            s = reference_state(case.mode, case.radius, case.mu, case.length, c, rtol=rtol)
        else:
            s = solve_tangent_contact(
                mode_base_pose(case.mode, c),
                (1.0, case.radius),
                case.radius,
                case.length,
                warm,
                mu_eff=case.mu,
                rtol=rtol,
            )
        return s.success, (s.Fx, s.Fy, s.M), s.unknowns

    return solve


def _textbook_solver(fn: Callable[..., Any], case: ContactCase, **knob: Any) -> Solver:
    def solve(c: float, warm: Any) -> tuple[bool, Loads3, Any]:
        s = fn(case, c, guess=warm, **knob)
        return s.success, (s.Fx, s.Fy, s.M), s.warm

    return solve


class _Row:
    """Accumulates one Pareto row over the cases."""

    def __init__(self, method: str, knob: dict[str, Any]) -> None:
        self.method, self.knob = method, knob
        self.state_times: list[float] = []
        self.total, self.timed, self.states, self.failures = 0.0, 0, 0, 0
        self.error = float("nan")

    def add(self, seconds: float, timed: int, ok: np.ndarray, error: float) -> None:
        """Add a case: ``seconds`` spent on ``timed`` controls, success flags, error."""
        self.total += seconds
        self.timed += timed
        self.states += len(ok)
        self.failures += int(np.sum(~ok))
        if math.isfinite(error):
            self.error = error if not math.isfinite(self.error) else max(self.error, error)

    def as_dict(self) -> dict[str, Any]:
        label = ", ".join(f"{k}={v:g}" for k, v in self.knob.items())
        return {
            "method": self.method,
            "knob": self.knob,
            "label": label,
            "us_per_state": 1e6 * _median(self.state_times),
            "us_per_control": 1e6 * self.total / self.timed if self.timed else None,
            "max_error": self.error,
            "failures": self.failures,
            "states": self.states,
        }


def _pareto_case(
    case: ContactCase, config: ContactConfig, rows: dict[tuple[str, str], _Row]
) -> None:
    """Measure every method and knob on one case, accumulating into ``rows``."""
    from tactile.bench.textbook_solvers import bvp_slide_state, shooting_slide_state
    from tactile.mechanics.continuation import Options
    from tactile.mechanics.quasistatic import sweep

    def row(method: str, **knob: Any) -> _Row:
        key = (method, repr(knob))
        return rows.setdefault(key, _Row(method, knob))

    problem = _problem(case)
    full = sweep(problem)
    scale = _scale(full.points)
    end = full.detachment.control or full.points[-1].control
    controls = np.linspace(FIRST_CONTROL, 0.9 * end, config.controls)

    rtols = sorted(set(config.rtol) | {TRUTH_RTOL}, reverse=True)
    chains = {rtol: _chain(_reference_solver(case, rtol), controls) for rtol in rtols}
    _, truth, truth_ok = chains[TRUTH_RTOL]

    def record(r: _Row, times: list[float], loads: np.ndarray, ok: np.ndarray) -> None:
        r.state_times.extend(times)
        r.add(float(np.sum(times)), len(times), ok, _error(loads, ok & truth_ok, truth, scale))

    for step_max in config.step_max:
        opts = Options(step_max=step_max)
        t_state, res = timed(lambda o=opts: sweep(problem, options=o), config.repeats)
        t_at, res_at = timed(lambda o=opts: sweep(problem, at=controls, options=o), config.repeats)
        pts = _match(res_at.points, controls)
        ok = np.array([p is not None for p in pts]) & res_at.success
        loads = np.array([[p.loads.Fx, p.loads.Fy, p.loads.M] if p else [np.nan] * 3 for p in pts])
        r = row("fast", step_max=step_max)
        r.state_times.append(t_state / (len(res.points) - 1))
        r.add(t_at, len(controls), ok, _error(loads, ok & truth_ok, truth, scale))
    for rtol in rtols:
        record(row("reference", rtol=rtol), *chains[rtol])
    for tol, nodes in config.bvp:
        chain = _chain(_textbook_solver(bvp_slide_state, case, tol=tol, nodes=nodes), controls)
        record(row("solve_bvp", tol=tol, nodes=nodes), *chain)
    for tol in config.shooting:
        chain = _chain(_textbook_solver(shooting_slide_state, case, tol=tol), controls)
        record(row("fsolve+quad", tol=tol), *chain)


def _anchors(rows: list[dict[str, Any]]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The denominators of the ratios: the fast and the truth rows of the Pareto table.

    They are the fast path at the default ``step_max`` (or its first row) and the
    reference at ``rtol = 1e-12``.
    """
    from tactile.mechanics.continuation import Options

    fast = [r for r in rows if r["method"] == "fast"]
    base = next((r for r in fast if r["knob"]["step_max"] == Options().step_max), fast[0])
    ref = next(r for r in rows if r["method"] == "reference" and r["knob"]["rtol"] == TRUTH_RTOL)
    return base, ref


def _pareto(config: ContactConfig) -> dict[str, Any]:
    rows: dict[tuple[str, str], _Row] = {}
    for case in config.cases:
        progress_note(f"run time vs error: {case.label}")
        _pareto_case(case, config, rows)
    out = [r.as_dict() for r in rows.values()]
    base, ref = _anchors(out)
    for r in out:
        r["x_fast"] = r["us_per_state"] / base["us_per_state"]
        r["x_reference"] = r["us_per_state"] / ref["us_per_state"]
    return {"truth": f"reference at rtol={TRUTH_RTOL:g} (self-convergence)", "rows": out}


# ----------------------------------------------------------------------------------------
# 3. batched throughput
# ----------------------------------------------------------------------------------------


def _batch_check(res: Any, i: int, case: ContactCase, controls: np.ndarray) -> list[float]:
    """Compare configuration ``i`` of a batch with its sequential sweep.

    Returns ``[max error, compared, missed, extra]``: the scaled error over states both
    solved, their number, the slide states the sweep solved and the batch flagged, and
    the states the batch returned that the sweep has not in the slide phase.
    """
    from tactile.mechanics.quasistatic import sweep

    problem = _problem(case)
    scale = _scale(sweep(problem).points)
    pts = _match(sweep(problem, at=controls).points, controls, phase="slide")
    have = np.array([p is not None for p in pts])
    got = res.success[i]
    err = float("nan")
    if np.any(have):
        mine = np.stack([res.Fx[i], res.Fy[i], res.M[i]], axis=1)[have]
        err = _error(mine, got[have], _loads([p for p in pts if p is not None]), scale)
    both = int(np.sum(have & got))
    return [err, both, int(np.sum(have & ~got)), int(np.sum(got & ~have))]


def _batch(config: ContactConfig) -> dict[str, Any]:
    """Batched throughput, and agreement with the sweep on a sample of configurations.

    The sample is the first ``batch_sample`` configurations plus up to ``batch_sample``
    of those with any state the batch did not converge, so that false flags show.
    """
    from tactile.mechanics.batch import solve_batch

    rng = np.random.default_rng(config.seed)
    n, k = config.batch_n, config.batch_k
    radius, mu, length = rng.uniform(0, 1, n), rng.uniform(0, 0.5, n), rng.uniform(2, 5, n)
    controls = np.linspace(FIRST_CONTROL, 1.0, k)
    rows = []
    for mode in ("rotation", "translation"):
        progress_note(f"batch: {mode}")
        solve_batch(mode, radius[:4], mu[:4], length[:4], controls[:2])  # warm-up
        seconds, res = timed(
            lambda m=mode: solve_batch(m, radius, mu, length, controls), config.batch_repeats
        )
        flagged = np.flatnonzero(~np.all(res.success, axis=1))
        sample = sorted(
            set(range(min(config.batch_sample, n))) | set(flagged[: config.batch_sample])
        )
        checks = np.array(
            [
                _batch_check(
                    res, i, ContactCase(mode, *map(float, (radius[i], mu[i], length[i]))), controls
                )
                for i in sample
            ]
        )
        errors = checks[:, 0][np.isfinite(checks[:, 0])]
        rows.append(
            {
                "mode": mode,
                "n": n,
                "k": k,
                "seconds": seconds,
                "solves_per_s": n * k / seconds,
                "converged_fraction": float(np.mean(res.success)),
                "flagged_configs": len(flagged),
                "sample": len(sample),
                "compared": int(np.sum(checks[:, 1])),
                "max_error": float(np.max(errors)) if errors.size else float("nan"),
                "missed": int(np.sum(checks[:, 2])),
                "extra": int(np.sum(checks[:, 3])),
            }
        )
    return {"rows": rows}


# ----------------------------------------------------------------------------------------
# 4. fold location
# ----------------------------------------------------------------------------------------


def _fold(config: ContactConfig) -> dict[str, Any]:
    from tactile.mechanics.quasistatic import sweep
    from tactile.mechanics.reference import reference_fold

    rows = []
    for case in config.fold_cases:
        progress_note(f"fold: {case.label}")
        problem = _problem(case)
        t_fast, res = timed(lambda p=problem: sweep(p), config.repeats)
        t_ref, ref = timed(lambda c=case: reference_fold(c.mode, c.radius, c.mu, c.length), 1)
        fast = res.detachment.control if res.detachment.kind == "slip-off" else None
        slow = ref.fold_control if ref.success else None
        rows.append(
            {
                "case": case.label,
                **asdict(case),
                "fast_kind": res.detachment.kind,
                "fast_control": fast,
                "fast_ms": 1e3 * t_fast,
                "reference_kind": ref.detachment,
                "reference_control": slow,
                "reference_ms": 1e3 * t_ref,
                "difference": None if fast is None or slow is None else abs(fast - slow),
            }
        )
    return {"rows": rows}


# ----------------------------------------------------------------------------------------
# goals, document, report
# ----------------------------------------------------------------------------------------


#: The work a contact sweep skips when a scene does not need it: (key, what is skipped,
#: the parameter set to exactly zero, the tiny nonzero value that forces the work).
_SKIPS = (
    ("mu", "friction bookkeeping (stick, reversed slip, cone edges)", "mu", 1e-9),
    ("radius", "finite-radius geometry (point contact)", "radius", 1e-9),
)


def _skips(config: ContactConfig) -> dict[str, Any]:
    """Sweep cost with each skip (parameter exactly 0) against without (a tiny value).

    The physics is the same to ~1e-9 either way, so the ratio is what the skip saves.
    """
    from tactile.mechanics.quasistatic import sweep

    rows = []
    for key, what, field, tiny in _SKIPS:
        base = ContactCase("rotation", 0.1, 0.2)
        zero: dict[str, Any] = {field: 0.0}  # a float field of the case
        small: dict[str, Any] = {field: tiny}
        skipped, forced = replace(base, **zero), replace(base, **small)
        t_skip, r_skip = timed(lambda c=skipped: sweep(_problem(c)), config.repeats)
        t_full, r_full = timed(lambda c=forced: sweep(_problem(c)), config.repeats)
        rows.append({
            "skip": key, "what": what, "with_skip": skipped.label, "without": forced.label,
            "with_skip_ms": 1e3 * t_skip, "without_ms": 1e3 * t_full,
            "ratio": t_full / t_skip, "states": [len(r_skip.points), len(r_full.points)],
        })  # fmt: skip
    return {"rows": rows}


def _goals(doc: dict[str, Any]) -> list[dict[str, Any]]:
    rows = doc["pareto"]["rows"]
    fast = [r for r in rows if r["method"] == "fast"]
    base, ref = _anchors(rows)
    folds = [r["difference"] for r in doc["fold"]["rows"]]
    errors = [r["max_error"] for r in fast]
    measured = {
        "fast_step_us": doc["fast_steps"]["pc_us"],
        "fast_state_us": doc["fast_steps"]["us_per_state"],
        "speedup_per_state": ref["us_per_state"] / base["us_per_state"],
        "speedup_per_control": ref["us_per_control"] / base["us_per_control"],
        "batch_solves_per_s": min(r["solves_per_s"] for r in doc["batch"]["rows"]),
        "load_error": max(errors) if all(math.isfinite(e) for e in errors) else float("nan"),
        "fold_difference": float("nan") if None in folds else max(folds),
    }
    out = []
    for key, goal, target, kind in GOALS:
        value = measured[key]
        met = math.isfinite(value) and (value <= target if kind == "max" else value >= target)
        out.append({"key": key, "goal": goal, "target": target, "measured": value, "met": met})
    return out


def contact_benchmark(config: ContactConfig = FULL, *, quick: bool = False) -> dict[str, Any]:
    """Run every section of the contact benchmark and return the JSON document.

    Parameters
    ----------
    config : ContactConfig
        What to measure (:data:`FULL` or :data:`QUICK`, or your own).
    quick : bool
        Recorded in the document (``"quick"``).

    Returns
    -------
    dict
        The document described in the module docstring; values not measured are NaN
        here (:func:`tactile.bench.run_bench` maps them to ``null``).
    """
    doc = document("contact", config, quick)
    doc["fast_steps"] = _fast_steps(config)
    doc["pareto"] = _pareto(config)
    doc["batch"] = _batch(config)
    doc["fold"] = _fold(config)
    doc["skips"] = _skips(config)
    doc["goals"] = _goals(doc)
    return finished(doc)


_MAX_GOALS = {key for key, _, _, kind in GOALS if kind == "max"}


def _goal_text(g: dict[str, Any]) -> str:
    sign = "<=" if g["key"] in _MAX_GOALS else ">="
    verdict = "met" if g["met"] else "MISSED"
    return f"goal: {g['goal']} {sign} {g['target']:g}: measured {cell(g['measured'])} -> {verdict}"


def format_report(doc: dict[str, Any]) -> str:
    """Render the document as plain-text tables (the default output)."""
    goals = {g["key"]: g for g in doc["goals"]}

    def notes(*keys: str) -> list[str]:
        return [_goal_text(goals[k]) for k in keys]

    fs, pr = doc["fast_steps"], doc["pareto"]
    parts = [
        *heading(doc),
        table(
            "1. Fast path: time per quasi-static step (warm start, medians)",
            [
                column("case", "case"),
                column("states", "states"),
                column("sweep ms", "sweep_ms"),
                column("us/state", "us_per_state"),
                column("PC steps", "pc_steps"),
                column("us/PC step", "pc_us"),
                column("Newton evals", "pc_newton"),
            ],
            fs["cases"],
            [
                f"median over cases: {cell(fs['us_per_state'])} us/state (whole sweep: events, "
                f"loads, energies included); {cell(fs['pc_us'])} us per replayed "
                "predictor-corrector step (all steps pooled).",
                *notes("fast_step_us", "fast_state_us"),
            ],
        ),
        table(
            "2. Run time vs error at the same controls (Pareto front)",
            [
                column("method", "method"),
                column("knob", "label"),
                column("us/state", "us_per_state"),
                column("us/control", "us_per_control"),
                column("x fast", "x_fast"),
                column("x ref", "x_reference"),
                column("max error", "max_error", ".1e"),
                ("failures", lambda r: f"{r['failures']}/{r['states']}", ""),
            ],
            pr["rows"],
            [
                f"truth: {pr['truth']}; error = max |load - truth| / max |load| along the sweep, "
                "per component (Fx, Fy, M), over solved states.",
                "us/state: median warm-started state (fast path: sweep time / states); "
                "us/control: total time / controls requested.",
                "x fast, x ref: us/state relative to the fast path at the default step_max "
                "and to the reference at rtol 1e-12 (above 1 = slower).",
                *notes("speedup_per_state", "speedup_per_control", "load_error"),
            ],
            text=2,
        ),
        table(
            "3. Batched throughput (solve_batch, seeded random m in [0,1], mu in [0,0.5], "
            "L_w in [2,5], controls in [0.02, 1])",
            [
                column("mode", "mode"),
                ("n x k", lambda r: f"{r['n']} x {r['k']}", ""),
                column("seconds", "seconds"),
                column("solves/s", "solves_per_s"),
                column("converged", "converged_fraction", ".4f"),
                column("flagged cfgs", "flagged_configs"),
                ("compared", lambda r: f"{r['compared']} ({r['sample']} cfgs)", ""),
                column("max error", "max_error", ".1e"),
                column("missed", "missed"),
                column("extra", "extra"),
            ],
            doc["batch"]["rows"],
            [
                "flagged cfgs: configurations with any state not converged. compared: states "
                "checked against the sequential sweep (first configurations plus up to as many "
                "flagged ones); error relative to the sweep's max |load|.",
                "missed: slide states the sweep solves that the batch flagged (false flags); "
                "extra: states the batch returned that the sweep has not in the slide phase.",
                *notes("batch_solves_per_s"),
            ],
        ),
        table(
            "4. Fold (slip-off) location: fast sweep vs reference_fold",
            [
                column("case", "case"),
                column("fast", "fast_control", ".12f"),
                column("reference", "reference_control", ".12f"),
                column("|difference|", "difference", ".1e"),
                column("fast ms", "fast_ms"),
                column("reference ms", "reference_ms"),
            ],
            doc["fold"]["rows"],
            notes("fold_difference"),
        ),
        table(
            "5. Skipping what a case does not need: a parameter exactly 0 vs a tiny value",
            [
                column("skip", "what"),
                column("with skip", "with_skip"),
                column("ms", "with_skip_ms"),
                column("without", "without"),
                column("ms", "without_ms"),
                column("ratio", "ratio"),
            ],
            doc["skips"]["rows"],
            [
                "ratio = without / with skip: the time the skip saves (same physics to ~1e-9); "
                "whole sweeps to detachment, median of the timing repeats.",
            ],
        ),
        table(
            "Goals",
            [
                column("goal", "goal"),
                (
                    "target",
                    lambda g: ("<= " if g["key"] in _MAX_GOALS else ">= ") + f"{g['target']:g}",
                    "",
                ),
                column("measured", "measured"),
                column("met", "met"),
            ],
            doc["goals"],
            [],
        ),
    ]
    return "\n".join(parts)
