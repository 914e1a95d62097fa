"""The lookup table of the contact solution family: built by the batched solver, cached.

For a uniform whisker and one obstacle under pure rotation about the base (whisking) or
pure translation across the whisker, the nondimensional state (``EI = 1``, ``L = 1``,
``L`` the base-to-contact distance at first touch) depends only on ``m = R/L``, ``mu``
and the control since first contact, ``lambda`` (rad, or units of ``L``); the whisker's
length only decides when the contact reaches the tip. So one 3-D table per mode serves
every obstacle position (docs/mechanics.md, "Units").

The table holds, on a regular grid of ``(m, mu, lambda)``, the monotonic sliding state
of :func:`tactile.mechanics.batch.solve_batch` with a whisker long enough never to pull
off: the base loads in the *base frame* ``(fx, fy, M)`` (the obstacle on the whisker's
left) and the contact arc length ``s_c``. Nodes past slip-off (the branch's fold) are
NaN. :meth:`Table.evaluate` interpolates with tensor-product 4-point Lagrange stencils
(third order; no prefilter, so a NaN node marks the queries it would spoil) and, by
default, polishes the result with Newton steps on the exact contact residual
(:func:`tactile.mechanics.contact.tangent_terms`), which makes the lookup exact to the
solver's tolerance: the table is then only the initial guess. A stencil that meets a
NaN node moves back, by a node along ``m``, ``L/L_w`` or the control (larger values of
each fold first) or by two along the control, so that a state whose own branch goes on
while a neighbouring node's has folded is still interpolated, and one up to a step past
the last solved node before its fold (where the fold lies) is extrapolated by less than
a step: a sweep up to near slip-off keeps its last frames. Past that a query is NaN.

A tapered whisker (:attr:`TableSpec.taper`) has a table of its own with a fourth axis,
the first-touch distance ``L/L_w`` (the taper breaks the scaling), solved by shooting
(:func:`tactile.mechanics.sliding.solve_sliding`) and polished by Newton on the shooting
residual (:func:`tactile.mechanics.sliding.refine`).

Tables are cached on disk (:func:`cache_dir`: ``$TACTILE_CACHE_DIR``, else
``$XDG_CACHE_HOME/tactile/lookup``, else ``~/.cache/tactile/lookup``) as uncompressed
``.npy`` files whose names carry a key of the table's parameters, the tactile version
and a hash of the solver's source, so any change to either builds a new table.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
from dataclasses import asdict, dataclass, replace
from functools import lru_cache
from itertools import combinations
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError, check_positive

__all__ = [
    "TABLE_FORMAT",
    "TableSpec",
    "RESOLUTIONS",
    "scaled_spec",
    "Table",
    "NondimLoads",
    "build_table",
    "load_table",
    "cache_dir",
    "cache_key",
    "straight_centres",
]

#: Version of the table's layout; part of the cache key.
TABLE_FORMAT = 2

#: Whisker length used to build the table (units of ``L``): long enough that no state
#: of the grid pulls off; callers check ``s_c < L_w/L`` themselves.
_LONG = 1e4

#: Residual tolerance of the Newton polish (max norm, units of ``L``).
POLISH_TOL = 1e-12

#: The solver modules whose source enters the cache key.
_SOLVER_SOURCES = ("contact.py", "elastica.py", "batch.py", "drive.py", "sliding.py",
                   "continuation.py", "conical.py", "collocation.py", "profile.py")  # fmt: skip

Array = NDArray[np.float64]


@dataclass(frozen=True)
class TableSpec:
    """The grid of a lookup table.

    Parameters
    ----------
    mode : {"rotation", "translation"}
        Driving mode (see :mod:`tactile.mechanics.drive`).
    radius_max : float
        Largest ``m = R/L``; the grid runs from 0.
    radius_nodes : int
        Nodes along ``m`` (``>= 4``).
    mu_max : float
        Largest friction coefficient; the grid runs from 0.
    mu_nodes : int
        Nodes along ``mu`` (``>= 4``).
    control_max : float
        Largest control since first contact (rad for rotation, ``L`` for translation).
    control_nodes : int
        Nodes along the control (``>= 4``).
    taper : float
        Base/tip radius ratio of the whisker's linear taper (``>= 1``, ``inf``: a cone
        to a point; :meth:`tactile.mechanics.profile.Profile.conical`). ``1``: the
        uniform whisker, whose table does not depend on the first-touch distance. A
        tapered whisker's table has a fourth axis, ``L/L_w``.
    distance_max : float
        Largest first-touch distance ``L/L_w`` of a tapered table (``< 1``); the grid
        runs from 0, where the taper is not felt over ``L`` (the uniform solution).
    distance_nodes : int
        Nodes along ``L/L_w`` (``>= 4``; tapered tables only).
    """

    mode: str
    radius_max: float = 1.0
    radius_nodes: int = 51
    mu_max: float = 1.0
    mu_nodes: int = 26
    control_max: float = 2.0
    control_nodes: int = 201
    taper: float = 1.0
    distance_max: float = 0.95
    distance_nodes: int = 20

    def __post_init__(self) -> None:
        if self.mode not in ("rotation", "translation"):
            raise TactileInputError(f"mode: must be 'rotation' or 'translation', got {self.mode!r}")
        for name in ("radius_max", "mu_max", "control_max", "distance_max"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise TactileInputError(f"{name}: must be finite and > 0, got {v!r}")
        if self.distance_max >= 1.0:
            raise TactileInputError(f"distance_max: must be < 1, got {self.distance_max!r}")
        if not self.taper >= 1.0:
            raise TactileInputError(f"taper: must be >= 1 (or inf), got {self.taper!r}")
        for name in ("radius_nodes", "mu_nodes", "control_nodes", "distance_nodes"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 4 <= v <= 100_000):
                raise TactileInputError(f"{name}: must be an integer in [4, 100000], got {v!r}")

    @classmethod
    def tapered(cls, mode: str, taper: float) -> TableSpec:
        """The standard grid of a tapered whisker's table: 13 ``m``, 7 ``mu``, 51 control
        and 20 distance nodes (a quarter of the uniform grid's resolution along its
        three axes: about 9e4 sliding states, solved by shooting)."""
        return cls(mode, radius_nodes=13, mu_nodes=7, control_nodes=51, taper=float(taper))

    @property
    def is_tapered(self) -> bool:
        """Whether the table has the distance axis (``taper > 1``)."""
        return self.taper != 1.0

    @property
    def axes(self) -> tuple[Array, ...]:
        """The grid nodes ``(m, mu, control)``, and ``L/L_w`` if tapered."""
        axes = (
            np.linspace(0.0, self.radius_max, self.radius_nodes),
            np.linspace(0.0, self.mu_max, self.mu_nodes),
            np.linspace(0.0, self.control_max, self.control_nodes),
        )
        if self.is_tapered:
            axes += (np.linspace(0.0, self.distance_max, self.distance_nodes),)
        return axes

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of :attr:`Table.values`."""
        return (*(len(a) for a in self.axes), 4)


