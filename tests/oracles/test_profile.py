"""Tapered and curved whiskers through the multi-contact solver: analytic cone limits,
the reference shooting path, exact recovery of the uniform case, equilibrium."""

import math

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.mechanics import collocation
from tactile.mechanics import multicontact as mc
from tactile.mechanics.profile import Profile
from tactile.mechanics.reference import integrate_whisker, solve_tangent_contact


def _rotate(profile, disks, angles):
    state = mc.free_state((0.0, 0.0, 0.0), profile)
    for th in angles:
        res = mc.advance(state, (0.0, 0.0, float(th)), disks)
        assert res.success, res.message
        state = res.state
    return state


@pytest.mark.parametrize("d", [0.3, 0.6])
def test_cone_small_deflection_tip_relations(d):
    """I = I0 (1 - s/L_w)^4 with a small post at arc length d (L_w = 1):
    delta = F L_w d^3 / (3 EI0 (L_w - d)) and dM0/dtheta0 = 3 EI0 (L_w - d) / (L_w d)."""
    radius, theta = 1e-3, 1e-6
    state = _rotate(Profile.conical(math.inf), {0: mc.Disk((d, radius), radius, 0.0)}, [theta])
    (c,) = state.contacts
    s = c.arc_length
    assert s == pytest.approx(d, abs=1e-5)
    assert -state.moment / theta == pytest.approx(3 * (1 - s) / s, rel=1e-5)
    force = math.hypot(*c.force)
    assert theta * s == pytest.approx(force * s**3 / (3 * (1 - s)), rel=1e-5)


def test_tapered_curved_contact_matches_the_reference_shooting():
    profile = Profile.conical(5.0, rest_curvature=0.3)
    disks = {0: mc.Disk((0.5, 0.08), 0.05, 0.0)}
    state = _rotate(profile, disks, np.linspace(0.0, 0.3, 7)[1:])
    (c,) = state.contacts
    ei, k0 = profile.scalar()
    ref = solve_tangent_contact(state.base, disks[0].centre, 0.05, 1.0,
                                (state.moment, *c.force, c.arc_length), side=c.side,
                                stiffness=ei, rest_curvature=k0)  # fmt: skip
    assert ref.success
    assert c.arc_length == pytest.approx(ref.contact_arc_length, rel=1e-9)
    assert c.normal_force == pytest.approx(ref.normal_force, rel=1e-9)
    assert state.moment == pytest.approx(ref.M, rel=1e-9)


def test_taper_ratio_one_and_zero_curvature_are_exactly_the_uniform_whisker():
    assert Profile.conical(1.0).uniform and Profile.conical(1.0, 0.0) == Profile.conical(1.0)
    disks = {0: mc.Disk((0.4, 0.03), 0.02, 0.2)}
    angles = [0.05, 0.1]
    a = _rotate(Profile.conical(1.0), disks, angles)
    b = _rotate(Profile(), disks, angles)
    assert a.moment == b.moment and a.contacts[0].force == b.contacts[0].force


def test_tapered_two_contact_state_is_an_equilibrium():
    profile = Profile.conical(8.0)
    disks = {0: mc.Disk((0.3, 0.04), 0.02, 0.2), 1: mc.Disk((0.8, -0.06), 0.02, 0.4)}
    state = _rotate(profile, disks, np.linspace(0.0, 0.5, 26)[1:])
    assert [c.disk for c in state.contacts] == [0, 1]
    ei, _ = profile.scalar()
    force, pose, moment, done = np.array(state.force), state.base, state.moment, 0.0
    for c in state.contacts:
        # integrate_whisker's profile is in the whisker's own arc length: shift it
        end = integrate_whisker(pose, moment, tuple(force), c.arc_length - done,
                                stiffness=lambda s, a=done: ei(s + a))  # fmt: skip
        assert np.hypot(end[0] - c.point[0], end[1] - c.point[1]) <= 1e-9
        pose, moment, force, done = tuple(end[:3]), end[3], force - c.force, c.arc_length
    assert abs(moment) <= 1e-9


def test_frictionless_work_equals_strain_energy_for_a_tapered_curved_whisker():
    """W = U without friction: the work of the base moment over the rotation equals the
    strain energy int m^2 / (2 EI) ds of the final state."""
    from scipy.integrate import simpson

    profile = Profile.conical(4.0, rest_curvature=0.2)
    rest = mc.free_state((0.0, 0.0, 0.0), profile)
    x, y, th, _ = mc.shape_at(rest, np.array([0.55]))[0]
    radius = 0.04  # a post touching the rest shape at s = 0.55, on its left
    disks = {0: mc.Disk((x - radius * math.sin(th), y + radius * math.cos(th)), radius, 0.0)}
    angles = np.linspace(0.0, 0.2, 41)
    state, moments = rest, [0.0]
    for a in angles[1:]:
        res = mc.advance(state, (0.0, 0.0, float(a)), disks)
        assert res.success, res.message
        state = res.state
        moments.append(-state.moment)  # the actuator's moment on the whisker
    work = simpson(moments, x=angles)
    s = np.linspace(0.0, 1.0, 2001)
    energy = simpson(mc.shape_at(state, s)[:, 3] ** 2 / (2 * profile.ei(s)), x=s)
    # 6e-11 measured: both quadratures are of smooth integrands (the moment starts at 0 at
    # the first touch, and the shape's integrand is smooth along the whisker).
    assert work == pytest.approx(energy, rel=1e-9)


