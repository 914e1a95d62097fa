"""Reading and validating the signals CSV; noise estimation; episode segmentation."""

import numpy as np
import pytest

from tactile.estimation.signals import (
    INPUTS,
    Frames,
    Noise,
    SignalsError,
    episodes,
    estimate_noise,
    read_signals,
)
from tactile.fileio import write_csv


def _table(n=6):
    t = 1e-3 * np.arange(n)
    return {
        "t": t, "whisker": np.zeros(n, dtype=int), "base_x": np.zeros(n),
        "base_y": np.zeros(n), "base_angle": 0.1 * t, "fx": np.ones(n),
        "fy": -np.ones(n), "m": np.full(n, 2e-3),
    }  # fmt: skip


def test_reads_only_the_inputs_and_ignores_truth_columns(tmp_path):
    cols = _table()
    cols["contact"] = np.ones(6, dtype=int)
    cols["contact_x"] = np.full(6, np.nan)  # a truth column may hold anything
    write_csv(tmp_path / "s.csv", cols)
    fr = read_signals(tmp_path / "s.csv")
    assert len(fr) == 6 and fr.loads.shape == (6, 3)
    assert np.array_equal(fr.base[:, 2], cols["base_angle"])
    assert fr.frame(2).loads == (1.0, -1.0, 2e-3)


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda c: c.pop("fy"), "fy: required column missing"),
        (lambda c: c["m"].__setitem__(3, np.nan), "m: not a number, got '' at row 4"),
        (lambda c: c["t"].__setitem__(4, c["t"][3]), "t: must increase strictly per whisker"),
        (lambda c: c["whisker"].__setitem__(1, -1), "whisker: must be an integer >= 0"),
    ],
)
def test_malformed_signals_name_the_column_row_and_value(tmp_path, edit, expected):
    cols = _table()
    cols["whisker"] = cols["whisker"].astype(float)
    edit(cols)
    write_csv(tmp_path / "s.csv", cols)
    with pytest.raises(SignalsError, match=expected.replace("(", r"\(")) as err:
        read_signals(tmp_path / "s.csv")
    assert isinstance(err.value, ValueError) and "\n" not in str(err.value)


def test_text_in_a_number_field_names_it(tmp_path):
    (tmp_path / "s.csv").write_text(",".join(INPUTS) + "\n0,0,0,0,0,x1,0,0\n")
    with pytest.raises(SignalsError, match="fx: not a number, got 'x1' at row 1"):
        read_signals(tmp_path / "s.csv")


def test_time_may_repeat_across_whiskers_but_not_within_one():
    cols = _table(4)
    cols["t"] = np.array([0.0, 0.0, 1e-3, 1e-3])
    cols["whisker"] = np.array([0, 1, 0, 1])
    assert len(Frames.from_columns(cols)) == 4
    cols["whisker"] = np.array([0, 0, 1, 1])
    with pytest.raises(SignalsError, match="for whisker 0 at row 2"):
        Frames.from_columns(cols)


def test_noise_estimate_from_smooth_signals_with_contact():
    rng = np.random.default_rng(3)
    n = 4000
    t = np.arange(n) * 1e-3
    clean = np.stack([np.sin(3 * t), np.cos(2 * t), 0.01 * np.maximum(np.sin(5 * t), 0)], 1)
    sigma = np.array([2e-3, 5e-3, 1e-5])
    y = clean + sigma * rng.standard_normal((n, 3))
    fr = Frames(t, np.zeros(n, dtype=np.int64), np.zeros((n, 3)), y)
    assert np.allclose(estimate_noise(fr).array, sigma, rtol=0.05)


def test_episodes_are_runs_of_loads_above_the_noise_with_short_gaps_bridged():
    noise = Noise((1.0, 1.0, 1.0))
    y = np.zeros((30, 3))
    y[5:12, 2] = 10.0
    y[13, 2] = 10.0  # one frame below threshold at 12: bridged
    y[20:25, 2] = -10.0
    fr = Frames(np.arange(30.0), np.zeros(30, dtype=np.int64), np.zeros((30, 3)), y)
    eps = episodes(fr, noise, max_gap=2)
    assert [e.rows for e in eps] == [(5, 6, 7, 8, 9, 10, 11, 13), (20, 21, 22, 23, 24)]
