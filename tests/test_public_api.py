"""The package face: ``import tactile`` and the README's pipeline example."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import tactile
from tactile.errors import TactileInputError, TactileTypeError

ROOT = Path(__file__).resolve().parents[1]


def _readme_pipeline() -> str:
    """The README's Python example: the first ``python`` block under "## Python"."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Python", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_pipeline_runs_as_written(tmp_path, monkeypatch, capsys):
    code = _readme_pipeline()
    assert len(code.strip().splitlines()) <= 15
    (tmp_path / "scenes").mkdir()
    shutil.copy(ROOT / "scenes" / "single_post_whisk.toml", tmp_path / "scenes")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("Signals(rows=2001, whiskers=1")
    x, y, r = (float(v) for v in out[1].split())
    post = tactile.load_scene(tmp_path / "scenes" / "single_post_whisk.toml").obstacles[0]
    assert np.hypot(x - post.centre[0], y - post.centre[1]) < 0.2 * 0.08  # within 20 % of L_w
    assert r > 0
    assert (tmp_path / "sweep.csv").read_text().startswith("t,whisker,")
    assert (tmp_path / "sweep.rrd").stat().st_size > 0


def test_import_tactile_is_light_and_every_public_name_resolves():
    code = ("import sys, tactile; heavy = [m for m in ('numpy', 'scipy', 'pymunk', 'rerun') "
            "if m in sys.modules]; print(heavy)")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    assert sorted(dir(tactile)) == sorted(tactile.__all__)
    for name in tactile.__all__:
        value = getattr(tactile, name)
        if name != "__version__":
            doc = value.__doc__ or ""
            numpydoc = any(f"{h}\n    ---" in doc for h in ("Parameters", "Attributes", "Returns"))
            assert numpydoc or (isinstance(value, type) and issubclass(value, Exception)), name
    with pytest.raises(AttributeError, match="no attribute 'sweep_scene'"):
        tactile.sweep_scene  # noqa: B018


@pytest.fixture(scope="module")
def swept():
    scene = tactile.load_scene(ROOT / "scenes" / "single_post_whisk.toml")
    return scene, tactile.sweep(scene, frames=400, detail=True)


def test_results_have_short_reprs(swept):
    scene, signals = swept
    estimates = tactile.estimate(signals, scene, method="lookup")
    core = tactile.contact("rotation", 0.1, 0.2, 3.0)
    for obj in (signals, signals.contacts, estimates, core):
        assert len(repr(obj)) < 200, repr(obj)
    assert repr(signals).startswith(f"Signals(rows={len(signals)}, whiskers=1")
    assert f"contacts={len(signals.contacts)}" in repr(signals.contacts)
    assert repr(core).startswith(f"SweepResult(success={core.success}, points={len(core.points)}")


def test_estimate_reads_signals_or_their_csv_alike(swept, tmp_path):
    scene, signals = swept
    path = signals.to_csv(tmp_path / "s.csv")
    a = tactile.estimate(signals, scene, method="classic")
    b = tactile.estimate(path, scene, method="classic")
    assert len(a.obstacles) == len(b.obstacles) >= 1
    for p, q in zip(a.obstacles, b.obstacles, strict=True):
        assert (p.x, p.y) == pytest.approx((q.x, q.y), rel=1e-9)


def test_noise_false_is_the_simulator_and_true_the_sensor(swept):
    scene, signals = swept
    clean = tactile.sweep(scene, frames=400, noise=False)
    assert not np.array_equal(clean.m, signals.m)
    assert np.max(np.abs(clean.m - signals.m)) < 0.05 * np.max(np.abs(clean.m))


@pytest.mark.parametrize(("call", "error", "words"), [
    (lambda: tactile.estimate(123), TactileTypeError, "signals: must be Signals"),
    (lambda: tactile.sweep(tactile.default_scene(), noise="yes"), TactileTypeError, "noise"),
    (lambda: tactile.sweep("scenes/array5.toml"), TactileTypeError, "scene: must be a Scene"),
    (lambda: tactile.contact("sideways", 0.1, 0.2, 3.0), TactileInputError, "mode: must be"),
    (lambda: tactile.contact("rotation", 0.1, -1.0, 3.0), TactileInputError, "mu"),
    (lambda: tactile.contact("rotation", 0.1, 0.2, 3.0, at=[0.5, 0.1], reverse_at=0.3),
     TactileInputError, "at"),
])  # fmt: skip
def test_the_front_door_refuses_bad_input_by_name(call, error, words):
    with pytest.raises(error, match=words):
        call()
