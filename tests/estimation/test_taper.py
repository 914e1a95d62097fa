"""Tapered whiskers through the lookup: recovery from the frame-wise simulator, the exact
polish, the units of the distance axis, interpolation accuracy, the chain rule through
``L/L_w``, input errors, the baselines, and two regressions (a full cone in a scene; the
polish past a quarter turn of the contact).

Tables are at half the standard tapered resolution (each still takes 15-20 s to build
here: the shooting's cost is in its fixed 48-step integrations, not the node count), so
every test shares the two tables of the rat preset, built once per session, or uses a
small grid of its own."""

import math
from typing import NamedTuple

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.estimation.lookup import TableSpec, build_table, load_table, scaled_spec
from tactile.estimation.methods import MethodConfig, make
from tactile.estimation.model import LookupModel, Motion, exact_loads
from tactile.estimation.protocol import Setup, run
from tactile.estimation.signals import Frames, Noise
from tactile.estimation.ukf import UKFConfig
from tactile.mechanics.drive import OFFSETS
from tactile.mechanics.reference import solve_tangent_contact
from tactile.whisker import Whisker

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow

#: The rat-like vibrissa: 30 mm, base/tip radius 15.
RAT = Whisker.preset("rat")
RESOLUTION = 0.5
MU = 0.2
CLEAN = MethodConfig(ukf=UKFConfig(polish=True, process_noise=(0.0, 0.0, 0.0, 0.0)),
                     table_resolution=RESOLUTION)  # fmt: skip

#: A small grid (4 x 4 x 7 x 4 nodes: under a second to build) over the gentle part of
#: the contact family: no node there is past slip-off.
SMALL = dict(radius_max=0.3, radius_nodes=4, mu_max=0.45, mu_nodes=4, control_max=0.3,
             control_nodes=7)  # fmt: skip


class Post(NamedTuple):
    """Frames of a base driven into one post (units: SI)."""

    frames: Frames
    centre: np.ndarray
    radius: float
    L: float
    onset: float
    contact_frames: int


def _post(mode, whisker, *, distance=0.5, m=0.1, onset=0.1, free=5, n=40, end=0.3):
    """A post first touched at ``distance * L_w`` on the whisker's left when the base, at
    the origin, has the angle ``onset``; the base then turns about its point (rotation,
    ``end`` rad) or moves along the whisker's normal at the fixed angle (translation,
    ``end`` units of ``L``), as :func:`tactile.bench.suite.single_post` poses it. The
    loads come from :func:`exact_loads`, the scene simulator (independent of the tables)."""
    L = distance * whisker.length
    R = m * L
    tangent = np.array([math.cos(onset), math.sin(onset)])
    normal = np.array([-tangent[1], tangent[0]])
    centre = L * tangent + R * normal
    path = np.concatenate([np.linspace(-0.05, -0.01, free), np.linspace(end / n, end, n)])
    if mode == "rotation":
        poses = np.column_stack([np.zeros((len(path), 2)), onset + path])
    else:
        poses = np.column_stack([(L * path)[:, None] * normal, np.full(len(path), onset)])
    loads = exact_loads(centre, R, MU, poses, whisker)
    assert np.all(np.isfinite(loads)) and np.all(loads[:free] == 0) and np.all(loads[free:, 2])
    t = np.arange(len(path)) * 1e-3
    frames = Frames(t, np.zeros(len(t), dtype=np.int64), poses, loads)
    return Post(frames, centre, R, L, onset, n)


@pytest.fixture(scope="module")
def rat_post():
    """``rat_post(mode)``: the rat preset's :func:`_post`, simulated once per module."""
    cache = {}

    def get(mode):
        if mode not in cache:
            cache[mode] = _post(mode, RAT)
        return cache[mode]

    return get


def _setup(post):
    """The whisker and clean noise: 1e-9 of each channel's full scale."""
    noise = Noise(tuple(float(v) for v in 1e-9 * np.abs(post.frames.loads).max(axis=0)))
    return Setup((RAT,), noise, mu=MU)


def _rat_table(mode):
    """The rat preset's table at :data:`RESOLUTION` (the estimators' own, memoised)."""
    return load_table(scaled_spec(mode, RESOLUTION, RAT.taper))


def _relative(got, want):
    """``|got - want|`` (k, 4) of ``(fx, fy, M, s_c)``: forces over the force's magnitude
    (a component may pass through 0), ``M`` and ``s_c`` over their own."""
    force = np.hypot(want[:, 0], want[:, 1])
    scale = np.stack([force, force, np.abs(want[:, 2]), np.abs(want[:, 3])], axis=1)
    return np.abs(got - want) / scale


