"""Fuzzing: any mutation of a valid scene file loads or raises SceneError, nothing else.

The strategies are in tests/strategies.py (one file). Runs are derandomised, so they are
reproducible.
"""

import pathlib
import tomllib

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tactile.scene import DEFAULT_SCENE_TOML, Scene, SceneError, loads_scene
from tests.strategies import scene_mutations, text_edits

ROOT = pathlib.Path(__file__).resolve().parents[2]
SMALL_FIELD = """
[[whiskers]]
name = "A"
length = 0.08
EI = 2e-4
mu = 0.2

[[base.motion]]
kind = "path"
waypoints = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.1, 0.0, 0.2]]

[[obstacle_fields]]
seed = 3
count = 4
x = [0.1, 0.2]
y = [-0.1, 0.1]
radius = [0.001, 0.002]

[sensor]
rate = 100.0
frames = 10
bias = { m = 1e-6 }
"""
TEXTS = [
    DEFAULT_SCENE_TOML,
    SMALL_FIELD,
    *(
        (ROOT / "scenes" / f"{stem}.toml").read_text()
        for stem in ("single_post_whisk", "moving_obstacle", "array5", "paper_rotation")
    ),
]
SETTINGS = settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@SETTINGS
@given(st.sampled_from(TEXTS), st.data())
def test_mutated_scene_tables_load_or_raise_scene_error(text, data):
    doc = data.draw(scene_mutations(tomllib.loads(text)))
    try:
        Scene.from_dict(doc)
    except SceneError as err:
        assert "\n" not in str(err) and str(err)


@SETTINGS
@given(st.sampled_from(TEXTS), st.data())
def test_mutated_scene_text_loads_or_raises_scene_error(text, data):
    edited = data.draw(text_edits(text))
    try:
        loads_scene(edited)
    except SceneError as err:
        assert "\n" not in str(err) and str(err)
