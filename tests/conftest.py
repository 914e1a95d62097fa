"""The whole suite's plugins: loaded by every pytest process, xdist's controller
included (which loads no conftest below this one)."""

import pytest

from tests.stress.tables import Tables


def pytest_configure(config: pytest.Config) -> None:
    config.pluginmanager.register(Tables(), "tactile-stress-tables")
