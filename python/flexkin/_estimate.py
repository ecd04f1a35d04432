"""Estimates from a robot's encoder log: :func:`estimate_log`, the Python face of
``flexkin estimate`` (the same Rust reader and estimator, so the same numbers bit for bit)."""

from __future__ import annotations

import os

from flexkin import _native
from flexkin._record import Record, record_from_columns


def estimate_log(
    robot: str | os.PathLike[str],
    log: str | os.PathLike[str],
    *,
    units: str = "counts",
    max_joint_speed: float = 100.0,
    time_tolerance: float = 0.05,
) -> Record:
    """Runs an encoder log through the robot file's differentiators and closed-loop sensor.

    Args:
        robot: the robot file (``robot.toml``).
        log: the CSV log: a time column ``t`` (s) and one column per channel of the robot file,
            named by the channel's ``name`` (any order; other columns ignored), sampled at the
            robot's ``sample_rate``.
        units: ``"counts"`` (integer encoder counts) or ``"rad"`` (the model's joint angles).
        max_joint_speed: the count-jump bound, rad/s.
        time_tolerance: the largest deviation of a time step from the sample period, as a
            fraction of it.

    Returns:
        A :class:`flexkin.Record` with the columns of ``flexkin estimate``'s ``estimates.csv``:
        ``t``, ``status``, per link ``l{i}_tip_deflection{,_rate,_acc}_est`` (grouped (n, 3)),
        ``tcp_{x,y,z}_est``, ``platform_rotation_{x,y,z}_est``, ``platform_tilt_est``,
        ``iterations``, ``condition``.

    Raises:
        InvalidParameterError: a bad robot file or log (the message names file, line, column).
    """
    names, data, meta = _native.estimate_log_run(
        os.fspath(robot), os.fspath(log), units, max_joint_speed, time_tolerance
    )
    return record_from_columns(names, data, meta)
