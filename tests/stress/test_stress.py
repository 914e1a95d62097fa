"""Numerical-stability stress suite: seeded configurations over the whole parameter box.

Every configuration (:class:`tactile.bench.stress.StressCase`) is solved by a full sweep to
detachment, a sweep at requested controls (log-spaced from ``1e-10``, fractions of the
end control, through a reversal), and the SI front end, each under a wall-clock guard.
It passes when it converges with every state passing independent checks, or ends in a
typed failure (``success=False`` or blocked, with a message); it fails on an exception,
a NaN, a hang, or a claimed success with a bad state (see :mod:`tactile.bench.stress`).

Nondimensional: ``EI = 1``, ``L = 1``; disk centre ``(1, m)``, radius ``m``, on the
whisker's left; controls are ``d`` (translation, ``L``) or ``theta0`` (rotation, rad).

The large run (2000 configurations) is opt-in: ``pytest tests/stress --stress-full``.
Named regression tests at the end reproduce, in their smallest form, library failures
the suite found; all are fixed, and they guard against their return (the n = 500 run's
own regressions are in tests/mechanics/test_regressions.py, in the default run).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest
from hypothesis import given, settings

from tactile.bench import stress
from tactile.bench.stress import (
    CATEGORIES,
    HARD_CASES,
    Outcome,
    StressCase,
    check_states,
    random_cases,
    run_case,
    summarise,
)
from tactile.mechanics.continuation import solve_small
from tactile.mechanics.drive import Rotation, Translation
from tactile.mechanics.quasistatic import ContactProblem, sweep
from tactile.whisker import Whisker
from tests import strategies

from . import tables

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow

DEFAULT_N, DEFAULT_SEED = 60, 0
FULL_N, FULL_SEED = 2000, 1

DEFAULT_CASES = random_cases(DEFAULT_N, DEFAULT_SEED)


def _explain(o: Outcome) -> str:
    return (
        f"{o.category} after {o.elapsed:.2f} s: {o.message}\n"
        f"  case: {o.case!r}\n  problem: {o.case.reproduction()}"
    )


# -- the default run -----------------------------------------------------------------------


@pytest.mark.parametrize("case", DEFAULT_CASES, ids=[c.label() for c in DEFAULT_CASES])
def test_random_configuration(case, stress_report):
    outcome = run_case(case)
    stress_report(f"default ({DEFAULT_N} configurations, seed {DEFAULT_SEED})", outcome)
    assert outcome.ok, _explain(outcome)


def _wrapped(o: Outcome, words: str = "wrap:") -> bool:
    """Blocked by a second contact with the obstacle, the message containing ``words``."""
    return o.category == "blocked" and "wrap:" in o.message and words in o.message


#: What each named case must show besides passing (the difficulty it is named for).
EXPECT = {
    "tangent-through-vertical": lambda o: o.max_abs_angle > math.pi / 2,
    "tangent-through-vertical-mu": lambda o: o.max_abs_angle > math.pi / 2,
    "obstacle-at-base-m2": lambda o: o.category == "blocked",
    "obstacle-at-base-m5": lambda o: o.category == "blocked",
    "tip-at-pull-off": lambda o: o.detachment == "pull-off",
    "tip-fold-translation": lambda o: o.detachment == "pull-off",
    "past-fold-rotation": lambda o: o.detachment == "slip-off",
    "near-fold-rotation": lambda o: o.detachment == "slip-off",
    "tiny-loads-translation": lambda o: o.states > 0,
    "tiny-loads-rotation": lambda o: o.states > 0,
    "tiny-loads-friction": lambda o: o.states > 0,
    "tiny-loads-big-disk": lambda o: o.states > 0,
    "near-fold-big-disk": lambda o: o.detachment == "slip-off",
    "huge-friction-winds-round-disk": lambda o: _wrapped(o),
    "huge-friction-winds-round-point": lambda o: _wrapped(o, "sweeps across"),
    "wrap-big-disk": lambda o: _wrapped(o, "second time"),
    "wrap-small-disk": lambda o: _wrapped(o),
    "wrap-after-reversal": lambda o: _wrapped(o, "reversed sweep: wrap:"),
}


@pytest.mark.parametrize("name", sorted(HARD_CASES))
def test_hard_case(name, stress_report):
    outcome = run_case(HARD_CASES[name])
    stress_report("named hard cases", outcome)
    assert outcome.ok, _explain(outcome)
    if name in EXPECT:
        assert EXPECT[name](outcome), _explain(outcome)


# -- the large run (opt-in) ------------------------------------------------------------------


@pytest.mark.stress_full
def test_full_run(stress_report):
    bad = []
    for case in random_cases(FULL_N, FULL_SEED):
        outcome = run_case(case)
        stress_report(f"full ({FULL_N} configurations, seed {FULL_SEED})", outcome)
        if not outcome.ok:
            bad.append(outcome)
    assert not bad, f"{len(bad)} configurations failed:\n" + "\n".join(map(_explain, bad))


# -- the harness itself ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def good_sweep():
    problem = ContactProblem(Translation(0.3), 3.0, 0.2)
    return problem, sweep(problem, at=[0.2, 1.0, 2.0])


def test_checks_pass_on_good_states(good_sweep):
    problem, res = good_sweep
    assert check_states("translation", 0.3, 0.2, 3.0, res.points, shoot=range(3)) == []


@pytest.mark.parametrize(
    ("field", "change", "words"),
    [
        ("chord", lambda ld: (ld.chord[0] + 1e-7, ld.chord[1]), "off the disk"),
        ("contact_angle", lambda ld: ld.contact_angle + 1e-7, "not tangent"),
        ("normal_force", lambda ld: ld.normal_force * (1 + 1e-7), "N="),
        ("friction_force", lambda ld: ld.friction_force * 1.01, "friction cone"),
        ("M", lambda ld: ld.M * (1 + 1e-7), "M="),
        ("Fx", lambda ld: ld.Fx * (1 + 1e-7), "F . n"),
    ],
)
def test_checks_catch_a_corrupted_state(good_sweep, field, change, words):
    _, res = good_sweep
    p = res.points[1]
    bad = p._replace(loads=p.loads._replace(**{field: change(p.loads)}))
    found = check_states("translation", 0.3, 0.2, 3.0, [bad], shoot=[0])
    assert any(words in line for line in found), found


def test_elastica_integration_catches_inconsistent_loads(good_sweep):
    """Loads that agree with each other but not with any elastica: chord moved, and the
    moment moved with it so that ``M = chord x F`` still holds."""
    _, res = good_sweep
    p = res.points[1]
    ld = p.loads
    chord = (ld.chord[0], ld.chord[1] + 1e-6)
    moved = ld._replace(chord=chord, M=chord[0] * ld.Fy - chord[1] * ld.Fx)
    found = check_states("translation", 0.0, 0.2, 3.0, [p._replace(loads=moved)], shoot=[0])
    assert any("integrated elastica" in line for line in found), found


def _fake(monkeypatch, fn):
    monkeypatch.setattr(stress, "sweep", fn)


def test_run_case_classifies_an_exception(monkeypatch):
    def boom(problem, **kw):
        raise ZeroDivisionError("boom")

    _fake(monkeypatch, boom)
    o = run_case(StressCase("rotation", 0.1, 0.2, 3.0))
    assert o.category == "exception" and "ZeroDivisionError: boom" in o.message


def test_run_case_classifies_a_hang(monkeypatch):
    def slow(problem, **kw):
        while True:
            time.sleep(0.01)

    _fake(monkeypatch, slow)
    t0 = time.perf_counter()
    o = run_case(StressCase("rotation", 0.1, 0.2, 3.0), timeout=0.2)
    assert o.category == "hang" and time.perf_counter() - t0 < 5.0


def test_run_case_classifies_nan_and_typed_failures(monkeypatch):
    real = sweep
    problem = ContactProblem(Rotation(0.1), 3.0, 0.2)
    good = real(problem)
    p = good.points[3]
    nan_point = p._replace(loads=p.loads._replace(M=math.nan))
    with_nan = type(good)(**{**good.__dict__, "points": (*good.points[:3], nan_point)})
    failed = type(good)(**{**good.__dict__, "success": False, "status": 2, "message": "why"})
    silent = type(good)(**{**good.__dict__, "success": False, "status": 2, "message": ""})
    for result, category in (
        (with_nan, "nan"),
        (failed, "reported-failure"),
        (silent, "bad-state"),
    ):
        _fake(monkeypatch, lambda problem, r=result, **kw: r)
        assert run_case(StressCase("rotation", 0.1, 0.2, 3.0)).category == category


def test_run_case_compares_si_with_nondimensional(monkeypatch):
    case = HARD_CASES["si-stiff-large"]
    assert run_case(case).category == "converged"
    real = stress.contact_history

    def off(*args, **kw):
        h = real(*args, **kw)
        return dataclasses.replace(h, M=h.M * (1 + 1e-9))

    monkeypatch.setattr(stress, "contact_history", off)
    o = run_case(case)
    assert o.category == "bad-state" and "SI" in o.message and " M:" in o.message


def test_run_case_flags_a_detachment_before_the_reversal(monkeypatch):
    real = sweep

    def early_fold(problem, **kw):
        res = real(problem, **kw)
        if problem.drive.reverse_at is None or "at" in kw:
            return res
        points = list(res.points)
        points[2] = points[2]._replace(event="fold")
        return type(res)(**{**res.__dict__, "points": tuple(points)})

    monkeypatch.setattr(stress, "sweep", early_fold)
    o = run_case(StressCase("rotation", 0.1, 0.0, 3.0, reverse_fraction=0.5))
    assert o.category == "bad-state" and "before the reversal" in o.message


def test_summary_counts_every_configuration():
    outcomes = [run_case(HARD_CASES[n]) for n in ("tiny-loads-rotation", "obstacle-at-base-m2")]
    s = summarise(outcomes)
    assert s.total == 2 and sum(n for _, n in s.counts) == 2
    assert [c for c, _ in s.counts] == list(CATEGORIES)
    assert s.count("converged") == 1 and s.count("blocked") == 1
    table = s.table()
    assert "| tried | 2 |" in table and "pins the whisker" in table


def test_random_cases_are_seeded_and_inside_the_box():
    a, b = random_cases(50, 7), random_cases(50, 7)
    assert a == b and a != random_cases(50, 8)
    for c in a:
        assert 0.0 <= c.m <= 5.0 and 0.0 <= c.mu <= 2.0 and 1.0 < c.length <= 1e4
        assert all(0.0 < f < 1.0 for f in c.fractions)


@settings(max_examples=60, deadline=None)
@given(strategies.cases())
def test_strategies_stay_inside_the_box(case):
    assert case.mode in ("translation", "rotation")
    assert 0.0 <= case.m <= 5.0 and 0.0 <= case.mu <= 2.0 and 1.0 < case.length <= 1e4
    assert all(1e-10 <= x <= 1e-3 for x in case.controls)
    ContactProblem(stress.MODES[case.mode](case.m), case.length, case.mu)
    if case.si is not None:
        EI, L = case.si
        assert 1e-12 <= EI <= 1e3 and 1e-4 <= L <= 10.0
        Whisker(case.length * L, EI)


# -- regression: library failures found by this suite, in their smallest form -------------------


def test_requested_control_just_before_the_fold():
    """``at`` just before slip-off raised OverflowError (Newton at fixed control started
    at the fold, where the Jacobian is singular)."""
    problem = ContactProblem(Rotation(0.3), 3.0, 0.2)
    fold = sweep(problem).detachment.control
    res = sweep(problem, at=[fold * (1 - 1e-6)])
    assert res.success and len(res.points) == 1, res.message
    assert res.points[0].control == fold * (1 - 1e-6)


def test_reversal_lands_on_the_kink():
    """A frictionless reversal must retract elastically to control 0. It raised ValueError
    from brentq (landing on the kink, the tangent takes the post-kink drive rate, so the
    fold event fires spuriously and cannot be bracketed); with the crossing accepted at
    the far end it reports a slip-off fold at the kink instead."""
    res = sweep(ContactProblem(Translation(0.0, reverse_at=0.2), 3.0, 0.0))
    assert res.success, res.message
    assert [p.event for p in res.points if p.event == "fold"] == [], res.detachment
    assert res.points[-1].control == pytest.approx(0.0, abs=1e-12), res.detachment


def test_reversal_with_point_obstacle():
    """With ``m = 0`` and friction the reversal failed ("step fell below"): stick fires
    just before the kink and slide+ right after it, still before the kink."""
    res = sweep(ContactProblem(Translation(0.0, reverse_at=0.5), 3.0, 0.2))
    assert res.success, res.message


def test_repeated_requested_control():
    """Asking for the same control twice raised LinAlgError in the work quadrature (a
    zero-length interval)."""
    res = sweep(ContactProblem(Translation(0.0), 3.0, 0.0), at=[1e-10, 1e-10])
    assert res.success and len(res.points) == 2
    assert np.all(np.isfinite(res.work))


def test_work_is_finite_when_the_tip_phase_is_inadmissible_at_once():
    """Pull-off and tip-wrap at the same point left a zero-length interval: the last
    ``work`` and ``dissipated`` were NaN in a successful result."""
    res = sweep(ContactProblem(Rotation(2.0), 3.0, 2.0))
    assert res.success
    assert np.all(np.isfinite(res.work)) and np.all(np.isfinite(res.dissipated))


def test_bordered_solve_is_column_scale_invariant():
    """``solve_small`` called a well-posed system singular when one column is large (its
    test is ``|det| > 1e-14 max|a|^3``): small loads on long whiskers have ``dr/dz ~ 1e7``."""
    a = [[-1.10763182e07, -1.00703996, 0.0], [7.75818727e06, -5.38254192e-03, 1.0], [0, 0, 1.0]]
    x = solve_small(a, [0.0, 0.0, 1.0])
    assert np.allclose(np.asarray(a) @ x, [0.0, 0.0, 1.0], atol=1e-9)


def test_long_whisker_sweeps_to_pull_off():
    """Frictionless translation of ``L_w = 1000`` stopped at d = 372.88 ("step fell below")
    through the spurious singularity of :func:`solve_small`."""
    res = sweep(ContactProblem(Translation(0.0), 1e3, 0.0))
    assert res.success, res.message
    assert res.detachment.kind == "pull-off"


def test_release_exactly_at_zero_load_is_finite():
    """A retraction whose release is located exactly at ``P = 0`` returned, in a
    successful result, a state with every load NaN (the closed form is 0/0 there) and NaN
    ``work``; the unloaded whisker is straight, with zero loads."""
    drive = Rotation(4.812115465621905, reverse_at=2.0654135007756116)
    res = sweep(ContactProblem(drive, 99.97497279690825, 0.0))
    assert res.success, res.message
    last = res.points[-1]
    assert last.event == "release"
    assert np.all(np.isfinite([*last.loads[:9], *last.loads.chord])), last
    assert np.all(np.isfinite(res.work)) and np.all(np.isfinite(res.dissipated))


def test_two_events_located_at_the_same_point():
    """Two events crossing in one step and located at the same chord position made
    ``trace`` sort ``((s, x, t, n), i)`` tuples by their arrays: ValueError "truth value
    of an array ... is ambiguous" (the sort needs a key on ``s``)."""
    drive = Translation(3.8064225226632353, reverse_at=0.07444112605282542)
    res = sweep(ContactProblem(drive, 35.09663268111527, 0.3126317798851568))
    assert res.success, res.message


