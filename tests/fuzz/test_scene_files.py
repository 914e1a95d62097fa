"""Scene files: :data:`~tests.strategies.TINY_SCENE` with its values, keys, bytes and
file type mutated, through ``tactile sweep`` and ``tactile estimate --scene`` and through
:func:`tactile.scene.load_scene`.

Each case holds to :mod:`tests.fuzz.contract`. A valid scene sweeps to a CSV; an invalid
one is one line naming the field.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tactile.scene import Scene, load_scene
from tests.fuzz.contract import Expect, api_case, cli_case, fresh_directory, fuzz_settings
from tests.strategies import TINY_SCENE, scene_mutations, text_edits, toml_text

SETTINGS = fuzz_settings(60)

EITHER, VALID, REJECT = Expect.EITHER, Expect.VALID, Expect.REJECT
TINY = tomllib.loads(TINY_SCENE)

#: Numbers of the scene: (path, integer?, the least valid value, whether it is excluded).
NUMBERS = [
    (("whiskers", 0, "length"), False, 0.0, True),
    (("whiskers", 0, "EI"), False, 0.0, True),
    (("whiskers", 0, "mu"), False, 0.0, False),
    (("obstacles", 0, "radius"), False, 0.0, True),
    (("obstacles", 0, "centre", 0), False, -math.inf, False),
    (("sensor", "rate"), False, 0.0, True),
    (("sensor", "frames"), True, 1, False),
    (("sensor", "seed"), True, 0, False),
    (("sensor", "noise", "fx"), False, 0.0, False),
    (("base", "motion", 0, "frequency"), False, 0.0, True),
    (("base", "motion", 0, "amplitude"), False, 0.0, False),
]
VALUES = [math.nan, math.inf, -math.inf, 1e308, 1e16, -0.0, -1.0, 0, 2, "0.1", True, [1.0], {}]


def field(path: tuple) -> str:  # type: ignore[type-arg]
    """``("whiskers", 0, "length")`` as the schema names it: ``whiskers[0].length``."""
    text = ""
    for p in path:
        text += f"[{p}]" if isinstance(p, int) else (f".{p}" if text else p)
    return text


def number_rule(value: object, integer: bool, least: float, excluded: bool) -> Expect:
    """What a scene number deserves: a finite real of magnitude at most 1e15 (an integer
    where one is asked for), not a bool, at least ``least`` (above it if ``excluded``)."""
    kinds = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kinds):
        return REJECT
    if not math.isfinite(value) or abs(value) > 1e15 or value < least:
        return REJECT
    return REJECT if excluded and value == least else EITHER


def replaced(doc: dict, path: tuple, value: object) -> dict:  # type: ignore[type-arg]
    """A copy of ``doc`` with the entry at ``path`` replaced by ``value`` (``...``: deleted)."""
    doc = copy.deepcopy(doc)
    node = doc
    for p in path[:-1]:
        node = node[p]
    if value is ...:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


def sweep_case(files, text: str | bytes, expect: Expect = EITHER, *extra: str) -> None:  # type: ignore[no-untyped-def]
    """Write ``text`` as a scene file and sweep it: the contract, ``expect``."""
    scene = files.root / "case.toml"
    if isinstance(text, str):
        scene.write_text(text, encoding="utf-8")
    else:
        scene.write_bytes(text)
    out = str(files.out / "signals.csv")
    cli_case(["sweep", str(scene), "--out", out, *extra], inputs=[scene], outputs=[out],
             expect=expect)  # fmt: skip


def load_case(path: str | os.PathLike[str], expect: Expect = EITHER, names=()) -> None:  # type: ignore[no-untyped-def]
    api_case(lambda: load_scene(path), expect=expect, names=names,
             check=lambda s: None if isinstance(s, Scene) else f"returned {s!r}",
             label=f"load_scene({os.fspath(path)!r})")  # fmt: skip


@pytest.mark.parametrize("value", VALUES, ids=repr)
@pytest.mark.parametrize(("path", "integer", "least", "excluded"), NUMBERS,
                         ids=[field(n[0]) for n in NUMBERS])  # fmt: skip
def test_scene_numbers_swept(path, integer, least, excluded, value, files):
    doc = replaced(TINY, path, value)
    sweep_case(files, toml_text(doc), number_rule(value, integer, least, excluded))


@pytest.mark.parametrize("value", VALUES, ids=repr)
@pytest.mark.parametrize(("path", "integer", "least", "excluded"), NUMBERS,
                         ids=[field(n[0]) for n in NUMBERS])  # fmt: skip
def test_scene_numbers_loaded(path, integer, least, excluded, value, files):
    scene = files.root / "case.toml"
    scene.write_text(toml_text(replaced(TINY, path, value)), encoding="utf-8")
    names = (field(path), field(path[:-1]))  # the field, or the table that holds it
    load_case(scene, number_rule(value, integer, least, excluded), names=names)


def _entries(node: object, path: tuple = ()) -> list[tuple]:  # type: ignore[type-arg]
    """The path of every entry of a parsed document."""
    found = []
    items = node.items() if isinstance(node, dict) else enumerate(node)  # type: ignore[attr-defined]
    for k, v in items:
        found.append((*path, k))
        if isinstance(v, dict | list):
            found += _entries(v, (*path, k))
    return found


#: The entries a scene must have (docs/scenes.md).
REQUIRED = {("whiskers",), ("sensor",), ("whiskers", 0), ("whiskers", 0, "name"),
            ("whiskers", 0, "length"), ("whiskers", 0, "EI"), ("whiskers", 0, "mu"),
            ("sensor", "rate"), ("sensor", "frames"), ("obstacles", 0, "radius"),
            ("obstacles", 0, "centre"), ("obstacles", 0, "centre", 0),
            ("obstacles", 0, "centre", 1), ("base", "motion", 0, "kind"),
            ("base", "motion", 0, "frequency"), ("base", "motion", 0, "amplitude")}  # fmt: skip
ENTRIES = _entries(TINY)


@pytest.mark.parametrize("path", ENTRIES, ids=field)
def test_scene_entry_missing(path, files):
    expect = REJECT if path in REQUIRED else VALID
    sweep_case(files, toml_text(replaced(TINY, path, ...)), expect)


TABLES = [(), ("whiskers", 0), ("obstacles", 0), ("sensor",), ("sensor", "noise"), ("base",),
          ("base", "motion", 0)]  # fmt: skip


@pytest.mark.parametrize("key", ["bogus", "lenght", "Length", ""])
@pytest.mark.parametrize("table", TABLES, ids=lambda t: field(t) or "top")
def test_scene_unknown_key(table, key, files):
    sweep_case(files, toml_text(replaced(TINY, (*table, key), 1.0)), REJECT)


def _lines_after(anchor: str, line: str) -> str:
    """:data:`TINY_SCENE` with ``line`` inserted after the line starting ``anchor``."""
    out = []
    for each in TINY_SCENE.splitlines():
        out.append(each)
        if each.startswith(anchor):
            out.append(line)
    return "\n".join(out) + "\n"


DOCUMENTS: dict[str, tuple[str | bytes, Expect]] = {
    "as given": (TINY_SCENE, VALID),
    "duplicate key": (_lines_after("length = ", "length = 0.09"), REJECT),
    "duplicate table": (TINY_SCENE + "\n[sensor]\nrate = 10.0\nframes = 2\n", REJECT),
    "duplicate whisker name": (
        TINY_SCENE + '\n[[whiskers]]\nname = "C1"\nlength = 0.05\nEI = 1e-4\nmu = 0.1\n', REJECT),
    "second whisker": (
        TINY_SCENE + '\n[[whiskers]]\nname = "C2"\nlength = 0.05\nEI = 1e-4\nmu = 0.1\n'
        "angle = 1.0\n", VALID),
    "whiskers a table": (TINY_SCENE.replace("[[whiskers]]", "[whiskers]"), REJECT),
    "frames and duration": (_lines_after("frames = ", "duration = 0.05"), REJECT),
    "duration in place of frames": (TINY_SCENE.replace("frames = 6", "duration = 0.05"), VALID),
    "duration 1e5 s": (TINY_SCENE.replace("frames = 6", "duration = 1e5"), VALID),
    "duration 9e6 s": (TINY_SCENE.replace("frames = 6", "duration = 9e6"), EITHER),
    "duration 1e15 s": (TINY_SCENE.replace("frames = 6", "duration = 1e15"), REJECT),
    "duration 1e308 s": (TINY_SCENE.replace("frames = 6", "duration = 1e308"), REJECT),
    "duration inf": (TINY_SCENE.replace("frames = 6", "duration = inf"), REJECT),
    "duration negative": (TINY_SCENE.replace("frames = 6", "duration = -1.0"), REJECT),
    "frames beyond int64": (TINY_SCENE.replace("frames = 6", "frames = 99999999999999999999"),
                            REJECT),
    "frames 1e9 + 1": (TINY_SCENE.replace("frames = 6", "frames = 1000000001"), REJECT),
    "rate a date": (TINY_SCENE.replace("rate = 100.0", "rate = 1979-05-27"), REJECT),
    "rate 1e15 Hz": (TINY_SCENE.replace("rate = 100.0", "rate = 1e15"), EITHER),
    "rate 1e-15 Hz": (TINY_SCENE.replace("rate = 100.0", "rate = 1e-15"), EITHER),
    "name empty": (TINY_SCENE.replace('name = "C1"', 'name = ""'), REJECT),
    "byte order mark": ("\ufeff" + TINY_SCENE, EITHER),
    "CRLF line ends": (TINY_SCENE.replace("\n", "\r\n"), VALID),
    "UTF-16": (TINY_SCENE.encode("utf-16"), REJECT),
    "latin-1 byte in a comment": (TINY_SCENE.encode() + b"# caf\xe9\n", REJECT),
    "latin-1 byte in the name": (TINY_SCENE.replace('"tiny"', '"caf\xe9"').encode("latin-1"),
                                 REJECT),
    "NUL byte": (TINY_SCENE.replace("rate", "ra\0te"), REJECT),
    "empty file": ("", REJECT),
    "only comments": ("# a scene\n# nothing else\n", REJECT),
    "only whitespace": ("  \n\t\n", REJECT),
    "binary": (bytes(range(256)), REJECT),
    "nested arrays 5000 deep": (TINY_SCENE + "deep = " + "[" * 5000 + "]" * 5000 + "\n", REJECT),
    "long string": (TINY_SCENE.replace('"tiny"', '"' + "x" * 100_000 + '"'), VALID),
    "cut in half": (TINY_SCENE[: len(TINY_SCENE) // 2], REJECT),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(DOCUMENTS))
def test_scene_documents(name, files):
    text, expect = DOCUMENTS[name]
    sweep_case(files, text, expect, "--frames", "3")


@pytest.mark.parametrize("name", sorted(DOCUMENTS))
def test_scene_documents_loaded(name, files):
    text, expect = DOCUMENTS[name]
    scene = files.root / "case.toml"
    scene.write_bytes(text if isinstance(text, bytes) else text.encode())
    load_case(scene, expect)


def sweep_case_path(files, scene, expect: Expect) -> None:  # type: ignore[no-untyped-def]
    out = str(files.root / "signals.csv")
    cli_case(["sweep", os.fspath(scene), "--out", out], outputs=[out], expect=expect)


SCENE_PATHS = {
    "a directory": lambda f: f.out,
    "missing": lambda f: f.root / "none.toml",
    "in a missing directory": lambda f: f.root / "none" / "s.toml",
    "under a file": lambda f: f.scene / "s.toml",
    "the signals CSV": lambda f: f.csv,
    "the recording": lambda f: f.rrd,
    "/dev/null": lambda f: "/dev/null",
    "empty path": lambda f: "",
    "a symbolic link to the scene": lambda f: _link(f.root / "link.toml", f.scene),
    "a dangling symbolic link": lambda f: _link(f.root / "dangling.toml", f.root / "none"),
    "a symbolic link loop": lambda f: _link(f.root / "loop.toml", f.root / "loop.toml"),
}
VALID_PATHS = {"a symbolic link to the scene"}


def _link(link, target):  # type: ignore[no-untyped-def]
    os.symlink(target, link)
    return link


@pytest.mark.parametrize("name", sorted(SCENE_PATHS))
def test_scene_paths(name, files):
    scene = SCENE_PATHS[name](files)
    expect = VALID if name in VALID_PATHS else REJECT
    sweep_case_path(files, scene, expect)
    load_case(scene, expect)
    cli_case(["estimate", str(files.csv), "--scene", os.fspath(scene), "--method", "classic"],
             inputs=[files.csv], expect=expect)  # fmt: skip


@SETTINGS
@given(doc=scene_mutations(TINY))
def test_mutated_scene_tables_sweep(doc, files):
    with fresh_directory(files.root) as d:
        (d / "case.toml").write_text(toml_text(doc), encoding="utf-8")
        cli_case(["sweep", "case.toml", "--out", "s.csv", "--frames", "4"],
                 inputs=[d / "case.toml"], outputs=["s.csv"])  # fmt: skip


@SETTINGS
@given(text=text_edits(TINY_SCENE))
def test_edited_scene_text_sweeps(text, files):
    with fresh_directory(files.root) as d:
        (d / "case.toml").write_text(text, encoding="utf-8")
        cli_case(["sweep", "case.toml", "--out", "s.csv", "--frames", "4"],
                 inputs=[d / "case.toml"], outputs=["s.csv"])  # fmt: skip


@fuzz_settings(30)
@given(doc=scene_mutations(TINY), method=st.sampled_from(["ukf", "lookup", "inverse", "classic"]))
def test_mutated_scene_for_estimate(doc, method, files):
    with fresh_directory(files.root) as d:
        (d / "case.toml").write_text(toml_text(doc), encoding="utf-8")
        cli_case(["estimate", str(files.csv), "--scene", "case.toml", "--method", method],
                 inputs=[d / "case.toml", files.csv])  # fmt: skip
