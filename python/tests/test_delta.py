"""flexkin.Delta against independent truth: loop-closure geometry written out here in numpy,
inverse/forward round trips, finite differences of the kinematics, and batch == per-row."""

import math

import numpy as np
import pytest

import flexkin

A, L, LT, R = 0.100, 0.150, 0.400, 0.040
BETA = np.array([0.0, 2 * math.pi / 3, 4 * math.pi / 3])


def elbows(q: np.ndarray) -> np.ndarray:
    """Elbow positions (3, 3) from docs/design.md §3, independently of the library."""
    h = A + L * np.cos(q)
    return np.stack([h * np.cos(BETA), h * np.sin(BETA), -L * np.sin(q)], axis=1)


def joints(p: np.ndarray) -> np.ndarray:
    out: np.ndarray = p[None, :] + R * np.stack([np.cos(BETA), np.sin(BETA), np.zeros(3)], axis=1)
    return out


@pytest.fixture(scope="module")
def delta() -> flexkin.Delta:
    return flexkin.Delta.paper()


@pytest.fixture(scope="module")
def motor_grid() -> np.ndarray:
    rng = np.random.default_rng(7)
    return rng.uniform(-0.5, 0.7, size=(200, 3))


def test_paper_geometry(delta: flexkin.Delta) -> None:
    assert (delta.base_radius, delta.upper_arm, delta.lower_arm, delta.platform_radius) == (
        A,
        L,
        LT,
        R,
    )
    np.testing.assert_allclose(delta.beta, BETA, rtol=0, atol=1e-15)


def test_forward_closes_the_loops(delta: flexkin.Delta, motor_grid: np.ndarray) -> None:
    p = delta.forward(motor_grid)
    assert p.shape == (200, 3) and p.dtype == np.float64
    for q, pk in zip(motor_grid, p):
        lengths = np.linalg.norm(joints(pk) - elbows(q), axis=1)
        np.testing.assert_allclose(lengths, LT, rtol=1e-12)
        assert pk[2] < 0  # the lower assembly


def test_forward_flexible_closes_the_loops_with_effective_length(
    delta: flexkin.Delta, motor_grid: np.ndarray
) -> None:
    d = np.random.default_rng(3).uniform(-0.01, 0.01, size=motor_grid.shape)
    p = delta.forward_flexible(motor_grid, d)
    for q, dk, pk in zip(motor_grid, d, p):
        lengths = np.linalg.norm(joints(pk) - elbows(q), axis=1)
        np.testing.assert_allclose(lengths, np.sqrt(LT**2 + dk**2), rtol=1e-12)
    newton = delta.forward_flexible_newton(motor_grid, d)
    np.testing.assert_allclose(newton, p, rtol=0, atol=1e-12)


def test_inverse_forward_round_trip(delta: flexkin.Delta, motor_grid: np.ndarray) -> None:
    p = delta.forward(motor_grid)
    q = delta.inverse(p)
    np.testing.assert_allclose(q, motor_grid, rtol=0, atol=1e-11)
    d = np.full(3, 0.004)
    pf = delta.forward_flexible(motor_grid, d)
    np.testing.assert_allclose(delta.inverse(pf, d), motor_grid, rtol=0, atol=1e-11)


def test_elbow_in_branch_also_reaches(delta: flexkin.Delta) -> None:
    p = np.array([0.02, -0.01, -0.30])
    q_in = delta.inverse(p, branch="elbow-in")
    assert not np.allclose(q_in, delta.inverse(p))
    for q in (q_in, delta.inverse(p)):
        np.testing.assert_allclose(np.linalg.norm(joints(p) - elbows(q), axis=1), LT, rtol=1e-12)


def test_batch_equals_per_row_bit_for_bit(delta: flexkin.Delta, motor_grid: np.ndarray) -> None:
    d = np.random.default_rng(5).uniform(-0.005, 0.005, size=motor_grid.shape)
    batch = delta.forward_flexible(motor_grid, d)
    single = np.array([delta.forward_flexible(q, dk) for q, dk in zip(motor_grid, d)])
    assert np.array_equal(batch, single)
    # A (3,) argument broadcasts against an (N, 3) one.
    np.testing.assert_array_equal(
        delta.forward_flexible(motor_grid, d[0]),
        np.array([delta.forward_flexible(q, d[0]) for q in motor_grid]),
    )


