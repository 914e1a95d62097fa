"""Bad input at the Python entry points of the mechanics, units and scene packages.

Each call raises at the entry point, with one line naming the argument and the value: a
:class:`TactileInputError` (a ValueError) for a bad value, a TypeError for a wrong type
(:class:`TactileTypeError` is both). numpy scalars are numbers; ``bool`` is not.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tactile import errors
from tactile.errors import TactileInputError, TactileTypeError
from tactile.mechanics.drive import Rotation, Translation
from tactile.mechanics.quasistatic import ContactProblem, check_controls, sweep
from tactile.scene import default_scene, load_scene, loads_scene, schema
from tactile.scene.load import DEFAULT_SCENE_TOML
from tactile.units import contact_history
from tactile.whisker import Whisker

NAN = math.nan
PROBLEM = ContactProblem(Rotation(0.1), 3.0, 0.2)
REVERSING = ContactProblem(Translation(0.1, reverse_at=1.0), 3.0, 0.2)
WHISKER = Whisker(0.08, 2.3e-4)
SCENE = default_scene()


def _history(**kw):  # type: ignore[no-untyped-def]
    args = {"contact_distance": 0.04, "obstacle_radius": 0.004, "mu": 0.2} | kw
    return lambda: contact_history(args.pop("mode", "rotation"), args.pop("whisker", WHISKER),
                                   **args)  # fmt: skip


#: (call, exception type, substring of the message)
BAD_CALLS = {
    # ContactProblem(drive, length, mu, force_limit)
    "problem: drive a str": (lambda: ContactProblem("rotation", 3, 0.2), TypeError,
                             "drive: must be a Drive (Translation(radius), Rotation(radius), "
                             "...), got 'rotation'"),
    "problem: length a str": (lambda: ContactProblem(Rotation(0.1), "3", 0.2), TypeError,
                              "length: must be a real number, got '3'"),
    "problem: length a bool": (lambda: ContactProblem(Rotation(0.1), True, 0.2), TypeError,
                               "length: must be a real number, got True"),
    "problem: length 1": (lambda: ContactProblem(Rotation(0.1), 1.0, 0.2), TactileInputError,
                          "length: L_w/L must be > 1 for contact to happen, got 1.0"),
    "problem: mu a bool": (lambda: ContactProblem(Rotation(0.1), 3.0, True), TypeError,
                           "mu: must be a real number, got True"),
    "problem: mu nan": (lambda: ContactProblem(Rotation(0.1), 3.0, NAN), TactileInputError,
                        "mu: must be finite, got nan"),
    "problem: force_limit 0": (lambda: ContactProblem(Rotation(0.1), 3.0, 0.2, 0.0),
                               TactileInputError, "force_limit: must be > 0, got 0.0"),
    # sweep(problem, until=, at=, options=, energies=)
    "sweep: None": (lambda: sweep(None), TypeError,
                    "problem: must be a ContactProblem, got None"),
    "sweep: a drive": (lambda: sweep(Rotation(0.1)), TypeError,
                       "problem: must be a ContactProblem, got Rotation("),
    "sweep: at nan": (lambda: sweep(PROBLEM, at=[NAN]), TactileInputError,
                      "at: controls must be finite and >= 0, got nan"),
    "sweep: at negative": (lambda: sweep(PROBLEM, at=[0.5, -0.1]), TactileInputError,
                           "at: controls must be finite and >= 0, got -0.1"),
    "sweep: at falling": (lambda: sweep(PROBLEM, at=[1.0, 0.5]), TactileInputError,
                          "must be nondecreasing, got 0.5 after 1.0"),
    "sweep: at a str": (lambda: sweep(PROBLEM, at="0.5"), TypeError,
                        "at: must be a 1-D sequence of real numbers, got '0.5'"),
    "sweep: at a scalar": (lambda: sweep(PROBLEM, at=0.5), TypeError,
                           "at: must be a 1-D sequence of real numbers, got 0.5"),
    "sweep: at 2-D": (lambda: sweep(PROBLEM, at=[[0.5]]), TypeError,
                      "at: must be a 1-D sequence of real numbers, got [[0.5]]"),
    "sweep: at bools": (lambda: sweep(PROBLEM, at=[True, 0.5]), TypeError,
                        "at: must be a 1-D sequence of real numbers, got [True, 0.5]"),
    "sweep: at None inside": (lambda: sweep(PROBLEM, at=[0.5, None]), TypeError,
                              "at[1]: must be a real number, got None"),
    "sweep: at past the reversal": (lambda: sweep(REVERSING, at=[0.5, 1.5]), TactileInputError,
                                    "at: controls beyond the reversal at 1.0 are never "
                                    "reached, got 1.5"),
    "sweep: at rising after falling": (lambda: sweep(REVERSING, at=[0.5, 0.3, 0.4]),
                                       TactileInputError,
                                       "must rise and then fall, got 0.4 after 0.3"),
    "sweep: until nan": (lambda: sweep(PROBLEM, until=NAN), TactileInputError,
                         "until: must be finite, got nan"),
    "sweep: until 0": (lambda: sweep(PROBLEM, until=0), TactileInputError,
                       "until: must be > 0, got 0"),
    "sweep: until a str": (lambda: sweep(PROBLEM, until="1"), TypeError,
                           "until: must be a real number, got '1'"),
    "sweep: options a dict": (lambda: sweep(PROBLEM, options={"tol": 1e-9}), TypeError,
                              "options: must be an Options, got {'tol': 1e-09}"),
    "sweep: energies a str": (lambda: sweep(PROBLEM, energies="no"), TypeError,
                              "energies: must be True or False, got 'no'"),
    # scenes
    "load_scene: an int": (lambda: load_scene(123), TypeError,
                           "path: must be a str or path-like, got int 123"),
    "load_scene: None": (lambda: load_scene(None), TypeError,
                         "path: must be a str or path-like, got NoneType None"),
    "load_scene: empty": (lambda: load_scene(""), TactileInputError,
                          "path: must name a scene file, got ''"),
    "load_scene: a NUL": (lambda: load_scene("a\0b.toml"), TactileInputError,
                          "path: cannot be opened (embedded null byte), got 'a\\x00b.toml'"),
    "loads_scene: nested deep": (lambda: loads_scene("x = " + "[" * 5000 + "]" * 5000),
                                 TactileInputError,
                                 "<string>: invalid TOML: arrays or tables nested too deeply"),
    "loads_scene: bytes": (lambda: loads_scene(DEFAULT_SCENE_TOML.encode()), TypeError,
                           "text: must be a str of TOML (decode bytes first, or read a file "
                           "with load_scene), got bytes b'name"),
    "loads_scene: source an int": (lambda: loads_scene(DEFAULT_SCENE_TOML, source=1),
                                   TypeError, "source: must be a str, got 1"),
    "sweep_scene: a path": (lambda: schema.check_sweep_arguments("path.toml"), TypeError,
                            "scene: must be a Scene (read the file with "
                            "tactile.scene.load_scene), got str 'path.toml'"),
    "sweep_scene: a dict": (lambda: schema.check_sweep_arguments({}), TypeError,
                            "scene: must be a Scene, got dict {}"),
    "sweep_scene: frames 0": (lambda: schema.check_sweep_arguments(SCENE, frames=0),
                              TactileInputError, "frames: must be >= 1, got 0"),
    "sweep_scene: frames np 0": (lambda: schema.check_sweep_arguments(SCENE,
                                                                      frames=np.int64(0)),
                                 TactileInputError, "frames: must be >= 1, got "),
    "sweep_scene: frames a float": (lambda: schema.check_sweep_arguments(SCENE, frames=5.0),
                                    TypeError, "frames: must be an integer, got 5.0"),
    "sweep_scene: frames a bool": (lambda: schema.check_sweep_arguments(SCENE, frames=True),
                                   TypeError, "frames: must be an integer, got True"),
    "sweep_scene: detail a str": (lambda: schema.check_sweep_arguments(SCENE, detail="yes"),
                                  TypeError, "detail: must be True or False, got 'yes'"),
    "sweep_scene: progress": (lambda: schema.check_sweep_arguments(SCENE, progress=3),
                              TypeError, "progress: must have update and close methods"),
    # Whisker(length, EI, taper, rest_curvature, stiffness)
    "whisker: length a str": (lambda: Whisker("0.08", 2.3e-4), TypeError,
                              "length: must be a real number, got '0.08'"),
    "whisker: length a bool": (lambda: Whisker(True, 1.0), TypeError,
                               "length: must be a real number, got True"),
    "whisker: EI None": (lambda: Whisker(0.08, None), TypeError,
                         "EI: must be a real number, got None"),
    "whisker: EI 0": (lambda: Whisker(0.08, 0), TactileInputError, "EI: must be > 0, got 0"),
    "whisker: taper 0.5": (lambda: Whisker(0.08, 1e-4, taper=0.5), TactileInputError,
                           "taper: base/tip radius ratio must be >= 1, got 0.5"),
    "whisker: taper nan": (lambda: Whisker(0.08, 1e-4, taper=NAN), TactileInputError,
                           "taper: base/tip radius ratio must be >= 1, got nan"),
    "whisker: taper a str": (lambda: Whisker(0.08, 1e-4, taper="2"), TypeError,
                             "taper: must be a real number, got '2'"),
    "whisker: curvature a str": (lambda: Whisker(0.08, 1e-4, rest_curvature="1"), TypeError,
                                 "rest_curvature: must be a real number, got '1'"),
    "whisker: curvature sample": (lambda: Whisker(0.08, 1e-4, rest_curvature=[0.0, "x"]),
                                  TypeError, "rest_curvature[1]: must be a real number, got 'x'"),
    "whisker: curvature inf": (lambda: Whisker(0.08, 1e-4, rest_curvature=math.inf),
                               TactileInputError, "rest_curvature: must be finite, got inf"),
    "whisker: stiffness a number": (lambda: Whisker(0.08, 1e-4, stiffness=5), TypeError,
                                    "stiffness: must be a sequence of numbers, got 5"),
    "whisker: EI overflows": (lambda: Whisker.from_material(0.08, 1e300, 1e300),
                              TactileInputError, "radius: EI = E pi r^4 / 4 is not a positive "
                              "finite number for youngs_modulus 1e+300, got radius 1e+300"),
    "whisker: preset a list": (lambda: Whisker.preset(["steel"]), TypeError,
                               "preset: one of ['nitinol', 'rat', 'steel'], got ['steel']"),
    # contact_history(mode, whisker, ...)
    "history: mode a list": (_history(mode=["rotation"]), TypeError,
                             "mode: must be one of ['rotation', 'translation'], got ['rotation']"),
    "history: whisker a str": (_history(whisker="steel"), TypeError,
                               "whisker: must be a Whisker, got 'steel'"),
    "history: contact beyond the tip": (_history(contact_distance=0.08), TactileInputError,
                                        "contact_distance: must be < the whisker's length 0.08 "
                                        "m, got 0.08"),
    "history: until a str": (_history(until="1"), TypeError,
                             "until: must be a real number, got '1'"),
    "history: at falling": (_history(at=[0.5, 0.1]), TactileInputError,
                            "at: controls are matched in order along the path"),
}  # fmt: skip


@pytest.mark.parametrize(("call", "kind", "text"), list(BAD_CALLS.values()), ids=list(BAD_CALLS))
def test_bad_input_raises_at_the_entry_point_naming_argument_and_value(call, kind, text):
    with pytest.raises(kind) as err:
        call()
    message = str(err.value)
    assert text in message
    assert "\n" not in message
    assert isinstance(err.value, TactileInputError)  # one type for the CLI to report


def test_a_type_error_is_a_type_error_and_an_input_error():
    assert issubclass(TactileTypeError, TypeError)
    assert issubclass(TactileTypeError, TactileInputError)
    assert issubclass(TactileTypeError, ValueError)


#: (call, expected result): numpy scalars are numbers; stored values are Python floats.
GOOD_CALLS = {
    "whisker numpy": (lambda: Whisker(np.float64(0.08), np.float32(2.5e-4), np.int64(2)),
                      (0.08, float(np.float32(2.5e-4)), 2.0)),
    "whisker int": (lambda: Whisker(1, 2), (1.0, 2.0, 1.0)),
    "whisker cone": (lambda: Whisker(0.08, 1e-4, taper=math.inf), (0.08, 1e-4, math.inf)),
}  # fmt: skip


@pytest.mark.parametrize(("call", "expected"), list(GOOD_CALLS.values()), ids=list(GOOD_CALLS))
def test_whisker_numbers_are_stored_as_floats(call, expected):
    w = call()
    assert (w.length, w.EI, w.taper) == expected
    assert all(type(v) is float for v in (w.length, w.EI, w.taper))


def test_contact_problem_accepts_numpy_scalars_and_stores_floats():
    p = ContactProblem(Rotation(0.1), np.int64(3), np.float32(0.25), np.float64(1e5))
    assert (p.length, p.mu, p.force_limit) == (3.0, 0.25, 1e5)
    assert all(type(v) is float for v in (p.length, p.mu, p.force_limit))


def test_sweep_accepts_numpy_scalars():
    res = sweep(PROBLEM, until=np.float64(0.5), at=np.array([np.int64(0), np.float32(0.25)]))
    assert res.success, res.message
    assert [p.control for p in res.points] == pytest.approx([0.0, 0.25], abs=1e-15)


def test_sweep_scene_arguments_return_frames_as_an_int():
    frames = schema.check_sweep_arguments(SCENE, frames=np.int64(5), detail=False)
    assert frames == 5 and type(frames) is int
    assert schema.check_sweep_arguments(SCENE) is None


@pytest.mark.parametrize(("at", "reverse_at", "expected"), [
    ([0.1, 0.1, 0.5], None, [0.1, 0.1, 0.5]),
    ([0.2, 1.0, 0.5, 0.5, 0.0], 1.0, [0.2, 1.0, 0.5, 0.5, 0.0]),
    ([0.7, 0.3], 1.0, [0.7, 0.3]),
    ((np.int64(0), 2), None, [0.0, 2.0]),
])  # fmt: skip
def test_controls_that_a_sweep_can_match_in_order_pass(at, reverse_at, expected):
    out = check_controls("at", at, reverse_at)
    assert out.dtype == np.float64 and out.tolist() == expected


# -- one check_positive: errors and the scene schema agree --------------------------------

#: Values and what both ``check_positive`` functions make of them: a float, or refused.
POSITIVE = [
    (2, 2.0), (2.5, 2.5), (np.int64(3), 3.0), (np.float32(0.5), 0.5), (np.float64(4.0), 4.0),
    (True, None), (np.bool_(True), None), ("1", None), (None, None), (NAN, None),
    (math.inf, None), (-1.0, None), (0, None), (10**400, None), (1 + 0j, None),
]  # fmt: skip


@pytest.mark.parametrize(("value", "expected"), POSITIVE, ids=[repr(v) for v, _ in POSITIVE])
def test_the_two_check_positive_functions_agree(value, expected):
    results = []
    for check in (errors.check_positive, schema.check_positive):
        if expected is None:
            with pytest.raises(TactileInputError) as err:
                check("field", value)
            assert str(err.value).startswith("field: ")
            results.append(None)
        else:
            results.append(check("field", value))
    assert results == [expected, expected]
    assert all(type(r) is float for r in results if r is not None)


@pytest.mark.parametrize("value", [True, "1", None])
def test_a_wrong_type_is_a_type_error_from_errors_and_a_scene_error_from_the_schema(value):
    with pytest.raises(TypeError, match=r"^field: must be a real number, got "):
        errors.check_positive("field", value)
    with pytest.raises(schema.SceneError, match=r"^field: must be a number, got "):
        schema.check_positive("field", value)


# -- a contact that the program ends unloaded is released there ---------------------------


@pytest.mark.parametrize(("drive", "mu"), [
    (Translation(0.1, reverse_at=1.0), 0.2),  # N = 5e-11 at the end, release null
    (Translation(0.1, reverse_at=0.3), 0.0),
    (Rotation(0.0, reverse_at=0.3), 0.2),  # N = 1.7e-10 at the end
    (Rotation(0.5, reverse_at=1.0), 0.5),
])  # fmt: skip
def test_a_reversal_back_to_zero_reports_the_release_there(drive, mu):
    res = sweep(ContactProblem(drive, 3.0, mu))
    assert res.success, res.message
    last = res.points[-1]
    assert last.control == 0.0 and last.event == "release"
    assert res.release_control == 0.0
    assert last.loads.normal_force == 0.0 and last.loads.friction_force == 0.0
    assert res.detachment.message == "contact released as N -> 0 at control 0"
    assert np.all(np.isfinite(res.work)) and np.all(np.isfinite(res.dissipated))


def test_a_program_that_ends_loaded_reports_no_release():
    res = sweep(PROBLEM, until=0.5)
    last = res.points[-1]
    assert last.event == "end" and last.loads.normal_force > 0.1
    assert res.release_control is None
