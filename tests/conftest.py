"""The whole suite's plugins: loaded by every pytest process, xdist's controller
included (which loads no conftest below this one)."""

import pytest

from tests.stress.tables import Tables


def pytest_configure(config: pytest.Config) -> None:
    config.pluginmanager.register(Tables(), "tactile-stress-tables")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """An ``extended`` test is ``slow`` as well, so the fast loop (``-m "not slow"``)
    leaves it out when it is selected over the default ``-m 'not extended'``."""
    for item in items:
        if item.get_closest_marker("extended") is not None:
            item.add_marker(pytest.mark.slow)
