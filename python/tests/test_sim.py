"""flexkin.simulate and the run files: configs in and out, errors naming the field, the record's
layout, determinism, progress and cancellation, and the CLI-format round trip. The simulator's
physics is validated in crates/flexkin-sim; here the Delta run is cross-checked against the core
kinematics (the rigid DKP of the recorded motor angles must match the simulated TCP to within
the flexible effect)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import flexkin


@pytest.fixture(scope="module")
def delta_run() -> flexkin.Record:
    return flexkin.simulate("paper", progress=False, duration=0.15)


def test_presets_and_validation() -> None:
    paper = flexkin.preset("paper")
    assert paper["scenario"] == "delta" and paper["duration"] == 5.0
    assert flexkin.preset("hub")["scenario"] == "hub"
    full = flexkin.validate_config({"scenario": "hub", "duration": 0.1})
    assert full["link"]["youngs_modulus"] == 71e9 and full["duration"] == 0.1
    with pytest.raises(flexkin.InvalidParameterError, match="unknown preset 'moon'|neither a preset"):
        flexkin.simulate("moon")


@pytest.mark.parametrize(
    "cfg, field",
    [
        ({"scenario": "hub", "link": {"youngs_modulus": -1.0}}, "link.youngs_modulus"),
        ({"scenario": "hub", "segments": 0}, "segments"),
        ({"scenario": "hub", "dt": 0.0}, "dt"),
        ({"scenario": "hub", "wobble": 1}, "wobble"),
        ({"scenario": "delta", "link": {"platens": 3}}, "link.platens"),
    ],
)
def test_bad_configs_name_the_field(cfg: dict[str, object], field: str) -> None:
    with pytest.raises(flexkin.InvalidParameterError, match=field.replace(".", r"\.")):
        flexkin.simulate(cfg, progress=False)


def test_unreachable_initial_pose() -> None:
    cfg = flexkin.preset("paper")
    cfg["link"]["length"] = 0.05
    with pytest.raises(flexkin.UnreachableError):
        flexkin.simulate(cfg, progress=False, duration=0.01)


def test_hub_record_layout_and_determinism() -> None:
    a = flexkin.simulate("hub", progress=False, duration=0.05, segments=6)
    assert a.metadata["scenario"] == "hub" and a.links == 0
    t = a["t"]
    assert t.dtype == np.float64 and t.shape == (51,)
    np.testing.assert_allclose(np.diff(t), 1e-3, rtol=1e-9)
    for key in ("tip_deflection", "tip_deflection_rate", "tip_deflection_acc", "tip_slope", "tip_slope_rate", "tip_slope_acc"):
        assert a[key].shape == (51,), key
    assert a.units["tip_slope_rate"] == "rad/s"
    assert a.metadata["config"]["segments"] == 6
    b = flexkin.simulate("hub", progress=False, duration=0.05, segments=6)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def test_progress_callback_and_cancel() -> None:
    calls: list[tuple[float, float]] = []

    def record_progress(t: float, duration: float) -> bool:
        calls.append((t, duration))
        return True

    flexkin.simulate("hub", progress=record_progress, duration=0.05, segments=4)
    assert len(calls) > 10
    assert all(d == 0.05 for _, d in calls)
    assert [t for t, _ in calls] == sorted(t for t, _ in calls)

    with pytest.raises(flexkin.SimulationError, match="cancelled"):
        flexkin.simulate("hub", progress=lambda t, d: t < 0.01, duration=0.05, segments=4)

    def boom(t: float, d: float) -> bool:
        raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        flexkin.simulate("hub", progress=boom, duration=0.05, segments=4)


def test_delta_run_matches_core_kinematics(delta_run: flexkin.Record) -> None:
    r = delta_run
    n = r.samples
    assert r.links == 3
    for key in ("tip_slope", "tip_deflection", "motor_angle", "tip_encoder"):
        assert r[key].shape == (n, 3), key
    assert r["tcp"].shape == (n, 3)
    # Prescribed motor angles: the eq. 40 reading.
    f = np.array([3.0, 2.25, 3.6])
    np.testing.assert_allclose(r["motor_angle"], 0.5 * np.sin(2 * np.pi * np.outer(r["t"], f)), atol=1e-9)
    g = r.metadata["config"]["geometry"]
    delta = flexkin.Delta(g["base_radius"], g["upper_arm_length"], r.metadata["config"]["link"]["length"], g["platform_radius"])
    rigid = delta.forward(r["motor_angle"])
    err = np.max(np.abs(rigid - r["tcp"]))
    # Within the flexible effect (deflections of a few mm, docs/design.md §3, §6), not more.
    assert err < 2e-3, err


def test_save_and_load_round_trip(delta_run: flexkin.Record, tmp_path: Path) -> None:
    csv, js = delta_run.save(tmp_path / "run")
    assert csv.name == "simulation.csv" and js.name == "simulation.json"
    back = flexkin.load_run(tmp_path / "run")
    assert back.columns == delta_run.columns
    for key in delta_run:
        np.testing.assert_array_equal(back[key], delta_run[key])
    assert back.metadata == json.loads(json.dumps(delta_run.metadata))
    assert back.units == delta_run.units


def test_analysis_on_a_short_simulation(delta_run: flexkin.Record, tmp_path: Path) -> None:
    delta_run.save(tmp_path / "run")
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, "-m", "flexkin.analysis", str(tmp_path / "run"), str(tmp_path / "figs")],
        capture_output=True, text=True, env=env, timeout=180,
    )
    assert proc.returncode == 0, proc.stderr
    for name in ("fig08_tcp_trajectory.png", "fig10_tip_deflection.png", "fig11_rate_acc_errors.png", "fig12_tcp_estimate.png", "fig13_tcp_error.png"):
        assert (tmp_path / "figs" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    summary = json.loads((tmp_path / "figs" / "analysis.json").read_text())
    m = summary["metrics"]["tip_deflection"]
    est = summary["model"]["tip_gain_m_per_rad"] * delta_run["tip_slope"]
    np.testing.assert_allclose(m["max_abs_error"], np.max(np.abs(est - delta_run["tip_deflection"]), axis=0), rtol=1e-12)
