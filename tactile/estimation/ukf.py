"""The unscented Kalman filter of one obstacle: the only module that imports filterpy.

State: the obstacle's onset coordinates ``u = (log(L / l), onset, log m[, mu])``
relative to the track's anchor (:class:`tactile.estimation.onset.Anchor`), static: the
process model is the identity plus the process noise ``Q`` per frame
(:class:`UKFConfig`), which keeps the filter from freezing on model error. In these
coordinates the first frames' long valley in ``(x, y, R)`` is straight (its direction
is ``log m``), so the filter's Gaussian stays a good description of the posterior; in
``(x, y, log R)`` the valley is curved, and sigma points spread along it land far from
it, which makes the filter nearly deaf to the frames that would narrow it. ``log``
keeps ``L`` and ``R = m L`` positive.

Measurements are the loads whitened by the sensor noise, ``z = (fx, fy, m) / sigma``,
so ``R = I``; the prediction ``h(u)`` is the lookup measurement model
(:class:`tactile.estimation.model.LookupModel`) of the frame. The filter takes contact
frames in batches (:meth:`ObstacleFilter.update`): one predict (``Q`` times the frames)
and one update with the batch's stacked measurements, every sigma point of every frame
predicted in one call of the lookup. For a static state this is the sequential filter
linearised once per batch; it divides filterpy's fixed cost per step among the batch's
frames (BENCHMARKS.md, "Estimator", has the time per frame).

Numerical care, each tested:

* Sigma points with non-negative weights (the spherical simplex's ``n + 1``, equal
  weights, by default; or Julier's ``2n + 1`` with ``kappa >= 0``): the joint sample
  covariance of state and measurement is then positive semi-definite, so the update
  ``P - K S K^T`` (a Schur complement, ``R = I`` positive definite) stays positive
  definite in exact arithmetic.
* The matrix square root symmetrises ``P`` and falls back from Cholesky to a clamped
  eigen-decomposition, so rounding can never stop the filter.
* Every frame is gated before it updates: the Mahalanobis distance of its own
  innovation, ``y^T S^{-1} y``, above :attr:`UKFConfig.gate` marks an outlier, which is
  not used. A frame the model cannot predict for every sigma point (past slip-off, say)
  is skipped.
* filterpy 2.0's ``predict`` regenerates the sigma points from ``P + Q``, and ``update``
  uses those: the configuration is frozen, and no filterpy attribute is changed after
  the filter is built (each update passes its own ``hx``, ``R`` and process noise).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tactile.errors import TactileInputError, check_nonnegative, check_positive
from tactile.estimation.model import LookupModel, Motion
from tactile.estimation.onset import Anchor
from tactile.estimation.signals import Noise
from tactile.whisker import Whisker

__all__ = ["UKFConfig", "ObstacleFilter", "spd_sqrt", "load_filterpy", "STEP_STATUS"]

Array = NDArray[np.float64]

#: What :meth:`ObstacleFilter.update` did with a frame.
STEP_STATUS = ("updated", "gated", "unavailable")

#: The whitened measurement noise of one frame.
_EYE3 = np.eye(3)


@dataclass(frozen=True)
class UKFConfig:
    """Settings of the obstacle filter.

    Parameters
    ----------
    process_noise : tuple of float
        Standard deviation per frame of the random walk of ``(log L, onset, log m, mu)``
        (the onset in rad, or in units of ``l`` for translation; the last used only when
        ``mu`` is fitted).
    gate : float
        Mahalanobis distance squared beyond which a frame is an outlier (default: the
        chi-square 99.99% point for 3 degrees of freedom).
    kappa : float
        Julier's sigma-point spread, ``>= 0`` (non-negative weights).
    sigma_points : {"julier", "simplex"}
        Julier's ``2n + 1`` symmetric points, or the ``n + 1`` of the spherical simplex
        (Julier 2003; equal positive weights, the same mean and covariance, fewer model
        evaluations, less of the higher moments).
    batch : int
        Contact frames per filter update (``>= 1``): 1 updates on every frame; more
        share filterpy's fixed cost per step, a batch's frames being linearised at the
        same prior. The filter's state lags by at most ``batch - 1`` frames, but the
        estimator's :meth:`estimates` includes the frames still waiting, so what it
        reports does not lag. BENCHMARKS.md ("batches of 16") measures the default,
        16, against 8.
    init_frames : int
        Contact frames of an episode first inverted by least squares to start a track
        (with a weak prior on ``m = R/L``, :func:`tactile.estimation.fit.fit_episode`);
        the inversion is repeated on twice as many frames until ``log m`` is known
        within ``init_log_m_sd`` and the residuals look like noise. Until then the
        belief (:meth:`tactile.estimation.methods.UKFEstimator.estimates`) is that
        inversion of the frames so far, made when asked. The default is 40: an
        evaluation of the model costs about as much on 40 frames as on 20, so the
        inversion costs the same, and the 20 frames between cost no filter update and
        none of the several steps of a first update from the start's wide spread; the
        errors are those of 20 (BENCHMARKS.md, "40 frames before a track starts").
    init_log_m_sd : float
        Largest standard deviation of ``log m`` a track starts with (the default, 1,
        is the prior's: any good fit starts it; the relinearisation at the episode's end
        makes the final estimate independent of it, a smaller value delays the online
        belief and costs more inversions).
    init_max_chi2 : float
        Largest mean squared whitened residual per channel of that inversion (a fit
        stuck in a wrong minimum is not a start).
    prior_sd : float
        Standard deviation of that prior on ``log m`` (about ``log 0.1``).
    init_evaluations : int
        Most iterations of that inversion.
    init_tol : float
        The relative tolerance of that inversion, of the relinearisation at an
        episode's end (:func:`tactile.estimation.fit.refine`) and of the exact model's
        fit of a path episode (a robot driving while it whisks): the filter refines the
        start, and an episode that ends before its track starts keeps it as its
        estimate. At the default, 1e-6, the relinearisation stops when its Gauss-Newton
        step promises less than 1e-6 of the cost, a step of a few hundredths of the
        posterior's standard deviation over a few hundred frames; BENCHMARKS.md ("two
        UKF defaults") has the errors and times of 1e-6 and 1e-8.
    prior_inflation : float
        Factor on the covariance of that inversion when it becomes the filter's prior.
    progressive : float
        One less than the largest factor by which one step of a measurement update may
        shrink the spread of the prediction (``> 0``;
        :meth:`ObstacleFilter._progressive`): an update
        that says more takes several steps, relinearised in between. The default, 8
        (a factor of 9), takes fewer steps than 3 with the same errors: 100 against 129
        for the tapered family's 85 updates at 1% noise (BENCHMARKS.md, "two UKF
        defaults").
    max_steps : int
        Most steps of one measurement update.
    polish : bool
        Newton-polish the lookup (:class:`tactile.estimation.model.LookupModel`).
    """

    process_noise: tuple[float, float, float, float] = (1e-6, 1e-6, 1e-5, 1e-5)
    gate: float = 21.1
    kappa: float = 1.0
    sigma_points: str = "simplex"
    batch: int = 16
    init_frames: int = 40
    init_evaluations: int = 50
    init_tol: float = 1e-6
    init_log_m_sd: float = 1.0
    init_max_chi2: float = 4.0
    prior_sd: float = 1.0
    prior_inflation: float = 1.0
    progressive: float = 8.0
    max_steps: int = 8
    polish: bool = False

    def __post_init__(self) -> None:
        if len(self.process_noise) != 4:
            raise TactileInputError(
                f"process_noise: must have 4 entries, got {self.process_noise!r}"
            )
        for v in self.process_noise:
            check_nonnegative("process_noise", v)
        check_positive("gate", self.gate)
        check_nonnegative("kappa", self.kappa)
        if self.sigma_points not in ("julier", "simplex"):
            raise TactileInputError(
                f"sigma_points: must be 'julier' or 'simplex', got {self.sigma_points!r}"
            )
        check_positive("prior_inflation", self.prior_inflation)
        check_positive("prior_sd", self.prior_sd)
        check_positive("init_log_m_sd", self.init_log_m_sd)
        check_positive("init_max_chi2", self.init_max_chi2)
        check_positive("progressive", self.progressive)
        check_positive("init_tol", self.init_tol)
        for name, least in (("init_frames", 3), ("batch", 1), ("init_evaluations", 1),
                            ("max_steps", 1)):  # fmt: skip
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= least):
                raise TactileInputError(f"{name}: must be an integer >= {least}, got {v!r}")


def spd_sqrt(P: Array) -> Array:
    """Upper square root ``U`` (``U^T U = P``) of a covariance, robust to rounding.

    Symmetrises ``P`` and tries Cholesky; if that fails (``P`` lost definiteness to
    rounding), uses the eigen-decomposition with eigenvalues clamped to
    ``1e-15 * max eigenvalue``.

    Parameters
    ----------
    P : ndarray, shape (n, n)

    Returns
    -------
    ndarray, shape (n, n)
    """
    S = 0.5 * (P + P.T)
    try:
        return np.linalg.cholesky(S).T  # type: ignore[return-value]
    except np.linalg.LinAlgError:
        w, V = np.linalg.eigh(S)
        w = np.maximum(w, 1e-15 * max(float(w.max()), 1e-300))
        root: Array = np.sqrt(w)[:, None] * V.T
        return root


class ObstacleFilter:
    """The UKF of one obstacle track (module docstring).

    Parameters
    ----------
    config : UKFConfig
        Frozen settings.
    u : ndarray, shape (3,) or (4,)
        Initial state, onset coordinates (4 entries when ``mu`` is fitted).
    covariance : ndarray, shape (n, n)
        Initial covariance of ``u``, symmetric positive definite.
    anchor : Anchor
        What the onset coordinates are measured from.
    mu : float or None
        Known friction, or ``None`` when it is part of the state.
    model : LookupModel
        Measurement model.
    noise : Noise
        Sensor noise (whitening).
    """

    def __init__(self, config: UKFConfig, u: Array, covariance: Array, *, anchor: Anchor,
                 mu: float | None, model: LookupModel, noise: Noise) -> None:  # fmt: skip
        n = 4 if mu is None else 3
        u = np.asarray(u, dtype=float)
        P = np.asarray(covariance, dtype=float)
        if u.shape != (n,) or P.shape != (n, n):
            raise TactileInputError(
                f"u: must have shape ({n},) with a ({n}, {n}) covariance, got "
                f"{u.shape} and {P.shape}"
            )
        try:
            np.linalg.cholesky(0.5 * (P + P.T))
        except np.linalg.LinAlgError:
            raise TactileInputError(
                f"covariance: must be symmetric positive definite, got eigenvalues "
                f"{np.linalg.eigvalsh(0.5 * (P + P.T))}"
            ) from None
        self._setup(config, u, P, anchor, mu, model, noise)

    def _setup(self, config: UKFConfig, u: Array, P: Array, anchor: Anchor, mu: float | None,
               model: LookupModel, noise: Noise) -> None:  # fmt: skip
        from filterpy.kalman import JulierSigmaPoints, UnscentedKalmanFilter

        n = len(u)
        self.config, self.anchor, self.mu = config, anchor, mu
        self._model, self._noise, self._inv_sigma = model, noise, 1.0 / noise.array
        if config.sigma_points == "simplex":
            points = _simplex_points()(n, sqrt_method=spd_sqrt)
        else:
            points = JulierSigmaPoints(n, kappa=config.kappa, sqrt_method=spd_sqrt)
        kf = UnscentedKalmanFilter(dim_x=n, dim_z=3, dt=1.0, hx=_unset, fx=_static,
                                   points=points)  # fmt: skip
        kf.x = u.copy()
        kf.P = P.copy()
        kf.Q = np.diag(np.square(config.process_noise[:n]))
        kf.R = np.eye(3)
        self._kf = kf
        self.counts = dict.fromkeys(STEP_STATUS, 0)

    def copy(self) -> ObstacleFilter:
        """A new filter in the same state (its own filterpy object and counts)."""
        out = ObstacleFilter.__new__(ObstacleFilter)
        out._setup(self.config, self._kf.x, self._kf.P, self.anchor, self.mu, self._model,
                   self._noise)  # fmt: skip
        out.counts = dict(self.counts)
        return out

    @property
    def u(self) -> Array:
        """Current state, shape (n,)."""
        x: Array = self._kf.x.copy()
        return x

    @property
    def covariance(self) -> Array:
        """Current state covariance (symmetrised copy), shape (n, n)."""
        P = self._kf.P
        symmetric: Array = 0.5 * (P + P.T)
        return symmetric

    def world(self) -> tuple[Array, float, float | None, Array]:
        """The estimate in SI: centre (2,), radius, ``mu`` (``None`` if known) and the
        covariance of ``(x, y, R[, mu])`` (first order).

        The state's ``mu`` may stray below 0, where the measurement model reads it as 0
        (frictionless); the estimate is the friction the model uses, ``max(mu, 0)``.
        """
        u = self._kf.x
        centre, radius = self.anchor.to_world(u)
        mu = (float(u[3]) if u[3] > 0 else 0.0) if self.mu is None else None
        return centre[0], float(radius[0]), mu, self.anchor.covariance_to_world(u, self.covariance)

    def _predict(self, frames: float) -> Array:
        """Predict over ``frames`` frames (``Q`` times as much noise; 0: none, which only
        regenerates the sigma points from the current ``P``); the sigma points."""
        from filterpy.kalman import unscented_transform

        def with_noise(
            sigmas: Array, Wm: Array, Wc: Array, Q: Array, *args: Any
        ) -> tuple[Array, Array]:
            mean_cov: tuple[Array, Array] = unscented_transform(sigmas, Wm, Wc, Q * frames, *args)
            return mean_cov

        self._kf.predict(UT=with_noise)
        sigmas: Array = self._kf.sigmas_f
        return sigmas

    def _update(self, z: Array, h: Array, R: Array) -> None:
        """filterpy's update with the sigma points' predictions ``h`` (rows)."""
        rows = {s.tobytes(): row for s, row in zip(self._kf.sigmas_f, h, strict=True)}
        self._kf.update(z, R=R, hx=lambda s: rows[s.tobytes()])

    def _progressive(self, z: Array, h: Array, R: Array, predict_h: Callable[[Array], Array],
                     identity: bool = False) -> None:  # fmt: skip
        """The measurement update in steps, each with a share ``w_i`` of the information
        (``R / w_i``, the shares summing to 1), new sigma points between them.

        ``h`` is the prediction at the current sigma points; ``predict_h(sigmas)`` gives
        it at new ones (``identity``: ``R`` is the identity). With ``lam`` the spread of
        the prediction in units of the noise, ``trace(R^-1 (S - R))``, the shares grow
        geometrically so that each step shrinks the spread by at most ``1 + c``
        (``c`` = :attr:`UKFConfig.progressive`):
        ``1 + lam W_i = (1 + c)^i``, ``W_i`` the information taken so far. One step is
        the ordinary update; when the measurement says far more than the prior (the
        first frames after a start, or little noise), the later steps linearise about
        the narrowed posterior instead of the wide prior, as in Zanetti's recursive
        update filter ("Recursive update filtering for nonlinear estimation", IEEE Trans.
        Automat. Control 57(6), 2012). For a linear model the steps add up to the one
        Kalman update exactly.
        """
        kf, c = self._kf, self.config.progressive
        dev = h - kf.Wm @ h
        white = dev if identity else np.linalg.solve(np.linalg.cholesky(R), dev.T).T
        lam = max(float(kf.Wc @ np.einsum("si,si->s", white, white)), 0.0)
        steps = min(self.config.max_steps, max(1, math.ceil(math.log1p(lam) / math.log1p(c))))
        done = 0.0
        for i in range(steps):
            if i:
                h = predict_h(self._predict(0.0))
                if not np.all(np.isfinite(h)):
                    return  # the narrowed sigma points leave the model: the rest is unused
            share = 1.0 - done if i == steps - 1 else min(c * (1 + c) ** i / lam, 1.0 - done)
            self._update(z, h, R / share)
            done += share

    def _whitened(self, motion: Motion, whisker: Whisker, sigmas: Array, base: Array) -> Array:
        """Whitened predicted loads of every sigma point at every frame, (s, b, 3)."""
        s = len(sigmas)
        mu = np.clip(sigmas[:, 3], 0.0, None) if self.mu is None else np.full(s, self.mu)
        # The anchor's own motion needs no detour through the world frame.
        h = self.anchor.lookup_loads(self._model, motion, sigmas, mu, base, whisker)
        if h is None:
            centre, radius = self.anchor.to_world(sigmas)
            h = self._model.loads_batch(motion, centre, radius, mu, base, whisker)
        return h * self._inv_sigma

    def update(self, motion: Motion, whisker: Whisker, base: Array, loads: Array) -> list[str]:
        """Predict, then update with a batch of contact frames of one whisker.

        Parameters
        ----------
        motion : Motion
            The frames' episode motion (``rotation`` or ``translation``).
        whisker : Whisker
            Their whisker.
        base : ndarray, shape (b, 3)
            Base poses (m, m, rad).
        loads : ndarray, shape (b, 3)
            Measured ``(fx, fy, m)``: N, N, N·m.

        Returns
        -------
        list of str
            Per frame one of :data:`STEP_STATUS`: ``"updated"``, ``"gated"`` (an outlier
            by the Mahalanobis gate on its own innovation) or ``"unavailable"`` (the
            model cannot predict it for every sigma point).
        """
        base = np.asarray(base, dtype=float).reshape(-1, 3)
        b = len(base)
        sigmas = self._predict(b)
        s = len(sigmas)
        h = self._whitened(motion, whisker, sigmas, base)
        z = np.asarray(loads, dtype=float).reshape(b, 3) * self._inv_sigma
        kf = self._kf
        available: NDArray[np.bool_] = np.isfinite(h).all(axis=(0, 2))  # type: ignore[assignment]
        hz = h if available.all() else np.where(available[None, :, None], h, 0.0)
        zp = np.einsum("s,sbi->bi", kf.Wm, hz)
        dev = hz - zp
        S = np.einsum("s,sbi,sbj->bij", kf.Wc, dev, dev) + _EYE3
        y = z - zp
        d2 = np.einsum("bi,bi->b", y, np.linalg.solve(S, y[:, :, None])[:, :, 0])
        good = available & (d2 <= self.config.gate)
        if good.any():
            g = int(good.sum())

            def predict_h(sig: Array) -> Array:
                return self._whitened(motion, whisker, sig, base[good]).reshape(s, 3 * g)

            self._progressive(z[good].ravel(), h[:, good].reshape(s, 3 * g), np.eye(3 * g),
                              predict_h, identity=True)  # fmt: skip
        out = ["updated" if ok else "gated" if seen else "unavailable"
               for ok, seen in zip(good.tolist(), available.tolist(), strict=True)]  # fmt: skip
        for v in out:
            self.counts[v] += 1
        return out

    def step(self, motion: Motion, whisker: Whisker, base: Array, loads: Array) -> str:
        """:meth:`update` with one frame: ``base`` and ``loads`` of shape (3,)."""
        return self.update(motion, whisker, base, loads)[0]

    def fuse(self, anchor: Anchor, u: Array, covariance: Array, frames: int) -> bool:
        """Update with another estimate of the obstacle, a fit in its own onset
        coordinates (``u`` relative to ``anchor``, with its covariance), as a measurement
        of the state; ``Q`` grows over the ``frames`` it summarises. Gated like a frame.

        Returns
        -------
        bool
            Whether it updated the filter (``False``: gated or undefined).
        """
        n = len(self._kf.x)

        def predict_h(sig: Array) -> Array:
            c, r = self.anchor.to_world(sig)
            out = anchor.from_world(c, r)
            return out if self.mu is not None else np.concatenate([out, sig[:, 3:4]], axis=1)

        h = predict_h(self._predict(frames))
        z = np.asarray(u, dtype=float)[:n]
        R = np.asarray(covariance, dtype=float)[:n, :n]
        if not (np.all(np.isfinite(h)) and np.all(np.isfinite(R))):
            return False
        kf = self._kf
        zp = kf.Wm @ h
        dev = h - zp
        S = (kf.Wc[:, None] * dev).T @ dev + R
        y = z - zp
        try:
            d2 = float(y @ np.linalg.solve(S, y))
        except np.linalg.LinAlgError:
            return False
        if not d2 <= self.config.gate:
            return False
        self._progressive(z, h, R, predict_h)
        return True


def load_filterpy() -> None:
    """Import filterpy and build its sigma points' class ahead of the first update."""
    _simplex_points()


