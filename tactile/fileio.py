"""Atomic file output: a crash never leaves a truncated file that looks complete.

Every writer goes through :func:`atomic_path`: the content is written to a temporary file
in the destination's directory and moved into place with :func:`os.replace`, so a reader
sees the older complete version or the new complete one, never a part.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import pathlib
import tempfile
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

__all__ = ["atomic_path", "write_text", "write_csv"]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[pathlib.Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left untouched (an
    older complete version, or nothing). A ``path`` that is a symbolic link is written
    through: the file it points to is replaced, the link stays.

    Parameters
    ----------
    path : str or path-like
        Final destination.

    Yields
    ------
    pathlib.Path
        Where to write the content.
    """
    final = pathlib.Path(os.path.realpath(path))  # through a symbolic link, not over it
    fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    os.close(fd)
    try:
        yield pathlib.Path(tmp)
        # mkstemp makes the file private (0600); the output gets the usual mode instead.
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, final)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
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
    if isinstance(value, float | np.floating):
        return "" if value != value else repr(float(value))  # NaN: an empty cell
    if isinstance(value, bool | np.bool_):
        return str(bool(value)).lower()
    return value


def write_csv(
    path: str | os.PathLike[str], table: dict[str, Sequence[Any]] | np.ndarray
) -> pathlib.Path:
    """Write a table of equal-length columns as CSV, atomically.

    Parameters
    ----------
    path : str or path-like
        Destination.
    table : dict of sequences, or structured ndarray
        Columns by name. Floats are written with full precision (``repr``); NaN (no
        value) as an empty cell.

    Returns
    -------
    pathlib.Path
        The destination.

    Raises
    ------
    ValueError
        If the columns differ in length.
    """
    if isinstance(table, np.ndarray):
        if table.dtype.names is None:
            raise ValueError(f"{path}: an ndarray table must be structured (named columns)")
        table = {name: table[name] for name in table.dtype.names}
    columns = {
        k: list(np.asarray(v).tolist() if isinstance(v, np.ndarray) else v)
        for k, v in table.items()
    }
    lengths = {k: len(v) for k, v in columns.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"{path}: columns differ in length: {lengths}")
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in zip(*columns.values(), strict=True):
        writer.writerow([_cell(v) for v in row])
    return write_text(path, buf.getvalue())
