"""The scene schema: frozen value types, and the one place that validates scene input.

A scene (docs/scenes.md) is whiskers mounted on a moving base body, round obstacles
(fixed, or kinematic), and a base sensor. Everything is SI: m, s, rad, N, N·m, Pa.

:meth:`Scene.from_dict` takes the table a TOML file parses into and returns a
:class:`Scene`, or raises :class:`SceneError` whose one-line message names the field's
path and the value that arrived::

    obstacles[3].radius: must be > 0, got -0.01
    whiskers[0].lenght: unknown key (known: EI, angle, length, mu, name, ...)

Every field passes through the ``check_*`` functions of this module, which return the
coerced value. The value types have trivial constructors and are never mutated; build
them with the ``from_dict`` named constructors.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from tactile import errors
from tactile.errors import TactileInputError
from tactile.scene.motion import (
    BaseMotion,
    BasePath,
    BaseRotation,
    BaseTranslation,
    Waypoints,
    obstacle_centres,
    whisker_base_poses,
)
from tactile.sensing import MAX_FRAMES, Sensor, frame_count
from tactile.whisker import Whisker

__all__ = [
    "SceneError",
    "Waypoints",
    "BaseTranslation",
    "BaseRotation",
    "BasePath",
    "BaseMotion",
    "Whisking",
    "BaseProgram",
    "MountedWhisker",
    "Obstacle",
    "Scene",
    "Sensor",
    "MAX_FIELD_POSTS",
    "MAX_MAGNITUDE",
    "check_table",
    "check_tables",
    "check_real",
    "check_positive",
    "check_nonnegative",
    "check_integer",
    "check_string",
    "check_vector",
    "check_rows",
    "check_waypoints",
    "check_sweep_arguments",
    "field_uniforms",
]

#: The most posts one ``[[obstacle_fields]]`` table may generate.
MAX_FIELD_POSTS = 1_000_000

#: The largest magnitude of any number in a scene (SI). Far beyond any physical scene,
#: it keeps every derived quantity (``v t``, ``E r^4``, interpolation) finite.
MAX_MAGNITUDE = 1e15


class SceneError(TactileInputError):
    """An invalid scene: the message names the field's path and the value."""


# -- paths and the check_* functions ---------------------------------------------------


