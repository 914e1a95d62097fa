"""Mirror symmetry: an obstacle on the right is the mirror image of one on the left."""

import numpy as np
import pytest

from tactile.mechanics.drive import PosePath, Rotation
from tactile.mechanics.quasistatic import ContactProblem, shape, sweep
from tactile.mechanics.reference import solve_tangent_contact


def _paths(m):
    th = np.linspace(0.0, 1.5, 4)
    left = PosePath(m, poses=tuple((0.0, 0.0, t) for t in th), center=(1.0, m))
    right = PosePath(m, poses=tuple((0.0, 0.0, -t) for t in th), center=(1.0, -m))
    return left, right


@pytest.mark.parametrize("m", [0.0, 0.3])
def test_right_side_is_the_mirror_of_left(m):
    left, right = _paths(m)
    assert right.mirrored and not left.mirrored
    a = sweep(ContactProblem(left, 3.0, 0.2), at=[0.5, 1.5, 2.5])
    b = sweep(ContactProblem(right, 3.0, 0.2), at=[0.5, 1.5, 2.5])
    assert len(a.points) == len(b.points) == 3
    for p, q in zip(a.points, b.points, strict=True):
        assert q.loads.Fx == pytest.approx(p.loads.Fx, abs=1e-12)
        assert q.loads.Fy == pytest.approx(-p.loads.Fy, abs=1e-12)
        assert q.loads.M == pytest.approx(-p.loads.M, abs=1e-12)
        assert q.loads.normal_force == pytest.approx(p.loads.normal_force, abs=1e-12)
    xy_a = shape(ContactProblem(left, 3.0, 0.2), a.points[1])
    xy_b = shape(ContactProblem(right, 3.0, 0.2), b.points[1])
    assert np.allclose(xy_b, xy_a * [1.0, -1.0], atol=1e-12)


def test_pose_path_rotation_equals_rotation_drive():
    left, _ = _paths(0.3)
    a = sweep(ContactProblem(left, 3.0, 0.2), at=[1.0])  # tau = 1 is theta = 0.5
    b = sweep(ContactProblem(Rotation(0.3), 3.0, 0.2), at=[0.5])
    assert a.points[0].loads.M == pytest.approx(b.points[0].loads.M, rel=1e-12)


def test_right_side_against_the_reference_solver():
    """The reference solves the right-hand obstacle natively (side = -1)."""
    m, mu, theta = 0.3, 0.2, 0.5
    _, right = _paths(m)
    fast = sweep(ContactProblem(right, 3.0, mu), at=[theta / 0.5]).points[0].loads
    ref = solve_tangent_contact(
        (0.0, 0.0, -theta),
        (1.0, -m),
        m,
        3.0,
        guess=(fast.M, fast.Fx, fast.Fy, fast.contact_arc_length),
        side=-1,
        mu_eff=mu,
    )
    assert ref.success
    assert ref.M == pytest.approx(fast.M, abs=1e-9)
    assert ref.Fy == pytest.approx(fast.Fy, abs=1e-9)
