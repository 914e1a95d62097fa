"""Progress on stderr for long work.

Output files and stdout stay machine-readable: progress only ever goes to stderr. On a
terminal it is a status line rewritten in place; when stderr is redirected (CI, pipes,
logs) work that runs longer than :data:`HEARTBEAT` seconds prints one line every
:data:`HEARTBEAT` seconds, so that a long run is seen to advance, and a short one prints
nothing.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress", "note", "end_line", "HEARTBEAT"]

#: Seconds between the progress lines written to a stderr that is not a terminal.
HEARTBEAT = 10.0


def note(label: str, message: str, stream: TextIO | None = None) -> None:
    """One progress line ``"tactile <label>: <message>"``, only on a terminal."""
    stream = stream if stream is not None else sys.stderr
    if stream.isatty():
        print(f"tactile {label}: {message}", file=stream, flush=True)


def end_line(stream: TextIO | None = None) -> None:
    """On a terminal, erase the current line (a status line cut short by an interrupt, the
    ``^C`` the terminal echoed), so that what follows starts a clean line; elsewhere
    nothing."""
    stream = stream if stream is not None else sys.stderr
    if stream.isatty():
        stream.write("\r\x1b[K")
        stream.flush()


class Progress:
    """A status line ``done/total`` rewritten in place, at most every ``interval`` s.

    Parameters
    ----------
    label : str
        What is running, e.g. ``"sweep"``.
    total : int
        Units of work expected.
    stream : file, optional
        Default ``sys.stderr``.
    enabled : bool, optional
        Default: whether ``stream`` is a terminal.
    interval : float
        Seconds between redraws.
    heartbeat : float
        Not on a terminal: seconds between progress lines (none before the first).
    """

    def __init__(self, label: str, total: int, stream: TextIO | None = None,
                 enabled: bool | None = None, interval: float = 0.1,
                 heartbeat: float = HEARTBEAT) -> None:  # fmt: skip
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.total = total
        self.done = 0
        self.interval = interval
        self.heartbeat = heartbeat
        self.start = time.perf_counter()
        self._drawn = -float("inf")
        self._beat = self.start

    def advance(self, count: int = 1, what: str = "") -> None:
        """Record ``count`` more units done and redraw if due."""
        self.update(self.done + count, what)

    def update(self, done: int, what: str = "") -> None:
        """Record ``done`` units done in all and redraw if due."""
        self.done = done
        if not self.enabled:
            now = time.perf_counter()
            if now - self._beat >= self.heartbeat:
                self._beat = now
                self.stream.write(f"tactile {self.label}: {self.done}/{self.total} {what} "
                                  f"({now - self.start:.1f} s)\n")  # fmt: skip
                self.stream.flush()
            return
        now = time.perf_counter()
        if now - self._drawn >= self.interval or self.done >= self.total:
            self._drawn = now
            self.stream.write(f"\rtactile {self.label}: {self.done}/{self.total} "
                              f"{what:<40.40} {now - self.start:5.1f}s")  # fmt: skip
            self.stream.flush()

    def close(self) -> None:
        """End the status line."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
