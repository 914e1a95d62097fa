"""``tactile bench estimator``: any estimators side by side on the standard suite.

Every estimator, built-in or the user's, is a :data:`tactile.estimation.protocol.Factory`
and is run the same way (:func:`run_estimator`): made from the sweep's
:class:`~tactile.estimation.protocol.Setup` (the whisker, the noise of the draw, the
known ``mu``), fed every frame in time order (by time, then whisker id), then asked
for its estimates. The suite is
:mod:`tactile.bench.suite` (generated once, then read from its cache).

Runs
----
A *run* is one estimator on one sweep at one noise level and draw. Its time is that of
feeding the frames and asking for the final estimates (the factory call is not
included), divided by the frames, free frames included; the garbage of earlier runs is
collected before it starts (the cyclic collector's passes would otherwise grow with all
that the benchmark holds). Before the suite each estimator
has one untimed, unscored *warm-up* run on the first sweep of each family, so one-time
costs (loading or building each motion's lookup tables) are not charged to a sweep;
their time is recorded.

On a cluster
------------
Each run is a task (:func:`tactile.cluster.map_tasks`: one per sweep, noise level, draw
and variant); the sweeps and the variants are scattered to the workers once. A run's
estimates and scores depend on its sweep, draw and estimator alone, so they are the
serial run's; its time is the worker's. Each worker process warms each variant up on
each family's first sweep inside its first run of that family, untimed (the document's
``warmup`` is then empty). The runs come back in the serial order.

Knobs (the Pareto front)
------------------------
Each built-in method with an accuracy knob (:data:`KNOBS`: the lookup tables'
resolution for ``ukf`` and ``lookup``, the Runge-Kutta steps for ``inverse``) is run at
each of the knob's values as well as at its default, a :class:`Variant` each, on the
same frames; each gives its own rows, so a family's table reads, per noise level, as
the run time against the error of every method and setting. The goals read the rows at
the defaults (``default``); the recording runs the defaults only. The knobs are swept on
the uniform whisker's families; the tapered and curved whisks (``taper``, ``curve``) run
the defaults only (a tapered table at twice the resolution has 16 times the sliding
states, minutes to build).

Goals
-----
The goals (:data:`GOALS`) are checked on the ``ukf`` rows at the defaults of the
families of :data:`GOAL_FAMILIES`, each goal on the families it names: the single posts
of the uniform whisker (``whisk``, ``translate``), of the tapered one (``taper``) and of
the curved one (``curve``), and the driving robots (``drive``). Each goal entry names
its family.

A run **fails**, and is reported so while the benchmark carries on, when the estimator

* raises (``raised``: the exception's type, its first line, and where: in the factory,
  at frame *k* of *n*, or in the final ``estimates()``);
* returns an estimate whose ``x``, ``y`` or ``radius`` is NaN or infinite (``nan``), or
  something without them (``invalid``); a track the estimator itself reports as having
  no valid estimate (:attr:`tactile.estimation.protocol.ObstacleEstimate.valid` false) is
  no failure: it is counted in the run's ``withheld``, and neither matched nor spurious;
* overruns its budget, :data:`DEFAULT_TIMEOUT` seconds per run unless told otherwise
  (``timeout``): checked between frames and after the final estimates against a
  deadline and, on Unix in the main thread, also enforced inside a call by ``SIGALRM``
  (an estimator stuck in Python code is interrupted; one stuck inside a C call returns
  first; on a cluster's worker thread the call runs to its end, and the run is then a
  timeout as it is here). The warm-up has
  :data:`WARMUP_FACTOR` times that budget (a one-time table build may take longer than
  a run: cut off, it would be cached by none of the runs, and each would try again), and
  its outcome is not recorded.

A failed run counts in ``failed`` and nowhere else.

Scores
------
The estimates of a run are matched to the true obstacles by the Hungarian method
(:func:`scipy.optimize.linear_sum_assignment`) on centre distance, an estimate being
allowed for an obstacle when its centre lies within :data:`MATCH_GATE` whisker lengths
of the obstacle's boundary (:func:`tactile.estimation.scoring.match`). A true obstacle with
no match is *missed*, an estimate with none *spurious* (tracks without a valid estimate
are neither). Over the matched pairs of the runs of a family, noise level and variant:

* centre error in % of the obstacle's ``L`` (base to contact at first touch): median
  and 95th percentile;
* radius error ``|R_est - R| / R`` in %, median and 95th percentile, over obstacles with
  ``R >= 0.05 L`` (below that the loads hardly depend on ``R``) and estimates that give
  a radius;
* centre error in % of ``L_w``, the length of the whisker that touched the obstacle
  first: median;
* RMS / CRLB: per obstacle with a bound (every one but the post fields') the RMS centre
  error over its draws divided by the Cramér-Rao bound's least RMS
  (:func:`tactile.estimation.crlb.centre_rms_bound`), median over obstacles;
* time per frame (all frames, free ones included) and per frame and whisker in contact
  (the sweep's rows whose clean loads are not zero): median over runs, µs;
* spurious estimates in % of the estimates;
* a :data:`CONFIDENCE` interval of the median centre error and of the median RMS/CRLB
  (:func:`median_interval`), so that two estimators can be told apart with a stated
  confidence (their intervals apart).

JSON document (``--json``), stable keys
---------------------------------------
::

    {"benchmark": "estimator", "version", "quick", "date", "machine": {...},
     "config": {"suite": {...spec}, "timeout", "estimators": [[name, source], ...],
                "knobs": {method: [field, [values]]}},
     "suite": {"name", "version", "key", "cached", "sweeps", "seconds"},
     "warmup": [{"method", "knob", "default", "label", "seconds"}],
     "rows": [{"family", "noise", "method", "knob", "default", "label", "runs", "failed",
               "us_per_frame", "us_per_contact", "centre_median_pct", "centre_p95_pct",
               "centre_median_ci", "centre_median_lw_pct", "radius_median_pct",
               "radius_p95_pct", "rms_over_crlb", "rms_over_crlb_ci", "obstacles", "missed",
               "spurious", "spurious_pct"}],
     "goals": [{"family", "key", "goal", "target", "measured", "met"}],
     "runs": [{"method", "knob", "default", "sweep", "family", "noise", "draw", "status",
               "message", "frames", "us_per_frame", "us_per_contact", "estimates",
               "withheld", "missed", "spurious",
               "matched": [{"obstacle", "estimate", "centre_error", "centre_error_pct",
                            "centre_error_lw_pct", "radius_error_pct"}]}]}

``noise`` is the level (fraction of full scale), ``centre_error`` in m. ``version`` is
tactile's, ``suite.version`` :data:`tactile.bench.suite.SUITE_VERSION`. ``knob`` is
``{field: value}`` of a :class:`Variant` (``{}`` for a method without one), ``label``
its ``field=value`` text, and ``default`` whether it is the method at its defaults: the
rows with ``default`` true are one per family, noise level and method. Values that could
not be measured are ``null``.

Recording (``--rrd``)
---------------------
For each sweep, at the suite's middle noise level and its first draw, every estimator is
run once more (neither timed nor scored, so the table does not depend on ``--rrd``) and
its :meth:`~tactile.estimation.protocol.Estimator.estimates` sampled about
:data:`BELIEF_SAMPLES` times over the frames and after the last; the samples go to
:func:`tactile.recording.write_beliefs` beside the truth.
"""

