"""The public Python functions with wrong types and values: :func:`tactile.scene.load_scene`
and :func:`~tactile.scene.loads_scene`, :func:`tactile.simulate.sweep_scene`,
:class:`tactile.mechanics.quasistatic.ContactProblem` and
:func:`~tactile.mechanics.quasistatic.sweep`, :class:`tactile.whisker.Whisker`, and
:func:`tactile.estimation.signals.read_signals`.

Each case holds to :mod:`tests.fuzz.contract`: it returns, or raises
:class:`~tactile.errors.TactileInputError` or :class:`TypeError` naming the argument.
A number is a real number that is not a bool or a string (tactile.scene.schema).
"""

from __future__ import annotations

import math
import os
import pathlib

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tactile.estimation.signals import Frames, read_signals
from tactile.mechanics.drive import MODES
from tactile.mechanics.quasistatic import ContactProblem, SweepResult, sweep
from tactile.scene import Scene, load_scene, loads_scene
from tactile.simulate import Signals, sweep_scene
from tactile.whisker import Whisker
from tests.fuzz.contract import Expect, api_case, fuzz_settings
from tests.strategies import TINY_SCENE, wrong_values

SETTINGS = fuzz_settings(40)

EITHER, VALID, REJECT = Expect.EITHER, Expect.VALID, Expect.REJECT
SCENE = loads_scene(TINY_SCENE)
ROTATION = MODES["rotation"]
PROBLEM = ContactProblem(ROTATION(0.1), 3.0, 0.2)


def returns(kind: type):  # type: ignore[no-untyped-def]
    """A ``check`` that the value returned is a ``kind``."""
    return lambda value: None if isinstance(value, kind) else f"returned {value!r}"


def case(label: str, call, expect: Expect, names, kind: type | None = None) -> None:  # type: ignore[no-untyped-def]
    api_case(call, expect=expect, names=names, check=kind and returns(kind), label=label)


#: Values that are not a path (small integers and bools are left out: ``open`` takes
#: them as file descriptors, 0-2 being this process's standard streams).
NOT_PATHS = [None, 1.5, ["scene.toml"], {}, object(), 2.5j]


@pytest.mark.parametrize("value", NOT_PATHS, ids=lambda v: type(v).__name__)
@pytest.mark.parametrize("function", [load_scene, read_signals], ids=lambda f: f.__name__)
def test_path_arguments_of_the_wrong_type(function, value):
    case(f"{function.__name__}({value!r})", lambda: function(value), REJECT, "path")


PATHS = {
    "str": (lambda f, p: os.fspath(p), VALID),
    "bytes": (lambda f, p: os.fsencode(p), EITHER),
    "pathlib": (lambda f, p: pathlib.Path(p), VALID),
    "NUL inside": (lambda f, p: os.fspath(p) + "\0x", REJECT),
    "an unopened descriptor": (lambda f, p: 987654, REJECT),
    "empty": (lambda f, p: "", REJECT),
}


@pytest.mark.parametrize("name", sorted(PATHS))
@pytest.mark.parametrize("function", [load_scene, read_signals], ids=lambda f: f.__name__)
def test_path_arguments(function, name, files):
    make, expect = PATHS[name]
    path = make(files, files.scene if function is load_scene else files.csv)
    kind = Scene if function is load_scene else Frames
    case(f"{function.__name__}({path!r})", lambda: function(path), expect,
         ("path", os.fsdecode(path) if isinstance(path, bytes) else str(path)), kind)  # fmt: skip


LOADS = {
    "None": ((None,), {}, REJECT, "text"),
    "an int": ((123,), {}, REJECT, "text"),
    "bytes": ((TINY_SCENE.encode(),), {}, REJECT, "text"),
    "a dict": (({"sensor": {}},), {}, REJECT, "text"),
    "a list of lines": ((TINY_SCENE.splitlines(),), {}, REJECT, "text"),
    "the scene": ((TINY_SCENE,), {}, VALID, "text"),
    "source not a str, bad TOML": (("= 1",), {"source": 123}, REJECT, ("source", "TOML")),
    "source positional": ((TINY_SCENE, "here"), {}, REJECT, "loads_scene"),
    "unknown keyword": ((TINY_SCENE,), {"strict": True}, REJECT, "strict"),
    "NUL in the text": ((TINY_SCENE + "\0",), {}, REJECT, ()),
    "lone surrogate": ((TINY_SCENE + '\nx = "\ud800"\n',), {}, REJECT, ()),
}


