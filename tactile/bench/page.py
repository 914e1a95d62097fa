"""BENCHMARKS.md: the current figures as one Markdown page (``tactile bench all --markdown``).

The page states the command, the date, the machine and the run's wall time, and then
each benchmark's report (its plain-text tables, as printed by ``tactile bench TARGET``,
or their summary where the report is long: :func:`page_report`) under a short
explanation of what it measures and how to read it. Counts that the test suite writes
as JSON (the scene property test's ``TACTILE_SCENE_REPORT``, the fuzz harness's
``TACTILE_FUZZ_REPORT``) are given with ``--counts FILE`` and appear as tables of their
totals, a column per report, with the settings of the run that wrote each.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from tactile.errors import TactileInputError

__all__ = ["markdown_page", "page_report", "read_counts"]

#: What each benchmark measures and how to read its tables, by target.
EXPLAINED = {
    "contact": (
        "Contact solvers (`tactile bench contact`)",
        "The canonical single contact (the paper's rotation and translation cases, "
        "`L_w = 3`, `m` in {0.1, 0.5}, `mu` in {0, 0.2}) solved by the fast path, the "
        "reference shooting path at several tolerances and two textbook solvers "
        "(`solve_bvp` collocation and the paper's integral form by `fsolve` and `quad`). "
        "Error is the largest load error against the reference at `rtol = 1e-12`, scaled "
        "by each load's largest value; time per state is the median warm-started solve. "
        "Batch throughput, the fold's location and the goals follow.",
    ),
    "sweep": (
        "Scene sweeps (`tactile bench sweep`)",
        "Costs of sweeping scenes: a frame with nothing in reach, a long whisking sweep, "
        "10 000 obstacles against 10, recordings, the multi-contact solver, every example "
        "scene at its full length (with its unsolved rows) and the built-in scene at two "
        "frame rates (the loads at common times must not depend on the rate). Pairs that "
        "are compared are interleaved pass by pass; times are medians.",
    ),
    "estimator": (
        "Estimators (`tactile bench estimator`)",
        "Every built-in estimator at its defaults on the seeded, versioned standard suite "
        "(whisked posts, translation passes, post fields, tapered and curved whiskers, "
        "robots that drive while they whisk; "
        "docs/estimators.md): centre and radius errors against the truth, RMS error over "
        "the Cramer-Rao bound, detection, and time per frame, then the goals. "
        "`tactile bench estimator` prints the whole report: each family's run-time-versus-"
        "error front over the accuracy knobs, the 95th percentiles and any failed runs.",
    ),
    "stress": (
        "Stress suite (`tactile bench stress`)",
        "Seeded random contact configurations and named hard cases through the contact "
        "core: every outcome must be a converged history, a located blocking or a "
        "reported failure, never a silent one. The table counts the outcomes; "
        "`tactile bench stress` also lists each case that did not converge.",
    ),
    "scaling": (
        "Scaling on local Dask clusters (`tactile bench scaling`)",
        "One task list, `tactile sweep --seeds` of the built-in scene, mapped in this "
        "process and on local Dask clusters of 1 and 2 worker processes, each repeat from "
        "cold caches and a fresh cluster. `vs serial` above 1 is a cluster's overhead; the "
        "speed-up is the 1-worker cluster's map time over each one's (strong scaling); "
        "`identical` compares every task's output with the serial run's.",
    ),
    "profile": (
        "Where the time goes (`tactile bench profile`)",
        "Each general-path workload (the contact core's whisk, tapered, curved and two-post "
        "frames solved frame by frame, the tapered table's batched states) profiled by "
        "cProfile in a fresh interpreter: a cold call (its share in imports) and a warm "
        "one, whose own time is split by kind. `tactile` is tactile's functions with the "
        "numpy operators inside them (Python overhead and the arithmetic it drives), "
        "`numpy` numpy's and scipy's functions, `allocation` array construction, "
        "`compiled` the numba kernels; `in residual` is the share inside residual "
        "evaluations and `evaluations` their count. The profile slows Python calls: read "
        "the shares, and the other tables for the times.",
    ),
}

_PREAMBLE = (
    "Speed is measured here, never asserted in the tests. Absolute times on this shared "
    "machine vary by up to 2x between runs; ratios and medians within one run are the "
    "figures to compare."
)


_COUNTS_INTRO = (
    "Written by the test suite's runs (`TACTILE_SCENE_REPORT=FILE`, "
    '`TACTILE_FUZZ_REPORT=FILE`) and given here with `--counts FILE`. The scene '
    'property test asserts on every scene that the sweep ends within its frame budget '
    'or stops with the typed `SolverStalled` (counted), that every row is solved or '
    'marked unsolved, that no shape point is inside an obstacle by more than 1e-9 '
    'L_w, that the base loads balance the contact forces, and that rows solved by the '
    'contact core alone agree to 1e-6 of full scale at three times the rate; rows of '
    'scenes with frame-wise frames are counted against that goal, not asserted. A '
    'scene that fails is counted as `scenes that failed an invariant`: a report '
    'without that count is of a run in which none did. The fuzz harness asserts that '
    'every case is a valid result or one typed line with the right exit status.'
)


def read_counts(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A JSON report of test counts (:func:`tests.strategies.add_to_report`'s layout:
    ``{"run", "settings", "modules", "total"}``).

    Raises
    ------
    TactileInputError
        If the file cannot be read or is not such a report (one line naming it).
    """
    from tactile.fileio import read_json

    doc = read_json(path, "--counts")
    if not isinstance(doc, dict) or not isinstance(doc.get("total"), dict):
        raise TactileInputError(f"--counts: not a test-count report: {os.fspath(path)!r}")
    return doc


