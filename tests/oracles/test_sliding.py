"""The batched sliding solver of profiled whiskers and its log-radius integrator, against
the closed-form batch (uniform whisker), collocation, and the reference shooting path."""

import dataclasses
import math

import numpy as np
import pytest

from tactile.estimation.lookup import trace_from_rest
from tactile.mechanics import collocation, conical
from tactile.mechanics.batch import solve_batch
from tactile.mechanics.drive import OFFSETS
from tactile.mechanics.profile import Profile
from tactile.mechanics.reference import solve_tangent_contact


def _assert_close(got, want, tol):
    """``|got - want| <= tol (1 + |want|)`` everywhere (a mixed absolute/relative bound)."""
    err = np.max(np.abs(got - want) / (1.0 + np.abs(want)))
    assert err <= tol, f"error {err:.2e} > {tol:.0e}"


@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_uniform_profile_reproduces_the_closed_form_batch(mode):
    rng = np.random.default_rng(3)
    n = 60
    d, m, mu = rng.uniform(0.1, 0.95, n), rng.uniform(0.0, 1.0, n), rng.uniform(0.0, 1.0, n)
    controls = np.linspace(0.0, 2.0, 21)
    res = trace_from_rest(mode, Profile.conical(1.0), d, m, mu, controls)
    ref = solve_batch(mode, m, mu, 1.0 / d, controls)
    np.testing.assert_array_equal(res.status, ref.status)
    assert np.count_nonzero(ref.status == 2)  # pull-offs (and, in rotation, slip-offs)
    assert mode == "translation" or np.count_nonzero(ref.status == 1)
    th = controls[None, :] if mode == "rotation" else np.zeros((1, len(controls)))
    fx = np.cos(th) * ref.Fx + np.sin(th) * ref.Fy  # world -> base frame
    fy = -np.sin(th) * ref.Fx + np.cos(th) * ref.Fy
    d2 = d[:, None]
    for mine, theirs in ((res.Fx * d2**2, fx), (res.Fy * d2**2, fy), (res.M * d2, ref.M),
                         (res.contact_arc_length / d2, ref.contact_arc_length)):  # fmt: skip
        ok = ref.status == 0
        _assert_close(mine[ok], theirs[ok], 1e-9)


#: A general EI(s): 33 samples falling 400-fold along the whisker, not a polynomial.
SAMPLED_EI = tuple(np.exp(-6.0 * np.linspace(0.0, 1.0, 33) ** 1.5))


@pytest.mark.parametrize(
    "profile",
    [
        Profile.conical(15.0),
        Profile.conical(math.inf),
        Profile.conical(5.0, 3.0),
        Profile.conical(1.0, -2.0),
        Profile.conical(5.0, (3.0, 1.0, 2.0, -1.0)),
        Profile.conical(1.0, (-2.0, 0.5, 1.5)),
        Profile.tabulated(SAMPLED_EI),
        Profile.tabulated(SAMPLED_EI, (2.0, -1.0, 0.5)),
    ],
    ids=lambda p: p.label,
)
def test_log_radius_integration_matches_collocation(profile):
    """The fixed-step integrator (the taper's log-radius, or ``s`` for a sampled
    stiffness) against collocation of the same profile, to 1e-9 on loaded segments."""
    rng = np.random.default_rng(4)
    b = 200
    s_c = rng.uniform(0.05, 0.95, b)
    # Loads of the order a contact at s_c sees: its force scales with the stiffness there.
    n = rng.uniform(0.1, 1.0, b) * profile.ei(s_c) / s_c**2
    th = rng.uniform(0.0, 1.2, b)
    y0 = np.stack([s_c, np.zeros(b), th, np.zeros(b)])
    g = np.stack([n * np.sin(th), -n * np.cos(th)])
    want = collocation.integrate(y0, s_c, -s_c, g, dataclasses.replace(profile, cone=None))
    got = conical.integrate(y0, s_c, np.zeros(b), g, *profile.cone)
    assert np.all(np.isfinite(want))
    _assert_close(got, want, 1e-9)


