"""Curved whiskers (a constant rest curvature ``kappa0``) through the lookup: the onset
coordinates and geometry on the rest arc, the straight limit of the tables, the friction
modes of the sliding solver, the polished tables against the frame-wise simulator (and
where they end: the concave side's snap), the simulator's first concave frame, and the
estimators on simulated sweeps.

The whisker is uniform in section and curled to ``kappa0 L_w = 1`` (:data:`CURVED`), so
the convex and concave tables of each motion (resolution 0.5, 3-20 s each here) are built
once per module into a temporary directory and shared (:func:`model`). Posts are first
touched at ``0.6 L_w`` with ``m = 0.1`` (:data:`DISTANCE`, :data:`M`); their loads come from
the scene simulator (:func:`tactile.estimation.model.exact_loads` through
:func:`tactile.bench.suite.single_post`), independent of the tables."""

import math

import numpy as np
import pytest

from tactile.bench.suite import single_post
from tactile.errors import TactileInputError
from tactile.estimation.lookup import TableSpec, build_table, trace_from_rest
from tactile.estimation.methods import MethodConfig, make
from tactile.estimation.model import (
    LookupModel,
    classify_motion,
    exact_loads,
    onset_geometry,
    undeformed_gap,
)
from tactile.estimation.onset import Anchor
from tactile.estimation.protocol import Setup
from tactile.estimation.signals import Noise
from tactile.mechanics.profile import Profile
from tactile.scene.schema import Scene
from tactile.simulate import sweep_scene
from tactile.whisker import Whisker

from .conftest import noise_free_estimate

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow

#: 40 mm, curled counter-clockwise through 1 rad at rest (``kappa0 L_w = 1``).
CURVED = Whisker(0.04, 1e-6, rest_curvature=25.0)
RESOLUTION = 0.5
MU = 0.3
DISTANCE, M = 0.6, 0.1
#: Sweeps past the concave side's snap (measured at 0.368 rad and 0.284 L for these posts).
END = {"rotation": 0.45, "translation": 0.35}
FRAMES = 45
#: The estimators' sweeps: to 0.82 and 0.88 of the snap.
BEFORE_SNAP = {"rotation": 0.3, "translation": 0.25}
#: The spin of the slip coordinate (:func:`tactile.estimation.lookup.trace_from_rest`): the
#: disk turns by minus the control in the base frame of a turning base.
SPIN = {"rotation": -1.0, "translation": 0.0}

#: A small grid over the gentle part of the contact family (as tests/estimation/
#: test_taper.py's): none of its nodes is past slip-off; under a second per table.
SMALL = dict(radius_max=0.3, radius_nodes=4, mu_max=0.45, mu_nodes=4, control_max=0.3,
             control_nodes=7)  # fmt: skip


@pytest.fixture(scope="module")
def directory(tmp_path_factory):
    """The module's table cache (each curved table is built once, on first use)."""
    return tmp_path_factory.mktemp("curved-tables")


@pytest.fixture(scope="module")
def model(directory):
    """The polished lookup of :data:`CURVED`, its tables at :data:`RESOLUTION`."""
    return LookupModel(polish=True, resolution=RESOLUTION, directory=directory)


@pytest.fixture(scope="module")
def post():
    """``post(mode, side, mu, end=END[mode], n=FRAMES)``: :func:`single_post` of a post at
    :data:`DISTANCE` and :data:`M`, onset angle 0.2 rad, simulated once per module;
    returns ``(t, poses, loads, centre, radius, controls)``."""
    cache = {}

    def get(mode, side, mu, end=None, n=FRAMES):
        end = END[mode] if end is None else end
        key = (mode, side, mu, end, n)
        if key not in cache:
            controls = np.linspace(end / n, end, n)
            out = single_post(mode, L=DISTANCE * CURVED.length, m=M, mu=mu, controls=controls,
                              onset=0.2, side=side, whisker=CURVED)  # fmt: skip
            cache[key] = (*out, controls)
        return cache[key]

    return get


def _full_scale(loads):
    """Largest ``|load|`` of each channel over the finite frames, shape (3,)."""
    return np.nanmax(np.abs(loads), axis=0)


