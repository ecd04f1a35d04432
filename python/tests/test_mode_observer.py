"""flexkin.ModeObserver against analytic motions of a damped oscillator: a free decay (the model
exactly, no force) and a mode forced below resonance (the force unknown to the observer); the
Van Loan discretisation is exact (a noise-free free mode leaves round-off innovations); bad
arguments are refused by name."""

import math

import numpy as np
import pytest

import flexkin

FS = 1000.0
OMEGA = 272.0  # the paper platen's pinned-pinned mode 1, rad/s
ZETA = 0.014


def free_decay(t: np.ndarray, a0: float = 5e-3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    wd = OMEGA * math.sqrt(1 - ZETA**2)
    zw = ZETA * OMEGA
    e = a0 * np.exp(-zw * t)
    c, s = np.cos(wd * t), np.sin(wd * t)
    return e * c, e * (-zw * c - wd * s), e * ((zw**2 - wd**2) * c + 2 * zw * wd * s)


def test_a_free_decay_is_followed_at_the_newest_sample() -> None:
    t = np.arange(1000) / FS
    x, v, a = free_decay(t)
    rng = np.random.default_rng(3)
    sigma = 4e-8  # m: a 2^20 encoder's q/√12 through the loop's ≈ 0.1 m/rad
    obs = flexkin.ModeObserver(OMEGA, ZETA, FS, sigma**2, 1e8)
    out = obs.run(x + rng.uniform(-0.5, 0.5, t.size) * sigma * math.sqrt(12))
    assert set(out) == {"value", "rate", "acceleration", "force", "innovation"}
    k = slice(100, None)  # after the start-up (the first sample sets ȧ = 0)
    assert np.max(np.abs(out["rate"][k] - v[k])) < 0.01 * np.max(np.abs(v))
    assert np.max(np.abs(out["acceleration"][k] - a[k])) < 0.01 * np.max(np.abs(a))


def test_a_forced_mode_is_followed_without_knowing_the_force() -> None:
    t = np.arange(2000) / FS
    w = 2 * math.pi * 20.0
    x, v, a = 1e-3 * np.sin(w * t), 1e-3 * w * np.cos(w * t), -1e-3 * w * w * np.sin(w * t)
    obs = flexkin.ModeObserver(OMEGA, ZETA, FS, (4e-11) ** 2, 1e8)
    out = obs.run(x)
    k = slice(300, None)
    assert np.max(np.abs(out["rate"][k] - v[k])) < 0.002 * np.max(np.abs(v))
    assert np.max(np.abs(out["acceleration"][k] - a[k])) < 0.05 * np.max(np.abs(a))
    # The force it estimates is the one that drives the motion: ä + 2ζωȧ + ω²a.
    f = a + 2 * ZETA * OMEGA * v + OMEGA**2 * x
    assert np.max(np.abs(out["force"][k] - f[k])) < 0.05 * np.max(np.abs(f))


def test_the_discretisation_is_exact() -> None:
    t = np.arange(3000) / FS
    x, _, _ = free_decay(t, 1e-3)
    out = flexkin.ModeObserver(OMEGA, ZETA, FS, 1e-20, 1e2).run(x)
    assert np.max(np.abs(out["innovation"][2000:])) < 1e-12


def test_the_object_is_not_changed_by_a_run_and_reports_its_design() -> None:
    obs = flexkin.ModeObserver(OMEGA, ZETA, FS, 1.6e-15, 3.16e8)
    y = free_decay(np.arange(500) / FS)[0]
    a, b = obs.run(y), obs.run(y)
    np.testing.assert_array_equal(a["acceleration"], b["acceleration"])
    assert obs.gain().shape == (4,) and obs.innovation_variance > obs.measurement_variance
    assert (obs.omega, obs.zeta, obs.sample_rate, obs.forcing_noise) == (OMEGA, ZETA, FS, 3.16e8)
    assert "ModeObserver(" in repr(obs)


@pytest.mark.parametrize(
    ("args", "name"),
    [
        ((math.nan, ZETA, FS, 1e-12, 1e8), "frequency"),
        ((OMEGA * 20, ZETA, FS, 1e-12, 1e8), "Nyquist"),
        ((OMEGA, 1.0, FS, 1e-12, 1e8), "damping"),
        ((OMEGA, ZETA, 0.0, 1e-12, 1e8), "sample rate"),
        ((OMEGA, ZETA, FS, 0.0, 1e8), "measurement variance"),
        ((OMEGA, ZETA, FS, 1e-12, -1.0), "forcing noise"),
    ],
)
def test_bad_parameters_are_refused_by_name(args: tuple[float, ...], name: str) -> None:
    with pytest.raises(flexkin.InvalidParameterError, match=name):
        flexkin.ModeObserver(*args)


def test_bad_measurements_are_refused_by_name() -> None:
    obs = flexkin.ModeObserver(OMEGA, ZETA, FS, 1e-12, 1e8)
    with pytest.raises(flexkin.NonFiniteError, match="'y'"):
        obs.run(np.array([0.0, math.nan]))
    with pytest.raises(flexkin.ShapeError, match="'y'"):
        obs.run(np.zeros((3, 2)))
    with pytest.raises(flexkin.DtypeError, match="'y'"):
        obs.run(np.zeros(3, dtype=np.int32))