@pytest.mark.parametrize(("ratio", "mode"), [(15.0, "rotation"), (math.inf, "translation")])
def test_tapered_states_match_the_reference_shooting(ratio, mode):
    profile = Profile.conical(ratio)
    d, m, mu = np.array([0.3, 0.7]), np.array([0.2, 0.05]), np.array([0.3, 0.0])
    controls = np.array([0.0, 0.1, 0.2])
    res = trace_from_rest(mode, profile, d, m, mu, controls)
    assert np.all(res.status == 0)
    ei, _ = profile.scalar()
    for i in range(2):
        (dx, dy), _ = OFFSETS[mode](0.2, m[i])
        centre = (d[i] * (1 + dx), d[i] * (m[i] + dy))
        guess = (res.M[i, -1], res.Fx[i, -1], res.Fy[i, -1], res.contact_arc_length[i, -1])
        ref = solve_tangent_contact((0.0, 0.0, 0.0), centre, m[i] * d[i], 1.0, guess,
                                    mu_eff=float(mu[i]), stiffness=ei, rtol=1e-12)  # fmt: skip
        assert ref.success, ref.message
        assert res.M[i, -1] == pytest.approx(ref.M, rel=1e-9)
        assert res.Fx[i, -1] == pytest.approx(ref.Fx, rel=1e-9, abs=1e-12)
        assert res.Fy[i, -1] == pytest.approx(ref.Fy, rel=1e-9)
        assert res.contact_arc_length[i, -1] == pytest.approx(ref.contact_arc_length, rel=1e-9)


def test_a_steep_taper_slips_off_sooner_and_is_flagged_past_its_fold():
    """Past slip-off the states are flagged (status 1), never returned; the rat-like
    taper slips off before the uniform whisker does (Hires et al.)."""
    d, m, mu = np.array([0.8]), np.array([0.1]), np.array([0.2])
    controls = np.linspace(0.0, 2.0, 41)
    tapered = trace_from_rest("rotation", Profile.conical(15.0), d, m, mu, controls)
    uniform = trace_from_rest("rotation", Profile.conical(1.0), d, m, mu, controls)
    last = [int(np.flatnonzero(r.status[0] == 0)[-1]) for r in (tapered, uniform)]
    assert tapered.status[0, -1] == 1 and last[0] < last[1]
    assert np.all(np.isnan(tapered.M[0, last[0] + 1 :]))


@pytest.mark.parametrize(
    ("mode", "curvature", "d", "m", "mu"),
    [("rotation", 1.0, 0.75, 0.917, -0.833),  # the concave side, sliding toward the base
     ("translation", 1.0, 0.8, 0.667, -0.5),
     ("rotation", -1.0, 0.95, 1.0, 0.5),  # the convex side
     ("rotation", 0.0, 0.9, 0.833, 0.5)],  # the straight rat taper
)  # fmt: skip
def test_a_large_disk_near_the_tip_holds_a_tables_first_step(mode, curvature, d, m, mu):
    """A table's first step from the unloaded onset (0.04 of control, the standard grid's)
    on the rat presets, where a large disk near the tip loads its contact fast: it
    converges, as the same branch traced in steps of 0.002 does, to the same state (1e-9).
    With one halving of that step these whole lines were NaN, read as no contact
    (docs/mechanics.md, "Newton and continuation")."""
    profile = Profile.conical(15.0, curvature)
    args = np.array([d]), np.array([m]), np.array([mu])
    coarse = trace_from_rest(mode, profile, *args, np.array([0.0, 0.04]), fixed=True)
    fine = trace_from_rest(mode, profile, *args, np.linspace(0.0, 0.04, 21), fixed=True)
    assert np.all(fine.status == 0) and np.all(coarse.status == 0)
    for name in ("Fx", "Fy", "M", "contact_arc_length"):
        _assert_close(getattr(coarse, name)[0, -1], getattr(fine, name)[0, -1], 1e-9)
