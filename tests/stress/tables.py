"""The stress suite's counts tables, whole when pytest-xdist runs the tests in worker
processes: an outcome travels with its test's report (``user_properties``, as JSON),
and the process that reports (the only one, or xdist's controller) counts it. That
process loads only the top-level conftest, which registers :class:`Tables`."""

from __future__ import annotations

import dataclasses
import json

import pytest

from tactile.bench.stress import Outcome, StressCase, summarise

_PROPERTY = "stress-outcome"


def record(item: pytest.Item, run: str, outcome: Outcome) -> None:
    """Attach ``outcome`` of the named run to the test ``item``'s reports (numpy scalars
    as the Python numbers they hold)."""
    fields = json.dumps([run, dataclasses.asdict(outcome)], default=lambda v: v.item())
    item.user_properties.append((_PROPERTY, fields))


def _tuples(fields: dict) -> dict:  # type: ignore[type-arg]
    """A dataclass's fields read back from JSON: its tuples came back as lists."""
    return {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}


class Tables:
    """The outcomes each run recorded, read from the tests' call reports, and their
    tables at the end."""

    def __init__(self) -> None:
        self.runs: dict[str, list[Outcome]] = {}

    def pytest_runtest_logreport(self, report: pytest.TestReport) -> None:
        if report.when != "call":
            return
        for name, fields in report.user_properties:
            if name == _PROPERTY:
                run, d = json.loads(fields)
                case = StressCase(**_tuples(d.pop("case")))
                self.runs.setdefault(run, []).append(Outcome(case=case, **_tuples(d)))

    def pytest_terminal_summary(self, terminalreporter):  # type: ignore[no-untyped-def]
        for run, outcomes in self.runs.items():
            terminalreporter.section(f"stress run: {run}")
            terminalreporter.write_line(summarise(outcomes).table())
