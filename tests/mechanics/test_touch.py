"""First touch of a curved whisker's rest arc (:mod:`tactile.mechanics.touch`): the arc,
the touching disk, the clearance against a sampled arc, the closed-form inversions of
both motions, their straight limit and domain, and the mirror image of the other side.

Pure geometry, lengths in units of the whisker length: every oracle here is written out
with plain sines and cosines (or sampled), independently of the module's stable forms."""

import math

import numpy as np
import pytest

from tactile.estimation.onset import Anchor
from tactile.mechanics.profile import Profile
from tactile.mechanics.touch import (
    RestArc,
    RestCurve,
    arc,
    rest_gap,
    rotation_touch,
    touch_centre,
    translation_touch,
)

#: Rest curvatures of a whisker of length 1 (positive: curled toward the disk, which
#: then meets its concave side): both sides, a near-straight one and the straight one.
CURVATURES = [2.5, -2.5, 5.0, -5.0, 1e-9, -1e-9, 0.0]


def _plain_arc(kappa, s):
    """``p(s)`` and its tangent angle from the defining formulas (``kappa != 0``)."""
    return np.sin(kappa * s) / kappa, 2.0 * np.sin(0.5 * kappa * s) ** 2 / kappa, kappa * s


def _touching(rng, k, *, turn):
    """``k`` random ``(kappa, s0, R)`` on a whisker of length 1: ``|kappa s0| <= turn``,
    ``s0`` inside the whisker, ``kappa R <= 0.9`` (a disk that fits the concave side)."""
    kappa = rng.uniform(-3.0, 3.0, k)
    s0 = rng.uniform(0.05, 0.95, k)
    s0 = np.minimum(s0, turn / np.abs(kappa))
    radius = np.minimum(rng.uniform(0.01, 0.3, k), np.where(kappa > 0, 0.9 / kappa, np.inf))
    return kappa, s0, radius


# ----------------------------------------------------------------------------------------
# the arc and the touching disk
# ----------------------------------------------------------------------------------------


