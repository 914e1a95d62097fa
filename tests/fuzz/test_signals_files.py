"""Signals CSVs: the tiny scene's sweep with its header, cells, rows, bytes and file type
mutated, through ``tactile estimate`` (every method) and through
:func:`tactile.estimation.signals.read_signals`.

Each case holds to :mod:`tests.fuzz.contract`: an estimate, or one line naming the
column and the row.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tactile.estimation.signals import INPUTS, Frames, read_signals
from tests.fuzz.contract import Expect, api_case, cli_case, fresh_directory, fuzz_settings
from tests.strategies import csv_mutations

SETTINGS = fuzz_settings(60)

EITHER, VALID, REJECT = Expect.EITHER, Expect.VALID, Expect.REJECT
METHODS = ("ukf", "lookup", "inverse", "classic")
WHISKER = ["--length", "0.08", "--ei", "2.3e-4"]


def _table(text: str) -> list[list[str]]:
    return [line.split(",") for line in text.splitlines()]


def _text(rows: list[list[str]]) -> str:
    return "".join(",".join(r) + "\n" for r in rows)


def without_column(name: str):  # type: ignore[no-untyped-def]
    def edit(text: str) -> str:
        rows = _table(text)
        j = rows[0].index(name)
        return _text([r[:j] + r[j + 1 :] for r in rows])

    return edit


def with_cell(name: str, value: str, row: int = 3):  # type: ignore[no-untyped-def]
    def edit(text: str) -> str:
        rows = _table(text)
        rows[row][rows[0].index(name)] = value
        return _text(rows)

    return edit


def with_column(name: str, values: str | None = None):  # type: ignore[no-untyped-def]
    """A column appended: ``name`` filled with ``values``, or a copy of that column."""

    def edit(text: str) -> str:
        rows = _table(text)
        j = rows[0].index(name) if values is None else None
        return _text([[*r, name if k == 0 else (r[j] if j is not None else values)]
                      for k, r in enumerate(rows)])  # fmt: skip

    return edit


def loads_times(factor: float):  # type: ignore[no-untyped-def]
    def edit(text: str) -> str:
        rows = _table(text)
        cols = [rows[0].index(c) for c in ("fx", "fy", "m")]
        for r in rows[1:]:
            for j in cols:
                r[j] = repr(float(r[j]) * factor)
        return _text(rows)

    return edit


def rows(select):  # type: ignore[no-untyped-def]
    """Keep the data rows ``select(list) -> list`` returns (the header stays)."""

    def edit(text: str) -> str:
        table = _table(text)
        return _text([table[0], *select(table[1:])])

    return edit


def status_all(value: str):  # type: ignore[no-untyped-def]
    def edit(text: str) -> str:
        table = _table(text)
        j = table[0].index("status")
        return _text([table[0], *([*r[:j], value, *r[j + 1 :]] for r in table[1:])])

    return edit


#: Edits of the swept CSV text (or bytes, for the encodings) and what each deserves.
EDITS = {
    "as swept": (lambda t: t, VALID),
    "byte order mark": (lambda t: "\ufeff" + t, EITHER),
    "CRLF line ends": (lambda t: t.replace("\n", "\r\n"), VALID),
    "spaces around the header": (lambda t: t.replace(",", " , ", 12), EITHER),
    "quoted cells": (lambda t: "\n".join(",".join(f'"{c}"' for c in line.split(","))
                                         for line in t.splitlines()) + "\n", VALID),
    "header only": (lambda t: t.splitlines()[0] + "\n", EITHER),
    "header only, no newline": (lambda t: t.splitlines()[0], EITHER),
    "empty file": (lambda t: "", REJECT),
    "one newline": (lambda t: "\n", REJECT),
    "a blank line inside": (lambda t: t.replace("\n", "\n\n", 3), EITHER),
    "a row cut short": (lambda t: t[: t.index("\n", t.index("\n") + 1) - 3] + "\n", EITHER),
    "a row with an extra cell": (lambda t: t.replace("\n", ",9\n", 2), REJECT),
    "rows reversed": (rows(lambda r: r[::-1]), REJECT),
    "a row twice": (rows(lambda r: [*r[:3], r[2], *r[3:]]), REJECT),
    "one row": (rows(lambda r: r[:1]), EITHER),
    "two rows": (rows(lambda r: r[:2]), EITHER),
    "every row unsolved": (status_all("1"), EITHER),
    "status text": (with_cell("status", "solved"), REJECT),
    "status empty": (with_cell("status", ""), REJECT),
    "status nan": (with_cell("status", "nan"), EITHER),
    "status 1 in one row": (with_cell("status", "1"), VALID),
    "no status column": (without_column("status"), VALID),
    "no contact column": (without_column("contact"), VALID),
    "ground truth text": (with_cell("contact_x", "unknown"), VALID),
    "a duplicate fx column": (with_column("fx"), EITHER),
    "a duplicate t column of text": (with_column("t", "x"), EITHER),
    "an extra column": (with_column("note", "hello"), VALID),
    "whisker 1 in one row": (with_cell("whisker", "1"), EITHER),
    "whisker 1.5": (with_cell("whisker", "1.5"), REJECT),
    "whisker -1": (with_cell("whisker", "-1"), REJECT),
    "whisker 1e10": (with_cell("whisker", "1e10"), REJECT),
    "loads zero": (loads_times(0.0), VALID),
    "loads 1e-300 times": (loads_times(1e-300), EITHER),
    "loads 1e300 times": (loads_times(1e300), EITHER),
    "loads negated": (loads_times(-1.0), EITHER),
    "NUL byte": (lambda t: t.replace("0.01", "0.0\x001", 1), REJECT),
    "latin-1 byte": (lambda t: t.encode() + b"0.1\xe9,0\n", REJECT),
    "UTF-16": (lambda t: t.encode("utf-16"), REJECT),
}  # fmt: skip
EDITS.update({f"no {c} column": (without_column(c), REJECT) for c in INPUTS})

CELLS = ["nan", "inf", "-inf", "1e308", "-1e308", "1e400", "abc", "", "-0", "0x1p3", '"1,5"']


def cell_rule(column: str, value: str) -> Expect:
    try:
        x = float(value.strip('"'))
    except ValueError:
        return REJECT
    return REJECT if not math.isfinite(x) or (column == "whisker" and x != 0) else EITHER


def _write(path, content: str | bytes) -> None:  # type: ignore[no-untyped-def]
    if isinstance(content, str):
        path.write_text(content, encoding="utf-8", newline="")
    else:
        path.write_bytes(content)


def estimate_case(files, content: str | bytes, expect: Expect, method: str, *extra: str) -> None:  # type: ignore[no-untyped-def]
    signals = files.root / "case.csv"
    _write(signals, content)
    cli_case(["estimate", str(signals), *(extra or WHISKER), "--method", method],
             inputs=[signals, files.scene], expect=expect)  # fmt: skip


def read_case(path, expect: Expect, names=()) -> None:  # type: ignore[no-untyped-def]
    def check(frames: object) -> str | None:
        if not isinstance(frames, Frames):
            return f"returned {frames!r}"
        if not (np.isfinite(frames.loads).all() and np.isfinite(frames.base).all()):
            return "returned non-finite frames"
        return None

    api_case(lambda: read_signals(path), expect=expect, names=names, check=check,
             label=f"read_signals({os.fspath(path)!r})")  # fmt: skip


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", sorted(EDITS))
def test_edited_signals_estimate(name, method, files):
    edit, expect = EDITS[name]
    estimate_case(files, edit(files.csv.read_text()), expect, method)


@pytest.mark.parametrize("name", sorted(EDITS))
def test_edited_signals_read(name, files):
    edit, expect = EDITS[name]
    _write(files.root / "case.csv", edit(files.csv.read_text()))
    read_case(files.root / "case.csv", expect)


@pytest.mark.parametrize("value", CELLS)
@pytest.mark.parametrize("column", INPUTS)
def test_signals_cells(column, value, files):
    method = METHODS[(INPUTS.index(column) + CELLS.index(value)) % len(METHODS)]
    text = with_cell(column, value)(files.csv.read_text())
    expect = cell_rule(column, value)
    estimate_case(files, text, expect, method)
    read_case(files.root / "case.csv", expect, names=column)


def test_signals_with_a_scene_of_fewer_whiskers(files):
    text = with_cell("whisker", "3")(files.csv.read_text())
    estimate_case(files, text, REJECT, "lookup", "--scene", str(files.scene))


SIGNALS_PATHS = {
    "a directory": lambda f: f.out,
    "missing": lambda f: f.root / "none.csv",
    "under a file": lambda f: f.csv / "s.csv",
    "the scene file": lambda f: f.scene,
    "the recording": lambda f: f.rrd,
    "/dev/null": lambda f: "/dev/null",
    "empty path": lambda f: "",
    "a symbolic link to the signals": lambda f: _link(f.root / "link.csv", f.csv),
    "a dangling symbolic link": lambda f: _link(f.root / "dangling.csv", f.root / "none"),
}


def _link(link, target):  # type: ignore[no-untyped-def]
    os.symlink(target, link)
    return link


@pytest.mark.parametrize("name", sorted(SIGNALS_PATHS))
def test_signals_paths(name, files):
    path = SIGNALS_PATHS[name](files)
    expect = VALID if name.startswith("a symbolic link") else REJECT
    cli_case(["estimate", os.fspath(path), *WHISKER, "--method", "classic"],
             inputs=[files.csv, files.scene], expect=expect)  # fmt: skip
    read_case(path, expect)


@SETTINGS
@given(data=st.data())
def test_mutated_signals_estimate(data, files):
    text = data.draw(csv_mutations(files.csv.read_text()))
    method = data.draw(st.sampled_from(METHODS))
    with fresh_directory(files.root) as d:
        (d / "case.csv").write_text(text, encoding="utf-8")
        cli_case(["estimate", "case.csv", *WHISKER, "--method", method], inputs=[d / "case.csv"])
