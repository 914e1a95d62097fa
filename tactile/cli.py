"""Command-line interface: ``tactile contact``, ``sweep``, ``view``, ``plot``, ``estimate``,
``demo``, ``bench`` and ``reproduce``.

The CLI is thin: it parses arguments, calls the library and prints JSON or a table. Bad
input prints one line on stderr and exits with status 2. Heavy modules are imported only
by the command that needs them, so ``tactile --help`` starts fast.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, NoReturn, cast

from tactile import __version__

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray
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


def _number(name: str, kind: Callable[[str], float] = float) -> Callable[[str], float]:
    """An argparse type that parses ``kind`` and rejects non-finite values, naming ``name``."""

    def parse(text: str) -> float:
        try:
            x: float = kind(text)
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
    from tactile.bench import TARGETS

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
    c.add_argument("--radius", required=True, type=_number("--radius"),
                   help=f"m = R/L, 0 to {CONTACT_MAX_RADIUS:g}")  # fmt: skip
    c.add_argument("--mu", required=True, type=_number("--mu"),
                   help=f"friction coefficient, 0 to {CONTACT_MAX_MU:g}")  # fmt: skip
    c.add_argument("--length", required=True, type=_number("--length"),
                   help=f"L_w/L, > 1 and at most {CONTACT_MAX_LENGTH:g}")  # fmt: skip
    c.add_argument(
        "--at",
        type=_float_list,
        help="report exactly these controls (comma-separated, each 0 or at least "
        f"{CONTACT_MIN_CONTROL:g}), in the order given; with --reverse-at they are matched "
        "along the path, so they must rise, then fall",
    )
    c.add_argument("--until", type=_number("--until"),
                   help=f"stop at this control (at least {CONTACT_MIN_CONTROL:g})")  # fmt: skip
    c.add_argument(
        "--reverse-at",
        type=_number("--reverse-at"),
        help=f"drive up to this control (at least {CONTACT_MIN_CONTROL:g}), then back to 0",
    )
    c.add_argument("--shape", action="store_true", help="include the whisker shape per state")

    w = sub.add_parser(
        "sweep",
        help="sweep a scene: per-frame base signals of every whisker as CSV",
        description="Simulate the scene's whiskers frame by frame and write the signals CSV "
        "(t, whisker, base_x, base_y, base_angle, fx, fy, m, contact, obstacle, contact_x, "
        "contact_y; SI units, forces on the base in the base frame).",
    )
    w.add_argument("scene", nargs="+",
                   help="scene file (TOML, see docs/scenes.md); several: one CSV each, to "
                   "OUT with -NAME (the file's name) before its suffix")  # fmt: skip
    w.add_argument("--out", required=True, help="signals CSV to write")
    w.add_argument("--frames", type=_number("--frames", int), help="only the first N frames")
    w.add_argument("--no-noise", action="store_true", help="write the clean signals")
    w.add_argument("--rrd", help="also write a rerun recording of the sweep (.rrd)")
    w.add_argument("--strict", action="store_true",
                   help="exit 1 if any frame is unsolved (status 1 in the CSV)")  # fmt: skip
    w.add_argument("--seeds", type=_seed_range, metavar="A:B",
                   help="one sweep per sensor seed A..B-1, to OUT with -seedS before its "
                   "suffix (docs/cluster.md)")  # fmt: skip
    _engine_flags(w, "several scenes or --seeds: the sweeps")

    v = sub.add_parser(
        "view",
        help="open a recording (.rrd) in the rerun viewer",
        description="Check a recording (tactile sweep --rrd, demo, estimate --rrd, bench "
        "estimator --rrd) and open it in the rerun viewer, or serve it to a browser with "
        "--web (waits until the viewer is closed, or Ctrl-C).",
    )
    v.add_argument("file", help="recording (.rrd)")
    v.add_argument("--web", action="store_true",
                   help="serve rerun's web viewer on localhost only and print its URL")  # fmt: skip

    p = sub.add_parser(
        "plot",
        help="draw a signals CSV (and an estimate, a scene) as a PNG",
        description="Draw the base signals of a signals CSV with their contact episodes, "
        "and the scene from above with the estimates, their radii and 2-sigma ellipses.",
    )
    p.add_argument("signals", help="signals CSV (see README, 'sweep CSV contract')")
    p.add_argument("--estimate", help="JSON document of 'tactile estimate'")
    p.add_argument("--scene", help="scene file: the true obstacles and the whiskers' names")
    p.add_argument("--out", required=True, help="PNG to write")

    e = sub.add_parser(
        "estimate",
        help="estimate obstacles (centre, radius, friction) from a signals CSV; JSON",
        description="Invert a signals CSV (t, whisker, base_x, base_y, base_angle, fx, fy, m; "
        "rows whose status is 1 are left out as unsolved; any other column is ignored) to "
        "the obstacles' centres and radii, SI, world frame.",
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
    e.add_argument("--rrd", metavar="OUT",
                   help="also record the estimate over time (.rrd)")  # fmt: skip

    d = sub.add_parser(
        "demo",
        help="sweep the built-in scene, estimate its posts, print truth vs estimate",
        description="Whisk the built-in robot whisker between two posts, estimate the posts "
        "with every built-in method from the measured signals only, print a truth-vs-"
        "estimate table and write a rerun recording.",
    )
    d.add_argument("--out", default="demo.rrd", help="recording (default: %(default)s)")
    d.add_argument("--no-recording", action="store_true", help="do not write the recording")
    d.add_argument("--figure", default="demo.png", help="figure (default: %(default)s)")
    d.add_argument("--no-figure", action="store_true", help="do not write the figure")
    d.add_argument("--json", action="store_true", help="print JSON instead of the table")

    b = sub.add_parser(
        "bench",
        help="benchmarks: methods side by side (tables)",
        description="Benchmarks. 'bench estimator' runs the built-in estimators and any "
        "given with --estimator on the standard suite (docs/estimators.md).",
    )
    b.add_argument("target", choices=[*TARGETS, "all"])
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
    b.add_argument("--sweeps", type=_number("--sweeps", int), metavar="N",
                   help="estimator: N sweeps in every family (a Monte Carlo study)")  # fmt: skip
    b.add_argument("--draws", type=_number("--draws", int), metavar="K",
                   help="estimator: K noise draws per sweep and level")  # fmt: skip
    b.add_argument("--markdown", metavar="OUT",
                   help="all: write every report as one Markdown page (BENCHMARKS.md)")  # fmt: skip
    b.add_argument("--counts", action="append", default=[], metavar="FILE",
                   help="with --markdown: a test-count report (JSON) to add")  # fmt: skip
    _engine_flags(b, "estimator: the runs")

    r = sub.add_parser(
        "reproduce",
        help="regenerate the seed paper's figures (PNG + CSV) and REPRODUCTION.md",
        description="Compute every computable figure of the seed paper in parallel and write "
        "each as PNG plus the CSV behind it, and REPRODUCTION.md (claims and corrections).",
    )
    r.add_argument("--out", default="reproduction", help="output directory (default: %(default)s)")
    r.add_argument("--jobs", type=_number("--jobs", int), metavar="N",
                   help="the same as --workers N")  # fmt: skip
    _engine_flags(r, "the figures' cases")
    return parser


def _engine_flags(parser: argparse.ArgumentParser, what: str) -> None:
    """``--workers`` and ``--scheduler`` (:class:`tactile.cluster.Engine`)."""
    parser.add_argument("--workers", type=_number("--workers", int), metavar="N",
                        help=f"run {what} on a local Dask cluster of N worker processes")
    parser.add_argument("--scheduler", metavar="{local,tcp://HOST:PORT}",
                        help="local (the default with --workers) or a running Dask "
                        "scheduler (docs/cluster.md); neither: in this process")  # fmt: skip


def _engine(args: argparse.Namespace, workers: int | None = None) -> Any:
    """The :class:`tactile.cluster.Engine` of ``--workers`` (or ``workers``) and
    ``--scheduler``."""
    from tactile.cluster import Engine

    return Engine.from_flags(args.workers if workers is None else workers, args.scheduler)


def _seed_range(text: str) -> range:
    """``--seeds A:B``: the seeds ``A`` to ``B - 1``, ``0 <= A < B <= 2^63``."""
    head, colon, tail = text.partition(":")
    try:
        seeds = range(int(head), int(tail)) if colon else None
    except ValueError:
        seeds = None
    if seeds is None or not 0 <= seeds.start < seeds.stop <= 2**63:
        raise argparse.ArgumentTypeError(f"--seeds: must be A:B with 0 <= A < B <= 2^63, "
                                         f"got {text!r}")  # fmt: skip
    return seeds


#: The largest ``tactile contact --radius`` (``R/L``): beyond it no onset state is found,
#: or the closed forms overflow.
CONTACT_MAX_RADIUS = 100.0

#: The largest ``tactile contact --mu``: beyond it the stick and tip branches are lost.
CONTACT_MAX_MU = 100.0

#: The largest ``tactile contact --length`` (``L_w/L``): a translation of a longer whisker
#: loses its sliding branch.
CONTACT_MAX_LENGTH = 1e5

#: The smallest nonzero control of ``tactile contact`` (``L`` or rad): a state this close
#: to first contact is within the solver's tolerance (1e-10) of the unloaded one, so its
#: phase and events are not resolved.
CONTACT_MIN_CONTROL = 1e-6


def _check_contact_arguments(args: argparse.Namespace) -> None:
    """Refuse ``tactile contact`` numbers outside the ranges the solver resolves (they are
    finite already, :func:`_number`), with one line naming the flag and the value."""
    if not 0.0 <= args.radius <= CONTACT_MAX_RADIUS:
        raise TactileInputError(f"--radius: must be in [0, {CONTACT_MAX_RADIUS:g}], "
                                f"got {args.radius!r}")  # fmt: skip
    if not 0.0 <= args.mu <= CONTACT_MAX_MU:
        raise TactileInputError(f"--mu: must be in [0, {CONTACT_MAX_MU:g}], got {args.mu!r}")
    if not 1.0 < args.length <= CONTACT_MAX_LENGTH:
        raise TactileInputError(f"--length: must be > 1 and <= {CONTACT_MAX_LENGTH:g}, "
                                f"got {args.length!r}")  # fmt: skip
    for flag, value in (("--until", args.until), ("--reverse-at", args.reverse_at)):
        if value is not None and not value >= CONTACT_MIN_CONTROL:
            raise TactileInputError(f"{flag}: must be >= {CONTACT_MIN_CONTROL:g}, got {value!r}")
    for value in args.at or ():
        if 0.0 < value < CONTACT_MIN_CONTROL:
            raise TactileInputError(
                f"--at: each control must be 0 or >= {CONTACT_MIN_CONTROL:g}, got {value!r}"
            )


def contact_json(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``tactile contact`` for parsed arguments and return the JSON document.

    The history holds the requested controls (``--at``) that the contact reaches, in the
    order given. Without ``--reverse-at`` the control only grows, so any order is taken:
    they are swept sorted and reported as requested. With it they are matched along the
    path, so they must rise and then fall
    (:func:`tactile.mechanics.quasistatic.check_controls`).
    """
    from tactile.mechanics.drive import MODES
    from tactile.mechanics.quasistatic import ContactProblem, check_controls, shape, sweep

    _check_contact_arguments(args)
    requested, order = args.at, None
    if requested is not None and args.reverse_at is not None:
        check_controls("--at", requested, args.reverse_at)
    elif requested is not None:
        order = sorted(range(len(requested)), key=requested.__getitem__)
    drive = MODES[args.mode](args.radius, reverse_at=args.reverse_at)
    problem = ContactProblem(drive, args.length, args.mu)
    swept = requested if order is None else [requested[i] for i in order]
    res = sweep(problem, until=args.until, at=swept)
    rows = list(range(len(res.points)))
    if order is not None:
        # The sweep reaches a prefix of the sorted controls: each requested one reached,
        # by its place among the sorted ones.
        place = {i: k for k, i in enumerate(order)}
        rows = [place[i] for i in range(len(order)) if place[i] < len(res.points)]
    pts = [res.points[k] for k in rows]
    # A sweep with energies (the default) has its work and dissipation.
    total = cast("NDArray[np.float64]", res.work)
    lost = cast("NDArray[np.float64]", res.dissipated)
    work, strain, dissipated = (total[rows], res.strain_energy[rows], lost[rows])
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
        "work": work.tolist(),
        "strain_energy": strain.tolist(),
        "dissipated": dissipated.tolist(),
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
    if os.path.exists(path) and not os.path.isfile(path):
        return  # a device or a FIFO: written directly (tactile.fileio)
    if not os.path.isdir(parent):
        raise TactileInputError(f"{name}: no such directory {parent!r}")
    if not os.access(parent, os.W_OK):
        raise TactileInputError(f"{name}: directory not writable, got {parent!r}")
    try:
        longest = os.pathconf(parent, "PC_NAME_MAX")
    except (OSError, ValueError):
        longest = 255
    if len(os.fsencode(os.path.basename(path))) > longest:
        raise TactileInputError(f"{name}: file name longer than {longest} bytes, got {path!r:.80}")


