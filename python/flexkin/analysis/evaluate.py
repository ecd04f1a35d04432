"""Feeding a simulation record to the virtual sensor and the flexible kinematics, and the error
metrics of docs/design.md §5 — the Python side of the paper's validation (paper §4).

The estimator's input is the recorded tip slope relative to the link's root tangent
(``tip_slope``, with its exact rate and acceleration), i.e. the quantity the clamped-free gains
are designed for (docs/design.md §4). The TCP estimate is the flexible direct kinematics (eq. 42)
from the recorded motor angles and the estimated tip deflections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from flexkin import Delta, LinkModel, VirtualSensor
from flexkin._record import Record

FloatArray = npt.NDArray[np.float64]


def series_error(estimate: npt.ArrayLike, reference: npt.ArrayLike) -> dict[str, list[float]]:
    """Per column (link): ``max_abs_error`` = max|x̂ − x|, ``max_abs_truth`` = max|x| and
    ``relative_error`` = their ratio (docs/design.md §5, tip quantities). Inputs (samples,) or
    (samples, k)."""
    est = np.asarray(estimate, dtype=np.float64)
    ref = np.asarray(reference, dtype=np.float64)
    if est.shape != ref.shape:
        raise ValueError(f"estimate shape {est.shape} differs from reference {ref.shape}")
    if ref.ndim == 1:
        est, ref = est[:, None], ref[:, None]
    err = np.max(np.abs(est - ref), axis=0)
    peak = np.max(np.abs(ref), axis=0)
    rel = [float(e / p) if p > 0 else math.nan for e, p in zip(err, peak)]
    return {
        "max_abs_error": [float(e) for e in err],
        "max_abs_truth": [float(p) for p in peak],
        "relative_error": rel,
    }


def tcp_error(estimate: npt.ArrayLike, reference: npt.ArrayLike) -> dict[str, list[float]]:
    """Per TCP axis: ``max_abs_error`` = max|p̂ − p|, ``range`` = max p − min p and
    ``relative_error`` = their ratio (docs/design.md §5). Inputs (samples, 3) in m."""
    est = np.asarray(estimate, dtype=np.float64)
    ref = np.asarray(reference, dtype=np.float64)
    if est.shape != ref.shape or ref.ndim != 2 or ref.shape[1] != 3:
        raise ValueError(f"TCP arrays must both be (samples, 3), got {est.shape}, {ref.shape}")
    err = np.max(np.abs(est - ref), axis=0)
    rng = np.max(ref, axis=0) - np.min(ref, axis=0)
    return {
        "max_abs_error": [float(e) for e in err],
        "range": [float(r) for r in rng],
        "relative_error": [float(e / r) if r > 0 else math.nan for e, r in zip(err, rng)],
    }


@dataclass
class Evaluation:
    """Reference and estimated series of one run. Per-link arrays are (samples, links) in m,
    m/s, m/s²; TCP arrays (samples, 3) in m, world frame (None for single-link runs)."""

    t: FloatArray
    tip_deflection: FloatArray
    tip_deflection_estimate: FloatArray
    tip_deflection_rate: FloatArray
    tip_deflection_rate_estimate: FloatArray
    tip_deflection_acc: FloatArray
    tip_deflection_acc_estimate: FloatArray
    tcp: FloatArray | None = None
    tcp_estimate: FloatArray | None = None
    tcp_rigid: FloatArray | None = None
    metrics: dict[str, Any] = field(default_factory=dict)


def link_model_from_metadata(
    metadata: dict[str, Any], n_elements: int = 3, bc: str = "clamped-free", tip_mass: float = 0.0
) -> LinkModel:
    """The FEM model of the run's link (paper's choice by default: 3 elements, clamped-free),
    from the ``config.link`` settings in the record's metadata (one platen; the platen count
    scales EI and ρA together, which changes neither frequencies nor gains)."""
    link = metadata["config"]["link"]
    return LinkModel(
        length=float(link["length"]),
        youngs_modulus=float(link["youngs_modulus"]),
        density=float(link["density"]),
        width=float(link["width"]),
        thickness=float(link["thickness"]),
        n_elements=n_elements,
        bc=bc,
        tip_mass=tip_mass,
    )


def delta_from_metadata(metadata: dict[str, Any]) -> Delta:
    """The rigid Delta geometry of a Delta run from ``config.geometry`` and ``config.link``."""
    cfg = metadata["config"]
    g = cfg["geometry"]
    return Delta(
        base_radius=float(g["base_radius"]),
        upper_arm=float(g["upper_arm_length"]),
        lower_arm=float(cfg["link"]["length"]),
        platform_radius=float(g["platform_radius"]),
    )


def evaluate(record: Record, sensor: VirtualSensor, delta: Delta | None = None) -> Evaluation:
    """Runs the virtual sensor on the record's tip slopes (and, for a Delta run with ``delta``,
    the flexible DKP on the motor angles) and computes every metric of docs/design.md §5."""
    t = record["t"]
    est = sensor.estimate_batch(
        record["tip_slope"], record["tip_slope_rate"], record["tip_slope_acc"]
    )

    def two_d(a: FloatArray) -> FloatArray:
        return a[:, None] if a.ndim == 1 else a

    ev = Evaluation(
        t=t,
        tip_deflection=two_d(record["tip_deflection"]),
        tip_deflection_estimate=two_d(est["tip_deflection"]),
        tip_deflection_rate=two_d(record["tip_deflection_rate"]),
        tip_deflection_rate_estimate=two_d(est["tip_deflection_rate"]),
        tip_deflection_acc=two_d(record["tip_deflection_acc"]),
        tip_deflection_acc_estimate=two_d(est["tip_deflection_acc"]),
    )
    ev.metrics = {
        "tip_deflection": series_error(ev.tip_deflection_estimate, ev.tip_deflection),
        "tip_deflection_rate": series_error(ev.tip_deflection_rate_estimate, ev.tip_deflection_rate),
        "tip_deflection_acc": series_error(ev.tip_deflection_acc_estimate, ev.tip_deflection_acc),
    }
    if delta is not None and "motor_angle" in record and "tcp" in record:
        q = record["motor_angle"]
        ev.tcp = record["tcp"]
        ev.tcp_estimate = delta.forward_flexible(q, ev.tip_deflection_estimate)
        ev.tcp_rigid = delta.forward(q)
        ev.metrics["tcp"] = tcp_error(ev.tcp_estimate, ev.tcp)
        ev.metrics["tcp_rigid"] = tcp_error(ev.tcp_rigid, ev.tcp)
    return ev
