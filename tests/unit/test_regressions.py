"""Regressions found by the reproduction and stress work, kept as named cases."""

import warnings

import numpy as np
import pytest

from tactile.mechanics.continuation import solve_small
from tactile.mechanics.drive import PosePath, Rotation, Translation
from tactile.mechanics.quasistatic import ContactProblem, sweep


def test_singularity_test_ignores_column_units():
    """A load column 1e7 times the others is not singular (long-whisker Jacobians)."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(3, 3))
    a[:, 0] *= 1e7
    b = rng.normal(size=3)
    x = np.array(solve_small(a.tolist(), b.tolist()))
    assert np.allclose(x, np.linalg.solve(a, b), rtol=1e-12, atol=0)


@pytest.mark.slow
def test_very_long_whisker_in_translation_reaches_pull_off():
    res = sweep(ContactProblem(Translation(0.1), 1000.0, 0.0))
    assert res.success, res.message
    assert res.detachment.kind == "pull-off"
    # Self-similar regime: d_critical / L_w tends to ~0.711 without friction.
    assert 0.69 < res.detachment.control / 1000.0 < 0.73


def test_no_nan_work_when_the_tip_phase_is_impossible_at_once():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = sweep(ContactProblem(Rotation(0.5), 1.2255868623046875, 0.0))
    assert np.all(np.isfinite(res.work))


@pytest.mark.parametrize("n", [30, 300])
def test_finely_sampled_pose_path_keeps_w_equal_u(n):
    th = np.linspace(0.0, 1.5, n)
    drive = PosePath(0.1, poses=tuple((0.0, 0.0, t) for t in th), center=(1.0, 0.1))
    res = sweep(ContactProblem(drive, 3.0, 0.0))
    assert np.max(np.abs(res.dissipated)) < 1e-6


def test_macro_friction_is_not_spoiled_by_a_two_point_tip_phase():
    """The tip phase of m = 0.14 folds one step after pull-off: its work stays finite."""
    res = sweep(ContactProblem(Translation(0.14), 3.0, 0.0))
    assert 0.3 < res.macro_friction < 0.4
    assert abs(res.work[-1] - res.strain_energy[-1]) < 1e-6


def test_a_vanishing_radius_is_a_point_after_pull_off():
    """Found by hypothesis: m = 1e-38 made the tip phase's contact normal undefined."""
    res = sweep(ContactProblem(Translation(1.1754943508222875e-38), 3.0, 0.0), at=[0.3])
    assert res.success, res.message
    assert res.detachment.kind == "pull-off"


@pytest.mark.parametrize(
    ("drive", "length", "mu", "reverse_at"),
    [(Translation(2.487), 45.56, 1.572, 0.14808799283276614),
     (Rotation(0.0), 80.29, 0.1475, 1.715247574441568),
     (Rotation(3.765), 3.232, 1.177, 3.7939963171662314)],
)  # fmt: skip
def test_no_false_fold_at_the_reversal(drive, length, mu, reverse_at):
    """Found by the stress suite: the landing tangent at a kink looked like a fold."""
    reversing = type(drive)(drive.radius, reverse_at=reverse_at)
    res = sweep(ContactProblem(reversing, length, mu))
    assert res.success, res.message
    assert res.detachment.kind != "slip-off"
