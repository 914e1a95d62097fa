"""The built-in estimators, each behind the protocol of :mod:`tactile.estimation.protocol`.

``ukf`` (:class:`UKFEstimator`)
    Lookup + unscented Kalman filter, online. The first ``init_frames`` contact frames of
    an episode are inverted by least squares on the lookup with a weak prior on
    ``m = R/L`` (:func:`tactile.estimation.fit.fit_episode`, repeated on twice as many
    frames until the fit is good); the result either joins an existing track
    (Mahalanobis gate on the centre, :func:`tactile.estimation.tracks.associate`), whose
    filter then takes the episode's frames, or starts a new track whose filter it
    initialises. Every further contact frame the lookup admits updates the track's
    filter (:class:`tactile.estimation.ukf.ObstacleFilter`, in onset coordinates, in
    batches of ``batch`` frames). When an episode ends its frames are relinearised: the
    track's state before it (or, when the episode before it was the last to feed the
    track, before that one) and all their frames give the posterior by Gauss-Newton
    (:func:`tactile.estimation.fit.refine`), which a single pass cannot reach where the
    model bends over the prior's spread; the filter restarts from it. An episode whose
    base follows a general path (driving while whisking) is fitted at its end with the
    exact model (the simulator) and fused into its track as one measurement of the
    state (:meth:`tactile.estimation.ukf.ObstacleFilter.fuse`), or starts one.
``lookup`` (:class:`LookupEstimator`)
    Lookup only, no filtering: per episode a least-squares fit of its frames (the exact
    model for a general path); episodes grouped into tracks by the same gate; per track
    one joint fit of all its frames.
``inverse`` (:class:`InverseEstimator`)
    Per-frame exact inversion (:func:`tactile.estimation.baselines.contact_points`) and a
    circle fitted to the contact normals, per track.
``classic`` (:class:`ClassicEstimator`)
    Solomon & Hartmann's radial distance at onset (:func:`tactile.estimation.baselines.
    classic_point`); position only, fused per track by inverse-covariance weighting.

The lookup applies while an episode's base motion is a monotonic rotation about the base
point or translation across the whisker (:func:`tactile.estimation.model.classify_motion`):
for whisking, the protraction into the post (the retraction that follows is not used).
Any other motion from its first frame on is a general path. The two baselines need no
model of the motion. Each estimate's ``model`` names what informed it:
``lookup-rotation``, ``lookup-translation``, ``exact``, ``+``-joined when several did.

Nothing is dropped silently and nothing raw is reported: every estimate is checked
(:meth:`tactile.estimation.protocol.ObstacleEstimate.checked`: a finite centre, a radius
``> 0``, ``mu >= 0``, a finite symmetric positive semi-definite covariance), and a track
that fails, or an episode of at least ``min_frames`` contact frames that gives no
estimate (too few usable frames, a failed fit), is reported as a track without a valid
estimate (``valid`` false) whose ``reason`` says why. Shorter episodes do not count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError, check_positive
from tactile.estimation.baselines import circle_from_normals, classic_point, world_normals
from tactile.estimation.fit import MU_MAX, PRIOR_M, FitResult, Observation, fit, fit_episode, refine
from tactile.estimation.lookup import RESOLUTIONS, scaled_spec
from tactile.estimation.model import LookupModel, Motion
from tactile.estimation.protocol import Factory, ObstacleEstimate, Setup
from tactile.estimation.signals import CONTACT_THRESHOLD, Frame, Segmenter
from tactile.estimation.tracks import (
    TRACK_GATE,
    EpisodeFeed,
    EpisodeFrames,
    Pose,
    associate,
    continues,
    lookup_observation,
    merge_overlapping,
    observation,
)
from tactile.estimation.ukf import ObstacleFilter, UKFConfig, load_filterpy

__all__ = [
    "MethodConfig",
    "UKFEstimator",
    "LookupEstimator",
    "InverseEstimator",
    "ClassicEstimator",
    "METHODS",
    "make",
    "factory",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class MethodConfig:
    """Settings shared by the built-in estimators (all keyword, all with defaults).

    Parameters
    ----------
    ukf : UKFConfig
        The filter's settings (``ukf`` method).
    polish : bool
        Newton-polish the lookup in the least-squares fits (``lookup``, and the ``ukf``
        initialisation): exact to rounding.
    threshold : float
        Contact detection threshold, noise standard deviations
        (:class:`tactile.estimation.signals.Segmenter`).
    max_gap : int
        Frames below the threshold tolerated inside an episode.
    min_frames : int
        Fewest usable frames an episode needs to count.
    gate : float
        Track gate on the centre's Mahalanobis distance squared.
    inverse_snr : float
        The inversion uses frames whose whitened load norm exceeds this (the contact
        point of a barely loaded whisker is ill-determined).
    classic_fraction : float
        The classic slope is fitted to the first frames whose moment is below this
        fraction of the episode's largest (the small-deflection regime; at least 3).
    table_resolution : float
        The lookup tables' resolution (``lookup`` and ``ukf``): every axis of each
        mode's grid has this many times the standard grid's intervals
        (:func:`tactile.estimation.lookup.scaled_spec`), within
        :data:`tactile.estimation.lookup.RESOLUTIONS`. The interpolation error falls as
        the fourth power of the spacing; a table not yet cached is built on first use
        (BENCHMARKS.md, "Estimator", has the build times), a tapered whisker's too (one
        per mode and taper, :meth:`tactile.estimation.lookup.TableSpec.tapered`).
    inverse_steps : int
        Runge-Kutta steps over the whisker's length of the ``inverse`` method's
        integration (:func:`tactile.estimation.baselines.contact_points`; ``>= 1``): its
        time per frame grows with them, its error as their fourth power falls.
    cache_dir : str or None
        Lookup table cache directory (default: the user cache, see
        :func:`tactile.estimation.lookup.cache_dir`).
    """

    ukf: UKFConfig = field(default_factory=UKFConfig)
    polish: bool = True
    threshold: float = CONTACT_THRESHOLD
    max_gap: int = 2
    min_frames: int = 5
    gate: float = TRACK_GATE
    inverse_snr: float = 20.0
    classic_fraction: float = 0.2
    table_resolution: float = 1.0
    inverse_steps: int = 1000
    cache_dir: str | None = None

    def __post_init__(self) -> None:
        check_positive("threshold", self.threshold)
        check_positive("gate", self.gate)
        check_positive("inverse_snr", self.inverse_snr)
        check_positive("classic_fraction", self.classic_fraction)
        lo, hi = RESOLUTIONS
        if not lo <= check_positive("table_resolution", self.table_resolution) <= hi:
            raise TactileInputError(
                f"table_resolution: must be in [{lo:g}, {hi:g}], got {self.table_resolution!r}"
            )
        for name, least in (("max_gap", 0), ("min_frames", 0), ("inverse_steps", 1)):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= least):
                raise TactileInputError(f"{name}: must be an integer >= {least}, got {v!r}")

    def lookup_model(self, polish: bool) -> LookupModel:
        """The lookup measurement model of these settings (tables of
        :attr:`table_resolution`, cached in :attr:`cache_dir`)."""
        specs = {mode: scaled_spec(mode, self.table_resolution)
                 for mode in ("rotation", "translation")}  # fmt: skip
        return LookupModel(polish=polish, directory=self.cache_dir, specs=specs,
                           resolution=self.table_resolution)  # fmt: skip


class _EpisodeMethod:
    """Shared plumbing: frames -> episodes (:class:`EpisodeFeed`)."""

    name = ""

    def __init__(self, setup: Setup, config: MethodConfig | None = None) -> None:
        self.setup = setup
        self.config = MethodConfig() if config is None else config
        seg = Segmenter(setup.noise, threshold=self.config.threshold, max_gap=self.config.max_gap)
        self._feed = EpisodeFeed(seg)

    def observe(self, frame: Frame) -> None:
        """Take one frame."""
        self._feed.push(frame)

    @property
    def setup_seconds(self) -> float:
        """Seconds spent so far loading or building lookup tables (one-time costs,
        :attr:`tactile.estimation.protocol.Estimates.setup_seconds`)."""
        model: LookupModel | None = getattr(self, "_model", None)
        return 0.0 if model is None else model.loading_seconds

    if TYPE_CHECKING:  # each method's own: what makes it an Estimator

        def estimates(self) -> list[ObstacleEstimate]: ...


def _check_table_mu(setup: Setup, method: str) -> None:
    """Refuse a known ``mu`` beyond the lookup tables' range (:data:`MU_MAX`)."""
    if setup.mu is not None and setup.mu > MU_MAX:
        raise TactileInputError(
            f"mu: the {method} method's tables cover 0 <= mu <= {MU_MAX:g}, got {setup.mu!r}"
        )