#: Least and largest resolution of :func:`scaled_spec` the estimators accept
#: (:class:`tactile.estimate.methods.MethodConfig`): at 1/8 the ``mu`` axis keeps 4
#: nodes; a table at 4 has 64 times the standard one's nodes (about 0.5 GB).
RESOLUTIONS = (0.125, 4.0)


def scaled_spec(mode: str, resolution: float, taper: float = 1.0) -> TableSpec:
    """The standard grid of ``mode`` (``TableSpec(mode)``, or
    :meth:`TableSpec.tapered`) with ``resolution`` times as many intervals along every
    axis (rounded, and at least the 4 nodes of a stencil), over the same ranges.

    The interpolation error falls as the fourth power of the node spacing (third-order
    stencils): about 16 times per doubling. Resolution 1 is the standard grid itself.

    Parameters
    ----------
    mode : {"rotation", "translation"}
    resolution : float
        ``> 0``; :class:`TableSpec` rejects an axis left with fewer than 4 nodes.
    taper : float
        The whisker's base/tip radius ratio (``1``: uniform).

    Returns
    -------
    TableSpec
    """
    check_positive("resolution", resolution)
    standard = TableSpec(mode) if taper == 1.0 else TableSpec.tapered(mode, taper)

    def nodes(n: int) -> int:
        return max(4, round((n - 1) * resolution) + 1)

    return replace(standard, radius_nodes=nodes(standard.radius_nodes),
                   mu_nodes=nodes(standard.mu_nodes),
                   control_nodes=nodes(standard.control_nodes),
                   distance_nodes=nodes(standard.distance_nodes))  # fmt: skip


