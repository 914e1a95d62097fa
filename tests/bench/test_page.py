"""BENCHMARKS.md's page: ``tactile bench all --markdown OUT [--counts FILE]``."""

from __future__ import annotations

import json

import pytest

import tactile.bench as bench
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
    at = lines.index("### scene-counts")
    assert "`tests.a`" in lines[at + 2] and "`TACTILE_X=5`" in lines[at + 2]
    assert lines[at + 4 :] == ["| count | value |", "|---|---:|", "| scenes | 12 |",
                               "| rows | 300 |"]  # fmt: skip


def test_bench_all_writes_the_page_atomically_with_the_counts(tmp_path, monkeypatch):
    monkeypatch.setattr(bench, "_target", lambda t, quick: (_doc(t), lambda d: f"{t} table\n"))
    counts = tmp_path / "c.json"
    counts.write_text(json.dumps({"run": "x", "modules": {}, "total": {"scenes": 3}}))
    out = tmp_path / "B.md"
    out.write_text("old")
    assert main(["bench", "all", "--markdown", str(out), "--counts", str(counts)]) == 0
    page = out.read_text()
    assert f"--counts {counts}" in page and "| scenes | 3 |" in page
    assert "```text\nstress table\n```" in page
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
