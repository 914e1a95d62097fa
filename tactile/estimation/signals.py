"""The signals an estimator may read, and contact episodes segmented from them alone.

An estimator sees, per frame, only what a robot knows: the time, which whisker, the
whisker's base pose and the loads its base sensor reports (the columns :data:`INPUTS` of
the signals CSV; README "sweep CSV contract"). Ground-truth columns (``contact``,
``obstacle``, ``contact_x``, ``contact_y``) are never read.

Contact is decided per frame from the load magnitude against the sensor noise: with the
per-channel noise ``sigma = (sigma_fx, sigma_fy, sigma_m)``, frame ``k`` is in contact
when

    d_k^2 = sum_c (y_kc / sigma_c)^2 > threshold^2,

i.e. when the loads lie outside the noise ball of an unloaded whisker (default 5 sigma
per degree of freedom, :data:`CONTACT_THRESHOLD`). A contact *episode* is a run of
contact frames of one whisker; gaps of up to ``max_gap`` frames below the threshold (a
noisy dip, a dropped frame) do not split it.

SI throughout: s, m, rad, N, N·m; forces in the base frame (``x`` along the clamped
tangent), the moment about the base point, counter-clockwise positive.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile.errors import TactileInputError, check_finite

if TYPE_CHECKING:
    from tactile.sensing import Sensor

__all__ = [
    "INPUTS",
    "CONTACT_THRESHOLD",
    "NOISE_FLOOR",
    "NOISE_MIN",
    "LIMITS",
    "SignalsError",
    "Frames",
    "Frame",
    "Noise",
    "Episode",
    "Segmenter",
    "read_signals",
    "check_frames",
    "estimate_noise",
    "episodes",
]

#: The columns an estimator reads, in the CSV's order (units: s, -, m, m, rad, N, N, N·m).
INPUTS = ("t", "whisker", "base_x", "base_y", "base_angle", "fx", "fy", "m")

#: Contact when the whitened load norm exceeds this many noise standard deviations.
CONTACT_THRESHOLD = 5.0

#: Largest magnitude accepted in each input column (units of :data:`INPUTS`): far beyond
#: any whisker and any robot (a meganewton on a whisker; a base a thousand kilometres
#: away; a base turned through 160 000 revolutions; a recording of 30 years), and small
#: enough that no sum, difference or square an estimator forms of them overflows. A
#: larger value is refused as malformed input, not estimated from.
LIMITS = {
    "t": 1e9, "whisker": 2.0**31, "base_x": 1e6, "base_y": 1e6, "base_angle": 1e6,
    "fx": 1e6, "fy": 1e6, "m": 1e6,
}  # fmt: skip

#: Noise-free signals still need a noise scale: this fraction of each channel's full
#: scale (its largest magnitude) is the least noise assumed.
NOISE_FLOOR = 1e-10

#: Least noise standard deviation of any channel (N, N, N·m): far below any sensor, and
#: large enough that loads within :data:`LIMITS` whitened by it, their squares and the
#: covariances it scales stay normal floating-point numbers.
NOISE_MIN = 1e-30

Array = NDArray[np.float64]


class SignalsError(TactileInputError):
    """Malformed signals: the message names the column, the row and the value."""


@dataclass(frozen=True)
class Frame:
    """One frame as an estimator is fed it (SI).

    Attributes
    ----------
    t : float
        Time, s.
    whisker : int
        Whisker id (index into the whisker parameters).
    base : tuple of 3 float
        Base pose ``(x, y, angle)``: m, m, rad (the clamped tangent direction, world).
    loads : tuple of 3 float
        ``(fx, fy, m)``: force of the whisker on its base in the base frame (N) and the
        moment about the base point (N·m, counter-clockwise positive).
    """

    t: float
    whisker: int
    base: tuple[float, float, float]
    loads: tuple[float, float, float]


@dataclass(frozen=True)
class Frames:
    """Many frames as arrays, in the order given (:func:`check_frames`, and so
    :func:`read_signals` and :meth:`from_columns`, give them in time order,
    :meth:`in_time_order`).

    Attributes
    ----------
    t : ndarray, shape (n,)
        s.
    whisker : ndarray of int, shape (n,)
        Whisker ids, ``>= 0``.
    base : ndarray, shape (n, 3)
        Base poses ``(x, y, angle)``: m, m, rad.
    loads : ndarray, shape (n, 3)
        ``(fx, fy, m)``: N, N, N·m (base frame).
    """

    t: Array
    whisker: NDArray[np.int64]
    base: Array
    loads: Array

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def frame(self, k: int) -> Frame:
        """Row ``k`` as a :class:`Frame`."""
        b, y = self.base[k], self.loads[k]
        return Frame(
            float(self.t[k]),
            int(self.whisker[k]),
            (float(b[0]), float(b[1]), float(b[2])),
            (float(y[0]), float(y[1]), float(y[2])),
        )

    def take(self, rows: ArrayLike) -> Frames:
        """The frames at ``rows`` (indices or a boolean mask)."""
        idx = np.asarray(rows)
        return Frames(self.t[idx], self.whisker[idx], self.base[idx], self.loads[idx])

    def in_time_order(self) -> Frames:
        """These frames in the canonical order: by time, then by whisker id (a stable
        sort; ``self`` when already in it).

        An online estimator takes frames as a robot receives them, in time; frames of
        several whiskers at one time go by whisker id. The order of any permutation of
        the same frames that keeps each whisker's in time order is this one, so an
        estimator fed it gives the same result for all of them.
        """
        order = np.lexsort((self.whisker, self.t))
        if np.array_equal(order, np.arange(len(self))):
            return self
        return self.take(order)

    @classmethod
    def from_columns(cls, columns: Mapping[str, ArrayLike]) -> Frames:
        """Validated frames from ``{column: values}`` (extra columns are ignored, except
        ``status``: rows whose status is not 0, frames the simulator could not solve, are
        left out), in time order (:meth:`in_time_order`).

        Parameters
        ----------
        columns : mapping of str to array_like, shape (n,)
            At least the columns :data:`INPUTS`, numbers.

        Raises
        ------
        TypeError
            ``columns`` is not a mapping.
        SignalsError
            A column that is not one-dimensional numbers, columns of different lengths,
            or as :func:`check_frames`.
        """
        if not isinstance(columns, Mapping):
            raise TypeError(f"columns: must be a mapping of column name to values, got "
                            f"{type(columns).__name__}")  # fmt: skip
        missing = [c for c in INPUTS if c not in columns]
        if missing:
            raise SignalsError(f"{missing[0]}: required column missing")
        read = (*INPUTS, "status") if "status" in columns else INPUTS
        values = {c: _column(c, columns[c]) for c in read}
        lengths = {c: len(v) for c, v in values.items()}
        if len(set(lengths.values())) != 1:
            raise SignalsError(f"columns differ in length: {lengths}")
        rows = np.arange(1, lengths["t"] + 1)
        if "status" in values:
            solved = values.pop("status") == 0
            values = {c: v[solved] for c, v in values.items()}
            rows = rows[solved]
        return check_frames(values, rows=rows)


def _column(name: str, values: ArrayLike) -> Array:
    """A column as a one-dimensional float array, or a :class:`SignalsError`."""
    try:
        out = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise SignalsError(f"{name}: must be numbers, got {type(values).__name__}") from None
    if out.ndim != 1:
        raise SignalsError(f"{name}: must be one-dimensional, got shape {out.shape}")
    return out


def check_frames(values: Mapping[str, Array], *, rows: ArrayLike | None = None) -> Frames:
    """Validate the input columns and build :class:`Frames`, in time order
    (:meth:`Frames.in_time_order`).

    Every value must be finite and within :data:`LIMITS`; ``whisker`` a non-negative
    integer; and each whisker's times strictly increasing.

    Parameters
    ----------
    values : mapping of str to ndarray, shape (n,)
        The columns :data:`INPUTS` as floats.
    rows : array_like of int, shape (n,), optional
        The data row (1-based, the header not counted) of each value, for the messages
        (default ``1..n``: rows left out before, unsolved frames, keep their numbers).

    Returns
    -------
    Frames

    Raises
    ------
    SignalsError
        Naming the column, the data row and the value.
    """
    n = {len(values[c]) for c in INPUTS}
    if len(n) != 1:
        raise SignalsError(f"columns differ in length: { {c: len(values[c]) for c in INPUTS} }")
    row = np.arange(1, n.pop() + 1) if rows is None else np.asarray(rows, dtype=np.int64)
    for c in INPUTS:
        bad = np.flatnonzero(~np.isfinite(values[c]))
        if bad.size:
            k = int(bad[0])
            raise SignalsError(
                f"{c}: must be finite, got {float(values[c][k])!r} at row {int(row[k])}"
            )
        bad = np.flatnonzero(np.abs(values[c]) > LIMITS[c])
        if bad.size:
            k = int(bad[0])
            raise SignalsError(
                f"{c}: magnitude must be at most {LIMITS[c]:g} {_UNITS[c]}, got "
                f"{float(values[c][k])!r} at row {int(row[k])}"
            )
    w = values["whisker"]
    bad = np.flatnonzero((w < 0) | (w != np.round(w)))
    if bad.size:
        k = int(bad[0])
        raise SignalsError(
            f"whisker: must be an integer >= 0, got {float(w[k])!r} at row {int(row[k])}"
        )
    whisker = w.astype(np.int64)
    t = values["t"]
    for wid in np.unique(whisker):
        mine = np.flatnonzero(whisker == wid)
        step = np.diff(t[mine])
        bad = np.flatnonzero(~(step > 0))
        if bad.size:
            k = int(mine[bad[0] + 1])
            raise SignalsError(
                f"t: must increase strictly per whisker, got {float(t[k])!r} after "
                f"{float(t[mine[bad[0]]])!r} for whisker {int(wid)} at row {int(row[k])}"
            )
    base = np.stack([values["base_x"], values["base_y"], values["base_angle"]], axis=1)
    loads = np.stack([values["fx"], values["fy"], values["m"]], axis=1)
    return Frames(np.array(t, dtype=float), whisker, base, loads).in_time_order()


#: The unit of each input column, for messages.
_UNITS = {"t": "s", "whisker": "", "base_x": "m", "base_y": "m", "base_angle": "rad",
          "fx": "N", "fy": "N", "m": "N·m"}  # fmt: skip


def read_signals(path: str | os.PathLike[str]) -> Frames:
    """Read the signals CSV: only the columns :data:`INPUTS`; any others are ignored,
    except ``status``: a row whose status is not 0 (a frame the simulator could not
    solve, its loads empty) is left out. The frames come in time order
    (:meth:`Frames.in_time_order`).

    Parameters
    ----------
    path : str or path-like
        A CSV with a header row (``tactile sweep`` writes one), UTF-8 (a byte order mark
        is allowed).

    Returns
    -------
    Frames

    Raises
    ------
    TypeError
        ``path`` is not a str or path-like.
    SignalsError
        Unreadable file, missing column, a column read (:data:`INPUTS`, ``status``)
        named twice, a value that is not a finite number or is beyond :data:`LIMITS`, a
        whisker id that is not a non-negative integer, or time not increasing per
        whisker.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: must be a str or path-like, got {type(path).__name__} {path!r}")
    name = os.fspath(path)
    if "\0" in str(name):
        raise SignalsError(f"path: contains a NUL character, got {name!r}")
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            rows = list(csv.reader(f))
    except OSError as err:
        raise SignalsError(f"{name}: cannot read signals: {err.strerror}") from None
    except UnicodeDecodeError as err:
        raise SignalsError(f"{name}: not UTF-8: {err.reason}") from None
    except csv.Error as err:
        raise SignalsError(f"{name}: not CSV: {err}") from None
    if not rows:
        raise SignalsError(f"{name}: empty file, expected a header with {', '.join(INPUTS)}")
    header = [h.strip() for h in rows[0]]
    for c in (*INPUTS, "status"):
        if header.count(c) > 1:
            raise SignalsError(f"{c}: column named {header.count(c)} times in the header, "
                               f"expected once")  # fmt: skip
    where = {}
    for c in INPUTS:
        if c not in header:
            raise SignalsError(f"{c}: required column missing (header: {', '.join(header)})")
        where[c] = header.index(c)
    data = rows[1:]
    status = header.index("status") if "status" in header else None
    values = {c: np.empty(len(data)) for c in INPUTS}
    kept = np.ones(len(data), dtype=bool)
    for k, row in enumerate(data):
        if len(row) != len(header):
            raise SignalsError(f"row {k + 1}: expected {len(header)} fields, got {len(row)}")
        if status is not None and _status(row[status], k):
            kept[k] = False  # a frame the simulator could not solve: no loads to read
            continue
        for c, j in where.items():
            values[c][k] = _number(c, row[j], k)
    rows_kept = np.flatnonzero(kept) + 1
    return check_frames({c: v[kept] for c, v in values.items()}, rows=rows_kept)


