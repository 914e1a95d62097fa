"""Batched contact solves: many independent configurations in one vectorised call.

Lookup tables and benchmarks need the monotonic sliding state of many configurations
``(m, mu, L_w)`` at many controls. :func:`solve_batch` marches every configuration along
its own increasing control grid at once, with vectorised Newton on the same closed-form
residual as the sequential path (:func:`tactile.mechanics.contact.tangent_terms`), warm
started by secant extrapolation. Natural-parameter marching cannot pass a fold, so states
beyond slip-off (or past pull-off) are flagged, never returned as converged: use
:func:`tactile.mechanics.quasistatic.sweep` for the events themselves.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError
from tactile.mechanics.contact import tangent_terms
from tactile.mechanics.drive import OFFSETS

__all__ = ["BatchResult", "solve_batch", "BATCH_STATUS", "FIELDS"]

#: Per-state status codes of :class:`BatchResult`.
BATCH_STATUS = {
    0: "converged to the residual tolerance",
    1: "not reached: Newton failed (beyond a fold, i.e. after slip-off)",
    2: "not reached: the contact passed the tip (after pull-off)",
    3: "not reached: the contact's friction mode changed (sliding solver only)",
}

Array = NDArray[np.float64]

#: A straight drive's centre offset and its rate at controls ``lam`` for radii ``r``
#: (:data:`tactile.mechanics.drive.OFFSETS`).
Offset = Callable[[Array, Array], tuple[tuple[Array, Array], tuple[Array, Array]]]


@dataclass(frozen=True)
class BatchResult:
    """Monotonic sliding states of ``n`` configurations at ``k`` controls each.

    All arrays have shape ``(n, k)``; entries whose ``status`` is not 0 are NaN.
    Units and signs as :class:`tactile.mechanics.contact.Loads` (nondimensional).

    Attributes
    ----------
    controls : ndarray
        The requested controls (``L`` or rad).
    Fx, Fy, M, normal_force, friction_force : ndarray
        Base loads and contact forces.
    contact_arc_length, contact_angle, strain_energy : ndarray
        ``s_c`` (``L``), world tangent angle at the contact (rad), ``U`` (``EI/L``).
    residual : ndarray
        Final max-norm residual of each solve.
    status : ndarray of int
        Keys into :data:`BATCH_STATUS`.
    """

    controls: Array
    Fx: Array
    Fy: Array
    M: Array
    normal_force: Array
    friction_force: Array
    contact_arc_length: Array
    contact_angle: Array
    strain_energy: Array
    residual: Array
    status: NDArray[np.int64]

    @property
    def success(self) -> NDArray[np.bool_]:
        """Which states converged."""
        ok: NDArray[np.bool_] = self.status == 0
        return ok


def solve_batch(
    mode: str,
    radius: ArrayLike,
    mu: ArrayLike,
    length: ArrayLike,
    controls: ArrayLike,
    *,
    step: float = 0.05,
    tol: float = 1e-11,
    max_newton: int = 25,
) -> BatchResult:
    """Solve the monotonic sliding state of many configurations at many controls.

    Parameters
    ----------
    mode : {"translation", "rotation"}
        Driving mode.
    radius, mu, length : array_like, shape (n,) or scalar
        ``m = R/L >= 0``, friction ``mu >= 0``, and ``L_w/L > 1`` per configuration.
    controls : array_like, shape (k,) or (n, k)
        Non-decreasing controls per configuration (``L`` or rad, ``>= 0``).
    step : float
        Largest control increment between Newton solves (substeps are inserted).
    tol : float
        Residual tolerance (max norm, nondimensional).
    max_newton : int
        Newton iterations per substep.

    Returns
    -------
    BatchResult

    Examples
    --------
    >>> res = solve_batch("rotation", [0.1, 0.5], 0.2, 3.0, [0.2, 0.4])
    >>> res.M.shape, bool(res.success.all())
    ((2, 2), True)
    """
    if mode not in OFFSETS:
        raise TactileInputError(f"mode: must be one of {sorted(OFFSETS)}, got {mode!r}")
    offset = OFFSETS[mode]
    r, mu_a, lw = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (radius, mu, length))
    r, mu_a, lw = np.broadcast_arrays(r, mu_a, lw)
    n = r.shape[0]
    c = np.asarray(controls, dtype=float)
    c = np.broadcast_to(c, (n, c.shape[-1])) if c.ndim == 1 else c
    _check(r, mu_a, lw, c)
    chi = -(0.5 * np.pi + np.arctan(mu_a))
    k = c.shape[1]
    out = {name: np.full((n, k), np.nan) for name in FIELDS}
    residual = np.full((n, k), np.nan)
    status = np.zeros((n, k), dtype=np.int64)

    lam = np.zeros(n)
    z, s = np.zeros(n), np.ones(n)  # onset: P = 0, s_c = 1
    hist: list[tuple[Array, Array, Array]] = []
    alive = np.ones(n, dtype=bool)
    for j in range(k):
        gap = c[:, j] - lam
        nsub = max(1, int(np.ceil(np.max(gap) / step))) if np.any(gap > 0) else 0
        for i in range(1, nsub + 1):
            lam_new = lam + gap * (i / nsub)
            z0, s0 = _predict(hist, lam_new, r, chi, offset)
            z1, s1, res, ok = _newton(z0, s0, lam_new, r, chi, offset, tol, max_newton)
            ok |= lam_new <= 0  # still at onset: nothing to solve
            retry = alive & ~ok & (hist != [])
            if np.any(retry):
                lam_old = lam + gap * ((i - 1) / nsub)
                fixed = _refine(retry, lam_old, lam_new, z, s, r, chi, offset, tol, max_newton)
                for arr, val in ((z1, fixed[0]), (s1, fixed[1]), (res, fixed[2]), (ok, fixed[3])):
                    arr[retry] = val
            failed = alive & ~ok
            status[failed, j:] = np.where(s1[failed, None] > lw[failed, None], 2, 1)
            alive &= ok
            moved = alive & (lam_new > 0)
            z, s = np.where(moved, z1, z), np.where(moved, s1, s)
            hist = [*hist[-1:], (lam_new.copy(), z.copy(), s.copy())]
            residual[:, j] = res
        lam = c[:, j].copy()
        passed = alive & (s > lw)
        status[passed, j:] = 2
        alive &= ~passed
        at_onset = c[:, j] == 0
        _store(out, j, alive, at_onset, z, s, lam, r, chi, offset, mode)
        residual[at_onset, j] = 0.0
    residual[status != 0] = np.nan
    return BatchResult(c.copy(), **out, residual=residual, status=status)


#: The per-state load fields of :class:`BatchResult`.
FIELDS = (
    "Fx", "Fy", "M", "normal_force", "friction_force",
    "contact_arc_length", "contact_angle", "strain_energy",
)  # fmt: skip


def _check(r: Array, mu: Array, lw: Array, c: Array) -> None:
    """Validate the batch inputs; messages name the field and an offending value."""
    for name, a, bad in (
        ("radius", r, ~(r >= 0)),
        ("mu", mu, ~(mu >= 0)),
        ("length", lw, ~(lw > 1)),
    ):
        if np.any(bad) or not np.all(np.isfinite(a)):
            v = a[bad | ~np.isfinite(a)][0]
            raise TactileInputError(
                f"{name}: invalid value {v!r} (radius >= 0, mu >= 0, length > 1)"
            )
    if c.ndim != 2 or c.shape[0] != r.shape[0]:
        raise TactileInputError(
            f"controls: must have shape (k,) or ({r.shape[0]}, k), got {c.shape}"
        )
    if not np.all(np.isfinite(c)) or np.any(c < 0) or np.any(np.diff(c, axis=1) < 0):
        raise TactileInputError("controls: must be finite, >= 0 and non-decreasing per row")


def _predict(
    hist: list[tuple[Array, Array, Array]], lam: Array, r: Array, chi: Array, offset: Offset
) -> tuple[Array, Array]:
    """Secant extrapolation of ``(z, s_c)`` in the control, or the linear-beam guess."""
    if len(hist) == 2:
        (l0, z0, s0), (l1, z1, s1) = hist
        w = np.where(l1 > l0, (lam - l1) / np.where(l1 > l0, l1 - l0, 1.0), 0.0)
        return z1 + w * (z1 - z0), s1 + w * (s1 - s0)
    (dx, dy), _ = offset(lam, r)
    depth = np.maximum(-dy, 1e-300)
    return np.arcsinh(3.0 * depth / np.abs(np.sin(chi))), 1.0 + dx


#: ``(z, s_c, residual, ok)`` of refined rows.
_Refined = tuple[Array, Array, Array, NDArray[np.bool_]]


def _refine(rows: NDArray[np.bool_], lam_a: Array, lam_b: Array, z: Array, s: Array, r: Array,
            chi: Array, offset: Offset, tol: float,
            max_newton: int) -> _Refined:  # fmt: skip
    """Retry failed rows from their last good state with 2, 4, ... 16 finer substeps.

    A steep stretch of the branch (e.g. a large obstacle pinching the whisker near its
    base) defeats one Newton step without being a fold; only what still fails after
    refinement is flagged.
    """
    za, sa, ra, ca = z[rows], s[rows], r[rows], chi[rows]
    la, lb = lam_a[rows], lam_b[rows]
    best: _Refined = (za, sa, np.full(za.shape, np.inf), np.zeros(za.shape, dtype=bool))
    for depth in range(1, 5):
        m = 2**depth
        zc, sc, good = za.copy(), sa.copy(), np.ones(za.shape, dtype=bool)
        zp, sp = za.copy(), sa.copy()
        for i in range(1, m + 1):
            lam = la + (lb - la) * (i / m)
            guess_z, guess_s = (zc, sc) if i == 1 else (2 * zc - zp, 2 * sc - sp)
            zn, sn, res, ok = _newton(guess_z, guess_s, lam, ra, ca, offset, tol, max_newton)
            good &= ok
            zp, sp = zc, sc
            zc, sc = np.where(ok, zn, zc), np.where(ok, sn, sc)
        take = good & ~best[3]
        best = cast(_Refined, tuple(
            np.where(take, new, old) for new, old in zip((zc, sc, res, good), best, strict=True)
        ))  # fmt: skip
        if np.all(best[3]):
            break
    return best


def _newton(z: Array, s: Array, lam: Array, r: Array, chi: Array, offset: Offset, tol: float,
            max_newton: int) -> tuple[Array, Array, Array, NDArray[np.bool_]]:  # fmt: skip
    """Vectorised Newton on the sliding residual at fixed control; returns ok flags."""
    delta, _ = offset(lam, r)
    res = np.full(z.shape, np.inf)
    with np.errstate(all="ignore"):
        for _ in range(max_newton):
            t = tangent_terms(np.sinh(z), s, chi, r, delta)
            (r0, r1), cz = t.residual, np.cosh(z)
            res = np.maximum(np.abs(r0), np.abs(r1))
            if np.all(~(res > tol)):
                break
            a, b = t.d_dP[0] * cz, t.d_ds[0]
            cc, d = t.d_dP[1] * cz, t.d_ds[1]
            det = a * d - b * cc
            dz = -(d * r0 - b * r1) / det
            ds = -(-cc * r0 + a * r1) / det
            z, s = z + dz, s + ds
    ok = np.isfinite(res) & (res <= tol) & (s > 0)
    return z, s, res, ok


def _store(out: dict[str, Array], j: int, alive: NDArray[np.bool_], at_onset: NDArray[np.bool_],
           z: Array, s: Array, lam: Array, r: Array, chi: Array, offset: Offset,
           mode: str) -> None:  # fmt: skip
    """Write the loads of the converged states at column ``j``."""
    with np.errstate(all="ignore"):
        P = np.sinh(z)
        delta, _ = offset(lam, r)
        t = tangent_terms(P, s, chi, r, delta)
    theta_b = lam if mode == "rotation" else np.zeros_like(lam)
    gamma = theta_b + t.theta - chi
    fields = {
        "Fx": -P * np.cos(gamma),
        "Fy": -P * np.sin(gamma),
        "M": t.moment,
        "normal_force": -P * np.sin(chi),
        "friction_force": -P * np.cos(chi),
        "contact_arc_length": s,
        "contact_angle": theta_b + t.theta,
        "strain_energy": t.energy,
    }
    zero = {"contact_arc_length": 1.0}
    for name, val in fields.items():
        col = np.where(alive, val, np.nan)
        out[name][:, j] = np.where(at_onset, zero.get(name, 0.0), col)
