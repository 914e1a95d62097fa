"""``tactile plot`` and headless viewing: ``tactile view`` without a display, ``tactile
view --web`` on this machine only."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys
import urllib.request

import pytest

from tactile.cli import main

SCENES = pathlib.Path(__file__).resolve().parents[2] / "scenes"
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(autouse=True)
def _rerun_dirs(tmp_path, monkeypatch):
    for var in ("XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME"):
        monkeypatch.setenv(var, str(tmp_path / "rerun-home" / var.lower()))
    monkeypatch.delenv("RERUN", raising=False)


@pytest.fixture
def swept(tmp_path, capsys):
    """A signals CSV with a contact episode, its estimate and a recording."""
    scene = SCENES / "single_post_whisk.toml"
    csv, rrd, est = tmp_path / "s.csv", tmp_path / "s.rrd", tmp_path / "e.json"
    argv = ["sweep", str(scene), "--out", str(csv), "--rrd", str(rrd), "--frames", "300"]
    assert main(argv) == 0
    assert main(["estimate", str(csv), "--scene", str(scene), "--method", "classic"]) == 0
    est.write_text(capsys.readouterr().out.splitlines()[-1])
    return scene, csv, rrd, est


def _line(capsys) -> str:  # type: ignore[no-untyped-def]
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_plot_writes_a_png_from_the_headless_backend(swept, tmp_path, capsys):
    import matplotlib

    scene, csv, _, est = swept
    out = tmp_path / "fig.png"
    argv = ["plot", str(csv), "--estimate", str(est), "--scene", str(scene), "--out", str(out)]
    assert main(argv) == 0
    assert matplotlib.get_backend().lower() == "agg"
    data = out.read_bytes()
    assert data[:8] == PNG and len(data) > 10_000
    assert main(["plot", str(csv), "--out", str(tmp_path / "bare.png")]) == 0
    assert (tmp_path / "bare.png").read_bytes()[:8] == PNG


def test_plot_refuses_bad_input_in_one_line(swept, tmp_path, capsys):
    scene, csv, _, est = swept
    out = tmp_path / "fig.png"

    def estimate_file(name: str, text: str) -> str:
        (tmp_path / name).write_text(text)
        return str(tmp_path / name)

    post = {"valid": True, "x": 0.0, "y": 0.0, "radius": 0.003}
    head, *rows = csv.read_text().splitlines()
    other = tmp_path / "two.csv"  # the same rows as whisker 1: the scene has only one
    other.write_text("\n".join([head, *(r.replace(",0,", ",1,", 1) for r in rows)]) + "\n")
    cases = {
        "--estimate: obstacles[0].radius: must be > 0": [
            "--estimate", estimate_file("r.json", json.dumps({"obstacles": [
                {**post, "radius": -1.0}]}))],
        "--estimate: not JSON": ["--estimate", str(csv)],
        "--estimate: not JSON: ": ["--estimate", estimate_file(
            "deep.json", '{"obstacles": ' + "[" * 3000 + "]" * 3000 + "}")],
        "--estimate: obstacles[0]: must be an object, got 1": [
            "--estimate", estimate_file("one.json", '{"obstacles": [1]}')],
        "--estimate: obstacles[0].valid: must be true or false, got 'yes'": [
            "--estimate", estimate_file("v.json", json.dumps({"obstacles": [
                {**post, "valid": "yes"}]}))],
        "--estimate: obstacles[0].x: must be a number, got None": [
            "--estimate", estimate_file("x.json", json.dumps({"obstacles": [
                {**post, "x": None}]}))],
        "--estimate: cannot read": ["--estimate", str(tmp_path / "missing.json")],
        "--out: the figure is a PNG": ["--out", str(tmp_path / "fig.pdf")],
        "--out: the same file as the input": ["--scene", str(scene), "--out", str(scene)],
    }
    capsys.readouterr()
    for words, extra in cases.items():
        argv = ["plot", str(csv), *extra] + (["--out", str(out)] if "--out" not in extra else [])
        assert main(argv) == 2, words
        line = _line(capsys)
        assert line.startswith("tactile: error: ") and words in line, line
    assert main(["plot", str(other), "--scene", str(scene), "--out", str(out)]) == 2
    assert "whisker: id 1 in the signals, but the scene has 1 whisker(s)" in _line(capsys)
    assert not out.exists()


def test_view_without_a_display_names_the_ways_to_view(swept, monkeypatch, capsys):
    _, _, rrd, _ = swept
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    capsys.readouterr()
    assert main(["view", str(rrd)]) == 1
    line = _line(capsys)
    assert line.startswith(f"tactile: view: no viewer could open {rrd}: no display")
    assert f"'tactile view --web {rrd}'" in line and f"'rerun {rrd}'" in line


def test_the_web_viewer_listens_on_localhost_only(swept):
    from tactile.recording import WEB_HOST, web_command

    _, _, rrd, _ = swept
    argv, url = web_command(rrd, 9876, 9090)
    assert WEB_HOST == "127.0.0.1"
    assert argv[argv.index("--bind") + 1] == "127.0.0.1"
    assert url == "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Fproxy"


class _Served(Exception):
    pass


def test_view_web_serves_the_recording_and_stops_with_the_command(swept, monkeypatch):
    """The real server: the URL answers once announced; leaving ends the server."""
    import tactile.recording as rec

    _, _, rrd, _ = swept
    started: list[subprocess.Popen[str]] = []
    popen = subprocess.Popen

    def spy(*args, **kwargs):  # type: ignore[no-untyped-def]
        started.append(popen(*args, **kwargs))
        return started[-1]

    monkeypatch.setattr(subprocess, "Popen", spy)
    pages = []

    children: list[int] = []

    def ready(url: str) -> None:
        with urllib.request.urlopen(url, timeout=10) as page:
            pages.append((url, page.status))
        children.extend(_running(lambda f: int(f[1]) == started[0].pid))  # the viewer
        raise _Served

    with pytest.raises(_Served):
        rec.serve_web(rrd, ready=ready)
    assert len(pages) == 1 and pages[0][1] == 200 and pages[0][0].startswith("http://127.0.0.1:")
    assert started[0].poll() is not None  # the server ended with the command
    assert children  # the wrapper started the viewer binary
    alive = set(children) & set(_running(lambda f: True))
    assert not alive  # and it ended with the command too


def _running(chosen):  # type: ignore[no-untyped-def]
    """The PIDs of running processes (not zombies) whose /proc stat fields after the
    name (state, ppid, pgrp, ...) are ``chosen``."""
    found = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z" and chosen(fields):
            found.append(int(stat.parent.name))
    return found