def _status(text: str, k: int) -> bool:
    """Whether a row's ``status`` marks it unsolved (1; 0 is solved, nothing else is a
    status)."""
    value = _number("status", text, k)
    if value not in (0.0, 1.0):
        raise SignalsError(f"status: must be 0 (solved) or 1 (unsolved), got {text!r} at row "
                           f"{k + 1}")  # fmt: skip
    return value == 1.0


def _number(column: str, text: str, k: int) -> float:
    try:
        return float(text)
    except ValueError:
        raise SignalsError(f"{column}: not a number, got {text!r} at row {k + 1}") from None


@dataclass(frozen=True)
class Noise:
    """Standard deviation of each load channel's noise.

    Parameters
    ----------
    sigma : tuple of 3 float
        ``(sigma_fx, sigma_fy, sigma_m)``: N, N, N·m, all finite and ``>=``
        :data:`NOISE_MIN`.
    """

    sigma: tuple[float, float, float]

    def __post_init__(self) -> None:
        if len(self.sigma) != 3:
            raise TactileInputError(f"sigma: must have 3 channels, got {self.sigma!r}")
        for name, s in zip(("fx", "fy", "m"), self.sigma, strict=True):
            if check_finite(f"noise {name}", s) < NOISE_MIN:
                raise TactileInputError(f"noise {name}: must be >= {NOISE_MIN:g}, got {s!r}")

    @classmethod
    def from_sensor(cls, sensor: Sensor, floor: ArrayLike = (0.0, 0.0, 0.0)) -> Noise:
        """A scene sensor's noise, quantisation included as ``q^2 / 12`` per channel.

        ``floor`` (N, N, N·m) is the least standard deviation kept (for a noise-free
        sensor).
        """
        var = np.asarray(sensor.noise) ** 2 + np.asarray(sensor.quantisation) ** 2 / 12.0
        s = np.maximum(np.sqrt(var), np.maximum(np.asarray(floor, dtype=float), NOISE_MIN))
        return cls((float(s[0]), float(s[1]), float(s[2])))

    @property
    def array(self) -> Array:
        """``sigma`` as an array, shape (3,)."""
        return np.asarray(self.sigma, dtype=float)


