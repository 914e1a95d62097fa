"""Outside check: tactile's fast path against PyElastica, a Cosserat-rod code.

The paper verifies its model against ABAQUS (Sec. 2.2, Fig. 4). We have no FE model, so
the fast path is compared with `PyElastica <https://github.com/GazzolaLab/PyElastica>`_,
written by others for other purposes: a discretised Cosserat rod (bending, shear and
extension) in explicit dynamics, touching a rigid cylinder through PyElastica's own
:class:`elastica.RodCylinderContact` (penalty normal force, Coulomb friction regularised
by a slip-velocity damper). Nothing of tactile enters the simulation; tactile is only
asked for its loads at the same controls afterwards.

Setup, in tactile's nondimensional units (``EI = 1``, ``L = 1``, mass per length 1):

* a rod of length ``L_w = 1.5`` (the contact stays below ``s_c = 1.1`` up to the
  controls used) and radius 0.05 (``EA / EI = 1600``, so shear and extension change the
  loads by ``O(1e-3)``), ``n = 30`` elements, clamped by a driven constraint. The clamp of
  a Cosserat rod acts at the middle of its first element, so the rod starts half an
  element behind the base point and the base loads are taken about the true base point;
* the cylinder's radius plus the rod's radius equals ``m`` (the centrelines touch as in
  tactile), its centre at ``(1, m)``;
* the base is driven quasi-statically, ``d`` or ``theta_0`` rising at
  :data:`RATE` per unit time after a smooth start; the loads are read *while* the contact
  slides (PyElastica's friction is ``min(c |v_slip|, mu N)``, so it vanishes at rest and
  a hold would relax it away). A light uniform damper (:data:`DAMPING`) and a Laplace
  filter (order 3) remove the ripple of the polygonal contact;
* the base loads are the contact forces on the rod's nodes and their moment about the
  base point (what a base sensor would read at equilibrium).

The differences that remain are PyElastica's: first order in the element length (the
contact force is shared by an element's two nodes), plus a dynamic ripple of a few
percent from the finite drive rate. :data:`CASES` includes one pose at twice the
resolution to show the first.

PyElastica is an optional dependency (``pip install 'tactile[validate]'``): it is imported
only when a case is computed; without it the figure has no cases and its claim says so.
Numba compiles PyElastica's kernels on first use (about 35 s) and caches them; the cache
goes to ``NUMBA_CACHE_DIR`` if set, else to ``~/.cache/tactile/numba``.
"""

from __future__ import annotations

import functools
import importlib.util
import math
import time
from typing import Any, NamedTuple

import numpy as np

from tactile.mechanics.kernels import numba_cache
from tactile.reproduce import Claim, Figure

__all__ = ["AVAILABLE", "CASES", "FIGURES", "Pose", "compute_pose", "simulate"]

#: Whether PyElastica can be imported (checked without importing it).
AVAILABLE = importlib.util.find_spec("elastica") is not None
INSTALL = "pip install 'tactile[validate]'"

MODES = ("translation", "rotation")
RADII = (0.1, 0.5)
FRICTIONS = (0.0, 0.2)

#: Rod radius (units of ``L``); must stay below the smallest obstacle radius.
ROD_RADIUS = 0.05
#: Penalty stiffness of the contact per element (``EI / L^3``) and its damping ratio.
CONTACT_STIFFNESS = 1.0e4
CONTACT_DAMPING_RATIO = 0.7
#: Slip-velocity damper of the regularised friction, in units of (node mass / time step):
#: the explicit limit is 2.
FRICTION_DAMPER = 1.0
#: Drive rate (control per unit time, ``L`` or rad), duration of the smooth start, uniform
#: velocity damping (1/time) and order of the Laplace filter.
RATE = 0.05
START = 1.0
DAMPING = 1.0
FILTER_ORDER = 3
#: Time step as a fraction of (element length / axial wave speed).
CFL = 0.6
#: Record the loads every this many steps.
RECORD_EVERY = 5
#: Rod length ``L_w / L``: the contact stays below ``s_c = 1.1`` up to the controls used.
LENGTH = 1.5


