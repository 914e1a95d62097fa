"""Scenes as users run them: whisk reversals, moving posts, crossings between frames,
unsolved frames marked, every example scene at its full length."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from tactile.cli import main
from tactile.estimation.signals import read_signals
from tactile.mechanics import multicontact as mc
from tactile.mechanics.drive import Rotation, TimedPath
from tactile.mechanics.quasistatic import ContactProblem, sweep
from tactile.scene import default_scene, load_scene, loads_scene, motion, program
from tactile.scene.schema import Scene
from tactile.simulate import UNSOLVED, sweep_scene
from tests.scene.scene_checks import check_sweep, full_scale, sampling_gap

SCENES = ("array5", "moving_obstacle", "paper_rotation", "paper_translation", "post_field",
          "rat_array", "single_post_whisk")  # fmt: skip


def test_scalar_program_equals_the_vectorised_motion():
    scene = loads_scene("""
[base]
pose = [0.1, -0.2, 0.3]
[[base.motion]]
kind = "rotation"
rate = 0.4
[[base.motion]]
kind = "translation"
velocity = [0.02, -0.01]
[[base.motion]]
kind = "path"
waypoints = [[0.5, 0.0, 0.0, 0.0], [1.0, 0.05, 0.02, 0.3], [2.0, 0.0, 0.1, -0.2]]
[[base.motion]]
kind = "whisk"
frequency = 3.0
amplitude = 0.4
setpoint = 0.1
phase = 0.7
[[base.motion]]
kind = "whisk"
frequency = 1.3
amplitude = 0.2
whiskers = ["b"]
[[whiskers]]
name = "a"
offset = [0.01, 0.02]
angle = 0.5
length = 0.08
EI = 2.3e-4
mu = 0.2
[[whiskers]]
name = "b"
offset = [0.0, -0.01]
angle = -0.4
length = 0.06
EI = 2.3e-4
mu = 0.2
[[obstacles]]
path = [[0.2, 0.05, 0.01], [1.5, 0.06, -0.02]]
radius = 0.003
[[obstacles]]
centre = [0.04, 0.01]
velocity = [0.003, -0.002]
radius = 0.002
[sensor]
rate = 100.0
duration = 2.5
""")
    t = np.random.default_rng(0).uniform(0.0, 2.5, 200)
    poses = motion.whisker_base_poses(scene, t)
    rates = motion.whisker_base_rates(scene, t)
    centres = motion.obstacle_centres(scene.obstacles, t)
    velocities = motion.obstacle_velocities(scene.obstacles, t)
    for w in range(2):
        f = program.whisker_program(scene, w)
        got = np.array([np.concatenate(f(float(x))) for x in t])
        np.testing.assert_allclose(got[:, :3], poses[:, w], rtol=0, atol=1e-13)
        np.testing.assert_allclose(got[:, 3:], rates[:, w], rtol=0, atol=1e-13)
    for j in range(2):
        g = program.obstacle_program(scene.obstacles[j])
        got = np.array([np.concatenate(g(float(x))) for x in t])
        np.testing.assert_allclose(got[:, :2], centres[:, j], rtol=0, atol=1e-15)
        np.testing.assert_allclose(got[:, 2:], velocities[:, j], rtol=0, atol=1e-15)
    # At a waypoint the rate is the next segment's; left=True takes the one before.
    f = program.whisker_program(scene, 0)
    eps = 1e-7
    right = np.array(f(1.0)[1]) - np.array(f(1.0 + eps)[1])
    left = np.array(f(1.0, True)[1]) - np.array(f(1.0 - eps)[1])
    assert np.max(np.abs(right)) < 1e-5 and np.max(np.abs(left)) < 1e-5
    assert program.kinks(scene, 0) == (0.2, 0.5, 1.0, 1.5, 2.0)


def test_timed_path_of_a_turning_base_is_the_rotation_drive():
    """The program-driven drive against the closed-form rotation, at the same angles."""
    radius, omega = 0.1, 0.7
    # The base turns at omega about its point; the obstacle's centre sits at (1, R) in the
    # base frame at t = 2 s (first contact there).
    centre = np.array([math.cos(2 * omega) - radius * math.sin(2 * omega),
                       math.sin(2 * omega) + radius * math.cos(2 * omega)])  # fmt: skip

    def turning(t: float, left: bool = False):  # type: ignore[no-untyped-def]
        return (-centre[0], -centre[1], omega * t), (0.0, 0.0, omega)

    timed = TimedPath(radius, motion=turning, start=2.0, speed=omega)
    angles = np.linspace(0.05, 1.5, 12)
    a = sweep(ContactProblem(timed, 3.0, 0.2), at=angles / omega, energies=False)
    b = sweep(ContactProblem(Rotation(radius), 3.0, 0.2), at=angles, energies=False)
    assert a.success and b.success and len(a.points) == len(b.points) == 12
    for p, q in zip(a.points, b.points, strict=True):
        # The world frames differ by the turn before first contact: compare invariants.
        for field in ("M", "normal_force", "friction_force", "contact_arc_length"):
            assert abs(getattr(p.loads, field) - getattr(q.loads, field)) < 1e-9, field


def test_timed_path_validates():
    still = lambda t, left=False: ((-1.0, -0.1, 0.0), (0.0, 0.0, 0.0))  # noqa: E731
    with pytest.raises(ValueError, match="motion"):
        TimedPath(0.1, motion=None)
    with pytest.raises(ValueError, match="speed"):
        TimedPath(0.1, motion=still, speed=0.0)
    with pytest.raises(ValueError, match="start"):
        TimedPath(0.1, motion=lambda t, left=False: ((-1.0, -0.3, 0.0), (0.0, 0.0, 0.0)))
    assert not TimedPath(0.1, motion=still).mirrored


@pytest.fixture(scope="module")
def demo_sweep():
    return sweep_scene(default_scene(), detail=True)


def test_the_demo_passes_through_no_post_at_its_whisk_reversals(demo_sweep):
    """Regression: at t = 0.124 and 0.374 s the stick phase failed and the whisker was
    next seen straight on the far side of post 0."""
    s = demo_sweep
    kinds = {e.kind for e in s.events}
    assert not kinds & {"solver-failure", "handover", "snap"}, s.events
    assert not s.status.any()
    check_sweep(default_scene(), s)
    # Post 0 is met in protraction and left in retraction, from the same side: m < 0.
    on0 = s.obstacle == 0
    assert on0.sum() > 100 and np.all(s.m[on0] < 0)


@pytest.mark.parametrize("rate", [250.0, 500.0, 1000.0, 333.0])
def test_the_demo_does_not_depend_on_its_frame_rate(rate):
    scene = default_scene()
    scene = replace(scene, sensor=replace(scene.sensor, rate=rate,
                                          frames=int(round(rate)) + 1))  # fmt: skip
    gap, _ = sampling_gap(scene, 3)
    assert gap <= 1e-6, gap


def test_a_post_swept_across_between_two_frames_is_touched():
    """A whisk at 10 frames per second sweeps past a thin post between frames 0 and 1:
    the contact is located on the program, not missed, and the state at every later
    frame is the one a fine sampling gives."""
    text = """
