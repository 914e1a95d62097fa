"""The estimator benchmark's suite: seeded sweeps with their ground truth, versioned, cached.

A suite is made from a :class:`SuiteSpec` (the built-in ones: :data:`SUITES`) and is the
same, bit for bit, every time it is made from the same spec with the same tactile and
solver sources and numpy (whose ``Generator`` streams may change between its feature
releases). Its families:

``whisk``
    One post, the base turning about its own point into it (protraction only), loads
    from the contact core (:func:`tactile.mechanics.quasistatic.sweep`): the full grid of
    first-touch distance ``L`` (fraction of ``L_w``), ``m = R/L`` and ``mu``. Seeded per
    sweep: the side (post left or right of the whisker), the angle at first touch
    (``[-0.3, 0.3]`` rad), the base point (``[-20, 20]`` mm), the number of contact frames
    (``spec.frames``), spread evenly up to 0.35 rad past first touch or 0.9 of the
    slip-off control, whichever is less. Five contact-free frames come first.
``translate``
    One post, the base moving across the whisker at a fixed angle into it: seeded ``L``
    in ``[0.3, 0.9] L_w``, ``m`` log-uniform in ``[0.02, 0.5]``, ``mu`` in ``[0, 0.5]``,
    angle in ``[-pi, pi]``, up to ``0.3 L`` past first touch (or 0.9 of pull-off).
``field``
    A whisker whisking twice (2 Hz, amplitude 0.45 rad, 1 kHz, 1000 frames) among three
    posts, two on one side of its rest angle and one on the other, from the scene
    simulator (:func:`tactile.simulate.sweep_scene`, several contacts at once included).
    Seeded: the mount pose, the posts (``L`` in ``[0.35, 0.85] L_w``, ``m`` log-uniform
    in ``[0.03, 0.3]``, first-touch angle 0.05-0.3 rad from rest), ``mu`` in
    ``[0.1, 0.4]``. The truth is the posts the whisker touches for at least 10 frames in
    a row at least once (one never reached, or only grazed for a few frames while the
    whisker presses on another, cannot be estimated). A draw whose posts overlap (closer
    than 4 mm), or whose sweep reports a solver failure, or has fewer than two posts in
    its truth, is drawn again.

``taper``
    One post whisked into as in ``whisk``, on the rat-like conical whisker
    :data:`TAPER_WHISKER` (30 mm, base/tip radius ratio 15): seeded ``L`` in
    ``[0.3, 0.8] L_w``, ``m`` log-uniform in ``[0.02, 0.5]``, ``mu`` in ``[0, 0.5]``, and
    the side, angle and base point as in ``whisk``; up to 0.35 rad past first touch or
    0.9 of the slip-off control (from :func:`tactile.mechanics.sliding.solve_sliding`),
    whichever is less. The loads come from the scene simulator (frame-wise shooting,
    :func:`tactile.estimation.model.exact_loads`), independent of the tapered lookup
    tables the estimators use.

``curve``
    As ``taper``, on :data:`CURVE_WHISKER`, the rat-like whisker curled to a rest
    curvature ``kappa0 = 1/L_w`` (its rest arc turns through 1 rad). The side is drawn,
    so posts meet the concave and the convex side; a post is placed on the rest arc
    (:class:`tactile.estimation.onset.Anchor`), and a sweep ends at 0.9 of the first
    control where its branch ends: slip-off, pull-off, or on the concave side the snap
    where its slip turns (docs/mechanics.md). The frame-wise simulator has no friction
    history on the first frame of a new contact (after a short step it takes that frame
    as sliding toward the tip); on the concave side, where the contact first slides
    toward the base, that frame's loads carry an error of the time step, so the first
    two contact intervals are simulated in 16 substeps each.

``drive``
    A robot driving while it whisks all its whiskers together (4 Hz, amplitude 0.35 rad,
    500 Hz, 500 frames), from the scene simulator. Each sweep is one entry of
    :data:`_DRIVES`, cycled by sweep index: one whisker or an array of 3, 4 or 5 (the
    bench whisker at 0.75 to 1.1 of its length, mounted 0.12 of the longest length from
    the body's origin at mount angles spread over 1 rad), or the tapered or the curved
    whisker alone; 1 to 4 posts; the body driving straight or on an arc. Seeded: the
    heading, the speed (0.15 to 0.4 of the longest whisker length per second), the arc's
    turn rate (0.3 to 0.8 rad/s either way), ``mu`` in ``[0.1, 0.4]``, and per post a
    whisker, a time in the first 70% of the sweep, ``L`` in ``[0.35, 0.85] L_w`` and ``m``
    log-uniform in ``[0.03, 0.3]``: the post touches that whisker's rest shape then, on
    the side the motion carries that point to. A draw is drawn again when its posts are
    closer than 4 mm (scaled to the whiskers), come within 0.05 whisker lengths of a
    whisker base, meet a whisker at the start, are touched for fewer than 10 frames in a
    row (every post must be met, none only grazed), or the sweep reports a solver failure.
    Each post's Cramér-Rao bound comes from the exact model
    (:func:`tactile.estimation.model.exact_loads_batch`) over the episodes in which a
    whisker, free before, touches that post alone.

The other sweeps use the 80 mm robot whisker :data:`BENCH_WHISKER`. Every sweep tells
the estimators its friction coefficient. Its loads are clean; :meth:`Sweep.noisy` adds
Gaussian noise of ``level`` times each channel's full scale over the sweep (its largest
``|load|``), seeded by the sweep, the level and the draw, so any subset of the suite gets
the same draws.

The Cramér-Rao bound of ``(x, y, R)`` (:func:`tactile.estimation.crlb.crlb`) of each
obstacle of the single-post sweeps (their contact frames) and of the drives is part of
the suite, computed for noise at the full scale (``level = 1``): the bound scales as
``level^2``. Post fields have none (NaN).

Cache
-----
Suites are cached as one ``.npz`` file in the tables' cache directory
(:func:`tactile.estimation.lookup.cache_dir`; ``$TACTILE_CACHE_DIR`` moves both), named
``suite-<name>-<key>.npz``. The key hashes :data:`SUITE_VERSION`, the tactile version,
the solver's source hash of the lookup tables (:func:`tactile.estimation.lookup.
solver_hash`) and that of the other modules the suite is computed with, and the spec; a
file that does not load, or whose recorded key differs, is generated again. SI units
throughout: s, m, rad, N, N·m.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pathlib
import re
from dataclasses import asdict, dataclass, replace
from itertools import product
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from tactile.errors import TactileInputError
from tactile.estimation.onset import Anchor
from tactile.estimation.signals import Frames, Noise
from tactile.whisker import Whisker

if TYPE_CHECKING:
    from tactile.simulate import ContactTable

__all__ = [
    "SUITE_VERSION",
    "BENCH_WHISKER",
    "TAPER_WHISKER",
    "CURVE_WHISKER",
    "FAMILIES",
    "SuiteSpec",
    "QUICK",
    "STANDARD",
    "SUITES",
    "Sweep",
    "Suite",
    "single_post",
    "whisked_post",
    "generate_sweeps",
    "suite_key",
    "load_suite",
]

#: Version of the suite's definition (families, sampling, layout); part of the cache key
#: and of every results document. Change it whenever the same spec would give other data.
SUITE_VERSION = "4"

#: The suite's robot whisker: 80 mm, EI of a 0.25 mm nitinol wire (N·m²).
BENCH_WHISKER = Whisker(0.080, 2.3e-4)

#: The ``taper`` family's whisker: the rat preset (Hires et al.; :data:`tactile.whisker.PRESETS`).
TAPER_WHISKER = Whisker.preset("rat")

#: The ``curve`` family's whisker: :data:`TAPER_WHISKER` with the rest curvature ``1/L_w``.
CURVE_WHISKER = replace(TAPER_WHISKER, rest_curvature=1.0 / TAPER_WHISKER.length)

#: The sweep families, in table order.
FAMILIES = ("whisk", "translate", "field", "taper", "curve", "drive")

#: Substeps of the frame-wise simulator over the first two contact intervals of a
#: single post on a non-uniform whisker (``curve``, module docstring).
_ONSET_SUBSTEPS = 16

#: Largest control past first touch: rad (whisking), units of ``L`` (translation).
_CONTROL_CAP = {"rotation": 0.35, "translation": 0.3}
#: Contact-free frames before first touch.
_FREE = 5
#: Post fields: whisking frequency (Hz), amplitude (rad), rate (Hz), frames.
_FIELD_WHISK = (2.0, 0.45, 1000.0, 1000)
#: Least gap between two posts of a field, m.
_FIELD_GAP = 0.004
#: A post of a field is in the truth when in contact for at least this many frames in a
#: row, at least once (one grazed for fewer is seen, if at all, as a disturbance of
#: another's episode).
_FIELD_TRUTH_FRAMES = 10
#: Draws of a field before giving up.
_FIELD_ATTEMPTS = 20
#: Drive sweeps, cycled by sweep index: (whiskers, posts, base path, whisker).
_DRIVES = (
    (1, 1, "straight", "uniform"), (3, 2, "arc", "uniform"), (1, 1, "arc", "uniform"),
    (5, 4, "straight", "uniform"), (1, 1, "straight", "taper"), (1, 1, "arc", "curve"),
    (4, 3, "arc", "uniform"), (3, 1, "straight", "uniform"),
)  # fmt: skip
#: Drive sweeps: whisking frequency (Hz), amplitude (rad), rate (Hz), frames.
_DRIVE_WHISK = (4.0, 0.35, 500.0, 500)
#: Drive sweeps: speed (longest whisker lengths per s) and turn rate of an arc (rad/s).
_DRIVE_SPEED = (0.15, 0.4)
_DRIVE_TURN = (0.3, 0.8)
#: Waypoints of an arc (its chords turn by 8 mrad or less).
_DRIVE_KNOTS = 101
#: Least clearance of a post from every whisker base over a drive sweep, whisker lengths.
_DRIVE_CLEARANCE = 0.05
#: Free frames before an episode in a drive sweep's bound (the exact model starts free).
_DRIVE_LEAD = 5
#: Draws of a drive sweep before giving up.
_DRIVE_ATTEMPTS = 40
#: Modules (under ``tactile/``) the suite is computed with, besides the lookup tables'
#: solver sources: their source enters the cache key.
_SOURCES = (
    "mechanics/quasistatic.py", "mechanics/continuation.py", "mechanics/multicontact.py",
    "simulate.py", "scene/world.py", "scene/motion.py", "scene/schema.py",
    "bench/suite.py", "estimation/crlb.py", "estimation/fit.py", "estimation/model.py",
    "estimation/lookup.py", "mechanics/march.py",
)  # fmt: skip

Array = NDArray[np.float64]

_NAME = re.compile(r"[a-z0-9][a-z0-9_-]{0,39}")


def _check_range(name: str, values: tuple[float, ...], lo: float, hi: float) -> None:
    if not all(isinstance(v, int | float) and lo < v <= hi for v in values):
        raise TactileInputError(f"{name}: every value must be in ({lo:g}, {hi:g}], got {values!r}")


def _check_count(name: str, value: int, least: int) -> None:
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= least):
        raise TactileInputError(f"{name}: must be an integer >= {least}, got {value!r}")


@dataclass(frozen=True)
class SuiteSpec:
    """What a suite holds (module docstring).

    Parameters
    ----------
    name : str
        Lower-case letters, digits, ``-`` and ``_`` (part of the cache file name).
    distances : tuple of float
        Whisking grid: first-touch distance ``L``, fraction of ``L_w``, in ``(0, 1)``.
    radii : tuple of float
        Whisking grid: ``m = R/L``, in ``(0, 1]``.
    mus : tuple of float
        Whisking grid: friction coefficients, in ``[0, 1]``.
    whisks : int, optional
        Whisked posts: the grid's cells in turn, each sweep seeded by its own index
        (default: one per cell).
    translations : int
        Translation sweeps.
    fields : int
        Post fields.
    tapers : int
        Whisked posts on the tapered whisker.
    curves : int
        Whisked posts on the curved whisker.
    drives : int
        Robots driving while they whisk (``drive``; cycling through :data:`_DRIVES`).
    levels : tuple of float
        Noise levels: standard deviation as a fraction of each channel's full scale.
    draws : int
        Noise draws per sweep and level.
    frames : (int, int)
        Least and most contact frames of a single-post sweep (drawn uniformly).
    seed : int
        Seed of everything drawn.
    """

    name: str
    distances: tuple[float, ...] = (0.3, 0.6, 0.9)
    radii: tuple[float, ...] = (0.02, 0.1, 0.5)
    mus: tuple[float, ...] = (0.0, 0.25, 0.5)
    whisks: int | None = None
    translations: int = 9
    fields: int = 6
    tapers: int = 9
    curves: int = 9
    drives: int = 8
    levels: tuple[float, ...] = (0.001, 0.01, 0.03)
    draws: int = 2
    frames: tuple[int, int] = (100, 300)
    seed: int = 2020

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and _NAME.fullmatch(self.name)):
            raise TactileInputError(
                f"name: must be 1-40 of a-z, 0-9, '-', '_' (starting with a letter or "
                f"digit), got {self.name!r}"
            )
        _check_range("distances", self.distances, 0.0, 0.99)
        _check_range("radii", self.radii, 0.0, 1.0)
        if not all(isinstance(v, int | float) and 0.0 <= v <= 1.0 for v in self.mus):
            raise TactileInputError(f"mus: every value must be in [0, 1], got {self.mus!r}")
        _check_range("levels", self.levels, 0.0, 1.0)
        if not self.levels:
            raise TactileInputError("levels: need at least one noise level, got none")
        if self.whisks is not None:
            _check_count("whisks", self.whisks, 0)
            if self.whisks and not self.grid:
                raise TactileInputError(f"whisks: {self.whisks} need a whisking grid, got "
                                        f"none (distances, radii or mus empty)")  # fmt: skip
        _check_count("translations", self.translations, 0)
        _check_count("fields", self.fields, 0)
        _check_count("tapers", self.tapers, 0)
        _check_count("curves", self.curves, 0)
        _check_count("drives", self.drives, 0)
        _check_count("draws", self.draws, 1)
        _check_count("seed", self.seed, 0)
        lo_hi = self.frames
        if not (len(lo_hi) == 2 and all(isinstance(v, int) for v in lo_hi)
                and 10 <= lo_hi[0] <= lo_hi[1] <= 100_000):  # fmt: skip
            raise TactileInputError(
                f"frames: must be two integers 10 <= least <= most <= 100000, got {lo_hi!r}"
            )

    @property
    def grid(self) -> list[tuple[float, float, float]]:
        """The whisking grid ``(distance, m, mu)`` in sweep order."""
        return list(product(self.distances, self.radii, self.mus))

    def scaled(self, sweeps: int | None = None, draws: int | None = None) -> SuiteSpec:
        """This suite with ``sweeps`` sweeps in every family (whisked posts cycling
        through the grid) and ``draws`` noise draws per sweep and level, for Monte Carlo
        studies; named after both (``standard-n1000-k4``). ``None`` keeps the count."""
        if sweeps is None and draws is None:
            return self
        if sweeps is not None:
            _check_count("--sweeps", sweeps, 1)
        if draws is not None:
            _check_count("--draws", draws, 1)
        n = {} if sweeps is None else {f: sweeps for f in (
            "whisks", "translations", "fields", "tapers", "curves", "drives")}  # fmt: skip
        k = self.draws if draws is None else draws
        name = f"{self.name}-n{sweeps}-k{k}" if sweeps is not None else f"{self.name}-k{k}"
        return replace(self, name=name[:40], draws=k, **n)  # type: ignore[arg-type]


#: CI-sized: four whisked posts, one translation, one field, one tapered and one curved
#: whisk, two drives (one whisker and one post; three whiskers and two posts on an arc);
#: noise 0.1% and 1%, one draw.
QUICK = SuiteSpec(
    "quick", distances=(0.4, 0.8), radii=(0.05, 0.3), mus=(0.2,), translations=1, fields=1,
    tapers=1, curves=1, drives=2, levels=(0.001, 0.01), draws=1, frames=(100, 150),
)  # fmt: skip

#: The full grid: 27 whisked posts (``L`` 0.3, 0.6, 0.9 ``L_w``; ``m`` 0.02,
#: 0.1, 0.5; ``mu`` 0, 0.25, 0.5), 9 translations, 6 fields, 9 tapered and 9 curved
#: whisks, 8 drives (each of :data:`_DRIVES` once); noise 0.1%, 1%, 3%; 2 draws.
STANDARD = SuiteSpec("standard")

#: The built-in suites by name.
SUITES = {"quick": QUICK, "standard": STANDARD}


@dataclass(frozen=True)
class Sweep:
    """One sweep of the suite, with its ground truth (SI, world frame).

    Attributes
    ----------
    name : str
        Unique in the suite, e.g. ``whisk-03`` or ``field-1``.
    family : str
        One of :data:`FAMILIES`.
    whiskers : tuple of Whisker
        The whiskers, indexed by the frames' whisker id.
    mu : float
        Friction coefficient (the same for every post; told to the estimators).
    frames : Frames
        The clean signals.
    truth : ndarray, shape (k, 6)
        Per touched obstacle: centre ``x, y`` (m), radius ``R`` (m), ``mu``, the
        base-to-contact distance ``L`` at first touch (m), the scale of its errors, and
        the length ``L_w`` of the whisker that touched it first (m).
    bound : ndarray, shape (k, 3, 3)
        Per touched obstacle, the Cramér-Rao bound of ``(x, y, R)`` (m², SI) for noise at
        the full scale (``level = 1``); NaN for post fields.
    seed : int
        Seed of the sweep's noise draws.
    params : tuple of (str, float)
        What the sweep was drawn with (``distance`` in ``L_w``, ``m``, ``mu``, ...).
    """

    name: str
    family: str
    whiskers: tuple[Whisker, ...]
    mu: float
    frames: Frames
    truth: Array
    bound: Array
    seed: int
    params: tuple[tuple[str, float], ...]

    @property
    def full_scale(self) -> Array:
        """Largest ``|fx|, |fy|, |m|`` over the sweep (N, N, N·m), shape (3,)."""
        largest: Array = np.max(np.abs(self.frames.loads), axis=0)
        return largest

    @property
    def contact_rows(self) -> int:
        """Rows (frame and whisker) in contact: those whose clean loads are not all zero."""
        return int(np.count_nonzero(np.any(self.frames.loads != 0.0, axis=1)))

    def noise(self, level: float) -> Noise:
        """Noise of ``level`` times each channel's full scale."""
        s = level * self.full_scale
        return Noise((float(s[0]), float(s[1]), float(s[2])))

    def noisy(self, level: float, draw: int) -> Frames:
        """The frames with draw ``draw`` of Gaussian noise at ``level`` (module docstring)."""
        rng = np.random.default_rng([self.seed, round(level * 1e9), draw])
        f = self.frames
        loads = f.loads + self.noise(level).array * rng.standard_normal(f.loads.shape)
        return Frames(f.t, f.whisker, f.base, loads)


