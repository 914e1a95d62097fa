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
each fold first) or by two along the control or ``L/L_w``, so that a state whose own branch goes on
while a neighbouring node's has folded is still interpolated, and one up to a step past
the last solved node before its fold (where the fold lies) is extrapolated by less than
a step: a sweep up to near slip-off keeps its last frames. Past that a query is NaN.

A tapered or curved whisker (:attr:`TableSpec.taper`, :attr:`TableSpec.curvature`,
constant or sampled; or a sampled stiffness, :attr:`TableSpec.stiffness`) has a table of
its own with a fourth axis, the first-touch arc length ``L/L_w`` (the taper
and the rest curvature break the scaling), solved by shooting
(:func:`tactile.mechanics.sliding.solve_sliding`) and polished by Newton on the shooting
residual (:func:`tactile.mechanics.sliding.refine`). A curved whisker's table is that of
one side: an obstacle on the whisker's right is the mirror image of one on the left of
the whisker curved the other way, so the table's curvature is the whisker's on the
obstacle's side (positive: the obstacle meets the concave side).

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
from itertools import product
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError, check_positive

if TYPE_CHECKING:
    from collections.abc import Sequence

    from tactile.mechanics.profile import Profile
    from tactile.mechanics.touch import RestArc, RestCurve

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
    "solver_hash",
    "rest_centres",
    "trace_from_rest",
]

#: Version of the table's layout; part of the cache key.
TABLE_FORMAT = 4

#: Whisker length used to build the table (units of ``L``): long enough that no state
#: of the grid pulls off; callers check ``s_c < L_w/L`` themselves.
_LONG = 1e4

#: Residual tolerance of the Newton polish (max norm, units of ``L``).
POLISH_TOL = 1e-12