#: Peak memory of ``tactile sweep`` per row held (frame x whisker), bytes: the signals,
#: their measured copy, the simulator's arrays and the CSV's text. A sweep streamed to
#: its CSV holds one chunk of rows (:data:`tactile.simulate.CHUNK`): measured 70-78 MB
#: above the imports for 2e5 to 1e7 frames of one whisker (158 MB peak in all at 1e7).
SWEEP_BYTES_PER_ROW = 1200
#: The same with ``--rrd``: each row held also has its shape (65 points) and contacts.
RECORDING_BYTES_PER_ROW = 2000
#: Disk per row of a recording (float32 shapes and contacts, the signals; measured: 606
#: bytes a row for the single-post whisk).
RRD_BYTES_PER_ROW = 700
#: Disk per row of the recording's spool (:class:`tactile.recording.SignalsSpool`: the
#: row's columns, shape and contacts, float64).
SPOOL_BYTES_PER_ROW = 1200
#: Largest CSV row, bytes (13 columns at full precision).
CSV_BYTES_PER_ROW = 260


def _check_room(scene: Any, frames: int | None, out: str, rrd: str | None,
                copies: int = 1) -> None:  # fmt: skip
    """Refuse a sweep whose chunk would not fit in the memory available, or whose CSV,
    recording or recording's spool might not fit on its file system, before any work,
    naming the sizes. ``copies`` CSVs of one sweep each (several scenes or ``--seeds``)
    are held here as text until the last is swept, and go to the folder of ``out``."""
    import os
    import shutil
    import tempfile

    from tactile.simulate import CHUNK

    rows = min(scene.sensor.frames, frames or scene.sensor.frames) * len(scene.whiskers)
    held = min(rows, CHUNK * len(scene.whiskers))
    need = held * (SWEEP_BYTES_PER_ROW if rrd is None else RECORDING_BYTES_PER_ROW)
    if copies > 1:
        need += copies * rows * CSV_BYTES_PER_ROW
    available = _available_memory()
    if available is not None and need > available:
        raise TactileInputError(
            f"sensor: {copies * rows} rows (frames x whiskers) need about {need / 1e9:.3g} GB "
            f"of memory, {available / 1e9:.3g} GB available; shorten the scene's duration or "
            f"sweep the first frames with --frames"
        )
    files = [("--out", f"the CSV of {copies * rows} rows", out, copies * CSV_BYTES_PER_ROW)]
    if rrd is not None:
        files += [("--rrd", f"the recording of {rows} rows", rrd, RRD_BYTES_PER_ROW),
                  ("--rrd", f"the {rows} rows kept for the recording in "
                   f"{tempfile.gettempdir()}", os.path.join(tempfile.gettempdir(), "x"),
                   SPOOL_BYTES_PER_ROW)]  # fmt: skip
    for flag, what, path, per_row in files:
        size = rows * per_row
        free = shutil.disk_usage(os.path.dirname(os.path.abspath(path))).free
        if size > free:
            raise TactileInputError(f"{flag}: {what} may take up to {size / 1e9:.3g} GB, "
                                    f"{free / 1e9:.3g} GB free on its file system")  # fmt: skip


