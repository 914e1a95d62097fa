"""Rerun recordings: written from real sweeps, read back with ``rerun.chunk.RrdReader``.

Every value is compared with the signals it was written from (rerun stores positions as
float32, scalars as float64, times as whole nanoseconds). rerun's config, data and cache
directories point into ``tmp_path``, so nothing is written to the home directory.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pytest

from tactile.cli import main
from tactile.errors import TactileInputError
from tactile.scene import load_scene, motion
from tactile.simulate import sweep_scene

SCENES = pathlib.Path(__file__).resolve().parents[2] / "scenes"
FRAMES = 600  # 0.6 s of the 1 Hz whisk: one contact episode, onset and release


@pytest.fixture(autouse=True)
def _rerun_dirs(tmp_path, monkeypatch):
    """rerun's config, data and cache directories (XDG on Linux) inside ``tmp_path``."""
    for var in ("XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME"):
        monkeypatch.setenv(var, str(tmp_path / "rerun-home" / var.lower()))
    monkeypatch.delenv("RERUN", raising=False)


@pytest.fixture(scope="module")
def whisked():
    """The single-post whisking scene and its detailed clean signals."""
    scene = load_scene(SCENES / "single_post_whisk.toml")
    return scene, sweep_scene(scene, frames=FRAMES, detail=True)


def _read(path: pathlib.Path) -> dict[str, dict[str, object]]:
    """``{entity: {"static": {component: arrow array}, component: (times ns, values)}}``.

    Temporal chunks of an entity are concatenated and sorted by time.
    """
    from rerun.chunk import RrdReader

    from tactile.recording import TIMELINE

    found: dict[str, dict[str, list[object]]] = {}
    static: dict[str, dict[str, object]] = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        names = [n for n in batch.schema.names if n != "rerun.controls.RowId"]
        if chunk.is_static:
            static.setdefault(chunk.entity_path, {}).update({n: batch.column(n) for n in names})
            continue
        entry = found.setdefault(chunk.entity_path, {})
        times = batch.column(TIMELINE).cast(pa.int64()).to_numpy()
        for n in names:
            if n != TIMELINE:
                entry.setdefault(n, []).append((times, batch.column(n)))
    out: dict[str, dict[str, object]] = {p: {"static": s} for p, s in static.items()}
    for entity, components in found.items():
        for name, parts in components.items():
            times = np.concatenate([t for t, _ in parts])
            values = pa.concat_arrays([v for _, v in parts])
            order = np.argsort(times, kind="stable")
            entry = out.setdefault(entity, {"static": {}})
            entry[name] = (times[order], values.take(pa.array(order)))
    return out


def _points(values) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
    """Per-row counts and the flat ``(c, 2)`` points of a list-of-Vec2D column."""
    counts = values.value_lengths().to_numpy(zero_copy_only=False)
    flat = values.flatten().flatten().to_numpy(zero_copy_only=False).reshape(-1, 2)
    return counts, flat


def _ns(t: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(t) * 1e9).astype(np.int64)


