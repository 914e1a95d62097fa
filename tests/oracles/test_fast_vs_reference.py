"""The fast closed-form path held to the independent shooting reference.

Everything is nondimensional (``EI = 1``, ``L = 1``): disk centre ``(1, m)``, radius ``m``,
on the whisker's left; controls are ``d`` (translation, ``L``) or ``theta0`` (rotation,
rad) from first contact.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tactile.mechanics.drive import Rotation, Translation
from tactile.mechanics.elastica import segment
from tactile.mechanics.quasistatic import ContactProblem, sweep
from tactile.mechanics.reference import reference_fold, reference_pulloff, reference_state
from tests.oracles.golden import BISSHOPP_DRUCKER

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow

DRIVES = {"translation": Translation, "rotation": Rotation}

#: Loads compared between the two paths (attribute names are the same on both sides).
FIELDS = (
    "Fx",
    "Fy",
    "M",
    "normal_force",
    "friction_force",
    "contact_arc_length",
    "contact_angle",
)

AGREE = 1e-9  # relative to max(1, |value|)
FOLD_AGREE = 1e-6  # absolute, in units of the control


def _random_configurations(n: int, seed: int) -> list[tuple[str, float, float, float, float]]:
    """``(mode, m, mu, L_w, fraction of the detachment control)``, seeded."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        mode = ("translation", "rotation")[int(rng.integers(2))]
        m = float(rng.uniform(0.0, 1.0))
        mu = float(rng.uniform(0.0, 0.6))
        length = float(rng.uniform(1.5, 6.0))
        frac = float(rng.uniform(0.0, 0.9))
        out.append((mode, m, mu, length, frac))
    return out


CONFIGS = _random_configurations(12, seed=20240611)


def _case_id(cfg: tuple[str, float, float, float, float]) -> str:
    mode, m, mu, length, frac = cfg
    return f"{mode[:3]}-m{m:.3f}-mu{mu:.3f}-L{length:.2f}-f{frac:.2f}"


@pytest.mark.parametrize("cfg", CONFIGS, ids=[_case_id(c) for c in CONFIGS])
def test_fast_state_matches_reference(cfg):
    mode, m, mu, length, frac = cfg
    problem = ContactProblem(DRIVES[mode](m), length, mu)
    full = sweep(problem)
    assert full.success, full.message
    assert full.detachment.control is not None, full.detachment
    control = frac * full.detachment.control
    assert 0.0 < control < 0.9 * full.detachment.control

    res = sweep(problem, at=[control])
    assert res.success, res.message
    assert len(res.points) == 1
    point = res.points[0]
    assert point.control == pytest.approx(control, rel=0, abs=1e-15)
    # the reference follows the monotonic slide branch
    assert point.phase == "slide"

    ref = reference_state(mode, m, mu, length, control)
    assert ref.success, ref.message

    errors = {
        name: abs(getattr(point.loads, name) - getattr(ref, name))
        / max(1.0, abs(getattr(ref, name)))
        for name in FIELDS
    }
    worst = max(errors, key=errors.get)
    detail = ", ".join(f"{k}={v:.2e}" for k, v in errors.items())
    assert errors[worst] <= AGREE, (
        f"max fast-vs-reference error {errors[worst]:.3e} in {worst} at control {control!r} "
        f"({detail})"
    )


@pytest.mark.parametrize("m", [0.0, 0.1, 0.5])
@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_rotation_fold_location_matches_reference(m, mu):
    res = sweep(ContactProblem(Rotation(m), 3.0, mu))
    assert res.success, res.message
    assert res.detachment.kind == "slip-off", res.detachment
    ref = reference_fold("rotation", m, mu, 3.0)
    assert ref.success, ref.message
    assert ref.detachment == "slip-off"
    assert ref.fold_control is not None
    err = abs(res.detachment.control - ref.fold_control)
    assert err <= FOLD_AGREE, (
        f"fold control: fast {res.detachment.control!r}, reference {ref.fold_control!r}, "
        f"error {err:.3e}"
    )


@pytest.mark.parametrize("m", [0.0, 0.1, 0.5])
@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_translation_pulloff_location_matches_reference(m, mu):
    res = sweep(ContactProblem(Translation(m), 3.0, mu))
    assert res.success, res.message
    assert res.detachment.kind == "pull-off", res.detachment
    assert res.detachment.contact_arc_length == pytest.approx(3.0, abs=1e-9)
    ref = reference_pulloff("translation", m, mu, 3.0)
    assert ref.success, ref.message
    err = abs(res.detachment.control - ref.control)
    assert err <= FOLD_AGREE, (
        f"pull-off control: fast {res.detachment.control!r}, reference {ref.control!r}, "
        f"error {err:.3e}"
    )


def _perpendicular_tip_load(P: float) -> tuple[float, float, float, float]:
    """Cantilever of length 1 with a dead load of magnitude ``P`` pushing in ``-y``.

    Through :func:`segment` only: ``F = -P t(gamma)`` with ``gamma = Theta - chi_c`` in the
    clamp frame, so a load along ``-y`` is ``gamma = pi/2``. Returns
    ``(Theta, x_tip, y_tip, M)`` in the clamp frame (rad, ``L``, ``L``, ``EI/L``).
    """
    q = math.sqrt(P) * 1.0  # q = sqrt(P) s_c with s_c = 1

    def gamma_error(chi_c: float) -> float:
        return float(segment(q, chi_c).theta) - chi_c - 0.5 * math.pi

    chi_c = brentq(gamma_error, -math.pi + 1e-12, -1e-12, xtol=1e-15, rtol=1e-15)
    seg = segment(q, chi_c)
    theta = float(seg.theta)
    gamma = theta - chi_c
    assert math.cos(gamma) == pytest.approx(0.0, abs=1e-12)
    assert math.sin(gamma) == pytest.approx(1.0, abs=1e-12)
    # chord in the contact-tangent frame, then rotated by Theta into the clamp frame
    ax = (float(seg.chord_dev[0]) + q) / math.sqrt(P)
    ay = float(seg.chord_dev[1]) / math.sqrt(P)
    x = math.cos(theta) * ax - math.sin(theta) * ay
    y = math.sin(theta) * ax + math.cos(theta) * ay
    moment = math.sqrt(P) * float(seg.moment_hat)
    return theta, x, y, moment


@pytest.mark.parametrize(("alpha", "slope_deg", "x_tip", "y_tip"), BISSHOPP_DRUCKER)
def test_bisshopp_drucker_through_fast_closed_form(alpha, slope_deg, x_tip, y_tip):
    theta, x, y, moment = _perpendicular_tip_load(alpha)
    assert theta < 0.0  # the load in -y bends the cantilever clockwise
    assert y < 0.0
    assert math.degrees(abs(theta)) == pytest.approx(slope_deg, abs=1e-4)
    assert x == pytest.approx(x_tip, abs=1e-5)
    assert abs(y) == pytest.approx(y_tip, abs=1e-5)
    # base moment of F = (0, -P) applied at (x, y): M = x Fy - y Fx = -P x
    assert moment == pytest.approx(-alpha * x, rel=1e-12)
