"""The estimators end to end: recovery, calibration, tracks, baselines, the UKF's care."""

import dataclasses
import math

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.estimation.crlb import crlb
from tactile.estimation.fit import Observation, fit_episode
from tactile.estimation.lookup import TableSpec
from tactile.estimation.methods import MethodConfig, make
from tactile.estimation.model import LookupModel, classify_motion
from tactile.estimation.protocol import Estimator, Setup, run
from tactile.estimation.signals import Frames, Noise
from tactile.estimation.ukf import ObstacleFilter, UKFConfig

from .conftest import WHISKER, whisk_frames


def _frames(t, base, y, whisker_id=0):
    return Frames(t, np.full(len(t), whisker_id, dtype=np.int64), base, y)


def _then_free(t, base, y, n=4):
    """The frames followed by ``n`` contact-free ones (the last pose held)."""
    dt = t[1] - t[0]
    return (np.concatenate([t, t[-1] + dt * np.arange(1, n + 1)]),
            np.concatenate([base, np.repeat(base[-1:], n, axis=0)]),
            np.concatenate([y, np.zeros((n, 3))]))  # fmt: skip


def _noise(y, fraction):
    return Noise(tuple(float(v) for v in fraction * np.abs(y).max(axis=0)))


CLEAN = MethodConfig(ukf=UKFConfig(polish=True, process_noise=(0.0, 0.0, 0.0, 0.0)))


@pytest.mark.parametrize("method", ["lookup", "ukf"])
def test_noise_free_signals_recover_the_post_to_1e6(method):
    t, base, y, centre, R = whisk_frames(m=0.15, mu=0.3)
    noise = _noise(y, 1e-9)
    setup = Setup((WHISKER,), noise, mu=0.3)
    res = run(make(method, setup, CLEAN), _frames(t, base, y))
    (est,) = res.obstacles
    assert abs(est.x - centre[0]) / abs(centre[0]) < 1e-6
    assert abs(est.y - centre[1]) / abs(centre[1]) < 1e-6
    assert abs(est.radius - R) / R < 1e-6
    assert est.model == "lookup-rotation" and est.frames >= 40


def test_noise_free_with_unknown_friction_recovers_it():
    t, base, y, centre, R = whisk_frames(m=0.2, mu=0.4)
    setup = Setup((WHISKER,), _noise(y, 1e-9), mu=None)
    (est,) = run(make("lookup", setup, CLEAN), _frames(t, base, y)).obstacles
    assert abs(est.mu - 0.4) < 1e-6 and abs(est.radius - R) / R < 1e-6


def test_calibration_errors_within_3_sigma_in_95_percent():
    """Seeded 1% noise: the centre error lies inside the 3-sigma ellipse (d^2 <= 9)."""
    t, base, y, centre, R = whisk_frames(m=0.1, controls=np.linspace(0.004, 0.35, 80))
    noise = _noise(y, 0.01)
    setup = Setup((WHISKER,), noise, mu=0.3)
    rng = np.random.default_rng(2024)
    inside, n = 0, 20
    for _ in range(n):
        noisy = y + noise.array * rng.standard_normal(y.shape)
        (est,) = run(make("ukf", setup), _frames(t, base, noisy)).obstacles
        e = np.array([est.x - centre[0], est.y - centre[1]])
        inside += float(e @ np.linalg.solve(est.covariance[:2, :2], e)) <= 9.0
    assert inside >= 0.95 * n


def _two_posts():
    """A post on the left, one on the right, the first touched again: (parts, setup,
    noisy frames)."""
    a = whisk_frames(L=0.05, m=0.1, onset=0.2, side=1)
    b = whisk_frames(L=0.04, m=0.12, onset=-0.3, side=-1, t0=1.0)
    again = whisk_frames(L=0.05, m=0.1, onset=0.2, side=1, t0=2.0)
    parts = [a, b, again]
    t = np.concatenate([p[0] for p in parts])
    base = np.concatenate([p[1] for p in parts])
    y = np.concatenate([p[2] for p in parts])
    noise = _noise(y, 1e-3)
    noisy = y + noise.array * np.random.default_rng(5).standard_normal(y.shape)
    return parts, Setup((WHISKER,), noise, mu=0.3), _frames(t, base, noisy)