def test_arc_is_the_circle_of_the_rest_curvature():
    """``arc`` is ``(sin(kappa s), 2 sin^2(kappa s / 2)) / kappa`` (to rounding; ``1 -
    cos`` would cancel) on the circle of radius ``1/|kappa|`` about ``(0, 1/kappa)``, and
    for ``kappa s -> 0`` its Taylor series
    ``(s - kappa^2 s^3 / 6, kappa s^2 / 2 - kappa^3 s^4 / 24)`` to 2 ulp (the next terms
    are below ``1e-20`` relative at ``|kappa s| <= 1e-5``)."""
    rng = np.random.default_rng(1)
    kappa, s = rng.uniform(-6.0, 6.0, 200), rng.uniform(0.1, 1.0, 200)
    x, y = arc(kappa, s)
    px, py, _ = _plain_arc(kappa, s)
    np.testing.assert_allclose(x, px, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(y, py, rtol=1e-14, atol=1e-15)
    # Every point lies on the circle of radius 1/|kappa| about (0, 1/kappa).
    np.testing.assert_allclose(np.hypot(x, y - 1.0 / kappa), 1.0 / np.abs(kappa), rtol=1e-14)
    kappa, s = rng.uniform(-1.0, 1.0, 50) * 1e-5, rng.uniform(0.0, 1.0, 50)
    x, y = arc(kappa, s)
    np.testing.assert_allclose(x, s - kappa**2 * s**3 / 6.0, rtol=4.5e-16, atol=0)
    np.testing.assert_allclose(y, kappa * s**2 / 2.0 - kappa**3 * s**4 / 24.0, rtol=4.5e-16,
                               atol=0)  # fmt: skip
    x, y = arc(0.0, s)
    assert np.array_equal(x, s) and np.all(y == 0.0)


def test_the_touching_centre_is_one_radius_along_the_arcs_normal():
    """``touch_centre`` is ``p(s0) + R nu(kappa s0)`` (its simplified form to rounding), and
    that disk just touches the rest arc: ``rest_gap`` is 0 there, ``+d`` with the centre
    moved ``d`` outward along the normal and ``-d`` moved inward (the nearest point stays
    ``s0``: on the concave side ``R + d < 1/kappa``). Tolerance 1e-14: a few roundings of
    numbers of order 1."""
    rng = np.random.default_rng(2)
    kappa, s0, radius = _touching(rng, 300, turn=3.0)
    qx, qy = touch_centre(kappa, s0, radius)
    px, py, phi = _plain_arc(kappa, s0)
    np.testing.assert_allclose(qx, px - radius * np.sin(phi), rtol=0, atol=1e-15)
    np.testing.assert_allclose(qy, py + radius * np.cos(phi), rtol=0, atol=1e-15)
    d = 0.05 * radius
    for i in range(len(kappa)):
        k, n = kappa[i], np.array([-math.sin(phi[i]), math.cos(phi[i])])
        centres = np.array([qx[i], qy[i]]) + np.outer([0.0, d[i], -d[i]], n)
        gap = rest_gap(centres[:, 0], centres[:, 1], radius[i], 1.0, k)
        np.testing.assert_allclose(gap, [0.0, d[i], -d[i]], rtol=0, atol=1e-14)


@pytest.mark.parametrize("kappa", CURVATURES)
def test_rest_gap_is_the_clearance_of_the_sampled_arc(kappa):
    """Against the polyline through 1e5 + 1 points of the arc (sines and cosines): the
    distance to a set is 1-Lipschitz in the set's Hausdorff distance, and the chords lie
    within ``h^2 |kappa| / 8`` of the arc, so the two clearances differ by at most that
    (6e-11 here) plus rounding. Points all around the arc: beside it, behind the base, past
    the tip, near the centre of curvature."""
    n = 100_000
    s = np.linspace(0.0, 1.0, n + 1)
    if kappa == 0.0:
        vx, vy = s, np.zeros_like(s)
    else:
        vx, vy, _ = _plain_arc(kappa, s)
    a = np.stack([vx[:-1], vy[:-1]], axis=1)
    chord = np.diff(np.stack([vx, vy], axis=1), axis=0)
    lsq = np.einsum("ij,ij->i", chord, chord)
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(-0.4, 1.4, 120), rng.uniform(-0.9, 0.9, 120)])
    if abs(kappa) >= 1.0:  # and a few near the centre of curvature
        points = np.vstack([points, [0.0, 1.0 / kappa] + rng.normal(0.0, 0.02, (5, 2))])
    radius = 0.07
    got = rest_gap(points[:, 0], points[:, 1], radius, 1.0, kappa)
    want = np.empty(len(points))
    for i, p in enumerate(points):
        rel = p - a
        f = np.clip(np.einsum("ij,ij->i", rel, chord) / lsq, 0.0, 1.0)
        off = rel - f[:, None] * chord
        want[i] = np.sqrt(np.min(np.einsum("ij,ij->i", off, off))) - radius
    bound = (1.0 / n) ** 2 * abs(kappa) / 8.0 + 1e-13
    assert np.max(np.abs(got - want)) <= bound


# ----------------------------------------------------------------------------------------
# the closed-form first touch of each motion
# ----------------------------------------------------------------------------------------


