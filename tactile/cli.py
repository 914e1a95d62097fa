"""Command-line interface: ``tactile contact``, ``sweep``, ``bench`` and ``reproduce``.

The CLI is thin: it parses arguments, calls the library and prints JSON or a table. Bad
input prints one line on stderr and exits with status 2. Heavy modules are imported only
by the command that needs them, so ``tactile --help`` starts fast.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from tactile import __version__
from tactile.errors import TactileInputError

__all__ = ["main", "contact_json"]

UNITS = (
    "nondimensional: lengths in L (base to first contact), angles in rad, forces in EI/L^2, "
    "moments, work and energies in EI/L; Fx, Fy is the force the whisker exerts on its base, "
    "M the moment about the base point (counter-clockwise positive)"
)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit status 2."""

    def error(self, message: str) -> NoReturn:
        raise TactileInputError(message)


def _number(name: str, kind: type = float):  # type: ignore[no-untyped-def]
    """An argparse type that parses ``kind`` and rejects non-finite values, naming ``name``."""

    def parse(text: str) -> float:
        try:
            x = kind(text)
        except ValueError:
            word = "a number" if kind is float else "an integer"
            raise argparse.ArgumentTypeError(f"{name}: not {word}: {text!r}") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{name}: must be finite, got {text!r}")
        return x

    return parse


def _float_list(text: str) -> list[float]:
    parse = _number("--at")
    values = [parse(part) for part in text.split(",") if part.strip()]
    if not values:
        raise argparse.ArgumentTypeError(f"--at: no values in {text!r}")
    if any(v < 0 for v in values):
        raise argparse.ArgumentTypeError(f"--at: control values must be >= 0, got {text!r}")
    return values


def _parser() -> _Parser:
    parser = _Parser(
        prog="tactile",
        description="Robotic whisker sensing: exact whisker-obstacle contact mechanics.",
    )
    parser.add_argument("--version", action="version", version=f"tactile {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    c = sub.add_parser(
        "contact",
        help="quasi-static contact history of one whisker against one round obstacle",
        description="Trace the contact from first touch to detachment and print JSON. "
        "All quantities are nondimensional (EI = 1, L = 1).",
    )
    c.add_argument("--mode", required=True, choices=["translation", "rotation"])
    c.add_argument("--radius", required=True, type=_number("--radius"), help="m = R/L >= 0")
    c.add_argument("--mu", required=True, type=_number("--mu"), help="friction coefficient")
    c.add_argument("--length", required=True, type=_number("--length"), help="L_w/L > 1")
    c.add_argument("--at", type=_float_list, help="report exactly these controls, in order")
    c.add_argument("--until", type=_number("--until"), help="stop at this control")
    c.add_argument(
        "--reverse-at",
        type=_number("--reverse-at"),
        help="drive up to this control, then back toward 0",
    )
    c.add_argument("--shape", action="store_true", help="include the whisker shape per state")

    w = sub.add_parser(
        "sweep",
        help="sweep a scene: per-frame base signals of every whisker as CSV",
        description="Simulate the scene's whiskers frame by frame and write the signals CSV "
        "(t, whisker, base_x, base_y, base_angle, fx, fy, m, contact, obstacle, contact_x, "
        "contact_y; SI units, forces on the base in the base frame).",
    )
    w.add_argument("scene", help="scene file (TOML, see docs/scenes.md)")
    w.add_argument("--out", required=True, help="signals CSV to write")
    w.add_argument("--frames", type=_number("--frames", int), help="only the first N frames")
    w.add_argument("--no-noise", action="store_true", help="write the clean signals")

    b = sub.add_parser("bench", help="benchmarks: methods side by side (tables)")
    b.add_argument("target", choices=["contact"])
    b.add_argument("--json", action="store_true", help="print JSON instead of a table")
    b.add_argument("--quick", action="store_true", help="tiny configuration (smoke test)")

    r = sub.add_parser(
        "reproduce",
        help="regenerate the seed paper's figures (PNG + CSV) and REPRODUCTION.md",
        description="Compute every computable figure of the seed paper in parallel and write "
        "each as PNG plus the CSV behind it, and REPRODUCTION.md (claims and corrections).",
    )
    r.add_argument("--out", default="reproduction", help="output directory (default: %(default)s)")
    r.add_argument(
        "--jobs", type=_number("--jobs", int), help="worker processes (default: CPU count)"
    )
    return parser


