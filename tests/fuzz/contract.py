"""The contract every fuzz case is held to, and the count of how the cases ended.

A case ends in exactly one of two ways:

* a valid result: the CLI exits 0 and writes its output files (and prints one strict
  JSON document for ``contact``, ``sweep`` and ``estimate``), or the API call returns;
* a typed rejection: the CLI exits 2 (1 only for a documented solver failure) with
  exactly one line on stderr starting ``tactile: ``, or the API raises
  :class:`~tactile.errors.TactileInputError` or :class:`TypeError` whose message is one
  line naming the argument.

Either way no exception escapes, no warning is issued (warnings are errors during the
call), no input file changes, no ``.*.tmp`` file is left, and a rejected case leaves
every output path as it found it. A case runs with its address space capped at
:data:`MEMORY_HEADROOM` beyond the process's and its time at :data:`CASE_SECONDS`, so that
an input that makes the code allocate gigabytes or spin ends as a finding (a
``MemoryError``, a :class:`CaseTimeout`) instead of exhausting the machine.
"""

from __future__ import annotations

import contextlib
import enum
import hashlib
import json
import math
import os
import pathlib
import resource
import signal
import stat
import tempfile
import warnings
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

from hypothesis import HealthCheck, Phase, settings

from tactile.errors import TactileInputError
from tests.strategies import run_cli

__all__ = [
    "COUNTS", "Expect", "Reached", "cli_case", "api_case", "path_state", "memory_cap",
    "fresh_directory", "CaseTimeout", "time_limit", "fuzz_settings",
]  # fmt: skip

#: Outcomes of the cases run in this process, by kind (``"cli valid"``, ``"cli exit 2"``,
#: ``"api TypeError"``, ``"broken"``, ...). The fixture in conftest.py reports them.
COUNTS: Counter[str] = Counter()

#: The commands whose stdout on success is one JSON document.
JSON_COMMANDS = {"contact", "sweep", "estimate"}

#: Exit status 1 is documented only for these stderr lines.
STATUS_1_LINES = ("tactile: solver", "tactile: sweep: ", "tactile: reproduce: ")

#: Bytes of address space a case may add to the process's (every case is tiny).
MEMORY_HEADROOM = 3 << 29

#: Wall-clock seconds a case may take (a tiny case takes well under one; a frame's own
#: budget, tactile.simulate.FRAME_BUDGET, is 10).
CASE_SECONDS = 30.0


class Expect(enum.Enum):
    """What a case's input deserves: either outcome, or only one of them."""

    EITHER = "either"
    VALID = "valid"
    REJECT = "reject"


class Reached(Exception):
    """Raised in place of a heavy command's work (a benchmark, the demo's sweep, the
    reproduction, the viewer): the arguments were accepted."""