def test_recording_holds_the_sweep(whisked, tmp_path):
    from tactile.recording import write_recording

    scene, sig = whisked
    contacts = sig.contacts
    assert len(contacts.row) > 0 and any(e.kind == "onset" for e in sig.events)
    scale = 0.01  # m/N
    path = write_recording(tmp_path / "sweep.rrd", scene, sig, force_scale=scale)
    got = _read(path)
    assert {"/info", "/world/obstacles/fixed", "/world/whiskers/0/shape",
            "/world/whiskers/0/contacts", "/world/whiskers/0/forces", "/signals/0/fx",
            "/signals/0/fy", "/signals/0/m", "/events"} <= set(got)  # fmt: skip
    assert "/world/obstacles/moving" not in got  # the post is fixed
    frames = _ns(sig.t)  # one whisker: a row per frame

    for channel in ("fx", "fy", "m"):
        times, values = got[f"/signals/0/{channel}"]["Scalars:scalars"]
        assert np.array_equal(times, frames)
        assert np.array_equal(values.flatten().to_numpy(), getattr(sig, channel))

    times, strips = got["/world/whiskers/0/shape"]["LineStrips2D:strips"]
    assert np.array_equal(times, frames)
    assert np.all(strips.value_lengths().to_numpy() == 1)  # one strip per frame
    k = sig.shapes.shape[1]
    points = strips.flatten().flatten().flatten().to_numpy().reshape(-1, k, 2)
    assert np.array_equal(points, sig.shapes.astype(np.float32))

    _, positions = got["/world/whiskers/0/contacts"]["Points2D:positions"]
    counts, xy = _points(positions)
    assert np.array_equal(counts, np.bincount(contacts.row, minlength=FRAMES))
    order = np.argsort(contacts.row, kind="stable")
    expected = np.stack([contacts.x, contacts.y], axis=1)[order]
    assert np.array_equal(xy, expected.astype(np.float32))
    forces = got["/world/whiskers/0/forces"]
    assert np.array_equal(_points(forces["Arrows2D:origins"][1])[1], xy)
    vectors = _points(forces["Arrows2D:vectors"][1])[1]
    f = np.stack([contacts.fx, contacts.fy], axis=1)[order]
    assert np.array_equal(vectors, (scale * f).astype(np.float32))

    post = scene.obstacles[0]
    fixed = got["/world/obstacles/fixed"]["static"]
    centres = fixed["Ellipses2D:centers"].flatten().flatten().to_numpy().reshape(-1, 2)
    halves = fixed["Ellipses2D:half_sizes"].flatten().flatten().to_numpy().reshape(-1, 2)
    assert np.array_equal(centres, np.array([post.centre], dtype=np.float32))
    assert np.array_equal(halves, np.full((1, 2), post.radius, dtype=np.float32))

    times, texts = got["/events"]["TextLog:text"]
    assert np.array_equal(times, _ns([e.t for e in sig.events]))
    assert [t.split(":")[0] for t in texts.flatten().to_pylist()] == [e.kind for e in sig.events]
    levels = got["/events"]["TextLog:level"][1].flatten().to_pylist()
    warn = {"multi-contact", "tip-touch", "base-touch", "snap"}
    assert levels == [
        "ERROR" if e.kind == "solver-failure" else "WARN" if e.kind in warn else "INFO"
        for e in sig.events
    ]
    info = got["/info"]["static"]["TextDocument:text"].flatten().to_pylist()[0]
    assert "0.01 m per N" in info and scene.whiskers[0].name in info


def test_default_force_scale_draws_the_largest_force_as_a_quarter_whisker(whisked, tmp_path):
    from tactile.recording import write_recording

    scene, sig = whisked
    path = write_recording(tmp_path / "sweep.rrd", scene, sig)
    vectors = _points(_read(path)["/world/whiskers/0/forces"]["Arrows2D:vectors"][1])[1]
    longest = float(np.max(np.hypot(vectors[:, 0], vectors[:, 1])))
    assert longest == pytest.approx(0.25 * scene.whiskers[0].length, rel=1e-6)


def test_moving_obstacles_are_recorded_per_frame(tmp_path):
    from tactile.recording import write_recording

    scene = load_scene(SCENES / "moving_obstacle.toml")
    sig = sweep_scene(scene, frames=40, detail=True)
    got = _read(write_recording(tmp_path / "moving.rrd", scene, sig))
    times, centres = got["/world/obstacles/moving"]["Ellipses2D:centers"]
    assert np.array_equal(times, _ns(sig.t))
    counts, xy = _points(centres)
    assert np.all(counts == 2)
    expected = motion.obstacle_centres(scene.obstacles, sig.t).reshape(-1, 2)
    assert np.array_equal(xy, expected.astype(np.float32))
    _, labels = got["/world/obstacles/moving"]["Ellipses2D:labels"]
    assert labels.to_pylist()[0] == ["0", "1"]
    assert "/world/obstacles/fixed" not in got


