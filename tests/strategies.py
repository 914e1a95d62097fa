"""Hypothesis strategies over the contact parameter box, for property tests.

The box is the stress suite's (:mod:`tactile.bench.stress`): ``m = R/L`` in ``[0, 5]``, ``mu`` in
``[0, 2]``, ``L_w/L`` log-uniform on ``(1, 1e4]``, controls log-uniform from ``1e-10``,
and for SI runs ``EI`` in ``[1e-12, 1e3]`` N m^2 and ``L`` in ``[1e-4, 10]`` m, both
log-uniform. Everything else is nondimensional (``EI = 1``, ``L = 1``).

The second half serves the fuzz tests of the external inputs (CLI arguments, scene
files, signals CSVs): their strategies, a tiny scene, and an in-process CLI runner.
"""

from __future__ import annotations

import contextlib
import copy
import datetime
import fcntl
import io
import json
import math
import os
import uuid
from collections import Counter

import numpy as np
from hypothesis import strategies as st

from tactile.bench.stress import (
    CONTROL_MIN,
    EI_RANGE,
    L_SI_RANGE,
    LENGTH_RANGE,
    M_RANGE,
    MU_RANGE,
    StressCase,
)
from tactile.mechanics.drive import MODES
from tactile.mechanics.quasistatic import ContactProblem

__all__ = [
    "log_uniform",
    "modes",
    "radii",
    "frictions",
    "lengths",
    "narrow_radii",
    "narrow_lengths",
    "controls",
    "fractions",
    "stiffnesses",
    "contact_distances",
    "problems",
    "cases",
]


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats in ``[lo, hi]`` spread evenly in ``log10`` (shrinking toward ``lo``)."""
    a, b = math.log10(lo), math.log10(hi)
    return st.floats(a, b).map(lambda u: min(max(10.0**u, lo), hi))


def modes() -> st.SearchStrategy[str]:
    """``"translation"`` or ``"rotation"``."""
    return st.sampled_from(sorted(MODES))


def radii() -> st.SearchStrategy[float]:
    """Obstacle radius ``m = R/L`` in ``[0, 5]``, the point obstacle ``0`` included."""
    return st.one_of(st.just(0.0), st.floats(*M_RANGE))


def frictions() -> st.SearchStrategy[float]:
    """Friction coefficient in ``[0, 2]``, frictionless ``0`` included."""
    return st.one_of(st.just(0.0), st.floats(*MU_RANGE))


def narrow_radii() -> st.SearchStrategy[float]:
    """``m`` in ``[0, 1]``: the property tests' box, where every sweep runs to its end in
    a fraction of a second."""
    return st.floats(0.0, 1.0)


def narrow_lengths() -> st.SearchStrategy[float]:
    """``L_w/L`` in ``[1.2, 6]``: the property tests' box (see :func:`narrow_radii`)."""
    return st.floats(1.2, 6.0)


def lengths() -> st.SearchStrategy[float]:
    """Whisker length ``L_w/L``, log-uniform on ``(1, 1e4]``."""
    lo, hi = LENGTH_RANGE
    return log_uniform(lo, hi).map(lambda x: max(x, math.nextafter(lo, hi)))


def controls(hi: float = 1.0) -> st.SearchStrategy[float]:
    """Controls (``L`` or rad), log-uniform from ``1e-10`` to ``hi``."""
    return log_uniform(CONTROL_MIN, hi)


def fractions() -> st.SearchStrategy[float]:
    """Fractions of the end control strictly inside ``(0, 1)``."""
    return st.floats(0.0, 1.0, exclude_min=True, exclude_max=True)


def stiffnesses() -> st.SearchStrategy[float]:
    """Bending stiffness ``EI``, N m^2, log-uniform on ``[1e-12, 1e3]``."""
    return log_uniform(*EI_RANGE)


def contact_distances() -> st.SearchStrategy[float]:
    """Base-to-contact distance ``L``, m, log-uniform on ``[1e-4, 10]``."""
    return log_uniform(*L_SI_RANGE)


