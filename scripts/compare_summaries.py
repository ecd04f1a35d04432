#!/usr/bin/env python3
"""Compare two `flexkin reproduce` summary.json files field by field.

    python3 scripts/compare_summaries.py OLD/summary.json NEW/summary.json [--rtol R] [--ignore GLOB ...]

Every leaf (number, string, bool, null) present in both files is compared: numbers exactly unless
`--rtol` is given, everything else by equality. Leaves are named by their path (`headline.links.0.
tip_deflection.relative_error`). Paths that measure the machine rather than the physics are
ignored by default (wall times, the schema version and the options block, which a newer schema
may extend); `--ignore` adds shell-style globs. A path present in only one file is listed: a key a
newer schema added is reported, not failed, unless `--strict`.

Exit status: 0 when every compared leaf agrees, 1 otherwise, 2 for unreadable input.
Standard library only, so it runs on a fresh machine.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import math
import sys
from typing import Any, Iterator

DEFAULT_IGNORE = [
    "schema",
    "studies",
    "studies.*",
    "wall_time_s.*",
    "settings.options.*",
    "settings.reference.wall_time*",
    "*.wall_time_per_cycle_s",
]


def leaves(value: Any, path: str = "") -> Iterator[tuple[str, Any]]:
    """Every leaf of a JSON value with its dotted path."""
    if isinstance(value, dict):
        if not value:
            yield path, {}
        for k, v in value.items():
            yield from leaves(v, f"{path}.{k}" if path else str(k))
    elif isinstance(value, list):
        if not value:
            yield path, []
        for i, v in enumerate(value):
            yield from leaves(v, f"{path}.{i}" if path else str(i))
    else:
        yield path, value


def same(a: Any, b: Any, rtol: float) -> bool:
    """Leaf equality: numbers within `rtol` (exact for 0), NaN never appears (JSON null)."""
    num = (int, float)
    if isinstance(a, num) and isinstance(b, num) and not isinstance(a, bool) and not isinstance(b, bool):
        if rtol == 0.0:
            return a == b
        return math.isclose(a, b, rel_tol=rtol, abs_tol=0.0)
    return bool(a == b)


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("old")
    p.add_argument("new")
    p.add_argument("--rtol", type=float, default=0.0, help="relative tolerance on numbers (default: exact)")
    p.add_argument("--ignore", action="append", default=[], metavar="GLOB", help="also ignore these paths")
    p.add_argument("--strict", action="store_true", help="a path in only one file is a difference")
    p.add_argument("--show", type=int, default=40, help="print at most this many differences")
    args = p.parse_args(argv)
    try:
        with open(args.old, encoding="utf-8") as f:
            old = json.load(f)
        with open(args.new, encoding="utf-8") as f:
            new = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        print(f"compare_summaries: {e}", file=sys.stderr)
        return 2
    ignore = DEFAULT_IGNORE + args.ignore

    def ignored(path: str) -> bool:
        return any(fnmatch.fnmatchcase(path, g) for g in ignore)

    a = {k: v for k, v in leaves(old) if not ignored(k)}
    b = {k: v for k, v in leaves(new) if not ignored(k)}
    common = [k for k in a if k in b]
    differ = [k for k in common if not same(a[k], b[k], args.rtol)]
    only_old = [k for k in a if k not in b]
    only_new = [k for k in b if k not in a]
    print(f"schema: {old.get('schema')} -> {new.get('schema')}")
    print(f"compared {len(common)} fields: {len(common) - len(differ)} identical, {len(differ)} different"
          + (f" (rtol {args.rtol:g})" if args.rtol else " (exact)"))
    for k in differ[: args.show]:
        print(f"  DIFF {k}: {a[k]!r} -> {b[k]!r}")
    for label, keys in (("only in old", only_old), ("only in new", only_new)):
        if keys:
            print(f"{label}: {len(keys)} fields, e.g. {', '.join(keys[:5])}")
    failed = bool(differ) or (args.strict and bool(only_old or only_new))
    print("RESULT:", "differ" if failed else "identical")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
