"""The baselines on tapered and curved whiskers: the classic small-deflection stiffness of a
linear taper against quadrature and the cone's closed form, its inversion, and the per-frame
elastica inversion against the reference shooting solver."""

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import quad

from tactile.errors import TactileInputError
from tactile.estimation.baselines import (
    classic_point,
    contact_points,
    onset_distance,
    onset_line,
)
from tactile.mechanics import multicontact as mc
from tactile.mechanics.reference import solve_tangent_contact
from tactile.whisker import Whisker

LENGTH, EI = 0.030, 2.6e-7  # m, N·m² (a rat-like vibrissa)
TAPERS = [1.0, 5.0, 15.0, math.inf]


def _compliance(whisker, d):
    """``C(d) = int_0^d (d - s)^2 / EI(s) ds`` by quadrature, nondimensional (L_w, EI_0)."""
    ei = whisker.profile.ei
    value, _ = quad(lambda s: (d - s) ** 2 / float(ei(np.array(s))), 0.0, d,
                    epsabs=0.0, epsrel=1e-13)  # fmt: skip
    return value


def _onset_slope(kind, whisker, distance):
    """Small-deflection ``dM/dtheta`` (N·m/rad) or ``dM/du`` (N) of a point at ``distance``
    (m), from the quadrature compliance: ``d^2 / C`` and ``d / C``."""
    d = distance / whisker.length
    c = _compliance(whisker, d)
    if kind == "rotation":
        return d * d / c * whisker.EI / whisker.length
    return d / c * whisker.EI / whisker.length**2


def _onset_frames(kind, slope, *, noise=0.0, rng=None):
    """Base poses and moments ``M = -slope (control - onset)`` of a rotation about the
    origin (onset 0.2 rad) or a translation along the normal of a base at 0.3 rad."""
    control = np.linspace(0.0, 2e-3, 8)
    if kind == "rotation":
        base = np.stack([np.zeros(8), np.zeros(8), 0.2 + control], axis=1)
    else:
        nu = np.array([-math.sin(0.3), math.cos(0.3)])
        xy = np.array([0.01, -0.02]) + (1e-3 + control)[:, None] * nu
        base = np.column_stack([xy, np.full(8, 0.3)])
    moment = -slope * control
    if noise:
        moment = moment + noise * rng.standard_normal(8)
    return base, moment


def _onset_point(base, distance):
    """The point ``distance`` (m) along the whisker at onset (the first frame, here)."""
    th = base[0, 2]
    return base[0, :2] + distance * np.array([math.cos(th), math.sin(th)])


@pytest.mark.parametrize("d", [0.1, 0.3, 0.6, 0.9, 0.99])
def test_cone_compliance_matches_the_analytic_oracle(d):
    """EI = EI_0 (1 - s/L_w)^4: dM0/dtheta0 = 3 EI0 (L_w - d) / (L_w d), and in translation
    dM0/du = 3 EI0 (L_w - d) / (L_w d^2)."""
    cone = Whisker(LENGTH, EI, taper=math.inf)
    distance = d * LENGTH
    rotation = 3 * EI * (LENGTH - distance) / (LENGTH * distance)
    translation = 3 * EI * (LENGTH - distance) / (LENGTH * distance**2)
    assert _onset_slope("rotation", cone, distance) == pytest.approx(rotation, rel=1e-12)
    assert _onset_slope("translation", cone, distance) == pytest.approx(translation, rel=1e-12)


@pytest.mark.parametrize("taper", TAPERS)
@pytest.mark.parametrize("d", [0.05, 0.4, 0.8, 0.97])
def test_linear_taper_compliance_has_the_closed_form(taper, d):
    """C(d) = d^3 / (3 (1 - a d)) with a = 1 - 1/taper (the classic inversion's basis)."""
    a = 1.0 - 1.0 / taper
    closed = d**3 / (3.0 * (1.0 - a * d))
    assert _compliance(Whisker(LENGTH, EI, taper=taper), d) == pytest.approx(closed, rel=1e-12)


@pytest.mark.parametrize("kind", ["rotation", "translation"])
@pytest.mark.parametrize("taper", TAPERS)
@pytest.mark.parametrize("d", [0.15, 0.5, 0.9])
def test_classic_point_recovers_the_distance_of_a_tapered_whisker(kind, taper, d):
    whisker = Whisker(LENGTH, EI, taper=taper)
    distance = d * LENGTH
    base, moment = _onset_frames(kind, _onset_slope(kind, whisker, distance))
    point, cov = classic_point(kind, base, moment, whisker)
    along = np.hypot(*(point - _onset_point(base, 0.0)))
    assert along == pytest.approx(distance, rel=1e-9)
    assert np.allclose(point, _onset_point(base, distance), rtol=0, atol=1e-9 * distance)
    assert np.all(np.abs(cov) <= 1e-20)  # an exact line: sd below 1e-10 m


