"""The multi-contact solver against the contact core, the reference integrator and the
conditions of equilibrium and complementarity."""

import math

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.mechanics import multicontact as mc
from tactile.mechanics.drive import Rotation
from tactile.mechanics.quasistatic import ContactProblem, sweep
from tactile.mechanics.reference import integrate_whisker

M, LW, MU = 0.1, 3.0, 0.3
PAPER = {0: mc.Disk((1 / LW, M / LW), M / LW, MU)}  # the paper's rotation setup, units of L_w


def _run(disks, angles, start=0.0):
    """Rotate the base through ``angles`` from the free whisker; the states and events."""
    state, states, events = mc.free_state((0.0, 0.0, start)), [], []
    for th in angles:
        res = mc.advance(state, (0.0, 0.0, float(th)), disks)
        assert res.success, res.message
        state = res.state
        states.append(state)
        events.append(res.events)
    return states, events


def _loads_in_core_units(state):
    """Base loads in units of ``L`` (the core's) from units of ``L_w``."""
    return np.array([state.force[0] / LW**2, state.force[1] / LW**2, state.moment / LW])


def test_single_contact_matches_the_contact_core():
    controls = np.arange(1, 11) * 0.03
    core = sweep(ContactProblem(Rotation(M), LW, MU), at=controls)
    states, events = _run(PAPER, controls)
    assert events[0] == ("add 0",)
    for p, state in zip(core.points, states, strict=True):
        ref = np.array([p.loads.Fx, p.loads.Fy, p.loads.M])
        assert np.max(np.abs(_loads_in_core_units(state) - ref)) <= 1e-9 * np.max(np.abs(ref))
        (c,) = state.contacts
        assert c.arc_length * LW == pytest.approx(p.loads.contact_arc_length, rel=1e-9)
        assert c.friction_force == pytest.approx(MU * c.normal_force, rel=1e-9)


