"""Inversion of contact frames to an obstacle by least squares on the measurement model.

Given the frames of one or more contact episodes with one obstacle (each with its
motion, whisker and base poses), the fits find the obstacle ``(x, y, R[, mu])``
minimising the whitened residual

    sum_k sum_c ((h_c(u; frame_k) - y_kc) / sigma_c)^2

with :func:`scipy.optimize.least_squares` (trust-region reflective) from rough starts,
and with the damped Gauss-Newton steps of :mod:`tactile.estimation.lsq` from a start
already at the minimum to within its spread (:func:`refine`). The parameters
are onset coordinates ``u = (log(L / l), onset, log m[, mu])`` relative to an anchor
(:class:`tactile.estimation.onset.Anchor`: the first episode's base pose and motion),
which straighten the long valley that the first frames leave in ``(x, y, R)``; ``log``
keeps ``L`` and ``m`` positive. The Jacobian is analytic (the table's derivatives and
the chain rule) where it can be, else a forward difference taken for all parameters in
one batched call of the model. The covariance is the Gauss-Newton one,
``(J^T J)^{-1}`` at the solution (the Cramér-Rao bound evaluated there,
:mod:`tactile.estimation.crlb`), mapped to SI through the anchor's Jacobian.

The model of an observation follows its motion: the lookup table
(:class:`tactile.estimation.model.LookupModel`) for rotation and translation, the exact
model (:func:`tactile.estimation.model.exact_loads`, the simulator) for any other base
path. :func:`fit_episode` inverts one episode from starts it finds itself (the
small-deflection line through the first frames for the lookup, the circle through the
per-frame contact normals for a path); :func:`fit` fits several episodes jointly from
given starts (the episodes' own fits); :func:`refine` is the posterior of a Gaussian
prior and frames (the filter's relinearisation). Where every frame moves as the anchor
does, the Jacobian is the table's own derivative (:meth:`Residuals.jacobian`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from tactile.errors import TactileInputError
from tactile.estimation.lsq import levenberg_marquardt
from tactile.estimation.model import LookupModel, Motion, exact_loads_batch
from tactile.estimation.onset import Anchor
from tactile.estimation.signals import Noise
from tactile.whisker import Whisker

__all__ = [
    "Observation",
    "FitResult",
    "Residuals",
    "anchor_for",
    "fit",
    "fit_episode",
    "refine",
    "predict",
    "predict_batch",
    "GUESS_M",
    "MU_MAX",
    "PRIOR_M",
]

#: Starting values of ``m = R/L`` tried by :func:`fit_episode` (lookup episodes).
GUESS_M = (0.03, 0.12, 0.4)

#: Centre of the prior on ``log m`` of :func:`fit_episode`: ``m = 0.1``.
PRIOR_M = 0.1

#: Largest friction coefficient a fit may reach (the tables' ``mu`` range).
MU_MAX = 1.0

#: Bounds of the onset coordinates ``(log(L / l), onset, log m, mu)``: the first touch
#: lies on the whisker, ``1e-4 <= m <= 1`` (the table's range).
_LOWER = np.array([math.log(1e-3), -np.inf, math.log(1e-4), 0.0])
_UPPER = np.array([0.0, np.inf, 0.0, MU_MAX])

#: Typical size of each coordinate's change (trust-region scaling): ``L`` and the onset
#: are found to a small fraction long before ``m`` to a factor e.
_X_SCALE = np.array([0.05, 0.01, 1.0, 1.0])

#: Forward-difference step of the Jacobian, per coordinate: the lookup is smooth to
#: rounding; the exact model meets its residual tolerance of 1e-10, so it needs more.
_STEP = {"lookup": 1e-7, "exact": 1e-5}

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Observation:
    """The frames of one contact episode, as a fit sees them.

    Attributes
    ----------
    motion : Motion
        The episode's base motion: ``rotation`` or ``translation`` (the lookup
        applies), or ``path`` (the exact model).
    whisker : tactile.whisker.Whisker
        Its whisker.
    t : ndarray, shape (n,)
        Times, s.
    base : ndarray, shape (n, 3)
        Base poses (m, m, rad).
    loads : ndarray, shape (n, 3)
        Measured ``(fx, fy, m)`` (N, N, N·m).
    lead : int
        How many of the frames come before the episode's first contact frame (free
        frames; a ``path`` observation starts before first touch, as the exact model's
        sweep must).
    """

    motion: Motion
    whisker: Whisker
    t: Array
    base: Array
    loads: Array
    lead: int = 0

    def head(self, n: int) -> Observation:
        """The first ``n`` frames."""
        return replace(self, t=self.t[:n], base=self.base[:n], loads=self.loads[:n])

    @property
    def exact(self) -> bool:
        """Whether the exact model applies (a general base path)."""
        return self.motion.kind == "path"


@dataclass(frozen=True)
class FitResult:
    """A least-squares obstacle estimate.

    Attributes
    ----------
    x, y, radius : float
        Centre (m, world) and radius (m).
    mu : float
        Friction coefficient (fitted, or the given one).
    covariance : ndarray, shape (3, 3) or (4, 4)
        Of ``(x, y, radius[, mu])``, SI.
    u : ndarray, shape (3,) or (4,)
        The onset coordinates of the estimate (module docstring).
    u_covariance : ndarray
        Their covariance.
    anchor : Anchor
        What ``u`` is measured from.
    cost : float
        Half the sum of squared whitened residuals (the prior's included).
    frames : int
        Frames used.
    success : bool
        Whether the optimiser converged and the covariance is finite.
    message : str
        The optimiser's message.
    nfev : int
        Model evaluations (a Jacobian counts as one).
    model : str
        ``"lookup-rotation"``, ``"lookup-translation"`` or ``"exact"`` (``+``-joined when
        the episodes differ).
    """

    x: float
    y: float
    radius: float
    mu: float
    covariance: Array
    u: Array
    u_covariance: Array
    anchor: Anchor
    cost: float
    frames: int
    success: bool
    message: str
    nfev: int
    model: str


def model_name(observations: list[Observation]) -> str:
    """The measurement models behind ``observations``, ``+``-joined (sorted)."""
    kinds = {"exact" if o.exact else f"lookup-{o.motion.kind}" for o in observations}
    return "+".join(sorted(kinds))


def anchor_for(obs: Observation) -> Anchor:
    """The anchor of an episode's onset coordinates: its motion from its first contact
    pose (a path episode: a rotation about that pose's base point, the obstacle on the
    side its moment shows, ``M < 0`` for the left), with the whisker's rest shape."""
    b = obs.base[obs.lead]
    pose = (float(b[0]), float(b[1]), float(b[2]))
    w = obs.whisker
    if not obs.exact:
        side = obs.motion.side
        return Anchor(obs.motion.kind, side, pose, w.length, w.rest_shape(side))
    side = 1 if float(np.sum(obs.loads[obs.lead :, 2])) <= 0 else -1
    return Anchor("rotation", side, pose, w.length, w.rest_shape(side))


def predict_batch(
    model: LookupModel, observations: list[Observation], centre: Array, radius: Array,
    mu: Array, *, simulate: bool = True,
) -> Array:  # fmt: skip
    """Predicted loads of all frames of ``observations`` for ``k`` obstacles.

    Parameters
    ----------
    model : LookupModel
        The lookup (observations the table admits).
    observations : list of Observation
        The frames.
    centre : ndarray, shape (k, 2)
        m.
    radius, mu : ndarray, shape (k,)
        m, and friction coefficients.

    Returns
    -------
    ndarray, shape (k, n, 3)
        ``(fx, fy, m)`` (N, N, N·m), ``n`` the frames of all observations in order; NaN
        where the model does not apply.
    """
    k = len(centre)
    parts = []
    for o in observations:
        if o.exact:
            parts.append(exact_loads_batch(centre, radius, mu, o.base, o.whisker,
                                           simulate=simulate))  # fmt: skip
        else:
            parts.append(model.loads_batch(o.motion, centre, radius, mu, o.base, o.whisker))
    return np.concatenate(parts, axis=1) if parts else np.zeros((k, 0, 3))


def predict(
    model: LookupModel, observations: list[Observation], centre: Array, radius: float,
    mu: float,
) -> Array:  # fmt: skip
    """Predicted loads of all frames of ``observations`` for one obstacle, shape (n, 3)."""
    c = np.asarray(centre, dtype=float).reshape(1, 2)
    loads: Array = predict_batch(model, observations, c, np.array([radius]), np.array([mu]))[0]
    return loads


class Residuals:
    """The whitened residuals of a fit as a function of onset coordinates.

    Parameters
    ----------
    observations : list of Observation
        The frames, all of one obstacle.
    noise : Noise
        Per-channel noise (the weights).
    model : LookupModel
        The lookup.
    anchor : Anchor
        What the coordinates are measured from.
    mu : float or None
        Known friction, or ``None`` when it is the fourth coordinate.
    prior_sd : float, optional
        A Gaussian prior ``log m ~ N(log PRIOR_M, prior_sd^2)``: one more residual.
    prior : (ndarray, ndarray), optional
        A Gaussian prior on all the coordinates instead, ``u ~ N(mean, covariance)``
        (symmetric positive definite): ``n`` more residuals, ``C^-1 (u - mean)`` with
        ``covariance = C C^T``.
    """

    def __init__(
        self, observations: list[Observation], noise: Noise, model: LookupModel,
        anchor: Anchor, mu: float | None, prior_sd: float | None = None,
        prior: tuple[Array, Array] | None = None,
    ) -> None:  # fmt: skip
        self.observations, self.model, self.anchor = observations, model, anchor
        self.mu = mu
        n = 3 if mu is not None else 4
        self._prior_mean: Array | None = None
        if prior is not None:
            self._prior_mean = np.asarray(prior[0], dtype=float)[:n]
            C = np.linalg.cholesky(np.asarray(prior[1], dtype=float)[:n, :n])
            self._prior_whiten = np.linalg.inv(C)
        elif prior_sd is not None:
            self._prior_mean = np.zeros(n)
            self._prior_mean[2] = math.log(PRIOR_M)
            self._prior_whiten = np.zeros((1, n))
            self._prior_whiten[0, 2] = 1.0 / prior_sd
        self._inv_sigma = 1.0 / noise.array
        self._y = (np.concatenate([o.loads for o in observations]) * self._inv_sigma).ravel()
        # Per observation, where its frames lie along the anchor's motion when they move
        # as the anchor does (the lookup then needs no detour through the world frame,
        # and the Jacobian is the table's own), else None: found once for every call.
        own = (anchor.kind, anchor.side)
        self._along = [None if o.exact or (o.motion.kind, o.motion.side) != own
                       else anchor.coordinates(o.base) for o in observations]  # fmt: skip
        self.step = _STEP["exact" if any(o.exact for o in observations) else "lookup"]
        self.evaluations = 0
        #: Frames the model held (predicted finite) at the first point of the last call.
        self.held = 0

    @property
    def size(self) -> int:
        """Number of coordinates (3, or 4 with ``mu``)."""
        return 3 if self.mu is not None else 4

    def batch(self, u: Array, *, simulate: bool = True) -> Array:
        """Residuals at each row of ``u`` (shape (k, n)), shape (k, residuals).

        ``simulate=False`` leaves what the exact model's march does not follow NaN (no
        simulator run: :func:`predict_batch`), for a rough comparison of starts.
        """
        self.evaluations += 1
        mu = np.full(len(u), self.mu) if self.mu is not None else np.clip(u[:, 3], 0.0, None)
        if any(c is None for c in self._along):
            centre, radius = self.anchor.to_world(u)
            h = predict_batch(self.model, self.observations, centre, radius, mu,
                              simulate=simulate)  # fmt: skip
        else:
            # Every frame's coordinates are known here (none is None).
            h = np.concatenate([self.anchor.loads_at(self.model, o.motion, u, mu,
                                                     cast(Array, c), o.whisker)
                                for o, c in zip(self.observations, self._along, strict=True)],
                               axis=1)  # fmt: skip
        return self._residuals(u, (h * self._inv_sigma).reshape(len(u), -1))

    def _residuals(self, u: Array, h: Array) -> Array:
        """The residuals (k, residuals) of whitened predictions ``h`` (k, frames * 3) at
        the rows of ``u`` (k, n)."""
        # Where the model does not apply (NaN), predict no contact: a finite, bounded
        # residual; where it does not hold the state (+inf: sticking after a snap), nothing.
        finite = np.isfinite(h)
        self.held = int(finite[0].reshape(-1, 3).all(axis=1).sum())
        res = np.where(finite, h - self._y, np.where(np.isnan(h), -self._y, 0.0))
        if self._prior_mean is None:
            return res
        prior = (u - self._prior_mean) @ self._prior_whiten.T
        return np.concatenate([res, prior], axis=1)

    def jacobian(self, u: Array, at: Array | None = None, *, central: bool = False) -> Array:
        """The Jacobian of :meth:`batch` at ``u`` (n,).

        Analytic where every observation moves as the anchor does (:meth:`_analytic`),
        else forward differences (``at``: the residual at ``u`` if already known), all
        columns in one batched call; with ``central``, central differences always
        (second order, for the Cramér-Rao bound).
        """
        if not central:
            exact = self._analytic(u)
            if exact is not None:
                return exact[1]
        h = self.step * np.maximum(1.0, np.abs(u))
        if central:
            both = self.batch(u[None, :] + np.concatenate([np.diag(h), -np.diag(h)]))
            return ((both[: len(u)] - both[len(u) :]) / (2 * h[:, None])).T
        r0 = self.batch(u[None, :])[0] if at is None else at
        moved = self.batch(u[None, :] + np.diag(h))
        return ((moved - r0) / h[:, None]).T

    def _forward(self, u: Array) -> tuple[Array, Array]:
        """The residuals at ``u`` (n,) and their forward-difference Jacobian, from one
        batched call of the model (``n + 1`` rows)."""
        h = self.step * np.maximum(1.0, np.abs(u))
        rows = self.batch(np.concatenate([u[None, :], u[None, :] + np.diag(h)]))
        return rows[0], ((rows[1:] - rows[0]) / h[:, None]).T

    def _analytic(self, u: Array) -> tuple[Array, Array] | None:
        """The residuals at ``u`` (n,) and their Jacobian from the table's derivatives,
        read together, when every observation moves as the anchor does
        (:meth:`tactile.estimation.onset.Anchor.coordinates`); else ``None``.

        With ``L = l e^u0``, ``m = e^u2`` and the control ``side (angle - u1)`` (rotation)
        or ``side (d - u1 l) / L`` (translation), the chain rule through
        :meth:`tactile.estimation.model.LookupModel.gradient_onset`.
        """
        a = self.anchor
        if any(c is None for c in self._along):
            return None
        self.evaluations += 1
        rows, loads = [], []
        for o, along in zip(self.observations, self._along, strict=True):
            L, m, control = (v[0] for v in a.onset_at(u[None, :], cast(Array, along)))
            n = len(o.t)
            mu = np.full(n, self.mu if self.mu is not None else max(float(u[3]), 0.0))
            with np.errstate(invalid="ignore", divide="ignore"):
                h, g = self.model.gradient_onset(o.motion, np.full(n, L), np.full(n, m), mu,
                                                 control, o.whisker)  # fmt: skip
            loads.append(h)
            dc = g[:, 3]
            J: Array = np.empty((n, self.size, 3))
            if a.kind == "rotation":
                J[:, 0], J[:, 1] = g[:, 0], -a.side * dc
            else:
                J[:, 0], J[:, 1] = g[:, 0] - control[:, None] * dc, -a.side * a.scale / L * dc
            J[:, 2] = m * g[:, 1]
            if self.mu is None:
                J[:, 3] = g[:, 2] * (u[3] > 0)
            rows.append(np.where(np.isfinite(J), J, 0.0) * self._inv_sigma)
        J = np.concatenate(rows).transpose(0, 2, 1).reshape(-1, self.size)
        h = (np.concatenate(loads) * self._inv_sigma).reshape(1, -1)
        res = self._residuals(u[None, :], h)[0]
        if self._prior_mean is None:
            return res, J
        return res, np.concatenate([J, self._prior_whiten])

    def solve(self, starts: list[Array], max_nfev: int, tol: float = 1e-10, *,
              damped: bool = False) -> Any:  # fmt: skip
        """The best of least-squares runs from ``starts`` (an optimiser's result: ``x``,
        ``cost``, ``jac``, ``status``, ``message``; ``tol`` is its ``xtol``, ``ftol`` and
        ``gtol``).

        By default each run is scipy's trust-region reflective solver. With ``damped``
        each run first takes the damped Gauss-Newton steps of
        :func:`tactile.estimation.lsq.levenberg_marquardt`, which reach the trust region's
        minimum for a fraction of its bookkeeping, and is redone by the trust region from
        the same start when they fail or end where the model holds fewer frames than at
        the start: from a rough start the damped steps can leave the minimum's basin for
        a point where the model holds no frame, whose cost is then nearly zero
        (BENCHMARKS.md, "damped Gauss-Newton from near starts" and "the start's
        inversion by damped steps").

        With a polishing model the runs first use the model's interpolation alone
        (:meth:`tactile.estimation.model.LookupModel.unpolished`), and one polished run
        then starts from the best of them: the polish (a Newton solve per frame, by
        shooting for a tapered whisker) is paid for only near the optimum.
        """
        if not starts:
            raise TactileInputError("guesses: need at least one starting point, got none")
        polished = self.model
        if not polished.polish:
            return self._solve(starts, max_nfev, tol, damped)
        try:
            self.model = polished.unpolished()
            rough = self._solve(starts, max_nfev, tol, damped)
        finally:
            self.model = polished
        return self._solve([rough.x], max_nfev, tol, True)

    def _solve(self, starts: list[Array], max_nfev: int, tol: float, damped: bool) -> Any:
        from scipy.optimize import least_squares

        n = self.size
        lo, hi = _LOWER[:n], _UPPER[:n]
        # The residuals and, where analytic, their Jacobian in one read of the table:
        # the optimiser asks for the Jacobian at nearly every point it evaluates.
        memo: dict[bytes, tuple[Array, Array | None]] = {}
        held: dict[bytes, int] = {}  # the frames the model holds at each point evaluated

        def fun(u: Array) -> Array:
            both = self._analytic(u)
            if both is None and self.step == _STEP["exact"]:
                both = self._forward(u)  # the exact model costs about the same for 5 rows
            r, J = both if both is not None else (self.batch(u[None, :])[0], None)
            memo.clear()
            memo[u.tobytes()] = (r, J)
            held[u.tobytes()] = self.held
            return r

        def jac(u: Array, r: Array | None = None) -> Array:
            J = memo.get(u.tobytes(), (None, None))[1]
            return J if J is not None else self.jacobian(u, r)

        best: Any = None
        for u0 in starts:
            x0 = np.clip(np.nan_to_num(np.asarray(u0, dtype=float)[:n]), lo, hi)
            sol = None
            if damped:
                held.clear()
                sol = levenberg_marquardt(fun, jac, x0, lo, hi, scale=_X_SCALE[:n],
                                          max_nfev=max_nfev, xtol=tol, ftol=tol,
                                          gtol=tol)  # fmt: skip
                start = held.get(x0.tobytes(), 0)
                if sol.status <= 0 or held.get(sol.x.tobytes(), 0) < start:
                    sol = None  # the trust region from the same start
            if sol is None:
                sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf",
                                    x_scale=_X_SCALE[:n], max_nfev=max_nfev, xtol=tol,
                                    ftol=tol, gtol=tol)  # fmt: skip
            if best is None or sol.cost < best.cost:
                best = sol
        return best


