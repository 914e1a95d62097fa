"""Figures: the only module that imports matplotlib (lazily, with the Agg backend).

Small helpers that draw line plots and multi-panel figures from plain data and save
them atomically (a temporary file in the same directory, then :func:`os.replace`), so
that a crash never leaves a truncated file that looks complete.

A *series* is a mapping with keys ``x``, ``y`` (1-D arrays of equal length), and
optionally ``label`` (legend text), ``fmt`` (a matplotlib format string such as ``"-"``,
``"--"``, ``"o"``, ``"k:"``; default ``"-"``) and ``color``. A *panel* is a mapping with
keys ``series`` and optionally ``xlabel``, ``ylabel``, ``title``, ``circles`` (a list of
``(cx, cy, r)`` disks drawn filled grey, e.g. obstacles), ``hlines`` (a list of
``(y, label)``), ``equal`` (equal axis scales), ``logx``, ``logy`` and ``legend``
(default ``True``).

:class:`Canvas` binds the helpers to an output directory: it is what the reproduction
runner hands to each figure's ``plot`` function.

Examples
--------
>>> import numpy as np, pathlib, tempfile
>>> out = pathlib.Path(tempfile.mkdtemp())
>>> x = np.linspace(0.0, 1.0, 5)
>>> line_plot(out / "demo.png", [{"x": x, "y": x**2, "label": "x^2"}], "x", "y")
>>> (out / "demo.png").stat().st_size > 0
True
"""

from __future__ import annotations

import os
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

from tactile.fileio import atomic_path

__all__ = ["Canvas", "line_plot", "panel_plot"]

_SERIES_KEYS = {"x", "y", "label", "fmt", "color"}
_PANEL_KEYS = {
    "series",
    "xlabel",
    "ylabel",
    "title",
    "circles",
    "hlines",
    "equal",
    "logx",
    "logy",
    "legend",
}
_DPI = 110


def _pyplot() -> Any:
    """Import pyplot with the non-interactive Agg backend (first use only)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _check_keys(kind: str, item: Mapping[str, Any], allowed: set[str]) -> None:
    unknown = set(item) - allowed
    if unknown:
        raise ValueError(f"{kind}: unknown keys {sorted(unknown)}; allowed {sorted(allowed)}")


def _draw_panel(ax: Any, panel: Mapping[str, Any]) -> None:
    """Draw one panel (see the module docstring for its keys) on ``ax``."""
    _check_keys("panel", panel, _PANEL_KEYS)
    from matplotlib.patches import Circle

    for cx, cy, r in panel.get("circles", ()):
        ax.add_patch(Circle((cx, cy), r, facecolor="0.8", edgecolor="0.3", zorder=0))
    labelled = False
    for s in panel["series"]:
        _check_keys("series", s, _SERIES_KEYS)
        kw = {"color": s["color"]} if "color" in s else {}
        if s.get("label"):
            kw["label"] = s["label"]
            labelled = True
        fmt = s.get("fmt", "-")
        ax.plot(s["x"], s["y"], fmt, ms=4, lw=1.4, **kw)
    for y, label in panel.get("hlines", ()):
        ax.axhline(y, color="0.4", lw=0.8, ls=":", label=label or None)
        labelled = labelled or bool(label)
    if panel.get("logx"):
        ax.set_xscale("log")
    if panel.get("logy"):
        ax.set_yscale("log")
    if panel.get("equal"):
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(panel.get("xlabel", ""))
    ax.set_ylabel(panel.get("ylabel", ""))
    ax.set_title(panel.get("title", ""), fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.5)
    if labelled and panel.get("legend", True):
        ax.legend(fontsize=7, frameon=False)


def panel_plot(
    path: str | os.PathLike[str],
    panels: Sequence[Mapping[str, Any]],
    title: str = "",
    *,
    ncols: int = 2,
    panel_size: tuple[float, float] = (4.6, 3.4),
) -> None:
    """Draw panels on a grid and save a PNG atomically.

    Parameters
    ----------
    path : str or path-like
        Destination PNG.
    panels : sequence of mapping
        One mapping per panel (keys in the module docstring), row by row.
    title : str, optional
        Figure title.
    ncols : int, optional
        Panels per row.
    panel_size : tuple of float, optional
        Width and height of one panel, inches.
    """
    plt = _pyplot()
    ncols = max(1, min(ncols, len(panels)))
    nrows = -(-len(panels) // ncols)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(panel_size[0] * ncols, panel_size[1] * nrows + (0.4 if title else 0.0)),
        squeeze=False,
    )
    try:
        flat = axes.ravel()
        for ax, panel in zip(flat, panels, strict=False):
            _draw_panel(ax, panel)
        for ax in flat[len(panels) :]:
            ax.set_visible(False)
        if title:
            fig.suptitle(title, fontsize=11)
        fig.tight_layout()
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=_DPI)
    finally:
        plt.close(fig)


def line_plot(
    path: str | os.PathLike[str],
    series: Sequence[Mapping[str, Any]],
    xlabel: str,
    ylabel: str,
    title: str = "",
    **panel: Any,
) -> None:
    """One-panel line plot saved as a PNG atomically.

    Parameters
    ----------
    path : str or path-like
        Destination PNG.
    series : sequence of mapping
        The curves (keys in the module docstring).
    xlabel, ylabel, title : str
        Axis labels and title.
    **panel
        Further panel keys (``circles``, ``hlines``, ``equal``, ``logx``, ``logy``,
        ``legend``).
    """
    spec = {"series": series, "xlabel": xlabel, "ylabel": ylabel, **panel}
    panel_plot(path, [spec], title, ncols=1, panel_size=(5.6, 4.0))


class Canvas:
    """The figure helpers bound to an output directory.

    Paths given to :meth:`line_plot` and :meth:`panel_plot` are taken relative to
    ``directory`` (absolute paths are used as they are); every file written is recorded
    in :attr:`written`.

    Parameters
    ----------
    directory : str or path-like
        Output directory (must exist).
    """

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = pathlib.Path(directory)
        self.written: list[pathlib.Path] = []

    def path(self, name: str | os.PathLike[str]) -> pathlib.Path:
        """Resolve ``name`` against the output directory."""
        return self.directory / name

    def line_plot(self, path: str | os.PathLike[str], *args: Any, **kwargs: Any) -> None:
        """:func:`line_plot` into the output directory."""
        target = self.path(path)
        line_plot(target, *args, **kwargs)
        self.written.append(target)

    def panel_plot(self, path: str | os.PathLike[str], *args: Any, **kwargs: Any) -> None:
        """:func:`panel_plot` into the output directory."""
        target = self.path(path)
        panel_plot(target, *args, **kwargs)
        self.written.append(target)