class Pose(NamedTuple):
    """One PyElastica run: the base is driven up to the end of ``window``.

    Attributes
    ----------
    mode : {"translation", "rotation"}
        How the base moves.
    radius, mu : float
        The post's ``m = R / L`` and the Coulomb friction coefficient.
    elements : int
        Rod elements over :data:`LENGTH`.
    window : tuple of float
        Controls (``L`` or rad) on which the loads are compared; the drive stops at the
        upper end.
    """

    mode: str
    radius: float
    mu: float
    elements: int = 30
    window: tuple[float, float] = (0.25, 0.5)


#: The paper's obstacles and frictions in both modes, plus one pose at twice the resolution.
CASES = tuple(Pose(mode, m, mu) for mode in MODES for m in RADII for mu in FRICTIONS) + (
    Pose("rotation", 0.1, 0.2, elements=60),
)


# -- the PyElastica model -------------------------------------------------------------------


class _Program(NamedTuple):
    """Control ``lam(t)``: a quintic smooth start over ``start``, then constant ``rate``."""

    rate: float
    start: float

    def __call__(self, t: float) -> tuple[float, float]:
        if t >= self.start:
            return self.rate * (t - 0.5 * self.start), self.rate
        u = t / self.start
        # rate * smootherstep(u) and its integral
        return (
            self.rate * self.start * u**4 * (2.5 - 3.0 * u + u * u),
            self.rate * u**3 * (10.0 - 15.0 * u + 6.0 * u * u),
        )


@functools.lru_cache(maxsize=1)
def _elastica() -> Any:
    """Import PyElastica (pointing numba's cache at a persistent folder first)."""
    if not AVAILABLE:
        raise ModuleNotFoundError(f"PyElastica is not installed: {INSTALL}")
    numba_cache()
    import elastica

    return elastica


@functools.lru_cache(maxsize=1)
def _classes() -> Any:
    """The simulator, driven clamp and recorder, built on PyElastica's base classes."""
    ea: Any = _elastica()  # a module: its classes are bases below

    # PyElastica's classes are dynamic here (imported on demand).
    class Simulator(ea.BaseSystemCollection, ea.Constraints, ea.Contact, ea.Damping, ea.CallBacks):  # type: ignore[misc]
        pass

    class DrivenClamp(ea.ConstraintBase):  # type: ignore[misc]
        """Clamp node 0 and element 0 to the driven base pose.

        The base point is ``offset`` ahead of node 0 along the clamped tangent; it moves
        along ``+y`` (translation) or the clamp turns about it (rotation).
        """

        def __init__(self, *args: Any, mode: str, program: _Program, offset: float, **kw: Any):
            super().__init__(**kw)
            self.mode, self.program, self.offset = mode, program, offset
            self.directors = np.array(self.system.director_collection[..., 0])

        def _pose(self, time: float) -> tuple[float, float, float, float]:
            lam, rate = self.program(float(time))
            return (lam, rate, 0.0, 0.0) if self.mode == "translation" else (0.0, 0.0, lam, rate)

        def constrain_values(self, system: Any, time: float) -> None:
            y, _, th, _ = self._pose(time)
            c, s = math.cos(th), math.sin(th)
            system.position_collection[:, 0] = (-self.offset * c, y - self.offset * s, 0.0)
            turn = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # Rot(th)^T
            system.director_collection[..., 0] = self.directors @ turn

        def constrain_rates(self, system: Any, time: float) -> None:
            _, vy, th, w = self._pose(time)
            system.velocity_collection[:, 0] = (
                self.offset * math.sin(th) * w,
                vy - self.offset * math.cos(th) * w,
                0.0,
            )
            system.omega_collection[:, 0] = system.director_collection[:, 2, 0] * w

    class Recorder(ea.CallBackBaseClass):  # type: ignore[misc]
        """Contact force on the rod's nodes and its moment about the base point."""

        def __init__(self, offset: float, program: _Program, rows: list[Any]) -> None:
            super().__init__()
            self.offset, self.program, self.rows = offset, program, rows

        def make_callback(self, system: Any, time: float, current_step: int) -> None:
            if current_step % RECORD_EVERY:
                return
            f, x = system.external_forces, system.position_collection
            base = x[:, 0] + self.offset * system.director_collection[2, :, 0]
            moment = np.sum((x[0] - base[0]) * f[1] - (x[1] - base[1]) * f[0])
            force = f.sum(axis=1)
            self.rows.append((self.program(float(time))[0], force[0], force[1], moment))

    return Simulator, DrivenClamp, Recorder


