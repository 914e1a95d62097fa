"""Scoring estimates: which estimate belongs to which true obstacle.

:func:`match` assigns estimates to true obstacles by the Hungarian method
(:func:`scipy.optimize.linear_sum_assignment`) on centre distance, within a gate. The
estimator benchmark (:mod:`tactile.bench.estimator`) scores with it, and so does the demo
(:mod:`tactile.demo`, without a gate). SI units: m.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["match"]

Array = NDArray[np.float64]


def match(truth: Array, estimates: Sequence[Any], gate: float) -> list[tuple[int, int, float]]:
    """Truth-to-estimate assignment of least total centre distance, within a gate.

    An estimate may be matched to an obstacle when its centre lies within ``gate`` of the
    obstacle's boundary (centre distance ``<= R + gate``), so a method that finds the
    contact point of a large post, about ``R`` from its centre, still estimates it.

    Parameters
    ----------
    truth : ndarray, shape (k, >= 3)
        True centres ``x, y`` and radii ``R`` (m) in the first three columns.
    estimates : sequence of ObstacleEstimate
        With ``x``, ``y`` (m).
    gate : float
        m.

    Returns
    -------
    list of (int, int, float)
        ``(truth index, estimate index, centre distance)`` of each matched pair.
    """
    from scipy.optimize import linear_sum_assignment

    if len(truth) == 0 or len(estimates) == 0:
        return []
    est = np.array([[e.x, e.y] for e in estimates], dtype=float)
    d = np.hypot(truth[:, None, 0] - est[None, :, 0], truth[:, None, 1] - est[None, :, 1])
    allowed = d <= truth[:, 2:3] + gate  # an invalid track (NaN centre) is never allowed
    if not allowed.any():
        return []
    # A pair outside the gate costs more than any assignment of allowed pairs, so it is
    # chosen only where nothing else is left, and is then dropped.
    big = float(np.max(d[allowed]) + 1.0) * (1.0 + len(truth) + len(estimates))
    rows, cols = linear_sum_assignment(np.where(allowed, d, big))
    return [(int(i), int(j), float(d[i, j])) for i, j in zip(rows, cols, strict=True)
            if allowed[i, j]]  # fmt: skip
