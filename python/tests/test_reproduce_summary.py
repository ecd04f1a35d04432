"""`summary.json` of `flexkin reproduce` is recomputable from the time series it writes.

The docs/design.md §5 metrics are recomputed here with numpy, independently of the
Rust metric code, from `paper/simulation.csv` (the reference's truth) and `paper/estimates.csv`
(the virtual sensor's output), for a short-horizon run of the real command.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reproduce")
    # The binary `cargo test --workspace` already built (scripts/test-all.sh runs it first);
    # `cargo run -p flexkin-cli` would rebuild it with another feature set.
    built = ROOT / "target" / "debug" / "flexkin"
    exe = os.environ.get("FLEXKIN_BIN") or (str(built) if built.is_file() else None)
    command = [exe] if exe else ["cargo", "run", "-q", "-p", "flexkin-cli", "--"]
    subprocess.run(
        [
            *command, "reproduce",
            "--out", str(out), "--duration", "0.3", "--hub-duration", "0.2",
            "--sweep-duration", "0.2", "--sweep-amplitudes", "0.2", "--sweep-frequencies", "3",
            "--quiet", "--no-figures",
        ],
        cwd=ROOT,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return out


def read_csv(path: Path) -> dict[str, np.ndarray]:
    names = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, k] for k, n in enumerate(names)}


def test_link_metrics_recompute(run_dir: Path) -> None:
    summary = json.loads((run_dir / "summary.json").read_text())
    sim = read_csv(run_dir / "paper" / "simulation.csv")
    est = read_csv(run_dir / "paper" / "estimates.csv")
    assert np.array_equal(sim["t"], est["t"])
    for i, link in enumerate(summary["headline"]["links"], start=1):
        for q in ("tip_deflection", "tip_deflection_rate", "tip_deflection_acc"):
            truth = sim[f"l{i}_{q}"]
            e = est[f"l{i}_{q}_est"]
            max_err = np.max(np.abs(e - truth))
            max_truth = np.max(np.abs(truth))
            got = link[q]
            assert got["max_abs_error"] == pytest.approx(max_err, rel=1e-12, abs=0)
            assert got["max_abs_truth"] == pytest.approx(max_truth, rel=1e-12, abs=0)
            assert got["relative_error"] == pytest.approx(max_err / max_truth, rel=1e-12)


def test_tcp_metrics_recompute(run_dir: Path) -> None:
    summary = json.loads((run_dir / "summary.json").read_text())
    sim = read_csv(run_dir / "paper" / "simulation.csv")
    est = read_csv(run_dir / "paper" / "estimates.csv")
    for axis in ("x", "y", "z"):
        truth = sim[f"tcp_{axis}"]
        err = np.max(np.abs(est[f"tcp_{axis}_est"] - truth))
        rng = np.max(truth) - np.min(truth)
        got = summary["headline"]["tcp"][axis]
        assert got["max_abs_error"] == pytest.approx(err, rel=1e-12, abs=0)
        assert got["range"] == pytest.approx(rng, rel=1e-12)
        assert got["relative_error"] == pytest.approx(err / rng, rel=1e-12)


def test_estimates_are_the_constant_gain_times_the_slope(run_dir: Path) -> None:
    # Paper eq. 3–4: one gain maps slope, slope rate and slope acceleration.
    summary = json.loads((run_dir / "summary.json").read_text())
    g = summary["headline"]["gain"]
    sim = read_csv(run_dir / "paper" / "simulation.csv")
    est = read_csv(run_dir / "paper" / "estimates.csv")
    for i in (1, 2, 3):
        for q, s in (("tip_deflection", "tip_slope"), ("tip_deflection_rate", "tip_slope_rate"),
                     ("tip_deflection_acc", "tip_slope_acc")):
            np.testing.assert_allclose(est[f"l{i}_{q}_est"], g * sim[f"l{i}_{s}"], rtol=1e-15, atol=0)
