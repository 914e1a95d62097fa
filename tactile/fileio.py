"""Atomic file output: a crash never leaves a truncated file that looks complete.

Every writer goes through :func:`atomic_path`: the content is written to a temporary file
in the destination's directory and moved into place with :func:`os.replace`, so a reader
sees the older complete version or the new complete one, never a part. A destination that
exists and is neither a regular file nor a directory (a device such as ``/dev/null``, a
FIFO) cannot be replaced: it is written directly.

Temporary files
---------------
The temporary file of ``DIR/NAME`` is ``DIR/.NAME.PID.XXXXXXXX.tmp``: ``PID`` is the id of
the writing process, ``XXXXXXXX`` eight random hexadecimal digits. An exception, an
interrupt (SIGINT) or SIGTERM (which :func:`tactile.cli.main` turns into an exception)
removes it on the way out. A process killed by SIGKILL, or a machine that loses power,
cannot: its temporary file stays. The next atomic write to the same destination removes
the temporary files of that destination whose process has exited (checked with
``os.kill(pid, 0)``); it leaves alone those of live processes, those of other destinations
and every file that does not match the pattern exactly. The check is meaningful on one
machine only: a folder shared by several machines over a network can hold the live
temporary file of a process on another machine.

Errors
------
Every :class:`OSError` met while writing (disk full, permission denied, a directory as the
destination, a missing folder) is raised as :class:`WriteError`, whose ``filename`` is the
destination and ``strerror`` the reason.

Reading
-------
:func:`read_json` reads the JSON inputs (an estimate, test counts): a file that cannot be
read, is not UTF-8 or is not JSON is one :class:`tactile.errors.TactileInputError` line
naming the option it came from.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import pathlib
import re
import stat
from collections.abc import Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    import numpy as np

    #: Columns by name (sequences or arrays of equal length), or a structured array.
    Table = Mapping[str, Sequence[Any] | np.ndarray] | np.ndarray

__all__ = ["WriteError", "atomic_path", "temporary_name", "write_text", "write_csv", "write_table",
           "read_json"]


class WriteError(OSError):
    """An output could not be written.

    ``filename`` is the destination (not the temporary file), ``strerror`` the reason and
    ``errno`` the error number of the :class:`OSError` that caused it.
    """


def temporary_name(name: str, pid: int, token: str) -> str:
    """The name of a temporary file of destination ``name``: ``.NAME.PID.TOKEN.tmp``.

    Parameters
    ----------
    name : str
        The destination's file name (no folder).
    pid : int
        Id of the writing process.
    token : str
        Eight hexadecimal digits, random.

    Returns
    -------
    str
    """
    return f".{name}.{pid}.{token}.tmp"


def _temporary_pattern(name: str) -> re.Pattern[str]:
    """Matches exactly the temporary names of destination ``name``; group 1 is the pid."""
    return re.compile(re.escape(f".{name}.") + r"([0-9]{1,10})\.[0-9a-f]{8}\.tmp")


def _alive(pid: int) -> bool:
    """Whether a process ``pid`` exists (one of another user counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True  # exists but not ours, or not a pid this system has: leave it alone
    return True


def _remove_stale(final: pathlib.Path) -> None:
    """Remove the temporary files of ``final`` left by processes that have exited."""
    pattern = _temporary_pattern(final.name)
    with contextlib.suppress(OSError), os.scandir(final.parent) as entries:
        for entry in entries:
            match = pattern.fullmatch(entry.name)
            if match is None or _alive(int(match.group(1))):
                continue
            with contextlib.suppress(OSError):
                if entry.is_file(follow_symlinks=False):
                    os.unlink(entry.path)


def _create_temporary(final: pathlib.Path) -> pathlib.Path:
    """Create an empty private temporary file for ``final`` in its folder."""
    while True:
        tmp = final.parent / temporary_name(final.name, os.getpid(), os.urandom(4).hex())
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp


def _write_error(exc: OSError, path: str | os.PathLike[str]) -> WriteError:
    reason = exc.strerror or str(exc) or type(exc).__name__
    return WriteError(exc.errno, reason, os.fspath(path))


def _is_special(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` exists and is neither a regular file nor a directory."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[pathlib.Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left untouched (an
    older complete version, or nothing). A ``path`` that is a symbolic link is written
    through: the file it points to is replaced, the link stays. A ``path`` that is a
    device or a FIFO is yielded itself, to be written directly. Temporary files of
    ``path`` left by processes that have exited are removed first (module docstring).

    Parameters
    ----------
    path : str or path-like
        Final destination.

    Yields
    ------
    pathlib.Path
        Where to write the content.

    Raises
    ------
    WriteError
        For any :class:`OSError` while creating, writing or moving the file, naming
        ``path`` (a :class:`BrokenPipeError` of a pipe written directly passes as it is).
    """
    if _is_special(path):
        try:
            yield pathlib.Path(path)
        except BrokenPipeError:
            raise  # a FIFO or pipe whose reader left: not an error of the destination
        except OSError as exc:
            raise _write_error(exc, path) from exc
        return
    final = pathlib.Path(os.path.realpath(path))  # through a symbolic link, not over it
    _remove_stale(final)
    try:
        tmp = _create_temporary(final)
    except OSError as exc:
        raise _write_error(exc, path) from exc
    try:
        yield tmp
        # The temporary file is private (0600); the output gets the usual mode instead.
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, final)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, WriteError):
            raise _write_error(exc, path) from exc
        raise


def _umask() -> int:
    """The process's umask (reading it means setting it, so it is set straight back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | os.PathLike[str], text: str) -> pathlib.Path:
    """Write ``text`` to ``path`` atomically (temporary file, then :func:`os.replace`).

    Parameters
    ----------
    path : str or path-like
        Destination.
    text : str
        Content (UTF-8).

    Returns
    -------
    pathlib.Path
        The destination.
    """
    final = pathlib.Path(path)
    with atomic_path(final) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return final


def _cell(value: Any) -> Any:
    import numpy as np

    if isinstance(value, float | np.floating):
        return "" if value != value else repr(float(value))  # NaN: an empty cell
    if isinstance(value, bool | np.bool_):
        return str(bool(value)).lower()
    return value


def write_csv(path: str | os.PathLike[str], table: Table) -> pathlib.Path:
    """Write a table of equal-length columns as CSV (:func:`write_table`), atomically.

    Parameters
    ----------
    path : str or path-like
        Destination.
    table : dict of sequences or arrays, or structured ndarray
        Columns by name.

    Returns
    -------
    pathlib.Path
        The destination.
    """
    final = pathlib.Path(path)
    with atomic_path(final) as tmp, open(tmp, "w", encoding="utf-8", newline="") as f:
        write_table(f, table)
    return final


#: Rows converted to text at a time by :func:`write_table`: its memory is bounded by a
#: chunk, not by the table.
CSV_CHUNK = 65536


def write_table(f: TextIO, table: Table, *, header: bool = True) -> None:
    """Write a table of equal-length columns as CSV text to an open file, in chunks of
    :data:`CSV_CHUNK` rows.

    Parameters
    ----------
    f : text file
        Open for writing.
    table : dict of sequences or arrays, or structured ndarray
        Columns by name. Floats are written with full precision (``repr``); NaN (no
        value) as an empty cell.
    header : bool
        Write the header row first (``False``: more rows of a table already begun).

    Raises
    ------
    ValueError
        If the columns differ in length.
    """
    import numpy as np  # here: importing this module (for WriteError) stays light

    if isinstance(table, np.ndarray):
        if table.dtype.names is None:
            raise ValueError("an ndarray table must be structured (named columns)")
        table = {name: table[name] for name in table.dtype.names}
    lengths = {k: len(v) for k, v in table.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"columns differ in length: {lengths}")
    n = next(iter(lengths.values()), 0)
    writer = csv.writer(f, lineterminator="\n")
    if header:
        writer.writerow(table)
    for start in range(0, n, CSV_CHUNK):
        chunk = [
            np.asarray(v[start : start + CSV_CHUNK]).tolist()
            if isinstance(v, np.ndarray)
            else list(v[start : start + CSV_CHUNK])
            for v in table.values()
        ]
        writer.writerows([_cell(v) for v in row] for row in zip(*chunk, strict=True))


def read_json(path: str | os.PathLike[str], field: str) -> Any:
    """The JSON document in ``path``.

    Parameters
    ----------
    path : str or path-like
        The file (UTF-8).
    field : str
        The option it came from, which the messages name (``--estimate``).

    Returns
    -------
    object
        The document.

    Raises
    ------
    TactileInputError
        If the file cannot be read, is not UTF-8, is not JSON or is nested too deeply to
        parse.
    """
    from tactile.errors import TactileInputError

    name = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as err:
        raise TactileInputError(f"{field}: cannot read {name!r}: "
                                f"{err.strerror or err}") from None  # fmt: skip
    except UnicodeDecodeError:
        raise TactileInputError(f"{field}: not UTF-8 text: {name!r}") from None
    except json.JSONDecodeError as err:
        raise TactileInputError(f"{field}: not JSON: {name}: {err.msg} at line "
                                f"{err.lineno}") from None  # fmt: skip
    except RecursionError:
        raise TactileInputError(f"{field}: not JSON: {name}: nested too deeply") from None
