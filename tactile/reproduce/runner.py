"""Run the reproduction: every case of every figure as one task each, then the files.

:func:`run_reproduction` computes all cases of all registered figures
(:data:`tactile.reproduce.FIGURES`) as tasks of one :class:`tactile.cluster.Engine`
(in this process by default, or on a Dask cluster); a case shared by several figures
(same compute function, equal case) is computed once. It then writes, per figure, the
CSV tables and the PNG, and finally ``REPRODUCTION.md`` (the claims table and the
corrections to the paper's equations, :func:`render_markdown`). Every file is written
atomically (a temporary file in the same directory, then :func:`os.replace`), so a crash
never leaves a truncated file that looks complete. The files are written once every case
is computed: an interrupt (SIGINT) or an exception such as the one
:func:`tactile.cli.main` raises for SIGTERM while the cases are computed writes none,
and cancels the cluster's tasks (:func:`tactile.cluster.map_tasks`).

CSV names: a table ``name`` of figure ``figNN`` goes to ``name.csv`` if ``name`` starts
with ``figNN``, else to ``figNN_name.csv``.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TextIO

from tactile.cluster import SERIAL, Engine, map_tasks
from tactile.errors import TactileInputError
from tactile.fileio import write_csv, write_text
from tactile.progress import Progress
from tactile.reproduce import Claim, Figure

__all__ = [
    "RunReport",
    "run_reproduction",
    "render_markdown",
    "write_csv",
    "write_text",
]

MARKDOWN = "REPRODUCTION.md"


@dataclass(frozen=True)
class RunReport:
    """What a reproduction run did.

    Attributes
    ----------
    success : bool
        Every figure was computed and written.
    message : str
        ``"completed"`` or what failed.
    out : pathlib.Path
        Output directory.
    files : tuple of pathlib.Path
        Every file written, in order.
    claims : tuple of Claim
        The claims table.
    failed : tuple of str
        Names of figures that could not be produced.
    seconds : float
        Wall time of the run.
    errors : dict of str
        Why each failed figure failed.
    """

    success: bool
    message: str
    out: pathlib.Path
    files: tuple[pathlib.Path, ...] = ()
    claims: tuple[Claim, ...] = ()
    failed: tuple[str, ...] = ()
    seconds: float = 0.0
    errors: dict[str, str] = field(default_factory=dict)


def _check_out(out: str | os.PathLike[str]) -> pathlib.Path:
    """Create the output directory if needed and check that it is writable."""
    if not os.fspath(out):
        raise TactileInputError(f"--out: must be a directory path, got {out!r}")
    path = pathlib.Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TactileInputError(f"--out: cannot create directory {str(path)!r}: {exc}") from None
    if not path.is_dir():
        raise TactileInputError(f"--out: not a directory: {str(path)!r}")
    probe = path / f".tactile-write-test-{os.getpid()}"
    try:
        probe.write_bytes(b"")
    except OSError as exc:
        raise TactileInputError(f"--out: directory not writable: {str(path)!r}: {exc}") from None
    finally:  # also on an interrupt
        with contextlib.suppress(OSError):
            probe.unlink()
    return path


# -- atomic writers ----------------------------------------------------------------------


def _csv_name(figure: str, table: str) -> str:
    return f"{table}.csv" if table.startswith(figure) else f"{figure}_{table}.csv"


# -- computing -----------------------------------------------------------------------------


def _key(fig: Figure, case: object) -> tuple[Any, ...]:
    """Identity of a task: the same compute function on an equal case is computed once."""
    fn = fig.compute
    ident = (getattr(fn, "__module__", ""), getattr(fn, "__qualname__", repr(fn)))
    try:
        hash(case)
    except TypeError:
        return (*ident, id(case))
    return (*ident, type(case).__qualname__, case)


def _compute_all(
    figures: Sequence[Figure], cluster: Any, progress: Progress
) -> tuple[dict[tuple[Any, ...], Any], dict[tuple[Any, ...], str]]:
    """Run every distinct task; returns results and error messages by task key."""
    tasks: dict[tuple[Any, ...], tuple[Callable[[Any], dict[str, Any]], object]] = {}
    for fig in figures:
        for case in fig.cases:
            tasks.setdefault(_key(fig, case), (fig.compute, case))
    progress.total = len(tasks)
    results: dict[tuple[Any, ...], Any] = {}
    errors: dict[tuple[Any, ...], str] = {}
    for key, (ok, value) in zip(tasks, map_tasks(cluster, _compute, list(tasks.values()),
                                                 progress=progress), strict=True):  # fmt: skip
        (results if ok else errors)[key] = value
    return results, errors


def _compute(task: tuple[Callable[[Any], dict[str, Any]], object]) -> tuple[bool, Any]:
    """One case ``(compute, case)``: ``(True, compute(case))``, or ``(False, why)`` if it
    raised, which is reported with its figure."""
    compute, case = task
    try:
        return True, compute(case)
    except Exception as exc:  # noqa: BLE001 - reported per figure
        return False, f"{type(exc).__name__}: {exc}"


# -- the run -------------------------------------------------------------------------------


def run_reproduction(
    out: str | os.PathLike[str],
    *,
    engine: Engine = SERIAL,
    figures: Sequence[Figure] | None = None,
    progress: bool | None = None,
    stream: TextIO | None = None,
) -> RunReport:
    """Regenerate the figures: CSV + PNG per figure, then ``REPRODUCTION.md``.

    Parameters
    ----------
    out : str or path-like
        Output directory (created if missing).
    engine : tactile.cluster.Engine
        Where the cases are computed (default: in this process); opened once the figures
        are imported.
    figures : sequence of Figure, optional
        The figures to produce (default: every figure module that imports, see
        :func:`tactile.reproduce.import_figures`; a skipped module is noted on stderr and
        in ``REPRODUCTION.md``).
    progress : bool, optional
        Show progress on ``stream``; default: only if ``stream`` is a terminal.
    stream : file, optional
        Where progress goes (default ``sys.stderr``).

    Returns
    -------
    RunReport
        ``success`` is False if any figure failed: its remaining files are not written
        (those already written are complete) and ``REPRODUCTION.md`` names it.

    Raises
    ------
    TactileInputError
        If ``out`` is not a writable directory (checked before anything is computed), or
        the engine's scheduler does not answer (:meth:`tactile.cluster.Engine.open`).
    """
    start = time.perf_counter()
    path = _check_out(out)
    skipped: dict[str, str] = {}
    if figures is None:
        from tactile.reproduce import import_figures

        figures, skipped = import_figures()
        for name, why in skipped.items():
            print(f"tactile reproduce: skipping {name}: {why}", file=sys.stderr)
    bar = Progress("reproduce", 0, stream, progress)
    with engine.open() as cluster:
        try:
            results, task_errors = _compute_all(figures, cluster, bar)
        finally:
            bar.close()
    files: list[pathlib.Path] = []
    claims: list[Claim] = []
    errors: dict[str, str] = {}
    produced: list[tuple[Figure, list[str]]] = []
    from tactile.figures import Canvas

    for fig in figures:
        keys = [_key(fig, case) for case in fig.cases]
        bad = [task_errors[k] for k in keys if k in task_errors]
        if bad:
            errors[fig.name] = f"compute failed: {bad[0]}"
            continue
        per_case = [results[k] for k in keys]
        try:
            names = []
            for name, table in fig.tables(per_case).items():
                files.append(write_csv(path / _csv_name(fig.name, name), table))
                names.append(files[-1].name)
            canvas = Canvas(path)
            fig.plot(per_case, canvas)
            files.extend(canvas.written)
            names.extend(p.name for p in canvas.written)
            claims.extend(fig.claims(per_case))
        except Exception as exc:  # noqa: BLE001 - one broken figure must not stop the rest
            errors[fig.name] = f"{type(exc).__name__}: {exc}"
            continue
        produced.append((fig, names))
    text = render_markdown(produced, claims, {**errors, **skipped})
    files.append(write_text(path / MARKDOWN, text))
    ok = not errors
    message = "completed" if ok else "failed: " + "; ".join(f"{k}: {v}" for k, v in errors.items())
    return RunReport(
        ok,
        message,
        path,
        tuple(files),
        tuple(claims),
        tuple(errors),
        time.perf_counter() - start,
        errors,
    )


# -- REPRODUCTION.md -------------------------------------------------------------------------

_HEADER = """\
# Reproduction of the seed paper

