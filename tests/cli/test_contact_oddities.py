"""``tactile contact``: requested controls in any order, the release at the end of a
reversal, and absurd numbers as one line with exit status 2 (never a warning)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tactile.cli import main

BASE = ["contact", "--mode", "translation", "--radius", "0.1", "--mu", "0.2", "--length", "3"]


def _run(capsys, argv):  # type: ignore[no-untyped-def]
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _doc(capsys, argv):  # type: ignore[no-untyped-def]
    rc, out, err = _run(capsys, argv)
    assert rc == 0 and err == "", err
    return json.loads(out)


# -- --at in any order ----------------------------------------------------------------------


@pytest.mark.parametrize(("at", "reported"), [
    ("1.0,0.5,0.2", [1.0, 0.5, 0.2]),  # all before pull-off (2.52): each one reported
    ("0.5,0.2,1.0,0.2", [0.5, 0.2, 1.0, 0.2]),
    ("1.0,5,0.5", [1.0, 0.5]),  # 5 is past pull-off
])  # fmt: skip
def test_at_in_any_order_reports_each_control_in_the_order_given(capsys, at, reported):
    doc = _doc(capsys, [*BASE, "--at", at])
    hist = doc["history"]
    assert hist["control"] == pytest.approx(reported, rel=0, abs=1e-15)
    assert all(len(v) == len(reported) for v in hist.values())
    # the same states as the sorted request, row by row
    ref = _doc(capsys, [*BASE, "--at", ",".join(map(str, sorted(set(reported))))])["history"]
    for k, c in enumerate(reported):
        i = ref["control"].index(pytest.approx(c, abs=1e-15))
        for key in ("Fx", "Fy", "M", "normal_force", "contact_arc_length", "strain_energy"):
            assert hist[key][k] == pytest.approx(ref[key][i], rel=1e-9, abs=1e-12), key
        assert hist["work"][k] == pytest.approx(ref["work"][i], rel=1e-6)


def test_at_with_reversal_is_matched_along_the_path(capsys):
    doc = _doc(capsys, [*BASE, "--reverse-at", "1", "--at", "0.2,1,0.5,0"])
    hist = doc["history"]
    assert hist["control"] == pytest.approx([0.2, 1.0, 0.5, 0.0], abs=1e-15)
    assert hist["path"] == pytest.approx([0.2, 1.0, 1.5, 2.0], abs=1e-15)
    assert hist["normal_force"][-1] == 0.0  # released at the end


#: (extra arguments, substring of the one error line)
REFUSED_AT = {
    "beyond the reversal": (["--reverse-at", "1", "--at", "0.2,1.5"],
                            "--at: controls beyond the reversal at 1.0 are never reached, "
                            "got 1.5"),
    "rising after falling": (["--reverse-at", "1", "--at", "0.2,0.5,0.3,0.4"],
                             "--at: controls are matched in order along the path, which rises "
                             "to 1.0 and falls back to 0, so they must rise and then fall, got "
                             "0.4 after 0.3"),
    "below the resolution": (["--at", "1e-9,0.5"],
                             "--at: each control must be 0 or >= 1e-06, got 1e-09"),
}  # fmt: skip


@pytest.mark.parametrize(("extra", "text"), list(REFUSED_AT.values()), ids=list(REFUSED_AT))
def test_an_at_list_the_path_cannot_match_is_one_line(capsys, extra, text):
    rc, out, err = _run(capsys, [*BASE, *extra])
    assert (rc, out) == (2, "")
    assert err == f"tactile: error: {text}\n"


# -- the release at the end of a reversal ---------------------------------------------------


@pytest.mark.parametrize("mode", ["translation", "rotation"])
def test_reverse_at_reports_the_release_at_control_zero(capsys, mode):
    argv = [*BASE, "--reverse-at", "1"]
    argv[argv.index("--mode") + 1] = mode
    doc = _doc(capsys, argv)
    hist = doc["history"]
    assert hist["control"][-1] == 0.0 and hist["normal_force"][-1] == 0.0
    assert doc["release"] == {"control": 0.0}
    assert doc["detachment"]["message"] == "contact released as N -> 0 at control 0"


# -- absurd numbers -------------------------------------------------------------------------

FLAGS = ("--radius", "--mu", "--length", "--at", "--until", "--reverse-at")
VALUES = ("1e300", "-1e300", "1e-300", "nan", "inf")


def _argv(mode: str, flag: str, value: str) -> list[str]:
    """``--flag=value`` (a value such as ``-1e300`` would read as a flag on its own)."""
    given = {"--radius": "0.1", "--mu": "0.2", "--length": "3"} | {flag: value}
    return ["contact", "--mode", mode, *(f"{k}={v}" for k, v in given.items())]


#: What each flag does with each value: ``None`` a result (exit 0), else the error line.
EXPECTED = {
    ("--radius", "1e300"): "--radius: must be in [0, 100], got 1e+300",
    ("--radius", "-1e300"): "--radius: must be in [0, 100], got -1e+300",
    ("--radius", "1e-300"): None,
    ("--mu", "1e300"): "--mu: must be in [0, 100], got 1e+300",
    ("--mu", "-1e300"): "--mu: must be in [0, 100], got -1e+300",
    ("--mu", "1e-300"): None,
    ("--length", "1e300"): "--length: must be > 1 and <= 100000, got 1e+300",
    ("--length", "-1e300"): "--length: must be > 1 and <= 100000, got -1e+300",
    ("--length", "1e-300"): "--length: must be > 1 and <= 100000, got 1e-300",
    ("--at", "1e300"): None,  # past detachment: an empty history
    ("--at", "-1e300"): "argument --at: --at: control values must be >= 0, got '-1e300'",
    ("--at", "1e-300"): "--at: each control must be 0 or >= 1e-06, got 1e-300",
    ("--until", "1e300"): None,
    ("--until", "-1e300"): "--until: must be >= 1e-06, got -1e+300",
    ("--until", "1e-300"): "--until: must be >= 1e-06, got 1e-300",
    ("--reverse-at", "1e300"): None,  # never reached before detachment
    ("--reverse-at", "-1e300"): "--reverse-at: must be >= 1e-06, got -1e+300",
    ("--reverse-at", "1e-300"): "--reverse-at: must be >= 1e-06, got 1e-300",
} | {
    (flag, v): f"argument {flag}: {flag}: must be finite, got '{v}'"
    for flag in FLAGS for v in ("nan", "inf")
}  # fmt: skip


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("mode", ["rotation", "translation"])
@pytest.mark.parametrize(("flag", "value"), list(EXPECTED), ids=[f"{f}={v}" for f, v in EXPECTED])
def test_absurd_numbers_give_a_result_or_one_line_and_status_2(capsys, mode, flag, value):
    rc, out, err = _run(capsys, _argv(mode, flag, value))
    expected = EXPECTED[flag, value]
    if expected is None:
        assert (rc, err) == (0, "")
        doc = json.loads(out)
        assert doc["solver"]["success"] is True
    else:
        assert (rc, out) == (2, "")
        assert err == f"tactile: error: {expected}\n"


def test_a_huge_radius_under_warnings_as_errors_is_one_line():
    argv = _argv("rotation", "--radius", "1e300")
    proc = subprocess.run([sys.executable, "-W", "error", "-m", "tactile.cli", *argv],
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == "tactile: error: --radius: must be in [0, 100], got 1e+300\n"


@pytest.mark.parametrize(("flag", "value"), [
    ("--radius", "100"), ("--mu", "100"), ("--length", "1e5"), ("--until", "1e-6"),
    ("--reverse-at", "1e-6"), ("--at", "1e-6,0.5"),
])  # fmt: skip
def test_the_limits_themselves_are_accepted(capsys, flag, value):
    rc, out, err = _run(capsys, _argv("rotation", flag, value))
    assert (rc, err) == (0, "")
    assert json.loads(out)["solver"]["success"] is True