def _available_memory() -> int | None:
    """Memory available to a new allocation, bytes (Linux ``MemAvailable``), or None."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def _sweep(args: argparse.Namespace) -> int:
    """``tactile sweep``: load, simulate, measure, write; a summary line on stdout.

    The sweep streams: its chunks (:func:`tactile.simulate.sweep_chunks`) are measured
    and written to the CSV one by one, and kept for the recording (``--rrd``) in a
    temporary folder (:class:`tactile.recording.SignalsSpool`), so memory is bounded by
    a chunk. The recording is written from the same signals as the CSV once the sweep
    ends, and the CSV moves into place after it: a sweep, CSV or recording that fails
    leaves both old files.
    """
    import os

    from tactile.scene import load_scene
    from tactile.simulate import write_sweep

    if args.frames is not None and args.frames < 1:
        raise TactileInputError(f"--frames: must be >= 1, got {args.frames!r}")
    if args.seeds is not None or len(args.scene) > 1:
        return _sweep_tasks(args)
    for flag in ("workers", "scheduler"):
        if getattr(args, flag) is not None:
            raise TactileInputError(f"--{flag}: only with several scenes or --seeds (one "
                                    f"sweep is one task)")  # fmt: skip
    _check_output("--out", args.out, args.scene)
    if args.rrd is not None:
        from tactile.recording import check_recording_path

        _check_output("--rrd", args.rrd, args.scene)
        check_recording_path(args.rrd)
        if os.path.realpath(args.rrd) == os.path.realpath(args.out):
            raise TactileInputError(f"--rrd: the same file as --out, got {args.rrd!r}")
    scene = load_scene(args.scene[0])
    _check_room(scene, args.frames, args.out, args.rrd)
    from tactile.fileio import atomic_path
    from tactile.progress import Progress

    spool: Any = contextlib.nullcontext()
    if args.rrd is not None:
        from tactile.recording import SignalsSpool, write_recording

        spool = SignalsSpool(scene)
    # The CSV moves into place once the recording is written: a recording that fails
    # leaves the old CSV.
    with atomic_path(args.out) as tmp, spool:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            swept = write_sweep(scene, f, frames=args.frames, noise=not args.no_noise,
                                detail=args.rrd is not None, progress=Progress("sweep", 0),
                                each=None if args.rrd is None else spool.add)  # fmt: skip
        if args.rrd is not None:
            write_recording(args.rrd, scene, spool)
    summary = {"out": args.out, "rrd": args.rrd, "rows": swept.rows, "unsolved": swept.unsolved,
               "events": swept.events}  # fmt: skip
    sys.stdout.write(json.dumps(summary) + "\n")
    return _unsolved_status(swept, args.strict)


def task_outputs(out: str, names: Sequence[str] | None, seeds: range | None) -> list[str]:
    """The CSV of each task of ``tactile sweep`` over several scenes or seeds: ``OUT``
    with ``-NAME`` (several scenes) and ``-seedS`` (``--seeds``) before its suffix
    (``signals.csv``, scene ``a.toml``, seed 7: ``signals-a-seed7.csv``), scene by scene
    and each scene's seeds in order."""
    import os

    root, suffix = os.path.splitext(out)
    scenes = [f"-{name}" for name in names] if names is not None else [""]
    tails = [""] if seeds is None else [f"-seed{seed}" for seed in seeds]
    return [f"{root}{scene}{tail}{suffix}" for scene in scenes for tail in tails]