def _key(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _index(path: str, i: int) -> str:
    return f"{path}[{i}]"


def check_table(
    path: str,
    value: Any,
    *,
    required: Iterable[str] = (),
    optional: Iterable[str] = (),
) -> dict[str, Any]:
    """Return ``value`` as a dict, or raise on a non-table, an unknown or a missing key.

    Parameters
    ----------
    path : str
        Path of the table, e.g. ``"whiskers[0]"`` (``""`` for the top level).
    value : object
        The parsed TOML value.
    required, optional : iterable of str
        The keys the table must have and the keys it may have.

    Returns
    -------
    dict
    """
    if not isinstance(value, Mapping):
        raise SceneError(f"{path or 'scene'}: must be a table, got {value!r}")
    required = tuple(required)
    known = set(required) | set(optional)
    for key in value:
        if key not in known:
            raise SceneError(
                f"{_key(path, str(key))}: unknown key (known: {', '.join(sorted(known))})"
            )
    for key in required:
        if key not in value:
            raise SceneError(f"{_key(path, key)}: required key missing")
    return dict(value)


def check_tables(path: str, value: Any, *, min_count: int = 0) -> list[Any]:
    """Return ``value`` as a list (an array of tables) of at least ``min_count`` items."""
    if not isinstance(value, list) or len(value) < min_count:
        size = f"at least {min_count} " if min_count else ""
        raise SceneError(f"{path}: must be an array of {size}tables, got {value!r}")
    return value


def check_real(path: str, value: Any) -> float:
    """Return ``value`` as a float, or raise unless it is a finite number of magnitude at
    most :data:`MAX_MAGNITUDE`.

    A number is what :func:`tactile.errors.check_finite` accepts (not a bool or a
    string; numpy scalars are numbers); its errors are raised as :class:`SceneError`.
    """
    try:
        x = errors.check_finite(path, value)
    except errors.TactileTypeError:
        raise SceneError(f"{path}: must be a number, got {value!r}") from None
    except TactileInputError as err:
        raise SceneError(str(err)) from None
    if abs(x) > MAX_MAGNITUDE:
        raise SceneError(f"{path}: must be at most {MAX_MAGNITUDE:g} in magnitude, got {value!r}")
    return x


def _bounded(check: Callable[[str, float], float], path: str, value: Any) -> float:
    """Apply a :mod:`tactile.errors` range check to a scene number (:func:`check_real`),
    as a SceneError."""
    check_real(path, value)
    try:
        return check(path, value)
    except TactileInputError as err:
        raise SceneError(str(err)) from None


def check_positive(path: str, value: Any) -> float:
    """Return ``value`` as a float, or raise unless it is finite and ``> 0``."""
    return _bounded(errors.check_positive, path, value)


def check_nonnegative(path: str, value: Any) -> float:
    """Return ``value`` as a float, or raise unless it is finite and ``>= 0``."""
    return _bounded(errors.check_nonnegative, path, value)


def check_integer(path: str, value: Any, *, minimum: int, maximum: int) -> int:
    """Return ``value`` as an int, or raise unless it is an integer (a Python or numpy
    integer, not a bool) in the closed range."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise SceneError(f"{path}: must be an integer, got {value!r}")
    if not minimum <= cast(int, value) <= maximum:  # typeshed's Integral has no >=
        raise SceneError(f"{path}: must be in [{minimum}, {maximum}], got {value!r}")
    return int(value)


def check_string(path: str, value: Any) -> str:
    """Return ``value``, or raise unless it is a non-empty string."""
    if not isinstance(value, str) or not value:
        raise SceneError(f"{path}: must be a non-empty string, got {value!r}")
    return value


def check_vector(path: str, value: Any, size: int) -> tuple[float, ...]:
    """Return ``value`` as a tuple of ``size`` finite floats."""
    if not isinstance(value, list) or len(value) != size:
        raise SceneError(f"{path}: must be a list of {size} numbers, got {value!r}")
    return tuple(check_real(_index(path, i), v) for i, v in enumerate(value))


def _rest_curvature(path: str, value: Any) -> float | tuple[float, ...]:
    """A whisker's ``rest_curvature``: a number, or a list of at least 2 numbers (samples
    from base to tip, :class:`tactile.whisker.Whisker`)."""
    if isinstance(value, list):
        if len(value) < 2:
            raise SceneError(f"{path}: must be a number or a list of >= 2 numbers, got {value!r}")
        return tuple(check_real(_index(path, i), v) for i, v in enumerate(value))
    return check_real(path, value)


def check_rows(
    path: str, value: Any, width: int, *, min_rows: int
) -> tuple[tuple[float, ...], ...]:
    """Return ``value`` as rows of ``width`` finite floats, at least ``min_rows`` of them."""
    if not isinstance(value, list) or len(value) < min_rows:
        raise SceneError(
            f"{path}: must be a list of at least {min_rows} rows of {width} numbers, got {value!r}"
        )
    return tuple(check_vector(_index(path, i), row, width) for i, row in enumerate(value))


def check_waypoints(path: str, value: Any, width: int) -> Waypoints:
    """Return rows ``[t, v_1, ..., v_width]`` as :class:`Waypoints` (times strictly rising)."""
    rows = check_rows(path, value, width + 1, min_rows=2)
    for i in range(1, len(rows)):
        if not rows[i][0] > rows[i - 1][0]:
            raise SceneError(
                f"{_index(_index(path, i), 0)}: times must increase strictly, "
                f"got {rows[i][0]!r} after {rows[i - 1][0]!r}"
            )
    return Waypoints(tuple(r[0] for r in rows), tuple(r[1:] for r in rows))


def _check_range(path: str, value: Any) -> tuple[float, float]:
    lo, hi = check_vector(path, value, 2)
    if lo > hi:
        raise SceneError(f"{path}: must be [low, high] with low <= high, got {value!r}")
    return lo, hi


# -- value types -----------------------------------------------------------------------


@dataclass(frozen=True)
class Whisking:
    """Sinusoidal protraction and retraction of whiskers about their own bases.

    The mount angle of each whisker it drives gains
    ``setpoint + amplitude * sin(2 pi frequency t + phase)``.

    Parameters
    ----------
    frequency : float
        Hz, ``> 0``.
    amplitude : float
        rad, ``>= 0``.
    setpoint : float
        rad.
    phase : float
        rad.
    whiskers : tuple of int
        Indices of the whiskers it drives (all of them by default).
    """

    frequency: float
    amplitude: float
    setpoint: float
    phase: float
    whiskers: tuple[int, ...]


@dataclass(frozen=True)
class BaseProgram:
    """How the base body moves, and how the whiskers whisk on it.

    The body pose is ``pose o motions[0](t) o motions[1](t) o ...`` (SE(2) composition,
    each motion in the frame the ones before it leave); docs/scenes.md has the rules.

    Parameters
    ----------
    pose : tuple of 3 float
        ``(x, y, heading)`` before any motion: m, m, rad.
    motions : tuple of BaseMotion
        Body motions, composed in order.
    whisking : tuple of Whisking
        Added to the mount angles of the whiskers they drive.
    """

    pose: tuple[float, float, float]
    motions: tuple[BaseMotion, ...]
    whisking: tuple[Whisking, ...]

    @classmethod
    def fixed(cls) -> BaseProgram:
        """A base body at rest at the origin, heading 0, no whisking."""
        return cls((0.0, 0.0, 0.0), (), ())

    @classmethod
    def from_dict(cls, data: Any, path: str, whisker_names: Sequence[str]) -> BaseProgram:
        """Validate a ``[base]`` table.

        Parameters
        ----------
        data : dict
            Keys ``pose`` (optional) and ``motion`` (optional array of tables).
        path : str
            Its path (``"base"``).
        whisker_names : sequence of str
            The scene's whisker names, to resolve ``whiskers`` in whisk motions.
        """
        table = check_table(path, data, optional=("pose", "motion"))
        x, y, heading = check_vector(_key(path, "pose"), table.get("pose", [0.0, 0.0, 0.0]), 3)
        motions: list[BaseMotion] = []
        whisking: list[Whisking] = []
        mpath = _key(path, "motion")
        for i, item in enumerate(check_tables(mpath, table.get("motion", []))):
            motion = _motion_from_dict(item, _index(mpath, i), whisker_names)
            if isinstance(motion, Whisking):
                whisking.append(motion)
            else:
                motions.append(motion)
        return cls((x, y, heading), tuple(motions), tuple(whisking))


_MOTION_KEYS = {
    "translation": (("velocity",), ()),
    "rotation": (("rate",), ()),
    "path": (("waypoints",), ()),
    "whisk": (("frequency", "amplitude"), ("setpoint", "phase", "whiskers")),
}


def _motion_from_dict(data: Any, path: str, whisker_names: Sequence[str]) -> BaseMotion | Whisking:
    if not isinstance(data, Mapping):
        check_table(path, data)
    if "kind" not in data:
        raise SceneError(f"{_key(path, 'kind')}: required key missing")
    kind = data["kind"]
    if not isinstance(kind, str) or kind not in _MOTION_KEYS:
        raise SceneError(
            f"{_key(path, 'kind')}: must be one of {', '.join(map(repr, sorted(_MOTION_KEYS)))}"
            f", got {kind!r}"
        )
    required, optional = _MOTION_KEYS[kind]
    table = check_table(path, data, required=("kind", *required), optional=optional)
    if kind == "translation":
        vx, vy = check_vector(_key(path, "velocity"), table["velocity"], 2)
        return BaseTranslation((vx, vy))
    if kind == "rotation":
        return BaseRotation(check_real(_key(path, "rate"), table["rate"]))
    if kind == "path":
        return BasePath(check_waypoints(_key(path, "waypoints"), table["waypoints"], 3))
    targets = tuple(range(len(whisker_names)))
    if "whiskers" in table:
        wpath = _key(path, "whiskers")
        names = table["whiskers"]
        if not isinstance(names, list) or not names:
            raise SceneError(f"{wpath}: must be a non-empty list of whisker names, got {names!r}")
        indices = []
        for j, name in enumerate(names):
            if name not in whisker_names:
                raise SceneError(f"{_index(wpath, j)}: unknown whisker, got {name!r}")
            indices.append(list(whisker_names).index(name))
        targets = tuple(sorted(set(indices)))
    return Whisking(
        frequency=check_positive(_key(path, "frequency"), table["frequency"]),
        amplitude=check_nonnegative(_key(path, "amplitude"), table["amplitude"]),
        setpoint=check_real(_key(path, "setpoint"), table.get("setpoint", 0.0)),
        phase=check_real(_key(path, "phase"), table.get("phase", 0.0)),
        whiskers=targets,
    )


@dataclass(frozen=True)
class MountedWhisker:
    """A whisker and where it is mounted on the base body.

    Parameters
    ----------
    name : str
        Unique within the scene.
    offset : tuple of 2 float
        Position of the whisker's base in the base body's frame, m.
    angle : float
        Mount angle: the clamped tangent relative to the body heading, rad.
    whisker : tactile.whisker.Whisker
        Length ``L_w`` (m) and bending stiffness ``EI`` (N·m²).
    mu : float
        Coulomb friction coefficient against obstacles without their own ``mu``.
    """

    name: str
    offset: tuple[float, float]
    angle: float
    whisker: Whisker
    mu: float

    @property
    def length(self) -> float:
        """Whisker length ``L_w``, m."""
        return self.whisker.length

    @property
    def EI(self) -> float:  # noqa: N802 (the symbol of the equations)
        """Bending stiffness, N·m²."""
        return self.whisker.EI

    @classmethod
    def from_dict(cls, data: Any, path: str) -> MountedWhisker:
        """Validate a ``[[whiskers]]`` table.

        Stiffness is either ``EI`` (N·m²) or ``youngs_modulus`` (Pa) with
        ``section_radius`` (m), ``EI = E pi r^4 / 4``
        (:meth:`tactile.whisker.Whisker.from_material`).
        """
        table = check_table(
            path,
            data,
            required=("name", "mu"),
            optional=("offset", "angle", "length", "EI", "youngs_modulus", "section_radius",
                      "taper", "rest_curvature", "stiffness", "preset"),
        )  # fmt: skip
        if "preset" in table:
            table = {**_preset(path, table), **table}
        if "length" not in table:
            raise SceneError(f"{_key(path, 'length')}: required key missing")
        length = check_positive(_key(path, "length"), table["length"])
        material = [k for k in ("youngs_modulus", "section_radius") if k in table]
        if "EI" in table and material:
            raise SceneError(
                f"{path}: give either EI or youngs_modulus and section_radius, "
                f"got EI and {' and '.join(material)}"
            )
        if "EI" in table:
            whisker = Whisker(length, check_positive(_key(path, "EI"), table["EI"]))
        elif len(material) == 2:
            youngs_modulus = check_positive(_key(path, "youngs_modulus"), table["youngs_modulus"])
            radius = check_positive(_key(path, "section_radius"), table["section_radius"])
            if not youngs_modulus * math.pi * radius**4 / 4.0 > 0.0:
                raise SceneError(
                    f"{_key(path, 'section_radius')}: EI = E pi r^4 / 4 underflows to 0, "
                    f"got {table['section_radius']!r}"
                )
            whisker = Whisker.from_material(length, youngs_modulus, radius)
        elif material == ["youngs_modulus"]:
            raise SceneError(f"{_key(path, 'section_radius')}: required key missing")
        elif material == ["section_radius"]:
            raise SceneError(f"{_key(path, 'youngs_modulus')}: required key missing")
        else:
            raise SceneError(
                f"{_key(path, 'EI')}: required key missing (or youngs_modulus and section_radius)"
            )
        raw = table.get("taper", 1.0)
        # inf (TOML's ``inf``): a cone to a point
        taper = raw if raw == math.inf else check_real(_key(path, "taper"), raw)
        if not taper >= 1.0:
            raise SceneError(f"{_key(path, 'taper')}: base/tip radius ratio must be >= 1, "
                             f"got {table['taper']!r}")  # fmt: skip
        stiffness = table.get("stiffness", [])
        if not isinstance(stiffness, list):
            raise SceneError(f"{_key(path, 'stiffness')}: must be a list of >= 2 numbers, "
                             f"got {stiffness!r}")  # fmt: skip
        curvature = _rest_curvature(_key(path, "rest_curvature"), table.get("rest_curvature", 0.0))
        samples = tuple(check_real(_index(_key(path, "stiffness"), i), v)
                        for i, v in enumerate(stiffness))  # fmt: skip
        try:
            whisker = Whisker(whisker.length, whisker.EI, taper, curvature, samples)
        except TactileInputError as err:  # a profile's own check, named from here
            raise SceneError(_key(path, str(err))) from None
        ox, oy = check_vector(_key(path, "offset"), table.get("offset", [0.0, 0.0]), 2)
        return cls(
            name=check_string(_key(path, "name"), table["name"]),
            offset=(ox, oy),
            angle=check_real(_key(path, "angle"), table.get("angle", 0.0)),
            whisker=whisker,
            mu=check_nonnegative(_key(path, "mu"), table["mu"]),
        )


def _preset(path: str, table: dict[str, Any]) -> dict[str, Any]:
    """The keys a ``preset`` stands for (:data:`tactile.whisker.PRESETS`); the table's own
    keys override them, so ``EI`` may not be combined with it."""
    from tactile.whisker import PRESETS

    name = check_string(_key(path, "preset"), table["preset"])
    if name not in PRESETS:
        raise SceneError(f"{_key(path, 'preset')}: one of {sorted(PRESETS)}, got {name!r}")
    if "EI" in table:
        raise SceneError(f"{path}: give either preset or EI, got both")
    e, radius, taper, length = PRESETS[name]
    return {"youngs_modulus": e, "section_radius": radius, "taper": taper, "length": length}


@dataclass(frozen=True)
class Obstacle:
    """A rigid round obstacle: fixed, moving at a constant velocity, or along a path.

    Parameters
    ----------
    centre : tuple of 2 float
        Centre at ``t = 0``, m (for a path obstacle, the path's value at ``t = 0``).
    radius : float
        m, ``> 0``.
    mu : float or None
        Friction coefficient; ``None`` takes the touching whisker's ``mu``.
    velocity : tuple of 2 float or None
        Constant velocity, m/s: the centre is ``centre + velocity t``.
    path : Waypoints or None
        Waypoints ``(t, x, y)``: the centre is interpolated linearly, and held outside
        the path's time span.
    source : str
        Where the obstacle was defined (``"obstacles[2]"``, ``"obstacle_fields[0][17]"``).
    """

    centre: tuple[float, float]
    radius: float
    mu: float | None
    velocity: tuple[float, float] | None
    path: Waypoints | None
    source: str

    @property
    def kinematic(self) -> bool:
        """Whether the obstacle moves."""
        return self.velocity is not None or self.path is not None

    @classmethod
    def from_dict(cls, data: Any, path: str) -> Obstacle:
        """Validate an ``[[obstacles]]`` table (``centre`` or ``path``, ``radius``, ...)."""
        if isinstance(data, Mapping) and "path" in data:
            table = check_table(path, data, required=("path", "radius"), optional=("mu",))
            waypoints = check_waypoints(_key(path, "path"), table["path"], 2)
            x = float(np.interp(0.0, waypoints.times, [v[0] for v in waypoints.values]))
            y = float(np.interp(0.0, waypoints.times, [v[1] for v in waypoints.values]))
            centre, velocity = (x, y), None
        else:
            table = check_table(
                path, data, required=("centre", "radius"), optional=("mu", "velocity")
            )
            cx, cy = check_vector(_key(path, "centre"), table["centre"], 2)
            centre, waypoints, velocity = (cx, cy), None, None
            if "velocity" in table:
                vx, vy = check_vector(_key(path, "velocity"), table["velocity"], 2)
                velocity = (vx, vy)
        mu = None
        if "mu" in table:
            mu = check_nonnegative(_key(path, "mu"), table["mu"])
        radius = check_positive(_key(path, "radius"), table["radius"])
        return cls(centre, radius, mu, velocity, waypoints, path)


def field_uniforms(seed: int, count: int) -> np.ndarray:
    """Uniform numbers in ``[0, 1)`` from SplitMix64, independent of numpy's generators.

    ``u_i = (mix(seed + (i + 1) * 0x9E3779B97F4A7C15 mod 2**64) >> 11) / 2**53`` with
    SplitMix64's finaliser ``mix`` (Steele, Lea & Flood 2014). It is defined bit for bit
    here, so a scene file expands to the same obstacles on every platform and numpy
    version.

    Parameters
    ----------
    seed : int
        In ``[0, 2**63)``.
    count : int
        How many numbers.

    Returns
    -------
    ndarray, shape (count,)
    """
    z = np.uint64(seed) + (np.arange(1, count + 1, dtype=np.uint64) * np.uint64(0x9E3779B97F4A7C15))
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    uniform: np.ndarray = (z >> np.uint64(11)).astype(float) * 2.0**-53
    return uniform


def _field_from_dict(data: Any, path: str) -> list[Obstacle]:
    """Expand an ``[[obstacle_fields]]`` table into fixed posts (docs/scenes.md)."""
    table = check_table(
        path, data, required=("seed", "count", "x", "y", "radius"), optional=("mu",)
    )
    seed = check_integer(_key(path, "seed"), table["seed"], minimum=0, maximum=2**63 - 1)
    count = check_integer(_key(path, "count"), table["count"], minimum=1, maximum=MAX_FIELD_POSTS)
    x_lo, x_hi = _check_range(_key(path, "x"), table["x"])
    y_lo, y_hi = _check_range(_key(path, "y"), table["y"])
    rpath = _key(path, "radius")
    if isinstance(table["radius"], list):
        r_lo, r_hi = _check_range(rpath, table["radius"])
        check_positive(_index(rpath, 0), r_lo)
    else:
        r_lo = r_hi = check_positive(rpath, table["radius"])
    mu = None
    if "mu" in table:
        mu = check_nonnegative(_key(path, "mu"), table["mu"])
    u = field_uniforms(seed, 3 * count).reshape(count, 3)
    xs = x_lo + (x_hi - x_lo) * u[:, 0]
    ys = y_lo + (y_hi - y_lo) * u[:, 1]
    rs = r_lo + (r_hi - r_lo) * u[:, 2]
    return [
        Obstacle((float(x), float(y)), float(r), mu, None, None, _index(path, k))
        for k, (x, y, r) in enumerate(zip(xs, ys, rs, strict=True))
    ]


_CHANNEL_KEYS = ("fx", "fy", "m")


def _channels(path: str, data: Any, *, nonnegative: bool) -> tuple[float, float, float]:
    table = check_table(path, data, optional=_CHANNEL_KEYS)
    check = check_nonnegative if nonnegative else check_real
    fx, fy, m = (check(_key(path, c), table.get(c, 0.0)) for c in _CHANNEL_KEYS)
    return fx, fy, m


def _sensor_from_dict(data: Any, path: str) -> Sensor:
    """Validate a ``[sensor]`` table into a :class:`tactile.sensing.Sensor`."""
    table = check_table(
        path,
        data,
        required=("rate",),
        optional=("duration", "frames", "seed", "noise", "bias", "quantisation"),
    )
    rate = check_positive(_key(path, "rate"), table["rate"])
    given = [k for k in ("duration", "frames") if k in table]
    if len(given) != 1:
        raise SceneError(
            f"{path}: give exactly one of duration and frames, got "
            f"{' and '.join(given) if given else 'neither'}"
        )
    if "frames" in table:
        frames = check_integer(_key(path, "frames"), table["frames"], minimum=1, maximum=MAX_FRAMES)
    else:
        dpath = _key(path, "duration")
        frames = frame_count(rate, check_nonnegative(dpath, table["duration"]))
        if frames > MAX_FRAMES:
            raise SceneError(
                f"{dpath}: more than {MAX_FRAMES} frames at rate {rate!r} Hz, "
                f"got {table['duration']!r}"
            )
    return Sensor(
        rate=rate,
        frames=frames,
        noise=_channels(_key(path, "noise"), table.get("noise", {}), nonnegative=True),
        bias=_channels(_key(path, "bias"), table.get("bias", {}), nonnegative=False),
        quantisation=_channels(
            _key(path, "quantisation"), table.get("quantisation", {}), nonnegative=True
        ),
        seed=check_integer(_key(path, "seed"), table.get("seed", 0), minimum=0, maximum=2**63 - 1),
    )


@dataclass(frozen=True)
class Scene:
    """A whisker scene: whiskers on a moving base, obstacles, and a base sensor.

    Parameters
    ----------
    name : str
        Short title (may be empty).
    description : str
        Free text (may be empty).
    whiskers : tuple of MountedWhisker
        At least one.
    obstacles : tuple of Obstacle
        The explicit ``[[obstacles]]`` in file order, then the posts of each
        ``[[obstacle_fields]]`` table; an obstacle's index is its place here.
    base : BaseProgram
        Motion of the base body and whisking.
    sensor : tactile.sensing.Sensor
        Sampling and noise of each whisker's base sensor.
    """

    name: str
    description: str
    whiskers: tuple[MountedWhisker, ...]
    obstacles: tuple[Obstacle, ...]
    base: BaseProgram
    sensor: Sensor

    def contact_mu(self, whisker_index: int, obstacle_index: int) -> float:
        """Friction coefficient of a whisker against an obstacle: the obstacle's own, or
        else the whisker's."""
        mu = self.obstacles[obstacle_index].mu
        return self.whiskers[whisker_index].mu if mu is None else mu

    @classmethod
    def from_dict(cls, data: Any) -> Scene:
        """Validate a parsed scene file (docs/scenes.md) and build the scene.

        Parameters
        ----------
        data : dict
            What :func:`tomllib.loads` returns for a scene file.

        Returns
        -------
        Scene

        Raises
        ------
        SceneError
            On the first invalid field, naming its path and value; also when a whisker's
            base lies inside or on an obstacle at ``t = 0``.
        """
        table = check_table(
            "",
            data,
            required=("whiskers", "sensor"),
            optional=("name", "description", "base", "obstacles", "obstacle_fields"),
        )
        name = description = ""
        if "name" in table:
            name = check_string("name", table["name"])
        if "description" in table:
            description = table["description"]
            if not isinstance(description, str):
                raise SceneError(f"description: must be a string, got {description!r}")
        whiskers: list[MountedWhisker] = []
        for i, item in enumerate(check_tables("whiskers", table["whiskers"], min_count=1)):
            w = MountedWhisker.from_dict(item, _index("whiskers", i))
            for j, other in enumerate(whiskers):
                if other.name == w.name:
                    raise SceneError(
                        f"{_index('whiskers', i)}.name: duplicate of whiskers[{j}].name, "
                        f"got {w.name!r}"
                    )
            whiskers.append(w)
        names = [w.name for w in whiskers]
        base = BaseProgram.fixed()
        if "base" in table:
            base = BaseProgram.from_dict(table["base"], "base", names)
        obstacles = [
            Obstacle.from_dict(item, _index("obstacles", i))
            for i, item in enumerate(check_tables("obstacles", table.get("obstacles", [])))
        ]
        fields = check_tables("obstacle_fields", table.get("obstacle_fields", []))
        for i, item in enumerate(fields):
            obstacles.extend(_field_from_dict(item, _index("obstacle_fields", i)))
        scene = cls(
            name=name,
            description=description,
            whiskers=tuple(whiskers),
            obstacles=tuple(obstacles),
            base=base,
            sensor=_sensor_from_dict(table["sensor"], "sensor"),
        )
        _check_bases_clear(scene)
        return scene

    @classmethod
    def along_poses(
        cls,
        whisker: Whisker,
        poses: Any,
        *,
        mu: float,
        obstacles: Sequence[tuple[Any, float]] = (),
        rate: float = 1.0,
    ) -> Scene:
        """One whisker whose base is driven through given poses, among fixed round
        obstacles: a scene built from values, validated as :meth:`from_dict` validates.

        The base body follows ``poses`` as the waypoints of a path at times ``k / rate``
        (linear between them), and the sensor takes one frame per pose, so a sweep sees
        exactly those poses. The whisker is mounted at the body's origin along its
        heading.

        Parameters
        ----------
        whisker : tactile.whisker.Whisker
            The whisker (named ``"w"`` in the scene).
        poses : array_like, shape (n, 3)
            Base poses ``(x, y, heading)``: m, m, rad; ``n >= 2``.
        mu : float
            Friction coefficient of the whisker, ``>= 0``.
        obstacles : sequence of (array_like of shape (2,), float)
            Centre (m) and radius (m) of each obstacle, fixed.
        rate : float
            Sensor rate, Hz.

        Returns
        -------
        Scene

        Raises
        ------
        SceneError
            On an invalid value (named by its scene-file path, e.g.
            ``base.motion[0].waypoints[3][1]``), or when the whisker's base lies inside or
            on an obstacle at the first pose.
        """
        if not isinstance(whisker, Whisker):
            raise errors.TactileTypeError(f"whisker: must be a Whisker, got {whisker!r:.80}")
        rate = check_positive("sensor.rate", rate)
        rows = [[k / rate, *map(float, pose)] for k, pose in enumerate(np.asarray(poses))]
        waypoints = check_waypoints("base.motion[0].waypoints", rows, 3)
        frames = check_integer("sensor.frames", len(rows), minimum=1, maximum=MAX_FRAMES)
        mounted = MountedWhisker(
            "w", (0.0, 0.0), 0.0, whisker, check_nonnegative("whiskers[0].mu", mu)
        )
        posts = []
        for i, (centre, radius) in enumerate(obstacles):
            path = _index("obstacles", i)
            cx, cy = check_vector(_key(path, "centre"), [float(v) for v in centre], 2)
            posts.append(Obstacle((cx, cy), check_positive(_key(path, "radius"), radius), None,
                                  None, None, path))  # fmt: skip
        scene = cls(
            name="",
            description="",
            whiskers=(mounted,),
            obstacles=tuple(posts),
            base=BaseProgram((0.0, 0.0, 0.0), (BasePath(waypoints),), ()),
            sensor=Sensor(rate=rate, frames=frames),
        )
        _check_bases_clear(scene)
        return scene


def _check_bases_clear(scene: Scene) -> None:
    """Raise if a whisker's base lies inside or on an obstacle at ``t = 0``."""
    if not scene.obstacles:
        return
    bases = whisker_base_poses(scene, 0.0)[:, :2]
    centres = obstacle_centres(scene.obstacles, 0.0)
    radii = np.array([o.radius for o in scene.obstacles])
    with np.errstate(all="ignore"):
        gap = np.linalg.norm(centres[None, :, :] - bases[:, None, :], axis=-1) - radii
    hit = np.argwhere(gap <= 0.0)
    if hit.size:
        w, k = (int(v) for v in hit[0])
        o = scene.obstacles[k]
        b = bases[w]
        raise SceneError(
            f"{o.source}: overlapping base and obstacle: whiskers[{w}] ({scene.whiskers[w].name})"
            f" has its base at ({b[0]:.6g}, {b[1]:.6g}) m at t = 0, inside or on the obstacle,"
            f" got centre ({centres[k, 0]:.6g}, {centres[k, 1]:.6g}) m, radius {o.radius!r} m"
        )


def check_sweep_arguments(
    scene: Any, *, frames: Any = None, detail: Any = False, progress: Any = None
) -> int | None:
    """Check the arguments of :func:`tactile.simulate.sweep_scene` and return ``frames``.

    Parameters
    ----------
    scene : Scene
        The scene (a path is refused: read it with :func:`tactile.scene.load_scene`).
    frames : int or None
        How many of the sensor's frames to sweep: a Python or numpy integer ``>= 1``
        (more than the scene has means all of them), or ``None`` for all.
    detail : bool
        Whether to return shapes and contacts.
    progress : object or None
        A progress display with ``update`` and ``close`` methods
        (:class:`tactile.progress.Progress`).

    Returns
    -------
    int or None
        ``frames`` as a Python int.

    Raises
    ------
    TypeError
        (:class:`tactile.errors.TactileTypeError`) for an argument of the wrong type.
    TactileInputError
        For ``frames < 1``.
    """
    if not isinstance(scene, Scene):
        hint = " (read the file with tactile.scene.load_scene)" if isinstance(scene, str) else ""
        raise errors.TactileTypeError(
            f"scene: must be a Scene{hint}, got {type(scene).__name__} {scene!r:.80}"
        )
    if frames is not None:
        if isinstance(frames, bool) or not isinstance(frames, numbers.Integral):
            raise errors.TactileTypeError(f"frames: must be an integer, got {frames!r}")
        if frames < 1:
            raise TactileInputError(f"frames: must be >= 1, got {frames!r}")
        frames = int(frames)
    count: int | None = frames
    if not isinstance(detail, bool):
        raise errors.TactileTypeError(f"detail: must be True or False, got {detail!r}")
    if progress is not None and not all(
        callable(getattr(progress, name, None)) for name in ("update", "close")
    ):
        raise errors.TactileTypeError(
            f"progress: must have update and close methods (tactile.progress.Progress), "
            f"got {progress!r:.80}"
        )
    return count
