"""A sampled rest curvature ``kappa0(s)`` through every path: scene files, the sweep, the
lookup tables (built for the whisker's samples) and the estimators.

The whisker (:data:`SAMPLED`) is 40 mm long and uniform in section, its curvature falling
linearly from ``25`` to ``12.5`` 1/m (``kappa0 L_w`` from 1 to 0.5), given as five samples
(a cubic spline through samples of a line is that line). Its tables (resolution 0.5) are
built once per module into a temporary directory. The posts' loads come from the scene
simulator (:func:`tactile.bench.suite.single_post`), independent of the tables."""

import math

import numpy as np
import pytest

from tactile.bench.suite import single_post
from tactile.estimation.lookup import TableSpec, build_table
from tactile.estimation.model import LookupModel, classify_motion
from tactile.scene.schema import Scene, SceneError
from tactile.whisker import Whisker

from .conftest import noise_free_estimate

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow

SAMPLES = (25.0, 21.875, 18.75, 15.625, 12.5)
SAMPLED = Whisker(0.04, 1e-6, rest_curvature=SAMPLES)
RESOLUTION = 0.5
MU = 0.3
DISTANCE, M = 0.6, 0.1
#: The sweeps: on the concave side (``side = +1``) they end before its snap.
END = {"rotation": 0.25, "translation": 0.2}
FRAMES = 30
#: A small grid over the gentle part of the contact family (as test_curved.py's).
SMALL = dict(radius_max=0.3, radius_nodes=4, mu_max=0.45, mu_nodes=4, control_max=0.3,
             control_nodes=7, distance_max=0.9, distance_nodes=4)  # fmt: skip


@pytest.fixture(scope="module")
def directory(tmp_path_factory):
    return tmp_path_factory.mktemp("sampled-tables")


@pytest.fixture(scope="module")
def post():
    """``post(mode, side)``: :func:`single_post` of a post at :data:`DISTANCE` and
    :data:`M` (``mu = MU``), simulated once per module."""
    cache = {}

    def get(mode, side):
        if (mode, side) not in cache:
            controls = np.linspace(END[mode] / FRAMES, END[mode], FRAMES)
            cache[mode, side] = single_post(mode, L=DISTANCE * SAMPLED.length, m=M, mu=MU,
                                            controls=controls, onset=0.2, side=side,
                                            whisker=SAMPLED)  # fmt: skip
        return cache[mode, side]

    return get


def _scene(curvature):
    return Scene.from_dict({
        "whiskers": [{"name": "w", "length": 0.04, "EI": 1e-6, "mu": 0.3,
                      "rest_curvature": curvature}],
        "obstacles": [{"centre": [0.03, 0.01], "radius": 0.002}],
        "base": {"motion": [{"kind": "rotation", "rate": 1.0}]},
        "sensor": {"rate": 100.0, "frames": 3},
    })  # fmt: skip


def test_a_scene_file_takes_rest_curvature_samples():
    """``rest_curvature`` as a list gives the whisker its samples (equal samples: their
    constant, which has the closed forms); a list of one, or a sample that is not a
    number, is a named error."""
    assert _scene(list(SAMPLES)).whiskers[0].whisker.rest_curvature == SAMPLES
    assert _scene([20.0, 20.0, 20.0]).whiskers[0].whisker.rest_curvature == 20.0
    with pytest.raises(SceneError, match=r"whiskers\[0\]\.rest_curvature: .*>= 2 numbers"):
        _scene([20.0])
    with pytest.raises(SceneError, match=r"whiskers\[0\]\.rest_curvature\[1\]: must be a number"):
        _scene([20.0, "x"])


