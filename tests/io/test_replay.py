"""Replays: the blueprint a recording carries, the world drawn y up, poses and contact
states, estimates beside the truth, and reading a recording back as numpy arrays
(:func:`tactile.recording.load_recording`, :func:`tactile.recording.load_views`).

rerun's config, data and cache directories point into ``tmp_path``.
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

from tactile.cli import main
from tactile.recording import Y_UP, load_recording, load_views, write_recording
from tactile.scene import Scene, load_scene
from tactile.simulate import sweep_scene

SCENES = pathlib.Path(__file__).resolve().parents[2] / "scenes"


@pytest.fixture(autouse=True)
def _rerun_dirs(tmp_path, monkeypatch):
    for var in ("XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME"):
        monkeypatch.setenv(var, str(tmp_path / "rerun-home" / var.lower()))
    monkeypatch.delenv("RERUN", raising=False)


def test_a_recording_carries_its_layout_and_every_entity(tmp_path):
    scene = load_scene(SCENES / "array5.toml")
    sig = sweep_scene(scene, frames=20, detail=True)
    path = write_recording(tmp_path / "array.rrd", scene, sig)
    nw = len(scene.whiskers)
    views = {(v.kind, v.origin) for v in load_views(path)}
    expected = {("2D", "/"), ("TextLog", "/events"), ("TextDocument", "/info")}
    for w in range(nw):
        expected |= {("TimeSeries", f"/signals/{w}/{c}") for c in ("fx", "fy", "m")}
        expected.add(("StateTimeline", f"/contact/{w}"))
    assert views == expected
    got = load_recording(path)
    paths = {"/world", "/world/body", "/world/body/axes", "/world/obstacles/fixed", "/info"}
    for w in range(nw):
        paths |= {f"/world/whiskers/{w}/{p}" for p in ("base", "base/axes", "shape")}
        paths |= {f"/signals/{w}/{c}" for c in ("fx", "fy", "m")} | {f"/contact/{w}"}
    assert paths <= set(got)
    for w in range(nw):  # the base frames are the signals' base poses
        pose = got[f"/world/whiskers/{w}/base"]
        np.testing.assert_allclose(pose["Transform3D:translation"].values[:, :2],
                                   np.stack([sig.base_x[w::nw], sig.base_y[w::nw]], axis=1),
                                   atol=1e-7)  # fmt: skip
        q = pose["Transform3D:quaternion"].values
        np.testing.assert_allclose(2 * np.arctan2(q[:, 2], q[:, 3]), sig.base_angle[w::nw],
                                   atol=1e-6)  # fmt: skip
    names = {v.name for v in load_views(path) if v.kind == "StateTimeline"}
    assert names == {f"contact, {m.name}" for m in scene.whiskers}


def test_a_post_at_plus_y_is_drawn_above_the_whisker(tmp_path):
    """The view draws rerun's 2D convention (screen y down) after the mirror at
    ``world``: a post at +y, beside a whisker along +x, comes out above the whisker."""
    scene = Scene.from_dict({
        "whiskers": [{"name": "w", "length": 0.05, "EI": 2e-4, "mu": 0.2}],
        "obstacles": [{"centre": [0.03, 0.01], "radius": 0.002}],
        "sensor": {"rate": 100.0, "frames": 3},
    })  # fmt: skip
    got = load_recording(write_recording(tmp_path / "up.rrd", scene,
                                         sweep_scene(scene, detail=True)))  # fmt: skip
    scale = got["/world"]["Transform3D:scale"].values[0]
    assert tuple(scale) == Y_UP
    screen_y = scale[1]  # rerun's 2D view: screen y = the view-space y, downward
    post = got["/world/obstacles/fixed"]["Ellipses2D:centers"].values[0]
    whisker = got["/world/whiskers/0/shape"]["LineStrips2D:strips"].values[0]
    assert np.all(screen_y * post[1] < screen_y * whisker[:, 1])  # smaller screen y: above
    assert post[1] > 0 and np.allclose(whisker[:, 1], 0.0)


def test_reading_a_sweep_back_gives_its_arrays(tmp_path):
    scene = load_scene(SCENES / "single_post_whisk.toml")
    sig = sweep_scene(scene, frames=400, detail=True)
    got = load_recording(write_recording(tmp_path / "s.rrd", scene, sig))
    m = got["/signals/0/m"]["Scalars:scalars"]
    np.testing.assert_array_equal(m.times, np.round(sig.t * 1e9) / 1e9)
    np.testing.assert_array_equal(m.values, sig.m)
    shape = got["/world/whiskers/0/shape"]["LineStrips2D:strips"]
    np.testing.assert_array_equal(shape.values, sig.shapes.astype(np.float32))
    contacts = got["/world/whiskers/0/contacts"]["Points2D:positions"]
    np.testing.assert_array_equal(contacts.counts, np.bincount(sig.contacts.row, minlength=400))
    rows = contacts.rows()
    assert len(rows) == 400 and sum(len(r) for r in rows) == len(sig.contacts.row)
    states = got["/contact/0"]["StateChange:state"]
    change = np.flatnonzero(np.diff(sig.contact, prepend=-1))
    np.testing.assert_array_equal(states.times, np.round(sig.t[change] * 1e9) / 1e9)
    assert list(states.values) == ["free" if c == 0 else "obstacle 0" for c in sig.contact[change]]
    assert got["/info"]["TextDocument:text"].static


def test_the_demo_records_each_track_beside_the_truth_and_draws_it(tmp_path):
    import matplotlib

    from tactile.demo import run_demo

    result = run_demo(tmp_path / "demo.rrd", methods=("ukf", "classic"),
                      figure=tmp_path / "demo.png")  # fmt: skip
    assert matplotlib.get_backend().lower() == "agg"
    assert (tmp_path / "demo.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "demo.png").stat().st_size > 10_000
    got = load_recording(result.recording)
    for part in ("centres", "circles", "covariance"):
        assert f"/world/estimates/ukf/{part}" in got
    assert "/world/estimates/classic/centres" in got
    assert "/world/estimates/classic/circles" not in got  # position only
    centres = got["/world/estimates/ukf/centres"]["Points2D:positions"]
    assert centres.times.size >= 20 and np.all(np.diff(centres.times) > 0)
    last = centres.rows()[-1]
    truth = np.array([t[:2] for t in result.truth])
    gaps = np.linalg.norm(last[:, None, :] - truth[None, :, :], axis=-1).min(axis=0)
    assert np.all(gaps < 0.1 * result.length)  # both posts found by the end
    outline = got["/world/estimates/ukf/covariance"]["LineStrips2D:strips"].values
    assert outline.shape[1:] == (33, 2)
    info = got["/info"]["TextDocument:text"].values[0]
    assert "2-sigma" in info and "`ukf`" in info
    assert ("2D", "/") in {(v.kind, v.origin) for v in load_views(result.recording)}


def test_bench_beliefs_have_the_world_layout_per_sweep(tmp_path):
    from tactile.estimation.protocol import ObstacleEstimate
    from tactile.recording import write_beliefs

    cov = np.diag([1e-6, 4e-6, 1e-8])
    est = ObstacleEstimate(0.05, 0.01, 0.003, None, cov, 10, 0.0, 0.1, "test")
    beliefs = [(0.1, "a", [est]), (0.2, "a", [est])]
    path = write_beliefs(tmp_path / "b.rrd", [("s 1", [[0.05, 0.01, 0.003]], beliefs)])
    got = load_recording(path)
    root = "/beliefs/s\\ 1/world"
    assert {root, f"{root}/obstacles/fixed", f"{root}/estimates/a/centres",
            f"{root}/estimates/a/circles", f"{root}/estimates/a/covariance"} <= set(got)
    outline = got[f"{root}/estimates/a/covariance"]["LineStrips2D:strips"].values[0]
    half = 0.5 * (outline.max(axis=0) - outline.min(axis=0))
    np.testing.assert_allclose(half, 2.0 * np.sqrt([1e-6, 4e-6]), rtol=1e-2)  # 2 sigma
    assert {(v.kind, v.origin) for v in load_views(path)} == {
        ("2D", "/beliefs/s\\ 1"), ("TextDocument", "/info")}


def test_cli_estimate_records_the_track_and_prints_the_same_json(tmp_path, capsys):
    scene = SCENES / "single_post_whisk.toml"
    csv, rrd = tmp_path / "s.csv", tmp_path / "e.rrd"
    assert main(["sweep", str(scene), "--out", str(csv), "--frames", "500"]) == 0
    capsys.readouterr()
    argv = ["estimate", str(csv), "--scene", str(scene), "--method", "classic"]
    assert main(argv) == 0
    plain = json.loads(capsys.readouterr().out)
    assert main([*argv, "--rrd", str(rrd)]) == 0
    assert json.loads(capsys.readouterr().out)["obstacles"] == plain["obstacles"]
    got = load_recording(rrd)
    assert "/world/estimates/classic/centres" in got and "/world/obstacles/fixed" in got
    table = np.genfromtxt(csv, delimiter=",", names=True)
    np.testing.assert_array_equal(got["/signals/0/fx"]["Scalars:scalars"].values, table["fx"])
    assert {v.kind for v in load_views(rrd)} == {"2D", "TimeSeries", "TextLog", "TextDocument"}
    assert main([*argv, "--rrd", str(csv)]) == 2  # the input itself
    assert "--rrd" in capsys.readouterr().err