def _friction_ratio(centre, radius, mu, poses, side):
    """The simulator's friction ratio ``T/N`` at each frame (NaN where free), positive
    toward the whisker's tip, from its contact's force and point (``detail``): the sweep
    of :func:`exact_loads`' scene, whose frames are the poses."""
    waypoints = [[float(k), *map(float, pose)] for k, pose in enumerate(poses)]
    doc = {
        "whiskers": [{"name": "w", "length": CURVED.length, "EI": CURVED.EI, "mu": mu,
                      "rest_curvature": CURVED.rest_curvature}],
        "obstacles": [{"centre": [float(v) for v in centre], "radius": radius}],
        "base": {"motion": [{"kind": "path", "waypoints": waypoints}]},
        "sensor": {"rate": 1.0, "frames": len(poses)},
    }  # fmt: skip
    c = sweep_scene(Scene.from_dict(doc), detail=True).contacts
    inward = (np.asarray(centre) - np.stack([c.x, c.y], axis=1)) / radius  # into the disk
    tangent = side * np.stack([inward[:, 1], -inward[:, 0]], axis=1)  # toward the tip
    force = np.stack([c.fx, c.fy], axis=1)  # of the disk on the whisker
    ratio = np.full(len(poses), np.nan)
    ratio[c.row] = np.einsum("ij,ij->i", force, tangent) / -np.einsum("ij,ij->i", force, inward)
    return ratio


# ----------------------------------------------------------------------------------------
# 1. onset coordinates and geometry on the rest arc
# ----------------------------------------------------------------------------------------

#: Onset coordinates ``(log(L/l), onset, log m)``: the first touch up to 0.9 rad along the
#: arc (within the quarter turn translation reaches), ``kappa0 R`` up to 0.45.
U = np.array([[math.log(0.6), 0.35, math.log(0.1)], [math.log(0.3), -0.2, math.log(0.02)],
              [math.log(0.9), 0.05, math.log(0.5)]])  # fmt: skip
#: A sampled rest curvature (1/m): 1.2 to 0.6 per ``L_w`` and back, each side.
SAMPLED = (30.0, 25.0, 15.0, 20.0)
ANCHOR_CASES = [(kind, side, curvature) for kind in ("rotation", "translation")
                for side in (1, -1)
                for curvature in (25.0, -25.0, 0.0, SAMPLED,
                                  tuple(-k for k in SAMPLED))]  # fmt: skip


def _whisker(curvature):
    return Whisker(CURVED.length, CURVED.EI, rest_curvature=curvature)


def _anchor(kind, side, curvature):
    rest = _whisker(curvature).rest_shape(side)
    return Anchor(kind, side, (0.01, -0.02, 0.3), CURVED.length, rest)


def _motion_pose(anchor, u, control, L):
    """Base poses (k, 3) of the anchor's motion ``control`` (rad, or units of ``L``) past
    the first touch of the obstacles ``u`` (k, 3), toward the obstacle's side."""
    bx, by, a0 = anchor.base
    k = len(u)
    if anchor.kind == "rotation":
        return np.column_stack([np.full(k, bx), np.full(k, by), u[:, 1] + anchor.side * control])
    shift = u[:, 1] * anchor.scale + anchor.side * control * L
    return np.column_stack([bx - shift * math.sin(a0), by + shift * math.cos(a0), np.full(k, a0)])


