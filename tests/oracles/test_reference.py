"""Tests of the independent shooting reference solver (``tactile.mechanics.reference``).

These hold the oracle itself to classical results (Bisshopp--Drucker), to small-deflection
beam theory, to energy and moment balance, and to the paper's detachment types, so that
the fast path can later be held to it. Everything is nondimensional (``EI = 1``, ``L = 1``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.mechanics import reference as ref
from tactile.mechanics.reference import (
    cantilever_tip_load,
    integrate_whisker,
    reference_branch,
    reference_fold,
    reference_pulloff,
    reference_state,
    reference_work,
    solve_tangent_contact,
    solve_tip_contact,
)
from tests.oracles.golden import BISSHOPP_DRUCKER

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow


@pytest.mark.parametrize(("alpha", "slope_deg", "x_tip", "y_tip"), BISSHOPP_DRUCKER)
def test_bisshopp_drucker_table(alpha, slope_deg, x_tip, y_tip):
    slope, x, y = cantilever_tip_load(alpha)
    assert slope == pytest.approx(slope_deg, abs=1e-4)
    assert x == pytest.approx(x_tip, abs=1e-5)
    assert y == pytest.approx(y_tip, abs=1e-5)


def test_cantilever_small_load_is_linear_theory():
    # y_tip = alpha / 3, slope = alpha / 2 for alpha -> 0
    alpha = 1e-4
    slope, x, y = cantilever_tip_load(alpha)
    assert math.radians(slope) == pytest.approx(alpha / 2, rel=1e-6)
    assert y == pytest.approx(alpha / 3, rel=1e-6)
    assert cantilever_tip_load(0.0) == (0.0, 1.0, 0.0)


@pytest.mark.parametrize("mode", ["translation", "rotation"])
@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_small_deflection_limit_point_obstacle(mode, mu):
    # point obstacle at (1, 0): cantilever of length 1 with tip deflection delta, P = 3 delta
    delta = 1e-3
    s = reference_state(mode, 0.0, mu, 3.0, delta)
    assert s.success, s.message
    assert s.M == pytest.approx(-3 * delta, rel=1e-3)
    assert s.Fy == pytest.approx(-3 * delta, rel=1e-3)
    assert s.contact_arc_length == pytest.approx(1.0, abs=1e-5)


@pytest.mark.parametrize("mode", ["translation", "rotation"])
def test_work_equals_strain_energy_without_friction(mode):
    w = reference_work(mode, 0.1, 0.0, 3.0, 0.3)
    assert w.success, w.message
    assert w.work > 0.05
    assert w.work == pytest.approx(w.strain_energy, abs=1e-8)
    assert abs(w.dissipation) < 1e-8


@pytest.mark.parametrize("mode", ["translation", "rotation"])
def test_work_exceeds_strain_energy_with_friction(mode):
    w0 = reference_work(mode, 0.1, 0.0, 3.0, 0.3)
    w = reference_work(mode, 0.1, 0.2, 3.0, 0.3)
    assert w.success, w.message
    assert w.dissipation > 1e-4
    assert w.work > w0.work


@pytest.mark.parametrize("mode", ["translation", "rotation"])
def test_moment_balance_signs_and_friction_law(mode):
    mu = 0.2
    branch = reference_branch(mode, 0.5, mu, 3.0, [0.0, 0.1, 0.4, 0.8])
    assert branch.detachment is None, branch.message
    assert len(branch) == 4
    for s in branch[1:]:
        assert s.success, s.message
        assert s.residual < 1e-10
        assert s.M == pytest.approx(s.moment_arm_check, abs=1e-10)
        assert s.Fy < 0 and s.M < 0 and s.normal_force > 0
        assert s.friction_force == pytest.approx(mu * s.normal_force, abs=1e-10)
        assert s.friction_force > 0
        # tangency: the disk centre is R along the left normal of the contact
        cx = s.contact_point[0] - 0.5 * math.sin(s.contact_angle)
        cy = s.contact_point[1] + 0.5 * math.cos(s.contact_angle)
        assert (cx, cy) == pytest.approx((1.0, 0.5), abs=1e-10)
        assert s.clearance > -1e-9
    # the control increases the load monotonically
    ms = [s.M for s in branch]
    assert all(a > b for a, b in zip(ms[:-1], ms[1:], strict=True))


def test_first_integral_of_the_elastica():
    # m^2 / (2 EI) + F . t(theta) is constant along s and equals T at the contact
    s = reference_state("rotation", 0.1, 0.2, 3.0, 0.7)
    assert s.success, s.message
    th_b = s.base_pose[2]
    lhs = 0.5 * s.M**2 + s.Fx * math.cos(th_b) + s.Fy * math.sin(th_b)
    assert lhs == pytest.approx(s.friction_force, abs=1e-10)


def test_integration_tolerance_convergence():
    s12 = reference_state("translation", 0.1, 0.2, 3.0, 1.0)
    s10 = reference_state("translation", 0.1, 0.2, 3.0, 1.0, rtol=1e-10, guess=s12)
    assert s12.success and s10.success
    for a, b in [
        (s12.M, s10.M),
        (s12.Fx, s10.Fx),
        (s12.Fy, s10.Fy),
        (s12.contact_arc_length, s10.contact_arc_length),
    ]:
        assert a == pytest.approx(b, abs=1e-8)


def test_warm_start_reproduces_cold_start():
    cold = reference_state("rotation", 0.5, 0.2, 3.0, 0.9)
    near = reference_state("rotation", 0.5, 0.2, 3.0, 0.85)
    warm = reference_state("rotation", 0.5, 0.2, 3.0, 0.9, guess=near)
    assert cold.success and warm.success
    assert warm.M == pytest.approx(cold.M, abs=1e-11)
    assert warm.contact_arc_length == pytest.approx(cold.contact_arc_length, abs=1e-11)


def test_uniform_stiffness_scales_the_loads():
    # with the base motion prescribed, the shape is independent of EI and loads scale
    s1 = reference_state("translation", 0.1, 0.2, 3.0, 0.5)
    s2 = reference_state("translation", 0.1, 0.2, 3.0, 0.5, stiffness=lambda s: 2.0)
    assert s1.success and s2.success
    assert s2.M == pytest.approx(2 * s1.M, rel=1e-10)
    assert s2.Fy == pytest.approx(2 * s1.Fy, rel=1e-10)
    assert s2.strain_energy == pytest.approx(2 * s1.strain_energy, rel=1e-9)
    assert s2.contact_arc_length == pytest.approx(s1.contact_arc_length, abs=1e-11)


def test_rest_curvature_gives_a_circular_arc():
    kappa = 0.7
    out = integrate_whisker(
        (0.0, 0.0, 0.0), 0.0, (0.0, 0.0), 2.0, rest_curvature=lambda s: kappa, n_points=9
    )
    s, x, y, th = out[0], out[1], out[2], out[3]
    np.testing.assert_allclose(th, kappa * s, atol=1e-12)
    np.testing.assert_allclose(x, np.sin(kappa * s) / kappa, atol=1e-12)
    np.testing.assert_allclose(y, (1 - np.cos(kappa * s)) / kappa, atol=1e-12)


def test_mirror_symmetry_of_the_disk_side():
    s = reference_state("rotation", 0.5, 0.2, 3.0, 0.6)
    mirrored = solve_tangent_contact(
        (0.0, 0.0, -0.6),
        (1.0, -0.5),
        0.5,
        3.0,
        (-s.M, s.Fx, -s.Fy, s.contact_arc_length + 1e-3),
        side=-1,
        mu_eff=0.2,
    )
    assert mirrored.success, mirrored.message
    assert mirrored.M == pytest.approx(-s.M, abs=1e-10)
    assert mirrored.Fx == pytest.approx(s.Fx, abs=1e-10)
    assert mirrored.Fy == pytest.approx(-s.Fy, abs=1e-10)
    assert mirrored.normal_force == pytest.approx(s.normal_force, abs=1e-10)
    assert mirrored.contact_arc_length == pytest.approx(s.contact_arc_length, abs=1e-10)


@pytest.mark.parametrize(
    ("mode", "detachment", "control_range"),
    [("rotation", "slip-off", (1.5, 2.6)), ("translation", "pull-off", (2.0, 3.5))],
)
@pytest.mark.parametrize("radius", [0.1, 0.5])
@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_rotation_slips_off_and_translation_pulls_off(mode, detachment, control_range, radius, mu):
    f = reference_fold(mode, radius, mu, 3.0)
    assert f.success, f.message
    assert f.detachment == detachment
    assert control_range[0] < f.control < control_range[1]
    s = f.state
    assert s.residual < 1e-10 and s.normal_force > 0
    assert s.M == pytest.approx(s.moment_arm_check, abs=1e-10)
    if f.folds:  # slip-off: a limit point before the tip
        assert f.fold_control == f.control
        assert 1.0 < f.contact_arc_length < 3.0
    else:  # pull-off: the contact reaches the tip
        assert f.fold_control is None
        assert f.contact_arc_length == 3.0
        assert s.contact_arc_length == 3.0


@pytest.mark.extended
def test_fold_is_where_the_control_march_stalls():
    f = reference_fold("rotation", 0.1, 0.0, 3.0)
    b = reference_branch("rotation", 0.1, 0.0, 3.0, [0.5, 1.0, 1.5, 1.9])
    assert b.detachment == "slip-off", b.message
    assert len(b) == 3
    assert b.detachment_control == pytest.approx(f.control, abs=1e-5)
    assert b.detachment_control <= f.control + 1e-11


def test_pulloff_agrees_with_the_control_march_and_tip_contact():
    po = reference_pulloff("translation", 0.1, 0.2, 3.0)
    assert po.success, po.message
    assert po.contact_arc_length == 3.0
    b = reference_branch("translation", 0.1, 0.2, 3.0, [1.0, 2.0, 2.5, 2.6])
    assert b.detachment == "pull-off", b.message
    assert len(b) == 3
    assert b.detachment_control == pytest.approx(po.control, abs=1e-9)
    # at pull-off the tip contact coincides with the tangent contact (alpha = theta_tip)
    tip = solve_tip_contact(
        po.base_pose, (1.0, 0.1), 0.1, 3.0, np.array(po.unknowns) * (1 + 1e-3), mu_eff=0.2
    )
    assert tip.success, tip.message
    assert tip.contact == "tip"
    assert tip.M == pytest.approx(po.M, abs=1e-9)
    assert tip.contact_angle == pytest.approx(po.contact_angle, abs=1e-8)
    assert tip.contact_angle == pytest.approx(tip.whisker_angle, abs=1e-8)


def test_control_zero_is_first_contact():
    s = reference_state("translation", 0.5, 0.2, 3.0, 0.0)
    assert s.success
    assert (s.Fx, s.Fy, s.M) == (0.0, 0.0, 0.0)
    assert s.contact_point == (1.0, 0.0)
    assert s.contact_arc_length == 1.0


def test_non_convergence_is_reported_not_raised():
    # a disk far out of reach: no tangent contact exists
    s = solve_tangent_contact((0.0, 0.0, 0.0), (50.0, 3.0), 1.0, 3.0, (-0.1, 0.0, -0.1, 1.0))
    assert not s.success
    assert isinstance(s.message, str) and s.message
    assert s.residual > 1e-6
    beyond = reference_state("translation", 0.1, 0.0, 3.0, 2.6)  # past pull-off at 2.496
    assert not beyond.success
    assert "pull-off" in beyond.message


@pytest.mark.parametrize(
    ("call", "name", "value"),
    [
        (lambda: reference_state("translation", -0.1, 0.0, 3.0, 0.1), "radius", "-0.1"),
        (lambda: reference_state("translation", 0.1, -0.2, 3.0, 0.1), "mu", "-0.2"),
        (lambda: reference_state("translation", 0.1, 0.0, 0.5, 0.1), "length", "0.5"),
        (lambda: reference_state("translation", 0.1, 0.0, 3.0, -1.0), "control", "-1.0"),
        (lambda: reference_state("sideways", 0.1, 0.0, 3.0, 0.1), "mode", "sideways"),
        (lambda: reference_state("rotation", 0.1, 0.0, 3.0, 0.1, rtol=0.0), "rtol", "0.0"),
        (lambda: reference_branch("rotation", 0.1, 0.0, 3.0, [0.2, 0.1]), "controls", "0.2"),
        (lambda: reference_fold("rotation", float("nan"), 0.0, 3.0), "radius", "nan"),
        (lambda: cantilever_tip_load(-1.0), "alpha", "-1.0"),
        (
            lambda: solve_tangent_contact((0, 0, 0), (1, 0), 0.0, 3.0, (0, 0, 0, 1), side=0),
            "side",
            "0",
        ),
    ],
)
def test_invalid_input_raises_value_error_naming_the_argument(call, name, value):
    with pytest.raises(TactileInputError) as info:
        call()
    assert isinstance(info.value, ValueError)
    assert name in str(info.value) and value in str(info.value)


def test_public_api_is_exported():
    for name in ref.__all__:
        assert hasattr(ref, name), name


def test_stick_law_reproduces_the_slide_state_at_its_slip_coordinate():
    mu = 0.2
    s = reference_state("rotation", 0.5, mu, 3.0, 0.6)
    stuck = solve_tangent_contact(
        s.base_pose,
        (1.0, 0.5),
        0.5,
        3.0,
        np.array(s.unknowns) * (1 + 1e-4),
        law="stick",
        xi_fixed=s.slip_coordinate,
    )
    assert stuck.success, stuck.message
    assert stuck.law == "stick"
    assert stuck.M == pytest.approx(s.M, abs=1e-10)
    assert stuck.friction_force == pytest.approx(mu * stuck.normal_force, abs=1e-10)


@pytest.mark.extended
def test_pulloff_beyond_a_fold_is_never_reported_as_plain_success():
    # rotation, L_w = 3 folds first: any s_c = L_w state lies on the unstable branch
    po = reference_pulloff("rotation", 0.1, 0.0, 3.0)
    assert "unstable" in po.message
    if po.success:
        assert po.contact_arc_length == 3.0
        assert po.control < 1.8070347725
