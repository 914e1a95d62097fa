"""Quasi-static equilibrium of one whisker touching several disks at once.

The single-contact core (:mod:`tactile.mechanics.quasistatic`) traces one tangent contact
with closed forms. When the deformed whisker meets a second obstacle, or first touches an
obstacle with its tip, the problem is solved here instead: frame by frame, with each
contact carrying its own normal and friction force.

Formulation (nondimensional: ``EI = 1``, lengths in units of the whisker length, so the
tip is at ``s = 1``; forces in ``EI/L_w^2``, moments in ``EI/L_w``). The whisker is
clamped at the base pose ``(x_b, y_b, theta_b)``. Contact ``i`` at arc length ``s_i``
applies the force ``F_i`` (world frame) to the whisker. Between contacts the whisker
carries the resultant ``G(s) = sum_{s_i > s} F_i`` and obeys::

    x' = cos(theta),  y' = sin(theta),  theta' = kappa0(s) + m / EI(s),
    m' = G_x sin(theta) - G_y cos(theta),

with the bending moment ``m(0) = M`` unknown and ``m = 0`` at the outermost contact
(nothing loads the whisker beyond it, so it keeps its rest shape there). ``EI(s)`` and the
rest curvature ``kappa0(s)`` come from a :class:`tactile.mechanics.profile.Profile`
(uniform and straight by default: then ``m`` is the curvature). The base loads are
``F = G(0)`` (the force the whisker exerts on its base) and ``M`` (moment about the base
point, counter-clockwise positive), as in :class:`tactile.mechanics.contact.Loads`.

Contacts follow the conventions of :mod:`tactile.mechanics.reference`: a disk of centre
``c`` and radius ``R`` on side ``side`` of the whisker (``+1``: left, counter-clockwise
of the tangent ``t``; ``-1``: right) touches tangentially at ``r(s_i) = c - side R nu``
with ``nu = (-sin theta_i, cos theta_i)``. Its normal force is ``N = -side F . nu >= 0``,
its friction force ``T = F . t`` (positive toward the tip), and its slip coordinate
``xi = s_i - side R theta_i`` changes only while it slides. A **tip contact** rests the
tip ``s = 1`` on the disk: ``|r(1) - c| = R``, with ``N`` along the disk's outward normal
and ``T`` along the disk's counter-clockwise tangent; its slip coordinate is the disk
angle of the contact point.

Unknowns ``(M, [s_i,] F_ix, F_iy ...)``; equations per tangent contact: tangency
(2) and the friction law (1); per tip contact: ``|r(1) - c| = R`` and the friction law;
and ``m = 0`` at the outermost contact. The friction law is ``T = sigma mu N`` while
sliding (``sigma = +1`` when ``xi`` grows) or ``xi = xi_previous`` while sticking. Each
inter-contact segment is integrated by Gauss-Legendre collocation
(:mod:`tactile.mechanics.collocation`), or, where numba is installed, for a linear taper
with a constant or no rest curvature (``Profile.cone``) by the compiled fixed-step
log-radius integration of :mod:`tactile.mechanics.conical` (the sweeps' loads agree
with collocation's to 1e-11 of full scale, tested), a trial point and all its
finite-difference perturbations in one vectorised call, and the system is closed by
damped Newton. The shapes (:func:`shape_at`, dense output) stay with collocation.

:func:`advance` moves a state from one base pose (and disk positions) to the next: it
chooses the active set (a contact is removed when ``N < 0``, a tangent contact that
slides past the tip becomes a tip contact, a disk the whisker penetrates is added) and
each contact's friction mode (stick while ``|T| <= mu N``, else slide against the slip),
and sub-steps the motion when Newton fails. It returns a result with ``success``,
``status`` and ``message``; it never raises for non-convergence.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import NamedTuple, cast, overload

import numpy as np
from numpy.typing import NDArray

from tactile.errors import TactileInputError
from tactile.mechanics import conical
from tactile.mechanics.collocation import integrate
from tactile.mechanics.profile import Function, Profile

Array = NDArray[np.float64]
Pose = tuple[float, float, float]

__all__ = [
    "Disk", "Contact", "MultiState", "MultiResult", "advance", "free_state", "shape_at", "STATUS",
    "UNIFORM",
]  # fmt: skip

#: The uniform, straight whisker.
UNIFORM = Profile()

#: Newton tolerance on the residual (max norm, units of the whisker length / EI).
TOL = 1e-10
_FD = 1e-7
_MAX_NEWTON = 15
#: Largest Newton step, relative to ``1 + |u|`` per unknown.
_TRUST = 2.0
_MAX_SUBSTEPS = 64
_MAX_SWITCHES = 12
#: A tangent contact this close to the tip (L_w) whose branch ends has pulled off.
_PULL_OFF = 1e-3
#: Penetration depth (units of L_w) beyond which a disk counts as touched.
_GAP_TOL = 1e-9

STATUS = {
    0: "converged",
    1: "Newton did not converge even with the smallest sub-step",
    2: "no consistent active set / friction modes were found",
    3: "blocked: an obstacle reached the base",
}


class Disk(NamedTuple):
    """A round obstacle in the whisker problem's frame (nondimensional).

    Attributes
    ----------
    centre : tuple of float
        ``(x, y)``, units of ``L_w``.
    radius : float
        ``R >= 0``, units of ``L_w``.
    mu : float
        Coulomb friction coefficient, ``>= 0``.
    """

    centre: tuple[float, float]
    radius: float
    mu: float


@dataclass(frozen=True)
class Contact:
    """One active contact of a multi-contact state.

    Attributes
    ----------
    disk : int
        Index into the problem's disk list.
    kind : str
        ``"tangent"`` or ``"tip"``.
    side : int
        ``+1`` disk on the whisker's left, ``-1`` right (tangent contacts).
    mode : str
        ``"slide+"``, ``"slide-"`` (``T = +-mu N``) or ``"stick"``.
    arc_length : float
        ``s_i``, units of ``L_w`` (``1`` for a tip contact).
    force : tuple of float
        ``F_i`` on the whisker, world frame, ``EI/L_w^2``.
    normal_force, friction_force : float
        ``N_i`` and ``T_i``, ``EI/L_w^2``.
    point : tuple of float
        Contact point, world frame, ``L_w``.
    slip : float
        Slip coordinate (``xi`` for tangent contacts, disk angle for tip contacts).
    """

    disk: int
    kind: str
    side: int
    mode: str
    arc_length: float
    force: tuple[float, float]
    normal_force: float = 0.0
    friction_force: float = 0.0
    point: tuple[float, float] = (math.nan, math.nan)
    slip: float = math.nan


@dataclass(frozen=True)
class MultiState:
    """An equilibrium of the whisker with any number of contacts.

    Attributes
    ----------
    base : tuple of float
        Base pose ``(x_b, y_b, theta_b)``: ``L_w``, ``L_w``, rad.
    base_moment : float
        ``M = m(0)``, the moment about the base point, ``EI_0/L_w``.
    contacts : tuple of Contact
        Active contacts, ordered by arc length.
    profile : Profile
        The whisker's stiffness and rest curvature.
    """

    base: tuple[float, float, float]
    base_moment: float
    contacts: tuple[Contact, ...]
    profile: Profile = UNIFORM

    @property
    def force(self) -> tuple[float, float]:
        """Force the whisker exerts on its base (sum of the contact forces), ``EI/L_w^2``."""
        return (
            float(sum(c.force[0] for c in self.contacts)),
            float(sum(c.force[1] for c in self.contacts)),
        )

    @property
    def moment(self) -> float:
        """Moment about the base point, counter-clockwise positive, ``EI/L_w``."""
        return self.base_moment

    def shape(self, n: int = 65) -> NDArray[np.float64]:
        """Points of the deformed whisker at ``n`` evenly spaced arc lengths, shape (n, 2)."""
        return shape_at(self, np.linspace(0.0, 1.0, n))[:, :2]


@dataclass(frozen=True)
class MultiResult:
    """Outcome of :func:`advance`.

    Attributes
    ----------
    success : bool
        The state meets :data:`TOL` with a consistent active set.
    status : int
        Key of :data:`STATUS`.
    message : str
        Why it failed, or ``"converged"``.
    state : MultiState
        The new state (the last good one if ``success`` is false).
    events : tuple of str
        What changed, e.g. ``"add 3"``, ``"release 1"``, ``"tip 2"``, ``"stick 0"``,
        ``"slip-off 0"`` (no equilibrium with that contact within 1/64 of the step: its
        quasi-static branch folded).
    nfev : int
        Whisker integrations (each of a whole batch).
    """

    success: bool
    status: int
    message: str
    state: MultiState
    events: tuple[str, ...] = ()
    nfev: int = 0


def free_state(base: tuple[float, float, float], profile: Profile | None = None) -> MultiState:
    """The unloaded whisker (its rest shape) at ``base``; uniform and straight by default."""
    profile = UNIFORM if profile is None else profile
    return MultiState(cast(Pose, tuple(float(b) for b in base)), 0.0, (), profile)


# ---------------------------------------------------------------------------------------
# integration over the segments between contacts (vectorised over a batch)
# ---------------------------------------------------------------------------------------


def _along(
    base: Sequence[float], moment: Array, arcs: Array, forces: Array, profile: Profile
) -> Array:
    """States at the contacts for a batch.

    Parameters
    ----------
    base : tuple of 3 float
        Base pose.
    moment : ndarray, shape (B,)
        Base moments.
    arcs : ndarray, shape (k, B)
        Contact arc lengths in the order of the contacts (ascending for the unperturbed
        member; a perturbed member may integrate a segment backwards, which keeps the
        residual smooth).
    forces : ndarray, shape (k, 2, B)
        Contact forces.

    Returns
    -------
    ndarray, shape (k, 4, B)
        ``(x, y, theta, m)`` at each contact.
    """
    k, b = arcs.shape
    y = np.empty((4, b))
    y[0], y[1], y[2], y[3] = base[0], base[1], base[2], moment
    g = forces.sum(axis=0)
    out = np.empty((k, 4, b))
    prev = np.zeros(b)
    cone = _stepped(profile)
    for i in range(k):
        if cone is not None:  # NaN past a full cone's tip, as collocation fails
            with np.errstate(all="ignore"):
                y = conical.integrate(y, prev, arcs[i], g, *cone)
        else:
            y = integrate(y, prev, arcs[i] - prev, g, profile)
        out[i] = y
        g = g - forces[i]
        prev = arcs[i]
    return out


def _stepped(profile: Profile) -> tuple[float, float | Function, Function | None] | None:
    """The arguments of :func:`tactile.mechanics.conical.integrate` when :func:`_along`
    integrates ``profile`` in its fixed log-radius steps: where they run compiled
    (:func:`tactile.mechanics.conical.compiles`; the numpy steps are slower than
    collocation on a Newton step's few states), and not for the uniform straight
    whisker (whatever its parameters say, it is solved as ``Profile()`` is)."""
    cone = profile.cone
    if cone is None or profile.uniform or not conical.compiles(cone[1], cone[2]):
        return None
    return cone


def shape_at(state: MultiState, s: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(x, y, theta, m)`` of a state at ascending arc lengths ``s`` in ``[0, 1]``.

    Returns
    -------
    ndarray, shape (n, 4)
        Positions (``L_w``), tangent angle (rad) and bending moment (``EI_0/L_w``).
    """
    s = np.asarray(s, dtype=float)
    out = np.empty((len(s), 4))
    profile = state.profile
    y = np.array([*state.base, state.base_moment], dtype=float)
    g = np.array(state.force, dtype=float)
    start = 0.0
    for c in (*state.contacts, None):
        end = 1.0 if c is None else c.arc_length
        last = c is None
        pick = (s >= start) & ((s <= end) if last else (s < end))
        span = end - start
        sigma = (s[pick] - start) / span if span > 0 else np.zeros(np.count_nonzero(pick))
        # The segment's end (sigma = 1) comes with the requested points: one integration.
        states = integrate(y[:, None], np.array([start]), np.array([span]), g[:, None],
                           profile, np.append(sigma, 1.0))[:, 0, :]  # fmt: skip
        out[pick] = states[:, :-1].T
        if c is None:  # the last segment
            break
        y = states[:, -1]
        g = g - np.asarray(c.force)
        if c is state.contacts[-1]:
            y[3] = 0.0  # exactly unloaded beyond the outermost contact (not ~TOL)
        start = end
    return out


# ---------------------------------------------------------------------------------------
# one active set with fixed friction modes: residual and Newton
# ---------------------------------------------------------------------------------------


def _sigma(mode: str) -> float:
    return {"slide+": 1.0, "slide-": -1.0}.get(mode, 0.0)


def _unpack(contacts: tuple[Contact, ...], u: Array) -> tuple[Array, Array, Array]:
    """Split unknowns ``u`` (n, B) into the base moment (B,), arcs (k, B), forces (k, 2, B)."""
    arcs, forces, j = [], [], 1
    for c in contacts:
        if c.kind == "tangent":
            arcs.append(u[j])
            j += 1
        else:
            arcs.append(np.ones_like(u[0]))
        forces.append(u[j : j + 2])
        j += 2
    return u[0], np.array(arcs), np.array(forces)


def _pack(state: MultiState) -> NDArray[np.float64]:
    """The unknowns of a state, inverse of :func:`_unpack`."""
    u = [state.base_moment]
    for c in state.contacts:
        if c.kind == "tangent":
            u.append(c.arc_length)
        u.extend(c.force)
    return np.array(u, dtype=float)


def _local(
    c: Contact, disk: Disk, arc: Array, y: Array, f: Array
) -> tuple[Array, Array, Array, list[Array]]:
    """Normal force, friction force, slip coordinate and geometric residuals of a contact.

    ``arc`` (B,), ``y`` (4, B) the whisker state at the contact and ``f`` (2, B) its force.
    """
    cx, cy = disk.centre
    if c.kind == "tangent":
        nu = np.stack([-np.sin(y[2]), np.cos(y[2])])
        normal = -c.side * (f[0] * nu[0] + f[1] * nu[1])
        friction = f[0] * np.cos(y[2]) + f[1] * np.sin(y[2])
        slip = arc - c.side * disk.radius * y[2]
        geo = [y[0] + c.side * disk.radius * nu[0] - cx, y[1] + c.side * disk.radius * nu[1] - cy]
        return normal, friction, slip, geo
    dx, dy = y[0] - cx, y[1] - cy
    dist = np.hypot(dx, dy)
    normal = (f[0] * dx + f[1] * dy) / dist
    friction = (f[1] * dx - f[0] * dy) / dist
    slip = np.arctan2(dy, dx)
    return normal, friction, slip, [dist - disk.radius]


def _residual(base: Sequence[float], contacts: tuple[Contact, ...], disks: dict[int, Disk],
              u: Array, profile: Profile) -> tuple[Array, Array]:  # fmt: skip
    """Residuals (n, B) of unknowns ``u`` (n, B) for a fixed active set and modes, and the
    states at the contacts (k, 4, B) (see :func:`_along`)."""
    moment, arcs, forces = _unpack(contacts, u)
    ys = _along(base, moment, arcs, forces, profile)
    rows = []
    for i, c in enumerate(contacts):
        disk = disks[c.disk]
        normal, friction, slip, geo = _local(c, disk, arcs[i], ys[i], forces[i])
        rows.extend(geo)
        if c.mode == "stick":
            delta = slip - c.slip
            if c.kind == "tip":  # the disk angle, as an arc length on the disk
                delta = disk.radius * (np.mod(delta + math.pi, 2 * math.pi) - math.pi)
            rows.append(delta)
        else:
            # Friction opposes the slip: along the whisker for a tangent contact (T > 0 as
            # xi grows), along the disk's counter-clockwise tangent for a tip contact.
            sign = 1.0 if c.kind == "tangent" else -1.0
            rows.append(friction - sign * _sigma(c.mode) * disk.mu * normal)
    last = int(np.argmax(arcs[:, 0]))
    rows.append(ys[last, 3])
    return np.array(rows), ys


def _linearise(base: Sequence[float], contacts: tuple[Contact, ...], disks: dict[int, Disk],
               u: Array, profile: Profile) -> tuple[Array, Array, Array]:  # fmt: skip
    """Residual (n,) at ``u`` (n,), its forward-difference Jacobian (n, n) and the states
    at the contacts (k, 4, 1), from one batched integration of ``u`` and its ``n``
    perturbations."""
    h = _FD * (1.0 + np.abs(u))
    batch = u[:, None] + np.concatenate([np.zeros((len(u), 1)), np.diag(h)], axis=1)
    rows, ys = _residual(base, contacts, disks, batch, profile)
    return rows[:, 0], (rows[:, 1:] - rows[:, :1]) / h, ys[:, :, :1]


def _newton(base: Sequence[float], contacts: tuple[Contact, ...], disks: dict[int, Disk],
            u0: Array, profile: Profile) -> tuple[Array, Array, bool, int]:  # fmt: skip
    """Damped Newton with a batched forward-difference Jacobian.

    Returns ``(u, ys, ok, nfev)``: the unknowns, the states at the contacts (k, 4, 1)
    there, whether the residual met :data:`TOL`, and the batches integrated.

    Each trial point is integrated together with its perturbations: an accepted trial
    (the usual case) brings its Jacobian along, so an iteration costs one batch.
    """
    u = np.array(u0, dtype=float)
    r, jac, ys = _linearise(base, contacts, disks, u, profile)
    nfev = 1
    for _ in range(_MAX_NEWTON):
        norm = np.max(np.abs(r))
        if not np.isfinite(norm):
            return u, ys, False, nfev
        if norm <= TOL:
            return u, ys, True, nfev
        try:
            du = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            return u, ys, False, nfev
        # A trust region keeps trial states where the elastica is cheap to integrate: a
        # wild step (huge forces) would need many collocation steps before backtracking
        # rejects it.
        step = min(1.0, _TRUST / max(np.max(np.abs(du) / (1.0 + np.abs(u))), 1e-300))
        for _ in range(6):  # backtrack on the max norm
            trial = u + step * du
            rt, jt, yt = _linearise(base, contacts, disks, trial, profile)
            nfev += 1
            if np.all(np.isfinite(rt)) and np.max(np.abs(rt)) < norm:
                break
            step *= 0.5
        else:
            return u, ys, False, nfev
        u, r, jac, ys = trial, rt, jt, yt
    return u, ys, bool(np.max(np.abs(r)) <= TOL), nfev


def _state(base: Pose, contacts: tuple[Contact, ...], disks: dict[int, Disk], u: Array,
           ys: Array, profile: Profile) -> MultiState:  # fmt: skip
    """The state of converged unknowns ``u`` (n,), with each contact's loads filled in
    from the states ``ys`` (k, 4, 1) at the contacts."""
    moment, arcs, forces = _unpack(contacts, u[:, None])
    out = []
    for i, c in enumerate(contacts):
        normal, friction, slip, _ = _local(c, disks[c.disk], arcs[i], ys[i], forces[i])
        out.append(replace(c, arc_length=float(arcs[i, 0]),
                           force=(float(forces[i, 0, 0]), float(forces[i, 1, 0])),
                           normal_force=float(normal[0]), friction_force=float(friction[0]),
                           point=(float(ys[i, 0, 0]), float(ys[i, 1, 0])),
                           slip=float(slip[0])))  # fmt: skip
    order = sorted(range(len(out)), key=lambda i: out[i].arc_length)
    return MultiState(base, float(moment[0]), tuple(out[i] for i in order), profile)


# ---------------------------------------------------------------------------------------
# active set and friction modes at one configuration; sub-stepped motion
# ---------------------------------------------------------------------------------------

#: Samples of the shape used to look for penetrated disks.
_SAMPLES = 257
#: A contact found deeper than this (``L_w``) makes :func:`advance` halve its sub-step, so
#: that contacts start close to their first touch.
_ONSET_DEPTH = 1e-5


def _wrapped(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _slip_change(c: Contact, previous: float) -> float:
    d = c.slip - previous
    return _wrapped(d) if c.kind == "tip" else d


def _deepest(state: MultiState, disks: dict[int, Disk]) -> tuple[float, int, float, Array] | None:
    """The most penetrated disk: ``(depth, disk, arc length, (x, y, theta))`` or None.

    The shape is sampled and each disk's distance taken to the polyline exactly (per
    segment), so a disk smaller than the sample spacing is not missed. Disks in tangent
    contact are not checked (a second touch of the same disk, a wrap, is outside this
    model); a disk in tip contact is checked away from the tip.
    """
    s = np.linspace(0.0, 1.0, _SAMPLES)
    samples = shape_at(state, s)
    a, d = samples[:-1, :2], np.diff(samples[:, :2], axis=0)
    # A chord of the sampled curve lies up to h^2 kappa / 8 = h dtheta / 8 inside it: a
    # tangent approach must not read as penetration.
    slack = _GAP_TOL + float(np.max(np.abs(np.diff(samples[:, 2])))) / (8.0 * (_SAMPLES - 1))
    lsq = np.einsum("ij,ij->i", d, d)
    touching = {c.disk: c.kind for c in state.contacts}
    best = None
    for j, disk in disks.items():
        if touching.get(j) == "tangent":
            continue
        rel = np.asarray(disk.centre) - a
        f = np.clip(np.einsum("ij,ij->i", rel, d) / np.where(lsq > 0, lsq, 1.0), 0.0, 1.0)
        off = rel - f[:, None] * d
        gap = np.sqrt(np.einsum("ij,ij->i", off, off)) - disk.radius
        if touching.get(j) == "tip":
            gap = gap[:-1]
        k = int(np.argmin(gap))
        if gap[k] < -slack and (best is None or -gap[k] > best[0]):
            point = samples[k, :3] + f[k] * (samples[k + 1, :3] - samples[k, :3])
            best = (float(-gap[k]), j, float(s[k] + f[k] * (s[k + 1] - s[k])), point)
    return best


def _new_contact(j: int, disk: Disk, s: float, point: Array, kind: str) -> Contact:
    """A contact with disk ``j`` where the whisker point ``(x, y, theta)`` at arc length
    ``s`` penetrates it.

    It starts sliding (``slide+``; no stick target is needed, which a penetrating guess
    could not give accurately). Its slip after the first solve becomes the reference
    for the next sub-step, where the friction check corrects the direction or sticks.
    """
    x, y, th = point
    if kind == "tip":
        slip = math.atan2(y - disk.centre[1], x - disk.centre[0])
        return Contact(j, "tip", 0, "slide+", 1.0, (0.0, 0.0), slip=slip)
    cross = math.cos(th) * (disk.centre[1] - y) - math.sin(th) * (disk.centre[0] - x)
    side = 1 if cross > 0 else -1
    return Contact(j, "tangent", side, "slide+", s, (0.0, 0.0), slip=s - side * disk.radius * th)


#: ``(state, events, nfev, onset depth)`` of a settled equilibrium.
_Settled = tuple[MultiState, tuple[str, ...], int, float]


def _settle(previous: MultiState, base: Pose, disks: dict[int, Disk]) -> _Settled | str:
    """Equilibrium at ``base``: ``(state, events, nfev, onset_depth)`` or a failure message.

    Starting from the previous state's contacts and modes, solve; then fix the first
    violation found (tangent contact past the tip -> tip contact; ``N < 0`` -> release;
    sticking beyond the friction cone -> slide; sliding against the slip -> stick; a
    penetrated disk -> new contact) and solve again. Where Newton fails right after a
    new contact, its other friction direction is tried, then the active set without
    each earlier contact (latest first).
    """
    target = {c.disk: c.slip for c in previous.contacts}
    contacts = list(previous.contacts)
    moment = previous.base_moment
    profile = previous.profile
    events: list[str] = []
    nfev, onset = 0, 0.0
    fresh: set[int] = set()  # new contacts: their first solution is their slip reference
    # Modes still to try, per contact, if Newton fails right after that contact changed
    # (most recent last): a friction direction guessed wrong has no equilibrium near.
    untried: dict[int, list[str]] = {}
    for _ in range(_MAX_SWITCHES):
        if contacts:
            guess = _pack(MultiState(base, moment, tuple(contacts)))
            u, ys, ok, n = _newton(base, tuple(contacts), disks, guess, profile)
            nfev += n
            retry = [j for j, modes in untried.items() if modes]
            if not ok and retry:
                i = next(k for k, c in enumerate(contacts) if c.disk == retry[-1])
                mode = untried[retry[-1]].pop(0)
                if mode.startswith("release"):
                    # The new contact may lift the whisker off another: the active set
                    # without it, the new contact sliding as it began.
                    k = int(mode.split()[1])
                    contacts = [c for c in _switch(contacts, i, "slide+") if c.disk != k]
                    events.append(mode)
                    continue
                contacts = _switch(contacts, i, mode)
                if events and events[-1] == f"stick {retry[-1]}":
                    events[-1] = f"slide {retry[-1]}"
                continue
            near_tip = [i for i, c in enumerate(contacts)
                        if c.kind == "tangent" and c.arc_length > 1.0 - _PULL_OFF]  # fmt: skip
            if not ok and near_tip:
                # The tangent branch ends where the contact reaches the tip (pull-off); the
                # tip rests on the disk from there.
                i = near_tip[-1]
                j = contacts[i].disk
                contacts[i] = Contact(j, "tip", 0, "slide+", 1.0, contacts[i].force)
                events.append(f"tip {j}")
                fresh.add(j)
                untried[j] = ["slide-"]
                continue
            if not ok:
                return f"Newton did not converge with contacts {[c.disk for c in contacts]}"
            state = _state(base, tuple(contacts), disks, u, ys, profile)
        else:
            state = free_state(base, profile)
        untried.clear()
        moment = state.base_moment
        target.update({c.disk: c.slip for c in state.contacts if c.disk in fresh})
        # Back to the targets: the next solve keeps sticking contacts where they stuck.
        contacts = [replace(c, slip=target[c.disk]) for c in state.contacts]
        change = _violation(state, contacts, disks, target)
        if change is None:
            hit = _deepest(state, disks)
            if hit is None:
                return state, tuple(events), nfev, onset
            depth, j, arc, point = hit
            own = next((i for i, c in enumerate(contacts) if c.disk == j), None)
            kind = "tip" if arc >= 1.0 and own is None else "tangent"
            new = _new_contact(j, disks[j], min(arc, 1.0 - 1e-9), point, kind)
            # Should Newton fail: the other friction direction, then (a new contact) the
            # active set without each earlier contact, the latest first.
            untried[j] = ["slide-"]
            if own is not None:  # the whisker lies along the disk: tip contact -> tangent
                contacts[own] = replace(new, force=contacts[own].force)
                events.append(f"wrap {j}")
            else:
                untried[j] += [f"release {c.disk}" for c in contacts[::-1]]
                contacts.append(new)
                events.append(f"add {j}")
            fresh.add(j)
            onset = max(onset, depth)
            continue
        if isinstance(change, str):
            return change
        before = {c.disk: c.mode for c in contacts}
        contacts, event = change
        events.append(event)
        word, j = event.split()[0], int(event.split()[1])
        if word == "tip":
            fresh.add(j)
            untried[j] = ["slide-"]
        elif word == "stick":
            untried[j] = ["slide-" if before[j] == "slide+" else "slide+"]
    return "no consistent active set and friction modes after repeated switches"


def _violation(
    state: MultiState, contacts: list[Contact], disks: dict[int, Disk], target: dict[int, float]
) -> tuple[list[Contact], str] | str | None:
    """The first complementarity or friction violation as ``(contacts, event)``.

    ``None`` if there is none; a message if the state is blocked.
    """
    for i, c in enumerate(contacts):
        if c.kind == "tangent" and state.contacts[i].arc_length > 1.0:
            new = Contact(c.disk, "tip", 0, "slide+", 1.0, c.force)
            return [*contacts[:i], new, *contacts[i + 1 :]], f"tip {c.disk}"
        if c.kind == "tangent" and state.contacts[i].arc_length <= 0.0:
            return f"blocked: obstacle {c.disk} reached the base"
    normals = [s.normal_force for s in state.contacts]
    if normals and min(normals) < -TOL:
        i = int(np.argmin(normals))
        return [*contacts[:i], *contacts[i + 1 :]], f"release {contacts[i].disk}"
    for i, s in enumerate(state.contacts):
        mu = disks[s.disk].mu
        sign = 1.0 if s.kind == "tangent" else -1.0
        if s.mode == "stick":
            if abs(s.friction_force) > mu * s.normal_force * (1.0 + 1e-9) + TOL:
                mode = "slide+" if sign * s.friction_force > 0 else "slide-"
                return _switch(contacts, i, mode), f"slide {s.disk}"
        elif mu > 0.0 and _sigma(s.mode) * _slip_change(s, target[s.disk]) < -TOL:
            return _switch(contacts, i, "stick"), f"stick {s.disk}"
    return None


def _switch(contacts: list[Contact], i: int, mode: str) -> list[Contact]:
    return [*contacts[:i], replace(contacts[i], mode=mode), *contacts[i + 1 :]]


def _slip_off(
    current: MultiState, pose: Pose, disks: dict[int, Disk]
) -> tuple[MultiState, tuple[str, ...], int] | None:
    """The state after a contact's equilibrium is lost within a finest sub-step.

    Without a quasi-static equilibrium near the last state (the branch folds, or no
    friction mode is consistent: a tip that can neither stick nor slide), the contact
    that lets go is the one whose removal settles (outermost tried first); the whisker
    snaps to that state, possibly onto the other side of the same disk. A tangent contact
    within :data:`_PULL_OFF` of the tip lets go by pulling off: it reached the tip and no
    tip contact holds there (the closed-form core's "no admissible tip contact after
    pull-off"), reported as ``tip`` then ``release``.
    ``(state, events, nfev)`` or None.
    """
    for c in current.contacts[::-1]:
        rest = replace(current, contacts=tuple(k for k in current.contacts if k is not c))
        out = _settle(rest, pose, disks)
        if isinstance(out, tuple):
            pulled = c.kind == "tangent" and c.arc_length > 1.0 - _PULL_OFF
            lost = (f"tip {c.disk}", f"release {c.disk}") if pulled else (f"slip-off {c.disk}",)
            return out[0], (*lost, *out[1]), out[2]
    return None


@overload
def _blend(a: tuple[float, float], b: tuple[float, float], lam: float) -> tuple[float, float]: ...
@overload
def _blend(a: Pose, b: Pose, lam: float) -> Pose: ...
def _blend(a: tuple[float, ...], b: tuple[float, ...], lam: float) -> tuple[float, ...]:
    return tuple(float(x + lam * (y - x)) for x, y in zip(a, b, strict=True))


def advance(
    state: MultiState,
    base: tuple[float, float, float],
    disks: dict[int, Disk],
    *,
    start_disks: dict[int, Disk] | None = None,
) -> MultiResult:
    """Move a multi-contact state to a new base pose and disk positions.

    The motion from ``(state.base, start_disks)`` to ``(base, disks)`` is linear in a
    parameter ``lambda``; it is taken in one step when possible and halved (down to
    ``1/64``) when Newton fails or when a new contact is found deeper than
    ``_ONSET_DEPTH``, so that friction history and onsets are followed. On a motion of
    zero length (an onset at the first frame) every step from the start is the same
    settle, which is solved once.

    Parameters
    ----------
    state : MultiState
        The previous equilibrium (its contacts' ``slip`` is the friction history).
    base : tuple of 3 float
        The new base pose ``(x_b, y_b, theta_b)``, ``L_w``, ``L_w``, rad.
    disks : dict of int to Disk
        Every disk in reach at the new pose, by obstacle id; must include the disks of
        ``state``'s contacts.
    start_disks : dict of int to Disk, optional
        The same disks at the previous pose (default: ``disks``, i.e. static).

    Returns
    -------
    MultiResult
        ``success`` false with the last good state when no equilibrium was found.
    """
    for c in state.contacts:
        if c.disk not in disks:
            raise TactileInputError(f"disks: no disk {c.disk} for an active contact")
    start_disks = disks if start_disks is None else start_disks
    still = tuple(state.base) == tuple(base) and all(
        start_disks.get(j, d).centre == d.centre for j, d in disks.items())  # fmt: skip
    lam, h, current = 0.0, 1.0, state
    events: list[str] = []
    nfev = 0
    first: _Settled | str | None = None  # the settle from the start of a still motion
    while lam < 1.0:
        step_to = 1.0 if lam + h >= 1.0 - 1e-12 else lam + h
        pose = _blend(state.base, base, step_to)
        here = {
            j: d._replace(centre=_blend(start_disks.get(j, d).centre, d.centre, step_to))
            for j, d in disks.items()
        }
        if still and lam == 0.0 and first is not None:
            out, spent = first, 0  # the same settle again: solved once
        else:
            out = _settle(current, pose, here)
            spent = out[2] if isinstance(out, tuple) else 0
            if still and lam == 0.0:
                first = out
        finest = h <= 1.0 / _MAX_SUBSTEPS
        if isinstance(out, tuple) and (out[3] <= _ONSET_DEPTH or finest):
            current, lam = out[0], step_to
            events.extend(out[1])
            nfev += spent
            h = min(2.0 * h, 1.0)
            continue
        nfev += spent
        if isinstance(out, str) and finest:
            lost = out.startswith(("Newton", "no consistent"))
            snap = _slip_off(current, pose, here) if lost else None
            if snap is not None:
                current, lam = snap[0], step_to
                events.extend(snap[1])
                nfev += snap[2]
                continue
            status = 3 if out.startswith("blocked") else 2 if out.startswith("no consistent") else 1
            return MultiResult(False, status, out, current, tuple(events), nfev)
        h *= 0.5
    return MultiResult(True, 0, STATUS[0], current, tuple(events), nfev)
