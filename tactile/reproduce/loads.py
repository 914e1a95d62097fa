"""Figures 4-9 of the seed paper: loads, shapes, energies and macro-scale friction.

Every history comes from the fast path, :func:`tactile.mechanics.quasistatic.sweep`,
with the whisker length ``L_w / L = 3`` of the paper's Secs. 2-3.2. Fig. 4 also overlays
states of the independent reference path (:func:`tactile.mechanics.reference.reference_branch`)
and tabulates both and their difference.

Units are the paper's normalisation: displacement in ``L``, angles in rad, forces in
``EI/L^2``, moments, work and energies in ``EI/L`` (the paper's "divided by EIL" is a slip:
see the corrections in REPRODUCTION.md). Signs are ours (README): the whisker bends
clockwise, so ``M < 0`` and, early on, ``Fy < 0``; the paper plots magnitudes.

"End of contact" below means the last quasi-static state of the history: in translation
the tip leaves the post after pull-off (the paper's "passed the obstacle"), in rotation the
branch folds (slip-off), after which the whisker snaps free.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from tactile.reproduce import Claim, Figure

__all__ = ["HistoryCase", "FIGURES", "compute_history", "compute_reference", "compute_shapes"]

#: A figure's claims function: per-case results to REPRODUCTION.md rows.
_Claims = Callable[[list[dict[str, Any]]], list[Claim]]

#: Whisker length of the paper's Secs. 2-3.2, ``L_w / L``.
LENGTH = 3.0
#: The paper's obstacle sizes and friction coefficients (Secs. 2.1, 3.2).
RADII = (0.1, 0.5)
FRICTIONS = (0.0, 0.2)
MODES = ("translation", "rotation")
#: Reference states per Fig. 4 case (evenly spaced before detachment).
N_REFERENCE = 8
#: Fig. 9: obstacle sizes ``m = 0.02, 0.06, ..., 0.98``. At ``m >= 1`` the post reaches
#: the base (``hypot(1, m - d) = m`` at ``d = m``) and translation is blocked.
MACRO_RADII = tuple(round(0.02 + 0.04 * k, 10) for k in range(25))

_LOAD_KEYS = ("Fx", "Fy", "M", "normal_force", "friction_force", "contact_arc_length")
_LABEL = {
    "d": "translation d / L",
    "theta": "rotation angle theta_0 (rad)",
    "W": "external work W L / EI",
    "U": "strain energy U L / EI",
    "ratio": "dissipation ratio U_f / W",
}


class HistoryCase(NamedTuple):
    """One quasi-static history.

    Attributes
    ----------
    mode : str
        ``"translation"`` or ``"rotation"``.
    radius : float
        ``m = R / L``.
    mu : float
        Friction coefficient.
    length : float
        ``L_w / L``.
    n_reference : int
        Fig. 4: reference states, evenly spaced before detachment.
    fractions : tuple of float
        Fig. 5: snapshot controls as fractions of the detachment control.
    """

    mode: str
    radius: float
    mu: float
    length: float = LENGTH
    n_reference: int = N_REFERENCE
    fractions: tuple[float, ...] = (1 / 3, 2 / 3, 1.0)


# -- computing (top-level functions: they run in worker processes) -----------------------


def _problem(case: HistoryCase) -> Any:
    from tactile.mechanics.drive import MODES as DRIVES
    from tactile.mechanics.quasistatic import ContactProblem

    return ContactProblem(DRIVES[case.mode](case.radius), case.length, case.mu)


def _history(case: HistoryCase, res: Any) -> dict[str, Any]:
    """The per-state arrays and the outcome of a sweep, as plain picklable values."""
    pts = res.points
    out: dict[str, Any] = {
        "mode": case.mode,
        "radius": float(case.radius),
        "mu": float(case.mu),
        "length": float(case.length),
        "control": np.array([p.control for p in pts]),
        "phase": np.array([p.phase for p in pts]),
        "work": np.asarray(res.work, dtype=float),
        "strain_energy": np.asarray(res.strain_energy, dtype=float),
        "dissipated": np.asarray(res.dissipated, dtype=float),
        "detachment": res.detachment.kind,
        "detachment_control": _float(res.detachment.control),
        "release_control": _float(res.release_control),
        "macro_friction": _float(res.macro_friction),
        "success": bool(res.success),
        "message": res.message,
    }
    for key in _LOAD_KEYS:
        out[key] = np.array([getattr(p.loads, key) for p in pts])
    return out


def _float(x: float | None) -> float:
    return math.nan if x is None else float(x)


def compute_history(case: HistoryCase) -> dict[str, Any]:
    """Full quasi-static history of one case (no shapes).

    Parameters
    ----------
    case : HistoryCase
        Mode, obstacle size, friction and length.

    Returns
    -------
    dict
        Per-state arrays (``control``, ``phase``, ``work``, ``strain_energy``,
        ``dissipated``, ``Fx``, ``Fy``, ``M``, ``normal_force``, ``friction_force``,
        ``contact_arc_length``) and scalars (``detachment``, ``detachment_control``,
        ``release_control``, ``macro_friction``, ``success``, ``message``).
    """
    from tactile.mechanics.quasistatic import sweep

    return _history(case, sweep(_problem(case)))


def compute_reference(case: HistoryCase) -> dict[str, Any]:
    """A history plus fast and reference states at controls evenly spaced before detachment.

    The reference controls are ``k / (n + 1)`` of the detachment control, ``k = 1..n``
    (the reference path follows the tangent-contact slide branch only). The fast states
    there are exact (``sweep(..., at=controls)``), not interpolated.

    Parameters
    ----------
    case : HistoryCase
        The case and its number of reference states.

    Returns
    -------
    dict
        :func:`compute_history`'s keys plus ``ref_control`` and, for each load ``q`` in
        ``Fx, Fy, M, normal_force, friction_force, contact_arc_length, strain_energy``,
        ``ref_q`` (reference) and ``fast_q`` (fast path at the same controls), and
        ``ref_success`` (the reference solver's flag per state).
    """
    from tactile.mechanics.quasistatic import sweep
    from tactile.mechanics.reference import reference_branch

    problem = _problem(case)
    out = _history(case, sweep(problem))
    n = case.n_reference
    controls = out["detachment_control"] * np.arange(1, n + 1) / (n + 1)
    fast = sweep(problem, at=controls).points
    ref = reference_branch(case.mode, case.radius, case.mu, case.length, controls)
    k = min(len(fast), len(ref))
    out["ref_control"] = controls[:k]
    out["ref_success"] = np.array([s.success for s in ref[:k]])
    for key in (*_LOAD_KEYS, "strain_energy"):
        out[f"ref_{key}"] = np.array([getattr(s, key) for s in ref[:k]])
        out[f"fast_{key}"] = np.array([getattr(p.loads, key) for p in fast[:k]])
    return out


def compute_shapes(case: HistoryCase) -> dict[str, Any]:
    """A history and whisker shapes at fractions of the detachment control (Fig. 5).

    A snapshot is the traced state nearest to ``fraction * detachment control`` before the
    detachment; ``fraction = 1`` is the detachment state itself (pull-off or fold).

    Parameters
    ----------
    case : HistoryCase
        The case and its snapshot fractions.

    Returns
    -------
    dict
        :func:`compute_history`'s keys plus ``snap_control`` (one per snapshot), and the
        shapes stacked: ``shape_index``, ``shape_x``, ``shape_y`` (units of ``L``).
    """
    from tactile.mechanics.quasistatic import shape, sweep

    problem = _problem(case)
    res = sweep(problem)
    out = _history(case, res)
    controls = out["control"]
    events = [i for i, p in enumerate(res.points) if p.event in ("pull-off", "fold")]
    last = events[0] if events else len(controls) - 1
    picks = []
    for f in case.fractions:
        target = f * controls[last]
        picks.append(last if f >= 1.0 else int(np.argmin(np.abs(controls[: last + 1] - target))))
    idx, xs, ys = [], [], []
    for k, i in enumerate(picks):
        xy = shape(problem, res.points[i])
        idx.append(np.full(len(xy), k))
        xs.append(xy[:, 0])
        ys.append(xy[:, 1])
    out["snap_control"] = controls[picks]
    out["shape_index"] = np.concatenate(idx)
    out["shape_x"] = np.concatenate(xs)
    out["shape_y"] = np.concatenate(ys)
    return out


# -- selection and formatting helpers ------------------------------------------------------


class _MissingCase(LookupError):
    """A claim needs a case that this (reduced) run did not compute."""


def _find(results: list[dict[str, Any]], mode: str, radius: float, mu: float) -> dict[str, Any]:
    for r in results:
        if r["mode"] == mode and r["radius"] == radius and r["mu"] == mu:
            return r
    raise _MissingCase(f"{mode} m={radius:g} mu={mu:g}")


def _claims(section: str) -> Callable[[_Claims], _Claims]:
    """Decorate a claims function: a reduced run missing a case gets one n/a row."""

    def wrap(fn: _Claims) -> _Claims:
        @functools.wraps(fn)
        def claims(results: list[dict[str, Any]]) -> list[Claim]:
            try:
                return fn(results)
            except _MissingCase as exc:
                return [Claim(section, fn.__doc__ or "", "not computed", None, f"no case {exc}")]

        return claims

    return wrap


def _ratio(r: dict[str, Any]) -> np.ndarray:
    """``U_f / W`` per state (NaN where no work has been done yet)."""
    w = r["work"]
    return np.where(w > 0, r["dissipated"] / np.where(w > 0, w, 1.0), np.nan)


def _label(r: dict[str, Any]) -> str:
    return f"m={r['radius']:g}, mu={r['mu']:g}"


def _xlabel(mode: str) -> str:
    return _LABEL["d" if mode == "translation" else "theta"]


def _pct(x: float) -> str:
    return f"{100 * x:.1f}%"


def _g(x: float) -> str:
    return f"{x:.3g}"


def _first_above(x: np.ndarray, y: np.ndarray, level: float) -> float:
    """The first ``x`` at which ``y`` rises through ``level`` (linear interpolation)."""
    above = np.flatnonzero(np.nan_to_num(y, nan=-np.inf) > level)
    if len(above) == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(x[0])
    return float(np.interp(level, [y[i - 1], y[i]], [x[i - 1], x[i]]))


def _long_table(results: list[dict[str, Any]], columns: tuple[str, ...]) -> dict[str, Any]:
    """Stack per-case arrays into one long table with ``mode, m, mu`` key columns."""
    table: dict[str, list[Any]] = {"mode": [], "m": [], "mu": []}
    for key in columns:
        table[key] = []
    for r in results:
        n = len(r[columns[0]])
        table["mode"].extend([r["mode"]] * n)
        table["m"].extend([r["radius"]] * n)
        table["mu"].extend([r["mu"]] * n)
        for key in columns:
            table[key].extend(np.asarray(r[key]).tolist())
    return table


_CURVE_COLUMNS = ("control", "phase", *_LOAD_KEYS, "work", "strain_energy", "dissipated")


# -- Fig. 4: loads against the reference path ------------------------------------------


def _fig04_tables(results: list[dict[str, Any]]) -> dict[str, Any]:
    ref: dict[str, list[Any]] = {"mode": [], "m": [], "mu": [], "control": [], "success": []}
    keys = (*_LOAD_KEYS, "strain_energy")
    for key in keys:
        ref[f"{key}_fast"], ref[f"{key}_reference"], ref[f"{key}_difference"] = [], [], []
    for r in results:
        n = len(r["ref_control"])
        ref["mode"].extend([r["mode"]] * n)
        ref["m"].extend([r["radius"]] * n)
        ref["mu"].extend([r["mu"]] * n)
        ref["control"].extend(r["ref_control"].tolist())
        ref["success"].extend(r["ref_success"].tolist())
        for key in keys:
            fast, slow = r[f"fast_{key}"], r[f"ref_{key}"]
            ref[f"{key}_fast"].extend(fast.tolist())
            ref[f"{key}_reference"].extend(slow.tolist())
            ref[f"{key}_difference"].extend((fast - slow).tolist())
    return {"fig04_curves": _long_table(results, _CURVE_COLUMNS), "fig04_reference": ref}


def _fig04_plot(results: list[dict[str, Any]], figs: Any) -> None:
    panels: list[dict[str, Any]] = []
    for key, mode, title in (
        ("Fx", "translation", "(a) Fx, translation"),
        ("Fy", "translation", "(b) Fy, translation"),
        ("M", "rotation", "(c) base moment M, rotation"),
    ):
        series = []
        for k, r in enumerate(x for x in results if x["mode"] == mode):
            color = f"C{k}"
            series.append({"x": r["control"], "y": r[key], "label": _label(r), "color": color})
            series.append({"x": r["ref_control"], "y": r[f"ref_{key}"], "fmt": "o", "color": color})
        unit = "EI/L" if key == "M" else "EI/L^2"
        panels.append(
            {"series": series, "xlabel": _xlabel(mode), "ylabel": f"{key} ({unit})", "title": title}
        )
    figs.panel_plot(
        "fig04.png",
        panels,
        "Fig. 4: base loads, L_w/L = 3 (lines: fast path; dots: reference path)",
        ncols=3,
    )


def _fig04_claims(results: list[dict[str, Any]]) -> list[Claim]:
    worst = max(
        float(np.max(np.abs(r[f"fast_{k}"] - r[f"ref_{k}"])))
        for r in results
        for k in ("Fx", "Fy", "M")
    )
    bound = next((b for b in (1e-10, 1e-8, 1e-6, 1e-4) if worst < b), math.inf)
    n = sum(int(np.sum(r["ref_success"])) for r in results)
    return [
        Claim(
            "2.2",
            "the model and the finite element results show good agreement (Fig. 4)",
            f"fast vs independent reference path, {n} converged states: "
            f"max |dF|, |dM| < {bound:.0e}",
            None,
            "we have no FE model; two independent solvers of the same equations agree instead",
        )
    ]


# -- Fig. 5: shapes ----------------------------------------------------------------------


def _fig05_tables(results: list[dict[str, Any]]) -> dict[str, Any]:
    table: dict[str, list[Any]] = {"mode": [], "m": [], "mu": [], "snapshot": [], "control": []}
    table["x"], table["y"] = [], []
    for r in results:
        k = r["shape_index"]
        n = len(k)
        table["mode"].extend([r["mode"]] * n)
        table["m"].extend([r["radius"]] * n)
        table["mu"].extend([r["mu"]] * n)
        table["snapshot"].extend(k.tolist())
        table["control"].extend(r["snap_control"][k].tolist())
        table["x"].extend(r["shape_x"].tolist())
        table["y"].extend(r["shape_y"].tolist())
    return {"fig05_shapes": table}


def _fig05_plot(results: list[dict[str, Any]], figs: Any) -> None:
    panels: list[dict[str, Any]] = []
    for letter, r in zip("abcd", results, strict=False):
        unit = "d" if r["mode"] == "translation" else "theta_0"
        series = [{"x": [0.0, r["length"]], "y": [0.0, 0.0], "fmt": "k:", "label": "first contact"}]
        for k, c in enumerate(r["snap_control"]):
            sel = r["shape_index"] == k
            series.append(
                {"x": r["shape_x"][sel], "y": r["shape_y"][sel], "label": f"{unit}={c:.3g}"}
            )
        friction = "frictionless" if r["mu"] == 0 else f"mu={r['mu']:g}"
        panels.append(
            {
                "series": series,
                "xlabel": "x / L",
                "ylabel": "y / L",
                "title": f"({letter}) {friction} {r['mode']}, detachment: {r['detachment']}",
                "circles": [(1.0, r["radius"], r["radius"])],
                "equal": True,
            }
        )
    m = results[0]["radius"] if results else math.nan
    figs.panel_plot(
        "fig05.png",
        panels,
        f"Fig. 5: whisker shapes during contact, m = {m:g}, L_w/L = 3 (last snapshot: detachment)",
    )


def _fig05_claims(results: list[dict[str, Any]]) -> list[Claim]:
    return []


# -- Figs. 6-8: energies -----------------------------------------------------------------


def _energy_tables(
    name: str, columns: tuple[str, ...]
) -> Callable[[list[dict[str, Any]]], dict[str, Any]]:
    """A ``tables`` function: the energy ``columns`` against the control, all cases.

    The dissipation ratio is tabulated only where work has been done (``W > 0``).
    """

    def tables(results: list[dict[str, Any]]) -> dict[str, Any]:
        rows = []
        for r in results:
            keep = r["work"] > 0 if "dissipation_ratio" in columns else slice(None)
            row = {key: r[key] for key in ("mode", "radius", "mu")}
            row["dissipation_ratio"] = _ratio(r)[keep]
            for key in ("control", "work", "strain_energy", "dissipated"):
                row[key] = r[key][keep]
            rows.append(row)
        return {name: _long_table(rows, ("control", *columns))}

    return tables


def _energy_plot(key: str, name: str, title: str) -> Callable[[list[dict[str, Any]], Any], None]:
    def plot(results: list[dict[str, Any]], figs: Any) -> None:
        panels: list[dict[str, Any]] = []
        for letter, mode in zip("ab", MODES, strict=True):
            series = []
            for r in results:
                if r["mode"] != mode:
                    continue
                y = _ratio(r) if key == "ratio" else r[{"W": "work", "U": "strain_energy"}[key]]
                solid = r["radius"] == 0.0 and r["mu"] == 0.0
                fmt = "k-" if solid else ("-" if r["mu"] > 0 else "--")
                series.append({"x": r["control"], "y": y, "label": _label(r), "fmt": fmt})
            panels.append(
                {
                    "series": series,
                    "xlabel": _xlabel(mode),
                    "ylabel": _LABEL[key],
                    "title": f"({letter}) {mode}",
                }
            )
        figs.panel_plot(f"{name}.png", panels, title)

    return plot


def _end(r: dict[str, Any], key: str) -> float:
    """A quantity at the end of contact (the last quasi-static state)."""
    return float(r[key][-1]) if key != "ratio" else float(_ratio(r)[-1])


@_claims("3.2")
def _fig06_claims(results: list[dict[str, Any]]) -> list[Claim]:
    """Sec. 3.1-3.2 claims on external work and detachment types."""
    small = _find(results, "translation", 0.1, 0.0)
    big = _find(results, "translation", 0.5, 0.2)
    ratio = _end(big, "work") / _end(small, "work")
    w_small = float(np.interp(small["detachment_control"], small["control"], small["work"]))
    w_big = float(np.interp(big["detachment_control"], big["control"], big["work"]))
    claims = [
        Claim(
            "3.2",
            "translation: the larger obstacle (m=0.5) with friction requires twice the "
            "external work than the smaller obstacle (m=0.1) without friction",
            f"W at end of contact {_g(_end(big, 'work'))} vs {_g(_end(small, 'work'))}: "
            f"x{ratio:.2f} (at pull-off x{w_big / w_small:.2f})",
            bool(ratio >= 2.0),
            "read as 'at least twice'; W to pass the obstacle (tip leaves the post)"
            if ratio >= 2.0
            else "W to pass the obstacle is less than twice",
        )
    ]
    small = _find(results, "rotation", 0.1, 0.0)
    big = _find(results, "rotation", 0.5, 0.2)
    end = _end(big, "work") / _end(small, "work") - 1.0
    theta = small["detachment_control"]
    common = float(np.interp(theta, big["control"], big["work"])) / _end(small, "work") - 1.0
    grid = small["control"]
    diff = np.interp(grid, big["control"], big["work"]) / np.where(
        small["work"] > 0, small["work"], np.nan
    )
    onset = _first_above(grid, diff - 1.0, 0.2)
    claims.append(
        Claim(
            "3.2",
            "rotation: less than a 20% difference in external work between m=0.1 without "
            "friction and m=0.5 with friction",
            f"{_pct(end)} at slip-off of each; {_pct(common)} at theta_0={theta:.3g} "
            f"(slip-off of m=0.1); under 20% only for theta_0 < {onset:.3g}",
            bool(end < 0.2 and common < 0.2),
            "holds early in the contact only; the larger, frictional case slips off later "
            "and needs much more work to pass",
        )
    )
    kinds = {
        mode: sorted(
            {r["detachment"] for r in results if r["mode"] == mode and r["radius"] in RADII}
        )
        for mode in MODES
    }
    claims.append(
        Claim(
            "3.1",
            "at L_w = 3L translation detaches by pull-off and rotation by slip-off, for "
            "m = 0.1, 0.5 and mu = 0, 0.2",
            f"translation: {', '.join(kinds['translation'])}; "
            f"rotation: {', '.join(kinds['rotation'])}",
            kinds == {"translation": ["pull-off"], "rotation": ["slip-off"]},
            "",
        )
    )
    return claims


@_claims("3.2")
def _fig07_claims(results: list[dict[str, Any]]) -> list[Claim]:
    """Sec. 3.2 claims on strain energy."""
    out = []
    small = _find(results, "translation", 0.1, 0.0)
    big = _find(results, "translation", 0.5, 0.2)
    u_peak = float(big["strain_energy"].max() / small["strain_energy"].max())
    w_peak = float(big["work"].max() / small["work"].max())
    u_end = _end(big, "strain_energy") / _end(small, "strain_energy")
    ok = u_peak > 1.5
    out.append(
        Claim(
            "3.2",
            "translation: the stored strain energy shows similar trends (a larger obstacle "
            "needs much more)",
            f"peak U, m=0.5 mu=0.2 vs m=0.1 mu=0: x{u_peak:.2f} (peak W: x{w_peak:.2f}); "
            f"at end of contact x{u_end:.2f}",
            bool(ok),
            "read as: more than 1.5 times at the peak" if ok else "U grows much less than W",
        )
    )
    small = _find(results, "rotation", 0.1, 0.0)
    big = _find(results, "rotation", 0.5, 0.2)
    theta = small["detachment_control"]
    common = float(np.interp(theta, big["control"], big["strain_energy"]))
    u_common = common / _end(small, "strain_energy") - 1.0
    u_end = _end(big, "strain_energy") / _end(small, "strain_energy") - 1.0
    ok = u_end < 0.2 and u_common < 0.2
    out.append(
        Claim(
            "3.2",
            "rotation: strain energy shows little dependence on obstacle size and friction",
            f"U, m=0.5 mu=0.2 vs m=0.1 mu=0: {_pct(u_common)} more at theta_0={theta:.3g} "
            f"(slip-off of m=0.1), {_pct(u_end)} at slip-off of each",
            bool(ok),
            "read as: under 20%, as for W"
            if ok
            else "the curves coincide early; the larger post is passed later, storing more",
        )
    )
    return out


@_claims("3.2")
def _fig08_claims(results: list[dict[str, Any]]) -> list[Claim]:
    """Sec. 3.2 and 4 claims on friction dissipation."""
    out = []
    ends = {}
    for mode in MODES:
        for m in RADII:
            r = _find(results, mode, m, 0.2)
            ends[mode, m] = _end(r, "ratio")
    for m, level in ((0.1, 0.3), (0.5, 0.5)):
        r = _find(results, "translation", m, 0.2)
        at_pulloff = float(np.interp(r["detachment_control"], r["control"], _ratio(r)))
        ok = ends["translation", m] > level
        out.append(
            Claim(
                "3.2",
                f"translation, mu=0.2: more than {level:.0%} of the work is dissipated "
                f"by friction (m={m:g})",
                f"U_f/W = {_pct(ends['translation', m])} at end of contact "
                f"({_pct(at_pulloff)} at pull-off)",
                bool(ok),
                "" if ok else "below the paper's figure",
            )
        )
    rot = [ends["rotation", m] for m in RADII]
    onsets = [
        _first_above(r["control"], _ratio(r), 0.1)
        for r in (_find(results, "rotation", m, 0.2) for m in RADII)
    ]
    ok = max(rot) < 0.1
    out.append(
        Claim(
            "3.2",
            "rotation, mu=0.2: less than 10% of the energy is dissipated by friction, for "
            "both small and large obstacles",
            f"U_f/W at slip-off {_pct(rot[0])} (m=0.1), {_pct(rot[1])} (m=0.5); "
            f"exceeds 10% from theta_0 = {onsets[0]:.3g}, {onsets[1]:.3g}",
            bool(ok),
            ""
            if ok
            else "holds until close to slip-off: U_f/W grows fast as the branch nears its fold",
        )
    )
    spread_rot = abs(rot[1] - rot[0])
    spread_tra = abs(ends["translation", 0.5] - ends["translation", 0.1])
    out.append(
        Claim(
            "3.2",
            "friction dissipation is not sensitive to the obstacle size in the rotation mode",
            f"U_f/W m=0.1 vs 0.5: rotation {_pct(rot[0])} vs {_pct(rot[1])}, translation "
            f"{_pct(ends['translation', 0.1])} vs {_pct(ends['translation', 0.5])}",
            bool(spread_rot < 0.5 * spread_tra),
            "read as: much less sensitive than in translation",
        )
    )
    tra = [ends["translation", m] for m in RADII]
    absolute = {
        (mode, m): _end(_find(results, mode, m, 0.2), "dissipated") for mode in MODES for m in RADII
    }
    frac_ok = all(rot[i] < tra[i] for i in range(len(RADII)))
    out.append(
        Claim(
            "4",
            "only a small fraction of energy is dissipated by friction in the rotation mode "
            "compared with translation",
            f"U_f/W rotation {_pct(rot[0])}, {_pct(rot[1])} vs translation "
            f"{_pct(tra[0])}, {_pct(tra[1])} (m=0.1, 0.5)",
            bool(frac_ok),
            "as a fraction of the work, to pass the obstacle",
        )
    )
    abs_ok = all(absolute["rotation", m] < absolute["translation", m] for m in RADII)
    out.append(
        Claim(
            "abstract",
            "rotation of a whisker over an obstacle requires less energy for frictional "
            "dissipation",
            "U_f L/EI to pass, rotation "
            + ", ".join(_g(absolute["rotation", m]) for m in RADII)
            + " vs translation "
            + ", ".join(_g(absolute["translation", m]) for m in RADII)
            + " (m=0.1, 0.5)",
            bool(abs_ok),
            ""
            if abs_ok
            else "in absolute energy rotation dissipates more; only the fraction U_f/W is smaller",
        )
    )
    return out


# -- Fig. 9: macro-scale friction ----------------------------------------------------------


def _fig09_tables(results: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "fig09_macro_friction": {
            "m": [r["radius"] for r in results],
            "mu": [r["mu"] for r in results],
            "macro_friction": [r["macro_friction"] for r in results],
            "detachment": [r["detachment"] for r in results],
            "release_control": [r["release_control"] for r in results],
        }
    }


def _fig09_plot(results: list[dict[str, Any]], figs: Any) -> None:
    series = []
    for mu in FRICTIONS:
        rs = [r for r in results if r["mu"] == mu]
        series.append(
            {
                "x": [r["radius"] for r in rs],
                "y": [r["macro_friction"] for r in rs],
                "fmt": "o-",
                "label": f"mu = {mu:g}",
            }
        )
    figs.line_plot(
        "fig09.png",
        series,
        "obstacle size m = R / L",
        "macro friction mu_macro = W / int |Fx| dd",
        "Fig. 9: macro-scale friction, translation, L_w/L = 3",
        hlines=[(0.2, "0.2")],
    )


def _macro(results: list[dict[str, Any]], mu: float) -> tuple[np.ndarray, np.ndarray]:
    rs = sorted((r for r in results if r["mu"] == mu), key=lambda r: r["radius"])
    return np.array([r["radius"] for r in rs]), np.array([r["macro_friction"] for r in rs])


@_claims("3.2")
def _fig09_claims(results: list[dict[str, Any]]) -> list[Claim]:
    """Sec. 3.2 claims on macro-scale friction."""
    m, macro = _macro(results, 0.0)
    above = m[macro > 0.2]
    big = _find(results, "translation", 0.5, 0.0)["macro_friction"]
    small = _find(results, "translation", 0.1, 0.0)["macro_friction"]
    out = [
        Claim(
            "3.2",
            "a large mu_macro (more than 0.2) with a frictionless bundle (mu = 0)",
            f"mu_macro(mu=0) = {_g(macro.max())} at m={m[np.argmax(macro)]:g}; > 0.2 for "
            f"m <= {above.max():g}" + f" (m=0.1: {_g(small)}, m=0.5: {_g(big)})"
            if len(above)
            else f"max {_g(macro.max())}",
            bool(len(above)),
            "" if big > 0.2 else "holds for small posts only: at the paper's m=0.5 it is below 0.2",
        )
    ]
    trends = []
    monotone = True
    for mu in FRICTIONS:
        m, macro = _macro(results, mu)
        monotone = monotone and bool(np.all(np.diff(macro) < 0))
        trends.append(f"mu={mu:g}: {_g(macro[0])} (m={m[0]:g}) to {_g(macro[-1])} (m={m[-1]:g})")
    out.append(
        Claim(
            "3.2",
            "mu_macro depends on the obstacle size: bigger is smoother",
            "; ".join(trends) + (", strictly decreasing" if monotone else ", not monotone"),
            monotone,
            "",
        )
    )
    return out


# -- the registry ------------------------------------------------------------------------

_ENERGY_TITLES = {
    "W": "external work",
    "U": "strain energy",
    "ratio": "friction dissipation / external work",
}


def _energy_figure(
    name: str,
    title: str,
    key: str,
    columns: tuple[str, ...],
    claims: Callable[[list[dict[str, Any]]], list[Claim]],
) -> Figure:
    """Figs. 6-8: one energy quantity against the control, both modes, shared cases."""
    caption = f"Fig. {int(name[3:])}: {_ENERGY_TITLES[key]}, L_w/L = 3"
    table = f"{name}_{columns[-1]}"
    return Figure(
        name,
        title,
        _ENERGY_CASES,
        compute_history,
        _energy_tables(table, columns),
        _energy_plot(key, name, caption),
        claims,
    )


_ENERGY_CASES = tuple(
    HistoryCase(mode, m, mu) for mode in MODES for m in (0.0, *RADII) for mu in FRICTIONS
)

FIGURES = [
    Figure(
        "fig04",
        "Base loads vs control, fast path against the reference path",
        tuple(HistoryCase(mode, m, mu) for mode in MODES for m in RADII for mu in FRICTIONS),
        compute_reference,
        _fig04_tables,
        _fig04_plot,
        _fig04_claims,
    ),
    Figure(
        "fig05",
        "Whisker shapes during contact, m = 0.1",
        tuple(HistoryCase(mode, 0.1, mu) for mu in FRICTIONS for mode in MODES),
        compute_shapes,
        _fig05_tables,
        _fig05_plot,
        _fig05_claims,
    ),
    _energy_figure("fig06", "External work during contact", "W", ("work",), _fig06_claims),
    _energy_figure("fig07", "Strain energy during contact", "U", ("strain_energy",), _fig07_claims),
    _energy_figure(
        "fig08",
        "Ratio of friction dissipation to external work",
        "ratio",
        ("work", "dissipated", "dissipation_ratio"),
        _fig08_claims,
    ),
    Figure(
        "fig09",
        "Macro-scale friction coefficient vs obstacle size (translation)",
        tuple(HistoryCase("translation", m, mu) for mu in FRICTIONS for m in MACRO_RADII),
        compute_history,
        _fig09_tables,
        _fig09_plot,
        _fig09_claims,
    ),
]
