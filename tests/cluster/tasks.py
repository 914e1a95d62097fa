"""Task functions of the cluster tests, importable by a worker process (``tests`` is a
package, and the workers the tests start have the repository on their path)."""

import os
import time

import numpy as np

from tactile.errors import TactileInputError


def weighted(item: int, *, weights: np.ndarray) -> float:
    """A task that reads a shared array: ``item * sum(weights)``."""
    return float(item * weights.sum())


def refuse_three(item: int) -> int:
    """A task that raises a user error for the item 3."""
    if item == 3:
        raise TactileInputError(f"item: three is refused, got {item!r}")
    return item


def slow_square(item: int, *, seconds: float) -> tuple[int, int]:
    """A task that takes ``seconds``: the square of the item, and the worker's pid."""
    time.sleep(seconds)
    return item * item, os.getpid()


def die(item: int) -> int:
    """A task that kills its worker process."""
    os.kill(os.getpid(), 9)
    return item


def first_filter(item: int) -> str | None:
    """A task that reports the action of its first warning filter."""
    import warnings

    return warnings.filters[0][0] if warnings.filters else None