@pytest.mark.parametrize(("kind", "side", "curvature"), ANCHOR_CASES)
def test_onset_geometry_is_the_first_touch_of_the_rest_arc(kind, side, curvature):
    """At the anchor's pose ``onset_geometry`` gives ``L = l e^u0``, ``m = e^u2`` and the
    anchor's control (as :meth:`Anchor.onset_at`); along the motion its control is the
    motion since the touch (the base angle's change, or the displacement over ``L``), and
    there the undeformed rest arc's clearance (:func:`tactile.mechanics.touch.rest_gap`, a
    distance, not the inversions) is 0, positive just before and negative just after: the
    rest arc first meets the disk there. Tolerances 1e-12 (rad, ``L``) and ``1e-13 L_w``:
    rounding."""
    anchor = _anchor(kind, side, curvature)
    centre, radius = anchor.to_world(U)
    base = np.tile(anchor.base, (len(U), 1))
    whisker = _whisker(curvature)
    L, m, control = onset_geometry(kind, side, centre, radius, base, whisker.rest_shape(side))
    np.testing.assert_allclose(L, anchor.scale * np.exp(U[:, 0]), rtol=1e-12)
    np.testing.assert_allclose(m, np.exp(U[:, 2]), rtol=1e-12)
    at = anchor.base[2] if kind == "rotation" else 0.0
    direct = anchor.onset_at(U, np.array([at]))
    np.testing.assert_allclose(direct[0], L, rtol=1e-12)
    np.testing.assert_allclose(direct[2][:, 0], control, rtol=0, atol=1e-12)
    for lam in (-1e-3, 0.0, 1e-3, 0.05):
        poses = _motion_pose(anchor, U, lam, L)
        L1, m1, c1 = onset_geometry(kind, side, centre, radius, poses, whisker.rest_shape(side))
        np.testing.assert_allclose(L1, L, rtol=1e-12)
        np.testing.assert_allclose(c1, lam, rtol=0, atol=1e-12)
    for i in range(len(U)):
        gaps = [float(undeformed_gap(_motion_pose(anchor, U[i : i + 1], lam, L[i : i + 1]),
                                      centre[i], float(radius[i]), whisker)[0])
                for lam in (-1e-6, 0.0, 1e-6)]  # fmt: skip
        assert abs(gaps[1]) <= 1e-13 * CURVED.length
        assert gaps[0] > 0.0 > gaps[2]


# ----------------------------------------------------------------------------------------
# 2. the straight limit
# ----------------------------------------------------------------------------------------


def _relative(got, want):
    """``(got - want)`` (k, 4) of ``(fx, fy, M, s_c)``: forces over the force's magnitude,
    ``M`` and ``s_c`` over their own."""
    force = np.hypot(want[:, 0], want[:, 1])
    return (got - want) / np.stack([force, force, np.abs(want[:, 2]), np.abs(want[:, 3])], axis=1)


@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_an_almost_straight_table_is_the_uniform_one(mode):
    """``kappa0 L_w = +-1e-7`` (both sides): in units of ``L`` the state feels the rest
    curvature as ``kappa0 L = 1e-7 L/L_w``, so the shooting's tables differ from the
    closed-form uniform one by ``O(1e-7 L/L_w)`` (measured 1.01-1.05 times it at every
    distance node; bound 2 times), odd in the curvature (the mirror image: the sum of the two
    sides' deviations is 0.2-1.3% of either, their second order and the solvers' tolerance;
    bound 5%). A wrong power of ``L/L_w`` in the curvature (``kappa0 L_w`` in place of
    ``kappa0 L``) would not scale with the distance; the polish off the nodes agrees too."""
    k = 1e-7
    uniform = build_table(TableSpec(mode, **SMALL))
    sides = [build_table(TableSpec(mode, curvature=c, distance_max=0.9, distance_nodes=4,
                                   **SMALL)) for c in (k, -k)]  # fmt: skip
    assert all(t.values.shape == (4, 4, 7, 4, 4) for t in sides)  # no snap fields
    assert all(np.all(np.isfinite(t.values)) for t in sides)
    want = uniform.values[:, :, 1:].reshape(-1, 4)
    for j, d in enumerate(sides[0].spec.axes[3][1:], start=1):
        concave, convex = (_relative(t.values[:, :, 1:, j].reshape(-1, 4), want) for t in sides)
        largest = np.abs(concave).max()
        assert 0.5 * k * d <= largest <= 2.0 * k * d, d
        assert np.abs(concave + convex).max() <= 0.05 * largest, d
    rng = np.random.default_rng(8)
    n = 40
    m, mu = rng.uniform(0.01, 0.29, n), rng.uniform(0.0, 0.45, n)
    control, distance = rng.uniform(0.01, 0.29, n), rng.choice([0.1, 0.35, 0.6, 0.85], n)
    exact = np.stack(uniform.evaluate(m, mu, control), axis=1)
    for table in sides:
        got = np.stack(table.evaluate(m, mu, control, distance), axis=1)
        assert np.all(np.isfinite(got)) and np.all(np.isfinite(exact))
        assert np.all(np.abs(_relative(got, exact)) <= 2.0 * k * distance[:, None])