def test_a_tapered_whisker_is_recorded_with_its_shapes_and_contacts(tmp_path):
    """Through every path: a rat-preset (taper 15) whisker turned into a post,
    solved frame by frame, records its deformed shapes (whisker length along each strip)
    and contact points (on the post) like a uniform one."""
    from tactile.recording import write_recording
    from tactile.scene import Scene

    scene = Scene.from_dict({
        "name": "rat whisker against a post",
        "base": {"motion": [{"kind": "rotation", "rate": 2.0}]},
        "whiskers": [{"name": "C2", "preset": "rat", "mu": 0.2}],
        "obstacles": [{"centre": [0.015, 0.003], "radius": 0.001}],
        "sensor": {"rate": 200.0, "frames": 24},
    })  # fmt: skip
    sig = sweep_scene(scene, detail=True)
    assert np.count_nonzero(sig.contact) >= 5
    got = _read(write_recording(tmp_path / "rat.rrd", scene, sig))
    _, strips = got["/world/whiskers/0/shape"]["LineStrips2D:strips"]
    k = sig.shapes.shape[1]
    points = strips.flatten().flatten().flatten().to_numpy().reshape(-1, k, 2)
    assert np.array_equal(points, sig.shapes.astype(np.float32))
    arc = np.sum(np.hypot(*np.diff(sig.shapes, axis=1).transpose(2, 0, 1)), axis=1)
    assert np.allclose(arc, scene.whiskers[0].whisker.length, rtol=1e-3)
    _, positions = got["/world/whiskers/0/contacts"]["Points2D:positions"]
    ct = sig.contacts
    _, xy = _points(positions)
    assert np.array_equal(xy, np.stack([ct.x, ct.y], axis=1).astype(np.float32))
    post = scene.obstacles[0]
    gap = np.hypot(ct.x - post.centre[0], ct.y - post.centre[1]) - post.radius
    # On the post to the frame-wise solver's tolerance (1e-10 in units of L_w).
    assert np.all(np.abs(gap) <= 1e-10 * scene.whiskers[0].whisker.length)


def test_each_whisker_of_an_array_gets_its_own_rows(tmp_path):
    from tactile.recording import write_recording

    scene = load_scene(SCENES / "array5.toml")
    sig = sweep_scene(scene, frames=30, detail=True)
    nw = len(scene.whiskers)
    got = _read(write_recording(tmp_path / "array.rrd", scene, sig))
    for w in range(nw):
        times, m = got[f"/signals/{w}/m"]["Scalars:scalars"]
        assert np.array_equal(times, _ns(sig.t[w::nw]))
        assert np.array_equal(m.flatten().to_numpy(), sig.m[w::nw])
        _, strips = got[f"/world/whiskers/{w}/shape"]["LineStrips2D:strips"]
        base = strips.flatten().flatten().flatten().to_numpy().reshape(30, -1, 2)[:, 0]
        expected = np.stack([sig.base_x[w::nw], sig.base_y[w::nw]], axis=1)
        np.testing.assert_allclose(base, expected, rtol=0, atol=1e-8)  # strips start at bases
    assert f"/signals/{nw}/m" not in got


