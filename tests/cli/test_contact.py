"""The ``tactile contact`` command line: JSON layout, ``--at``, ``--shape`` and bad input."""

from __future__ import annotations

import json
import math

import pytest

from tactile.cli import main

BASE = ["contact", "--mode", "rotation", "--radius", "0.1", "--mu", "0.2", "--length", "3"]

TOP_KEYS = {
    "mode",
    "radius",
    "mu",
    "length",
    "units",
    "detachment",
    "release",
    "history",
    "macro_friction",
    "solver",
}
HISTORY_KEYS = {
    "control",
    "path",
    "phase",
    "Fx",
    "Fy",
    "M",
    "normal_force",
    "friction_force",
    "contact_arc_length",
    "contact_angle",
    "work",
    "strain_energy",
    "dissipated",
}


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _ok(capsys, argv):
    rc, out, err = _run(capsys, argv)
    assert rc == 0, err
    assert err == ""
    assert out.endswith("\n") and out.count("\n") == 1  # one JSON document on one line
    return json.loads(out)


def test_json_layout(capsys):
    doc = _ok(capsys, [*BASE, "--at", "0.1,0.5"])
    assert set(doc) == TOP_KEYS
    assert doc["mode"] == "rotation"
    assert (doc["radius"], doc["mu"], doc["length"]) == (0.1, 0.2, 3.0)
    assert isinstance(doc["units"], str) and "EI" in doc["units"]
    assert set(doc["detachment"]) == {"kind", "control", "contact_arc_length", "message"}
    assert doc["detachment"]["kind"] == "slip-off"
    assert doc["detachment"]["control"] > 0.5
    assert isinstance(doc["detachment"]["message"], str)
    assert set(doc["release"]) == {"control"}
    assert set(doc["history"]) == HISTORY_KEYS
    assert set(doc["solver"]) == {"success", "status", "message"}
    assert doc["solver"]["success"] is True
    assert doc["solver"]["status"] == 0
    assert doc["macro_friction"] is None  # translation only
    hist = doc["history"]
    assert all(len(v) == 2 for v in hist.values())
    assert set(hist["phase"]) <= {"slide", "stick", "tip"}
    assert all(m < 0 for m in hist["M"]) and all(fy < 0 for fy in hist["Fy"])


def test_full_history_without_at(capsys):
    doc = _ok(capsys, BASE)
    hist = doc["history"]
    n = len(hist["control"])
    assert n > 20
    assert all(len(v) == n for v in hist.values())
    assert hist["control"][0] == 0.0
    assert hist["control"] == sorted(hist["control"])


def test_translation_reports_macro_friction(capsys):
    argv = ["contact", "--mode", "translation", "--radius", "0.1", "--mu", "0.2", "--length", "3"]
    doc = _ok(capsys, [*argv, "--at", "0.5"])
    assert doc["mode"] == "translation"
    assert doc["detachment"]["kind"] == "pull-off"
    assert isinstance(doc["macro_friction"], float) and doc["macro_friction"] > 0


def test_at_returns_exactly_those_controls(capsys):
    controls = [0.1, 0.5, 1.25]
    doc = _ok(capsys, [*BASE, "--at", ",".join(map(str, controls))])
    assert doc["history"]["control"] == pytest.approx(controls, rel=0, abs=1e-15)


def test_at_drops_controls_past_detachment(capsys):
    # rotation m = 0.1, mu = 0.2, L_w = 3 slips off near theta0 = 2.08 rad
    doc = _ok(capsys, [*BASE, "--at", "0.1,0.5,2.5,3.0"])
    assert doc["detachment"]["control"] < 2.5
    hist = doc["history"]
    assert hist["control"] == pytest.approx([0.1, 0.5], rel=0, abs=1e-15)
    assert all(len(v) == 2 for v in hist.values())


def test_shape_adds_whisker_points(capsys):
    doc = _ok(capsys, [*BASE, "--at", "0.1,0.5", "--shape"])
    hist = doc["history"]
    assert set(hist) == HISTORY_KEYS | {"shape"}
    assert len(hist["shape"]) == 2
    for pts in hist["shape"]:
        assert len(pts) > 10
        assert all(len(xy) == 2 for xy in pts)
        assert pts[0] == pytest.approx([0.0, 0.0], abs=1e-12)  # rotation: base stays put
        # an inextensible whisker of length 3: the polyline follows its arc length
        length = sum(math.dist(a, b) for a, b in zip(pts, pts[1:], strict=False))
        assert length == pytest.approx(3.0, rel=1e-3)
    assert "shape" not in _ok(capsys, [*BASE, "--at", "0.1"])["history"]


def _with(flag: str, value: str) -> list[str]:
    argv = list(BASE)
    argv[argv.index(flag) + 1] = value
    return argv


BAD_INPUT = {
    "negative radius": _with("--radius", "-1"),
    "negative mu": _with("--mu", "-0.1"),
    "nan radius": _with("--radius", "nan"),
    "length 1": _with("--length", "1"),
    "length 0.5": _with("--length", "0.5"),
    "unknown flag": [*BASE, "--bogus"],
    "missing mode": [a for i, a in enumerate(BASE) if i not in (1, 2)],
}


