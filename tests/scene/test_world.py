"""The pymunk world: the broad phase is exact, obstacles move, pymunk's pitfalls are handled."""

import gc
import math

import numpy as np
import pymunk
import pytest
from scipy.spatial import cKDTree

from tactile.errors import TactileInputError
from tactile.scene import motion
from tactile.scene.schema import Scene
from tactile.scene.world import World

WHISKERS = [
    {"name": "L", "offset": [0.02, 0.015], "angle": 0.6, "length": 0.08, "EI": 2e-4, "mu": 0.2},
    {"name": "C", "offset": [0.025, 0.0], "angle": 0.0, "length": 0.06, "EI": 2e-4, "mu": 0.2},
    {"name": "R", "offset": [0.02, -0.015], "angle": -0.6, "length": 0.1, "EI": 2e-4, "mu": 0.2},
]
MOTIONS = [
    {
        "kind": "path",
        "waypoints": [[0.0, 0.0, 0.0, 0.0], [2.0, 0.2, 0.1, 0.6], [4.0, 0.1, 0.3, 2.0]],
    },
    {"kind": "rotation", "rate": 0.2},
    {"kind": "whisk", "frequency": 1.3, "amplitude": 0.5, "setpoint": 0.1},
]
SENSOR = {"rate": 10.0, "frames": 2}


def scene_of(obstacles, whiskers=WHISKERS, motions=MOTIONS):
    return Scene.from_dict(
        {
            "base": {"motion": motions},
            "whiskers": whiskers,
            "obstacles": obstacles,
            "sensor": SENSOR,
        }
    )


@pytest.fixture(scope="module")
def field():
    """10 000 random posts (seeded) clear of the whisker bases at t = 0."""
    rng = np.random.default_rng(20240601)
    centres = rng.uniform(-0.6, 0.6, (12_000, 2))
    radii = rng.uniform(0.001, 0.005, 12_000)
    bases = np.array([w["offset"] for w in WHISKERS])
    gap = np.linalg.norm(centres[:, None] - bases[None], axis=-1) - radii[:, None]
    keep = np.nonzero(gap.min(axis=1) > 1e-3)[0][:10_000]
    obstacles = [{"centre": list(centres[k]), "radius": float(radii[k])} for k in keep]
    scene = scene_of(obstacles)
    assert len(scene.obstacles) == 10_000
    return scene, World.from_scene(scene)


TIMES = [0.0, 0.37, 1.3, 2.0, 2.9, 4.0, 7.5]


def brute_force(scene, t):
    """Obstacles within L_w of each whisker's base (numpy, no pymunk)."""
    bases = motion.whisker_base_poses(scene, t)
    centres = motion.obstacle_centres(scene.obstacles, t)
    radii = np.array([o.radius for o in scene.obstacles])
    out = []
    for i, w in enumerate(scene.whiskers):
        gap = np.linalg.norm(centres - bases[i, :2], axis=1) - radii
        out.append(np.nonzero(gap <= w.length)[0])
    return out


@pytest.mark.parametrize("t", TIMES)
def test_broad_phase_equals_brute_force_on_10000_posts(field, t):
    scene, world = field
    world.advance_to(t)
    for i, expected in enumerate(brute_force(scene, t)):
        got = world.candidates(i)
        assert got.dtype == np.intp
        np.testing.assert_array_equal(got, expected)
        assert len(expected) > 50  # the test has teeth: the reach is well populated


def sector_samples(base, angle, beta, reach, n=240):
    rho = np.linspace(0.0, reach, n)
    phi = angle + np.linspace(-beta, beta, n)
    return base + (rho[:, None, None] * np.stack([np.cos(phi), np.sin(phi)], -1)[None]).reshape(
        -1, 2
    )


@pytest.mark.parametrize("t", [0.37, 2.9])
@pytest.mark.parametrize("beta", [0.3, math.pi / 2])
def test_sector_broad_phase_against_a_sampled_sector(field, t, beta):
    scene, world = field
    world.advance_to(t)
    for i, w in enumerate(scene.whiskers):
        disk, sector = world.candidates(i), world.candidates(i, max_bend=beta)
        assert set(sector) <= set(disk) and 0 < len(sector) < len(disk)
        base = world.whisker_base(i)
        samples = sector_samples(base.position, base.angle, beta, w.length)
        spacing = w.length * max(1.0, 2 * beta) / 239
        states = [world.obstacle_state(int(k)) for k in disk]
        nearest, _ = cKDTree(samples).query(np.array([o.centre for o in states]))
        radii = np.array([o.radius for o in states])
        inside = np.isin(disk, sector)
        assert np.all(nearest[inside] <= radii[inside] + spacing)
        # the sampled distance bounds the true one from above
        assert np.all(nearest[~inside] > radii[~inside])


def test_touching_counts_and_the_reach_is_all_round():
    whisker = [{"name": "A", "length": 0.125, "EI": 1e-4, "mu": 0.2}]
    obstacles = [
        {"centre": [0.1875, 0.0], "radius": 0.0625},  # touches the reach: 0.1875 - 0.0625 = L
        {"centre": [0.1875 + 2.0**-20, 0.0], "radius": 0.0625},  # just clear
        {"centre": [0.0, 0.1], "radius": 0.01},  # beside the straight whisker
        {"centre": [-0.1, 0.0], "radius": 0.01},  # behind the base
    ]
    world = World.from_scene(scene_of(obstacles, whisker, []))
    # a bent whisker reaches posts beside and behind its base, which a (radius) segment
    # query along the undeformed whisker would never return
    np.testing.assert_array_equal(world.candidates(0), [0, 2, 3])
    np.testing.assert_array_equal(world.candidates(0, max_bend=0.5), [0])
    np.testing.assert_array_equal(world.candidates(0, max_bend=math.pi / 2), [0, 2])