def _gauss_newton_cov(jac: Array) -> Array:
    with np.errstate(all="ignore"):
        try:
            return np.linalg.inv(jac.T @ jac)  # type: ignore[return-value]
        except np.linalg.LinAlgError:
            return np.full((jac.shape[1], jac.shape[1]), np.inf)


def _result(sol: Any, problem: Residuals) -> FitResult:
    u = np.asarray(sol.x, dtype=float)
    cov_u = _gauss_newton_cov(sol.jac)
    centre, radius = problem.anchor.to_world(u)
    mu = float(u[3]) if problem.mu is None else problem.mu
    cov = problem.anchor.covariance_to_world(u, cov_u)
    obs = problem.observations
    return FitResult(
        x=float(centre[0, 0]), y=float(centre[0, 1]), radius=float(radius[0]), mu=mu,
        covariance=cov, u=u, u_covariance=cov_u, anchor=problem.anchor, cost=float(sol.cost),
        frames=int(sum(len(o.t) - o.lead for o in obs)),
        success=bool(sol.status > 0 and np.all(np.isfinite(cov))), message=str(sol.message),
        nfev=problem.evaluations, model=model_name(obs),
    )  # fmt: skip


def fit(
    observations: list[Observation],
    noise: Noise,
    model: LookupModel,
    *,
    mu: float | None,
    guesses: list[FitResult],
    max_nfev: int = 100,
) -> FitResult:
    """Least-squares obstacle from the frames of one or more episodes.

    Parameters
    ----------
    observations : list of Observation
        Frames of one obstacle (any whiskers and motions); the first one's anchor
        (:func:`anchor_for`) is the fit's.
    noise : Noise
        Per-channel noise (the residuals' weights).
    model : LookupModel
        The lookup.
    mu : float or None
        Known friction coefficient, or ``None`` to fit it too.
    guesses : list of FitResult
        Starting points (for instance the episodes' own fits, :func:`fit_episode`); the
        best start wins.
    max_nfev : int
        Most iterations per start.

    Returns
    -------
    FitResult
    """
    anchor = anchor_for(observations[0])
    problem = Residuals(observations, noise, model, anchor, mu)
    starts = []
    for g in guesses:
        u = anchor.from_world([g.x, g.y], g.radius)[0]
        starts.append(u if mu is not None else np.append(u, g.mu))
    return _result(problem.solve(starts, max_nfev), problem)


