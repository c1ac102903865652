"""Spikes and state-variable traces of a run, written to NWB (Neurodata Without Borders).

:func:`write_nwb` takes what a run recorded, by name::

    write_nwb("run.nwb", {
        "spikes": {"liquid": spike_monitor,               # a Brian2 SpikeMonitor
                   "col3": (i, t),                         # or indices and times (Quantity or s)
                   "readout": (i, t, 40)},                 # with the group's size
        "traces": {"liquid_v": (state_monitor, "v"),       # a StateMonitor and a variable
                   "critic": (t, values, "Hz")}},          # or times (s), (n_t[, n]) values, unit
        record=record)                                     # ID.json's record: config, provenance

Further optional keys describe the experiment the way labs share it:

``"units"``: ``{group: {"pathway": str, "positions": (n, 3), "excitatory": (n,) bool}}``
    extra columns of the units table for that group (:func:`substrate_recordings` fills them from
    a substrate's handles); groups without an entry get pathway ``""``, position NaN, excitatory
    True.
``"intervals"``: ``{"trials" | "blocks" | "rewards" | name: {"start_time": s, "stop_time": s, col: ...}}``
    NWB ``TimeIntervals``: ``trials`` become the file's trials table, the others their own tables.
``"spatial"``: ``{name: (t, values (n_t, 1..3), unit, reference_frame)}``
    ``SpatialSeries`` in a ``Position`` of the ``behavior`` processing module (the hand in
    metres, the arm's joint angles in radians; :func:`arm_recordings` builds both from a state
    history).

Spikes become rows of the NWB **units table** (one per neuron: ``group``, ``neuron_index``,
``pathway``, ``position`` (x, y, z grid coordinates in the neuron's liquid) and ``excitatory``
columns, spike times in seconds; a neuron that never fired keeps its row with no spikes); traces
become **TimeSeries** in the file's acquisition, in SI values with NWB unit names (``volts``,
``amperes``, ``seconds``, ...) and explicit timestamps. ``session_start_time`` is the run's start
(``provenance.started_at``). The run's settings, parameters, metrics and provenance are stored as
JSON in the file's ``notes`` (NWB has no free-form metadata field without an extension), the title
as ``session_description``. :func:`read_spikes` reads the units table back; :func:`to_neo` turns a
file (or recordings) into Neo spike trains for Elephant (``pip install 'spiking-obs[neo]'``).
Needs ``pynwb`` (``pip install 'spiking-obs[nwb]'``).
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

__all__ = ["write_nwb", "read_spikes", "require_pynwb", "substrate_recordings", "arm_recordings",
           "merge_recordings", "to_neo", "validate_nwb", "RECORDING_KEYS", "nwb_unit"]

#: The keys a recordings mapping may have (see the module docstring).
RECORDING_KEYS = ("spikes", "units", "traces", "intervals", "spatial")
#: Brian2 / SI unit symbols → the unit names NWB files use.
_NWB_UNITS = {"V": "volts", "A": "amperes", "s": "seconds", "Hz": "hertz", "m": "meters",
              "rad": "radians", "S": "siemens", "ohm": "ohms", "N": "newtons", "1": "n.a."}


def nwb_unit(unit: str) -> str:
    """The NWB name of a unit symbol (``"V"`` → ``"volts"``; unknown symbols unchanged)."""
    return _NWB_UNITS.get(str(unit).strip(), str(unit).strip())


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


def _start_time(record: Mapping[str, Any]) -> datetime.datetime:
    """The run's start (``provenance.started_at``), else now; always timezone-aware."""
    text = (record.get("provenance") or {}).get("started_at")
    try:
        start = datetime.datetime.fromisoformat(text) if text else None
    except (TypeError, ValueError):
        start = None
    start = start or datetime.datetime.now(datetime.UTC)
    return start if start.tzinfo else start.replace(tzinfo=datetime.UTC)


def _nwbfile(pynwb, record: Mapping[str, Any]):
    start = _start_time(record)
    key = f"spiking-obs/{record.get('id', 'run')}/{record.get('settings')}/{start.isoformat()}"
    meta = {k: record[k] for k in ("id", "title", "quick", "settings", "params", "metrics",
                                   "provenance") if k in record}
    from pynwb.file import Subject

    seed = (record.get("provenance") or {}).get("seed")
    subject = Subject(subject_id=f"spiking_obs-{record.get('id', 'run')}-seed-{seed}",
                      species="in silico", description="a simulated spiking agent with a two-link "
                      "arm (the Hourdakis & Trahanias model), not an animal")
    return pynwb.NWBFile(
        subject=subject,
        session_description=str(record.get("title") or record.get("id") or "spiking_obs run"),
        identifier=str(uuid.uuid5(uuid.NAMESPACE_URL, key)),
        session_start_time=start,
        experiment_description=f"spiking_obs reproduction {record.get('id', '')}".strip(),
        notes=json.dumps(to_jsonable(meta), allow_nan=False),
        source_script="spiking_obs " + str(record.get("provenance", {}).get("package_version", "")),
        source_script_file_name="spiking_obs")


