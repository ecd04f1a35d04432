"""``flexkin.simulate``: the reference simulator (crates/flexkin-sim, rapier multibodies) from
Python. The config is the simulator's own (the same keys as the CLI's TOML files; unknown keys
are rejected with a message naming them), given as a dict, a path to a TOML/JSON file, or a
preset name."""

from __future__ import annotations

import json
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
    under the eq. 40 reading of DESIGN.md §2, 0–5 s; ``"delta"`` is the same), ``"hub"``,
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


def _source(config: Mapping[str, Any] | str | os.PathLike[str], overrides: Mapping[str, Any]) -> tuple[str, str]:
    """(format, text) for the native parser."""
    if isinstance(config, Mapping):
        cfg = json.loads(json.dumps(dict(config)))
    elif isinstance(config, str) and config in PRESETS:
        cfg = preset(config)
    else:
        path = Path(config)
        if not path.is_file():
            raise _native.InvalidParameterError(
                f"argument 'config': {str(config)!r} is neither a preset ({', '.join(PRESETS)}) "
                "nor an existing TOML/JSON file"
            )
        text = path.read_text(encoding="utf-8")
        if not overrides:
            return ("json" if path.suffix == ".json" else "toml", text)
        if path.suffix == ".json":
            cfg = json.loads(text)
        else:
            if sys.version_info < (3, 11):
                raise _native.InvalidParameterError(
                    "overrides on a TOML config need Python >= 3.11 (tomllib); pass a dict"
                )
            import tomllib

            cfg = tomllib.loads(text)
    for key, value in overrides.items():
        _set_dotted(cfg, key, value)
    return ("json", json.dumps(cfg))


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
            ``progress(t, duration)`` called about 200 times (a ``False`` return cancels the run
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
    else:
        callback = progress
    names, data, meta = _native.sim_run(kind, text, callback)
    record = record_from_columns(names, data, meta)
    if isinstance(callback, _Bar):
        duration = float(record["t"][-1]) if record.samples else 0.0
        callback.last = -1
        callback(duration, duration)
    return record