@dataclass(frozen=True)
class Suite:
    """A suite's sweeps, and where they came from.

    Attributes
    ----------
    spec : SuiteSpec
    key : str
        The cache key (:func:`suite_key`).
    sweeps : tuple of Sweep
    cached : bool
        Whether the sweeps were read from the cache (``False``: generated by this call).
    path : pathlib.Path
        The cache file.
    """

    spec: SuiteSpec
    key: str
    sweeps: tuple[Sweep, ...]
    cached: bool
    path: pathlib.Path


# ----------------------------------------------------------------------------------------
# single posts from the contact core
# ----------------------------------------------------------------------------------------


def single_post(
    mode: str,
    *,
    L: float,
    m: float,
    mu: float,
    controls: Array,
    onset: float = 0.2,
    side: int = 1,
    free: int = _FREE,
    base: tuple[float, float] = (0.0, 0.0),
    whisker: Whisker = BENCH_WHISKER,
    t0: float = 0.0,
    rate: float = 1000.0,
) -> tuple[Array, Array, Array, Array, float]:
    """Frames of a base driven into a post, from the contact core (uniform whisker) or
    the scene simulator (:func:`tactile.estimation.model.exact_loads`; tapered or curved).

    The post touches the undeformed whisker at arc length ``L`` (m) when the base, at
    ``base`` (m), has the angle ``onset`` (rad); ``side = +1`` puts it on the whisker's
    left, ``-1`` on its right (on a curved whisker, the touch is on its rest arc:
    :class:`tactile.estimation.onset.Anchor`). ``controls`` (increasing) are past first touch:

    * ``mode = "rotation"`` (whisking): the base turns about its point toward the post
      (counter-clockwise for ``side = +1``), ``controls`` in rad;
    * ``mode = "translation"``: the base keeps its angle and moves across the whisker
      toward the post, ``controls`` in units of ``L``.

    ``free`` contact-free frames come first: 0.05 to 0.01 (rad or ``L``) before the touch.

    Returns
    -------
    t : ndarray, shape (n,)
        s, at ``rate`` Hz from ``t0``.
    base : ndarray, shape (n, 3)
        Base poses (m, m, rad).
    loads : ndarray, shape (n, 3)
        ``(fx, fy, m)`` in the base frame, N, N, N·m (NaN past slip-off).
    centre : ndarray, shape (2,)
        The post's centre, m.
    radius : float
        m.
    """
    controls = np.asarray(controls, dtype=float)
    turns = mode == "rotation"
    normal = side * np.array([-math.sin(onset), math.cos(onset)])
    path = np.concatenate([-np.linspace(0.05, 0.01, free), controls])
    n = len(path)

    def poses_at(p: Array) -> Array:
        if turns:
            return np.column_stack([np.tile(np.asarray(base, dtype=float), (len(p), 1)),
                                    onset + side * p])  # fmt: skip
        return np.column_stack([np.asarray(base, dtype=float) + (L * p)[:, None] * normal,
                                np.full(len(p), onset)])  # fmt: skip

    poses = poses_at(path)
    R = m * L
    anchor = Anchor(mode, side, (*base, onset), whisker.length, whisker.rest_shape(side))
    at = onset if turns else 0.0  # the onset coordinate: an angle, or a displacement
    centre = anchor.to_world([math.log(L / whisker.length), at, math.log(m)])[0][0]
    if whisker.uniform:
        loads = _core_loads(mode, L, m, mu, controls, side, whisker)
        y = np.vstack([np.zeros((free, 3)), loads])
    else:
        from tactile.estimation.model import exact_loads

        fine, keep = _substeps(path, free - 1, 2, _ONSET_SUBSTEPS)
        y = exact_loads(centre, R, mu, poses_at(fine), whisker)[keep]
    t = t0 + np.arange(n) / rate
    return t, poses, y, centre, R