# ----------------------------------------------------------------------------------------
# 1. recovery, and 7. the baselines, from the frame-wise simulator
# ----------------------------------------------------------------------------------------


# The full cone (taper inf) has its polish checked against the reference below, and its
# simulation in the regressions; its tables are not built here (two more builds).
@pytest.mark.extended
@pytest.mark.parametrize("mode", ["rotation", "translation"])
@pytest.mark.parametrize("method", ["lookup", "ukf"])
def test_noise_free_tapered_frames_recover_the_post(rat_post, method, mode):
    """Measured (40 contact frames): centre to 3e-10 (rotation) and 2e-11 (translation)
    of its distance, radius to 3e-9 and 2.4e-10: the simulator's own accuracy."""
    post = rat_post(mode)
    (est,) = run(make(method, _setup(post), CLEAN), post.frames).obstacles
    assert est.model == f"lookup-{mode}"
    assert est.frames == post.contact_frames
    miss = math.hypot(est.x - post.centre[0], est.y - post.centre[1])
    assert miss <= 1e-6 * np.hypot(*post.centre)
    assert abs(est.radius - post.radius) <= 1e-6 * post.radius


def test_the_baselines_run_on_a_tapered_whisk(rat_post):
    """The inversion integrates the tapered elastica (measured: centre to 1.1e-9 of ``L``,
    radius to 1.1e-8); the classic point is the onset contact by the tapered
    small-deflection compliance (measured 5.4e-3 ``L`` from it, so 0.1 ``L``, a radius,
    from the centre)."""
    post = rat_post("rotation")
    setup = _setup(post)
    (inv,) = run(make("inverse", setup, CLEAN), post.frames).obstacles
    assert inv.model == "inverse"
    assert math.hypot(inv.x - post.centre[0], inv.y - post.centre[1]) <= 1e-7 * post.L
    assert abs(inv.radius - post.radius) <= 1e-6 * post.radius
    (cl,) = run(make("classic", setup, CLEAN), post.frames).obstacles
    assert cl.model == "classic" and cl.radius is None
    assert np.isfinite(cl.x) and np.isfinite(cl.y)
    assert math.hypot(cl.x - post.centre[0], cl.y - post.centre[1]) <= 0.2 * post.L
    contact = post.L * np.array([math.cos(post.onset), math.sin(post.onset)])
    assert math.hypot(cl.x - contact[0], cl.y - contact[1]) <= 0.02 * post.L


# ----------------------------------------------------------------------------------------
# 2. the polish against the reference shooting
# ----------------------------------------------------------------------------------------


def _cone_table(mode):
    """A small full-cone table: to ``L/L_w = 0.6``, where none of its nodes is past
    slip-off (each of its queries' stencils spans every distance node)."""
    return build_table(TableSpec(mode, taper=math.inf, distance_max=0.6, distance_nodes=4,
                                 **SMALL))  # fmt: skip


@pytest.mark.extended
@pytest.mark.parametrize(
    ("mode", "taper"),
    [("rotation", RAT.taper), ("translation", RAT.taper), ("rotation", math.inf),
     ("translation", math.inf)],
)  # fmt: skip
def test_the_tapered_polish_is_the_reference_solution(mode, taper):
    """Off-node points of the rat preset's table (and of a small full-cone one, whose
    coarse guess the polish must still carry) against the adaptive reference shooting,
    called in units of ``L`` (the polish works in ``L_w``): measured to 5.4e-11, where
    the interpolated guess is 4e-4 to 4e-3 off."""
    table = _rat_table(mode) if taper == RAT.taper else _cone_table(mode)
    rng = np.random.default_rng(17)
    k = 40
    m, mu = rng.uniform(0.02, 0.28, k), rng.uniform(0.0, 0.45, k)
    control = rng.uniform(0.02, 0.28, k)
    distance = rng.uniform(0.1, 0.9 * table.spec.distance_max, k)
    got = np.stack(table.evaluate(m, mu, control, distance), axis=1)
    inside = np.flatnonzero(np.isfinite(table.interpolate(m, mu, control, distance)[:, 0]))
    assert len(inside) >= 20  # the others are next to a node past slip-off
    assert np.all(np.isfinite(got[inside]))  # the polish converged wherever it started
    slope = 1.0 - 1.0 / taper
    for i in inside[:5]:
        d = distance[i]
        (dx, dy), _ = OFFSETS[mode](control[i], m[i])

        def stiffness(s, d=d):  # EI(s) / EI_0 with s in units of L
            return (1.0 - slope * d * s) ** 4

        ref = solve_tangent_contact((0.0, 0.0, 0.0), (1.0 + dx, m[i] + dy), m[i], 1.0 / d,
                                    (got[i, 2], got[i, 0], got[i, 1], got[i, 3]),
                                    mu_eff=float(mu[i]), stiffness=stiffness,
                                    rtol=1e-12)  # fmt: skip
        assert ref.success, ref.message
        want = np.array([[ref.Fx, ref.Fy, ref.M, ref.contact_arc_length]])
        assert _relative(got[i : i + 1], want).max() <= 1e-9, (m[i], mu[i], control[i], d)


