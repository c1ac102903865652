"""Spikes and state-variable traces of a run, written to NWB (Neurodata Without Borders).

:func:`write_nwb` takes what a run recorded, by name::

    write_nwb("run.nwb", {
        "spikes": {"liquid": spike_monitor,               # a Brian2 SpikeMonitor
                   "col3": (i, t),                         # or indices and times (Quantity or s)
                   "readout": (i, t, 40)},                 # with the group's size
        "traces": {"liquid_v": (state_monitor, "v"),       # a StateMonitor and a variable
                   "critic": (t, values, "Hz")}},          # or times (s), (n_t[, n]) values, unit
        record=record)                                     # ID.json's record: config, provenance

Spikes become rows of the NWB **units table** (one per neuron, ``group`` and ``neuron_index``
columns, spike times in seconds; a neuron that never fired keeps its row with no spikes); traces
become **TimeSeries** in the file's acquisition, in SI units with explicit timestamps. The run's
settings, parameters, metrics and provenance are stored as JSON in the file's ``notes`` (NWB has no
free-form metadata field without an extension), the title as ``session_description``.
:func:`read_spikes` reads the units table back. Needs ``pynwb`` (``pip install 'spiking-obs[nwb]'``).
"""

from __future__ import annotations

import datetime
import json
import os
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from spiking_obs.errors import ConfigError, ReproductionError
from spiking_obs.runner.results import atomic_path, to_jsonable

__all__ = ["write_nwb", "read_spikes", "require_pynwb"]


def require_pynwb():
    """The ``pynwb`` module, or a :class:`ReproductionError` saying how to install it."""
    try:
        import pynwb
    except ImportError:
        raise ReproductionError("--export nwb needs pynwb: pip install 'spiking-obs[nwb]'") from None
    return pynwb


def _seconds(t: Any) -> np.ndarray:
    from brian2 import Quantity, second

    if isinstance(t, Quantity):
        return np.asarray(t / second, dtype=float)
    return np.asarray(t, dtype=float)


def _spike_arrays(name: str, value: Any) -> tuple[np.ndarray, np.ndarray, int]:
    """(indices, times in s, group size) of a SpikeMonitor or an ``(i, t[, n])`` tuple."""
    if hasattr(value, "i") and hasattr(value, "t") and hasattr(value, "source"):
        i, t, n = np.asarray(value.i[:]), _seconds(value.t[:]), len(value.source)
    elif isinstance(value, (tuple, list)) and len(value) in (2, 3):
        i, t = np.asarray(value[0]), _seconds(value[1])
        n = int(value[2]) if len(value) == 3 else (int(i.max()) + 1 if i.size else 0)
    else:
        raise ConfigError(f"export spikes[{name!r}]: expected a SpikeMonitor or (i, t[, n]), "
                          f"got {type(value).__name__}")
    if i.shape != t.shape or (i.size and (i.min() < 0 or i.max() >= n)):
        raise ConfigError(f"export spikes[{name!r}]: {i.size} indices for {t.size} times, indices "
                          f"must lie in [0, {n})")
    return i.astype(int), t, n


def _trace_arrays(name: str, value: Any) -> tuple[np.ndarray, np.ndarray, str]:
    """(times in s, values (n_t, n) in SI, unit) of ``(StateMonitor, var)`` or ``(t, v[, unit])``."""
    from brian2 import Quantity, get_unit

    if isinstance(value, (tuple, list)) and len(value) == 2 and isinstance(value[1], str):
        monitor, var = value
        t, data = _seconds(monitor.t[:]), getattr(monitor, var)
        data = data.T  # StateMonitor: (n recorded, n_t)
        unit = None
    elif isinstance(value, (tuple, list)) and len(value) in (2, 3):
        t, data = _seconds(value[0]), value[1]
        unit = value[2] if len(value) == 3 else None
    else:
        raise ConfigError(f"export traces[{name!r}]: expected (StateMonitor, 'var') or "
                          f"(t, values[, unit]), got {type(value).__name__}")
    if isinstance(data, Quantity):
        unit = unit or str(get_unit(data.dim))
        data = np.asarray(data)
    data = np.asarray(data, dtype=float)
    if data.shape[:1] != t.shape:
        raise ConfigError(f"export traces[{name!r}]: {t.size} times for values of shape "
                          f"{data.shape}; expected (n_t[, n])")
    return t, data, unit or "1"