[[base.motion]]
kind = "whisk"
frequency = 1.0
amplitude = 0.5
[[whiskers]]
name = "C1"
length = 0.08
EI = 2.3e-4
mu = 0.2
[[obstacles]]
centre = [0.0395, 0.0060]
radius = 0.0005
[sensor]
rate = 10.0
frames = 11
"""
    scene = loads_scene(text)
    s = sweep_scene(scene)
    onsets = [e.t for e in s.events if e.kind == "onset"]
    assert onsets and 0.0 < onsets[0] < 0.1
    gap, _ = sampling_gap(scene, 7)
    assert gap <= 1e-6, gap


def test_moving_obstacle_scene_finishes_at_full_length():
    """Regression: frame 720's continuation returned no point and the sweep looped."""
    scene = load_scene("scenes/moving_obstacle.toml")
    s = sweep_scene(scene)
    assert len(s.t) == scene.sensor.frames and not s.status.any()


def _failing_advance(window):  # type: ignore[no-untyped-def]
    real = mc.advance

    def advance(state, base, disks, *, start_disks=None):  # type: ignore[no-untyped-def]
        if state.contacts and window[0] <= base[2] <= window[1]:
            return mc.MultiResult(False, 1, "forced failure", state)
        return real(state, base, disks, start_disks=start_disks)

    return advance