def _scene_names(paths: Sequence[str]) -> list[str]:
    """Each scene file's name without its suffix; two that are the same are refused (their
    CSVs would be one file)."""
    import os

    names = [os.path.splitext(os.path.basename(p))[0] for p in paths]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise TactileInputError(f"scene: {paths[names.index(name)]!r} and {paths[i]!r} "
                                    f"have the same name {name!r}, and would write the "
                                    f"same CSV")  # fmt: skip
    return names


def _sweep_tasks(args: argparse.Namespace) -> int:
    """``tactile sweep`` of several scenes or ``--seeds A:B``: one task per scene and seed
    on the engine (:func:`tactile.simulate.sweep_csv`); the CSVs are written here once
    every task is done, all or none."""
    from tactile.cluster import map_tasks
    from tactile.fileio import atomic_path
    from tactile.progress import Progress
    from tactile.scene import load_scene
    from tactile.simulate import SweepSummary, sweep_csv

    seeded = args.seeds is not None
    if args.rrd is not None:
        raise TactileInputError("--rrd: one scene and no --seeds (one recording per sweep)")
    if seeded and args.no_noise:
        raise TactileInputError("--no-noise: not with --seeds (the seed draws the sensor's "
                                "noise; one CSV per seed)")  # fmt: skip
    several = len(args.scene) > 1
    outs = task_outputs(args.out, _scene_names(args.scene) if several else None, args.seeds)
    for out in outs:
        _check_output("--out", out, args.scene)
    engine = _engine(args)
    scenes = tuple(load_scene(p) for p in args.scene)
    seeds = list(args.seeds) if seeded else [None]
    items = [(i, seed) for i in range(len(scenes)) for seed in seeds]
    for scene in scenes:  # the largest scene's check bounds all the CSVs held
        _check_room(scene, args.frames, args.out, None, copies=len(items))
    bar = Progress("sweep", len(items))
    with engine.open() as cluster:
        try:
            results = map_tasks(cluster, sweep_csv, items, progress=bar,
                                shared={"scenes": scenes, "frames": args.frames,
                                        "noise": not args.no_noise})  # fmt: skip
        finally:
            bar.close()
    with contextlib.ExitStack() as written:  # every temporary file moves into place last
        for out, (text, _) in zip(outs, results, strict=True):
            tmp = written.enter_context(atomic_path(out))
            with open(tmp, "w", encoding="utf-8", newline="") as f:
                f.write(text)
    kinds: dict[str, int] = {}
    for _, swept in results:
        for kind, count in swept.events.items():
            kinds[kind] = kinds.get(kind, 0) + count
    first = next((swept.failure for _, swept in results if swept.failure is not None), None)
    total = SweepSummary(sum(r.rows for _, r in results), sum(r.unsolved for _, r in results),
                         dict(sorted(kinds.items())), first)  # fmt: skip
    sys.stdout.write(json.dumps({"out": outs, "rrd": None, "rows": total.rows,
                                 "unsolved": total.unsolved, "events": total.events}) + "\n")
    return _unsolved_status(total, args.strict)