def test_two_posts_give_two_tracks_and_repeated_touches_one():
    parts, setup, frames = _two_posts()
    t, base, noisy = frames.t, frames.base, frames.loads
    # the classic point is the contact at onset, about a radius from the centre
    for method, tol in (("ukf", 5e-3), ("lookup", 5e-3), ("classic", 0.1)):
        est = run(make(method, setup), _frames(t, base, noisy)).obstacles
        assert len(est) == 2, method
        got = sorted((e.y, e.x) for e in est)
        want = sorted((p[3][1], p[3][0]) for p in parts[:2])
        assert np.allclose(got, want, atol=tol * WHISKER.length), method


def test_asking_for_the_estimates_every_frame_changes_nothing():
    """``estimates()`` has no side effects: asked after every frame (as a recording of
    the belief does) or only at the end, the UKF ends with the same numbers; and while
    an episode is still too short to start its track, the belief already shows it."""
    parts, setup, frames = _two_posts()
    quiet = run(make("ukf", setup), frames).obstacles
    est = make("ukf", setup)
    seen = []
    for k in range(len(frames)):
        est.observe(frames.frame(k))
        seen.append(len(est.estimates()))
    assert [o.to_json() for o in est.estimates()] == [o.to_json() for o in quiet]
    assert len(quiet) == 2 and max(seen) == 2 and seen[-1] == 2
    first_contact = int(np.argmax(np.abs(frames.loads[:, 2]) > 0))
    # the first track is believed within a few frames of the first episode's start,
    # long before its filter has enough frames (init_frames) to start for good
    assert seen.index(1) < first_contact + UKFConfig().init_frames


def test_the_frames_waiting_at_an_episodes_end_go_into_its_relinearisation(monkeypatch):
    """At an episode's end the frames still waiting for a batch enter the
    relinearisation only (its result replaces the filter's state) and count as the
    track's; when it fails, they update the filter instead."""
    from tactile.estimation import methods

    t, base, y, centre, R = whisk_frames(m=0.1, controls=np.linspace(0.004, 0.3, 95))
    noise = _noise(y, 0.01)
    noisy = y + noise.array * np.random.default_rng(9).standard_normal(y.shape)
    frames = _frames(*_then_free(t, base, noisy))
    setup = Setup((WHISKER,), noise, mu=0.3)
    cfg = UKFConfig()

    def after(estimator):  # type: ignore[no-untyped-def]
        (ob,) = run(estimator, frames).obstacles
        counts = estimator.filters[0].counts
        return ob, counts, ob.frames - cfg.init_frames - counts["updated"]

    ob, counts, waiting = after(make("ukf", setup))
    assert 0 < waiting < cfg.batch, waiting
    real = methods.refine

    def failing(*args, **kwargs):  # type: ignore[no-untyped-def]
        return dataclasses.replace(real(*args, **kwargs), success=False)

    monkeypatch.setattr(methods, "refine", failing)
    failed, failed_counts, none_waiting = after(make("ukf", setup))
    assert none_waiting == 0
    assert sum(failed_counts.values()) == sum(counts.values()) + waiting
    assert abs(failed.x - centre[0]) < 0.01 * WHISKER.length