@pytest.mark.parametrize("name", sorted(LOADS))
def test_loads_scene(name):
    args, kwargs, expect, names = LOADS[name]
    case(f"loads_scene {name}", lambda: loads_scene(*args, **kwargs), expect, names, Scene)


SWEEP_SCENE = {
    "scene None": ((None,), {}, REJECT, "scene"),
    "scene a path": ((TINY_SCENE,), {}, REJECT, "scene"),
    "scene a dict": (({"sensor": {}},), {}, REJECT, "scene"),
    "frames 3": ((SCENE,), {"frames": 3}, VALID, "frames"),
    "frames None": ((SCENE,), {"frames": None}, VALID, "frames"),
    "frames 1e12": ((SCENE,), {"frames": 10**12}, EITHER, "frames"),
    "frames numpy int": ((SCENE,), {"frames": np.int64(3)}, EITHER, "frames"),
    "frames 0": ((SCENE,), {"frames": 0}, REJECT, "frames"),
    "frames -1": ((SCENE,), {"frames": -1}, REJECT, "frames"),
    "frames 1.5": ((SCENE,), {"frames": 1.5}, REJECT, "frames"),
    "frames nan": ((SCENE,), {"frames": math.nan}, REJECT, "frames"),
    "frames '3'": ((SCENE,), {"frames": "3"}, REJECT, "frames"),
    "frames True": ((SCENE,), {"frames": True}, REJECT, "frames"),
    "detail 'yes'": ((SCENE,), {"frames": 2, "detail": "yes"}, EITHER, "detail"),
    "progress an object": ((SCENE,), {"frames": 2, "progress": object()}, REJECT, "progress"),
    "unknown keyword": ((SCENE,), {"rate": 10.0}, REJECT, "rate"),
}


@pytest.mark.parametrize("name", sorted(SWEEP_SCENE))
def test_sweep_scene(name):
    args, kwargs, expect, names = SWEEP_SCENE[name]
    case(f"sweep_scene {name}", lambda: sweep_scene(*args, **kwargs), expect, names, Signals)


#: Wrong values of a real-number argument, and what each deserves when the least valid
#: value is 0 (``>= 0``).
REALS = [
    (math.nan, REJECT), (math.inf, REJECT), (-math.inf, REJECT), (-1.0, REJECT),
    (1e308, EITHER), (5e-324, EITHER), (-0.0, EITHER), ("0.2", REJECT), (None, REJECT),
    ([0.2], REJECT), (True, REJECT), (1 + 0j, REJECT), (np.float64(0.2), VALID),
]  # fmt: skip


def positive(value: object, expect: Expect) -> Expect:
    """``expect`` for an argument that must be ``> 0``."""
    zero = isinstance(value, float) and value == 0.0
    return REJECT if zero else expect


@pytest.mark.parametrize(("value", "expect"), REALS, ids=lambda v: repr(v))
@pytest.mark.parametrize("argument", ["length", "mu", "force_limit", "drive"])
def test_contact_problem(argument, value, expect):
    given = {"drive": ROTATION(0.1), "length": 3.0, "mu": 0.2, "force_limit": 1e6}
    given[argument] = value
    if argument == "length":
        expect = REJECT if isinstance(value, float) and value <= 1.0 else expect
    if argument == "force_limit":  # inf: never blocked
        expect = EITHER if value == math.inf else positive(value, expect)
    if argument == "drive":
        expect = REJECT
    case(f"ContactProblem({argument}={value!r})", lambda: ContactProblem(**given), expect,
         argument, ContactProblem)  # fmt: skip


@pytest.mark.parametrize(("value", "expect"), REALS, ids=lambda v: repr(v))
@pytest.mark.parametrize("argument", ["radius", "reverse_at"])
def test_drive(argument, value, expect):
    given = {"radius": 0.1, argument: value}
    if argument == "reverse_at":
        expect = VALID if value is None else positive(value, expect)  # None: no reversal
    for mode, drive in MODES.items():
        case(f"{mode}({argument}={value!r})", lambda d=drive: d(**given), expect, argument)


