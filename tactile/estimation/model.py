"""The forward measurement model: an obstacle and a base path -> the base loads.

Two paths compute the loads ``(fx, fy, m)`` (SI, base frame) a whisker's base measures
for an obstacle ``(centre, R, mu)``:

* **lookup** (:class:`LookupModel`), for the motions the scaling laws admit
  (:mod:`tactile.estimation.lookup`): the base turning about its own point (whisking) or
  translating across the whisker at a fixed angle, monotonically since first contact.
  Then every frame is independent of the others: from the frame's base pose and the
  obstacle alone follow the contact distance at first touch ``L``, ``m = R/L`` and the
  control since first contact ``lambda``, and the table gives the loads in units of
  ``EI/L^2`` and ``EI/L``.

  *Rotation.* With the centre in the (mirrored, see below) base frame at polar
  ``(rho, phi)``, the whisker first touched the disk when it was tangent to it, so
  ``L = sqrt(rho^2 - R^2)`` and ``lambda = asin(R/rho) - phi``.
  *Translation* across the whisker (toward its ``+y``): the centre sat at ``(L, R)`` in
  the base frame at first touch and moves to ``(L, R - d)``, so ``L = c_x`` and
  ``lambda = (R - c_y)/L``.

  An obstacle on the whisker's right (``side = -1``: the whisker turns clockwise or
  moves toward its ``-y``) is the mirror image: ``y -> -y`` in the base frame, and
  ``fy, M`` change sign (docs/mechanics.md, "Obstacle side").

  *Curved whiskers* rest on an arc (a constant rest curvature ``kappa0``) or a curve
  (a sampled one), and ``L`` is the arc length at first touch
  (:mod:`tactile.mechanics.touch`): the centre sat at ``q = p(L) + R nu(phi(L))``, on
  the arc ``(0, R) + (1 - kappa R) p(L)`` with ``kappa = side kappa0`` (the mirror image
  curls the other way). In rotation ``L`` follows from the centre's distance, and
  ``lambda`` is ``q``'s polar angle less the centre's; in translation ``L`` follows from
  ``c_x = q_x``, and ``lambda = (q_y - c_y)/L``. Straight, ``q = (L, R)``: the formulas
  above.
* **exact**, for any base path. :func:`exact_loads` is the scene sweep itself
  (:func:`tactile.simulate.sweep_scene`) on a one-whisker, one-post scene whose base
  follows the frames' poses, with the full friction history (stick, reversed slip): it
  is the simulator, so it reproduces it, at the cost of a contact continuation per post.
  :func:`exact_loads_batch`, what the fits call, marches the candidate posts of a
  uniform straight whisker through the frames together
  (:func:`tactile.mechanics.march.march`: the contact core's residual and phase rules,
  vectorised over the posts and, along a steady slide, over the frames), and hands what
  the march does not follow (pull-off and the tip phase, a fold, a tapered or curved
  whisker) to :func:`exact_loads`. The two agree to 1e-10 of full scale on whisk and
  drive sweeps (tests/estimation/test_exact_model.py).

Which model applies follows from the base poses alone (:func:`classify_motion`).
"""

from __future__ import annotations

import copy
import math
import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError
from tactile.estimation.lookup import Table, TableSpec, load_table, scaled_spec
from tactile.whisker import Whisker

__all__ = [
    "Motion",
    "LookupModel",
    "classify_motion",
    "onset_geometry",
    "exact_loads",
    "exact_loads_batch",
    "undeformed_gap",
    "MOTION_TOL",
]

#: Relative tolerance (of the whisker length, or rad) within which the base counts as
#: not moving, not turning, or moving exactly across the whisker.
MOTION_TOL = 1e-9

Array = NDArray[np.float64]

#: ``d log(loads) / d log L`` of the scaling: forces go as ``EI / L^2``, the moment as
#: ``EI / L``.
_SCALING = np.array([-2.0, -2.0, -1.0])