def _unsolved_status(swept: Any, strict: bool) -> int:
    """The exit status of a sweep (a :class:`tactile.simulate.SweepSummary`): with
    unsolved rows, one line on stderr naming the first failure, and 1 if ``strict``."""
    first = swept.failure
    if not swept.unsolved or first is None:
        return 0
    print(f"tactile: sweep: {swept.unsolved} of {swept.rows} rows unsolved (status 1, loads "
          f"empty); the first at t = {first.t:.6g} s, whisker {first.whisker}, "
          f"obstacle {first.obstacle}: {first.message}", file=sys.stderr)  # fmt: skip
    return 1 if strict else 0


def _announce(url: str) -> None:
    """The web viewer's URL on stdout (alone on its line, for scripts), how to stop it on
    stderr."""
    sys.stdout.write(url + "\n")
    sys.stdout.flush()
    print("tactile: view: serving on this machine only; open the URL above in a browser, "
          "Ctrl-C stops", file=sys.stderr)  # fmt: skip


def _same_path(a: str, b: str) -> bool:
    import os

    return os.path.realpath(a) == os.path.realpath(b)


def _estimate(args: argparse.Namespace) -> int:
    """``tactile estimate``: the JSON document on stdout; with ``--rrd`` also a recording
    of the same method's tracks over time (a second, sampled pass:
    :func:`tactile.beliefs.sample_beliefs`), checked before any work."""
    from tactile.estimation.command import estimate_file

    options = dict(length=args.length, ei=args.ei, mu=args.mu, fit_mu=args.fit_mu,
                   noise_force=args.noise_force, noise_moment=args.noise_moment)  # fmt: skip
    if args.rrd is not None:
        from tactile.recording import check_recording_path

        inputs = [a for a in (args.signals, args.scene) if a is not None]
        _check_output("--rrd", args.rrd, inputs)
        check_recording_path(args.rrd)
    doc = estimate_file(args.signals, method=args.method, scene_path=args.scene, **options)
    if args.rrd is not None:
        from tactile.beliefs import sample_beliefs
        from tactile.estimation.command import setup_for
        from tactile.estimation.methods import make
        from tactile.estimation.signals import read_signals
        from tactile.recording import write_estimates

        scene = None
        if args.scene is not None:
            from tactile.scene import load_scene

            scene = load_scene(args.scene)
        setup, frames = setup_for(read_signals(args.signals), scene=scene, **options)
        beliefs = sample_beliefs(make(args.method, setup), frames)
        write_estimates(args.rrd, frames, beliefs, scene=scene,
                        title=f"tactile estimate --method {args.method}")  # fmt: skip
    sys.stdout.write(json.dumps(doc) + "\n")
    return 0