# ----------------------------------------------------------------------------------------
# 3. the distance axis's units, against the uniform table
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_an_almost_uniform_taper_agrees_with_the_uniform_table(mode):
    """Taper ``1 + 1e-6``: ``EI`` falls by at most ``4e-6 s/L_w``, so over a contact at
    ``s ~ L`` the loads in units of ``L`` differ from the uniform whisker's by
    ``O(1e-6 L/L_w)``: measured ``|dM|/M`` from 0.91e-6 to 1.08e-6 times ``L/L_w``,
    the forces (over ``|F|``) at most 1.1e-6 times it, ``s_c`` 3.5e-8. A wrong power of
    ``L/L_w`` in the conversions (``L`` units in the table, ``L_w`` in the solver) would
    be an O(1) error. The bound is 2e-6 ``L/L_w``; and the softer whisker carries less
    moment by at least 0.5e-6 ``L/L_w`` (so the taper is felt through the distance)."""
    near = build_table(TableSpec(mode, taper=1.0 + 1e-6, distance_max=0.9, distance_nodes=4,
                                 **SMALL))  # fmt: skip
    uniform = build_table(TableSpec(mode, **SMALL))
    assert near.values.shape == (4, 4, 7, 4, 4) and uniform.values.shape == (4, 4, 7, 4)
    assert np.all(np.isfinite(near.values)) and np.all(np.isfinite(uniform.values))
    # The nodes: every distance slice against the uniform table (controls > 0).
    for j, d in enumerate(near.spec.axes[3][1:], start=1):
        got = near.values[:, :, 1:, j].reshape(-1, 4)
        want = uniform.values[:, :, 1:].reshape(-1, 4)
        assert _relative(got, want).max() <= 2e-6 * d, d
    # Off the nodes: interpolated, and polished (the tapered polish, Newton on the
    # shooting residual in L_w, against the uniform closed-form residual in L).
    rng = np.random.default_rng(8)
    k = 60
    m, mu = rng.uniform(0.01, 0.29, k), rng.uniform(0.0, 0.45, k)
    control = rng.uniform(0.01, 0.29, k)
    distance = rng.choice([0.1, 0.35, 0.6, 0.85], k)
    pairs = [(near.interpolate(m, mu, control, distance), uniform.interpolate(m, mu, control)),
             (np.stack(near.evaluate(m, mu, control, distance), axis=1),
              np.stack(uniform.evaluate(m, mu, control), axis=1))]  # fmt: skip
    for got, want in pairs:
        assert np.all(np.isfinite(got)) and np.all(np.isfinite(want))
        assert np.all(_relative(got, want) <= 2e-6 * distance[:, None])
        softer = (np.abs(want[:, 2]) - np.abs(got[:, 2])) / np.abs(want[:, 2])
        assert np.all(softer >= 0.5e-6 * distance)


# ----------------------------------------------------------------------------------------
# 4. interpolation accuracy at half resolution
# ----------------------------------------------------------------------------------------


#: Bounds on the median errors of ``(fx, fy, M, s_c)`` (forces over ``|F|``): 3-8 times
#: those measured at the test's seed, rotation (9.9e-5, 5.8e-5, 2.4e-5, 8.0e-6) and
#: translation (1.6e-3, 2.0e-3, 5.6e-4, 1.2e-5); other seeds gave 1.5-2.2e-5 and
#: 5e-4-1e-3 for M.
HALF_RESOLUTION_ERROR = {"rotation": (5e-4, 5e-4, 1e-4, 5e-5),
                         "translation": (1e-2, 1e-2, 3e-3, 1e-4)}  # fmt: skip


