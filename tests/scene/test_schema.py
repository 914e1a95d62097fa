"""Scene validation: every rule gives one line naming the field's path and the value."""

import copy
import math

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.scene.motion import BasePath, BaseRotation, BaseTranslation
from tactile.scene.schema import (
    MAX_FIELD_POSTS,
    Scene,
    SceneError,
    check_positive,
    check_real,
    check_table,
    field_uniforms,
)

DELETE = object()


def minimal() -> dict:
    """A small valid scene, as tomllib would parse it."""
    return {
        "name": "t",
        "base": {
            "pose": [0.0, 0.0, 0.0],
            "motion": [
                {"kind": "translation", "velocity": [0.0, 0.01]},
                {"kind": "whisk", "frequency": 2.0, "amplitude": 0.3},
            ],
        },
        "whiskers": [
            {"name": "A", "length": 0.08, "EI": 2.3e-4, "mu": 0.2},
            {
                "name": "B",
                "offset": [0.0, 0.01],
                "angle": 0.5,
                "length": 0.06,
                "youngs_modulus": 75e9,
                "section_radius": 2.5e-4,
                "mu": 0.2,
            },
        ],
        "obstacles": [
            {"centre": [0.05, 0.02], "radius": 0.003},
            {"centre": [0.06, -0.02], "radius": 0.002, "mu": 0.4, "velocity": [0.0, 0.01]},
            {"path": [[0.0, 0.07, 0.0], [1.0, 0.07, 0.01]], "radius": 0.002},
        ],
        "obstacle_fields": [
            {"seed": 1, "count": 5, "x": [0.1, 0.2], "y": [-0.1, 0.1], "radius": [0.001, 0.002]}
        ],
        "sensor": {
            "rate": 100.0,
            "duration": 1.0,
            "noise": {"fx": 1e-4},
            "bias": {},
            "quantisation": {"m": 1e-7},
        },
    }


def mutate(data: dict, path: tuple, value: object) -> dict:
    out = copy.deepcopy(data)
    node = out
    for key in path[:-1]:
        node = node[key]
    if value is DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return out


