"""The whisker's parameters in SI units: length, stiffness, taper, rest curvature.

A :class:`Whisker` is a frozen value: built from its length and base stiffness, from a
material (:meth:`Whisker.from_material`) or from a preset (:data:`PRESETS`), and
validated on construction. Its nondimensional shape for the mechanics is
:attr:`Whisker.profile` (``s`` in units of ``L_w``); converting loads to SI is
:mod:`tactile.units`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tactile.errors import (
    TactileInputError,
    TactileTypeError,
    check_finite,
    check_positive,
    check_real,
)
from tactile.mechanics.profile import Profile
from tactile.mechanics.touch import RestArc, RestCurve

__all__ = ["Whisker", "PRESETS"]


@dataclass(frozen=True)
class Whisker:
    """A whisker in SI units: uniform and straight unless tapered or curved.

    Parameters
    ----------
    length : float
        Whisker length ``L_w``, m.
    EI : float
        Bending stiffness at the base, N·m².
    taper : float
        Base/tip section radius ratio ``>= 1`` of a linear taper (``EI`` falls as the
        radius to the fourth power); ``1``: uniform; ``math.inf``: a cone to a point.
    rest_curvature : float or tuple of float
        Curvature of the unloaded whisker, 1/m (positive: curling counter-clockwise from
        the clamped tangent): a constant, or samples (``>= 2``) at evenly spaced arc
        lengths from the base to the tip, interpolated by a cubic spline
        (:func:`tactile.mechanics.profile.spline`). Samples that are all equal are
        stored as their constant, which has closed forms.
    stiffness : tuple of float
        A general ``EI(s)``: samples of ``EI(s) / EI`` (``>= 2``, the first ``1``, the
        spline ``> 0``) at evenly spaced arc lengths from the base to the tip, in place of
        a linear taper (``taper`` then 1). Empty: the taper's ``EI(s)``.

    Numbers are stored as floats; a bool or a string where a number belongs raises
    :class:`tactile.errors.TactileTypeError` (a TypeError), a value out of range
    :class:`tactile.errors.TactileInputError`, each naming the field.
    """

    length: float
    EI: float
    taper: float = 1.0
    rest_curvature: float | tuple[float, ...] = 0.0
    stiffness: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "length", check_positive("length", self.length))
        object.__setattr__(self, "EI", check_positive("EI", self.EI))
        object.__setattr__(self, "taper", _taper(self.taper))
        if isinstance(self.rest_curvature, tuple | list | np.ndarray):
            k = _samples("rest_curvature", self.rest_curvature)
            object.__setattr__(self, "rest_curvature", k[0] if len(set(k)) == 1 else k)
        else:
            k0 = check_finite("rest_curvature", self.rest_curvature)
            object.__setattr__(self, "rest_curvature", k0)
        if not isinstance(self.stiffness, tuple | list | np.ndarray):
            raise TactileTypeError(
                f"stiffness: must be a sequence of numbers, got {self.stiffness!r}"
            )
        if len(self.stiffness):  # a list (from JSON) becomes a tuple too
            ei = _samples("stiffness", self.stiffness)
            object.__setattr__(self, "stiffness", () if set(ei) == {1.0} else ei)
        else:
            object.__setattr__(self, "stiffness", ())
        self.profile  # noqa: B018 - validates taper, rest_curvature and stiffness

    @property
    def uniform(self) -> bool:
        """Uniform and straight: the closed-form contact core applies."""
        return self.taper == 1.0 and self.rest_curvature == 0.0 and not self.stiffness

    @property
    def sampled(self) -> bool:
        """Whether the rest curvature is sampled (not constant)."""
        return isinstance(self.rest_curvature, tuple)

    def relative_curvature(self, side: int = 1) -> float | tuple[float, ...]:
        """The rest curvature in ``1/L_w`` as an obstacle on ``side`` sees it (``+1``
        left; ``-1``: the mirror image, the curvature negated)."""
        if isinstance(self.rest_curvature, tuple):
            return tuple(side * k * self.length for k in self.rest_curvature)
        return side * self.rest_curvature * self.length

    @property
    def profile(self) -> Profile:
        """The nondimensional :class:`tactile.mechanics.profile.Profile` (``s`` in ``L_w``)."""
        return self.side_profile(1)

    def side_profile(self, side: int) -> Profile:
        """:attr:`profile` as an obstacle on ``side`` sees it (``-1``: the curvature
        negated, the mirror image)."""
        return Profile.of(self.taper, self.relative_curvature(side), self.stiffness)

    def rest_shape(self, side: int = 1) -> RestArc | RestCurve:
        """The unloaded centreline in metres as an obstacle on ``side`` sees it:
        :class:`tactile.mechanics.touch.RestArc` (constant curvature) or
        :class:`tactile.mechanics.touch.RestCurve` (sampled), cached."""
        return _rest_shape(self, side)

    @classmethod
    def from_material(
        cls, length: float, youngs_modulus: float, radius: float, *, taper: float = 1.0,
        rest_curvature: float = 0.0,
    ) -> Whisker:  # fmt: skip
        """A solid circular section: ``EI = E * pi r^4 / 4`` (``r`` at the base).

        Parameters
        ----------
        length : float
            m.
        youngs_modulus : float
            Pa.
        radius : float
            Section radius at the base, m.
        taper, rest_curvature : float
            As the class.
        """
        e = check_positive("youngs_modulus", youngs_modulus)
        r = check_positive("radius", radius)
        try:
            EI = e * math.pi * r**4 / 4.0
        except OverflowError:  # r**4 beyond the float range
            EI = math.inf
        if not 0.0 < EI < math.inf:
            raise TactileInputError(
                f"radius: EI = E pi r^4 / 4 is not a positive finite number for "
                f"youngs_modulus {youngs_modulus!r}, got radius {radius!r}"
            )
        return cls(length, EI, taper, rest_curvature)

    @classmethod
    def preset(cls, name: str, length: float | None = None) -> Whisker:
        """A whisker from :data:`PRESETS` (``length`` overrides the preset's), m."""
        if not isinstance(name, str):
            raise TactileTypeError(f"preset: one of {sorted(PRESETS)}, got {name!r:.80}")
        if name not in PRESETS:
            raise TactileInputError(f"preset: one of {sorted(PRESETS)}, got {name!r}")
        e, radius, taper, default_length = PRESETS[name]
        return cls.from_material(default_length if length is None else length, e, radius,
                                 taper=taper)  # fmt: skip


def _taper(value: object) -> float:
    """``taper`` as a float: a real number ``>= 1``, or ``inf`` (a cone to a point)."""
    x = check_real("taper", value)
    if not x >= 1.0:  # nan too
        raise TactileInputError(f"taper: base/tip radius ratio must be >= 1, got {value!r}")
    return x


def _samples(name: str, values: Sequence[object] | NDArray[Any]) -> tuple[float, ...]:
    """``values`` as a tuple of at least 2 finite floats, or an error naming ``name``."""
    if isinstance(values, np.ndarray) and values.ndim != 1:
        raise TactileInputError(f"{name}: must be a 1-D sequence, got shape {values.shape}")
    out = tuple(check_finite(f"{name}[{i}]", v) for i, v in enumerate(values))
    if len(out) < 2:
        raise TactileInputError(f"{name}: need >= 2 samples, got {out!r}")
    return out


@lru_cache(maxsize=64)
def _rest_shape(whisker: Whisker, side: int) -> RestArc | RestCurve:
    """:meth:`Whisker.rest_shape` (a sampled shape builds its quadrature table once)."""
    if not isinstance(whisker.rest_curvature, tuple):  # constant: in 1/m as given, not 1/L_w
        return RestArc(side * float(whisker.rest_curvature))
    return Profile.conical(1.0, whisker.relative_curvature(side)).rest_shape(whisker.length)


#: Whisker presets: ``name -> (Young's modulus Pa, base section radius m, base/tip radius
#: ratio, default length m)``. Steel and nitinol are uniform robot whiskers; ``rat`` is a
#: conical rat-like vibrissa (E about 3.3 GPa, base radius about 100 um, ratio about 15;
#: Hires et al., eLife 2013), 30 mm long by default (rat whiskers are 20-50 mm).
PRESETS: dict[str, tuple[float, float, float, float]] = {
    "steel": (200e9, 0.25e-3, 1.0, 0.080),
    "nitinol": (75e9, 0.25e-3, 1.0, 0.080),
    "rat": (3.3e9, 100e-6, 15.0, 0.030),
}
