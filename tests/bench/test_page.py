"""BENCHMARKS.md's page: ``tactile bench all --markdown OUT [--counts FILE]``."""

from __future__ import annotations

import json

import pytest

import tactile.bench as bench
import tactile.bench.page as page_module
from tactile.bench.page import EXPLAINED, markdown_page, read_counts
from tactile.cli import main
from tactile.errors import TactileInputError

MACHINE = {"platform": "Linux-test", "cpu_count": 2, "python": "3.11.7", "numpy": "2",
           "scipy": "1"}  # fmt: skip


def _doc(target: str) -> dict:  # type: ignore[type-arg]
    return {"benchmark": target, "date": "2026-12-25T00:00:00+00:00", "version": "0.1.0",
            "machine": MACHINE, "ok": True}  # fmt: skip


def test_the_page_states_the_run_and_explains_every_report():
    reports = [(t, _doc(t), f"table of {t}\nrow 1\n") for t in bench.TARGETS]
    counts = [("scene-counts", {"modules": {"tests.a": {}}, "settings": {"TACTILE_X": "5"},
                                "total": {"scenes": 12, "rows": 300}})]  # fmt: skip
    page = markdown_page(reports, counts, command="tactile bench all --markdown B.md",
                         seconds=90.0)  # fmt: skip
    lines = page.splitlines()
    assert lines[0] == "# Benchmarks"
    assert "`tactile bench all --markdown B.md`" in lines[2] and "1.5 minutes" in lines[2]
    assert "Linux-test with 2 cores" in lines[2] and "2026-12-25" in lines[2]
    for target in bench.TARGETS:
        title, text = EXPLAINED[target]
        at = lines.index(f"## {title}")
        assert lines[at + 2] == text
        assert lines[at + 4 : at + 8] == ["```text", f"table of {target}", "row 1", "```"]
    at = lines.index("| count | scene-counts |")
    assert lines[at + 1 :] == ["|---|---:|", "| rows | 300 |", "| scenes | 12 |", "",
                               "- scene-counts: modules `tests.a`; settings: `TACTILE_X=5`."]


def test_counts_of_the_same_kind_share_a_table_a_column_each():
    a = {"modules": {"tests.p": {}}, "total": {"scenes": 2, "rows": 30}}
    b = {"modules": {"tests.q": {}}, "settings": {"SEED": "1"}, "total": {"scenes": 5, "stops": 1}}
    fuzz = {"modules": {"tests.f": {}}, "total": {"cli exit 2": 7}}
    page = markdown_page([("sweep", _doc("sweep"), "t\n")], [("a", a), ("fuzz", fuzz), ("b", b)],
                         command="c", seconds=1.0)  # fmt: skip
    lines = page.splitlines()
    at = lines.index("| count | a | b |")
    assert lines[at + 1 : at + 5] == ["|---|---:|---:|", "| rows | 30 | - |", "| scenes | 2 | 5 |",
                                      "| stops | - | 1 |"]  # fmt: skip
    assert "- b: modules `tests.q`; settings: `SEED=1`." in lines
    at = lines.index("| count | fuzz |")
    assert lines[at + 2] == "| cli exit 2 | 7 |"


def _row(noise, method, default=True, **values):  # type: ignore[no-untyped-def]
    row = {"family": "whisk", "noise": noise, "method": method, "default": default,
           "us_per_frame": 50.0, "us_per_contact": 55.0, "centre_median_pct": 1.0,
           "radius_median_pct": 4.0, "rms_over_crlb": 0.8, "missed": 0, "obstacles": 10,
           "spurious": 0, "failed": 0, "runs": 10}  # fmt: skip
    return {**row, **values}