def _positive_definite(P: Array) -> bool:
    """Whether ``P`` is finite, symmetric positive definite (Cholesky succeeds)."""
    if not np.all(np.isfinite(P)):
        return False
    try:
        np.linalg.cholesky(0.5 * (P + P.T))
    except np.linalg.LinAlgError:
        return False
    return True


def _centre_cov(cov: Array) -> Array:
    return np.asarray(cov)[:2, :2]


def _group(items: list[tuple[Array, Array]], gate: float) -> list[list[int]]:
    """Greedy grouping of per-episode centres into tracks, fused in information form (an
    item whose covariance is not positive definite is a track of its own)."""
    tracks: list[tuple[Array, Array]] = []
    members: list[list[int]] = []
    for i, (c, P) in enumerate(items):
        usable = _positive_definite(np.asarray(P)) and bool(np.all(np.isfinite(c)))
        j = associate(c, P, tracks, gate) if usable else None
        if j is None:
            tracks.append((np.asarray(c), np.asarray(P)))
            members.append([i])
            continue
        members[j].append(i)
        fused = _fuse([tracks[j], (c, P)])
        if fused is not None:
            tracks[j] = fused
    return members


def _fuse(items: list[tuple[Array, Array]]) -> tuple[Array, Array] | None:
    """Inverse-covariance weighted mean of estimates and its covariance, or ``None``
    where a covariance is not positive definite or the information is singular."""
    if not all(_positive_definite(np.asarray(P)) for _, P in items):
        return None
    try:
        info = sum(np.linalg.inv(P) for _, P in items)
        vec = sum(np.linalg.solve(P, c) for c, P in items)
        cov = np.linalg.inv(info)
    except np.linalg.LinAlgError:
        return None
    return cov @ vec, cov