def simulate(pose: Pose) -> dict[str, Any]:
    """Drive PyElastica's rod against the cylinder and record the base loads.

    Parameters
    ----------
    pose : Pose
        Mode, obstacle, friction, resolution and final control.

    Returns
    -------
    dict
        ``control`` (increasing), ``Fx``, ``Fy`` (contact force on the rod, ``EI/L^2``),
        ``M`` (its moment about the base point, ``EI/L``), ``steps``, ``dt`` and
        ``seconds`` (wall time of the time loop).

    Raises
    ------
    ModuleNotFoundError
        If PyElastica is not installed.
    """
    ea: Any = _elastica()  # a module: its classes are bases below
    Simulator, DrivenClamp, Recorder = _classes()
    n, r = pose.elements, ROD_RADIUS
    if not r < pose.radius:
        raise ValueError(f"radius: the obstacle (m = {pose.radius}) must be larger than the rod")
    offset = 0.5 * LENGTH / n  # half an element: the clamp's effective point
    youngs = 4.0 / (math.pi * r**4)  # EI = 1
    density = 1.0 / (math.pi * r * r)  # mass per length 1
    sim = Simulator()
    rod = ea.CosseratRod.straight_rod(
        n,
        np.array([-offset, 0.0, 0.0]),
        np.array([1.0, 0.0, 0.0]),
        np.array([0.0, 1.0, 0.0]),
        LENGTH + offset,
        r,
        density,
        youngs_modulus=youngs,
        shear_modulus=youngs / 3.0,
    )
    # A rigid cylinder along z; heavy enough not to move (its acceleration is ~1e-12).
    post = ea.Cylinder(
        np.array([1.0, pose.radius, -0.5]),
        np.array([0.0, 0.0, 1.0]),
        np.array([1.0, 0.0, 0.0]),
        1.0,
        pose.radius - r,
        1e12,
    )
    sim.append(rod)
    sim.append(post)
    program = _Program(RATE, START)
    sim.constrain(rod).using(
        DrivenClamp,
        constrained_position_idx=(0,),
        constrained_director_idx=(0,),
        mode=pose.mode,
        program=program,
        offset=offset,
    )
    ds = (LENGTH + offset) / n
    dt = CFL * ds / math.sqrt(youngs * math.pi * r * r)  # axial wave speed, mass/length 1
    node_mass = ds
    sim.detect_contact_between(rod, post).using(
        ea.RodCylinderContact,
        k=CONTACT_STIFFNESS,
        nu=2.0 * CONTACT_DAMPING_RATIO * math.sqrt(CONTACT_STIFFNESS * node_mass),
        velocity_damping_coefficient=FRICTION_DAMPER * node_mass / dt,
        friction_coefficient=pose.mu,
    )
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=DAMPING, time_step=dt)
    sim.dampen(rod).using(ea.LaplaceDissipationFilter, filter_order=FILTER_ORDER)
    rows: list[tuple[float, float, float, float]] = []
    sim.collect_diagnostics(rod).using(Recorder, offset=offset, program=program, rows=rows)
    sim.finalize()
    t_end = START + (pose.window[1] - 0.5 * RATE * START) / RATE + 2 * RECORD_EVERY * dt
    steps = int(math.ceil(t_end / dt))
    stepper = ea.PositionVerlet()
    t = 0.0
    tic = time.perf_counter()
    for _ in range(steps):
        t = stepper.step(sim, t, dt)
    seconds = time.perf_counter() - tic
    rec = np.array(rows)
    return {
        "control": rec[:, 0],
        "Fx": rec[:, 1],
        "Fy": rec[:, 2],
        "M": rec[:, 3],
        "steps": steps,
        "dt": dt,
        "seconds": seconds,
    }


# -- the comparison -------------------------------------------------------------------------


