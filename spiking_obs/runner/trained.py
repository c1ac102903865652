"""Save a trained circuit (its learned weights and the configuration it was built from) to one file,
and read it back, so a notebook can explore a trained agent without retraining it.

The engine knows nothing of circuits: a circuit offers its learned state as named arrays and is
rebuilt from ``(config, seed)``; this module only stores and checks them::

    save_trained("policy.npz", kind="reaching-policy", config=circuit.config, seed=0,
                 arrays={"actor": ..., "critic": ...})
    saved = load_trained("policy.npz", kind="reaching-policy")
    saved.config, saved.seed, saved.arrays["actor"]

(``circuits.reaching.save_reaching_policy`` / ``load_reaching_policy`` do this for the reaching
circuit.) The file is a NumPy ``.npz``: the arrays, plus one text entry ``__meta__`` holding JSON
with the kind, the seed, the configuration and the provenance of the code that wrote it. Nothing
is pickled, so a file from someone else cannot run code when it is read: configurations are
written as their dataclass fields (Brian2 quantities as SI values and dimensions) and rebuilt only
from classes of this project's packages (:data:`~spiking_obs.runner.results.CODE_PACKAGES`).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from spiking_obs.errors import ConfigError
from spiking_obs.runner.results import CODE_PACKAGES, atomic_path, provenance

__all__ = ["Trained", "save_trained", "load_trained", "config_to_json", "config_from_json",
           "FORMAT"]

#: Format tag written into every file; a file with another tag is refused.
FORMAT = "spiking-obs-trained/1"
_META = "__meta__"


@dataclass(frozen=True)
class Trained:
    """What :func:`load_trained` read: ``kind``, the rebuilt ``config``, the structure ``seed``,
    the learned ``arrays`` (name → ndarray) and the writer's ``provenance``."""

    kind: str
    config: Any
    seed: int
    arrays: Mapping[str, np.ndarray]
    provenance: Mapping[str, Any]


def config_to_json(value: Any) -> Any:
    """A frozen-dataclass configuration as JSON-ready data (nested dataclasses, quantities, tuples)."""
    from brian2 import Quantity

    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        cls = type(value)
        return {"__dataclass__": f"{cls.__module__}:{cls.__qualname__}",
                **{f.name: config_to_json(getattr(value, f.name))
                   for f in dataclasses.fields(value) if f.init}}
    if isinstance(value, Quantity):
        return {"__quantity__": np.asarray(value).tolist(), "dims": list(value.dim._dims)}
    if isinstance(value, tuple):
        return {"__tuple__": [config_to_json(v) for v in value]}
    if isinstance(value, list):
        return [config_to_json(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): config_to_json(v) for k, v in value.items()}
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise ConfigError(f"save_trained.config: cannot store a {type(value).__name__} ({value!r}); "
                      "expected dataclasses, quantities, numbers, strings, tuples, lists, dicts")


def _config_class(path: str):
    module, _, qualname = path.partition(":")
    if module.split(".")[0] not in CODE_PACKAGES or not qualname:
        raise ConfigError(f"load_trained: configuration class {path!r} is not one of this "
                          f"project's packages {list(CODE_PACKAGES)}")
    try:
        obj = importlib.import_module(module)
        for part in qualname.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError):
        raise ConfigError(f"load_trained: configuration class {path!r} does not exist in this "
                          "code") from None
    if not (isinstance(obj, type) and dataclasses.is_dataclass(obj)):
        raise ConfigError(f"load_trained: {path!r} is not a dataclass")
    return obj


def config_from_json(data: Any) -> Any:
    """The inverse of :func:`config_to_json` (each dataclass validated again on construction)."""
    from brian2 import Quantity
    from brian2.units.fundamentalunits import get_or_create_dimension

    if isinstance(data, list):
        return [config_from_json(v) for v in data]
    if not isinstance(data, dict):
        return data
    if "__dataclass__" in data:
        cls = _config_class(data["__dataclass__"])
        fields = {k: config_from_json(v) for k, v in data.items() if k != "__dataclass__"}
        known = {f.name for f in dataclasses.fields(cls) if f.init}
        unknown = sorted(set(fields) - known)
        if unknown:
            raise ConfigError(f"load_trained: {cls.__name__} has no field(s) {unknown} in this "
                              "code (written by other code?)")
        return cls(**fields)
    if "__quantity__" in data:
        return Quantity(np.asarray(data["__quantity__"], dtype=float),
                        dim=get_or_create_dimension(tuple(data["dims"])))
    if "__tuple__" in data:
        return tuple(config_from_json(v) for v in data["__tuple__"])
    return {k: config_from_json(v) for k, v in data.items()}


