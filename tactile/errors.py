"""Typed exceptions for bad input, and the checks that raise them.

Every error that a user can cause is a subclass of :class:`ValueError` whose message names
the offending field and the value that arrived; a value of the wrong type raises
:class:`TactileTypeError`, which is a :class:`TypeError` too. Non-convergence is never an
exception: solvers return results with ``success``, ``status`` and ``message``. The one
exception is :class:`SolverStalled`: a frame that takes longer than its wall-clock budget
ends the sweep, so that no input can make it spin.

The ``check_*`` functions are the one implementation of the scalar checks: a number is a
real number (``int``, ``float``, a numpy integer or floating scalar, or a 0-d array of
one), never a ``bool`` and never a string, and must be finite.
"""

from __future__ import annotations

import math
import numbers
from typing import TYPE_CHECKING, cast

if TYPE_CHECKING:
    from typing import SupportsFloat, TypeGuard

__all__ = [
    "TactileInputError", "TactileTypeError", "SolverStalled", "check_real", "check_finite",
    "check_positive", "check_nonnegative",
]  # fmt: skip


class TactileInputError(ValueError):
    """Invalid user input: the message names the field and the value."""


class TactileTypeError(TactileInputError, TypeError):
    """User input of the wrong type (a string or a bool for a number, say): both a
    :class:`TactileInputError` and a :class:`TypeError`."""


class SolverStalled(RuntimeError):
    """A solver spent longer than its documented wall-clock budget on one frame: the
    message names the whisker, the frame and the obstacle."""


def _is_real(value: object) -> TypeGuard[SupportsFloat]:
    """Whether ``value`` is a real number: not a bool, a string or a complex number.

    numpy's scalars register with :mod:`numbers` (``numpy.bool_`` does not), and a 0-d
    array is recognised by its ``ndim`` and ``dtype``, so that this module, imported by
    ``tactile --help``, does not import numpy.
    """
    if isinstance(value, bool):
        return False
    if isinstance(value, numbers.Real):
        return True
    dtype = getattr(value, "dtype", None)
    return getattr(value, "ndim", None) == 0 and getattr(dtype, "kind", None) in ("i", "u", "f")


def check_real(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise unless it is a real number (finite or not).

    Parameters
    ----------
    name : str
        Field name used in the message.
    value : object
        The value to check.

    Returns
    -------
    float
        The coerced value (``inf`` for an integer too large for a float).

    Raises
    ------
    TactileTypeError
        If ``value`` is not a real number (a bool, a string, ``None``, ...).
    """
    if not _is_real(value):
        raise TactileTypeError(f"{name}: must be a real number, got {value!r}")
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range
        return math.inf if cast(int, value) > 0 else -math.inf


def check_finite(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number.

    Parameters
    ----------
    name : str
        Field name used in the message.
    value : object
        The value to check.

    Returns
    -------
    float
        The coerced value.

    Raises
    ------
    TactileTypeError
        If ``value`` is not a real number.
    TactileInputError
        If it is not finite.
    """
    x = check_real(name, value)
    if not math.isfinite(x):
        raise TactileInputError(f"{name}: must be finite, got {value!r}")
    return x


def check_nonnegative(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise unless it is finite and ``>= 0``."""
    x = check_finite(name, value)
    if x < 0:
        raise TactileInputError(f"{name}: must be >= 0, got {value!r}")
    return x


def check_positive(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise unless it is finite and ``> 0``."""
    x = check_finite(name, value)
    if x <= 0:
        raise TactileInputError(f"{name}: must be > 0, got {value!r}")
    return x
