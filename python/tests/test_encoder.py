"""flexkin.Encoder and flexkin.Differentiator against independent truth: the quantisation bound,
exactness of the Savitzky–Golay fit on polynomials, and a numpy least-squares fit."""

import math

import numpy as np
import pytest

import flexkin


def test_quantisation_error_is_bounded_and_counts_are_int64() -> None:
    enc = flexkin.Encoder(2**16, 1000.0)
    assert enc.quantum == pytest.approx(2 * math.pi / 2**16, rel=1e-15)
    theta = 0.01 * np.sin(2 * np.pi * 15.4 * np.arange(2000) / 1000.0)
    counts = enc.read(theta)
    assert counts.dtype == np.int64 and counts.shape == (2000,)
    np.testing.assert_array_equal(counts, np.round(theta / enc.quantum).astype(np.int64))
    q = enc.quantise(theta)
    assert np.max(np.abs(q - theta)) <= enc.quantum / 2 * (1 + 1e-12)
    np.testing.assert_array_equal(enc.angle(counts), q)


def test_noise_is_seeded_per_link_and_reproducible() -> None:
    enc = flexkin.Encoder(2**20, 1000.0, noise_counts=2.0, seed=5)
    theta = np.zeros((5000, 2))
    a, b = enc.read(theta), enc.read(theta)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[:, 0], a[:, 1])
    assert np.std(a) == pytest.approx(2.0, rel=0.05)


def test_differentiator_exact_on_quartic_and_matches_numpy_fit() -> None:
    fs = 1000.0
    enc = flexkin.Encoder(2**23, fs)
    d = flexkin.Differentiator.for_encoder(enc, window=9, order=4)
    assert (d.window, d.order, d.lag, d.delay) == (9, 4, 4, 0.004)
    t = np.arange(200) / fs
    counts = (1000 + 5e4 * t - 3e5 * t**2 + 1e6 * t**3 - 2e6 * t**4).round().astype(np.int64)
    out = d.differentiate(counts)
    assert out["angle"].shape == (192,)
    idx = out["index"]
    np.testing.assert_array_equal(idx, np.arange(192) + 4)
    # Reference: numpy polyfit of degree 4 on each window, derivatives at the centre sample.
    for i in (0, 57, 191):
        win = np.arange(i, i + 9)
        c = np.polyfit((win - idx[i]) / fs, counts[win] * enc.quantum, 4)
        assert out["angle"][i] == pytest.approx(c[-1], rel=1e-9)
        assert out["rate"][i] == pytest.approx(c[-2], rel=1e-7)
        assert out["acc"][i] == pytest.approx(2 * c[-3], rel=1e-6)
    # Coefficients of the rate filter differentiate a unit ramp (1 rad/s) exactly.
    ramp = np.arange(9) / fs
    assert d.coefficients(1) @ ramp == pytest.approx(1.0, rel=1e-10)
    assert d.response_error(1, 0.0) == pytest.approx(0.0, abs=1e-9)
    assert 0 < d.bandwidth(2, 0.01) <= fs / 2


def test_two_link_series() -> None:
    enc = flexkin.Encoder(2**16, 1000.0)
    d = flexkin.Differentiator.for_encoder(enc, window=7, order=3, lag=0)
    counts = enc.read(np.stack([np.linspace(0, 1, 100), np.linspace(0, -1, 100)], axis=1))
    out = d.differentiate(counts)
    assert out["rate"].shape == (94, 2) and out["delay"] == 0.0
    # A ramp is differentiated exactly up to quantisation: |error| <= (q/2) * ||c_rate||_1.
    bound = enc.quantum / 2 * np.sum(np.abs(d.coefficients(1)))
    np.testing.assert_allclose(out["rate"][:, 0], 1000 / 99, rtol=0, atol=bound)
    np.testing.assert_allclose(out["rate"][:, 1], -1000 / 99, rtol=0, atol=bound)
    assert np.max(np.abs(out["rate"][:, 0] - 1000 / 99)) > 0.05 * bound  # the bound is not vacuous


def test_encoder_errors() -> None:
    with pytest.raises(flexkin.InvalidParameterError, match="counts per revolution"):
        flexkin.Encoder(0, 1000.0)
    with pytest.raises(flexkin.InvalidParameterError, match="sample rate"):
        flexkin.Encoder(1024, -1.0)
    with pytest.raises(flexkin.InvalidParameterError, match="noise"):
        flexkin.Encoder(1024, 1000.0, noise_counts=-1.0)
    enc = flexkin.Encoder(1024, 1000.0)
    with pytest.raises(flexkin.NonFiniteError, match="'angle'"):
        enc.read(np.array([0.0, np.nan]))
    with pytest.raises(flexkin.ShapeError, match="'angle'"):
        enc.read(np.zeros((2, 2, 2)))
    with pytest.raises(flexkin.DtypeError, match="'counts' must be an int64"):
        flexkin.Differentiator.for_encoder(enc).differentiate(np.zeros(20))  # type: ignore[arg-type]
    with pytest.raises(flexkin.InvalidParameterError, match="'window'"):
        flexkin.Differentiator.for_encoder(enc, window=12)
    with pytest.raises(flexkin.InvalidParameterError, match="lag"):
        flexkin.Differentiator.for_encoder(enc, window=5, lag=5)
    with pytest.raises(flexkin.InvalidParameterError, match="order"):
        flexkin.Differentiator.for_encoder(enc, window=5, order=5)