@st.composite
def problems(draw: st.DrawFn) -> ContactProblem:
    """A :class:`~tactile.mechanics.quasistatic.ContactProblem` with a straight drive."""
    drive = MODES[draw(modes())](draw(radii()))
    return ContactProblem(drive, draw(lengths()), draw(frictions()))


@st.composite
def cases(draw: st.DrawFn, si: bool | None = None) -> StressCase:
    """A :class:`tactile.bench.stress.StressCase` anywhere in the box.

    Parameters
    ----------
    si : bool, optional
        Force (``True``) or forbid (``False``) an SI scale; by default either.
    """
    with_si = draw(st.booleans()) if si is None else si
    scale = (draw(stiffnesses()), draw(contact_distances())) if with_si else None
    return StressCase(
        draw(modes()),
        draw(radii()),
        draw(frictions()),
        draw(lengths()),
        controls=tuple(draw(st.lists(controls(1e-3), max_size=2))),
        fractions=tuple(draw(st.lists(fractions(), min_size=1, max_size=3))),
        n_log=draw(st.integers(0, 6)),
        reverse_fraction=draw(st.none() | st.floats(0.05, 0.95)),
        si=scale,
    )


# --- external inputs: CLI arguments and the signals CSV ----------------------------------

#: Tokens a user might type, well-formed or not.
CLI_WORDS = (
    "contact", "sweep", "estimate", "view", "bench", "demo", "reproduce", "--mode",
    "rotation", "translation", "--radius", "--mu", "--length", "--at", "--until",
    "--reverse-at", "--frames", "--out", "--rrd", "--no-noise", "--method", "ukf", "lookup",
    "--ei", "--scene", "--noise-force", "--noise-moment", "--fit-mu", "--json", "--quick",
    "0.1", "0.2", "3", "-1", "0", "nan", "inf", "1e400", "abc", "0.5,1.0", ",", "",
)  # fmt: skip


def cli_arguments() -> st.SearchStrategy[list[str]]:
    """Argument lists mixing the CLI's words with arbitrary text."""
    word = st.sampled_from(CLI_WORDS) | st.text(max_size=8)
    return st.lists(word, max_size=8)


def csv_mutations(text: str) -> st.SearchStrategy[str]:
    """Edits of a valid CSV ``text``: a cell replaced, a line dropped, duplicated or cut,
    or characters inserted anywhere."""

    @st.composite
    def mutate(draw: st.DrawFn) -> str:
        lines = text.splitlines()
        for _ in range(draw(st.integers(1, 3))):
            kind = draw(st.sampled_from(["cell", "drop", "dup", "cut", "insert"]))
            i = draw(st.integers(0, len(lines) - 1))
            if kind == "cell":
                cells = lines[i].split(",")
                j = draw(st.integers(0, len(cells) - 1))
                cells[j] = draw(st.sampled_from(["", "nan", "inf", "x", "1e400", "-0", "1,2"])
                                | st.text(max_size=4))  # fmt: skip
                lines[i] = ",".join(cells)
            elif kind == "drop" and len(lines) > 1:
                del lines[i]
            elif kind == "dup":
                lines.insert(i, lines[i])
            elif kind == "cut":
                lines[i] = lines[i][: draw(st.integers(0, max(len(lines[i]) - 1, 0)))]
            else:
                k = draw(st.integers(0, len(lines[i])))
                lines[i] = lines[i][:k] + draw(st.text(max_size=3)) + lines[i][k:]
        return "\n".join(lines) + "\n"

    return mutate()


# -- estimator properties (tests/properties/test_estimate_properties.py) -----------------

__all__ += ["lookup_obstacles", "filter_stress"]


