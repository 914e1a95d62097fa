"""Fuzzing: any mutation of a valid scene file loads or raises SceneError, nothing else.

The hypothesis strategies live here for now (tests/strategies.py is shared elsewhere).
Runs are derandomised, so they are reproducible.
"""

import copy
import datetime
import pathlib
import tomllib

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tactile.scene import DEFAULT_SCENE_TOML, Scene, SceneError, loads_scene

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

# Values tomllib can produce.
scalars = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.integers(min_value=-3, max_value=20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1.0, max_value=1.0),
    st.booleans(),
    st.text(max_size=6),
    st.sampled_from(["C1", "whisk", "path", "translation", "rotation", "A", "spin"]),
    st.datetimes(min_value=datetime.datetime(1970, 1, 1)),
    st.dates(),
    st.times(),
)
toml_values = st.recursive(
    scalars,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=4), inner, max_size=3)
    ),
    max_leaves=8,
)
keys = st.sampled_from(
    [
        "name",
        "length",
        "EI",
        "mu",
        "radius",
        "centre",
        "velocity",
        "path",
        "kind",
        "rate",
        "frames",
        "duration",
        "seed",
        "count",
        "x",
        "y",
        "noise",
        "fx",
        "m",
        "whiskers",
        "waypoints",
        "offset",
        "angle",
        "frequency",
        "amplitude",
        "lenght",
        "motion",
        "base",
    ]
)


def containers(node, out):
    """Every (container, key) pair in a parsed document."""
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((node, k))
            containers(v, out)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((node, i))
            containers(v, out)
    return out


def mutate(data, draw):
    doc = copy.deepcopy(data)
    for _ in range(draw(st.integers(1, 3))):
        places = containers(doc, [])
        if not places:
            break
        parent, key = draw(st.sampled_from(places))
        action = draw(st.sampled_from(["replace", "delete", "add", "duplicate"]))
        if action == "replace":
            parent[key] = draw(toml_values)
        elif action == "delete":
            del parent[key]
        elif action == "add" and isinstance(parent, dict):
            parent[draw(keys)] = draw(toml_values)
        elif action == "duplicate" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[key]))
    return doc


@SETTINGS
@given(st.sampled_from(TEXTS), st.data())
def test_mutated_scene_tables_load_or_raise_scene_error(text, data):
    doc = mutate(tomllib.loads(text), data.draw)
    try:
        Scene.from_dict(doc)
    except SceneError as err:
        assert "\n" not in str(err) and str(err)


@SETTINGS
@given(st.sampled_from(TEXTS), st.data())
def test_mutated_scene_text_loads_or_raises_scene_error(text, data):
    chars = list(text)
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(chars)))
        edit = data.draw(st.sampled_from(["delete", "insert", "replace"]))
        piece = data.draw(st.text(alphabet="0123456789.-+e[]{}=,\"' \nabcinfa_#", max_size=4))
        if edit == "delete":
            del chars[i : i + data.draw(st.integers(1, 8))]
        elif edit == "insert":
            chars[i:i] = piece
        else:
            chars[i : i + len(piece)] = piece
    try:
        loads_scene("".join(chars))
    except SceneError as err:
        assert "\n" not in str(err) and str(err)