def estimate_noise(frames: Frames) -> Noise:
    """Estimate each channel's noise from the signals themselves.

    The loads of a quasi-static sweep are smooth in time, so the second difference of
    each whisker's series, ``y[k+1] - 2 y[k] + y[k-1]``, is noise (variance
    ``6 sigma^2``) up to a term of second order in the frame interval. Its median
    absolute value, ``0.6745 sqrt(6) sigma`` for Gaussian noise, is robust to the few
    kinks (onsets, releases) and does not need frames free of contact. A channel with no
    noise (clean signals) gets :data:`NOISE_FLOOR` times its full scale, and none less
    than :data:`NOISE_MIN`.

    Parameters
    ----------
    frames : Frames
        The whole recording.

    Returns
    -------
    Noise
    """
    y = frames.loads
    full = np.max(np.abs(y), axis=0) if len(frames) else np.ones(3)
    floor = np.maximum(NOISE_FLOOR * np.where(full > 0, full, 1.0), NOISE_MIN)
    parts = []
    for wid in np.unique(frames.whisker):
        series = y[frames.whisker == wid]
        if len(series) >= 3:
            parts.append(series[2:] - 2.0 * series[1:-1] + series[:-2])
    if not parts:
        return Noise(cast("tuple[float, float, float]", tuple(float(v) for v in floor)))
    d2 = np.concatenate(parts)
    sigma = np.maximum(1.4826 * np.median(np.abs(d2), axis=0) / math.sqrt(6.0), floor)
    return Noise((float(sigma[0]), float(sigma[1]), float(sigma[2])))