@contextlib.contextmanager
def memory_cap(headroom: int = MEMORY_HEADROOM) -> Iterator[None]:
    """Cap the address space at ``headroom`` bytes beyond what the process has mapped."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm", encoding="ascii") as f:
        mapped = int(f.read().split()[0]) * resource.getpagesize()
    cap = mapped + headroom
    if soft != resource.RLIM_INFINITY:
        cap = min(cap, soft)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


@contextlib.contextmanager
def fresh_directory(root: str | os.PathLike[str]) -> Iterator[pathlib.Path]:
    """A new directory under ``root`` for one hypothesis example: the current directory
    while it runs, removed after."""
    with tempfile.TemporaryDirectory(dir=root) as d, contextlib.chdir(d):
        yield pathlib.Path(d)


def fuzz_settings(examples: int) -> settings:
    """Hypothesis settings of the harness: ``examples`` examples, reproducible (derandomised,
    no database), no deadline, and no shrinking: a failing example is reported as drawn,
    since shrinking would re-run a slow one many times over."""
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        phases=(Phase.explicit, Phase.generate),
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    )


class CaseTimeout(BaseException):
    """A case ran past :data:`CASE_SECONDS` (a ``BaseException``, so that no ``except
    Exception`` in the code under test swallows it)."""


@contextlib.contextmanager
def time_limit(seconds: float = CASE_SECONDS) -> Iterator[None]:
    """Raise :class:`CaseTimeout` in the main thread after ``seconds`` of wall time."""

    def expire(signum: int, frame: object) -> None:
        raise CaseTimeout(f"took longer than {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def path_state(path: str | os.PathLike[str]) -> tuple[Any, ...] | None:
    """What is at ``path`` (not following a final symbolic link): ``None`` if nothing,
    else the kind with the content's hash, the link's target, or the device number."""
    try:
        st = os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as err:  # a name too long, a loop of links
        return ("unreachable", err.errno)
    if stat.S_ISLNK(st.st_mode):
        real = os.path.realpath(path)
        inner = None if os.path.islink(real) else path_state(real)  # a loop: no end
        return ("link", os.readlink(path), inner)
    if stat.S_ISREG(st.st_mode):
        return ("file", hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest())
    if stat.S_ISDIR(st.st_mode):
        return ("dir", tuple(sorted(os.listdir(path))))
    if stat.S_ISCHR(st.st_mode):
        return ("char", st.st_rdev)
    return ("other", stat.S_IFMT(st.st_mode))


def _temp_files(dirs: Iterable[pathlib.Path]) -> set[pathlib.Path]:
    return {p for d in dirs if d.is_dir() for p in d.glob(".*.tmp")}


def _listing(d: pathlib.Path) -> set[str]:
    try:
        return set(os.listdir(d))
    except OSError:
        return set()


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[-1] if text else ''}"


def _strict_json(text: str) -> bool:
    def refuse(word: str) -> float:
        raise ValueError(word)

    try:
        json.loads(text, parse_constant=refuse)
    except ValueError:
        return False
    return text.count("\n") == 1 and text.endswith("\n")


def _written(path: str) -> bool:
    real = os.path.realpath(path)
    return os.path.isfile(real) and os.path.getsize(real) > 0


def cli_case(
    argv: Sequence[str],
    *,
    inputs: Iterable[str | os.PathLike[str]] = (),
    outputs: Iterable[str] = (),
    expect: Expect = Expect.EITHER,
    watch: Iterable[str | os.PathLike[str]] = (),
) -> str:
    """Run ``tactile argv`` in this process and check the contract (module docstring).

    Parameters
    ----------
    argv : sequence of str
        The arguments after ``tactile``.
    inputs : paths
        Files the command reads: they must not change.
    outputs : paths
        Files the command writes: written on success, left as they were on rejection.
    expect : Expect
        Whether the input deserves a valid result, a rejection, or either.
    watch : paths
        Further directories where no ``.*.tmp`` file may be left (the outputs' directories
        and the current directory are watched anyway).

    Returns
    -------
    str
        The outcome counted: ``"valid"``, ``"accepted"`` (a heavy command's work was
        reached), ``"exit 2"`` or ``"exit 1"``.
    """
    argv = list(argv)
    inputs, outputs = [os.fspath(p) for p in inputs], list(outputs)
    dirs = {pathlib.Path.cwd(), *(pathlib.Path(p) for p in watch)}
    for p in filter(None, outputs):  # where the output goes, and where a link takes it
        dirs |= {pathlib.Path(os.path.abspath(p)).parent, pathlib.Path(os.path.realpath(p)).parent}
    read_before = {p: path_state(p) for p in inputs}
    out_before = {p: path_state(p) for p in outputs}
    temps_before = _temp_files(dirs)
    listed_before = {d: _listing(d) for d in dirs}
    problems: list[str] = []
    status: int | str
    out = err = ""
    with warnings.catch_warnings(), memory_cap():
        warnings.simplefilter("error")
        try:
            with time_limit():
                status, out, err = run_cli(argv)
        except Reached:
            status = "accepted"
        except (Exception, CaseTimeout) as exc:  # noqa: BLE001 - an escape is the finding
            status = "traceback"
            problems.append(f"exception escaped: {_first_line(exc)}")
    lines = err.strip().splitlines()
    if "Traceback" in err or "Warning" in err:
        problems.append(f"stderr has a traceback or warning: {err.strip()[-200:]!r}")
    if status == 0:
        command = argv[0] if argv else ""
        if command in JSON_COMMANDS and not {"-h", "--help"} & set(argv):
            if not _strict_json(out):
                problems.append(f"stdout is not one strict JSON document: {out[:120]!r}")
        for p in outputs:
            if not _written(p):
                problems.append(f"exit 0 but output {p!r} not written")
        if any(not line.startswith("tactile") for line in lines):
            problems.append(f"exit 0 with stray stderr: {err.strip()[:200]!r}")
    elif status in (1, 2):
        if len(lines) != 1 or not lines[0].startswith("tactile: "):
            problems.append(f"exit {status} without one 'tactile: ' line: {err.strip()[:300]!r}")
        elif status == 1 and not lines[0].startswith(STATUS_1_LINES):
            problems.append(f"exit 1 for an undocumented failure: {lines[0]!r}")
    elif status not in ("accepted", "traceback"):
        problems.append(f"exit status {status!r}: {err.strip()[:200]!r}")
    if status not in (0, "accepted"):
        for p in outputs:
            if path_state(p) != out_before[p]:
                problems.append(f"failed but output {p!r} changed")
        new = sorted(n for d in dirs for n in _listing(d) - listed_before[d] if n[:1] != ".")
        if new:
            problems.append(f"failed but left new files: {new}")
    accepted = status in (0, "accepted")
    if expect is Expect.REJECT and accepted:
        problems.append("bad input accepted" + (" (the work started)" if status != 0 else ""))
    if expect is Expect.VALID and status in (1, 2):
        problems.append(f"valid input rejected: {lines[0] if lines else ''!r}")
    left = _temp_files(dirs) - temps_before
    if left:
        problems.append(f"temporary files left: {sorted(p.name for p in left)}")
    for p, before in read_before.items():
        if path_state(p) != before:
            problems.append(f"input {p!r} modified")
    outcome = {0: "valid", 1: "exit 1", 2: "exit 2"}.get(status, str(status))  # type: ignore[call-overload]
    COUNTS["broken" if problems else f"cli {outcome}"] += 1
    assert not problems, f"tactile {argv}: " + "; ".join(problems)
    return outcome


def api_case(
    call: Callable[[], object],
    *,
    names: str | Sequence[str] = (),
    expect: Expect = Expect.EITHER,
    check: Callable[[object], str | None] | None = None,
    label: str = "",
) -> str:
    """Call ``call()`` with warnings as errors and check the contract (module docstring).

    Parameters
    ----------
    call : callable
        The API call of the case.
    names : str or sequence of str
        A rejection's message must name one of these (the argument, or the field).
    expect : Expect
        Whether the input deserves a return, a rejection, or either.
    check : callable, optional
        Applied to a returned value: a problem's description, or ``None``.
    label : str
        The case, as its failure message shows it.

    Returns
    -------
    str
        The outcome counted: ``"valid"``, ``"TactileInputError"`` or ``"TypeError"``.
    """
    names = (names,) if isinstance(names, str) else tuple(names)
    problems: list[str] = []
    outcome = "valid"
    with warnings.catch_warnings(), memory_cap():
        warnings.simplefilter("error")
        try:
            with time_limit():
                value = call()
        except (TactileInputError, TypeError) as exc:
            outcome = "TactileInputError" if isinstance(exc, TactileInputError) else "TypeError"
            message = str(exc)
            if not message or "\n" in message:
                problems.append(f"{type(exc).__name__} message not one line: {message!r}")
            if names and not any(n in message for n in names):
                problems.append(f"{type(exc).__name__} names none of {names}: {message!r}")
            if expect is Expect.VALID:
                problems.append(f"valid input rejected: {type(exc).__name__}: {message}")
        except (Exception, CaseTimeout) as exc:  # noqa: BLE001 - any other is the finding
            outcome = "other"
            problems.append(f"raised {_first_line(exc)}")
        else:
            if expect is Expect.REJECT:
                problems.append(f"bad input accepted, returned {_short(value)}")
            elif check is not None and (why := check(value)):
                problems.append(why)
    COUNTS["broken" if problems else f"api {outcome}"] += 1
    assert not problems, f"{label}: " + "; ".join(problems)
    return outcome


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) < 120 else text[:117] + "..."


def finite(value: float) -> bool:
    """Whether ``value`` is a finite float (for ``check`` callables)."""
    return isinstance(value, float) and math.isfinite(value)