# (path to change, new value, the whole expected message)
CASES = [
    (("obstacles", 0, "radius"), -0.01, "obstacles[0].radius: must be > 0, got -0.01"),
    (("obstacles", 2, "radius"), 0, "obstacles[2].radius: must be > 0, got 0"),
    (("whiskers", 0, "length"), math.nan, "whiskers[0].length: must be finite, got nan"),
    (("whiskers", 0, "length"), math.inf, "whiskers[0].length: must be finite, got inf"),
    (("whiskers", 0, "length"), -math.inf, "whiskers[0].length: must be finite, got -inf"),
    (("whiskers", 0, "length"), "0.08", "whiskers[0].length: must be a number, got '0.08'"),
    (("whiskers", 0, "mu"), True, "whiskers[0].mu: must be a number, got True"),
    (("whiskers", 0, "mu"), -0.1, "whiskers[0].mu: must be >= 0, got -0.1"),
    (("whiskers", 0, "EI"), 0.0, "whiskers[0].EI: must be > 0, got 0.0"),
    (("whiskers", 1, "youngs_modulus"), -1.0, "whiskers[1].youngs_modulus: must be > 0, got -1.0"),
    (("whiskers", 1, "section_radius"), 0, "whiskers[1].section_radius: must be > 0, got 0"),
    (
        ("whiskers", 1, "section_radius"),
        1e-90,
        "whiskers[1].section_radius: EI = E pi r^4 / 4 underflows to 0, got 1e-90",
    ),
    (
        ("whiskers", 0, "length"),
        2e16,
        "whiskers[0].length: must be at most 1e+15 in magnitude, got 2e+16",
    ),
    (
        ("whiskers", 0, "offset"),
        [1.0],
        "whiskers[0].offset: must be a list of 2 numbers, got [1.0]",
    ),
    (("whiskers", 0, "offset"), [0.0, "x"], "whiskers[0].offset[1]: must be a number, got 'x'"),
    (("whiskers", 0, "angle"), None, "whiskers[0].angle: must be a number, got None"),
    (("whiskers", 0, "name"), "", "whiskers[0].name: must be a non-empty string, got ''"),
    (("whiskers", 1, "name"), "A", "whiskers[1].name: duplicate of whiskers[0].name, got 'A'"),
    (("whiskers",), [], "whiskers: must be an array of at least 1 tables, got []"),
    (
        ("whiskers",),
        {"name": "A"},
        "whiskers: must be an array of at least 1 tables, got {'name': 'A'}",
    ),
    (("whiskers", 0), 3, "whiskers[0]: must be a table, got 3"),
    (("sensor", "rate"), 0.0, "sensor.rate: must be > 0, got 0.0"),
    (
        ("sensor", "frames"),
        10,
        "sensor: give exactly one of duration and frames, got duration and frames",
    ),
    (("sensor", "duration"), -1.0, "sensor.duration: must be >= 0, got -1.0"),
    (
        ("sensor", "duration"),
        1e8,
        "sensor.duration: more than 1000000000 frames at rate 100.0 Hz, got 100000000.0",
    ),
    (("sensor", "noise", "fx"), -1e-4, "sensor.noise.fx: must be >= 0, got -0.0001"),
    (("sensor", "noise", "fz"), 1e-4, "sensor.noise.fz: unknown key (known: fx, fy, m)"),
    (("sensor", "bias", "m"), "1", "sensor.bias.m: must be a number, got '1'"),
    (("sensor", "quantisation", "fy"), -1.0, "sensor.quantisation.fy: must be >= 0, got -1.0"),
    (("sensor", "seed"), -1, "sensor.seed: must be in [0, 9223372036854775807], got -1"),
    (("sensor", "seed"), 1.0, "sensor.seed: must be an integer, got 1.0"),
    (("sensor", "noise"), 1e-4, "sensor.noise: must be a table, got 0.0001"),
    (("base", "pose"), [0.0, 0.0], "base.pose: must be a list of 3 numbers, got [0.0, 0.0]"),
    (("base", "pose", 2), math.nan, "base.pose[2]: must be finite, got nan"),
    (
        ("base", "motion", 0, "kind"),
        "spin",
        "base.motion[0].kind: must be one of "
        "'path', 'rotation', 'translation', 'whisk', got 'spin'",
    ),
    (("base", "motion", 0, "kind"), DELETE, "base.motion[0].kind: required key missing"),
    (
        ("base", "motion", 0, "rate"),
        1.0,
        "base.motion[0].rate: unknown key (known: kind, velocity)",
    ),
    (("base", "motion", 1, "frequency"), 0.0, "base.motion[1].frequency: must be > 0, got 0.0"),
    (("base", "motion", 1, "amplitude"), -0.1, "base.motion[1].amplitude: must be >= 0, got -0.1"),
    (("base", "motion", 1, "phase"), math.inf, "base.motion[1].phase: must be finite, got inf"),
    (
        ("base", "motion", 1, "whiskers"),
        ["C"],
        "base.motion[1].whiskers[0]: unknown whisker, got 'C'",
    ),
    (
        ("base", "motion", 1, "whiskers"),
        [],
        "base.motion[1].whiskers: must be a non-empty list of whisker names, got []",
    ),
    (
        ("base", "motion", 0),
        {"kind": "path", "waypoints": [[0.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]},
        "base.motion[0].waypoints[1][0]: times must increase strictly, got 0.0 after 0.0",
    ),
    (
        ("base", "motion", 0),
        {"kind": "path", "waypoints": [[0.0, 0.0, 0.0, 0.0]]},
        "base.motion[0].waypoints: must be a list of at least 2 rows of 4 numbers, "
        "got [[0.0, 0.0, 0.0, 0.0]]",
    ),
    (
        ("base", "motion", 0),
        {"kind": "path", "waypoints": [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]},
        "base.motion[0].waypoints[0]: must be a list of 4 numbers, got [0.0, 0.0, 0.0]",
    ),
    (("base", "spin"), 1.0, "base.spin: unknown key (known: motion, pose)"),
    (("obstacles", 0, "centre"), DELETE, "obstacles[0].centre: required key missing"),
    (("obstacles", 0, "radius"), DELETE, "obstacles[0].radius: required key missing"),
    (("obstacles", 0, "mu"), -1.0, "obstacles[0].mu: must be >= 0, got -1.0"),
    (
        ("obstacles", 1, "velocity"),
        [1.0, 2.0, 3.0],
        "obstacles[1].velocity: must be a list of 2 numbers, got [1.0, 2.0, 3.0]",
    ),
    (
        ("obstacles", 2, "velocity"),
        [0.0, 1.0],
        "obstacles[2].velocity: unknown key (known: mu, path, radius)",
    ),
    (
        ("obstacles", 2, "path"),
        [[0.0, 0.07, 0.0], [-1.0, 0.07, 0.01]],
        "obstacles[2].path[1][0]: times must increase strictly, got -1.0 after 0.0",
    ),
    (
        ("obstacle_fields", 0, "count"),
        0,
        f"obstacle_fields[0].count: must be in [1, {MAX_FIELD_POSTS}], got 0",
    ),
    (("obstacle_fields", 0, "count"), 2.5, "obstacle_fields[0].count: must be an integer, got 2.5"),
    (
        ("obstacle_fields", 0, "x"),
        [0.2, 0.1],
        "obstacle_fields[0].x: must be [low, high] with low <= high, got [0.2, 0.1]",
    ),
    (
        ("obstacle_fields", 0, "radius"),
        [-0.001, 0.002],
        "obstacle_fields[0].radius[0]: must be > 0, got -0.001",
    ),
    (
        ("obstacle_fields", 0, "radius"),
        -0.001,
        "obstacle_fields[0].radius: must be > 0, got -0.001",
    ),
    (("obstacle_fields", 0, "seed"), DELETE, "obstacle_fields[0].seed: required key missing"),
    (
        ("obstacle_fields", 0, "seed"),
        -3,
        "obstacle_fields[0].seed: must be in [0, 9223372036854775807], got -3",
    ),
    (("name",), 5, "name: must be a non-empty string, got 5"),
    (("description",), 1, "description: must be a string, got 1"),
    (("sensor",), DELETE, "sensor: required key missing"),
    (("whiskers",), DELETE, "whiskers: required key missing"),
    (
        ("obstacles",),
        {"centre": [0, 0]},
        "obstacles: must be an array of tables, got {'centre': [0, 0]}",
    ),
]


@pytest.mark.parametrize(
    ("path", "value", "message"),
    CASES,
    ids=[m.split(":")[0] + f"-{i}" for i, (_, _, m) in enumerate(CASES)],
)
def test_each_rule_names_the_field_and_the_value(path, value, message):
    with pytest.raises(SceneError) as err:
        Scene.from_dict(mutate(minimal(), path, value))
    assert str(err.value) == message
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("path", "key", "prefix"),
    [
        (("whiskers", 0), "lenght", "whiskers[0].lenght: unknown key"),
        ((), "whisker", "whisker: unknown key"),
        (("sensor",), "durration", "sensor.durration: unknown key"),
        (("obstacles", 1), "radious", "obstacles[1].radious: unknown key"),
        (("obstacle_fields", 0), "counts", "obstacle_fields[0].counts: unknown key"),
        (("base", "motion", 1), "freq", "base.motion[1].freq: unknown key"),
    ],
)
def test_unknown_keys_are_errors(path, key, prefix):
    data = minimal()
    node = data
    for k in path:
        node = node[k]
    node[key] = 1.0
    with pytest.raises(SceneError) as err:
        Scene.from_dict(data)
    assert str(err.value).startswith(prefix + " (known: ")