def _bench_estimator(args: argparse.Namespace) -> int:
    """``tactile bench estimator``: outputs checked first, then the suite; the table on
    stdout, or the JSON document there (``--json``) or in a file (``--json OUT``)."""
    import os

    from tactile.bench.estimator import (
        DEFAULT_TIMEOUT,
        estimator_benchmark,
        format_estimator_report,
        load_factory,
    )
    from tactile.errors import check_positive

    if args.quick and args.suite == "standard":
        raise TactileInputError("--quick: contradicts --suite standard")
    timeout = DEFAULT_TIMEOUT if args.timeout is None else check_positive("--timeout", args.timeout)
    engine = _engine(args)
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
    from tactile.bench.suite import SUITES

    suite = SUITES[args.suite or ("quick" if args.quick else "standard")]
    suite = suite.scaled(sweeps=args.sweeps, draws=args.draws)
    doc = estimator_benchmark(factories, suite=suite, timeout=timeout, rrd=args.rrd,
                              engine=engine)  # fmt: skip
    text = json.dumps(doc, allow_nan=False) + "\n"
    if args.json == "-":
        sys.stdout.write(text)
        return 0
    if out is not None:
        from tactile.fileio import write_text

        write_text(out, text)
    sys.stdout.write(format_estimator_report(doc))
    return 0


class _Interrupted(KeyboardInterrupt):
    """SIGINT arrived (Ctrl-C): raised by the handler :func:`main` installs.

    A subclass, not :class:`KeyboardInterrupt` itself: the interpreter marks a bare
    :class:`KeyboardInterrupt` that leaves code run through its C API (``PyRun_String``,
    which some extension modules call while they are imported) as unhandled, even when
    it is caught later, and then ends the process by SIGINT at exit, whatever status
    :func:`main` returned."""


