"""The benchmarks' documents and plain-text reports.

Every benchmark returns a JSON-ready document that starts with the same keys
(:func:`document`: ``benchmark``, ``version``, ``quick``, ``date``, ``machine``,
``config``) and ends with the machine's load at the end of the run (:func:`finished`).
Its report is a heading (:func:`heading`) and tables (:func:`table`) whose cells are
formatted by :func:`cell`.
"""

from __future__ import annotations

import math
import os
import platform
from collections.abc import Callable, Sequence
from dataclasses import asdict
from datetime import UTC, datetime
from typing import Any

import numpy as np

__all__ = ["Column", "cell", "clean", "column", "document", "finished", "heading", "table"]

#: A table column: ``(header, getter of the cell's value from a row, format spec)``.
Column = tuple[str, Callable[[dict[str, Any]], Any], str]


def clean(obj: Any) -> Any:
    """JSON-safe copy: NaN and infinities become ``None``, numpy scalars Python ones."""
    if isinstance(obj, dict):
        return {k: clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [clean(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _machine() -> dict[str, Any]:
    import scipy

    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "load_average": list(load) if load else None,
    }


def document(benchmark: str, config: Any, quick: bool) -> dict[str, Any]:
    """The keys every benchmark document starts with (``config`` is a dataclass)."""
    from tactile import __version__

    return {
        "benchmark": benchmark,
        "version": __version__,
        "quick": quick,
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "machine": _machine(),
        "config": asdict(config),
    }


def finished(doc: dict[str, Any]) -> dict[str, Any]:
    """The document with the machine's load average at the end of the run."""
    doc["machine"]["load_average_end"] = (
        list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    )
    return doc


def heading(doc: dict[str, Any]) -> list[str]:
    """Title and machine lines of a report (command, version, date, load average)."""
    m = doc["machine"]
    load = [(v or [None])[0] for v in (m["load_average"], m["load_average_end"])]
    return [
        f"tactile bench {doc['benchmark']}{' --quick' if doc['quick'] else ''}  "
        f"(tactile {doc['version']}, {doc['date']})",
        f"machine: {m['platform']}, {m['cpu_count']} cpus, python {m['python']}, numpy "
        f"{m['numpy']}, scipy {m['scipy']}; 1-min load average {cell(load[0])} at start, "
        f"{cell(load[1])} at end",
        "",
    ]


def cell(value: Any, spec: str = ".3g") -> str:
    """A table cell: ``-`` for missing values, ``yes``/``NO`` for flags."""
    if isinstance(value, str):
        return value
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "NO"
    if isinstance(value, int):
        return str(value)
    return format(value, spec)


def table(
    title: str,
    columns: Sequence[Column],
    rows: Sequence[dict[str, Any]],
    notes: Sequence[str],
    text: int = 1,
) -> str:
    """A plain-text table of ``rows`` (dicts) with ``(header, getter, format)`` columns.

    The first ``text`` columns are left-aligned, the rest right-aligned.
    """
    cells = [[h for h, _, _ in columns]]
    cells += [[cell(get(r), spec) for _, get, spec in columns] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(columns))]

    def line_of(row: Sequence[str]) -> str:
        return "  ".join(
            c.ljust(w) if i < text else c.rjust(w)
            for i, (c, w) in enumerate(zip(row, widths, strict=True))
        ).rstrip()

    rule = "  ".join("-" * w for w in widths)
    body = [line_of(row) for row in cells[1:]]
    return "\n".join([title, "", line_of(cells[0]), rule, *body, rule, *notes, ""])


def column(header: str, key: str, spec: str = ".3g") -> Column:
    """The column ``header`` showing each row's ``key``."""
    return header, lambda r: r[key], spec