def test_several_whiskers_touching_one_post_feed_one_track():
    a = whisk_frames(L=0.05, m=0.1, onset=0.2)
    centre, R = a[3], a[4]
    # A second whisker with its base elsewhere, meeting the same post.
    b_base = np.array([0.01, -0.01])
    rel = centre - b_base
    rho = np.hypot(*rel)
    L_b = math.sqrt(rho**2 - R**2)
    onset_b = math.atan2(rel[1], rel[0]) - math.asin(R / rho)
    b = whisk_frames(L=L_b, m=R / L_b, onset=onset_b, base=tuple(b_base), t0=1.0)
    assert np.allclose(b[3], centre)
    t = np.concatenate([a[0], b[0]])
    base = np.concatenate([a[1], b[1]])
    y = np.concatenate([a[2], b[2]])
    ids = np.concatenate([np.zeros(len(a[0])), np.ones(len(b[0]))]).astype(np.int64)
    noise = _noise(y, 1e-3)
    noisy = y + noise.array * np.random.default_rng(9).standard_normal(y.shape)
    setup = Setup((WHISKER, WHISKER), noise, mu=0.3)
    (est,) = run(make("ukf", setup), Frames(t, ids, base, noisy)).obstacles
    assert est.frames > len(a[0])  # frames of both whiskers updated the one track
    assert np.hypot(est.x - centre[0], est.y - centre[1]) < 1e-3 * WHISKER.length


def test_baselines_on_clean_signals():
    t, base, y, centre, R = whisk_frames(m=0.1, controls=np.linspace(0.004, 0.3, 60))
    setup = Setup((WHISKER,), _noise(y, 1e-9), mu=0.3)
    (inv,) = run(make("inverse", setup), _frames(t, base, y)).obstacles
    assert np.allclose([inv.x, inv.y, inv.radius], [*centre, R], rtol=1e-6)
    (cl,) = run(make("classic", setup), _frames(t, base, y)).obstacles
    assert cl.radius is None
    contact = np.asarray(base[0, :2]) + 0.05 * np.array([math.cos(0.2), math.sin(0.2)])
    # small-deflection theory: the onset contact point, to a few percent of L
    assert np.hypot(cl.x - contact[0], cl.y - contact[1]) < 0.05 * 0.05


@pytest.mark.parametrize(("field", "value", "text"), [
    ("table_resolution", 0.1, "table_resolution: must be in [0.125, 4], got 0.1"),
    ("table_resolution", 8, "table_resolution: must be in [0.125, 4], got 8"),
    ("table_resolution", math.nan, "table_resolution: must be finite, got nan"),
    ("table_resolution", "fine", "table_resolution: must be a real number, got 'fine'"),
    ("inverse_steps", 0, "inverse_steps: must be an integer >= 1, got 0"),
    ("inverse_steps", 50.0, "inverse_steps: must be an integer >= 1, got 50.0"),
])  # fmt: skip
def test_the_accuracy_knobs_are_validated_naming_field_and_value(field, value, text):
    with pytest.raises(TactileInputError) as err:
        MethodConfig(**{field: value})
    assert str(err.value) == text and isinstance(err.value, ValueError)


def test_the_accuracy_knobs_reach_the_tables_and_the_integration(tmp_path):
    """``table_resolution`` picks both lookup methods' grids (a coarse one builds in a
    second); the inversion at 50 Runge-Kutta steps recovers a clean post as at 1000."""
    from tactile.estimation.lookup import scaled_spec

    t, base, y, centre, R = whisk_frames(m=0.1)
    setup = Setup((WHISKER,), _noise(y, 1e-9), mu=0.3)
    coarse = MethodConfig(table_resolution=0.25, cache_dir=str(tmp_path))
    for method in ("lookup", "ukf"):
        est = make(method, setup, coarse)
        assert est._model.table("rotation").spec == scaled_spec("rotation", 0.25)
    assert make("ukf", setup)._model.table("rotation").spec == TableSpec("rotation")
    (few,) = run(make("inverse", setup, MethodConfig(inverse_steps=50)),
                 _frames(t, base, y)).obstacles  # fmt: skip
    (many,) = run(make("inverse", setup), _frames(t, base, y)).obstacles
    assert np.allclose([few.x, few.y, few.radius], [many.x, many.y, many.radius], rtol=1e-7)


def test_crlb_equals_the_gauss_newton_covariance_at_the_optimum():
    t, base, y, centre, R = whisk_frames(m=0.1)
    noise = _noise(y, 0.01)
    motion = classify_motion(base, WHISKER.length)
    obs = Observation(motion, WHISKER, t, base, y)
    bound = crlb([obs], tuple(centre), R, 0.3, noise)
    res = fit_episode(obs, noise, LookupModel(polish=True), mu=0.3)  # clean data: optimum = truth
    assert np.allclose(bound, res.covariance, rtol=1e-3, atol=0)
    assert np.all(np.linalg.eigvalsh(bound) > 0)