def _substeps(path: Array, start: int, intervals: int, k: int) -> tuple[Array, NDArray[np.intp]]:
    """``path`` (n,) with ``k`` equal substeps in its ``intervals`` intervals from node
    ``start``, and the indices of the original nodes in it."""
    ends = path[start : start + intervals + 1]
    inner = (ends[:-1, None] + np.diff(ends)[:, None] * np.arange(1, k)[None, :] / k).ravel()
    fine = np.concatenate([path[: start + 1], np.sort(np.concatenate([inner, ends[1:]])),
                           path[start + intervals + 1 :]])  # fmt: skip
    after = np.arange(start + intervals + 1, len(path)) + intervals * (k - 1)
    keep = np.concatenate([np.arange(start + 1), start + k * np.arange(1, intervals + 1), after])
    return fine, keep


def _core_loads(mode: str, L: float, m: float, mu: float, controls: Array, side: int,
                whisker: Whisker) -> Array:  # fmt: skip
    """Base-frame loads (n, 3), SI, of :func:`single_post` from the contact core."""
    from tactile.mechanics.drive import MODES
    from tactile.mechanics.quasistatic import ContactProblem, sweep

    res = sweep(ContactProblem(MODES[mode](m), whisker.length / L, mu), at=controls)
    force, moment = whisker.EI / L**2, whisker.EI / L
    loads = np.full((len(controls), 3), np.nan)
    for k, p in enumerate(res.points):
        lam = controls[k] if mode == "rotation" else 0.0
        c, s = math.cos(lam), math.sin(lam)  # onset frame -> base frame
        fx, fy = c * p.loads.Fx + s * p.loads.Fy, -s * p.loads.Fx + c * p.loads.Fy
        loads[k] = (fx * force, side * fy * force, side * p.loads.M * moment)
    return loads