def test_tip_phase_starts_on_a_long_whisker():
    """Translation of a long whisker with friction: pull-off is found at d = 97.18, then
    the tip phase could not take its first step ("continuation step fell below 1e-11"; a
    forward-difference Jacobian, see tests/mechanics/test_regressions.py)."""
    res = sweep(ContactProblem(Translation(0.3), 120.0, 1.6))
    assert res.success, res.message


def test_an_outcome_reaches_the_counts_tables_whole_from_a_worker():
    """Under pytest-xdist an outcome travels to the reporting process as JSON in its
    test's report (tests/stress/tables.py): it comes back equal, numpy scalars, tuples
    and an infinite gap included, and only from the call's report."""
    case = random_cases(1, 0)[0]
    sent = Outcome(case=case, category="blocked", message="wrap: the whisker meets it",
                   solves=np.int64(7), elapsed=np.float64(0.25), warnings=("a", "b"),
                   min_gap=math.inf)  # fmt: skip
    report = type("Report", (), {"when": "call", "user_properties": []})()
    tables.record(report, "run", sent)
    got = tables.Tables()
    got.pytest_runtest_logreport(report)
    report.when = "teardown"
    got.pytest_runtest_logreport(report)
    assert got.runs == {"run": [sent]}
    assert type(got.runs["run"][0].solves) is int
