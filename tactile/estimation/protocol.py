"""The estimator protocol: what every obstacle estimator, built-in or not, implements.

An estimator is made by a factory from a :class:`Setup` (the whiskers' parameters, the
sensor noise, the friction coefficient if known) and is then fed :class:`Frame` s one at
a time, in time order: time, whisker id, base pose and the measured loads. At any time
:meth:`Estimator.estimates` returns its current belief, one :class:`ObstacleEstimate`
per obstacle it tracks, with a covariance where it has one. Nothing else is required::

    class Nearest:
        name = "nearest"

        def __init__(self, setup):
            self.setup, self.points = setup, []

        def observe(self, frame):
            ...

        def estimates(self):
            return [ObstacleEstimate(x=..., y=..., radius=None, ...)]

The built-in methods (:data:`tactile.estimation.methods.METHODS`) implement exactly this,
and :func:`run` drives any of them over a recording.

Units are SI in the world frame: m, rad, N, N·m.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Protocol, runtime_checkable

import numpy as np

from tactile.errors import TactileInputError, check_nonnegative
from tactile.estimation.signals import Frame, Frames, Noise
from tactile.whisker import Whisker

__all__ = [
    "Setup", "ObstacleEstimate", "Estimator", "Factory", "Estimates", "WHISKER_RANGE",
    "estimate_problem", "run", "run_factory",
]  # fmt: skip


#: The whisker lengths (m) and base bending stiffnesses (N·m²) an estimator accepts:
#: every whisker and whisker-like probe lies well inside, and within them the loads'
#: scales ``EI / L^2`` and ``EI / L`` of the nondimensional models, and loads within
#: :data:`tactile.estimation.signals.LIMITS` divided by them, are normal floating-point
#: numbers.
WHISKER_RANGE = {"length": (1e-4, 1e2), "EI": (1e-20, 1e6)}


@dataclass(frozen=True)
class Setup:
    """What an estimator knows before the first frame.

    Parameters
    ----------
    whiskers : tuple of tactile.whisker.Whisker
        Length (m) and ``EI`` (N·m²) of each whisker, indexed by the frames' whisker id;
        both within :data:`WHISKER_RANGE`.
    noise : tactile.estimation.signals.Noise
        Standard deviation of each load channel (N, N, N·m).
    mu : float or None
        Friction coefficient of whisker against obstacle when known; ``None`` asks the
        estimator to fit it (or to ignore it, if it cannot).

    Raises
    ------
    TypeError
        A whisker that is not a :class:`tactile.whisker.Whisker`, or a noise that is not a
        :class:`tactile.estimation.signals.Noise`.
    TactileInputError
        No whisker, a whisker out of :data:`WHISKER_RANGE`, or a negative ``mu``.
    """

    whiskers: tuple[Whisker, ...]
    noise: Noise
    mu: float | None = None

    def __post_init__(self) -> None:
        if not self.whiskers:
            raise TactileInputError("whiskers: need at least one whisker, got none")
        for i, w in enumerate(self.whiskers):
            if not isinstance(w, Whisker):
                raise TypeError(f"whiskers[{i}]: must be a tactile.whisker.Whisker, got "
                                f"{type(w).__name__}")  # fmt: skip
            for name, (lo, hi) in WHISKER_RANGE.items():
                v = getattr(w, name)
                if not lo <= v <= hi:
                    raise TactileInputError(
                        f"whiskers[{i}].{name}: must be in [{lo:g}, {hi:g}] "
                        f"{'m' if name == 'length' else 'N·m²'}, got {v!r}"
                    )
        if not isinstance(self.noise, Noise):
            raise TypeError(f"noise: must be a tactile.estimation.signals.Noise, got "
                            f"{type(self.noise).__name__}")  # fmt: skip
        if self.mu is not None:
            check_nonnegative("mu", self.mu)

    def whisker(self, wid: int) -> Whisker:
        """The parameters of whisker ``wid``."""
        if not 0 <= wid < len(self.whiskers):
            raise TactileInputError(
                f"whisker: id {wid} has no parameters (known: 0..{len(self.whiskers) - 1})"
            )
        return self.whiskers[wid]


@dataclass(frozen=True)
class ObstacleEstimate:
    """One obstacle as an estimator believes it to be (SI, world frame), or a track for
    which it has no valid estimate.

    Attributes
    ----------
    x, y : float
        Centre, m (NaN when :attr:`valid` is false).
    radius : float or None
        m, ``> 0``; ``None`` for a method that gives position only (and when not valid).
    mu : float or None
        Friction coefficient, ``>= 0``, when the method estimates it.
    covariance : ndarray or None
        Of ``(x, y[, radius[, mu]])`` in that order, for the components given: finite,
        symmetric and positive semi-definite.
    frames : int
        Frames that informed the estimate (or the track).
    t_first, t_last : float
        Time of the first and last of them, s.
    model : str
        The measurement model behind it (``"lookup-rotation"``, ``"lookup-translation"``,
        ``"exact"``, ``"classic"``, ``"inverse"``).
    reason : str or None
        Why the track has no valid estimate; ``None`` for a valid one. Made by
        :meth:`rejected`, which also clears the numbers.
    """

    x: float
    y: float
    radius: float | None
    mu: float | None
    covariance: np.ndarray | None
    frames: int
    t_first: float
    t_last: float
    model: str
    reason: str | None = None

    @property
    def valid(self) -> bool:
        """Whether this is an estimate (not a track the method could not estimate)."""
        return self.reason is None

    @classmethod
    def invalid(cls, reason: str, *, frames: int, t_first: float, t_last: float,
                model: str) -> ObstacleEstimate:  # fmt: skip
        """A track without a valid estimate: ``reason`` says why, and nothing looks
        measured (centre NaN, no radius, friction or covariance)."""
        return cls(x=math.nan, y=math.nan, radius=None, mu=None, covariance=None,
                   frames=frames, t_first=t_first, t_last=t_last, model=model,
                   reason=reason)  # fmt: skip

    def rejected(self, reason: str) -> ObstacleEstimate:
        """This track as :meth:`invalid`, for ``reason``."""
        return ObstacleEstimate.invalid(reason, frames=self.frames, t_first=self.t_first,
                                        t_last=self.t_last, model=self.model)  # fmt: skip

    def problem(self) -> str | None:
        """What makes the numbers no valid estimate (:func:`estimate_problem`), or
        ``None``; for an estimate already not :attr:`valid`, its :attr:`reason`."""
        return self.reason if self.reason is not None else estimate_problem(self)

    def checked(self) -> ObstacleEstimate:
        """This estimate, or, if its numbers are no valid estimate, the track as
        :meth:`invalid` with the reason (:func:`estimate_problem`)."""
        if self.reason is not None:
            return self
        why = estimate_problem(self)
        return self if why is None else self.rejected(why)

    def to_json(self) -> dict[str, Any]:
        """The JSON object of one obstacle (``null`` for every number an invalid track
        lacks)."""
        cov = None if self.covariance is None else np.asarray(self.covariance).tolist()
        ok = self.reason is None
        return {
            "valid": ok, "reason": self.reason,
            "x": self.x if ok else None, "y": self.y if ok else None,
            "radius": self.radius, "mu": self.mu, "covariance": cov, "frames": self.frames,
            "t_first": self.t_first, "t_last": self.t_last, "model": self.model,
        }  # fmt: skip


def estimate_problem(estimate: Any) -> str | None:
    """The first reason an estimate's numbers are no valid estimate, or ``None``.

    Valid: a finite centre; a radius, when given, finite and ``> 0``; a friction
    coefficient, when given, finite and ``>= 0``; a covariance, when given, of shape
    ``(k, k)`` for the ``k`` components given (``x, y[, radius[, mu]]``), finite,
    symmetric and positive semi-definite (both to rounding: ``1e-9`` of its largest
    entry or eigenvalue).

    Parameters
    ----------
    estimate : ObstacleEstimate or any object with its attributes

    Returns
    -------
    str or None
        One line naming the field and the value (lengths in mm).
    """
    x, y, r, mu = estimate.x, estimate.y, estimate.radius, estimate.mu
    if not (_finite(x) and _finite(y)):
        return f"centre: not finite, got ({x!r}, {y!r}) m"
    if r is not None:
        if not _finite(r):
            return f"radius: not finite, got {r!r} m"
        if not r > 0:
            return f"radius: must be > 0, got {1e3 * float(r):.6g} mm"
    if mu is not None and not (_finite(mu) and mu >= 0):
        return f"mu: must be finite and >= 0, got {mu!r}"
    if estimate.covariance is None:
        return None
    P = np.asarray(estimate.covariance, dtype=float)
    k = 2 + (r is not None) + (mu is not None)
    if P.shape != (k, k):
        return f"covariance: must have shape ({k}, {k}), got {P.shape}"
    if not np.all(np.isfinite(P)):
        return "covariance: not finite"
    scale = float(np.max(np.abs(P)))
    if np.any(np.abs(P - P.T) > 1e-9 * scale):
        return "covariance: not symmetric"
    least = float(np.linalg.eigvalsh(0.5 * (P + P.T))[0])
    if least < -1e-9 * scale:
        return f"covariance: not positive semi-definite, least eigenvalue {least:.3g}"
    return None


def _finite(v: Any) -> bool:
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


@runtime_checkable
class Estimator(Protocol):
    """The minimal interface of an obstacle estimator (module docstring)."""

    name: str

    def observe(self, frame: Frame) -> None:
        """Take one frame (frames come in time order: by time, then whisker id)."""

    def estimates(self) -> list[ObstacleEstimate]:
        """The current obstacle estimates."""


#: A factory makes an estimator from the setup.
Factory = Callable[[Setup], Estimator]


@dataclass(frozen=True, repr=False)
class Estimates:
    """An estimator's output over a recording, and what it cost.

    Attributes
    ----------
    method : str
        The estimator's name.
    obstacles : tuple of ObstacleEstimate
        Its estimates after the last frame, valid ones and tracks without a valid
        estimate (:attr:`ObstacleEstimate.valid`).
    frames : int
        Frames fed.
    seconds : float
        Wall time of the estimator's own work on them, s: feeding the frames and asking
        for the estimates, less the one-time costs in :attr:`setup_seconds`.
    setup_seconds : float
        One-time costs, s: building the estimator (its libraries' imports included),
        where it was built by :func:`run_factory`, and the lookup tables it loaded or
        built while it ran (an estimator reports those as its ``setup_seconds``
        attribute, when it has one).
    """

    method: str
    obstacles: tuple[ObstacleEstimate, ...]
    frames: int
    seconds: float
    setup_seconds: float = 0.0

    def __repr__(self) -> str:
        valid = sum(o.valid for o in self.obstacles)
        return (f"Estimates(method={self.method!r}, obstacles={valid} valid of "
                f"{len(self.obstacles)}, frames={self.frames}, "
                f"seconds={self.seconds:.3g}, setup_seconds={self.setup_seconds:.3g})")  # fmt: skip

    def to_json(self) -> dict[str, Any]:
        """The JSON document of ``tactile estimate``."""
        per = 1e6 * self.seconds / self.frames if self.frames else None
        return {
            "method": self.method,
            "obstacles": [o.to_json() for o in self.obstacles],
            "timing": {"frames": self.frames, "setup_seconds": self.setup_seconds,
                       "seconds": self.seconds, "per_frame_us": per},
        }


def run(estimator: Estimator, frames: Frames) -> Estimates:
    """Feed every frame to ``estimator`` in time order, then ask for its estimates.

    The frames go in their canonical order (:meth:`tactile.estimation.signals.Frames.
    in_time_order`: by time, then whisker id), so the result does not depend on how the
    rows of different whiskers are interleaved. Each :class:`ObstacleEstimate` is
    :meth:`~ObstacleEstimate.checked`: one whose numbers are no valid estimate (a
    negative radius, say) comes out as its track with ``valid`` false and the reason.

    Parameters
    ----------
    estimator : Estimator
        A fresh estimator.
    frames : Frames
        The recording.

    Returns
    -------
    Estimates
    """
    ordered = frames.in_time_order()
    feed = [ordered.frame(k) for k in range(len(ordered))]
    t0 = time.perf_counter()
    for f in feed:
        estimator.observe(f)
    out = tuple(e.checked() if isinstance(e, ObstacleEstimate) else e
                for e in estimator.estimates())  # fmt: skip
    seconds = time.perf_counter() - t0
    once = float(getattr(estimator, "setup_seconds", 0.0))
    return Estimates(estimator.name, out, len(frames), seconds - once, setup_seconds=once)


def run_factory(factory: Factory, setup: Setup, frames: Frames) -> Estimates:
    """Build an estimator from ``factory`` and :func:`run` it; the build is timed as
    setup (:attr:`Estimates.setup_seconds`).

    Parameters
    ----------
    factory : Factory
        Builds the estimator from ``setup``.
    setup : Setup
        The whiskers, noise and friction.
    frames : Frames
        The recording.

    Returns
    -------
    Estimates
    """
    t0 = time.perf_counter()
    estimator = factory(setup)
    built = time.perf_counter() - t0
    res = run(estimator, frames)
    return replace(res, setup_seconds=res.setup_seconds + built)