@pytest.mark.parametrize("mode", ["rotation", "translation"])
def test_the_half_resolution_interpolation_error(mode):
    """The unpolished interpolation against the polished (exact) values at seeded random
    points of the whole grid (those before slip-off): medians in
    :data:`HALF_RESOLUTION_ERROR`. Translation's loads bend more along ``m``: the uniform
    table on the same 7-node ``m`` axis interpolates ``M`` to 7e-4 there too. The
    standard grid (resolution 1) measures 8 times less (M: 2.9e-6 in rotation, 6.7e-5 in
    translation)."""
    table = _rat_table(mode)
    rng = np.random.default_rng(29)
    x = rng.uniform(0.0, 1.0, (400, 4)) * [a[-1] for a in table.spec.axes]
    guess = table.interpolate(*x.T)
    exact = np.stack(table.evaluate(*x.T), axis=1)
    inside = np.isfinite(guess).all(axis=1)  # about a third of the grid is past slip-off
    ok = inside & np.isfinite(exact).all(axis=1)
    assert not np.any(np.isfinite(exact).all(axis=1) & ~inside)
    # The polish may fail near a fold, where the guess can be 10% off: there the stencil
    # has moved back along the control and extrapolates (11 of 116 points in
    # translation, measured).
    assert ok.sum() >= 80 and ok.sum() >= 0.85 * inside.sum()
    err = np.median(_relative(guess[ok], exact[ok]), axis=0)
    assert np.all(err <= HALF_RESOLUTION_ERROR[mode]), err
    assert np.all(err > 0)  # the polish moved the values: the comparison is not vacuous


# ----------------------------------------------------------------------------------------
# 5. the chain rule through L/L_w
# ----------------------------------------------------------------------------------------


@pytest.mark.extended
@pytest.mark.parametrize(("kind", "side"), [("rotation", 1), ("translation", -1)])
def test_the_onset_gradient_matches_finite_differences(kind, side):
    """``d loads / d(log L, m, mu, control)`` of the interpolant, ``log L`` moving both
    the scaling and ``L/L_w`` (that term is 6% to 4.6 times the loads here), against
    central differences (step 1e-5: measured agreement 1.4e-9 of each output's largest
    derivative)."""
    model = LookupModel(polish=False, resolution=RESOLUTION)
    motion = Motion(kind, side, 10)
    rng = np.random.default_rng(3)
    k = 8
    L = rng.uniform(0.15, 0.75, k) * RAT.length
    m, mu = rng.uniform(0.03, 0.3, k), rng.uniform(0.05, 0.5, k)
    control = rng.uniform(0.03, 0.25, k)
    loads, grad = model.gradient_onset(motion, L, m, mu, control, RAT)
    assert np.all(np.isfinite(grad))
    # The same numbers to rounding, of each load's largest (a stencil moved off a NaN
    # node is read in a call of other queries, whose contraction order may differ).
    np.testing.assert_allclose(loads, model.loads_onset(motion, L, m, mu, control, RAT),
                               rtol=0, atol=1e-14 * np.abs(loads).max())  # fmt: skip
    h = 1e-5
    x = np.stack([np.log(L), m, mu, control])
    for j in range(4):
        up, down = x.copy(), x.copy()
        up[j] += h
        down[j] -= h
        fd = (model.loads_onset(motion, np.exp(up[0]), *up[1:], RAT)
              - model.loads_onset(motion, np.exp(down[0]), *down[1:], RAT)) / (2 * h)  # fmt: skip
        scale = np.abs(grad).max(axis=1)
        assert np.all(np.abs(fd - grad[:, j]) <= 1e-6 * scale), j


@pytest.mark.parametrize("shared", [(0, 1, 3), (1,), (0, 3), (1, 3)])
def test_shared_coordinates_are_contracted_once_to_the_same_numbers(shared):
    """Queries that share coordinates (a fit's frames: one obstacle, many controls; the
    filter's sigma points: one known ``mu``) have those axes contracted once, before the
    queries' own stencils: the same values and derivatives as the full stencils of a
    batch that shares nothing, to rounding."""
    table = LookupModel(resolution=RESOLUTION).table("rotation", RAT)
    rng = np.random.default_rng(5)
    k = 12
    x = np.column_stack([rng.uniform(0.03, 0.3, k), rng.uniform(0.05, 0.5, k),
                         rng.uniform(0.03, 0.25, k), rng.uniform(0.15, 0.75, k)])  # fmt: skip
    x[:, list(shared)] = x[0, list(shared)]
    apart = np.vstack([x, x[:1] + [1e-3, 1e-3, 0.0, 1e-3]])  # one query sharing nothing
    values, grad = table.gradient_points(x)
    assert np.all(np.isfinite(grad))
    np.testing.assert_allclose(values, table.interpolate_points(apart)[:k], rtol=1e-13,
                               atol=1e-13)  # fmt: skip
    np.testing.assert_allclose(grad, table.gradient_points(apart)[1][:k], rtol=1e-12,
                               atol=1e-11)  # fmt: skip