def moving_scene():
    whisker = [{"name": "A", "length": 0.08, "EI": 1e-4, "mu": 0.2}]
    obstacles = [
        {"centre": [0.05, 0.0], "radius": 0.005, "mu": 0.3},  # fixed, always in reach
        {"centre": [0.05, 0.2], "radius": 0.005, "velocity": [0.0, -0.05]},  # arrives at t ~ 2.5
        {
            "path": [[0.0, 0.3, 0.0], [1.0, 0.06, 0.0], [2.0, 0.06, 0.0], [3.0, 0.3, 0.0]],
            "radius": 0.01,
        },
    ]
    return scene_of(obstacles, whisker, [])


def test_moving_obstacles_move():
    world = World.from_scene(moving_scene())
    assert world.time == 0.0
    np.testing.assert_array_equal(world.candidates(0), [0])
    world.advance_to(1.5)
    np.testing.assert_array_equal(world.candidates(0), [0, 2])
    state = world.obstacle_state(2)
    np.testing.assert_allclose(state.centre, [0.06, 0.0]) and np.testing.assert_allclose(
        state.velocity, 0.0
    )
    world.advance_to(3.0)
    np.testing.assert_array_equal(world.candidates(0), [0, 1])
    state = world.obstacle_state(1)
    np.testing.assert_allclose(state.centre, [0.05, 0.2 - 0.05 * 3.0], atol=1e-15)
    np.testing.assert_allclose(state.velocity, [0.0, -0.05])
    assert state.radius == 0.005 and state.mu is None
    assert world.obstacle_state(0).mu == 0.3
    world.advance_to(0.5)  # back in time: positions come from the program, not integration
    np.testing.assert_allclose(world.obstacle_state(2).velocity, [-0.24, 0.0])
    np.testing.assert_allclose(world.obstacle_state(2).centre, [0.18, 0.0])
    body_positions = {
        tuple(b.position) for b in world.space.bodies if b.body_type == pymunk.Body.KINEMATIC
    }
    assert (0.18, 0.0) in {(round(x, 12), round(y, 12)) for x, y in body_positions}


def test_without_reindexing_the_broad_phase_would_be_stale(monkeypatch):
    """The pitfall is real: skip the reindex and a moving obstacle is never found."""
    world = World.from_scene(moving_scene())
    monkeypatch.setattr(world.space, "reindex_shapes_for_body", lambda body: None)
    world.advance_to(1.5)
    assert 2 not in world.candidates(0)


def test_pymunk_queries_are_stale_until_reindexed():
    """pymunk's own behaviour, which World.advance_to works around."""
    space = pymunk.Space()
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    shape = pymunk.Circle(body, 1.0)
    space.add(body, shape)
    body.position = (10.0, 0.0)
    assert space.point_query((10.0, 0.0), 0.5, pymunk.ShapeFilter()) == []
    space.reindex_shapes_for_body(body)
    assert len(space.point_query((10.0, 0.0), 0.5, pymunk.ShapeFilter())) == 1


def test_shapes_refer_to_their_bodies_weakly_in_pymunk():
    shape = pymunk.Circle(pymunk.Body(body_type=pymunk.Body.KINEMATIC), 1.0)
    gc.collect()
    assert shape.body is None


def test_the_world_keeps_its_bodies_alive():
    def build():
        return World.from_scene(moving_scene())  # nothing else escapes

    world = build()
    gc.collect()
    assert len(world.space.shapes) == 3
    assert all(shape.body is not None for shape in world.space.shapes)
    kinematic = [s for s in world.space.shapes if s.body.body_type == pymunk.Body.KINEMATIC]
    assert len(kinematic) == 2
    world.advance_to(1.5)
    gc.collect()
    np.testing.assert_array_equal(world.candidates(0), [0, 2])
    assert tuple(kinematic[1].body.position) == pytest.approx((0.06, 0.0))


def test_whisker_bases_from_pymunk_agree_with_the_motion_functions(field):
    scene, world = field
    for t in TIMES:
        world.advance_to(t)
        poses, rates = motion.whisker_base_poses(scene, t), motion.whisker_base_rates(scene, t)
        for i in range(len(scene.whiskers)):
            b = world.whisker_base(i)
            np.testing.assert_allclose(b.position, poses[i, :2], rtol=0, atol=1e-14)
            np.testing.assert_allclose(b.velocity, rates[i, :2], rtol=0, atol=1e-14)
            assert b.angle == pytest.approx(poses[i, 2], abs=1e-14)
            assert b.angular_rate == pytest.approx(rates[i, 2], abs=1e-14)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda w: w.candidates(3), r"^whisker_index: must be in \[0, 1\), got 3$"),
        (lambda w: w.candidates(-1), r"^whisker_index: must be in \[0, 1\), got -1$"),
        (lambda w: w.candidates(0.0), r"^whisker_index: must be an integer, got 0.0$"),
        (lambda w: w.candidates(0, max_bend=0.0), r"^max_bend: must be in \(0, pi/2\], got 0.0$"),
        (lambda w: w.candidates(0, max_bend=2.0), r"^max_bend: must be in \(0, pi/2\], got 2.0$"),
        (lambda w: w.obstacle_state(3), r"^obstacle_index: must be in \[0, 3\), got 3$"),
        (lambda w: w.advance_to(math.nan), r"^t: must be finite, got nan$"),
    ],
)
def test_bad_arguments(call, message):
    world = World.from_scene(moving_scene())
    with pytest.raises(TactileInputError, match=message):
        call(world)


def test_a_scene_without_obstacles():
    world = World.from_scene(scene_of([]))
    world.advance_to(1.0)
    assert world.candidates(2).shape == (0,)