def test_first_touch_inversions_recover_the_touching_arc_length():
    """Round trips through the touching centre ``q``: turning about the base keeps
    ``|q|``, so ``rotation_touch`` of ``L = sqrt(|q|^2 - R^2)`` is ``s0`` (up to a turn of
    0.95 pi); moving across keeps ``q_x``, so ``translation_touch`` of it is ``s0`` (up to a
    quarter turn less 5%). Tolerance 1e-12 relative: ``asin`` near 1 amplifies rounding
    by ``1 / cos`` of the half (quarter) turn, at most 13 (6.4) here."""
    rng = np.random.default_rng(4)
    kappa, s0, radius = _touching(rng, 2000, turn=0.95 * math.pi)
    qx, qy = touch_centre(kappa, s0, radius)
    L = np.sqrt(qx * qx + qy * qy - radius * radius)
    np.testing.assert_allclose(rotation_touch(kappa, L, radius), s0, rtol=1e-12)
    kappa, s0, radius = _touching(rng, 2000, turn=0.95 * 0.5 * math.pi)
    qx, _ = touch_centre(kappa, s0, radius)
    np.testing.assert_allclose(translation_touch(kappa, qx, radius), s0, rtol=1e-12)


def test_the_straight_limit_is_exact():
    """``kappa = 0``: the straight whisker's first touch, ``s0 = L`` (rotation) and
    ``s0 = q_x`` (translation), and the centre ``(s0, R)``, exactly; at ``kappa = 1e-12``
    their first-order terms, ``L (1 + kappa R / 2)`` and ``q_x (1 + kappa R)``; across the switch
    to the series at ``|x| = 1e-4``, ``asin(x) / x`` is its Taylor series
    ``1 + x^2/6 + 3 x^4/40 + 5 x^6/112`` (the next term is below 1e-17 for ``x <= 1e-2``)
    to 2 ulp."""
    rng = np.random.default_rng(5)
    L, R = rng.uniform(0.01, 1.0, 100), rng.uniform(0.001, 0.5, 100)
    assert np.array_equal(rotation_touch(0.0, L, R), L)
    assert np.array_equal(translation_touch(0.0, L, R), L)
    qx, qy = touch_centre(0.0, L, R)
    assert np.array_equal(qx, L) and np.array_equal(qy, R)
    # First order in kappa: the root sqrt(1 - kappa R) and the factor 1 / (1 - kappa R).
    k = 1e-12
    np.testing.assert_allclose(rotation_touch(k, L, R), L * (1.0 + 0.5 * k * R), rtol=1e-15)
    np.testing.assert_allclose(translation_touch(-k, L, R), L * (1.0 - k * R), rtol=1e-15)
    x = np.concatenate([np.geomspace(1e-8, 1e-2, 61), 1e-4 * (1.0 + np.array([-1e-9, 1e-9]))])
    series = 1.0 + x**2 / 6.0 + 3.0 * x**4 / 40.0 + 5.0 * x**6 / 112.0
    # rotation_touch(kappa, L, 0) = L asin(x) / x with x = kappa L / 2; translation_touch
    # (kappa, a, 0) = a asin(x) / x with x = kappa a.
    np.testing.assert_allclose(rotation_touch(2.0 * x, 1.0, 0.0), series, rtol=4.5e-16, atol=0)
    np.testing.assert_allclose(translation_touch(x, 1.0, 0.0), series, rtol=4.5e-16, atol=0)


def test_no_first_touch_is_nan():
    """Disks the rest arc cannot first touch: beyond a half turn of its reach in rotation
    (``|q| <= 2 sqrt(1 - kappa R) / kappa``), beyond a quarter turn in translation
    (``q_x <= (1 - kappa R) / kappa``), and, in rotation, larger than the circle of the
    concave side (``kappa R >= 1``). At the reach itself the touch is the half (quarter)
    turn, to the square root of the rounding ``asin`` sees there."""
    k, R = 2.0, 0.1
    reach = math.sqrt(1.0 - k * R)
    assert np.isnan(rotation_touch(k, 2.0 * reach / k * (1.0 + 1e-9), R))
    assert rotation_touch(k, 2.0 * reach / k, R) == pytest.approx(math.pi / k, rel=1e-7)
    assert np.isnan(translation_touch(k, reach**2 / k * (1.0 + 1e-9), R))
    assert translation_touch(k, reach**2 / k, R) == pytest.approx(0.5 * math.pi / k, rel=1e-7)
    assert np.isnan(rotation_touch(k, 0.3, 0.6))  # kappa R = 1.2
    with np.errstate(divide="ignore"):  # (the division by the zero root warns)
        assert np.isnan(rotation_touch(k, 0.3, 0.5))  # kappa R = 1
    # The convex side has no such limit: any disk on it is first touched.
    assert np.isfinite(rotation_touch(-k, 0.3, 5.0))
    assert np.isfinite(translation_touch(-k, 0.3, 5.0))