@pytest.mark.parametrize("mode", ["rotation", "translation"])
@pytest.mark.parametrize("curvature", [1.0, -1.0])
def test_a_table_of_constant_samples_is_the_constant_curvatures(mode, curvature):
    """A table built from two equal samples goes through every sampled path (the spline,
    evaluated at every stage of the log-radius integration, and the rest curve's
    quadratures and Newton inversions in place of the arc's closed forms) and must give
    the constant curvature's table: to 1e-11 of each field's scale (measured at most
    6e-14: both Newton-converge on the same states), on the concave and the convex side,
    snap fields included."""
    arc = build_table(TableSpec(mode, curvature=curvature, **SMALL))
    curve = build_table(TableSpec(mode, curvature=(curvature, curvature), **SMALL))
    assert curve.values.shape == arc.values.shape
    same = np.isfinite(arc.values) == np.isfinite(curve.values)
    assert same.all() and np.isfinite(arc.values[..., :4]).mean() > 0.9
    scale = np.nanmax(np.abs(arc.values), axis=(0, 1, 2, 3))
    diff = np.nan_to_num(np.abs(curve.values - arc.values)) / scale
    assert np.max(diff) <= 1e-11


@pytest.mark.extended
@pytest.mark.parametrize("side", [1, -1])
@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_the_polished_sampled_table_is_the_simulator(directory, post, mode, side):
    """Every frame the sampled whisker's table covers (all of them: the sweeps end before
    the concave side's snap) to 1e-9 of each channel's full scale: the table is built for
    the whisker's samples and polished on its exact residual. Measured 3e-11 to 6.1e-10,
    the larger on the concave side: the simulator's collocation resolves a spline's
    curvature to a few 1e-10 (its third derivative jumps at the samples)."""
    t, poses, loads, centre, radius = post(mode, side)
    motion = classify_motion(poses, SAMPLED.length)
    assert (motion.kind, motion.side) == (mode, side)
    model = LookupModel(polish=True, resolution=RESOLUTION, directory=directory)
    got = model.loads(motion, np.tile(centre, (len(poses), 1)), radius, MU, poses, SAMPLED)
    assert np.all(np.isfinite(loads)) and np.all(np.isfinite(got))
    contact = np.any(loads != 0.0, axis=1)
    assert contact.sum() == FRAMES and np.all(got[~contact] == 0.0)
    err = np.abs(got - loads) / np.max(np.abs(loads), axis=0)
    assert np.max(err) <= 1e-9


@pytest.mark.extended
@pytest.mark.parametrize("method", ["ukf", "lookup"])
def test_noise_free_sampled_frames_recover_the_post(directory, post, method):
    """Whisking into a post on the concave side (30 contact frames, noise 1e-9 of full
    scale): the post is found to the simulator's accuracy (measured: centre 9.5e-10 of
    ``L``, radius 9.5e-9 of ``R``), bound 1e-6 of each."""
    t, poses, loads, centre, radius = post("rotation", 1)
    est = noise_free_estimate(method, SAMPLED, (t, poses, loads), MU, resolution=RESOLUTION,
                              directory=directory)  # fmt: skip
    miss = math.hypot(est.x - centre[0], est.y - centre[1]) / (DISTANCE * SAMPLED.length)
    assert est.frames == FRAMES
    assert miss <= 1e-6 and abs(est.radius - radius) / radius <= 1e-6


# ----------------------------------------------------------------------------------------
# A general EI(s), sampled: the linear taper given as samples must be the taper
# ----------------------------------------------------------------------------------------

#: A taper of ratio 3 (``EI = (1 - a s)^4``, ``a = 2/3``), 30 mm, and the same whisker with
#: its stiffness given as 129 samples of that quartic: the spline's error is about
#: ``h^4 EI''''/384``, 1.4e-10 of ``EI_0``, 1.2e-8 of the tip's stiffness.
TAPER = Whisker(0.03, 1e-6, taper=3.0)
EI_SAMPLES = tuple((1.0 - (2.0 / 3.0) * s) ** 4 for s in np.linspace(0.0, 1.0, 129))
SAMPLED_EI = Whisker(0.03, 1e-6, stiffness=EI_SAMPLES)


