"""Outside oracle: tactile's fast path against PyElastica (a Cosserat-rod code).

The oracle test runs one pose and is skipped when PyElastica (the optional ``validate``
extra) is not installed. It takes about 3 s with numba's cache warm and about 40 s on
the first run, when numba compiles PyElastica's kernels (cached in ``NUMBA_CACHE_DIR``,
default ``~/.cache/tactile/numba``). The claims tests below need no PyElastica.
"""

import numpy as np
import pytest

from tactile.mechanics.drive import Rotation
from tactile.mechanics.quasistatic import ContactProblem, sweep
from tactile.reproduce import validate


def test_rotation_pose_with_friction_agrees_with_pyelastica():
    pytest.importorskip("elastica")
    pose = validate.Pose("rotation", 0.1, 0.2)
    r = validate.compute_pose(pose)
    assert r["err_M_mean"] < 0.03  # measured: 1.4%
    assert r["err_F_mean"] < 0.07  # measured: 4.4% (first order in the element length)
    # PyElastica's friction is there: its Fx sits near tactile's mu = 0.2 curve, far from
    # the frictionless one (at theta_0 = 0.5 they differ by 0.3 EI/L^2).
    dry = sweep(ContactProblem(Rotation(0.1), validate.LENGTH, 0.0), at=r["control"])
    fx_dry = np.array([p.loads.Fx for p in dry.points])
    win = r["control"] >= pose.window[0]
    off = np.mean(np.abs(r["pe_Fx"] - r["Fx"])[win])
    effect = np.mean(np.abs(r["Fx"] - fx_dry)[win])
    assert off < 0.25 * effect


def _fake(mode, mu, elements=30, err=0.01, fx_shift=0.0):
    control = np.linspace(0.05, 0.5, 10)
    fx = -control if mu == 0 else 0.5 - control
    return {
        "mode": mode,
        "radius": 0.1,
        "mu": mu,
        "elements": elements,
        "control": control,
        "Fx": fx,
        "pe_Fx": fx + fx_shift,
        "window": (0.25, 0.5),
        "err_M_mean": err,
        "err_M_max": 2 * err,
        "err_F_mean": err,
        "err_F_max": 2 * err,
    }


def test_claim_without_pyelastica_says_how_to_install():
    (claim,) = validate._claims([])
    assert claim.holds is None and validate.INSTALL in claim.ours


def test_claim_follows_the_data():
    good = [_fake("rotation", 0.0), _fake("rotation", 0.2, fx_shift=0.02)]
    (claim,) = validate._claims(good)
    assert claim.holds is True
    assert "M within 1.0%" in claim.ours and "friction's change of Fx within 4%" in claim.ours
    bad = [_fake("rotation", 0.0), _fake("rotation", 0.2, err=0.08)]
    (claim2,) = validate._claims(bad)
    assert claim2.holds is False and "M within 8.0%" in claim2.ours


def test_figure_has_cases_only_with_pyelastica():
    (fig,) = validate.FIGURES
    assert (len(fig.cases) > 0) == validate.AVAILABLE
    assert fig.tables([]) == {}
