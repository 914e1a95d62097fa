"""Every command's flags, with good values, bad values and bad combinations.

Each case holds to :mod:`tests.fuzz.contract`: a valid result, or one line on stderr and
exit 2. The heavy commands (``bench``, ``reproduce``, ``demo``, ``view``) stop where their
work would start (conftest.py): reaching it means the arguments were accepted.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.fuzz.contract import Expect, cli_case, fresh_directory, fuzz_settings
from tests.strategies import NUMBER_WORDS, command_lines, number_words

SETTINGS = fuzz_settings(40)

EITHER, VALID, REJECT = Expect.EITHER, Expect.VALID, Expect.REJECT

CONTACT = ["contact", "--mode", "rotation", "--radius", "0.1", "--mu", "0.2", "--length", "3"]


def number_rule(word: str, *, kind: type = float, above: float = -math.inf,
                strict: bool = False) -> Expect:  # fmt: skip
    """What ``word`` deserves as a flag's value: rejected unless it parses as ``kind``, is
    finite and is ``>= above`` (``> above`` if ``strict``); else either outcome."""
    try:
        x = kind(word)
    except ValueError:
        return REJECT
    if not math.isfinite(x) or x < above or (strict and x == above):
        return REJECT
    return EITHER


def list_rule(word: str) -> Expect:
    """``--at``: comma-separated finite values ``>= 0``, at least one."""
    parts = [p for p in word.split(",") if p.strip()]
    rules = [number_rule(p, above=0.0) for p in parts]
    return REJECT if not parts or REJECT in rules else EITHER


#: (flag, the rule for its value) of ``tactile contact``.
CONTACT_NUMBERS = [
    ("--radius", lambda w: number_rule(w, above=0.0)),
    ("--mu", lambda w: number_rule(w, above=0.0)),
    ("--length", lambda w: number_rule(w, above=1.0, strict=True)),
    ("--until", lambda w: number_rule(w, above=0.0, strict=True)),
    ("--reverse-at", lambda w: number_rule(w, above=0.0, strict=True)),
    ("--at", list_rule),
]


def _with(argv: list[str], flag: str, value: str) -> list[str]:
    """``argv`` with ``flag``'s value replaced, or the flag and value appended."""
    if flag in argv:
        i = argv.index(flag)
        return [*argv[: i + 1], value, *argv[i + 2 :]]
    return [*argv, flag, value]


@pytest.mark.parametrize("word", NUMBER_WORDS)
@pytest.mark.parametrize(("flag", "rule"), CONTACT_NUMBERS, ids=[f for f, _ in CONTACT_NUMBERS])
def test_contact_number_flags(flag, rule, word, files):
    argv = _with(CONTACT, flag, word)
    if flag in ("--at", "--reverse-at"):
        argv += ["--until", "0.3"]
    cli_case(argv, expect=rule(word))


CONTACT_LINES = {
    "point obstacle, frictionless": (["--radius", "0", "--mu", "0"], VALID),
    "translation": (["--mode", "translation", "--until", "0.2"], VALID),
    "shape": (["--shape", "--until", "0.05"], VALID),
    "at out of order": (["--at", "0.5,0.1"], EITHER),
    "at past the end": (["--at", "0.1,1e6"], EITHER),
    "at and reverse": (["--at", "0.1,0.2,0.1", "--reverse-at", "0.2"], EITHER),
    "reverse before the until": (["--reverse-at", "0.1", "--until", "0.05"], EITHER),
    "until 1e308": (["--until", "1e308"], EITHER),
    "length just above 1": (["--length", "1.0000001"], EITHER),
    "length 1e4": (["--length", "1e4", "--until", "0.1"], EITHER),
    "length 1e308": (["--length", "1e308", "--until", "0.1"], EITHER),
    "radius 1e308": (["--radius", "1e308", "--until", "0.1"], EITHER),
    "radius 5e-324": (["--radius", "5e-324", "--until", "0.1"], EITHER),
    "mu 1e308": (["--mu", "1e308", "--until", "0.1"], EITHER),
    "equals sign": (["--radius=0.2"], VALID),
    "repeated flag": (["--radius", "0.3", "--radius", "0.2"], EITHER),
    "abbreviated flag": (["--rad", "0.2"], EITHER),
    "unknown mode": (["--mode", "spin"], REJECT),
    "unknown flag": (["--bogus"], REJECT),
    "extra positional": (["extra"], REJECT),
    "flag without value": (["--until"], REJECT),
    "help": (["--help"], VALID),
}


