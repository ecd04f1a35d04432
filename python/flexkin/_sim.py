"""``flexkin.simulate``: the reference simulator (crates/flexkin-sim, rapier multibodies) from
Python. The config is the simulator's own (the same keys as the CLI's TOML files; unknown keys
are rejected with a message naming them), given as a dict, a path to a TOML/JSON file, or a
preset name."""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from flexkin import _native
from flexkin._record import Record, record_from_columns

PRESETS = ("paper", "delta", "hub", "cantilever")

ProgressCallback = Callable[[float, float], object]


def preset(name: str) -> dict[str, Any]:
    """The full config of a preset as a dict (every default filled in): ``"paper"`` (the Delta
    under the eq. 40 reading of docs/design.md §2, 0–5 s; ``"delta"`` is the same), ``"hub"``,
    ``"cantilever"``. Edit it and pass it to :func:`simulate`."""
    result: dict[str, Any] = json.loads(_native.sim_preset_json(name))
    return result


def _set_dotted(cfg: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    node = cfg
    for p in parts[:-1]:
        child = node.get(p)
        if not isinstance(child, dict):
            child = {}
            node[p] = child
        node = child
    node[parts[-1]] = value


_TYPE_NAMES = {bool: "a bool", int: "an integer", float: "a number", str: "a string"}


def _check_value(path: str, value: Any, ref: Any) -> None:
    """Checks `value` (at dotted `path`) against the preset's value `ref` of the same key: the
    JSON text handed to the native parser cannot hold NaN or infinity, and its type errors do not
    name the key, so both are refused here with the key named."""
    if isinstance(value, float) and not math.isfinite(value):
        raise _native.InvalidParameterError(
            f"invalid config field `{path}`: must be finite (got {value})"
        )
    if ref is None:
        if isinstance(value, Mapping):
            for k, v in value.items():
                _check_value(f"{path}.{k}" if path else str(k), v, None)
        elif isinstance(value, (list, tuple)):
            for i, v in enumerate(value):
                _check_value(f"{path}[{i}]", v, None)
        return
    if isinstance(ref, bool):
        ok = isinstance(value, bool)
    elif isinstance(ref, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
        if ok and ref >= 0 and value < 0:
            raise _native.InvalidParameterError(
                f"invalid config field `{path}`: must be a non-negative integer (got {value})"
            )
    elif isinstance(ref, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif isinstance(ref, str):
        ok = isinstance(value, str)
    elif isinstance(ref, Mapping):
        ok = isinstance(value, Mapping)
        if ok:
            for k, v in value.items():
                _check_value(f"{path}.{k}" if path else str(k), v, ref.get(k))
    elif isinstance(ref, list):
        ok = isinstance(value, (list, tuple))
        if ok:
            for i, v in enumerate(value):
                _check_value(f"{path}[{i}]", v, ref[min(i, len(ref) - 1)] if ref else None)
    else:
        ok = True
    if not ok:
        want = _TYPE_NAMES.get(type(ref), "a table" if isinstance(ref, Mapping) else "a list")
        raise _native.InvalidParameterError(
            f"invalid config field `{path}`: must be {want}, got {type(value).__name__} {value!r}"
        )


def _check_config(cfg: Any) -> None:
    """Names the field of a non-finite or wrongly typed value (see :func:`_check_value`)."""
    ref: Any = None
    scenario = cfg.get("scenario") if isinstance(cfg, Mapping) else None
    if isinstance(scenario, str) and scenario in PRESETS:
        ref = preset(scenario)
    _check_value("", cfg, ref)


def _read_config_file(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise _native.InvalidParameterError(
            f"argument 'config': {path} is not UTF-8 text ({e})"
        ) from None
    except OSError as e:
        raise _native.InvalidParameterError(f"argument 'config': cannot read {path}: {e}") from None


def _source(config: Mapping[str, Any] | str | os.PathLike[str], overrides: Mapping[str, Any]) -> tuple[str, str]:
    """(format, text) for the native parser."""
    if isinstance(config, Mapping):
        _check_config(config)
        try:
            cfg = json.loads(json.dumps(dict(config)))
        except (TypeError, ValueError) as e:
            raise _native.InvalidParameterError(
                f"argument 'config': not representable as a config (JSON): {e}"
            ) from None
    elif isinstance(config, str) and config in PRESETS:
        cfg = preset(config)
    elif isinstance(config, (str, os.PathLike)):
        path = Path(config)
        if not path.is_file():
            raise _native.InvalidParameterError(
                f"argument 'config': {str(config)!r} is neither a preset ({', '.join(PRESETS)}) "
                "nor an existing TOML/JSON file"
            )
        text = _read_config_file(path)
        if not overrides:
            return ("json" if path.suffix == ".json" else "toml", text)
        try:
            if path.suffix == ".json":
                cfg = json.loads(text)
            else:
                if sys.version_info < (3, 11):
                    raise _native.InvalidParameterError(
                        "overrides on a TOML config need Python >= 3.11 (tomllib); pass a dict"
                    )
                import tomllib

                cfg = tomllib.loads(text)
        except ValueError as e:  # json.JSONDecodeError, tomllib.TOMLDecodeError
            if isinstance(e, _native.FlexkinError):
                raise
            raise _native.InvalidParameterError(
                f"cannot parse config: {path}: {e}"
            ) from None
        if not isinstance(cfg, dict):
            raise _native.InvalidParameterError(
                f"cannot parse config: {path}: the document is not a table/object"
            )
    else:
        raise _native.DtypeError(
            "argument 'config' must be a dict, a preset name or a path to a TOML/JSON file, got "
            f"{type(config).__name__}"
        )
    for key, value in overrides.items():
        _set_dotted(cfg, key, value)
    _check_config(cfg)
    try:
        return ("json", json.dumps(cfg))
    except (TypeError, ValueError) as e:
        raise _native.InvalidParameterError(
            f"config overrides not representable as a config (JSON): {e}"
        ) from None


def validate_config(config: Mapping[str, Any] | str | os.PathLike[str], **overrides: Any) -> dict[str, Any]:
    """Parses and validates a config without running it; returns it with every default filled
    in. Raises :class:`flexkin.InvalidParameterError` naming the offending field."""
    kind, text = _source(config, overrides)
    result: dict[str, Any] = json.loads(_native.sim_validate(kind, text))
    return result


class _Bar:
    """A plain-text progress bar on stderr."""

    def __init__(self) -> None:
        self.start = time.monotonic()
        self.last = -1

    def __call__(self, t: float, duration: float) -> bool:
        frac = min(1.0, t / duration) if duration > 0 else 1.0
        step = int(frac * 40)
        if step != self.last:
            self.last = step
            elapsed = time.monotonic() - self.start
            eta = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
            sys.stderr.write(
                f"\rsimulate [{'=' * step}{' ' * (40 - step)}] t = {t:.3f}/{duration:.3f} s, eta {eta:.0f} s"
            )
            if frac >= 1.0:
                sys.stderr.write("\n")
            sys.stderr.flush()
        return True


def simulate(
    config: Mapping[str, Any] | str | os.PathLike[str],
    progress: bool | ProgressCallback = True,
    **overrides: Any,
) -> Record:
    """Runs the reference simulator and returns its record.

    Args:
        config: a config dict (keys as in the simulator's TOML files, with ``scenario`` one of
            ``"delta"``, ``"hub"``, ``"cantilever"``), a path to a TOML or JSON config file, or a
            preset name (see :func:`preset`).
        progress: ``True`` for a text progress bar on stderr, ``False`` for none, or a callable
            ``progress(t, duration)`` called about 200 times and at least every 0.1 s (a ``False`` return cancels the run
            with :class:`flexkin.SimulationError`).
        **overrides: top-level or dotted keys replacing config values, e.g.
            ``simulate("paper", duration=0.2, segments=6)`` or ``**{"link.platens": 2}``.

    Returns:
        A :class:`flexkin.Record`: ``t`` (samples,) in s and every recorded series; per-link
        series of a Delta run grouped as (samples, 3); ``record.metadata`` holds every setting,
        derived quantities (damping, numerical ζ) and the wall time.

    Raises:
        InvalidParameterError: bad or unknown config keys (the message names the field).
        UnreachableError: the initial Delta pose cannot be assembled.
        SimulationError: the run diverged or was cancelled.

    The GIL is released while the simulator runs (it is re-taken only for the progress calls);
    Ctrl-C cancels the run and raises KeyboardInterrupt.
    """
    kind, text = _source(config, overrides)
    callback: ProgressCallback | None
    if progress is True:
        callback = _Bar()
    elif progress is False:
        callback = None
    elif callable(progress):
        callback = progress
    else:
        raise _native.DtypeError(
            f"argument 'progress' must be True, False or a callable, got {type(progress).__name__}"
        )
    names, data, meta = _native.sim_run(kind, text, callback)
    record = record_from_columns(names, data, meta)
    if isinstance(callback, _Bar):
        duration = float(record["t"][-1]) if record.samples else 0.0
        callback.last = -1
        callback(duration, duration)
    return record