def compute_pose(pose: Pose) -> dict[str, Any]:
    """PyElastica's base loads against tactile's fast path at the same controls.

    Parameters
    ----------
    pose : Pose
        The run.

    Returns
    -------
    dict
        ``control`` (a grid up to the end of the window), ``pe_Fx, pe_Fy, pe_M``
        (PyElastica, interpolated in its record) and ``Fx, Fy, M`` (tactile); on the
        window: ``err_M`` and ``err_F`` (relative errors of ``M``
        and ``|F|``: ``mean`` and ``max`` of their absolute values, keys ``err_M_mean``
        ...) and ``err_Fx_mean`` (mean ``(Fx_pe - Fx) / |F|``); ``steps``, ``dt``,
        ``seconds`` (PyElastica's time loop) and ``total_seconds`` (including model
        building and tactile).
    """
    from tactile.mechanics.drive import MODES as DRIVES
    from tactile.mechanics.quasistatic import ContactProblem, sweep

    tic = time.perf_counter()
    run = simulate(pose)
    grid = np.linspace(0.1 * pose.window[1], pose.window[1], 37)
    res = sweep(ContactProblem(DRIVES[pose.mode](pose.radius), LENGTH, pose.mu), at=grid)
    tac = {k: np.array([getattr(p.loads, k) for p in res.points]) for k in ("Fx", "Fy", "M")}
    out: dict[str, Any] = {
        "mode": pose.mode,
        "radius": float(pose.radius),
        "mu": float(pose.mu),
        "elements": int(pose.elements),
        "control": grid[: len(res.points)],
        **tac,
        **{f"pe_{k}": np.interp(grid, run["control"], run[k]) for k in ("Fx", "Fy", "M")},
        "steps": run["steps"],
        "dt": run["dt"],
        "seconds": run["seconds"],
    }
    win = out["control"] >= pose.window[0] - 1e-12
    size = np.hypot(tac["Fx"], tac["Fy"])[win]
    err_m = out["pe_M"][win] / tac["M"][win] - 1.0
    err_f = np.hypot(out["pe_Fx"], out["pe_Fy"])[win] / size - 1.0
    out.update(
        err_M_mean=float(np.mean(np.abs(err_m))),
        err_M_max=float(np.max(np.abs(err_m))),
        err_F_mean=float(np.mean(np.abs(err_f))),
        err_F_max=float(np.max(np.abs(err_f))),
        err_Fx_mean=float(np.mean((out["pe_Fx"][win] - tac["Fx"][win]) / size)),
        window=(float(pose.window[0]), float(pose.window[1])),
        total_seconds=time.perf_counter() - tic,
    )
    return out


def _label(r: dict[str, Any]) -> str:
    return f"m={r['radius']:g}, mu={r['mu']:g}" + (
        f", n={r['elements']}" if r["elements"] != Pose._field_defaults["elements"] else ""
    )


def _tables(results: list[dict[str, Any]]) -> dict[str, Any]:
    if not results:
        return {}
    loads: dict[str, list[Any]] = {}
    for r in results:
        n = len(r["control"])
        for col, v in (
            ("mode", r["mode"]),
            ("m", r["radius"]),
            ("mu", r["mu"]),
            ("elements", r["elements"]),
        ):
            loads.setdefault(col, []).extend([v] * n)
        loads.setdefault("control", []).extend(r["control"].tolist())
        for k in ("Fx", "Fy", "M"):
            loads.setdefault(f"{k}_tactile", []).extend(r[k].tolist())
            loads.setdefault(f"{k}_pyelastica", []).extend(r[f"pe_{k}"].tolist())
    keys = (
        "err_M_mean",
        "err_M_max",
        "err_F_mean",
        "err_F_max",
        "err_Fx_mean",
        "steps",
        "dt",
        "seconds",
        "total_seconds",
    )
    summary: dict[str, list[Any]] = {"mode": [], "m": [], "mu": [], "elements": []}
    for r in results:
        for col, key in (("mode", "mode"), ("m", "radius"), ("mu", "mu"), ("elements", "elements")):
            summary[col].append(r[key])
        for k in keys:
            summary.setdefault(k, []).append(r[k])
    return {"pyelastica_loads": loads, "pyelastica_summary": summary}