class _Terminated(BaseException):
    """SIGTERM arrived: raised by the handler :func:`main` installs. A
    :class:`BaseException`, like :class:`KeyboardInterrupt`, so that no ``except
    Exception`` on the way stops it."""


_RAISES = {signal.SIGINT: _Interrupted, signal.SIGTERM: _Terminated}


def _raise_for_signal(signum: int, frame: object) -> NoReturn:
    raise _RAISES[signal.Signals(signum)](signum)


@contextlib.contextmanager
def _signals_unwind() -> Iterator[None]:
    """Within: SIGINT and SIGTERM raise :class:`_Interrupted` and :class:`_Terminated`,
    so that the stack unwinds (atomic writes remove their temporary files) before the
    exit.

    A signal that the process inherited as ignored stays ignored (``nohup``, a background
    job). The exception of a signal handled inside a weakref callback or a ``__del__``
    (the import system has such callbacks) cannot propagate: the interpreter would print
    "Exception ignored" and go on. Instead the same signal is sent again
    :data:`_RESEND` s later, from another thread, to be handled where it can propagate.
    Only the main thread can set signal handlers; everything is restored on the way out.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for signum in _RAISES:
        if signal.getsignal(signum) is not signal.SIG_IGN:
            previous[signum] = signal.signal(signum, _raise_for_signal)
    unraisable = sys.unraisablehook
    resends: list[threading.Timer] = []

    def resend(info: Any) -> None:
        if not isinstance(info.exc_value, _Interrupted | _Terminated):
            unraisable(info)
            return
        # Not sent from here: a signal raised now would be handled inside this hook.
        timer = threading.Timer(_RESEND, _send_to_main_thread, (info.exc_value.args[0],))
        timer.daemon = True
        resends.append(timer)
        timer.start()

    sys.unraisablehook = resend
    try:
        yield
    finally:
        for timer in resends:
            timer.cancel()
        sys.unraisablehook = unraisable
        for signum, handler in previous.items():
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)


#: Seconds after which a signal whose exception could not propagate is sent again.
_RESEND = 0.05


def _send_to_main_thread(signum: int) -> None:
    import os

    if hasattr(signal, "pthread_kill"):
        signal.pthread_kill(threading.main_thread().ident or 0, signum)
    else:  # pragma: no cover - Windows
        os.kill(os.getpid(), signum)


def _fail(message: str, status: int) -> int:
    print(f"tactile: {message}", file=sys.stderr)
    return status


def _interrupted(status: int) -> int:
    """One line for an interrupt (SIGINT) or SIGTERM, at the start of a clean line."""
    from tactile.progress import end_line

    end_line(sys.stderr)
    return _fail("interrupted", status)


class _Stdout:
    """``sys.stdout`` while a command runs: an :class:`OSError` writing it (a full disk)
    is a :class:`~tactile.fileio.WriteError` naming ``<stdout>``. A
    :class:`BrokenPipeError` (the reader left) passes as it is."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        with _naming_stdout():
            return int(self._stream.write(text))

    def flush(self) -> None:
        with _naming_stdout():
            self._stream.flush()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


@contextlib.contextmanager
def _naming_stdout() -> Iterator[None]:
    from tactile.fileio import WriteError

    try:
        yield
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise WriteError(exc.errno, exc.strerror or str(exc), "<stdout>") from exc


@contextlib.contextmanager
def _stdout_named() -> Iterator[None]:
    """Within: ``sys.stdout`` is a :class:`_Stdout`; flushed at the end, so that a full
    disk shows here and not as a message of the interpreter at exit."""
    stream = sys.stdout
    sys.stdout = _Stdout(stream)
    try:
        yield
        sys.stdout.flush()
    finally:
        sys.stdout = stream