#: The solver modules whose source enters the cache key.
_SOLVER_SOURCES = ("contact.py", "elastica.py", "batch.py", "drive.py", "sliding.py",
                   "continuation.py", "conical.py", "collocation.py", "profile.py",
                   "touch.py", "kernels.py")  # fmt: skip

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
        Largest first-touch distance ``L/L_w`` of a tapered or curved table (``< 1``); the grid
        runs from 0, where the taper is not felt over ``L`` (the uniform solution).
    distance_nodes : int
        Nodes along ``L/L_w`` (``>= 4``; tapered or curved tables only).
    curvature : float or tuple of float
        The whisker's rest curvature ``kappa0 L_w`` on the obstacle's side, in the frame
        where the obstacle is on the whisker's left (positive: the whisker curls toward
        the obstacle, which meets its concave side; module docstring): a constant, or
        samples at evenly spaced arc lengths from base to tip
        (:meth:`tactile.mechanics.profile.Profile.conical`). ``L`` is then the arc
        length at first touch. ``0``: straight.
    stiffness : tuple of float
        A sampled ``EI(s)/EI_0`` from base to tip in place of the taper
        (:meth:`tactile.mechanics.profile.Profile.tabulated`; ``taper`` then 1); empty:
        the taper's.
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
    curvature: float | tuple[float, ...] = 0.0
    stiffness: tuple[float, ...] = ()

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
        try:
            k = np.atleast_1d(np.asarray(self.curvature, dtype=float))
        except (TypeError, ValueError):
            k = np.array([np.nan])
        sampled = isinstance(self.curvature, tuple)
        if not (np.all(np.isfinite(k)) and k.ndim == 1 and len(k) >= (2 if sampled else 1)):
            raise TactileInputError(f"curvature: must be a finite number or a tuple of >= 2, "
                                    f"got {self.curvature!r}")  # fmt: skip
        if self.stiffness:
            _profile(self)  # validates the samples with the taper
        for name in ("radius_nodes", "mu_nodes", "control_nodes", "distance_nodes"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 4 <= v <= 100_000):
                raise TactileInputError(f"{name}: must be an integer in [4, 100000], got {v!r}")

    @classmethod
    def shaped(cls, mode: str, taper: float = 1.0, curvature: float | tuple[float, ...] = 0.0,
               stiffness: tuple[float, ...] = ()) -> TableSpec:  # fmt: skip
        """The standard grid of a tapered or curved whisker's table: 13 ``m``, 7 ``mu``,
        51 control and 20 distance nodes (a quarter of the uniform grid's resolution
        along its three axes: about 9e4 sliding states, solved by shooting)."""
        k = tuple(map(float, curvature)) if isinstance(curvature, tuple) else float(curvature)
        return cls(mode, radius_nodes=13, mu_nodes=7, control_nodes=51, taper=float(taper),
                   curvature=k, stiffness=tuple(map(float, stiffness)))  # fmt: skip

    @property
    def has_distance(self) -> bool:
        """Whether the table has the distance axis (tapered, curved or a sampled
        stiffness)."""
        return self.taper != 1.0 or self.curvature != 0.0 or bool(self.stiffness)

    @property
    def axes(self) -> tuple[Array, ...]:
        """The grid nodes ``(m, mu, control)``, and ``L/L_w`` if tapered or curved."""
        axes: tuple[Array, ...] = (
            np.linspace(0.0, self.radius_max, self.radius_nodes),
            np.linspace(0.0, self.mu_max, self.mu_nodes),
            np.linspace(0.0, self.control_max, self.control_nodes),
        )
        if self.has_distance:
            axes += (np.linspace(0.0, self.distance_max, self.distance_nodes),)
        return axes

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of :attr:`Table.values`: the nodes, then the fields (:class:`Table`)."""
        return (*(len(a) for a in self.axes), 4)


#: Least and largest resolution of :func:`scaled_spec` the estimators accept
#: (:class:`tactile.estimation.methods.MethodConfig`): at 1/8 the ``mu`` axis keeps 4
#: nodes; a table at 4 has 64 times the standard one's nodes (about 0.5 GB).
RESOLUTIONS = (0.125, 4.0)


def scaled_spec(mode: str, resolution: float, taper: float = 1.0,
                curvature: float | tuple[float, ...] = 0.0,
                stiffness: tuple[float, ...] = ()) -> TableSpec:  # fmt: skip
    """The standard grid of ``mode`` (``TableSpec(mode)``, or
    :meth:`TableSpec.shaped`) with ``resolution`` times as many intervals along every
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
    curvature : float or tuple of float
        :attr:`TableSpec.curvature` (``0``: straight).
    stiffness : tuple of float
        :attr:`TableSpec.stiffness` (empty: the taper's).

    Returns
    -------
    TableSpec
    """
    check_positive("resolution", resolution)
    standard = TableSpec.shaped(mode, taper, curvature, stiffness)
    if not standard.has_distance:
        standard = TableSpec(mode)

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
    values : ndarray, shape ``spec.shape`` (or last axis 11)
        ``(fx, fy, M, s_c)`` per node (see :class:`NondimLoads`); NaN past slip-off,
        pull-off, or a change of the contact's friction mode. A table whose contacts
        first slide toward the base (a curved whisker's concave side, until their slip
        turns and they snap) has seven more fields: the friction sign of each node's
        branch (``-1`` toward the base, ``+1`` toward the tip), which the polish uses;
        the control of its snap, and the control from which it slides toward the tip
        again (both past the grid where there is none); and the four of the branch
        sliding toward the tip, traced from first touch like the first one. The first
        branch's nodes go on past the snap. A query from the snap until the contact
        slides again, where it sticks, is ``+inf``, not modelled (with friction: a
        frictionless contact has no mode to change); past that it reads the tip
        branch's nodes (docs/mechanics.md, "What the tables hold").
    """

    spec: TableSpec
    values: Array

    def interpolate(self, *coords: ArrayLike) -> Array:
        """Third-order interpolation of the node values.

        Parameters
        ----------
        *coords : array_like, shape (k,)
            One per axis of :attr:`spec` (:attr:`TableSpec.axes`): ``R/L``, friction and
            control since first contact (rad or ``L``), and for a tapered or curved
            whisker's table the first-touch arc length ``L/L_w``.

        Returns
        -------
        ndarray, shape (k, fields)
            :attr:`values`' fields, ``(fx, fy, M, s_c[, sign, snap, resume, ...])``
            (past the resumption, the tip branch's loads and ``sign = +1``); NaN outside the
            grid or next to a NaN node; ``+inf`` (the four loads and ``s_c``) from the
            snap until the contact slides again, where it sticks in a state the table
            does not hold.
        """
        x = np.stack(np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float))
                                           for a in coords)), axis=1)  # fmt: skip
        return self.interpolate_points(x)

    def interpolate_points(self, x: Array) -> Array:
        """:meth:`interpolate` of query points stacked as ``x``, shape (k, d).

        Per axis the four nodes around the query carry the cubic Lagrange weights; the
        ``4^d`` nodes' values are contracted with them one axis at a time, for every
        query of the batch in one matrix product per axis (the hot path of the filter:
        every sigma point of a batch of frames in one call). Axes on which every query
        has the same position are contracted first, once (:meth:`_stencils`): a known
        friction coefficient's slice of the table is memoised, so that the queries read
        the ``4^(d-1)`` nodes of that slice, and a fit's frames, which share ``m``,
        ``mu`` and ``L/L_w``, read four nodes each along the control. The numbers are
        the same to rounding (the interpolation is separable).
        """
        return self._interpolate(x, gradient=False)[0]

    def gradient_points(self, x: Array) -> tuple[Array, Array]:
        """Values and derivatives of the interpolant at ``x`` (k, d).

        Returns
        -------
        values : ndarray, shape (k, fields)
            As :meth:`interpolate_points`.
        gradient : ndarray, shape (k, d, fields)
            ``d values / d x`` of the interpolating polynomial (the derivative weights of
            the same stencils); NaN where the values are.
        """
        return self._interpolate(x, gradient=True)  # type: ignore[return-value]

    def _interpolate(self, x: Array, *, gradient: bool) -> tuple[Array, Array | None]:
        hi, n, inv_step = self._layout()
        inside: NDArray[np.bool_] = ((x >= 0.0) & (x <= hi)).all(axis=1)  # type: ignore[assignment]
        everywhere = bool(inside.all())
        # outside: masked below
        u = (x if everywhere else np.where(inside[:, None], x, 0.0)) * inv_step
        i = np.minimum(np.maximum(u.astype(np.int64) - 1, 0), n - 4)
        t = u - i
        values, grad = self._stencils(i, t, gradient)
        # Next to a NaN node (past a fold) the stencil moves back: by one node along
        # ``m`` or ``L/L_w`` (still interpolating), whose larger values fold first, or
        # by one or two along the control or ``L/L_w`` (two: extrapolating less than one
        # node past the last solved one), or several of these (:func:`_shifts`). Each
        # query takes its first move whose stencil holds no NaN node (:meth:`_clean`),
        # and every moved query is read in one more call.
        redo = np.flatnonzero(inside & np.isnan(values[:, 0]))
        if redo.size:
            moves = _SHIFTS[len(n)]
            moved = i[redo, None, :] - moves  # (r, moves, d)
            holds: NDArray[np.bool_] = (moved >= 0).all(axis=2)  # type: ignore[assignment]
            holds[holds] = self._clean()[tuple(moved[holds].T)]
            rows = np.flatnonzero(holds.any(axis=1))
            if rows.size:
                shift = moves[holds[rows].argmax(axis=1)]
                v, g = self._stencils(i[redo[rows]] - shift, t[redo[rows]] + shift, gradient)
                values[redo[rows]] = v
                if grad is not None:
                    grad[redo[rows]] = g
        snapped = None
        if values.shape[1] > 4:  # past the snap (with friction): a state it does not hold
            snapped = inside & (x[:, 2] >= values[:, 5]) & (x[:, 1] > 0)
            resumed = np.flatnonzero(snapped & (x[:, 2] >= values[:, 6]))
            if resumed.size:  # sliding toward the tip again: the tip branch's nodes
                v, g = self._tip()._interpolate(x[resumed], gradient=gradient)
                held = np.isfinite(v[:, 0])
                rows = resumed[held]
                values[rows, :4], values[rows, 4] = v[held], 1.0
                if grad is not None and g is not None:
                    grad[rows, :, :4] = g[held]
                snapped[rows] = False
            inside &= ~snapped
            everywhere = bool(inside.all())
        if not everywhere:
            values[~inside] = np.nan
            if grad is not None:
                grad[~inside] = np.nan
            if snapped is not None:
                values[snapped, :4] = np.inf
        return values, grad

    def _stencils(
        self, i: NDArray[np.int64], t: Array, gradient: bool
    ) -> tuple[Array, Array | None]:
        """Values (k, F) and with ``gradient`` derivatives (k, d, F) of the stencils
        starting at nodes ``i`` (k, d), at positions ``t`` (k, d) from their first node.

        An axis on which every query has the same position is contracted once, at that
        position, before the queries' own stencils are read (the interpolation is
        separable, so the numbers are the same to rounding). When the queries share
        ``mu`` but not ``m`` and ``L/L_w`` (a known friction: the filter's sigma
        points), ``mu``'s is the memoised plane of :meth:`_slice`; else the shared axes
        are contracted together per call over their four nodes each (a fit's frames
        share one obstacle; then only at the control nodes their stencils read). The
        control's axis never is (every caller varies it).
        """
        k, d = i.shape
        if not k:
            F = self.values.shape[-1]
            return np.empty((0, F)), np.empty((0, d, F)) if gradient else None
        inv_step = self._layout()[2]
        p = 2 if gradient else 1
        shared = (i == i[0]).all(axis=0) & (t == t[0]).all(axis=0)
        shared[2] = False
        # ``grid``: the node values with the shared axes contracted, their weight sets
        # as more fields (C order: the field, then one set per contracted axis).
        grid, left, done = self.values, list(range(d)), []
        ends = [a for a in (1, 0, 3) if a < d and shared[a]]
        if shared[1] and len(ends) < d - 1:  # the memoised plane: the others' stencils vary
            grid = self._slice(float(t[0, 1]), int(i[0, 1]), gradient)
            left, done, ends = [a for a in left if a != 1], [1], ends[1:]
        if len(ends) == d - 1:  # every axis but the control: contract only the nodes read
            first = int(i[:, 2].min())
            grid = grid[:, :, first : int(i[:, 2].max()) + 4]
            i = i.copy()
            i[:, 2] -= first
        if ends:
            w = _weights(t[:1, ends], inv_step[ends] if gradient else None)[0]
            grid = _contract_at(grid, [left.index(a) for a in ends], i[0, ends], w)
            left = [a for a in left if a not in ends]
            done += ends
        strides, offsets = _grid_strides(grid.shape[:-1])
        block = np.take(grid.reshape(-1, grid.shape[-1]), (i[:, left] @ strides)[:, None]
                        + offsets, axis=0)  # fmt: skip  # (k, 4^len(left), F p^len(done))
        out = _contract(block, _weights(t[:, left], inv_step[left] if gradient else None))
        out = out.reshape(k, p ** len(left), -1, p ** len(done))
        if not gradient:
            return out[:, 0, :, 0], None
        grad = np.empty((k, d, out.shape[2]))
        grad[:, left] = out[..., 0][:, _ONE_DERIVATIVE[len(left)]]
        grad[:, done] = out[:, 0][..., _ONE_DERIVATIVE[len(done)]].transpose(0, 2, 1)
        return out[:, 0, :, 0], grad

    def _slice(self, t: float, j: int, derivative: bool) -> Array:
        """The node values interpolated along ``mu`` at ``t`` nodes past node ``j`` (the
        start of its stencil), with ``derivative`` also their derivative along ``mu``:
        the grid without the ``mu`` axis, fields (F, 1 or 2) flattened; memoised for a
        few ``mu`` (a known friction: the filter's sigma points, whose other stencils
        vary)."""
        memo: dict[tuple[float, int, bool], Array] = self.__dict__.setdefault("_slice_memo", {})
        key = (t, j, derivative)
        hit = memo.get(key)
        if hit is None:
            w = _weights(np.array([[t]]), self._layout()[2][1:2] if derivative else None)
            hit = np.ascontiguousarray(_contract_at(self.values, [1], [j], w[0]))
            if len(memo) >= 8:
                memo.pop(next(iter(memo)))
            memo[key] = hit
        return hit

    def _layout(self) -> tuple[Array, Array, Array]:
        """Grid bounds, node counts and inverse steps per axis (memoised)."""
        memo = self.__dict__.get("_layout_memo")
        if memo is None:
            axes = self.spec.axes
            n = np.array([len(a) for a in axes])
            hi = np.array([a[-1] for a in axes])
            memo = (hi, n, (n - 1) / hi)
            object.__setattr__(self, "_layout_memo", memo)
        return memo

    def _tip(self) -> Table:
        """The branch sliding toward the tip of a table with snaps, fields
        ``(fx, fy, M, s_c)`` (:class:`Table`; memoised)."""
        memo = self.__dict__.get("_tip_memo")
        if memo is None:
            memo = Table(self.spec, np.ascontiguousarray(self.values[..., 7:]))
            object.__setattr__(self, "_tip_memo", memo)
        return memo

    def _clean(self) -> NDArray[np.bool_]:
        """Whether each stencil, by its first node (shape: the nodes less 3 per axis),
        holds no NaN node of the first field, which is what makes its value NaN
        (memoised)."""
        memo = self.__dict__.get("_clean_memo")
        if memo is None:
            bad = np.isnan(self.values[..., 0])
            for axis in range(bad.ndim):
                bad = np.lib.stride_tricks.sliding_window_view(bad, 4, axis=axis).any(axis=-1)  # type: ignore[assignment]
            memo = ~bad
            object.__setattr__(self, "_clean_memo", memo)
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
            :func:`tactile.mechanics.sliding.refine` (tapered or curved). Without it the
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
        if self.spec.has_distance:
            return _polish_shaped(self.spec, *q, guess)  # type: ignore[call-arg]
        return _polish(self.spec.mode, q[0], q[1], q[2], guess)