def test_the_unknown_key_message_lists_the_known_ones():
    data = mutate(minimal(), ("whiskers", 0, "lenght"), 0.1)
    with pytest.raises(SceneError, match=r"known: EI, angle, length, mu, name, offset"):
        Scene.from_dict(data)


@pytest.mark.parametrize(
    ("drop", "message"),
    [
        ("length", "whiskers[1].length: required key missing"),
        ("mu", "whiskers[1].mu: required key missing"),
        ("name", "whiskers[1].name: required key missing"),
        ("section_radius", "whiskers[1].section_radius: required key missing"),
        ("youngs_modulus", "whiskers[1].youngs_modulus: required key missing"),
    ],
)
def test_missing_required_whisker_fields(drop, message):
    with pytest.raises(SceneError) as err:
        Scene.from_dict(mutate(minimal(), ("whiskers", 1, drop), DELETE))
    assert str(err.value) == message


def test_stiffness_is_either_EI_or_material():
    data = mutate(minimal(), ("whiskers", 1, "EI"), 1e-4)
    with pytest.raises(SceneError) as err:
        Scene.from_dict(data)
    assert str(err.value) == (
        "whiskers[1]: give either EI or youngs_modulus and section_radius, "
        "got EI and youngs_modulus and section_radius"
    )
    data = mutate(minimal(), ("whiskers", 0, "EI"), DELETE)
    with pytest.raises(SceneError, match=r"^whiskers\[0\].EI: required key missing"):
        Scene.from_dict(data)