def test_translation_has_no_first_touch_of_a_disk_larger_than_the_concave_circle():
    """``kappa R > 1`` on the concave side: no disk that large touches the arc from the
    inside, so (module docstring) NaN, as in rotation."""
    assert np.isnan(translation_touch(1.0, 0.5, 2.0))


# ----------------------------------------------------------------------------------------
# the other side: the mirror image
# ----------------------------------------------------------------------------------------


def test_a_disk_on_the_right_is_the_mirror_image_of_the_other_curvature():
    """A disk touching the arc of curvature ``kappa`` from its right, at ``p(s0) - R
    nu(kappa s0)`` (sines and cosines), is the mirror image ``y -> -y`` of the one touching
    the arc of ``-kappa`` from its left, and ``rest_gap`` of the mirrored arc (curvature
    ``kappa``) is 0 there (to rounding, 1e-14)."""
    rng = np.random.default_rng(6)
    kappa, s0, radius = _touching(rng, 200, turn=2.0)
    px, py, phi = _plain_arc(kappa, s0)
    right = px + radius * np.sin(phi), py - radius * np.cos(phi)
    qx, qy = touch_centre(-kappa, s0, radius)
    np.testing.assert_allclose(right[0], qx, rtol=0, atol=1e-15)
    np.testing.assert_allclose(right[1], -qy, rtol=0, atol=1e-15)
    for i in range(len(kappa)):
        gap = rest_gap(right[0][i : i + 1], right[1][i : i + 1], radius[i], 1.0, kappa[i])
        assert abs(gap[0]) <= 1e-14


@pytest.mark.parametrize("kind", ["rotation", "translation"])
@pytest.mark.parametrize("curvature", [25.0, -25.0, 0.0])
def test_an_anchor_on_the_right_is_the_mirror_of_one_on_the_left(kind, curvature):
    """Mirroring the world (``y -> -y``) turns an anchor with the obstacle on the left of a
    whisker of curvature ``kappa0`` into one with it on the right of ``-kappa0``, the base
    angle and the onset coordinate negated: the centres are mirror images and the radii
    equal (to rounding), and the right one reads the mirrored centre back as the mirrored
    coordinates."""
    left = Anchor(kind, 1, (0.01, 0.02, 0.4), 0.04, RestArc(curvature))
    right = Anchor(kind, -1, (0.01, -0.02, -0.4), 0.04, RestArc(-curvature).side(-1))
    u = np.array([[math.log(0.6), 0.3, math.log(0.1)], [math.log(0.25), -0.1, math.log(0.4)]])
    mirrored = u * [1.0, -1.0, 1.0]
    c_left, r_left = left.to_world(u)
    c_right, r_right = right.to_world(mirrored)
    np.testing.assert_allclose(c_right, c_left * [1.0, -1.0], rtol=0, atol=1e-16)
    np.testing.assert_allclose(r_right, r_left, rtol=1e-15)
    np.testing.assert_allclose(right.from_world(c_left * [1.0, -1.0], r_left), mirrored,
                               rtol=0, atol=1e-13)  # fmt: skip