SWEEPS = {
    "until 0.1": ({"until": 0.1}, VALID, "until"),
    "until nan": ({"until": math.nan}, REJECT, "until"),
    "until inf": ({"until": math.inf}, EITHER, "until"),
    "until -1": ({"until": -1.0}, REJECT, "until"),
    "until 0": ({"until": 0.0}, REJECT, "until"),
    "until '0.1'": ({"until": "0.1"}, REJECT, "until"),
    "until [0.1]": ({"until": [0.1]}, REJECT, "until"),
    "until 1e-300": ({"until": 1e-300}, EITHER, "until"),
    "until 1e308": ({"until": 1e308}, EITHER, "until"),
    "at [0.1, 0.2]": ({"at": [0.1, 0.2]}, VALID, "at"),
    "at []": ({"at": []}, EITHER, "at"),
    "at [nan]": ({"at": [math.nan]}, REJECT, "at"),
    "at [inf]": ({"at": [math.inf]}, REJECT, "at"),
    "at [-1]": ({"at": [-1.0]}, REJECT, "at"),
    "at 'abc'": ({"at": "abc"}, REJECT, "at"),
    "at nested": ({"at": [[0.1, 0.2]]}, REJECT, "at"),
    "at a scalar": ({"at": 0.1}, EITHER, "at"),
    "at out of order": ({"at": [0.5, 0.1]}, EITHER, "at"),
    "at [None]": ({"at": [None]}, REJECT, "at"),
    "options a str": ({"options": "fast"}, REJECT, "options"),
    "options None": ({"options": None}, EITHER, "options"),
    "energies 'no'": ({"energies": "no", "until": 0.1}, EITHER, "energies"),
    "unknown keyword": ({"tol": 1e-9}, REJECT, "tol"),
}


@pytest.mark.parametrize("name", sorted(SWEEPS))
def test_sweep(name):
    kwargs, expect, names = SWEEPS[name]
    case(f"sweep(problem, {name})", lambda: sweep(PROBLEM, **kwargs), expect, names, SweepResult)


@pytest.mark.parametrize("problem", [None, "rotation", ROTATION(0.1), {"length": 3.0}], ids=repr)
def test_sweep_problem_of_the_wrong_type(problem):
    case(f"sweep({problem!r})", lambda: sweep(problem), REJECT, "problem")


@pytest.mark.parametrize(("value", "expect"), REALS, ids=lambda v: repr(v))
@pytest.mark.parametrize("argument", ["length", "EI"])
def test_whisker_length_and_stiffness(argument, value, expect):
    given = {"length": 0.08, "EI": 2.3e-4, argument: value}
    case(f"Whisker({argument}={value!r})", lambda: Whisker(**given), positive(value, expect),
         argument, Whisker)  # fmt: skip


WHISKERS = {
    "taper 2": ({"taper": 2.0}, VALID, "taper"),
    "taper inf": ({"taper": math.inf}, VALID, "taper"),
    "taper 0.5": ({"taper": 0.5}, REJECT, "taper"),
    "taper nan": ({"taper": math.nan}, REJECT, "taper"),
    "taper -1": ({"taper": -1.0}, REJECT, "taper"),
    "taper '2'": ({"taper": "2"}, REJECT, "taper"),
    "taper None": ({"taper": None}, REJECT, "taper"),
    "curvature 5": ({"rest_curvature": 5.0}, VALID, "rest_curvature"),
    "curvature samples": ({"rest_curvature": [1.0, 2.0, 3.0]}, VALID, "rest_curvature"),
    "curvature array": ({"rest_curvature": np.array([1.0, 2.0])}, VALID, "rest_curvature"),
    "curvature one sample": ({"rest_curvature": [1.0]}, REJECT, "rest_curvature"),
    "curvature no samples": ({"rest_curvature": []}, REJECT, "rest_curvature"),
    "curvature nan sample": ({"rest_curvature": [math.nan, 1.0]}, REJECT, "rest_curvature"),
    "curvature nan": ({"rest_curvature": math.nan}, REJECT, "rest_curvature"),
    "curvature 1e308": ({"rest_curvature": 1e308}, EITHER, "rest_curvature"),
    "curvature text": ({"rest_curvature": "x"}, REJECT, "rest_curvature"),
    "curvature a dict": ({"rest_curvature": {}}, REJECT, "rest_curvature"),
    "curvature nested": ({"rest_curvature": [[1.0, 2.0]]}, REJECT, "rest_curvature"),
    "stiffness falling": ({"stiffness": [1.0, 0.5]}, VALID, "stiffness"),
    "stiffness first not 1": ({"stiffness": [2.0, 1.0]}, REJECT, "stiffness"),
    "stiffness zero": ({"stiffness": [1.0, 0.0]}, REJECT, "stiffness"),
    "stiffness negative": ({"stiffness": [1.0, -1.0]}, REJECT, "stiffness"),
    "stiffness one sample": ({"stiffness": [1.0]}, REJECT, "stiffness"),
    "stiffness text": ({"stiffness": ["a", "b"]}, REJECT, "stiffness"),
    "stiffness a str": ({"stiffness": "ab"}, REJECT, "stiffness"),
    "stiffness and taper": ({"stiffness": [1.0, 0.5], "taper": 2.0}, EITHER, "stiffness"),
    "unknown keyword": ({"radius": 1e-3}, REJECT, "radius"),
}


