"""``tactile estimate``: the JSON contract, truth columns ignored, malformed input."""

import json
import pathlib

import numpy as np
import pytest

from tactile.cli import main
from tactile.fileio import write_csv
from tactile.scene import load_scene
from tactile.simulate import measured, sweep_scene

SCENES = pathlib.Path(__file__).resolve().parents[2] / "scenes"
SCENE = SCENES / "single_post_whisk.toml"


@pytest.fixture(scope="module")
def signals_csv(tmp_path_factory):
    scene = load_scene(SCENE)
    path = tmp_path_factory.mktemp("est") / "signals.csv"
    measured(sweep_scene(scene, frames=300), scene.sensor).to_csv(path)
    return path


def _estimate(capsys, *args):
    capsys.readouterr()
    assert main(["estimate", *map(str, args)]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_contract_and_the_post(signals_csv, capsys):
    doc = _estimate(capsys, signals_csv, "--scene", SCENE, "--method", "lookup", "--mu", "0.3")
    assert set(doc) == {"method", "obstacles", "timing"} and doc["method"] == "lookup"
    assert set(doc["timing"]) == {"frames", "setup_seconds", "seconds", "per_frame_us"}
    (post,) = doc["obstacles"]
    for key in ("x", "y", "radius", "mu", "covariance", "frames", "t_first", "t_last"):
        assert key in post
    assert post["mu"] is None and np.shape(post["covariance"]) == (3, 3)
    truth = load_scene(SCENE).obstacles[0]
    sd = np.sqrt(np.diag(post["covariance"]))
    assert abs(post["x"] - truth.centre[0]) < 4 * sd[0] + 1e-4
    assert abs(post["y"] - truth.centre[1]) < 4 * sd[1] + 1e-4


def test_deleting_truth_columns_changes_nothing(signals_csv, tmp_path, capsys):
    text = signals_csv.read_text().splitlines()
    header = text[0].split(",")
    keep = [i for i, h in enumerate(header) if h not in ("contact", "obstacle",
                                                          "contact_x", "contact_y")]  # fmt: skip
    stripped = tmp_path / "inputs.csv"
    stripped.write_text("\n".join(",".join(r.split(",")[i] for i in keep) for r in text) + "\n")
    args = ("--length", "0.08", "--ei", load_scene(SCENE).whiskers[0].EI, "--fit-mu",
            "--method", "ukf")  # fmt: skip
    a = _estimate(capsys, signals_csv, *args)
    b = _estimate(capsys, stripped, *args)
    assert a["obstacles"] == b["obstacles"] and len(a["obstacles"]) == 1


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ({"drop": "fx"}, "fx: required column missing"),
        ({"nan": ("m", 3)}, "m: not a number, got '' at row 4"),
        ({"time": 4}, "t: must increase strictly per whisker"),
    ],
)
def test_malformed_csv_is_one_line_and_status_2(tmp_path, capsys, rows, message):
    n = 8
    cols = {"t": 1e-3 * np.arange(n), "whisker": [0] * n, "base_x": np.zeros(n),
            "base_y": np.zeros(n), "base_angle": np.zeros(n), "fx": np.zeros(n),
            "fy": np.zeros(n), "m": np.zeros(n)}  # fmt: skip
    if "drop" in rows:
        cols.pop(rows["drop"])
    if "nan" in rows:
        cols[rows["nan"][0]][rows["nan"][1]] = np.nan
    if "time" in rows:
        cols["t"][rows["time"]] = cols["t"][rows["time"] - 1]
    write_csv(tmp_path / "bad.csv", cols)
    capsys.readouterr()
    assert main(["estimate", str(tmp_path / "bad.csv"), "--length", "0.08", "--ei", "1e-4"]) == 2
    err = capsys.readouterr()
    lines = err.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and err.out == ""


def test_whiskers_must_be_given_one_way(signals_csv, capsys):
    assert main(["estimate", str(signals_csv)]) == 2
    assert "give either --scene or both --length and --ei" in capsys.readouterr().err
    assert main(["estimate", str(signals_csv), "--length", "0.08", "--ei", "1e-4",
                 "--mu", "0.2", "--fit-mu"]) == 2  # fmt: skip


def test_timing_keeps_one_time_costs_out_of_the_per_frame_time():
    """A build that takes 0.2 s and a table load of 0.3 s during the run are setup; the
    per-frame time is the estimator's own work."""
    import time

    from tactile.estimation.protocol import Setup, run_factory
    from tactile.estimation.signals import Frames, Noise
    from tactile.whisker import Whisker

    class Slow:
        name = "slow"
        setup_seconds = 0.0

        def __init__(self, setup):  # type: ignore[no-untyped-def]
            time.sleep(0.2)

        def observe(self, frame):  # type: ignore[no-untyped-def]
            if not self.setup_seconds:  # its first frame loads a table
                time.sleep(0.3)
                self.setup_seconds = 0.3

        def estimates(self):  # type: ignore[no-untyped-def]
            return []

    cols = {k: np.zeros(3) for k in ("t", "whisker", "base_x", "base_y", "base_angle", "fx",
                                      "fy", "m")}  # fmt: skip
    cols["t"] = np.arange(3.0)
    setup = Setup((Whisker(length=0.05, EI=1e-5),), Noise((1e-4, 1e-4, 1e-6)))
    res = run_factory(Slow, setup, Frames.from_columns(cols))
    assert res.setup_seconds >= 0.5 and res.seconds < 0.2
    timing = res.to_json()["timing"]
    assert timing["setup_seconds"] == res.setup_seconds
    assert timing["per_frame_us"] == pytest.approx(1e6 * res.seconds / 3)