@pytest.mark.parametrize("mu", [0.3, None])
def test_the_relinearisations_damped_steps_reach_the_trust_regions_minimum(mu):
    """A fit from a start near its minimum (the relinearisation's, ``near``) takes damped
    Gauss-Newton steps (tactile.estimation.lsq); from the same start scipy's trust region
    finds the same minimum, to a thousandth of its standard deviations."""
    from tactile.estimation.fit import Residuals, anchor_for

    t, base, y, centre, R = whisk_frames(m=0.1, controls=np.linspace(0.004, 0.3, 150))
    noise = _noise(y, 0.01)
    noisy = y + noise.array * np.random.default_rng(5).standard_normal(y.shape)
    obs = Observation(classify_motion(base, WHISKER.length), WHISKER, t, base, noisy)
    anchor = anchor_for(obs)
    problem = Residuals([obs], noise, LookupModel(), anchor, mu, prior_sd=1.0)
    start = anchor.from_world(centre, R)[0] + [0.01, 0.003, 0.2]
    if mu is None:
        start = np.append(start, 0.25)
    trust = problem.solve([start], 100, 1e-10)
    damped = problem.solve([start], 100, 1e-10, damped=True)
    assert trust.success and damped.success, (trust.message, damped.message)
    sd = np.sqrt(np.diag(np.linalg.inv(damped.jac.T @ damped.jac)))
    assert np.all(np.abs(damped.x - trust.x) <= 1e-3 * sd), (damped.x - trust.x) / sd
    assert damped.cost <= trust.cost * (1 + 1e-9)


def test_damped_steps_that_end_where_the_model_holds_fewer_frames_are_redone(monkeypatch):
    """A damped run that ends where the model holds fewer frames than at its start (the
    defect of a rough start: a point past the tip, whose frames the model does not
    hold) is redone by the trust region from the same start, whose minimum is the
    result; the count of frames held is the model's own."""
    from tactile.estimation import fit as fit_module
    from tactile.estimation.fit import Residuals, anchor_for

    t, base, y, centre, R = whisk_frames(m=0.1, controls=np.linspace(0.004, 0.3, 60))
    noise = _noise(y, 0.01)
    obs = Observation(classify_motion(base, WHISKER.length), WHISKER, t, base, y)
    anchor = anchor_for(obs)
    problem = Residuals([obs], noise, LookupModel(), anchor, 0.3, prior_sd=1.0)
    truth = anchor.from_world(centre, R)[0]
    problem.batch(truth[None, :])
    assert problem.held == len(t)
    tip = truth.copy()
    tip[0] = 0.0  # L = l: the first touch at the tip, past which the model holds nothing
    problem.batch(tip[None, :])
    touching = int(np.sum(np.abs(y).sum(axis=1) > 0))
    assert problem.held == len(t) - touching and touching > 50

    real = fit_module.levenberg_marquardt

    def to_the_tip(fun, jac, x0, lower, upper, **kw):  # type: ignore[no-untyped-def]
        out = real(fun, jac, x0, lower, upper, **kw)
        fun(x0)
        r = fun(tip)
        return type(out)(x=tip, cost=0.5 * float(r @ r), fun=r, jac=out.jac, status=1,
                         message="moved", nfev=out.nfev, njev=out.njev)  # fmt: skip

    start = truth + [0.01, 0.003, 0.2]
    trust = problem.solve([start], 100, 1e-10)
    monkeypatch.setattr(fit_module, "levenberg_marquardt", to_the_tip)
    redone = problem.solve([start], 100, 1e-10, damped=True)
    assert np.array_equal(redone.x, trust.x) and redone.cost == trust.cost


