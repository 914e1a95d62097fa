"""Onset coordinates: the lookup's onset geometry, round trips, the analytic Jacobian."""

import numpy as np
import pytest

from tactile.estimation.model import classify_motion, onset_geometry
from tactile.estimation.onset import Anchor
from tactile.whisker import Whisker

from .conftest import WHISKER, whisk_frames

ANCHORS = [
    Anchor("rotation", 1, (0.01, -0.02, 0.3), 0.08),
    Anchor("rotation", -1, (0.0, 0.0, -1.2), 0.08),
    Anchor("translation", 1, (0.02, 0.01, 2.5), 0.08),
    Anchor("translation", -1, (-0.01, 0.03, -0.4), 0.08),
    # curved whiskers (kappa0 L_w = +-1, and sampled from 1.2 to 0.4): the first touch on
    # the rest shape, both sides
    *(
        Anchor(
            kind,
            side,
            (0.01, -0.02, 0.3),
            0.08,
            Whisker(0.08, 1e-6, rest_curvature=curvature).rest_shape(side),
        )
        for kind in ("rotation", "translation")
        for side in (1, -1)
        for curvature in (12.5, -12.5, (15.0, 10.0, 5.0))
    ),
]
U = np.array([[np.log(0.6), 0.35, np.log(0.1)], [np.log(0.3), -0.2, np.log(0.02)],
              [np.log(0.9), 0.05, np.log(0.5)]])  # fmt: skip


@pytest.mark.parametrize("anchor", ANCHORS)
def test_round_trip_and_the_lookups_onset_at_the_anchor_pose(anchor):
    centre, radius = anchor.to_world(U)
    assert np.allclose(anchor.from_world(centre, radius), U, rtol=0, atol=1e-12)
    # Seen from the anchor pose, the obstacle first touches the whisker at L = l e^u0,
    # with m = e^u2; the control there is the anchor's own onset.
    base = np.tile(anchor.base, (len(U), 1))
    L, m, control = onset_geometry(anchor.kind, anchor.side, centre, radius, base,
                                   anchor.rest)  # fmt: skip
    assert np.allclose(L, anchor.scale * np.exp(U[:, 0]), rtol=1e-12)
    assert np.allclose(m, np.exp(U[:, 2]), rtol=1e-12)
    expect = anchor.side * (anchor.base[2] - U[:, 1]) if anchor.kind == "rotation" else (
        -anchor.side * U[:, 1] * anchor.scale / L)  # fmt: skip
    assert np.allclose(control, expect, rtol=0, atol=1e-12)
    direct = anchor.lookup_onset(U, np.array([anchor.base]))
    assert np.allclose(direct[0], L) and np.allclose(direct[2][:, 0], control, atol=1e-12)


@pytest.mark.parametrize("anchor", ANCHORS)
def test_jacobian_is_the_derivative_of_the_map(anchor):
    def world(u):
        centre, radius = anchor.to_world(u)
        return np.array([*centre[0], radius[0], u[3]])

    h = 1e-6
    for u in np.concatenate([U, np.full((3, 1), 0.3)], axis=1):
        central = np.stack([(world(u + h * e) - world(u - h * e)) / (2 * h) for e in np.eye(4)],
                           axis=1)  # fmt: skip
        # central differences, step 1e-6: truncation ~h^2 and rounding ~eps/h of the
        # largest entry (1e-10); the analytic Jacobian within 1e-9 of it
        assert np.max(np.abs(anchor.jacobian(u) - central)) <= 1e-9 * np.max(np.abs(central))


def test_a_whisks_own_frames_need_no_world_detour():
    t, base, y, centre, R = whisk_frames(side=-1)
    motion = classify_motion(base, WHISKER.length)
    anchor = Anchor("rotation", -1, tuple(base[5]), WHISKER.length)
    u = anchor.from_world(centre, R)
    L, m, control = anchor.lookup_onset(u, base)
    ref = onset_geometry("rotation", motion.side, np.tile(centre, (len(base), 1)),
                         np.full(len(base), R), base)  # fmt: skip
    assert np.allclose(control[0], ref[2], atol=1e-12) and np.allclose(L[0], ref[0])
    moved = base.copy()
    moved[3, 0] += 1e-6  # the base point moved: not the anchor's motion
    assert anchor.lookup_onset(u, moved) is None


def test_bad_anchor_names_the_field():
    with pytest.raises(ValueError, match="kind: must be 'rotation' or 'translation'"):
        Anchor("path", 1, (0.0, 0.0, 0.0), 0.08)
    with pytest.raises(ValueError, match="side: must be"):
        Anchor("rotation", 0, (0.0, 0.0, 0.0), 0.08)


@pytest.mark.parametrize(("kind", "side", "mu"), [("rotation", 1, 0.25), ("rotation", -1, None),
                                                  ("translation", 1, None),
                                                  ("translation", -1, 0.25)])  # fmt: skip
def test_analytic_jacobian_is_the_central_difference_one(kind, side, mu):
    """The chain rule through the table's own derivatives gives the fits' Jacobian (to
    the interpolant's slope jumps between its cells, about 1e-6)."""
    from tactile.bench.suite import single_post
    from tactile.estimation.fit import Observation, Residuals, anchor_for
    from tactile.estimation.model import LookupModel
    from tactile.estimation.signals import Noise

    controls = np.linspace(0.004, 0.25, 40)
    t, base, y, centre, R = single_post(kind, L=0.05, m=0.1, mu=0.25, controls=controls,
                                        onset=0.7, side=side, whisker=WHISKER)  # fmt: skip
    obs = Observation(classify_motion(base[5:], WHISKER.length), WHISKER, t[5:], base[5:],
                      y[5:])  # fmt: skip
    anchor = anchor_for(obs)
    u = anchor.from_world(centre, R)[0] + [0.01, 0.002, 0.05]
    if mu is None:
        u = np.append(u, 0.27)
    noise = Noise(tuple(float(v) for v in 0.01 * np.abs(y).max(axis=0)))
    res = Residuals([obs], noise, LookupModel(), anchor, mu, prior_sd=1.0)
    analytic = res.jacobian(u)
    assert res._analytic(u) is not None
    central = res.jacobian(u, central=True)
    assert np.max(np.abs(analytic - central)) <= 1e-5 * np.max(np.abs(central))
