"""Smoke test of ``tactile bench contact --quick --json``: exit status and document shape.

Timings are never asserted (the machine is shared and noisy); only the structure of the
JSON document, whose keys are documented in :mod:`tactile.bench.contact`.
"""

from __future__ import annotations

import contextlib
import io
import json

import pytest

from tactile.bench.contact import GOALS, QUICK
from tactile.cli import main

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow

ROW_KEYS = {
    "fast_steps": {
        "case", "mode", "radius", "mu", "length", "states", "sweep_ms", "us_per_state",
        "pc_steps", "pc_us", "pc_newton",
    },
    "pareto": {
        "method", "knob", "label", "us_per_state", "us_per_control", "x_fast", "x_reference",
        "max_error", "failures", "states",
    },
    "batch": {
        "mode", "n", "k", "seconds", "solves_per_s", "converged_fraction", "flagged_configs",
        "sample", "compared", "max_error", "missed", "extra",
    },
    "fold": {
        "case", "mode", "radius", "mu", "length", "fast_kind", "fast_control", "fast_ms",
        "reference_kind", "reference_control", "reference_ms", "difference",
    },
    "skips": {
        "skip", "what", "with_skip", "without", "with_skip_ms", "without_ms", "ratio",
        "states",
    },
}  # fmt: skip


@pytest.fixture(scope="module")
def doc() -> dict:  # type: ignore[type-arg]
    """The quick benchmark's JSON document, via the CLI (run once for the module)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(["bench", "contact", "--quick", "--json"])
    assert status == 0
    text = out.getvalue()
    assert text.count("\n") == 1, "--json prints exactly one JSON document"
    return json.loads(text)


@pytest.mark.extended
def test_top_level_keys(doc: dict) -> None:  # type: ignore[type-arg]
    assert set(doc) == {
        "benchmark", "version", "quick", "date", "machine", "config",
        "fast_steps", "pareto", "batch", "fold", "skips", "goals",
    }  # fmt: skip
    assert doc["benchmark"] == "contact"
    assert doc["quick"] is True
    assert doc["config"]["controls"] == QUICK.controls


@pytest.mark.extended
def test_sections_have_documented_rows(doc: dict) -> None:  # type: ignore[type-arg]
    assert set(doc["fast_steps"]) == {"cases", "us_per_state", "pc_us"}
    assert set(doc["pareto"]) == {"truth", "rows"}
    rows = {
        "fast_steps": doc["fast_steps"]["cases"],
        "pareto": doc["pareto"]["rows"],
        "batch": doc["batch"]["rows"],
        "fold": doc["fold"]["rows"],
        "skips": doc["skips"]["rows"],
    }
    for section, keys in ROW_KEYS.items():
        assert rows[section], section
        for row in rows[section]:
            assert set(row) == keys, section
    assert len(rows["fast_steps"]) == len(QUICK.cases)
    assert {r["mode"] for r in rows["batch"]} == {"rotation", "translation"}
    assert {r["skip"] for r in rows["skips"]} == {"mu", "radius"}
    assert all(r["ratio"] > 0 and r["with_skip_ms"] > 0 for r in rows["skips"])


@pytest.mark.extended
def test_pareto_has_every_method_and_knob(doc: dict) -> None:  # type: ignore[type-arg]
    rows = doc["pareto"]["rows"]
    knobs = {(r["method"], tuple(sorted(r["knob"].items()))) for r in rows}
    expected = (
        {("fast", (("step_max", v),)) for v in QUICK.step_max}
        | {("reference", (("rtol", v),)) for v in QUICK.rtol}
        | {("solve_bvp", (("nodes", n), ("tol", t))) for t, n in QUICK.bvp}
        | {("fsolve+quad", (("tol", v),)) for v in QUICK.shooting}
    )
    assert knobs == expected
    for r in rows:
        assert r["states"] == len(QUICK.cases) * QUICK.controls
        assert 0 <= r["failures"] <= r["states"]
    truth = next(r for r in rows if r["method"] == "reference" and r["knob"]["rtol"] == 1e-12)
    assert truth["max_error"] == 0.0 and truth["x_reference"] == 1.0


@pytest.mark.extended
def test_goals_are_listed_with_verdicts(doc: dict) -> None:  # type: ignore[type-arg]
    goals = doc["goals"]
    assert [g["key"] for g in goals] == [g[0] for g in GOALS]
    for g in goals:
        assert set(g) == {"key", "goal", "target", "measured", "met"}
        assert isinstance(g["met"], bool)


def test_unknown_target_is_an_error() -> None:
    from tactile.bench import run_bench

    assert run_bench("nothing") == 2


def test_bench_all_runs_every_benchmark_into_one_document(monkeypatch):
    """``bench all`` wiring: each benchmark once, one JSON document keyed by target (the
    benchmarks themselves have their own smoke tests; stand-ins keep this one fast)."""
    import tactile.bench as bench

    calls = []

    def fake(target, quick):
        calls.append((target, quick))
        return {"benchmark": target}, lambda doc: f"report {doc['benchmark']}\n"

    monkeypatch.setattr(bench, "_target", fake)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["bench", "all", "--quick", "--json"]) == 0
    doc = json.loads(out.getvalue())
    assert calls == [("contact", True), ("sweep", True), ("estimator", True), ("stress", True),
                     ("scaling", True), ("profile", True)]  # fmt: skip
    assert doc["benchmark"] == "all" and doc["sweep"] == {"benchmark": "sweep"}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["bench", "all"]) == 0
    assert out.getvalue() == ("report contact\n\nreport sweep\n\nreport estimator\n\n"
                              "report stress\n\nreport scaling\n\nreport profile\n")  # fmt: skip


def test_bench_stress_runs_the_harness_and_prints_its_counts(monkeypatch):
    """``tactile bench stress --quick``: the stress harness through the command (a few
    configurations), its JSON document and its exit status."""
    from tactile.bench import stress

    monkeypatch.setattr(stress, "QUICK", stress.StressConfig(2))
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(["bench", "stress", "--quick", "--json"])
    doc = json.loads(out.getvalue())
    assert status == (0 if doc["ok"] else 1)
    assert doc["benchmark"] == "stress" and doc["summary"]["total"] == 2
    assert sum(doc["summary"]["counts"].values()) == 2
    assert (
        stress.format_report(doc)
        .rstrip()
        .endswith(f"configurations in {doc['summary']['elapsed']:.1f} s")
    )
    summary = stress.format_summary(doc)
    assert summary.endswith(stress.format_report(doc).split("\n\n", 2)[-1].lstrip("\n"))
    assert all(f["case"] not in summary for f in doc["failures"])
