"""Compare the metrics of two ``reproduce`` output folders, figure by figure, exactly.

Usage: ``python benchmarks/compare_metrics.py BASE_DIR NEW_DIR``. For every ``ID.json`` in
``NEW_DIR`` it prints the keys of the ``metrics`` block whose values differ from ``BASE_DIR``'s (or
are missing from either side) and exits 1 if any figure differs or has no baseline. Timings are left
out: every key under a ``timing`` block, and Fig 16's ``wall_time_s``, ``real_time_factor`` and
``follow_wall_s``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

#: Keys that are wall-clock timings (per figure), never compared.
TIMING_KEYS = {"fig16": {"wall_time_s", "real_time_factor", "follow_wall_s"}}


def _flat(value, prefix: str = "") -> dict:
    """``{"a.b.c": leaf}`` of a nested metrics dict, ``timing`` blocks left out."""
    if not isinstance(value, dict):
        return {prefix: value}
    out = {}
    for key, item in value.items():
        if key == "timing":
            continue
        out.update(_flat(item, f"{prefix}.{key}" if prefix else str(key)))
    return out


def differing_keys(base: dict, new: dict, ignore=()) -> list[str]:
    """The flattened metric keys whose values differ between ``base`` and ``new`` (exactly)."""
    a, b = _flat(base), _flat(new)
    return sorted(k for k in a.keys() | b.keys()
                  if k not in ignore and (k not in a or k not in b or a[k] != b[k]))


def main(argv=None) -> int:
    base_dir, new_dir = (Path(p) for p in (argv or sys.argv[1:]))
    failed = False
    for path in sorted(new_dir.glob("*.json")):
        fig = path.stem
        base = base_dir / path.name
        if not base.exists():
            print(f"{fig}: no baseline in {base_dir}")
            failed = True
            continue
        diff = differing_keys(json.loads(base.read_text())["metrics"],
                              json.loads(path.read_text())["metrics"], TIMING_KEYS.get(fig, ()))
        failed |= bool(diff)
        print(f"{fig}: {'identical' if not diff else 'differs: ' + ', '.join(diff)}")
    return int(failed)


if __name__ == "__main__":
    sys.exit(main())