@functools.cache
def _simplex_points() -> type:
    """filterpy's spherical simplex points with the unit simplex built once.

    ``SimplexSigmaPoints.sigma_points`` builds the unit simplex anew on every call (a
    Python loop of array concatenations, most of a predict's time here); the points are
    ``x + I^T U`` for that constant ``I`` and ``U^T U = P``, the same numbers.
    """
    from filterpy.kalman import SimplexSigmaPoints

    class Simplex(SimplexSigmaPoints):  # type: ignore[misc]  # filterpy is untyped
        def __init__(self, n: int, sqrt_method: Callable[[Array], Array]) -> None:
            super().__init__(n, sqrt_method=sqrt_method)
            unit = SimplexSigmaPoints(n, sqrt_method=lambda P: P)
            self._unit = unit.sigma_points(np.zeros(n), np.eye(n))  # (n + 1, n)

        def sigma_points(self, x: Array, P: Array) -> Array:
            points: Array = np.asarray(x, dtype=float).reshape(1, -1) + self._unit @ self.sqrt(P)
            return points

    return Simplex


def _static(x: Array, dt: float) -> Array:
    """The process model: a post does not move."""
    return x


def _unset(x: Array) -> Array:
    """Placeholder ``hx``: every update passes its own frame's prediction."""
    raise NotImplementedError("ObstacleFilter.update supplies hx per batch")