def test_a_sampled_stiffness_is_checked_and_named():
    """``stiffness`` samples: at least two, the base's 1, a positive spline, and no
    taper besides; all ones is the uniform whisker. Scene files name the key."""
    assert Whisker(0.03, 1e-6, stiffness=(1.0, 1.0)).uniform
    for bad, match in [((1.0,), "stiffness: need >= 2"), ((2.0, 1.0), "base's sample must be 1"),
                       ((1.0, 0.01, -0.5, 1.0), "stiffness: must be > 0")]:  # fmt: skip
        with pytest.raises(ValueError, match=match):
            Whisker(0.03, 1e-6, stiffness=bad)
    with pytest.raises(ValueError, match="taper: a sampled stiffness carries its own taper"):
        Whisker(0.03, 1e-6, taper=3.0, stiffness=(1.0, 0.5))
    whisker = {"name": "w", "length": 0.03, "EI": 1e-6, "mu": 0.3, "stiffness": [1.0, "x"]}
    doc = {"whiskers": [whisker], "sensor": {"rate": 1.0, "frames": 1}}
    with pytest.raises(SceneError, match=r"whiskers\[0\]\.stiffness\[1\]: must be a number"):
        Scene.from_dict(doc)
    whisker["stiffness"] = [2.0, 1.0]
    with pytest.raises(SceneError, match=r"whiskers\[0\]\.stiffness: the base's sample must be 1"):
        Scene.from_dict(doc)


@pytest.mark.parametrize("kind", ["rotation", "translation"])
def test_the_onset_distance_of_a_sampled_taper_is_the_tapers(kind):
    """The classic inversion of the onset stiffness: numerically for the samples (Brent's
    method on quadratures), in closed form for the taper. Distances and variances agree
    to 1e-8 relative (measured 3e-10 and 6e-10: the spline's error)."""
    from tactile.estimation.baselines import onset_distance

    scale = 1e-6 / 0.03 ** (1 if kind == "rotation" else 2)
    for k in (3.5, 20.0, 100.0, 300.0):
        got = onset_distance(kind, k * scale, (0.01 * k * scale) ** 2, SAMPLED_EI)
        want = onset_distance(kind, k * scale, (0.01 * k * scale) ** 2, TAPER)
        np.testing.assert_allclose(got, want, rtol=1e-8)
    assert onset_distance(kind, 0.5 * scale, 0.0, SAMPLED_EI) is None  # beyond the tip


@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_a_table_of_a_sampled_taper_is_the_tapers(mode):
    """The table of the sampled stiffness (the fixed-step integrator in ``s``) against the
    taper's (in the log-radius): to 1e-8 of each field's scale (measured 5.3e-11: the
    spline's error)."""
    taper = build_table(TableSpec(mode, taper=3.0, **SMALL))
    sampled = build_table(TableSpec(mode, stiffness=EI_SAMPLES, **SMALL))
    assert np.array_equal(np.isfinite(taper.values), np.isfinite(sampled.values))
    scale = np.nanmax(np.abs(taper.values), axis=(0, 1, 2, 3))
    assert np.nanmax(np.abs(sampled.values - taper.values) / scale) <= 1e-8


@pytest.mark.extended
@pytest.mark.parametrize("method", ["ukf", "lookup"])
def test_noise_free_frames_of_a_sampled_stiffness_recover_the_post(directory, method):
    """The sampled whisker whisked into a post (30 contact frames simulated for it, noise
    1e-9 of full scale), its table built for its samples: the post is found to the
    simulator's accuracy, bound 1e-6 of ``L`` and of ``R``."""
    controls = np.linspace(0.01, 0.3, 30)
    t, poses, loads, centre, radius = single_post(
        "rotation", L=0.018, m=M, mu=MU, controls=controls, whisker=SAMPLED_EI
    )
    est = noise_free_estimate(method, SAMPLED_EI, (t, poses, loads), MU,
                              resolution=RESOLUTION, directory=directory)  # fmt: skip
    assert est.frames == 30
    assert math.hypot(est.x - centre[0], est.y - centre[1]) / 0.018 <= 1e-6
    assert abs(est.radius - radius) / radius <= 1e-6
