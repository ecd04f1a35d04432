"""flexkin.LoopSensor, the closed-loop sensor, against independent truth.

* Rigid limit: zero tip slopes (arrangement C) must give the closed-form rigid kinematics of
  :class:`flexkin.Delta` (a different algorithm: three-sphere intersection, analytic Jacobians)
  for the TCP, its velocity and acceleration and the passive angles, with no platform tilt.
* Pinned-pinned mode 1, from the root tangent: tip slope ``θ = −2π a / L`` exactly and tip
  deflection / tip slope ``= L/2`` to first order in the slope (docs/design.md §6).
* Round trip between arrangements: the platform-joint and elbow angles that C's solution implies,
  fed to A and B, must give back C's tip slopes and TCP.
* A run is the loop of single cycles, bit for bit; errors are typed and name the argument.
* FEM link shapes: a pinned-pinned `LinkModel` converges to the exact sine modes under mesh
  refinement; a clamped-free one gives the cantilever's analytic mode-1 ratio φ(L)/φ'(L).
"""

import math
import threading
import time
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest

import flexkin

L = 0.4  # lower arm of the paper's robot, m
POSES = [np.zeros(3), np.array([0.3, -0.2, 0.45]), np.array([-0.4, 0.5, 0.1])]


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("q", POSES, ids=["home", "pose1", "pose2"])
def test_rigid_limit_is_the_closed_form_kinematics(q: np.ndarray) -> None:
    delta = flexkin.Delta.paper()
    qd = np.array([1.2, -0.7, 0.4])
    qdd = np.array([-30.0, 12.0, 45.0])
    r = flexkin.LoopSensor("C").estimate(
        q, tip_slope=np.zeros(3), rates={"motor": qd}, accelerations={"motor": qdd}
    )
    np.testing.assert_allclose(r["tcp"], delta.forward(q), rtol=0, atol=1e-12)
    assert np.abs(r["platform_rotation"]).max() < 1e-12
    pa = delta.passive_angles(q)
    np.testing.assert_allclose(r["joints"][:, :2], pa, rtol=0, atol=1e-10)  # q_na, α
    np.testing.assert_allclose(r["joints"][:, 3], q + pa[:, 0], rtol=0, atol=1e-10)  # φ
    assert np.all(r["deflection"] == 0.0) and np.all(r["amplitudes"] == 0.0)
    # Rates by the implicit-function theorem (forward-difference Jacobian, ~1e-7) against the
    # analytic J_q q̇ and its derivative.
    v, a = delta.tcp_acceleration(q, qd, qdd)
    assert rel(r["tcp_rate"], v) < 1e-6
    assert rel(r["tcp_acc"], a) < 1e-6
    assert r["residual"] < 1e-14 and isinstance(r["iterations"], int)


def test_rigid_limit_uses_the_given_geometry() -> None:
    other = flexkin.Delta(0.12, 0.2, 0.45, 0.05)
    s = flexkin.LoopSensor("root-tangent-slope", delta=other)
    assert s.delta.lower_arm == 0.45
    q = POSES[1]
    r = s.estimate(q, tip_slope=[0.0, 0.0, 0.0])
    np.testing.assert_allclose(r["tcp"], other.forward(q), rtol=0, atol=1e-12)
    # The paper's robot is a different one: the same angles put its TCP elsewhere.
    assert np.abs(r["tcp"] - flexkin.Delta.paper().forward(q)).max() > 1e-2


