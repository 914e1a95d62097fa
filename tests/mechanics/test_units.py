"""SI <-> nondimensional: the scaling laws hold exactly between SI and solver runs."""

import math

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.mechanics.drive import Rotation, Translation
from tactile.mechanics.quasistatic import ContactProblem, sweep
from tactile.units import Scale, contact_history
from tactile.whisker import Whisker


@pytest.mark.parametrize(("EI", "L"), [(1e-12, 1e-4), (2.5e-3, 0.05), (1e3, 10.0)])
@pytest.mark.parametrize("mode", ["translation", "rotation"])
def test_si_run_is_the_nondimensional_run_scaled(mode, EI, L):
    m, lw, mu = 0.2, 3.0, 0.15
    nd_at = [0.2, 0.6]
    drive = (Translation if mode == "translation" else Rotation)(m)
    nd = sweep(ContactProblem(drive, lw, mu), at=nd_at)
    si_at = [a * L for a in nd_at] if mode == "translation" else nd_at
    si = contact_history(
        mode, Whisker(lw * L, EI), contact_distance=L, obstacle_radius=m * L, mu=mu, at=si_at
    )
    f, mom = EI / L**2, EI / L
    for k, p in enumerate(nd.points):
        assert si.Fx[k] == pytest.approx(p.loads.Fx * f, rel=1e-12)
        assert si.Fy[k] == pytest.approx(p.loads.Fy * f, rel=1e-12)
        assert si.M[k] == pytest.approx(p.loads.M * mom, rel=1e-12)
        assert si.contact_arc_length[k] == pytest.approx(p.loads.contact_arc_length * L)
        assert si.work[k] == pytest.approx(nd.work[k] * mom, rel=1e-12)
    assert si.control == pytest.approx(si_at)
    assert si.detachment_kind == nd.detachment.kind


def test_two_physical_whiskers_with_the_same_ratios_scale():
    """Same m, L_w/L, mu: forces scale as EI/L^2 between two different SI whiskers."""
    a = contact_history(
        "rotation",
        Whisker(0.03, 1e-8),
        contact_distance=0.01,
        obstacle_radius=0.001,
        mu=0.1,
        at=[0.3],
    )
    b = contact_history(
        "rotation", Whisker(0.3, 4e-6), contact_distance=0.1, obstacle_radius=0.01, mu=0.1, at=[0.3]
    )
    ratio = (4e-6 / 0.1**2) / (1e-8 / 0.01**2)
    assert b.Fy[0] / a.Fy[0] == pytest.approx(ratio, rel=1e-12)


def test_from_material_and_scale():
    w = Whisker.from_material(0.05, 200e9, 1e-4)
    assert w.EI == pytest.approx(200e9 * math.pi * 1e-16 / 4)
    s = Scale(0.02, 3e-3)
    assert s.force == pytest.approx(3e-3 / 4e-4) and s.moment == pytest.approx(0.15)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: Whisker(-1.0, 1.0), "length"),
        (lambda: Whisker(1.0, np.nan), "EI"),
        (lambda: Scale(0.0, 1.0), "L"),
        (
            lambda: contact_history(
                "rotation",
                Whisker(0.03, 1e-8),
                contact_distance=0.01,
                obstacle_radius=-0.001,
                mu=0.1,
            ),
            "obstacle_radius",
        ),
        (
            lambda: contact_history(
                "slide", Whisker(0.03, 1e-8), contact_distance=0.01, obstacle_radius=0.001, mu=0.1
            ),
            "mode",
        ),
    ],
)
def test_bad_si_input_names_the_field(call, field):
    with pytest.raises(TactileInputError, match=field):
        call()


def test_a_whisker_read_back_from_json_is_the_same_hashable_whisker():
    """A whisker's fields through JSON (tuples come back as lists, as in the suite's cache
    file) make the same whisker, hashable (its rest shape is cached by it), for every
    kind of profile."""
    import json
    from dataclasses import asdict

    sampled = Whisker(0.03, 1e-8, rest_curvature=(20.0, 10.0), stiffness=(1.0, 0.5, 0.2))
    for w in (Whisker(0.03, 1e-8), Whisker(0.03, 1e-8, taper=15.0, rest_curvature=20.0), sampled):
        back = Whisker(**json.loads(json.dumps(asdict(w))))
        assert back == w and hash(back) == hash(w)
        assert back.rest_shape(-1) is w.rest_shape(-1)
