"""Timing for the benchmarks: cold repeats, medians, progress lines.

Every benchmark times with :func:`timed`, so that each timed call starts from the same
state: the contact core's evaluation cache empty and the garbage of earlier work
collected.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["clear_caches", "progress_note", "timed"]


def progress_note(message: str) -> None:
    """A progress line for the benchmarks (terminal only, :func:`tactile.progress.note`)."""
    from tactile.progress import note

    note("bench", message)


def clear_caches() -> None:
    """Forget the fast path's memoised evaluations, so a timed repeat starts cold, and
    collect the garbage of what ran before, so a repeat does not pay for it (the cyclic
    collector's passes grow with every object still alive from earlier rows)."""
    from tactile.mechanics.contact import clear_cache

    clear_cache()
    gc.collect()


def timed(fn: Callable[..., Any], repeats: int) -> tuple[float, Any]:
    """Median wall time (s) of ``repeats`` cold calls ``fn()``, and the last result (a
    lambda may bind what it times as defaults)."""
    times, out = [], None
    for _ in range(max(1, repeats)):
        clear_caches()
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out