def _unfitted(ep: EpisodeFrames, why: str, model: str) -> ObstacleEstimate:
    """The track of an episode that gave no estimate (``why``), as
    :meth:`ObstacleEstimate.invalid`."""
    return ObstacleEstimate.invalid(
        f"episode of whisker {ep.whisker} at t = {ep.t[0]:.6g}-{ep.t[-1]:.6g} s: {why}",
        frames=len(ep.t), t_first=float(ep.t[0]), t_last=float(ep.t[-1]), model=model,
    )  # fmt: skip


def _few(ep: EpisodeFrames, usable: int, what: str, least: int, model: str) -> ObstacleEstimate:
    """The track of an episode of enough contact frames of which too few are usable."""
    return _unfitted(ep, f"{usable} of its {len(ep.t)} frames {what}, fewer than {least}", model)


def _estimate_from_fit(
    res: FitResult, observations: list[Observation], mu: float | None
) -> ObstacleEstimate:
    t = np.concatenate([o.t[o.lead :] for o in observations])
    return ObstacleEstimate(
        x=res.x, y=res.y, radius=res.radius, mu=res.mu if mu is None else None,
        covariance=res.covariance, frames=res.frames, t_first=float(t.min()),
        t_last=float(t.max()), model=res.model,
    ).checked()  # fmt: skip


class LookupEstimator(_EpisodeMethod):
    """Lookup only, no filtering (module docstring).

    Fits are kept per episode and frame count (and per group of them), so asking for the
    estimates again without new frames costs nothing.
    """

    name = "lookup"

    def __init__(self, setup: Setup, config: MethodConfig | None = None) -> None:
        _check_table_mu(setup, self.name)
        super().__init__(setup, config)
        self._model = self.config.lookup_model(self.config.polish)
        self._fits: dict[tuple[int, ...], FitResult | None] = {}

    def _observations(
        self,
    ) -> tuple[list[tuple[tuple[int, int], Observation, FitResult]], list[ObstacleEstimate]]:
        """The episodes' fits, and the tracks of the episodes whose fit failed."""
        out, failed = [], []
        least = self.config.min_frames
        for ep in self._feed.episodes:
            motion, obs = observation(ep, self.setup.whisker(ep.whisker))
            usable = 0 if obs is None else len(obs.t) - obs.lead
            if usable < least:
                if len(ep.t) >= least:
                    failed.append(_few(ep, usable, _ADMITTED, least, f"lookup-{motion.kind}"))
                continue
            obs = cast(Observation, obs)  # it has usable frames
            key = (id(ep), len(ep.t))
            if key not in self._fits:
                self._fits[key] = fit_episode(obs, self.setup.noise, self._model,
                                              mu=self.setup.mu)  # fmt: skip
            res = self._fits[key]
            if res is not None and res.success:
                out.append((key, obs, res))
            elif res is not None:
                failed.append(_unfitted(ep, _fit_failure(res), res.model))
        return out, failed

    def estimates(self) -> list[ObstacleEstimate]:
        """Per-track joint fits (see the module docstring), then the tracks of episodes
        whose fit failed (not valid, with the reason)."""
        items, failed = self._observations()
        groups = _group([(np.array([r.x, r.y]), _centre_cov(r.covariance))
                         for _, _, r in items], self.config.gate)  # fmt: skip
        out = []
        for g in groups:
            obs = [items[i][1] for i in g]
            key = tuple(k for i in g for k in items[i][0])
            res = items[g[0]][2] if len(g) == 1 else self._fits.get(key)
            if res is None:
                res = self._fits[key] = fit(obs, self.setup.noise, self._model,
                                            mu=self.setup.mu,
                                            guesses=[items[i][2] for i in g])  # fmt: skip
            est = _estimate_from_fit(res, obs, self.setup.mu)
            if not (est.valid or res.success):
                est = est.rejected(_fit_failure(res))  # the fit's own reason
            out.append(est)
        return out + failed


#: What the usable frames of a lookup or exact-model episode are.
_ADMITTED = "follow a base motion the model admits"


def _fit_failure(res: FitResult) -> str:
    """Why a fit gave no estimate, one line."""
    if not np.all(np.isfinite(res.covariance)):
        return f"the fit of its {res.frames} frames has no finite covariance"
    return f"the fit of its {res.frames} frames did not converge: {res.message}"


