"""Simulation records as mappings of numpy arrays, and loading of the files the CLI writes.

A record written by ``flexkin simulate`` (or returned by :func:`flexkin.simulate`) is a set of
named columns of equal length (the first is ``t`` in s) plus JSON metadata holding every setting.
:class:`Record` groups the per-link columns of a Delta run, ``l1_<name>``, ``l2_<name>``,
``l3_<name>``, into one array ``record["<name>"]`` of shape (samples, links); every other column
keeps its name with shape (samples,). For convenience ``tcp``, ``tcp_rate`` and ``tcp_acc``
stack ``tcp_x``, ``tcp_y``, ``tcp_z`` (and their derivatives) into (samples, 3) arrays.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
import zlib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from flexkin import _native

FloatArray = npt.NDArray[np.float64]

_LINK_COLUMN = re.compile(r"^l(\d+)_(.+)$")


class Record(Mapping[str, FloatArray]):
    """A simulation record: a read-only mapping from series name to float64 array.

    Attributes:
        metadata: every setting of the run and derived quantities (the JSON metadata, without
            its ``columns`` list).
        units: SI unit of each original column, by original column name (e.g. ``l2_tip_slope``).
        descriptions: what each original column holds, by original column name.
        columns: the original column names, in file order.
    """

    def __init__(
        self,
        names: Sequence[str],
        data: FloatArray,
        metadata: Mapping[str, Any] | None = None,
    ) -> None:
        """Builds a record from column ``names`` and ``data`` of shape (samples, columns)."""
        data = np.asarray(data, dtype=np.float64)
        if data.ndim != 2 or data.shape[1] != len(names):
            raise _native.InvalidParameterError(
                f"record data must have shape (samples, {len(names)}), got {data.shape}"
            )
        if len(set(names)) != len(names):
            raise _native.InvalidParameterError("record column names are not unique")
        meta = dict(metadata or {})
        cols = meta.pop("columns", [])
        self.metadata: dict[str, Any] = meta
        self.units: dict[str, str] = {c["name"]: c.get("unit", "") for c in cols}
        self.descriptions: dict[str, str] = {c["name"]: c.get("description", "") for c in cols}
        self.columns: list[str] = list(names)
        self._index = {n: i for i, n in enumerate(names)}
        self._data: dict[str, FloatArray] = {}
        per_link: dict[str, dict[int, int]] = {}
        for i, name in enumerate(names):
            m = _LINK_COLUMN.match(name)
            if m:
                per_link.setdefault(m.group(2), {})[int(m.group(1))] = i
            else:
                self._data[name] = np.ascontiguousarray(data[:, i])
        for base, links in per_link.items():
            order = sorted(links)
            if order != list(range(1, len(order) + 1)) or base in self._data:
                # Not a complete l1..lL family: keep the original names.
                for k in order:
                    self._data[f"l{k}_{base}"] = np.ascontiguousarray(data[:, links[k]])
                continue
            self._data[base] = np.ascontiguousarray(data[:, [links[k] for k in order]])
        for suffix in ("", "_rate", "_acc"):
            axes = [f"tcp_{a}{suffix}" for a in "xyz"]
            if all(a in self._data for a in axes) and f"tcp{suffix}" not in self._data:
                self._data[f"tcp{suffix}"] = np.stack([self._data[a] for a in axes], axis=1)
        for arr in self._data.values():
            arr.flags.writeable = False

    def __getitem__(self, key: str) -> FloatArray:
        try:
            return self._data[key]
        except KeyError:
            raise KeyError(
                f"record has no series {key!r}; it has: {', '.join(sorted(self._data))}"
            ) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        scenario = self.metadata.get("scenario", "?")
        return f"Record(scenario={scenario!r}, samples={self.samples}, series={len(self)})"

    @property
    def samples(self) -> int:
        """Number of recorded samples."""
        return int(self._data["t"].shape[0]) if "t" in self._data else 0

    @property
    def links(self) -> int:
        """Number of links of the per-link series (3 for a Delta run, 0 when there are none)."""
        for name in self.columns:
            m = _LINK_COLUMN.match(name)
            if m and m.group(2) in self._data:
                return int(self._data[m.group(2)].shape[1])
        return 0

    def save(self, directory: str | Path, stem: str = "simulation") -> tuple[Path, Path]:
        """Writes ``directory/<stem>.csv`` and ``<stem>.json`` in the layout of
        ``flexkin simulate`` (header of column names, shortest round-trip floats; metadata with a
        ``columns`` list), each atomically (uniquely named temporary file, then rename), data
        first; the metadata records the CSV's length and CRC-32 (``csv_bytes``, ``csv_crc32``),
        which :func:`load_run` checks. ``stem`` must be a plain file name."""
        _check_stem(stem)
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        cols = [self.column(n) for n in self.columns]
        lines = [",".join(self.columns)]
        for row in zip(*cols):
            lines.append(",".join(repr(float(v)) for v in row))
        meta = dict(self.metadata)
        meta["columns"] = [
            {"name": n, "unit": self.units.get(n, ""), "description": self.descriptions.get(n, "")}
            for n in self.columns
        ]
        csv_path, json_path = out / f"{stem}.csv", out / f"{stem}.json"
        data = ("\n".join(lines) + "\n").encode("utf-8")
        meta["csv_bytes"] = len(data)
        meta["csv_crc32"] = zlib.crc32(data)
        _write_atomic(csv_path, data)
        _write_atomic(json_path, (json.dumps(meta, indent=2) + "\n").encode("utf-8"))
        return csv_path, json_path

    def column(self, name: str) -> FloatArray:
        """An original column by its file name, e.g. ``l2_tip_slope`` or ``tcp_x``."""
        if name not in self._index:
            raise KeyError(f"record has no column {name!r}")
        m = _LINK_COLUMN.match(name)
        if m and m.group(2) in self._data and name not in self._data:
            return self._data[m.group(2)][:, int(m.group(1)) - 1]
        return self._data[name]


def _check_stem(stem: str) -> None:
    """A stem must be a plain file name, so that ``<directory>/<stem>.csv`` stays inside it."""
    if (
        not isinstance(stem, str)
        or stem in ("", ".", "..")
        or any(c in stem for c in "/\\\0")
    ):
        raise _native.InvalidParameterError(
            f"argument 'stem' must be a plain file name without path separators, got {stem!r}"
        )


def _write_atomic(path: Path, data: bytes) -> None:
    """Writes `data` to `path` through a uniquely named temporary file in the same directory."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _find_stem(directory: Path, stem: str | None) -> str:
    if stem is not None:
        return stem
    if (directory / "simulation.csv").is_file():
        return "simulation"
    pairs = sorted(
        p.stem for p in directory.glob("*.csv") if (directory / f"{p.stem}.json").is_file()
    )
    if len(pairs) != 1:
        raise FileNotFoundError(
            f"{directory}: expected one <stem>.csv/<stem>.json pair written by 'flexkin simulate', "
            f"found {pairs or 'none'}; pass stem="
        )
    return pairs[0]


