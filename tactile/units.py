"""SI at the edge: conversion to and from the solver's units.

The mechanics compute with ``EI = 1`` and ``L = 1`` (``L`` the distance from the base to
the first contact). This module is the one place that converts: a :class:`Scale` maps
nondimensional results to newtons, newton-metres, joules and metres, and
:func:`contact_history` runs the contact core from SI inputs (a
:class:`tactile.whisker.Whisker` and its contact distance).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import (
    TactileInputError,
    TactileTypeError,
    check_nonnegative,
    check_positive,
)
from tactile.whisker import Whisker

__all__ = ["Scale", "SIHistory", "contact_history"]


@dataclass(frozen=True)
class Scale:
    """Units of the nondimensional solver for one contact distance and stiffness.

    Parameters
    ----------
    L : float
        Distance from the base to the first contact, m.
    EI : float
        Bending stiffness, N·m².
    """

    L: float
    EI: float

    def __post_init__(self) -> None:
        check_positive("L", self.L)
        check_positive("EI", self.EI)

    @property
    def force(self) -> float:
        """One nondimensional force in N: ``EI / L^2``."""
        return self.EI / self.L**2

    @property
    def moment(self) -> float:
        """One nondimensional moment (or energy) in N·m (J): ``EI / L``."""
        return self.EI / self.L


@dataclass(frozen=True)
class SIHistory:
    """A contact history in SI units (world frame, signs as in docs/mechanics.md).

    Attributes
    ----------
    control : ndarray, shape (n,)
        Base displacement (m) for translation, base rotation (rad) for rotation.
    phase : tuple of str
        ``"slide"``, ``"stick"`` or ``"tip"`` per state.
    Fx, Fy, normal_force, friction_force : ndarray, shape (n,)
        N.
    M : ndarray, shape (n,)
        N·m.
    contact_arc_length : ndarray, shape (n,)
        m.
    contact_angle : ndarray, shape (n,)
        rad.
    work, strain_energy, dissipated : ndarray, shape (n,)
        J.
    detachment_kind : str
        As :class:`tactile.mechanics.quasistatic.Detachment`.
    detachment_control, release_control : float or None
        m or rad.
    macro_friction : float or None
        Dimensionless.
    success : bool
        Whether every state met the solver's tolerance.
    message : str
        Termination message.
    """

    control: NDArray[np.float64]
    phase: tuple[str, ...]
    Fx: NDArray[np.float64]
    Fy: NDArray[np.float64]
    M: NDArray[np.float64]
    normal_force: NDArray[np.float64]
    friction_force: NDArray[np.float64]
    contact_arc_length: NDArray[np.float64]
    contact_angle: NDArray[np.float64]
    work: NDArray[np.float64]
    strain_energy: NDArray[np.float64]
    dissipated: NDArray[np.float64]
    detachment_kind: str
    detachment_control: float | None
    release_control: float | None
    macro_friction: float | None
    success: bool
    message: str


def contact_history(
    mode: str,
    whisker: Whisker,
    *,
    contact_distance: float,
    obstacle_radius: float,
    mu: float,
    at: ArrayLike | None = None,
    until: float | None = None,
    reverse_at: float | None = None,
) -> SIHistory:
    """Run the contact core from SI inputs and return SI results.

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode (see docs/mechanics.md).
    whisker : Whisker
        Length and stiffness.
    contact_distance : float
        ``L``, distance from the base to the first contact, m (``< whisker.length``).
    obstacle_radius : float
        ``R``, m (``>= 0``).
    mu : float
        Friction coefficient.
    at, until, reverse_at : optional
        Controls in m (translation) or rad (rotation), as for
        :func:`tactile.mechanics.quasistatic.sweep` (``until`` and ``reverse_at``
        ``> 0``; ``at`` in the order :func:`~tactile.mechanics.quasistatic.check_controls`
        takes).

    Returns
    -------
    SIHistory

    Raises
    ------
    TypeError
        (:class:`tactile.errors.TactileTypeError`) for an argument of the wrong type.
    TactileInputError
        For a bad value, naming the argument.
    """
    from tactile.mechanics.drive import MODES
    from tactile.mechanics.quasistatic import ContactProblem, check_controls, sweep

    if not isinstance(mode, str):
        raise TactileTypeError(f"mode: must be one of {sorted(MODES)}, got {mode!r:.80}")
    if mode not in MODES:
        raise TactileInputError(f"mode: must be one of {sorted(MODES)}, got {mode!r}")
    if not isinstance(whisker, Whisker):
        raise TactileTypeError(f"whisker: must be a Whisker, got {whisker!r:.80}")
    scale = Scale(check_positive("contact_distance", contact_distance), whisker.EI)
    if not scale.L < whisker.length:
        raise TactileInputError(
            f"contact_distance: must be < the whisker's length {whisker.length!r} m, "
            f"got {contact_distance!r}"
        )
    radius = check_nonnegative("obstacle_radius", obstacle_radius)
    until = None if until is None else check_positive("until", until)
    reverse_at = None if reverse_at is None else check_positive("reverse_at", reverse_at)
    targets = None if at is None else check_controls("at", at, reverse_at)
    to_nd = 1.0 / scale.L if mode == "translation" else 1.0

    def nd(x: float | None) -> float | None:
        return None if x is None else x * to_nd

    drive = MODES[mode](radius / scale.L, reverse_at=nd(reverse_at))
    problem = ContactProblem(drive, whisker.length / scale.L, mu)
    res = sweep(problem, until=nd(until), at=None if targets is None else targets * to_nd)
    pts = res.points

    def col(name: str, unit: float) -> NDArray[np.float64]:
        values: NDArray[np.float64] = np.array([getattr(p.loads, name) for p in pts]) * unit
        return values

    # A sweep with its energies (the default) has the work and the dissipation.
    work, dissipated = cast("tuple[NDArray[np.float64], NDArray[np.float64]]",
                            (res.work, res.dissipated))  # fmt: skip

    def si(x: float | None) -> float | None:
        return None if x is None else x / to_nd

    return SIHistory(
        control=np.array([p.control for p in pts]) / to_nd,
        phase=tuple(p.phase for p in pts),
        Fx=col("Fx", scale.force),
        Fy=col("Fy", scale.force),
        M=col("M", scale.moment),
        normal_force=col("normal_force", scale.force),
        friction_force=col("friction_force", scale.force),
        contact_arc_length=col("contact_arc_length", scale.L),
        contact_angle=col("contact_angle", 1.0),
        work=work * scale.moment,
        strain_energy=res.strain_energy * scale.moment,
        dissipated=dissipated * scale.moment,
        detachment_kind=res.detachment.kind,
        detachment_control=si(res.detachment.control),
        release_control=si(res.release_control),
        macro_friction=res.macro_friction,
        success=res.success,
        message=res.message,
    )
