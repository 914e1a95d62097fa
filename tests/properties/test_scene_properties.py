"""The scene property test (tests/properties/scene_generation.py) on one whisker
whisking in place or on a driving robot, at random rates."""

import pytest
from hypothesis import HealthCheck, given, settings

from tests.properties import scene_generation as gen


@pytest.fixture(scope="module", autouse=True)
def _report():
    gen.COUNTS.clear()
    yield
    gen.report(__name__)


@settings(max_examples=gen.EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])  # fmt: skip
@given(gen.scenes(("whisk", "whisk", "drive")))
def test_whisking_scenes_keep_the_sweep_invariants(drawn):
    gen.check_generated(drawn)
