"""Output paths of every command that writes: ``sweep --out`` and ``--rrd``, ``demo
--out``, ``bench estimator --json`` and ``--rrd``, ``reproduce --out``.

An output that is an input, empty, a directory or in a missing directory is refused before
any work, and a device that cannot hold the file when it is written; nothing is left
behind; one that is
a symbolic link is written through. The devices are made in the case's directory
(``mknod``, the numbers of ``/dev/full`` and ``/dev/null``), never the machine's own,
which an atomic rename onto the path would replace.
"""

from __future__ import annotations

import os
import stat

import pytest

from tests.fuzz.contract import Expect, cli_case, path_state

EITHER, VALID, REJECT = Expect.EITHER, Expect.VALID, Expect.REJECT

#: A path that is the scene under another name: refused by a command that reads the
#: scene, an existing file to replace for any other.
INPUT = "input"


def _device(path, minor: int):  # type: ignore[no-untyped-def]
    """A character device at ``path`` with the numbers of ``/dev/full`` (7) or ``/dev/null`` (3)."""
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, minor))
    except PermissionError:
        pytest.skip("mknod: not permitted here")
    return path


def _link(link, target):  # type: ignore[no-untyped-def]
    os.symlink(target, link)
    return link


def _existing(path, mode: int = 0o644):  # type: ignore[no-untyped-def]
    path.write_text("old\n")
    path.chmod(mode)
    return path


#: name -> (the path, given the case's files and the suffix; what it deserves).
FILE_PATHS = {
    "new file": (lambda f, s: f.out / f"new{s}", VALID),
    "existing file": (lambda f, s: _existing(f.out / f"old{s}"), VALID),
    "existing read-only file": (lambda f, s: _existing(f.out / f"ro{s}", 0o444), EITHER),
    "unicode and spaces": (lambda f, s: f.out / f"sé ñ 信号{s}", VALID),
    "dash": (lambda f, s: "-", EITHER),
    "symbolic link to a new file": (lambda f, s: _link(f.root / f"l{s}", f.out / f"t{s}"), VALID),
    "symbolic link to an existing file": (
        lambda f, s: _link(f.root / f"l{s}", _existing(f.out / f"t{s}")), VALID),
    "the scene": (lambda f, s: f.scene, INPUT),
    "the scene by another path": (lambda f, s: f.root / "in" / ".." / "in" / f.scene.name, INPUT),
    "a symbolic link to the scene": (lambda f, s: _link(f.root / f"l{s}", f.scene), INPUT),
    "a hard link to the scene": (lambda f, s: _hard(f.root / f"h{s}", f.scene), INPUT),
    "empty string": (lambda f, s: "", REJECT),
    "a directory": (lambda f, s: f.out, REJECT),
    "a directory, trailing slash": (lambda f, s: f"{f.out}/", REJECT),
    "a directory named like the file": (lambda f, s: _mkdir(f.out / f"d{s}"), REJECT),
    "a symbolic link to a directory": (lambda f, s: _link(f.root / f"l{s}", f.out), REJECT),
    "missing parent": (lambda f, s: f.out / "none" / f"x{s}", REJECT),
    "parent is a file": (lambda f, s: f.csv / f"x{s}", REJECT),
    "a symbolic link loop": (lambda f, s: _link(f.root / f"loop{s}", f.root / f"loop{s}"),
                             EITHER),
    "name too long": (lambda f, s: f.out / ("x" * 300 + s), REJECT),
    "a device like /dev/full": (lambda f, s: _device(f.out / f"full{s}", 7), REJECT),
}  # fmt: skip


def _hard(link, target):  # type: ignore[no-untyped-def]
    os.link(target, link)
    return link


def _mkdir(path):  # type: ignore[no-untyped-def]
    path.mkdir()
    return path


#: name -> the command line, given the case's files and the output path; the suffix the
#: output wants; whether the work runs (else it stops where it would start, conftest.py,
#: and an accepted path is not written).
TARGETS = {
    "sweep --out": (lambda f, p: ["sweep", str(f.scene), "--out", p], ".csv", True),
    "sweep --rrd": (lambda f, p: ["sweep", str(f.scene), "--out", str(f.out / "s.csv"),
                                  "--rrd", p], ".rrd", True),
    "demo --out": (lambda f, p: ["demo", "--out", p], ".rrd", False),
    "bench estimator --json": (lambda f, p: ["bench", "estimator", "--json", p], ".json", False),
    "bench estimator --rrd": (lambda f, p: ["bench", "estimator", "--rrd", p], ".rrd", False),
}  # fmt: skip


@pytest.mark.parametrize("path_name", sorted(FILE_PATHS))
@pytest.mark.parametrize("target", sorted(TARGETS))
def test_output_file_paths(target, path_name, files):
    make, expect = FILE_PATHS[path_name]
    line, suffix, runs = TARGETS[target]
    path = os.fspath(make(files, suffix))
    argv = line(files, path)
    outputs = [path, *(a for a in argv[1:] if a == str(files.out / "s.csv"))]
    if expect == INPUT:
        expect = REJECT if argv[0] == "sweep" else EITHER
    if path == "-" and suffix == ".rrd":
        expect = REJECT  # a recording must be named .rrd
    if path_name == "a device like /dev/full" and not runs:
        # A full device shows only when written, after the work (which stops at its start
        # here): cannot write PATH, status 2, with the work run (the sweep rows).
        expect = EITHER
    cli_case(argv, inputs=[files.scene], outputs=outputs, expect=expect)


@pytest.mark.parametrize("target", ["sweep --out", "sweep --rrd"])
def test_output_to_a_device_like_dev_null(target, files):
    line, suffix, _ = TARGETS[target]
    device = _device(files.out / f"null{suffix}", 3)
    before = path_state(device)
    try:
        cli_case(line(files, str(device)), inputs=[files.scene])
    finally:
        assert path_state(device) == before, "the device was replaced by a file"


def test_sweep_out_equal_to_rrd(files):
    out = str(files.out / "both.rrd")
    cli_case(["sweep", str(files.scene), "--out", out, "--rrd", out], inputs=[files.scene],
             outputs=[out], expect=REJECT)  # fmt: skip


def test_sweep_out_and_rrd_through_one_link(files):
    target = files.out / "t.rrd"
    link = _link(files.root / "l.rrd", target)
    cli_case(["sweep", str(files.scene), "--out", str(link), "--rrd", str(target)],
             inputs=[files.scene], outputs=[str(link), str(target)], expect=REJECT)  # fmt: skip


DIRECTORY_PATHS = {
    "new directory": (lambda f: f.out / "repro", VALID),
    "nested new directory": (lambda f: f.out / "a" / "b", VALID),
    "existing directory": (lambda f: f.out, VALID),
    "a symbolic link to a directory": (lambda f: _link(f.root / "l", f.out), VALID),
    "empty string": (lambda f: "", REJECT),
    "an existing file": (lambda f: f.csv, REJECT),
    "under a file": (lambda f: f.csv / "repro", REJECT),
    "a dangling symbolic link": (lambda f: _link(f.root / "l", f.root / "none"), EITHER),
    "a device like /dev/full": (lambda f: _device(f.out / "full", 7), REJECT),
    "name too long": (lambda f: f.out / ("x" * 300), REJECT),
}


@pytest.mark.parametrize("name", sorted(DIRECTORY_PATHS))
def test_reproduce_out(name, files):
    make, expect = DIRECTORY_PATHS[name]
    path = os.fspath(make(files))
    cli_case(["reproduce", "--out", path], inputs=[files.csv], expect=expect)