@pytest.mark.parametrize("kind", ["rotation", "translation"])
def test_classic_point_of_a_uniform_whisker_is_the_solomon_hartmann_formula(kind):
    """Taper 1: exactly r = 3 EI / |k| (rotation) or sqrt(3 EI / |k|) (translation) along
    the onset tangent, var_r = (dr/dk)^2 var_k, on noisy frames (a nonzero covariance)."""
    whisker = Whisker(LENGTH, EI, taper=1.0)
    slope = _onset_slope(kind, whisker, 0.4 * LENGTH)
    rng = np.random.default_rng(11)
    base, moment = _onset_frames(kind, slope, noise=1e-3 * slope * 2e-3, rng=rng)
    onset, k, cov_line = onset_line(kind, base, moment)
    var_onset, var_k = cov_line[0, 0], cov_line[1, 1]
    if kind == "rotation":
        r = 3.0 * EI / abs(k)
        var_r = r * r * var_k / k**2
        t = np.array([math.cos(onset), math.sin(onset)])
        origin, across = base[0, :2], r * r * var_onset
    else:
        r = math.sqrt(3.0 * EI / abs(k))
        var_r = 0.25 * r * r * var_k / k**2
        t = np.array([math.cos(0.3), math.sin(0.3)])
        nu = np.array([-t[1], t[0]])
        origin, across = base[0, :2] + (onset - float(nu @ base[0, :2])) * nu, var_onset
    n = np.array([-t[1], t[0]])
    point, cov = classic_point(kind, base, moment, whisker)
    assert np.array_equal(point, origin + r * t)
    assert np.array_equal(cov, var_r * np.outer(t, t) + across * np.outer(n, n))
    assert var_r > 0.0 and across > 0.0


@pytest.mark.parametrize("kind", ["rotation", "translation"])
@pytest.mark.parametrize("taper", [5.0, math.inf])
def test_classic_variance_is_the_slope_variance_through_dr_dslope(kind, taper):
    """t' P t = (dr/dk)^2 var_k, with dr/dk by central differences (scaling the moments
    scales the fitted slope and leaves the onset)."""
    whisker = Whisker(LENGTH, EI, taper=taper)
    slope = _onset_slope(kind, whisker, 0.6 * LENGTH)
    rng = np.random.default_rng(5)
    base, moment = _onset_frames(kind, slope, noise=1e-3 * slope * 2e-3, rng=rng)
    onset, k, cov_line = onset_line(kind, base, moment)
    angle = onset if kind == "rotation" else 0.3
    t = np.array([math.cos(angle), math.sin(angle)])

    def distance(scale):
        point, _ = classic_point(kind, base, scale * moment, whisker)
        return float(t @ point)

    eps = 1e-6
    dr_dk = (distance(1 + eps) - distance(1 - eps)) / (2 * eps * k)
    _, cov = classic_point(kind, base, moment, whisker)
    assert float(t @ cov @ t) == pytest.approx(dr_dk**2 * cov_line[1, 1], rel=1e-7)


@pytest.mark.parametrize("kind", ["rotation", "translation"])
def test_a_slope_below_the_tip_contact_stiffness_has_no_classic_point(kind):
    """Taper 5: a contact at the tip has dM/dtheta = 3 EI0 / (5 L_w) (rotation) or
    3 EI0 / (5 L_w^2) (translation); a softer onset would put the point beyond the tip.
    The uniform whisker keeps Solomon & Hartmann's formula there (a point beyond L_w)."""
    tapered, uniform = Whisker(LENGTH, EI, taper=5.0), Whisker(LENGTH, EI)
    tip = 3 * EI / (5 * LENGTH) if kind == "rotation" else 3 * EI / (5 * LENGTH**2)
    assert _onset_slope(kind, tapered, LENGTH) == pytest.approx(tip, rel=1e-12)
    softer = _onset_frames(kind, 0.999 * tip)
    assert classic_point(kind, *softer, tapered) is None
    point, _ = classic_point(kind, *_onset_frames(kind, 1.001 * tip), tapered)
    assert 0.99 * LENGTH < np.hypot(*(point - _onset_point(softer[0], 0.0))) < LENGTH
    point, _ = classic_point(kind, *softer, uniform)
    assert np.hypot(*(point - _onset_point(softer[0], 0.0))) > LENGTH


