"""flexkin.VirtualSensor: gains against the mode shapes computed independently (scipy), batch
against per-sample calls bit for bit, shapes and errors."""

import math
import time

import numpy as np
import pytest
import scipy.linalg

import flexkin

PLATEN = dict(length=0.4, youngs_modulus=71e9, density=2740.0, width=0.015, thickness=0.003)


def platen(n: int = 3, bc: str = "clamped-free", **kw: float) -> flexkin.LinkModel:
    return flexkin.LinkModel(n_elements=n, bc=bc, **PLATEN, **kw)


@pytest.fixture(scope="module")
def sensor() -> flexkin.VirtualSensor:
    return flexkin.VirtualSensor(platen())


def scipy_mode1(model: flexkin.LinkModel) -> np.ndarray:
    """First mode over all DOFs from scipy on the model's reduced matrices."""
    _, v = scipy.linalg.eigh(model.stiffness_matrix(True), model.mass_matrix(True))
    x = np.zeros(model.n_dofs)
    x[model.free_dofs] = v[:, 0]
    return x


def test_paper_gains_are_mode1_over_its_tip_slope(sensor: flexkin.VirtualSensor) -> None:
    x = scipy_mode1(sensor.model)
    g = sensor.gains
    assert g.shape == (8, 1)
    np.testing.assert_allclose(g[:, 0], x / x[-1], rtol=1e-9, atol=1e-15)
    # docs/design.md §2: mode-1 tip deflection / tip slope ≈ 0.7265 L.
    assert sensor.tip_gains[0] == pytest.approx(0.7265 * 0.4, rel=2e-4)
    assert g[-1, 0] == pytest.approx(1.0, abs=1e-15)  # the tip slope maps onto itself
    assert sensor.sensors == ("tip_slope",) and sensor.modes == [0]
    np.testing.assert_allclose(sensor.frequencies_hz, sensor.model.frequencies_hz(1))


def test_estimate_single_sample(sensor: flexkin.VirtualSensor) -> None:
    r = sensor.estimate(0.01, 0.2, -3.0)
    g = sensor.gains[:, 0]
    assert r["tip_deflection"] == g[-2] * 0.01
    assert r["tip_deflection_rate"] == g[-2] * 0.2
    assert r["tip_deflection_acc"] == g[-2] * -3.0
    np.testing.assert_array_equal(r["deflection"], g[0::2] * 0.01)
    np.testing.assert_array_equal(r["slope_rate"], g[1::2] * 0.2)
    assert "tip_deflection_rate" not in sensor.estimate(0.01)


def test_batch_million_samples_three_links_bit_for_bit(sensor: flexkin.VirtualSensor) -> None:
    rng = np.random.default_rng(42)
    n = 1_000_000
    theta = rng.normal(0.0, 0.01, size=(n, 3))
    rate = rng.normal(0.0, 1.0, size=(n, 3))
    acc = rng.normal(0.0, 300.0, size=(n, 3))
    t0 = time.perf_counter()
    out = sensor.estimate_batch(theta, rate, acc)
    elapsed = time.perf_counter() - t0
    print(f"estimate_batch 1e6 x 3 with nodal arrays: {elapsed:.3f} s")
    assert out["tip_deflection"].shape == (n, 3)
    assert out["deflection"].shape == (n, 3, 4) and out["slope_acc"].shape == (n, 3, 4)
    g = sensor.gains[:, 0]
    # One sensor: every output is a single product g_d * y, so numpy's product is exact and
    # must equal the Rust result to the bit.
    np.testing.assert_array_equal(out["tip_deflection"], g[-2] * theta)
    np.testing.assert_array_equal(out["tip_deflection_rate"], g[-2] * rate)
    np.testing.assert_array_equal(out["tip_deflection_acc"], g[-2] * acc)
    np.testing.assert_array_equal(out["deflection"], theta[..., None] * g[0::2])
    np.testing.assert_array_equal(out["slope_rate"], rate[..., None] * g[1::2])
    # And a per-sample loop of estimate() over a spread of samples gives the same bits.
    idx = np.unique(np.concatenate([[0, n - 1], rng.integers(0, n, 3000)]))
    for i in idx:
        for link in range(3):
            r = sensor.estimate(theta[i, link], rate[i, link], acc[i, link])
            assert r["tip_deflection"] == out["tip_deflection"][i, link]
            assert r["tip_deflection_rate"] == out["tip_deflection_rate"][i, link]
            assert r["tip_deflection_acc"] == out["tip_deflection_acc"][i, link]
            assert np.array_equal(r["deflection"], out["deflection"][i, link])
    # nodal=False returns only the tip series.
    lean = sensor.estimate_batch(theta[:10], nodal=False)
    assert set(lean) == {"tip_deflection"}