class NondimLoads(NamedTuple):
    """Nondimensional base loads of a sliding contact, obstacle on the whisker's left.

    Attributes
    ----------
    fx, fy : ndarray
        Force of the whisker on its base in the base frame, ``EI/L^2``.
    M : ndarray
        Moment about the base, ``EI/L`` (counter-clockwise positive).
    s_c : ndarray
        Contact arc length, ``L``.

    Entries the table does not cover (past slip-off, outside the grid, or where the
    polish failed) are NaN.
    """

    fx: Array
    fy: Array
    M: Array
    s_c: Array


@dataclass(frozen=True)
class Table:
    """A lookup table: :class:`TableSpec` and its node values.

    Attributes
    ----------
    spec : TableSpec
        The grid.
    values : ndarray, shape ``spec.shape``
        ``(fx, fy, M, s_c)`` per node (see :class:`NondimLoads`); NaN past slip-off.
    """

    spec: TableSpec
    values: Array

    def interpolate(self, *coords: ArrayLike) -> Array:
        """Third-order interpolation of the node values.

        Parameters
        ----------
        *coords : array_like, shape (k,)
            One per axis of :attr:`spec` (:attr:`TableSpec.axes`): ``R/L``, friction and
            control since first contact (rad or ``L``), and for a :class:`TaperSpec` the
            first-touch distance ``L/L_w``.

        Returns
        -------
        ndarray, shape (k, 4)
            ``(fx, fy, M, s_c)``; NaN outside the grid or next to a NaN node.
        """
        x = np.stack(np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float))
                                           for a in coords)), axis=1)  # fmt: skip
        return self.interpolate_points(x)

    def interpolate_points(self, x: Array) -> Array:
        """:meth:`interpolate` of query points stacked as ``x``, shape (k, d).

        Per axis the four nodes around the query carry the cubic Lagrange weights; the
        tensor product of the ``d`` axes is contracted with the ``4^d`` nodes' values in
        one batched matrix product (the hot path of the filter: every sigma point of a
        batch of frames in one call). When every query has the same ``mu`` (a known
        friction coefficient), the table is first interpolated along ``mu`` once
        (memoised) and the queries use the ``4^(d-1)`` nodes of that slice: the same
        numbers (the interpolation is separable), four times fewer reads.
        """
        return self._interpolate(x, gradient=False)[0]

    def gradient_points(self, x: Array) -> tuple[Array, Array]:
        """Values and derivatives of the interpolant at ``x`` (k, d).

        Returns
        -------
        values : ndarray, shape (k, 4)
            As :meth:`interpolate_points`.
        gradient : ndarray, shape (k, d, 4)
            ``d values / d x`` of the interpolating polynomial (the derivative weights of
            the same stencils); NaN where the values are.
        """
        return self._interpolate(x, gradient=True)  # type: ignore[return-value]

    def _interpolate(self, x: Array, *, gradient: bool) -> tuple[Array, Array | None]:
        hi, n, inv_step = self._layout()[:3]
        inside = ((x >= 0.0) & (x <= hi)).all(axis=1)
        everywhere = bool(inside.all())
        # outside: masked below
        u = (x if everywhere else np.where(inside[:, None], x, 0.0)) * inv_step
        i = np.minimum(np.maximum(u.astype(np.int64) - 1, 0), n - 4)
        t = u - i
        same_mu = bool(len(x)) and everywhere and bool((x[:, 1] == x[0, 1]).all())
        values, grad = self._stencils(i, t, gradient, same_mu)
        # Next to a NaN node (past a fold) the stencil moves back: by one node along
        # ``m`` or ``L/L_w`` (still interpolating), whose larger values fold first, or
        # by one or two along the control (two: extrapolating less than one node past
        # the last solved one, where the fold lies), or several of these.
        for shift in _SHIFTS[len(n)] if np.isnan(values[:, 0]).any() else ():
            redo = inside & np.isnan(values[:, 0]) & (i >= shift).all(axis=1)
            if not redo.any():
                continue
            v, g = self._stencils(i[redo] - shift, t[redo] + shift, gradient, same_mu)
            values[redo] = v
            if grad is not None:
                grad[redo] = g
        if not everywhere:
            values[~inside] = np.nan
            if grad is not None:
                grad[~inside] = np.nan
        return values, grad

    def _stencils(self, i: Array, t: Array, gradient: bool,
                  same_mu: bool) -> tuple[Array, Array | None]:  # fmt: skip
        """Values (k, 4) and with ``gradient`` derivatives (k, d, 4) of the stencils
        starting at nodes ``i`` (k, d), at positions ``t`` (k, d) from their first node;
        ``same_mu``: every query has the same ``mu`` (and stencil along it)."""
        _, _, inv_step, strides, offsets, flat, rest = self._layout()
        w = _weights(t)  # (k, d, 4)
        dw = _derivative_weights(t) * inv_step[None, :, None] if gradient else None
        if same_mu:
            mu_at = (float(t[0, 1]), int(i[0, 1]))
            plane, plane_strides, plane_offsets = self._slice(mu_at, w[0, 1])
            index = (i[:, rest] @ plane_strides)[:, None] + plane_offsets
            block = np.take(plane, index, axis=0)
            values, grad = _contract(block, w[:, rest], None if dw is None else dw[:, rest])
            if grad is None:
                return values, None
            dplane = self._slice(mu_at, dw[0, 1], derivative=True)[0]
            dmu = _contract(np.take(dplane, index, axis=0), w[:, rest], None)[0]
            return values, np.concatenate([grad[:, :1], dmu[:, None], grad[:, 1:]], axis=1)
        block = np.take(flat, (i @ strides)[:, None] + offsets, axis=0)  # (k, 4^d, 4)
        return _contract(block, w, dw)

    def _slice(self, mu_at: tuple[float, int], weights: Array, *, derivative: bool = False):  # type: ignore[no-untyped-def]
        """The node values interpolated along ``mu`` (``mu_at``: the position in and the
        start of its stencil, whose four weights are ``weights``; or their derivative
        along ``mu``), flattened to (nodes, 4), with the slice's strides and stencil
        offsets; memoised for a few ``mu``."""
        memo = self.__dict__.setdefault("_slice_memo", {})
        key = (mu_at, derivative)
        hit = memo.get(key)
        if hit is None:
            j = mu_at[1]
            v = np.tensordot(weights, self.values[:, j : j + 4], axes=([0], [1]))
            shape = v.shape[:-1]
            hit = (np.ascontiguousarray(v).reshape(-1, 4), *_grid_strides(shape))
            if len(memo) >= 8:
                memo.pop(next(iter(memo)))
            memo[key] = hit
        return hit

    def _layout(self):  # type: ignore[no-untyped-def]
        """Grid bounds, node counts, inverse steps, strides, stencil offsets, the flat
        node values and the axes other than ``mu`` (memoised)."""
        memo = self.__dict__.get("_layout_memo")
        if memo is None:
            axes = self.spec.axes
            n = np.array([len(a) for a in axes])
            hi = np.array([a[-1] for a in axes])
            strides, offsets = _grid_strides(tuple(n))
            flat = np.ascontiguousarray(self.values).reshape(-1, 4)
            rest = np.array([0, *range(2, len(n))])  # the axes but mu's
            memo = (hi, n, (n - 1) / hi, strides, offsets, flat, rest)
            object.__setattr__(self, "_layout_memo", memo)
        return memo

    def evaluate(self, *coords: ArrayLike, polish: bool = True) -> NondimLoads:
        """The sliding state at ``(m, mu, control[, L/L_w])``: interpolated, then polished.

        Parameters
        ----------
        *coords : array_like, shape (k,)
            As :meth:`interpolate`; ``control > 0``.
        polish : bool
            Refine with Newton steps on the exact residual, so the result is the
            solver's to its tolerance: the closed-form residual to :data:`POLISH_TOL`
            (uniform whisker), or the shooting residual of
            :func:`tactile.mechanics.sliding.refine` (tapered). Without it the
            interpolation error is about ``1e-6`` relative at the uniform standard grid
            (BENCHMARKS.md).

        Returns
        -------
        NondimLoads
        """
        q = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float)) for a in coords))
        guess = self.interpolate(*q)
        if not polish:
            return NondimLoads(guess[:, 0], guess[:, 1], guess[:, 2], guess[:, 3])
        if self.spec.is_tapered:
            return _polish_tapered(self.spec, *q, guess)
        return _polish(self.spec.mode, q[0], q[1], q[2], guess)


