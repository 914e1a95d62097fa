"""The sensor model: what a whisker's base sensor reports, given the true loads.

A base sensor samples the loads ``(fx, fy, m)`` the whisker exerts on its base (N, N,
N·m; signs as in docs/mechanics.md, in whatever frame the caller reports them) at a
fixed rate. Each channel ``c`` reports

    y_c = q_c * round((x_c + b_c + sigma_c * n_c) / q_c),    n_c ~ N(0, 1) i.i.d.,

with bias ``b_c``, noise standard deviation ``sigma_c`` and quantisation step ``q_c``
(``q_c = 0``: no quantisation; ``round`` is numpy's round-half-to-even). The noise comes
from an explicit ``rng: np.random.Generator``, by default ``np.random.default_rng(seed)``
with the sensor's own seed, so a run is reproducible from the seed alone. All three
channels are always drawn, so changing one channel's ``sigma`` leaves the others' noise
unchanged.

numpy only: this module sits below the scene layer (:mod:`tactile.scene` builds a
:class:`Sensor` from a scene file).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError

__all__ = ["CHANNELS", "MAX_FRAMES", "Sensor", "frame_count", "measure"]

#: The channels of a base sensor, in the order of the last axis of every signal array.
CHANNELS = ("fx", "fy", "m")

#: The most frames a sensor may take (a guard against a typo such as ``rate = 1e12``).
MAX_FRAMES = 10**9


@dataclass(frozen=True)
class Sensor:
    """A base sensor: sampling, noise, bias and quantisation per channel.

    Build it from a scene file (:func:`tactile.scene.load_scene`), which validates every
    field; the constructor itself stores what it is given.

    Parameters
    ----------
    rate : float
        Sample rate, Hz. Frame ``k`` is taken at ``t_k = k / rate``.
    frames : int
        Number of frames, ``>= 1``.
    noise : tuple of 3 float
        Gaussian noise standard deviation per channel ``(fx, fy, m)``: N, N, N·m.
    bias : tuple of 3 float
        Constant offset per channel: N, N, N·m.
    quantisation : tuple of 3 float
        Quantisation step per channel (``0``: none): N, N, N·m.
    seed : int
        Seed of the default noise generator, ``np.random.default_rng(seed)``.
    """

    rate: float
    frames: int
    noise: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quantisation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seed: int = 0

    @property
    def duration(self) -> float:
        """Time of the last frame, s: ``(frames - 1) / rate``."""
        return (self.frames - 1) / self.rate

    def times(self) -> NDArray[np.float64]:
        """Frame times ``k / rate``, s, shape (frames,)."""
        return np.arange(self.frames, dtype=float) / self.rate

    def rng(self) -> np.random.Generator:
        """A fresh noise generator seeded with :attr:`seed`."""
        return np.random.default_rng(self.seed)


def frame_count(rate: float, duration: float) -> int:
    """Frames of a sensor at ``rate`` that covers ``[0, duration]``.

    ``floor(duration * rate) + 1``, with a relative tolerance of ``1e-9`` on the product
    so that ``duration = 0.29 s`` at ``100 Hz`` gives 30 frames, not 29.

    Parameters
    ----------
    rate : float
        Sample rate, Hz (positive).
    duration : float
        Time span to cover, s (non-negative).

    Returns
    -------
    int
        May exceed :data:`MAX_FRAMES`; callers check.
    """
    product = duration * rate
    if not math.isfinite(product):
        return MAX_FRAMES + 1
    return math.floor(product * (1.0 + 1e-9) + 1e-9) + 1


def measure(
    clean: ArrayLike, sensor: Sensor, rng: np.random.Generator | None = None
) -> NDArray[np.float64]:
    """The sensor's reading of clean signals: bias, Gaussian noise, then quantisation.

    Parameters
    ----------
    clean : array_like, shape (..., 3)
        True base loads ``(fx, fy, m)`` per frame (N, N, N·m), e.g. shape (n, 3) for one
        whisker or (n, w, 3) for ``w`` whiskers sharing the sensor model. NaN (a frame
        the simulator could not solve) reads as NaN.
    sensor : Sensor
        Noise, bias and quantisation per channel.
    rng : numpy.random.Generator, optional
        Source of the noise; default ``sensor.rng()`` (seeded from ``sensor.seed``).

    Returns
    -------
    ndarray, shape (..., 3)
        ``q * round((clean + bias + sigma * n) / q)`` per channel (module docstring).

    Examples
    --------
    >>> s = Sensor(rate=1000.0, frames=3, noise=(0.0, 0.0, 0.0), quantisation=(0.5, 0, 0))
    >>> measure([[0.2, 1.0, 2.0], [0.3, 1.0, 2.0], [0.8, 1.0, 2.0]], s)[:, 0]
    array([0. , 0.5, 1. ])
    """
    x = np.asarray(clean, dtype=float)
    if x.ndim < 1 or x.shape[-1] != len(CHANNELS):
        raise TactileInputError(f"clean: must have shape (..., 3), got shape {x.shape}")
    if np.any(np.isinf(x)):
        raise TactileInputError("clean: must be finite or NaN, got an infinite value")
    generator = sensor.rng() if rng is None else rng
    sigma = np.asarray(sensor.noise, dtype=float)
    step = np.asarray(sensor.quantisation, dtype=float)
    y = x + np.asarray(sensor.bias, dtype=float) + sigma * generator.standard_normal(x.shape)
    quantised = step > 0
    safe = np.where(quantised, step, 1.0)
    reading: NDArray[np.float64] = np.where(quantised, safe * np.round(y / safe), y)
    return reading