def test_multi_sensor_design_matches_least_squares() -> None:
    # Two modes, three sensors: G = X_r (S X_r)^+ computed here with numpy.
    model = platen(6)
    sensors = [("slope", 6), ("deflection_at", 0.2), ("strain", 0.05)]
    vs = flexkin.VirtualSensor(model, modes=2, sensors=sensors)
    _, v = scipy.linalg.eigh(model.stiffness_matrix(True), model.mass_matrix(True))
    x = np.zeros((model.n_dofs, 2))
    x[model.free_dofs] = v[:, :2]
    node_x = model.node_x
    l = node_x[1]

    def hermite_row(xq: float, order: int) -> np.ndarray:
        e = min(int(xq // l), 5)
        s = xq - node_x[e]
        if order == 0:
            phi = [1 - 3 * s**2 / l**2 + 2 * s**3 / l**3, s - 2 * s**2 / l + s**3 / l**2, 3 * s**2 / l**2 - 2 * s**3 / l**3, -(s**2) / l + s**3 / l**2]
        else:
            phi = [-6 / l**2 + 12 * s / l**3, -4 / l + 6 * s / l**2, 6 / l**2 - 12 * s / l**3, -2 / l + 6 * s / l**2]
        row = np.zeros(model.n_dofs)
        row[2 * e : 2 * e + 4] = phi
        return row

    sel = np.zeros((3, model.n_dofs))
    sel[0, 13] = 1.0
    sel[1] = hermite_row(0.2, 0)
    sel[2] = -0.0015 * hermite_row(0.05, 2)
    g_ref = x @ np.linalg.pinv(sel @ x)
    np.testing.assert_allclose(vs.gains, g_ref, rtol=1e-7, atol=1e-9 * np.max(np.abs(g_ref)))
    y = np.random.default_rng(0).normal(size=(50, 2, 3)) * [0.01, 0.001, 1e-4]
    out = vs.estimate_batch(y)
    assert out["tip_deflection"].shape == (50, 2) and out["slope"].shape == (50, 2, 7)
    one = vs.estimate(y[7, 1])
    assert one["tip_deflection"] == out["tip_deflection"][7, 1]


def test_pinned_pinned_root_tangent_gain_is_half_length() -> None:
    vs = flexkin.VirtualSensor(platen(20, "pinned-pinned"))
    assert vs.reference == "root-tangent"
    assert vs.tip_gains[0] == pytest.approx(0.2, rel=1e-3)


def test_sensor_errors(sensor: flexkin.VirtualSensor) -> None:
    m = platen()
    with pytest.raises(flexkin.InvalidParameterError, match=r"'sensors'\[0\]"):
        flexkin.VirtualSensor(m, sensors=["laser"])
    with pytest.raises(flexkin.InvalidParameterError, match=r"'sensors'\[1\].*node 9"):
        flexkin.VirtualSensor(m, sensors=["tip_slope", ("slope", 9)])
    with pytest.raises(flexkin.InvalidParameterError, match="modes"):
        flexkin.VirtualSensor(m, modes=0)
    with pytest.raises(flexkin.InvalidParameterError, match="fewer|measurements"):
        flexkin.VirtualSensor(m, modes=2)
    with pytest.raises(flexkin.SingularError):
        # The root slope of a clamped link never moves: it cannot see mode 1.
        flexkin.VirtualSensor(m, sensors=[("slope", 0)])
    with pytest.raises(flexkin.InvalidParameterError, match="reference"):
        flexkin.VirtualSensor(m, reference="wall")
    with pytest.raises(flexkin.InvalidParameterError, match="half_thickness"):
        flexkin.VirtualSensor(flexkin.LinkModel.from_section(0.4, 2.4, 0.12, 3), sensors=[("strain", 0.1)])


def test_batch_argument_errors(sensor: flexkin.VirtualSensor) -> None:
    with pytest.raises(flexkin.ShapeError, match=r"'slope' must have shape \(N,\) or \(N, links\)"):
        sensor.estimate_batch(np.zeros((2, 3, 4)))
    with pytest.raises(flexkin.ShapeError, match=r"'slope_rate'.*\(5, 3\)"):
        sensor.estimate_batch(np.zeros((5, 3)), np.zeros((5, 2)))
    with pytest.raises(flexkin.DtypeError, match="'slope_acc'"):
        sensor.estimate_batch(np.zeros(5), np.zeros(5), np.zeros(5, dtype=np.float32))
    bad = np.zeros((4, 3))
    bad[2, 1] = np.nan
    with pytest.raises(flexkin.NonFiniteError, match=r"'slope_rate' .* flat index 7"):
        sensor.estimate_batch(np.zeros((4, 3)), bad)
    with pytest.raises(flexkin.ShapeError, match="'y'"):
        sensor.estimate(np.zeros(2))
    with pytest.raises(flexkin.NonFiniteError, match="'y_acc'"):
        sensor.estimate(0.0, 0.0, math.inf)
    vs = flexkin.VirtualSensor(platen(), sensors=["tip_slope", "tip_deflection"])
    with pytest.raises(flexkin.ShapeError, match=r"\(N, 2\) or \(N, links, 2\)"):
        vs.estimate_batch(np.zeros((5, 3)))


def test_batch_overflow_is_reported_at_the_first_overflowing_sample() -> None:
    # Measuring the tip deflection: the nodal slope gains are ~1/L > 1 rad/m, so 1e308 m
    # overflows the slopes but not the tip output (gain exactly 1). The batch must report
    # overflow exactly where the per-sample path does, and only when the overflowing outputs
    # are requested.
    vs = flexkin.VirtualSensor(platen(), sensors=["tip_deflection"])
    g = vs.gains[:, 0]
    assert np.max(np.abs(g)) > 1.0 and vs.tip_gains[0] == 1.0
    y = np.full((6, 3), 1e-3)
    y[4, 1] = 1e308
    y[5, 0] = -1e308
    with pytest.raises(flexkin.NonFiniteError, match=r"'slope_rate' at \[4, 1\]"):
        vs.estimate_batch(np.zeros((6, 3)), y)
    with pytest.raises(flexkin.NonFiniteError, match="'y'"):
        vs.estimate(y[4, 1])
    lean = vs.estimate_batch(y, nodal=False)
    np.testing.assert_array_equal(lean["tip_deflection"], y)
    # Large but not overflowing everywhere: the exact products, no false alarm.
    big = np.full(5, 1e308 / np.max(np.abs(g)))
    out = vs.estimate_batch(big)
    np.testing.assert_array_equal(out["slope"], big[:, None] * g[1::2])
    assert np.all(np.isfinite(out["slope"]))
