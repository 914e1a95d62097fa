"""Scene kinematics: whisking, composition, waypoints, obstacles; rates are derivatives."""

import math

import numpy as np
import pytest

from tactile.scene import motion
from tactile.scene.schema import Scene


def scene_with(motions, whiskers=None, obstacles=()):
    whiskers = whiskers or [{"name": "A", "length": 0.08, "EI": 2e-4, "mu": 0.2}]
    return Scene.from_dict(
        {
            "base": {"motion": motions},
            "whiskers": whiskers,
            "obstacles": list(obstacles),
            "sensor": {"rate": 10.0, "frames": 2},
        }
    )


def test_whisking_angle_is_setpoint_plus_sine():
    t = np.array([0.0, 0.05, 0.125, 0.3])
    f, amp, set_, ph = 2.5, 0.4, 0.1, 0.3
    angle, rate = motion.whisking_angle(t, f, amp, set_, ph)
    for k, tk in enumerate(t):
        assert angle[k] == pytest.approx(
            set_ + amp * math.sin(2 * math.pi * f * tk + ph), abs=1e-15
        )
        assert rate[k] == pytest.approx(2 * math.pi * f * amp * math.cos(2 * math.pi * f * tk + ph))


def test_whisking_is_added_to_each_driven_whiskers_mount_angle():
    whiskers = [
        {"name": "A", "angle": 0.2, "length": 0.08, "EI": 2e-4, "mu": 0.2},
        {"name": "B", "angle": -0.3, "offset": [0.0, 0.01], "length": 0.08, "EI": 2e-4, "mu": 0.2},
    ]
    scene = scene_with(
        [
            {"kind": "whisk", "frequency": 2.0, "amplitude": 0.5, "setpoint": 0.1},
            {"kind": "whisk", "frequency": 3.0, "amplitude": 0.2, "phase": 1.0, "whiskers": ["B"]},
        ],
        whiskers,
    )
    t = np.linspace(0.0, 1.0, 7)
    poses = motion.whisker_base_poses(scene, t)
    first = 0.1 + 0.5 * np.sin(2 * np.pi * 2.0 * t)
    second = 0.2 * np.sin(2 * np.pi * 3.0 * t + 1.0)
    assert poses.shape == (7, 2, 3)
    np.testing.assert_allclose(poses[:, 0, 2], 0.2 + first, atol=1e-15)
    np.testing.assert_allclose(poses[:, 1, 2], -0.3 + first + second, atol=1e-15)
    # whisking turns a whisker about its own base: the base does not move
    np.testing.assert_array_equal(poses[:, 1, :2], np.broadcast_to([0.0, 0.01], (7, 2)))


def test_translation_then_rotation_and_rotation_then_translation():
    v, w, t = (0.02, 0.01), 0.5, np.array([0.0, 0.7, 2.0])
    tr = scene_with([{"kind": "translation", "velocity": list(v)}, {"kind": "rotation", "rate": w}])
    rt = scene_with([{"kind": "rotation", "rate": w}, {"kind": "translation", "velocity": list(v)}])
    a = motion.body_pose(tr.base, t)
    np.testing.assert_allclose(a, np.stack([v[0] * t, v[1] * t, w * t], axis=-1), atol=1e-15)
    b = motion.body_pose(rt.base, t)
    c, s = np.cos(w * t), np.sin(w * t)
    expected = np.stack([(c * v[0] - s * v[1]) * t, (s * v[0] + c * v[1]) * t, w * t], axis=-1)
    np.testing.assert_allclose(b, expected, atol=1e-15)


def test_the_mount_offset_turns_with_the_body():
    whiskers = [
        {"name": "A", "offset": [0.02, 0.01], "angle": 0.3, "length": 0.08, "EI": 2e-4, "mu": 0}
    ]
    scene = Scene.from_dict(
        {
            "base": {"pose": [1.0, 2.0, math.pi / 2]},
            "whiskers": whiskers,
            "sensor": {"rate": 10.0, "frames": 1},
        }
    )
    pose = motion.whisker_base_poses(scene, 0.0)
    assert pose.shape == (1, 3)
    np.testing.assert_allclose(pose[0], [1.0 - 0.01, 2.0 + 0.02, math.pi / 2 + 0.3], atol=1e-15)


def test_waypoints_interpolate_linearly_and_hold_outside():
    knots = [[1.0, 0.0, 0.0, 0.0], [2.0, 0.1, 0.0, 0.5], [4.0, 0.1, 0.2, -0.5]]
    scene = scene_with([{"kind": "path", "waypoints": knots}])
    t = np.array([0.0, 1.0, 1.5, 2.0, 3.0, 4.0, 9.0])
    pose = motion.body_pose(scene.base, t)
    expected = [
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.05, 0.0, 0.25],
        [0.1, 0.0, 0.5],
        [0.1, 0.1, 0.0],
        [0.1, 0.2, -0.5],
        [0.1, 0.2, -0.5],
    ]
    np.testing.assert_allclose(pose, expected, atol=1e-15)
    rate = motion.body_pose_rate(scene.base, t)
    # right derivatives: at a knot, the slope of the segment that starts there
    np.testing.assert_allclose(
        rate,
        [
            [0, 0, 0],
            [0.1, 0, 0.5],
            [0.1, 0, 0.5],
            [0, 0.1, -0.5],
            [0, 0.1, -0.5],
            [0, 0, 0],
            [0, 0, 0],
        ],
        atol=1e-15,
    )


