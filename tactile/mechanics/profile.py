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
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError, check_finite, check_positive

if TYPE_CHECKING:
    from tactile.mechanics.touch import RestArc, RestCurve

__all__ = ["Profile", "spline"]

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
    cone : (float, float or callable, callable or None) or None
        The arguments ``(a, kappa0, stiffness)`` of :func:`tactile.mechanics.conical.
        integrate`, the fixed-step integrator: for a linear taper ``EI = (1 - a s)^4``
        (:meth:`conical`, ``stiffness`` ``None``) in closed-form coordinates, and for a
        sampled stiffness (:meth:`tabulated`, ``a = 0``) in ``s``, its spline evaluated
        at every stage. ``kappa0`` is the constant rest curvature, or the rest
        curvature's function when it is sampled.
    """

    stiffness: Function | None = None
    rest_curvature: Function | None = None
    label: str = "uniform, straight"
    cone: tuple[float, float | Function, Function | None] | None = None

    @property
    def uniform(self) -> bool:
        """Whether this is the uniform, straight whisker (the closed-form core applies)."""
        return self.stiffness is None and self.rest_curvature is None

    @classmethod
    def conical(cls, ratio: float, rest_curvature: float | tuple[float, ...] = 0.0) -> Profile:
        """A linear taper of the section radius, base/tip ratio ``ratio``, so that
        ``EI(s) = (1 - (1 - 1/ratio) s)^4``; ``ratio = inf`` tapers to a point.

        Parameters
        ----------
        ratio : float
            Base radius over tip radius, ``>= 1`` (``math.inf``: a full cone).
        rest_curvature : float or tuple of float
            Constant ``kappa0`` (``1/L_w``), or its samples (``>= 2``) at evenly spaced
            arc lengths from the base (``s = 0``) to the tip (``s = 1``), interpolated
            by :func:`spline`.
        """
        r = float(ratio) if ratio == math.inf else check_positive("taper ratio", ratio)
        if r < 1.0:
            raise TactileInputError(f"taper ratio: base/tip radius must be >= 1, got {ratio!r}")
        slope = 1.0 - 1.0 / r
        stiffness = None if slope == 0.0 else (lambda s: (1.0 - slope * np.asarray(s)) ** 4)
        kappa0, k0, shape = _curvature(rest_curvature)
        label = ("uniform" if slope == 0.0 else f"taper {r:g}") + shape
        return cls(stiffness, kappa0, label, (slope, k0, None))

    @classmethod
    def tabulated(cls, stiffness: tuple[float, ...],
                  rest_curvature: float | tuple[float, ...] = 0.0) -> Profile:  # fmt: skip
        """A stiffness sampled at evenly spaced arc lengths from the base (``s = 0``, the
        first sample ``1``) to the tip (``s = 1``), interpolated by :func:`spline` (which
        must stay ``> 0``), with a rest curvature as :meth:`conical` takes it.

        Parameters
        ----------
        stiffness : tuple of float
            ``EI/EI_0`` samples (``>= 2``).
        rest_curvature : float or tuple of float
            ``1/L_w``.
        """
        if len(stiffness) < 2:
            raise TactileInputError(f"stiffness: need >= 2 samples, got {stiffness!r}")
        ei = spline("stiffness", np.linspace(0.0, 1.0, len(stiffness)), stiffness)
        _check_stiffness(ei)
        if float(stiffness[0]) != 1.0:
            raise TactileInputError(f"stiffness: the base's sample must be 1 (EI is the "
                                    f"base's), got {stiffness[0]!r}")  # fmt: skip
        kappa0, k0, shape = _curvature(rest_curvature)
        return cls(ei, kappa0, f"EI sampled ({len(stiffness)}){shape}", (0.0, k0, ei))

    @classmethod
    def of(cls, taper: float = 1.0, rest_curvature: float | tuple[float, ...] = 0.0,
           stiffness: tuple[float, ...] = ()) -> Profile:  # fmt: skip
        """The profile of a whisker's parameters (:class:`tactile.whisker.Whisker`,
        :class:`tactile.estimation.lookup.TableSpec`): :meth:`tabulated` when the
        stiffness is sampled (``taper`` must then be 1), else :meth:`conical`."""
        if not stiffness:
            return cls.conical(taper, rest_curvature)
        if taper != 1.0:
            raise TactileInputError(f"taper: a sampled stiffness carries its own taper, "
                                    f"got taper {taper!r}")  # fmt: skip
        return cls.tabulated(stiffness, rest_curvature)

    @classmethod
    def samples(cls, s: ArrayLike, stiffness: ArrayLike | None = None,
                rest_curvature: ArrayLike | None = None) -> Profile:  # fmt: skip
        """A profile from tabulated values, interpolated by :func:`spline`.

        Parameters
        ----------
        s : array_like, shape (n,)
            Increasing arc lengths covering ``[0, 1]`` (``L_w``).
        stiffness, rest_curvature : array_like, shape (n,), optional
            ``EI/EI_0`` (its spline ``> 0`` on ``[0, 1]``) and ``kappa0`` (``1/L_w``) at
            ``s``.
        """
        grid = np.asarray(s, dtype=float)
        if grid.ndim != 1 or len(grid) < 2 or np.any(np.diff(grid) <= 0):
            raise TactileInputError(f"s: must be increasing with >= 2 samples, got {s!r}")
        if grid[0] > 0.0 or grid[-1] < 1.0:
            raise TactileInputError(f"s: must cover [0, 1], got [{grid[0]:g}, {grid[-1]:g}]")
        ei = None if stiffness is None else spline("stiffness", grid, stiffness)
        if ei is not None:
            _check_stiffness(ei)
        kappa0 = None if rest_curvature is None else spline("rest_curvature", grid, rest_curvature)
        return cls(ei, kappa0, "tabulated")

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
        s = np.linspace(0.0, 1.0, n)
        xs = s.copy()  # the abscissae of the arc lengths s, by Newton on the closed form
        for _ in range(_PARABOLA_NEWTON):
            root = np.hypot(1.0, 2.0 * a * xs)
            xs = xs - (_parabola_arc(a, xs, root) - s) / root
        kappa = 2.0 * a / (1.0 + (2.0 * a * xs) ** 2) ** 1.5
        return cls(None, spline("rest_curvature", s, kappa), f"parabola a = {a:g}")

    def ei(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """``EI(s)/EI_0`` (ones if uniform)."""
        return np.ones_like(s) if self.stiffness is None else np.asarray(self.stiffness(s))

    def kappa0(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """``kappa0(s)`` (zeros if straight)."""
        if self.rest_curvature is None:
            return np.zeros_like(s)
        return np.asarray(self.rest_curvature(s))

    def rest_shape(self, length: float = 1.0) -> RestArc | RestCurve:
        """The unloaded centreline, lengths in units of ``L_w / length``:
        :class:`tactile.mechanics.touch.RestArc` for a constant rest curvature (closed
        forms), else :class:`tactile.mechanics.touch.RestCurve`."""
        from tactile.mechanics.touch import RestArc, RestCurve

        if self.rest_curvature is None:
            return RestArc()
        if self.cone is not None and not callable(self.cone[1]):
            return RestArc(self.cone[1] / length)
        return RestCurve(self.rest_curvature, length)

    def scalar(self) -> tuple[Callable[[float], float] | None, Callable[[float], float] | None]:
        """Scalar versions of both functions, for :mod:`tactile.mechanics.reference`."""

        def lift(f: Function | None) -> Callable[[float], float] | None:
            return None if f is None else (lambda s: float(f(np.asarray(s, dtype=float))))

        return lift(self.stiffness), lift(self.rest_curvature)


def spline(name: str, s: NDArray[np.float64], values: ArrayLike) -> Function:
    """The cubic spline through ``(s, values)`` (not-a-knot ends; two samples: the line),
    extended as the end samples' values outside ``[s_0, s_-1]``.

    A spline is twice continuously differentiable, so the collocation's steps span many
    samples (:mod:`tactile.mechanics.collocation`), where linear interpolation would kink
    ``theta'`` at every sample and need a step for each. ``name`` names the values in
    the error for a wrong count or a non-finite value.
    """
    from scipy.interpolate import CubicSpline

    v = np.asarray(values, dtype=float)
    if v.shape != s.shape or not np.all(np.isfinite(v)):
        raise TactileInputError(f"{name}: need {len(s)} finite values, got {values!r}")
    curve = CubicSpline(s, v)
    lo, hi = float(s[0]), float(s[-1])
    return lambda x: curve(np.clip(x, lo, hi))


#: Newton steps of :meth:`Profile.parabola` (quadratic convergence from ``x = s``).
_PARABOLA_NEWTON = 30


def _parabola_arc(a: float, x: NDArray[np.float64],
                  root: NDArray[np.float64]) -> NDArray[np.float64]:  # fmt: skip
    """Arc length of ``y = a x^2`` from 0 to ``x``: ``(x root + asinh(2 a x) / (2 a)) / 2``
    with ``root = sqrt(1 + 4 a^2 x^2)`` (``x`` at ``a = 0``)."""
    if a == 0.0:
        return x
    return 0.5 * (x * root + np.arcsinh(2.0 * a * x) / (2.0 * a))


def _check_stiffness(ei: Function) -> None:
    """Refuse a stiffness spline that is not positive on ``[0, 1]`` (checked on a grid
    fine enough to see a dip between samples, 8193 points)."""
    low = float(np.min(ei(np.linspace(0.0, 1.0, 8193))))
    if not low > 0:
        raise TactileInputError(f"stiffness: must be > 0, got min {low:g}")


def _curvature(rest_curvature: float | tuple[float, ...]) -> tuple[Function | None, Any, str]:
    """A rest curvature as :meth:`Profile.conical` takes it: its function (``None``:
    straight), the constant or that function (for ``Profile.cone``), and a label."""
    if isinstance(rest_curvature, tuple):
        kappa0 = spline("rest_curvature", np.linspace(0.0, 1.0, len(rest_curvature)),
                        rest_curvature)  # fmt: skip
        return kappa0, kappa0, f", kappa0 sampled ({len(rest_curvature)})"
    k0 = check_finite("rest_curvature", rest_curvature)
    if k0 == 0.0:
        return None, k0, ""
    return (lambda s: np.full(np.shape(s), k0)), k0, f", kappa0 {k0:g}"