#: Coefficients of the cubic Lagrange weights of nodes 0..3 (columns) in powers of the
#: position ``1, t, t^2, t^3`` (rows).
_LAGRANGE = np.array([[1.0, 0.0, 0.0, 0.0],
                      [-11.0 / 6.0, 3.0, -1.5, 1.0 / 3.0],
                      [1.0, -2.5, 2.0, -0.5],
                      [-1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0]])  # fmt: skip


def _weights(t: Array, inv_step: Array | None = None) -> Array:
    """Cubic Lagrange weights of the 4 nodes at offsets 0..3 for positions ``t`` (k, d)
    (node units from the first), shape (k, d, 1, 4); with ``inv_step`` (d,) (inverse
    node spacing per axis) also their derivatives per unit of each axis, (k, d, 2, 4)."""
    powers = np.ones(t.shape + (2 if inv_step is not None else 1, 4))
    powers[..., 0, 1] = t
    powers[..., 0, 2] = t * t
    powers[..., 0, 3] = powers[..., 0, 2] * t
    if inv_step is not None:  # d/dt of 1, t, t^2, t^3, per unit of the axis
        powers[..., 1, 0] = 0.0
        powers[..., 1, 1] = inv_step
        powers[..., 1, 2] = 2.0 * inv_step * t
        powers[..., 1, 3] = 3.0 * inv_step * powers[..., 0, 2]
    weights: Array = (powers.reshape(-1, 4) @ _LAGRANGE).reshape(powers.shape)
    return weights