@dataclass(frozen=True)
class Episode:
    """A run of contact frames of one whisker.

    Attributes
    ----------
    whisker : int
        Whisker id.
    rows : tuple of int
        Indices of the episode's contact frames (into the frames it was cut from).
    """

    whisker: int
    rows: tuple[int, ...]


class Segmenter:
    """Online episode segmentation: feed frames one at a time, get closed episodes.

    Parameters
    ----------
    noise : Noise
        Per-channel noise of the loads.
    threshold : float
        Contact when the whitened load norm exceeds this.
    max_gap : int
        Frames below the threshold tolerated inside an episode.

    Notes
    -----
    Mutable by design (it is the estimator's running state); its parameters are fixed at
    construction.
    """

    def __init__(self, noise: Noise, *, threshold: float = CONTACT_THRESHOLD,
                 max_gap: int = 2) -> None:  # fmt: skip
        self._inv_sigma = 1.0 / noise.array
        self._threshold2 = threshold**2
        self._max_gap = max_gap
        self._open: dict[int, list[int]] = {}
        self._gap: dict[int, int] = {}

    def in_contact(self, loads: ArrayLike) -> bool:
        """Whether loads ``(fx, fy, m)`` lie outside the noise ball."""
        z = np.asarray(loads, dtype=float) * self._inv_sigma
        return bool(z @ z > self._threshold2)

    def push(self, row: int, whisker: int, loads: ArrayLike) -> tuple[bool, Episode | None]:
        """Feed frame ``row``.

        Returns
        -------
        added : bool
            Whether the frame joined the whisker's open episode (it is in contact).
        closed : Episode or None
            The episode this frame closes, if any.
        """
        if self.in_contact(loads):
            self._open.setdefault(whisker, []).append(row)
            self._gap[whisker] = 0
            return True, None
        if whisker not in self._open:
            return False, None
        self._gap[whisker] = self._gap.get(whisker, 0) + 1
        if self._gap[whisker] <= self._max_gap:
            return False, None
        return False, self.close(whisker)

    def close(self, whisker: int) -> Episode | None:
        """Close the whisker's open episode (end of data) and return it."""
        rows = self._open.pop(whisker, None)
        self._gap.pop(whisker, None)
        return None if rows is None else Episode(whisker, tuple(rows))

    def flush(self) -> list[Episode]:
        """Close every open episode (end of data)."""
        out = [self.close(w) for w in sorted(self._open)]
        return [e for e in out if e is not None]


def episodes(frames: Frames, noise: Noise, **options: float) -> list[Episode]:
    """All contact episodes of a recording, in the order they close.

    Parameters
    ----------
    frames : Frames
        The recording.
    noise : Noise
        Per-channel noise.
    **options
        ``threshold`` and ``max_gap`` of :class:`Segmenter`.

    Returns
    -------
    list of Episode
    """
    seg = Segmenter(noise, **options)  # type: ignore[arg-type]
    out = []
    for k in range(len(frames)):
        _, ep = seg.push(k, int(frames.whisker[k]), frames.loads[k])
        if ep is not None:
            out.append(ep)
    return out + seg.flush()