def refine(
    observations: list[Observation],
    noise: Noise,
    model: LookupModel,
    *,
    anchor: Anchor,
    mu: float | None,
    prior: tuple[Array, Array] | None,
    prior_sd: float | None = None,
    start: Array,
    max_nfev: int = 50,
    tol: float = 1e-8,
) -> FitResult:
    """The posterior of a Gaussian prior and the frames of ``observations``, by
    Gauss-Newton (the iterated Kalman update of the frames as one measurement).

    Parameters
    ----------
    observations : list of Observation
        The frames.
    noise, model, mu
        As :func:`fit`.
    anchor : Anchor
        What the coordinates (of the prior, the start and the result) are measured from.
    prior : (ndarray, ndarray) or None
        Mean and covariance of the prior (onset coordinates); ``None``: the prior on
        ``log m`` alone, of standard deviation ``prior_sd``, as :func:`fit_episode`'s.
    prior_sd : float, optional
        See ``prior``.
    start : ndarray
        Where the iterations start (for instance a filter's state after the frames).
    max_nfev, tol
        Most iterations, relative tolerance.

    Returns
    -------
    FitResult
        The maximum a posteriori and the posterior covariance (Gauss-Newton).
    """
    problem = Residuals(observations, noise, model, anchor, mu, prior_sd, prior)
    return _result(problem.solve([start], max_nfev, tol, damped=True), problem)


