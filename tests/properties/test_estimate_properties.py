"""The estimator's properties under hypothesis: the lookup round trip, and a filter whose
covariance stays symmetric and positive definite whatever it is fed.

Strategies come from tests/strategies.py. The lookup tables here are coarse grids built
into a temporary directory (a fraction of a second each): both properties hold for any
table, the grid only sets how closely the table follows the contact core.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings

from tactile.bench.suite import whisked_post
from tactile.estimation.fit import Observation, fit_episode
from tactile.estimation.lookup import TableSpec
from tactile.estimation.model import LookupModel, classify_motion
from tactile.estimation.signals import Noise
from tactile.estimation.ukf import ObstacleFilter, UKFConfig
from tactile.whisker import Whisker
from tests.strategies import filter_stress, lookup_obstacles

PROPERTY = settings(max_examples=15, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])  # fmt: skip

WHISKER = Whisker(0.080, 2.3e-4)

#: Coarse tables: enough for the properties, quick to build.
SPECS = {mode: TableSpec(mode, radius_max=0.6, radius_nodes=13, mu_max=0.6, mu_nodes=7,
                         control_max=0.6, control_nodes=41)
         for mode in ("rotation", "translation")}  # fmt: skip


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    """The coarse-table lookup model, its tables in a temporary cache."""
    return LookupModel(directory=tmp_path_factory.mktemp("tables"), specs=SPECS)


def _episode(p, n=60, end=0.25):
    """Base poses of a motion the lookup admits into post ``p``, and the post.

    Rotation: the base turns from ``p["angle"]`` (the first touch) by up to ``end`` rad;
    translation: it moves across the whisker by up to ``end`` L. The post is where the
    undeformed whisker first touches it at ``L`` from the base (docs/mechanics.md).
    """
    L, s = p["distance"] * WHISKER.length, p["side"]
    b = np.array([p["x"], p["y"]])
    t = np.array([math.cos(p["angle"]), math.sin(p["angle"])])
    nu = np.array([-t[1], t[0]])
    control = np.linspace(end / n, end, n)
    if p["kind"] == "rotation":
        poses = np.column_stack([np.tile(b, (n, 1)), p["angle"] + s * control])
    else:
        poses = np.column_stack([b + (s * L * control)[:, None] * nu, np.full(n, p["angle"])])
    return poses, b + L * t + s * p["m"] * L * nu, p["m"] * L


@PROPERTY
@given(lookup_obstacles())
def test_lookup_round_trip_recovers_the_post(model, p):
    """Table -> loads -> inversion gives back the same (x, y, R)."""
    poses, centre, R = _episode(p)
    motion = classify_motion(poses, WHISKER.length)
    assert (motion.kind, motion.side) == (p["kind"], p["side"])
    loads = model.loads(motion, centre, R, p["mu"], poses, WHISKER)
    assume(np.all(np.isfinite(loads)))  # within the coarse table, before slip-off
    obs = Observation(motion, WHISKER, np.arange(len(poses)) * 1e-3, poses, loads)
    noise = Noise(tuple(float(v) for v in 1e-9 * np.abs(loads).max(axis=0)))
    res = fit_episode(obs, noise, model, mu=p["mu"])
    L = p["distance"] * WHISKER.length
    assert math.hypot(res.x - centre[0], res.y - centre[1]) <= 1e-6 * L
    assert abs(res.radius - R) <= 1e-5 * R
    assert res.success and res.cost <= 1e-6 * len(poses)


@pytest.fixture(scope="module")
def whisk():
    """A whisked post from the contact core, 0.5 rad of protraction (300 frames)."""
    t, base, y, centre, R = whisked_post(L=0.05, m=0.1, mu=0.3, whisker=WHISKER,
                                         controls=np.linspace(0.002, 0.5, 300))  # fmt: skip
    return t[5:], base[5:], y[5:]


@PROPERTY
@given(filter_stress())
def test_filter_covariance_stays_symmetric_positive_definite(model, whisk, s):
    """Outliers, dropouts, any process noise, batch size and sigma points: after every
    update ``P`` is symmetric and positive definite, and every frame fed has one status."""
    t, base, y = whisk
    rng = np.random.default_rng(s["seed"])
    noise = Noise(tuple(float(v) for v in 0.003 * np.abs(y).max(axis=0)))
    noisy = y + noise.array * rng.standard_normal(y.shape)
    bad = rng.random(len(y)) < s["outliers"]
    bad[:40] = False  # the start: clean frames
    noisy[bad] *= s["gain"]
    keep = rng.random(len(y)) >= s["dropouts"]
    motion = classify_motion(base, WHISKER.length)
    head = Observation(motion, WHISKER, t[:40], base[:40], noisy[:40])
    start = fit_episode(head, noise, model, mu=0.3, prior_sd=1.0)
    cfg = UKFConfig(
        process_noise=s["process_noise"], batch=s["batch"], sigma_points=s["sigma_points"]
    )
    filt = ObstacleFilter(cfg, start.u, start.u_covariance, anchor=start.anchor, mu=0.3,
                          model=model, noise=noise)  # fmt: skip
    rows = np.flatnonzero(keep[40:]) + 40
    fed = 0
    for k in range(0, len(rows), s["batch"]):
        batch = rows[k : k + s["batch"]]
        filt.update(motion, WHISKER, base[batch], noisy[batch])
        fed += len(batch)
        P = filt._kf.P
        scale = np.abs(P).max()
        assert np.all(np.isfinite(P)) and np.allclose(P, P.T, rtol=0, atol=1e-12 * scale)
        assert np.linalg.eigvalsh(filt.covariance).min() > 0
    assert sum(filt.counts.values()) == fed