"Frictional Detachment Between Slender Whisker and Round Obstacle" (J. Appl. Mech. 2020).
This file is generated by `tactile reproduce` (do not edit it by hand):

```
tactile reproduce --out reproduction && cp reproduction/REPRODUCTION.md .
```

Each figure below is written to the output directory as a PNG plus the CSV tables behind
it. Axes use the paper's normalisation: displacement in `L` (base to first contact),
angles in rad, forces in `EI/L^2`, moments, work and energies in `EI/L` (that is, `W L/EI`;
see the last correction below). Signs follow tactile's conventions (README): the whisker
bends clockwise, so `M < 0` and, early on, `Fy < 0`; the paper plots magnitudes. Unless
stated, `L_w/L = 3`.

"End of contact" (the paper's "passed the obstacle") is the last quasi-static state: in
translation the tip leaves the post after pull-off, in rotation the branch folds
(slip-off). The claims table compares the paper's statements with numbers computed by this
run; where a claim fails we say so with our number.
"""

_CORRECTIONS = r"""
## Corrections to the paper's equations

Derivations are in the paper's frame (Eqs. 1-2: the contact point is
`c + R nu(theta_obj)`, so the disk lies on the whisker's right; tactile works in the mirror
image, disk on the left, `F = -N nu + T t`). Tangent `t(theta) = (cos theta, sin theta)`,
normal `nu(theta) = (-sin theta, cos theta)`; `F` is the contact force on the whisker.