from __future__ import annotations

import contextlib
import gc
import importlib
import math
import os
import signal
import sys
import threading
import time
import uuid
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tactile.bench.report import cell, clean, column, document, finished, heading, table
from tactile.bench.suite import (
    FAMILIES,
    SUITE_VERSION,
    SUITES,
    SuiteSpec,
    Sweep,
    load_suite,
)
from tactile.cluster import SERIAL, Engine, map_tasks
from tactile.errors import TactileInputError, check_positive
from tactile.estimation.protocol import Factory, ObstacleEstimate, Setup
from tactile.estimation.scoring import match
from tactile.estimation.signals import Frames

__all__ = [
    "METHOD_ORDER",
    "DEFAULT_TIMEOUT",
    "WARMUP_FACTOR",
    "MATCH_GATE",
    "BELIEF_SAMPLES",
    "KNOBS",
    "EstimatorConfig",
    "format_estimator_summary",
    "Variant",
    "RunOutcome",
    "builtin_estimators",
    "load_factory",
    "run_estimator",
    "variants",
    "estimator_benchmark",
    "format_estimator_report",
    "median_interval",
    "CONFIDENCE",
]

#: The built-in methods, in table order.
METHOD_ORDER = ("ukf", "lookup", "inverse", "classic")

#: Budget of one run (factory call, frames, estimates), s. The slowest built-in needs up
#: to 1-2 ms per frame on a loaded 2-core machine, so 20 s leaves a margin of 10 or more
#: for the suite's longest sweeps (1000 frames), and room for a Python estimator.
DEFAULT_TIMEOUT = 20.0

#: The warm-up run's budget, in run budgets (module docstring, "Runs"): building a table
#: at twice the standard resolution can take longer than a run's budget on a 2-core
#: machine.
WARMUP_FACTOR = 10.0

#: Largest distance of a matched estimate's centre from the obstacle's boundary, in
#: whisker lengths.
MATCH_GATE = 0.25

#: Belief samples per sweep in a recording.
BELIEF_SAMPLES = 16

#: Radius errors are scored for obstacles with at least this ``R / L``.
RADIUS_SCORED = 0.05

#: The accuracy knob of each built-in method that the benchmark sweeps: ``method:
#: (MethodConfig field, values)``; the default value is always run too. The lookup
#: tables' resolution (:attr:`~tactile.estimation.methods.MethodConfig.table_resolution`:
#: a quarter of the standard grid's intervals per axis, the standard grid, twice them)
#: and the inversion's Runge-Kutta steps
#: (:attr:`~tactile.estimation.methods.MethodConfig.inverse_steps`). ``lookup`` polishes
#: the table's values to the solver's (the table is only its Newton start), so a finer
#: grid cannot make it more accurate: it is run coarser only.
KNOBS: dict[str, tuple[str, tuple[float, ...]]] = {
    "ukf": ("table_resolution", (0.25, 1.0, 2.0)),
    "lookup": ("table_resolution", (0.25, 1.0)),
    "inverse": ("inverse_steps", (25, 100, 1000)),
}

Array = NDArray[np.float64]


@dataclass(frozen=True)
class EstimatorConfig:
    """What a benchmark run was asked to do (recorded in the JSON document).

    Parameters
    ----------
    suite : SuiteSpec
    timeout : float
        Budget of one run, s.
    estimators : tuple of (str, str)
        ``(name, source)`` of each estimator, in table order.
    knobs : dict of str to (str, tuple)
        The knobs swept (:data:`KNOBS`), of the built-ins benchmarked.
    """

    suite: SuiteSpec
    timeout: float
    estimators: tuple[tuple[str, str], ...]
    knobs: dict[str, tuple[str, tuple[float, ...]]]


@dataclass(frozen=True)
class Variant:
    """An estimator at one value of its knob: the runs behind one row per family and
    noise level.

    Attributes
    ----------
    method : str
        The estimator's table name.
    factory : Factory
    knob : tuple of (str, float)
        The swept setting and its value; empty for an estimator without a knob.
    default : bool
        Whether it is the estimator as given (at its defaults): the goals' rows.
    """

    method: str
    factory: Factory
    knob: tuple[tuple[str, float], ...] = ()
    default: bool = True

    @property
    def label(self) -> str:
        """``field=value`` of the knob (empty without one)."""
        return _label(dict(self.knob))

    @property
    def key(self) -> dict[str, Any]:
        """What identifies its runs and rows in the document."""
        return {"method": self.method, "knob": dict(self.knob), "default": self.default}


