"""Smoke test of ``tactile bench sweep --quick --json``: exit status and document shape.

Timings are never asserted (the machine is shared and noisy); only the structure of the
JSON document, whose keys are documented in :mod:`tactile.bench.sweep`, and that every
figure is a positive finite number.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import pytest

from tactile.bench.sweep import GOALS, QUICK, format_report
from tactile.cli import main

ROW_KEYS = {
    "key", "label", "case", "value", "versus", "versus_value", "unit", "ratio", "goal",
    "target", "target_of", "measured", "met",
}  # fmt: skip
ROWS = ["free_frame", "long_sweep", "many_obstacles", "world_build", "recording",
        "profile_taper", "profile_stiffness", "profile_curved", "profile_sampled",
        "profile_two_posts", "profile_taper_compiled", "profile_curved_compiled",
        "profile_table", "profile_table_compiled", "profile_table_sampled",
        "skip_broad_phase", "skip_shapes", "skip_recording", "skip_imports"]  # fmt: skip


@pytest.fixture(scope="module")
def doc() -> dict:  # type: ignore[type-arg]
    """The quick benchmark's JSON document, via the CLI: one line (run once)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["bench", "sweep", "--quick", "--json"]) == 0
    (line,) = out.getvalue().splitlines()
    return json.loads(line)


def _positive(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) and x > 0


def test_document_keys(doc: dict) -> None:  # type: ignore[type-arg]
    assert set(doc) == {"benchmark", "version", "quick", "date", "machine", "config", "rows"}
    assert doc["benchmark"] == "sweep" and doc["quick"] is True
    assert doc["config"]["long_frames"] == QUICK.long_frames
    assert [r["key"] for r in doc["rows"]] == ROWS
    assert all(set(r) == ROW_KEYS for r in doc["rows"])


def test_every_figure_is_a_positive_finite_number(doc: dict) -> None:  # type: ignore[type-arg]
    for row in doc["rows"]:
        assert _positive(row["value"]), row
        if row["versus"] is not None:
            assert _positive(row["versus_value"]) and _positive(row["ratio"]), row
            assert row["ratio"] == pytest.approx(row["value"] / row["versus_value"])
        assert row["unit"] in {"us/frame", "ms/frame", "ms/state", "s", "ms"}


def test_goal_rows_carry_a_verdict(doc: dict) -> None:  # type: ignore[type-arg]
    for row in doc["rows"]:
        if row["key"] in GOALS:
            description, target, of = GOALS[row["key"]]
            assert (row["goal"], row["target"], row["target_of"]) == (description, target, of)
            assert row["measured"] == row[of]
            assert row["met"] is (row["measured"] <= target)
        else:
            assert row["target_of"] is None and row["met"] is None and row["measured"] is None


def test_table_names_every_row(doc: dict) -> None:  # type: ignore[type-arg]
    table = format_report(doc)
    assert all(r["label"] in table for r in doc["rows"])
    assert ("MISSED" in table) == any(r["met"] is False for r in doc["rows"])


def test_scene_rows_sweep_the_examples_and_the_frame_rate_check():
    import dataclasses

    from tactile.bench.sweep import QUICK, _scene_rows

    rows = _scene_rows(dataclasses.replace(QUICK, scenes=("single_post_whisk", "no_such")))
    assert [r["key"] for r in rows] == ["scene", "sampling"]
    assert rows[0]["label"] == "scenes/single_post_whisk.toml" and "0 unsolved" in rows[0]["case"]
    assert rows[0]["met"] is not None and 0.0 < rows[0]["value"]
    assert 0.0 <= rows[1]["value"] <= 1e-6 and rows[1]["met"]


def test_the_recording_size_row_records_the_five_whiskers_of_array5():
    import dataclasses

    from tactile.bench.sweep import QUICK, _size_rows

    assert _size_rows(QUICK) == []  # the quick configuration has no such row
    (row,) = _size_rows(dataclasses.replace(QUICK, size_frames=30))
    assert row["key"] == "recording_size" and row["unit"] == "MB"
    assert row["case"] == "array5, 30 frames x 5 whiskers"
    assert 0.0 < row["value"] < 50.0 and row["met"] is True and row["target"] == 50.0
