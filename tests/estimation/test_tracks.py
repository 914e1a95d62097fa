"""Tracks that prove to be one post are merged (:func:`tactile.estimation.tracks.
merge_overlapping`)."""

from __future__ import annotations

import numpy as np
import pytest

from tactile.estimation.protocol import ObstacleEstimate
from tactile.estimation.tracks import merge_overlapping


def _est(x, y, r, sd, frames=10, t=(0.0, 1.0), model="exact"):  # type: ignore[no-untyped-def]
    cov = np.diag(np.square([sd, sd, 0.1 * r]))
    return ObstacleEstimate(x, y, r, None, cov, frames, t[0], t[1], model)


def test_overlapping_disks_fuse_by_inverse_covariance_weights():
    """Two estimates 1 um apart with 0.1 um spreads fail any gate, but their disks
    overlap: one post, at the weighted mean, with the pooled frames and times."""
    a = _est(0.080, 0.030, 0.004, 1e-7, frames=100, t=(1.0, 5.0))
    b = _est(0.080, 0.030 + 1e-6, 0.004, 2e-7, frames=30, t=(0.5, 4.0), model="lookup-rotation")
    far = _est(0.120, 0.060, 0.006, 1e-4)
    out = merge_overlapping([a, far, b])
    assert len(out) == 2 and out[1] is far
    m = out[0]
    w = np.array([1 / 1e-14, 1 / 4e-14])
    assert m.y == pytest.approx((w @ [0.030, 0.030 + 1e-6]) / w.sum(), abs=1e-15)
    assert m.covariance[1, 1] == pytest.approx(1 / w.sum(), rel=1e-9)
    assert (m.frames, m.t_first, m.t_last) == (130, 0.5, 5.0)
    assert m.model == "exact+lookup-rotation"


def test_disks_that_only_touch_or_lack_a_radius_stay_apart():
    a = _est(0.0, 0.0, 0.002, 1e-4)
    touching = _est(0.004, 0.0, 0.002, 1e-4)  # centres two radii apart
    no_radius = ObstacleEstimate(0.0, 0.0, None, None, np.eye(2) * 1e-8, 5, 0.0, 1.0, "classic")
    invalid = a.rejected("no fit")
    assert merge_overlapping([a, touching, no_radius, invalid]) == [a, touching, no_radius, invalid]


def test_merging_repeats_until_no_two_overlap():
    chain = [_est(0.0025 * i, 0.0, 0.002, 1e-4) for i in range(3)]  # each overlaps the next
    out = merge_overlapping(chain)
    assert len(out) == 1 and out[0].frames == 30
