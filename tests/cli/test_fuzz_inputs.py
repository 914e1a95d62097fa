"""Fuzzing the external inputs: CLI arguments and the signals CSV.

Whatever arrives, the outcome is a result or a one-line error with exit status 2 (a
typed ValueError in the API), never a traceback, and nothing is left at an output path
when the input is rejected.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from tactile.errors import TactileInputError
from tactile.estimation.signals import read_signals
from tests.strategies import cli_arguments, csv_mutations, run_cli, signals_csv

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip


EXPENSIVE = {"bench", "demo", "reproduce", "view"}


@SETTINGS
@given(argv=cli_arguments())
def test_any_arguments_give_a_result_or_one_line_and_status_2(argv, tmp_path, monkeypatch):
    if EXPENSIVE & set(argv[:1]):
        argv = ["contact", *argv[1:]]  # those are fuzzed by their own tests' bad input
    monkeypatch.chdir(tmp_path)
    before = set(tmp_path.iterdir())
    status, _, err = run_cli(argv)
    assert status in (0, 1, 2), (argv, status)
    if status == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("tactile: error: "), (argv, err)
        assert set(tmp_path.iterdir()) == before, argv  # nothing written


@SETTINGS
@given(text=csv_mutations(signals_csv()))
def test_any_mangled_signals_csv_reads_or_is_rejected_by_name(text, tmp_path):
    path = tmp_path / "signals.csv"
    path.write_text(text)
    try:
        frames = read_signals(path)
    except TactileInputError as exc:
        assert "\n" not in str(exc) and str(exc)
        return
    assert np.all(np.isfinite(frames.loads)) and np.all(np.isfinite(frames.base))
    for w in np.unique(frames.whisker):
        assert np.all(np.diff(frames.t[frames.whisker == w]) > 0)


@pytest.mark.parametrize("text", [signals_csv(), "t,whisker\n", ""])
def test_estimate_cli_on_fuzz_seeds_is_a_result_or_status_2(text, tmp_path):
    path = tmp_path / "s.csv"
    path.write_text(text)
    status, _, err = run_cli(["estimate", str(path), "--length", "0.08", "--ei", "2e-4",
                              "--method", "lookup"])  # fmt: skip
    assert status in (0, 2) and (status == 0 or len(err.strip().splitlines()) == 1)
