"""Scene sweeps against the contact core, and the sweep's bookkeeping."""

import math
import pathlib

import numpy as np
import pytest

from tactile.mechanics.drive import Rotation, Translation
from tactile.mechanics.quasistatic import ContactProblem, sweep
from tactile.scene import load_scene
from tactile.simulate import COLUMNS, sweep_scene

SCENES = pathlib.Path(__file__).resolve().parents[2] / "scenes"

FRAMES = 600


@pytest.mark.parametrize(
    ("name", "drive"), [("paper_rotation", Rotation), ("paper_translation", Translation)]
)
def test_paper_scene_matches_the_contact_core_scaled_to_si(name, drive):
    scene = load_scene(SCENES / f"{name}.toml")
    sig = sweep_scene(scene, frames=FRAMES)
    whisker, post = scene.whiskers[0], scene.obstacles[0]
    L = post.centre[0]  # first contact at (L, 0): the paper's setup
    m, lw, mu = post.radius / L, whisker.length / L, scene.contact_mu(0, 0)
    t = sig.t
    if drive is Rotation:
        rate = scene.base.motions[0].rate
        controls = rate * t[1:]
    else:
        velocity = scene.base.motions[0].velocity
        controls = math.hypot(*velocity) * t[1:] / L
    core = sweep(ContactProblem(drive(m), lw, mu), at=controls)
    assert core.success and len(core.points) == FRAMES - 1
    force, moment = whisker.EI / L**2, whisker.EI / L
    th = sig.base_angle[1:]
    fx_w = np.array([p.loads.Fx for p in core.points]) * force
    fy_w = np.array([p.loads.Fy for p in core.points]) * force
    fx_b = np.cos(th) * fx_w + np.sin(th) * fy_w
    fy_b = -np.sin(th) * fx_w + np.cos(th) * fy_w
    mm = np.array([p.loads.M for p in core.points]) * moment
    scale = np.max(np.abs(mm))
    assert np.max(np.abs(sig.m[1:] - mm)) <= 1e-8 * scale
    assert np.max(np.abs(sig.fx[1:] - fx_b)) <= 1e-8 * np.max(np.abs(fx_b))
    assert np.max(np.abs(sig.fy[1:] - fy_b)) <= 1e-8 * np.max(np.abs(fy_b))
    assert sig.contact[1:].all() and (sig.obstacle[1:] == 0).all()


def test_whisked_post_has_episodes_and_free_frames():
    scene = load_scene(SCENES / "single_post_whisk.toml")
    sig = sweep_scene(scene, frames=1500)
    free = sig.contact == 0
    assert free.any() and (~free).any()
    assert np.all(sig.fx[free] == 0) and np.all(np.isnan(sig.contact_x[free]))
    kinds = [e.kind for e in sig.events]
    assert kinds.count("onset") >= 1 and "release" in kinds
    # The contact point lies on the post's surface (the tangent contact).
    post = scene.obstacles[0]
    d = np.hypot(sig.contact_x[~free] - post.centre[0], sig.contact_y[~free] - post.centre[1])
    assert np.allclose(d, post.radius, rtol=0, atol=1e-9 * scene.whiskers[0].length)


def test_retraction_after_protraction_sticks_then_slips_back():
    """Whisking reverses the motion: friction history shows as hysteresis in m(angle)."""
    scene = load_scene(SCENES / "single_post_whisk.toml")
    sig = sweep_scene(scene, frames=1000)
    on = sig.contact == 1
    ang, mom = sig.base_angle[on], sig.m[on]
    k = int(np.argmax(ang))
    up, down = slice(0, k), slice(k, None)
    a = 0.5 * (ang[up].min() + ang[up].max())
    m_up = np.interp(a, ang[up], mom[up])
    m_down = np.interp(a, ang[down][::-1], mom[down][::-1])
    assert abs(m_up - m_down) > 1e-3 * np.max(np.abs(mom))


def test_columns_are_the_contract():
    sig = sweep_scene(load_scene(SCENES / "single_post_whisk.toml"), frames=50)
    cols = sig.columns()
    assert tuple(cols) == COLUMNS
    assert len({len(v) for v in cols.values()}) == 1