def test_bad_profiles_are_named_errors():
    with pytest.raises(TactileInputError, match="taper ratio"):
        Profile.conical(0.5)
    with pytest.raises(TactileInputError, match="s: must cover"):
        Profile.samples([0.0, 0.5], stiffness=[1.0, 0.5])
    with pytest.raises(TactileInputError, match="stiffness: must be > 0"):
        Profile.samples([0.0, 1.0], stiffness=[1.0, 0.0])


def test_parabola_rest_shape_is_y_equals_a_x_squared():
    a = 0.4
    state = mc.free_state((0.0, 0.0, 0.0), Profile.parabola(a))
    xy = state.shape(101)
    assert np.max(np.abs(xy[:, 1] - a * xy[:, 0] ** 2)) <= 1e-5


COLLOCATION_PROFILES = [Profile.conical(15.0), Profile.conical(5.0, rest_curvature=2.0),
                        Profile.conical(1.0, rest_curvature=-3.0)]  # fmt: skip
# (start arc length, length, force, base angle, base moment): moderate to strong loads
SEGMENTS = [(0.0, 0.6, (0.3, -2.0), 0.2, 0.5), (0.25, 0.5, (-4.0, 12.0), -0.4, -1.5),
            (0.3, 0.5, (-1.0, 1.0), 0.5, 0.3)]  # fmt: skip


@pytest.mark.parametrize("profile", COLLOCATION_PROFILES, ids=lambda p: p.label)
@pytest.mark.parametrize("segment", SEGMENTS)
def test_collocation_matches_the_reference_integrator(profile, segment):
    """End states (what Newton sees) and states inside the segment (shapes) of a loaded
    segment starting anywhere on a tapered or curved whisker, against reference.py."""
    start, length, force, theta, moment = segment
    ei, k0 = profile.scalar()
    shifted = {"stiffness": None if ei is None else (lambda s: ei(s + start)),
               "rest_curvature": None if k0 is None else (lambda s: k0(s + start))}  # fmt: skip
    ref = integrate_whisker((0.1, -0.2, theta), moment, force, length, rtol=1e-13,
                            n_points=9, **shifted)[1:5]  # fmt: skip
    y0 = np.array([[0.1], [-0.2], [theta], [moment]])
    args = (y0, np.array([start]), np.array([length]), np.array(force)[:, None], profile)
    end = collocation.integrate(*args)[:, 0]
    dense = collocation.integrate(*args, sigma=np.linspace(0.0, 1.0, 9))[:, 0, :]
    scale = np.array([1.0, 1.0, 1.0, max(1.0, np.max(np.abs(ref[3])))])[:, None]
    assert np.max(np.abs(end - ref[:, -1]) / scale[:, 0]) <= 1e-10
    assert np.max(np.abs(dense - ref) / scale) <= 1e-10


def test_collocation_jacobian_is_the_derivative_of_its_residual():
    """The exact Newton Jacobian of the collocation equations against central differences."""
    profile, rule = Profile.conical(15.0, rest_curvature=1.0), collocation._rule(16)
    start = np.array([[0.0, 0.1], [0.0, 0.0], [0.3, -0.2], [0.5, -1.0]])
    length, g = np.array([0.5, 0.7]), np.array([[3.0, -1.0], [-8.0, 5.0]])
    s = np.array([0.2, 0.1])[:, None] + length[:, None] * rule.nodes
    curvature, flexibility = profile.kappa0(s), 1.0 / profile.ei(s)
    coupling = collocation._coupling(length, flexibility, rule)

    def system(theta):
        rates = collocation._rates(theta, g, start, length, curvature, flexibility, rule)
        return collocation._system(theta, rates, start, length, g, coupling, rule)

    theta = np.random.default_rng(7).uniform(-1.0, 1.0, s.shape)
    _, jac = system(theta)
    h = 1e-6
    for col in range(s.shape[1]):
        step = np.zeros_like(theta)
        step[:, col] = h
        diff = (system(theta + step)[0] - system(theta - step)[0]) / (2 * h)
        assert np.max(np.abs(diff - jac[:, :, col])) <= 1e-7 * np.max(np.abs(jac))
