"""``python -m flexkin.analysis RUN_DIR OUT_DIR``: the paper's figures from a simulation run.

Loads ``RUN_DIR/<stem>.csv`` + ``.json`` (written by ``flexkin simulate``), builds the virtual
sensor from the run's link (default: the paper's 3-element clamped-free model), estimates the tip
deflections from the recorded tip slopes, computes the flexible DKP of a Delta run, and writes
``fig08_tcp_trajectory.png``, ``fig10_tip_deflection.png``, ``fig11_rate_acc_errors.png``,
``fig12_tcp_estimate.png``, ``fig13_tcp_error.png`` (TCP figures for Delta runs only) and
``analysis.json`` (the metrics of docs/design.md §5 and the settings used) into OUT_DIR.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from flexkin import FlexkinError, VirtualSensor
from flexkin._record import load_run
from flexkin.analysis.evaluate import (
    Evaluation,
    delta_from_metadata,
    evaluate,
    link_model_from_metadata,
)
from flexkin.analysis.figures import (
    plot_rate_acc_errors,
    plot_tcp_error,
    plot_tcp_estimate,
    plot_tcp_trajectory,
    plot_tip_deflection,
)


def write_figures(ev: Evaluation, out_dir: Path) -> list[Path]:
    """Writes every figure the evaluation supports into ``out_dir``; returns the paths."""
    paths = []
    if ev.tcp is not None and ev.tcp_estimate is not None:
        paths.append(
            plot_tcp_trajectory(ev.t, ev.tcp, out_dir / "fig08_tcp_trajectory.png", ev.tcp_estimate)
        )
    paths.append(
        plot_tip_deflection(
            ev.t, ev.tip_deflection, ev.tip_deflection_estimate, out_dir / "fig10_tip_deflection.png"
        )
    )
    paths.append(
        plot_rate_acc_errors(
            ev.t,
            ev.tip_deflection_rate,
            ev.tip_deflection_rate_estimate,
            ev.tip_deflection_acc,
            ev.tip_deflection_acc_estimate,
            out_dir / "fig11_rate_acc_errors.png",
        )
    )
    if ev.tcp is not None and ev.tcp_estimate is not None:
        paths.append(plot_tcp_estimate(ev.t, ev.tcp, ev.tcp_estimate, out_dir / "fig12_tcp_estimate.png"))
        paths.append(plot_tcp_error(ev.t, ev.tcp, ev.tcp_estimate, out_dir / "fig13_tcp_error.png"))
    return paths


def _write_json_atomic(path: Path, obj: Any) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        json.dump(obj, f, indent=2, allow_nan=True)
        f.write("\n")
    os.replace(tmp, path)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    ap = argparse.ArgumentParser(
        prog="python -m flexkin.analysis",
        description="The paper's figures (Fig. 8, 10-13) and error metrics from a simulation run.",
    )
    ap.add_argument("run_dir", type=Path, help="directory written by 'flexkin simulate --out'")
    ap.add_argument("out_dir", type=Path, help="where to write the figures (created)")
    ap.add_argument("--stem", default=None, help="file stem of the run (default: simulation)")
    ap.add_argument("--elements", type=int, default=3, help="FEM elements of the estimator's model")
    ap.add_argument("--bc", default="clamped-free", help="boundary conditions of the model")
    ap.add_argument("--tip-mass", type=float, default=0.0, help="lumped tip mass of the model, kg")
    args = ap.parse_args(argv)
    try:
        record = load_run(args.run_dir, args.stem)
        model = link_model_from_metadata(record.metadata, args.elements, args.bc, args.tip_mass)
        sensor = VirtualSensor(model)
        delta = delta_from_metadata(record.metadata) if record.metadata.get("scenario") == "delta" else None
        ev = evaluate(record, sensor, delta)
        args.out_dir.mkdir(parents=True, exist_ok=True)
        paths = write_figures(ev, args.out_dir)
        _write_json_atomic(
            args.out_dir / "analysis.json",
            {
                "run_dir": str(args.run_dir),
                "model": {
                    "n_elements": args.elements,
                    "bc": args.bc,
                    "tip_mass_kg": args.tip_mass,
                    "frequencies_hz": [float(f) for f in model.frequencies_hz(2)],
                    "tip_gain_m_per_rad": float(sensor.gains[-2, 0]),
                },
                "metrics": ev.metrics,
                "figures": [p.name for p in paths],
            },
        )
    except (FlexkinError, OSError, KeyError, ValueError) as e:
        print(f"flexkin.analysis: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    for p in paths:
        print(f"wrote {p}")
    for name in ("tip_deflection", "tip_deflection_rate", "tip_deflection_acc"):
        m = ev.metrics[name]
        cells = ", ".join(
            f"{e:.3g} ({100 * r:.2f}%)" for e, r in zip(m["max_abs_error"], m["relative_error"])
        )
        print(f"{name:>22}: max|err| per link {cells}")
    if "tcp" in ev.metrics:
        m = ev.metrics["tcp"]
        cells = ", ".join(
            f"{a} {e:.3g} m ({100 * r:.3g}%)" for a, e, r in zip("xyz", m["max_abs_error"], m["relative_error"])
        )
        print(f"{'tcp':>22}: {cells}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
