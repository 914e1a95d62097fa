"""Estimator tests: the lookup tables are cached in a temporary directory, and signals
made from the contact core (independent of the scene simulator)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from tactile.bench.suite import whisked_post
from tactile.whisker import Whisker

#: A robot whisker: 80 mm, EI of a 0.25 mm nitinol wire (N m^2).
WHISKER = Whisker(0.080, 2.3e-4)


@pytest.fixture(scope="session", autouse=True)
def _table_cache(tmp_path_factory):
    """Every table a test builds goes to a temporary cache (never the user's)."""
    old = os.environ.get("TACTILE_CACHE_DIR")
    os.environ["TACTILE_CACHE_DIR"] = str(tmp_path_factory.mktemp("lookup-cache"))
    yield
    if old is None:
        os.environ.pop("TACTILE_CACHE_DIR", None)
    else:
        os.environ["TACTILE_CACHE_DIR"] = old


def noise_free_estimate(method, whisker, frames, mu, *, resolution, directory):
    """The one obstacle ``method`` finds in ``frames`` ``(t, poses, loads)`` of one
    whisker, with noise 1e-9 of each channel's full scale, the UKF polished and without
    process noise, its tables at ``resolution`` cached in ``directory``."""
    from tactile.estimation.methods import MethodConfig, make
    from tactile.estimation.protocol import Setup, run
    from tactile.estimation.signals import Frames, Noise
    from tactile.estimation.ukf import UKFConfig

    t, poses, loads = frames
    noise = Noise(tuple(float(v) for v in 1e-9 * np.abs(loads).max(axis=0)))
    config = MethodConfig(ukf=UKFConfig(polish=True, process_noise=(0.0, 0.0, 0.0, 0.0)),
                          table_resolution=resolution, cache_dir=str(directory))  # fmt: skip
    data = Frames(t, np.zeros(len(t), dtype=np.int64), poses, loads)
    (est,) = run(make(method, Setup((whisker,), noise, mu=mu), config), data).obstacles
    return est


def whisk_frames(*, L=0.05, m=0.1, mu=0.3, controls=None, **options):
    """:func:`tactile.bench.suite.whisked_post` with the tests' defaults."""
    controls = np.linspace(0.004, 0.3, 60) if controls is None else np.asarray(controls)
    return whisked_post(L=L, m=m, mu=mu, controls=controls, whisker=WHISKER, **options)
