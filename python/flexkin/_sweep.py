"""``flexkin.sweep``: many simulations, each evaluated by a sensor, scaled out on Dask.

Each task simulates one config and evaluates one sensor on its record in Rust, with the GIL
released (``_native.sweep_point``: the evaluation layer ``crates/flexkin-eval``, the same metrics
as ``flexkin reproduce``'s studies, docs/design.md §5). Dask and pandas are the optional extra
``pip install "flexkin[distributed]"``; :func:`sweep_point` needs neither.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any, Literal, overload

from flexkin import _native
from flexkin._record import Record, record_from_columns
from flexkin._sim import _source

SENSORS = ("paper", "A1", "A'1", "B1", "B2", "C1")

ConfigLike = Mapping[str, Any] | str | os.PathLike[str]
SensorSpec = str | Mapping[str, Any]


def _sensor(spec: Any, where: str) -> tuple[str, int | None, bool]:
    """(sensor name, counts per revolution or None, real time) from ``"B2"`` or
    ``{"sensor": "B2", "counts_per_rev": 2**16, "real_time": True}``."""
    name: Any
    counts: Any
    real_time: Any = False
    keys = {"sensor", "counts_per_rev", "real_time"}
    if isinstance(spec, str):
        name, counts = spec, None
    elif isinstance(spec, Mapping):
        unknown = sorted(set(spec) - keys)
        if unknown:
            raise _native.InvalidParameterError(
                f"argument '{where}': unknown key(s) {unknown} (keys: {', '.join(sorted(keys))})"
            )
        name, counts = spec.get("sensor"), spec.get("counts_per_rev")
        real_time = spec.get("real_time", False)
    else:
        raise _native.DtypeError(
            f"argument '{where}' must be a sensor name or a mapping with 'sensor' (and "
            f"'counts_per_rev', 'real_time'), got {type(spec).__name__}"
        )
    if not isinstance(name, str) or name not in SENSORS:
        raise _native.InvalidParameterError(
            f"argument '{where}': unknown sensor {name!r} (sensors: {', '.join(SENSORS)})"
        )
    if not isinstance(real_time, bool):
        raise _native.DtypeError(
            f"argument '{where}': real_time must be a bool, got {type(real_time).__name__}"
        )
    if counts is not None:
        if isinstance(counts, bool) or not isinstance(counts, int):
            raise _native.DtypeError(
                f"argument '{where}': counts_per_rev must be an integer, got {type(counts).__name__}"
            )
        if counts < 2:
            raise _native.InvalidParameterError(
                f"argument '{where}': counts_per_rev must be at least 2, got {counts}"
            )
        if name == "paper":
            raise _native.InvalidParameterError(
                f"argument '{where}': the paper's sensor takes the recorded tip slope; "
                "counts_per_rev is for the closed-loop sensors (A1, A'1, B1, B2, C1)"
            )
    elif real_time:
        raise _native.InvalidParameterError(
            f"argument '{where}': real_time needs counts_per_rev (exact readings have no delay)"
        )
    return name, counts, real_time


def _point(
    kind: str,
    text: str,
    sensor: str,
    counts: int | None,
    record: bool,
    keep_errors: bool = False,
    real_time: bool = False,
) -> tuple[dict[str, Any], Record | None]:
    """One task: the native call and its conversion (runs on a Dask worker). With
    ``keep_errors`` a typed failure becomes ``{"error": "<Class>: <message>"}``."""
    try:
        metrics, arrays = _native.sweep_point(kind, text, sensor, counts, record, real_time)
    except _native.FlexkinError as e:
        if not keep_errors:
            raise
        return {"error": f"{type(e).__name__}: {e}"}, None
    rec = record_from_columns(*arrays) if arrays is not None else None
    return dict(metrics), rec


def _row(
    name: str, counts: int | None, real_time: bool, metrics: Mapping[str, Any]
) -> dict[str, Any]:
    """A result row: the sensor, then the metrics (flags as bool, counts as int); a failed
    point's row holds its ``error`` and ``reference_valid = False``, its metrics left missing."""
    row: dict[str, Any] = {"sensor": name, "counts_per_rev": counts, "real_time": real_time}
    if "error" in metrics:
        row["reference_valid"] = False
        row["error"] = metrics["error"]
        return row
    row.update(metrics)
    row["reference_valid"] = bool(metrics["reference_valid"])
    held = metrics.get("held_samples")
    if held is not None and not math.isnan(held):
        row["held_samples"] = int(held)
    return row