@st.composite
def lookup_obstacles(draw: st.DrawFn) -> dict[str, float]:
    """A post and a motion the lookup admits, in the estimator benchmark's box.

    Keys: ``kind`` (``"rotation"`` or ``"translation"``), ``side`` (+1 left, -1 right),
    ``distance`` (first-touch ``L`` as a fraction of the whisker length, 0.3-0.9), ``m``
    (``R/L``, log-uniform 0.02-0.5), ``mu`` (0-0.5), ``angle`` (the base angle at first
    touch, rad), ``x``, ``y`` (the base point, m, within 20 mm of the origin).
    """
    return {
        "kind": draw(modes()),
        "side": draw(st.sampled_from((1, -1))),
        "distance": draw(st.floats(0.3, 0.9)),
        "m": draw(log_uniform(0.02, 0.5)),
        "mu": draw(st.floats(0.0, 0.5)),
        "angle": draw(st.floats(-math.pi, math.pi)),
        "x": draw(st.floats(-0.02, 0.02)),
        "y": draw(st.floats(-0.02, 0.02)),
    }


@st.composite
def filter_stress(draw: st.DrawFn) -> dict[str, object]:
    """What an obstacle filter may be put through.

    Keys: ``process_noise`` (4 standard deviations per frame, each 0 or log-uniform
    1e-8 to 1e-2), ``outliers`` (fraction of frames scaled by ``gain``, 0-0.3), ``gain``
    (log-uniform 3 to 1e3, either sign), ``dropouts`` (fraction of frames skipped,
    0-0.5), ``batch`` (frames per update, 1-12), ``sigma_points`` (``"julier"`` or
    ``"simplex"``), ``seed``.
    """
    q = st.one_of(st.just(0.0), log_uniform(1e-8, 1e-2))
    return {
        "process_noise": tuple(draw(q) for _ in range(4)),
        "outliers": draw(st.floats(0.0, 0.3)),
        "gain": draw(log_uniform(3.0, 1e3)) * draw(st.sampled_from((1.0, -1.0))),
        "dropouts": draw(st.floats(0.0, 0.5)),
        "batch": draw(st.integers(1, 12)),
        "sigma_points": draw(st.sampled_from(("julier", "simplex"))),
        "seed": draw(st.integers(0, 2**32 - 1)),
    }


# -- scene files (tests/scene/test_fuzz.py) ----------------------------------------------

__all__ += ["toml_values", "scene_mutations", "text_edits"]

#: Values tomllib can produce.
_SCALARS = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.integers(min_value=-3, max_value=20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1.0, max_value=1.0),
    st.booleans(),
    st.text(max_size=6),
    st.sampled_from(["C1", "whisk", "path", "translation", "rotation", "A", "spin"]),
    st.datetimes(min_value=datetime.datetime(1970, 1, 1)),
    st.dates(),
    st.times(),
)
toml_values = st.recursive(
    _SCALARS,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=4), inner, max_size=3)
    ),
    max_leaves=8,
)
#: Keys of the scene schema, one misspelt, for added entries.
_SCENE_KEYS = st.sampled_from(
    ["name", "length", "EI", "mu", "radius", "centre", "velocity", "path", "kind", "rate",
     "frames", "duration", "seed", "count", "x", "y", "noise", "fx", "m", "whiskers",
     "waypoints", "offset", "angle", "frequency", "amplitude", "lenght", "motion", "base"]
)  # fmt: skip


def _containers(node: object, out: list) -> list:  # type: ignore[type-arg]
    """Every (container, key) pair in a parsed document."""
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((node, k))
            _containers(v, out)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((node, i))
            _containers(v, out)
    return out


def scene_mutations(data: dict) -> st.SearchStrategy[dict]:  # type: ignore[type-arg]
    """Copies of a parsed scene ``data`` with one to three entries replaced by any TOML
    value, deleted, added (a schema key or a misspelt one) or duplicated."""

    @st.composite
    def mutate(draw: st.DrawFn) -> dict:  # type: ignore[type-arg]
        doc = copy.deepcopy(data)
        for _ in range(draw(st.integers(1, 3))):
            places = _containers(doc, [])
            if not places:
                break
            parent, key = draw(st.sampled_from(places))
            action = draw(st.sampled_from(["replace", "delete", "add", "duplicate"]))
            if action == "replace":
                parent[key] = draw(toml_values)
            elif action == "delete":
                del parent[key]
            elif action == "add" and isinstance(parent, dict):
                parent[draw(_SCENE_KEYS)] = draw(toml_values)
            elif action == "duplicate" and isinstance(parent, list):
                parent.append(copy.deepcopy(parent[key]))
        return doc

    return mutate()


