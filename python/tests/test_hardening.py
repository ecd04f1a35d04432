"""Regressions found by a bad-input probe: each test is one defect it found, failing before
the fix. Bad input gets the package's error naming the argument, never a panic, an abort, a hang,
a non-finite value or a wrong answer."""

from __future__ import annotations

import json
import math
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import flexkin as fk

PLATEN = (0.4, 71e9, 2740.0, 0.015, 0.003)


def _junk(value: object) -> Any:
    """A value of the wrong type, typed `Any` so that mypy lets the test pass it."""
    return value


@pytest.fixture(scope="module")
def delta() -> fk.Delta:
    return fk.Delta.paper()


# 1. Wrong modal results for fine meshes, no error.
@pytest.mark.parametrize("n", [150_000, 200_000])
def test_fine_mesh_is_refused_not_solved_wrong(n: int) -> None:
    with pytest.raises(fk.InvalidParameterError, match=r"n_elements = \d+ exceeds the maximum 50000"):
        fk.LinkModel(*PLATEN, n).frequencies_hz(2)


# 2. Direct singularity not detected by the closed-form forward kinematics.
@pytest.mark.parametrize("tol", [1e-6, 0.5])
def test_forward_detects_the_direct_singularity(tol: float) -> None:
    a = 1.9823131728623844
    d = fk.Delta.paper(singular_tolerance=tol)
    assert d.singularity([a, a, a])[0] < 1e-20
    with pytest.raises(fk.SingularError):
        d.forward([a, a, a])
    with pytest.raises(fk.SingularError):
        d.forward_flexible([a, a, a], [1e-3, 1e-3, 1e-3])


# 3. Panics on element counts that overflow an allocation.
@pytest.mark.parametrize("n", [2**62, 2**64 - 1])
def test_huge_element_counts_raise_not_panic(n: int) -> None:
    with pytest.raises(fk.InvalidParameterError, match="n_elements"):
        fk.LinkModel(*PLATEN, n)


# 4. Aborts on allocation failure.
def test_sizes_are_checked_before_allocating() -> None:
    with pytest.raises(fk.InvalidParameterError, match="n_elements"):
        fk.LinkModel(*PLATEN, 10**9)
    with pytest.raises(fk.InvalidParameterError, match=r"dense matrix would allocate \d+ bytes"):
        fk.LinkModel(*PLATEN, 5 * 10**4).mass_matrix()
    with pytest.raises(fk.InvalidParameterError, match="n_elements"):
        fk.VirtualSensor(fk.LinkModel(*PLATEN, 10**6))
    with pytest.raises(fk.InvalidParameterError, match="`nodes`"):
        fk.validate_config("hub", duration=0.001, nodes=10**6)
    with pytest.raises(fk.InvalidParameterError, match="`nodes`"):
        fk.simulate("hub", progress=False, duration=0.001, nodes=10**6)


# 5. Runs that cannot be stopped: the work a call can ask for is capped.
def test_work_is_capped() -> None:
    with pytest.raises(fk.InvalidParameterError, match="`substeps`"):
        fk.validate_config("hub", duration=0.001, substeps=10**9)
    with pytest.raises(fk.InvalidParameterError, match="`substeps`"):
        fk.validate_config("paper", duration=100.0, substeps=1000)  # 5e5 steps · 1000
    with pytest.raises(fk.InvalidParameterError, match="max_iterations"):
        fk.LoopSensor("A", max_iterations=10**9)
    d = fk.Delta.paper()
    with pytest.raises(fk.InvalidParameterError, match="max_iterations"):
        d.forward_flexible_newton(
            [0.1, 0.2, 0.3], [0.0, 0.0, 0.0], max_iterations=10**12, step_tolerance=1e-300
        )


