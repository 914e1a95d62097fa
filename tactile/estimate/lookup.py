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
(third order; no prefilter, so a NaN node marks exactly the queries it would spoil) and,
by default, polishes the result with Newton steps on the exact contact residual
(:func:`tactile.mechanics.contact.tangent_terms`), which makes the lookup exact to the
solver's tolerance: the table is then only the initial guess.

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
from typing import NamedTuple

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
]

#: Version of the table's layout; part of the cache key.
TABLE_FORMAT = 1

#: Whisker length used to build the table (units of ``L``): long enough that no state
#: of the grid pulls off; callers check ``s_c < L_w/L`` themselves.
_LONG = 1e4

#: Residual tolerance of the Newton polish (max norm, units of ``L``).
POLISH_TOL = 1e-12

#: The solver modules whose source enters the cache key.
_SOLVER_SOURCES = ("contact.py", "elastica.py", "batch.py", "drive.py")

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
    """

    mode: str
    radius_max: float = 1.0
    radius_nodes: int = 51
    mu_max: float = 1.0
    mu_nodes: int = 26
    control_max: float = 2.0
    control_nodes: int = 201

    def __post_init__(self) -> None:
        if self.mode not in ("rotation", "translation"):
            raise TactileInputError(f"mode: must be 'rotation' or 'translation', got {self.mode!r}")
        for name in ("radius_max", "mu_max", "control_max"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise TactileInputError(f"{name}: must be finite and > 0, got {v!r}")
        for name in ("radius_nodes", "mu_nodes", "control_nodes"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 4 <= v <= 100_000):
                raise TactileInputError(f"{name}: must be an integer in [4, 100000], got {v!r}")

    @property
    def axes(self) -> tuple[Array, Array, Array]:
        """The grid nodes ``(m, mu, control)``."""
        return (
            np.linspace(0.0, self.radius_max, self.radius_nodes),
            np.linspace(0.0, self.mu_max, self.mu_nodes),
            np.linspace(0.0, self.control_max, self.control_nodes),
        )

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """Shape of :attr:`Table.values`."""
        return (self.radius_nodes, self.mu_nodes, self.control_nodes, 4)


#: Least and largest resolution of :func:`scaled_spec` the estimators accept
#: (:class:`tactile.estimate.methods.MethodConfig`): at 1/8 the ``mu`` axis keeps 4
#: nodes; a table at 4 has 64 times the standard one's nodes (about 0.5 GB).
RESOLUTIONS = (0.125, 4.0)


def scaled_spec(mode: str, resolution: float) -> TableSpec:
    """The standard grid of ``mode`` (``TableSpec(mode)``) with ``resolution`` times as
    many intervals along every axis (rounded), over the same ranges.

    The interpolation error falls as the fourth power of the node spacing (third-order
    stencils): about 16 times per doubling. Resolution 1 is the standard grid itself.

    Parameters
    ----------
    mode : {"rotation", "translation"}
    resolution : float
        ``> 0``; :class:`TableSpec` rejects an axis left with fewer than 4 nodes.

    Returns
    -------
    TableSpec
    """
    check_positive("resolution", resolution)
    standard = TableSpec(mode)

    def nodes(n: int) -> int:
        return round((n - 1) * resolution) + 1

    return replace(standard, radius_nodes=nodes(standard.radius_nodes),
                   mu_nodes=nodes(standard.mu_nodes),
                   control_nodes=nodes(standard.control_nodes))  # fmt: skip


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

    def interpolate(self, m: ArrayLike, mu: ArrayLike, control: ArrayLike) -> Array:
        """Third-order interpolation of the node values.

        Parameters
        ----------
        m, mu, control : array_like, shape (k,)
            ``R/L``, friction and control since first contact (rad or ``L``).

        Returns
        -------
        ndarray, shape (k, 4)
            ``(fx, fy, M, s_c)``; NaN outside the grid or next to a NaN node.
        """
        x = np.stack(np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float))
                                           for a in (m, mu, control))), axis=1)  # fmt: skip
        return self.interpolate_points(x)

    def interpolate_points(self, x: Array) -> Array:
        """:meth:`interpolate` of query points stacked as ``x``, shape (k, 3).

        Per axis the four nodes around the query carry the cubic Lagrange weights; the
        tensor product of the three is contracted with the 64 nodes' values in one
        batched matrix product (the hot path of the filter: every sigma point of a batch
        of frames in one call). When every query has the same ``mu`` (a known friction
        coefficient), the table is first interpolated along ``mu`` once (memoised) and
        the queries use the 16 nodes of that slice: the same numbers (the interpolation
        is separable), four times fewer reads.
        """
        return self._interpolate(x, gradient=False)[0]

    def gradient_points(self, x: Array) -> tuple[Array, Array]:
        """Values and derivatives of the interpolant at ``x`` (k, 3).

        Returns
        -------
        values : ndarray, shape (k, 4)
            As :meth:`interpolate_points`.
        gradient : ndarray, shape (k, 3, 4)
            ``d values / d (m, mu, control)`` of the interpolating polynomial (the
            derivative weights of the same stencils); NaN where the values are.
        """
        return self._interpolate(x, gradient=True)  # type: ignore[return-value]

    def _interpolate(self, x: Array, *, gradient: bool) -> tuple[Array, Array | None]:
        hi, n, inv_step, strides, offsets, flat, plane_offsets = self._layout()
        inside = ((x >= 0.0) & (x <= hi)).all(axis=1)
        everywhere = bool(inside.all())
        # outside: masked below
        u = (x if everywhere else np.where(inside[:, None], x, 0.0)) * inv_step
        i = np.minimum(np.maximum(u.astype(np.int64) - 1, 0), n - 4)
        t = u - i
        w = _weights(t)  # (k, 3, 4)
        mu = x[:, 1]
        k = len(x)
        if k and everywhere and bool((mu == mu[0]).all()):
            plane = self._slice(float(mu[0]), int(i[0, 1]), w[0, 1])
            index = (i[:, 0] * n[2] + i[:, 2])[:, None] + plane_offsets
            block = np.take(plane, index, axis=0)  # (k, 16, 4)
            weight = (w[:, 0, :, None] * w[:, 2, None, :]).reshape(k, 1, 16)
            values = np.matmul(weight, block)[:, 0, :]
            if not gradient:
                return values, None
            dw = _derivative_weights(t) * inv_step[None, :, None]
            sets = np.stack([dw[:, 0, :, None] * w[:, 2, None, :],
                             w[:, 0, :, None] * dw[:, 2, None, :]], axis=1)  # fmt: skip
            dm, dc = np.moveaxis(np.matmul(sets.reshape(k, 2, 16), block), 1, 0)
            dplane = self._slice(float(mu[0]), int(i[0, 1]), dw[0, 1], derivative=True)
            dmu = np.matmul(weight, np.take(dplane, index, axis=0))[:, 0, :]
            return values, np.stack([dm, dmu, dc], axis=1)
        block = np.take(flat, (i @ strides)[:, None] + offsets, axis=0)  # (k, 64, 4)
        weight = w[:, 0, :, None, None] * w[:, 1, None, :, None] * w[:, 2, None, None, :]
        values = np.matmul(weight.reshape(k, 1, 64), block)[:, 0, :]
        values[~inside] = np.nan
        if not gradient:
            return values, None
        dw = _derivative_weights(t) * inv_step[None, :, None]
        sets = np.stack([dw[:, 0, :, None, None] * w[:, 1, None, :, None] * w[:, 2, None, None, :],
                         w[:, 0, :, None, None] * dw[:, 1, None, :, None] * w[:, 2, None, None, :],
                         w[:, 0, :, None, None] * w[:, 1, None, :, None] * dw[:, 2, None, None, :]],
                        axis=1)  # fmt: skip
        grad = np.matmul(sets.reshape(k, 3, 64), block)
        grad[~inside] = np.nan
        return values, grad

    def _slice(self, mu: float, j: int, weights: Array, *, derivative: bool = False) -> Array:
        """The node values interpolated along ``mu`` (stencil start ``j``, the four
        weights; or their derivative along ``mu``): shape
        (radius_nodes * control_nodes, 4), memoised for a few ``mu``."""
        memo = self.__dict__.setdefault("_slice_memo", {})
        key = (mu, derivative)
        plane = memo.get(key)
        if plane is None:
            v = self.values[:, j : j + 4]  # (nm, 4, nc, 4)
            plane = np.ascontiguousarray(np.einsum("j,mjcf->mcf", weights, v)).reshape(-1, 4)
            if len(memo) >= 8:
                memo.pop(next(iter(memo)))
            memo[key] = plane
        return plane

    def _layout(self):  # type: ignore[no-untyped-def]
        """Grid bounds, node counts, inverse steps, strides, stencil offsets, the flat
        node values and the stencil offsets in a ``mu`` slice (memoised)."""
        memo = self.__dict__.get("_layout_memo")
        if memo is None:
            spec = self.spec
            n = np.array([spec.radius_nodes, spec.mu_nodes, spec.control_nodes])
            hi = np.array([spec.radius_max, spec.mu_max, spec.control_max])
            strides = np.array([n[1] * n[2], n[2], 1])
            a = np.arange(4)
            offsets = (a[:, None, None] * strides[0] + a[None, :, None] * strides[1]
                       + a[None, None, :] * strides[2]).ravel()  # fmt: skip
            flat = np.ascontiguousarray(self.values).reshape(-1, 4)
            plane_offsets = (a[:, None] * n[2] + a[None, :]).ravel()
            memo = (hi, n, (n - 1) / hi, strides, offsets, flat, plane_offsets)
            object.__setattr__(self, "_layout_memo", memo)
        return memo

    def evaluate(
        self, m: ArrayLike, mu: ArrayLike, control: ArrayLike, *, polish: bool = True
    ) -> NondimLoads:
        """The sliding state at ``(m, mu, control)``: interpolated, then polished.

        Parameters
        ----------
        m, mu, control : array_like, shape (k,)
            As :meth:`interpolate`; ``control > 0``.
        polish : bool
            Refine with Newton steps on the exact residual (to :data:`POLISH_TOL`), so the
            result is the solver's to rounding; without it the interpolation error is
            about ``1e-6`` relative (BENCHMARKS.md).

        Returns
        -------
        NondimLoads
        """
        q = np.broadcast_arrays(
            *(np.atleast_1d(np.asarray(a, dtype=float)) for a in (m, mu, control))
        )
        guess = self.interpolate(*q)
        if not polish:
            return NondimLoads(guess[:, 0], guess[:, 1], guess[:, 2], guess[:, 3])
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


def build_table(spec: TableSpec) -> Table:
    """Solve every node of the grid with :func:`tactile.mechanics.batch.solve_batch`.

    Parameters
    ----------
    spec : TableSpec
        The grid.

    Returns
    -------
    Table
        Nodes past slip-off (status not 0) are NaN; controls at 0 are the unloaded
        onset (zero loads, ``s_c = 1``).
    """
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


def _solver_hash() -> str:
    root = pathlib.Path(__file__).resolve().parents[1] / "mechanics"
    h = hashlib.sha256()
    for name in _SOLVER_SOURCES:
        h.update((root / name).read_bytes())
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
        table = build_table(spec)
        folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.save(f, table.values, allow_pickle=False)
    else:
        table = Table(spec, values)
    _MEMO[memo_key] = table
    return table