def test_reversal_sticks_then_slips_back_as_the_core_does():
    core = sweep(ContactProblem(Rotation(M, reverse_at=0.2), LW, MU))
    stick = [p for p in core.points if p.phase == "stick"]
    back = [p for p in core.points if p.control < 0.17 and p.path > 0.2]
    angles = [0.05, 0.1, 0.15, 0.2, stick[len(stick) // 2].control, back[0].control]
    states, events = _run(PAPER, angles)
    assert "stick 0" in events[4] and states[4].contacts[0].mode == "stick"
    assert states[5].contacts[0].mode == "slide-"
    ref = np.array([back[0].loads.Fx, back[0].loads.Fy, back[0].loads.M])
    # Between frames the motion is linear, so the stick starts at the last frame before the
    # reversal, not exactly at it: agreement to the frame spacing's effect.
    assert np.max(np.abs(_loads_in_core_units(states[5]) - ref)) <= 1e-3 * np.max(np.abs(ref))


TWO = {0: mc.Disk((0.3, 0.04), 0.02, 0.2), 1: mc.Disk((0.8, -0.06), 0.02, 0.4)}


@pytest.fixture(scope="module")
def two_posts():
    angles = np.linspace(0.0, 0.5, 26)[1:]
    states, events = _run(TWO, angles)
    return states, events


def test_two_posts_touch_at_once(two_posts):
    states, events = two_posts
    flat = [e for ev in events for e in ev]
    assert flat.index("add 0") < flat.index("add 1")
    final = states[-1]
    assert [c.disk for c in final.contacts] == [0, 1]
    assert [c.side for c in final.contacts] == [1, -1]  # one post on each side


def test_two_contact_state_is_an_equilibrium_by_the_reference_integrator(two_posts):
    state = two_posts[0][-1]
    force, pose, moment, done = np.array(state.force), state.base, state.base_moment, 0.0
    for c in state.contacts:
        end = integrate_whisker(pose, moment, tuple(force), c.arc_length - done)
        assert np.hypot(end[0] - c.point[0], end[1] - c.point[1]) <= 1e-10
        disk = TWO[c.disk]
        gap = math.hypot(end[0] - disk.centre[0], end[1] - disk.centre[1]) - disk.radius
        assert abs(gap) <= 1e-10
        pose, moment, force, done = tuple(end[:3]), end[3], force - c.force, c.arc_length
    assert abs(moment) <= 1e-9  # no moment at the outermost contact: straight beyond it
    lever = sum(c.point[0] * c.force[1] - c.point[1] * c.force[0] for c in state.contacts)
    assert state.moment == pytest.approx(lever, rel=1e-12)  # moment balance about the base


def test_two_contact_state_is_complementary(two_posts):
    for state in two_posts[0]:
        xy = state.shape(401)
        for c in state.contacts:
            mu = TWO[c.disk].mu
            assert c.normal_force >= 0.0
            assert abs(c.friction_force) <= mu * c.normal_force * (1 + 1e-9) + 1e-12
            if c.mode != "stick":
                assert c.friction_force == pytest.approx(
                    (1 if c.mode == "slide+" else -1) * mu * c.normal_force, rel=1e-9
                )
        for j, disk in TWO.items():
            gap = np.hypot(xy[:, 0] - disk.centre[0], xy[:, 1] - disk.centre[1]) - disk.radius
            assert gap.min() >= -1e-8, f"disk {j} penetrated"


def test_a_first_touch_at_the_tip_is_a_tip_contact_in_equilibrium():
    disks = {0: mc.Disk((1.02, 0.06), 0.05, 0.3)}  # beyond the tip of the straight whisker
    states, events = _run(disks, np.linspace(0.0, 0.12, 13)[1:])
    first = next(i for i, ev in enumerate(events) if "add 0" in ev)
    state = states[-1]
    (c,) = state.contacts
    assert c.kind == "tip" and first > 0
    tip = state.shape(2)[-1]
    assert math.hypot(tip[0] - 1.02, tip[1] - 0.06) == pytest.approx(0.05, abs=1e-10)
    end = integrate_whisker(state.base, state.base_moment, c.force, 1.0)
    assert abs(end[3]) <= 1e-9  # free tip: no moment
    assert abs(c.friction_force) <= 0.3 * c.normal_force * (1 + 1e-9) + 1e-12


def test_release_when_the_base_turns_back():
    states, events = _run(PAPER, [0.05, 0.1, 0.0, -0.05])
    assert states[1].contacts and not states[3].contacts
    assert any(e.startswith("release") for ev in events for e in ev)


def test_missing_disk_is_a_named_error():
    state = _run(PAPER, [0.05])[0][0]
    with pytest.raises(TactileInputError, match="disks"):
        mc.advance(state, (0.0, 0.0, 0.06), {})


def _near_detachment(lw, m, mu, before):
    """The core's sweep, and its state ``before`` rad ahead of detachment as a
    frame-wise state (units of ``L_w``)."""
    core = sweep(ContactProblem(Rotation(m), lw, mu))
    end = core.detachment.control
    p = min(core.points, key=lambda q: abs(q.control - (end - before)))
    contact = mc.Contact(0, "tangent", 1, "slide+", p.loads.contact_arc_length / lw,
                         (p.loads.Fx * lw**2, p.loads.Fy * lw**2))  # fmt: skip
    return core, mc.MultiState((0.0, 0.0, p.control), p.loads.M * lw, (contact,))


@pytest.mark.parametrize(("lw", "kind", "event"), [(3.0, "slip-off", "slip-off 0"),
                                                   (4 / 3, "pull-off", "tip 0"),
                                                   (1 / 0.55, "pull-off", "tip 0")])  # fmt: skip
def test_detachment_is_found_in_the_step_where_the_core_has_it(lw, kind, event):
    """Started from the core's state just before it detaches, the frame-wise solver sees
    the same detachment (slip-off: equilibrium lost; pull-off: the contact reaches the
    tip) in the step that holds the core's detachment control. At ``d = 0.55 L_w`` no tip
    contact holds after pull-off (the whisker springs free at once): the equilibrium is
    lost right at the tip, which is a pull-off, not a slip-off."""
    m, mu = 0.1, 0.2
    core, state = _near_detachment(lw, m, mu, 0.03)
    assert core.detachment.kind == kind
    disks = {0: mc.Disk((1 / lw, m / lw), m / lw, mu)}
    step, angle = 0.02, state.base[2]
    for _ in range(6):
        angle += step
        res = mc.advance(state, (0.0, 0.0, angle), disks)
        assert res.success, res.message
        state = res.state
        if event in res.events:
            break
    assert event in res.events and angle - step < core.detachment.control <= angle