def test_interpolate_shapes():
    values, rates = motion.interpolate(np.zeros((4, 5)), [0.0, 1.0], [[0.0, 1.0], [1.0, 3.0]])
    assert values.shape == rates.shape == (4, 5, 2)
    values, rates = motion.interpolate(0.5, [0.0, 1.0], [[0.0, 1.0], [1.0, 3.0]])
    np.testing.assert_allclose(values, [0.5, 2.0]) and np.testing.assert_allclose(rates, [1.0, 2.0])


def test_compose_is_associative_and_inverts():
    rng = np.random.default_rng(4)
    a, b, c = rng.normal(size=(3, 6, 3))
    zero = np.zeros((6, 3))
    left = motion.compose(motion.compose(a, zero, b, zero)[0], zero, c, zero)[0]
    right = motion.compose(a, zero, motion.compose(b, zero, c, zero)[0], zero)[0]
    np.testing.assert_allclose(left, right, atol=1e-13)
    h = a[:, 2]
    inverse = np.stack(
        [-np.cos(h) * a[:, 0] - np.sin(h) * a[:, 1], np.sin(h) * a[:, 0] - np.cos(h) * a[:, 1], -h],
        -1,
    )
    np.testing.assert_allclose(motion.compose(a, zero, inverse, zero)[0], 0.0, atol=1e-13)


def composite_scene():
    whiskers = [
        {"name": "A", "offset": [0.03, -0.01], "angle": 0.4, "length": 0.08, "EI": 2e-4, "mu": 0.2},
        {"name": "B", "offset": [0.01, 0.02], "angle": -0.2, "length": 0.05, "EI": 2e-4, "mu": 0.2},
    ]
    motions = [
        {
            "kind": "path",
            "waypoints": [[0.0, 0.0, 0.0, 0.0], [2.0, 0.3, 0.1, 0.4], [4.0, 0.5, 0.4, 1.0]],
        },
        {"kind": "rotation", "rate": 0.3},
        {"kind": "translation", "velocity": [0.01, -0.02]},
        {"kind": "whisk", "frequency": 1.5, "amplitude": 0.4, "setpoint": 0.05, "phase": 0.2},
    ]
    obstacles = [
        {"centre": [0.5, 0.5], "radius": 0.01},
        {"centre": [0.5, -0.5], "radius": 0.01, "velocity": [0.1, 0.2]},
        {"path": [[0.5, 1.0, 1.0], [1.5, 1.2, 0.9], [3.0, 1.2, 1.5]], "radius": 0.01},
    ]
    return scene_with(motions, whiskers, obstacles)


def test_rates_are_the_derivatives_of_the_poses():
    scene = composite_scene()
    rng = np.random.default_rng(7)
    t = np.sort(rng.uniform(0.05, 3.9, 20))
    t = t[np.min(np.abs(t[:, None] - np.array([2.0])[None]), axis=1) > 1e-3]  # off the kink
    h = 1e-6

    def diff(f):
        return (f(t + h) - f(t - h)) / (2 * h)

    np.testing.assert_allclose(
        motion.body_pose_rate(scene.base, t),
        diff(lambda s: motion.body_pose(scene.base, s)),
        atol=1e-7,
    )
    np.testing.assert_allclose(
        motion.whisker_base_rates(scene, t),
        diff(lambda s: motion.whisker_base_poses(scene, s)),
        atol=1e-7,
    )
    t = t[np.abs(t - 1.5) > 1e-3]
    np.testing.assert_allclose(
        motion.obstacle_velocities(scene.obstacles, t),
        diff(lambda s: motion.obstacle_centres(scene.obstacles, s)),
        atol=1e-7,
    )


def test_the_composite_body_pose_is_the_product_of_its_parts():
    scene = composite_scene()
    t = 1.3
    px, py, ph = (
        np.interp(t, [0, 2, 4], [0, 0.3, 0.5]),
        np.interp(t, [0, 2, 4], [0, 0.1, 0.4]),
        np.interp(t, [0, 2, 4], [0, 0.4, 1.0]),
    )
    heading = ph + 0.3 * t
    c, s = math.cos(heading), math.sin(heading)
    expected = [px + (c * 0.01 - s * -0.02) * t, py + (s * 0.01 + c * -0.02) * t, heading]
    np.testing.assert_allclose(motion.body_pose(scene.base, t), expected, atol=1e-15)


def test_obstacle_centres():
    scene = composite_scene()
    t = np.array([0.0, 1.0, 2.0, 5.0])
    centres = motion.obstacle_centres(scene.obstacles, t)
    assert centres.shape == (4, 3, 2)
    np.testing.assert_array_equal(centres[:, 0], np.broadcast_to([0.5, 0.5], (4, 2)))
    np.testing.assert_allclose(centres[:, 1], np.stack([0.5 + 0.1 * t, -0.5 + 0.2 * t], -1))
    np.testing.assert_allclose(centres[:, 2], [[1.0, 1.0], [1.1, 0.95], [1.2, 1.1], [1.2, 1.5]])
    assert scene.obstacles[2].centre == (1.0, 1.0)  # held before the path starts
    velocities = motion.obstacle_velocities(scene.obstacles, t)
    np.testing.assert_allclose(velocities[:, 2], [[0, 0], [0.2, -0.1], [0, 0.4], [0, 0]])


def test_shapes_follow_the_times():
    scene = composite_scene()
    assert motion.body_pose(scene.base, 0.5).shape == (3,)
    assert motion.body_pose(scene.base, np.zeros(5)).shape == (5, 3)
    assert motion.whisker_base_poses(scene, np.zeros((2, 5))).shape == (2, 5, 2, 3)
    assert motion.obstacle_centres(scene.obstacles, 0.0).shape == (3, 2)