def _weights(t: Array) -> Array:
    """Cubic Lagrange weights of the 4 nodes at offsets 0..3 for positions ``t``
    (node units from the first), shape ``t.shape + (4,)``."""
    t1, t2, t3 = t - 1.0, t - 2.0, t - 3.0
    a, b = t * t1, t2 * t3
    w = np.empty(t.shape + (4,))  # filled in place: cheaper than stacking (the hot path)
    w[..., 0] = t1 * b * (-1.0 / 6.0)
    w[..., 1] = t * b * 0.5
    w[..., 2] = a * t3 * -0.5
    w[..., 3] = a * t2 * (1.0 / 6.0)
    return w


def _derivative_weights(t: Array) -> Array:
    """``d/dt`` of :func:`_weights` (per node unit), shape ``t.shape + (4,)``."""
    t1, t2, t3 = t - 1.0, t - 2.0, t - 3.0
    w = np.empty(t.shape + (4,))
    w[..., 0] = -(t2 * t3 + t1 * t3 + t1 * t2) / 6.0
    w[..., 1] = (t2 * t3 + t * t3 + t * t2) * 0.5
    w[..., 2] = -(t1 * t3 + t * t3 + t * t1) * 0.5
    w[..., 3] = (t1 * t2 + t * t2 + t * t1) / 6.0
    return w


