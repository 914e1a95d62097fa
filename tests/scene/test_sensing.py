"""The sensor model: reproducible from its seed, statistically right, quantised."""

import math

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.sensing import Sensor, frame_count, measure

SENSOR = Sensor(
    rate=1000.0,
    frames=200_000,
    noise=(2e-4, 5e-4, 4e-6),
    bias=(1e-3, -2e-3, 5e-5),
    quantisation=(0.0, 0.0, 0.0),
    seed=42,
)


def test_reproducible_from_the_seed():
    clean = np.zeros((100, 3))
    a = measure(clean, SENSOR)
    b = measure(clean, SENSOR)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, measure(clean, SENSOR, np.random.default_rng(42)))
    other = Sensor(
        SENSOR.rate, SENSOR.frames, SENSOR.noise, SENSOR.bias, SENSOR.quantisation, seed=43
    )
    assert not np.array_equal(a, measure(clean, other))


def test_bias_and_noise_statistics():
    n = SENSOR.frames
    clean = np.tile([0.1, -0.2, 0.003], (n, 1))
    y = measure(clean, SENSOR) - clean
    sigma, bias = np.array(SENSOR.noise), np.array(SENSOR.bias)
    # mean within 5 standard errors, standard deviation within 5 of its standard errors
    assert np.all(np.abs(y.mean(axis=0) - bias) < 5 * sigma / np.sqrt(n))
    assert np.all(np.abs(y.std(axis=0, ddof=1) / sigma - 1) < 5 / np.sqrt(2 * n))
    corr = np.corrcoef(y.T)
    assert np.all(np.abs(corr[np.triu_indices(3, 1)]) < 5 / np.sqrt(n))
    # Gaussian: the fraction beyond 2 sigma is 4.55 %
    beyond = np.mean(np.abs(y - bias) > 2 * sigma, axis=0)
    assert np.all(np.abs(beyond - 0.0455) < 5 * np.sqrt(0.0455 * 0.9545 / n))


def test_changing_one_channel_leaves_the_others_alone():
    quiet = Sensor(1000.0, 50, noise=(2e-4, 0.0, 4e-6), seed=1)
    loud = Sensor(1000.0, 50, noise=(2e-4, 1.0, 4e-6), seed=1)
    clean = np.zeros((50, 3))
    a, b = measure(clean, quiet), measure(clean, loud)
    np.testing.assert_array_equal(a[:, [0, 2]], b[:, [0, 2]])
    assert np.all(a[:, 1] == 0.0) and np.std(b[:, 1]) > 0.1


def test_quantisation():
    step = (1e-3, 0.0, 1e-5)
    s = Sensor(1000.0, 1000, noise=(0.0, 0.0, 0.0), quantisation=step)
    rng = np.random.default_rng(5)
    clean = rng.normal(0.0, [0.01, 0.01, 1e-4], (1000, 3))
    y = measure(clean, s)
    assert np.all(np.abs(y[:, 0] - clean[:, 0]) <= 0.5e-3 + 1e-15)
    np.testing.assert_allclose(y[:, 0] / 1e-3, np.round(y[:, 0] / 1e-3), atol=1e-9)
    np.testing.assert_array_equal(y[:, 1], clean[:, 1])  # step 0: no quantisation
    np.testing.assert_allclose(y[:, 2], 1e-5 * np.round(clean[:, 2] / 1e-5), rtol=0, atol=1e-20)


def test_noise_comes_before_quantisation():
    s = Sensor(1000.0, 10_000, noise=(0.3, 0.0, 0.0), quantisation=(1.0, 0.0, 0.0), seed=9)
    y = measure(np.full((10_000, 3), 0.4), s)
    assert set(np.unique(y[:, 0])) <= {-1.0, 0.0, 1.0, 2.0}

    # the quantised reading of clean + noise: P(k) = Phi((k + 1/2 - 0.4) / 0.3) - Phi(...)
    def cdf(k):
        return 0.5 * (1.0 + math.erf((k + 0.5 - 0.4) / (0.3 * math.sqrt(2.0))))

    p = {k: cdf(k) - cdf(k - 1) for k in range(-3, 4)}
    mean = sum(k * pk for k, pk in p.items())
    std = math.sqrt(sum((k - mean) ** 2 * pk for k, pk in p.items()))
    assert abs(mean - 0.4) > 0.02  # bias of coarse quantisation: the noise was not rounded off
    assert abs(y[:, 0].mean() - mean) < 5 * std / math.sqrt(len(y))


def test_many_whiskers_share_the_model():
    s = Sensor(100.0, 20, noise=(1e-3, 1e-3, 1e-5), seed=3)
    y = measure(np.zeros((20, 4, 3)), s)
    assert y.shape == (20, 4, 3)
    assert not np.array_equal(y[:, 0], y[:, 1])


@pytest.mark.parametrize("clean", [np.zeros((5, 2)), np.zeros(4), np.array([[np.inf, 0, 0]])])
def test_bad_signals_are_refused(clean):
    with pytest.raises(TactileInputError, match=r"^clean: "):
        measure(clean, SENSOR)


def test_frames_and_times():
    assert frame_count(100.0, 0.29) == 30  # 0.29 * 100 = 28.999999999999996
    assert frame_count(100.0, 0.0) == 1
    assert frame_count(1000.0, 2.0) == 2001
    assert frame_count(3.0, 1.0) == 4
    s = Sensor(4.0, 5)
    np.testing.assert_array_equal(s.times(), [0.0, 0.25, 0.5, 0.75, 1.0])
    assert s.duration == 1.0