def _unit_columns(group: str, n: int, meta: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """The ``pathway``/``position``/``excitatory`` columns of ``n`` neurons of ``group``."""
    positions = np.asarray(meta.get("positions", np.full((n, 3), np.nan)), dtype=float)
    excitatory = np.asarray(meta.get("excitatory", np.ones(n, bool)), dtype=bool)
    if positions.shape != (n, 3) or excitatory.shape != (n,):
        raise ConfigError(f"export units[{group!r}]: expected positions ({n}, 3) and excitatory "
                          f"({n},), got {positions.shape} and {excitatory.shape}")
    return {"pathway": np.full(n, str(meta.get("pathway", "")), dtype=object),
            "position": positions, "excitatory": excitatory}


def _time_args(t: np.ndarray) -> dict[str, Any]:
    """``starting_time`` and ``rate`` for regularly sampled times (what NWB recommends), else
    ``timestamps``."""
    if t.size > 2:
        step = np.diff(t)
        if step[0] > 0 and np.allclose(step, step[0], rtol=1e-9, atol=0.0):
            return {"starting_time": float(t[0]), "rate": float(1.0 / step[0])}
    return {"timestamps": t}


def _add_units(pynwb, nwb, spikes: Mapping[str, Any], units: Mapping[str, Any]) -> None:
    import brian2

    unknown = sorted(set(units) - set(spikes))
    if unknown:
        raise ConfigError(f"export units: {unknown} have no spikes entry; known: {sorted(spikes)}")
    if not spikes:
        return
    nwb.units = pynwb.misc.Units(name="units", description="every recorded neuron",
                                 resolution=float(brian2.defaultclock.dt / brian2.second))
    for name, text in (("group", "name of the neuron group"),
                       ("neuron_index", "index of the neuron in its group"),
                       ("pathway", "the model's pathway the group belongs to"),
                       ("position", "grid coordinates (x, y, z) of the neuron in its liquid "
                                    "(columns: index in layer, 0, layer); NaN if none"),
                       ("excitatory", "True for an excitatory neuron, False for an inhibitory one")):
        nwb.add_unit_column(name=name, description=text)
    for group, value in spikes.items():
        i, t, n = _spike_arrays(group, value)
        order = np.argsort(t, kind="stable")
        i, t = i[order], t[order]
        cols = _unit_columns(group, n, units.get(group, {}))
        for k in range(n):
            nwb.add_unit(spike_times=t[i == k], group=str(group), neuron_index=k,
                         pathway=cols["pathway"][k], position=cols["position"][k].tolist(),
                         excitatory=bool(cols["excitatory"][k]))


def _add_intervals(pynwb, nwb, intervals: Mapping[str, Mapping[str, Any]]) -> None:
    for name, table in intervals.items():
        start = np.asarray(table.get("start_time", []), dtype=float)
        stop = np.asarray(table.get("stop_time", []), dtype=float)
        extra = {k: np.asarray(v) for k, v in table.items() if k not in ("start_time", "stop_time")}
        if start.shape != stop.shape or start.ndim != 1 or np.any(stop < start) or any(
                v.shape[:1] != start.shape for v in extra.values()):
            raise ConfigError(f"export intervals[{name!r}]: expected start_time <= stop_time (s) "
                              f"and columns of one value per interval, got {start.shape} starts, "
                              f"{stop.shape} stops, columns {({k: v.shape for k, v in extra.items()})}")
        order = np.argsort(start, kind="stable")   # NWB: intervals in ascending start time
        if np.any(order != np.arange(start.size)):
            # a network restored to an earlier time, or two networks of one run, record
            # overlapping times: the rows go in time order and keep their recorded index
            # (what a "trial" column of another table refers to)
            start, stop = start[order], stop[order]
            extra = {"recorded_index": order, **{k: v[order] for k, v in extra.items()}}
        if name == "trials":
            for col in extra:
                nwb.add_trial_column(name=col, description=f"{col} of each trial")
            add = nwb.add_trial
        else:
            ti = pynwb.epoch.TimeIntervals(name=str(name), description=f"the run's {name}")
            for col in extra:
                ti.add_column(name=col, description=f"{col} of each interval")
            nwb.add_time_intervals(ti)
            add = ti.add_interval
        for k in range(start.size):
            add(start_time=float(start[k]), stop_time=float(stop[k]),
                **{c: v[k].item() if hasattr(v[k], "item") else v[k] for c, v in extra.items()})


def _add_spatial(pynwb, nwb, spatial: Mapping[str, Any]) -> None:
    if not spatial:
        return
    from pynwb.behavior import Position, SpatialSeries

    series = []
    for name, value in spatial.items():
        if not (isinstance(value, (tuple, list)) and len(value) == 4):
            raise ConfigError(f"export spatial[{name!r}]: expected (t, values, unit, "
                              f"reference_frame), got {type(value).__name__}")
        t, data, unit, frame = value
        t, data = _seconds(t), np.asarray(data, dtype=float)
        if data.ndim == 1:
            data = data[:, None]
        if data.shape[:1] != t.shape or not 1 <= data.shape[1] <= 3:
            raise ConfigError(f"export spatial[{name!r}]: {t.size} times for values of shape "
                              f"{data.shape}; expected (n_t, 1..3)")
        series.append(SpatialSeries(name=str(name), data=data, unit=nwb_unit(unit),
                                    reference_frame=str(frame), **_time_args(t),
                                    description=f"{name} ({nwb_unit(unit)})"))
    behavior = nwb.create_processing_module(name="behavior",
                                            description="the arm: hand position and joint angles")
    behavior.add(Position(spatial_series=series))


def write_nwb(path: str | os.PathLike, recordings: Mapping[str, Mapping[str, Any]], *,
              record: Mapping[str, Any] | None = None) -> Path:
    """Write ``recordings`` (see the module docstring) to an NWB file, atomically.

    Parameters
    ----------
    path : path
        The file to write.
    recordings : mapping
        ``{"spikes": ..., "units": ..., "traces": ..., "intervals": ..., "spatial": ...}``; every
        key is optional.
    record : mapping, optional
        The run's ``ID.json`` content (id, title, settings, params, provenance), stored in the
        file's metadata; its ``provenance.started_at`` is the session start.

    Returns
    -------
    Path
        ``path``.
    """
    pynwb = require_pynwb()
    unknown = set(recordings) - set(RECORDING_KEYS)
    if unknown:
        raise ConfigError(f"export recordings: unknown key(s) {sorted(unknown)}; "
                          f"known: {', '.join(map(repr, RECORDING_KEYS))}")
    nwb = _nwbfile(pynwb, record or {})
    _add_units(pynwb, nwb, recordings.get("spikes", {}), recordings.get("units", {}))
    for name, value in recordings.get("traces", {}).items():
        t, data, unit = _trace_arrays(name, value)
        nwb.add_acquisition(pynwb.TimeSeries(name=str(name), data=data, unit=nwb_unit(unit),
                                             description=f"{name} (SI values)", **_time_args(t)))
    _add_intervals(pynwb, nwb, recordings.get("intervals", {}))
    _add_spatial(pynwb, nwb, recordings.get("spatial", {}))
    with atomic_path(path, suffix=".nwb") as tmp:
        with pynwb.NWBHDF5IO(str(tmp), "w") as io:
            io.write(nwb)
    return Path(path)


def substrate_recordings(substrate, monitor, pathway: str, names=None, prefix: str = ""):
    """``{"spikes", "units"}`` of a substrate's liquids and columns from a ``SpikeMonitor`` on it.

    Parameters
    ----------
    substrate : spiking_obs.substrate.liquid.Substrate
        The built substrate (or a part of a merged one).
    monitor : brian2.SpikeMonitor
        A monitor on the substrate's neurons (or a subgroup of them).
    pathway : str
        The pathway's name, written into every unit's ``pathway`` column (``"reward"``).
    names : sequence of str, optional
        The liquids/columns to take (default: all of them).
    prefix : str
        Put before each group name (``"distance_"``), to keep groups of several pathways apart.
    """
    names = list(substrate.liquids) if names is None else list(names)
    out = {"spikes": {}, "units": {}}
    for name in names:
        handle = substrate[name]
        i, t = handle.spikes(monitor)
        out["spikes"][prefix + name] = (i, t, handle.size)
        out["units"][prefix + name] = {"pathway": pathway, "positions": handle.positions,
                                       "excitatory": handle.is_excitatory}
    return out


def arm_recordings(t, states, hand, frame: str = "shoulder at the origin, x to the right, "
                                                 "y forward, horizontal plane") -> dict:
    """``{"spatial", "traces"}`` of an arm's history: the hand (m) and the joint angles (rad) as
    spatial series, the joint speeds (rad/s) as a trace.

    ``t``: times (s), ``states``: ``(n_t, 4)`` ``(q1, q2, dq1, dq2)``, ``hand``: ``(n_t, 2)`` (m).
    """
    t = _seconds(t)
    states, hand = np.asarray(states, dtype=float), np.asarray(hand, dtype=float)
    return {"spatial": {"hand": (t, hand, "m", frame),
                        "arm_joint_angles": (t, states[:, :2], "rad",
                                             "joint angles (shoulder, elbow) of the two-link arm")},
            "traces": {"arm_joint_speeds": (t, states[:, 2:], "rad/s")}}


def merge_recordings(*parts: Mapping[str, Mapping[str, Any]]) -> dict:
    """One recordings mapping from several (a name given twice is an error)."""
    out: dict[str, dict] = {}
    for part in parts:
        for key, entries in part.items():
            into = out.setdefault(key, {})
            twice = sorted(set(into) & set(entries))
            if twice:
                raise ConfigError(f"merge_recordings: {key} {twice} given twice")
            into.update(entries)
    return out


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


def to_neo(source, t_stop: float | None = None) -> list:
    """Neo spike trains of an NWB file written by :func:`write_nwb`, or of a recordings mapping.

    Parameters
    ----------
    source : path or mapping
        An ``ID.nwb`` (or any file of :func:`write_nwb`), or ``{"spikes": ...}`` recordings.
    t_stop : float, optional
        End of every train (s); default: the last spike of the run plus 1 ms.

    Returns
    -------
    list of neo.SpikeTrain
        One per neuron, in seconds, with ``annotations`` ``group`` and ``neuron_index`` (Elephant's
        statistics, e.g. ``elephant.statistics.cv(elephant.statistics.isi(train))``, take them).
        Needs ``neo`` (``pip install 'spiking-obs[neo]'``).
    """
    try:
        import neo
        import quantities as pq
    except ImportError:
        raise ReproductionError("to_neo needs neo: pip install 'spiking-obs[neo]'") from None
    if isinstance(source, Mapping):
        groups = {}
        for group, value in source.get("spikes", {}).items():
            i, t, n = _spike_arrays(group, value)
            groups[group] = (i, t, n)
    else:
        groups = {g: (i, t, int(i.max()) + 1 if i.size else 0)
                  for g, (i, t) in read_spikes(source).items()}
        groups.update(_group_sizes(source, groups))
    last = max((float(t.max()) for _, t, _ in groups.values() if t.size), default=0.0)
    stop = last + 1e-3 if t_stop is None else float(t_stop)
    trains = []
    for group, (i, t, n) in groups.items():
        for k in range(n):
            trains.append(neo.SpikeTrain(t[i == k] * pq.s, t_stop=stop * pq.s, t_start=0 * pq.s,
                                         name=f"{group}[{k}]", group=str(group), neuron_index=k))
    return trains


def _group_sizes(path, groups) -> dict:
    """Groups with their full size from the units table (silent neurons included)."""
    pynwb = require_pynwb()
    with pynwb.NWBHDF5IO(str(path), "r") as io:
        units = io.read().units
        names = list(units["group"][:]) if units is not None else []
    sizes = {g: names.count(g) for g in set(names)}
    return {g: (groups.get(g, (np.zeros(0, int), np.zeros(0)))[0],
                groups.get(g, (np.zeros(0, int), np.zeros(0)))[1], n) for g, n in sizes.items()}


#: NWB Inspector checks that do not apply to a simulation: its subject is an in-silico agent,
#: which has no age, sex or Latin species name.
INSPECTOR_SKIP = ("check_subject_age", "check_subject_sex", "check_subject_species_form")


def validate_nwb(path: str | os.PathLike, inspector: bool = True) -> list[str]:
    """Problems of an NWB file: pynwb's schema validator and, where it is installed and
    ``inspector`` is set, NWB Inspector's critical messages and best-practice violations
    (except :data:`INSPECTOR_SKIP`).

    Returns one line per problem (empty: the file is valid).
    """
    pynwb = require_pynwb()
    found = pynwb.validate(path=str(path))
    errors = found[0] if isinstance(found, tuple) else found
    lines = [f"pynwb: {e}" for e in errors]
    if inspector:
        try:
            from nwbinspector import Importance, inspect_nwbfile
        except ImportError:
            return lines
        serious = {Importance.CRITICAL, Importance.BEST_PRACTICE_VIOLATION}
        lines += [f"nwbinspector {m.importance.name}: {m.check_function_name}: {m.message} "
                  f"({m.object_type} {m.object_name})"
                  for m in inspect_nwbfile(nwbfile_path=str(path), ignore=list(INSPECTOR_SKIP))
                  if m.importance in serious]
    return lines