@overload
def sweep_point(
    config: ConfigLike, evaluate: SensorSpec = ..., *, record: Literal[False] = ...
) -> dict[str, Any]: ...
@overload
def sweep_point(
    config: ConfigLike, evaluate: SensorSpec = ..., *, record: Literal[True]
) -> tuple[dict[str, Any], Record]: ...
def sweep_point(
    config: ConfigLike, evaluate: SensorSpec = "paper", *, record: bool = False
) -> dict[str, Any] | tuple[dict[str, Any], Record]:
    """Simulates one config and evaluates one sensor on its record, in this process (one point of
    :func:`sweep`, the same numbers).

    Args:
        config: a Delta config as :func:`flexkin.simulate` takes it (dict, TOML/JSON path, preset).
        evaluate: ``"paper"`` (the paper's sensor on the recorded tip slope) or a closed-loop
            sensor ``"A1"``, ``"A'1"`` (elbow encoders), ``"B1"``, ``"B2"``, ``"C1"`` on exact joint angles; or a mapping
            ``{"sensor": "B2", "counts_per_rev": 2**16}`` to read every joint through an encoder
            of that resolution (centred 7-sample Savitzky–Golay rates, compared with the truth at
            the fit's time stamp), with ``"real_time": True`` the undelayed endpoint fit compared
            with the truth now (what a controller has: the sensor guide's rows).
        record: also return the simulation's :class:`Record`.

    Returns:
        ``{"sensor", "counts_per_rev", "real_time", metric: value, ...}`` (see :func:`sweep` for the metrics),
        and the record if asked.
    """
    name, counts, real_time = _sensor(evaluate, "evaluate")
    kind, text = _source(config, {})
    metrics, rec = _point(kind, text, name, counts, record, real_time=real_time)
    row = _row(name, counts, real_time, metrics)
    if record:
        assert rec is not None
        return row, rec
    return row


