"""`flexkin.estimate_log` is `flexkin estimate`: the same log (the paper robot's joint angles
from a short simulation, quantised here to 2^20-count encoders) gives bit-identical estimates
through Python and through the command's `estimates.csv`; bad logs raise with the command's
message."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import flexkin

ROOT = Path(__file__).resolve().parents[2]
ROBOT = ROOT / "examples" / "robot" / "paper.toml"
# paper.toml's channels and the simulator columns they read (zero offset, direction 1).
CHANNELS = {
    **{f"q_a{i}": f"l{i}_motor_angle" for i in (1, 2, 3)},
    **{f"phi{i}": f"l{i}_platform_joint_y" for i in (1, 2, 3)},
    **{f"q_na{i}": f"l{i}_elbow_q_na" for i in (1, 2, 3)},
}


def flexkin_command() -> list[str]:
    built = ROOT / "target" / "debug" / "flexkin"
    exe = os.environ.get("FLEXKIN_BIN") or (str(built) if built.is_file() else None)
    return [exe] if exe else ["cargo", "run", "-q", "-p", "flexkin-cli", "--"]


@pytest.fixture(scope="module")
def log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    rec = flexkin.simulate("paper", progress=False, duration=0.2)
    return write_log(rec, tmp_path_factory.mktemp("estimate") / "log.csv")


def write_log(rec: flexkin.Record, path: Path) -> Path:
    """The record's joint angles as 2^20-count encoder readings, one CSV column per channel."""
    q = 2 * np.pi / 2**20
    lines = [",".join(["t", *CHANNELS])]
    counts = {c: np.round(rec.column(s) / q).astype(np.int64) for c, s in CHANNELS.items()}
    t = rec["t"]
    for k in range(len(t)):
        lines.append(",".join([repr(float(t[k]))] + [str(counts[c][k]) for c in CHANNELS]))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_estimate_log_is_the_command_bit_for_bit(log: Path, tmp_path: Path) -> None:
    subprocess.run(
        [*flexkin_command(), "estimate", "--robot", str(ROBOT), "--log", str(log),
         "--out", str(tmp_path), "--quiet"],
        cwd=ROOT,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    cli = flexkin.load_run(tmp_path, "estimates")
    py = flexkin.estimate_log(ROBOT, log)
    assert py.samples == cli.samples == 201 - 6
    header = (tmp_path / "estimates.csv").read_text().splitlines()[0].split(",")
    assert len(header) == 20
    for name in header:
        np.testing.assert_array_equal(py.column(name), cli.column(name), err_msg=name)
    assert np.max(np.abs(py.column("l1_tip_deflection_est"))) > 1e-3
    assert py.metadata["status_counts"] == cli.metadata["status_counts"]


def test_bad_log_raises_the_command_message(log: Path, tmp_path: Path) -> None:
    lines = log.read_text().splitlines()
    del lines[50]
    bad = tmp_path / "gap.csv"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(flexkin.InvalidParameterError, match=r"gap.csv:51: column \"t\": time step"):
        flexkin.estimate_log(ROBOT, bad)
    with pytest.raises(flexkin.InvalidParameterError, match="argument 'units'"):
        flexkin.estimate_log(ROBOT, log, units="degrees")


def test_a_two_platen_robot_is_the_command_bit_for_bit(tmp_path: Path) -> None:
    """The user's robot (other dimensions, 2-platen links): simulated from its robot file by the
    command, its encoders' log estimated by the command and by Python, column for column."""
    robot = ROOT / "examples" / "robot" / "two_platen.toml"
    sim = tmp_path / "sim"
    subprocess.run(
        [*flexkin_command(), "simulate", "--robot", str(robot), "--paper", "--duration", "0.2",
         "--out", str(sim), "--quiet"],
        cwd=ROOT,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    rec = flexkin.load_run(sim)
    log = write_log(rec, tmp_path / "log.csv")
    t = rec["t"]
    out = tmp_path / "est"
    subprocess.run(
        [*flexkin_command(), "estimate", "--robot", str(robot), "--log", str(log),
         "--out", str(out), "--quiet"],
        cwd=ROOT,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    cli = flexkin.load_run(out, "estimates")
    py = flexkin.estimate_log(robot, log)
    assert py.samples == cli.samples == len(t) - 6
    for name in (out / "estimates.csv").read_text().splitlines()[0].split(","):
        np.testing.assert_array_equal(py.column(name), cli.column(name), err_msg=name)
    assert np.max(np.abs(py.column("l1_tip_deflection_est"))) > 1e-4
