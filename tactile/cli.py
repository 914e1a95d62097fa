"""Command-line interface: ``tactile contact``, ``sweep``, ``view``, ``bench`` and ``reproduce``.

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
from tactile.errors import SolverStalled, TactileInputError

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
    w.add_argument("--rrd", help="also write a rerun recording of the sweep (.rrd)")
    w.add_argument("--strict", action="store_true",
                   help="exit 1 if any frame is unsolved (status 1 in the CSV)")  # fmt: skip

    v = sub.add_parser(
        "view",
        help="open a recording (.rrd) in the rerun viewer",
        description="Check a recording written by 'tactile sweep --rrd' and open it in the "
        "rerun viewer (waits until the viewer is closed).",
    )
    v.add_argument("file", help="recording (.rrd)")

    e = sub.add_parser(
        "estimate",
        help="estimate obstacles (centre, radius, friction) from a signals CSV; JSON",
        description="Invert a signals CSV (t, whisker, base_x, base_y, base_angle, fx, fy, m; "
        "any other column is ignored) to the obstacles' centres and radii, SI, world frame.",
    )
    e.add_argument("signals", help="signals CSV (see README, 'sweep CSV contract')")
    e.add_argument("--scene", help="scene file giving the whiskers, friction and sensor")
    e.add_argument("--length", type=_number("--length"), help="whisker length L_w, m")
    e.add_argument("--ei", type=_number("--ei"), help="bending stiffness EI, N m^2")
    e.add_argument("--mu", type=_number("--mu"), help="known friction coefficient")
    e.add_argument("--fit-mu", action="store_true", help="estimate the friction coefficient")
    e.add_argument("--noise-force", type=_number("--noise-force"), help="force noise sd, N")
    e.add_argument("--noise-moment", type=_number("--noise-moment"), help="moment noise sd, N m")
    e.add_argument("--method", default="ukf", choices=["ukf", "lookup", "inverse", "classic"])

    d = sub.add_parser(
        "demo",
        help="sweep the built-in scene, estimate its posts, print truth vs estimate",
        description="Whisk the built-in robot whisker between two posts, estimate the posts "
        "with every built-in method from the measured signals only, print a truth-vs-"
        "estimate table and write a rerun recording.",
    )
    d.add_argument("--out", default="demo.rrd", help="recording (default: %(default)s)")
    d.add_argument("--no-recording", action="store_true", help="do not write the recording")
    d.add_argument("--json", action="store_true", help="print JSON instead of the table")

    b = sub.add_parser(
        "bench",
        help="benchmarks: methods side by side (tables)",
        description="Benchmarks. 'bench estimator' runs the built-in estimators and any "
        "given with --estimator on the standard suite (docs/estimators.md).",
    )
    b.add_argument("target", choices=["contact", "sweep", "estimator", "all"])
    b.add_argument(
        "--json", nargs="?", const="-", metavar="OUT",
        help="print JSON instead of a table; estimator: or write it to OUT (the table on stdout)",
    )  # fmt: skip
    b.add_argument("--quick", action="store_true", help="tiny configuration (smoke test)")
    b.add_argument("--suite", choices=["quick", "standard"],
                   help="estimator: the suite (default standard; --quick means quick)")  # fmt: skip
    b.add_argument("--estimator", action="append", default=[], metavar="MODULE:FACTORY",
                   help="estimator: also benchmark this factory (repeatable)")  # fmt: skip
    b.add_argument("--rrd", metavar="OUT",
                   help="estimator: record each estimator's belief beside the truth")  # fmt: skip
    b.add_argument("--timeout", type=_number("--timeout"), metavar="SECONDS",
                   help="estimator: budget of one run (one sweep), s (default 20)")  # fmt: skip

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


def _check_output(name: str, path: str, inputs: Sequence[str] = ()) -> None:
    """Refuse an output path that cannot be written, or that is one of the ``inputs``
    (the same file by inode or by resolved path: writing it would destroy the input),
    before any work is done."""
    import os

    if not path:
        raise TactileInputError(f"{name}: must be a file path, got {path!r}")
    for source in inputs:
        same = os.path.realpath(path) == os.path.realpath(source)
        if not same and os.path.exists(path) and os.path.exists(source):
            same = os.path.samefile(path, source)
        if same:
            raise TactileInputError(f"{name}: the same file as the input {source!r}, got {path!r}")
    parent = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise TactileInputError(f"{name}: is a directory, got {path!r}")
    if not os.path.isdir(parent):
        raise TactileInputError(f"{name}: no such directory {parent!r}")
    if not os.access(parent, os.W_OK):
        raise TactileInputError(f"{name}: directory not writable, got {parent!r}")


def _sweep(args: argparse.Namespace) -> int:
    """``tactile sweep``: load, simulate, measure, write; a summary line on stdout.

    The recording (``--rrd``) is written last, from the same signals as the CSV, so a
    sweep or CSV that fails leaves no new recording.
    """
    import os

    from tactile.scene import load_scene
    from tactile.simulate import measured, sweep_scene, write_signals

    if args.frames is not None and args.frames < 1:
        raise TactileInputError(f"--frames: must be >= 1, got {args.frames!r}")
    _check_output("--out", args.out, [args.scene])
    if args.rrd is not None:
        from tactile.recording import check_recording_path

        _check_output("--rrd", args.rrd, [args.scene])
        check_recording_path(args.rrd)
        if os.path.realpath(args.rrd) == os.path.realpath(args.out):
            raise TactileInputError(f"--rrd: the same file as --out, got {args.rrd!r}")
    scene = load_scene(args.scene)
    from tactile.progress import Progress

    signals = sweep_scene(
        scene, frames=args.frames, detail=args.rrd is not None, progress=Progress("sweep", 0)
    )
    if not args.no_noise:
        signals = measured(signals, scene.sensor)
    write_signals(args.out, signals)
    if args.rrd is not None:
        from tactile.recording import write_recording

        write_recording(args.rrd, scene, signals)
    kinds: dict[str, int] = {}
    for e in signals.events:
        kinds[e.kind] = kinds.get(e.kind, 0) + 1
    unsolved = int((signals.status != 0).sum())
    summary = {"out": args.out, "rrd": args.rrd, "rows": int(len(signals.t)),
               "unsolved": unsolved, "events": kinds}  # fmt: skip
    sys.stdout.write(json.dumps(summary) + "\n")
    if unsolved:
        first = next(e for e in signals.events if e.kind == "solver-failure")
        print(f"tactile: sweep: {unsolved} of {len(signals.t)} rows unsolved (status 1, loads "
              f"empty); the first at t = {first.t:.6g} s, whisker {first.whisker}, obstacle "
              f"{first.obstacle}: {first.message}", file=sys.stderr)  # fmt: skip
        return 1 if args.strict else 0
    return 0


def _bench_estimator(args: argparse.Namespace) -> int:
    """``tactile bench estimator``: outputs checked first, then the suite; the table on
    stdout, or the JSON document there (``--json``) or in a file (``--json OUT``)."""
    import os

    from tactile.errors import check_positive
    from tactile.estimate.bench import (
        DEFAULT_TIMEOUT,
        estimator_benchmark,
        format_estimator_report,
        load_factory,
    )

    if args.quick and args.suite == "standard":
        raise TactileInputError("--quick: contradicts --suite standard")
    timeout = DEFAULT_TIMEOUT if args.timeout is None else check_positive("--timeout", args.timeout)
    out = None if args.json in (None, "-") else args.json
    if out is not None:
        _check_output("--json", out)
    if args.rrd is not None:
        from tactile.recording import check_recording_path

        check_recording_path(args.rrd)
        if out is not None and os.path.abspath(args.rrd) == os.path.abspath(out):
            raise TactileInputError(f"--rrd: the same file as --json, got {args.rrd!r}")
    factories = {}
    for spec in args.estimator:
        name, factory = load_factory(spec)
        if name in factories:
            raise TactileInputError(f"--estimator: a second estimator named {name!r}: {spec!r}")
        factories[name] = factory
    suite = args.suite or ("quick" if args.quick else "standard")
    doc = estimator_benchmark(factories, suite=suite, timeout=timeout, rrd=args.rrd)
    text = json.dumps(doc, allow_nan=False) + "\n"
    if args.json == "-":
        sys.stdout.write(text)
        return 0
    if out is not None:
        from tactile.fileio import write_text

        write_text(out, text)
    sys.stdout.write(format_estimator_report(doc))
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
        if args.command == "view":
            from tactile.recording import view

            return view(args.file)
        if args.command == "estimate":
            from tactile.estimate.command import estimate_file

            doc = estimate_file(
                args.signals, method=args.method, scene_path=args.scene, length=args.length,
                ei=args.ei, mu=args.mu, fit_mu=args.fit_mu, noise_force=args.noise_force,
                noise_moment=args.noise_moment,
            )  # fmt: skip
            sys.stdout.write(json.dumps(doc) + "\n")
            return 0
        if args.command == "demo":
            from tactile.demo import demo_json, format_table, run_demo

            result = run_demo(None if args.no_recording else args.out)
            sys.stdout.write(json.dumps(demo_json(result)) + "\n" if args.json
                             else format_table(result) + "\n")  # fmt: skip
            return 0
        if args.command == "reproduce":
            from tactile.reproduce.runner import format_summary, run

            report = run(args.out, jobs=args.jobs)
            print(format_summary(report))
            if not report.success:
                print(f"tactile: reproduce: {report.message}", file=sys.stderr)
                return 1
            return 0
        if args.target == "estimator":
            return _bench_estimator(args)
        for name in ("suite", "rrd", "timeout"):
            if getattr(args, name) is not None:
                raise TactileInputError(f"--{name}: only for 'bench estimator'")
        if args.estimator:
            raise TactileInputError("--estimator: only for 'bench estimator'")
        if args.json not in (None, "-"):
            raise TactileInputError(f"--json: 'bench {args.target} --json' prints to stdout and "
                                    f"takes no file, got {args.json!r}")  # fmt: skip
        from tactile.bench import run_bench

        return run_bench(args.target, as_json=args.json is not None, quick=args.quick)
    except TactileInputError as exc:
        print(f"tactile: error: {exc}", file=sys.stderr)
        return 2
    except SolverStalled as exc:
        print(f"tactile: solver stalled: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
