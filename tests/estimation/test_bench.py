"""``tactile bench estimator``: the suite (seeds, cache), matching, failing estimators, the
worked example, the command line.

A tiny suite (one whisked post, one translation, one field; 1% noise, one draw) keeps
these fast; the real quick suite runs in the slow test at the end.
"""

import dataclasses
import importlib.util
import json
import math
import os
import pathlib
import time

import numpy as np
import pytest

from tactile.bench import estimator as bench_module
from tactile.bench import suite as suite_module
from tactile.bench.estimator import (
    estimator_benchmark,
    format_estimator_report,
    load_factory,
    run_estimator,
)
from tactile.bench.suite import (
    BENCH_WHISKER,
    SUITES,
    SuiteSpec,
    generate_sweeps,
    load_suite,
    single_post,
    suite_key,
)
from tactile.cli import main
from tactile.errors import TactileInputError
from tactile.estimation.methods import UKFEstimator
from tactile.estimation.model import LookupModel, classify_motion
from tactile.estimation.protocol import ObstacleEstimate, Setup
from tactile.estimation.scoring import match

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "toy_estimator.py"

TINY = SuiteSpec("tiny", distances=(0.5,), radii=(0.1,), mus=(0.2,), translations=1, fields=1,
                 tapers=0, curves=0, drives=0, levels=(0.01,), draws=1,
                 frames=(40, 40))  # fmt: skip
#: Two drives: one whisker and one post straight ahead, three whiskers and two posts on
#: an arc (the quick suite's).
DRIVES = dataclasses.replace(TINY, name="tiny-drive", distances=(), translations=0, fields=0,
                             drives=2)  # fmt: skip