def _settings(doc: Mapping[str, Any]) -> str:
    settings = doc.get("settings") or {}
    return ", ".join(f"`{k}={v}`" for k, v in sorted(settings.items())) or "defaults"


def _counts_groups(
    counts: Sequence[tuple[str, dict[str, Any]]],
) -> list[list[tuple[str, dict[str, Any]]]]:
    """The reports grouped by what they count: a report joins the first group with which
    it shares a count's name."""
    groups: list[list[tuple[str, dict[str, Any]]]] = []
    for name, doc in counts:
        for group in groups:
            if any(set(doc["total"]) & set(d["total"]) for _, d in group):
                group.append((name, doc))
                break
        else:
            groups.append([(name, doc)])
    return groups


def _counts_table(group: Sequence[tuple[str, dict[str, Any]]]) -> list[str]:
    """One Markdown table of a group's totals, a column per report, with each report's
    modules and settings below it."""
    keys = sorted({k for _, doc in group for k in doc["total"]})
    lines = ["| count | " + " | ".join(name for name, _ in group) + " |",
             "|---|" + "---:|" * len(group)]  # fmt: skip
    lines += [f"| {k} | " + " | ".join(str(doc["total"].get(k, "-")) for _, doc in group)
              + " |" for k in keys]  # fmt: skip
    lines.append("")
    lines += [f"- {name}: modules " + ", ".join(f"`{m}`" for m in doc.get("modules", {}))
              + f"; settings: {_settings(doc)}." for name, doc in group]  # fmt: skip
    return [*lines, ""]


def _summaries() -> dict[str, Callable[[dict[str, Any]], str]]:
    """The summaries the page shows instead of a long report, by target: functions of
    the JSON document."""
    from tactile.bench.estimator import format_estimator_summary
    from tactile.bench.stress import format_summary

    return {"estimator": format_estimator_summary, "stress": format_summary}


def page_report(target: str, doc: dict[str, Any], report: str) -> str:
    """What the page shows of ``target``'s run: its summary where it has one (the
    estimator's defaults and goals, the stress suite's counts), else its whole report."""
    summary = _summaries().get(target)
    return report if summary is None else summary(doc)


def markdown_page(
    reports: Sequence[tuple[str, dict[str, Any], str]],
    counts: Sequence[tuple[str, dict[str, Any]]],
    *,
    command: str,
    seconds: float,
) -> str:
    """The page.

    Parameters
    ----------
    reports : sequence of (target, document, report)
        Each benchmark's target name, JSON document (for the machine and the date) and
        plain-text report.
    counts : sequence of (name, report)
        Test-count reports (:func:`read_counts`) and the names they go under.
    command : str
        The command line that made the page.
    seconds : float
        Its wall time, s.

    Returns
    -------
    str
        Markdown.
    """
    first = reports[0][1]
    m = first["machine"]
    lines = [
        "# Benchmarks",
        "",
        f"Made by `{command}` on {first['date']} (tactile {first['version']}) in "
        f"{seconds / 60:.1f} minutes, on {m['platform']} with {m['cpu_count']} cores, Python "
        f"{m['python']}, numpy {m['numpy']}, scipy {m['scipy']}. {_PREAMBLE}",
        "",
    ]
    for target, _, report in reports:
        title, text = EXPLAINED[target]
        lines += [f"## {title}", "", text, "", "```text", report.rstrip(), "```", ""]
    if counts:
        lines += ["## Test counts", "", _COUNTS_INTRO, ""]
        for group in _counts_groups(counts):
            lines += _counts_table(group)
    return "\n".join(lines).rstrip() + "\n"
