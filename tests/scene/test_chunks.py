"""Streamed sweeps: :func:`tactile.simulate.sweep_chunks` gives exactly the rows of the
whole sweep, cut into chunks, and ``tactile sweep`` writes the same CSV whatever the
chunk (the sensor's noise is one stream over the chunks)."""

from __future__ import annotations

import numpy as np
import pytest

import tactile.simulate as simulate
from tactile.cli import main
from tactile.errors import TactileInputError
from tactile.scene import load_scene
from tactile.simulate import COLUMNS, join, sweep_chunks, sweep_scene


def _same(a, b) -> None:  # type: ignore[no-untyped-def]
    for name in (*COLUMNS, "shapes"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in ("row", "obstacle", "x", "y", "fx", "fy"):
        np.testing.assert_array_equal(getattr(a.contacts, name), getattr(b.contacts, name))
    assert a.events == b.events


@pytest.mark.parametrize(("name", "frames"), [
    ("rat_array", 16), ("array5", 1500), ("post_field", 3000),
])  # fmt: skip
def test_chunks_are_the_whole_sweep_cut(name, frames):
    scene = load_scene(f"scenes/{name}.toml")
    whole = sweep_scene(scene, frames=frames, detail=True)
    assert whole.contact.any()
    for chunk in (7, 250):
        parts = list(sweep_chunks(scene, frames=frames, detail=True, chunk=chunk))
        assert all(len(p.t) >= len(scene.whiskers) for p in parts)
        assert len(parts) >= len(whole.t) // len(scene.whiskers) // (chunk + 200)
        # Each chunk's contact rows index its own rows.
        for p in parts:
            assert p.contacts.row.size == 0 or p.contacts.row.max() < len(p.t)
        _same(join(parts), whole)


def test_a_contact_that_outlasts_the_chunk_is_the_same_contact(monkeypatch):
    """The episode of the moving post lasts hundreds of frames: with chunks of 7 frames
    and the core asked 16 frames at a time, the contact is traced again over more
    frames, and every state is the same."""
    scene = load_scene("scenes/moving_obstacle.toml")
    whole = sweep_scene(scene, frames=900, detail=True)
    assert whole.contact.sum() > 100
    monkeypatch.setattr(simulate, "CHUNK", 16)
    _same(join(list(sweep_chunks(scene, frames=900, detail=True, chunk=7))), whole)


def test_the_streamed_csv_does_not_depend_on_the_chunk(tmp_path, monkeypatch, capsys):
    out = {}
    for chunk in (simulate.CHUNK, 5):
        monkeypatch.setattr(simulate, "CHUNK", chunk)
        path = tmp_path / f"s{chunk}.csv"
        assert main(["sweep", "scenes/single_post_whisk.toml", "--out", str(path)]) == 0
        out[chunk] = path.read_bytes()
    first, second = out.values()
    assert first == second and first.count(b"\n") == 2002


@pytest.mark.parametrize("chunk", [0, -3, True, 2.5, "10"])
def test_a_bad_chunk_is_refused_by_name(chunk):
    with pytest.raises(TactileInputError, match="chunk: must be an integer >= 1"):
        next(sweep_chunks(load_scene("scenes/rat_array.toml"), chunk=chunk))