# ----------------------------------------------------------------------------------------
# 3. friction modes from first touch
# ----------------------------------------------------------------------------------------


def _traced(mode, curvature, mu, *, fixed=False):
    """:func:`trace_from_rest` of configurations at three distances and two radii, each at
    the friction coefficients ``mu`` (given as signed friction ratios when ``fixed``), over
    controls 0 to 1 in steps of 0.04; and the configurations' slip coordinates."""
    d, m, f = (a.ravel() for a in np.meshgrid([0.3, 0.6, 0.85], [0.05, 0.3], mu, indexing="ij"))
    controls = np.linspace(0.0, 1.0, 26)
    res = trace_from_rest(mode, Profile.conical(1.0, curvature), d, m, f, controls, fixed=fixed)
    xi = res.contact_arc_length - m[:, None] * d[:, None] * (res.contact_angle
                                                             - SPIN[mode] * controls)  # fmt: skip
    return res, xi, np.abs(f), controls


@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_convex_contacts_slide_toward_the_tip(mode):
    """On the convex side (``kappa0 L_w = -1``) every contact slides toward the tip from
    first touch: its friction ratio is ``+mu`` (exactly: the law's) at every solved control
    past 0, its slip coordinate grows (friction opposes the slip), and no branch ends by a
    change of friction mode (status 3) before its fold or pull-off."""
    res, xi, mu, _ = _traced(mode, -1.0, [0.1, 0.5])
    ok = res.status == 0
    ok[:, 0] = False  # the onset itself (no load, no friction yet)
    assert ok.sum(axis=1).min() >= 5
    assert not np.any(res.status == 3)
    assert np.all(res.friction[ok] == np.broadcast_to(mu[:, None], ok.shape)[ok])
    grows = np.diff(xi, axis=1)
    assert np.all(grows[ok[:, 1:] & (res.status[:, :-1] == 0)] > 0)


@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_concave_contacts_slide_toward_the_base_until_their_slip_turns(mode):
    """On the concave side (``kappa0 L_w = 1``), ``mu > 0``: the contact first slides toward
    the base (friction ratio ``-mu`` at every solved control past 0, its slip coordinate
    falling) and every branch ends with a change of friction mode (status 3), where the
    same branch followed past it (one mode kept: ``fixed``) has its slip's minimum at the
    last solved node (one solve per node: the mode is checked over each step of 0.04).
    Frictionless, no branch ends so (no friction mode to change) and each goes on past
    where the rough contacts' ended."""
    res, xi, mu, controls = _traced(mode, 1.0, [0.1, 0.5])
    ok = res.status == 0
    ok[:, 0] = False
    assert ok.sum(axis=1).min() >= 3
    assert np.all(res.friction[ok] == -np.broadcast_to(mu[:, None], ok.shape)[ok])
    assert np.all(np.diff(xi, axis=1)[ok[:, 1:] & (res.status[:, :-1] == 0)] < 0)
    end = np.argmax(res.status != 0, axis=1)
    assert np.all(res.status[np.arange(len(end)), end] == 3) and np.all(end > 0)
    kept, kept_xi, _, _ = _traced(mode, 1.0, [-0.1, -0.5], fixed=True)
    assert np.all(kept.status[np.arange(len(end)), end] == 0)
    turn = np.nanargmin(np.where(kept.status == 0, kept_xi, np.nan), axis=1)
    assert np.array_equal(turn, end - 1), (turn, end)
    free, _, _, _ = _traced(mode, 1.0, [0.0])
    assert not np.any(free.status == 3)
    going = np.argmax(free.status != 0, axis=1)
    going[np.all(free.status == 0, axis=1)] = len(controls)
    assert np.all(going > end.reshape(3, 2, 2).max(axis=2).ravel())