# 6. The CSV/JSON pair is one unit; temporary names are unique.
def test_a_csv_beside_another_runs_metadata_is_refused(tmp_path: Path) -> None:
    short = fk.simulate("hub", progress=False, duration=0.02)
    longer = fk.simulate("hub", progress=False, duration=0.05)
    short.save(tmp_path)
    csv_new, _ = longer.save(tmp_path / "new")
    # A run killed between its two renames: the new CSV beside the earlier run's metadata.
    (tmp_path / "simulation.csv").write_bytes(csv_new.read_bytes())
    with pytest.raises(fk.InvalidParameterError, match="does not belong to"):
        fk.load_run(tmp_path)
    assert fk.load_run(tmp_path / "new").samples == longer.samples


def test_concurrent_saves_into_one_directory(tmp_path: Path) -> None:
    rec = fk.simulate("hub", progress=False, duration=0.01)
    errors: list[BaseException] = []

    def save() -> None:
        try:
            for _ in range(20):
                rec.save(tmp_path)
        except BaseException as e:  # noqa: BLE001 - collected and asserted below
            errors.append(e)

    threads = [threading.Thread(target=save) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    assert fk.load_run(tmp_path).samples == rec.samples
    assert not list(tmp_path.glob("*.tmp"))


# 7. NaN / inf / saturated values returned.
@pytest.mark.parametrize("scale", [1e150, 1e300, 1.5e307, 1e308])
@pytest.mark.parametrize("which", ["rates", "accelerations"])
def test_loop_sensor_huge_rates_give_finite_values_or_an_error(scale: float, which: str) -> None:
    q = np.array([0.3, -0.15, 0.42])
    c = fk.LoopSensor("C").estimate(q, tip_slope=[0.02, -0.03, 0.015])
    phi, q_na = c["joints"][:, 3], c["joints"][:, 0]
    s = fk.LoopSensor("A")
    kw: dict[str, Any] = {which: {"motor": [scale, -scale, scale]}}
    try:
        out = s.estimate(q, platform=phi, elbow=q_na, **kw)
    except fk.FlexkinError:
        # The failed cycle left the sensor as it was: the same reading still works.
        out = s.estimate(q, platform=phi, elbow=q_na)
    for v in out.values():
        assert np.all(np.isfinite(np.asarray(v, dtype=float)))


def test_differentiator_overflow_is_refused() -> None:
    with pytest.raises(fk.InvalidParameterError, match="overflow"):
        fk.Differentiator(1e308, 1000.0)
    with pytest.raises(fk.InvalidParameterError, match="overflow"):
        fk.Differentiator(1e-4, 1e300)
    with pytest.raises(fk.InvalidParameterError, match="overflow"):
        fk.Differentiator(1e-4, 5e-324)
    d = fk.Differentiator(1e-4, 1000.0)
    # |H(ω) − iω| ≈ ω = 1e308 is finite (it was inf: the squares overflowed) ...
    assert math.isfinite(d.response_error(1, 1e308))
    # ... while ω² for the acceleration is not.
    with pytest.raises(fk.InvalidParameterError, match="omega"):
        d.response_error(2, 1e308)
    with pytest.raises(fk.InvalidParameterError, match="overflow"):
        fk.required_resolution(0.29, d, deflection=1e308)
    with pytest.raises(fk.InvalidParameterError, match="noise"):
        fk.Encoder(65536, 1000.0, noise_counts=1e300)


# 8 is the CLI's (crates/flexkin-cli/tests/cli/hardening_cli.rs).


# 9. Builtin exceptions instead of the package's, the argument in the message.
@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: fk.LinkModel(*PLATEN, -1), "n_elements"),
        (lambda: fk.LinkModel(*PLATEN, 3).frequencies_hz(-1), "k"),
        (lambda: fk.Differentiator(1e-4, 1000.0, window=-7), "window"),
        (lambda: fk.Differentiator(1e-4, 1000.0, lag=-1), "lag"),
        (lambda: fk.Encoder(1024, 1000.0, seed=-1), "seed"),
        (lambda: fk.Encoder(-1, 1000.0), "counts_per_rev"),
        (lambda: fk.LoopSensor("A", max_iterations=-1), "max_iterations"),
    ],
)
def test_negative_integers_are_package_errors(call: Any, name: str) -> None:
    with pytest.raises(fk.InvalidParameterError, match=f"'{name}'"):
        call()


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: fk.LinkModel(_junk("a"), 71e9, 2740.0, 0.015, 0.003, 3), "length"),
        (lambda: fk.LinkModel(*PLATEN, _junk("3")), "n_elements"),
        (lambda: fk.Encoder(1024, _junk("fast")), "sample_rate"),
        (lambda: fk.LinkModel(*PLATEN, 3).mass_matrix(reduced=_junk("yes")), "reduced"),
        (lambda: fk.Differentiator(1e-4, 1000.0).noise_gains(criterion=_junk(3)), "criterion"),
    ],
)
def test_wrong_types_are_package_errors_naming_the_argument(call: Any, name: str) -> None:
    with pytest.raises(fk.DtypeError, match=f"argument '{name}'"):
        call()