@pytest.mark.parametrize("name", sorted(CONTACT_LINES))
def test_contact_lines(name, files):
    extra, expect = CONTACT_LINES[name]
    cli_case([*CONTACT, *extra], expect=expect)  # a repeated flag's last value counts


@pytest.mark.parametrize("missing", ["--mode", "--radius", "--mu", "--length"])
def test_contact_missing_required_flag(missing, files):
    i = CONTACT.index(missing)
    cli_case([*CONTACT[:i], *CONTACT[i + 2 :]], expect=REJECT)


# -- sweep ---------------------------------------------------------------------------------


@pytest.mark.parametrize("word", NUMBER_WORDS)
def test_sweep_frames(word, files):
    out = str(files.out / "signals.csv")
    argv = ["sweep", str(files.scene), "--out", out, "--frames", word]
    cli_case(argv, inputs=[files.scene], outputs=[out],
             expect=number_rule(word, kind=int, above=1.0))  # fmt: skip


#: The arguments after ``sweep`` ({scene}: the scene, {csv}: the CSV to write, {out}: its
#: directory), and what they deserve.
SWEEP_LINES = {
    "plain": (["{scene}", "--out", "{csv}"], VALID),
    "no noise": (["{scene}", "--out", "{csv}", "--no-noise"], VALID),
    "strict": (["{scene}", "--out", "{csv}", "--strict"], VALID),
    "one frame": (["{scene}", "--out", "{csv}", "--frames", "1"], VALID),
    "more frames than the scene has": (["{scene}", "--out", "{csv}", "--frames", "1" + "0" * 30],
                                       EITHER),
    "recording": (["{scene}", "--out", "{csv}", "--rrd", "{out}/sweep.rrd"], VALID),
    "recording not .rrd": (["{scene}", "--out", "{csv}", "--rrd", "{out}/sweep.txt"], REJECT),
    "recording equals out": (["{scene}", "--out", "{csv}", "--rrd", "{csv}"], REJECT),
    "out without value": (["{scene}", "--out"], REJECT),
    "no out": (["{scene}"], REJECT),
    "no scene": (["--out", "{csv}"], REJECT),
    "two scenes": (["{scene}", "{scene}", "--out", "{csv}"], REJECT),
    "unknown flag": (["{scene}", "--out", "{csv}", "--bogus"], REJECT),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(SWEEP_LINES))
def test_sweep_lines(name, files):
    args, expect = SWEEP_LINES[name]
    csv = str(files.out / "signals.csv")
    args = [a.format(scene=files.scene, csv=csv, out=files.out) for a in args]
    outputs = [csv, *(a for a in args if a.endswith(".rrd"))]
    cli_case(["sweep", *args], inputs=[files.scene], outputs=outputs, expect=expect)


# -- estimate ------------------------------------------------------------------------------

METHODS = ("ukf", "lookup", "inverse", "classic")
ESTIMATE_NUMBERS = [
    ("--length", lambda w: number_rule(w, above=0.0, strict=True)),
    ("--ei", lambda w: number_rule(w, above=0.0, strict=True)),
    ("--mu", lambda w: number_rule(w, above=0.0)),
    ("--noise-force", lambda w: number_rule(w, above=0.0, strict=True)),
    ("--noise-moment", lambda w: number_rule(w, above=0.0, strict=True)),
]


