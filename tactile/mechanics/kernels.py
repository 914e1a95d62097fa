"""Compiled kernels: the one module of tactile that imports numba, and only on first use.

numba (the optional extra ``tactile[fast]``, also brought by ``tactile[validate]``)
compiles a loop over plain floats to machine code. A kernel here does what a numpy path
of the mechanics core does, member by member instead of array by array, and that numpy
path stays the reference: tests hold the two together to 1e-12. Without numba, or with
``TACTILE_COMPILED=0`` in the environment, or within :func:`numpy_paths`,
:func:`compiled` gives ``None`` and the callers take their numpy path, with the same
results to that tolerance.

Kernels are compiled once per machine: numba keeps them in ``NUMBA_CACHE_DIR``, which
defaults to ``~/.cache/tactile/numba`` (under ``XDG_CACHE_HOME`` if set).
"""

from __future__ import annotations

import contextlib
import functools
import importlib.util
import math
import os
import pathlib
import threading
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

__all__ = ["ENV", "compiled", "numba_cache", "numpy_paths"]

#: The environment variable that turns the compiled kernels off when ``0``.
ENV = "TACTILE_COMPILED"


def numba_cache() -> None:
    """Point numba's cache at ``~/.cache/tactile/numba`` unless ``NUMBA_CACHE_DIR`` is set
    (before numba is first imported)."""
    cache = pathlib.Path(os.environ.get("XDG_CACHE_HOME", pathlib.Path.home() / ".cache"))
    os.environ.setdefault("NUMBA_CACHE_DIR", str(cache / "tactile" / "numba"))


#: Set within :func:`numpy_paths`.
_NUMPY_ONLY = threading.local()


def compiled(name: str) -> Callable[..., Any] | None:
    """The compiled kernel ``name`` (a function of this module), or ``None`` where numba is
    not installed, ``TACTILE_COMPILED=0``, or within :func:`numpy_paths`."""
    return None if getattr(_NUMPY_ONLY, "on", False) else _kernel(name)


@contextlib.contextmanager
def numpy_paths() -> Iterator[None]:
    """Within (in this thread): every caller takes its numpy path, as without numba (the
    benchmarks time both paths in one run)."""
    before = getattr(_NUMPY_ONLY, "on", False)
    _NUMPY_ONLY.on = True
    try:
        yield
    finally:
        _NUMPY_ONLY.on = before


@functools.cache
def _kernel(name: str) -> Callable[..., Any] | None:
    if os.environ.get(ENV, "1") == "0" or importlib.util.find_spec("numba") is None:
        return None
    numba_cache()
    import numba

    kernel: Callable[..., Any] = numba.njit(cache=True)(globals()[name])
    return kernel


def conical_steps(y0: Any, sig0: Any, h: Any, gx: Any, gy: Any, slope: float, kappa0: float,
                  steps: int, a: Any, b: Any, c: Any, out: Any) -> None:  # fmt: skip
    """:func:`tactile.mechanics.conical.integrate` for a constant rest curvature and the
    taper's stiffness, one member at a time: ``steps`` Runge-Kutta steps of the tableau
    ``(a, b, c)`` (square ``(S, S)``, ``(S,)``, ``(S,)``) from states ``y0`` (4, B) at
    log-radii ``sig0`` (B,), steps ``h`` (B,), forces ``gx, gy`` (B,); the end states go to
    ``out`` (4, B)."""
    stages = b.shape[0]
    k = np.empty((stages, 4))
    y = np.empty(4)
    arg = np.empty(4)
    for m in range(y0.shape[1]):
        hm, fx, fy = h[m], gx[m], gy[m]
        for q in range(4):
            y[q] = y0[q, m]
        for i in range(steps):
            base = sig0[m] + i * hm
            for j in range(stages):
                for q in range(4):
                    acc = 0.0
                    for p in range(j):
                        acc += a[j, p] * k[p, q]
                    arg[q] = y[q] + hm * acc
                sigma = base + c[j] * hm
                cos, sin = math.cos(arg[2]), math.sin(arg[2])
                r = math.exp(-slope * sigma) if slope != 0.0 else 1.0
                k[j, 0] = r * cos
                k[j, 1] = r * sin
                k[j, 2] = r * kappa0 + arg[3] / (r * r * r)
                k[j, 3] = r * (fx * sin - fy * cos)
            for q in range(4):
                acc = 0.0
                for j in range(stages):
                    acc += b[j] * k[j, q]
                y[q] = y[q] + hm * acc
        for q in range(4):
            out[q, m] = y[q]