def whisked_post(**options: Any) -> tuple[Array, Array, Array, Array, float]:
    """:func:`single_post` with ``mode = "rotation"``: a base whisked into a post."""
    return single_post("rotation", **options)


def _control_end(mode: str, distance: float, m: float, mu: float, whisker: Whisker,
                 side: int) -> float:  # fmt: skip
    """Last control of a single-post sweep: the cap, or 0.9 of the detachment control
    (from the contact core, or for a tapered or curved whisker the last sliding state of
    :func:`tactile.estimation.lookup.trace_from_rest` on a grid of 1/40 of the cap / 0.9;
    ``side`` says which side of a curved whisker the post touches)."""
    cap = _CONTROL_CAP[mode]
    if whisker.uniform:
        from tactile.mechanics.drive import MODES
        from tactile.mechanics.quasistatic import ContactProblem, sweep

        res = sweep(ContactProblem(MODES[mode](m), 1.0 / distance, mu), until=cap / 0.9)
        end = res.detachment.control
    else:
        from tactile.estimation.lookup import trace_from_rest

        grid = np.linspace(0.0, cap / 0.9, 41)
        res = trace_from_rest(mode, whisker.side_profile(side), np.array([distance]), np.array([m]),
                              np.array([mu]), grid)  # fmt: skip
        lost = np.flatnonzero(res.status[0] != 0)
        end = grid[lost[0] - 1] if lost.size else None
    return cap if end is None or not math.isfinite(end) else min(cap, 0.9 * end)