@pytest.mark.parametrize("frames", [8, 2], ids=["with a line", "without a line"])
def test_classic_point_refuses_a_curved_whisker(frames):
    curved = Whisker(LENGTH, EI, taper=5.0, rest_curvature=12.5)
    base, moment = _onset_frames("rotation", 1e-5)
    text = "whisker.rest_curvature: the classic estimate assumes a straight whisker, got 12.5 1/m"
    with pytest.raises(TactileInputError) as err:
        classic_point("rotation", base[:frames], moment[:frames], curved)
    assert isinstance(err.value, ValueError) and str(err.value) == text
    with pytest.raises(TactileInputError, match="whisker.rest_curvature"):
        onset_distance("translation", 1e-3, 0.0, curved)


def test_onset_distance_refuses_another_motion():
    with pytest.raises(TactileInputError, match="kind: must be 'rotation' or 'translation'"):
        onset_distance("whisk", 1e-3, 0.0, Whisker(LENGTH, EI))


def _reference_contact(whisker, s_touch, radius, angles):
    """A frictionless tangent contact: a disk touching the rest shape at ``s_touch`` (L_w)
    on its left, the base rotated through ``angles`` (multicontact), refined by the
    reference shooting solver. Nondimensional (L_w, EI_0)."""
    profile = whisker.profile
    rest = mc.free_state((0.0, 0.0, 0.0), profile)
    x, y, th, _ = mc.shape_at(rest, np.array([s_touch]))[0]
    centre = (x - radius * math.sin(th), y + radius * math.cos(th))
    disks = {0: mc.Disk(centre, radius, 0.0)}
    state = rest
    for angle in angles:
        res = mc.advance(state, (0.0, 0.0, float(angle)), disks)
        assert res.success, res.message
        state = res.state
    (c,) = state.contacts
    ei, k0 = profile.scalar()
    ref = solve_tangent_contact(state.base, centre, radius, 1.0,
                                (state.moment, *c.force, c.arc_length), side=c.side,
                                stiffness=ei, rest_curvature=k0)  # fmt: skip
    assert ref.success, ref.message
    return ref


@pytest.mark.parametrize("whisker", [
    Whisker(LENGTH, EI, taper=15.0),
    Whisker(LENGTH, EI, taper=math.inf),
    Whisker(LENGTH, EI, rest_curvature=10.0),
    Whisker(LENGTH, EI, taper=5.0, rest_curvature=-8.0),
], ids=["taper 15", "cone", "curved", "taper 5 curved"])  # fmt: skip
def test_contact_points_recover_the_reference_contact(whisker):
    """Exact base loads of a tapered or curved whisker (reference solver, rtol 1e-12) give
    back its contact arc length, point and tangent (RK4 at 1000 steps: about 1e-12 measured)."""
    ref = _reference_contact(whisker, 0.55, 0.04, np.linspace(0.0, 0.25, 6)[1:])
    th = ref.base_pose[2]
    c, s = math.cos(th), math.sin(th)
    force = np.array([c * ref.Fx + s * ref.Fy, -s * ref.Fx + c * ref.Fy])  # base frame
    loads = np.array([[*(force * EI / LENGTH**2), ref.M * EI / LENGTH]])
    dx, dy = np.subtract(ref.contact_point, ref.base_pose[:2])
    point = np.array([c * dx + s * dy, -s * dx + c * dy]) * LENGTH
    got = contact_points(loads, whisker, steps=1000)
    assert got.ok[0]
    assert got.arc_length[0] == pytest.approx(ref.contact_arc_length * LENGTH, rel=1e-10)
    assert np.hypot(*(got.point[0] - point)) <= 1e-10 * LENGTH
    assert got.angle[0] == pytest.approx(ref.whisker_angle - th, abs=1e-10)
    # the straight-whisker integration would not do: the profile matters at this accuracy
    straight = contact_points(loads, Whisker(LENGTH, EI), steps=1000)
    assert not np.isclose(straight.arc_length[0], got.arc_length[0], rtol=1e-6, atol=0)


def test_full_cone_never_evaluates_the_tip_stiffness():
    """EI(L_w) = 0: a moment that never vanishes (no contact) gives ok false, without a
    division by zero; a contact before the tip is still found."""
    cone = Whisker(LENGTH, EI, taper=math.inf)
    loads = np.array([[0.0, 0.0, 0.3 * EI / LENGTH], [0.0, -EI / LENGTH**2, -0.5 * EI / LENGTH]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = contact_points(loads, cone, steps=200)
    assert got.ok.tolist() == [False, True]
    assert np.all(np.isnan(got.point[0])) and math.isnan(got.arc_length[0])
    assert 0.0 < got.arc_length[1] < LENGTH
