"""Reading scene files (TOML, docs/scenes.md), and the built-in default scene."""

from __future__ import annotations

import os
import tomllib

from tactile.errors import TactileTypeError
from tactile.scene.schema import Scene, SceneError

__all__ = ["DEFAULT_SCENE_TOML", "default_scene", "load_scene", "loads_scene"]

#: The built-in demo: a robot whisker (nitinol, 80 mm long, 0.25 mm section radius,
#: E = 75 GPa, so EI = 2.30e-4 N·m²) whisked at 2 Hz between two posts, one met during
#: protraction and one during retraction, sampled at 500 Hz with realistic noise and
#: 16-bit quantisation.
DEFAULT_SCENE_TOML = """\
name = "default"
description = "A nitinol whisker whisked between two posts, one on each side."

[[base.motion]]
kind = "whisk"
frequency = 2.0           # Hz
amplitude = 0.45          # rad
setpoint = 0.0            # rad
phase = 0.0               # rad

[[whiskers]]
name = "C1"
offset = [0.0, 0.0]       # m
angle = 0.0               # rad
length = 0.080            # m
youngs_modulus = 75e9     # Pa, nitinol (austenite)
section_radius = 0.25e-3  # m
mu = 0.2

[[obstacles]]             # met during protraction
centre = [0.045, 0.012]   # m
radius = 0.003            # m

[[obstacles]]             # below the whisker: met during retraction
centre = [0.055, -0.016]  # m
radius = 0.004            # m
mu = 0.35

[sensor]
rate = 500.0              # Hz
duration = 1.0            # s: two whisks
seed = 20200601
noise = { fx = 2e-4, fy = 2e-4, m = 4e-6 }                   # N, N, N·m
bias = { fx = 0.0, fy = 0.0, m = 0.0 }
quantisation = { fx = 1.5e-5, fy = 1.5e-5, m = 3e-7 }        # 16-bit ADC steps
"""


def loads_scene(text: str, *, source: str = "<string>") -> Scene:
    """Parse and validate a scene from TOML text.

    Parameters
    ----------
    text : str
        The TOML document.
    source : str
        Where it came from, named in the message of a :class:`SceneError` for invalid
        TOML; an invalid scene raises as :meth:`Scene.from_dict` does.

    Raises
    ------
    TypeError
        (:class:`tactile.errors.TactileTypeError`) if ``text`` or ``source`` is not a
        ``str`` (bytes must be decoded first; :func:`load_scene` reads a file).
    """
    if not isinstance(text, str):
        raise TactileTypeError(
            f"text: must be a str of TOML (decode bytes first, or read a file with "
            f"load_scene), got {type(text).__name__} {text!r:.80}"
        )
    if not isinstance(source, str):
        raise TactileTypeError(f"source: must be a str, got {source!r}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"{source}: invalid TOML: {err}") from None
    except RecursionError:  # tomllib recurses once per level of nested arrays or tables
        raise SceneError(f"{source}: invalid TOML: arrays or tables nested too deeply") from None
    return Scene.from_dict(data)


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read, parse and validate a scene file (a :class:`SceneError` for every failure).

    Parameters
    ----------
    path : str or path-like
        A ``.toml`` scene file: UTF-8 TOML as docs/scenes.md describes.

    Returns
    -------
    Scene
        The validated scene.

    Raises
    ------
    TypeError
        (:class:`tactile.errors.TactileTypeError`) if ``path`` is not a ``str`` or
        path-like object (an integer would be read as an open file descriptor).
    """
    if not isinstance(path, str | os.PathLike):
        raise TactileTypeError(
            f"path: must be a str or path-like, got {type(path).__name__} {path!r:.80}"
        )
    if not os.fspath(path):
        raise SceneError(f"path: must name a scene file, got {path!r}")
    try:
        with open(path, "rb") as f:
            raw = f.read()
        text = raw.decode("utf-8")
    except OSError as err:
        raise SceneError(f"{os.fspath(path)}: cannot read scene file: {err.strerror}") from None
    except UnicodeDecodeError as err:
        raise SceneError(f"{os.fspath(path)}: not UTF-8: {err.reason}") from None
    except ValueError as err:  # a NUL inside the path
        raise SceneError(f"path: cannot be opened ({err}), got {path!r}") from None
    return loads_scene(text, source=os.fspath(path))


def default_scene() -> Scene:
    """The built-in demo scene, :data:`DEFAULT_SCENE_TOML`.

    Returns
    -------
    Scene
        A nitinol whisker (80 mm, ``EI = 2.3e-4 N m^2``) whisked at 2 Hz between two
        posts, one on each side, sampled at 500 Hz with sensor noise and quantisation.
    """
    return loads_scene(DEFAULT_SCENE_TOML, source="<default scene>")
