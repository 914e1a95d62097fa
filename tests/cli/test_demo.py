"""``tactile demo``: the built-in scene swept, both posts estimated, recorded."""

import json
import math

import pytest

from tactile.cli import main
from tactile.demo import format_table, run_demo


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "demo.rrd"
    return run_demo(out)


def test_every_method_finds_both_posts_and_the_lookup_methods_get_them_right(demo):
    length = demo.length
    assert len(demo.truth) == 2
    for method in ("ukf", "lookup", "inverse", "classic"):
        rows = [r for r in demo.rows if r.method == method and r.obstacle >= 0]
        assert [r.obstacle for r in rows] == [0, 1]
        missed = sum(r.frames == 0 for r in rows)
        invalid = [r for r in demo.rows if r.method == method and r.obstacle == -2]
        # A post is found, or the method says it could not estimate a track (the inverse
        # circle fit of a noisy protraction can come out with a negative radius).
        assert missed <= len(invalid), method
        assert all(math.isnan(r.x) and r.frames > 0 for r in invalid), method
        if method != "inverse":
            assert missed == 0, method
    # Each post is seen in its protraction only (the whisker releases it during the
    # retraction), which leaves its radius far less determined than its centre.
    for method, centre, radius in (("lookup", 0.01, 0.2), ("ukf", 0.02, 0.25)):
        for r in (r for r in demo.rows if r.method == method and r.obstacle >= 0):
            assert r.centre_error <= centre * length, (method, r)
            assert r.radius_error <= radius, (method, r)


def test_recording_and_table(demo):
    assert demo.recording and demo.recording.endswith("demo.rrd")
    text = format_table(demo)
    assert text.count("truth") == 2 and "tactile view" in text
    assert all(m in text for m in ("ukf", "lookup", "inverse", "classic"))


def test_match_pairs_by_least_total_distance():
    """The demo's assignment: the benchmark's matcher with no gate."""
    import numpy as np

    from tactile.estimation.protocol import ObstacleEstimate
    from tactile.estimation.scoring import match

    truth = np.array([[0.0, 0.0, 0.1], [1.0, 0.0, 0.1]])
    est = [ObstacleEstimate(x, y, None, None, None, 1, 0.0, 0.0, "test")
           for x, y in ((0.9, 0.1), (0.1, 0.0), (5.0, 5.0))]  # fmt: skip
    assert sorted((i, j) for i, j, _ in match(truth, est, math.inf)) == [(0, 1), (1, 0)]
    assert match(truth, [], math.inf) == []


def test_cli_demo_json_without_recording(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["demo", "--no-recording", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["recording"] is None and not (tmp_path / "demo.rrd").exists()
    assert {e["method"] for e in doc["estimates"]} == {"ukf", "lookup", "inverse", "classic"}
    for e in doc["estimates"]:
        assert e["centre_error"] is None or math.isfinite(e["centre_error"])


def test_cli_demo_rejects_a_bad_recording_path(capsys, tmp_path):
    assert main(["demo", "--out", str(tmp_path / "missing" / "demo.rrd")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0]
