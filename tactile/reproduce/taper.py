"""Tapered against uniform whisker: how a contact ends when the base turns into a post.

Hires et al. (eLife 2013) showed that a conical whisker behaves qualitatively unlike a
uniform one. Here a whisker of length ``L_w`` is rotated about its base into a post of
radius ``R = m d`` that first touches it at arc length ``d`` (the post is tangent to the
straight whisker there, on its left), with Coulomb friction ``mu``; the frame-wise solver
(:mod:`tactile.mechanics.multicontact`, which takes any :class:`~tactile.mechanics.profile.
Profile`) follows the contact until it ends: **pull-off** (the contact slides off the
tip) or **slip-off** (the quasi-static branch folds). The detachment angle is located to
within one rotation step ``step`` (rad).

For the uniform whisker the same question has an exact answer from the closed-form core
(:func:`tactile.mechanics.quasistatic.sweep` with ``L_w/L = 1/(d/L_w)``), which
:func:`run_taper_study` reports beside it as a check of the frame-wise detection.

``python -m tactile.reproduce.taper [--out DIR]`` writes ``taper.csv``, ``taper.png`` and
``taper.md`` (the table) into ``DIR`` (default ``docs/figures``).
"""

from __future__ import annotations

import argparse
import math
import pathlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from tactile.mechanics import multicontact as mc
from tactile.mechanics.profile import Profile

__all__ = ["Detachment", "detach", "run_taper_study", "FRACTIONS", "WHISKERS"]

#: Contact distances ``d / L_w`` of the study.
FRACTIONS = (0.3, 0.4, 0.5, 0.55, 0.6, 0.65, 0.75, 0.85, 0.95)
#: The whiskers compared: uniform, and linear tapers of base/tip radius 2, 5 and 15
#: (rat-like).
WHISKERS = {
    "uniform": Profile(),
    "taper 2": Profile.conical(2.0),
    "taper 5": Profile.conical(5.0),
    "taper 15": Profile.conical(15.0),
}
M, MU = 0.1, 0.2


@dataclass(frozen=True)
class Detachment:
    """How and where a contact ended.

    Attributes
    ----------
    kind : str
        ``"pull-off"``, ``"slip-off"``, ``"none"`` (still in contact at ``max_angle``)
        or ``"failed"`` (the solver gave up; ``message`` says why).
    angle : float
        Base rotation at the end of the step in which it happened, rad.
    step : float
        The step; the detachment lies in ``(angle - step, angle]``.
    message : str
        Solver message.
    """

    kind: str
    angle: float
    step: float
    message: str = ""


def detach(profile: Profile, fraction: float, *, m: float = M, mu: float = MU,
           step: float = 0.02, max_angle: float = 3.0) -> Detachment:  # fmt: skip
    """Rotate the whisker into the post until the contact ends (module docstring)."""
    radius = m * fraction
    disks = {0: mc.Disk((fraction, radius), radius, mu)}
    state = mc.free_state((0.0, 0.0, 0.0), profile)
    for angle in np.arange(1, int(math.ceil(max_angle / step)) + 1) * step:
        res = mc.advance(state, (0.0, 0.0, float(angle)), disks)
        if not res.success:
            return Detachment("failed", float(angle), step, res.message)
        state = res.state
        for event, kind in (("tip 0", "pull-off"), ("slip-off 0", "slip-off")):
            if event in res.events:
                return Detachment(kind, float(angle), step)
    return Detachment("none", float(max_angle), step)


def _core(fraction: float) -> tuple[str, float]:
    """The closed-form core's detachment for the uniform whisker: (kind, angle)."""
    from tactile.mechanics.drive import Rotation
    from tactile.mechanics.quasistatic import ContactProblem, sweep

    res = sweep(ContactProblem(Rotation(M), 1.0 / fraction, MU))
    return res.detachment.kind, float(res.detachment.control or math.nan)


def _transition(rows: list[dict[str, Any]]) -> str:
    """Where one whisker's detachment turns from slip-off to pull-off, as text."""
    pulls = [r["fraction"] for r in rows if r["kind"] == "pull-off"]
    if not pulls:
        return f"none up to d/L_w = {max(FRACTIONS):g}"
    below = [r["fraction"] for r in rows if r["kind"] == "slip-off" and r["fraction"] < min(pulls)]
    return f"d/L_w in ({max(below, default=0.0):g}, {min(pulls):g}]"


def run_taper_study(
    out: str | pathlib.Path = "docs/figures", *, step: float = 0.02
) -> list[dict[str, Any]]:
    """Run the study and write its CSV, figure and markdown table into ``out``."""
    from tactile.figures import line_plot
    from tactile.fileio import write_csv, write_text

    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    for name, profile in WHISKERS.items():
        for f in FRACTIONS:
            d = detach(profile, f, step=step)
            core = _core(f) if profile.uniform else ("", math.nan)
            rows.append({"whisker": name, "fraction": f, "kind": d.kind, "angle": d.angle,
                         "core_kind": core[0], "core_angle": core[1]})  # fmt: skip
    write_csv(out / "taper.csv", {k: [r[k] for r in rows] for k in rows[0]})
    series = []
    for name, fmt in zip(WHISKERS, ("o-", "s--", "^-.", "v:"), strict=True):
        sel = [r for r in rows if r["whisker"] == name]
        series.append({"x": [r["fraction"] for r in sel], "y": [r["angle"] for r in sel],
                       "label": name, "fmt": fmt})  # fmt: skip
    title = f"rotation into a post, m = {M}, mu = {MU}"
    line_plot(out / "taper.png", series, "d / L_w (first-contact distance)",
              "detachment angle, rad", title=title)  # fmt: skip
    lines = ["| whisker | d/L_w | detachment | angle (rad) | core (uniform) |",
             "|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        core_text = f"{r['core_kind']} at {r['core_angle']:.4f}" if r["core_kind"] else "-"
        lines.append(f"| {r['whisker']} | {r['fraction']:g} | {r['kind']} | "
                     f"({r['angle'] - step:.2f}, {r['angle']:.2f}] | {core_text} |")  # fmt: skip
    lines += ["", "| whisker | transition length (first pull-off) |", "|---|---|"]
    lines += [f"| {name} | {_transition([r for r in rows if r['whisker'] == name])} |"
              for name in WHISKERS]  # fmt: skip
    write_text(out / "taper.md", "\n".join(lines) + "\n")
    return rows


def main(argv: list[str] | None = None) -> int:
    """``python -m tactile.reproduce.taper``."""
    parser = argparse.ArgumentParser(prog="python -m tactile.reproduce.taper")
    parser.add_argument("--out", default="docs/figures")
    parser.add_argument("--step", type=float, default=0.02)
    args = parser.parse_args(argv)
    for r in run_taper_study(args.out, step=args.step):
        print(r)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