@dataclass(frozen=True)
class RunOutcome:
    """One estimator on one recording (module docstring, "Runs").

    Attributes
    ----------
    status : str
        ``ok``, ``raised``, ``nan``, ``invalid`` or ``timeout``.
    message : str
        Why it failed (empty when ``ok``).
    estimates : tuple of ObstacleEstimate
        The final estimates (empty unless ``ok``), valid ones only.
    frames : int
        Frames fed.
    seconds : float
        Feeding them and asking for the estimates, s (NaN unless ``ok``).
    beliefs : tuple of (float, tuple of ObstacleEstimate)
        Sampled ``(t, estimates)`` when asked for, up to a failure.
    withheld : int
        Tracks of the final estimates without a valid estimate (not in ``estimates``).
    """

    status: str
    message: str
    estimates: tuple[Any, ...]
    frames: int
    seconds: float
    beliefs: tuple[tuple[float, tuple[Any, ...]], ...] = ()
    withheld: int = 0

    @property
    def ok(self) -> bool:
        """Whether the run succeeded."""
        return self.status == "ok"


# ----------------------------------------------------------------------------------------
# estimators
# ----------------------------------------------------------------------------------------


def builtin_estimators(names: Sequence[str] = METHOD_ORDER) -> dict[str, Factory]:
    """The built-in methods by name: their classes are their factories."""
    from tactile.estimation.methods import METHODS

    unknown = [n for n in names if n not in METHODS]
    if unknown:
        raise TactileInputError(f"method: must be one of {', '.join(METHODS)}, got {unknown[0]!r}")
    return {n: METHODS[n] for n in names}


def load_factory(spec: str) -> tuple[str, Factory]:
    """Import ``package.module:Factory`` and return its table name and the factory.

    The attribute may be dotted (``module:Class.make``); the current directory is
    searched too, so ``mine:Factory`` finds ``./mine.py``. The name is the factory's
    ``name`` attribute when it is a string (a class implementing the protocol has one),
    else the attribute's last part.

    Raises
    ------
    TactileInputError
        A malformed spec, a module that does not import (with the error's first line), a
        missing attribute, or one that is not callable.
    """
    module, sep, attr = spec.partition(":")
    if not (sep and module and attr and all(p.isidentifier() for p in attr.split("."))):
        raise TactileInputError(f"--estimator: must be package.module:Factory, got {spec!r}")
    added = os.getcwd() not in sys.path
    if added:
        sys.path.append(os.getcwd())
    try:
        obj: Any = importlib.import_module(module)
    except Exception as exc:  # any import-time error is the user's module's
        first = (str(exc).splitlines() or [""])[0]
        raise TactileInputError(
            f"--estimator: cannot import {module!r}: {type(exc).__name__}: {first}"
        ) from None
    finally:
        if added:
            sys.path.remove(os.getcwd())
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise TactileInputError(f"--estimator: {module!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise TactileInputError(f"--estimator: {spec!r} is not callable (a Factory takes a Setup)")
    name = getattr(obj, "name", None)
    return (name if isinstance(name, str) and name else attr.split(".")[-1]), obj


def _label(knob: Mapping[str, float]) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in knob.items())


def variants(entries: Mapping[str, Factory],
             knobs: Mapping[str, tuple[str, Sequence[float]]]) -> list[Variant]:  # fmt: skip
    """Every estimator at each value of its knob (built-ins only, :data:`KNOBS`), in
    table order: the entries', and within one the knob's values, ascending.

    Raises
    ------
    TactileInputError
        A knob that is not a :class:`~tactile.estimation.methods.MethodConfig` field, or a
        value it rejects.
    """
    from tactile.estimation.methods import METHODS, MethodConfig, factory

    defaults = MethodConfig()
    out = []
    for name, fac in entries.items():
        swept = knobs.get(name) if fac is METHODS.get(name) else None
        if swept is None:
            out.append(Variant(name, fac))
            continue
        knob, values = swept
        if knob not in MethodConfig.__dataclass_fields__:
            raise TactileInputError(f"knobs: {name!r} has no setting {knob!r}")
        default = getattr(defaults, knob)
        for v in sorted({*values, default}):
            change: dict[str, Any] = {knob: v}  # a MethodConfig field
            made = fac if v == default else factory(name, replace(defaults, **change))
            out.append(Variant(name, made, ((knob, v),), v == default))
    return out


def _source(factory: Any) -> str:
    module = getattr(factory, "__module__", None) or "?"
    return f"{module}:{getattr(factory, '__qualname__', type(factory).__qualname__)}"


# ----------------------------------------------------------------------------------------
# one run, with a deadline
# ----------------------------------------------------------------------------------------


class _Overrun(BaseException):
    """A run went past its deadline (a BaseException, so ``except Exception`` in an
    estimator does not swallow it)."""


@contextlib.contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    """Raise :class:`_Overrun` in the main thread after ``seconds`` (Unix ``SIGALRM``).

    Where that is unavailable (not the main thread, no ``setitimer``, or a timer already
    running that must not be disturbed) only the between-frame checks apply.
    """
    usable = (hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
              and signal.getitimer(signal.ITIMER_REAL)[0] == 0.0)  # fmt: skip
    if not usable:
        yield
        return

    def overrun(signum: int, frame: Any) -> None:
        raise _Overrun

    old = signal.signal(signal.SIGALRM, overrun)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


def _withheld(estimate: Any) -> bool:
    """Whether an estimate is a track its estimator reports as having no valid estimate
    (an :class:`ObstacleEstimate` that is not :attr:`~ObstacleEstimate.valid`)."""
    return isinstance(estimate, ObstacleEstimate) and not estimate.valid


def _check_estimates(out: Sequence[Any]) -> tuple[str, str]:
    """``("ok", "")``, or the failure status and message of a run's estimates."""
    for i, e in enumerate(out):
        try:
            x, y = float(e.x), float(e.y)
            r = None if e.radius is None else float(e.radius)
        except (AttributeError, TypeError, ValueError) as exc:
            return "invalid", f"estimate {i}: {type(exc).__name__}: {exc}"
        if not (math.isfinite(x) and math.isfinite(y) and (r is None or math.isfinite(r))):
            return "nan", f"estimate {i}: x={x!r}, y={y!r}, radius={r!r}"
    return "ok", ""


def _where(stage: int, done: int, feed: Sequence[Any]) -> str:
    if stage == 0:
        return "in the factory"
    if stage == 1:
        return f"at frame {done + 1} of {len(feed)}"
    return "in estimates() after the last frame"


