"""Limits and balance laws of the fast path (``tactile.mechanics.quasistatic``).

Small-deflection beam theory, the energy balance ``W = U + U_f`` (with ``U_f = 0`` without
friction and ``U_f = int mu N |d xi|`` with it), and the moment balance of every state.
Nondimensional throughout (``EI = 1``, ``L = 1``); disk centre ``(1, m)``, radius ``m``.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from tactile.mechanics.continuation import Options
from tactile.mechanics.drive import Rotation, Translation
from tactile.mechanics.quasistatic import ContactProblem, SweepResult, sweep

DRIVES = {"translation": Translation, "rotation": Rotation}
MODES = tuple(DRIVES)
RADII = (0.0, 0.1, 0.5)

#: A finer continuation than the default, for quadratures over the history.
FINE = Options(step_max=0.01, turn=0.01)


@cache
def _full_sweep(mode: str, m: float, mu: float, length: float = 3.0) -> SweepResult:
    """Monotonic sweep to detachment (cached: several tests read the same history)."""
    return sweep(ContactProblem(DRIVES[mode](m), length, mu))


@cache
def _fine_sweep(mode: str, m: float, mu: float, length: float = 3.0) -> SweepResult:
    return sweep(ContactProblem(DRIVES[mode](m), length, mu), options=FINE)


def _single(mode: str, control: float, m: float = 0.0, mu: float = 0.0):
    res = sweep(ContactProblem(DRIVES[mode](m), 3.0, mu), at=[control])
    assert res.success, res.message
    assert len(res.points) == 1
    return res.points[0]


# -- small deflection ------------------------------------------------------------------


@pytest.mark.parametrize("mode", MODES)
def test_small_deflection_point_obstacle(mode):
    # point obstacle at (1, 0): a cantilever of length 1 with tip deflection lam (translation
    # d, or theta0 * 1 for rotation), so P = 3 lam and M = -P * 1
    lam = 1e-4
    point = _single(mode, lam)
    assert point.loads.M / (-3.0 * lam) == pytest.approx(1.0, abs=1e-3)
    assert point.loads.Fy / (-3.0 * lam) == pytest.approx(1.0, abs=1e-3)
    assert point.loads.contact_arc_length == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("mode", MODES)
def test_tiny_loads_keep_relative_accuracy(mode):
    # linear theory is exact to O(lam^2) here, so any departure from 3 lam scaling at these
    # loads is cancellation in the solver
    ratios = []
    for lam in (1e-9, 1e-7):
        point = _single(mode, lam)
        assert point.control == lam
        ratio = point.loads.M / (-3.0 * lam)
        assert ratio == pytest.approx(1.0, abs=1e-6), (lam, ratio)
        assert point.loads.Fy / (-3.0 * lam) == pytest.approx(1.0, abs=1e-6)
        assert point.loads.normal_force / (3.0 * lam) == pytest.approx(1.0, abs=1e-6)
        ratios.append(ratio)
    assert ratios[0] == pytest.approx(ratios[1], abs=1e-6)


# -- energy balance --------------------------------------------------------------------


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("m", RADII)
def test_frictionless_work_equals_strain_energy(mode, m):
    res = _full_sweep(mode, m, 0.0)
    assert res.success, res.message
    assert res.detachment.kind in ("pull-off", "slip-off"), res.detachment
    assert len(res.points) > 20
    gap = np.abs(res.work - res.strain_energy)
    i = int(np.argmax(gap))
    assert gap[i] <= 1e-6, (
        f"|W - U| = {gap[i]:.3e} at control {res.points[i].control!r} "
        f"(W = {res.work[i]!r}, U = {res.strain_energy[i]!r})"
    )
    assert float(np.max(res.work)) > 0.1  # the check is not vacuous


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("m", RADII)
def test_friction_dissipation_nonnegative_and_growing(mode, m):
    res = _full_sweep(mode, m, 0.2)
    assert res.success, res.message
    uf = res.dissipated
    assert np.allclose(uf, res.work - res.strain_energy, rtol=0, atol=1e-15)
    assert float(np.min(uf)) >= -1e-9, f"min U_f = {float(np.min(uf))!r}"
    steps = np.diff(uf)
    k = int(np.argmin(steps))
    assert steps[k] >= -1e-9, f"U_f decreases by {-steps[k]:.3e} after point {k}"
    assert uf[-1] > 0.1  # friction really dissipates


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("m", RADII)
def test_dissipation_is_friction_times_slip(mode, m):
    mu = 0.2
    res = _fine_sweep(mode, m, mu)
    assert res.success, res.message
    assert len(res.points) > 300
    normal = np.array([p.loads.normal_force for p in res.points])
    xi = np.array([p.loads.slip_coordinate for p in res.points])
    friction = np.array([p.loads.friction_force for p in res.points])
    # monotonic sweep: the contact slides outward with T = mu N throughout
    assert np.max(np.abs(friction - mu * normal)) <= 1e-9
    assert np.min(np.diff(xi)) >= -1e-12
    slip_work = np.concatenate(
        [[0.0], np.cumsum(0.5 * mu * (normal[1:] + normal[:-1]) * np.abs(np.diff(xi)))]
    )
    uf = res.dissipated
    scale = float(np.max(uf))
    err = float(np.max(np.abs(slip_work - uf))) / scale
    assert err <= 1e-4, f"W - U vs int mu N |d xi|: relative error {err:.3e}"


# -- moment balance and admissibility --------------------------------------------------

ALL_SWEEPS = [(mode, m, mu) for mode in MODES for m in RADII for mu in (0.0, 0.2)]


@pytest.mark.parametrize(("mode", "m", "mu"), ALL_SWEEPS)
def test_moment_balance_at_every_state(mode, m, mu):
    res = _full_sweep(mode, m, mu)
    assert res.success, res.message
    worst = 0.0
    for p in res.points:
        ld = p.loads
        cross = ld.chord[0] * ld.Fy - ld.chord[1] * ld.Fx
        worst = max(worst, abs(ld.M - cross))
    assert worst <= 1e-10, f"max |M - chord x F| = {worst:.3e}"


@pytest.mark.parametrize(("mode", "m", "mu"), ALL_SWEEPS)
def test_success_means_states_satisfy_the_contact_conditions(mode, m, mu):
    # Recheck every reported state from its loads alone: the contact point lies on the disk,
    # a tangent contact is tangent, the normal force pushes and friction obeys Coulomb.
    for res in (_full_sweep(mode, m, mu), _fine_sweep(mode, m, mu)):
        assert res.success, res.message
        assert res.status == 0
        drive = DRIVES[mode](m)
        centre = np.array([1.0, m])
        worst = 0.0
        for p in res.points[1:]:  # skip the unloaded onset row
            ld = p.loads
            pose, _ = drive.base_pose(p.path)
            contact = np.array([pose[0] + ld.chord[0], pose[1] + ld.chord[1]])
            worst = max(worst, abs(math.hypot(*(contact - centre)) - m))
            if p.phase != "tip":
                th = ld.contact_angle
                nu = np.array([-math.sin(th), math.cos(th)])
                worst = max(worst, float(np.max(np.abs(contact + m * nu - centre))))
            assert ld.normal_force >= -1e-9, (p.control, ld.normal_force)
            assert abs(ld.friction_force) <= mu * ld.normal_force + 1e-9, p
        assert worst <= 1e-9, f"max contact residual {worst:.3e}"