def _plot(results: list[dict[str, Any]], figs: Any) -> None:
    if not results:
        return
    panels: list[dict[str, Any]] = []
    for key, mode in (
        ("M", "translation"),
        ("M", "rotation"),
        ("Fx", "translation"),
        ("Fx", "rotation"),
    ):
        series = []
        for k, r in enumerate(x for x in results if x["mode"] == mode):
            c = f"C{k}"
            series.append({"x": r["control"], "y": r[key], "color": c, "label": _label(r)})
            series.append({"x": r["control"], "y": r[f"pe_{key}"], "fmt": "o", "color": c})
        unit = "EI/L" if key == "M" else "EI/L^2"
        xlabel = "d / L" if mode == "translation" else "theta_0 (rad)"
        panels.append(
            {
                "series": series,
                "xlabel": xlabel,
                "ylabel": f"{key} ({unit})",
                "title": f"{key}, {mode}",
            }
        )
    figs.panel_plot(
        "pyelastica.png",
        panels,
        "tactile (lines) against PyElastica (dots): Cosserat rod, penalty contact, L_w/L = 1.5",
        ncols=2,
    )


_QUOTE = (
    "finite element simulation was conducted to verify the proposed model; the comparison "
    "shows good agreement (Fig. 4)"
)
#: Agreement read as: mean relative differences of ``M`` and ``|F|`` under 5% per pose.
TOLERANCE = 0.05


def _claims(results: list[dict[str, Any]]) -> list[Claim]:
    if not results:
        return [
            Claim(
                "2.2",
                _QUOTE,
                f"not run: PyElastica is not installed ({INSTALL})",
                None,
                "optional outside check (tactile.reproduce.validate)",
            )
        ]
    base = [r for r in results if r["elements"] == Pose._field_defaults["elements"]]
    fine = [r for r in results if r["elements"] != Pose._field_defaults["elements"]]
    em = max(r["err_M_mean"] for r in base)
    ef = max(r["err_F_mean"] for r in base)
    worst = max(max(r["err_M_max"], r["err_F_max"]) for r in base)
    friction = []
    for r in (x for x in base if x["mu"] > 0):
        dry = next(
            (x for x in base if (x["mode"], x["radius"], x["mu"]) == (r["mode"], r["radius"], 0.0)),
            None,
        )
        if dry is None:
            continue
        win = r["control"] >= r["window"][0] - 1e-12
        d_tac = (r["Fx"] - dry["Fx"])[win]
        d_pe = (r["pe_Fx"] - dry["pe_Fx"])[win]
        friction.append(float(np.mean(np.abs(d_pe - d_tac)) / np.mean(np.abs(d_tac))))
    ours = (
        f"against PyElastica (Cosserat rod, {base[0]['elements']} elements, penalty contact, "
        f"regularised friction), {len(base)} poses, controls "
        f"{base[0]['window'][0]:g}-{base[0]['window'][1]:g}: M within {100 * em:.1f}%, "
        f"|F| within {100 * ef:.1f}% (mean; worst instant {100 * worst:.0f}%)"
    )
    if friction:
        ours += f"; friction's change of Fx within {100 * max(friction):.0f}%"
    for r in fine:
        coarse = next(
            (
                x
                for x in base
                if (x["mode"], x["radius"], x["mu"]) == (r["mode"], r["radius"], r["mu"])
            ),
            None,
        )
        if coarse is not None:
            ours += (
                f"; {r['elements']} elements ({_label(coarse)}, {r['mode']}): |F| "
                f"{100 * coarse['err_F_mean']:.1f}% -> {100 * r['err_F_mean']:.1f}%, M "
                f"{100 * coarse['err_M_mean']:.1f}% -> {100 * r['err_M_mean']:.1f}%"
            )
    return [
        Claim(
            "2.2",
            _QUOTE,
            ours,
            em <= TOLERANCE and ef <= TOLERANCE,
            "an outside code, not FE; the differences are PyElastica's discretisation (first "
            "order in the element length) and the ripple of its slow dynamic drive",
        )
    ]


FIGURES = [
    Figure(
        "pyelastica",
        "Outside check: base loads against PyElastica (Cosserat rod)",
        CASES if AVAILABLE else (),
        compute_pose,
        _tables,
        _plot,
        _claims,
    )
]