@dataclass
class _Track:
    """A UKF track: its filter, what fed it, and its frames waiting for a batch update.

    ``pending`` holds ``(motion, whisker id, base, loads, t, episode)`` of frames taken
    but not yet in the filter (fewer than a batch). ``history`` names the episode (its
    ``id``) behind each change of the filter, in order.

    Episodes feed the track in *groups*: a group begins when an episode joins (or
    starts) the track while no episode of the track is open, takes every episode that
    joins while one of its own is open (several whiskers on one post at once), and ends
    with its last episode; its frames are then relinearised together
    (:meth:`UKFEstimator._relinearise`). ``open`` holds the ids of the group's open
    episodes, ``group`` each ended one's id and the frames it gave the track (``None``:
    none), ``prior`` the track's state before the group began (``None`` for the group
    that started it) and ``joined`` the length of the history then. ``last`` is the
    latest relinearised group: its frames, the prior it was relinearised from, and the
    length of the history right after.
    """

    filt: ObstacleFilter
    frames: int
    t_first: float
    t_last: float
    models: set[str]
    pending: list[tuple[Motion, int, Pose, ArrayLike, float, int]] = field(default_factory=list)
    history: list[int] = field(default_factory=list)
    open: set[int] = field(default_factory=set)
    group: list[tuple[int, Observation | None]] = field(default_factory=list)
    prior: tuple[Array, Array] | None = None
    joined: int = 0
    last: tuple[list[Observation], tuple[Array, Array] | None, int] | None = None

    def copy(self) -> _Track:
        """A copy whose filter and bookkeeping change independently of this one's."""
        return replace(self, filt=self.filt.copy(), pending=list(self.pending),
                       models=set(self.models), history=list(self.history),
                       open=set(self.open), group=list(self.group))  # fmt: skip

    def join(self, episode: int, *, started: bool) -> None:
        """Count episode ``episode`` (an ``id``) in the track's group, beginning a group
        if none is open (``started``: the episode started the track)."""
        if not self.open:
            self.group = []
            self.prior = None if started else (self.filt.u, self.filt.covariance)
            self.joined = len(self.history)
        self.open.add(episode)

    def took(self, frames: int, t_first: float, t_last: float) -> None:
        """Count ``frames`` more frames of the track, from ``t_first`` to ``t_last`` (s)."""
        self.frames += frames
        self.t_first, self.t_last = min(self.t_first, t_first), max(self.t_last, t_last)

    def centre(self) -> tuple[Array, Array]:
        c, _, _, cov = self.filt.world()
        return c, cov[:2, :2]


@dataclass
class _Open:
    """The UKF's view of an episode: its motion, track and first and last admitted pose,
    and ``used``, how many of its lookup frames went to the track.
    """

    motion: Motion | None = None
    track: int | None = None
    last: Pose | None = None
    first: Array | None = None
    active: bool = True
    done: bool = False
    next_try: float = 0
    warm: FitResult | None = None
    used: int = 0


