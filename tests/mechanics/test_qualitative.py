"""Qualitative behaviour of the fast path: detachment types, stick and reverse slip, blocking.

Nondimensional (``EI = 1``, ``L = 1``); disk centre ``(1, m)``, radius ``m``, on the
whisker's left. Controls: ``d`` (translation, ``L``) or ``theta0`` (rotation, rad).
"""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np
import pytest

from tactile.mechanics.drive import Rotation, Translation
from tactile.mechanics.quasistatic import ContactProblem, sweep

# -- detachment types ------------------------------------------------------------------


@pytest.mark.parametrize("m", [0.1, 0.5])
@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_translation_pulls_off(m, mu):
    res = sweep(ContactProblem(Translation(m), 3.0, mu))
    assert res.success, res.message
    det = res.detachment
    assert det.kind == "pull-off", det
    assert det.contact_arc_length == pytest.approx(3.0, abs=1e-9)
    assert det.control > 0


@pytest.mark.parametrize("m", [0.1, 0.5])
@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_rotation_slips_off(m, mu):
    res = sweep(ContactProblem(Rotation(m), 3.0, mu))
    assert res.success, res.message
    det = res.detachment
    assert det.kind == "slip-off", det
    assert 1.0 < det.contact_arc_length < 3.0
    assert det.control > 0


@cache
def _rotation_kind(length: float, m: float, mu: float) -> str:
    res = sweep(ContactProblem(Rotation(m), length, mu))
    assert res.success, res.message
    return res.detachment.kind


@cache
def _transition_length(m: float, mu: float, tol: float = 1e-3) -> float:
    """Smallest ``L_w`` (units of ``L``) at which rotation slips off instead of pulling off."""
    lo, hi = 1.05, 4.0
    assert _rotation_kind(lo, m, mu) == "pull-off"
    assert _rotation_kind(hi, m, mu) == "slip-off"
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        kind = _rotation_kind(mid, m, mu)
        assert kind in ("pull-off", "slip-off"), (mid, kind)
        if kind == "slip-off":
            hi = mid
        else:
            lo = mid
    return hi


@pytest.mark.parametrize("m", [0.1, 0.5])
@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_rotation_transition_length_in_range(m, mu):
    length = _transition_length(m, mu)
    assert 1.0 <= length <= 2.5, length


@pytest.mark.parametrize("m", [0.1, 0.5])
def test_rotation_transition_length_grows_with_friction(m):
    without, with_friction = _transition_length(m, 0.0), _transition_length(m, 0.2)
    assert with_friction > without + 2e-3, (without, with_friction)


# -- stick and reverse slip ------------------------------------------------------------

UP_DOWN = [0.3, 0.6, 0.9, 0.6, 0.3]


def _reversing(mu: float) -> ContactProblem:
    return ContactProblem(Rotation(0.1, reverse_at=1.0), 3.0, mu)


def test_reversal_phases_slide_stick_slide():
    res = sweep(_reversing(0.2))
    assert res.success, res.message
    runs = [k for k, _ in itertools.groupby(p.phase for p in res.points)]
    assert runs == ["slide", "stick", "slide"]
    events = [p.event for p in res.points if p.event]
    assert "stick" in events and "slide-" in events, events


def test_friction_reverses_only_while_sticking():
    res = sweep(_reversing(0.2))
    assert res.success, res.message
    pts = res.points
    phases = [p.phase for p in pts]
    friction = np.array([p.loads.friction_force for p in pts])
    normal = np.array([p.loads.normal_force for p in pts])
    first_stick = phases.index("stick")
    last_stick = len(phases) - 1 - phases[::-1].index("stick")
    loaded = normal > 1e-9  # the onset row and the final release carry no load
    # outward slide before the stick interval (T = +mu N > 0), inward after it (T < 0)
    assert np.all(friction[1:first_stick][loaded[1:first_stick]] > 0)
    assert np.all(friction[last_stick + 1 :][loaded[last_stick + 1 :]] < 0)
    # the sign change happens inside the stick interval
    stick = friction[first_stick : last_stick + 1]
    assert stick.max() > 0 and stick.min() < 0
    # never directly from one slide state to another with the opposite sign
    for i in range(1, len(pts)):
        if phases[i - 1] == phases[i] == "slide" and loaded[i - 1] and loaded[i]:
            assert friction[i - 1] * friction[i] > 0, (i, friction[i - 1], friction[i])
    # during stick |T| stays inside the friction cone
    n_stick = normal[first_stick : last_stick + 1]
    assert np.all(np.abs(stick) <= 0.2 * n_stick + 1e-9)


def test_reversal_with_friction_is_hysteretic():
    res = sweep(_reversing(0.2), at=UP_DOWN)
    assert res.success, res.message
    controls = [p.control for p in res.points]
    assert controls == pytest.approx(UP_DOWN, abs=1e-12)
    moment = [p.loads.M for p in res.points]
    for up, down in ((0, 4), (1, 3)):
        assert abs(moment[up] - moment[down]) > 1e-3, (UP_DOWN[up], moment[up], moment[down])
    assert res.dissipated[-1] > res.dissipated[2] > 0


def test_reversal_without_friction_is_reversible():
    res = sweep(_reversing(0.0), at=UP_DOWN)
    assert res.success, res.message
    assert all(p.phase != "stick" for p in res.points)
    full = sweep(_reversing(0.0))
    assert full.success, full.message
    assert {p.phase for p in full.points} == {"slide"}
    controls = [p.control for p in res.points]
    assert controls == pytest.approx(UP_DOWN, abs=1e-12)
    moment = [p.loads.M for p in res.points]
    for up, down in ((0, 4), (1, 3)):
        assert moment[up] == pytest.approx(moment[down], rel=0, abs=1e-8)
    assert moment[2] < moment[1] < moment[0] < 0


# -- blocked motion --------------------------------------------------------------------


def test_large_disk_blocks_translation():
    # disk centre (1, 2), radius 2: it reaches the base at d = 2 - sqrt(3) ~ 0.268
    res = sweep(ContactProblem(Translation(2.0), 3.0, 0.0))
    assert res.success, res.message
    assert res.status == 1
    det = res.detachment
    assert det.kind == "blocked", det
    assert det.message
    assert 0.0 < det.control <= 2.0 - 3.0**0.5 + 1e-9


def test_a_tapered_whisker_slips_off_where_a_uniform_one_pulls_off():
    """Hires et al. (eLife 2013): taper changes how a contact ends. Turned into a post
    first touched at 0.75 L_w, the uniform whisker's contact slides off its tip (pull-off)
    near 1.73 rad, the rat-like cone's (base/tip radius 15) branch folds (slip-off)
    at less than half that angle."""
    from tactile.mechanics.profile import Profile
    from tactile.reproduce.taper import detach

    uniform = detach(Profile(), 0.75)
    cone = detach(Profile.conical(15.0), 0.75)
    assert uniform.kind == "pull-off" and cone.kind == "slip-off"
    assert cone.angle < 0.5 * uniform.angle