def _nwbfile(pynwb, record: Mapping[str, Any]):
    start = datetime.datetime.now(datetime.timezone.utc)
    key = f"spiking-obs/{record.get('id', 'run')}/{record.get('settings')}/{start.isoformat()}"
    meta = {k: record[k] for k in ("id", "title", "quick", "settings", "params", "metrics",
                                   "provenance") if k in record}
    return pynwb.NWBFile(
        session_description=str(record.get("title") or record.get("id") or "spiking_obs run"),
        identifier=str(uuid.uuid5(uuid.NAMESPACE_URL, key)),
        session_start_time=start,
        experiment_description=f"spiking_obs reproduction {record.get('id', '')}".strip(),
        notes=json.dumps(to_jsonable(meta), allow_nan=False),
        source_script="spiking_obs " + str(record.get("provenance", {}).get("package_version", "")),
        source_script_file_name="spiking_obs")


def write_nwb(path: str | os.PathLike, recordings: Mapping[str, Mapping[str, Any]], *,
              record: Mapping[str, Any] | None = None) -> Path:
    """Write ``recordings`` (``{"spikes": {...}, "traces": {...}}``) to an NWB file, atomically.

    ``record`` is the run's ``ID.json`` content (id, title, settings, params, provenance), stored
    in the file's metadata. Returns ``path``.
    """
    pynwb = require_pynwb()
    unknown = set(recordings) - {"spikes", "traces"}
    if unknown:
        raise ConfigError(f"export recordings: unknown key(s) {sorted(unknown)}; "
                          "known: 'spikes', 'traces'")
    nwb = _nwbfile(pynwb, record or {})
    spikes = recordings.get("spikes", {})
    if spikes:
        nwb.add_unit_column(name="group", description="name of the neuron group")
        nwb.add_unit_column(name="neuron_index", description="index of the neuron in its group")
    for group, value in spikes.items():
        i, t, n = _spike_arrays(group, value)
        order = np.argsort(t, kind="stable")
        i, t = i[order], t[order]
        for k in range(n):
            nwb.add_unit(spike_times=t[i == k], group=str(group), neuron_index=k)
    for name, value in recordings.get("traces", {}).items():
        t, data, unit = _trace_arrays(name, value)
        nwb.add_acquisition(pynwb.TimeSeries(name=str(name), data=data, unit=unit, timestamps=t))
    with atomic_path(path, suffix=".nwb") as tmp:
        with pynwb.NWBHDF5IO(str(tmp), "w") as io:
            io.write(nwb)
    return Path(path)


def read_spikes(path: str | os.PathLike) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The spikes of an NWB file written by :func:`write_nwb`: group → (indices, times in s)."""
    pynwb = require_pynwb()
    out: dict[str, tuple[list, list]] = {}
    with pynwb.NWBHDF5IO(str(path), "r") as io:
        units = io.read().units
        if units is None:
            return {}
        groups, index = units["group"][:], units["neuron_index"][:]
        for row in range(len(units)):
            times = np.asarray(units["spike_times"][row], dtype=float)
            i, t = out.setdefault(str(groups[row]), ([], []))
            i.append(np.full(times.size, int(index[row])))
            t.append(times)
    result = {}
    for g, (i, t) in out.items():
        i, t = np.concatenate(i), np.concatenate(t)
        order = np.argsort(t, kind="stable")
        result[g] = (i[order], t[order])
    return result