def fit_episode(
    obs: Observation,
    noise: Noise,
    model: LookupModel,
    *,
    mu: float | None,
    prior_sd: float | None = None,
    max_nfev: int = 100,
    guesses_m: tuple[float, ...] = GUESS_M,
    warm: FitResult | None = None,
    tol: float = 1e-10,
    damped: bool = False,
) -> FitResult:
    """Least-squares obstacle from one episode, in its own onset coordinates.

    The first frames of an episode fix ``L`` and the onset well and ``m`` barely. A
    lookup episode starts from the small-deflection line of
    :func:`tactile.estimation.baselines.onset_line` (``L = 3 EI / |dM/dtheta|`` or
    ``sqrt(3 EI / |dM/dd|)``, the onset where the line's moment vanishes) and each ``m``
    of ``guesses_m``; a path episode from the circle through its per-frame contact
    normals (:func:`tactile.estimation.baselines.circle_from_normals`), or else from its
    largest-moment frame's lever arm with ``m = PRIOR_M``.

    Parameters
    ----------
    obs : Observation
        The episode's frames.
    noise, model, mu
        As :func:`fit`.
    prior_sd : float, optional
        A Gaussian prior ``log m ~ N(log PRIOR_M, prior_sd^2)`` (one more residual; the
        estimate is then a maximum a posteriori and the covariance the posterior's). The
        first frames barely fix the radius: the prior keeps their inversion, and a
        filter started from it, bounded.
    max_nfev : int
        Most iterations per start.
    guesses_m : tuple of float
        The starting ``m`` of a lookup episode (each is one run; the best wins).
    warm : FitResult, optional
        A fit of the same episode on fewer of its frames: the one start instead.
    tol : float
        Relative tolerance of the optimiser (its ``xtol``, ``ftol`` and ``gtol``).
    damped : bool
        Damped Gauss-Newton steps first, the trust region where they fail
        (:meth:`Residuals.solve`).

    Returns
    -------
    FitResult
    """
    anchor = anchor_for(obs)
    problem = Residuals([obs], noise, model, anchor, mu, prior_sd)
    extra = [] if mu is not None else [0.2]
    if warm is not None and warm.anchor == anchor:
        starts = [warm.u]
    elif obs.exact:
        starts = [np.array([*_path_start(obs, noise, problem), *extra])]
    else:
        L0, onset0 = _onset_start(obs, anchor)
        starts = [np.array([math.log(L0 / anchor.scale), onset0, math.log(m), *extra])
                  for m in guesses_m]  # fmt: skip
    return _result(problem.solve(starts, max_nfev, tol, damped=damped), problem)