@pytest.mark.parametrize("frames", [300, pytest.param(100_000, marks=pytest.mark.extended)])
def test_ukf_covariance_stays_spd_with_outliers_dropouts_and_process_noise(frames):
    """Over 300 frames and over 1e5 (5% of them outliers, every seventh dropped)."""
    t, base, y, centre, R = whisk_frames(m=0.1, controls=np.linspace(0.004, 0.5, frames))
    noise = _noise(y, 0.003)
    rng = np.random.default_rng(11)
    noisy = y + noise.array * rng.standard_normal(y.shape)
    start = 120
    outliers = max(15, frames // 20)
    noisy[start + rng.choice(len(y) - start, outliers, replace=False)] *= 40.0
    motion = classify_motion(base, WHISKER.length)
    model = LookupModel()
    head = Observation(motion, WHISKER, t[5:start], base[5:start], noisy[5:start])
    res = fit_episode(head, noise, model, mu=0.3, prior_sd=1.0)
    cfg = UKFConfig(process_noise=(1e-4, 1e-4, 1e-3, 0.0))
    filt = ObstacleFilter(cfg, res.u, res.u_covariance, anchor=res.anchor, mu=0.3,
                          model=model, noise=noise)  # fmt: skip
    before = filt.covariance
    # A frame the model cannot predict only predicts: P grows by exactly Q.
    far = np.array([0.0, 0.0, base[start, 2] + 3.0])
    assert filt.step(motion, WHISKER, far, noisy[start]) == "unavailable"
    Q = np.diag(np.square(cfg.process_noise[:3]))
    assert np.allclose(filt.covariance, before + Q, rtol=0, atol=1e-12 * np.abs(before + Q).max())
    for k in range(start, len(t)):
        if k % 7 == 0:
            continue  # dropouts
        filt.step(motion, WHISKER, base[k], noisy[k])
        P = filt.covariance
        assert np.allclose(filt._kf.P, filt._kf.P.T, rtol=0, atol=1e-12 * np.abs(P).max())
        assert np.linalg.eigvalsh(P).min() > 0
    assert filt.counts["gated"] >= 0.8 * outliers and filt.counts["updated"] > 100, filt.counts


def test_configs_are_frozen_and_filterpy_is_never_reconfigured():
    cfg = UKFConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.gate = 3.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        MethodConfig().polish = False  # type: ignore[misc]
    t, base, y, centre, R = whisk_frames()
    noise = _noise(y, 0.01)
    y = y + noise.array * np.random.default_rng(1).standard_normal(y.shape)
    est = make("ukf", Setup((WHISKER,), noise, mu=0.3))
    assert isinstance(est, Estimator)
    run(est, _frames(*_then_free(t, base, y)))  # the episode ends: its track is built
    (filt,) = est.filters
    kf = filt._kf
    assert np.array_equal(kf.R, np.eye(3))
    assert np.array_equal(kf.Q, np.diag(np.square(UKFConfig().process_noise[:3])))
    assert kf.hx.__name__ == "_unset"  # every update passed its own hx
    with pytest.raises(ValueError, match="init_frames: must be an integer >= 3"):
        UKFConfig(init_frames=1)


def test_a_robot_driving_while_whisking_uses_the_exact_model():
    """A base translating while it whisks is no motion the table admits: both lookup-based
    methods fit the episode with the exact model (the simulator on the path through the
    frames' poses), and recover the post from the simulator's clean signals of that path.
    (The truth of the smooth program differs from the frames' path by its sampling.)"""
    from tactile.estimation.signals import INPUTS
    from tactile.scene import motion
    from tactile.scene.schema import Scene
    from tactile.simulate import sweep_scene

    program = Scene.from_dict({
        "base": {"motion": [{"kind": "translation", "velocity": [0.02, 0.0]},
                            {"kind": "whisk", "frequency": 2.0, "amplitude": 0.4}]},
        "whiskers": [{"name": "w", "length": WHISKER.length, "EI": WHISKER.EI, "mu": 0.3}],
        "obstacles": [{"centre": [0.055, 0.02], "radius": 0.004}],
        "sensor": {"rate": 500.0, "frames": 130},
    })  # fmt: skip
    t = program.sensor.times()
    poses = motion.whisker_base_poses(program, t)[:, 0]
    waypoints = [[float(a), *map(float, p)] for a, p in zip(t, poses, strict=True)]
    scene = Scene.from_dict({
        "base": {"motion": [{"kind": "path", "waypoints": waypoints}]},
        "whiskers": [{"name": "w", "length": WHISKER.length, "EI": WHISKER.EI, "mu": 0.3}],
        "obstacles": [{"centre": [0.055, 0.02], "radius": 0.004}],
        "sensor": {"rate": 500.0, "frames": 130},
    })  # fmt: skip
    columns = sweep_scene(scene).columns()
    frames = Frames.from_columns({c: columns[c] for c in INPUTS})
    assert classify_motion(frames.base[columns["contact"] == 1], WHISKER.length).kind == "path"
    setup = Setup((WHISKER,), _noise(frames.loads, 1e-9), mu=0.3)
    for method in ("lookup", "ukf"):
        (est,) = run(make(method, setup), frames).obstacles
        assert est.model == "exact", method
        assert np.allclose([est.x, est.y, est.radius], [0.055, 0.02, 0.004], rtol=1e-6), method
        assert est.frames == int(np.sum(columns["contact"]))


def test_a_progressive_update_adds_up_to_the_kalman_update_of_a_linear_measurement():
    """A measurement far more precise than the prior is taken in several steps
    (relinearised in between); for a linear one, here the state itself, they add up to
    the one Kalman update."""
    from tactile.estimation.onset import Anchor

    anchor = Anchor("rotation", 1, (0.0, 0.0, 0.1), WHISKER.length)
    x0 = np.array([np.log(0.5), 0.2, np.log(0.1)])
    P0 = np.array([[0.04, 0.01, 0.0], [0.01, 0.02, 0.005], [0.0, 0.005, 0.3]])
    R = np.diag([1e-6, 4e-6, 1e-4])
    z = x0 + np.array([-0.2, 0.15, 0.5]) * np.sqrt(np.diag(P0))
    filt = ObstacleFilter(UKFConfig(), x0, P0, anchor=anchor, mu=0.3, model=LookupModel(),
                          noise=Noise((1.0, 1.0, 1.0)))  # fmt: skip
    steps = []
    original = filt._update
    filt._update = lambda *a: (steps.append(1), original(*a))  # count the steps
    assert filt.fuse(anchor, z, R, frames=0)
    K = P0 @ np.linalg.inv(P0 + R)
    # The spread of the prediction in units of the noise, trace(R^-1 P0) = 48000, sets
    # the steps: each shrinks it by at most 1 + progressive.
    cfg = UKFConfig()
    lam = np.trace(np.linalg.solve(R, P0))
    expected = min(cfg.max_steps, math.ceil(math.log1p(lam) / math.log1p(cfg.progressive)))
    assert len(steps) == expected > 1
    assert np.allclose(filt.u, x0 + K @ (z - x0), rtol=0, atol=1e-10)
    assert np.allclose(filt.covariance, P0 - K @ P0, rtol=1e-6, atol=1e-14)


def test_only_classic_refuses_curved_whiskers():
    """Classic inverts a straight cantilever's stiffness: from a curved whisker it would
    be silently wrong, so it says so when made. The others model the rest curvature."""
    from tactile.estimation.methods import METHODS
    from tactile.estimation.protocol import Setup
    from tactile.estimation.signals import Noise
    from tactile.whisker import Whisker

    curved = Whisker(0.08, 2.3e-4, rest_curvature=20.0)
    setup = Setup(whiskers=(curved,), noise=Noise((1e-4, 1e-4, 1e-6)))
    with pytest.raises(TactileInputError, match=r"whiskers\[0\]\.rest_curvature: the classic"):
        METHODS["classic"](setup)
    for name, factory in METHODS.items():
        if name != "classic":
            assert factory(setup).setup.whiskers == (curved,)
