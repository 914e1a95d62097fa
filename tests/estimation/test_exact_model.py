"""The exact measurement model for any base motion: the batched march
(:func:`tactile.mechanics.march.march`, through
:func:`tactile.estimation.model.exact_loads_batch`) against the simulator
(:func:`tactile.estimation.model.exact_loads`, a scene sweep per obstacle)."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

from tactile.estimation.model import exact_loads, exact_loads_batch
from tactile.mechanics.march import march
from tactile.whisker import Whisker

L, EI = 0.05, 2e-5
WHISKER = Whisker(length=L, EI=EI)
T = np.linspace(0.0, 1.0, 160)


def _whisk(drive: float, frequency: float = 1.5, sign: float = 1.0) -> np.ndarray:
    angle = sign * (0.1 + 0.35 * np.sin(2 * np.pi * frequency * T))
    return np.stack([drive * T, 0.3 * drive * T, angle], axis=1)


CASES = {
    # name: (base poses, centre, radius, mu)
    "whisk, frictionless": (_whisk(0.0), (0.03, 0.012), 0.003, 0.0),
    "whisk, sticks at each reversal": (_whisk(0.0), (0.03, 0.012), 0.003, 0.5),
    "drive and whisk, frictionless": (_whisk(0.02), (0.045, 0.015), 0.004, 0.0),
    "drive and whisk, slides inward from the touch": (_whisk(0.02), (0.045, 0.015), 0.004, 0.2),
    "drive and whisk, post on the right": (_whisk(0.01, 1.0, -1.0), (0.03, -0.014), 0.003, 0.2),
}


@pytest.mark.parametrize("name", list(CASES))
def test_the_march_reproduces_the_simulator_on_drive_sweeps(name):
    """Onset, slide in either direction, stick at a reversal, release: every frame's
    loads agree with the scene sweep's to 1e-9 of their largest value."""
    base, centre, radius, mu = CASES[name]
    reference = exact_loads(centre, radius, mu, base, WHISKER)
    res = march(base / np.array([L, L, 1.0]), np.array([centre]) / L, radius / L, mu)
    assert res.flag[0] == 0
    got = np.stack([res.fx[0] * EI / L**2, res.fy[0] * EI / L**2, res.m[0] * EI / L], axis=1)
    assert np.isfinite(reference).all() and (res.phase[0] > 0).sum() > 20  # in contact
    scale = np.max(np.abs(reference), axis=0)
    assert np.max(np.abs(got - reference) / scale) <= 1e-9


def test_candidates_marched_together_are_marched_alone():
    base, centre, radius, mu = CASES["whisk, sticks at each reversal"]
    centres = np.array(centre) + np.array([[0.0, 0.0], [4e-4, -2e-4], [-3e-4, 5e-4]])
    radii, mus = np.array([radius, 0.8 * radius, 1.3 * radius]), np.array([mu, 0.2, 0.0])
    together = exact_loads_batch(centres, radii, mus, base, WHISKER)
    for k in range(3):
        alone = exact_loads_batch(centres[k : k + 1], radii[k : k + 1], mus[k : k + 1], base,
                                  WHISKER)[0]  # fmt: skip
        scale = np.max(np.abs(alone), axis=0)
        assert np.max(np.abs(together[k] - alone) / scale) <= 1e-10


def test_the_tip_phase_after_pull_off_reproduces_the_simulator():
    """A post-field episode (a fit's trial post) whose contact slides past the tip at
    its end: the tip slides on the post for its last frames, as in the sweep."""
    data = np.load(pathlib.Path(__file__).parent / "data" / "post_field_tip_episode.npz")
    whisker = Whisker(length=float(data["length"]), EI=float(data["EI"]))
    base, centre = data["base"], data["centre"]
    radius, mu = float(data["radius"]), float(data["mu"])
    reference = exact_loads(centre, radius, mu, base, whisker)
    got = exact_loads_batch(centre[None], np.array([radius]), np.array([mu]), base, whisker)[0]
    lw = whisker.length
    res = march(base / np.array([lw, lw, 1.0]), centre[None] / lw, radius / lw, mu)
    assert res.flag[0] == 0 and np.count_nonzero(res.phase[0] == 4) >= 2  # the tip
    scale = np.max(np.abs(reference), axis=0)
    assert np.max(np.abs(got - reference) / scale) <= 1e-9


def test_what_the_march_does_not_follow_goes_to_the_simulator():
    """A post first touched by the tip, which the simulator solves frame by frame (and
    the exact model leaves NaN from there): the march flags it, and the batch gives the
    simulator's answer for it."""
    base = _whisk(0.0)
    centres = np.array([[0.047, 0.018], [0.03, 0.012]])  # at the tip; mid-whisker
    flags = march(base / np.array([L, L, 1.0]), centres / L, 0.002 / L, 0.2).flag
    assert list(flags) == [5, 0]
    batch = exact_loads_batch(centres, np.array([0.002, 0.002]), np.array([0.2, 0.2]), base,
                              WHISKER)  # fmt: skip
    np.testing.assert_array_equal(batch[0], exact_loads(centres[0], 0.002, 0.2, base, WHISKER))


def test_a_tapered_whisker_goes_to_the_simulator():
    tapered = Whisker(length=L, EI=EI, taper=3.0)
    base, centre, radius, mu = CASES["whisk, frictionless"]
    batch = exact_loads_batch(np.array([centre]), radius, mu, base[:60], tapered)[0]
    np.testing.assert_array_equal(batch, exact_loads(centre, radius, mu, base[:60], tapered))
