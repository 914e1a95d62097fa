"""Fixtures of the fuzz harness: the input files of a case, a private table cache, heavy
work stopped where it would start, and the outcome report.

``TACTILE_FUZZ_REPORT=FILE`` writes the outcome counts (:data:`contract.COUNTS`) there as
JSON at the end of every module: ``{"run", "modules": {module: counts}, "total"}``. The
modules of one run (under xdist, in several processes) add to one document; a document
left by an earlier run is replaced.
"""

from __future__ import annotations

import os
import pathlib
import shutil
from types import SimpleNamespace

import pytest

from tests.fuzz.contract import COUNTS, Reached
from tests.strategies import TINY_SCENE, add_to_report, run_cli

#: The functions where the heavy commands' work starts, after their arguments are checked.
HEAVY = (
    "tactile.bench.run_bench",
    "tactile.bench.estimator.estimator_benchmark",
    "tactile.reproduce.import_figures",
    "tactile.recording.launch_viewer",
    "tactile.scene.default_scene",  # the demo's first step after checking --out
)


@pytest.fixture(scope="session", autouse=True)
def _table_cache(tmp_path_factory):
    """Lookup tables the estimators build go to a temporary cache, never the user's."""
    old = os.environ.get("TACTILE_CACHE_DIR")
    os.environ["TACTILE_CACHE_DIR"] = str(tmp_path_factory.mktemp("fuzz-cache"))
    yield
    if old is None:
        os.environ.pop("TACTILE_CACHE_DIR", None)
    else:
        os.environ["TACTILE_CACHE_DIR"] = old


@pytest.fixture(scope="session")
def swept(tmp_path_factory) -> SimpleNamespace:
    """:data:`TINY_SCENE` as a file, and its sweep: the signals CSV and the recording."""
    d = tmp_path_factory.mktemp("fuzz-swept")
    (d / "scene.toml").write_text(TINY_SCENE, encoding="utf-8")
    argv = ["sweep", str(d / "scene.toml"), "--out", str(d / "signals.csv"),
            "--rrd", str(d / "sweep.rrd")]  # fmt: skip
    status, _, err = run_cli(argv)
    assert status == 0, err
    return SimpleNamespace(scene=d / "scene.toml", csv=d / "signals.csv", rrd=d / "sweep.rrd")


@pytest.fixture
def files(tmp_path, swept, monkeypatch) -> SimpleNamespace:
    """A case's files: copies of :func:`swept`'s in ``in/``, an empty ``out/`` for what
    the case writes, and the current directory ``tmp_path``."""
    (tmp_path / "in").mkdir()
    (tmp_path / "out").mkdir()
    monkeypatch.chdir(tmp_path)
    copies = {k: shutil.copy(v, tmp_path / "in") for k, v in vars(swept).items()}
    return SimpleNamespace(**{k: pathlib.Path(v) for k, v in copies.items()},
                           out=tmp_path / "out", root=tmp_path)  # fmt: skip


@pytest.fixture(autouse=True)
def _no_heavy_work(monkeypatch):
    """Each of :data:`HEAVY` raises :class:`Reached` instead of running."""

    def reached(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise Reached

    for target in HEAVY:
        monkeypatch.setattr(target, reached)


@pytest.fixture(scope="module", autouse=True)
def _report(request):
    COUNTS.clear()
    yield
    path = os.environ.get("TACTILE_FUZZ_REPORT")
    if path:
        add_to_report(path, request.module.__name__, dict(sorted(COUNTS.items())))