class UKFEstimator(_EpisodeMethod):
    """Lookup + UKF, online (module docstring).

    :meth:`estimates` has no side effects: frames waiting for a batch update, and an
    episode whose track has not started yet, enter a copy of the filters it reports from,
    so the results are the same whether or not (and how often) it is asked.
    """

    name = "ukf"

    def __init__(self, setup: Setup, config: MethodConfig | None = None) -> None:
        _check_table_mu(setup, self.name)
        super().__init__(setup, config)
        self._model = self.config.lookup_model(self.config.ukf.polish)
        # The filter's and the fits' libraries are imported with the estimator, not in
        # the first frame that needs them: their import is setup, not filtering.
        load_filterpy()
        import scipy.optimize  # noqa: F401
        self._tracks: list[_Track] = []
        self._state: dict[int, _Open] = {}
        self._exact: dict[tuple[int, int], FitResult] = {}
        self._failed: list[ObstacleEstimate] = []
        self._refits: dict[tuple[Any, ...], FitResult | None] = {}

    def observe(self, frame: Frame) -> None:
        """Take one frame: segment it, start or join a track, update the filter."""
        ep, ended = self._feed.push(frame)
        if ended is not None:
            self._finish(ended)
        if ep is None:
            return
        st = self._state.get(id(ep))
        if st is None:
            st = self._state[id(ep)] = _Open(next_try=self.config.ukf.init_frames)
        if st.done:
            return
        if st.track is None:
            if len(ep.t) >= st.next_try:
                self._start(ep, st, self._tracks, final=False, failed=self._failed)
            return
        whisker = self.setup.whisker(ep.whisker)
        base = frame.base
        if st.motion is None or st.first is None or st.last is None:
            raise RuntimeError("ukf: a started episode has no motion")  # not reachable
        if not (st.active and continues(st.motion, st.first, st.last, base, whisker.length)):
            st.active = False
            return
        tr = self._tracks[st.track]
        tr.pending.append((st.motion, ep.whisker, base, frame.loads, frame.t, id(ep)))
        st.last, st.used = base, st.used + 1
        if len(tr.pending) >= self.config.ukf.batch:
            self._flush(tr.filt, tr, self.config.ukf.batch)

    def _flush(self, filt: ObstacleFilter, tr: _Track, least: int = 1) -> None:
        """Update ``filt`` with ``tr``'s pending frames, in batches of the configured
        size while at least ``least`` frames wait. A batch is the oldest waiting frame
        and the next ones of its episode and motion, up to the size (the state is static,
        so frames of several whiskers at once need not alternate)."""
        size = self.config.ukf.batch
        while len(tr.pending) >= least and tr.pending:
            head = tr.pending[0]
            take = [k for k, f in enumerate(tr.pending)
                    if f[5] == head[5] and f[0] == head[0]][:size]  # fmt: skip
            chosen = set(take)
            batch = [tr.pending[k] for k in take]
            tr.pending = [f for k, f in enumerate(tr.pending) if k not in chosen]
            tr.history.append(head[5])
            status = filt.update(head[0], self.setup.whisker(head[1]),
                                 np.array([f[2] for f in batch]),
                                 np.array([f[3] for f in batch]))  # fmt: skip
            for f, st in zip(batch, status, strict=True):
                if st == "updated":
                    tr.took(1, f[4], f[4])

    def _finish(self, ep: EpisodeFrames) -> None:
        st = self._state.pop(id(ep), _Open())
        if st.track is None and not st.done:
            self._start(ep, st, self._tracks, final=True, failed=self._failed)
        if st.track is not None:
            self._relinearise(ep, st, self._tracks[st.track])

    def _relinearise(self, ep: EpisodeFrames, st: _Open, tr: _Track) -> None:
        """At an episode's end, the update of the track by its group's frames again,
        relinearised, once the group's last episode has ended (:class:`_Track`).

        The filter used each batch of the group linearised about its belief then; once
        the group is over its frames are one measurement, and the iterated update
        (Gauss-Newton from the filter's state: :func:`tactile.estimation.fit.refine`) of
        the track's state before the group with all of them is the posterior a single
        pass cannot reach where the model bends over the prior's spread (the radius of a
        first whisk, poorly known, seen again). Only when no episode outside the group fed
        the track meanwhile; the filter restarts from the result. The group's frames
        still waiting for a batch update go into the relinearisation only (it takes all
        of them, and its result replaces the filter's state); they update the filter
        when it does not apply or fails, and when an episode of the group is still open.
        """
        if any(f[5] != id(ep) for f in tr.pending):
            self._flush(tr.filt, tr)  # another episode's frames wait too: in order
        obs = None
        if st.used:
            _, obs = observation(ep, self.setup.whisker(ep.whisker))
            obs = None if obs is None or obs.exact else obs.head(st.used)
        tr.open.discard(id(ep))
        tr.group.append((id(ep), obs))
        if tr.open:
            self._flush(tr.filt, tr)
            return
        res, frames = self._refit(tr)
        if res is None:
            self._flush(tr.filt, tr)
            return
        if tr.pending:
            tr.took(len(tr.pending), tr.pending[0][4], tr.pending[-1][4])
            tr.pending = []
        counts = tr.filt.counts
        tr.filt = ObstacleFilter(self.config.ukf, res.u, res.u_covariance,
                                 anchor=tr.filt.anchor, mu=self.setup.mu, model=self._model,
                                 noise=self.setup.noise)  # fmt: skip
        tr.filt.counts = dict(counts)
        tr.history.append(id(ep))
        tr.last = (frames, tr.prior, len(tr.history))

    def _refit(self, tr: _Track) -> tuple[FitResult | None, list[Observation]]:
        """The relinearisation of the frames of ``tr``'s ended group and those frames, or
        ``None`` where it does not apply (no frames taken, an episode outside the group
        fed the track since it began) or failed; kept per group, frame counts and
        starting state (repeated :meth:`estimates` cost nothing)."""
        members = {i for i, _ in tr.group}
        frames = [o for _, o in tr.group if o is not None]
        if not frames or any(h not in members for h in tr.history[tr.joined :]):
            return None, []
        used, prior = frames, tr.prior
        if tr.last is not None and tr.prior is not None and tr.last[2] == tr.joined:
            # The group before was relinearised just before this one began: both
            # together from the prior before that one (the first whisk's poorly known
            # radius is then not summarised by a Gaussian before it is seen again).
            used, prior = [*tr.last[0], *frames], tr.last[1]
        key = (tuple((i, 0 if o is None else len(o.t)) for i, o in tr.group),
               tr.filt.u.tobytes(), tr.filt.covariance.tobytes())  # fmt: skip
        if key not in self._refits:
            cfg = self.config.ukf
            res = refine(used, self.setup.noise, self._model, anchor=tr.filt.anchor,
                         mu=self.setup.mu, prior=prior, prior_sd=cfg.prior_sd,
                         start=tr.filt.u, tol=cfg.init_tol)  # fmt: skip
            ok = res.success and _positive_definite(res.u_covariance)
            self._refits[key] = res if ok else None
        return self._refits[key], frames

    def _start(self, ep: EpisodeFrames, st: _Open, tracks: list[_Track], *,
               final: bool, failed: list[ObstacleEstimate]) -> None:  # fmt: skip
        """Invert the episode's frames so far; once ``log m`` is known well enough (or at
        the episode's end), join or create a track in ``tracks`` and queue the rest.

        Until then the next attempt waits for twice as many frames, so the inversions
        cost at most twice a single one over the whole episode. A general base path is
        fitted with the exact model once it has ended, and fused into its track. An
        episode with enough frames whose inversion at its end gives no estimate goes to
        ``failed`` as a track without a valid estimate, with the reason.
        """
        whisker = self.setup.whisker(ep.whisker)
        motion, obs = observation(ep, whisker)
        least = self.config.min_frames
        usable = 0 if obs is None else len(obs.t) - obs.lead
        if usable < least:
            if final and len(ep.t) >= least:
                failed.append(_few(ep, usable, _ADMITTED, least, f"lookup-{motion.kind}"))
            st.done = final
            st.next_try = 2 * len(ep.t)
            return
        obs = cast(Observation, obs)  # it has usable frames
        if obs.exact:
            if final:
                self._start_exact(ep, obs, st, tracks, failed)
            else:
                st.next_try = math.inf  # at the episode's end
            return
        cfg = self.config.ukf
        res = fit_episode(obs, self.setup.noise, self._model, mu=self.setup.mu,
                          prior_sd=cfg.prior_sd, max_nfev=cfg.init_evaluations,
                          guesses_m=(PRIOR_M,), warm=st.warm, tol=cfg.init_tol,
                          damped=True)  # fmt: skip
        # A start need not have converged (the first frames' valley is long and flat):
        # the filter refines it. It needs a finite covariance, ``log m`` known to within
        # init_log_m_sd unless the episode has ended, and residuals that look like noise
        # (a wrong local minimum does not).
        fits = res.cost <= cfg.init_max_chi2 * 1.5 * len(obs.t)  # cost is half the chi2
        finite = _positive_definite(res.u_covariance)
        st.warm = res if (finite and fits) else None  # the next attempt starts here
        if not (finite and (fits or final)):
            if final:
                n = len(obs.t)
                why = f"the inversion of its {n} frames has no positive definite covariance"
                failed.append(_unfitted(ep, why, res.model))
            st.done = final
            st.next_try = 2 * len(ep.t)
            return
        if not final and math.sqrt(res.u_covariance[2, 2]) > cfg.init_log_m_sd:
            if len(obs.t) < len(ep.t):  # the lookup's frames have ended: this is all
                final = True
            else:
                st.next_try = 2 * len(ep.t)
                return
        st.motion, st.first = motion, obs.base[0]
        j = associate(np.array([res.x, res.y]), _centre_cov(res.covariance),
                      [tr.centre() for tr in tracks], self.config.gate)  # fmt: skip
        if j is None:
            filt = ObstacleFilter(cfg, res.u, res.u_covariance * cfg.prior_inflation,
                                  anchor=res.anchor, mu=self.setup.mu, model=self._model,
                                  noise=self.setup.noise)  # fmt: skip
            tracks.append(_Track(filt, len(obs.t), float(obs.t[0]), float(obs.t[-1]),
                                 {res.model}))  # fmt: skip
            j, rest = len(tracks) - 1, range(len(obs.t), len(obs.t))
            tracks[j].join(id(ep), started=True)
        else:
            tracks[j].models.add(res.model)
            self._flush(tracks[j].filt, tracks[j])
            tracks[j].join(id(ep), started=False)
            rest = range(len(obs.t))
        st.track, st.last, st.used = j, obs.base[-1], len(obs.t)
        tr = tracks[j]
        tr.pending.extend((motion, ep.whisker, obs.base[k], obs.loads[k], float(obs.t[k]),
                           id(ep)) for k in rest)  # fmt: skip
        st.active = len(obs.t) == len(ep.t)
        self._flush(tr.filt, tr, self.config.ukf.batch)

    def _exact_fit(self, ep: EpisodeFrames, obs: Observation) -> FitResult:
        """The exact model's fit of a path episode (kept per episode and frame count)."""
        key = (id(ep), len(ep.t))
        if key not in self._exact:
            self._exact[key] = fit_episode(obs, self.setup.noise, self._model,
                                           mu=self.setup.mu, prior_sd=self.config.ukf.prior_sd,
                                           tol=self.config.ukf.init_tol)  # fmt: skip
        return self._exact[key]

    def _start_exact(self, ep: EpisodeFrames, obs: Observation, st: _Open,
                     tracks: list[_Track], failed: list[ObstacleEstimate]) -> None:  # fmt: skip
        """Fuse a path episode's exact fit into its track, or start a track from it (a
        failed fit goes to ``failed``)."""
        st.done = True
        res = self._exact_fit(ep, obs)
        if not (res.success and _positive_definite(res.u_covariance)):
            failed.append(_unfitted(ep, _fit_failure(res), res.model))
            return
        t = obs.t[obs.lead :]
        j = associate(np.array([res.x, res.y]), _centre_cov(res.covariance),
                      [tr.centre() for tr in tracks], self.config.gate)  # fmt: skip
        if j is not None:
            tr = tracks[j]
            self._flush(tr.filt, tr)
            tr.history.append(id(ep))
            if tr.filt.fuse(res.anchor, res.u, res.u_covariance, res.frames):
                tr.took(res.frames, t[0], t[-1])
                tr.models.add(res.model)
            return
        cfg = self.config.ukf
        filt = ObstacleFilter(cfg, res.u, res.u_covariance, anchor=res.anchor,
                              mu=self.setup.mu, model=self._model,
                              noise=self.setup.noise)  # fmt: skip
        tracks.append(_Track(filt, res.frames, float(t[0]), float(t[-1]), {res.model}))

    def estimates(self) -> list[ObstacleEstimate]:
        """Each track's filter state, in SI (no side effects: see the class docstring),
        then the tracks of episodes whose inversion gave no estimate (not valid, with the
        reason).

        Copies of the tracks take what would happen if every open episode ended now, in
        the order the episodes began: frames still waiting for a batch update enter the
        filter, an episode whose track has not started yet starts (or joins) one from all
        its frames so far, and each episode's frames are relinearised.
        """
        tracks = [tr.copy() for tr in self._tracks]
        failed = list(self._failed)
        for ep in self._feed.episodes:
            st = self._state.get(id(ep))
            if st is None or ep.closed:
                continue
            if st.track is None and not st.done:
                st = replace(st)
                self._start(ep, st, tracks, final=True, failed=failed)
            if st.track is not None:
                self._relinearise(ep, st, tracks[st.track])
        out = []
        for tr in tracks:
            self._flush(tr.filt, tr)
            c, r, mu, cov = tr.filt.world()
            out.append(ObstacleEstimate(
                x=float(c[0]), y=float(c[1]), radius=r, mu=mu, covariance=cov,
                frames=tr.frames, t_first=tr.t_first, t_last=tr.t_last,
                model="+".join(sorted(tr.models)),
            ).checked())  # fmt: skip
        return merge_overlapping(out) + failed

    @property
    def filters(self) -> tuple[ObstacleFilter, ...]:
        """The tracks' filters (read-only view, for inspection and tests)."""
        return tuple(tr.filt for tr in self._tracks)