def test_beta_of_the_wrong_length() -> None:
    with pytest.raises(fk.ShapeError, match="beta"):
        fk.Delta(0.2, 0.3, 0.8, 0.05, beta=[0.0, 1.0])


def test_bad_config_files_with_overrides(tmp_path: Path) -> None:
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("scenario = [\n")
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{")
    for path in (bad_toml, bad_json):
        with pytest.raises(fk.InvalidParameterError, match=path.name):
            fk.validate_config(str(path), duration=0.1)
        with pytest.raises(fk.InvalidParameterError):
            fk.validate_config(str(path))
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b'scenario = "hub"\n# \xe9\xff\n')
    with pytest.raises(fk.InvalidParameterError, match="UTF-8"):
        fk.validate_config(str(latin))


def test_one_loop_sensor_shared_by_threads(delta: fk.Delta) -> None:
    s = fk.LoopSensor("C")
    q = np.tile([0.1, -0.2, 0.3], (400, 1))
    slope = np.zeros((400, 3))
    errors: list[BaseException] = []

    def work() -> None:
        try:
            for _ in range(3):
                s.estimate_run(q, tip_slope=slope)
                s.estimate(q[0], tip_slope=slope[0])
                s.reset()
        except BaseException as e:  # noqa: BLE001 - collected and asserted below
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors


# 10. Messages that do not name the field.
def test_config_messages_name_the_field() -> None:
    with pytest.raises(fk.InvalidParameterError, match="`duration`"):
        fk.validate_config("hub", duration="0.05")
    with pytest.raises(fk.InvalidParameterError, match="`duration`"):
        fk.validate_config("hub", duration=float("nan"))
    with pytest.raises(fk.InvalidParameterError, match=r"`link\.length`"):
        fk.validate_config("hub", **{"link.length": [1.0]})
    with pytest.raises(fk.InvalidParameterError, match="`nodes`"):
        fk.validate_config("hub", nodes=-3)


def test_observer_design_failure_names_the_parameters() -> None:
    try:
        fk.ModalObserver([15.0], 1e-300, 1000.0, accel_noise=1e300)
    except fk.FlexkinError as e:
        assert "must be finite and > 0" not in str(e), str(e)
        assert "accel_noise" in str(e) or "quantum" in str(e), str(e)


# 11. Passive angles of a TCP the loops cannot reach.
def test_passive_angles_of_an_unreachable_tcp(delta: fk.Delta) -> None:
    with pytest.raises(fk.UnreachableError):
        delta.passive_angles([0.0, 0.0, 0.0], p=[0.0, 0.0, 5.0])
    p = delta.forward([0.0, 0.0, 0.0])
    assert np.all(np.isfinite(delta.passive_angles([0.0, 0.0, 0.0], p=p)))


# 12. The stem of a saved record is a plain file name.
@pytest.mark.parametrize("stem", ["", "../escape", "a/b", "..", "."])
def test_record_save_refuses_a_stem_that_escapes(tmp_path: Path, stem: str) -> None:
    rec = fk.Record(["t"], np.zeros((2, 1)), {})
    with pytest.raises(fk.InvalidParameterError, match="stem"):
        rec.save(tmp_path / "d", stem=stem)
    assert not list(tmp_path.rglob("*.csv"))


