"""The scene property test (tests/properties/scene_generation.py) on posts moving
across a fixed whisker, arrays of 2-5 whiskers, tapered and curved whiskers."""

import pytest

from tests.properties import scene_generation as gen

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module", autouse=True)
def _report():
    gen.COUNTS.clear()


@pytest.mark.parametrize("index", range(gen.EXAMPLES))
def test_moving_array_and_shaped_scenes_keep_the_sweep_invariants(index):
    gen.check_generated(__name__, index, ("moving", "array", "shaped"))