def sweep(
    configs: Sequence[ConfigLike],
    evaluate: SensorSpec | Sequence[SensorSpec] = "paper",
    *,
    client: Any = None,
    labels: Sequence[Mapping[str, Any]] | None = None,
    records: bool = False,
    progress: bool = True,
    on_error: str = "raise",
) -> Any:
    """Simulates every config and evaluates a sensor on each, as Dask tasks.

    Args:
        configs: Delta configs as :func:`flexkin.simulate` takes them; all are parsed and validated
            here before any task starts (errors name ``configs[i]``).
        evaluate: one sensor spec for every config, or a sequence of one per config (see
            :func:`sweep_point`).
        client: a ``dask.distributed.Client`` of any cluster; ``None`` starts a ``LocalCluster``
            of one single-threaded worker process per core for this call and closes it after.
        labels: one mapping per config whose items become the row's first columns (the grid's
            parameters, say).
        records: also return the records, in the order of ``configs``.
        progress: Dask's text progress bar while the tasks run.
        on_error: ``"raise"`` (a failed point raises its typed error, nothing is returned) or
            ``"record"`` (a failed point — say a thin link whose platform the reference cannot
            carry through a singular pose — becomes a row with ``reference_valid = False``, its
            metrics missing (NaN) and the error in an ``error`` column; its record is ``None``).

    Returns:
        A pandas DataFrame, one row per config in order: the labels, ``sensor``,
        ``counts_per_rev`` (``None`` for exact angles), ``real_time``, then the worst link's relative errors
        ``tip_deflection_rel``, ``tip_deflection_rate_rel``, ``tip_deflection_acc_rel``
        (max |error| / max |truth|, docs/design.md §5) and their ``*_max_abs_error`` (m, m/s, m/s²),
        ``tip_deflection_max_abs_truth`` (m), the TCP's ``tcp_{x,y,z}_rel``, ``tcp_rel`` (the
        worst axis) and ``tcp_{x,y,z}_max_abs_error`` (m), ``max_platform_rotation_rad`` and
        ``reference_valid`` (false when the reference's platform turned over: the point is not a
        measurement of the sensor), and for the closed-loop sensors ``held_samples`` (cycles whose
        estimate was held, not solved). With ``records=True``, ``(frame, [Record, ...])``.

    With ``on_error="raise"`` a task that fails (a simulation the reference cannot finish, a
    sensor that cannot solve) raises its typed error here; nothing is returned half-filled.
    """
    try:
        import importlib

        import pandas as pd

        # dask.distributed has no type annotations: used through Any.
        dd: Any = importlib.import_module("dask.distributed")
    except ImportError as e:
        raise ImportError(
            f"flexkin.sweep needs dask.distributed and pandas: pip install \"flexkin[distributed]\" ({e})"
        ) from None
    if isinstance(configs, (str, bytes, Mapping)) or not isinstance(configs, Sequence):
        raise _native.DtypeError(
            f"argument 'configs' must be a sequence of configs, got {type(configs).__name__}"
        )
    if on_error not in ("raise", "record"):
        raise _native.InvalidParameterError(
            f"argument 'on_error' must be 'raise' or 'record', got {on_error!r}"
        )
    n = len(configs)
    if n == 0:
        raise _native.InvalidParameterError("argument 'configs': no configs to sweep")
    if isinstance(evaluate, (str, Mapping)):
        specs = [_sensor(evaluate, "evaluate")] * n
    elif isinstance(evaluate, Sequence):
        if len(evaluate) != n:
            raise _native.ShapeError(
                f"argument 'evaluate': {len(evaluate)} sensor specs for {n} configs"
            )
        specs = [_sensor(s, f"evaluate[{i}]") for i, s in enumerate(evaluate)]
    else:
        raise _native.DtypeError(
            f"argument 'evaluate' must be a sensor spec or a sequence of them, got {type(evaluate).__name__}"
        )
    if labels is not None:
        if len(labels) != n:
            raise _native.ShapeError(f"argument 'labels': {len(labels)} labels for {n} configs")
        for i, lab in enumerate(labels):
            if not isinstance(lab, Mapping):
                raise _native.DtypeError(
                    f"argument 'labels[{i}]' must be a mapping, got {type(lab).__name__}"
                )
    sources = []
    for i, c in enumerate(configs):
        try:
            kind, text = _source(c, {})
            _native.sim_validate(kind, text)
        except _native.FlexkinError as e:
            raise type(e)(f"argument 'configs[{i}]': {e}") from None
        sources.append((kind, text))

    own = client is None
    if own:
        cluster = dd.LocalCluster(
            n_workers=max(1, os.cpu_count() or 1),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
        client = dd.Client(cluster)
    elif not isinstance(client, dd.Client):
        raise _native.DtypeError(
            f"argument 'client' must be a dask.distributed.Client or None, got {type(client).__name__}"
        )
    try:
        futures = [
            client.submit(
                _point, kind, text, name, counts, records, on_error == "record", rt, pure=False
            )
            for (kind, text), (name, counts, rt) in zip(sources, specs)
        ]
        if progress:
            dd.progress(futures, notebook=False)
        results = client.gather(futures)
    finally:
        if own:
            client.close()
            cluster.close()

    rows = []
    for i, ((metrics, _), (name, counts, rt)) in enumerate(zip(results, specs)):
        row: dict[str, Any] = dict(labels[i]) if labels is not None else {}
        row.update(_row(name, counts, rt, metrics))
        if on_error == "record":
            row.setdefault("error", None)
        rows.append(row)
    frame = pd.DataFrame(rows)
    if records:
        return frame, [rec for _, rec in results]
    return frame