def text_edits(text: str) -> st.SearchStrategy[str]:
    """``text`` with one to four characters runs deleted, inserted or overwritten, the
    pieces drawn from TOML's punctuation, digits and a few letters."""

    @st.composite
    def edit(draw: st.DrawFn) -> str:
        chars = list(text)
        for _ in range(draw(st.integers(1, 4))):
            i = draw(st.integers(0, len(chars)))
            kind = draw(st.sampled_from(["delete", "insert", "replace"]))
            piece = draw(st.text(alphabet="0123456789.-+e[]{}=,\"' \nabcinfa_#", max_size=4))
            if kind == "delete":
                del chars[i : i + draw(st.integers(1, 8))]
            elif kind == "insert":
                chars[i:i] = piece
            else:
                chars[i : i + len(piece)] = piece
        return "".join(chars)

    return edit()


# -- the fuzz harness (tests/fuzz, tests/cli/test_fuzz_inputs.py) -----------------------

__all__ += [
    "TINY_SCENE", "NUMBER_WORDS", "EDGE_FLOATS", "signals_csv", "run_cli", "toml_text",
    "number_words", "wrong_values", "command_lines",
]  # fmt: skip

#: A scene of six frames (10 ms apart) that a sweep solves in milliseconds: one whisker
#: whisked into one post, touching it from the second frame on.
TINY_SCENE = """\
name = "tiny"

[[base.motion]]
kind = "whisk"
frequency = 2.0
amplitude = 0.4

[[whiskers]]
name = "C1"
length = 0.08
EI = 2.3e-4
mu = 0.2

[[obstacles]]
centre = [0.05, 0.004]
radius = 0.003

[sensor]
rate = 100.0
frames = 6
seed = 1
noise = { fx = 2e-4, fy = 2e-4, m = 4e-6 }
"""

#: What a user might type where a number belongs: edges, non-finite values, near misses.
NUMBER_WORDS = (
    "nan", "-nan", "NaN", "inf", "-inf", "Infinity", "1e308", "-1e308", "1e400", "1e-320",
    "-0", "0", "-1", "0x10", "1_000", " 1", "1,2", "", "abc", "1e", "--", "True", "\u0661",
)  # fmt: skip

#: Floats at the edges: non-finite, the largest, signed zero, subnormal, negative.
EDGE_FLOATS = (math.nan, math.inf, -math.inf, 1e308, -1e308, -0.0, 0.0, 5e-324, -1.0)


def signals_csv(rows: int = 6) -> str:
    """A valid signals CSV of one whisker: the eight input columns (no ``status``),
    ``rows`` frames 10 ms apart with loads growing from zero."""
    t = np.arange(rows) * 0.01
    lines = ["t,whisker,base_x,base_y,base_angle,fx,fy,m"]
    lines += [f"{x:.3f},0,0.0,0.0,{0.1 * x:.4f},{1e-3 * x:.5f},0.0,{1e-5 * x:.7f}" for x in t]
    return "\n".join(lines) + "\n"


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """Run ``tactile.cli.main(argv)`` in this process: ``(status, stdout, stderr)``.

    ``SystemExit`` (``--help``, ``--version``) gives its code as the status; any other
    exception propagates.
    """
    from tactile.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            status = main(argv)
        except SystemExit as exc:
            status = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
    return status, out.getvalue(), err.getvalue()


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isfinite(value):
            return repr(value)
        return "nan" if value != value else ("inf" if value > 0 else "-inf")
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, datetime.date | datetime.time):
        return value.isoformat()
    if isinstance(value, dict):
        items = ", ".join(f"{_toml_string(k)} = {_toml_value(v)}" for k, v in value.items())
        return "{" + items + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"value: no TOML form for {value!r}")


