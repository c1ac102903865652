"""The one store for what experiments compute once and reuse: trained agents, readouts, runs.

Every value is filed under a *kind* (``"observation.run_set"``, ``"reaching.policy"``…) and a
key built by :func:`key_of` from **everything the value depends on**: dataclasses with all their
fields (so a config field cannot be forgotten), Brian2 quantities with their units, arrays by
content, and objects that name their own key (a ``store_key()`` method). An object the function
cannot take apart is refused with a :class:`~spiking_obs.errors.ConfigError` rather than keyed by
its identity, so a key never silently ignores a dependency.

Values live for the process (:data:`STORE`), apart per recording session: inside a
``reproduce --export nwb`` (:func:`spiking_obs.recording.session`), :meth:`Store.get` makes its
values afresh and keeps them for that session, so an exported figure's NWB file holds the spikes
of its own runs, never an empty record because an earlier figure of the same process already ran
them (Fig 19 after Fig 18). That includes trained parts kept here (policies, the attractor,
readouts): an export trains them again, so every network it runs carries the export's monitors;
the cost of an export is its runs and their training. A trained artefact can also persist on disk
(:meth:`Store.persistent`, under :func:`default_directory`) under a key that includes
:func:`code_digest`, the digest of the package sources, so a code change never reuses an old
artefact. The trained reaching policy is one (:func:`analysis.experiments.demonstrations.
trained_policy`): trained once per machine and code version, loaded by every later process.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import functools
import hashlib
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from brian2 import Quantity

from spiking_obs import recording
from spiking_obs.errors import ConfigError

__all__ = ["Store", "STORE", "key_of", "code_digest", "default_directory"]

T = TypeVar("T")

#: The packages whose sources make up the code version of a persisted artefact.
_SOURCES = ("spiking_obs", "circuits", "analysis")


def _canonical(value: Any) -> Any:
    """A nested tuple of plain values that determines ``value`` (see the module docstring)."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return ("float", value.hex())
    if isinstance(value, Quantity):
        return ("quantity", _canonical(np.asarray(value)), str(value.dim))
    if isinstance(value, np.generic):
        return _canonical(value.item())
    if isinstance(value, np.ndarray):
        data = np.ascontiguousarray(value)
        return ("array", str(data.dtype), data.shape, hashlib.sha256(data.tobytes()).hexdigest())
    if hasattr(value, "store_key"):
        return (type(value).__qualname__, _canonical(value.store_key()))
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value).__qualname__,
                tuple((f.name, _canonical(getattr(value, f.name)))
                      for f in dataclasses.fields(value)))
    if isinstance(value, (tuple, list)):
        return (type(value).__name__, tuple(_canonical(v) for v in value))
    if isinstance(value, Mapping):
        return ("mapping", tuple(sorted((repr(k), _canonical(v)) for k, v in value.items())))
    raise ConfigError(f"store key: cannot key a value of type {type(value).__qualname__} "
                      f"({value!r:.80}); give it a store_key() method or pass what it depends on")


def key_of(*parts: Any) -> str:
    """The sha256 digest of ``parts`` taken apart canonically: equal for equal inputs, different
    when any field, unit or array element differs."""
    return hashlib.sha256(repr(_canonical(parts)).encode()).hexdigest()


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """The sha256 of every ``.py`` file of the packages (paths and contents): the code version of
    a persisted artefact. Read once per process, as the code was imported (an edit made while a
    process runs does not relabel what that process makes)."""
    top = Path(__file__).resolve().parents[2]
    h = hashlib.sha256()
    for package in _SOURCES:
        for path in sorted((top / package).rglob("*.py")):
            h.update(str(path.relative_to(top)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def default_directory() -> Path | None:
    """Where persistent artefacts live by default: ``$SPIKING_OBS_STORE`` (``"none"``: nowhere,
    each process keeps its own), else :func:`spiking_obs.engine.cache_directory` ``("store")``
    (``~/.cache/spiking_obs/store`` by default). Why on disk by default: a trained
    policy takes minutes to train (Fig 16's paper policy ~12 min) and every process that needs
    it (each figure of a sweep, a notebook's kernel, each test worker) would train it again."""
    from spiking_obs.engine import cache_directory

    env = os.environ.get("SPIKING_OBS_STORE")
    if env:
        return None if env == "none" else Path(env)
    return Path(cache_directory("store"))


class Store:
    """Values computed once per key: in memory for the process, optionally on disk.

    Parameters
    ----------
    directory : path, optional
        Where :meth:`persistent` artefacts live. Default :func:`default_directory`.
    """

    def __init__(self, directory: str | os.PathLike | None = None):
        self.directory = Path(directory) if directory is not None else default_directory()
        self._values: dict[tuple, Any] = {}   # (kind, key digest[, session number]) -> value

    def get(self, kind: str, key: tuple, make: Callable[[], T]) -> T:
        """The value of ``kind`` under ``key`` (a tuple of what it depends on), made by
        ``make()`` the first time (the first time in the open recording session, if any: the
        module docstring)."""
        session = recording.active()
        slot = (kind, key_of(*key), None if session is None else session.number)
        if slot not in self._values:
            self._values[slot] = make()
        return self._values[slot]

    def persistent(self, kind: str, key: tuple, make: Callable[[], T],
                   save: Callable[[T, Path], None], load: Callable[[Path], T]) -> T:
        """Like :meth:`get`, and on disk under :attr:`directory` too: ``save(value, path)``
        writes a new artefact (into a temporary path, then renamed into place), ``load(path)``
        reads one made by the same code (the key includes :func:`code_digest`).

        One process at a time makes an artefact: the others that ask for it meanwhile wait on
        its lock file (``.locks/<kind>/<digest>`` under :attr:`directory`, an exclusive
        ``flock``, given back by the system if the process dies) and then load what it wrote,
        instead of training it a second time beside it (the test workers and a notebook's
        kernel on a fresh machine; the figures of one seed in a parallel sweep)."""
        digest = key_of(*key, code_digest())
        slot = (kind, digest)
        if slot in self._values:
            return self._values[slot]
        if self.directory is None:
            value = make()
        else:
            path = self.directory / kind / digest
            with _exclusive(self.directory / ".locks" / kind / digest):
                value = load(path) if path.exists() else _made(make, save, path)
        self._values[slot] = value
        return value

    def values(self, kind: str) -> list:
        """Every value of ``kind`` made so far, in the order they were made."""
        return [v for (k, *_), v in self._values.items() if k == kind]

    def clear(self, kind: str | None = None) -> None:
        """Forget the values of ``kind`` (every kind if ``None``); files on disk stay."""
        for slot in [s for s in self._values if kind is None or s[0] == kind]:
            del self._values[slot]


@contextlib.contextmanager
def _exclusive(lock: Path):
    """Hold the exclusive lock of the file ``lock`` (made if missing, with its folders)."""
    lock.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _made(make: Callable[[], T], save: Callable[[T, Path], None], path: Path) -> T:
    """``make()``, saved at ``path`` whole (into a temporary path, then renamed into place)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    value = make()
    partial = path.with_name(path.name + f".partial-{os.getpid()}")
    save(value, partial)
    os.replace(partial, path)
    return value


#: The store of this process.
STORE = Store()