def test_sensor_needs_duration_or_frames():
    data = mutate(minimal(), ("sensor", "duration"), DELETE)
    with pytest.raises(SceneError) as err:
        Scene.from_dict(data)
    assert str(err.value) == "sensor: give exactly one of duration and frames, got neither"


@pytest.mark.parametrize(
    ("centre", "radius"),
    [
        ([0.0, 0.0], 0.003),  # the base at the centre
        ([0.002, 0.0], 0.003),  # inside
        ([0.25, 0.0], 0.25),  # touching: distance == radius exactly (binary fractions)
    ],
)
def test_base_inside_or_touching_an_obstacle_is_an_error(centre, radius):
    data = mutate(minimal(), ("obstacles", 0), {"centre": centre, "radius": radius})
    with pytest.raises(SceneError) as err:
        Scene.from_dict(data)
    msg = str(err.value)
    assert msg.startswith("obstacles[0]: overlapping base and obstacle: whiskers[0] (A)")
    assert f"radius {radius!r} m" in msg and "\n" not in msg


def test_the_overlap_uses_the_base_pose_and_the_mount_offset():
    # whisker B sits at (0, 0.01) on the body; the body starts at (1, 2) turned by pi/2,
    # so B's base is at (1 - 0.01, 2).
    data = mutate(minimal(), ("base", "pose"), [1.0, 2.0, math.pi / 2])
    data = mutate(data, ("obstacles", 0), {"centre": [0.99, 2.001], "radius": 0.002})
    data = mutate(data, ("obstacle_fields",), [])
    with pytest.raises(
        SceneError, match=r"^obstacles\[0\]: overlapping base and obstacle: whiskers\[1\] \(B\)"
    ):
        Scene.from_dict(data)


def test_an_overlap_with_a_field_post_names_the_post():
    data = mutate(minimal(), ("obstacle_fields", 0, "x"), [-0.001, 0.001])
    data = mutate(data, ("obstacle_fields", 0, "y"), [-0.001, 0.001])
    with pytest.raises(
        SceneError, match=r"^obstacle_fields\[0\]\[0\]: overlapping base and obstacle"
    ):
        Scene.from_dict(data)


def test_obstacles_that_reach_the_base_later_are_fine():
    # a post 1 cm ahead of whisker A's base; the base drives through it after t = 0
    data = mutate(minimal(), ("obstacles", 0), {"centre": [0.0, 0.02], "radius": 0.005})
    scene = Scene.from_dict(data)
    assert scene.obstacles[0].centre == (0.0, 0.02)


def test_errors_are_typed():
    assert issubclass(SceneError, TactileInputError) and issubclass(SceneError, ValueError)


def test_check_functions_return_coerced_values():
    assert check_real("a", 3) == 3.0 and isinstance(check_real("a", 3), float)
    assert check_positive("a", 2) == 2.0
    assert check_table("t", {"x": 1}, required=("x",)) == {"x": 1}
    with pytest.raises(SceneError, match=r"^t: must be a table, got \[1\]$"):
        check_table("t", [1])