def _single(
    name: str, family: str, seed: int, rng: np.random.Generator, spec: SuiteSpec,
    distance: float, m: float, mu: float,
) -> Sweep:  # fmt: skip
    """A whisked (``family = "whisk"``, ``"taper"`` or ``"curve"``) or translated
    single-post sweep."""
    from tactile.estimation.crlb import crlb
    from tactile.estimation.fit import Observation
    from tactile.estimation.model import classify_motion

    w = {"taper": TAPER_WHISKER, "curve": CURVE_WHISKER}.get(family, BENCH_WHISKER)
    L = distance * w.length
    n = int(rng.integers(spec.frames[0], spec.frames[1] + 1))
    side = int(rng.choice((-1, 1)))
    base = (float(rng.uniform(-0.02, 0.02)), float(rng.uniform(-0.02, 0.02)))
    mode = "translation" if family == "translate" else "rotation"
    end = _control_end(mode, distance, m, mu, w, side)
    controls = np.linspace(end / n, end, n)
    spread = math.pi if family == "translate" else 0.3
    onset = float(rng.uniform(-spread, spread))
    t, poses, y, centre, R = single_post(mode, L=L, m=m, mu=mu, controls=controls, onset=onset,
                                         side=side, base=base, whisker=w)  # fmt: skip
    if not np.all(np.isfinite(y)):
        raise RuntimeError(f"suite: {name}: the solver lost the contact it traced "
                           f"before slip-off (distance {distance}, m {m}, mu {mu})")  # fmt: skip
    frames = Frames(t, np.zeros(len(t), dtype=np.int64), poses, y)
    contact = slice(_FREE, None)
    obs = Observation(classify_motion(poses[contact], w.length), w, t[contact], poses[contact],
                      y[contact])  # fmt: skip
    noise = Noise(tuple(float(v) for v in np.max(np.abs(y), axis=0)))  # type: ignore[arg-type]
    bound = crlb([obs], (float(centre[0]), float(centre[1])), R, mu, noise)
    truth = np.array([[centre[0], centre[1], R, mu, L, w.length]])
    params = (("distance", distance), ("m", m), ("mu", mu), ("side", float(side)),
              ("angle", onset), ("frames", float(n)))  # fmt: skip
    return Sweep(name, family, (w,), mu, frames, truth, bound[None], seed, params)


# ----------------------------------------------------------------------------------------
# post fields from the scene simulator
# ----------------------------------------------------------------------------------------


def _field_posts(rng: np.random.Generator, pose: Array) -> tuple[Array, Array]:
    """Three posts around a whisker mounted at ``pose``: centres (3, 2) and radii (3,)."""
    first = int(rng.choice((-1, 1)))
    centres, radii = [], []
    for side in (first, first, -first):
        L = rng.uniform(0.35, 0.85) * BENCH_WHISKER.length
        R = math.exp(rng.uniform(math.log(0.03), math.log(0.3))) * L
        touch = pose[2] + side * rng.uniform(0.05, 0.3)
        tangent = np.array([math.cos(touch), math.sin(touch)])
        normal = side * np.array([-tangent[1], tangent[0]])
        centres.append(pose[:2] + L * tangent + R * normal)
        radii.append(R)
    return np.array(centres), np.array(radii)


def _longest_run(rows: NDArray[np.int64]) -> int:
    """Length of the longest run of consecutive integers in ``rows`` (sorted, unique)."""
    if len(rows) == 0:
        return 0
    breaks = np.flatnonzero(np.diff(rows) != 1)
    edges = np.concatenate([[-1], breaks, [len(rows) - 1]])
    return int(np.max(np.diff(edges)))


