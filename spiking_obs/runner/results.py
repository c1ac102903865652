"""Atomic, provenance-stamped result files, and the check that a result on disk is whole and current.

Each reproduction writes ``ID.png`` (the figure), ``ID.npz`` (the raw arrays the figure is drawn
from), optionally ``ID.nwb``, and last ``ID.json`` (metrics, the paper's numbers, the parameters,
provenance, timings and the SHA-256 of every other file). Every file is written to a temporary
file in the same directory and renamed into place, so a crash never leaves a half-written file.

A result is one unit: ``ID.json`` lists its files with their digests (``"files"``), and
:func:`check_result` accepts a result only when the json parses, has every key of
:data:`REQUIRED_KEYS` / :data:`REQUIRED_PROVENANCE`, and every listed file exists with its digest.
So a run killed between the arrays and the json, a zero-byte npz or a truncated json is never taken
for a complete result. :func:`code_version` is a digest of the code's sources (it follows every
edit, unlike the fixed ``__version__``); a result written by other code is stale.
"""

from __future__ import annotations

import contextlib
import datetime
import functools
import hashlib
import importlib.util
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["atomic_path", "write_json", "write_npz", "write_figure", "provenance", "to_jsonable",
           "sha256_file", "file_digests", "require_finite", "code_version", "source_digest", "git_state",
           "version_text", "check_record", "check_files", "check_result", "read_record",
           "REQUIRED_KEYS", "REQUIRED_PROVENANCE", "CODE_PACKAGES"]

#: Top-level keys every ``ID.json`` must have to count as a result.
REQUIRED_KEYS = ("id", "title", "quick", "settings", "metrics", "headline", "params",
                 "provenance", "timing", "files")
#: Provenance keys every ``ID.json`` must have: what decides whether a result is current.
REQUIRED_PROVENANCE = ("seed", "code_version", "engine", "codegen_target")
#: The packages whose sources :func:`code_version` digests: all the code a result comes from.
CODE_PACKAGES = ("spiking_obs", "circuits", "analysis")
#: Versions recorded in provenance: distribution name → provenance key.
_VERSIONS = {"brian2": "brian2", "numpy": "numpy", "scipy": "scipy",
             "scikit-learn": "scikit-learn", "MiniSom": "minisom", "Cython": "cython"}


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

    Non-finite floats become ``None`` (JSON has no NaN) so the file stays standard JSON; use
    :func:`write_json` for results, which refuses a non-finite metric instead.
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


def _non_finite(tree: Any, where: str) -> list[str]:
    """Dotted paths of the NaN/inf floats in ``tree`` (dicts, lists, numpy arrays)."""
    if isinstance(tree, Mapping):
        return [p for k, v in tree.items() for p in _non_finite(v, f"{where}.{k}")]
    if isinstance(tree, (list, tuple)):
        return [p for k, v in enumerate(tree) for p in _non_finite(v, f"{where}[{k}]")]
    if isinstance(tree, np.ndarray) and tree.dtype.kind == "f":
        return [] if np.all(np.isfinite(tree)) else [f"{where} (an array)"]
    if isinstance(tree, (float, np.floating)) and not math.isfinite(float(tree)):
        return [where]
    return []


def require_finite(data: Mapping[str, Any], keys: tuple[str, ...], where: str) -> None:
    """Raise :class:`ConfigError` naming every NaN/inf float under ``data[key]`` for ``keys``."""
    from spiking_obs.errors import ConfigError

    bad = [p for key in keys if key in data for p in _non_finite(data[key], key)]
    if bad:
        raise ConfigError(f"{where}: {', '.join(bad[:5])}{' ...' if len(bad) > 5 else ''} "
                          f"{'is' if len(bad) == 1 else 'are'} not finite (NaN or inf); JSON would "
                          "store null: give None for 'no value', or fix the computation")


