"""Regressions found by the reproduction and stress work, kept as named cases."""

import math
import warnings

import numpy as np
import pytest

from tactile.mechanics.contact import Tip
from tactile.mechanics.continuation import solve_small
from tactile.mechanics.drive import PosePath, Rotation, Translation
from tactile.mechanics.quasistatic import ContactProblem, shape, sweep
from tactile.mechanics.reference import reference_tip_state, solve_tangent_contact


def test_singularity_test_ignores_column_units():
    """A load column 1e7 times the others is not singular (long-whisker Jacobians)."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(3, 3))
    a[:, 0] *= 1e7
    b = rng.normal(size=3)
    x = np.array(solve_small(a.tolist(), b.tolist()))
    assert np.allclose(x, np.linalg.solve(a, b), rtol=1e-12, atol=0)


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


# -- found by the stress suite (n = 500): winding, pass-through, tip start, long whiskers ---


def _far_gap(problem, point, n=400):
    """Smallest distance from the loaded whisker to the disk, minus ``R``, sampled densely
    and away from the contact (the last ``min(0.5, s_c / 2)`` of arc length excluded)."""
    m = problem.drive.radius
    s_c = point.loads.contact_arc_length
    xy = shape(problem, point, n)[:n]
    far = np.linspace(0.0, s_c, n) <= s_c - min(0.5, 0.5 * s_c)
    return float(np.min(np.hypot(xy[far, 0] - 1.0, xy[far, 1] - m))) - m


@pytest.mark.parametrize(
    ("m", "length", "mu", "touch"),
    [(0.2, 68.8, 1.06, 1e-4), (0.0, 37.74, 1.149, 5e-3)],
    ids=["disk", "point"],
)
def test_high_friction_rotation_ends_where_the_whisker_meets_the_post_again(m, length, mu, touch):
    """Found by the stress suite: with mu >= 0.92 the sticking contact rolls round the post
    and the rotation ran into the 200 000-step cap (20-60 s) and returned a failure. The
    whisker comes back round to the post within the first turn (near s = 1, where it first
    touched): that is a second contact, which ends the branch with a typed status."""
    problem = ContactProblem(Rotation(m), length, mu)
    res = sweep(problem)
    assert res.success and res.status == 1, res.message
    assert res.detachment.kind == "blocked" and res.message.startswith("wrap:"), res.message
    last = res.points[-1]
    assert last.event == "wrap" and last.control < 2.0 * math.pi
    # Independent of the solver's check: the whisker touches the post at the last state
    # (to the sampling's resolution), and clears it at every state before.
    assert abs(_far_gap(problem, last, n=4000)) < touch
    assert min(_far_gap(problem, p) for p in res.points[1:-1]) > 0.0


def test_no_successful_state_passes_through_the_obstacle():
    """Found by the stress suite (18/500, rotation with mu near 2 past a full turn): this
    configuration reported a successful slip-off while the whisker passed 0.54 L deep
    through the disk away from the contact."""
    problem = ContactProblem(Rotation(4.185235158600019), 335.7113844545133, 1.7769797738230004)
    res = sweep(problem)
    assert res.success and res.points[-1].event == "wrap", res.message
    assert min(_far_gap(problem, p) for p in res.points[1:]) > -1e-6
    assert abs(_far_gap(problem, res.points[-1], n=4000)) < 1e-4


def test_tip_phase_on_a_long_frictional_whisker():
    """Found by the stress suite (11/500): after pull-off the tip phase failed to start
    ("continuation step fell below 1e-11"). Its forward-difference Jacobian in
    ``z = asinh P`` was 10 % off at ``P ~ 4e-4`` on ``L_w = 120``. Now the sweep ends as the
    independent reference says it must: no tip state exists just past pull-off (the tip
    would cut into the disk), so the whisker springs free."""
    res = sweep(ContactProblem(Translation(0.3), 120.0, 1.6))
    assert res.success, res.message
    assert res.detachment.kind == "pull-off" and res.release_control == res.detachment.control
    po = next(p for p in res.points if p.event == "pull-off")
    ld = po.loads
    ref = reference_tip_state(
        "translation", 0.3, 1.6, 120.0, po.control + 1e-3,
        guess=(ld.M, ld.Fx, ld.Fy, ld.contact_angle),
    )  # fmt: skip
    assert not ref.success and "penetrates" in ref.message, ref.message


def test_tip_jacobian_matches_central_differences_on_a_long_whisker():
    """The analytic tip-phase Jacobian against central differences with steps small enough
    for ``P ~ 4e-4`` (the state just past pull-off of the test above)."""
    tip = Tip(1.6, 120.0)
    drive = Translation(0.3)
    x = np.array([4.374438568e-4, -2.5829933382462307, 97.18])
    _, jac = tip.residual(x, drive)
    for j in range(3):
        h = np.zeros(3)
        h[j] = 1e-7 * abs(x[j])
        up, down = (np.array(tip.residual(x + sign * h, drive)[0]) for sign in (1.0, -1.0))
        fd = (up - down) / (2.0 * h[j])
        assert np.allclose(np.array(jac)[:, j], fd, rtol=1e-5), (j, np.array(jac)[:, j], fd)


def test_very_long_whisker_steps_scale_with_the_loaded_length():
    """Found by the stress suite: ``L_w >= 4000`` exhausted the 200 000-step budget
    (steps of 0.03 L over a contact that slides thousands of L). With steps relative to
    the loaded length the sweep reaches pull-off, in the self-similar regime
    (``d / L_w -> 0.711`` without friction), and its states still match the reference."""
    problem = ContactProblem(Translation(0.0), 5000.0, 0.0)
    res = sweep(problem)
    assert res.success and res.detachment.kind == "pull-off", res.message
    assert len(res.points) < 20_000
    assert 0.70 < res.detachment.control / 5000.0 < 0.72
    at = res.detachment.control * np.array([0.1, 0.5, 0.9])
    for p in sweep(problem, at=at).points:
        ld = p.loads
        guess = (ld.M * (1 + 1e-6), ld.Fx, ld.Fy, ld.contact_arc_length * (1 - 1e-6))
        ref = solve_tangent_contact((0.0, p.control, 0.0), (1.0, 0.0), 0.0, 5000.0, guess)
        # Shooting over thousands of L holds the residual to ~1e-12, not always below the
        # reference's own 1e-12 success bound: its residual is what is required here.
        assert ref.residual <= 1e-10, ref.message
        force = math.hypot(ld.Fx, ld.Fy)
        assert abs(ref.Fx - ld.Fx) <= 1e-9 * force and abs(ref.Fy - ld.Fy) <= 1e-9 * force
        assert abs(ref.M - ld.M) <= 1e-9 * abs(ld.M)


def _w_u_gap(res):
    """``max |W - U| / max |W|`` of a frictionless sweep."""
    return float(np.max(np.abs(res.dissipated)) / np.max(np.abs(res.work)))


def test_work_quadrature_holds_w_equal_u_at_high_loads():
    """Found by hypothesis: at m = 0.96875, L_w = 2 the load reaches P ~ 700 and the fixed
    fourth-order work quadrature missed W = U by 1.4e-6 of max W. The error-controlled
    one is down to the states' own accuracy (~3e-9)."""
    res = sweep(ContactProblem(Translation(0.96875), 2.0, 0.0))
    assert res.success, res.message
    assert _w_u_gap(res) <= 2e-8