@pytest.mark.parametrize("name", sorted(WHISKERS))
def test_whisker(name):
    kwargs, expect, names = WHISKERS[name]
    case(f"Whisker({name})", lambda: Whisker(0.08, 2.3e-4, **kwargs), expect, names, Whisker)


CONSTRUCTORS = {
    "material": (lambda: Whisker.from_material(0.08, 75e9, 0.25e-3), VALID, ()),
    "material, radius 0": (lambda: Whisker.from_material(0.08, 75e9, 0.0), REJECT, "radius"),
    "material, modulus nan": (lambda: Whisker.from_material(0.08, math.nan, 1e-4), REJECT,
                              "youngs_modulus"),
    "material, modulus 1e308": (lambda: Whisker.from_material(0.08, 1e308, 10.0), REJECT, "EI"),
    "material, radius '1'": (lambda: Whisker.from_material(0.08, 75e9, "1"), REJECT, "radius"),
    "preset rat": (lambda: Whisker.preset("rat"), VALID, ()),
    "preset unknown": (lambda: Whisker.preset("cat"), REJECT, "preset"),
    "preset None": (lambda: Whisker.preset(None), REJECT, "preset"),
    "preset a list": (lambda: Whisker.preset(["rat"]), REJECT, "preset"),
    "preset, length -1": (lambda: Whisker.preset("rat", length=-1.0), REJECT, "length"),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(CONSTRUCTORS))
def test_whisker_constructors(name):
    call, expect, names = CONSTRUCTORS[name]
    case(f"Whisker {name}", call, expect, names, Whisker)


# -- generated ------------------------------------------------------------------------------


@SETTINGS
@given(argument=st.sampled_from(["length", "EI", "taper", "rest_curvature", "stiffness"]),
       value=wrong_values())  # fmt: skip
def test_generated_whisker_arguments(argument, value):
    given = {"length": 0.08, "EI": 2.3e-4, argument: value}
    case(f"Whisker({argument}={value!r})", lambda: Whisker(**given), EITHER, argument, Whisker)


@SETTINGS
@given(argument=st.sampled_from(["length", "mu", "force_limit"]), value=wrong_values())
def test_generated_contact_problem_arguments(argument, value):
    given = {"drive": ROTATION(0.1), "length": 3.0, "mu": 0.2, argument: value}
    case(f"ContactProblem({argument}={value!r})", lambda: ContactProblem(**given), EITHER,
         argument, ContactProblem)  # fmt: skip


@SETTINGS
@given(argument=st.sampled_from(["until", "at"]), value=wrong_values())
def test_generated_sweep_arguments(argument, value):
    case(f"sweep(problem, {argument}={value!r})", lambda: sweep(PROBLEM, **{argument: value}),
         EITHER, argument, SweepResult)  # fmt: skip


@SETTINGS
@given(value=wrong_values())
def test_generated_sweep_scene_frames(value):
    case(f"sweep_scene(scene, frames={value!r})", lambda: sweep_scene(SCENE, frames=value),
         EITHER, "frames", Signals)  # fmt: skip