def _field(name: str, seed: int, rng: np.random.Generator) -> Sweep:
    """A post field (module docstring), drawn again until it is a benchmark sweep."""
    from tactile.scene.schema import Scene
    from tactile.simulate import sweep_scene

    w = BENCH_WHISKER
    freq, amplitude, rate, n = _FIELD_WHISK
    for _ in range(_FIELD_ATTEMPTS):
        pose = np.array([rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02),
                         rng.uniform(-math.pi, math.pi)])  # fmt: skip
        mu = float(rng.uniform(0.1, 0.4))
        centres, radii = _field_posts(rng, pose)
        gaps = [np.hypot(*(centres[i] - centres[j])) - radii[i] - radii[j]
                for i in range(3) for j in range(i)]  # fmt: skip
        if min(gaps) < _FIELD_GAP:
            continue
        scene = Scene.from_dict({
            "base": {"pose": pose.tolist(), "motion": [
                {"kind": "whisk", "frequency": freq, "amplitude": amplitude}]},
            "whiskers": [{"name": "w", "length": w.length, "EI": w.EI, "mu": mu}],
            "obstacles": [{"centre": c.tolist(), "radius": float(r)}
                          for c, r in zip(centres, radii, strict=True)],
            "sensor": {"rate": rate, "frames": n},
        })  # fmt: skip
        sig = sweep_scene(scene, detail=True)
        contacts = cast("ContactTable", sig.contacts)  # a sweep with detail has them
        loads = np.stack([sig.fx, sig.fy, sig.m], axis=1)
        touched = np.flatnonzero([_longest_run(contacts.row[contacts.obstacle == j])
                                  >= _FIELD_TRUTH_FRAMES for j in range(len(radii))])  # fmt: skip
        failed = any(e.kind == "solver-failure" for e in sig.events)
        if failed or len(touched) < 2 or not np.all(np.isfinite(loads)):
            continue
        base = np.stack([sig.base_x, sig.base_y, sig.base_angle], axis=1)
        frames = Frames(sig.t, sig.whisker.astype(np.int64), base, loads)
        c, r = centres[touched], radii[touched]
        L = np.sqrt(np.sum((c - pose[:2]) ** 2, axis=1) - r**2)
        truth = np.column_stack([c, r, np.full(len(r), mu), L, np.full(len(r), w.length)])
        params = (("mu", mu), ("posts", 3.0), ("touched", float(len(touched))))
        return Sweep(name, "field", (w,), mu, frames, truth, np.full((len(r), 3, 3), np.nan),
                     seed, params)  # fmt: skip
    raise RuntimeError(f"suite: {name}: no valid post field in {_FIELD_ATTEMPTS} draws")


# ----------------------------------------------------------------------------------------
# robots that drive while they whisk, from the scene simulator
# ----------------------------------------------------------------------------------------


def _drive_whiskers(count: int, kind: str) -> tuple[Whisker, ...]:
    """A drive sweep's whiskers: :data:`BENCH_WHISKER` (``count`` of them graded from
    0.75 to 1.1 of its length), or the tapered or the curved one alone."""
    if kind != "uniform":
        return ({"taper": TAPER_WHISKER, "curve": CURVE_WHISKER}[kind],)
    scale = np.linspace(0.75, 1.1, count) if count > 1 else np.ones(1)
    return tuple(replace(BENCH_WHISKER, length=float(BENCH_WHISKER.length * s)) for s in scale)


def _drive_scene(rng: np.random.Generator, whiskers: tuple[Whisker, ...], path: str,
                 mu: float) -> dict[str, Any]:  # fmt: skip
    """A drive sweep's scene (module docstring) as a scene document, without its posts."""
    freq, amplitude, rate, n = _DRIVE_WHISK
    scale = max(w.length for w in whiskers)
    heading = float(rng.uniform(-math.pi, math.pi))
    speed = float(rng.uniform(*_DRIVE_SPEED)) * scale
    if path == "straight":
        motion: dict[str, Any] = {"kind": "translation", "velocity": [speed, 0.0]}
    else:
        turn = float(rng.choice((-1, 1)) * rng.uniform(*_DRIVE_TURN))
        t = np.linspace(0.0, n / rate, _DRIVE_KNOTS)
        x, y = speed * np.sin(turn * t) / turn, speed * (1.0 - np.cos(turn * t)) / turn
        motion = {"kind": "path", "waypoints": np.column_stack([t, x, y, turn * t]).tolist()}
    angles = np.linspace(-0.5, 0.5, len(whiskers)) if len(whiskers) > 1 else np.zeros(1)
    mounts = [{"name": f"w{i}", "length": w.length, "EI": w.EI, "taper": w.taper,
               "rest_curvature": w.rest_curvature, "mu": mu, "angle": float(a),
               "offset": [0.12 * scale * math.cos(a), 0.12 * scale * math.sin(a)]}
              for i, (w, a) in enumerate(zip(whiskers, angles, strict=True))]  # fmt: skip
    return {
        "base": {"pose": [0.0, 0.0, heading], "motion": [
            motion, {"kind": "whisk", "frequency": freq, "amplitude": amplitude}]},
        "whiskers": mounts,
        "sensor": {"rate": rate, "frames": n},
    }  # fmt: skip


def _drive_post(rng: np.random.Generator, scene: Any, whiskers: tuple[Whisker, ...],
                duration: float) -> tuple[Array, float]:  # fmt: skip
    """A post that a drawn whisker's rest shape meets at a drawn time, on the side the
    base's motion carries that point to: centre (2,) and radius, m."""
    from tactile.scene.motion import whisker_base_poses, whisker_base_rates

    j = int(rng.integers(len(whiskers)))
    w = whiskers[j]
    t = float(rng.uniform(0.1, 0.7)) * duration
    pose, rate = whisker_base_poses(scene, t)[j], whisker_base_rates(scene, t)[j]
    distance = float(rng.uniform(0.35, 0.85))
    m = math.exp(rng.uniform(math.log(0.03), math.log(0.3)))
    c, s = math.cos(pose[2]), math.sin(pose[2])
    point = distance * w.length * np.array([c, s])
    velocity = rate[:2] + rate[2] * np.array([-point[1], point[0]])
    side = 1 if float(velocity @ np.array([-s, c])) >= 0.0 else -1
    anchor = Anchor("rotation", side, (float(pose[0]), float(pose[1]), float(pose[2])),
                    w.length, w.rest_shape(side))  # fmt: skip
    centre = anchor.to_world([math.log(distance), float(pose[2]), math.log(m)])[0][0]
    return np.asarray(centre, dtype=float), m * distance * w.length