def contact_json(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``tactile contact`` for parsed arguments and return the JSON document."""
    from tactile.mechanics.drive import MODES
    from tactile.mechanics.quasistatic import ContactProblem, shape, sweep

    if args.until is not None and args.until <= 0:
        raise TactileInputError(f"--until: must be > 0, got {args.until!r}")
    drive = MODES[args.mode](args.radius, reverse_at=args.reverse_at)
    problem = ContactProblem(drive, args.length, args.mu)
    res = sweep(problem, until=args.until, at=args.at)
    pts = res.points
    hist: dict[str, Any] = {
        "control": [p.control for p in pts],
        "path": [p.path for p in pts],
        "phase": [p.phase for p in pts],
        "Fx": [p.loads.Fx for p in pts],
        "Fy": [p.loads.Fy for p in pts],
        "M": [p.loads.M for p in pts],
        "normal_force": [p.loads.normal_force for p in pts],
        "friction_force": [p.loads.friction_force for p in pts],
        "contact_arc_length": [p.loads.contact_arc_length for p in pts],
        "contact_angle": [p.loads.contact_angle for p in pts],
        "work": res.work.tolist(),
        "strain_energy": res.strain_energy.tolist(),
        "dissipated": res.dissipated.tolist(),
    }
    if args.shape:
        hist["shape"] = [shape(problem, p).tolist() for p in pts]
    det = res.detachment
    return {
        "mode": args.mode,
        "radius": args.radius,
        "mu": args.mu,
        "length": args.length,
        "units": UNITS,
        "detachment": {
            "kind": det.kind,
            "control": det.control,
            "contact_arc_length": det.contact_arc_length,
            "message": det.message,
        },
        "release": {"control": res.release_control},
        "history": hist,
        "macro_friction": res.macro_friction,
        "solver": {"success": res.success, "status": res.status, "message": res.message},
    }


def _sweep(args: argparse.Namespace) -> int:
    """``tactile sweep``: load, simulate, measure, write; a summary line on stdout."""
    from tactile.scene import load_scene
    from tactile.simulate import measured, sweep_scene, write_signals

    if args.frames is not None and args.frames < 1:
        raise TactileInputError(f"--frames: must be >= 1, got {args.frames!r}")
    scene = load_scene(args.scene)
    signals = sweep_scene(scene, frames=args.frames)
    if not args.no_noise:
        signals = measured(signals, scene.sensor)
    write_signals(args.out, signals)
    kinds: dict[str, int] = {}
    for e in signals.events:
        kinds[e.kind] = kinds.get(e.kind, 0) + 1
    summary = {"out": args.out, "rows": int(len(signals.t)), "events": kinds}
    sys.stdout.write(json.dumps(summary) + "\n")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``tactile`` console script; returns the exit status."""
    try:
        args = _parser().parse_args(argv)
        if args.command == "contact":
            doc = contact_json(args)
            sys.stdout.write(json.dumps(doc) + "\n")
            if not doc["solver"]["success"]:
                print(f"tactile: solver: {doc['solver']['message']}", file=sys.stderr)
                return 1
            return 0
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "reproduce":
            from tactile.reproduce.runner import format_summary, run

            report = run(args.out, jobs=args.jobs)
            print(format_summary(report))
            if not report.success:
                print(f"tactile: reproduce: {report.message}", file=sys.stderr)
                return 1
            return 0
        from tactile.bench import run_bench

        return run_bench(args.target, as_json=args.json, quick=args.quick)
    except TactileInputError as exc:
        print(f"tactile: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