def test_a_valid_scene_is_parsed_into_frozen_values():
    scene = Scene.from_dict(minimal())
    assert [w.name for w in scene.whiskers] == ["A", "B"]
    b = scene.whiskers[1]
    assert b.EI == pytest.approx(75e9 * math.pi * 2.5e-4**4 / 4, rel=1e-15)
    assert b.offset == (0.0, 0.01) and b.angle == 0.5 and scene.whiskers[0].angle == 0.0
    assert isinstance(scene.base.motions[0], BaseTranslation)
    assert scene.base.whisking[0].whiskers == (0, 1)  # all whiskers by default
    assert len(scene.obstacles) == 3 + 5
    assert [o.kinematic for o in scene.obstacles[:4]] == [False, True, True, False]
    assert scene.obstacles[2].centre == (0.07, 0.0)
    assert scene.obstacles[5].source == "obstacle_fields[0][2]"
    assert scene.contact_mu(0, 0) == 0.2 and scene.contact_mu(0, 1) == 0.4
    assert scene.sensor.frames == 101 and scene.sensor.noise == (1e-4, 0.0, 0.0)
    with pytest.raises(AttributeError):
        scene.name = "x"  # type: ignore[misc]
    with pytest.raises(AttributeError):
        scene.whiskers[0].mu = 1.0  # type: ignore[misc]


def test_motion_kinds_and_whisker_targets():
    data = mutate(
        minimal(),
        ("base", "motion"),
        [
            {"kind": "rotation", "rate": 0.5},
            {"kind": "path", "waypoints": [[0.0, 0.0, 0.0, 0.0], [1.0, 0.1, 0.0, 0.2]]},
            {"kind": "whisk", "frequency": 1.0, "amplitude": 0.1, "whiskers": ["B"]},
        ],
    )
    scene = Scene.from_dict(data)
    assert isinstance(scene.base.motions[0], BaseRotation)
    assert isinstance(scene.base.motions[1], BasePath)
    assert scene.base.motions[1].waypoints.values[1] == (0.1, 0.0, 0.2)
    assert scene.base.whisking[0].whiskers == (1,)


def test_field_generator_is_splitmix64():
    # The first two outputs of SplitMix64 seeded with 0 (Steele, Lea & Flood 2014).
    first, second = 0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4
    u = field_uniforms(0, 2)
    assert u[0] == (first >> 11) * 2.0**-53 and u[1] == (second >> 11) * 2.0**-53
    assert np.all((field_uniforms(12345, 10_000) >= 0) & (field_uniforms(12345, 10_000) < 1))


def test_field_posts_are_deterministic_and_in_range():
    a = Scene.from_dict(minimal()).obstacles[3:]
    b = Scene.from_dict(minimal()).obstacles[3:]
    assert a == b
    xs = np.array([o.centre for o in a])
    rs = np.array([o.radius for o in a])
    assert np.all((xs[:, 0] >= 0.1) & (xs[:, 0] <= 0.2) & (np.abs(xs[:, 1]) <= 0.1))
    assert np.all((rs >= 0.001) & (rs <= 0.002))
    other = Scene.from_dict(mutate(minimal(), ("obstacle_fields", 0, "seed"), 2)).obstacles[3:]
    assert other != a


def test_a_scene_along_poses_is_the_scene_its_file_would_give():
    """``Scene.along_poses`` builds from values the scene ``from_dict`` builds from the
    equivalent document, and refuses what it refuses (here: the base inside the post)."""
    from tactile.whisker import Whisker

    whisker = Whisker(0.08, 2.3e-4, taper=3.0, rest_curvature=(5.0, 2.0))
    poses = np.array([[0.0, 0.0, 0.1], [0.001, 0.0, 0.2], [0.002, 0.001, 0.3]])
    scene = Scene.along_poses(whisker, poses, mu=0.2, obstacles=[((0.05, 0.01), 0.002)])
    doc = {
        "whiskers": [{"name": "w", "length": 0.08, "EI": 2.3e-4, "mu": 0.2, "taper": 3.0,
                      "rest_curvature": [5.0, 2.0]}],
        "obstacles": [{"centre": [0.05, 0.01], "radius": 0.002}],
        "base": {"motion": [{"kind": "path",
                             "waypoints": [[float(k), *p] for k, p in enumerate(poses.tolist())]}]},
        "sensor": {"rate": 1.0, "frames": 3},
    }  # fmt: skip
    assert scene == Scene.from_dict(doc)
    with pytest.raises(SceneError, match=r"^obstacles\[0\]: overlapping base and obstacle"):
        Scene.along_poses(whisker, poses, mu=0.2, obstacles=[((0.0, 0.0), 0.002)])
    with pytest.raises(SceneError, match=r"^whiskers\[0\]\.mu: "):
        Scene.along_poses(whisker, poses, mu=-1.0)
