"""Typed exceptions for bad input, and the checks that raise them.

Every error that a user can cause is a subclass of :class:`ValueError` whose message names
the offending field and the value that arrived. Non-convergence is never an exception:
solvers return results with ``success``, ``status`` and ``message``. The one exception is
:class:`SolverStalled`: a frame that takes longer than its wall-clock budget ends the
sweep, so that no input can make it spin.
"""

from __future__ import annotations

import math

__all__ = [
    "TactileInputError", "SolverStalled", "check_finite", "check_positive", "check_nonnegative",
]  # fmt: skip


class TactileInputError(ValueError):
    """Invalid user input: the message names the field and the value."""


class SolverStalled(RuntimeError):
    """A solver spent longer than its documented wall-clock budget on one frame: the
    message names the whisker, the frame and the obstacle."""


def check_finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number.

    Parameters
    ----------
    name : str
        Field name used in the message.
    value : float
        The value to check.

    Returns
    -------
    float
        The coerced value.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TactileInputError(f"{name}: must be a real number, got {value!r}") from None
    if not math.isfinite(x):
        raise TactileInputError(f"{name}: must be finite, got {value!r}")
    return x


def check_nonnegative(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise unless it is finite and ``>= 0``."""
    x = check_finite(name, value)
    if x < 0:
        raise TactileInputError(f"{name}: must be >= 0, got {value!r}")
    return x


def check_positive(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise unless it is finite and ``> 0``."""
    x = check_finite(name, value)
    if x <= 0:
        raise TactileInputError(f"{name}: must be > 0, got {value!r}")
    return x
