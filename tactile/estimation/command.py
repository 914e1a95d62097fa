"""``tactile estimate``: a signals CSV in, the obstacles' JSON out.

What the command decides where the user leaves it open:

* **Whiskers**: ``--scene`` gives every whisker's length, ``EI``, taper and rest
  curvature (whisker id = the scene's order); ``--length``/``--ei`` give one uniform
  whisker's, used for every id.
* **Friction**: ``--mu`` fixes it; otherwise (``--fit-mu``, or neither) it is fitted.
  A scene's ``mu`` values are not used: an obstacle's own is what the robot does not
  know, and the whisker's is only the default for obstacles without one.
* **Noise**: ``--noise-force``/``--noise-moment`` (N, N·m); else the larger of the
  scene's sensor (noise and quantisation) and the noise estimated from the frames where
  nothing is touched (:func:`tactile.estimation.signals.estimate_noise`); else that
  estimate. A scene's known sensor bias is subtracted from the loads.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from tactile.errors import TactileInputError, check_positive
from tactile.estimation.methods import MethodConfig, factory
from tactile.estimation.protocol import WHISKER_RANGE, Setup, run_factory
from tactile.estimation.signals import NOISE_MIN, Frames, Noise, estimate_noise, read_signals
from tactile.whisker import Whisker

__all__ = ["estimate_file", "setup_for"]


def setup_for(
    frames: Frames,
    *,
    scene: Any = None,
    length: float | None = None,
    ei: float | None = None,
    mu: float | None = None,
    fit_mu: bool = False,
    noise_force: float | None = None,
    noise_moment: float | None = None,
) -> tuple[Setup, Frames]:
    """The estimator setup the command line describes (module docstring).

    Returns
    -------
    (Setup, Frames)
        The setup, and the frames with any known sensor bias removed.
    """
    if (scene is None) == (length is None or ei is None):
        raise TactileInputError("whiskers: give either --scene or both --length and --ei")
    if mu is not None and fit_mu:
        raise TactileInputError("--mu: give either --mu or --fit-mu, not both")
    if (noise_force is None) != (noise_moment is None):
        raise TactileInputError("--noise-force: give both --noise-force and --noise-moment")
    n_ids = int(frames.whisker.max()) + 1 if len(frames) else 1
    if scene is not None:
        whiskers = tuple(w.whisker for w in scene.whiskers)
        if n_ids > len(whiskers):
            raise TactileInputError(
                f"whisker: id {n_ids - 1} in the signals, but the scene has "
                f"{len(whiskers)} whisker(s)"
            )
        bias = np.asarray(scene.sensor.bias, dtype=float)
        if np.any(bias):
            frames = Frames(frames.t, frames.whisker, frames.base, frames.loads - bias)
    else:
        whiskers = (Whisker(_check_range("--length", length, "length"),
                            _check_range("--ei", ei, "EI")),) * n_ids  # fmt: skip
    if noise_force is not None and noise_moment is not None:
        sf, sm = (_check_noise("--noise-force", noise_force),
                  _check_noise("--noise-moment", noise_moment))  # fmt: skip
        noise = Noise((sf, sf, sm))
    elif scene is not None and (np.any(scene.sensor.noise) or np.any(scene.sensor.quantisation)):
        noise = Noise.from_sensor(scene.sensor, floor=estimate_noise(frames).array)
    else:
        noise = estimate_noise(frames)
    return Setup(whiskers, noise, mu), frames


def _check_range(name: str, value: float | None, field: str) -> float:
    """A whisker parameter of the command line, within :data:`WHISKER_RANGE` (``None``
    is refused)."""
    x = check_positive(name, value)
    lo, hi = WHISKER_RANGE[field]
    if not lo <= x <= hi:
        unit = "m" if field == "length" else "N·m²"
        raise TactileInputError(f"{name}: must be in [{lo:g}, {hi:g}] {unit}, got {value!r}")
    return x


def _check_noise(name: str, value: float) -> float:
    """A noise standard deviation: finite and at least :data:`NOISE_MIN`."""
    x = check_positive(name, value)
    if x < NOISE_MIN:
        raise TactileInputError(f"{name}: must be >= {NOISE_MIN:g}, got {value!r}")
    return x


def estimate_file(
    path: str | os.PathLike[str],
    *,
    method: str = "ukf",
    scene_path: str | os.PathLike[str] | None = None,
    config: MethodConfig | None = None,
    **options: Any,
) -> dict[str, Any]:
    """Read a signals CSV, run an estimator, return the command's JSON document.

    Parameters
    ----------
    path : path-like
        The signals CSV (only ``t, whisker, base_x, base_y, base_angle, fx, fy, m``).
    method : {"ukf", "lookup", "inverse", "classic"}
        The estimator.
    scene_path : path-like, optional
        Scene file for the whiskers' parameters, friction and sensor.
    config : MethodConfig, optional
        Estimator settings.
    **options
        ``length``, ``ei``, ``mu``, ``fit_mu``, ``noise_force``, ``noise_moment`` of
        :func:`setup_for`.

    Returns
    -------
    dict
        ``{"method", "obstacles": [...], "timing": {...}}`` (SI, world frame).
    """
    frames = read_signals(path)
    scene = None
    if scene_path is not None:
        from tactile.scene import load_scene

        scene = load_scene(scene_path)
    setup, frames = setup_for(frames, scene=scene, **options)
    return run_factory(factory(method, config), setup, frames).to_json()