def write_json(path: str | os.PathLike, data: Mapping[str, Any], *,
               finite: tuple[str, ...] = ("metrics",)) -> Path:
    """Write ``data`` as indented JSON, atomically.

    Parameters
    ----------
    path : path
        Where to write.
    data : mapping
        The content; numpy and Brian2 values are converted (:func:`to_jsonable`).
    finite : tuple of str
        Top-level keys whose floats must all be finite (default ``("metrics",)``): a NaN metric
        would be written as ``null`` and read back as "no value", so it is refused.

    Raises
    ------
    ConfigError
        A float under one of the ``finite`` keys is NaN or infinite (the message names it).
    """
    require_finite(data, finite, f"write_json {Path(path).name}")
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


def sha256_file(path: str | os.PathLike) -> str:
    """The SHA-256 of a file's bytes, as hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def file_digests(paths: Mapping[str, str | os.PathLike]) -> dict[str, dict[str, Any]]:
    """``{ext: {"sha256": hex, "bytes": size}}`` of written files (the json's ``"files"``)."""
    return {ext: {"sha256": sha256_file(p), "bytes": os.path.getsize(p)}
            for ext, p in paths.items()}


def _package_dir(name: str) -> Path | None:
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations)))


def source_digest(roots: Mapping[str, str | os.PathLike]) -> str:
    """SHA-256 over the relative path and bytes of every ``.py`` file under each named root.

    ``roots``: name → directory. Files are taken in sorted order, so the digest depends only on the
    sources (not on the file system's order, the time stamps or ``__pycache__``).
    """
    digest = hashlib.sha256()
    for name in sorted(roots):
        root = Path(roots[name])
        for path in sorted(root.rglob("*.py")):
            rel = f"{name}/{path.relative_to(root).as_posix()}"
            data = path.read_bytes()
            digest.update(f"{rel}\0{len(data)}\0".encode())
            digest.update(data)
    return digest.hexdigest()


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """``sha256:<16 hex>``, a digest of the sources of :data:`CODE_PACKAGES` as imported now.

    Written into every result's provenance and compared by the sweep's completion check, so a
    result computed by other code (an edit, a checkout, another install) is rerun. Computed once
    per process (~100 files, a few ms), and the checkout's :func:`git_state` with it: both
    describe the code as it was when this process first asked (a commit made while a long
    sweep runs does not relabel its later results with a revision they were not run on).
    """
    git_state()
    roots = {n: d for n in CODE_PACKAGES if (d := _package_dir(n)) is not None}
    return "sha256:" + source_digest(roots)[:16]


