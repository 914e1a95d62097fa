"""The closed-form elastica segment against direct integration and its own two forms."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tactile.mechanics import elastica
from tactile.mechanics.elastica import Q_SPLIT, segment


def _integrated(P, s_c, chi_c):
    """Integrate chi'' = -P sin chi back from the loaded point (chi = chi_c, chi' = 0)."""

    def rhs(s, y):
        return [
            y[1],
            -P * math.sin(y[0]),
            math.cos(y[0] - chi_c),
            math.sin(y[0] - chi_c),
            0.5 * y[1] ** 2,
        ]

    sol = solve_ivp(rhs, [s_c, 0.0], [chi_c, 0.0, 0.0, 0.0, 0.0], rtol=1e-13, atol=1e-14)
    chi0, dchi0, x, y, u = sol.y[:, -1]
    return {"theta": chi_c - chi0, "moment": dchi0, "chord": (-x, -y), "energy": -u}


@pytest.mark.parametrize(
    ("P", "s_c", "chi_c"),
    [
        (2.0, 1.3, -2.0),
        (0.3, 0.9, -1.5707963267948966),
        (9.0, 1.1, -2.8),
        (0.01, 2.0, -0.4),
        (40.0, 0.5, -1.9),
    ],
)
def test_segment_matches_direct_integration(P, s_c, chi_c):
    p = math.sqrt(P)
    seg = segment(p * s_c, chi_c)
    ref = _integrated(P, s_c, chi_c)
    assert float(seg.theta) == pytest.approx(ref["theta"], abs=1e-11)
    assert p * float(seg.moment_hat) == pytest.approx(ref["moment"], rel=1e-10, abs=1e-12)
    assert (float(seg.chord_dev[0]) + p * s_c) / p == pytest.approx(ref["chord"][0], abs=1e-11)
    assert float(seg.chord_dev[1]) / p == pytest.approx(ref["chord"][1], abs=1e-11)
    assert p * float(seg.energy_hat) == pytest.approx(ref["energy"], rel=1e-10, abs=1e-13)


@pytest.mark.parametrize("chi_c", [-0.3, -1.5707963267948966, -2.0, -2.9])
@pytest.mark.parametrize("q", [0.05, 0.3, 1.0])
def test_closed_form_and_quadrature_agree(q, chi_c):
    ks, kp = math.sin(chi_c / 2), math.cos(chi_c / 2)
    d1, d2, e = elastica._quadrature(q, ks, kp, ks * ks)
    closed = elastica._closed(q, ks, kp, ks * ks)
    scale = q**3  # the deviations are O(q^3): compare relative to their size
    assert abs(closed[2] - d1[()]) <= 1e-12 * max(scale, abs(d1[()])) + 1e-15
    assert abs(closed[3] - d2[()]) <= 1e-12 * max(scale, abs(d2[()])) + 1e-15
    assert abs(closed[5] - e[()]) <= 1e-12 * max(scale, abs(e[()])) + 1e-15


def test_small_load_keeps_relative_accuracy():
    """Below Q_SPLIT the deviations scale exactly as the linear beam: no cancellation."""
    chi = -math.pi / 2
    for q in (1e-3, 1e-5, 1e-7):
        seg = segment(q, chi)
        # Linear cantilever, lateral unit load: deflection q^3/3 and tip slope q^2/2, so in
        # the frame of the tip tangent the chord's lateral part is q^3/3 - q^3/2 = -q^3/6;
        # the chord runs from base to contact, hence +q^3/6 (+O(q^5)).
        assert float(seg.chord_dev[1]) / (q**3 / 6.0) == pytest.approx(1.0, rel=1e-6)
        assert float(seg.moment_hat) / -q == pytest.approx(1.0, rel=1e-9)
    assert Q_SPLIT > 1e-3


def test_scalar_and_array_paths_agree():
    q = np.array([0.02, 0.4, 1.7, 3.0])
    chi = np.array([-1.2, -1.6, -2.2, -0.5])
    vec = segment(q, chi)
    for i in range(len(q)):
        one = segment(float(q[i]), float(chi[i]))
        assert float(one.theta) == pytest.approx(vec.theta[i], abs=1e-15)
        assert float(one.chord_dev[1]) == pytest.approx(vec.chord_dev[1][i], abs=1e-15)
        assert float(one.energy_hat) == pytest.approx(vec.energy_hat[i], abs=1e-15)
