"""tactile: robotic whisker sensing.

A slender elastic whisker (a large-deflection elastica) sweeps through 2D scenes of
round obstacles with Coulomb friction; tactile computes the base moment and forces a
whisker sensor measures, and estimates the obstacles' positions and radii back from
those signals.

The pipeline, in SI units::

    import tactile

    scene = tactile.load_scene("scenes/single_post_whisk.toml")
    signals = tactile.sweep(scene, detail=True)
    estimates = tactile.estimate(signals, scene)
    tactile.record("sweep.rrd", scene, signals)

Names
-----
Whisker, Scene, load_scene, default_scene
    What is swept (:mod:`tactile.scene`, docs/scenes.md).
sweep, Signals
    The sensor's signals per frame and whisker (:mod:`tactile.simulate`).
estimate, Estimates
    Obstacles from the signals (:mod:`tactile.estimation`, docs/estimators.md).
record
    A rerun recording of a sweep (:mod:`tactile.recording`).
contact
    The canonical single-contact core, nondimensional (:mod:`tactile.mechanics`,
    docs/mechanics.md).
TactileInputError, TactileTypeError, SolverStalled
    The typed errors (:mod:`tactile.errors`): bad input is a ``ValueError`` (or a
    ``TypeError`` for a wrong type) naming the argument and the value.

The names are imported on first use, so ``import tactile`` stays light.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_HOMES = {
    "Whisker": "tactile.whisker",
    "Scene": "tactile.scene.schema",
    "load_scene": "tactile.scene.load",
    "default_scene": "tactile.scene.load",
    "sweep": "tactile.api",
    "Signals": "tactile.simulate",
    "estimate": "tactile.api",
    "Estimates": "tactile.estimation.protocol",
    "record": "tactile.api",
    "contact": "tactile.api",
    "TactileInputError": "tactile.errors",
    "TactileTypeError": "tactile.errors",
    "SolverStalled": "tactile.errors",
}

__all__ = [
    "__version__", "Whisker", "Scene", "load_scene", "default_scene", "sweep", "Signals",
    "estimate", "Estimates", "record", "contact", "TactileInputError", "TactileTypeError",
    "SolverStalled",
]  # fmt: skip

if TYPE_CHECKING:
    from tactile.api import contact, estimate, record, sweep
    from tactile.errors import SolverStalled, TactileInputError, TactileTypeError
    from tactile.estimation.protocol import Estimates
    from tactile.scene.load import default_scene, load_scene
    from tactile.scene.schema import Scene
    from tactile.simulate import Signals
    from tactile.whisker import Whisker


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'tactile' has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return list(__all__)
