"""Physical identities of the contact core as hypothesis properties.

Strategies come from tests/strategies.py (one file). The box is narrowed here where a
property needs it (whisker lengths up to 6 L keep each sweep fast); the stress suite
covers the whole box.
"""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tactile.mechanics.drive import MODES, PosePath
from tactile.mechanics.quasistatic import ContactProblem, sweep
from tactile.units import contact_history
from tactile.whisker import Whisker
from tests.strategies import (
    contact_distances,
    controls,
    frictions,
    modes,
    narrow_lengths,
    narrow_radii,
    stiffnesses,
)

PROPERTY = settings(max_examples=12, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])  # fmt: skip

radii = narrow_radii()
lengths = narrow_lengths()


def _sweep(mode, m, lw, mu, **kw):
    return sweep(ContactProblem(MODES[mode](m), lw, mu), **kw)


@PROPERTY
@given(modes(), radii, lengths, frictions())
def test_moment_balance_at_every_state(mode, m, lw, mu):
    res = _sweep(mode, m, lw, mu)
    for p in res.points:
        ld = p.loads
        arm = ld.chord[0] * ld.Fy - ld.chord[1] * ld.Fx
        assert abs(arm - ld.M) <= 1e-9 * max(1.0, abs(ld.M))


@PROPERTY
@given(modes(), radii, lengths)
def test_work_equals_strain_energy_without_friction(mode, m, lw):
    res = _sweep(mode, m, lw, 0.0)
    if res.success:
        assert np.max(np.abs(res.dissipated)) <= 1e-6 * max(1.0, float(np.max(res.work)))


@PROPERTY
@given(modes(), radii, lengths, st.floats(0.01, 1.0))
def test_dissipation_is_nonnegative_and_grows_with_friction(mode, m, lw, mu):
    res = _sweep(mode, m, lw, mu)
    if res.success:
        d = res.dissipated
        scale = max(1.0, float(np.max(np.abs(res.work))))
        assert np.all(d >= -1e-7 * scale)
        assert np.all(np.diff(d) >= -1e-7 * scale)


@PROPERTY
@given(radii, frictions(), st.floats(0.05, 1.0))
def test_mirror_symmetry_of_the_obstacle_side(m, mu, theta):
    th = np.linspace(0.0, theta, 3)
    left = PosePath(m, poses=tuple((0.0, 0.0, t) for t in th), center=(1.0, m))
    right = PosePath(m, poses=tuple((0.0, 0.0, -t) for t in th), center=(1.0, -m))
    if m == 0.0:
        return  # a point on the whisker has no side until it moves: covered elsewhere
    a = sweep(ContactProblem(left, 3.0, mu), at=[2.0]).points
    b = sweep(ContactProblem(right, 3.0, mu), at=[2.0]).points
    assert len(a) == len(b)
    for p, q in zip(a, b, strict=True):
        assert abs(p.loads.M + q.loads.M) <= 1e-12 * max(1.0, abs(p.loads.M))
        assert abs(p.loads.Fy + q.loads.Fy) <= 1e-12 * max(1.0, abs(p.loads.Fy))


@PROPERTY
@given(modes(), st.floats(0.0, 0.8), frictions(), stiffnesses(), contact_distances())
def test_si_and_nondimensional_runs_scale(mode, m, mu, ei, dist):
    nd = _sweep(mode, m, 3.0, mu, at=[0.3])
    at_si = [0.3 * dist] if mode == "translation" else [0.3]
    si = contact_history(mode, Whisker(3.0 * dist, ei), contact_distance=dist,
                         obstacle_radius=m * dist, mu=mu, at=at_si)  # fmt: skip
    p = nd.points[0].loads
    assert np.isclose(si.M[0], p.M * ei / dist, rtol=1e-10, atol=0)
    assert np.isclose(si.Fy[0], p.Fy * ei / dist**2, rtol=1e-10, atol=0)


@PROPERTY
@given(modes(), controls(1e-4))
def test_small_deflection_limit(mode, c):
    # Point obstacle: M = -3 EI delta / L^2 (translation) or -3 EI theta / L (rotation).
    res = _sweep(mode, 0.0, 3.0, 0.0, at=[c])
    assert abs(res.points[0].loads.M / (-3.0 * c) - 1.0) <= 2.0 * c + 1e-9


@PROPERTY
@given(modes(), radii, frictions())
def test_sweeps_are_continuous_between_events(mode, m, mu):
    res = _sweep(mode, m, 3.0, mu)
    pts = res.points
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        if a.phase != b.phase or b.event is not None:
            continue
        jump = abs(b.loads.M - a.loads.M)
        assert jump <= 0.5 * max(1.0, abs(a.loads.M)), (a.control, b.control)