def _shifts(d: int) -> NDArray[np.int64]:
    """The stencil moves tried next to a NaN node (:meth:`Table._interpolate`), rows
    (moves, d) of nodes back per axis: first those that still interpolate (one node
    along the control, ``m`` or ``L/L_w``, then their combinations), then those that
    extrapolate (two along the control), fewest nodes first; ``mu`` never moves."""
    axes = [0, 3] if d == 4 else [0]
    moves = []
    for control in (0, 1, 2):
        for count in range(len(axes) + 1):
            for others in combinations(axes, count):
                if control or others:
                    m = np.zeros(d, dtype=np.int64)
                    m[2], m[list(others)] = control, 1
                    moves.append(m)
    return np.array(sorted(moves, key=lambda m: (int(m[2] == 2), int(m.sum()), -int(m[2]))))


_SHIFTS = {3: _shifts(3), 4: _shifts(4)}


@lru_cache(maxsize=32)
def _grid_strides(shape: tuple[int, ...]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Strides (d,) of a C-ordered grid of ``shape`` and the flat offsets (4^d,) of a
    4-node stencil in every axis, in the order of :func:`_outer`."""
    strides = np.cumprod((*shape[1:], 1)[::-1])[::-1].astype(np.int64)
    corners = np.indices((4,) * len(shape)).reshape(len(shape), -1)
    return strides, strides @ corners


def _outer(w: Array) -> Array:
    """Tensor product of per-axis weights ``w`` (k, d, 4): shape (k, 4^d), C order."""
    k, d = w.shape[:2]
    if d == 2:  # the filter's hot path (a known mu's slice of a uniform table)
        return (w[:, 0, :, None] * w[:, 1, None, :]).reshape(k, 16)
    out = w[:, 0]
    for a in range(1, d):
        out = (out[:, :, None] * w[:, a, None, :]).reshape(k, -1)
    return out


def _contract(block: Array, w: Array, dw: Array | None) -> tuple[Array, Array | None]:
    """Values (k, 4) of stencils ``block`` (k, 4^d, 4) with weights ``w`` (k, d, 4), and
    with derivative weights ``dw`` the gradient (k, d, 4) (one axis's weights replaced by
    its derivative's in turn)."""
    k, d = w.shape[:2]
    values = np.matmul(_outer(w)[:, None, :], block)[:, 0, :]
    if dw is None:
        return values, None
    sets = np.empty((k, d, block.shape[1]))
    for a in range(d):
        mixed = w.copy()
        mixed[:, a] = dw[:, a]
        sets[:, a] = _outer(mixed)
    return values, np.matmul(sets, block)


def _polish(mode: str, m: Array, mu: Array, control: Array, guess: Array) -> NondimLoads:
    """Newton steps from the interpolated state on the exact sliding residual.

    Unknowns ``(P, s_c)`` with ``P = |F|`` from the guessed force; ``chi_c`` is fixed by
    friction (``-(pi/2 + atan mu)``, docs/mechanics.md). Entries that do not meet
    :data:`POLISH_TOL` within four steps are NaN.
    """
    from tactile.mechanics.contact import tangent_terms
    from tactile.mechanics.drive import OFFSETS

    chi = -(0.5 * np.pi + np.arctan(mu))
    delta, _ = OFFSETS[mode](control, m)
    delta = (np.broadcast_to(delta[0], m.shape), np.broadcast_to(delta[1], m.shape))
    P = np.hypot(guess[:, 0], guess[:, 1])
    s = guess[:, 3].copy()
    ok = np.isfinite(P) & np.isfinite(s) & (P > 0)
    P, s = np.where(ok, P, 1.0), np.where(ok, s, 1.0)
    with np.errstate(all="ignore"):
        for _ in range(4):
            t = tangent_terms(P, s, chi, m, delta)
            r0, r1 = t.residual
            done = np.maximum(np.abs(r0), np.abs(r1)) <= POLISH_TOL
            if np.all(done | ~ok):
                break
            a, b = t.d_dP
            c, d = t.d_ds
            det = a * d - c * b
            dP = -(d * r0 - c * r1) / det
            ds = -(-b * r0 + a * r1) / det
            step = ~done & ok
            P = np.where(step, P + dP, P)
            s = np.where(step, s + ds, s)
        else:
            t = tangent_terms(P, s, chi, m, delta)
        res = np.maximum(np.abs(t.residual[0]), np.abs(t.residual[1]))
    good = ok & (res <= POLISH_TOL) & (P > 0)
    gamma = t.theta - chi  # force direction in the base frame: F = -P t(gamma)
    nan = np.where(good, 1.0, np.nan)
    return NondimLoads(-P * np.cos(gamma) * nan, -P * np.sin(gamma) * nan, t.moment * nan, s * nan)


def straight_centres(mode: str, distance: Array, m: Array, control: Array | float) -> Array:
    """Disk centres (2, k) in the base frame, units of ``L_w``, of straight whiskers first
    touched at ``distance`` (``L/L_w``) by disks ``m = R/L`` on their left, at
    ``control`` since first touch: ``(L/L_w) ((1, m) + delta)`` with the drive's centre
    deviation ``delta`` (:data:`tactile.mechanics.drive.OFFSETS`)."""
    from tactile.mechanics.drive import OFFSETS

    (dx, dy), _ = OFFSETS[mode](np.broadcast_to(control, m.shape).astype(float), m)
    return distance * np.stack([1.0 + dx, m + dy])


def _polish_tapered(spec: TableSpec, m: Array, mu: Array, control: Array, distance: Array,
                    guess: Array) -> NondimLoads:  # fmt: skip
    """Newton on the shooting residual from the interpolated states of a tapered table.

    The unknowns of :func:`tactile.mechanics.sliding.refine` follow from the guess: the
    force ``F = N (-nu + mu t)`` makes the angle ``atan(mu) - pi/2`` with the contact
    tangent and has the magnitude ``N sqrt(1 + mu^2)``. Units: ``L`` here, ``L_w`` there.
    Entries that do not converge are NaN.
    """
    from tactile.mechanics.profile import Profile
    from tactile.mechanics.sliding import refine

    d = distance
    fx, fy = guess[:, 0] / d**2, guess[:, 1] / d**2
    with np.errstate(all="ignore"):
        theta = np.arctan2(fy, fx) + 0.5 * np.pi - np.arctan(mu)
        theta = np.angle(np.exp(1j * theta))  # into (-pi, pi]: the contact turns less
        u = np.stack([np.hypot(fx, fy) / np.sqrt(1.0 + mu * mu), guess[:, 3] * d, theta])
        good = np.isfinite(u).all(axis=0) & (d > 0)
        out = np.full((4, len(m)), np.nan)
        if good.any():
            g = good
            Fx, Fy, M, s_c = refine(Profile.conical(spec.taper), u[:, g],
                                       straight_centres(spec.mode, d[g], m[g], control[g]),
                                       m[g] * d[g], mu[g])  # fmt: skip
            out[:, g] = Fx * d[g] ** 2, Fy * d[g] ** 2, M * d[g], s_c / d[g]
    return NondimLoads(*out)


def build_table(spec: TableSpec, progress: Any = None) -> Table:
    """Solve every node of the grid.

    The uniform whisker's nodes come from :func:`tactile.mechanics.batch.solve_batch`; a
    tapered whisker's from :func:`tactile.mechanics.sliding.solve_sliding` (the slice
    ``L/L_w = 0`` is the uniform solution, the limit in which the taper is not felt over
    ``L``).

    Parameters
    ----------
    spec : TableSpec
        The grid.
    progress : tactile.progress.Progress, optional
        Advanced per control node of a tapered table (its ``total`` is set here).

    Returns
    -------
    Table
        Nodes past slip-off or pull-off are NaN; controls at 0 are the unloaded onset
        (zero loads, ``s_c = 1``).
    """
    if spec.is_tapered:
        return Table(spec, _tapered_values(spec, progress))
    from tactile.mechanics.batch import solve_batch

    m_axis, mu_axis, c_axis = spec.axes
    mm, uu = np.meshgrid(m_axis, mu_axis, indexing="ij")
    res = solve_batch(spec.mode, mm.ravel(), uu.ravel(), _LONG, c_axis)
    # Base frame: rotate the world-frame force by -theta_b (theta_b = lambda in rotation).
    th = c_axis[None, :] if spec.mode == "rotation" else np.zeros((1, len(c_axis)))
    cos, sin = np.cos(th), np.sin(th)
    fx = cos * res.Fx + sin * res.Fy
    fy = -sin * res.Fx + cos * res.Fy
    values = np.stack([fx, fy, res.M, res.contact_arc_length], axis=-1)
    values[res.status != 0] = np.nan
    return Table(spec, values.reshape(spec.shape))


def _tapered_values(spec: TableSpec, progress: Any) -> Array:
    """Node values of a tapered table (:func:`build_table`), shape ``spec.shape``."""
    from tactile.mechanics.profile import Profile
    from tactile.mechanics.sliding import solve_sliding

    m_axis, mu_axis, c_axis, d_axis = spec.axes
    values = np.empty(spec.shape)
    values[..., 0, :] = build_table(replace(spec, taper=1.0)).values
    mm, uu, dd = (a.ravel() for a in np.meshgrid(m_axis, mu_axis, d_axis[1:], indexing="ij"))
    if progress is not None:
        progress.total = len(c_axis)
    res = solve_sliding(Profile.conical(spec.taper),
                        lambda lam, rows: straight_centres(spec.mode, dd[rows], mm[rows], lam),
                        mm * dd, uu, np.stack([dd, np.zeros_like(dd)], axis=1), c_axis,
                        progress=progress)  # fmt: skip
    d = dd[:, None]
    fields = np.stack([res.Fx * d**2, res.Fy * d**2, res.M * d, res.contact_arc_length / d],
                      axis=-1)  # fmt: skip
    fields[res.status != 0] = np.nan
    shape = (len(m_axis), len(mu_axis), len(d_axis) - 1, len(c_axis), 4)
    values[..., 1:, :] = np.moveaxis(fields.reshape(shape), 3, 2)
    if progress is not None:
        progress.close()
    return values


def _solver_hash() -> str:
    """Hash of the solver modules' source and of this one (which converts the tapered
    solutions' units)."""
    root = pathlib.Path(__file__).resolve().parents[1] / "mechanics"
    h = hashlib.sha256()
    for path in (*(root / name for name in _SOLVER_SOURCES), pathlib.Path(__file__)):
        h.update(path.read_bytes())
    return h.hexdigest()


def cache_key(spec: TableSpec) -> str:
    """Key of a table on disk: its parameters, the table format, the tactile version and
    the solver's source hash (hex, 20 characters)."""
    from tactile import __version__

    text = repr((TABLE_FORMAT, __version__, _solver_hash(), sorted(asdict(spec).items())))
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def cache_dir() -> pathlib.Path:
    """Where tables are cached: ``$TACTILE_CACHE_DIR``, else the user cache directory
    (``$XDG_CACHE_HOME`` or ``~/.cache``) under ``tactile/lookup``."""
    own = os.environ.get("TACTILE_CACHE_DIR")
    if own:
        return pathlib.Path(own)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(base) / "tactile" / "lookup"


_MEMO: dict[tuple[str, str], Table] = {}


def load_table(spec: TableSpec, *, directory: str | os.PathLike[str] | None = None) -> Table:
    """The table for ``spec``: from memory, else from the disk cache, else built and cached.

    Parameters
    ----------
    spec : TableSpec
        The grid.
    directory : path-like, optional
        Cache directory; default :func:`cache_dir`.

    Returns
    -------
    Table

    Notes
    -----
    A cached file of the wrong shape (truncated, or from another layout) is rebuilt. The
    file is written atomically, so concurrent builders at worst both build.
    """
    from tactile.fileio import atomic_path

    folder = pathlib.Path(directory) if directory is not None else cache_dir()
    path = folder / f"{spec.mode}-{cache_key(spec)}.npy"
    memo_key = (str(path), repr(spec))
    hit = _MEMO.get(memo_key)
    if hit is not None:
        return hit
    values = None
    if path.exists():
        try:
            values = np.load(path, allow_pickle=False)
        except (OSError, ValueError):
            values = None
        if values is not None and values.shape != spec.shape:
            values = None
    if values is None:
        from tactile.progress import Progress

        label = f"lookup table ({spec.mode}, taper {spec.taper:g})"
        table = build_table(spec, Progress(label, 0) if spec.is_tapered else None)
        folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.save(f, table.values, allow_pickle=False)
    else:
        table = Table(spec, values)
    _MEMO[memo_key] = table
    return table
