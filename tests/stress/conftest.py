"""Options and reporting of the stress suite.

Every test here carries the ``stress`` marker (``pytest -m 'not stress'`` leaves the
suite out). ``--stress-full`` (or ``TACTILE_STRESS_FULL=1``) enables the tests marked
``stress_full``, skipped by default. pytest reads command-line options only from the
conftest files it loads first, so give the option with this folder,
``pytest tests/stress --stress-full``; from the repository root use the environment
variable.

Every outcome a test records through the ``stress_report`` fixture is counted, and the
counts table of each run (:func:`tactile.bench.stress.summarise`) is printed at the end
(:mod:`tests.stress.tables`).
"""

from __future__ import annotations

import os
from collections.abc import Callable

import pytest

from tactile.bench.stress import Outcome

from . import tables


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--stress-full",
        action="store_true",
        default=False,
        help="run the large numerical-stability stress run (tests marked stress_full)",
    )


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "stress_full: large stress run, skipped unless --stress-full is given"
    )
    config.addinivalue_line(
        "markers", "stress: numerical-stability stress suite (deselect with -m 'not stress')"
    )


def _full_enabled(config: pytest.Config) -> bool:
    return bool(config.getoption("--stress-full", default=False)) or os.environ.get(
        "TACTILE_STRESS_FULL", ""
    ) not in ("", "0")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    here = os.path.dirname(__file__)
    full = _full_enabled(config)
    skip = pytest.mark.skip(reason="large stress run: pass --stress-full to run it")
    for item in items:
        if not str(item.path).startswith(here):
            continue
        item.add_marker(pytest.mark.stress)
        if "stress_full" in item.keywords and not full:
            item.add_marker(skip)


@pytest.fixture
def stress_report(request: pytest.FixtureRequest) -> Callable[[str, Outcome], None]:
    """``record(run_name, outcome)``: count an outcome in the named run's table."""
    return lambda run, outcome: tables.record(request.node, run, outcome)