def read_csv(path: Path) -> tuple[list[str], FloatArray]:
    """Reads a CSV written by the simulator: a header of names, then one row per sample."""
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip()
        if not header:
            raise _native.InvalidParameterError(f"{path}: empty file")
        names = header.split(",")
        # Values are Rust's shortest round-trip representation: float() parses them exactly.
        data = np.loadtxt(f, delimiter=",", dtype=np.float64, ndmin=2)
    if data.size == 0:
        data = np.zeros((0, len(names)))
    if data.shape[1] != len(names):
        raise _native.InvalidParameterError(f"{path}: {data.shape[1]} values per row but {len(names)} names")
    return names, data


def load_run(directory: str | Path, stem: str | None = None) -> Record:
    """Loads a run written by ``flexkin simulate --out DIR``: ``DIR/<stem>.csv`` and
    ``DIR/<stem>.json`` (stem ``simulation`` by default, or the only pair in the directory)."""
    directory = Path(directory)
    stem = _find_stem(directory, stem)
    _check_stem(stem)
    csv_path, json_path = directory / f"{stem}.csv", directory / f"{stem}.json"
    raw = csv_path.read_bytes()
    with open(json_path, encoding="utf-8") as f:
        metadata = json.load(f)
    _check_pair(csv_path, raw, json_path, metadata)
    # They describe the file, not the run: a loaded record's metadata is the run's.
    metadata.pop("csv_bytes", None)
    metadata.pop("csv_crc32", None)
    names, data = read_csv(csv_path)
    return Record(names, data, metadata)


def _check_pair(csv_path: Path, raw: bytes, json_path: Path, metadata: Any) -> None:
    """The metadata must belong to the CSV: its ``csv_bytes`` and ``csv_crc32`` (written by
    ``flexkin simulate`` and :meth:`Record.save`) must match the CSV's bytes. Metadata without
    them (written before the check existed) is accepted."""
    if not isinstance(metadata, dict):
        raise _native.InvalidParameterError(f"{json_path}: the metadata is not a JSON object")
    size, crc = metadata.get("csv_bytes"), metadata.get("csv_crc32")
    if size is None and crc is None:
        return
    if size != len(raw) or crc != zlib.crc32(raw):
        raise _native.InvalidParameterError(
            f"{json_path} does not belong to {csv_path}: its csv_bytes/csv_crc32 "
            f"({size}, {crc}) do not match the CSV ({len(raw)}, {zlib.crc32(raw)}); the two "
            "files are from different runs (one interrupted between its two writes?)"
        )


def record_from_columns(
    names: Iterable[str], data: FloatArray, metadata_json: str
) -> Record:
    """A record from the native simulator's output (column names, (samples, columns) data and
    the metadata JSON text)."""
    return Record(list(names), data, json.loads(metadata_json))
