"""Estimators' beliefs over time: sampled tracks and their covariance ellipses.

What a recording (:mod:`tactile.recording`) and a figure (:mod:`tactile.figures`) draw
of an estimate: the samples ``(t, method, estimates)`` of :func:`sample_beliefs`, each
estimate with ``x``, ``y`` (m), ``radius`` (m or ``None``) and ``covariance`` (of ``(x,
y, ...)``, m², or ``None``), like :class:`tactile.estimation.protocol.ObstacleEstimate`;
and the outline of a centre's covariance (:func:`covariance_outline`). numpy only.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from tactile.errors import TactileInputError

if TYPE_CHECKING:
    from tactile.estimation.protocol import Estimator, ObstacleEstimate
    from tactile.estimation.signals import Frames

__all__ = ["BELIEF_SAMPLES", "covariance_outline", "sample_beliefs", "read_estimate_json"]

#: About how many times :func:`sample_beliefs` asks for the estimates over a recording
#: (an estimator may spend a fit on each).
BELIEF_SAMPLES = 25
#: Points on a drawn covariance ellipse (the first and the last the same).
ELLIPSE_POINTS = 33


def covariance_outline(centre: Any, covariance: Any, sigmas: float) -> NDArray[np.float64] | None:
    """The ``sigmas``-sigma ellipse of a centre covariance, as a closed outline.

    Parameters
    ----------
    centre : array_like, shape (2,)
        m.
    covariance : array_like, shape (k, k), k >= 2, or None
        Of ``(x, y, ...)``: its leading 2 x 2 block is the centre's, m².
    sigmas : float
        Standard deviations: the outline is ``{c + sigmas * L u : |u| = 1}`` with
        ``L L^T`` the 2 x 2 block (through its eigen-decomposition).

    Returns
    -------
    ndarray, shape (ELLIPSE_POINTS, 2), or None
        m; ``None`` if there is no finite, positive-definite 2 x 2 block.
    """
    if covariance is None:
        return None
    P = np.asarray(covariance, dtype=float)
    if P.ndim != 2 or P.shape[0] < 2 or P.shape[1] < 2 or not np.all(np.isfinite(P[:2, :2])):
        return None
    values, vectors = np.linalg.eigh(0.5 * (P[:2, :2] + P[:2, :2].T))
    if values[0] <= 0.0:
        return None
    phi = np.linspace(0.0, 2.0 * np.pi, ELLIPSE_POINTS)
    unit = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    outline: NDArray[np.float64] = (
        np.asarray(centre, dtype=float) + sigmas * (unit * np.sqrt(values)) @ vectors.T
    )
    return outline


def sample_beliefs(
    estimator: Estimator, frames: Frames, *, samples: int = BELIEF_SAMPLES
) -> list[tuple[float, str, list[ObstacleEstimate]]]:
    """Feed every frame to a fresh estimator in time order, asking for its estimates on
    the way: about ``samples`` times, evenly over the frames, and after the last.

    Parameters
    ----------
    estimator : tactile.estimation.protocol.Estimator
        Fresh (nothing observed yet).
    frames : tactile.estimation.signals.Frames
        The recording.
    samples : int
        About how many samples, ``>= 1``.

    Returns
    -------
    list of (float, str, list of ObstacleEstimate)
        ``(t, estimator.name, estimates)``: the time of the last frame fed (s) and the
        valid estimates then (:meth:`~tactile.estimation.protocol.ObstacleEstimate.checked`).
    """
    if samples < 1:
        raise TactileInputError(f"samples: must be >= 1, got {samples!r}")
    ordered = frames.in_time_order()
    n = len(ordered)
    every = max(1, n // samples)
    out: list[tuple[float, str, list[ObstacleEstimate]]] = []
    for k in range(n):
        frame = ordered.frame(k)
        estimator.observe(frame)
        if (k + 1) % every == 0 or k == n - 1:
            valid = [e.checked() for e in estimator.estimates()]
            out.append((frame.t, estimator.name, [e for e in valid if e.valid]))
    return out


def read_estimate_json(path: str | os.PathLike[str]) -> tuple[str, list[ObstacleEstimate]]:
    """The method and the valid obstacles of a ``tactile estimate`` JSON document.

    Parameters
    ----------
    path : str or path-like
        The document (``{"method": ..., "obstacles": [{"valid", "x", "y", "radius",
        "covariance", ...}, ...]}``).

    Returns
    -------
    (str, list of ObstacleEstimate)
        The obstacles with ``valid`` true, checked (:func:`estimate_problem`).

    Raises
    ------
    TactileInputError
        If the file cannot be read or is not such a document (the message names the
        field: :func:`tactile.fileio.read_json`).
    """
    from tactile.estimation.protocol import ObstacleEstimate
    from tactile.fileio import read_json

    name = os.fspath(path)
    doc = read_json(path, "--estimate")
    if not isinstance(doc, dict) or not isinstance(doc.get("obstacles"), list):
        raise TactileInputError(f"--estimate: obstacles: expected the list of a 'tactile "
                                f"estimate' document in {name}")  # fmt: skip
    out = []
    for k, o in enumerate(doc["obstacles"]):
        where = f"--estimate: obstacles[{k}]"
        if not isinstance(o, dict):
            raise TactileInputError(f"{where}: must be an object, got {o!r:.40}")
        if not isinstance(o.get("valid"), bool):
            raise TactileInputError(f"{where}.valid: must be true or false, got "
                                    f"{o.get('valid')!r:.40}")  # fmt: skip
        if not o["valid"]:
            continue
        cov = o.get("covariance")
        try:
            covariance = None if cov is None else np.asarray(cov, dtype=float)
        except (TypeError, ValueError):
            raise TactileInputError(f"{where}.covariance: must be a square matrix of "
                                    f"numbers, got {cov!r:.40}") from None  # fmt: skip
        estimate = ObstacleEstimate(
            x=_coordinate(o, "x", where), y=_coordinate(o, "y", where),
            radius=_optional(o, "radius", where), mu=_optional(o, "mu", where),
            covariance=covariance, frames=int(_optional(o, "frames", where) or 0),
            t_first=_optional(o, "t_first", where) or 0.0,
            t_last=_optional(o, "t_last", where) or 0.0,
            model=str(o.get("model", "")),
        )  # fmt: skip
        problem = estimate.problem()
        if problem is not None:
            raise TactileInputError(f"{where}.{problem}")
        out.append(estimate)
    return str(doc.get("method", "estimate")), out


#: The largest magnitude of a number read from an estimate document (m, s): the signals'
#: limit on positions (:data:`tactile.estimation.signals.LIMITS`).
_LARGEST = 1e6


def _coordinate(o: dict[str, Any], field: str, where: str) -> float:
    """``o[field]`` as a finite number within :data:`_LARGEST`; a bad one names the
    field."""
    value = o.get(field)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TactileInputError(f"{where}.{field}: must be a number, got {value!r:.40}")
    if not (math.isfinite(value) and abs(value) <= _LARGEST):
        raise TactileInputError(f"{where}.{field}: must be finite and within "
                                f"{_LARGEST:g}, got {value!r}")  # fmt: skip
    return float(value)


def _optional(o: dict[str, Any], field: str, where: str) -> float | None:
    """:func:`_coordinate`, or ``None`` where the field is absent or null."""
    return None if o.get(field) is None else _coordinate(o, field, where)