@pytest.mark.parametrize("length", [L, 0.45])
def test_mode1_tip_deflection_over_tip_slope_is_half_the_length(length: float) -> None:
    delta = flexkin.Delta(0.1, 0.15, length, 0.04)
    s = flexkin.LoopSensor("C", delta=delta)
    theta = np.array([1e-4, -2e-4, 5e-5])
    theta_dot = np.array([0.03, 0.01, -0.02])
    theta_acc = np.array([-4.0, 2.5, 1.0])
    r = s.estimate(
        POSES[1],
        tip_slope=theta,
        rates={"tip_slope": theta_dot},
        accelerations={"tip_slope": theta_acc},
    )
    # Pinned-pinned mode 1 seen from the root tangent: θ = −2π a / L exactly, δ/θ = L/2 up to
    # O(θ²) (the link is inextensible: δ = ∫ sin θ(x) dx).
    np.testing.assert_allclose(r["amplitudes"][:, 0] * (-2 * math.pi / length), theta, rtol=1e-14)
    # The map is linear, so the amplitude's rate and acceleration follow the slope's exactly (up
    # to the implicit-function theorem's difference quotients, ~1e-7).
    np.testing.assert_allclose(
        r["amplitude_rates"][:, 0] * (-2 * math.pi / length), theta_dot, rtol=1e-6
    )
    np.testing.assert_allclose(
        r["amplitude_accs"][:, 0] * (-2 * math.pi / length), theta_acc, rtol=1e-6
    )
    np.testing.assert_allclose(r["deflection"] / theta, length / 2, rtol=1e-7)
    np.testing.assert_allclose(r["deflection_rate"] / theta_dot, length / 2, rtol=1e-7)
    np.testing.assert_allclose(r["tip_slope"], theta, rtol=1e-15)


def test_arrangements_recover_the_same_state() -> None:
    q = np.array([0.3, -0.15, 0.42])
    theta = np.array([0.02, -0.03, 0.015])
    c = flexkin.LoopSensor("C").estimate(q, tip_slope=theta)
    # Finite slopes tilt the platform (the elbows cannot take the bending about the link axis).
    assert np.abs(c["platform_rotation"]).max() > 1e-4
    phi, q_na = c["joints"][:, 3], c["joints"][:, 0]
    for arrangement, modes in [("A", 1), ("A'", 1), ("B", 1), ("B", 2)]:
        s = flexkin.LoopSensor(arrangement, modes)
        r = s.estimate(q, platform=phi, elbow=q_na)
        label = f"{arrangement}{modes}"
        np.testing.assert_allclose(r["tip_slope"], theta, rtol=0, atol=1e-9, err_msg=label)
        np.testing.assert_allclose(r["tcp"], c["tcp"], rtol=0, atol=1e-9, err_msg=label)
        np.testing.assert_allclose(r["deflection"], c["deflection"], rtol=0, atol=1e-10)
        np.testing.assert_allclose(
            r["platform_rotation"], c["platform_rotation"], rtol=0, atol=1e-9
        )
        # Measured angles are copied through (A′ solves φ: equal to round-off).
        np.testing.assert_allclose(r["joints"][:, 3], phi, rtol=0, atol=1e-9 if arrangement == "A'" else 0)
        assert r["amplitudes"].shape == (3, modes)
        if modes == 2:
            # No second mode was put in.
            assert np.abs(r["amplitudes"][:, 1]).max() < 1e-9
        if arrangement in ("A'", "B"):
            np.testing.assert_array_equal(r["joints"][:, 0], q_na)
        if arrangement == "B":
            assert r["residual"] < 1e-10  # a consistent reading is fitted exactly