@pytest.mark.parametrize("word", NUMBER_WORDS)
@pytest.mark.parametrize(("flag", "rule"), ESTIMATE_NUMBERS, ids=[f for f, _ in ESTIMATE_NUMBERS])
def test_estimate_number_flags(flag, rule, word, files):
    method = METHODS[NUMBER_WORDS.index(word) % len(METHODS)]
    argv = ["estimate", str(files.csv), "--length", "0.08", "--ei", "2.3e-4",
            "--noise-force", "2e-4", "--noise-moment", "4e-6", "--method", method]  # fmt: skip
    cli_case(_with(argv, flag, word), inputs=[files.csv], expect=rule(word))


ESTIMATE_LINES = {
    **{f"scene, {m}": (["--scene", "{scene}", "--method", m], VALID) for m in METHODS},
    **{
        f"length and ei, {m}": (["--length", "0.08", "--ei", "2.3e-4", "--method", m], VALID)
        for m in METHODS
    },
    "fit mu": (["--scene", "{scene}", "--fit-mu"], VALID),
    "known mu": (["--scene", "{scene}", "--mu", "0.2"], VALID),
    "mu and fit mu": (["--scene", "{scene}", "--mu", "0.2", "--fit-mu"], REJECT),
    "scene and length": (["--scene", "{scene}", "--length", "0.08", "--ei", "2.3e-4"], REJECT),
    "length only": (["--length", "0.08"], REJECT),
    "ei only": (["--ei", "2.3e-4"], REJECT),
    "no whiskers": ([], REJECT),
    "force noise only": (["--scene", "{scene}", "--noise-force", "2e-4"], REJECT),
    "moment noise only": (["--scene", "{scene}", "--noise-moment", "4e-6"], REJECT),
    "unknown method": (["--scene", "{scene}", "--method", "magic"], REJECT),
    "scene is the csv": (["--scene", "{csv}"], REJECT),
    "missing scene file": (["--scene", "{out}/none.toml"], REJECT),
    "unknown flag": (["--scene", "{scene}", "--bogus"], REJECT),
}


@pytest.mark.parametrize("name", sorted(ESTIMATE_LINES))
def test_estimate_lines(name, files):
    extra, expect = ESTIMATE_LINES[name]
    extra = [e.format(scene=files.scene, csv=files.csv, out=files.out) for e in extra]
    cli_case(["estimate", str(files.csv), *extra], inputs=[files.csv, files.scene],
             expect=expect)  # fmt: skip


def test_estimate_without_signals(files):
    cli_case(["estimate", "--scene", str(files.scene)], expect=REJECT)


# -- the heavy commands: flags only ----------------------------------------------------------