# ----------------------------------------------------------------------------------------
# A rest shape of any curvature (RestCurve): quadratures and Newton inversions
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("kappa", [2.5, -2.5, 1e-9])
def test_a_curve_of_constant_curvature_is_the_arc(kappa):
    """:class:`RestCurve` of a constant ``kappa0`` against the closed forms of
    :class:`RestArc`, on a length of 2 units (relative arc lengths, the tip's curvature
    past it): angles, touching centres, both first touches and the clearance, to
    rounding (1e-13)."""
    arc_, curve = RestArc(kappa / 2.0), RestCurve(lambda u: np.full(np.shape(u), kappa), 2.0)
    s = np.linspace(0.0, 3.0, 13)
    radius = np.linspace(0.01, 0.15, 13)
    np.testing.assert_allclose(curve.angle(s), arc_.angle(s), rtol=0, atol=1e-13)
    np.testing.assert_allclose(curve.curvature(s), arc_.curvature(s), rtol=1e-15)
    np.testing.assert_allclose(curve.centre(s, radius), arc_.centre(s, radius), rtol=0,
                               atol=1e-13)  # fmt: skip
    L = np.linspace(0.05, 1.6, 13)
    for touch in ("rotation_touch", "translation_touch"):
        np.testing.assert_allclose(getattr(curve, touch)(L, radius),
                                   getattr(arc_, touch)(L, radius), rtol=1e-13)  # fmt: skip
    x, y = np.array([0.3, 1.0, 1.8, 2.4, -0.2]), np.array([0.2, -0.1, 0.4, 0.3, 0.1])
    np.testing.assert_allclose(curve.gap(x, y, 0.05, 2.0), arc_.gap(x, y, 0.05, 2.0),
                               rtol=0, atol=1e-14)  # fmt: skip


def test_a_parabolas_curve_is_y_equals_a_x_squared_and_its_touches_solve_their_equations():
    """The rest shape of :meth:`Profile.parabola` lies on ``y = a x^2`` (its touching
    centres at ``R = 0``), its tangent angle is ``atan(2 a x)``, and its first touches
    solve their defining equations: ``|q(s0)|^2 = L^2 + R^2`` when turning, ``q_x(s0) =
    along`` when moving across, where the disk is tangent to the shape (clearance 0).
    Both sides (the mirror image curls the other way). The parabola's curvature is a
    spline of 2049 samples, whose error (``h^4``: 3e-13 at the default 513) is below
    rounding; tolerances 1e-13: the quadratures' rounding."""
    a = 0.6
    curve = Profile.parabola(a, n=2049).rest_shape()
    s = np.linspace(0.0, 1.0, 21)
    x, y = curve.centre(s, np.zeros_like(s))
    np.testing.assert_allclose(y, a * x**2, rtol=0, atol=1e-13)
    np.testing.assert_allclose(curve.angle(s), np.arctan(2.0 * a * x), rtol=0, atol=1e-13)
    L, R = np.linspace(0.1, 0.9, 9), np.linspace(0.01, 0.2, 9)
    for side in (1, -1):
        shape = curve.side(side)
        s0 = shape.rotation_touch(L, R)
        qx, qy = shape.centre(s0, R)
        np.testing.assert_allclose(qx**2 + qy**2, L**2 + R**2, rtol=1e-13)
        np.testing.assert_allclose(shape.gap(qx, qy, R, 2.0), 0.0, rtol=0, atol=1e-13)
        s1 = shape.translation_touch(L, R)
        qx, qy = shape.centre(s1, R)
        np.testing.assert_allclose(qx, L, rtol=1e-13)
        np.testing.assert_allclose(shape.gap(qx, qy, R, 2.0), 0.0, rtol=0, atol=1e-13)


def test_a_curve_beyond_its_reach_is_nan():
    """Past twice its length a :class:`RestCurve` has no points, and a first touch beyond
    that reach (or a disk behind the base in translation) is NaN, not a clipped
    answer."""
    curve = Profile.parabola(0.5).rest_shape()
    assert np.isnan(curve.angle(2.5)) and not np.isnan(curve.angle(1.9))
    assert np.all(np.isnan(curve.rotation_touch(np.array([5.0]), np.array([0.1]))))
    assert np.all(np.isnan(curve.translation_touch(np.array([-0.1]), np.array([0.1]))))
