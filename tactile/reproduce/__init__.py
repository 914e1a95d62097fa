"""Reproduction of the seed paper's figures: the registry and its value types.

Each figure of "Frictional Detachment Between Slender Whisker and Round Obstacle"
(J. Appl. Mech. 2020) that can be computed is a :class:`Figure`: a tuple of picklable
cases, a top-level ``compute`` run on each case (in parallel, see
:mod:`tactile.reproduce.runner`), and three functions of the per-case results that build
the CSV tables, draw the plot (through :mod:`tactile.figures`, the only matplotlib
importer) and state the paper's claims next to our computed numbers (:class:`Claim`).

Figure modules (:mod:`tactile.reproduce.loads`, :mod:`tactile.reproduce.detachment`,
:mod:`tactile.reproduce.validate`) each define a module-level ``FIGURES`` list. The
registry :data:`FIGURES` gathers them on first access; an optional figure module that is
missing or fails to import is skipped with a note on stderr.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

__all__ = ["Claim", "Figure", "FIGURES", "MODULES", "REQUIRED", "import_figures", "load_figures"]


@dataclass(frozen=True)
class Claim:
    """One claim of the paper next to our computed number (a row of REPRODUCTION.md).

    Attributes
    ----------
    section : str
        Paper section, e.g. ``"3.2"``.
    quote : str
        The paper's claim, quoted briefly.
    ours : str
        Our number(s), formatted.
    holds : bool or None
        Whether the claim holds for our numbers; ``None`` when it is not assessable.
    note : str
        One-line explanation (required when ``holds`` is not ``True``).
    """

    section: str  # e.g. "3.2"
    quote: str  # the paper's claim, quoted briefly
    ours: str  # our number(s), formatted
    holds: bool | None  # None = not assessable
    note: str  # one-line explanation (required when holds is not True)


@dataclass(frozen=True)
class Figure:
    """A computable figure of the paper.

    Attributes
    ----------
    name : str
        File stem, ``"fig04"`` ...
    title : str
        Human-readable title (the paper's caption, shortened).
    cases : tuple
        Picklable case descriptors, computed in parallel.
    compute : callable
        ``case -> dict`` of 1-D numpy arrays and floats (picklable; a top-level function).
    tables : callable
        ``list of per-case results -> {csv_name: table}``, each table a dict of
        equal-length columns.
    plot : callable
        ``(results, figs) -> None``: draws and saves the figure through ``figs``, the
        :mod:`tactile.figures` adapter bound to the output directory
        (:class:`tactile.figures.Canvas`): its helpers take paths relative to that
        directory and write atomically, e.g. ``figs.line_plot("fig10.png", ...)``.
    claims : callable
        ``list of per-case results -> list of Claim``, from computed values only.
    """

    name: str  # "fig04" ...
    title: str
    # A figure's cases are its own type (any picklable value), and so are its results'
    # values: both are dynamic here.
    cases: tuple[Any, ...]  # picklable case descriptors, computed in parallel
    compute: Callable[[Any], dict[str, Any]]  # case -> dict of 1-D numpy arrays / floats
    # results -> {csv_name: columns}
    tables: Callable[[list[dict[str, Any]]], dict[str, np.ndarray | dict[str, Any]]]
    plot: Callable[[list[dict[str, Any]], Any], None]  # (results, Canvas) -> draws & saves
    claims: Callable[[list[dict[str, Any]]], list[Claim]]  # rows for REPRODUCTION.md


#: Figure modules, in the order their figures appear in the paper.
MODULES = ("loads", "detachment", "validate")
#: Modules whose import errors propagate; the others are optional.
REQUIRED = ("loads",)


def import_figures(modules: tuple[str, ...] = MODULES) -> tuple[list[Figure], dict[str, str]]:
    """Import the figure modules and gather their ``FIGURES`` lists.

    Parameters
    ----------
    modules : tuple of str
        Module names inside :mod:`tactile.reproduce`.

    Returns
    -------
    figures : list of Figure
        Every figure of every module that imported, in module order.
    skipped : dict of str
        ``{module: why}`` for each optional module that is missing or failed to import
        (a module in :data:`REQUIRED` raises instead).
    """
    out: list[Figure] = []
    skipped: dict[str, str] = {}
    for name in modules:
        try:
            mod = importlib.import_module(f"{__name__}.{name}")
        except Exception as exc:  # noqa: BLE001 - an optional module may be broken
            if name in REQUIRED:
                raise
            skipped[f"{__name__}.{name}"] = f"{type(exc).__name__}: {exc}"
            continue
        out.extend(getattr(mod, "FIGURES", []))
    return out, skipped


def load_figures(modules: tuple[str, ...] = MODULES) -> list[Figure]:
    """:func:`import_figures` (same ``modules``), noting skipped modules on stderr."""
    figures, skipped = import_figures(modules)
    for name, why in skipped.items():
        print(f"tactile reproduce: skipping {name}: {why}", file=sys.stderr)
    return figures


_registry: list[Figure] | None = None


def __getattr__(name: str) -> object:
    """Build :data:`FIGURES` on first access (keeps ``import tactile.reproduce`` light)."""
    global _registry
    if name == "FIGURES":
        if _registry is None:
            _registry = load_figures()
        return _registry
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