HEAVY_LINES = {
    "demo": (["demo"], VALID),
    "demo, no recording": (["demo", "--no-recording"], VALID),
    "demo, json": (["demo", "--json", "--out", "{out}/d.rrd"], VALID),
    "demo, out not .rrd": (["demo", "--out", "{out}/d.txt"], REJECT),
    "demo, out a directory": (["demo", "--out", "{out}"], REJECT),
    "demo, out's directory missing": (["demo", "--out", "{out}/none/d.rrd"], REJECT),
    "demo, out empty": (["demo", "--out", ""], REJECT),
    "demo, unknown flag": (["demo", "--bogus"], REJECT),
    "demo, positional": (["demo", "scene.toml"], REJECT),
    "bench contact": (["bench", "contact"], VALID),
    "bench sweep quick": (["bench", "sweep", "--quick"], VALID),
    "bench all json": (["bench", "all", "--json"], VALID),
    "bench estimator quick": (["bench", "estimator", "--quick"], VALID),
    "bench estimator standard": (["bench", "estimator", "--suite", "standard"], VALID),
    "bench estimator json stdout": (["bench", "estimator", "--json", "-"], VALID),
    "bench estimator json file": (["bench", "estimator", "--json", "{out}/b.json"], VALID),
    "bench estimator rrd": (["bench", "estimator", "--rrd", "{out}/b.rrd"], VALID),
    "bench estimator, a factory": (["bench", "estimator", "--estimator", "json:dumps"], VALID),
    "bench estimator, timeout": (["bench", "estimator", "--timeout", "5"], VALID),
    "bench, no target": (["bench"], REJECT),
    "bench, unknown target": (["bench", "everything"], REJECT),
    "bench contact, suite": (["bench", "contact", "--suite", "quick"], REJECT),
    "bench contact, rrd": (["bench", "contact", "--rrd", "{out}/b.rrd"], REJECT),
    "bench contact, timeout": (["bench", "contact", "--timeout", "5"], REJECT),
    "bench contact, estimator": (["bench", "contact", "--estimator", "json:dumps"], REJECT),
    "bench contact, json file": (["bench", "contact", "--json", "{out}/b.json"], REJECT),
    "bench estimator, quick and standard": (
        ["bench", "estimator", "--quick", "--suite", "standard"],
        REJECT,
    ),
    "bench estimator, unknown suite": (["bench", "estimator", "--suite", "huge"], REJECT),
    "bench estimator, no such module": (
        ["bench", "estimator", "--estimator", "no_such_module_zz:Factory"],
        REJECT,
    ),
    "bench estimator, no colon": (["bench", "estimator", "--estimator", "json"], REJECT),
    "bench estimator, no such attribute": (
        ["bench", "estimator", "--estimator", "json:no_such_factory"],
        REJECT,
    ),
    "bench estimator, not callable": (
        ["bench", "estimator", "--estimator", "json.decoder:NaN"],
        REJECT,
    ),
    "bench estimator, a factory twice": (
        ["bench", "estimator", "--estimator", "json:dumps", "--estimator", "json:dumps"],
        REJECT,
    ),
    "bench estimator, rrd not .rrd": (["bench", "estimator", "--rrd", "{out}/b.txt"], REJECT),
    "bench estimator, json a directory": (["bench", "estimator", "--json", "{out}"], REJECT),
    "bench estimator, json empty": (["bench", "estimator", "--json", ""], REJECT),
    "bench estimator, json equals rrd": (
        ["bench", "estimator", "--json", "{out}/b.rrd", "--rrd", "{out}/b.rrd"],
        REJECT,
    ),
    "reproduce": (["reproduce", "--out", "{out}/repro"], VALID),
    "reproduce, one job": (["reproduce", "--out", "{out}/repro", "--jobs", "1"], VALID),
    "reproduce, out a file": (["reproduce", "--out", "{csv}"], REJECT),
    "reproduce, out empty": (["reproduce", "--out", ""], REJECT),
    "reproduce, unknown flag": (["reproduce", "--bogus"], REJECT),
    "view": (["view", "{rrd}"], VALID),
    "view, no file": (["view"], REJECT),
    "view, missing file": (["view", "{out}/none.rrd"], REJECT),
    "view, not .rrd": (["view", "{csv}"], REJECT),
    "view, a directory": (["view", "{out}"], REJECT),
    "view, empty path": (["view", ""], REJECT),
    "view, the csv named .rrd": (["view", "{out}/csv.rrd"], REJECT),
    "no command": ([], REJECT),
    "unknown command": (["fly"], REJECT),
    "unknown option": (["-x"], REJECT),
    "version": (["--version"], VALID),
    "help": (["--help"], VALID),
}


@pytest.mark.parametrize("name", sorted(HEAVY_LINES))
def test_heavy_commands_and_top_level(name, files):
    argv, expect = HEAVY_LINES[name]
    (files.out / "csv.rrd").write_bytes(files.csv.read_bytes())
    argv = [a.format(out=files.out, csv=files.csv, rrd=files.rrd) for a in argv]
    cli_case(argv, inputs=[files.csv, files.rrd, files.out / "csv.rrd"], expect=expect)


@pytest.mark.parametrize("word", NUMBER_WORDS)
def test_bench_timeout(word, files):
    cli_case(["bench", "estimator", "--timeout", word],
             expect=number_rule(word, above=0.0, strict=True))  # fmt: skip