# ----------------------------------------------------------------------------------------
# 4. the polished tables against the frame-wise simulator
# ----------------------------------------------------------------------------------------


@pytest.mark.extended
@pytest.mark.parametrize("mu", [0.0, MU])
@pytest.mark.parametrize("side", [1, -1])
@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_the_polished_table_is_the_simulator(model, post, mode, side, mu):
    """Every frame the table covers, to 1e-9 of each channel's full scale (measured at
    most 1.1e-10; both solve the same elastica to their tolerances, 1e-11). Free frames are 0
    in both. The convex side (``side = -1``: the whisker curls away from the post) is
    covered throughout, and so is a frictionless contact (no friction mode to change); on
    the concave side with friction the model says "not modelled" (``+inf``) from the snap
    (at 0.37 rad, 0.28 L) to where the contact slides toward the tip again (0.384 rad,
    0.292 L), checked against the simulator below, and covers every frame before and
    after that window (on the tip branch past it: measured 1e-11)."""
    t, poses, loads, centre, radius, controls = post(mode, side, mu)
    motion = classify_motion(poses, CURVED.length)
    assert (motion.kind, motion.side) == (mode, side)
    got = model.loads(motion, np.tile(centre, (len(poses), 1)), radius, mu, poses, CURVED)
    free = len(poses) - len(controls)
    assert np.all(got[:free] == 0.0) and np.all(loads[:free] == 0.0)
    assert np.all(np.isfinite(loads))
    covered = np.isfinite(got[free:]).all(axis=1)
    if side == -1 or mu == 0.0:
        assert covered.all()
    else:  # all but one window of 1-2 frames here
        gap = np.flatnonzero(~covered)
        assert 1 <= len(gap) <= 3 and np.all(np.diff(gap) == 1), gap
        assert covered[gap[-1] + 1 :].all() and gap[-1] <= len(covered) - 5
    err = np.abs(got[free:][covered] - loads[free:][covered]) / _full_scale(loads)
    assert np.max(err) <= 1e-9


@pytest.mark.extended
@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_the_concave_table_ends_where_the_simulator_stops_sliding_toward_the_base(
    model, post, mode
):
    """The simulator's own friction history (its contact forces, decomposed along the disk's
    normal): on the concave side it slides toward the base (``T/N = -mu`` to 1e-9) from its
    second contact frame, until the first frame whose slip has turned; then it sticks or
    slides toward the tip, and ends sliding toward the tip (docs/mechanics.md). The table's
    snap is the slip's minimum, and the simulator's frame-wise check notices the turn at
    the first frame past the minimum by more than half a frame: so the model's first
    unmodelled frame (``+inf``) is that frame or the one before. The model covers the
    frames again from the simulator's first one sliding toward the tip (the tip branch,
    above), and every frame after it."""
    t, poses, loads, centre, radius, controls = post(mode, 1, MU)
    free = len(poses) - len(controls)
    ratio = _friction_ratio(centre, radius, MU, poses, 1)[free:]
    assert np.all(np.isfinite(ratio)) and np.all(np.abs(ratio) <= MU * (1 + 1e-9))
    switch = 1 + int(np.argmax(np.abs(ratio[1:] + MU) > 1e-9))
    assert switch > 1 and np.all(np.abs(ratio[1:switch] + MU) <= 1e-9)
    assert abs(ratio[-1] - MU) <= 1e-9
    motion = classify_motion(poses, CURVED.length)
    got = model.loads(motion, np.tile(centre, (len(poses), 1)), radius, MU, poses, CURVED)
    nan = np.isposinf(got[free:, 0])
    first = int(np.argmax(nan))
    assert nan[first] and np.isfinite(got[free : free + first]).all()
    assert switch - 1 <= first <= switch, (controls[first], controls[switch])
    back = first + int(np.argmin(nan[first:]))  # the first modelled frame again
    tip = np.abs(ratio - MU) <= 1e-9
    assert not nan[back:].any() and np.isfinite(got[free + back :]).all()
    assert tip[back] and not tip[first:back].any(), (controls[first], controls[back])


