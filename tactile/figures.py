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

:func:`sweep_figure` draws a scene sweep: the whisker's shape at several frames among
the posts, and the base signals against time. The README's picture,
``docs/figures/sweep.png``, is the built-in default scene drawn by it (the command is in
the README, under the picture).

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

import numpy as np

from tactile.errors import TactileInputError, TactileTypeError
from tactile.fileio import atomic_path

__all__ = ["Canvas", "line_plot", "panel_plot", "sweep_figure", "estimate_figure", "plot_file"]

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


#: SI prefixes a signal panel may use, largest first: (factor, prefix).
_PREFIXES = ((1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n"))


def _prefixed(values: np.ndarray) -> tuple[float, str]:
    """The SI prefix under which the largest finite ``|values|`` reads as 1 to 1000."""
    finite = np.abs(values[np.isfinite(values)])
    peak = float(finite.max()) if finite.size else 0.0
    if peak == 0.0:
        return _PREFIXES[0]
    for factor, prefix in _PREFIXES:
        if peak >= factor:
            return factor, prefix
    return _PREFIXES[-1]


def _snapshot_frames(snapshots: int | Sequence[float], times: np.ndarray) -> np.ndarray:
    """Frame indices of the snapshots: ``snapshots`` evenly spaced frames, or the frames
    nearest the given times (s)."""
    if isinstance(snapshots, bool):
        raise TactileTypeError(f"snapshots: must be a count or times, got {snapshots!r}")
    if isinstance(snapshots, int | np.integer):
        if snapshots < 1:
            raise TactileInputError(f"snapshots: must be >= 1, got {snapshots!r}")
        return np.unique(np.linspace(0, len(times) - 1, int(snapshots)).round().astype(int))
    wanted = np.asarray(snapshots, dtype=float).ravel()
    if wanted.size == 0 or not np.all(np.isfinite(wanted)):
        raise TactileInputError(f"snapshots: must be finite times, at least one, got {snapshots!r}")
    return np.unique(np.abs(times[None, :] - wanted[:, None]).argmin(axis=1))


def _contact_spans(t: np.ndarray, touching: np.ndarray) -> list[tuple[float, float]]:
    """``(start, end)`` times of the runs of frames in which ``touching`` is true."""
    edges = np.diff(np.concatenate(([0], touching.astype(int), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends, strict=True)]


def _draw_sweep(fig: Any, scene: Any, signals: Any, snapshots: int | Sequence[float]) -> None:
    """Draw :func:`sweep_figure`'s three axes on ``fig``."""
    import matplotlib
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    from tactile.scene.motion import obstacle_centres

    if getattr(signals, "shapes", None) is None:
        raise TactileInputError("signals: no whisker shapes; sweep with detail=True")
    nw = len(scene.whiskers)
    rows = len(signals.t)
    if rows == 0 or rows % nw or signals.shapes.shape[0] != rows:
        raise TactileInputError(f"signals: {rows} rows, not one per frame for each of "
                                f"the scene's {nw} whiskers")  # fmt: skip
    times = np.asarray(signals.t)[::nw]
    picked = _snapshot_frames(snapshots, times)
    cmap = matplotlib.colormaps["viridis"]
    shade = [cmap(0.9 * i / max(len(picked) - 1, 1)) for i in range(len(picked))]

    grid = fig.add_gridspec(2, 2, width_ratios=(1.2, 1.0), hspace=0.08, wspace=0.28)
    world = fig.add_subplot(grid[:, 0], label="scene")
    moment = fig.add_subplot(grid[0, 1], label="moment")
    force = fig.add_subplot(grid[1, 1], label="force", sharex=moment)

    # The scene, mm: whisker shapes (base to tip) coloured by time, contact points.
    mm = 1e3
    shapes = signals.shapes.reshape(len(times), nw, -1, 2)[picked]  # (snap, w, K, 2), m
    points = np.stack([signals.contact_x, signals.contact_y], axis=1).reshape(len(times), nw, 2)
    touching = signals.contact.reshape(len(times), nw) == 1
    for i, frame in enumerate(picked):
        for w in range(nw):
            xy = shapes[i, w] * mm
            world.plot(xy[:, 0], xy[:, 1], "-", color=shade[i], lw=1.6, gid="whisker")
            world.plot(xy[0, 0], xy[0, 1], "s", color="k", ms=3, gid="base")
        shown = points[frame][touching[frame] & np.all(np.isfinite(points[frame]), axis=1)]
        if len(shown):
            world.plot(shown[:, 0] * mm, shown[:, 1] * mm, "o", mfc="w", mec="k", ms=4,
                       gid="contact")  # fmt: skip
    # The view: every snapshot's whisker, padded; only the obstacles that reach into it.
    finite = shapes[np.all(np.isfinite(shapes), axis=-1)]
    if not len(finite):  # every snapshot unsolved: the bases alone
        finite = np.stack([signals.base_x, signals.base_y], axis=1)
    lo, hi = finite.min(axis=0), finite.max(axis=0)
    pad = 0.15 * float(max(hi - lo)) + 1e-9
    lo, hi = lo - pad, hi + pad
    obstacles = list(scene.obstacles)
    if obstacles:
        centres = obstacle_centres(obstacles, times[picked])  # (snap, k, 2), m
        radii = np.array([o.radius for o in obstacles])
        moving = np.array([o.kinematic for o in obstacles])
        near = np.all((centres + radii[:, None] >= lo) & (centres - radii[:, None] <= hi), axis=-1)
        fixed = [Circle(tuple(centres[0, k] * mm), radii[k] * mm)
                 for k in np.flatnonzero(~moving & near[0])]  # fmt: skip
        if fixed:
            world.add_collection(PatchCollection(fixed, facecolor="0.75", edgecolor="0.3",
                                                 zorder=0, gid="obstacles"))  # fmt: skip
        for i in range(len(picked)):
            ring = [Circle(tuple(centres[i, k] * mm), radii[k] * mm)
                    for k in np.flatnonzero(moving & near[i])]  # fmt: skip
            if ring:
                world.add_collection(PatchCollection(ring, facecolor="none", edgecolor=shade[i],
                                                     zorder=0, gid="moving-obstacles"))  # fmt: skip
    world.set_aspect("equal", adjustable="datalim")
    world.set_xlabel("x (mm)")
    world.set_ylabel("y (mm)")
    drawn = "the whiskers" if nw > 1 else "the whisker"
    world.set_title(f"scene {scene.name or ''!r}: {drawn} at {len(picked)} frames "
                    f"(dark: early, light: late)", fontsize=10)  # fmt: skip
    world.grid(True, lw=0.3, alpha=0.5)

    # The base signals: moment (counter-clockwise +) and the force on the base, base frame.
    styles = ("-", "--", ":", "-.")
    names = [mounted.name for mounted in scene.whiskers]
    m_scale, m_prefix = _prefixed(np.asarray(signals.m))
    f_scale, f_prefix = _prefixed(np.concatenate([signals.fx, signals.fy]))
    for w in range(nw):
        suffix = f" {names[w]}" if nw > 1 else ""
        ls = styles[w % len(styles)]
        moment.plot(times, signals.m[w::nw] / m_scale, ls, color="k", lw=1.2,
                    label=f"m{suffix}", gid="m")  # fmt: skip
        force.plot(times, signals.fx[w::nw] / f_scale, ls, color="C0", lw=1.2,
                   label=f"fx{suffix}", gid="fx")  # fmt: skip
        force.plot(times, signals.fy[w::nw] / f_scale, ls, color="C3", lw=1.2,
                   label=f"fy{suffix}", gid="fy")  # fmt: skip
    for ax in (moment, force):
        for start, end in _contact_spans(times, touching.any(axis=1)):
            ax.axvspan(start, end, color="0.92", lw=0, zorder=0, gid="contact-span")
        for i, frame in enumerate(picked):
            ax.axvline(times[frame], color=shade[i], lw=0.8, ls=":", gid="snapshot")
        ax.axhline(0.0, color="0.5", lw=0.5)
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.legend(fontsize=7, frameon=False, loc="upper right")
    moment.set_ylabel(f"base moment ({m_prefix}N·m)")
    moment.set_title("base signals (grey: in contact; moment counter-clockwise +)", fontsize=10)
    moment.tick_params(labelbottom=False)
    force.set_ylabel(f"force on the base ({f_prefix}N)")
    force.set_xlabel("t (s)   (forces in the base frame: x along the clamped whisker)")


def sweep_figure(
    scene: Any,
    signals: Any,
    path: str | os.PathLike[str],
    *,
    snapshots: int | Sequence[float] = 8,
) -> pathlib.Path:
    """Draw a sweep, the whisker among the posts and its base signals, as a PNG.

    The left panel is the scene in the world frame (mm): each whisker's shape from base
    (black square) to tip at the snapshot frames, coloured from dark (early) to light
    (late), its contact points (white dots) and the obstacles that reach into the view
    (fixed posts filled grey, moving ones as rings in the snapshot's colour). The right
    panels are the base signals against time (s): the moment ``m`` about the base point,
    counter-clockwise positive, and the force ``fx, fy`` the whisker exerts on its base
    in the base frame (``x`` along the clamped direction), in N·m and N with an SI prefix
    chosen for the largest value. Grey spans mark frames in contact, dotted lines the
    snapshots; unsolved frames (``status`` 1, NaN loads) are gaps. With several whiskers,
    each has its own line style.

    Parameters
    ----------
    scene : tactile.scene.Scene
        The scene that was swept (its whiskers' names, its obstacles).
    signals : tactile.simulate.Signals
        From ``tactile.simulate.sweep_scene(scene, detail=True)`` (or the same through
        the sensor): rows frame-major, then whisker; ``shapes`` of shape (rows, K, 2), m.
    path : str or path-like
        Destination PNG, written atomically.
    snapshots : int or sequence of float, optional
        How many frames to draw the whisker at, evenly spaced over the sweep (first and
        last included), or the times (s) to draw it at (the nearest frame of each).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    TactileInputError
        If ``signals`` has no shapes (``detail=False``), does not match the scene's
        whiskers, or ``snapshots`` is not a positive count or finite times.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from tactile.scene import default_scene
    >>> from tactile.simulate import sweep_scene
    >>> scene = default_scene()
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "sweep.png"
    >>> sweep_figure(scene, sweep_scene(scene, frames=60, detail=True), out).stat().st_size > 0
    True
    """
    plt = _pyplot()
    fig = plt.figure(figsize=(11.0, 4.8))
    try:
        _draw_sweep(fig, scene, signals, snapshots)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=_DPI, bbox_inches="tight")
    finally:
        plt.close(fig)
    return pathlib.Path(path)


#: Each method's centre marker in the top view, in order.
_MARKERS = ("o", "x", "^", "s", "D", "v")

#: Each whisker's line style in the signal panels, in order (six before they repeat).
_WHISKER_STYLES: tuple[Any, ...] = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)))