@pytest.fixture(scope="module")
def drives(tmp_path_factory):
    """The two drives, generated into a fresh cache directory."""
    return load_suite(DRIVES, directory=tmp_path_factory.mktemp("drive-cache")).sweeps


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The tiny suite, generated into a fresh cache directory: (suite, directory)."""
    folder = tmp_path_factory.mktemp("suite-cache")
    return load_suite(TINY, directory=folder), folder


def _same(a, b):
    """Two sweeps are the same bit for bit (NaN entries included)."""
    assert (a.name, a.family, a.whiskers, a.mu, a.seed, a.params) == (
        b.name, b.family, b.whiskers, b.mu, b.seed, b.params)  # fmt: skip
    for x, y in [(a.frames.t, b.frames.t), (a.frames.whisker, b.frames.whisker),
                 (a.frames.base, b.frames.base), (a.frames.loads, b.frames.loads),
                 (a.truth, b.truth), (a.bound, b.bound)]:  # fmt: skip
        assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()


# ----------------------------------------------------------------------------------------
# the suite
# ----------------------------------------------------------------------------------------


def test_same_seeds_give_the_same_suite_bit_for_bit(tiny):
    loaded, _ = tiny
    again = generate_sweeps(TINY)
    assert [s.family for s in again] == ["whisk", "translate", "field"]
    for a, b in zip(loaded.sweeps, again, strict=True):
        _same(a, b)
        assert a.noisy(0.01, 0).loads.tobytes() == b.noisy(0.01, 0).loads.tobytes()
    # ... and another seed gives other data, another draw other noise
    other = generate_sweeps(dataclasses.replace(TINY, seed=7, fields=0))
    assert not np.array_equal(other[0].frames.loads, again[0].frames.loads)
    s = again[0]
    assert not np.array_equal(s.noisy(0.01, 0).loads, s.noisy(0.01, 1).loads)


@pytest.mark.extended
def test_the_tapered_family_is_made_by_the_simulator_and_repeats_bit_for_bit(tmp_path):
    """A tapered whisk: the rat preset, loads from the frame-wise simulator (not the
    tables the estimators use), a finite bound, and the same data when made again."""
    spec = dataclasses.replace(TINY, name="tiny-taper", distances=(), translations=0,
                               fields=0, tapers=1)  # fmt: skip
    (sweep,) = load_suite(spec, directory=tmp_path).sweeps
    assert sweep.family == "taper" and sweep.whiskers == (suite_module.TAPER_WHISKER,)
    assert sweep.whiskers[0].taper == 15.0
    assert np.all(np.isfinite(sweep.frames.loads)) and np.all(np.isfinite(sweep.bound))
    contact = np.abs(sweep.frames.loads[:, 2]) > 0
    assert np.count_nonzero(contact) == 40 and not contact[:5].any()
    (again,) = generate_sweeps(spec)
    _same(sweep, again)


@pytest.mark.extended
def test_the_curved_family_is_made_by_the_simulator_and_repeats_bit_for_bit(tmp_path):
    """A curved whisk: the rat preset curled to kappa0 L_w = 1, the post on its rest arc,
    loads from the frame-wise simulator, a finite bound, the same data made again."""
    spec = dataclasses.replace(TINY, name="tiny-curve", distances=(), translations=0,
                               fields=0, curves=1)  # fmt: skip
    (sweep,) = load_suite(spec, directory=tmp_path).sweeps
    w = sweep.whiskers[0]
    assert sweep.family == "curve" and w == suite_module.CURVE_WHISKER
    assert w.rest_curvature * w.length == pytest.approx(1.0) and w.taper == 15.0
    assert np.all(np.isfinite(sweep.frames.loads)) and np.all(np.isfinite(sweep.bound))
    contact = np.abs(sweep.frames.loads[:, 2]) > 0
    assert np.count_nonzero(contact) == 40 and not contact[:5].any()
    (again,) = generate_sweeps(spec)
    _same(sweep, again)


def test_drives_repeat_bit_for_bit_and_their_truth_is_what_the_whiskers_met(drives):
    """A drive: the base moves and turns (no lookup motion), every post in the truth is
    touched for ten frames in a row, its L is within its first whisker's reach, and
    each post has a finite bound from the exact model; the same data when made again."""
    single, array = drives
    assert [s.family for s in drives] == ["drive", "drive"]
    assert len(single.whiskers) == 1 and len(array.whiskers) == 3
    assert len(single.truth) == 1 and len(array.truth) == 2
    for sweep in drives:
        f = sweep.frames
        assert np.all(np.isfinite(f.loads)) and np.all(np.isfinite(sweep.bound))
        assert sweep.bound.shape == (len(sweep.truth), 3, 3)
        for k, w in enumerate(sweep.whiskers):
            mine = f.base[f.whisker == k]
            assert classify_motion(mine, w.length).kind == "path"
        L, length = sweep.truth[:, 4], sweep.truth[:, 5]
        assert np.all((L > 0.3 * length) & (L < length))
        # each bound is a covariance: symmetric, positive definite
        for b in sweep.bound:
            assert np.allclose(b, b.T) and np.all(np.linalg.eigvalsh(b) > 0)
    # the arc turns the body: the heading changes by more than the whisking does
    turned = np.ptp(np.unwrap(array.frames.base[array.frames.whisker == 0, 2]))
    assert turned > 2 * 0.35
    for a, b in zip(drives, generate_sweeps(DRIVES), strict=True):
        _same(a, b)


def test_a_driving_array_gives_the_same_estimates_whatever_the_row_order(drives):
    """Three whiskers touching two posts while the robot drives on an arc: the UKF fed
    each time's rows in a shuffled whisker order gives the same estimates, bit for bit,
    as fed by whisker id, and finds both posts."""
    sweep = drives[1]
    frames = sweep.noisy(0.001, 0).in_time_order()
    rng = np.random.default_rng(3)
    shuffled = np.lexsort((rng.random(len(frames.t)), frames.t))
    assert not np.array_equal(frames.whisker[shuffled], frames.whisker)
    setup = Setup(sweep.whiskers, sweep.noise(0.001), mu=sweep.mu)
    found = []
    for order in (np.arange(len(frames.t)), shuffled):
        estimator = UKFEstimator(setup)
        for k in order:
            estimator.observe(frames.frame(int(k)))
        found.append([(e.x, e.y, e.radius) for e in estimator.estimates() if e.valid])
    assert found[0] == found[1]
    gate = 0.25 * max(w.length for w in sweep.whiskers)
    claims = [ObstacleEstimate(x=x, y=y, radius=r, mu=None, covariance=None, frames=1,
                               t_first=0.0, t_last=0.0, model="ukf") for x, y, r in found[0]]
    assert len(match(sweep.truth, claims, gate)) == len(sweep.truth) == 2


def test_a_scaled_suite_cycles_the_grid_with_a_seed_per_sweep():
    """``--sweeps N --draws K``: N sweeps in every family, the whisked posts cycling
    through the grid, each its own draw; K draws."""
    spec = dataclasses.replace(TINY, fields=0).scaled(sweeps=2, draws=3)
    assert (spec.name, spec.whisks, spec.translations, spec.drives, spec.draws) == (
        "tiny-n2-k3", 2, 2, 2, 3)  # fmt: skip
    assert TINY.scaled() is TINY and TINY.scaled(draws=4).name == "tiny-k4"
    sweeps = generate_sweeps(dataclasses.replace(spec, translations=0, fields=0, tapers=0,
                                                 curves=0, drives=0))  # fmt: skip
    assert [s.name for s in sweeps] == ["whisk-00", "whisk-01"]
    a, b = sweeps
    assert a.params[:3] == b.params[:3]  # the same cell of the grid ...
    assert not np.array_equal(a.frames.base, b.frames.base)  # ... drawn apart
    for field, value in (("sweeps", 0), ("draws", -1)):
        with pytest.raises(TactileInputError, match=f"--{field}"):
            TINY.scaled(**{field: value})


def test_the_median_interval_covers_the_median_at_its_confidence():
    """Order statistics: over many samples of 51 values the 95% interval holds the true
    median in 95-98% of them (the binomial's discreteness errs on the safe side); it is
    the range for a few values, and None for none."""
    rng = np.random.default_rng(0)
    samples = rng.exponential(size=(4000, 51))
    hits = [lo <= math.log(2.0) <= hi
            for lo, hi in (bench_module.median_interval(x) for x in samples)]  # fmt: skip
    assert 0.945 <= np.mean(hits) <= 0.98
    assert bench_module.median_interval([3.0, 1.0, 2.0]) == (1.0, 3.0)
    assert bench_module.median_interval([]) is None


def test_onset_substeps_keep_the_original_frames():
    """The simulator's first contact intervals are cut into substeps, and the frames
    the sweep reports are exactly the original ones."""
    path = np.array([-0.03, -0.02, -0.01, 0.004, 0.008, 0.012, 0.016])
    fine, keep = suite_module._substeps(path, 2, 2, 4)
    assert np.array_equal(fine[keep], path) and len(fine) == len(path) + 2 * 3
    assert np.allclose(np.diff(fine[2:11]), [0.014 / 4] * 4 + [0.001] * 4)


def test_noise_is_the_level_times_the_full_scale(tiny):
    whisk = tiny[0].sweeps[0]
    y = whisk.frames.loads
    residual = whisk.noisy(0.01, 0).loads - y
    sigma = 0.01 * np.abs(y).max(axis=0)
    assert np.allclose(whisk.noise(0.01).array, sigma, rtol=1e-15)
    # 45 frames x 3 channels of unit normals: the sample sd lies well within 50% of 1
    assert np.all(np.abs(np.std(residual / sigma, axis=0) - 1.0) < 0.5)


def test_generation_is_not_repeated_when_the_cache_is_valid(tiny, monkeypatch, tmp_path):
    first, folder = tiny
    assert not first.cached and first.path.parent == folder and first.path.is_file()

    def refuse(*args, **kwargs):
        raise AssertionError("the suite was generated again")

    monkeypatch.setattr(suite_module, "generate_sweeps", refuse)
    second = load_suite(TINY, directory=folder)
    assert second.cached and second.key == first.key
    for a, b in zip(first.sweeps, second.sweeps, strict=True):
        _same(a, b)
    # a damaged file is not valid: it is generated again
    monkeypatch.undo()
    single = dataclasses.replace(TINY, name="tiny-single", translations=0, fields=0)
    made = load_suite(single, directory=tmp_path)
    made.path.write_bytes(b"not a zip file")
    again = load_suite(single, directory=tmp_path)
    assert not again.cached
    _same(made.sweeps[0], again.sweeps[0])


def test_the_key_changes_with_the_spec_and_the_suite_version(monkeypatch):
    key = suite_key(TINY)
    assert suite_key(dataclasses.replace(TINY, seed=1)) != key
    assert suite_key(dataclasses.replace(TINY, levels=(0.02,))) != key
    monkeypatch.setattr(suite_module, "SUITE_VERSION", "test")
    assert suite_key(TINY) != key


@pytest.mark.parametrize(("field", "value", "text"), [
    ("name", "Has Space", "name:"),
    ("distances", (1.2,), "distances:"),
    ("mus", (-0.1,), "mus:"),
    ("levels", (), "levels:"),
    ("draws", 0, "draws:"),
    ("frames", (300, 100), "frames:"),
])  # fmt: skip
def test_bad_specs_name_the_field(field, value, text):
    with pytest.raises(TactileInputError, match=text):
        dataclasses.replace(TINY, **{field: value})


def test_translation_sweeps_agree_with_the_lookup_model():
    """The contact core's continuation and the table's Newton-polished lookup are
    independent paths to the same loads."""
    t, base, y, centre, R = single_post("translation", L=0.05, m=0.1, mu=0.3, onset=0.7,
                                        side=-1, controls=np.linspace(0.003, 0.3, 40),
                                        base=(0.01, -0.02))  # fmt: skip
    assert np.all(y[:5] == 0.0) and np.all(np.isfinite(y))
    motion = classify_motion(base[5:], BENCH_WHISKER.length)
    assert (motion.kind, motion.side, motion.usable) == ("translation", -1, 40)
    model = LookupModel(polish=True).loads(motion, centre, R, 0.3, base[5:], BENCH_WHISKER)
    assert np.max(np.abs(model - y[5:]) / np.abs(y).max(axis=0)) < 1e-9


def test_post_fields_are_scored_on_the_posts_touched(tiny):
    field = tiny[0].sweeps[2]
    assert field.family == "field" and len(field.truth) >= 2
    assert np.all(np.isnan(field.bound))
    # every true post is where the straight whisker at some frame reaches it: its
    # distance from the base is within the whisker's length
    base = field.frames.base[0, :2]
    reach = np.hypot(*(field.truth[:, :2] - base).T) - field.truth[:, 2]
    assert np.all(reach < BENCH_WHISKER.length)


def test_a_post_is_true_after_ten_frames_in_a_row():
    """The post-field truth rule counts the longest run of consecutive contact frames."""
    run = suite_module._longest_run
    assert run(np.array([1, 2, 3, 7, 8, 9, 10, 11, 20])) == 5
    assert run(np.array([4])) == 1 and run(np.array([], dtype=np.int64)) == 0


# ----------------------------------------------------------------------------------------
# matching and loading
# ----------------------------------------------------------------------------------------


def _est(x, y, radius=None):
    return ObstacleEstimate(x=x, y=y, radius=radius, mu=None, covariance=None, frames=1,
                            t_first=0.0, t_last=0.0, model="test")  # fmt: skip


def test_matching_minimises_the_total_distance_within_the_gate():
    truth = np.array([[0.0, 0.0, 0.1], [2.0, 0.0, 0.1]])
    # nearest-first would pair the second post with the first estimate (0.9) and leave
    # the first post unmatched; the assignment pairs both
    pairs = match(truth, [_est(1.1, 0.0), _est(3.5, 0.0)], gate=1.5)
    assert [(i, j) for i, j, _ in pairs] == [(0, 0), (1, 1)]
    assert [d for _, _, d in pairs] == pytest.approx([1.1, 1.5])
    assert match(truth, [_est(10.0, 0.0)], gate=1.5) == []
    assert match(truth[:0], [_est(0.0, 0.0)], gate=1.5) == []
    # the gate is measured from the boundary: a large post's contact point matches it
    big = np.array([[0.0, 0.0, 3.0]])
    assert match(big, [_est(3.4, 0.0)], gate=0.5) == [(0, 0, pytest.approx(3.4))]
    assert match(big, [_est(3.6, 0.0)], gate=0.5) == []


def test_factories_load_from_a_spec():
    assert load_factory("tactile.estimation.methods:UKFEstimator") == ("ukf", UKFEstimator)
    name, factory = load_factory("tests.estimation.test_bench:Raises")
    assert name == "raises" and factory is Raises


@pytest.mark.parametrize(("spec", "text"), [
    ("no_colon", "must be package.module:Factory"),
    ("mod:", "must be package.module:Factory"),
    ("mod:1x", "must be package.module:Factory"),
    ("tactile.no_such_module:X", "cannot import 'tactile.no_such_module': ModuleNotFoundError"),
    ("tactile.bench.estimator:Nope", "has no attribute 'Nope'"),
    ("tactile.bench.estimator:METHOD_ORDER", "is not callable"),
])  # fmt: skip
def test_bad_factory_specs_are_one_line_errors(spec, text):
    with pytest.raises(TactileInputError, match="--estimator") as err:
        load_factory(spec)
    assert text in str(err.value) and "\n" not in str(err.value)


# ----------------------------------------------------------------------------------------
# estimators that fail
# ----------------------------------------------------------------------------------------


class _Quiet:
    """Takes frames, believes nothing."""

    def __init__(self, setup):
        self.seen = 0

    def observe(self, frame):
        self.seen += 1

    def estimates(self):
        return []


class Raises(_Quiet):
    name = "raises"

    def observe(self, frame):
        super().observe(frame)
        if self.seen == 3:
            raise RuntimeError("boom\nsecond line")


class ReturnsNaN(_Quiet):
    name = "nan"

    def estimates(self):
        return [_est(math.nan, 0.0, 0.001)]


class Sleeps(_Quiet):
    name = "sleeps"

    def observe(self, frame):
        time.sleep(0.02)


class Spins(_Quiet):
    """Never returns from a frame after 0.5 s (only post fields last that long): only the
    alarm can stop it."""

    name = "spins"

    def observe(self, frame):
        while frame.t > 0.5:
            pass


def test_a_run_that_overruns_is_stopped_between_frames_or_inside_one(tiny):
    sweep = tiny[0].sweeps[2]  # a post field: 1000 frames, 1 s
    setup = Setup(sweep.whiskers, sweep.noise(0.01), mu=sweep.mu)
    frames = sweep.noisy(0.01, 0)
    for factory in (Sleeps, Spins):
        out = run_estimator(factory, setup, frames, timeout=0.2)
        assert out.status == "timeout" and not out.ok and out.frames < len(frames)
        assert "0.2 s budget" in out.message and math.isnan(out.seconds)


class SlowToEstimate(_Quiet):
    """Takes its time over the final estimates."""

    name = "slow"

    def estimates(self):
        time.sleep(0.3)
        return []


def test_final_estimates_over_budget_are_a_timeout_where_no_alarm_can_stop_them(tiny):
    """In a thread (a cluster's worker) no alarm interrupts the final estimates: a run
    whose estimates end past its budget is a timeout there too, as in the main thread."""
    import threading

    sweep = tiny[0].sweeps[0]
    setup = Setup(sweep.whiskers, sweep.noise(0.01), mu=sweep.mu)
    outs = [run_estimator(SlowToEstimate, setup, sweep.noisy(0.01, 0), timeout=0.1)]
    worker = threading.Thread(target=lambda: outs.append(
        run_estimator(SlowToEstimate, setup, sweep.noisy(0.01, 0), timeout=0.1)))  # fmt: skip
    worker.start()
    worker.join()
    assert [o.status for o in outs] == ["timeout", "timeout"]
    assert outs[0].message == outs[1].message == (
        "over the 0.1 s budget in estimates() after the last frame")


@pytest.mark.extended
def test_failing_estimators_are_reported_and_the_other_rows_stay_intact(tiny):
    _, folder = tiny
    toy = _example().LeverArm
    failing = {"raises": Raises, "nan": ReturnsNaN, "spins": Spins}
    doc = estimator_benchmark({**failing, "lever-arm": toy}, suite=TINY, builtins=("classic",),
                              timeout=0.3, directory=folder)  # fmt: skip
    runs = {name: [r["status"] for r in doc["runs"] if r["method"] == name] for name in failing}
    assert runs == {"raises": ["raised"] * 3, "nan": ["nan"] * 3,
                    "spins": ["ok", "ok", "timeout"]}  # fmt: skip
    first = [r for r in doc["runs"] if r["method"] == "raises"][0]
    assert first["message"] == "RuntimeError: boom (at frame 3 of 45)"
    for row in doc["rows"]:
        if row["method"] in ("raises", "nan") or (row["method"], row["family"]) == (
            "spins", "field"):  # fmt: skip
            assert row["failed"] == row["runs"] == 1 and row["us_per_frame"] is None
        elif row["method"] == "spins":  # it believes nothing: the post is missed
            assert row["failed"] == 0 and row["missed"] == row["obstacles"] == 1
    alone = estimator_benchmark({"lever-arm": toy}, suite=TINY, builtins=("classic",),
                                directory=folder)  # fmt: skip

    def scores(d):
        keep = ("classic", "lever-arm")
        return [{k: v for k, v in r.items() if k != "us_per_frame"} for r in d["rows"]
                if r["method"] in keep]  # fmt: skip

    assert scores(doc) == scores(alone) and len(scores(doc)) == 6
    assert all(r["failed"] == 0 for r in scores(doc))
    text = format_estimator_report(doc)
    assert "Failed runs: 7" in text and "spins on field-00 (noise 1%, draw 0): timeout" in text


class BuildsOnce(_Quiet):
    """Its first construction takes 0.5 s (a table built and cached, once); an
    interrupted build leaves nothing cached, so the next construction builds again."""

    name = "builds-once"
    built = False

    def __init__(self, setup):
        super().__init__(setup)
        if not BuildsOnce.built:
            time.sleep(0.5)
            BuildsOnce.built = True


def test_a_one_time_cost_longer_than_a_run_is_paid_in_the_warm_up(tiny):
    """The warm-up has :data:`WARMUP_FACTOR` run budgets: a build that takes longer than
    one run (0.5 s against 0.3 s) completes there, so no timed run pays for it or times
    out. Within one run's budget the build would be cut off, and so would every run
    after it."""
    from tactile.bench.estimator import WARMUP_FACTOR

    assert WARMUP_FACTOR * 0.3 > 0.5
    BuildsOnce.built = False
    doc = estimator_benchmark({"builds-once": BuildsOnce}, suite=TINY, builtins=(),
                              timeout=0.3, directory=tiny[1])  # fmt: skip
    assert BuildsOnce.built
    assert [r["status"] for r in doc["runs"]] == ["ok"] * 3
    assert doc["warmup"][0]["seconds"] >= 0.5


# ----------------------------------------------------------------------------------------
# the knobs: rows as a run-time-versus-error front
# ----------------------------------------------------------------------------------------

#: Cheap knobs for the tests: a coarse table builds in about a second per mode.
CHEAP_KNOBS = {"ukf": ("table_resolution", (0.25,)), "inverse": ("inverse_steps", (25,))}


@pytest.mark.extended
def test_knobs_sweep_the_built_ins_into_rows_beside_their_defaults(tiny):
    """Each knob value gives rows of its own, per family and noise level, beside the
    default's (added even when not listed); the default rows, the goals and the
    recording's estimators are those of a run without knobs."""
    _, folder = tiny
    methods = ("ukf", "inverse", "classic")
    doc = estimator_benchmark(suite=TINY, builtins=methods, directory=folder,
                              knobs=CHEAP_KNOBS)  # fmt: skip
    plain = estimator_benchmark(suite=TINY, builtins=methods, directory=folder, knobs={})
    assert doc["config"]["knobs"] == {k: [f, list(v)] for k, (f, v) in CHEAP_KNOBS.items()}
    assert plain["config"]["knobs"] == {} and doc["config"]["estimators"] == plain[
        "config"]["estimators"]  # fmt: skip
    scored = []
    for family in ("whisk", "translate", "field"):
        rows = [r for r in doc["rows"] if r["family"] == family]
        assert [(r["method"], r["knob"], r["default"]) for r in rows] == [
            ("ukf", {"table_resolution": 0.25}, False), ("ukf", {"table_resolution": 1.0}, True),
            ("inverse", {"inverse_steps": 25}, False), ("inverse", {"inverse_steps": 1000}, True),
            ("classic", {}, True)]  # fmt: skip
        assert all(r["failed"] == 0 and r["runs"] == 1 for r in rows)
        # 25 Runge-Kutta steps already integrate far below the noise (a track whose
        # circle has no positive radius is withheld at both: no centre error then)
        inv = [r for r in rows if r["method"] == "inverse"]
        a, b = inv[0]["centre_median_pct"], inv[1]["centre_median_pct"]
        assert inv[0]["missed"] == inv[1]["missed"] and (a is None) == (b is None)
        assert a is None or a == pytest.approx(b, rel=1e-3)
        scored.append(a)
    assert any(a is not None for a in scored)

    def scores(d):
        own = ("us_per_frame", "knob", "label")  # the run without knobs names none
        return [{k: v for k, v in r.items() if k not in own} for r in d["rows"]
                if r["default"]]  # fmt: skip

    assert scores(doc) == scores(plain)
    assert [g["measured"] for g in doc["goals"] if g["key"] != "us_per_frame"] == [
        g["measured"] for g in plain["goals"] if g["key"] != "us_per_frame"]  # fmt: skip
    assert len(doc["runs"]) == 5 * 3 and len(plain["runs"]) == 3 * 3
    assert [(w["method"], w["label"]) for w in doc["warmup"]] == [
        ("ukf", "table_resolution=0.25"),
        ("ukf", "table_resolution=1"),
        ("inverse", "inverse_steps=25"),
        ("inverse", "inverse_steps=1000"),
        ("classic", ""),
    ]
    text = format_estimator_report(doc)
    assert "table_resolution=0.25 " in text and "table_resolution=1 *" in text
    assert "inverse_steps=1000 *" in text and "warm-up run" in text


@pytest.mark.parametrize(("knobs", "text"), [
    ({"ukf": ("nope", (1,))}, "knobs: 'ukf' has no setting 'nope'"),
    ({"ukf": ("table_resolution", (100,))}, "table_resolution: must be in [0.125, 4], got 100"),
    ({"inverse": ("inverse_steps", (0,))}, "inverse_steps: must be an integer >= 1, got 0"),
])  # fmt: skip
def test_bad_knobs_are_one_line_errors_before_any_work(knobs, text, tmp_path):
    with pytest.raises(TactileInputError) as err:
        estimator_benchmark(suite=TINY, directory=tmp_path, knobs=knobs)
    assert str(err.value) == text and not list(tmp_path.iterdir())  # no suite generated


# ----------------------------------------------------------------------------------------
# the worked example and the command line
# ----------------------------------------------------------------------------------------


def _example():
    spec = importlib.util.spec_from_file_location("toy_estimator", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_worked_example_runs_through_the_protocol_and_appears_in_the_table(
    tiny, tmp_path, capsys
):
    from tactile.recording import check_recording_file

    _, folder = tiny
    rrd = tmp_path / "toy.rrd"
    doc = _example().main(suite=TINY, rrd=rrd, view=False, builtins=("classic",),
                          directory=folder)  # fmt: skip
    table = capsys.readouterr().out
    lines = [ln for ln in table.splitlines() if ln.split()[1:2] == ["lever-arm"]]
    assert len(lines) == 3  # one row per family
    (whisk,) = [r for r in doc["rows"] if r["method"] == "lever-arm" and r["family"] == "whisk"]
    # position only; the lever arm puts the centre near the contact point: a radius
    # (10% of L here) plus the whisker's deflection from it, never 0
    assert whisk["failed"] == 0 and whisk["missed"] == 0 and whisk["radius_median_pct"] is None
    assert 5.0 < whisk["centre_median_pct"] < 15.0
    assert check_recording_file(rrd) == rrd


def _cli(capsys, *args):
    capsys.readouterr()
    status = main(["bench", *map(str, args)])
    return status, capsys.readouterr()


@pytest.mark.parametrize("args", [
    ("estimator", "--estimator", "no_colon"),
    ("estimator", "--estimator", "tactile.no_such_module:X"),
    ("estimator", "--suite", "quick", "--quick", "--suite", "standard"),
    ("estimator", "--timeout", "0"),
    ("contact", "--estimator", "tactile.estimation.methods:UKFEstimator"),
    ("contact", "--suite", "quick"),
    ("estimator", "--sweeps", "0"),
    ("estimator", "--draws", "two"),
    ("contact", "--draws", "3"),
])  # fmt: skip
def test_the_command_rejects_bad_input_in_one_line_and_writes_nothing(args, tmp_path, capsys):
    out = tmp_path / "out.json"
    status, err = _cli(capsys, *args, "--json", out)
    assert status == 2 and err.out == "" and len(err.err.strip().splitlines()) == 1
    assert not out.exists()
    flag = next((a for a in args if a in ("--sweeps", "--draws")), None)
    assert flag is None or flag in err.err


def test_contact_json_prints_and_takes_no_file(tmp_path, capsys):
    status, err = _cli(capsys, "contact", "--json", tmp_path / "c.json")
    assert status == 2 and "prints to stdout" in err.err and not (tmp_path / "c.json").exists()


def test_the_command_runs_user_estimators_and_writes_json(tmp_path, monkeypatch, capsys):
    """A failing user estimator and the four built-ins, with the tiny suite's single posts
    standing in for the quick suite (made first where the command looks: from the cache),
    and cheap knobs for the default ones."""
    single = dataclasses.replace(TINY, name="tiny-single-posts", fields=0)
    load_suite(single, directory=os.environ["TACTILE_CACHE_DIR"])
    monkeypatch.setitem(SUITES, "quick", single)
    monkeypatch.setattr(bench_module, "KNOBS", CHEAP_KNOBS)
    out = tmp_path / "bench.json"
    status, err = _cli(capsys, "estimator", "--quick", "--estimator",
                       "tests.estimation.test_bench:Raises", "--json", out)  # fmt: skip
    assert status == 0, err.err
    doc = json.loads(out.read_text())
    assert doc["suite"] == {**doc["suite"], "name": single.name, "cached": True, "sweeps": 2,
                            "version": suite_module.SUITE_VERSION}  # fmt: skip
    assert doc["version"] == __import__("tactile").__version__
    methods = [(r["method"], r["label"]) for r in doc["rows"] if r["family"] == "whisk"]
    assert methods == [
        ("ukf", "table_resolution=0.25"), ("ukf", "table_resolution=1"), ("lookup", ""),
        ("inverse", "inverse_steps=25"), ("inverse", "inverse_steps=1000"), ("classic", ""),
        ("raises", "")]  # fmt: skip
    assert all(r["failed"] == (r["method"] == "raises") for r in doc["rows"])
    assert "raises" in err.out and "Failed runs: 2" in err.out


def test_sweeps_and_draws_scale_the_suite_the_command_runs(monkeypatch, capsys):
    """``--sweeps N --draws K`` hand the benchmark the suite scaled (N sweeps per family,
    K draws), named after both."""
    seen = []

    def fake(factories, *, suite, **options):
        seen.append(suite)
        raise TactileInputError("stop here")

    monkeypatch.setattr(bench_module, "estimator_benchmark", fake)
    status, err = _cli(capsys, "estimator", "--quick", "--sweeps", "3", "--draws", "4")
    assert status == 2 and "stop here" in err.err
    (spec,) = seen
    assert spec == SUITES["quick"].scaled(sweeps=3, draws=4) and spec.name == "quick-n3-k4"
    assert (spec.whisks, spec.drives, spec.draws) == (3, 3, 4)


@pytest.mark.extended
def test_the_quick_suite_through_the_command(capsys, monkeypatch):
    """The real quick suite (what CI runs as a smoke test; cheap knobs, not the finer
    tables' build): every built-in succeeds on every run, and the UKF is sub-percent at
    0.1% noise on the whisked posts."""
    monkeypatch.setattr(bench_module, "KNOBS", CHEAP_KNOBS)
    status, err = _cli(capsys, "estimator", "--suite", "quick", "--json")
    assert status == 0, err.err
    doc = json.loads(err.out)
    # three uniform families with every knob, the tapered whisk and the drives at the
    # defaults only, the curved whisk at the defaults without classic
    rows = 3 * 2 * (4 + 2) + 2 * 4 + 2 * 3 + 2 * 4
    assert doc["suite"]["name"] == "quick" and len(doc["rows"]) == rows
    assert all(r["failed"] == 0 for r in doc["rows"])
    (ukf,) = [r for r in doc["rows"] if r["family"] == "whisk" and r["method"] == "ukf"
              and r["noise"] == 0.001 and r["default"]]  # fmt: skip
    assert ukf["missed"] == 0 and ukf["centre_median_pct"] < 1.0
    # the report names every family's table and goals
    report = bench_module.format_estimator_report(doc)
    assert "Curved tapered whisker" in report and "curved whisker's whisked posts" in report
    assert "Robots driving" in report and "the driving robots" in report


def test_beliefs_are_recorded_beside_the_truth(tmp_path):
    """Read back: the truth, each method's centres per sampled time (none when it believes
    nothing), circles only for estimates with a radius, and the 2-sigma ellipse."""
    from tactile.recording import write_beliefs
    from tests.io.test_recording import _points, _read

    cov = np.diag([1e-6, 4e-6, 1e-8])  # sd 1 mm in x, 2 mm in y
    with_radius = dataclasses.replace(_est(0.05, 0.011, 0.003), covariance=cov)
    beliefs = [(0.5, "a", []), (0.0, "a", [with_radius]), (0.2, "b", [_est(0.04, 0.0)])]
    path = write_beliefs(tmp_path / "b.rrd", [("s1", [[0.05, 0.01, 0.003]], beliefs)])
    rec = _read(path)
    est = "/beliefs/s1/world/estimates"
    assert {"/beliefs/s1/world/obstacles/fixed", f"{est}/a/centres", f"{est}/a/circles",
            f"{est}/a/covariance", f"{est}/b/centres"} <= set(rec)  # fmt: skip
    assert f"{est}/b/circles" not in rec and f"{est}/b/covariance" not in rec
    times, values = rec[f"{est}/a/centres"]["Points2D:positions"]
    counts, flat = _points(values)
    assert times.tolist() == [0, 500_000_000] and counts.tolist() == [1, 0]
    assert flat[0] == pytest.approx([0.05, 0.011], abs=1e-8)
    _, strips = rec[f"{est}/a/covariance"]["LineStrips2D:strips"]
    outline = np.array(strips.flatten().flatten().flatten().to_numpy()).reshape(-1, 2)
    assert len(outline) == 33
    half = (outline.max(axis=0) - outline.min(axis=0)) / 2
    assert half == pytest.approx([2e-3, 4e-3], rel=1e-3)
    with pytest.raises(TactileInputError, match="truth: must have shape"):
        write_beliefs(tmp_path / "c.rrd", [("s1", [0.05, 0.01, 0.003], beliefs)])
    assert not (tmp_path / "c.rrd").exists()