@pytest.mark.extended
def test_the_simulators_first_concave_translation_frame_slides_toward_the_tip(model, post):
    """Without the suite's substeps the simulator's first contact frame of a concave
    translation is the state sliding toward the tip (``+mu``, :func:`trace_from_rest` with
    that mode kept: to 1e-8 of full scale), not the table's, which slides toward the base;
    from the next frame it agrees with the table (1e-8). Both states start unloaded and
    their loads grow in proportion to the control, and the friction's part with them, so
    the first frame's error halves with the frame step (measured 9.5% and 4.7% of full
    scale at 40 and 80 frames: ratio in 0.4-0.6): the simulator's time step, not the table.
    (With a longer first step, at 20 frames or fewer here, its first frame was measured
    sliding toward the base: correct.)"""
    errors = []
    for n in (40, 80):
        t, poses, smooth, centre, radius, controls = post("translation", 1, MU, end=0.25, n=n)
        coarse = exact_loads(centre, radius, MU, poses, CURVED)
        scale = _full_scale(smooth)
        motion = classify_motion(poses, CURVED.length)
        got = model.loads(motion, np.tile(centre, (len(poses), 1)), radius, MU, poses, CURVED)
        free = len(poses) - len(controls)
        tip = trace_from_rest("translation", CURVED.profile, np.array([DISTANCE]), np.array([M]),
                              np.array([MU]), np.array([0.0, controls[0]]), fixed=True)  # fmt: skip
        unit = np.array([CURVED.EI / CURVED.length**2] * 2 + [CURVED.EI / CURVED.length])
        sliding_tip = np.array([tip.Fx[0, 1], tip.Fy[0, 1], tip.M[0, 1]]) * unit
        assert np.max(np.abs(coarse[free] - sliding_tip) / scale) <= 1e-8
        assert np.max(np.abs(coarse[free + 1] - got[free + 1]) / scale) <= 1e-8
        assert np.max(np.abs(smooth[free] - got[free]) / scale) <= 1e-8  # the suite's substeps
        errors.append(np.max(np.abs(coarse[free] - got[free]) / scale))
    assert errors[0] >= 1e-2
    assert 0.4 <= errors[1] / errors[0] <= 0.6


@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_past_the_snap_the_sliding_state_is_the_same_at_any_frame_rate(post, mode):
    """Why the table past the snap reads the tip branch (docs/mechanics.md, "After the
    snap"). The simulator at 45 and at 180 frames over the same sweep: once the contact
    slides toward the tip again, each frame's state is a function of its pose alone, the
    same at both rates to 1e-9 of full scale (measured 6e-11, as before the snap: 8e-11).
    The sticking frames between the snap and that frame depend on where the jump landed,
    which the frame rate moves (measured 2% of full scale in rotation, 32% in
    translation)."""
    coarse, fine = post(mode, 1, MU), post(mode, 1, MU, n=4 * FRAMES)
    free, fine_free = len(coarse[1]) - FRAMES, len(fine[1]) - 4 * FRAMES
    ratio = _friction_ratio(coarse[3], coarse[4], MU, coarse[1], 1)[free:]
    toward_base = np.abs(ratio + MU) <= 1e-9
    snap = int(np.argmin(toward_base[1:])) + 1  # the first frame whose slip has turned
    tip = snap + int(np.argmax(np.abs(ratio[snap:] - MU) <= 1e-9))
    assert toward_base[1:snap].all() and snap <= tip <= FRAMES - 5
    assert np.all(np.abs(ratio[tip:] - MU) <= 1e-9)  # and it goes on sliding toward the tip
    at = slice(fine_free + 3, None, 4)  # the fine sweep at the coarse sweep's poses
    assert np.allclose(fine[1][at], coarse[1][free:], rtol=0, atol=1e-15)
    err = np.max(np.abs(fine[2][at] - coarse[2][free:]) / _full_scale(coarse[2]), axis=1)
    # The finer sweep notices the turn up to a coarse frame sooner (the frame-wise check
    # above): from the coarse frame before, the jump's frames.
    assert np.max(err[: snap - 1]) <= 1e-9 and np.max(err[tip:]) <= 1e-9, err
    assert np.max(err[snap - 1 : tip]) > 1e-3  # the sticking frames: not the same