@pytest.mark.parametrize("word", NUMBER_WORDS)
def test_reproduce_jobs(word, files):
    cli_case(["reproduce", "--out", str(files.out / "repro"), "--jobs", word],
             expect=number_rule(word, kind=int, above=1.0))  # fmt: skip


# -- generated lines -----------------------------------------------------------------------


@SETTINGS
@given(data=st.data())
def test_generated_contact_lines(data, files):
    flags = {
        "--radius": number_words(st.floats(0.0, 1.0)),
        "--mu": number_words(st.floats(0.0, 1.0)),
        "--length": number_words(st.floats(1.2, 6.0)),
        "--until": number_words(st.floats(0.01, 0.5)),
        "--at": number_words(st.floats(0.0, 0.5)),
        "--reverse-at": number_words(st.floats(0.01, 0.3)),
        "--shape": None,
    }
    mode = data.draw(st.sampled_from(["rotation", "translation"]))
    argv = data.draw(command_lines("contact", flags, fixed=(*CONTACT[1:], "--mode", mode)))
    with fresh_directory(files.root):
        cli_case(argv)  # the drawn flags come after the defaults, so they count


@SETTINGS
@given(data=st.data())
def test_generated_sweep_lines(data, files):
    flags = {
        "--frames": number_words(st.integers(-2, 8)),
        "--no-noise": None,
        "--strict": None,
        "--rrd": st.sampled_from(["s.rrd", "s.csv", "", "x/s.rrd"]),
    }
    argv = data.draw(command_lines("sweep", flags, fixed=(str(files.scene), "--out", "s.csv")))
    with fresh_directory(files.root):
        outputs = ["s.csv"] + [a for a in argv if a.endswith(".rrd")]
        cli_case(argv, inputs=[files.scene], outputs=outputs)


@SETTINGS
@given(data=st.data())
def test_generated_estimate_lines(data, files):
    flags = {
        "--scene": st.sampled_from([str(files.scene), str(files.csv), "none.toml"]),
        "--length": number_words(st.floats(0.01, 0.2)),
        "--ei": number_words(st.floats(1e-5, 1e-3)),
        "--mu": number_words(st.floats(0.0, 1.0)),
        "--fit-mu": None,
        "--noise-force": number_words(st.floats(1e-5, 1e-3)),
        "--noise-moment": number_words(st.floats(1e-7, 1e-5)),
        "--method": st.sampled_from([*METHODS, "none"]),
    }
    argv = data.draw(command_lines("estimate", flags, fixed=(str(files.csv),)))
    with fresh_directory(files.root):
        cli_case(argv, inputs=[files.csv, files.scene])


@SETTINGS
@given(data=st.data())
def test_generated_heavy_lines(data, files):
    command = data.draw(st.sampled_from(["bench", "reproduce", "demo"]))
    flags = {
        "bench": {"--json": st.sampled_from(["-", "b.json", ""]), "--quick": None,
                  "--suite": st.sampled_from(["quick", "standard", "x"]),
                  "--estimator": st.sampled_from(["json:dumps", "json", "zz_none:F"]),
                  "--rrd": st.sampled_from(["b.rrd", "b.txt"]),
                  "--timeout": number_words(st.floats(0.1, 30.0))},
        "reproduce": {"--out": st.sampled_from(["repro", "", "x/y"]),
                      "--jobs": number_words(st.integers(-1, 4))},
        "demo": {"--out": st.sampled_from(["d.rrd", "d.txt", "", "x/d.rrd"]),
                 "--no-recording": None, "--json": None},
    }[command]  # fmt: skip
    fixed = (data.draw(st.sampled_from(["contact", "sweep", "estimator", "all"])),)
    argv = data.draw(command_lines(command, flags, fixed=fixed if command == "bench" else ()))
    with fresh_directory(files.root):
        cli_case(argv)