class InverseEstimator(_EpisodeMethod):
    """Per-frame exact inversion and a circle fitted to the contact normals."""

    name = "inverse"

    def __init__(self, setup: Setup, config: MethodConfig | None = None) -> None:
        super().__init__(setup, config)
        #: Per episode, its frames inverted so far: ``(frames, points, normals, used)``
        #: (each frame inverts on its own, so a later call inverts only the new ones).
        self._inverted: dict[int, tuple[int, Array, Array, NDArray[np.bool_]]] = {}

    def _normals(self, ep: EpisodeFrames) -> tuple[Array, Array, NDArray[np.bool_]]:
        """The contact points, normals and which frames inverted, of ``ep`` (its new
        frames inverted, the rest remembered)."""
        done, pts, nrm, used = self._inverted.get(
            id(ep), (0, np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, dtype=bool)))
        _, base, loads = ep.arrays()
        if len(base) > done:
            p, n, u = world_normals(base[done:], loads[done:], self.setup.whisker(ep.whisker),
                                    snr=self.config.inverse_snr,
                                    inv_sigma=1.0 / self.setup.noise.array,
                                    steps=self.config.inverse_steps)  # fmt: skip
            pts, nrm = np.concatenate([pts, p]), np.concatenate([nrm, n])
            used = np.concatenate([used, np.asarray(u, dtype=bool)])
            self._inverted[id(ep)] = (len(base), pts, nrm, used)
        return pts, nrm, used

    def _episodes(self) -> tuple[list[tuple[Array, Array, Array]], list[ObstacleEstimate]]:
        """Each episode's contact points, normals and times, and the tracks of the
        episodes of at least ``min_frames`` frames too few of which invert."""
        least = max(self.config.min_frames, 2)
        out, failed = [], []
        for ep in self._feed.episodes:
            t, _, _ = ep.arrays()
            pts, nrm, used = self._normals(ep)
            if len(pts) >= least:
                out.append((pts, nrm, t[used]))
            elif len(ep.t) >= least:
                what = (f"are loaded enough (whitened load norm >= "
                        f"{self.config.inverse_snr:g}) and invert to a contact point")  # fmt: skip
                failed.append(_few(ep, len(pts), what, least, "inverse"))
        return out, failed

    def estimates(self) -> list[ObstacleEstimate]:
        """Per-track circle fits; a track whose circle has no positive radius is not
        valid, and says so (the radius and its standard deviation); then the tracks of
        episodes too few of whose frames invert."""
        eps, failed = self._episodes()
        fits = [circle_from_normals(p, n) for p, n, _ in eps]
        groups = _group([(s[:2], _centre_cov(c)) for s, c in fits], self.config.gate)
        out = []
        for g in groups:
            pts = np.concatenate([eps[i][0] for i in g])
            nrm = np.concatenate([eps[i][1] for i in g])
            t = np.concatenate([eps[i][2] for i in g])
            sol, cov = circle_from_normals(pts, nrm)
            est = ObstacleEstimate(
                x=float(sol[0]), y=float(sol[1]), radius=float(sol[2]), mu=None,
                covariance=cov, frames=len(t), t_first=float(t.min()), t_last=float(t.max()),
                model="inverse",
            )  # fmt: skip
            if math.isfinite(sol[2]) and not sol[2] > 0:
                var = float(cov[2, 2])
                sd = math.sqrt(var) if math.isfinite(var) and var >= 0 else math.inf
                est = est.rejected(
                    f"radius: must be > 0, got {1e3 * sol[2]:.3g} mm (standard deviation "
                    f"{1e3 * sd:.3g} mm) from the circle fitted to the contact normals of "
                    f"{len(t)} frames"
                )
            out.append(est.checked())
        return out + failed