def test_cli_sweep_writes_the_csv_and_rejects_bad_scenes(tmp_path, capsys):
    from tactile.cli import main

    out = tmp_path / "signals.csv"
    assert main(["sweep", str(SCENES / "single_post_whisk.toml"), "--out", str(out),
                 "--frames", "200", "--no-noise"]) == 0  # fmt: skip
    header = out.read_text().splitlines()[0].split(",")
    assert tuple(header) == COLUMNS
    bad = tmp_path / "bad.toml"
    bad.write_text('[[whiskers]]\nname = "a"\nlength = -1.0\n')
    target = tmp_path / "never.csv"
    capsys.readouterr()
    assert main(["sweep", str(bad), "--out", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tactile: error: ")
    assert not target.exists()


def test_noise_is_reproducible_from_the_seed():
    from tactile.simulate import measured

    scene = load_scene(SCENES / "single_post_whisk.toml")
    clean = sweep_scene(scene, frames=100)
    a, b = measured(clean, scene.sensor), measured(clean, scene.sensor)
    assert np.array_equal(a.fx, b.fx) and not np.array_equal(a.fx, clean.fx)


def _two_post_scene():
    from tactile.scene.schema import Scene

    return Scene.from_dict({
        "name": "two posts",
        "base": {"motion": [{"kind": "rotation", "rate": 0.5}]},
        "whiskers": [{"name": "w", "length": 0.1, "EI": 1e-4, "mu": 0.2}],
        "obstacles": [
            {"centre": [0.03, 0.004], "radius": 0.002},
            {"centre": [0.08, -0.006], "radius": 0.002, "mu": 0.4},
        ],
        "sensor": {"rate": 100.0, "duration": 1.0},
    })  # fmt: skip


def test_two_posts_touch_one_whisker_at_once_in_equilibrium():
    """The deformed whisker meets the second post: both contacts carry load, the base
    loads are their resultant and its moment, and no post is penetrated."""
    scene = _two_post_scene()
    sig = sweep_scene(scene, detail=True)
    kinds = [e.kind for e in sig.events]
    assert "multi-contact" in kinds
    ct = sig.contacts
    rows, counts = np.unique(ct.row, return_counts=True)
    double = rows[counts == 2]
    assert len(double) >= 5
    for r in double:
        sel = ct.row == r
        assert sorted(ct.obstacle[sel]) == [0, 1]
        th = sig.base_angle[r]
        fx, fy = ct.fx[sel].sum(), ct.fy[sel].sum()  # world frame
        assert sig.fx[r] == pytest.approx(np.cos(th) * fx + np.sin(th) * fy, rel=1e-12)
        assert sig.fy[r] == pytest.approx(-np.sin(th) * fx + np.cos(th) * fy, rel=1e-12)
        bx, by = sig.base_x[r], sig.base_y[r]
        lever = np.sum((ct.x[sel] - bx) * ct.fy[sel] - (ct.y[sel] - by) * ct.fx[sel])
        assert sig.m[r] == pytest.approx(lever, rel=1e-9)
        for k, post in enumerate(scene.obstacles):
            d = np.hypot(sig.shapes[r, :, 0] - post.centre[0], sig.shapes[r, :, 1] - post.centre[1])
            assert d.min() >= post.radius * (1 - 1e-6), f"post {k} penetrated at row {r}"
    assert sig.obstacle[double[0]] == 0 and sig.contact[double].all()


def test_detail_shapes_start_at_the_base_and_have_the_whisker_length():
    scene = load_scene(SCENES / "single_post_whisk.toml")
    sig = sweep_scene(scene, frames=300, detail=True)
    shapes = sig.shapes
    assert np.allclose(shapes[:, 0, 0], sig.base_x) and np.allclose(shapes[:, 0, 1], sig.base_y)
    arc = np.hypot(*np.diff(shapes, axis=1).transpose(2, 0, 1)).sum(axis=1)
    length = scene.whiskers[0].length
    assert np.all(arc <= length * (1 + 1e-12)) and np.all(arc >= length * (1 - 1e-3))
    on = np.flatnonzero(sig.contact)
    assert np.array_equal(np.unique(sig.contacts.row), on)


def test_pose_path_target_closer_to_onset_than_the_first_step_is_landed_exactly():
    """Regression: a requested pose index whose path parameter was below the first
    continuation step (1e-3) came back as a later state with the wrong loads."""
    from tactile.mechanics.drive import PosePath

    pp = PosePath(0.05, poses=((0, 0, 0), (0, 0, 7.8e-5), (0, 0, 2.8e-3)), center=(1.0, 0.05))
    got = sweep(ContactProblem(pp, 1.5, 0.3), at=[1, 2])
    ref = sweep(ContactProblem(Rotation(0.05), 1.5, 0.3), at=[7.8e-5, 2.8e-3])
    assert [p.control for p in got.points] == [1.0, 2.0]
    for a, b in zip(got.points, ref.points, strict=True):
        assert a.loads.M == pytest.approx(b.loads.M, rel=1e-6)


def _whisked_post(whisker: dict, frames: int = 60):
    from tactile.bench.sweep import profile_scene

    return profile_scene(frames, whisker)


def test_tapered_rat_whisker_sweeps_by_shooting_and_differs_from_a_uniform_one():
    rat = _whisked_post({"preset": "rat"}, frames=28)
    w = rat.whiskers[0].whisker
    assert w.taper == 15.0 and not w.uniform
    uniform = _whisked_post({"length": w.length, "EI": w.EI}, frames=28)
    a = sweep_scene(rat, detail=True)
    b = sweep_scene(uniform)
    on = np.flatnonzero(a.contact)
    assert len(on) > 5 and np.array_equal(on, np.flatnonzero(b.contact))
    assert "onset" in [e.kind for e in a.events]
    # Same first touch, different mechanics: the cone is softer beyond the contact only,
    # so loads differ (Hires et al. 2013: taper changes how distance is encoded).
    assert np.all(np.abs(a.m[on] - b.m[on]) > 1e-3 * np.abs(b.m[on]))
    ct = a.contacts
    for r in on[:: max(1, len(on) // 5)]:
        sel = ct.row == r
        lever = np.sum(
            (ct.x[sel] - a.base_x[r]) * ct.fy[sel] - (ct.y[sel] - a.base_y[r]) * ct.fx[sel]
        )
        assert a.m[r] == pytest.approx(lever, rel=1e-9)


def test_curved_whisker_touches_where_its_rest_shape_meets_the_post():
    curved = _whisked_post({"length": 0.03, "EI": 1e-6, "rest_curvature": 20.0}, frames=18)
    straight = _whisked_post({"length": 0.03, "EI": 1e-6}, frames=18)
    a, b = sweep_scene(curved), sweep_scene(straight)
    first_a, first_b = np.flatnonzero(a.contact)[0], np.flatnonzero(b.contact)[0]
    assert first_a < first_b  # curling toward the post (counter-clockwise) meets it sooner


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_curved_whisker_is_pressed_on_its_concave_or_its_convex_side(side):
    """A whisker curled counter-clockwise (``rest_curvature > 0``) has its concave side on
    the left. Turned counter-clockwise into a post above its rest shape it is pressed on
    the concave side; turned clockwise into a post below it, on the convex side. Both are
    in equilibrium (the base loads are the contact forces' resultant and moment) and the
    post pushes the whisker away from itself, so the base moment has the sign of the
    side: clockwise (negative) for a post on the left."""
    from tactile.scene.schema import Scene

    rest_y = 20.0 * 0.02**2 / 2  # the rest shape's height at x = 20 mm
    scene = Scene.from_dict({
        "name": "curved whisker, one side",
        "base": {"motion": [{"kind": "rotation", "rate": 2.0 * side}]},
        "whiskers": [{"name": "C2", "mu": 0.2, "length": 0.03, "EI": 1e-6,
                      "rest_curvature": 20.0}],
        "obstacles": [{"centre": [0.02, rest_y + 0.003 * side], "radius": 0.001}],
        "sensor": {"rate": 200.0, "frames": 24},
    })  # fmt: skip
    a = sweep_scene(scene, detail=True)
    on = np.flatnonzero(a.contact)
    assert len(on) >= 4, "the post is touched"
    assert not a.contact[0], "the sweep starts free"
    ct = a.contacts
    for r in on:
        sel = ct.row == r
        assert np.sum(ct.fy[sel]) * side < 0
        lever = np.sum(
            (ct.x[sel] - a.base_x[r]) * ct.fy[sel] - (ct.y[sel] - a.base_y[r]) * ct.fx[sel]
        )
        assert a.m[r] == pytest.approx(lever, rel=1e-9)
        assert a.m[r] * side < 0


def test_sweeps_without_energies_step_over_small_kinks_and_give_the_same_states():
    """A finely sampled whisk (out and back) as a pose path: with ``energies=False`` the
    trace stops only at the reversal, not at every pose, yet the states at the poses
    are those of the pose-by-pose trace, stick at the reversal included."""
    from tactile.mechanics.drive import PosePath

    n, m = 241, 0.1
    angle = 0.6 * np.sin(np.linspace(0.0, np.pi, n))  # out to 0.6 rad and back
    poses = tuple((0.0, 0.0, a) for a in angle)
    drive = PosePath(m, poses=poses, center=(1.0, m))
    problem = ContactProblem(drive, 3.0, 0.3)
    at = np.arange(1, n)
    full = sweep(problem, at=at)
    fast = sweep(problem, at=at, energies=False)
    assert full.success and fast.success
    assert fast.work is None and fast.dissipated is None
    assert len(drive.corners) == 1  # the reversal
    assert fast.nfev < full.nfev / 2
    assert [p.phase for p in fast.points] == [p.phase for p in full.points]
    assert "stick" in [p.phase for p in fast.points]
    # Both land on the reversal to the continuation's tolerance (1e-10 in the residual),
    # from different predictors. Sliding states depend on the pose alone and agree to
    # 1e-9; sticking ones also on the slip coordinate caught at the reversal, which they
    # amplify (by about 1e3 here), so they agree to 1e-7.
    for a, b in zip(fast.points, full.points, strict=True):
        tol = 1e-7 if b.phase == "stick" else 1e-9
        for name in ("Fx", "Fy", "M"):
            u, v = getattr(a.loads, name), getattr(b.loads, name)
            assert abs(u - v) <= tol * (1.0 + abs(v)), (name, b.control)
