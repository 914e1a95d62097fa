"""The compiled kernels (tactile.mechanics.kernels) against their numpy references."""

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from tactile.mechanics import conical, kernels

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _batch(seed: int, size: int, slope: float):  # type: ignore[no-untyped-def]
    """States, arc lengths and forces of ``size`` segments, forward and backward, within
    what the whisker carries: moments and forces in proportion to the section's
    stiffness ``r^4`` (a moment of 3 ``EI_0/L_w`` at 0.95 of a rat whisker winds it
    round hundreds of times, where 48 steps resolve nothing)."""
    rng = np.random.default_rng(seed)
    s0, s1 = rng.uniform(0.0, 0.95, size), rng.uniform(0.0, 0.95, size)
    stiff = (1.0 - slope * np.maximum(s0, s1)) ** 4
    y0 = np.vstack([rng.normal(0.0, 0.3, (2, size)), rng.uniform(-1.0, 1.0, size),
                    rng.normal(0.0, 2.0, size) * stiff])  # fmt: skip
    return y0, s0, s1, rng.normal(0.0, 3.0, (2, size)) * stiff


@pytest.mark.parametrize("kappa0", [0.0, 25.0, -12.0])
@pytest.mark.parametrize("slope", [0.0, 0.5, 14.0 / 15.0, 1.0])
def test_the_compiled_taper_is_the_array_arithmetic_to_1e_12(slope, kappa0):
    pytest.importorskip("numba")
    assert kernels.compiled("conical_steps") is not None
    y0, s0, s1, g = _batch(int(slope * 100 + abs(kappa0)), 64, slope)
    fast = conical.integrate(y0, s0, s1, g, slope, kappa0)
    ref = conical.stepped(y0, s0, s1, g, slope, kappa0)
    assert np.all(np.isfinite(ref))
    assert np.max(np.abs(fast - ref) / (1.0 + np.abs(ref))) <= 1e-12
    assert not np.array_equal(y0, fast)  # the segments moved: the check can fail


def test_a_member_that_overflows_is_nan_in_both_paths_and_spoils_no_other():
    pytest.importorskip("numba")
    y0, s0, s1, g = _batch(3, 4, 0.5)
    y0[3, 1] = np.nan
    with np.errstate(all="ignore"):
        fast = conical.integrate(y0, s0, s1, g, 0.5, 3.0)
        ref = conical.stepped(y0, s0, s1, g, 0.5, 3.0)
    assert np.array_equal(np.isnan(fast), np.isnan(ref))
    assert np.isnan(fast[:, 1]).all() and np.isfinite(fast[:, [0, 2, 3]]).all()


def test_a_varying_curvature_takes_the_array_path():
    y0, s0, s1, g = _batch(5, 8, 0.5)
    curvature = lambda s: 3.0 + 2.0 * s  # noqa: E731
    got = conical.integrate(y0, s0, s1, g, 0.5, curvature)
    assert np.array_equal(got, conical.stepped(y0, s0, s1, g, 0.5, curvature))


def test_without_numba_turned_off_or_within_numpy_paths_the_array_path_runs(monkeypatch):
    y0, s0, s1, g = _batch(7, 8, 0.5)
    ref = conical.stepped(y0, s0, s1, g, 0.5, 3.0)
    real = kernels.importlib.util.find_spec
    monkeypatch.setattr(kernels.importlib.util, "find_spec",
                        lambda name, *a: None if name == "numba" else real(name, *a))  # fmt: skip
    kernels._kernel.cache_clear()
    try:
        assert kernels.compiled("conical_steps") is None
        assert np.array_equal(conical.integrate(y0, s0, s1, g, 0.5, 3.0), ref)
    finally:
        kernels._kernel.cache_clear()
    with kernels.numpy_paths():
        assert kernels.compiled("conical_steps") is None
        assert np.array_equal(conical.integrate(y0, s0, s1, g, 0.5, 3.0), ref)
    code = ("from tactile.mechanics import kernels; "
            "print(kernels.compiled('conical_steps'))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, kernels.ENV: "0"})  # fmt: skip
    assert (out.stdout, out.stderr) == ("None\n", "")


def _loads(scene):  # type: ignore[no-untyped-def]
    from tactile.simulate import sweep_scene

    s = sweep_scene(scene)
    assert not s.status.any()
    return np.column_stack([s.m, s.fx, s.fy])


@pytest.mark.parametrize("whisker", ["tapered", "curved", "rat_array"])
def test_frame_wise_sweeps_on_the_log_radius_steps_are_the_collocation_ones(whisker, monkeypatch):
    """The multi-contact solver integrates a taper with a constant rest curvature in fixed
    log-radius steps (compiled), other profiles and the shapes by collocation: the loads
    of whole sweeps agree to 1e-11 of full scale (measured: 8e-13 on rat_array)."""
    from tactile.bench.sweep import profile_scene
    from tactile.mechanics import multicontact
    from tactile.scene import load_scene
    from tactile.whisker import Whisker

    rat = Whisker.preset("rat")
    scene = {"tapered": lambda: profile_scene(60, {"preset": "rat"}),
             "curved": lambda: profile_scene(60, {"length": rat.length, "EI": rat.EI,
                                                  "rest_curvature": 20.0}),
             "rat_array": lambda: load_scene(ROOT / "scenes" / "rat_array.toml")}[whisker]()
    stepped = _loads(scene)
    monkeypatch.setattr(multicontact, "_stepped", lambda profile: None)
    collocated = _loads(scene)
    scale = np.max(np.abs(collocated), axis=0)
    assert np.all(scale > 0)
    assert np.max(np.abs(stepped - collocated) / scale) <= 1e-11