def test_imu_arrangements_recover_the_state_and_refuse_the_robots_axis() -> None:
    # C's state's platform rotation is what an ideal IMU reads: D (platform encoders + IMU) and
    # E (IMU only) give the state back. With the TCP on the robot's axis (equal motor angles,
    # α = 0 on every arm) bending does not tilt the platform: E cannot see it and says so.
    q = np.array([0.3, -0.15, 0.42])
    theta = np.array([0.02, -0.03, 0.015])
    c = flexkin.LoopSensor("C").estimate(q, tip_slope=theta)
    rho, phi = c["platform_rotation"], c["joints"][:, 3]
    for arrangement in ("D", "platform-joint-and-imu", "E", "imu"):
        s = flexkin.LoopSensor(arrangement)
        r = s.estimate(q, platform=phi, platform_rotation=rho)
        np.testing.assert_allclose(r["tip_slope"], theta, rtol=0, atol=1e-9, err_msg=arrangement)
        np.testing.assert_allclose(r["tcp"], c["tcp"], rtol=0, atol=1e-10, err_msg=arrangement)
        np.testing.assert_array_equal(r["platform_rotation"], rho)
    assert flexkin.LoopSensor("D").unknowns == 15
    assert flexkin.LoopSensor("D", 2).unknowns == 18
    assert flexkin.LoopSensor("E").arrangement == "imu"
    with pytest.raises(flexkin.InvalidParameterError, match="platform_rotation"):
        flexkin.LoopSensor("E").estimate(q)
    with pytest.raises(flexkin.InvalidParameterError):
        flexkin.LoopSensor("E", 2)
    axis = np.full(3, 0.1)
    try:
        r = flexkin.LoopSensor("E").estimate(axis, platform_rotation=np.zeros(3))
    except flexkin.SingularError:
        pass
    else:
        assert r["status"] == 2, r["condition"]


def trajectory(n: int, dt: float = 1e-3) -> dict[str, np.ndarray]:
    """Motor angles and tip slopes as sines (rad), with their exact rates and accelerations."""
    t = np.arange(n)[:, None] * dt
    w = 2 * np.pi * np.array([3.0, 2.25, 3.6])
    wt, ph = 2 * np.pi * 40.0, np.arange(3.0)
    return {
        "q": 0.4 * np.sin(w * t),
        "qd": 0.4 * w * np.cos(w * t),
        "qdd": -0.4 * w**2 * np.sin(w * t),
        "th": 0.03 * np.sin(wt * t + ph),
        "thd": 0.03 * wt * np.cos(wt * t + ph),
        "thdd": -0.03 * wt**2 * np.sin(wt * t + ph),
    }


KEYS = [
    "deflection",
    "deflection_rate",
    "deflection_acc",
    "tip_slope",
    "amplitudes",
    "amplitude_rates",
    "amplitude_accs",
    "tcp",
    "tcp_rate",
    "tcp_acc",
    "platform_rotation",
    "joints",
]


def same_cycle(run: Mapping[str, Any], cycle: Mapping[str, Any], i: int) -> None:
    """Sample ``i`` of a run equals one cycle's estimate to the bit."""
    for k in KEYS:
        np.testing.assert_array_equal(run[k][i], cycle[k], err_msg=f"{k} at {i}")