def _toml_string(text: str) -> str:
    def char(c: str) -> str:
        if c in '"\\':
            return "\\" + c
        return f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F else c

    return '"' + "".join(char(c) for c in text) + '"'


def toml_text(doc: dict) -> str:  # type: ignore[type-arg]
    """``doc`` (a parsed TOML document, as :data:`toml_values` builds) written back as
    TOML: one ``key = value`` line per top-level key, tables and arrays inline."""
    return "".join(f"{_toml_string(k)} = {_toml_value(v)}\n" for k, v in doc.items())


def number_words(valid: st.SearchStrategy[object] | None = None) -> st.SearchStrategy[str]:
    """Text where a number belongs: :data:`NUMBER_WORDS`, any float's ``repr``, short
    arbitrary text, and (when given) ``valid`` numbers written out (their ``repr``)."""
    words = st.sampled_from(NUMBER_WORDS) | st.floats().map(repr) | st.text(max_size=5)
    return words if valid is None else valid.map(repr) | words


def wrong_values() -> st.SearchStrategy[object]:
    """Python values an API argument should not get: edge floats, other types, nesting."""
    return st.one_of(
        st.sampled_from(EDGE_FLOATS),
        st.none(),
        st.booleans(),
        st.integers(-3, 3),
        st.integers(min_value=10**18),
        st.text(max_size=4),
        st.binary(max_size=4),
        st.complex_numbers(max_magnitude=10),
        st.lists(st.floats(), max_size=3),
        st.dictionaries(st.text(max_size=2), st.floats(), max_size=2),
        st.just(object()),
    )


def command_lines(
    command: str, flags: dict[str, st.SearchStrategy[str] | None], *, fixed: tuple[str, ...] = ()
) -> st.SearchStrategy[list[str]]:
    """``[command, *fixed, ...]`` with a random subset of ``flags`` in random order: a flag
    mapped to ``None`` is a switch, any other is followed by a value its strategy draws."""

    @st.composite
    def line(draw: st.DrawFn) -> list[str]:
        names = draw(st.lists(st.sampled_from(sorted(flags)), unique=True, max_size=len(flags)))
        argv = [command, *fixed]
        for name in names:
            argv.append(name)
            values = flags[name]
            if values is not None:
                argv.append(draw(values))
        return argv

    return line()


#: This run: xdist's id shared by its workers, else one of this process.
RUN = os.environ.get("PYTEST_XDIST_TESTRUNUID") or uuid.uuid4().hex


def add_to_report(path: str, module: str, counts: dict[str, int]) -> None:
    """Add a test module's ``counts`` to the JSON report at ``path``: ``{"run", "settings",
    "modules": {module: counts}, "total"}`` (``settings``: the run's ``TACTILE_*``
    environment variables but the report's path and cache folders). The modules of one
    run (under xdist, in several processes) add to one document; a document left by an
    earlier run is replaced."""
    with open(path, "a+", encoding="utf-8") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        f.seek(0)
        try:
            doc = json.loads(f.read())
        except ValueError:
            doc = {}
        if not isinstance(doc, dict) or doc.get("run") != RUN:
            doc = {"run": RUN, "modules": {}}
        doc["settings"] = {
            k: v for k, v in sorted(os.environ.items())
            if k.startswith("TACTILE_") and not k.endswith(("_REPORT", "_DIR"))
        }  # fmt: skip
        doc["modules"][module] = counts
        total: Counter[str] = Counter()
        for each in doc["modules"].values():
            total.update(each)
        doc["total"] = dict(sorted(total.items()))
        f.seek(0)
        f.truncate()
        json.dump(doc, f, indent=1)
        f.write("\n")