@dataclass(frozen=True)
class Motion:
    """How the base moved during an episode, as far as the model is concerned.

    Attributes
    ----------
    kind : {"rotation", "translation", "path"}
        ``rotation``: the base point is fixed and the angle changes; ``translation``: the
        angle is fixed and the base moves across the whisker; ``path``: anything else
        (only the exact model applies).
    side : int
        ``+1`` when the motion drives the whisker toward its left (counter-clockwise
        turn, or motion toward the base frame's ``+y``), so a touched obstacle lies on
        its left; ``-1`` for the right.
    usable : int
        How many leading frames of the episode the lookup admits (the control is
        monotonic over them); 0 for ``path``.
    """

    kind: str
    side: int
    usable: int


def classify_motion(base: ArrayLike, length: float) -> Motion:
    """Classify an episode's base motion from its poses.

    Parameters
    ----------
    base : array_like, shape (n, 3)
        The episode's base poses ``(x, y, angle)`` (m, m, rad), in time order.
    length : float
        Whisker length (m): the scale of the position tolerance.

    Returns
    -------
    Motion
    """
    b = np.asarray(base, dtype=float)
    if b.ndim != 2 or b.shape[1] != 3 or len(b) == 0:
        raise TactileInputError(f"base: must have shape (n >= 1, 3), got {np.shape(base)}")
    moved = b[:, :2] - b[0, :2]
    turned = b[:, 2] - b[0, 2]
    still = np.max(np.hypot(moved[:, 0], moved[:, 1])) <= MOTION_TOL * length
    fixed_angle = np.max(np.abs(turned)) <= MOTION_TOL
    if still and not fixed_angle:
        return Motion("rotation", int(np.sign(turned[np.argmax(np.abs(turned))])),
                      _monotonic_prefix(turned))  # fmt: skip
    if fixed_angle and not still:
        th = b[0, 2]
        across = -math.sin(th) * moved[:, 0] + math.cos(th) * moved[:, 1]
        along = math.cos(th) * moved[:, 0] + math.sin(th) * moved[:, 1]
        if np.max(np.abs(along)) <= MOTION_TOL * length:
            return Motion("translation", int(np.sign(across[np.argmax(np.abs(across))])),
                          _monotonic_prefix(across))  # fmt: skip
    return Motion("path", 1, 0)


def _monotonic_prefix(x: Array) -> int:
    """Length of the leading run of ``x`` that never turns back (ties allowed)."""
    if len(x) < 2:
        return len(x)
    step = np.diff(x)
    sign = np.sign(step[np.flatnonzero(step)[0]]) if np.any(step) else 1.0
    back = np.flatnonzero(sign * step < 0)
    return int(back[0] + 1) if back.size else len(x)


