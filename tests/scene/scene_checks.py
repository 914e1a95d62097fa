"""Invariants of a scene sweep, shared by the scene tests and the scene property test."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from tactile.mechanics.multicontact import TOL
from tactile.scene import motion
from tactile.simulate import sweep_scene

#: Deepest a whisker's shape may reach into an obstacle, in units of its length.
PENETRATION_TOL = 1e-9


def at_rate(scene, k: int):  # type: ignore[no-untyped-def]
    """The scene sampled ``k`` times as often over the same span."""
    sensor = scene.sensor
    return replace(scene, sensor=replace(sensor, rate=sensor.rate * k,
                                         frames=(sensor.frames - 1) * k + 1))  # fmt: skip


def full_scale(signals) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Largest magnitude of ``fx, fy, m`` over a sweep, each at least the tiniest float."""
    loads = np.stack([signals.fx, signals.fy, signals.m], axis=1)
    return np.maximum(np.nanmax(np.abs(loads), axis=0, initial=0.0), np.finfo(float).tiny)


def sampling_gap(scene, k: int, sweeps=None) -> tuple[float, np.ndarray]:  # type: ignore[no-untyped-def]
    """The largest difference between a sweep and the same scene sampled ``k`` times as
    often, at the frames they share, per channel in units of its full scale; and the
    per-frame differences (shape (frames * whiskers,)). ``sweeps``: the two sweeps, if
    done already."""
    a, b = sweeps if sweeps is not None else (sweep_scene(scene), sweep_scene(at_rate(scene, k)))
    nw = len(scene.whiskers)
    rows = (np.arange(len(a.t)) // nw) * k * nw + np.arange(len(a.t)) % nw
    la = np.stack([a.fx, a.fy, a.m], axis=1)
    lb = np.stack([b.fx, b.fy, b.m], axis=1)[rows]
    diff = np.max(np.abs(la - lb) / full_scale(a), axis=1)
    both = (a.status == 0) & (b.status[rows] == 0)
    return float(np.max(diff[both], initial=0.0)), np.where(both, diff, 0.0)


def _clearance(shape: np.ndarray, centre: np.ndarray, radius: float) -> float:
    """Signed clearance of the points of a shape ``(k, 2)`` from a disk."""
    return float(np.min(np.hypot(shape[:, 0] - centre[0], shape[:, 1] - centre[1])) - radius)


def check_sweep(scene, s) -> dict[str, int]:  # type: ignore[no-untyped-def]
    """Assert a detailed sweep's invariants; return counts of what was checked.

    * every row is solved or marked (status 0 or 1), and an unsolved row has no loads;
    * no shape point (65 per whisker) of a solved row lies inside an obstacle by more
      than :data:`PENETRATION_TOL` of the whisker's length;
    * the base moment balances the contact forces: ``M = sum (p_i - b) x F_i``, and the
      base force is their sum (both to 1e-9 of the sweep's full scale, or ten times the
      frame-wise solver's tolerance in the whisker's units if larger).
    """
    nw = len(scene.whiskers)
    assert set(np.unique(s.status)) <= {0, 1}
    bad = s.status == 1
    assert np.all(np.isnan(s.m[bad]))
    times = s.t[::nw]
    centres = motion.obstacle_centres(scene.obstacles, times)  # (n, k, 2)
    radii = np.array([o.radius for o in scene.obstacles])
    pairs = 0
    for w in range(nw):
        length = scene.whiskers[w].length
        rows = np.arange(w, len(s.t), nw)
        base = np.stack([s.base_x[rows], s.base_y[rows]], axis=1)
        if not len(radii):
            continue
        dist = np.hypot(*(centres - base[:, None, :]).transpose(2, 0, 1)) - radii
        for f, j in zip(*np.nonzero(dist <= length), strict=True):
            if bad[rows[f]]:
                continue
            gap = _clearance(s.shapes[rows[f]], centres[f, j], radii[j])
            assert gap >= -PENETRATION_TOL * length, (w, float(times[f]), int(j), gap)
            pairs += 1
    scale = full_scale(s)
    c = s.contacts
    if len(c.row):
        r = c.row
        fx = np.bincount(r, c.fx, len(s.t))
        fy = np.bincount(r, c.fy, len(s.t))
        mom = np.bincount(r, (c.x - s.base_x[r]) * c.fy - (c.y - s.base_y[r]) * c.fx, len(s.t))
        cos, sin = np.cos(s.base_angle), np.sin(s.base_angle)
        ok = ~bad
        # Also never below ten times the frame-wise solver's residual tolerance, in the
        # row's own units (EI/L_w^2, EI/L_w): a grazing contact's tiny loads set a full
        # scale that the solver's absolute tolerance can exceed.
        ei = np.array([m.whisker.EI for m in scene.whiskers])[s.whisker]
        lw = np.array([m.whisker.length for m in scene.whiskers])[s.whisker]
        floor = 10.0 * TOL * ei / lw
        assert np.all(
            (np.abs(cos * fx + sin * fy - s.fx) <= np.maximum(1e-9 * scale[0], floor / lw))[ok]
        )
        assert np.all(
            (np.abs(-sin * fx + cos * fy - s.fy) <= np.maximum(1e-9 * scale[1], floor / lw))[ok]
        )
        assert np.all((np.abs(mom - s.m) <= np.maximum(1e-9 * scale[2], floor))[ok])
    return {"rows": len(s.t), "unsolved": int(bad.sum()), "pairs": pairs}
