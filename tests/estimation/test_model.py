"""The lookup measurement model against the contact core and the scene simulator."""

import pathlib

import numpy as np
import pytest

from tactile.estimation.model import LookupModel, classify_motion, exact_loads
from tactile.scene import load_scene
from tactile.simulate import sweep_scene

from .conftest import WHISKER, whisk_frames

SCENES = pathlib.Path(__file__).resolve().parents[2] / "scenes"


@pytest.fixture(scope="module")
def whisked():
    scene = load_scene(SCENES / "single_post_whisk.toml")
    sig = sweep_scene(scene, frames=260)
    on = np.flatnonzero(sig.contact == 1)
    base = np.stack([sig.base_x, sig.base_y, sig.base_angle], axis=1)
    loads = np.stack([sig.fx, sig.fy, sig.m], axis=1)
    return scene, on, base, loads


@pytest.mark.parametrize("side", [1, -1])
def test_lookup_reproduces_the_contact_core_on_either_side(side):
    t, base, y, centre, R = whisk_frames(side=side, mu=0.25)
    motion = classify_motion(base, WHISKER.length)
    assert (motion.kind, motion.side, motion.usable) == ("rotation", side, len(t))
    pred = LookupModel(polish=True).loads(motion, centre, R, 0.25, base, WHISKER)
    assert np.max(np.abs(pred - y) / np.abs(y).max(axis=0)) < 1e-9
    rough = LookupModel().loads(motion, centre, R, 0.25, base, WHISKER)
    assert np.max(np.abs(rough - y) / np.abs(y).max(axis=0)) < 1e-5


def test_lookup_reproduces_the_simulator_on_a_whisked_post(whisked):
    scene, on, base, loads = whisked
    motion = classify_motion(base[on], scene.whiskers[0].length)
    assert motion.kind == "rotation" and motion.side == 1 and 100 < motion.usable < len(on)
    rows = on[: motion.usable]
    post = scene.obstacles[0]
    pred = LookupModel(polish=True).loads(motion, post.centre, post.radius,
                                          scene.contact_mu(0, 0), base[rows],
                                          scene.whiskers[0].whisker)  # fmt: skip
    assert np.max(np.abs(pred - loads[rows]) / np.abs(loads[rows]).max(axis=0)) < 1e-8


def test_exact_model_is_the_simulator_for_any_path(whisked):
    scene, on, base, loads = whisked
    rows = np.arange(on[0] - 3, on[0] + 40)
    post = scene.obstacles[0]
    got = exact_loads(post.centre, post.radius, scene.contact_mu(0, 0), base[rows],
                      scene.whiskers[0].whisker)  # fmt: skip
    assert np.allclose(got, loads[rows], rtol=0, atol=1e-9 * np.abs(loads).max())


def test_before_touch_no_load_and_past_the_tip_nan():
    t, base, y, centre, R = whisk_frames()
    motion = classify_motion(base, WHISKER.length)
    model = LookupModel()
    pred = model.loads(motion, centre, R, 0.3, base[:5], WHISKER)
    assert np.array_equal(pred, np.zeros((5, 3)))
    far = centre * (1.3 * WHISKER.length / np.hypot(*centre))  # first touch beyond the tip
    assert np.isnan(model.loads(motion, far, R, 0.3, base[-1], WHISKER)).all()


def test_motion_classes():
    rot = np.array([[0.0, 0.0, 0.1], [0.0, 0.0, 0.2], [0.0, 0.0, 0.25], [0.0, 0.0, 0.2]])
    assert classify_motion(rot, 0.08) == classify_motion(rot, 0.08).__class__("rotation", 1, 3)
    across = np.array([[0.0, 0.0, 0.3], [-np.sin(0.3), np.cos(0.3), 0.3]]) * [1e-3, 1e-3, 1]
    across[:, 2] = 0.3
    m = classify_motion(across, 0.08)
    assert (m.kind, m.side, m.usable) == ("translation", 1, 2)
    drive = np.array([[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0], [2e-3, 0.0, 0.1]])
    assert classify_motion(drive, 0.08).kind == "path"