def test_a_failure_while_writing_leaves_the_older_file_and_no_temporary(whisked, tmp_path,
                                                                        monkeypatch):  # fmt: skip
    import tactile.recording as recording

    scene, sig = whisked
    path = tmp_path / "sweep.rrd"
    path.write_bytes(b"older")

    def broken(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise RuntimeError("disk full")

    monkeypatch.setattr(recording, "_send_events", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        recording.write_recording(path, scene, sig)
    assert path.read_bytes() == b"older"
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == ["sweep.rrd"]


def test_signals_without_detail_are_refused(whisked, tmp_path):
    from tactile.recording import write_recording

    scene, _ = whisked
    plain = sweep_scene(scene, frames=20)
    with pytest.raises(TactileInputError, match="detail=True"):
        write_recording(tmp_path / "plain.rrd", scene, plain)
    with pytest.raises(TactileInputError, match="force_scale"):
        write_recording(tmp_path / "plain.rrd", scene, whisked[1], force_scale=-1.0)
    assert not any(tmp_path.iterdir())


def _one_error_line(capsys) -> str:  # type: ignore[no-untyped-def]
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tactile: error: ")
    return err[0]


def test_cli_sweep_writes_csv_and_recording_from_the_same_signals(tmp_path, capsys):
    out, rrd = tmp_path / "signals.csv", tmp_path / "sweep.rrd"
    argv = ["sweep", str(SCENES / "single_post_whisk.toml"), "--out", str(out), "--rrd",
            str(rrd), "--frames", "150"]  # fmt: skip
    assert main(argv) == 0
    table = np.genfromtxt(out, delimiter=",", names=True)
    _, fx = _read(rrd)["/signals/0/fx"]["Scalars:scalars"]
    assert np.array_equal(fx.flatten().to_numpy(), table["fx"])  # the noisy reading


@pytest.mark.parametrize(
    ("rrd", "words"),
    [
        ("missing/sweep.rrd", "no such directory"),
        ("folder.rrd", "is a directory"),
        ("sweep.txt", "must end in .rrd"),
    ],
)
def test_cli_sweep_rejects_bad_recording_paths_before_writing(tmp_path, capsys, rrd, words):
    (tmp_path / "folder.rrd").mkdir()
    out = tmp_path / "signals.csv"
    argv = ["sweep", str(SCENES / "single_post_whisk.toml"), "--out", str(out), "--rrd",
            str(tmp_path / rrd), "--frames", "5"]  # fmt: skip
    assert main(argv) == 2
    line = _one_error_line(capsys)
    assert "--rrd" in line and words in line
    assert not out.exists()


def test_cli_sweep_refuses_rerun_switched_off_and_rrd_equal_to_out(tmp_path, capsys,
                                                                   monkeypatch):  # fmt: skip
    out, rrd = tmp_path / "signals.csv", tmp_path / "sweep.rrd"
    scene = str(SCENES / "single_post_whisk.toml")
    monkeypatch.setenv("RERUN", "off")
    assert main(["sweep", scene, "--out", str(out), "--rrd", str(rrd)]) == 2
    assert "RERUN='off'" in _one_error_line(capsys)
    monkeypatch.delenv("RERUN")
    assert main(["sweep", scene, "--out", str(rrd), "--rrd", str(rrd)]) == 2
    assert "same file as --out" in _one_error_line(capsys)
    assert not any(tmp_path.iterdir())


def test_cli_sweep_of_a_bad_scene_leaves_no_recording(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[whiskers]]\nname = "a"\nlength = -1.0\n')
    rrd = tmp_path / "sweep.rrd"
    assert main(["sweep", str(bad), "--out", str(tmp_path / "s.csv"), "--rrd", str(rrd)]) == 2
    _one_error_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_view_checks_the_file_then_calls_the_viewer(whisked, tmp_path, capsys, monkeypatch):
    import tactile.recording as recording

    scene, sig = whisked
    good = recording.write_recording(tmp_path / "good.rrd", scene, sig)
    calls = []

    def viewer(path):  # type: ignore[no-untyped-def]
        calls.append(path)
        return 7

    monkeypatch.setattr(recording, "launch_viewer", viewer)
    assert main(["view", str(good)]) == 7
    assert calls == [good]
    (tmp_path / "junk.rrd").write_bytes(b"not a recording at all")
    (tmp_path / "cut.rrd").write_bytes(good.read_bytes()[:100])
    refused = {"missing.rrd": "no such file", "junk.rrd": "not a readable",
               "cut.rrd": "not a readable", "good.csv": "must end in .rrd"}  # fmt: skip
    for name, words in refused.items():
        assert main(["view", str(tmp_path / name)]) == 2
        assert words in _one_error_line(capsys)
    assert calls == [good]


def test_importing_tactile_recording_does_not_import_rerun():
    code = "import sys, tactile.recording; print('rerun' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_a_streamed_recording_holds_what_the_whole_one_does(tmp_path):
    """The chunks of a streamed sweep, spooled (:class:`SignalsSpool`) and sent one at a
    time, make the recording the whole sweep makes: every entity, time and value, the
    arrow scale of the largest force of them all; the spool's folder is gone after."""
    from tactile.recording import SignalsSpool, write_recording
    from tactile.simulate import sweep_chunks

    scene = load_scene(SCENES / "moving_obstacle.toml")
    whole = sweep_scene(scene, frames=300, detail=True)
    write_recording(tmp_path / "whole.rrd", scene, whole)
    with SignalsSpool(scene) as spool:
        for chunk in sweep_chunks(scene, frames=300, detail=True, chunk=40):
            spool.add(chunk)
        folder = spool._folder.name
        assert spool.rows == len(whole.t) and len(spool._files) >= 7
        write_recording(tmp_path / "streamed.rrd", scene, spool)
    assert not os.path.exists(folder)
    a, b = _read(tmp_path / "whole.rrd"), _read(tmp_path / "streamed.rrd")
    assert sorted(a) == sorted(b) and "/world/obstacles/moving" in a
    for entity, components in a.items():
        assert sorted(components) == sorted(b[entity]), entity
        if entity == "/__properties":  # the recording's own start time
            continue
        for name, value in components.items():
            if name == "static":
                assert {k: v.to_pylist() for k, v in value.items()} == {
                    k: v.to_pylist() for k, v in b[entity]["static"].items()}, entity
            else:
                np.testing.assert_array_equal(value[0], b[entity][name][0])
                assert value[1].to_pylist() == b[entity][name][1].to_pylist(), (entity, name)
    with pytest.raises(TactileInputError, match="the spool holds no rows"), \
            SignalsSpool(scene) as empty:  # fmt: skip
        write_recording(tmp_path / "empty.rrd", scene, empty)