@functools.lru_cache(maxsize=1)
def git_state() -> dict[str, Any]:
    """``{"git_revision": sha or None, "git_dirty": bool or None}`` of the checkout the code is in.

    ``None`` where the package is not in a git work tree (an installed wheel) or git is missing.
    ``git_dirty`` counts modified tracked files, not untracked ones.
    """
    root = _package_dir("spiking_obs")
    none = {"git_revision": None, "git_dirty": None}
    if root is None:
        return none
    try:
        rev = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=10, check=False)
        if rev.returncode != 0:
            return none
        status = subprocess.run(["git", "-C", str(root.parent), "status", "--porcelain",
                                 "--untracked-files=no"], capture_output=True, text=True,
                                timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return none
    return {"git_revision": rev.stdout.strip(),
            "git_dirty": bool(status.stdout.strip()) if status.returncode == 0 else None}


def version_text() -> str:
    """What ``spiking-obs --version`` prints: package version, code digest, git revision."""
    from spiking_obs import __version__

    git = git_state()
    rev = "no git checkout" if git["git_revision"] is None else (
        f"git {git['git_revision'][:12]}{' (dirty)' if git['git_dirty'] else ''}")
    return f"spiking-obs {__version__} (code {code_version()}, {rev})"


def _dist_version(name: str) -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return None


def _command_line() -> list[str]:
    """This process's command line as typed (``python -m spiking_obs`` for ``__main__.py``)."""
    if not sys.argv or not sys.argv[0]:
        return []
    prog = Path(sys.argv[0])
    name = f"python -m {prog.parent.name}" if prog.name == "__main__.py" else prog.name
    return [name, *sys.argv[1:]]


def provenance(seed: int | None, target: str, *, engine: str = "runtime",
               started_at: datetime.datetime | None = None, **extra: Any) -> dict[str, Any]:
    """What produced a result, and when.

    Parameters
    ----------
    seed : int or None
        The experiment's seed.
    target : str
        Brian2 codegen target (``cython``/``numpy``).
    engine : str
        How the network ran (:mod:`spiking_obs.engine`): ``"runtime"`` (default) or
        ``"standalone"``.
    started_at : datetime or None
        When the run started (UTC; default: now).
    **extra
        Further entries.

    Returns
    -------
    dict
        ``seed``, ``package_version``, ``code_version`` (:func:`code_version`), ``git_revision``,
        ``git_dirty``, ``engine``, ``codegen_target``, the versions of brian2, numpy, scipy,
        scikit-learn, minisom and cython, ``python``, ``platform``, ``command`` (the process's
        command line) and ``started_at`` (ISO 8601, UTC).
    """
    from spiking_obs import __version__

    started_at = started_at or datetime.datetime.now(datetime.UTC)
    info = {
        "seed": seed,
        "package_version": __version__,
        "code_version": code_version(),
        **git_state(),
        "engine": engine,
        "codegen_target": target,
        **{key: _dist_version(dist) for dist, key in _VERSIONS.items()},
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "command": _command_line(),
        "started_at": started_at.isoformat(timespec="seconds"),
    }
    info.update(extra)
    return info


# --- is a result on disk whole and current? ------------------------------------------------------

def read_record(path: str | os.PathLike) -> tuple[dict | None, str | None]:
    """``(record, None)`` for a json file holding an object, else ``(None, why not)``."""
    try:
        record = json.loads(Path(path).read_text())
    except OSError as exc:
        return None, f"cannot read it ({exc.strerror or exc})"
    except ValueError as exc:
        return None, f"not valid JSON ({exc})"
    if not isinstance(record, dict):
        return None, f"expected a JSON object, got {type(record).__name__}"
    return record, None


def check_record(record: Mapping[str, Any]) -> str | None:
    """Why ``record`` is not a well-formed result record (``None``: it is)."""
    missing = [k for k in REQUIRED_KEYS if k not in record]
    if missing:
        return f"missing key(s) {', '.join(missing)}"
    kinds = {"id": str, "title": str, "quick": bool, "settings": dict, "metrics": dict,
             "headline": list, "params": dict, "provenance": dict, "timing": dict, "files": dict}
    wrong = [f"{k} ({type(record[k]).__name__}, expected {t.__name__})" for k, t in kinds.items()
             if not isinstance(record[k], t)]
    if wrong:
        return f"wrong type of {', '.join(wrong)}"
    prov = record["provenance"]
    missing = [k for k in REQUIRED_PROVENANCE if k not in prov]
    if missing:
        return f"provenance: missing key(s) {', '.join(missing)}"
    seed = prov["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        return f"provenance.seed: expected a non-negative integer, got {seed!r}"
    for k, entry in enumerate(record["headline"]):
        if not isinstance(entry, dict) or not {"metric", "value", "op", "paper"} <= set(entry):
            return f"headline[{k}]: expected {{metric, value, op, paper}}, got {entry!r}"
    for ext in ("png", "npz"):
        if ext not in record["files"]:
            return f"files: no entry for ID.{ext}"
    return None


def check_files(record: Mapping[str, Any], directory: str | os.PathLike) -> str | None:
    """Why the files a record lists are not the ones beside it (``None``: every digest matches)."""
    for ext, info in record["files"].items():
        path = Path(directory) / f"{record['id']}.{ext}"
        if not isinstance(info, dict) or "sha256" not in info:
            return f"files.{ext}: expected {{sha256, bytes}}, got {info!r}"
        if not path.is_file():
            return f"{path.name} is missing"
        if sha256_file(path) != info["sha256"]:
            return f"{path.name} does not match its sha256 in the json (a newer or broken file)"
    return None


def check_result(path: str | os.PathLike) -> tuple[dict | None, str | None]:
    """``(record, None)`` if ``path`` (an ``ID.json``) and its files form a whole result, else
    ``(record or None, why not)``: unreadable, malformed, or a file that does not match."""
    record, problem = read_record(path)
    if problem is None:
        problem = check_record(record)
    if problem is None:
        problem = check_files(record, Path(path).parent)
    return record, problem