class ClassicEstimator(_EpisodeMethod):
    """Solomon & Hartmann's radial distance at onset (position only; straight whiskers,
    uniform or tapered: a curved whisker is refused when the estimator is made)."""

    name = "classic"

    def __init__(self, setup: Setup, config: MethodConfig | None = None) -> None:
        for i, w in enumerate(setup.whiskers):
            if w.rest_curvature != 0.0:
                k = w.rest_curvature
                shown = f"samples {list(k)}" if isinstance(k, tuple) else f"{k:g}"
                raise TactileInputError(
                    f"whiskers[{i}].rest_curvature: the classic estimate models straight "
                    f"whiskers only, got {shown} 1/m"
                )
        super().__init__(setup, config)

    def _episodes(self) -> tuple[list[tuple[Array, Array, Array]], list[ObstacleEstimate]]:
        """Each episode's onset point (point, covariance, times), and the tracks of the
        episodes of at least ``min_frames`` frames without one."""
        out, failed = [], []
        for ep in self._feed.episodes:
            w = self.setup.whisker(ep.whisker)
            motion, obs = lookup_observation(ep, w)
            if obs is None or len(obs.t) < 3:
                least = max(self.config.min_frames, 3)
                if len(ep.t) >= least:
                    usable = 0 if obs is None else len(obs.t)
                    failed.append(_few(ep, usable, _ADMITTED, 3, "classic"))
                continue
            moment = np.abs(obs.loads[:, 2])
            small = moment <= self.config.classic_fraction * moment.max()
            n = max(3, int(np.argmin(small)) if not small.all() else len(small))
            got = classic_point(motion.kind, obs.base[:n], obs.loads[:n, 2], w)
            if got is not None and np.all(np.isfinite(got[0])) and np.all(np.isfinite(got[1])):
                out.append((got[0], got[1], obs.t[:n]))
            elif len(obs.t) >= self.config.min_frames:
                failed.append(_unfitted(ep, f"its first {n} frames' moment gives no contact "
                                            f"distance on the whisker", "classic"))  # fmt: skip
        return out, failed

    def estimates(self) -> list[ObstacleEstimate]:
        """Per-track fused points, then the tracks of episodes with no onset point (not
        valid, with the reason)."""
        eps, failed = self._episodes()
        groups = _group([(p, c) for p, c, _ in eps], self.config.gate)
        out = []
        for g in groups:
            fused = _fuse([(eps[i][0], eps[i][1]) for i in g])
            t = np.concatenate([eps[i][2] for i in g])
            if fused is None:
                out.append(ObstacleEstimate.invalid(
                    f"covariance: the onset points of {len(g)} episode(s) have no finite "
                    f"positive definite combined covariance", frames=len(t),
                    t_first=float(t.min()), t_last=float(t.max()), model="classic",
                ))  # fmt: skip
                continue
            c, P = fused
            out.append(ObstacleEstimate(
                x=float(c[0]), y=float(c[1]), radius=None, mu=None, covariance=P,
                frames=len(t), t_first=float(t.min()), t_last=float(t.max()), model="classic",
            ).checked())  # fmt: skip
        return out + failed


#: The built-in estimators by method name.
METHODS: dict[str, type[_EpisodeMethod]] = {
    "ukf": UKFEstimator,
    "lookup": LookupEstimator,
    "inverse": InverseEstimator,
    "classic": ClassicEstimator,
}


def make(method: str, setup: Setup, config: MethodConfig | None = None) -> Any:
    """A fresh built-in estimator by name (a :data:`tactile.estimation.protocol.Factory`)."""
    if method not in METHODS:
        raise TactileInputError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    return METHODS[method](setup, config)


def factory(method: str, config: MethodConfig | None = None) -> Factory:
    """The factory of a built-in method with a fixed config."""
    if method not in METHODS:
        raise TactileInputError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    return lambda setup: METHODS[method](setup, config)