TAPERED = """
[[base.motion]]
kind = "whisk"
frequency = 2.0
amplitude = 0.45
[[whiskers]]
name = "C1"
length = 0.080
EI = 2.3e-4
taper = 3.0
mu = 0.2
[[obstacles]]
centre = [0.045, 0.012]
radius = 0.003
[sensor]
rate = 200.0
duration = 0.25
"""


def test_unsolved_frames_are_marked_never_written_as_free(tmp_path, monkeypatch, capsys):
    scene = loads_scene(TAPERED)
    clean = sweep_scene(scene)
    # The frame-wise solver fails while the whisk angle is within [0.40, 0.44] rad.
    monkeypatch.setattr(mc, "advance", _failing_advance((0.40, 0.44)))
    s = sweep_scene(scene)
    bad = s.status == UNSOLVED
    assert bad.any() and not bad.all()
    assert np.all(np.isnan(s.fx[bad]) & np.isnan(s.m[bad])) and np.all(s.contact[bad] == 1)
    assert np.all(np.isfinite(s.m[~bad]))
    # The frames before the failure are the clean sweep's.
    first = int(np.flatnonzero(bad)[0])
    np.testing.assert_array_equal(s.m[:first], clean.m[:first])
    assert [e.kind for e in s.events].count("solver-failure") >= 1
    # The CSV leaves the loads empty and an estimator reads only the solved rows.
    out = tmp_path / "s.csv"
    s.to_csv(out)
    rows = out.read_text().splitlines()
    assert rows[0].endswith(",status")
    cells = rows[1 + first].split(",")
    assert cells[5:8] == ["", "", ""] and cells[-1] == "1"
    assert len(read_signals(out)) == int((~bad).sum())
    # The CLI says so in one line on stderr, and --strict makes it an error.
    scene_file = tmp_path / "tapered.toml"
    scene_file.write_text(TAPERED)
    assert main(["sweep", str(scene_file), "--out", str(out)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rows unsolved" in err[0]
    assert main(["sweep", str(scene_file), "--out", str(out), "--strict"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["unsolved"] == int(bad.sum())


def _inside_posts(phase: float) -> dict:  # type: ignore[type-arg]
    """A whisker that starts inside two of three posts and finds no equilibrium there."""
    return {"base": {"motion": [{"kind": "whisk", "frequency": 5.0, "amplitude": 0.27,
                                 "phase": phase}]},
            "whiskers": [{"name": "w", "length": 0.048, "EI": 2.7e-4, "mu": 0.12}],
            "obstacles": [{"centre": [0.0229, -0.00404], "radius": 0.00196},
                          {"centre": [0.01724, -0.00101], "radius": 0.00474},
                          {"centre": [0.02883, -0.01016], "radius": 0.00385}],
            "sensor": {"rate": 223.0, "frames": 12}}  # fmt: skip


def test_a_whisker_that_starts_inside_posts_is_solved_as_if_it_started_where_it_solves():
    """No state is solved before the first frame, so a frame after unsolved ones is the
    first frame of the same motion started there: the two sweeps agree row for row."""
    s = sweep_scene(Scene.from_dict(_inside_posts(3.25)))
    first = int(np.argmax(s.status == 0))
    assert first > 0 and np.all(s.status[:first] == UNSOLVED) and np.all(s.contact[:first])
    later = sweep_scene(Scene.from_dict(_inside_posts(3.25 + 2 * math.pi * 5.0 * first / 223.0)))
    rows = slice(first, first + 4)
    assert np.all(s.status[rows] == 0) and np.all(later.status[:4] == 0)
    for name in ("m", "fx", "fy"):
        got, want = getattr(s, name)[rows], getattr(later, name)[:4]
        assert np.allclose(got, want, rtol=1e-9, atol=1e-12 * np.max(np.abs(want))), name


def test_a_post_met_near_the_base_may_lift_the_whisker_off_a_post_farther_out():
    """Pressed on a post 15 mm out, the turning whisker meets one 7 mm out: no equilibrium
    holds both as they were, one without the outer post does, and the outer post is
    touched again from there. Every frame is solved and keeps the invariants."""
    scene = Scene.from_dict({
        "base": {"motion": [{"kind": "rotation", "rate": 2.0}]},
        "whiskers": [{"name": "w", "mu": 0.2, "length": 0.03, "EI": 1e-6}],
        "obstacles": [{"centre": [0.015, 0.003], "radius": 0.001},
                      {"centre": [0.007, 0.0025], "radius": 0.001}],
        "sensor": {"rate": 200.0, "frames": 50},
    })  # fmt: skip
    s = sweep_scene(scene, detail=True)
    assert np.all(s.status == 0)
    said = [e.message for e in s.events]
    assert said.index("multi-contact solver: release 0") < said.index("multi-contact solver: add 0")
    assert check_sweep(scene, s)["rows"] == 50
    assert np.all(s.contact[-5:])


def test_a_stick_and_a_slide_that_each_end_at_once_hand_over_instead_of_alternating():
    """At one whisk's reversal the stick phase ends at once in a slide and the slide at
    once in a stick, at the same path parameter: the contact core ends there (it would
    alternate without end) and the frame-wise solver goes on; every frame is solved."""
    scene = Scene.from_dict({
        "base": {"motion": [{"kind": "whisk", "frequency": 4.850404479379883,
                             "amplitude": 0.28761799423173257, "phase": 4.236736363321937}]},
        "whiskers": [{"name": "w", "length": 0.07347160731503696, "EI": 0.0002461391682794652,
                      "mu": 0.2492780655338266}],
        "obstacles": [{"centre": [0.032440199782398746, 0.015903790401576474],
                       "radius": 0.002535958083075193},
                      {"centre": [0.06089177772079548, -0.0201547297069389],
                       "radius": 0.002333275523896469}],
        "sensor": {"rate": 61.7941530672997, "frames": 13},
    })  # fmt: skip
    s = sweep_scene(scene, detail=True)
    assert np.all(s.status == 0)
    handovers = [e.message for e in s.events if e.kind == "handover"]
    assert len(handovers) == 1 and "phase changes in a row at path parameter" in handovers[0]
    check_sweep(scene, s)


def test_an_episode_the_core_returns_empty_goes_on_frame_by_frame(monkeypatch):
    """Regression: a contact sweep with no point (continuation failure, or a whisker that
    springs free at once) made the scene sweep revisit the same frame for ever."""
    import tactile.mechanics.quasistatic as qs

    scene = default_scene()
    clean = sweep_scene(scene, frames=120)
    real = qs.sweep

    def empty(problem, **kw):  # type: ignore[no-untyped-def]
        res = real(problem, **kw)
        return replace(res, points=(), success=False, status=2, message="forced")

    monkeypatch.setattr(qs, "sweep", empty)
    s = sweep_scene(scene, frames=120)
    assert "handover" in {e.kind for e in s.events} and not s.status.any()
    # The frame-wise solver agrees with the core to its own tolerance.
    scale = full_scale(clean)
    assert np.max(np.abs(s.m - clean.m)) <= 1e-6 * scale[2]


@pytest.mark.parametrize("name", SCENES)
def test_every_example_scene_sweeps_at_full_length(name):
    scene = load_scene(f"scenes/{name}.toml")
    s = sweep_scene(scene, detail=True)
    assert len(s.t) == scene.sensor.frames * len(scene.whiskers)
    assert not s.status.any(), [e for e in s.events if e.kind == "solver-failure"]
    check_sweep(scene, s)


def test_a_frame_over_its_budget_ends_the_sweep_with_one_typed_line(tmp_path, monkeypatch, capsys):
    import tactile.simulate as simulate
    from tactile.errors import SolverStalled

    monkeypatch.setattr(simulate, "FRAME_BUDGET", -1.0)  # every frame-wise frame is over it
    with pytest.raises(SolverStalled, match=r"whisker 0, frame \d+ .* obstacle 0"):
        sweep_scene(loads_scene(TAPERED))
    scene_file = tmp_path / "tapered.toml"
    scene_file.write_text(TAPERED)
    assert main(["sweep", str(scene_file), "--out", str(tmp_path / "o.csv")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tactile: solver stalled: whisker 0")
    assert not (tmp_path / "o.csv").exists()


#: A slip that comes to rest at the whisker's tip as its load vanishes (found by the scene
#: property test): the stick phase's first corrector converged to a point 30 lengths out,
#: whose loads overflowed. Such a point ends the core's sweep; the frames go on frame-wise.
SLIP_TO_REST_AT_TIP = """
[base]
motion = [{kind = "whisk", frequency = 1.0, amplitude = 0.333984375, phase = 0.0}]
[[whiskers]]
name = "w0"
length = 0.05446118523237884
EI = 1e-05
mu = 0.5
[[obstacles]]
centre = [0.040527195706583, 0.005092450311517749]
radius = 0.00301713306936941
[sensor]
rate = 12.0
frames = 12
"""


def test_a_slip_at_rest_at_the_tip_as_the_load_vanishes_is_no_crash():
    scene = loads_scene(SLIP_TO_REST_AT_TIP)
    s = sweep_scene(scene, detail=True)
    check_sweep(scene, s)
    assert not np.any(s.status)
    assert s.contact[1:6].all() and not s.contact[6:].any()
    assert any(e.kind == "release" for e in s.events)


def test_the_core_ends_a_sweep_whose_corrector_leaves_the_branch():
    from tactile.mechanics import quasistatic as qs

    problem = ContactProblem(Rotation(0.05), 1.5, 0.3)
    real = qs.trace

    def astray(*args, **kwargs):  # type: ignore[no-untyped-def]
        res = real(*args, **kwargs)
        far = res.points[-1]
        res.points.append(far._replace(x=np.array([far.x[0], 30.0, *far.x[2:]])))
        return res

    qs.trace = astray
    try:
        res = sweep(problem, until=0.5)
    finally:
        qs.trace = real
    assert res.status == 2 and "left the branch" in res.message
    assert res.points and all(p.unknowns[1] <= problem.length for p in res.points)


#: A thin post (obstacle 1) swept across between two frames, at whose end the whisker
#: meets a thicker one (obstacle 2) further in (found by the scene property test).
THIN_POST_BEFORE_A_THICK_ONE = """
[base]
[[base.motion]]
kind = "whisk"
frequency = 5.785449963990628
amplitude = 0.3439135560978719
phase = 1e-08
[[whiskers]]
name = "w0"
length = 0.08114333513482136
EI = 0.00015424238757744693
mu = 0.49743955914832205
[[obstacles]]
centre = [0.05498133687873254, -0.02595508963498096]
radius = 0.004933198605795355
[[obstacles]]
centre = [0.04965346623661723, -0.005176073251703166]
radius = 0.0005
[[obstacles]]
centre = [0.039559314101793766, -0.008019069966273343]
radius = 0.002431275204010137
[sensor]
rate = 69.42539956788752
frames = 29
"""


def test_the_earliest_touch_between_frames_starts_the_episode():
    scene = loads_scene(THIN_POST_BEFORE_A_THICK_ONE)
    s = sweep_scene(scene)
    onsets = [e for e in s.events if e.kind == "onset"]
    assert [e.obstacle for e in onsets] == [1, 1]
    gap, _ = sampling_gap(scene, 3)
    assert gap <= 1e-9


def test_a_grazing_tapered_contact_balances_to_the_solver_tolerance():
    """The opt-in property run's failure: a grazing contact's loads (full scale 1.8e-5 N·m)
    balance to 7e-14 N·m, within the frame-wise solver's tolerance, not 1e-9 of them."""
    scene = loads_scene(GRAZING_TAPERED)
    s = sweep_scene(scene, detail=True)
    assert s.contact[0] and not s.contact[1:].any()
    check_sweep(scene, s)


GRAZING_TAPERED = """
[[base.motion]]
kind = "whisk"
frequency = 1.0
amplitude = 0.5
[[whiskers]]
name = "w0"
length = 0.08984375
EI = 0.00025515456858920914
taper = 2.0
mu = 0.0
[[obstacles]]
centre = [0.06308995307658813, -0.003206543429266379]
radius = 0.003353140854612315
[sensor]
rate = 12.0
frames = 5
"""


def test_a_reversed_slip_that_comes_to_rest_unloaded_releases_every_cycle():
    """A reversed slip of a whisk's retraction that comes to rest at a load below the
    solver's accuracy (4e-11 EI/L^2; a scene of the opt-in property run) releases there,
    and each whisk cycle releases one period after the last, at either frame count; a
    stick from such a load has no friction cone to stay in and leaves the branch."""
    for frames in (26, 27):
        scene = loads_scene(UNLOADED_AT_REST.format(frames=frames))
        s = sweep_scene(scene, detail=True)
        check_sweep(scene, s)
        assert not (s.status != 0).any()
        releases = [e.t for e in s.events if e.kind == "release" and e.t > 0.1]
        assert np.diff(releases) == pytest.approx([1.0], abs=1e-9)
        assert not [e for e in s.events if e.kind == "handover"]


UNLOADED_AT_REST = """
[[base.motion]]
kind = "whisk"
frequency = 1.0
amplitude = 0.5686793348972032
phase = 1e-05
[[whiskers]]
name = "w0"
length = 0.08514392899497088
EI = 0.00015703681590202386
mu = 0.4375
[[obstacles]]
centre = [0.03651384961840717, -0.002285091756168176]
radius = 0.00472530908258305
[sensor]
rate = 12.0
frames = {frames}
"""


def test_a_requested_control_the_core_cannot_solve_ends_its_history(monkeypatch):
    """A state that misses its tolerance is no state: the history stops before the first
    requested control that could not be solved (status 2, the control named), and no
    loads are computed from the unconverged point."""
    from tactile.mechanics import quasistatic

    problem = ContactProblem(Rotation(0.2), 3.0, 0.2)
    at = np.linspace(0.05, 0.5, 10)
    whole = sweep(problem, at=at)
    real = quasistatic._between
    calls = []

    def fails_the_fourth(phase, xa, xb, tau, drive, guess=None):  # type: ignore[no-untyped-def]
        calls.append(tau)
        x, ok = real(phase, xa, xb, tau, drive, guess)
        return (x * 1e6, False) if len(calls) == 4 else (x, ok)

    monkeypatch.setattr(quasistatic, "_between", fails_the_fourth)
    cut = sweep(problem, at=at)
    assert cut.status == 2 and not cut.success
    assert f"{at[3]:.10g}" in cut.message and "7 requested control(s) left out" in cut.message
    assert [p.control for p in cut.points] == pytest.approx(at[:3])
    assert [p.loads.M for p in cut.points] == [p.loads.M for p in whole.points[:3]]