def _shifts(d: int) -> NDArray[np.int64]:
    """The stencil moves tried next to a NaN node (:meth:`Table._interpolate`), rows
    (moves, d) of nodes back per axis: one along ``m``, one or two along the control and
    (four axes) along ``L/L_w``, and their combinations; first those that still
    interpolate (no move of two), fewest nodes first; ``mu`` never moves. A move of two
    extrapolates by less than a node past the last solved one, where a fold lies (the
    control) or where a farther first touch reaches the tip sooner (``L/L_w``: a curved
    whisker's convex side)."""
    ranges = {0: (0, 1), 2: (0, 1, 2), 3: (0, 1, 2)} if d == 4 else {0: (0, 1), 2: (0, 1, 2)}
    axes = sorted(ranges)
    moves = []
    for shift in product(*(ranges[a] for a in axes)):
        if any(shift):
            m = np.zeros(d, dtype=np.int64)
            m[axes] = shift
            moves.append(m)
    return np.array(sorted(moves, key=lambda m: (int((m == 2).sum()), int(m.sum()), -int(m[2]))))


_SHIFTS = {3: _shifts(3), 4: _shifts(4)}


@lru_cache(maxsize=32)
def _grid_strides(shape: tuple[int, ...]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Strides (d,) of a C-ordered grid of ``shape`` and the flat offsets (4^d,) of a
    4-node stencil in every axis, in C order (the order :func:`_contract` reads a block in)."""
    strides = np.cumprod((*shape[1:], 1)[::-1])[::-1].astype(np.int64)
    corners = np.indices((4,) * len(shape)).reshape(len(shape), -1)
    return strides, strides @ corners


def _contract_at(
    grid: Array, at: list[int], start: Sequence[int] | NDArray[np.int64], w: Array
) -> Array:
    """``grid`` (node axes, then fields) contracted along its axes ``at`` over the four
    nodes from ``start`` (per axis) with weights ``w`` (per axis, (p, 4)), in one
    matrix product with their tensor product: the grid of the other axes, its fields
    ``(F, p, p, ...)`` flattened, the weight sets in the order of ``at``."""
    grid = grid[tuple(slice(start[at.index(g)], start[at.index(g)] + 4) if g in at
                      else slice(None) for g in range(grid.ndim - 1))]  # fmt: skip
    product = w[0]
    for wa in w[1:]:  # the tensor product, (p^e, 4^e) in C order
        product = np.einsum("ia,jb->ijab", product, wa).reshape(len(product) * len(wa), -1)
    kept = [g for g in range(grid.ndim - 1) if g not in at]
    moved = grid.transpose(*kept, grid.ndim - 1, *at)  # (..., fields, 4, ...)
    flat = moved.reshape(-1, 4 ** len(at)) @ product.T
    out: Array = flat.reshape(*moved.shape[: len(kept)], -1)
    return out


def _contract(block: Array, w: Array) -> Array:
    """Stencils ``block`` (k, 4^d, F) contracted with per-axis weights ``w``
    (k, d, p, 4), one axis at a time from the first (each a batched matrix product of
    ``k p^a`` pairs): shape (k, p^d, F), the weight sets' combinations in C order (with
    ``p = 2``, values and derivatives: row 0 is the values, row ``2^(d-1-a)`` the
    derivative along axis ``a``, :data:`_ONE_DERIVATIVE`)."""
    k, d, p = w.shape[:3]
    out = block.reshape(k, 1, 4, -1)  # (k, combinations so far, 4, the rest)
    for a in range(d):
        out = np.matmul(w[:, a].reshape(k, *(1,) * (a + 1), p, 4), out)
        if a < d - 1:
            out = out.reshape(*out.shape[:-1], 4, -1)
    return out.reshape(k, p**d, block.shape[-1])


#: Rows of :func:`_contract`'s output holding one derivative each, per number of axes.
_ONE_DERIVATIVE = {d: [2 ** (d - 1 - a) for a in range(d)] for d in range(5)}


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


#: The first step, relative to the control range, that tells a table which contacts
#: first slide toward the base (:func:`_shaped_values`).
_PROBE = 1e-4

#: The disk's turn in the base frame per unit control (:func:`tactile.mechanics.sliding.
#: solve_sliding`'s ``spin``): the base turns by the control in rotation.
_SPIN = {"rotation": -1.0, "translation": 0.0}


def rest_centres(mode: str, distance: Array, m: Array, control: Array | float,
                 rest: Any) -> Array:  # fmt: skip
    """Disk centres (2, k) in the base frame, units of ``L_w``, of whiskers of rest shape
    ``rest`` (:meth:`tactile.mechanics.profile.Profile.rest_shape`, ``L_w``) first touched
    at arc length ``distance`` (``L/L_w``) by disks ``m = R/L`` on their left, at
    ``control`` since first touch.

    At first touch the centre is the rest shape's touching centre ``q``
    (:meth:`tactile.mechanics.touch.RestArc.centre`); then
    the base turns by ``control`` (rotation: ``Rot(-control) q``, with ``cos - 1`` as
    ``-2 sin^2`` for small angles) or moves across by ``control`` units of ``L``
    (translation: ``q - (0, control L)``).
    """
    qx, qy = rest.centre(distance, m * distance)
    lam = np.broadcast_to(control, m.shape).astype(float)
    if mode == "translation":
        return np.stack([qx, qy - lam * distance])
    s, c1 = np.sin(lam), -2.0 * np.sin(0.5 * lam) ** 2
    return np.stack([qx + (c1 * qx + s * qy), qy + (c1 * qy - s * qx)])


def trace_from_rest(mode: str, profile: Any, distance: Array, m: Array, mu: Array,
                    controls: Array, progress: Any = None, fixed: bool = False) -> Any:  # fmt: skip
    """The monotonic sliding states of whiskers first touched at arc lengths ``distance``
    (``L/L_w``, shape (n,)) by disks ``m = R/L`` on their left, over ``controls`` (k,):
    :func:`tactile.mechanics.sliding.solve_sliding` from :func:`rest_centres`, starting
    at the rest shape's tangent angle ``phi(L)``.

    ``profile`` is the whisker's :class:`tactile.mechanics.profile.Profile`.
    ``fixed``: one friction mode throughout (``solve_sliding``'s). Returns the
    :class:`tactile.mechanics.sliding.SlidingResult` (units of ``L_w``).
    """
    from tactile.mechanics.sliding import solve_sliding

    rest = profile.rest_shape()

    def centres(lam: float, rows: NDArray[np.intp]) -> Array:
        return rest_centres(mode, distance[rows], m[rows], lam, rest)

    onset = np.stack([distance, rest.angle(distance)], axis=1)
    return solve_sliding(profile, centres, m * distance, mu, onset, controls,
                         spin=_SPIN[mode], fixed=fixed, progress=progress)  # fmt: skip


@lru_cache(maxsize=8)
def _profile(spec: TableSpec) -> tuple[Profile, RestArc | RestCurve]:
    """The whisker of a tapered or curved table (:class:`tactile.mechanics.profile.
    Profile`, ``s`` in ``L_w``), and its rest shape."""
    from tactile.mechanics.profile import Profile

    return (Profile.of(spec.taper, spec.curvature, spec.stiffness),
            Profile.conical(1.0, spec.curvature).rest_shape())  # fmt: skip


def _polish_shaped(spec: TableSpec, m: Array, mu: Array, control: Array, distance: Array,
                   guess: Array) -> NondimLoads:  # fmt: skip
    """Newton on the shooting residual from the interpolated states of a tapered or
    curved whisker's table.

    The contact slides with the friction ratio ``f = +-mu``: toward the tip, or toward
    the base where the table's sign field says so (:class:`Table`). The unknowns of
    :func:`tactile.mechanics.sliding.refine` follow from the guess: the force
    ``F = N (-nu + f t)`` makes the angle ``atan(f) - pi/2`` with the contact tangent
    and has the magnitude ``N sqrt(1 + f^2)``. Units: ``L`` here, ``L_w`` there. Entries
    that do not converge are NaN.
    """
    from tactile.mechanics.sliding import refine

    d = distance
    f = np.where(guess[:, 4] < 0, -mu, mu) if guess.shape[1] > 4 else mu.astype(float)
    fx, fy = guess[:, 0] / d**2, guess[:, 1] / d**2
    with np.errstate(all="ignore"):
        theta = np.arctan2(fy, fx) + 0.5 * np.pi - np.arctan(f)
        theta = np.angle(np.exp(1j * theta))  # into (-pi, pi]: the contact turns less
        x = np.stack([np.hypot(fx, fy) / np.sqrt(1.0 + f * f), guess[:, 3] * d, theta])
        good = np.isfinite(x).all(axis=0) & (d > 0)
        out = np.where(np.isposinf(guess[:, 0]), np.inf, np.nan)[None, :].repeat(4, axis=0)
        if good.any():
            g = good
            profile, rest = _profile(spec)
            centres = rest_centres(spec.mode, d[g], m[g], control[g], rest)
            Fx, Fy, M, s_c = refine(profile, x[:, g], centres, m[g] * d[g], f[g])
            out[:, g] = Fx * d[g] ** 2, Fy * d[g] ** 2, M * d[g], s_c / d[g]
    return NondimLoads(*out)


def build_table(spec: TableSpec, progress: Any = None, *, cluster: Any = None) -> Table:
    """Solve every node of the grid.

    The uniform whisker's nodes come from :func:`tactile.mechanics.batch.solve_batch`; a
    tapered or curved whisker's from :func:`tactile.mechanics.sliding.solve_sliding` (the
    slice ``L/L_w = 0`` is the uniform, straight solution, the limit in which neither the
    taper nor the curvature is felt over ``L``).

    Parameters
    ----------
    spec : TableSpec
        The grid.
    progress : tactile.progress.Progress, optional
        Advanced per control node of a tapered or curved table, or per chunk of its
        nodes on a cluster (its ``total`` is set here).
    cluster : distributed.Client, optional
        Trace a tapered or curved table's nodes in chunks, one per worker, as tasks of
        this cluster (:meth:`tactile.cluster.Engine.open`); the values are the same bit
        for bit (each node is traced on its own, :func:`_traced`). The uniform table is
        one batch whose nodes share their substeps, so it is built here.

    Returns
    -------
    Table
        Nodes past slip-off or pull-off are NaN; controls at 0 are the unloaded onset
        (zero loads, ``s_c = 1``).
    """
    if spec.has_distance:
        return Table(spec, _shaped_values(spec, progress, cluster))
    return Table(spec, _uniform_values(spec))


def _uniform_values(spec: TableSpec) -> Array:
    """The uniform, straight whisker's node values over ``spec``'s ``(m, mu, control)``
    grid from :func:`tactile.mechanics.batch.solve_batch`: ``(fx, fy, M, s_c)`` in the
    base frame, shape (m, mu, control, 4)."""
    from tactile.mechanics.batch import solve_batch

    m_axis, mu_axis, c_axis = spec.axes[:3]
    mm, uu = np.meshgrid(m_axis, mu_axis, indexing="ij")
    res = solve_batch(spec.mode, mm.ravel(), uu.ravel(), _LONG, c_axis)
    # Base frame: rotate the world-frame force by -theta_b (theta_b = lambda in rotation).
    th = c_axis[None, :] if spec.mode == "rotation" else np.zeros((1, len(c_axis)))
    cos, sin = np.cos(th), np.sin(th)
    fx = cos * res.Fx + sin * res.Fy
    fy = -sin * res.Fx + cos * res.Fy
    values = np.stack([fx, fy, res.M, res.contact_arc_length], axis=-1)
    values[res.status != 0] = np.nan
    return values.reshape(len(m_axis), len(mu_axis), len(c_axis), 4)


def _shaped_values(spec: TableSpec, progress: Any, cluster: Any) -> Array:
    """Node values of a tapered or curved table (:func:`build_table`), shape
    ``spec.shape``, or with the snap fields, last axis 11 (which of the contacts first
    slide toward the base follows from a first step of :data:`_PROBE` of the control
    range).

    Every configuration is traced from first touch (where the contact's tangent angle
    is the rest arc's, ``kappa0 L``) by :func:`trace_from_rest`, which chooses its
    friction mode and ends its branch where the mode changes. A contact on a curved
    whisker's concave side first slides toward the base, until its slip turns and it
    snaps (docs/mechanics.md): such a configuration is traced with that mode kept past
    the snap instead (so that its branch is smooth for the stencils), and traced again
    sliding toward the tip, the branch it slides on after the snap. The table carries
    seven more fields (:class:`Table`): the first branch's friction sign (``-1``; ``+1``
    toward the tip), the snap's control and the control from which it slides toward the
    tip again (:func:`_resumption`; past the grid where there is none), and the tip
    branch's four. Its slice ``L/L_w = 0`` is the straight whisker sliding toward the
    base, which snaps at first touch and slides toward the tip at once (its tip branch
    is the uniform solution). A contact that sticks at first touch is NaN (none does on
    the standard grids).
    """
    m_axis, mu_axis, c_axis, d_axis = spec.axes
    mm, uu, dd = (a.ravel() for a in np.meshgrid(m_axis, mu_axis, d_axis[1:], indexing="ij"))
    profile, _ = _profile(spec)
    # Which contacts first slide toward the base (and stick), from a step short enough to
    # end before any snap (a near-base contact snaps within its first step of the grid).
    probe = np.array([0.0, _PROBE * spec.control_max])
    start = trace_from_rest(spec.mode, profile, dd, mm, uu, probe)
    xi = _slip_coordinates(spec.mode, start, mm * dd, probe)
    back = xi[:, 1] < xi[:, 0]
    ahead, rows = np.flatnonzero(~back), np.flatnonzero(back)
    parts = 1 if cluster is None else max(1, len(cluster.scheduler_info()["workers"]))
    if progress is not None:
        unit = len(c_axis) if cluster is None else parts
        progress.total = unit * (int(ahead.size > 0) + 2 * int(rows.size > 0))
    first = np.empty((len(dd), len(c_axis), 4))
    if ahead.size:  # as the progress's total counts it
        first[ahead] = _fields(_traced(spec, (dd[ahead], mm[ahead], uu[ahead]), progress,
                                       cluster, parts), dd[ahead])  # fmt: skip
    first[np.abs(start.friction[:, 1]) < uu * (1.0 - 1e-9)] = np.nan  # stuck at first touch
    grid = (len(m_axis), len(mu_axis), len(d_axis), len(c_axis))
    if not back.any():
        return _assemble(grid, _uniform_values(spec), first)
    kept, tip = (_traced(spec, (dd[rows], mm[rows], sign * uu[rows]), progress, cluster, parts,
                         fixed=True) for sign in (-1.0, 1.0))  # fmt: skip
    first[rows] = _fields(kept, dd[rows])
    after = np.full_like(first, np.nan)
    after[rows] = _fields(tip, dd[rows])
    snap = np.full(len(dd), 2.0 * spec.control_max)  # none: past the grid
    resume = snap.copy()
    found = _resumption(*(_slip_coordinates(spec.mode, r, mm[rows] * dd[rows], c_axis)  # type: ignore[call-arg]
                          for r in (kept, tip)), c_axis)  # fmt: skip
    snap[rows] = np.where(np.isfinite(found[0]), found[0], snap[rows])
    resume[rows] = np.where(np.isfinite(found[1]), found[1], resume[rows])
    lines = np.stack([np.where(back, -1.0, 1.0), snap, resume], axis=1)[:, None, :]
    lines = np.broadcast_to(lines, (*first.shape[:2], 3))
    # The straight whisker (the slice L/L_w = 0) snaps at first touch and slides toward
    # the tip at once: its tip branch is the uniform solution.
    straight = np.concatenate(
        [_straight_toward_base(spec), np.broadcast_to([-1.0, 0.0, 0.0], (*grid[:2], grid[3], 3)),
         _uniform_values(spec)], axis=-1)  # fmt: skip
    return _assemble(grid, straight, np.concatenate([first, lines, after], axis=-1))


def _traced(spec: TableSpec, rows: tuple[Array, Array, Array], progress: Any, cluster: Any,
            parts: int, fixed: bool = False) -> Any:  # fmt: skip
    """:func:`trace_from_rest` over ``spec``'s controls of the configurations ``rows``
    (first-touch arc lengths, ``m`` and ``mu``, each (n,)); on a cluster in ``parts``
    chunks of rows, one task each (:func:`_trace_chunk`), joined in order.

    Each configuration is traced on its own (the shooting's steps and Newton iterations
    are per row), so the chunks' rows are the whole trace's bit for bit.
    """
    if cluster is None:
        return trace_from_rest(spec.mode, _profile(spec)[0], *rows, spec.axes[2], progress,
                               fixed=fixed)  # fmt: skip
    from dataclasses import fields

    from tactile.cluster import map_tasks
    from tactile.mechanics.sliding import SlidingResult

    chunks = [tuple(part) for part in zip(*(np.array_split(a, parts) for a in rows),
                                          strict=True) if len(part[0])]  # fmt: skip
    traced = map_tasks(cluster, _trace_chunk, chunks, progress=progress,
                       shared={"spec": spec, "fixed": fixed})  # fmt: skip
    return SlidingResult(**{f.name: np.concatenate([getattr(t, f.name) for t in traced])
                            for f in fields(SlidingResult)})  # fmt: skip


def _trace_chunk(rows: tuple[Array, Array, Array], *, spec: TableSpec, fixed: bool) -> Any:
    """One task of :func:`_traced`: the trace of the configurations ``rows``."""
    return trace_from_rest(spec.mode, _profile(spec)[0], *rows, spec.axes[2], fixed=fixed)


def _fields(res: Any, distance: Array) -> Array:
    """``(fx, fy, M, s_c)`` (n, k, 4) in units of ``L`` of a
    :class:`tactile.mechanics.sliding.SlidingResult` in units of ``L_w`` for first-touch
    arc lengths ``distance`` (n,); NaN where not converged."""
    d = distance[:, None]
    out = np.stack([res.Fx * d**2, res.Fy * d**2, res.M * d, res.contact_arc_length / d],
                   axis=-1)  # fmt: skip
    out[res.status != 0] = np.nan
    return out


def _slip_coordinates(mode: str, res: Any, radius: Array, controls: Array) -> Array:
    """The slip coordinate ``xi = s_c - R (theta_c - turn)`` (n, k) of traced states
    (:func:`tactile.mechanics.sliding.solve_sliding`; ``L_w``), the disk turned by
    ``turn`` in the base frame."""
    from tactile.mechanics.sliding import slip_coordinate

    return slip_coordinate(res.contact_arc_length, res.contact_angle, radius[:, None],
                           _SPIN[mode] * controls[None, :])  # fmt: skip


def _vertex(xi: Array, controls: Array) -> tuple[Array, Array, Array]:
    """The parabola through the lowest node of each row's first minimum of slip
    coordinates ``xi`` (n, k), decreasing from first touch, and its neighbours (uniform
    ``controls``; a minimum before the second node from the first three): its vertex's
    control and value, and its curvature ``c`` in ``xi_min + c (lambda - lambda_min)^2``,
    each (n,), NaN where the row has no minimum."""
    up = np.diff(xi, axis=1) > 0
    j = np.argmax(up, axis=1)  # the lowest node
    found = up[np.arange(len(xi)), j]
    j = np.clip(j, 1, len(controls) - 2)
    a, b, c = (xi[np.arange(len(xi)), j + k] for k in (-1, 0, 1))
    h = controls[1] - controls[0]
    with np.errstate(all="ignore"):
        bend = a - 2.0 * b + c
        vertex = controls[j] + 0.5 * h * (a - c) / bend
        value = b - (a - c) ** 2 / (8.0 * bend)
        nan = np.where(found, 1.0, np.nan)
        return vertex * nan, value * nan, 0.5 * bend / h**2 * nan


def _resumption(base: Array, tip: Array, controls: Array) -> tuple[Array, Array]:
    """The snap (n,) and where the contact slides again (n,), from the slip coordinates
    (n, k) of the branch sliding toward the base and of the one sliding toward the tip,
    both traced from first touch over ``controls`` (uniform; NaN where none).

    The snap is the base branch's first minimum (:func:`_vertex`, at least 0). The
    contact then sticks at that slip coordinate ``xi_snap`` (the parabola's value at its
    vertex) until the tip branch's, past its own first minimum, is back at ``xi_snap``:
    from the parabola through the tip branch's lowest node and its neighbours, ``xi =
    xi_min + c (lambda - lambda_min)^2``. Where the tip branch's minimum lies above
    ``xi_snap``, the contact slides again at once (at the snap; docs/mechanics.md).
    """
    turn, at_snap, _ = _vertex(base, controls)
    snap = np.maximum(turn, 0.0)
    low, xi_low, c = _vertex(tip, controls)
    with np.errstate(all="ignore"):
        resume = low + np.sqrt(np.maximum(at_snap - xi_low, 0.0) / c)
    return snap, np.maximum(np.where(np.isfinite(c) & (c > 0), resume, np.nan), snap)


def _straight_toward_base(spec: TableSpec) -> Array:
    """The uniform, straight whisker's states sliding toward the base (friction
    ``-mu``), over ``spec``'s ``(m, mu, control)`` grid, shape (m, mu, control, 4): the
    first branch's limit ``L/L_w -> 0`` on a curved whisker's concave side."""
    from tactile.mechanics.profile import Profile

    m_axis, mu_axis, c_axis = spec.axes[:3]
    mm, uu = (a.ravel() for a in np.meshgrid(m_axis, mu_axis, indexing="ij"))
    d = np.full(len(mm), 1e-3)  # the tip 1000 L away: never reached
    res = trace_from_rest(spec.mode, Profile.conical(1.0), d, mm, -uu, c_axis, fixed=True)
    return _fields(res, d).reshape(len(m_axis), len(mu_axis), len(c_axis), 4)


def _assemble(grid: tuple[int, int, int, int], onset: Array, fields: Array) -> Array:
    """The table's node values (m, mu, control, distance, F) from the slice
    ``L/L_w = 0`` (m, mu, control, F) and the traced configurations (n, control, F),
    ``n`` the nodes ``L/L_w > 0`` in ``(m, mu, distance)`` order."""
    nm, nmu, nd, nc = grid
    values = np.empty((nm, nmu, nc, nd, fields.shape[-1]))
    values[..., 0, :] = onset
    values[..., 1:, :] = np.moveaxis(fields.reshape(nm, nmu, nd - 1, nc, -1), 3, 2)
    return values


@lru_cache(maxsize=1)
def solver_hash() -> str:
    """Hash of the solver modules' source and of this one (which converts the tapered
    solutions' units), as first read in this process (the code that runs)."""
    root = pathlib.Path(__file__).resolve().parents[1] / "mechanics"
    h = hashlib.sha256()
    for path in (*(root / name for name in _SOLVER_SOURCES), pathlib.Path(__file__)):
        h.update(path.read_bytes())
    return h.hexdigest()