def test_requested_controls_next_to_traced_points_keep_w_equal_u():
    """A control requested 1e-10 from a traced point made the work stencils around it
    nearly singular: W missed U by 1e-4 of max W."""
    problem = ContactProblem(Translation(0.5), 3.0, 0.0)
    traced = np.array([p.control for p in sweep(problem).points])
    res = sweep(problem, at=traced[5:-5:3] + 1e-10)
    assert res.success, res.message
    assert _w_u_gap(res) <= 2e-8


def test_stick_begun_at_a_reversal_sees_the_retraction():
    """A stick event is bracketed at the reversal (the slip rate jumps there) and Brent
    returned a point 4e-17 before it, where the drive still advanced: the stick phase
    headed back into protraction, left the friction cone on the same side at once, and
    the sweep slid on as slide+ while slipping backwards, friction feeding energy in
    (U_f fell by 4e-5 of its peak per step). Snapped onto the reversal, the stick
    lasts until the friction reverses: slide-, and U_f never falls."""
    problem = ContactProblem(
        Translation(4.8578035423079005, reverse_at=0.06170849295998858),
        6.481074427680455,
        0.7965511193587411,
    )
    res = sweep(problem)
    assert res.success, res.message
    events = [p.event for p in res.points if p.event]
    assert events[:3] == ["onset", "stick", "slide-"]
    # Constant while sticking, to the work quadrature's accuracy (1e-9 of max W).
    assert np.min(np.diff(res.dissipated)) >= -1e-8 * np.max(np.abs(res.work))


def test_a_control_requested_again_after_the_reversal_is_solved_on_the_way_back():
    """With the peak of a reversal requested, the next control is found on the way back,
    at path parameter ``2 x - c``, not in the traced interval that ends at the peak,
    where the outward state (an equilibrium too) would be matched and only the friction
    history would show it wrong (a case of the 2000-configuration stress run)."""
    x, c = 0.6, 0.595  # the last traced interval before the peak is (0.591, 0.6)
    problem = ContactProblem(Translation(0.3, reverse_at=x), 3.0, 0.4)
    out, peak, back = sweep(problem, at=[c, x, c]).points
    assert peak.path == pytest.approx(x)
    assert out.path == pytest.approx(c) and back.path == pytest.approx(2 * x - c)
    # Coming back the friction has reversed: less moment at the same control.
    assert abs(back.loads.M) < abs(out.loads.M) * (1 - 1e-4)


def test_a_contact_driven_toward_the_base_slides_inward_from_first_touch():
    """A base that drives along the whisker into an obstacle makes the contact slip
    toward the base from the first touch: friction then acts outward on the whisker
    (``T = -mu N``) from the start, and the dissipated energy never decreases (an
    outward slide there would see no ``stick`` event and push the wrong way)."""
    m, mu = 0.1, 0.3
    k = np.linspace(0.0, 1.0, 21)
    poses = tuple((0.4 * t, 0.0, 0.25 * t) for t in k)
    res = sweep(ContactProblem(PosePath(m, poses=poses, center=(1.0, m)), 3.0, mu))
    assert res.success, res.message
    loaded = [p.loads for p in res.points if p.loads.normal_force > 0]
    xi = [lo.slip_coordinate for lo in loaded]
    assert np.all(np.diff(xi) < 0)  # slipping inward throughout
    ratios = [lo.friction_force / lo.normal_force for lo in loaded]
    assert np.allclose(ratios, -mu, rtol=1e-9)
    assert np.min(np.diff(np.asarray(res.dissipated))) >= -1e-12
