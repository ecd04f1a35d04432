"""The analysis scripts run headless and write the figures, on a run directory laid out as
``flexkin simulate`` writes it. The record here is synthetic but built from the core: a tip
slope history, the 20-element model's deflection for it as "truth" (so the 3-element estimate
is slightly wrong, as against a real reference), and the flexible DKP for the TCP."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import flexkin
from flexkin.analysis import (
    plot_rate_acc_errors,
    plot_tcp_error,
    plot_tcp_estimate,
    plot_tcp_trajectory,
    plot_tip_deflection,
)
from flexkin.analysis.evaluate import series_error, tcp_error

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
LINK = {"length": 0.4, "youngs_modulus": 71e9, "density": 2740.0, "width": 0.015, "thickness": 0.003, "platens": 1}
GEOMETRY = {"base_radius": 0.1, "upper_arm_length": 0.15, "platform_radius": 0.04}


def write_synthetic_run(directory: Path, duration: float = 0.5, rate: float = 1000.0) -> None:
    t = np.arange(int(duration * rate) + 1) / rate
    w = 2 * np.pi * np.array([3.0, 2.25, 3.6])
    q = 0.5 * np.sin(np.outer(t, w))
    w1 = 2 * np.pi * 15.4
    phase = np.array([0.0, 1.0, 2.0])
    th = 0.01 * np.sin(w1 * t[:, None] + phase)
    th_d = 0.01 * w1 * np.cos(w1 * t[:, None] + phase)
    th_dd = -0.01 * w1**2 * np.sin(w1 * t[:, None] + phase)
    fine = flexkin.VirtualSensor(flexkin.LinkModel(0.4, 71e9, 2740.0, 0.015, 0.003, n_elements=20))
    truth = fine.estimate_batch(th, th_d, th_dd, nodal=False)
    delta = flexkin.Delta(0.1, 0.15, 0.4, 0.04)
    p = delta.forward_flexible(q, truth["tip_deflection"])
    cols: dict[str, np.ndarray] = {"t": t}
    for k, a in enumerate("xyz"):
        cols[f"tcp_{a}"] = p[:, k]
    for i in range(3):
        cols[f"l{i + 1}_tip_deflection"] = truth["tip_deflection"][:, i]
        cols[f"l{i + 1}_tip_deflection_rate"] = truth["tip_deflection_rate"][:, i]
        cols[f"l{i + 1}_tip_deflection_acc"] = truth["tip_deflection_acc"][:, i]
        cols[f"l{i + 1}_tip_slope"] = th[:, i]
        cols[f"l{i + 1}_tip_slope_rate"] = th_d[:, i]
        cols[f"l{i + 1}_tip_slope_acc"] = th_dd[:, i]
        cols[f"l{i + 1}_motor_angle"] = q[:, i]
    names = list(cols)
    data = np.stack([cols[n] for n in names], axis=1)
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / "simulation.csv", "w") as f:
        f.write(",".join(names) + "\n")
        for row in data:
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    meta = {
        "scenario": "delta",
        "config": {"scenario": "delta", "link": LINK, "geometry": GEOMETRY},
        "columns": [{"name": n, "unit": "", "description": "synthetic"} for n in names],
    }
    (directory / "simulation.json").write_text(json.dumps(meta))


def test_load_run_groups_links(tmp_path: Path) -> None:
    write_synthetic_run(tmp_path / "run", duration=0.05)
    rec = flexkin.load_run(tmp_path / "run")
    assert rec.samples == 51 and rec.links == 3
    assert rec["tip_slope"].shape == (51, 3) and rec["t"].shape == (51,)
    assert rec["tcp"].shape == (51, 3)
    np.testing.assert_array_equal(rec["tcp"][:, 1], rec["tcp_y"])
    np.testing.assert_array_equal(rec.column("l2_motor_angle"), rec["motor_angle"][:, 1])
    assert rec.metadata["scenario"] == "delta" and "columns" not in rec.metadata
    with pytest.raises(KeyError, match="no series 'nope'"):
        rec["nope"]
    assert not rec["t"].flags.writeable


def test_cli_writes_figures_headless(tmp_path: Path) -> None:
    run, out = tmp_path / "run", tmp_path / "figs"
    write_synthetic_run(run)
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, "-m", "flexkin.analysis", str(run), str(out)],
        capture_output=True, text=True, env=env, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    names = ["fig08_tcp_trajectory.png", "fig10_tip_deflection.png", "fig11_rate_acc_errors.png", "fig12_tcp_estimate.png", "fig13_tcp_error.png"]
    for n in names:
        data = (out / n).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10_000, n
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    summary = json.loads((out / "analysis.json").read_text())
    assert summary["figures"] == names
    f = summary["model"]["frequencies_hz"]
    assert f[0] == pytest.approx(15.42, abs=0.01)
    # Recompute the headline metrics independently from the run's own columns.
    rec = flexkin.load_run(run)
    g3 = summary["model"]["tip_gain_m_per_rad"]
    est = g3 * rec["tip_slope"]
    ref = rec["tip_deflection"]
    rel = np.max(np.abs(est - ref), axis=0) / np.max(np.abs(ref), axis=0)
    np.testing.assert_allclose(summary["metrics"]["tip_deflection"]["relative_error"], rel, rtol=1e-12)
    # 3 vs 20 elements: the gains differ by ~1e-4 relative, and so does the estimate.
    assert np.all(rel < 1e-3) and np.all(rel > 0)
    tcp = summary["metrics"]["tcp"]
    assert tcp["range"][0] == pytest.approx(float(np.ptp(rec["tcp_x"])), rel=1e-12)
    assert "tcp" in proc.stdout and "wrote" in proc.stdout


def test_cli_reports_a_missing_run(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "flexkin.analysis", str(tmp_path / "missing"), str(tmp_path / "o")],
        capture_output=True, text=True, timeout=60,
    )
    assert proc.returncode == 1 and "flexkin.analysis" in proc.stderr


def test_figure_functions_validate_and_write(tmp_path: Path) -> None:
    t = np.linspace(0, 1, 200)
    ref = np.stack([np.sin(t), np.cos(t)], axis=1)
    est = ref + 1e-3
    p3 = np.stack([np.sin(t), np.cos(t), t], axis=1)
    paths = [
        plot_tip_deflection(t, ref, est, tmp_path / "a.png"),
        plot_rate_acc_errors(t, ref, est, ref, est, tmp_path / "b.png"),
        plot_tcp_trajectory(t, p3, tmp_path / "c.png"),
        plot_tcp_estimate(t, p3, p3 + 1e-4, tmp_path / "d.png"),
        plot_tcp_error(t, p3, p3 + 1e-4, tmp_path / "e" / "f.png"),
    ]
    for p in paths:
        assert p.read_bytes()[:8] == PNG_MAGIC
    with pytest.raises(ValueError, match="estimate shape"):
        plot_tip_deflection(t, ref, est[:, :1], tmp_path / "x.png")
    with pytest.raises(ValueError, match="tcp must have shape"):
        plot_tcp_trajectory(t, p3[:10], tmp_path / "y.png")
    assert not (tmp_path / "x.png").exists()


def test_metrics() -> None:
    ref = np.array([[0.0, 1.0], [2.0, -4.0]])
    est = np.array([[0.1, 1.0], [2.0, -3.0]])
    m = series_error(est, ref)
    assert m["max_abs_error"] == [0.1, 1.0] and m["max_abs_truth"] == [2.0, 4.0]
    assert m["relative_error"] == [0.05, 0.25]
    p = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 0.0]])
    e = tcp_error(p + [[0.1, 0, 0], [0, 0, 0.5]], p)
    assert e["range"] == [1.0, 2.0, 0.0]
    assert e["relative_error"][0] == pytest.approx(0.1) and math.isnan(e["relative_error"][2])