@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_past_the_snap_the_simulator_sticks_then_slides_on_the_tip_branch(post, mode):
    """Where the simulator goes after the snap, in the terms the table holds (docs/
    mechanics.md, "After the snap"): the two branches of one
    friction mode traced from first touch (``trace_from_rest(fixed=True)``, sliding toward
    the base with ``-mu`` and toward the tip with ``+mu``), on a fine grid of controls.

    * The snap is where the base branch's slip coordinate ``xi`` is least. The contact
      then sticks there, at ``xi_snap``, until the tip branch's ``xi``, past its own
      least, is back at ``xi_snap``; from that control on it slides on the tip branch.
      That control lies between the simulator's last sticking frame and its first
      sliding one (measured 0.3844 rad and 0.2916 L; frames every 0.01 rad, 0.0078 L).
    * From there every frame is the tip branch's state, to 1e-9 of full scale (the
      moment and the force's magnitude; measured below 1e-14)."""
    t, poses, loads, centre, radius, controls = post(mode, 1, MU)
    free = len(poses) - len(controls)
    ratio = _friction_ratio(centre, radius, MU, poses, 1)[free:]
    turned = int(np.argmax(np.abs(ratio[1:] + MU) > 1e-9)) + 1
    first = turned + int(np.argmax(np.abs(ratio[turned:] - MU) <= 1e-9))
    assert np.all(np.abs(ratio[first:] - MU) <= 1e-9) and first <= FRAMES - 5
    grid = np.union1d(np.linspace(0.0, END[mode], 4 * FRAMES + 1), controls)
    at = np.searchsorted(grid, controls)  # the frames' controls in the fine grid
    profile = Profile.conical(1.0, CURVED.rest_curvature * CURVED.length)
    turn = -grid if mode == "rotation" else 0.0
    xi, tip = {}, None
    for f in (-MU, MU):
        res = trace_from_rest(mode, profile, np.array([DISTANCE]), np.array([M]),
                              np.array([f]), grid, fixed=True)  # fmt: skip
        xi[f] = (res.contact_arc_length - M * DISTANCE * (res.contact_angle - turn))[0]
        assert np.all(np.isfinite(xi[f][1:]))
        tip = res if f > 0 else tip
    snap = np.nanmin(xi[-MU])
    low = int(np.nanargmin(xi[MU]))
    k = low + int(np.argmax(xi[MU][low:] >= snap))
    resume = np.interp(snap, xi[MU][k - 1 : k + 1], grid[k - 1 : k + 1])
    assert controls[first - 1] < resume <= controls[first], (controls[first - 1 :], resume)
    unit = CURVED.EI / CURVED.length
    moment = tip.M[0, at] * unit
    force = np.hypot(tip.Fx[0, at], tip.Fy[0, at]) * unit / CURVED.length
    scale = _full_scale(loads[free:])
    assert np.max(np.abs(moment[first:] - loads[free + first :, 2])) <= 1e-9 * scale[2]
    got = np.hypot(loads[free + first :, 0], loads[free + first :, 1])
    assert np.max(np.abs(force[first:] - got)) <= 1e-9 * np.hypot(scale[0], scale[1])


@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_a_frictionless_concave_contact_never_snaps(model, post, mode):
    """Without friction there is no friction mode to change: the sliding solver's branch
    goes on past the slip's minimum (above), and so does the simulator; the table should
    cover those frames too (to 1e-9, as before the minimum)."""
    t, poses, loads, centre, radius, controls = post(mode, 1, 0.0)
    motion = classify_motion(poses, CURVED.length)
    got = model.loads(motion, np.tile(centre, (len(poses), 1)), radius, 0.0, poses, CURVED)
    assert np.max(np.abs(got - loads) / _full_scale(loads)) <= 1e-9


# ----------------------------------------------------------------------------------------
# 5. the estimators
# ----------------------------------------------------------------------------------------