def _draw_estimates(world: Any, frames: Any, estimates: Mapping[str, Sequence[Any]],
                    truth: np.ndarray | None, sigmas: float) -> None:  # fmt: skip
    """The top view (mm, y up): true obstacles filled grey, the whiskers' base paths,
    each method's estimated centres (crosses), circles (dashed) and covariance ellipses."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    from tactile.beliefs import covariance_outline

    mm = 1e3
    if truth is not None and len(truth):
        world.add_collection(PatchCollection(
            [Circle((x * mm, y * mm), r * mm) for x, y, r in truth], facecolor="0.75",
            edgecolor="0.3", zorder=0, gid="truth"))  # fmt: skip
    for w in np.unique(frames.whisker):
        base = frames.base[frames.whisker == w]
        world.plot(base[:, 0] * mm, base[:, 1] * mm, "-", color="k", lw=0.8, gid="base-path")
        world.plot(base[0, 0] * mm, base[0, 1] * mm, "s", color="k", ms=3, gid="base")
    points = [frames.base[:, :2] * mm]
    for i, (method, found) in enumerate(estimates.items()):
        colour = f"C{i}"
        # A marker per method, the first largest, so that estimates that coincide show.
        marker, size = _MARKERS[i % len(_MARKERS)], max(10 - 1.5 * i, 4)
        for k, e in enumerate(found):
            world.plot(e.x * mm, e.y * mm, marker, color=colour, ms=size, mfc="none", mew=1.3,
                       gid="estimate", label=method if k == 0 else None)  # fmt: skip
            points.append(np.array([[e.x, e.y]]) * mm)
            if e.radius is not None:
                ring = Circle((e.x * mm, e.y * mm), e.radius * mm, fill=False, ec=colour,
                              ls="--", lw=1.0, gid="estimate-circle")  # fmt: skip
                world.add_patch(ring)
            outline = covariance_outline((e.x, e.y), e.covariance, sigmas)
            if outline is not None:
                world.plot(outline[:, 0] * mm, outline[:, 1] * mm, "-", color=colour, lw=0.8,
                           gid="covariance")  # fmt: skip
    world.set_aspect("equal", adjustable="box")
    # The view spans the base paths and the estimates (a scene's far obstacles stay off
    # it), with a margin.
    span = np.concatenate(points)
    lo, hi = span.min(axis=0), span.max(axis=0)
    pad = max(10.0, 0.15 * float(np.max(hi - lo)))
    world.set_xlim(lo[0] - pad, hi[0] + pad)
    world.set_ylim(lo[1] - pad, hi[1] + pad)
    world.set_xlabel("x (mm)")
    world.set_ylabel("y (mm)")
    world.set_title(f"top view: truth grey; estimates: a marker per method,\nradius "
                    f"dashed, {sigmas:g}-sigma ellipse", fontsize=9)  # fmt: skip
    world.grid(True, lw=0.3, alpha=0.5)
    if estimates:
        world.legend(fontsize=7, frameon=False)


def _draw_signals(axes: Sequence[Any], frames: Any, names: Sequence[str] | None) -> None:
    """``fx``, ``fy`` and ``m`` against time, one line style per whisker, contact
    episodes (detected from the loads) shaded, their onsets marked."""
    from tactile.estimation.signals import episodes, estimate_noise

    styles = _WHISKER_STYLES
    whiskers = [int(w) for w in np.unique(frames.whisker)]
    found = episodes(frames, estimate_noise(frames)) if len(frames) > 2 else []
    spans = [(frames.t[e.rows[0]], frames.t[e.rows[-1]]) for e in found]
    units = (("fx", "N"), ("fy", "N"), ("m", "N·m"))
    for k, (ax, (channel, unit)) in enumerate(zip(axes, units, strict=True)):
        scale, prefix = _prefixed(frames.loads[:, k])
        for i, w in enumerate(whiskers):
            rows = frames.whisker == w
            label = names[w] if names is not None and w < len(names) else f"whisker {w}"
            ax.plot(frames.t[rows], frames.loads[rows, k] / scale, styles[i % len(styles)],
                    color=f"C{k}", lw=1.1, label=label if len(whiskers) > 1 else None,
                    gid=channel)  # fmt: skip
        for start, end in spans:
            ax.axvspan(start, end, color="0.9", lw=0, zorder=0, gid="contact-span")
            ax.axvline(start, color="0.4", lw=0.6, ls=":", gid="onset")
        ax.axhline(0.0, color="0.5", lw=0.5)
        ax.set_ylabel(f"{channel} ({prefix}{unit})")
        ax.grid(True, lw=0.3, alpha=0.5)
    count = f"{len(spans)} episode{'s' * (len(spans) != 1)}"
    axes[0].set_title(f"base signals; grey: contact ({count} found in the loads)", fontsize=9)
    if len(whiskers) > 1:
        axes[0].legend(fontsize=7, frameon=False, loc="upper right")
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("t (s)   (forces on the base, base frame; moment counter-clockwise +)")


def estimate_figure(
    path: str | os.PathLike[str],
    frames: Any,
    *,
    estimates: Mapping[str, Sequence[Any]] | None = None,
    truth: Any = None,
    names: Sequence[str] | None = None,
    sigmas: float = 2.0,
) -> pathlib.Path:
    """Draw signals and estimates: the scene from above, the base signals against time.

    The left panel is the world frame (mm, ``y`` up): the true obstacles (grey), each
    whisker's base path (its first pose a square), and each method's estimates: centres
    (crosses), estimated radii (dashed circles) and ``sigmas``-sigma centre covariance
    ellipses. The right panels are ``fx``, ``fy`` (the force on the base, base frame)
    and ``m`` (counter-clockwise positive) against time, with an SI prefix for the
    largest value; grey spans are the contact episodes that the estimators' segmenter
    finds in the loads (:func:`tactile.estimation.signals.episodes`), dotted lines their
    onsets.

    Parameters
    ----------
    path : str or path-like
        Destination PNG, written atomically.
    frames : tactile.estimation.signals.Frames
        The signals (base poses and loads).
    estimates : mapping of str to sequence, optional
        Per method, its estimates (``x``, ``y``, ``radius``, ``covariance``, as
        :class:`tactile.estimation.protocol.ObstacleEstimate`).
    truth : array_like, shape (k, 3), optional
        True obstacles ``(x, y, R)``, m.
    names : sequence of str, optional
        Whisker names, by id.
    sigmas : float
        Size of the covariance ellipses, standard deviations.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    TactileInputError
        If ``truth`` is not of shape (k, 3), ``sigmas`` not > 0 or ``frames`` empty.
    """
    from tactile.errors import check_positive

    sigmas = check_positive("sigmas", sigmas)
    if not len(frames):
        raise TactileInputError("frames: no rows to draw")
    circles = None if truth is None else np.asarray(truth, dtype=float)
    if circles is not None and (circles.ndim != 2 or circles.shape[1] != 3):
        raise TactileInputError(f"truth: must have shape (k, 3) (x, y, R), got {circles.shape}")
    plt = _pyplot()
    fig = plt.figure(figsize=(11.0, 5.2))
    try:
        grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.25), wspace=0.25, hspace=0.12)
        world = fig.add_subplot(grid[:, 0])
        first = fig.add_subplot(grid[0, 1])
        axes = [first, *(fig.add_subplot(grid[k, 1], sharex=first) for k in (1, 2))]
        _draw_estimates(world, frames, dict(estimates or {}), circles, sigmas)
        _draw_signals(axes, frames, names)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=_DPI, bbox_inches="tight")
    finally:
        plt.close(fig)
    return pathlib.Path(path)


def plot_file(
    signals: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    estimate: str | os.PathLike[str] | None = None,
    scene: str | os.PathLike[str] | None = None,
) -> pathlib.Path:
    """``tactile plot``: read a signals CSV (and an estimate, a scene) and draw
    :func:`estimate_figure` to ``out``.

    Parameters
    ----------
    signals : str or path-like
        A signals CSV (:func:`tactile.estimation.signals.read_signals`).
    out : str or path-like
        Destination PNG.
    estimate : str or path-like, optional
        A ``tactile estimate`` JSON document (:func:`tactile.beliefs.read_estimate_json`).
    scene : str or path-like, optional
        The scene: the true obstacles (where they are at the first frame) and the
        whiskers' names.

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    from tactile.beliefs import read_estimate_json
    from tactile.estimation.signals import read_signals

    if pathlib.Path(out).suffix.lower() != ".png":
        raise TactileInputError(f"--out: the figure is a PNG: must end in .png, got "
                                f"{os.fspath(out)!r}")  # fmt: skip
    frames = read_signals(signals)
    estimates = {}
    if estimate is not None:
        method, found = read_estimate_json(estimate)
        estimates[method] = found
    truth, names = None, None
    if scene is not None:
        from tactile.scene import load_scene
        from tactile.scene.motion import obstacle_centres

        loaded = load_scene(scene)
        names = [w.name for w in loaded.whiskers]
        ids = int(frames.whisker.max()) + 1 if len(frames) else 0
        if ids > len(names):
            raise TactileInputError(f"whisker: id {ids - 1} in the signals, but the scene "
                                    f"has {len(names)} whisker(s)")  # fmt: skip
        if loaded.obstacles:
            centres = obstacle_centres(list(loaded.obstacles), frames.t[:1])[0]
            truth = np.column_stack([centres, [o.radius for o in loaded.obstacles]])
    return estimate_figure(out, frames, estimates=estimates, truth=truth, names=names)