def run_estimator(
    factory: Factory, setup: Setup, frames: Frames, *, timeout: float = DEFAULT_TIMEOUT,
    sample_every: int = 0,
) -> RunOutcome:  # fmt: skip
    """Make an estimator, feed it every frame in order, ask for its estimates, in budget.

    Parameters
    ----------
    factory : Factory
        Called with ``setup``.
    setup : Setup
    frames : Frames
    timeout : float
        Budget of the whole run, s (module docstring, "Runs").
    sample_every : int
        Ask for the estimates after every this many frames too (``0``: never); they are
        returned as :attr:`RunOutcome.beliefs`.

    Returns
    -------
    RunOutcome
        Never raises for what the estimator does (``KeyboardInterrupt`` passes through).
    """
    ordered = frames.in_time_order()
    feed = [ordered.frame(k) for k in range(len(ordered))]
    beliefs: list[tuple[float, tuple[Any, ...]]] = []
    done, stage = 0, 0  # stage: 0 the factory, 1 the frames, 2 the final estimates
    gc.collect()  # the earlier runs' garbage is theirs to pay for, not this run's
    deadline = time.perf_counter() + timeout
    try:
        with _alarm(timeout):
            estimator = factory(setup)
            stage = 1
            t0 = time.perf_counter()
            for f in feed:
                estimator.observe(f)
                done += 1
                if time.perf_counter() > deadline:
                    raise _Overrun
                if sample_every and done % sample_every == 0:
                    beliefs.append((f.t, tuple(estimator.estimates())))
            stage = 2
            out = tuple(estimator.estimates())
            seconds = time.perf_counter() - t0
            if time.perf_counter() > deadline:  # where no alarm could stop it (a thread)
                raise _Overrun
    except _Overrun:
        return RunOutcome("timeout", f"over the {timeout:g} s budget {_where(stage, done, feed)}",
                          (), done, math.nan, tuple(beliefs))  # fmt: skip
    except Exception as exc:  # the estimator's failure is reported, not raised
        first = (str(exc).splitlines() or [""])[0]
        return RunOutcome("raised", f"{type(exc).__name__}: {first} ({_where(stage, done, feed)})",
                          (), done, math.nan, tuple(beliefs))  # fmt: skip
    claims = tuple(e for e in out if not _withheld(e))
    status, message = _check_estimates(claims)
    if status != "ok":
        return RunOutcome(status, message, (), done, math.nan, tuple(beliefs))
    if sample_every and feed:
        beliefs.append((feed[-1].t, out))
    return RunOutcome("ok", "", claims, done, seconds, tuple(beliefs), len(out) - len(claims))


# ----------------------------------------------------------------------------------------
# scores
# ----------------------------------------------------------------------------------------


def _score(sweep: Sweep, out: RunOutcome) -> dict[str, Any]:
    """The per-run record's scores (matched pairs, missed, spurious)."""
    if not out.ok:
        return {"estimates": 0, "withheld": 0, "missed": None, "spurious": None,
                "matched": []}  # fmt: skip
    gate = MATCH_GATE * max(w.length for w in sweep.whiskers)
    pairs = []
    for i, j, dist in match(sweep.truth, out.estimates, gate):
        R, L, length = sweep.truth[i, 2], sweep.truth[i, 4], sweep.truth[i, 5]
        r = out.estimates[j].radius
        scored = r is not None and R >= RADIUS_SCORED * L
        pairs.append({"obstacle": i, "estimate": j, "centre_error": dist,
                      "centre_error_pct": 100.0 * dist / L,
                      "centre_error_lw_pct": 100.0 * dist / length,
                      "radius_error_pct": 100.0 * abs(r - R) / R if scored else None})  # fmt: skip
    return {"estimates": len(out.estimates), "withheld": out.withheld,
            "missed": len(sweep.truth) - len(pairs),
            "spurious": len(out.estimates) - len(pairs), "matched": pairs}  # fmt: skip


