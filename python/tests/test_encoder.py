"""flexkin.Encoder, flexkin.Differentiator and flexkin.ModalObserver against independent truth:
the quantisation bound, exactness of the Savitzky–Golay fit on polynomials, a numpy least-squares
fit, analytic derivatives of the observer's own modes, and its frequency response off them."""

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
        flexkin.Differentiator.for_encoder(enc, window=65)  # longer than the 64 held
    with pytest.raises(flexkin.InvalidParameterError, match="lag"):
        flexkin.Differentiator.for_encoder(enc, window=5, lag=5)
    with pytest.raises(flexkin.InvalidParameterError, match="order"):
        flexkin.Differentiator.for_encoder(enc, window=5, order=5)


def _two_tone(n: int, fs: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    f1, f2 = 15.42, 96.94
    w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
    t = np.arange(n) / fs
    a1, a2 = 2e-3, 2e-4
    th = a1 * np.sin(w1 * t + 0.3) + a2 * np.sin(w2 * t + 1.1)
    rate = a1 * w1 * np.cos(w1 * t + 0.3) + a2 * w2 * np.cos(w2 * t + 1.1)
    acc = -a1 * w1**2 * np.sin(w1 * t + 0.3) - a2 * w2**2 * np.sin(w2 * t + 1.1)
    return th, rate, acc, f1, f2


def test_modal_observer_is_exact_on_its_modes_without_delay() -> None:
    # A sum of the modelled (undamped) modes is in the observer's model: once the start-up
    # transient has decayed, its rate and acceleration are the analytic derivatives, at the
    # newest sample (no delay). A 2^40-count encoder makes quantisation negligible (5.7e-12 rad).
    fs = 1000.0
    enc = flexkin.Encoder(2**40, fs)
    _, _, _, f1, f2 = _two_tone(1, fs)
    obs = flexkin.ModalObserver.for_encoder(enc, [f1, f2], accel_noise=1.0)
    assert (obs.n_modes, obs.delay, obs.sample_rate) == (2, 0.0, fs)
    assert obs.gain().shape == (4,)
    skip = obs.settling_samples(1e-9)
    assert 0 < skip < 1000
    th, rate, acc, _, _ = _two_tone(skip + 2000, fs)
    out = obs.differentiate(enc.read(th))
    np.testing.assert_array_equal(out["index"], np.arange(skip + 2000))
    s = slice(skip, None)
    assert np.max(np.abs(out["rate"][s] - rate[s])) < 1e-6 * np.max(np.abs(rate))
    assert np.max(np.abs(out["acc"][s] - acc[s])) < 1e-6 * np.max(np.abs(acc))
    assert abs(obs.response_error(1, 2 * np.pi * f1)) < 1e-9


def test_modal_observer_off_model_error_is_its_frequency_response() -> None:
    # Off the modelled frequencies the steady-state error is a sinusoid whose amplitude the
    # observer's frequency response predicts (a second, frequency-domain computation).
    fs = 1000.0
    enc = flexkin.Encoder(2**40, fs)
    obs = flexkin.ModalObserver.for_encoder(enc, [15.42], accel_noise=1.0, damping=0.01)
    skip = obs.settling_samples(1e-9)
    w = 2 * np.pi * 15.42 * 1.3
    t = np.arange(skip + 4000) / fs
    out = obs.differentiate(enc.read(2e-3 * np.sin(w * t)))
    err = out["rate"][skip:] - 2e-3 * w * np.cos(w * t[skip:])
    predicted = 2e-3 * obs.response_error(1, w)
    assert predicted > 1e-4
    assert np.max(np.abs(err)) == pytest.approx(predicted, rel=2e-3)


def test_modal_observer_links_run_independently() -> None:
    fs = 1000.0
    enc = flexkin.Encoder(2**20, fs)
    obs = flexkin.ModalObserver([15.42, 96.94], enc.quantum, fs, accel_noise=[1.0, 2.0])
    th, _, _, _, _ = _two_tone(500, fs)
    counts = enc.read(np.stack([th, 0.5 * th, -th], axis=1))
    both = obs.differentiate(counts)
    assert both["rate"].shape == (500, 3)
    for link in range(3):
        one = obs.differentiate(np.ascontiguousarray(counts[:, link]))
        for key in ("angle", "rate", "acc"):
            np.testing.assert_array_equal(both[key][:, link], one[key])


def test_modal_observer_rejects_bad_arguments() -> None:
    q, fs = 1e-6, 1000.0
    with pytest.raises(flexkin.InvalidParameterError, match="frequencies_hz"):
        flexkin.ModalObserver([], q, fs, accel_noise=1.0)
    with pytest.raises(flexkin.InvalidParameterError, match="frequencies_hz"):
        flexkin.ModalObserver([1.0, 2.0, 3.0, 4.0], q, fs, accel_noise=1.0)
    with pytest.raises(flexkin.InvalidParameterError, match="Nyquist"):
        flexkin.ModalObserver([600.0], q, fs, accel_noise=1.0)
    with pytest.raises(flexkin.InvalidParameterError, match="acceleration noise"):
        flexkin.ModalObserver([15.0], q, fs, accel_noise=0.0)
    with pytest.raises(flexkin.InvalidParameterError, match="damping"):
        flexkin.ModalObserver([15.0], q, fs, accel_noise=1.0, damping=1.5)
    with pytest.raises(flexkin.ShapeError, match="damping"):
        flexkin.ModalObserver([15.0, 90.0], q, fs, accel_noise=1.0, damping=[0.0])
    with pytest.raises(flexkin.InvalidParameterError, match="quantum"):
        flexkin.ModalObserver([15.0], -q, fs, accel_noise=1.0)
    with pytest.raises(flexkin.InvalidParameterError, match="quantum"):
        flexkin.ModalObserver([15.0], math.nan, fs, accel_noise=1.0)
    obs = flexkin.ModalObserver([15.0], q, fs, accel_noise=1.0)
    with pytest.raises(flexkin.DtypeError, match="counts"):
        obs.differentiate(np.zeros(10))  # type: ignore[arg-type]
    with pytest.raises(flexkin.ShapeError, match="counts"):
        obs.differentiate(np.zeros((2, 2, 2), dtype=np.int64))
    with pytest.raises(flexkin.InvalidParameterError, match="tolerance"):
        obs.settling_samples(0.0)


def test_noise_gains_are_the_measured_output_noise_per_count() -> None:
    # White Gaussian count noise of σ counts on a still angle: each output's RMS is
    # σ·q·(noise gain) for a linear estimator — for the differentiator ‖c‖₂ of its weights, for
    # the observer the 2-norm of its impulse response. Measured, not taken from the code; the
    # worst-case gains (1-norms) are at least the RMS ones.
    sigma, fs = 40.0, 1000.0
    enc = flexkin.Encoder(2**20, fs, noise_counts=sigma, seed=11)
    counts = enc.read(np.zeros(200_000))
    sg = flexkin.Differentiator.for_encoder(enc, window=7, order=4, lag=3)
    kf = flexkin.ModalObserver.for_encoder(enc, [15.4, 96.6], accel_noise=0.1)
    c1, c2 = sg.coefficients(1), sg.coefficients(2)
    g = sg.noise_gains()
    assert g["position"] == 1.0  # the deflection uses the raw reading, not the fitted angle
    assert g["rate"] == pytest.approx(np.linalg.norm(c1), rel=1e-12)
    assert g["acceleration"] == pytest.approx(np.linalg.norm(c2), rel=1e-12)
    w = sg.noise_gains("worst-case")
    assert w["rate"] == pytest.approx(np.abs(c1).sum(), rel=1e-12)
    estimators: list[tuple[flexkin.Differentiator | flexkin.ModalObserver, int]] = [
        (sg, 0),
        (kf, kf.settling_samples(1e-9)),
    ]
    for est, skip in estimators:
        out = est.differentiate(counts)
        gains, worst = est.noise_gains("rms"), est.noise_gains("worst-case")
        for series, rms_gain, worst_gain in [
            (out["rate"], gains["rate"], worst["rate"]),
            (out["acc"], gains["acceleration"], worst["acceleration"]),
        ]:
            measured = np.std(series[skip:]) / (sigma * enc.quantum)
            assert measured == pytest.approx(rms_gain, rel=0.02), est
            assert worst_gain >= rms_gain


def test_required_resolution_meets_the_spec_and_two_bits_less_does_not() -> None:
    # The paper's open question from Python: the resolution returned keeps the quantisation-only
    # RMS error of g·(rate, acceleration) within the requirement on a simulated two-mode signal
    # (moving many counts per sample, so the quantisation error is white), and a quarter of the
    # counts breaks it.
    fs, gain = 1000.0, 0.29059
    t = np.arange(4000) / fs
    theta = 1e-2 * np.sin(2 * np.pi * 15.4 * t) + 1e-3 * np.sin(2 * np.pi * 96.6 * t + 0.7)
    sg = flexkin.Differentiator(1e-6, fs, window=7, order=4, lag=3)

    def quantisation_rms(counts_per_rev: int, d: int) -> float:
        enc = flexkin.Encoder(counts_per_rev, fs)
        out = flexkin.Differentiator.for_encoder(enc, window=7, order=4, lag=3).differentiate(
            enc.read(theta)
        )
        estimate = out["rate"] if d == 1 else out["acc"]
        exact = np.convolve(theta, sg.coefficients(d)[::-1], mode="valid")
        return float(gain * np.sqrt(np.mean((estimate - exact) ** 2)))

    for quantity, tol, d in [("rate", 1e-4, 1), ("acceleration", 0.2, 2)]:
        if quantity == "rate":
            r = flexkin.required_resolution(gain, sg, rate=tol)
        else:
            r = flexkin.required_resolution(gain, sg, acceleration=tol)
        assert r["limited_by"] == quantity
        assert r["counts_per_rev"] == 2 ** r["bits"]
        assert r["counts_per_rev"] >= r["min_counts_per_rev"] > 2 ** (r["bits"] - 1)
        assert quantisation_rms(r["counts_per_rev"], d) <= tol
        assert quantisation_rms(r["counts_per_rev"] // 4, d) > tol
    # Several requirements: the tightest one decides.
    both = flexkin.required_resolution(gain, sg, rate=1e-4, acceleration=0.2)
    singles = [
        flexkin.required_resolution(gain, sg, rate=1e-4)["bits"],
        flexkin.required_resolution(gain, sg, acceleration=0.2)["bits"],
    ]
    assert both["bits"] == max(singles)
    # The worst case needs at least as many bits as the RMS criterion.
    wc = flexkin.required_resolution(gain, sg, rate=1e-4, criterion="worst-case")
    assert wc["bits"] >= flexkin.required_resolution(gain, sg, rate=1e-4)["bits"]


def test_required_resolution_rejects_bad_arguments() -> None:
    sg = flexkin.Differentiator(1e-6, 1000.0, window=7)
    for kwargs, name in [
        ({}, "at least one"),
        ({"rate": 0.0}, "rate"),
        ({"deflection": float("nan")}, "deflection"),
        ({"acceleration": -1.0}, "acceleration"),
        ({"rate": 1e-4, "criterion": "median"}, "criterion"),
        ({"rate": 1e-300}, "62 bits"),
    ]:
        with pytest.raises(flexkin.InvalidParameterError, match=name):
            flexkin.required_resolution(0.29, sg, **kwargs)  # type: ignore[arg-type]
    for gain in [0.0, float("inf")]:
        with pytest.raises(flexkin.InvalidParameterError, match="gain"):
            flexkin.required_resolution(gain, sg, rate=1e-4)
    with pytest.raises(flexkin.InvalidParameterError, match="differentiator"):
        flexkin.required_resolution(0.29, "sg", rate=1e-4)  # type: ignore[arg-type]
    with pytest.raises(flexkin.InvalidParameterError, match="criterion"):
        sg.noise_gains("median")
