"""The front door: scene → sweep → estimate → recording, and the canonical contact.

Each function here is a thin, validated entry to one stage of the pipeline; the stages
themselves live in :mod:`tactile.simulate`, :mod:`tactile.estimation`,
:mod:`tactile.recording` and :mod:`tactile.mechanics.quasistatic`. Every function is
re-exported at ``import tactile``.
"""

from __future__ import annotations

import os
import pathlib
from typing import TYPE_CHECKING, Any

from tactile.errors import TactileInputError, TactileTypeError

if TYPE_CHECKING:
    from tactile.estimation.methods import MethodConfig
    from tactile.estimation.protocol import Estimates
    from tactile.mechanics.quasistatic import SweepResult
    from tactile.scene.schema import Scene
    from tactile.simulate import Signals

__all__ = ["sweep", "estimate", "record", "contact"]


def sweep(
    scene: Scene,
    *,
    frames: int | None = None,
    detail: bool = False,
    noise: bool = True,
    progress: Any = None,
) -> Signals:
    """Sweep every whisker of a scene through its frames: what its sensor reads.

    Parameters
    ----------
    scene : Scene
        From :func:`tactile.load_scene` or :func:`tactile.default_scene`.
    frames : int, optional
        Only the first ``frames`` frames of the sensor's schedule.
    detail : bool
        Also keep every whisker's shape and every contact per row (needed by
        :func:`record`).
    noise : bool
        Apply the scene's sensor (bias, noise, quantisation; seeded by ``sensor.seed``).
        ``False`` gives the noise-free loads.
    progress : tactile.progress.Progress, optional
        A progress display, advanced once per whisker per frame.

    Returns
    -------
    Signals
        One row per frame and whisker (frame-major), SI units; see
        :class:`tactile.simulate.Signals` for the columns and their signs. Rows that no
        solver could solve have ``status`` 1 and NaN loads.
    """
    from tactile.simulate import measured, sweep_scene

    if not isinstance(noise, bool):
        raise TactileTypeError(f"noise: must be True or False, got {noise!r}")
    signals = sweep_scene(scene, frames=frames, detail=detail, progress=progress)
    return measured(signals, scene.sensor) if noise else signals


def estimate(
    signals: Signals | str | os.PathLike[str],
    scene: Scene | None = None,
    *,
    method: str = "ukf",
    length: float | None = None,
    ei: float | None = None,
    mu: float | None = None,
    fit_mu: bool = False,
    noise_force: float | None = None,
    noise_moment: float | None = None,
    config: MethodConfig | None = None,
) -> Estimates:
    """Estimate the obstacles (centre, radius, friction) from base signals.

    Only the base pose and the loads are read (``t, whisker, base_x, base_y,
    base_angle, fx, fy, m``); rows with ``status`` 1 are left out. The result does not
    depend on how the rows of different whiskers are interleaved.

    Parameters
    ----------
    signals : Signals or path-like
        From :func:`sweep`, or a signals CSV (``tactile sweep``'s columns).
    scene : Scene, optional
        Gives each whisker's length, ``EI``, taper and rest curvature (whisker id = the
        scene's order) and the sensor's noise and bias. Without it, give ``length`` and
        ``ei`` of one uniform whisker used for every id.
    method : {"ukf", "lookup", "inverse", "classic"}
        The estimator (docs/estimators.md).
    length, ei : float, optional
        Whisker length, m, and bending stiffness, N·m², when there is no ``scene``.
    mu : float, optional
        Fix the friction coefficient; otherwise it is fitted (an obstacle's friction is
        what the robot does not know).
    fit_mu : bool
        Fit the friction coefficient (the default when ``mu`` is not given).
    noise_force, noise_moment : float, optional
        Sensor noise standard deviations, N and N·m (both or neither); by default the
        scene's sensor and the noise measured on the frames without contact.
    config : MethodConfig, optional
        Estimator settings.

    Returns
    -------
    Estimates
        ``obstacles`` (each valid, or a track with the reason it has no estimate),
        the frames fed and the wall time.
    """
    from tactile.estimation.command import setup_for
    from tactile.estimation.methods import factory
    from tactile.estimation.protocol import run_factory
    from tactile.estimation.signals import INPUTS, Frames, read_signals
    from tactile.simulate import Signals

    if isinstance(signals, Signals):
        columns = signals.columns()
        frames = Frames.from_columns({name: columns[name] for name in (*INPUTS, "status")})
    elif isinstance(signals, (str, os.PathLike)):
        frames = read_signals(signals)
    else:
        raise TactileTypeError(
            f"signals: must be Signals (tactile.sweep) or a CSV path, got "
            f"{type(signals).__name__} {signals!r:.80}"
        )
    setup, frames = setup_for(frames, scene=scene, length=length, ei=ei, mu=mu, fit_mu=fit_mu,
                              noise_force=noise_force, noise_moment=noise_moment)  # fmt: skip
    return run_factory(factory(method, config), setup, frames)


def record(
    path: str | os.PathLike[str],
    scene: Scene,
    signals: Signals,
    *,
    force_scale: float | None = None,
) -> pathlib.Path:
    """Write a rerun recording (``.rrd``) of a sweep, atomically; open it with
    ``tactile view PATH``.

    Parameters
    ----------
    path : path-like
        Destination ending in ``.rrd``.
    scene : Scene
        The scene that was swept.
    signals : Signals
        From ``sweep(scene, detail=True)``.
    force_scale : float, optional
        Arrow length per unit force, m/N.

    Returns
    -------
    pathlib.Path
        The destination (entity paths and units: docs/cli.md, "Recordings").
    """
    from tactile.recording import write_recording

    return write_recording(path, scene, signals, force_scale=force_scale)


def contact(
    mode: str,
    radius: float,
    mu: float,
    length: float,
    *,
    until: float | None = None,
    at: Any = None,
    reverse_at: float | None = None,
) -> SweepResult:
    """The canonical contact: one uniform whisker driven against one round obstacle,
    from first touch to detachment (nondimensional: ``EI = 1``, ``L = 1``, the distance
    from the base to the first contact).

    Parameters
    ----------
    mode : {"translation", "rotation"}
        The base translates sideways past the obstacle, or rotates about the base point.
    radius : float
        Obstacle radius ``R/L``, ``>= 0``.
    mu : float
        Coulomb friction coefficient, ``>= 0``.
    length : float
        Whisker length ``L_w/L``, ``> 1``.
    until : float, optional
        Stop at this control (``L`` or rad).
    at : array_like, optional
        Controls to report exactly; with ``reverse_at``, rising then falling.
    reverse_at : float, optional
        Drive up to this control, then back to 0 (stick, then reversed slip).

    Returns
    -------
    tactile.mechanics.quasistatic.SweepResult
        ``points`` (loads per state: ``Fx, Fy`` on the base in ``EI/L^2``, ``M`` in
        ``EI/L``), the energies, the ``detachment`` (pull-off, slip-off) and whether it
        met its tolerance (``success``, ``message``).
    """
    from tactile.mechanics.drive import MODES
    from tactile.mechanics.quasistatic import ContactProblem, check_controls, sweep

    if not isinstance(mode, str) or mode not in MODES:
        raise TactileInputError(f"mode: must be one of {', '.join(MODES)}, got {mode!r}")
    if at is not None:
        at = check_controls("at", at, reverse_at)
    problem = ContactProblem(MODES[mode](radius, reverse_at=reverse_at), length, mu)
    return sweep(problem, until=until, at=at)