def _touching(sig: Any, count: int, j: int) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Per frame and whisker (frames, count): touching post ``j``, touching another."""
    contacts = sig.contacts
    frame, whisker = contacts.row // count, contacts.row % count
    mine = np.zeros((len(sig.t) // count, count), dtype=bool)
    other = np.zeros_like(mine)
    mine[frame[contacts.obstacle == j], whisker[contacts.obstacle == j]] = True
    other[frame[contacts.obstacle != j], whisker[contacts.obstacle != j]] = True
    return mine, other


def _drive_bound(sig: Any, j: int, whiskers: tuple[Whisker, ...], truth: Array,
                 noise: Noise) -> Array:  # fmt: skip
    """The Cramér-Rao bound (3, 3) of post ``j`` (``truth``: its row) of a drive sweep
    from the exact model, over the episodes in which a whisker, free before, touches that
    post alone (up to :data:`_DRIVE_LEAD` free frames first); NaN if there is none."""
    from tactile.estimation.crlb import crlb
    from tactile.estimation.fit import Observation
    from tactile.estimation.model import classify_motion

    count = len(whiskers)
    mine, other = _touching(sig, count, j)
    observations = []
    for i, w in enumerate(whiskers):
        alone, free = mine[:, i] & ~other[:, i], ~mine[:, i] & ~other[:, i]
        for s in np.flatnonzero(alone[1:] & free[:-1]) + 1:
            e = s + (int(np.argmin(alone[s:])) if not np.all(alone[s:]) else len(alone) - s)
            busy = np.flatnonzero(~free[:s])
            lead = min(_DRIVE_LEAD, int(s - busy[-1] - 1) if busy.size else int(s))
            k = np.arange(s - lead, e) * count + i
            base = np.stack([sig.base_x[k], sig.base_y[k], sig.base_angle[k]], axis=1)
            loads = np.stack([sig.fx[k], sig.fy[k], sig.m[k]], axis=1)
            observations.append(Observation(classify_motion(base, w.length), w, sig.t[k],
                                            base, loads, lead=lead))  # fmt: skip
    if not observations:
        return np.full((3, 3), np.nan)
    return crlb(observations, (float(truth[0]), float(truth[1])), float(truth[2]),
                float(truth[3]), noise)  # fmt: skip


def _drive(name: str, seed: int, rng: np.random.Generator, index: int) -> Sweep:
    """A drive sweep (module docstring), drawn again until it is a benchmark sweep."""
    from tactile.scene.schema import Scene
    from tactile.simulate import sweep_scene

    count, posts, path, kind = _DRIVES[index % len(_DRIVES)]
    whiskers = _drive_whiskers(count, kind)
    _, _, rate, n = _DRIVE_WHISK
    for _ in range(_DRIVE_ATTEMPTS):
        mu = float(rng.uniform(0.1, 0.4))
        data = _drive_scene(rng, whiskers, path, mu)
        bare = Scene.from_dict(data)
        drawn = [_drive_post(rng, bare, whiskers, n / rate) for _ in range(posts)]
        centres, radii = np.array([c for c, _ in drawn]), np.array([r for _, r in drawn])
        if not _drive_clear(bare, whiskers, centres, radii, n / rate):
            continue
        data["obstacles"] = [{"centre": c.tolist(), "radius": float(r)}
                             for c, r in zip(centres, radii, strict=True)]  # fmt: skip
        sig = sweep_scene(Scene.from_dict(data), detail=True)
        loads = np.stack([sig.fx, sig.fy, sig.m], axis=1)
        if any(e.kind == "solver-failure" for e in sig.events) or not np.all(np.isfinite(loads)):
            continue
        runs = [max(_longest_run(np.flatnonzero(col)) for col in _touching(sig, count, j)[0].T)
                for j in range(posts)]  # fmt: skip
        if min(runs) < _FIELD_TRUTH_FRAMES:  # every post is met, none only grazed
            continue
        contacts = cast("ContactTable", sig.contacts)
        truth = []
        for j in range(posts):
            row = contacts.row[contacts.obstacle == j][0]
            first = np.flatnonzero(contacts.obstacle == j)[0]
            reach = math.hypot(contacts.x[first] - sig.base_x[row],
                               contacts.y[first] - sig.base_y[row])  # fmt: skip
            truth.append([*centres[j], radii[j], mu, reach, whiskers[row % count].length])
        truth_a = np.array(truth)
        noise = Noise(tuple(float(v) for v in np.max(np.abs(loads), axis=0)))  # type: ignore[arg-type]
        bound = np.stack([_drive_bound(sig, j, whiskers, truth_a[j], noise) for j in range(posts)])
        base = np.stack([sig.base_x, sig.base_y, sig.base_angle], axis=1)
        frames = Frames(sig.t, sig.whisker.astype(np.int64), base, loads)
        params = (("mu", mu), ("whiskers", float(count)), ("posts", float(posts)),
                  ("arc", float(path == "arc")))  # fmt: skip
        return Sweep(name, "drive", whiskers, mu, frames, truth_a, bound, seed, params)
    raise RuntimeError(f"suite: {name}: no valid drive sweep in {_DRIVE_ATTEMPTS} draws")


def _drive_clear(scene: Any, whiskers: tuple[Whisker, ...], centres: Array, radii: Array,
                 duration: float) -> bool:  # fmt: skip
    """Whether the posts keep :data:`_FIELD_GAP` (scaled to the whiskers) apart and clear
    of every whisker base over the sweep, and no whisker's rest shape meets one at the start."""
    from tactile.estimation.model import undeformed_gap
    from tactile.scene.motion import whisker_base_poses

    scale = max(w.length for w in whiskers)
    gap = _FIELD_GAP * scale / BENCH_WHISKER.length
    k = len(radii)
    if any(np.hypot(*(centres[a] - centres[b])) - radii[a] - radii[b] < gap
           for a in range(k) for b in range(a)):  # fmt: skip
        return False
    poses = whisker_base_poses(scene, np.linspace(0.0, duration, 200))  # (200, w, 3)
    d = np.hypot(poses[..., None, 0] - centres[:, 0], poses[..., None, 1] - centres[:, 1])
    if np.any(d - radii < _DRIVE_CLEARANCE * scale):
        return False
    return all(undeformed_gap(poses[:1, i], c, float(r), w)[0] > 0.0
               for i, w in enumerate(whiskers) for c, r in zip(centres, radii, strict=True))


# ----------------------------------------------------------------------------------------
# the suite, and its cache
# ----------------------------------------------------------------------------------------