def test_the_estimator_summary_is_each_methods_defaults_over_the_noise_levels():
    """The page's estimator table: a row per family and method from its default rows
    (the knob's other values left out), the goals a column per family."""
    from tactile.bench.estimator import format_estimator_summary

    rows = [_row(0.001, "ukf", us_per_frame=40.0, us_per_contact=70.0, centre_median_pct=0.1),
            _row(0.01, "ukf", us_per_frame=60.0, centre_median_pct=1.2, missed=2,
                 rms_over_crlb=1.3),
            _row(0.01, "ukf", default=False, us_per_frame=999.0, centre_median_pct=9.0),
            _row(0.01, "classic", radius_median_pct=None, spurious=3)]  # fmt: skip
    goals = [{"family": "whisk", "key": "centre_1pct", "goal": "median centre error at 1%",
              "target": 1.0, "measured": 1.2, "met": False},
             {"family": "whisk", "key": "us_per_contact", "goal": "time", "target": 100.0,
              "measured": 70.0, "met": True},
             {"family": "drive", "key": "us_per_contact", "goal": "time", "target": 150.0,
              "measured": 900.0, "met": False}]  # fmt: skip
    doc = {**_doc("estimator"), "quick": False, "rows": rows, "goals": goals,
           "machine": {**MACHINE, "load_average": [1.0], "load_average_end": [1.0]},
           "suite": {"name": "standard", "version": 3, "sweeps": 2, "key": "k", "cached": True,
                     "seconds": 1.0},
           "config": {"estimators": [["ukf", "m:U"]], "timeout": 20.0}}  # fmt: skip
    text = format_estimator_summary(doc).splitlines()
    head = text.index(next(t for t in text if t.startswith("family")))
    assert text[head].split() == ["family", "method", "us/frame", "us/contact", "centre", "%L",
                                  "@0.1%",
                                  "centre", "%L", "@1%", "radius", "%", "@1%", "RMS/CRLB",
                                  "missed", "spurious", "failed"]  # fmt: skip
    assert text[head + 2].split() == ["whisk", "ukf", "60", "70", "0.1", "1.2", "4", "1.3",
                                      "2/20", "0", "0/20"]  # fmt: skip
    assert text[head + 3].split() == ["whisk", "classic", "50", "55", "-", "1", "-", "0.8",
                                      "0/10", "3", "0/10"]  # fmt: skip
    assert "999" not in "\n".join(text)
    # a goal row per goal and target, a column per family that has goals, '-' where that
    # family has not this one
    top = text.index(next(t for t in text if t.startswith("goal (ukf)")))
    assert text[top].split() == ["goal", "(ukf)", "target", "whisk", "drive"]
    goal = next(t for t in text if t.startswith("median centre error at 1%"))
    assert goal.split()[-3:] == ["1.2", "NO", "-"]
    times = [t.split() for t in text if t.startswith("time ")]
    assert times == [["time", "<=", "100", "70", "yes", "-"],
                     ["time", "<=", "150", "-", "900", "NO"]]


def test_bench_all_writes_the_page_atomically_with_the_counts(tmp_path, monkeypatch):
    monkeypatch.setattr(bench, "_target", lambda t, quick: (_doc(t), lambda d: f"{t} table\n"))
    monkeypatch.setattr(page_module, "_summaries", dict)  # the fake documents have no tables
    counts = tmp_path / "c.json"
    counts.write_text(json.dumps({"run": "x", "modules": {}, "total": {"scenes": 3}}))
    out = tmp_path / "B.md"
    out.write_text("old")
    assert main(["bench", "all", "--markdown", str(out), "--counts", str(counts)]) == 0
    page = out.read_text()
    assert f"--counts {counts}" in page and "| scenes | 3 |" in page
    assert "```text\ncontact table\n```" in page
    assert sorted(p.name for p in tmp_path.iterdir()) == ["B.md", "c.json"]


@pytest.mark.parametrize(("argv", "words"), [
    (["bench", "sweep", "--markdown", "B.md"], "--markdown: only for 'bench all'"),
    (["bench", "all", "--counts", "c.json"], "--counts: only with --markdown"),
    (["bench", "all", "--markdown", "B.md", "--json"], "either --markdown or --json"),
    (["bench", "all", "--markdown", "c.json", "--counts", "c.json"], "the same file as the input"),
    (["bench", "all", "--markdown", ""], "--markdown: must be a file path"),
])  # fmt: skip
def test_page_flags_are_refused_before_any_work(argv, words, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "c.json").write_text("{}")
    monkeypatch.setattr(bench, "_target", lambda t, q: pytest.fail("a benchmark ran"))
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err


@pytest.mark.parametrize(("text", "words"), [
    ("not json", "--counts: not JSON"), ("[1, 2]", "not a test-count report"),
    ('{"total": 3}', "not a test-count report"),
])  # fmt: skip
def test_a_counts_file_that_is_no_report_is_named(text, words, tmp_path):
    path = tmp_path / "c.json"
    path.write_text(text)
    with pytest.raises(TactileInputError, match=words):
        read_counts(path)
    with pytest.raises(TactileInputError, match="cannot read"):
        read_counts(tmp_path / "missing.json")


def test_a_counts_file_nested_too_deeply_is_named(tmp_path):
    path = tmp_path / "c.json"
    path.write_text('{"total": ' + "[" * 3000 + "]" * 3000 + "}")
    with pytest.raises(TactileInputError, match="--counts: not JSON: .*nested too deeply"):
        read_counts(path)
