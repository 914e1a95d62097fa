"""The sweep figure (tactile.figures.sweep_figure): a PNG with the scene and the signals."""

from __future__ import annotations

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.figures import sweep_figure
from tactile.scene import default_scene
from tactile.simulate import sweep_scene

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

#: Enough of the default scene's 2 Hz whisk (500 Hz) to meet the first post.
FRAMES = 60


@pytest.fixture(scope="module")
def swept():
    scene = default_scene()
    return scene, sweep_scene(scene, frames=FRAMES, detail=True)


@pytest.fixture
def drawn(monkeypatch):
    """The figures that sweep_figure saves (it closes them; their artists remain)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure

    figures = []
    save = Figure.savefig

    def keep(self, *args, **kwargs):
        figures.append(self)
        return save(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return figures


def _gid(artists, gid):
    return [a for a in artists if a.get_gid() == gid]


def test_sweep_figure_is_a_png_with_the_scene_and_the_signals(tmp_path, swept, drawn):
    scene, signals = swept
    assert signals.contact.any(), "the test's frames must reach a contact"
    out = sweep_figure(scene, signals, tmp_path / "sweep.png", snapshots=5)

    assert out == tmp_path / "sweep.png"
    assert out.read_bytes()[:8] == PNG_SIGNATURE
    assert [p.name for p in tmp_path.iterdir()] == ["sweep.png"]  # no temporary file left
    (fig,) = drawn
    axes = {ax.get_label(): ax for ax in fig.axes}
    assert set(axes) == {"scene", "moment", "force"}

    world = axes["scene"]
    shapes = _gid(world.lines, "whisker")
    assert len(shapes) == 5  # one whisker, five snapshots
    first = shapes[0].get_xydata()
    np.testing.assert_allclose(first, signals.shapes[0] * 1e3)  # mm, the first frame
    (posts,) = _gid(world.collections, "obstacles")
    assert len(posts.get_paths()) == len(scene.obstacles)  # both posts are in view
    assert _gid(world.lines, "contact"), "a snapshot in contact shows its contact point"
    assert world.get_xlabel() == "x (mm)"

    (moment,) = _gid(axes["moment"].lines, "m")
    (fx,) = _gid(axes["force"].lines, "fx")
    (fy,) = _gid(axes["force"].lines, "fy")
    assert len(moment.get_xdata()) == FRAMES
    # The default scene's loads are mN and mN·m: the panels say so and plot in them.
    assert axes["moment"].get_ylabel() == "base moment (mN·m)"
    assert axes["force"].get_ylabel() == "force on the base (mN)"
    np.testing.assert_allclose(moment.get_ydata(), signals.m * 1e3)
    np.testing.assert_allclose(fy.get_ydata(), signals.fy * 1e3)
    assert len(_gid(axes["force"].patches, "contact-span")) == 1
    assert len(_gid(axes["moment"].lines, "snapshot")) == 5


def test_sweep_figure_at_given_times_and_bad_input(tmp_path, swept, drawn):
    scene, signals = swept
    sweep_figure(scene, signals, tmp_path / "at.png", snapshots=[0.0, 0.05, 0.05, 10.0])
    (fig,) = drawn
    world = next(ax for ax in fig.axes if ax.get_label() == "scene")
    assert len(_gid(world.lines, "whisker")) == 3  # repeated and clipped times merge

    bare = sweep_scene(scene, frames=5)
    with pytest.raises(TactileInputError, match="detail=True"):
        sweep_figure(scene, bare, tmp_path / "bare.png")
    with pytest.raises(TactileInputError, match="snapshots"):
        sweep_figure(scene, signals, tmp_path / "none.png", snapshots=0)
    with pytest.raises(TactileInputError, match="snapshots"):
        sweep_figure(scene, signals, tmp_path / "nan.png", snapshots=[float("nan")])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["at.png"]