def test_saved_metadata_holds_the_csv_check(tmp_path: Path) -> None:
    rec = fk.Record(["t", "x"], np.array([[0.0, 1.5], [0.1, 2.5]]), {"scenario": "test"})
    csv, js = rec.save(tmp_path)
    meta = json.loads(js.read_text())
    assert meta["csv_bytes"] == len(csv.read_bytes())
    back = fk.load_run(tmp_path)
    assert back.samples == 2


# Found by the fuzz suite: an int `modes` was collected into range(modes) before any check
# (2**31 took 20 s and 16 GB, 2**62 would abort).
@pytest.mark.parametrize("modes", [2**31, 2**62])
def test_virtual_sensor_mode_count_is_checked_first(modes: int) -> None:
    with pytest.raises(fk.InvalidParameterError, match="modes"):
        fk.VirtualSensor(fk.LinkModel(*PLATEN, 12), modes=modes)


# Found by probes of the CLI and the C ABI (2026-12-25): the core now refuses these, and the
# bindings raise from the package's tree, naming what is wrong.
def test_a_deflection_of_the_link_length_is_unreachable() -> None:
    delta = fk.Delta.paper()
    q = np.array([0.1, -0.05, 0.2])
    delta.forward_flexible(q, np.array([0.0, 0.01, 0.0]))
    with pytest.raises(fk.UnreachableError, match="arm 1"):
        delta.forward_flexible(q, np.array([0.0, 0.4, 0.0]))


def test_a_free_free_rigid_mode_has_no_unique_gain() -> None:
    model = fk.LinkModel(0.4, 71e9, 2740.0, 0.015, 0.003, n_elements=4, bc="free-free")
    with pytest.raises(fk.InvalidParameterError, match="shares its natural frequency"):
        fk.VirtualSensor(model, modes=[0])
    fk.VirtualSensor(model, modes=[2])


# Found by a probe of the Python API (2026-12-25).
def test_a_broadcast_view_too_large_to_copy_raises_instead_of_aborting() -> None:
    x = np.broadcast_to(np.float64(0.01), (10**12,))
    model = fk.LinkModel(0.4, 71e9, 2740.0, 0.015, 0.003, 3)
    with pytest.raises(fk.InvalidParameterError, match="non-contiguous view"):
        fk.VirtualSensor(model).estimate_batch(x)
    # A broadcast view that fits is copied and used as its C-order values.
    y = np.broadcast_to(np.float64(0.01), (5,))
    got = fk.VirtualSensor(model).estimate_batch(y)["tip_deflection"]
    want = fk.VirtualSensor(model).estimate_batch(np.full(5, 0.01))["tip_deflection"]
    assert np.array_equal(got, want)


def test_a_link_whose_frequencies_would_underflow_is_refused_not_nan() -> None:
    with pytest.raises(fk.InvalidParameterError, match="stiffness-to-mass scale"):
        fk.LinkModel(0.4, 1e-300, 1e300, 0.015, 0.003, 3).frequencies_hz(2)


def test_a_mode_observer_never_returns_inf_or_nan() -> None:
    o = fk.ModeObserver(272.0, 0.014, 1000.0, 1.6e-15, 3.16e8)
    with pytest.raises(fk.InvalidParameterError, match="overflow"):
        o.run(np.array([0.0, 1e308, -1e308, 1e308]))


def test_imu_readings_refuse_a_start_beyond_3_rad() -> None:
    w = np.zeros((4, 3))
    with pytest.raises(fk.InvalidParameterError, match="initial"):
        fk.imu_readings(w, 1000.0, initial=[3.5, 0.0, 0.0])
    r = fk.imu_readings(w, 1000.0, initial=[2.9, 0.0, 0.0])
    assert abs(r["rotation"][0, 0] - 2.9) < 1e-12
