"""`flexkin.sweep` scales a design study out on Dask and changes no number: a 24-config grid
(link thickness × encoder resolution × sensing arrangement, short runs of the reduced-order
backend) on a LocalCluster of 2 single-threaded worker processes gives exactly the frame a serial
loop of `flexkin.sweep_point` gives in this process. Bad grids are refused before any task starts,
naming the argument; a task's typed error comes back typed. The README's worked example runs as
written."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from collections.abc import Iterator
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import flexkin

pd = pytest.importorskip("pandas")
distributed = pytest.importorskip("dask.distributed")

ROOT = Path(__file__).resolve().parents[2]

THICKNESS = (0.0025, 0.003, 0.004)
COUNTS = (None, 2**12, 2**16, 2**20)
SENSORS = ("A1", "B2")


def short(thickness: float) -> dict[str, Any]:
    cfg = flexkin.preset("paper")
    cfg["link"]["thickness"] = thickness
    cfg["backend"] = "reduced"
    cfg["duration"] = 0.3
    return cfg


def grid() -> tuple[list[dict[str, Any]], list[Any], list[dict[str, Any]]]:
    configs, specs, labels = [], [], []
    for h, c, s in product(THICKNESS, COUNTS, SENSORS):
        configs.append(short(h))
        specs.append(s if c is None else {"sensor": s, "counts_per_rev": c})
        labels.append({"thickness": h})
    return configs, specs, labels


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def same(a: Any, b: Any) -> bool:
    """Equal, with NaN equal to NaN and None to None (bit-for-bit for floats)."""
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    return bool(a == b) if a is not None and b is not None else a is b


def test_a_24_config_grid_on_2_workers_is_the_serial_loop(client: Any) -> None:
    configs, specs, labels = grid()
    assert len(configs) == 24
    frame = flexkin.sweep(configs, specs, client=client, labels=labels, progress=False)
    assert list(frame.columns[:3]) == ["thickness", "sensor", "counts_per_rev"]
    assert len(frame) == 24
    for i, (cfg, spec) in enumerate(zip(configs, specs)):
        row = flexkin.sweep_point(cfg, spec)
        assert isinstance(row, dict)
        got = frame.iloc[i].to_dict()
        assert got["thickness"] == labels[i]["thickness"]
        for k, v in row.items():
            w = got[k]
            if k == "counts_per_rev":
                w = None if w is None or (isinstance(w, float) and math.isnan(w)) else int(w)
            assert same(w, v), (i, k, w, v)
    # The physics reads through: every run is a valid reference, every estimate finite, and
    # thicker links bend less (tip deflection falls roughly as 1/h² under the same motion).
    assert frame["reference_valid"].all()
    assert frame["tip_deflection_rel"].notna().all()
    exact = frame[frame["counts_per_rev"].isna() & (frame["sensor"] == "B2")]
    peak = list(exact["tip_deflection_max_abs_truth"])
    assert peak[0] > peak[1] > peak[2] > 0
    # B2 with exact angles is the closed-loop sensor's best case: well under the paper's 2 %.
    assert exact["tip_deflection_rel"].max() < 0.02


def test_records_come_back_in_order(client: Any) -> None:
    configs = [short(h) for h in THICKNESS]
    frame, records = flexkin.sweep(configs, "B2", client=client, records=True, progress=False)
    assert len(records) == 3
    for rec, h in zip(records, THICKNESS):
        assert isinstance(rec, flexkin.Record)
        assert rec.samples == 301
        assert rec.metadata["config"]["backend"] == "reduced"
        assert rec.metadata["config"]["link"]["thickness"] == h
    assert list(frame["sensor"]) == ["B2"] * 3
    one, rec0 = flexkin.sweep_point(configs[0], "B2", record=True)
    assert (rec0["t"] == records[0]["t"]).all()
    assert (rec0.column("l1_tip_deflection") == records[0].column("l1_tip_deflection")).all()


def test_real_time_rows_are_what_the_python_api_computes_from_the_record() -> None:
    # Two paths to one number: the evaluation layer (Rust) and the public API on the record
    # sweep_point returns — quantise every joint to 2^20 counts, the newest reading and the
    # endpoint 7-sample fit's rates (no delay), B2 — compared with the truth at the newest sample.
    spec = {"sensor": "B2", "counts_per_rev": 2**20, "real_time": True}
    row, rec = flexkin.sweep_point(short(0.003), spec, record=True)
    assert row["real_time"] is True
    q = 2 * np.pi / 2**20
    d = flexkin.Differentiator(q, 1000.0, window=7, order=4, lag=0)
    names = {"motor": "motor_angle", "platform": "platform_joint_y", "elbow": "elbow_q_na"}
    counts = {
        k: np.round(np.stack([rec.column(f"l{i}_{c}") for i in (1, 2, 3)], axis=1) / q).astype(np.int64)
        for k, c in names.items()
    }
    out = {k: d.differentiate(c) for k, c in counts.items()}
    idx = out["motor"]["index"]
    # The angles are the newest readings themselves (counts · q), the rates the fit's.
    angle = {k: counts[k][idx] * q for k in counts}
    run = flexkin.LoopSensor("B", 2).estimate_run(
        angle["motor"], angle["platform"], angle["elbow"],
        rates={"motor": out["motor"]["rate"], "platform": out["platform"]["rate"],
               "elbow": out["elbow"]["rate"]},
        accelerations={"motor": out["motor"]["acc"], "platform": out["platform"]["acc"],
                       "elbow": out["elbow"]["acc"]},
        on_failure="hold",
    )
    for suffix, est, metric in (
        ("", run["deflection"], "tip_deflection_rel"),
        ("_rate", run["deflection_rate"], "tip_deflection_rate_rel"),
        ("_acc", run["deflection_acc"], "tip_deflection_acc_rel"),
    ):
        worst = max(
            float(np.max(np.abs(est[:, i] - rec.column(f"l{i + 1}_tip_deflection{suffix}")[idx])))
            / float(np.max(np.abs(rec.column(f"l{i + 1}_tip_deflection{suffix}")[idx])))
            for i in range(3)
        )
        assert worst == pytest.approx(row[metric], rel=1e-9, abs=0), metric
    # The centred fit compared at its own time stamp is a different (smaller-rate-error) number.
    aligned = flexkin.sweep_point(short(0.003), {"sensor": "B2", "counts_per_rev": 2**20})
    assert aligned["real_time"] is False
    assert aligned["tip_deflection_acc_rel"] != row["tip_deflection_acc_rel"]


def test_the_paper_sensor_sweeps_too(client: Any) -> None:
    frame = flexkin.sweep([short(0.003)], "paper", client=client, progress=False)
    assert frame["sensor"][0] == "paper"
    assert "held_samples" not in frame.columns
    row = flexkin.sweep_point(short(0.003), "paper")
    assert isinstance(row, dict)
    for k, v in row.items():
        assert same(frame[k][0] if k != "counts_per_rev" else None, v), k
    assert 0 < frame["tip_deflection_rel"][0] < 1


@pytest.mark.parametrize(
    ("configs", "evaluate", "labels", "error", "match"),
    [
        ([], "B2", None, flexkin.InvalidParameterError, "argument 'configs': no configs"),
        ("paper", "B2", None, flexkin.DtypeError, "argument 'configs' must be a sequence"),
        (["paper", {"scenario": "delta", "duration": -1.0}], "B2", None,
         flexkin.InvalidParameterError, r"argument 'configs\[1\]'"),
        (["paper"], "B3", None, flexkin.InvalidParameterError, "argument 'evaluate': unknown sensor"),
        (["paper", "paper"], ["B2"], None, flexkin.ShapeError, "argument 'evaluate': 1 sensor specs"),
        (["paper"], [{"sensor": "B2", "counts": 5}], None, flexkin.InvalidParameterError,
         r"argument 'evaluate\[0\]': unknown key"),
        (["paper"], {"sensor": "B2", "counts_per_rev": 1}, None, flexkin.InvalidParameterError,
         "at least 2"),
        (["paper"], {"sensor": "paper", "counts_per_rev": 4096}, None,
         flexkin.InvalidParameterError, "closed-loop sensors"),
        (["paper"], {"sensor": "B2", "real_time": True}, None,
         flexkin.InvalidParameterError, "real_time needs counts_per_rev"),
        (["paper"], {"sensor": "B2", "counts_per_rev": 4096, "real_time": 1}, None,
         flexkin.DtypeError, "real_time must be a bool"),
        (["paper"], "B2", [{"h": 1}, {"h": 2}], flexkin.ShapeError, "argument 'labels'"),
        (["paper"], "B2", [3], flexkin.DtypeError, r"argument 'labels\[0\]'"),
    ],
)
def test_bad_grids_are_refused_before_any_task(
    configs: Any, evaluate: Any, labels: Any, error: type[Exception], match: str
) -> None:
    # client=object() would be refused only after validation: reaching it would raise DtypeError
    # naming 'client', so a pass proves the grid was checked first and no cluster started.
    with pytest.raises(error, match=match):
        flexkin.sweep(configs, evaluate, client=object(), labels=labels, progress=False)


def test_a_client_must_be_a_client() -> None:
    with pytest.raises(flexkin.DtypeError, match="argument 'client'"):
        flexkin.sweep([short(0.003)], "B2", client=object(), progress=False)


def test_a_failing_task_raises_its_typed_error(client: Any) -> None:
    # A hub config is valid for the simulator but has no Delta sensors: the worker's typed
    # error crosses the process boundary (pickled) and is raised here as itself.
    with pytest.raises(flexkin.InvalidParameterError, match="scenario must be 'delta'"):
        flexkin.sweep(["hub"], "B2", client=client, progress=False)


def test_a_point_the_reference_cannot_finish_is_a_row_on_request(client: Any) -> None:
    # A 2.5 mm platen under the paper's motion: the reduced model meets a singular pose (the
    # platform tilting over) before 1 s and stops with SimulationError.
    thin = short(0.0025)
    thin["duration"] = 1.0
    configs = [short(0.003), thin]
    with pytest.raises(flexkin.SimulationError, match="singular pose"):
        flexkin.sweep(configs, "B2", client=client, progress=False)
    frame, records = flexkin.sweep(
        configs, "B2", client=client, progress=False, on_error="record", records=True
    )
    assert pd.isna(frame["error"][0]) and frame["reference_valid"][0]
    assert frame["error"][1].startswith("SimulationError: simulate: the loop reached a singular")
    assert not frame["reference_valid"][1] and math.isnan(frame["tip_deflection_rel"][1])
    assert records[0] is not None and records[1] is None
    with pytest.raises(flexkin.InvalidParameterError, match="argument 'on_error'"):
        flexkin.sweep(configs, "B2", client=client, on_error="skip")


def readme_example() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- sweep-example -->\s*```python\n(.*?)```", text, re.S)
    assert m, "README.md has no ```python block after <!-- sweep-example -->"
    return m.group(1)


def test_the_readme_sweep_example_runs_as_written(tmp_path: Path) -> None:
    script = tmp_path / "sweep_example.py"
    script.write_text(readme_example(), encoding="utf-8")
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-4000:]
    png = tmp_path / "sweep.png"
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = tmp_path / "sweep.csv"
    frame = pd.read_csv(table)
    assert len(frame) == 27
    assert frame["tip_deflection_rel"].notna().all()