@pytest.mark.parametrize("argv", list(BAD_INPUT.values()), ids=list(BAD_INPUT))
def test_bad_input_is_one_line_on_stderr(capsys, argv):
    rc, out, err = _run(capsys, argv)
    assert rc == 2
    assert out == ""
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.strip()


def test_an_output_that_is_an_input_is_refused_before_any_work(tmp_path, capsys):
    import shutil

    scene = tmp_path / "s.toml"
    shutil.copy("scenes/single_post_whisk.toml", scene)
    before = scene.read_bytes()
    hard = tmp_path / "hard.csv"
    hard.hardlink_to(scene)
    for argv in (
        ["--out", str(scene)],
        ["--out", str(hard)],
        ["--out", ""],
        ["--out", str(tmp_path / "o.csv"), "--rrd", str(scene)],
    ):
        assert main(["sweep", str(scene), *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("tactile: error: --")
    assert scene.read_bytes() == before


_LONG_SCENE = """
[base]
motion = [{{kind = "whisk", frequency = 2.0, amplitude = 0.4}}]
[[whiskers]]
name = "w0"
length = 0.08
EI = 2.3e-4
mu = 0.2
[sensor]
rate = 1000.0
frames = {frames}
"""


def test_a_sweep_too_large_for_memory_or_disk_is_refused_up_front(tmp_path, capsys, monkeypatch):
    """A sweep streams and holds one chunk, so the disk bounds it: its CSV, and with
    ``--rrd`` the recording and the rows kept for it until the sweep ends."""
    import shutil

    import tactile.cli as cli

    scene = tmp_path / "long.toml"
    scene.write_text(_LONG_SCENE.format(frames=999_999_999))
    out, rrd = tmp_path / "s.csv", tmp_path / "s.rrd"
    status, _, err = _run(capsys, ["sweep", str(scene), "--out", str(out)])
    assert status == 2 and err.count("\n") == 1
    assert "--out: the CSV of 999999999 rows" in err and "GB free" in err and not out.exists()
    scene.write_text(_LONG_SCENE.format(frames=1000))
    real = shutil.disk_usage(tmp_path)
    here = str(tmp_path)
    monkeypatch.setattr(shutil, "disk_usage", lambda p: real._replace(
        free=10**12 if str(p).startswith(here) else 1000))  # fmt: skip
    status, _, err = _run(capsys, ["sweep", str(scene), "--out", str(out), "--rrd", str(rrd)])
    assert status == 2 and err.count("\n") == 1 and not out.exists() and not rrd.exists()
    assert "--rrd: the 1000 rows kept for the recording in" in err and "GB free" in err
    monkeypatch.setattr(shutil, "disk_usage", lambda p: real._replace(free=1000))
    status, _, err = _run(capsys, ["sweep", str(scene), "--out", str(out)])
    assert status == 2 and "--out: the CSV of 1000 rows" in err and "GB free" in err
    monkeypatch.setattr(shutil, "disk_usage", lambda p: real._replace(free=10**12))
    monkeypatch.setattr(cli, "_available_memory", lambda: 10_000)
    for extra in ([], ["--rrd", str(rrd)]):
        status, _, err = _run(capsys, ["sweep", str(scene), "--out", str(out), *extra])
        assert status == 2 and "1000 rows" in err and "memory" in err and not out.exists()


def test_a_long_sweeps_peak_memory_is_bounded_by_its_chunk(tmp_path):
    """Peak RSS (``resource``, not time) of a streamed sweep and its CSV, less that of the
    same process before the sweep: within :data:`tactile.cli.SWEEP_BYTES_PER_ROW` per row
    of one chunk, and the same for two chunks of frames as for six."""
    import subprocess
    import sys

    from tactile.cli import SWEEP_BYTES_PER_ROW
    from tactile.simulate import CHUNK

    growth = []
    for rows in (2 * CHUNK, 6 * CHUNK):
        scene = tmp_path / "long.toml"
        scene.write_text(_LONG_SCENE.format(frames=rows))
        code = (
            "import resource, sys\n"
            "import tactile.simulate, tactile.scene, tactile.sensing, tactile.fileio\n"
            "before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
            "from tactile.cli import main\n"
            f"assert main(['sweep', {str(scene)!r}, '--out', {str(tmp_path / 's.csv')!r}]) == 0\n"
            "print(before, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n"
        )
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True)  # fmt: skip
        before, after = map(int, out.stdout.split()[-2:])  # KiB
        growth.append((after - before) * 1024)
    assert max(growth) <= CHUNK * SWEEP_BYTES_PER_ROW
    # Four more chunks of rows cost less than a quarter of what holding them would (the
    # allocator's high-water mark settles: 1e7 frames peak 12 MB above 2e5).
    assert growth[1] - growth[0] <= 0.25 * 4 * CHUNK * 400