### Eq. 3b: the sign of `F_x / F_y`

The disk pushes the whisker away from itself, along `+nu(theta_obj)`, and friction acts
along the tangent: `F = N nu(theta_obj) + T t(theta_obj)` with `T/N = tan phi_0` (Eq. 3c).
Since `t(theta + a) = cos a t(theta) + sin a nu(theta)`, this is
`F = |F| t(theta_obj + pi/2 - phi_0)` (`cos a = T/|F| = sin phi_0`,
`sin a = N/|F| = cos phi_0`). With `omega = theta_obj - phi_0` (Eq. 4),
`F = |F| t(omega + pi/2) = |F| (-sin omega, cos omega)`, so

    F_x / F_y = -tan omega        (the paper's Eq. 3b has tan omega).

The same holds for the force on the obstacle (both components flip). Eq. 6,
`M(s) = F_y (x_obj - x) - F_x (y_obj - y)`, is the moment of this `F` and is consistent
with the corrected sign.

### Eq. 8f with friction

Differentiating Eq. 6 with Eqs. 5 and 7, `EI theta'' = F_x sin theta - F_y cos theta
= -|F| cos(theta - omega)`. Multiplying by `theta'` and integrating, with zero moment at the
contact (`theta'(s_obj) = 0`, the whisker beyond the contact is unloaded):

    EI theta'^2 / 2 = T - F . t(theta) = |F| [sin phi_0 + sin(omega - theta)].

The constant is the tangential (friction) force `T = F . t(theta_obj) = |F| sin phi_0`.
With `alpha = |F| L^2 / (2 EI)` this is Eq. 8a with `g = sin phi_0` (which the paper's
Eq. 8e is, after simplification) but

    f(theta_obj, phi_0, t) = sin(theta_obj - phi_0) cos t - cos(theta_obj - phi_0) sin t
                           = sin(omega - t),

not `sin(theta_obj - t)` (Eq. 8f). The paper's `g + f` equals `sin phi_0` at
`t = theta_obj`, so its curvature at the contact is not zero unless `phi_0 = 0`; the two
agree only without friction.

### Boundary conditions in rotation

The paper lists `theta(0) = theta_0` and `y(s_obj)` only. The unknowns are the load
`|F|` (or `alpha`), its direction `omega`, the contact arc length `s_obj` and the contact
angle `theta_obj`, plus the integration constants of Eqs. 7 and of the second-order
equation for `theta`: eight in all. A well-posed problem needs seven conditions plus the
friction law, as in translation:

    s = 0:      x(0) = 0,  y(0) = 0,  theta(0) = theta_0
    s = s_obj:  x(s_obj) = x_cen - m L sin theta_obj,  y(s_obj) = y_cen + m L cos theta_obj,
                theta(s_obj) = theta_obj,  theta'(s_obj) = 0  (zero moment at the contact),

with the friction law `omega = theta_obj - phi_0`, `tan phi_0 = mu` while sliding.
The base is pinned at the centre of rotation; Eq. 8 builds in only `theta'(s_obj) = 0`.

### Energy normalisation

Work and energy have the dimension of force x length, `EI` of force x length^2, so
energy divided by `EI L` has dimension 1/length^2. The dimensionless work is
`W / (EI/L) = W L / EI` (and `U L / EI`, `U_f L / EI`); that is what the paper's Figs. 6-7
must show, and what ours show.
"""


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _holds(value: bool | None) -> str:
    return {True: "yes", False: "**no**", None: "n/a"}[value]


def render_markdown(
    produced: Sequence[tuple[Figure, Sequence[str]]],
    claims: Sequence[Claim],
    errors: dict[str, str] | None = None,
) -> str:
    """The text of ``REPRODUCTION.md``.

    Parameters
    ----------
    produced : sequence of (Figure, file names)
        The figures written and their files.
    claims : sequence of Claim
        Rows of the claims table (computed).
    errors : dict, optional
        Figures (or figure modules) that failed, with why.

    Returns
    -------
    str
        Markdown; deterministic for given inputs (no times, no paths).
    """
    lines = [_HEADER, "## Figures", "", "| figure | what | files |", "|---|---|---|"]
    for fig, names in produced:
        files = ", ".join(f"`{n}`" for n in names)
        lines.append(f"| {fig.name} | {_md_cell(fig.title)} | {files} |")
    for name, why in (errors or {}).items():
        lines.append(f"| {name} | **not produced**: {_md_cell(why)} | |")
    done = {fig.name for fig, _ in produced}
    sketches = [n for n in ("fig01", "fig02", "fig12") if n not in done]
    lines += [
        "",
        f"Not reproduced: {', '.join(sketches)} (sketches); fig03 (the paper's FE mesh study) "
        "and the FE curves of Fig. 4, which need the paper's ABAQUS model (fig04 compares "
        "our fast path with tactile's independent reference path instead).",
        "",
        "## Claims",
        "",
        "| § | the paper says | ours | holds | note |",
        "|---|---|---|---|---|",
    ]
    for c in claims:
        lines.append(
            f"| {c.section} | {_md_cell(c.quote)} | {_md_cell(c.ours)} | {_holds(c.holds)} "
            f"| {_md_cell(c.note)} |"
        )
    n_yes = sum(c.holds is True for c in claims)
    n_no = sum(c.holds is False for c in claims)
    n_na = len(claims) - n_yes - n_no
    lines += ["", f"{n_yes} hold, {n_no} do not, {n_na} not assessable.", _CORRECTIONS]
    return "\n".join(lines).rstrip() + "\n"


def format_summary(report: RunReport) -> str:
    """A one-screen plain-text summary of a run (for the CLI)."""
    lines = [
        f"tactile reproduce: {report.message} in {report.seconds:.1f} s, "
        f"{len(report.files)} files in {report.out}"
    ]
    lines += [f"  {p.name}" for p in report.files]
    return "\n".join(lines)