def _discard_stdout() -> None:
    """Point stdout at the null device: what is still buffered for a closed pipe or a full
    disk must not fail again when the interpreter flushes it at exit."""
    import os

    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def _os_reason(exc: OSError) -> str:
    """``PATH: REASON`` of an :class:`OSError` (its message alone if it names no path)."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    return f"{exc.filename}: {reason}" if exc.filename is not None else reason


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``tactile`` console script; returns the exit status.

    Every failure a user can cause is one line on stderr, never a traceback, and Python
    warnings are never shown:

    * bad input, an output that cannot be written (``cannot write PATH: REASON``) and an
      input that cannot be read or decoded: ``tactile: error: ...``, status 2;
    * an interrupt (SIGINT, Ctrl-C): ``tactile: interrupted``, status 130; SIGTERM the
      same, status 143. Both unwind the stack first, so no partial output and no
      temporary file stays (:mod:`tactile.fileio`);
    * stdout closed by its reader (``tactile ... | head``): nothing, status 141;
    * a Dask cluster that fails a run (:class:`tactile.cluster.ClusterError`):
      ``tactile: cluster: ...``, status 1.
    """
    from tactile.cluster import ClusterError
    from tactile.fileio import WriteError

    try:
        with _signals_unwind(), warnings.catch_warnings(), _stdout_named():
            warnings.simplefilter("ignore")  # library noise; user errors are typed errors
            status = _command(argv)
        return status
    except KeyboardInterrupt:
        return _interrupted(130)
    except _Terminated:
        return _interrupted(143)
    except TactileInputError as exc:
        return _fail(f"error: {exc}", 2)
    except SolverStalled as exc:
        return _fail(f"solver stalled: {exc}", 1)
    except ClusterError as exc:
        return _fail(f"cluster: {exc}", 1)
    except BrokenPipeError:
        _discard_stdout()
        return 141
    except WriteError as exc:
        if exc.filename == "<stdout>":
            _discard_stdout()
        return _fail(f"error: cannot write {exc.filename}: {exc.strerror}", 2)
    except OSError as exc:  # an input that cannot be read, a cache folder not writable
        return _fail(f"error: {_os_reason(exc)}", 2)
    except UnicodeDecodeError as exc:  # a binary file where text was expected
        return _fail(f"error: not UTF-8 text: {exc.reason} at byte {exc.start}", 2)


def _command(argv: Sequence[str] | None) -> int:
    """Parse ``argv`` and run the command; its exit status."""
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
        from tactile.recording import ViewerError, serve_web, view

        try:
            if args.web:
                return serve_web(args.file, ready=_announce)
            return view(args.file)
        except ViewerError as exc:  # not bad input: the file is fine, this machine is not
            return _fail(f"view: {exc}", 1)
    if args.command == "plot":
        from tactile.figures import plot_file

        inputs = [a for a in (args.signals, args.estimate, args.scene) if a is not None]
        _check_output("--out", args.out, inputs)
        plot_file(args.signals, args.out, estimate=args.estimate, scene=args.scene)
        return 0
    if args.command == "estimate":
        return _estimate(args)
    if args.command == "demo":
        from tactile.demo import demo_json, format_table, run_demo

        figure = None if args.no_figure else args.figure
        if figure is not None:
            _check_output("--figure", figure)
            if not args.no_recording and _same_path(figure, args.out):
                raise TactileInputError(f"--figure: the same file as --out, got {figure!r}")
        result = run_demo(None if args.no_recording else args.out, figure=figure)
        sys.stdout.write(json.dumps(demo_json(result)) + "\n" if args.json
                         else format_table(result) + "\n")  # fmt: skip
        return 0
    if args.command == "reproduce":
        from tactile.reproduce.runner import format_summary, run_reproduction

        if args.jobs is not None and args.workers is not None:
            raise TactileInputError("--jobs: the same as --workers; give one of them")
        if args.jobs is not None and args.jobs < 1:
            raise TactileInputError(f"--jobs: must be a positive integer, got {args.jobs!r}")
        report = run_reproduction(args.out, engine=_engine(args, args.jobs))
        print(format_summary(report))
        if not report.success:
            print(f"tactile: reproduce: {report.message}", file=sys.stderr)
            return 1
        return 0
    if args.counts and args.markdown is None:
        raise TactileInputError("--counts: only with --markdown")
    if args.markdown is not None:
        if args.target != "all":
            raise TactileInputError(f"--markdown: only for 'bench all', got {args.target!r}")
        if args.json is not None:
            raise TactileInputError("--markdown: give either --markdown or --json")
        _check_output("--markdown", args.markdown, args.counts)
    if args.target == "estimator":
        return _bench_estimator(args)
    for name in ("suite", "rrd", "timeout", "workers", "scheduler", "sweeps", "draws"):
        if getattr(args, name) is not None:
            raise TactileInputError(f"--{name}: only for 'bench estimator'")
    if args.estimator:
        raise TactileInputError("--estimator: only for 'bench estimator'")
    if args.json not in (None, "-"):
        raise TactileInputError(f"--json: 'bench {args.target} --json' prints to stdout and "
                                f"takes no file, got {args.json!r}")  # fmt: skip
    from tactile.bench import run_bench

    return run_bench(args.target, as_json=args.json is not None, quick=args.quick,
                     markdown=args.markdown, counts=args.counts)  # fmt: skip


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
