"""Scenes: whiskers on a moving base, round obstacles, a base sensor (docs/scenes.md).

* :mod:`tactile.scene.schema`: the frozen value types and the one place that validates
  scene input (:class:`SceneError` names the field and the value);
* :mod:`tactile.scene.load`: TOML files and the built-in default scene;
* :mod:`tactile.scene.motion`: the base's motions and the kinematics, pure numpy
  functions of time;
* :mod:`tactile.scene.world`: the pymunk adapter (kinematic bodies, broad phase), the
  only importer of pymunk. ``World`` is imported from it on first use, so that loading
  a scene does not import pymunk.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from tactile.scene.load import DEFAULT_SCENE_TOML, default_scene, load_scene, loads_scene
from tactile.scene.schema import Scene, SceneError

if TYPE_CHECKING:
    from tactile.scene.world import World

__all__ = [
    "DEFAULT_SCENE_TOML",
    "Scene",
    "SceneError",
    "World",
    "default_scene",
    "load_scene",
    "loads_scene",
]


def __getattr__(name: str) -> Any:
    if name == "World":
        from tactile.scene.world import World

        return World
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