def _onset_start(obs: Observation, anchor: Anchor) -> tuple[float, float]:
    """``L`` (m) and the onset coordinate of a lookup episode's small-deflection line
    (a start only: a curved whisker's ``L`` is taken from its straight twin's stiffness,
    an approximation that worsens as ``kappa0 L`` grows)."""
    from tactile.estimation.baselines import onset_distance, onset_line

    scale = obs.whisker.length
    kind = obs.motion.kind
    moment = np.abs(obs.loads[:, 2])
    small = moment <= 0.2 * moment.max()
    n_line = max(3, int(np.argmin(small)) if not small.all() else len(small))
    line = onset_line(kind, obs.base[:n_line], obs.loads[:n_line, 2])
    c0 = _control(kind, obs.base[:1])[0]
    straight = replace(obs.whisker, rest_curvature=0.0)
    distance = None if line is None else onset_distance(kind, line[1], 0.0, straight)
    if distance is None:
        L0, onset = _lever(obs), c0
    else:
        onset, L0 = line[0], distance[0]  # type: ignore[index]
    if kind == "translation":
        onset = (onset - c0) / scale
    return min(max(L0, 1e-3 * scale), 0.999 * scale), onset


def _path_start(obs: Observation, noise: Noise, problem: Residuals) -> Array:
    """Onset coordinates to start a path episode's fit from (see :func:`fit_episode`).

    The candidates: the circle through the per-frame contact normals, and the obstacle
    one radius behind the contact point of the most loaded frames, along their normal,
    for each radius ``m L`` of :data:`GUESS_M` (``L`` that point's distance from the
    base); the one of least cost wins (one evaluation of the model each).
    """
    from tactile.estimation.baselines import circle_from_normals, world_normals

    anchor = problem.anchor
    base, loads = obs.base[obs.lead :], obs.loads[obs.lead :]
    pts, nrm, used = world_normals(base, loads, obs.whisker, snr=20.0,
                                   inv_sigma=1.0 / noise.array)  # fmt: skip
    candidates = []
    if len(pts) >= 3:
        sol, _ = circle_from_normals(pts, nrm)
        candidates.append(anchor.from_world(sol[:2], max(float(sol[2]), 1e-3 * anchor.scale)))
        strength = np.abs(loads[used, 2])
        top = strength >= np.percentile(strength, 75)
        p, n = np.median(pts[top], axis=0), np.median(nrm[top], axis=0)
        n = n / max(float(np.hypot(*n)), 1e-300)
        L = float(np.hypot(*(p - np.median(base[used][top, :2], axis=0))))
        for m in GUESS_M:
            candidates.append(anchor.from_world(p + m * L * n, m * L))
    u = np.concatenate(candidates) if candidates else np.zeros((0, 3))
    u = u[np.all(np.isfinite(u), axis=1)]
    if not len(u):
        lever = _lever(obs)
        return np.array([math.log(lever / anchor.scale), anchor.base[2], math.log(PRIOR_M)])
    if problem.mu is None:
        u = np.concatenate([u, np.full((len(u), 1), 0.2)], axis=1)
    # The march alone ranks the starts (a start it cannot follow ranks as predicting no
    # contact from there, which costs it).
    cost = np.sum(problem.batch(np.clip(u, _LOWER[: u.shape[1]], _UPPER[: u.shape[1]]),
                                simulate=False) ** 2, axis=1)  # fmt: skip
    return u[int(np.argmin(cost)), :3]


def _control(kind: str, base: Array) -> Array:
    """The control of base poses: the angle (rad), or the displacement across (m)."""
    if kind == "rotation":
        return base[:, 2]
    th = float(base[0, 2])
    return -math.sin(th) * base[:, 0] + math.cos(th) * base[:, 1]


def _lever(obs: Observation) -> float:
    """The lever arm ``|M| / |F|`` of the frame of largest moment, m (clamped)."""
    k = int(np.argmax(np.abs(obs.loads[:, 2])))
    fx, fy, mz = obs.loads[k]
    force = math.hypot(fx, fy)
    length = obs.whisker.length
    lever = abs(mz) / force if force > 0 else 0.5 * length
    return min(max(lever, 1e-3 * length), 0.999 * length)