def _q(values: Sequence[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if len(values) else None


#: Confidence of the intervals on the medians.
CONFIDENCE = 0.95


def median_interval(values: Sequence[float], confidence: float = CONFIDENCE
                    ) -> tuple[float, float] | None:  # fmt: skip
    """A distribution-free confidence interval of the median of ``values``: the order
    statistics ``x_(l), x_(n+1-l)`` with ``l`` the binomial ``(n, 1/2)`` quantile at
    ``(1 - confidence) / 2`` (at least 1: below about six values the interval is the
    range, of lesser confidence). ``None`` for no values."""
    from scipy.stats import binom

    n = len(values)
    if n == 0:
        return None
    x = np.sort(np.asarray(values, dtype=float))
    low = max(int(binom.ppf(0.5 * (1.0 - confidence), n, 0.5)), 1)
    return float(x[low - 1]), float(x[n - low])


def _row(family: str, level: float, variant: Variant, runs: list[dict[str, Any]],
         bounds: dict[tuple[str, int], float]) -> dict[str, Any]:  # fmt: skip
    """One table row from the runs of a family, noise level and variant."""
    ok = [r for r in runs if r["status"] == "ok"]
    pairs = [p for r in ok for p in r["matched"]]
    centre = [p["centre_error_pct"] for p in pairs]
    radius = [p["radius_error_pct"] for p in pairs if p["radius_error_pct"] is not None]
    by_post: dict[tuple[str, int], list[float]] = {}
    for r in ok:
        for p in r["matched"]:
            if (r["sweep"], p["obstacle"]) in bounds:
                by_post.setdefault((r["sweep"], p["obstacle"]), []).append(p["centre_error"])
    ratios = [math.sqrt(np.mean(np.square(e))) / (bounds[k] * level) for k, e in by_post.items()]
    estimates = sum(r["estimates"] for r in ok)
    spurious = sum(r["spurious"] for r in ok)
    return {
        "family": family, "noise": level, **variant.key, "label": variant.label,
        "runs": len(runs), "failed": len(runs) - len(ok),
        "us_per_frame": _q([r["us_per_frame"] for r in ok], 50),
        "us_per_contact": _q([r["us_per_contact"] for r in ok], 50),
        "centre_median_pct": _q(centre, 50), "centre_p95_pct": _q(centre, 95),
        "centre_median_ci": median_interval(centre),
        "centre_median_lw_pct": _q([p["centre_error_lw_pct"] for p in pairs], 50),
        "radius_median_pct": _q(radius, 50), "radius_p95_pct": _q(radius, 95),
        "rms_over_crlb": _q(ratios, 50), "rms_over_crlb_ci": median_interval(ratios),
        "obstacles": sum(len(r["matched"]) + r["missed"] for r in ok),
        "missed": sum(r["missed"] for r in ok), "spurious": spurious,
        "spurious_pct": 100.0 * spurious / estimates if estimates else None,
    }  # fmt: skip


#: The families the goals are checked on, in table order: the single posts of the
#: uniform whisker (whisked, translated), of the tapered and of the curved one, and the
#: robots that drive while they whisk.
GOAL_FAMILIES = ("whisk", "translate", "taper", "curve", "drive")

_WHISKED = ("whisk", "taper", "curve")
_TABLED = ("whisk", "translate", "taper", "curve")

#: The goals, checked on the ``ukf`` rows at the defaults: (key, goal, target, "max" if
#: the value must not exceed it, the families it is checked on). ``classic`` models
#: straight whiskers only, so the goal against it is not measured on ``curve``.
GOALS = (
    ("centre_1pct", "median centre error at 1% noise, % of L", 1.0, "max", _WHISKED),
    ("centre_01pct", "median centre error at 0.1% noise, % of L", 0.1, "max", _WHISKED),
    ("radius_1pct", "median radius error at 1% noise (R >= 0.05 L), %", 10.0, "max", _WHISKED),
    ("radius_01pct", "median radius error at 0.1% noise (R >= 0.05 L), %", 1.0, "max",
     _WHISKED),
    ("rms_over_crlb", "RMS / CRLB, largest over noise levels", 1.2, "max", GOAL_FAMILIES),
    ("versus_classic", "classic / ukf median centre error, least over noise levels", 5.0,
     "min", _WHISKED),
    ("us_per_contact", "time per frame per whisker in contact, largest over noise levels, us",
     100.0, "max", _TABLED),
    ("us_per_contact", "time per frame per whisker in contact, largest over noise levels, us",
     150.0, "max", ("drive",)),
    ("centre_lw_1pct", "median centre error at 1% noise, % of L_w", 0.5, "max", ("drive",)),
    ("radius_1pct", "median radius error at 1% noise (R >= 0.05 L), %", 5.0, "max", ("drive",)),
    ("missed_1pct", "missed posts (touched for 10 frames or more) at 1% noise", 0.0, "max",
     ("drive",)),
    ("spurious_1pct", "spurious tracks at 1% noise, % of the tracks", 2.0, "max", ("drive",)),
)  # fmt: skip


def _goals(rows: list[dict[str, Any]], family: str) -> list[dict[str, Any]]:
    def get(method: str, level: float | None, key: str) -> list[float | None]:
        return [r[key] for r in rows if r["family"] == family and r["method"] == method
                and r["default"]
                and (level is None or math.isclose(r["noise"], level))]  # fmt: skip

    def one(values: list[float | None]) -> float | None:
        return values[0] if values else None

    def worst(values: list[float | None], pick: Any) -> float | None:
        return None if not values or None in values else float(pick(values))

    ukf, classic = get("ukf", None, "centre_median_pct"), get("classic", None, "centre_median_pct")
    versus = None
    if ukf and len(ukf) == len(classic) and None not in ukf + classic and all(ukf):
        versus = min(c / u for c, u in zip(classic, ukf, strict=True))  # type: ignore[operator]
    measured = {
        "centre_1pct": one(get("ukf", 0.01, "centre_median_pct")),
        "centre_01pct": one(get("ukf", 0.001, "centre_median_pct")),
        "radius_1pct": one(get("ukf", 0.01, "radius_median_pct")),
        "radius_01pct": one(get("ukf", 0.001, "radius_median_pct")),
        "rms_over_crlb": worst(get("ukf", None, "rms_over_crlb"), max),
        "versus_classic": versus,
        "us_per_contact": worst(get("ukf", None, "us_per_contact"), max),
        "centre_lw_1pct": one(get("ukf", 0.01, "centre_median_lw_pct")),
        "missed_1pct": one(get("ukf", 0.01, "missed")),
        "spurious_1pct": one(get("ukf", 0.01, "spurious_pct")),
    }
    out = []
    for key, goal, target, kind, families in GOALS:
        if family not in families:
            continue
        v = measured[key]
        met = None if v is None else bool(v <= target if kind == "max" else v >= target)
        out.append({"family": family, "key": key, "goal": goal, "target": target,
                    "measured": v, "met": met})  # fmt: skip
    return out


# ----------------------------------------------------------------------------------------
# the benchmark
# ----------------------------------------------------------------------------------------


def _setup(sweep: Sweep, level: float) -> Setup:
    return Setup(sweep.whiskers, sweep.noise(level), mu=sweep.mu)


def _entries(estimators: Mapping[str, Factory], builtins: Sequence[str]) -> dict[str, Factory]:
    entries = builtin_estimators(builtins)
    for name, fac in estimators.items():
        if not (isinstance(name, str) and name):
            raise TactileInputError(f"estimator name: must be a non-empty string, got {name!r}")
        if name in entries:
            raise TactileInputError(f"estimator name: {name!r} is used twice (rename one)")
        if not callable(fac):
            raise TactileInputError(f"estimator {name!r}: factory must be callable, got {fac!r}")
        entries[name] = fac
    return entries


def estimator_benchmark(
    estimators: Mapping[str, Factory] | None = None,
    *,
    suite: SuiteSpec | str = "standard",
    builtins: Sequence[str] = METHOD_ORDER,
    timeout: float = DEFAULT_TIMEOUT,
    rrd: str | os.PathLike[str] | None = None,
    directory: str | os.PathLike[str] | None = None,
    knobs: Mapping[str, tuple[str, Sequence[float]]] | None = None,
    engine: Engine | None = None,
) -> dict[str, Any]:
    """Run estimators on a suite and return the results document (module docstring).

    Parameters
    ----------
    estimators : mapping of str to Factory, optional
        The user's estimators by table name, after the built-ins.
    suite : SuiteSpec or {"quick", "standard"}
        The suite (:data:`tactile.bench.suite.SUITES`).
    builtins : sequence of str
        Built-in methods to include (any of :data:`METHOD_ORDER`; ``()`` for none).
    timeout : float
        Budget of one run, s.
    rrd : path-like, optional
        Also write the beliefs beside the truth to this recording (``.rrd``).
    directory : path-like, optional
        Suite cache directory (default: the user cache, :mod:`tactile.bench.suite`).
    knobs : mapping of str to (str, sequence of float), optional
        The built-ins' knobs to sweep, ``method: (MethodConfig field, values)``
        (default :data:`KNOBS`; ``{}``: every method at its defaults only).
    engine : tactile.cluster.Engine, optional
        Where the runs go (module docstring, "On a cluster"); default: this process.

    Returns
    -------
    dict
        JSON-ready: the keys of the module docstring; values that could not be
        measured (NaN) are ``None``.

    Raises
    ------
    TactileInputError
        An unknown suite or method, a duplicate or empty name, a factory that is not
        callable, a ``timeout`` that is not > 0, an unwritable ``rrd``, or a knob the
        config does not have or a value it rejects; all before any work.

    Examples
    --------
    >>> doc = estimator_benchmark({"mine": MyEstimator}, suite="quick")  # doctest: +SKIP
    >>> print(format_estimator_report(doc))  # doctest: +SKIP
    """
    from tactile.progress import Progress

    timeout = check_positive("timeout", timeout)
    spec = suite if isinstance(suite, SuiteSpec) else SUITES.get(suite)
    if spec is None:
        raise TactileInputError(f"suite: must be one of {', '.join(SUITES)}, got {suite!r}")
    entries = _entries(dict(estimators or {}), builtins)
    if not entries:
        raise TactileInputError("estimators: nothing to benchmark (no built-ins, none given)")
    if rrd is not None:
        from tactile.recording import check_recording_path

        check_recording_path(rrd, name="rrd")
    knobs = KNOBS if knobs is None else knobs
    rows_of = variants(entries, knobs)
    swept = {n: (k, tuple(v)) for n, (k, v) in knobs.items() if n in entries}
    config = EstimatorConfig(
        spec, timeout, tuple((n, _source(f)) for n, f in entries.items()), swept
    )
    doc = document("estimator", config, spec.name == "quick")
    engine = SERIAL if engine is None else engine
    with engine.open() as cluster:
        t0 = time.perf_counter()
        loaded = load_suite(spec, directory=directory, cluster=cluster,
                            progress=Progress("bench estimator: suite", 0))  # fmt: skip
        doc["suite"] = {"name": spec.name, "version": SUITE_VERSION, "key": loaded.key,
                        "cached": loaded.cached, "sweeps": len(loaded.sweeps),
                        "seconds": time.perf_counter() - t0}  # fmt: skip
        sweeps = loaded.sweeps
        doc["warmup"], runs = _runs(cluster, sweeps, rows_of, spec, timeout)
    from tactile.estimation.crlb import centre_rms_bound

    bounds = {(s.name, k): centre_rms_bound(b) for s in sweeps for k, b in enumerate(s.bound)
              if np.all(np.isfinite(b))}  # fmt: skip
    grouped: dict[tuple[str, float, str, str], list[dict[str, Any]]] = {}
    for r in runs:
        grouped.setdefault((r["family"], r["noise"], r["method"], repr(r["knob"])), []).append(r)
    rows = []
    for family in FAMILIES:
        for level in spec.levels:
            for v in rows_of:
                mine = grouped.get((family, level, v.method, repr(dict(v.knob))))
                if mine:
                    rows.append(_row(family, level, v, mine, bounds))
    doc["rows"] = rows
    doc["goals"] = [g for family in GOAL_FAMILIES for g in _goals(rows, family)]
    doc["runs"] = runs
    if rrd is not None:
        _record(rrd, sweeps, spec.levels[len(spec.levels) // 2], entries, timeout)
    report: dict[str, Any] = clean(finished(doc))
    return report


def _runs(cluster: Any, sweeps: Sequence[Sweep], rows_of: Sequence[Variant], spec: SuiteSpec,
          timeout: float) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:  # fmt: skip
    """The warm-ups' records and the runs' (module docstring, "Runs" and "On a cluster")."""
    from tactile.progress import Progress

    firsts: dict[str, int] = {}
    for i, sweep in enumerate(sweeps):
        firsts.setdefault(sweep.family, i)
    # Warm-up on each family's first sweep: one-time costs (each motion's tables), not
    # charged to a sweep (on a cluster, each worker process's, inside its first runs).
    warmup = []
    for v in rows_of if cluster is None else ():
        t1 = time.perf_counter()
        for first in firsts.values():
            _warm_up(v, sweeps[first], spec.levels[0], timeout)
        warmup.append({**v.key, "label": v.label, "seconds": time.perf_counter() - t1})
    tasks = [(i, level, draw, k) for i, sweep in enumerate(sweeps) for level in spec.levels
             for draw in range(spec.draws)
             for k, v in enumerate(rows_of) if v in _swept(rows_of, sweep)]  # fmt: skip
    shared = {"sweeps": sweeps, "variants": rows_of, "firsts": firsts,
              "levels": spec.levels, "timeout": timeout,
              "token": None if cluster is None else uuid.uuid4().hex}  # fmt: skip
    progress = Progress("bench estimator", len(tasks))
    runs = map_tasks(cluster, _run_task, tasks, shared=shared, progress=progress)
    progress.close()
    return warmup, runs


def _warm_up(v: Variant, first: Sweep, level: float, timeout: float) -> None:
    """The untimed, unscored warm-up run of ``v`` on a family's first sweep."""
    if v in _swept([v], first):
        run_estimator(v.factory, _setup(first, level), first.noisy(level, 0),
                      timeout=WARMUP_FACTOR * timeout)  # fmt: skip


#: The warm-ups done in this process, by benchmark token, variant and family (a cluster's
#: worker process warms up inside its first run of each).
_WARMED: set[tuple[str, int, str]] = set()


def _run_task(item: tuple[int, float, int, int], *, sweeps: Sequence[Sweep],
              variants: Sequence[Variant], firsts: Mapping[str, int], levels: Sequence[float],
              timeout: float, token: str | None) -> dict[str, Any]:  # fmt: skip
    """One run's record: variant ``k`` on sweep ``i`` at ``level``, draw ``draw``
    (``item``); a task of :func:`tactile.cluster.map_tasks`. With a ``token`` (a run on a
    cluster) the variant is first warmed up on the family's first sweep, once per process."""
    i, level, draw, k = item
    sweep, v = sweeps[i], variants[k]
    if token is not None and (token, k, sweep.family) not in _WARMED:
        _warm_up(v, sweeps[firsts[sweep.family]], levels[0], timeout)
        _WARMED.add((token, k, sweep.family))
    out = run_estimator(v.factory, _setup(sweep, level), sweep.noisy(level, draw),
                        timeout=timeout)  # fmt: skip
    return {
        **v.key, "sweep": sweep.name, "family": sweep.family,
        "noise": level, "draw": draw, "status": out.status,
        "message": out.message, "frames": out.frames,
        "us_per_frame": 1e6 * out.seconds / max(out.frames, 1),
        "us_per_contact": 1e6 * out.seconds / max(sweep.contact_rows, 1),
        **_score(sweep, out),
    }  # fmt: skip


def _swept(rows_of: Sequence[Variant], sweep: Sweep) -> list[Variant]:
    """The variants run on ``sweep``: all; only the defaults on a tapered or curved
    whisk (a coarser or finer table of its own would take minutes to build) and on a
    drive (whose episodes use the exact model, not the tables the knobs set), and not
    ``classic`` on a curved whisker, which it refuses."""
    shaped = sweep.family in ("taper", "curve", "drive")
    curved = sweep.whiskers[0].rest_curvature != 0.0
    return [
        v for v in rows_of if (v.default or not shaped) and not (v.method == "classic" and curved)
    ]


def _record(path: Any, sweeps: Sequence[Sweep], level: float, entries: Mapping[str, Factory],
            timeout: float) -> None:  # fmt: skip
    """The recording's belief pass (module docstring, "Recording")."""
    from tactile.recording import write_beliefs

    panels = []
    for sweep in sweeps:
        frames = sweep.noisy(level, 0)
        every = max(1, len(frames) // BELIEF_SAMPLES)
        beliefs = []
        for name, fac in entries.items():
            out = run_estimator(fac, _setup(sweep, level), frames, timeout=timeout,
                                sample_every=every)  # fmt: skip
            for t, estimates in out.beliefs:
                drawn = [e for e in estimates
                         if not _withheld(e) and _check_estimates([e])[0] == "ok"]  # fmt: skip
                beliefs.append((t, name, drawn))
        panels.append((sweep.name, sweep.truth[:, :3], beliefs))
    write_beliefs(path, panels, title=f"tactile bench estimator: noise {100 * level:g}% of "
                  "full scale, first draw")  # fmt: skip


# ----------------------------------------------------------------------------------------
# the report
# ----------------------------------------------------------------------------------------


def _knob(r: dict[str, Any]) -> str:
    """A row's or run's knob cell: ``field=value``, starred at the default; ``-`` for none."""
    label = _label(r["knob"])
    return (label + " *" if r["default"] else label) if label else "-"


#: Each family's table title.
TITLES = {
    "whisk": "Whisked single posts (rotation about the base)",
    "translate": "Translation passes (single posts)",
    "field": "Post fields (several posts, two whisks)",
    "taper": "Tapered whisker (rat preset), whisked single posts",
    "curve": "Curved tapered whisker (rat preset, kappa0 L_w = 1), whisked single posts",
    "drive": "Robots driving straight or on arcs while whisking (1-5 whiskers, 1-4 posts)",
}

#: Where each goal family's goals are read, for the goal tables' titles.
_GOAL_PLACES = {"whisk": "the whisked posts", "translate": "the translation passes",
                "taper": "the tapered whisker's whisked posts",
                "curve": "the curved whisker's whisked posts",
                "drive": "the driving robots"}  # fmt: skip


def _preamble(doc: dict[str, Any]) -> list[str]:
    """The heading, the suite and the estimators of a report."""
    s = doc["suite"]
    names = ", ".join(f"{n} ({src})" for n, src in doc["config"]["estimators"])
    return [
        *heading(doc),
        f"suite {s['name']} v{s['version']} ({s['sweeps']} sweeps, key {s['key']}, "
        f"{'from the cache' if s['cached'] else 'generated'} in {s['seconds']:.1f} s); "
        f"budget {doc['config']['timeout']:g} s per run",
        f"estimators: {names}",
        "",
    ]


def _interval(ci: Sequence[float] | None) -> str:
    """A confidence interval's cell, ``lo-hi`` (``-`` for none)."""
    return "-" if ci is None else f"{cell(ci[0])}-{cell(ci[1])}"


def _target_cell(g: dict[str, Any]) -> str:
    return ("<= " if g["key"] != "versus_classic" else ">= ") + f"{g['target']:g}"


def format_estimator_report(doc: dict[str, Any]) -> str:
    """The document as plain-text tables: one per family, then goals and failures."""
    parts = _preamble(doc)
    columns = [
        ("noise", lambda r: f"{100 * r['noise']:g}%", ""),
        column("method", "method"),
        ("knob", _knob, ""),
        column("us/frame", "us_per_frame"),
        column("us/contact", "us_per_contact"),
        column("centre med %L", "centre_median_pct"),
        column("centre p95 %L", "centre_p95_pct"),
        ("centre med CI", lambda r: _interval(r["centre_median_ci"]), ""),
        column("radius med %", "radius_median_pct"),
        column("radius p95 %", "radius_p95_pct"),
        column("RMS/CRLB", "rms_over_crlb"),
        ("RMS/CRLB CI", lambda r: _interval(r["rms_over_crlb_ci"]), ""),
        ("missed", lambda r: f"{r['missed']}/{r['obstacles']}", ""),
        column("spurious", "spurious"),
        ("failed", lambda r: f"{r['failed']}/{r['runs']}", ""),
    ]
    for family in FAMILIES:
        rows = [r for r in doc["rows"] if r["family"] == family]
        if rows:
            parts.append(table(TITLES[family], columns, rows, [], text=3))
    notes = [
        "knob: the accuracy setting swept (MethodConfig; * its default, the row the goals "
        "read): table_resolution, the lookup tables' nodes per axis relative to the standard "
        "grid; inverse_steps, the inversion's Runge-Kutta steps over the whisker.",
        "centre error: % of the obstacle's L (base to contact at first touch); radius error: "
        "% of R, obstacles with R >= 0.05 L; errors over matched pairs (Hungarian; an "
        f"estimate within {MATCH_GATE:g} L_w of the obstacle's boundary).",
        "RMS/CRLB: median over the sweeps' obstacles of the RMS centre error over draws / "
        "the Cramer-Rao bound's; us/frame: median over runs of the time per frame (all "
        "frames, free ones included); us/contact: per frame and whisker in contact.",
        f"CI: the {100 * CONFIDENCE:g}% confidence interval of the median before it "
        "(order statistics; the range below six values).",
        "missed: true obstacles without a match / all, over successful runs; spurious: "
        "estimates without a match; failed: runs that raised, gave NaN or overran.",
    ]
    warm = [w for w in doc["warmup"] if w["label"]]
    if warm:
        notes.append("warm-up run (untimed above; loading, or building, the tables "
                     "included): " + ", ".join(f"{w['method']} {w['label']} "
                                               f"{w['seconds']:.1f} s" for w in warm))  # fmt: skip
    parts.append("\n".join(notes) + "\n")
    for family in GOAL_FAMILIES:
        goals = [g for g in doc["goals"] if g["measured"] is not None and g["family"] == family]
        if not goals:
            continue
        parts.append(table(f"Goals, ukf on {_GOAL_PLACES[family]}", [
            column("goal", "goal"),
            ("target", _target_cell, ""),
            column("measured", "measured"),
            column("met", "met"),
        ], goals, []))  # fmt: skip
    failed = [r for r in doc["runs"] if r["status"] != "ok"]
    if failed:
        lines = [f"Failed runs: {len(failed)}"]
        lines += [f"  {r['method']}{'' if r['default'] else ' ' + _knob(r)} on {r['sweep']} "
                  f"(noise {100 * r['noise']:g}%, draw {r['draw']}): {r['status']}: "
                  f"{r['message']}" for r in failed[:20]]  # fmt: skip
        if len(failed) > 20:
            lines.append(f"  ... and {len(failed) - 20} more (see --json)")
        parts.append("\n".join(lines) + "\n")
    return "\n".join(parts)


def _summary_rows(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per family and method from its default rows (one per noise level)."""
    out = []
    for family in FAMILIES:
        rows = [r for r in doc["rows"] if r["family"] == family and r["default"]]
        for method in dict.fromkeys(r["method"] for r in rows):
            mine = [r for r in rows if r["method"] == method]
            at = {f"{100 * r['noise']:g}": r for r in mine}
            times = [r["us_per_frame"] for r in mine if r["us_per_frame"] is not None]
            contact = [r["us_per_contact"] for r in mine if r["us_per_contact"] is not None]
            ratios = [r["rms_over_crlb"] for r in mine if r["rms_over_crlb"] is not None]
            out.append({
                "family": family, "method": method,
                "us_per_frame": max(times) if times else None,
                "us_per_contact": max(contact) if contact else None,
                **{f"centre_{k}": r["centre_median_pct"] for k, r in at.items()},
                "radius_1": at["1"]["radius_median_pct"] if "1" in at else None,
                "rms_over_crlb": max(ratios) if ratios else None,
                "missed": sum(r["missed"] for r in mine),
                "obstacles": sum(r["obstacles"] for r in mine),
                "spurious": sum(r["spurious"] for r in mine),
                "failed": sum(r["failed"] for r in mine), "runs": sum(r["runs"] for r in mine),
            })  # fmt: skip
    return out


def format_estimator_summary(doc: dict[str, Any]) -> str:
    """The document in two tables, for BENCHMARKS.md: each family's methods at their
    defaults over the noise levels, and the goals by family (the knob sweep, the 95th
    percentiles and the failures are in :func:`format_estimator_report`)."""
    rows = _summary_rows(doc)
    levels = sorted({f"{100 * r['noise']:g}" for r in doc["rows"]}, key=float)
    columns = [
        column("family", "family"),
        column("method", "method"),
        column("us/frame", "us_per_frame"),
        column("us/contact", "us_per_contact"),
        *((f"centre %L @{k}%", (lambda r, k=k: r.get(f"centre_{k}")), ".3g") for k in levels),
        column("radius % @1%", "radius_1"),
        column("RMS/CRLB", "rms_over_crlb"),
        ("missed", lambda r: f"{r['missed']}/{r['obstacles']}", ""),
        column("spurious", "spurious"),
        ("failed", lambda r: f"{r['failed']}/{r['runs']}", ""),
    ]
    notes = [
        "Methods at their defaults. us/frame, us/contact (per frame and whisker in "
        "contact) and RMS/CRLB: the largest over the noise levels; centre %L: median "
        "centre error, % of the obstacle's L, at each noise level; radius % @1%: median "
        "radius error at 1% noise (R >= 0.05 L); missed, spurious and failed: summed over "
        "the noise levels.",
    ]
    families = [f for f in GOAL_FAMILIES if any(g["family"] == f and g["measured"] is not None
                                                for g in doc["goals"])]  # fmt: skip
    by_key = {(g["family"], g["key"], g["target"]): g for g in doc["goals"]}

    def measured(family: str) -> Any:
        def get(g: dict[str, Any]) -> str:
            mine = by_key.get((family, g["key"], g["target"]))
            if mine is None or mine["measured"] is None:
                return "-"
            return f"{cell(mine['measured'])} {'yes' if mine['met'] else 'NO'}"
        return get

    goals = list({(g["key"], g["target"]): g for g in doc["goals"]}.values())
    goal_columns = [column("goal (ukf)", "goal"), ("target", _target_cell, ""),
                    *((f, measured(f), "") for f in families)]  # fmt: skip
    return "\n".join([
        *_preamble(doc),
        table("Each family's methods at their defaults", columns, rows, notes, text=2),
        table("Goals, ukf at its defaults, by family (measured, met; - not a goal there)",
              goal_columns, goals, []),
    ])