def test_run_equals_per_cycle_calls_bit_for_bit() -> None:
    n = 120
    tr = trajectory(n)
    run = flexkin.LoopSensor("C").estimate_run(
        tr["q"],
        tip_slope=tr["th"],
        rates={"motor": tr["qd"], "tip_slope": tr["thd"]},
        accelerations={"motor": tr["qdd"], "tip_slope": tr["thdd"]},
    )
    assert run["tcp"].shape == (n, 3) and run["amplitudes"].shape == (n, 3, 1)
    assert run["joints"].shape == (n, 3, 4) and run["iterations"].dtype == np.int64
    one = flexkin.LoopSensor("C")
    for i in range(n):
        r = one.estimate(
            tr["q"][i],
            tip_slope=tr["th"][i],
            rates={"motor": tr["qd"][i], "tip_slope": tr["thd"][i]},
            accelerations={"motor": tr["qdd"][i], "tip_slope": tr["thdd"][i]},
        )
        same_cycle(run, r, i)
        assert run["iterations"][i] == r["iterations"] and run["residual"][i] == r["residual"]
    assert 1 <= run["iterations"].min() and run["iterations"].max() <= 12
    # C's tip slopes are its input (through a = θ / (−2π/L) and back: round-off only).
    np.testing.assert_allclose(run["tip_slope"], tr["th"], rtol=1e-15, atol=1e-18)

    # Arrangements A and B (2 modes) on the platform angles of C's run: the same per-cycle
    # equality, the shapes of two modes, and C's tip slopes back along the whole run.
    phi, q_na = run["joints"][:, :, 3], run["joints"][:, :, 0]
    for arrangement, modes in [("A", 1), ("B", 2)]:
        batch = flexkin.LoopSensor(arrangement, modes).estimate_run(
            tr["q"], platform=phi, elbow=q_na
        )
        assert batch["amplitudes"].shape == (n, 3, modes)
        single = flexkin.LoopSensor(arrangement, modes)
        for i in range(n):
            r = single.estimate(tr["q"][i], platform=phi[i], elbow=q_na[i])
            same_cycle(batch, r, i)
        np.testing.assert_allclose(batch["tip_slope"], tr["th"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch["tcp"], run["tcp"], rtol=0, atol=1e-9)


def test_reset_and_run_continue_from_the_state() -> None:
    tr = trajectory(30)
    s = flexkin.LoopSensor("C")
    s.estimate_run(tr["q"][:20], tip_slope=tr["th"][:20])
    # The run leaves the state at its last sample: continuing equals one long run.
    rest = s.estimate_run(tr["q"][20:], tip_slope=tr["th"][20:])
    whole = flexkin.LoopSensor("C").estimate_run(tr["q"], tip_slope=tr["th"])
    np.testing.assert_array_equal(rest["tcp"], whole["tcp"][20:])
    # After reset the next cycle starts from the rigid pose, as a new sensor does.
    s.reset()
    fresh = flexkin.LoopSensor("C")
    a = s.estimate(tr["q"][5], tip_slope=tr["th"][5])
    b = fresh.estimate(tr["q"][5], tip_slope=tr["th"][5])
    np.testing.assert_array_equal(a["tcp"], b["tcp"])
    assert a["iterations"] == b["iterations"]
    empty = s.estimate_run(np.zeros((0, 3)), tip_slope=np.zeros((0, 3)))
    assert empty["tcp"].shape == (0, 3) and empty["iterations"].shape == (0,)


def test_properties_and_aliases() -> None:
    for names, canonical in [
        (["A", "a", "platform-joint", "Platform_Joint"], "platform-joint"),
        (["B", "platform and elbow", "PLATFORM-AND-ELBOW"], "platform-and-elbow"),
        (["C", "root_tangent_slope"], "root-tangent-slope"),
        (["A'", "A′", "a'", "elbow", "Elbow"], "elbow"),
    ]:
        for name in names:
            assert flexkin.LoopSensor(name).arrangement == canonical
    # Unknowns: platform pose (6) plus per link A: q_na, α, ψ, a₁; B: α, ψ, a_k; C: q_na, α,
    # ψ, φ — for 18 loop-closure equations.
    assert flexkin.LoopSensor("A").unknowns == 6 + 3 * 4
    assert flexkin.LoopSensor("A'").unknowns == 6 + 3 * 4  # α, ψ, φ, a₁
    assert flexkin.LoopSensor("B").unknowns == 6 + 3 * 3
    assert flexkin.LoopSensor("B", 2).unknowns == 6 + 3 * 4
    assert flexkin.LoopSensor("C").unknowns == 6 + 3 * 4
    s = flexkin.LoopSensor(
        "B", modes=2, max_iterations=20, position_tolerance=1e-12, angle_tolerance=1e-11
    )
    assert s.modes == 2 and s.max_iterations == 20
    assert s.position_tolerance == 1e-12 and s.angle_tolerance == 1e-11
    assert s.condition_limit == 1e3 and s.innovation_tolerance == 5e-3
    assert flexkin.LoopSensor("A", jump_tolerance=math.inf).jump_tolerance == math.inf
    assert "platform-and-elbow" in repr(s)


def test_bad_construction() -> None:
    with pytest.raises(flexkin.InvalidParameterError, match="'arrangement'.*got \"F\""):
        flexkin.LoopSensor("F")
    with pytest.raises(ValueError, match="cannot be determined: more unknowns"):
        flexkin.LoopSensor("A", modes=2)
    with pytest.raises(
        flexkin.InvalidParameterError,
        match="root-tangent-slope.*cannot be determined: one tip-slope reading",
    ):
        flexkin.LoopSensor("C", modes=2)
    for modes in [0, 3, -1]:
        with pytest.raises(flexkin.InvalidParameterError, match="'modes' must be 1 or 2"):
            flexkin.LoopSensor("B", modes=modes)
    with pytest.raises(flexkin.InvalidParameterError, match="max_iterations"):
        flexkin.LoopSensor("A", max_iterations=0)
    with pytest.raises(flexkin.InvalidParameterError, match="position_tolerance"):
        flexkin.LoopSensor("A", position_tolerance=math.nan)
    with pytest.raises(flexkin.InvalidParameterError, match="angle_tolerance"):
        flexkin.LoopSensor("A", angle_tolerance=0.0)
    with pytest.raises(flexkin.InvalidParameterError, match="innovation_tolerance"):
        flexkin.LoopSensor("A", innovation_tolerance=-1.0)
    with pytest.raises(flexkin.InvalidParameterError, match="on_failure"):
        flexkin.LoopSensor("C").estimate_run(
            np.zeros((2, 3)), tip_slope=np.zeros((2, 3)), on_failure="skip"
        )


def test_missing_readings_are_named() -> None:
    q = POSES[1]
    with pytest.raises(flexkin.InvalidParameterError, match="needs the reading 'platform'"):
        flexkin.LoopSensor("A").estimate(q, tip_slope=q)
    with pytest.raises(flexkin.InvalidParameterError, match="needs the reading 'elbow'"):
        flexkin.LoopSensor("B").estimate(q, platform=q)
    with pytest.raises(flexkin.InvalidParameterError, match="estimate_run.*'tip_slope'"):
        flexkin.LoopSensor("C").estimate_run(np.zeros((4, 3)), platform=np.zeros((4, 3)))


def test_bad_arrays_are_named() -> None:
    s = flexkin.LoopSensor("C")
    q, z = POSES[1], np.zeros(3)
    with pytest.raises(flexkin.ShapeError, match=r"'tip_slope' must have shape \(3,\)"):
        s.estimate(q, tip_slope=np.zeros(2))
    with pytest.raises(flexkin.ShapeError, match="'motor'.*use estimate_run"):
        s.estimate(np.zeros((5, 3)), tip_slope=np.zeros((5, 3)))
    with pytest.raises(flexkin.ShapeError, match=r"'motor' must have shape \(n, 3\)"):
        s.estimate_run(q, tip_slope=z)
    with pytest.raises(flexkin.ShapeError, match=r"'rates\['motor'\]'.*\(5, 3\).*\(4, 3\)"):
        s.estimate_run(
            np.zeros((5, 3)), tip_slope=np.zeros((5, 3)), rates={"motor": np.zeros((4, 3))}
        )
    with pytest.raises(flexkin.DtypeError, match="'tip_slope' must be a float64 array"):
        s.estimate(q, tip_slope=np.zeros(3, dtype=np.float32))
    with pytest.raises(flexkin.InvalidParameterError, match="'rates' has an unknown key \"qdot\""):
        s.estimate(q, tip_slope=z, rates={"qdot": z})  # type: ignore[arg-type]
    with pytest.raises(flexkin.InvalidParameterError, match="'accelerations' must be a dict"):
        s.estimate(q, tip_slope=z, accelerations=[z])  # type: ignore[arg-type]
    bad = np.zeros((10, 3))
    bad[7, 2] = math.nan
    with pytest.raises(flexkin.NonFiniteError, match="'tip_slope'.*sample 7, link 2"):
        s.estimate_run(np.zeros((10, 3)), tip_slope=bad)
    with pytest.raises(flexkin.NonFiniteError, match=r"'accelerations\['motor'\]'.*sample 7"):
        s.estimate_run(
            np.zeros((10, 3)), tip_slope=np.zeros((10, 3)), accelerations={"motor": bad}
        )
    with pytest.raises(flexkin.NonFiniteError, match="'motor'"):
        s.estimate(np.array([0.0, math.inf, 0.0]), tip_slope=z)
    # Readings the arrangement does not use are still validated.
    with pytest.raises(flexkin.NonFiniteError, match="'platform'"):
        s.estimate(q, tip_slope=z, platform=np.full(3, math.nan))


def test_failed_cycles_raise_and_keep_the_state() -> None:
    q, theta = POSES[1], np.array([0.02, -0.03, 0.015])
    # One Newton step cannot solve a bent pose from the rigid start.
    with pytest.raises(flexkin.ConvergenceError, match="did not converge"):
        flexkin.LoopSensor("C", max_iterations=1).estimate(q, tip_slope=theta)
    # In a run the message names the sample; the state stays that of the last good one.
    s = flexkin.LoopSensor("C", max_iterations=1)
    motor = np.array([q, q, q])
    slopes = np.array([np.zeros(3), theta, theta])
    with pytest.raises(flexkin.ConvergenceError, match="sample 1"):
        s.estimate_run(motor, tip_slope=slopes)
    ref = flexkin.LoopSensor("C", max_iterations=1)
    ref.estimate(q, tip_slope=np.zeros(3))
    np.testing.assert_array_equal(
        s.estimate(q, tip_slope=np.zeros(3))["tcp"], ref.estimate(q, tip_slope=np.zeros(3))["tcp"]
    )
    # A platform reading no robot can produce (1 rad off): an error, never a NaN.
    a = flexkin.LoopSensor("A")
    phi = flexkin.LoopSensor("C").estimate(q, tip_slope=np.zeros(3))["joints"][:, 3]
    wild = phi + np.array([1.0, 0.0, 0.0])
    try:
        r = a.estimate(q, platform=wild)
    except (flexkin.ConvergenceError, flexkin.SingularError):
        pass
    else:
        assert np.all(np.isfinite(r["tcp"])) and r["residual"] < 1e-9


def test_run_releases_the_gil() -> None:
    # While a run computes in another thread, this thread must keep running Python code: with
    # the GIL held the longest pause here would be the whole run. The run is sized from a short
    # calibration run to last about 0.3 s, whatever the machine's speed.
    cal = trajectory(500)
    start = time.perf_counter()
    flexkin.LoopSensor("C").estimate_run(cal["q"], tip_slope=cal["th"])
    per_cycle = (time.perf_counter() - start) / 500
    tr = trajectory(int(min(max(0.3 / per_cycle, 5000), 500_000)))
    window: list[float] = []

    def work() -> None:
        s = flexkin.LoopSensor("C")
        window.append(time.perf_counter())
        s.estimate_run(tr["q"], tip_slope=tr["th"])
        window.append(time.perf_counter())

    thread = threading.Thread(target=work)
    stamps = []
    thread.start()
    while thread.is_alive():
        stamps.append(time.perf_counter())
    thread.join()
    t0, t1 = window
    inside = np.array([t0] + [t for t in stamps if t0 < t < t1] + [t1])
    assert t1 - t0 > 0.05, "run too short to tell"
    assert np.diff(inside).max() < 0.5 * (t1 - t0)


def paper_link(n: int, bc: str) -> flexkin.LinkModel:
    return flexkin.LinkModel(L, 71e9, 2740.0, 0.015, 0.003, n, bc=bc)


def test_fem_link_shapes_converge_to_the_exact_pinned_pinned_ones() -> None:
    # An FEM pinned-pinned model must reproduce the exact sine modes up to its discretisation:
    # the estimates from the same readings converge to the default sensor's as the mesh is refined.
    q = POSES[1]
    theta = np.array([0.02, -0.03, 0.015])
    exact = flexkin.LoopSensor("C").estimate(q, tip_slope=theta)
    phi, q_na = exact["joints"][:, 3], exact["joints"][:, 0]
    errors = []
    for n in (6, 12, 40):
        c = flexkin.LoopSensor("C", link=paper_link(n, "pinned-pinned")).estimate(
            q, tip_slope=theta
        )
        b2 = flexkin.LoopSensor("B", 2, link=paper_link(n, "pinned-pinned")).estimate(
            q, platform=phi, elbow=q_na
        )
        errors.append(
            max(
                rel(c["deflection"], exact["deflection"]),
                rel(b2["deflection"], exact["deflection"]),
            )
        )
    assert errors[2] < 1e-8, errors  # Hermite cubics: 1.1e-10 measured at 40 elements
    assert errors[0] > errors[1] > errors[2], errors


def test_fem_link_clamped_free_gives_the_cantilever_gain() -> None:
    # With the paper's clamped-free modes (arrangement C, small slopes) the deflection over the
    # tip slope is the cantilever's mode-1 ratio φ(L)/φ'(L) (βL = 1.875104...), not L/2.
    bl = 1.8751040687119611
    sigma = (math.cosh(bl) + math.cos(bl)) / (math.sinh(bl) + math.sin(bl))
    phi_l = math.cosh(bl) - math.cos(bl) - sigma * (math.sinh(bl) - math.sin(bl))
    dphi_l = (bl / L) * (math.sinh(bl) + math.sin(bl) - sigma * (math.cosh(bl) - math.cos(bl)))
    theta = np.array([1e-5, -2e-5, 1.5e-5])
    s = flexkin.LoopSensor("C", link=paper_link(40, "clamped-free"))
    r = s.estimate(POSES[2], tip_slope=theta)
    np.testing.assert_allclose(r["deflection"] / theta, phi_l / dphi_l, rtol=1e-4)
    assert abs(phi_l / dphi_l - L / 2) > 0.1 * L


def test_fem_link_must_fit_the_robot() -> None:
    with pytest.raises(flexkin.InvalidParameterError, match="lower arm"):
        flexkin.LoopSensor("C", link=flexkin.LinkModel(0.3, 71e9, 2740.0, 0.015, 0.003, 10))
    with pytest.raises(flexkin.InvalidParameterError, match="modes"):
        flexkin.LoopSensor("B", 3, link=paper_link(10, "pinned-pinned"))


def _consistent_run(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Motor sines and a 43 Hz tip-slope oscillation; the platform readings arrangement C's
    solution implies (a robot of the sensor's own model). Returns motor, tip slope, platform."""
    t = np.arange(n) * 1e-3
    f = np.array([3.0, 2.25, 3.6])
    motor = 0.5 * np.sin(2 * np.pi * f[None, :] * t[:, None])
    slope = 0.03 * np.sin(2 * np.pi * 43.0 * t[:, None] + np.arange(3)[None, :])
    c = flexkin.LoopSensor("C").estimate_run(motor, tip_slope=slope)
    return motor, slope, c["joints"][:, :, 3].copy()


def test_hold_marks_failed_samples_and_recovers_without_reset() -> None:
    # The controller's contract: a garbage platform reading on link 2 for three
    # samples is refused (status 3, the last good estimate held, never a NaN); the run goes on
    # and later samples are good again without reset().
    motor, slope, phi = _consistent_run(80)
    truth = flexkin.LoopSensor("C").estimate_run(motor, tip_slope=slope)["deflection"]
    bad = phi.copy()
    bad[30:33, 1] += 0.8
    with pytest.raises(flexkin.ConvergenceError, match="sample 30.*platform channel of link 2"):
        flexkin.LoopSensor("A").estimate_run(motor, platform=bad)
    r = flexkin.LoopSensor("A").estimate_run(motor, platform=bad, on_failure="hold")
    status = r["status"]
    assert status.dtype == np.int8 and status.shape == (80,)
    assert list(status[:3]) == [1, 1, 1]
    assert np.all(status[30:33] == 3)
    assert [h[0] for h in r["held"]] == [int(i) for i in np.flatnonzero(status == 3)]
    assert "inconsistent" in r["held"][0][1]
    assert np.all(np.isfinite(r["deflection"])) and np.all(np.isfinite(r["tcp"]))
    np.testing.assert_array_equal(r["deflection"][30], r["deflection"][29])
    last_held = int(np.flatnonzero(status == 3)[-1])
    assert last_held <= 32 + 4
    good = status != 3
    assert np.all(status[last_held + 1 :] != 3)
    np.testing.assert_allclose(r["deflection"][good], truth[good], atol=1e-10)
    assert np.all(r["condition"] > 1.0) and np.all(r["condition"] < 1e3)


def test_hold_takes_a_dropped_sample_as_a_held_one() -> None:
    # With on_failure="hold" a NaN reading (a sample the driver lost) is that sample's typed
    # failure, held and marked; with "raise" the run is refused up front, naming the sample.
    motor, _, phi = _consistent_run(40)
    bad = phi.copy()
    bad[20, 0] = math.nan
    with pytest.raises(flexkin.NonFiniteError, match="'platform'.*sample 20, link 0"):
        flexkin.LoopSensor("A").estimate_run(motor, platform=bad)
    r = flexkin.LoopSensor("A").estimate_run(motor, platform=bad, on_failure="hold")
    assert r["status"][20] == 3 and r["held"][0][0] == 20 and "not finite" in r["held"][0][1]
    assert np.all(np.isfinite(r["deflection"]))
    np.testing.assert_array_equal(r["tcp"][20], r["tcp"][19])
    assert np.all(r["status"][26:] != 3)


def test_imu_readings_integrate_a_body_rate_into_the_loops_platform_rotation() -> None:
    # A constant body rate turns the platform by exp([ω t]×): the rotation vector is ω t, its
    # rate ω, its acceleration zero. From a start ρ₀ about the same axis the rotation adds.
    fs, n = 1000.0, 501
    w = np.array([0.2, -0.1, 0.3])
    r = flexkin.imu_readings(np.tile(w, (n, 1)), fs)
    t = np.arange(n)[:, None] / fs
    np.testing.assert_allclose(r["rotation"], w * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["rotation_rate"], np.tile(w, (n, 1)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["rotation_acc"], 0.0, rtol=0, atol=1e-9)
    r0 = flexkin.imu_readings(np.tile(w, (n, 1)), fs, initial=0.5 * w)
    np.testing.assert_allclose(r0["rotation"], w * (t + 0.5), rtol=0, atol=1e-12)
    # A bias removed is a rate not integrated.
    rb = flexkin.imu_readings(np.tile(w, (n, 1)), fs, bias=w)
    np.testing.assert_allclose(rb["rotation"], 0.0, rtol=0, atol=1e-15)
    with pytest.raises(flexkin.ShapeError, match="omega"):
        flexkin.imu_readings(np.zeros((4, 2)), fs)
    with pytest.raises(flexkin.NonFiniteError, match="omega"):
        flexkin.imu_readings(np.array([[0.0, math.nan, 0.0]]), fs)
    with pytest.raises(flexkin.InvalidParameterError, match="sample_rate"):
        flexkin.imu_readings(np.zeros((4, 3)), 0.0)
    with pytest.raises(flexkin.ShapeError, match="bias"):
        flexkin.imu_readings(np.zeros((4, 3)), fs, bias=[0.0, 0.0])
