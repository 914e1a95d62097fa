"""A whisker's bending stiffness and rest curvature along its length (nondimensional).

Real whiskers taper and curve (Hires et al., eLife 2013). Along the arc length ``s``
(units of the whisker length ``L_w``, so ``s`` runs over ``[0, 1]``) a :class:`Profile`
gives

* ``stiffness(s) = EI(s) / EI_0``, relative to the base stiffness ``EI_0``;
* ``rest_curvature(s) = kappa0(s)``, the unloaded curvature in ``1/L_w``
  (positive: the whisker curls counter-clockwise, toward its left).

The elastica then reads ``theta' = kappa0(s) + m / EI(s)`` with the bending moment ``m``
(paper Eq. 5 with a rest curvature). ``Profile()`` is the uniform, straight whisker.
Both functions take and return arrays (``s`` of any shape).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError, check_finite, check_positive

__all__ = ["Profile"]

Function = Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class Profile:
    """Relative bending stiffness and rest curvature along the whisker.

    Parameters
    ----------
    stiffness : callable or None
        ``EI(s)/EI_0`` for ``s`` in ``[0, 1]`` (``L_w``); ``None``: uniform (1).
    rest_curvature : callable or None
        ``kappa0(s)`` in ``1/L_w``; ``None``: straight (0).
    label : str
        What the profile is, for messages and tables.
    cone : (float, float) or None
        ``(a, kappa0)`` when the profile is a linear taper ``EI = (1 - a s)^4`` with a
        constant rest curvature (:meth:`conical`), which
        :mod:`tactile.mechanics.conical` integrates in closed-form coordinates.
    """

    stiffness: Function | None = None
    rest_curvature: Function | None = None
    label: str = "uniform, straight"
    cone: tuple[float, float] | None = None

    @property
    def uniform(self) -> bool:
        """Whether this is the uniform, straight whisker (the closed-form core applies)."""
        return self.stiffness is None and self.rest_curvature is None

    @classmethod
    def conical(cls, ratio: float, rest_curvature: float = 0.0) -> Profile:
        """A linear taper of the section radius, base/tip ratio ``ratio``, so that
        ``EI(s) = (1 - (1 - 1/ratio) s)^4``; ``ratio = inf`` tapers to a point.

        Parameters
        ----------
        ratio : float
            Base radius over tip radius, ``>= 1`` (``math.inf``: a full cone).
        rest_curvature : float
            Constant ``kappa0`` (``1/L_w``).
        """
        r = float(ratio) if ratio == math.inf else check_positive("taper ratio", ratio)
        if r < 1.0:
            raise TactileInputError(f"taper ratio: base/tip radius must be >= 1, got {ratio!r}")
        slope = 1.0 - 1.0 / r
        k0 = check_finite("rest_curvature", rest_curvature)
        stiffness = None if slope == 0.0 else (lambda s: (1.0 - slope * np.asarray(s)) ** 4)
        curvature = None if k0 == 0.0 else (lambda s: np.full(np.shape(s), k0))
        label = "uniform" if slope == 0.0 else f"taper {r:g}"
        return cls(stiffness, curvature, label + (f", kappa0 {k0:g}" if k0 else ""), (slope, k0))

    @classmethod
    def samples(cls, s: ArrayLike, stiffness: ArrayLike | None = None,
                rest_curvature: ArrayLike | None = None) -> Profile:  # fmt: skip
        """A profile from tabulated values, linearly interpolated.

        Parameters
        ----------
        s : array_like, shape (n,)
            Increasing arc lengths covering ``[0, 1]`` (``L_w``).
        stiffness, rest_curvature : array_like, shape (n,), optional
            ``EI/EI_0 > 0`` and ``kappa0`` (``1/L_w``) at ``s``.
        """
        grid = np.asarray(s, dtype=float)
        if grid.ndim != 1 or len(grid) < 2 or np.any(np.diff(grid) <= 0):
            raise TactileInputError(f"s: must be increasing with >= 2 samples, got {s!r}")
        if grid[0] > 0.0 or grid[-1] < 1.0:
            raise TactileInputError(f"s: must cover [0, 1], got [{grid[0]:g}, {grid[-1]:g}]")

        def table(name: str, values: ArrayLike | None, positive: bool) -> Function | None:
            if values is None:
                return None
            v = np.asarray(values, dtype=float)
            if v.shape != grid.shape or not np.all(np.isfinite(v)):
                raise TactileInputError(f"{name}: need {len(grid)} finite values, got {values!r}")
            if positive and np.any(v <= 0):
                raise TactileInputError(f"{name}: must be > 0, got min {v.min():g}")
            return lambda x: np.interp(x, grid, v)

        return cls(table("stiffness", stiffness, True),
                   table("rest_curvature", rest_curvature, False), "tabulated")  # fmt: skip

    @classmethod
    def parabola(cls, a: float, n: int = 513) -> Profile:
        """The rest shape ``y = a x^2`` (Hires et al.), uniform stiffness.

        Parameters
        ----------
        a : float
            ``1/L_w``; the curvature at the base is ``2 a``.
        n : int
            Samples of the tabulated curvature.
        """
        a = check_finite("a", a)
        x = np.linspace(0.0, 1.5, 4 * n)  # past the x at which the arc length reaches 1
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(a * x**2)))])
        s = np.linspace(0.0, 1.0, n)
        xs = np.interp(s, arc, x)
        kappa = 2.0 * a / (1.0 + (2.0 * a * xs) ** 2) ** 1.5
        profile = cls.samples(s, rest_curvature=kappa)
        return cls(None, profile.rest_curvature, f"parabola a = {a:g}")

    def ei(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """``EI(s)/EI_0`` (ones if uniform)."""
        return np.ones_like(s) if self.stiffness is None else np.asarray(self.stiffness(s))

    def kappa0(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """``kappa0(s)`` (zeros if straight)."""
        if self.rest_curvature is None:
            return np.zeros_like(s)
        return np.asarray(self.rest_curvature(s))

    def scalar(self) -> tuple[Callable[[float], float] | None, Callable[[float], float] | None]:
        """Scalar versions of both functions, for :mod:`tactile.mechanics.reference`."""

        def lift(f: Function | None) -> Callable[[float], float] | None:
            return None if f is None else (lambda s: float(f(np.asarray(s, dtype=float))))

        return lift(self.stiffness), lift(self.rest_curvature)
