"""Atomic output files: complete or absent, with the usual permissions."""

import os
import stat

import pytest

from tactile.fileio import atomic_path, write_csv, write_text


def test_outputs_get_the_umask_mode_not_mkstemps_private_one(tmp_path):
    old = os.umask(0o022)
    try:
        path = write_text(tmp_path / "a.txt", "x")
        table = write_csv(tmp_path / "b.csv", {"t": [0.0, 1.0]})
    finally:
        os.umask(old)
    for p in (path, table):
        assert stat.S_IMODE(os.stat(p).st_mode) == 0o644


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = write_text(tmp_path / "a.txt", "old")

    class Boom(RuntimeError):
        pass

    with pytest.raises(Boom), atomic_path(path) as tmp:
        tmp.write_text("half of the new")
        raise Boom
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_an_output_through_a_symbolic_link_replaces_its_target_and_keeps_the_link(tmp_path):
    from tactile.fileio import write_text

    target = tmp_path / "real.csv"
    target.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new"
