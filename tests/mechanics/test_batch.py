"""Batched solves agree with the sequential fast path and flag what they cannot reach."""

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.mechanics.batch import FIELDS, solve_batch
from tactile.mechanics.drive import MODES
from tactile.mechanics.quasistatic import ContactProblem, sweep


@pytest.mark.parametrize("mode", ["translation", "rotation"])
def test_batch_matches_sequential_sweep(mode):
    rng = np.random.default_rng(7)
    n = 5
    m, mu, lw = rng.uniform(0, 0.8, n), rng.uniform(0, 0.5, n), rng.uniform(2, 5, n)
    controls = np.linspace(0.0, 1.2, 7)
    b = solve_batch(mode, m, mu, lw, controls)
    assert b.M.shape == (n, 7)
    for i in range(n):
        res = sweep(ContactProblem(MODES[mode](m[i]), lw[i], mu[i]), at=controls[1:])
        got = [p.loads for p in res.points]
        for j, ld in enumerate(got, start=1):
            if b.status[i, j] != 0:
                continue
            for name in FIELDS:
                assert getattr(b, name)[i, j] == pytest.approx(getattr(ld, name), abs=1e-9)
    assert b.success[:, :4].all()  # early controls are always reachable here


def test_states_beyond_slip_off_are_flagged_not_returned():
    res = sweep(ContactProblem(MODES["rotation"](0.1), 3.0, 0.0))
    fold = res.detachment.control
    b = solve_batch("rotation", 0.1, 0.0, 3.0, [0.5 * fold, 0.99 * fold, 1.05 * fold])
    assert b.status[0].tolist()[:2] == [0, 0]
    assert b.status[0, 2] != 0 and np.isnan(b.M[0, 2])


def test_pull_off_is_flagged():
    res = sweep(ContactProblem(MODES["translation"](0.1), 3.0, 0.0))
    b = solve_batch("translation", 0.1, 0.0, 3.0, [res.detachment.control * 1.01])
    assert b.status[0, 0] == 2


def test_zero_control_is_the_unloaded_state():
    b = solve_batch("rotation", [0.1, 0.3], 0.1, 3.0, [0.0, 0.2])
    assert b.M[:, 0].tolist() == [0.0, 0.0]
    assert b.contact_arc_length[:, 0].tolist() == [1.0, 1.0]
    assert np.all(b.M[:, 1] < 0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"radius": -0.1}, "radius"),
        ({"mu": np.nan}, "mu"),
        ({"length": 1.0}, "length"),
        ({"controls": [0.2, 0.1]}, "controls"),
        ({"mode": "twist"}, "mode"),
    ],
)
def test_bad_input_names_the_field(kwargs, field):
    args = {"mode": "rotation", "radius": 0.1, "mu": 0.1, "length": 3.0, "controls": [0.1]}
    args.update(kwargs)
    with pytest.raises(TactileInputError, match=field):
        solve_batch(**args)


def test_steep_branch_is_refined_not_flagged():
    """A large obstacle pinches the whisker near its base: steep, but no fold."""
    controls = np.linspace(0.02, 1.0, 50)
    b = solve_batch("translation", 0.995, 0.3, 3.5, controls)
    res = sweep(ContactProblem(MODES["translation"](0.995), 3.5, 0.3), at=controls)
    assert res.detachment.control is None or res.detachment.control > 1.0
    assert b.success.all()
    got = np.array([p.loads.M for p in res.points])
    assert np.allclose(b.M[0], got, rtol=0, atol=1e-9 * np.max(np.abs(got)))
