"""Scene files: every example loads, the default scene loads, and I/O errors are typed."""

import math
import pathlib
import subprocess
import sys

import pytest

from tactile.scene import DEFAULT_SCENE_TOML, SceneError, default_scene, load_scene, loads_scene
from tactile.scene.motion import BaseRotation, BaseTranslation

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENES = sorted((ROOT / "scenes").glob("*.toml"))
EXPECTED = {
    "paper_translation",
    "paper_rotation",
    "single_post_whisk",
    "post_field",
    "moving_obstacle",
    "array5",
}


def test_the_example_scenes_are_there():
    assert EXPECTED <= {p.stem for p in SCENES}


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_every_example_scene_loads(path):
    scene = load_scene(path)
    assert scene.name and scene.description
    assert scene.whiskers and scene.obstacles and scene.sensor.frames > 1


@pytest.mark.parametrize(
    ("stem", "motion"), [("paper_translation", BaseTranslation), ("paper_rotation", BaseRotation)]
)
def test_paper_scenes_are_the_papers_setups(stem, motion):
    scene = load_scene(ROOT / "scenes" / f"{stem}.toml")
    (w,) = scene.whiskers
    (o,) = scene.obstacles
    L = 0.1
    assert w.length == pytest.approx(3 * L) and w.mu == 0.2
    assert w.EI == pytest.approx(200e9 * math.pi * 0.005**4 / 4)
    assert o.radius == pytest.approx(0.1 * L) and o.centre == pytest.approx((L, 0.1 * L))
    assert [type(m) for m in scene.base.motions] == [motion] and not scene.base.whisking


def test_the_array_and_field_scenes_are_large_enough():
    assert len(load_scene(ROOT / "scenes" / "array5.toml").whiskers) >= 5
    field = load_scene(ROOT / "scenes" / "post_field.toml")
    assert len(field.obstacles) >= 200
    # the generator is pinned (docs/scenes.md): posts k take u[3k], u[3k+1], u[3k+2]
    u = splitmix64_uniforms(2020, 6)
    for k in range(2):
        post = field.obstacles[k]
        assert post.source == f"obstacle_fields[0][{k}]"
        assert post.centre == (0.10 + (1.45 - 0.10) * u[3 * k], 0.14 + (0.45 - 0.14) * u[3 * k + 1])
        assert post.radius == 0.002 + (0.006 - 0.002) * u[3 * k + 2]


def splitmix64_uniforms(seed, count):
    """SplitMix64 in plain Python integers, as docs/scenes.md specifies it."""
    mask, out = 2**64 - 1, []
    for i in range(1, count + 1):
        z = (seed + i * 0x9E3779B97F4A7C15) & mask
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        z ^= z >> 31
        out.append((z >> 11) * 2.0**-53)
    return out


def test_moving_obstacle_scene_moves():
    scene = load_scene(ROOT / "scenes" / "moving_obstacle.toml")
    assert [o.kinematic for o in scene.obstacles] == [True, True]
    assert scene.obstacles[1].path is not None and scene.obstacles[0].velocity == (0.0, -0.005)


def test_the_default_scene():
    scene = default_scene()
    (w,) = scene.whiskers
    assert w.length == 0.08 and w.EI == pytest.approx(75e9 * math.pi * 0.25e-3**4 / 4)
    assert len(scene.obstacles) == 2 and scene.base.whisking
    assert all(s > 0 for s in scene.sensor.noise)
    assert scene == loads_scene(DEFAULT_SCENE_TOML)


def test_file_errors_are_scene_errors(tmp_path):
    with pytest.raises(SceneError, match=r"nope.toml: cannot read scene file: "):
        load_scene(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[whiskers]\nname = 1\n")
    with pytest.raises(SceneError, match=r"bad.toml: invalid TOML: "):
        load_scene(bad)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"name = '\xff'\n")
    with pytest.raises(SceneError, match=r"binary.toml: not UTF-8: "):
        load_scene(binary)
    with pytest.raises(SceneError, match=r"^<string>: invalid TOML: "):
        loads_scene("x = ")


def test_loading_a_scene_does_not_import_pymunk():
    code = (
        "import sys; from tactile.scene import default_scene; from tactile.scene import motion; "
        "import tactile.sensing; s = default_scene(); motion.whisker_base_poses(s, 0.0); "
        "print('pymunk' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_world_is_the_only_pymunk_importer():
    importers = sorted(
        str(p.relative_to(ROOT))
        for p in (ROOT / "tactile").rglob("*.py")
        if any(
            line.strip().startswith(("import pymunk", "from pymunk"))
            for line in p.read_text().splitlines()
        )
    )
    assert importers == ["tactile/scene/world.py"]