def cache_key(spec: TableSpec) -> str:
    """Key of a table on disk: its parameters, the table format, the tactile version and
    the solver's source hash (hex, 20 characters)."""
    from tactile import __version__

    text = repr((TABLE_FORMAT, __version__, solver_hash(), sorted(asdict(spec).items())))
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


def load_table(spec: TableSpec, *, directory: str | os.PathLike[str] | None = None,
               cluster: Any = None) -> Table:  # fmt: skip
    """The table for ``spec``: from memory, else from the disk cache, else built and cached.

    Parameters
    ----------
    spec : TableSpec
        The grid.
    directory : path-like, optional
        Cache directory; default :func:`cache_dir`.
    cluster : distributed.Client, optional
        Where a table not cached is built (:func:`build_table`).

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
    table = _read(path, spec) if path.exists() else None
    if table is None:
        from tactile.progress import Progress

        k = spec.curvature
        shape = (f"curvature {k + 0.0:g}" if not isinstance(k, tuple)  # not "-0" for -0.0
                 else f"{len(k)} curvature samples")
        ei = f", {len(spec.stiffness)} stiffness samples" if spec.stiffness else ""
        label = f"lookup table ({spec.mode}, taper {spec.taper:g}, {shape}{ei})"
        table = build_table(spec, Progress(label, 0) if spec.has_distance else None,
                            cluster=cluster)
        folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.save(f, table.values, allow_pickle=False)
    _MEMO[memo_key] = table
    return table


def _read(path: pathlib.Path, spec: TableSpec) -> Table | None:
    """The table cached at ``path``, or ``None`` if it does not load or does not have
    ``spec``'s nodes and 4 or 11 fields (:class:`Table`)."""
    try:
        values = np.load(path, allow_pickle=False)
    except (OSError, ValueError):
        return None
    if values.shape[:-1] != spec.shape[:-1] or values.shape[-1] not in (4, 11):
        return None
    return Table(spec, values)
