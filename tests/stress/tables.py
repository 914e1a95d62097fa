"""The stress suite's counts tables, whole when pytest-xdist runs the tests in worker
processes: an outcome travels with its test's report (``user_properties``, as JSON),
and the process that reports (the only one, or xdist's controller) counts it. That
process loads only the top-level conftest, which registers :class:`Tables`."""

from __future__ import annotations

import dataclasses
import json

import pytest

from tactile.stress import Case, Outcome, summarise

_PROPERTY = "stress-outcome"


def record(item: pytest.Item, run: str, outcome: Outcome) -> None:
    """Attach ``outcome`` of the named run to the test ``item``'s reports."""
    fields = json.dumps([run, dataclasses.asdict(outcome)], default=float)
    item.user_properties.append((_PROPERTY, fields))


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
                case = {k: tuple(v) if isinstance(v, list) else v for k, v in d.pop("case").items()}
                self.runs.setdefault(run, []).append(Outcome(case=Case(**case), **d))

    def pytest_terminal_summary(self, terminalreporter):  # type: ignore[no-untyped-def]
        for run, outcomes in self.runs.items():
            terminalreporter.section(f"stress run: {run}")
            terminalreporter.write_line(summarise(outcomes).table())
