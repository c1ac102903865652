"""Atomic, provenance-stamped result files.

Each reproduction writes ``ID.png`` (the figure), ``ID.json`` (metrics, the paper's numbers, the
parameters and provenance) and ``ID.npz`` (the raw arrays the figure is drawn from). Every file is
written to a temporary file in the same directory and renamed into place, so a crash never leaves
a half-written file and never destroys a previous good one.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import sys
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["atomic_path", "write_json", "write_npz", "write_figure", "provenance", "to_jsonable"]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    On an exception the temporary file is removed and ``path`` is untouched. The file is made
    readable by all (``0o644``; ``mkstemp`` creates ``0o600``), like a file written in place.
    """
    path = Path(path)
    suffix = path.suffix if suffix is None else suffix
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{suffix}", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, Brian2 quantities, paths and tuples into JSON types.

    Non-finite floats become ``None`` (JSON has no NaN) so the file stays standard JSON.
    """
    from brian2 import Quantity

    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, Quantity):
        return str(obj)
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path: str | os.PathLike, data: Mapping[str, Any]) -> Path:
    """Write ``data`` as indented JSON, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n")
    return Path(path)


def write_npz(path: str | os.PathLike, arrays: Mapping[str, Any]) -> Path:
    """Write ``arrays`` with :func:`numpy.savez_compressed`, atomically."""
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **{k: np.asarray(v) for k, v in arrays.items()})
    return Path(path)


def write_figure(path: str | os.PathLike, figure, dpi: int = 120) -> Path:
    """Save a matplotlib figure, atomically."""
    path = Path(path)
    with atomic_path(path) as tmp:
        figure.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png")
    return path


def provenance(seed: int, target: str, wall_time_s: float, **extra: Any) -> dict[str, Any]:
    """What produced a result: seed, package/brian2/numpy versions, codegen target, python."""
    import brian2

    from spiking_obs import __version__

    info = {
        "seed": seed,
        "package_version": __version__,
        "brian2": brian2.__version__,
        "numpy": np.__version__,
        "codegen_target": target,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "wall_time_s": round(float(wall_time_s), 3),
    }
    info.update(extra)
    return info