def onset_geometry(
    kind: str, side: int, centre: Array, radius: Array, base: Array, rest: Any = None
) -> tuple[Array, Array, Array]:
    """First-touch arc length, ``m`` and control since first touch for obstacles at frames.

    Parameters
    ----------
    kind : {"rotation", "translation"}
        The episode's motion.
    side : int
        ``+1`` obstacle on the whisker's left, ``-1`` right.
    centre : ndarray, shape (k, 2)
        Obstacle centres, m (world).
    radius : ndarray, shape (k,)
        Obstacle radii, m.
    base : ndarray, shape (k, 3)
        Base poses at the frames (m, m, rad).
    rest : RestArc or RestCurve, optional
        The whisker's rest shape as the obstacle's side sees it
        (:meth:`tactile.whisker.Whisker.rest_shape` of ``side``, m); default straight.

    Returns
    -------
    L : ndarray, shape (k,)
        Arc length from the base to the contact at first touch, m (NaN where the base is
        inside, or the obstacle is beyond the arc's reach: :mod:`tactile.mechanics.touch`).
    m : ndarray, shape (k,)
        ``R / L``.
    control : ndarray, shape (k,)
        Since first touch: rad (rotation) or units of ``L`` (translation); ``<= 0``
        before the touch.
    """
    straight = rest is None or rest.straight
    dx, dy = centre[:, 0] - base[:, 0], centre[:, 1] - base[:, 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        if kind == "rotation":
            # Polar angle of the centre relative to the clamped tangent (no trigonometry
            # of the base angle needed).
            L = np.sqrt(dx * dx + dy * dy - radius * radius)
            rel = np.arctan2(dy, dx) - base[:, 2]
            rel = (rel + np.pi) % (2 * np.pi) - np.pi
            if straight:
                control = np.arctan(radius / L) - side * rel
            else:
                L = rest.rotation_touch(L, radius)
                qx, qy = rest.centre(L, radius)
                control = np.arctan2(qy, qx) - side * rel
        else:
            c, s = np.cos(base[:, 2]), np.sin(base[:, 2])
            cx, cy = c * dx + s * dy, side * (-s * dx + c * dy)
            L = np.where(cx > 0, cx, np.nan)
            if straight:
                control = (radius - cy) / L
            else:
                L = rest.translation_touch(L, radius)
                control = (rest.centre(L, radius)[1] - cy) / L
    return L, radius / L, control


class LookupModel:
    """The lookup measurement model (module docstring) for rotation and translation.

    A tapered or curved whisker (``Whisker.taper > 1``, ``Whisker.rest_curvature != 0``,
    constant or sampled, or a sampled ``Whisker.stiffness``) has its own table, built
    for its profile and cached
    (:meth:`tactile.estimation.lookup.TableSpec.shaped`): its state depends on the
    first-touch arc length ``L/L_w`` too, which the model passes as the table's fourth
    coordinate. A curved whisker has a table per side, the concave and the convex
    (:attr:`tactile.estimation.lookup.TableSpec.curvature`).

    Parameters
    ----------
    polish : bool
        Newton-polish the table's interpolation on the exact residual
        (:meth:`tactile.estimation.lookup.Table.evaluate`): exact to the solver's
        tolerance, about 4x slower (uniform whisker).
    directory : path-like, optional
        Table cache directory (default :func:`tactile.estimation.lookup.cache_dir`).
    specs : dict of str to TableSpec, optional
        The uniform whisker's table of each mode (default ``TableSpec(mode)``, the
        standard grids); a coarser grid builds faster (tests) and interpolates less
        accurately.
    resolution : float
        The tapered tables' resolution relative to their standard grid
        (:func:`tactile.estimation.lookup.scaled_spec`).

    Notes
    -----
    Tables are loaded (or built and cached) on first use of each mode, taper and
    curvature on the obstacle's side; the model holds no other state.
    """

    def __init__(self, *, polish: bool = False, directory: str | os.PathLike[str] | None = None,
                 specs: dict[str, TableSpec] | None = None,
                 resolution: float = 1.0) -> None:  # fmt: skip
        self.polish = polish
        self._directory = directory
        self._specs = dict(specs or {})
        self._resolution = resolution
        self._tables: dict[tuple[Any, ...], Table] = {}
        self._loading = [0.0]  # shared with :meth:`unpolished`'s twin, as the tables are

    @property
    def loading_seconds(self) -> float:
        """Wall time spent loading (or building) tables so far, s."""
        return self._loading[0]

    def unpolished(self) -> LookupModel:
        """The same model without the polish, sharing the loaded tables."""
        twin = copy.copy(self)
        twin.polish = False
        return twin

    def table(self, mode: str, whisker: Whisker | None = None, side: int = 1) -> Table:
        """The table of ``mode`` for ``whisker`` (default: a uniform one) and obstacles
        on its ``side`` (``+1`` left, ``-1`` right; a curved whisker's table depends on
        it), loaded on first use."""
        if whisker is None or whisker.uniform:
            key: tuple[Any, ...] = (mode,)
        else:
            key = (mode, whisker.taper, whisker.relative_curvature(side), whisker.stiffness)
        t = self._tables.get(key)
        if t is None:
            if len(key) == 1:
                spec = self._specs.get(mode) or TableSpec(mode)
            else:
                spec = scaled_spec(mode, self._resolution, *key[1:])
            t0 = time.perf_counter()
            t = self._tables[key] = load_table(spec, directory=self._directory)
            self._loading[0] += time.perf_counter() - t0
        return t

    def loads(
        self,
        motion: Motion,
        centre: ArrayLike,
        radius: ArrayLike,
        mu: ArrayLike,
        base: ArrayLike,
        whisker: Whisker,
    ) -> Array:
        """Predicted base loads, SI, broadcast over obstacles and frames.

        Parameters
        ----------
        motion : Motion
            The episode's motion (``rotation`` or ``translation``).
        centre : array_like, shape (k, 2) or (2,)
            Obstacle centres, m.
        radius, mu : array_like, shape (k,) or scalar
            Radii (m, ``> 0``) and friction coefficients.
        base : array_like, shape (k, 3) or (3,)
            Base poses of the frames (m, m, rad).
        whisker : tactile.whisker.Whisker
            Length (m) and ``EI`` (N·m²).

        Returns
        -------
        ndarray, shape (k, 3)
            ``(fx, fy, m)``: N, N, N·m in the base frame. Zero before first touch; NaN
            where the table does not apply (past slip-off or pull-off, a first touch
            beyond the tip, outside the table's ``m`` or ``mu`` range), which the fits
            read as no contact; ``+inf`` where the contact goes on in a state the table
            does not hold (on a curved whisker's concave side, from the snap until the
            contact slides again), which the fits and the filter leave out.
        """
        if motion.kind not in ("rotation", "translation"):
            raise TactileInputError(f"motion: the lookup needs rotation or translation, "
                                    f"got {motion.kind!r}")  # fmt: skip
        c = np.atleast_2d(np.asarray(centre, dtype=float))
        b = np.atleast_2d(np.asarray(base, dtype=float))
        k = max(len(c), len(b), np.size(radius), np.size(mu))
        c, b = np.broadcast_to(c, (k, 2)), np.broadcast_to(b, (k, 3))
        r = np.broadcast_to(np.asarray(radius, dtype=float), (k,))
        u = np.broadcast_to(np.asarray(mu, dtype=float), (k,))
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.loads_array(motion, c, r, u, b, whisker)

    def loads_batch(self, motion: Motion, centre: Array, radius: Array, mu: Array,
                    base: Array, whisker: Whisker) -> Array:  # fmt: skip
        """Loads of ``k`` obstacles at each of ``n`` frames, shape (k, n, 3).

        ``centre`` (k, 2), ``radius`` and ``mu`` (k,), ``base`` (n, 3); as :meth:`loads`
        otherwise.
        """
        k, n = len(centre), len(base)
        with np.errstate(invalid="ignore", divide="ignore"):
            h = self.loads_array(motion, np.repeat(centre, n, axis=0), np.repeat(radius, n),
                                 np.repeat(mu, n), np.tile(base, (k, 1)), whisker)  # fmt: skip
        return h.reshape(k, n, 3)

    def loads_array(self, motion: Motion, c: Array, r: Array, mu: Array, b: Array,
                    whisker: Whisker) -> Array:  # fmt: skip
        """:meth:`loads` of arrays already of shapes (k, 2), (k,), (k,), (k, 3), without
        broadcasting (the filter's hot path; the caller silences numpy's warnings of
        invalid values, which become NaN)."""
        L, m, control = onset_geometry(motion.kind, motion.side, c, r, b,
                                       whisker.rest_shape(motion.side))  # fmt: skip
        return self.loads_onset(motion, L, m, mu, control, whisker)

    def loads_onset(self, motion: Motion, L: Array, m: Array, mu: Array, control: Array,
                    whisker: Whisker) -> Array:  # fmt: skip
        """Loads from the onset quantities of :func:`onset_geometry` directly.

        Parameters
        ----------
        motion : Motion
            ``rotation`` or ``translation`` (the table, and the side).
        L : ndarray, shape (k,)
            First-touch arc length, m.
        m, mu, control : ndarray, shape (k,)
            ``R/L``, friction, control since first touch (``<= 0``: not yet touching).
        whisker : Whisker

        Returns
        -------
        ndarray, shape (k, 3)
            As :meth:`loads` (the caller silences numpy's warnings of invalid values).
        """
        return self._onset(motion, L, m, mu, control, whisker, gradient=False)[0]

    def gradient_onset(self, motion: Motion, L: Array, m: Array, mu: Array, control: Array,
                       whisker: Whisker) -> tuple[Array, Array]:  # fmt: skip
        """:meth:`loads_onset` and its derivatives.

        Returns
        -------
        loads : ndarray, shape (k, 3)
        gradient : ndarray, shape (k, 4, 3)
            ``d loads / d (log L, m, mu, control)``: the scaling's and the interpolating
            polynomial's (with ``polish`` the values are the solver's, their derivatives
            still the table's, about ``1e-6`` relative off); zero where not yet touching.
        """
        return self._onset(motion, L, m, mu, control, whisker, gradient=True)  # type: ignore[return-value]

    def _onset(self, motion: Motion, L: Array, m: Array, mu: Array, control: Array,
               whisker: Whisker, *, gradient: bool) -> tuple[Array, Array | None]:  # fmt: skip
        # Arrays are filled in place rather than stacked: this is the filter's hot path.
        touching = control > 0
        table = self.table(motion.kind, whisker, motion.side)
        shaped = table.spec.has_distance
        k = len(L)
        q = np.empty((k, 4 if shaped else 3))
        q[:, 0], q[:, 1], q[:, 2] = m, mu, np.where(touching, control, 0.0)
        if shaped:
            q[:, 3] = L / whisker.length
        grad = None
        if gradient:
            values, grad = table.gradient_points(q)
        if self.polish:
            values = np.stack(table.evaluate(*q.T, polish=True), axis=1)
        elif not gradient:
            values = table.interpolate_points(q)
        moment = whisker.EI / L
        force = moment / L
        scale = np.empty((k, 3))
        scale[:, 0], scale[:, 1], scale[:, 2] = force, motion.side * force, motion.side * moment
        out = values[:, :3] * scale
        length = whisker.length
        invalid = (touching & ~((values[:, 3] * L < length) & (L < length))) | ~(L > 0)
        if table.values.shape[-1] > 4:  # a table with snaps: +inf after them (:class:`Table`)
            unmodelled = np.isposinf(values[:, 3]) & (L < length)
            invalid &= ~unmodelled
            out[unmodelled] = np.inf
        out[~touching] = 0.0
        out[invalid] = np.nan
        if grad is None:
            return out, None
        d = np.empty((k, 4, 3))
        d[:, 0] = out * _SCALING  # EI / L^2 and EI / L
        if shaped:  # and through L / L_w
            d[:, 0] += q[:, 3, None] * grad[:, 3, :3] * scale
        d[:, 1:] = grad[:, :3, :3] * scale[:, None, :]
        d[~touching] = 0.0
        d[invalid] = np.nan
        return out, d


def exact_loads(
    centre: ArrayLike, radius: float, mu: float, base: ArrayLike, whisker: Whisker
) -> Array:
    """Base loads along any base path, by the scene sweep (the simulator itself).

    The sweep starts at the last pose before the undeformed whisker first meets the post
    (earlier frames carry no load; a path that never meets it costs no solve). Its scene
    has the one whisker, one post at ``centre``, and a base body following the poses as
    waypoints at times ``0, 1, 2, ...`` (sensor rate 1 Hz): the whisker is swept through
    exactly those poses, linearly interpolated between them.

    Parameters
    ----------
    centre : array_like, shape (2,)
        Post centre, m.
    radius : float
        Post radius, m.
    mu : float
        Friction coefficient.
    base : array_like, shape (n, 3)
        Base poses (m, m, rad).
    whisker : tactile.whisker.Whisker
        Length and ``EI``.

    Returns
    -------
    ndarray, shape (n, 3)
        ``(fx, fy, m)`` SI in the base frame. Frames from an unmodelled event (a snap,
        a first touch at the tip, a solver failure) on are NaN, and every frame when the
        whisker meets the post at the first pose (no first touch to start from) or the
        scene is invalid (the base inside the post).
    """
    from tactile.scene.schema import Scene
    from tactile.simulate import sweep_scene

    b = np.asarray(base, dtype=float)
    n = len(b)
    out = np.zeros((n, 3))
    meets = np.flatnonzero(undeformed_gap(b, np.asarray(centre, dtype=float), radius,
                                           whisker) < 0)  # fmt: skip
    if not meets.size:
        return out
    first = int(meets[0]) - 1
    if first < 0:
        return np.full((n, 3), np.nan)
    rows = b[first:]
    try:
        scene = Scene.along_poses(whisker, rows, mu=mu, obstacles=[(centre, radius)])
    except TactileInputError:
        return np.full((n, 3), np.nan)
    sig = sweep_scene(scene)
    swept = np.stack([sig.fx, sig.fy, sig.m], axis=1)
    bad = [e.t for e in sig.events if e.kind in _UNMODELLED]
    if bad:
        swept[sig.t >= min(bad) - 1.0] = np.nan
    out[first:] = swept
    return out


def exact_loads_batch(
    centre: ArrayLike, radius: ArrayLike, mu: ArrayLike, base: ArrayLike, whisker: Whisker,
    *, simulate: bool = True,
) -> Array:
    """:func:`exact_loads` of ``k`` obstacles along one base path, at once.

    A uniform straight whisker's candidates are marched together
    (:func:`tactile.mechanics.march.march`: the contact core's residual and phase rules,
    batched over the obstacles); an obstacle the march flags (pull-off, a fold, a first
    touch at the tip, ...), and every obstacle of a tapered or curved whisker, goes
    through :func:`exact_loads` (the simulator) alone.

    Parameters
    ----------
    centre : array_like, shape (k, 2)
        Post centres, m.
    radius, mu : array_like, shape (k,)
        Post radii (m) and friction coefficients.
    base : array_like, shape (n, 3)
        Base poses (m, m, rad).
    whisker : tactile.whisker.Whisker
        The whisker.
    simulate : bool
        Hand what the march does not follow to the simulator; ``False`` leaves it NaN
        from where the march stopped following it (and a tapered or curved whisker's
        posts NaN throughout).

    Returns
    -------
    ndarray, shape (k, n, 3)
        ``(fx, fy, m)`` SI in the base frame, as :func:`exact_loads` gives them.
    """
    from tactile.mechanics.march import march

    c = np.asarray(centre, dtype=float).reshape(-1, 2)
    r = np.broadcast_to(np.asarray(radius, dtype=float), (len(c),))
    m = np.broadcast_to(np.asarray(mu, dtype=float), (len(c),))
    b = np.asarray(base, dtype=float)
    out = np.full((len(c), len(b), 3), np.nan)
    fall_back = np.ones(len(c), dtype=bool)
    valid = np.isfinite(c).all(axis=1) & np.isfinite(r) & (r > 0) & np.isfinite(m) & (m >= 0)
    if whisker.uniform and valid.any() and len(b):
        L, ei = whisker.length, whisker.EI
        res = march(b / np.array([L, L, 1.0]), c[valid] / L, r[valid] / L, m[valid])
        scale = np.array([ei / L**2, ei / L**2, ei / L])
        out[valid] = np.stack([res.fx, res.fy, res.m], axis=-1) * scale
        fall_back[np.flatnonzero(valid)[res.flag == 0]] = False
    for i in np.flatnonzero(fall_back & valid & simulate):
        out[i] = exact_loads(c[i], float(r[i]), float(m[i]), b, whisker)
    return out


def undeformed_gap(base: Array, centre: Array, radius: float, whisker: Whisker) -> Array:
    """Clearance of the undeformed whisker (its rest shape from each base pose,
    :meth:`tactile.mechanics.touch.RestArc.gap`) from a disk, m, shape (n,): negative
    where they overlap."""
    dx, dy = centre[0] - base[:, 0], centre[1] - base[:, 1]
    c, s = np.cos(base[:, 2]), np.sin(base[:, 2])
    return whisker.rest_shape().gap(c * dx + s * dy, -s * dx + c * dy, radius, whisker.length)


#: Simulator events after which the exact model's loads are not the physics.
_UNMODELLED = ("solver-failure", "snap", "tip-touch", "base-touch", "multi-contact")