def _estimate(method, directory, post, mode, side, end=None):
    """The one obstacle ``method`` finds in noise-free frames (noise 1e-9 of full scale) of
    a post swept to ``end`` (default: before the concave side's snap, :data:`BEFORE_SNAP`),
    its miss (of ``L``) and radius error (of ``R``)."""
    end = BEFORE_SNAP[mode] if end is None else end
    t, poses, loads, centre, radius, controls = post(mode, side, MU, end=end, n=40)
    est = noise_free_estimate(method, CURVED, (t, poses, loads), MU, resolution=RESOLUTION,
                              directory=directory)  # fmt: skip
    miss = math.hypot(est.x - centre[0], est.y - centre[1]) / (DISTANCE * CURVED.length)
    return est, miss, abs(est.radius - radius) / radius


@pytest.mark.parametrize("side", [1, -1])
@pytest.mark.parametrize("mode", ["rotation", "translation"])
@pytest.mark.parametrize("method", ["ukf", "lookup"])
def test_noise_free_curved_frames_recover_the_post(directory, post, method, mode, side):
    """Both sides of the curved whisker, both motions (40 contact frames): the polished
    lookup is the simulator to 1e-10, so the post is found to the simulator's accuracy
    (measured: centre 8e-12 to 1.4e-10 of ``L``, radius 8e-11 to 1.4e-9 of ``R``); bound
    1e-6 of each."""
    est, miss, radius_error = _estimate(method, directory, post, mode, side)
    assert est.model == f"lookup-{mode}" and est.frames == 40
    assert miss <= 1e-6 and radius_error <= 1e-6


@pytest.mark.parametrize("mode", ["rotation", "translation"])
@pytest.mark.parametrize("method", ["ukf", "lookup"])
def test_frames_past_the_snap_are_left_out_not_read_as_no_contact(
    model, directory, post, method, mode
):
    """From the concave side's snap until the contact slides toward the tip again it
    sticks, in a state the table does not hold: the model says ``+inf`` there (not NaN,
    which the fits read as no contact), the fits' residuals are zero there, and the filter
    skips those frames, so a sweep past the snap (:data:`END`) gives the post from the
    frames before and after them (bound as above). Reading them as no contact, the fit
    would move the post to push the snap later."""
    t, poses, loads, centre, radius, controls = post(mode, 1, MU, end=END[mode], n=40)
    motion = classify_motion(poses, CURVED.length)
    got = model.loads(motion, np.tile(centre, (len(poses), 1)), radius, MU, poses, CURVED)
    past = np.isposinf(got).all(axis=1)
    assert 1 <= past.sum() <= 3 and np.isfinite(got[~past]).all()
    assert np.all(loads[past] != 0.0) and np.flatnonzero(past)[-1] <= len(past) - 5
    est, miss, radius_error = _estimate(method, directory, post, mode, 1, end=END[mode])
    assert miss <= 1e-6 and radius_error <= 1e-6


@pytest.mark.parametrize("side", [1, -1])
def test_the_inversion_integrates_the_curved_elastica(directory, post, side):
    """The inversion's contact points come from integrating the curved elastica from the
    base loads (1000 Runge-Kutta steps): the circle through their normals is the post to
    the integration's error (measured 3e-11 and 6e-11 of ``L``, radius 3e-10 and 6e-10 of
    ``R``); bound 1e-6."""
    est, miss, radius_error = _estimate("inverse", directory, post, "rotation", side)
    assert est.model == "inverse" and np.isfinite(est.x) and np.isfinite(est.radius)
    assert miss <= 1e-6 and radius_error <= 1e-6


def test_the_classic_estimate_refuses_a_curved_whisker():
    """The classic radial distance inverts a straight cantilever: it refuses a curved
    whisker when made, in one line naming the field and the value."""
    noise = Noise((1e-6, 1e-6, 1e-9))
    setup = Setup((Whisker(0.04, 1e-6), CURVED), noise, mu=MU)
    with pytest.raises(TactileInputError) as err:
        make("classic", setup, MethodConfig())
    message = str(err.value)
    assert isinstance(err.value, ValueError) and "\n" not in message
    assert message.startswith("whiskers[1].rest_curvature:") and message.endswith("25 1/m")
    make("classic", Setup((Whisker(0.04, 1e-6),), noise, mu=MU), MethodConfig())  # straight