def test_the_memoised_friction_plane_serves_queries_anywhere_to_the_same_numbers():
    """A known ``mu``'s plane of the table is memoised (:meth:`Table._slice`): queries
    in one region of it, then in another, then in the first again, and then spanning
    both, read the same numbers as queries that share nothing."""
    table = LookupModel(resolution=RESOLUTION).table("rotation", RAT)
    rng = np.random.default_rng(8)

    def queries(m: float, distance: float) -> np.ndarray:
        spread = rng.uniform(0.0, 0.02, (6, 3))
        return np.column_stack([m + spread[:, 0], np.full(6, 0.27), 0.03 + 10 * spread[:, 1],
                                distance + spread[:, 2]])  # fmt: skip

    first, other = queries(0.05, 0.2), queries(0.25, 0.6)
    for x in (first, other, first, np.vstack([first, other])):
        apart = np.vstack([x, x[:1] + [1e-3, 1e-3, 0.0, 1e-3]])
        np.testing.assert_allclose(table.interpolate_points(x),
                                   table.interpolate_points(apart)[: len(x)], rtol=1e-13,
                                   atol=1e-13)  # fmt: skip


# ----------------------------------------------------------------------------------------
# 6. input errors
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(("options", "name", "value"), [
    ({"taper": 0.5}, "taper", "0.5"),
    ({"taper": math.nan}, "taper", "nan"),
    ({"taper": 15.0, "distance_max": 1.0}, "distance_max", "1.0"),
    ({"taper": 15.0, "distance_max": -0.1}, "distance_max", "-0.1"),
    ({"taper": 15.0, "distance_nodes": 3}, "distance_nodes", "3"),
    ({"curvature": math.inf}, "curvature", "inf"),
])  # fmt: skip
def test_tapered_table_specs_are_validated_naming_field_and_value(options, name, value):
    with pytest.raises(TactileInputError) as err:
        TableSpec("rotation", **options)
    assert isinstance(err.value, ValueError)
    assert str(err.value).startswith(f"{name}:") and str(err.value).endswith(f"got {value}")


def test_the_half_resolution_tapered_grid_has_the_distance_axis():
    spec = scaled_spec("rotation", RESOLUTION, RAT.taper)
    assert spec == TableSpec("rotation", radius_nodes=7, mu_nodes=4, control_nodes=26,
                             taper=15.0, distance_nodes=11)  # fmt: skip
    assert spec.has_distance and spec.shape == (7, 4, 26, 11, 4)
    assert not TableSpec("rotation").has_distance and len(TableSpec("rotation").axes) == 3
    assert TableSpec("rotation", curvature=-0.5).has_distance


# ----------------------------------------------------------------------------------------
# regressions
# ----------------------------------------------------------------------------------------


def test_exact_loads_simulate_a_full_cone():
    """taper = inf (a cone to a point) passes the scene schema, and the exact model
    simulates it with finite frames."""
    _post("rotation", Whisker(RAT.length, RAT.EI, taper=math.inf), n=3, end=0.03)


def test_the_tapered_polish_converges_past_a_quarter_turn_of_the_contact():
    """A state in the table (a wide post whisked 1.17 rad) whose contact tangent has
    turned past -pi/2 - atan(mu): the reference solves it from the table's guess, and so
    does the polish, whose guess of theta_c must be on the same turn (not 2 pi off)."""
    table = _rat_table("rotation")
    m, mu, control, d = 0.5062, 0.0246, 1.1726, 0.1903
    guess = table.interpolate(m, mu, control, d)[0]
    assert np.all(np.isfinite(guess))
    (dx, dy), _ = OFFSETS["rotation"](control, m)
    slope = 1.0 - 1.0 / RAT.taper
    ref = solve_tangent_contact((0.0, 0.0, 0.0), (1.0 + dx, m + dy), m, 1.0 / d,
                                (guess[2], guess[0], guess[1], guess[3]), mu_eff=mu,
                                stiffness=lambda s: (1.0 - slope * d * s) ** 4,
                                rtol=1e-12)  # fmt: skip
    assert ref.success and ref.contact_angle < -0.5 * math.pi - math.atan(mu)
    got = np.stack(table.evaluate(m, mu, control, d), axis=1)
    want = np.array([[ref.Fx, ref.Fy, ref.M, ref.contact_arc_length]])
    assert _relative(got, want).max() <= 1e-9