def generate_sweeps(spec: SuiteSpec, progress: Any = None, cluster: Any = None
                    ) -> tuple[Sweep, ...]:  # fmt: skip
    """Make every sweep of ``spec`` (no cache; module docstring).

    Parameters
    ----------
    spec : SuiteSpec
    progress : tactile.progress.Progress, optional
        Advanced by one per sweep (its ``total`` is set here).
    cluster : distributed.Client, optional
        Make the sweeps as tasks on it (:func:`tactile.cluster.map_tasks`); the same
        sweeps, bit for bit.

    Returns
    -------
    tuple of Sweep
        Whisked posts (grid order, cycled), translations, fields, tapered and curved
        whisks, drives. Sweep ``i`` of family ``f`` draws from
        ``numpy.random.default_rng([spec.seed, f, i])``.
    """
    from tactile.cluster import map_tasks

    grid = spec.grid
    whisks = len(grid) if spec.whisks is None else spec.whisks
    plan: list[tuple[str, int, tuple[float, float, float] | None]] = []
    plan += [("whisk", i, grid[i % len(grid)]) for i in range(whisks)]
    plan += [(family, i, None) for family, count in (
        ("translate", spec.translations), ("field", spec.fields), ("taper", spec.tapers),
        ("curve", spec.curves), ("drive", spec.drives)) for i in range(count)]  # fmt: skip
    if progress is not None:
        progress.total = len(plan)
    out = map_tasks(cluster, _make_sweep, plan, shared={"spec": spec}, progress=progress)
    if progress is not None:
        progress.close()
    return tuple(out)


def _make_sweep(item: tuple[str, int, tuple[float, float, float] | None], *,
                spec: SuiteSpec) -> Sweep:  # fmt: skip
    """Sweep ``i`` of ``family`` (``item``: with its grid cell for a whisked post)."""
    family, i, cell = item
    seed = int(np.random.SeedSequence([spec.seed, FAMILIES.index(family), i])
               .generate_state(1)[0])  # fmt: skip
    rng = np.random.default_rng([spec.seed, FAMILIES.index(family), i])
    name = f"{family}-{i:02d}"
    if family == "field":
        return _field(name, seed, rng)
    if family == "drive":
        return _drive(name, seed, rng, i)
    if cell is None:
        cell = (float(rng.uniform(0.3, 0.9 if family == "translate" else 0.8)),
                math.exp(rng.uniform(math.log(0.02), math.log(0.5))),
                float(rng.uniform(0.0, 0.5)))  # fmt: skip
    return _single(name, family, seed, rng, spec, *cell)


def _source_hash() -> str:
    root = pathlib.Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for name in _SOURCES:
        h.update((root / name).read_bytes())
    return h.hexdigest()


def suite_key(spec: SuiteSpec) -> str:
    """The cache key of ``spec`` (module docstring; hex, 20 characters)."""
    from tactile import __version__
    from tactile.estimation.lookup import solver_hash

    text = repr((SUITE_VERSION, __version__, solver_hash(), _source_hash(),
                 sorted(asdict(spec).items())))  # fmt: skip
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _meta(spec: SuiteSpec, key: str, sweeps: tuple[Sweep, ...]) -> dict[str, Any]:
    from tactile import __version__

    return {
        "suite_version": SUITE_VERSION, "tactile_version": __version__, "key": key,
        "spec": asdict(spec),
        "sweeps": [{"name": s.name, "family": s.family, "mu": s.mu, "seed": s.seed,
                    "whiskers": [asdict(w) for w in s.whiskers],
                    "params": [list(p) for p in s.params]} for s in sweeps],
    }  # fmt: skip


def _save(path: pathlib.Path, spec: SuiteSpec, key: str, sweeps: tuple[Sweep, ...]) -> None:
    from tactile.fileio import atomic_path

    arrays: dict[str, Any] = {"meta": np.array(json.dumps(_meta(spec, key, sweeps)))}
    for i, s in enumerate(sweeps):
        f = s.frames
        named = {"t": f.t, "whisker": f.whisker, "base": f.base, "loads": f.loads,
                 "truth": s.truth, "bound": s.bound}  # fmt: skip
        arrays.update({f"{i}.{k}": v for k, v in named.items()})
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp, open(tmp, "wb") as out:
        np.savez(out, **arrays)


def _read(path: pathlib.Path, key: str) -> tuple[Sweep, ...] | None:
    """The cached sweeps, or ``None`` if the file is missing, unreadable or not ``key``'s."""
    import zipfile

    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            if meta.get("key") != key or meta.get("suite_version") != SUITE_VERSION:
                return None
            out = []
            for i, s in enumerate(meta["sweeps"]):
                frames = Frames(data[f"{i}.t"], data[f"{i}.whisker"], data[f"{i}.base"],
                                data[f"{i}.loads"])  # fmt: skip
                out.append(Sweep(
                    s["name"], s["family"], tuple(Whisker(**w) for w in s["whiskers"]),
                    s["mu"], frames, data[f"{i}.truth"], data[f"{i}.bound"], s["seed"],
                    tuple((str(k), float(v)) for k, v in s["params"]),
                ))  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile):
        return None
    return tuple(out)


def load_suite(
    spec: SuiteSpec | str,
    *,
    directory: str | os.PathLike[str] | None = None,
    progress: Any = None,
    cluster: Any = None,
) -> Suite:
    """The suite of ``spec``: from the cache if valid, else generated and cached.

    Parameters
    ----------
    spec : SuiteSpec or str
        A spec, or the name of a built-in one (:data:`SUITES`).
    directory : path-like, optional
        Cache directory; default :func:`tactile.estimation.lookup.cache_dir`.
    progress : tactile.progress.Progress, optional
        Passed to :func:`generate_sweeps` when the suite is generated.
    cluster : distributed.Client, optional
        Where :func:`generate_sweeps` makes the sweeps (default: this process).

    Returns
    -------
    Suite

    Raises
    ------
    TactileInputError
        For an unknown suite name.
    """
    from tactile.estimation.lookup import cache_dir

    if isinstance(spec, str):
        if spec not in SUITES:
            raise TactileInputError(f"suite: must be one of {', '.join(SUITES)}, got {spec!r}")
        spec = SUITES[spec]
    key = suite_key(spec)
    folder = pathlib.Path(directory) if directory is not None else cache_dir()
    path = folder / f"suite-{spec.name}-{key}.npz"
    sweeps = _read(path, key) if path.exists() else None
    if sweeps is not None:
        return Suite(spec, key, sweeps, True, path)
    sweeps = generate_sweeps(spec, progress, cluster)
    _save(path, spec, key, sweeps)
    return Suite(spec, key, sweeps, False, path)