def _check_arrays(arrays: Mapping[str, Any]) -> dict[str, np.ndarray]:
    out = {}
    for name, value in arrays.items():
        if not isinstance(name, str) or not name or name == _META:
            raise ConfigError(f"save_trained.arrays: names must be non-empty strings other than "
                              f"{_META!r}, got {name!r}")
        arr = np.asarray(value)
        if arr.dtype == object:
            raise ConfigError(f"save_trained.arrays[{name!r}]: expected a numeric array, got "
                              f"{type(value).__name__}")
        if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
            raise ConfigError(f"save_trained.arrays[{name!r}]: weights must be finite")
        out[name] = arr
    return out


def save_trained(path: str | os.PathLike, *, kind: str, config: Any, seed: int,
                 arrays: Mapping[str, Any], extra: Mapping[str, Any] | None = None) -> Path:
    """Write a trained circuit's learned arrays and configuration to ``path`` (``.npz``), atomically.

    Parameters
    ----------
    path : path
        The file; ``.npz`` is the usual suffix.
    kind : str
        What the file holds (``"reaching-policy"``); :func:`load_trained` checks it.
    config : dataclass
        The configuration the circuit was built from (a frozen dataclass of this project).
    seed : int
        The structure seed the circuit was built with (liquids are drawn from it).
    arrays : mapping
        Name → learned array (weights, biases).
    extra : mapping, optional
        JSON-ready notes stored with the file (e.g. the training report's numbers).

    Returns
    -------
    Path
        ``path``.
    """
    from spiking_obs.runtime import current_target

    if not isinstance(kind, str) or not kind:
        raise ConfigError(f"save_trained.kind: expected a non-empty string, got {kind!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"save_trained.seed: expected a non-negative integer, got {seed!r}")
    arrays = _check_arrays(arrays)
    meta = {"format": FORMAT, "kind": kind, "seed": int(seed), "config": config_to_json(config),
            "extra": dict(extra or {}), "provenance": provenance(int(seed), current_target())}
    with atomic_path(path, suffix=".npz") as tmp:
        with open(tmp, "wb") as fh:  # a file object: savez would append .npz to a name
            np.savez_compressed(fh, **arrays, **{_META: np.array(json.dumps(meta))})
    return Path(path)


def load_trained(path: str | os.PathLike, kind: str | None = None) -> Trained:
    """Read a file written by :func:`save_trained`.

    Parameters
    ----------
    path : path
        The file.
    kind : str, optional
        The kind expected (``"reaching-policy"``); another kind is refused.

    Raises
    ------
    ConfigError
        Not such a file (unreadable, not an ``.npz``, no metadata, another format or kind), or a
        configuration this code cannot rebuild.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError) as exc:
        raise ConfigError(f"load_trained: cannot read {str(path)!r} as a trained circuit "
                          f"({exc})") from None
    try:
        meta = json.loads(str(arrays.pop(_META)))
    except (KeyError, ValueError):
        raise ConfigError(f"load_trained: {str(path)!r} has no {_META} entry (not written by "
                          "save_trained)") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ConfigError(f"load_trained: {str(path)!r} is format "
                          f"{meta.get('format') if isinstance(meta, dict) else None!r}, expected "
                          f"{FORMAT!r}")
    if kind is not None and meta.get("kind") != kind:
        raise ConfigError(f"load_trained: {str(path)!r} holds a {meta.get('kind')!r}, expected "
                          f"{kind!r}")
    return Trained(kind=meta["kind"], config=config_from_json(meta["config"]), seed=meta["seed"],
                   arrays=arrays, provenance=meta.get("provenance", {}))