def test_jacobians_match_finite_differences(delta: flexkin.Delta) -> None:
    q = np.array([0.2, -0.1, 0.35])
    d = np.array([0.003, -0.002, 0.006])
    jq = delta.jacobian(q, d)
    jd = delta.jacobian_delta(q, d)
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        fd_q = (delta.forward_flexible(q + e, d) - delta.forward_flexible(q - e, d)) / (2 * h)
        fd_d = (delta.forward_flexible(q, d + e) - delta.forward_flexible(q, d - e)) / (2 * h)
        np.testing.assert_allclose(jq[:, i], fd_q, rtol=0, atol=1e-8)
        np.testing.assert_allclose(jd[:, i], fd_d, rtol=0, atol=1e-8)
    # At zero deflection the TCP moves only at second order in δ.
    np.testing.assert_array_equal(delta.jacobian_delta(q, np.zeros(3)), np.zeros((3, 3)))


def test_velocity_and_acceleration_match_a_trajectory(delta: flexkin.Delta) -> None:
    # q(t), δ(t) smooth; compare with central differences of the forward kinematics.
    t = np.linspace(0.0, 0.2, 2001)
    dt = t[1] - t[0]
    w = np.array([3.0, 2.25, 3.6]) * 2 * np.pi
    q = 0.3 * np.sin(np.outer(t, w))
    qd = 0.3 * w * np.cos(np.outer(t, w))
    qdd = -0.3 * w**2 * np.sin(np.outer(t, w))
    d = 0.004 * np.sin(np.outer(t, 2 * w))
    dd = 0.004 * 2 * w * np.cos(np.outer(t, 2 * w))
    ddd = -0.004 * (2 * w) ** 2 * np.sin(np.outer(t, 2 * w))
    p = delta.forward_flexible(q, d)
    v, a = delta.tcp_acceleration(q, qd, qdd, d, dd, ddd)
    np.testing.assert_array_equal(v, delta.tcp_velocity(q, qd, d, dd))
    v_fd = (p[2:] - p[:-2]) / (2 * dt)
    a_fd = (p[2:] - 2 * p[1:-1] + p[:-2]) / dt**2
    assert np.max(np.abs(v[1:-1] - v_fd)) < 1e-4 * np.max(np.abs(v))
    assert np.max(np.abs(a[1:-1] - a_fd)) < 1e-3 * np.max(np.abs(a))


def test_passive_angles_shape_and_home(delta: flexkin.Delta) -> None:
    pa = delta.passive_angles(np.zeros(3))
    assert pa.shape == (3, 2)
    # At home every arm is symmetric: equal q_na, α = 0.
    np.testing.assert_allclose(pa[:, 0], pa[0, 0], atol=1e-14)
    np.testing.assert_allclose(pa[:, 1], 0.0, atol=1e-14)
    p = delta.forward(np.zeros(3))
    # Upper arm horizontal: the link points from the elbow down to the joint at angle q_na below.
    u = joints(p)[0] - elbows(np.zeros(3))[0]
    np.testing.assert_allclose(pa[0, 0], math.atan2(-u[2], u[0]), atol=1e-14)
    assert delta.passive_angles(np.zeros((4, 3))).shape == (4, 3, 2)


def test_singularity_measures(delta: flexkin.Delta) -> None:
    s = delta.singularity(np.zeros((2, 3)))
    assert s.shape == (2, 4)
    assert np.all((s > 0) & (s <= 1))


def test_custom_geometry_matches_paper() -> None:
    custom = flexkin.Delta(A, L, LT, R, beta=list(BETA))
    q = np.array([0.1, 0.2, 0.3])
    np.testing.assert_array_equal(custom.forward(q), flexkin.Delta.paper().forward(q))
    assert "lower_arm=0.4" in repr(custom)
