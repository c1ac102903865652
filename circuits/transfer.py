"""Trained values from one build of a circuit into another build of the same circuit.

A pathway trained in an experiment of its own (Fig 16's reaching circuit, the attractor of
Figs 17–20) lives in Brian2 objects of its own; the agent (:mod:`circuits.agent`) builds the same
pathway as a part of its merged substrate (other names, other row offsets), so Brian2's
name-based ``Network.store``/``restore`` cannot map the one onto the other. Before the circuits'
own setters copy the trained values, the functions here check that the two builds are the same
circuit and name the first difference:

* :func:`check_same_config`: the configs field by field (nested dataclasses followed down);
* :func:`check_same_structure`: the structure, array by array, each build in its part's own
  indices (:func:`substrate_structure`, :func:`reaching_structure`,
  :func:`higher_order_structure`): neuron constants, every synapse onto the part (pre, post,
  weight, short-term-plasticity constants, delay), analog gains, readout connectivity. Two
  builds drawn from the same generator are equal bit for bit, so any difference is a different
  seed, key or builder, never rounding.

Nothing here runs or builds anything.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from spiking_obs.errors import ConfigError

__all__ = ["config_difference", "check_same_config", "substrate_structure",
           "reaching_structure", "higher_order_structure", "check_same_structure"]

#: Per-neuron constants of the LIF substrate (spiking_obs.substrate.equations.LIF_EQUATIONS).
NEURON_CONSTANTS = ("I_bg", "is_exc", "tau_refrac", "v_rest", "v_thresh", "v_reset")
#: Per-synapse constants of the dynamic (Tsodyks–Markram) and the static input synapses.
SYNAPSE_CONSTANTS = {"dynamic": ("A", "U", "D", "F", "exc_syn", "delay"),
                     "input": ("w", "exc_syn", "delay")}


def _equal(a, b) -> bool:
    try:
        return type(a) is type(b) and bool(np.all(np.asarray(a == b)))
    except (TypeError, ValueError):
        return False


def config_difference(got, want, path: str = "") -> tuple[str, object, object] | None:
    """The first field (dotted path from ``path``) where ``got`` and ``want`` differ, with both
    values; ``None`` if they are equal. Nested dataclasses are compared field by field."""
    if (dataclasses.is_dataclass(want) and not isinstance(want, type)
            and type(got) is type(want)):
        for f in dataclasses.fields(want):
            diff = config_difference(getattr(got, f.name), getattr(want, f.name),
                                     f"{path}.{f.name}" if path else f.name)
            if diff is not None:
                return diff
        return None
    return None if _equal(got, want) else (path, got, want)


def check_same_config(who: str, name: str, got, want) -> None:
    """A ConfigError ``who.name`` naming the first differing field, its value and the accepted
    one, unless ``got`` equals ``want``."""
    diff = config_difference(got, want)
    if diff is not None:
        field, value, accepted = diff
        raise ConfigError(f"{who}.{name}: differs from this agent's at {field or 'the config'}: "
                          f"got {value!r}; accepted: {accepted!r} (build the agent with the "
                          f"trained circuit's config)")


def _values(obj, variable: str) -> np.ndarray:
    """A Brian2 variable's values as a float array in SI units (a copy)."""
    return np.array(getattr(obj, variable)[:], dtype=float)


def _input_rows(part) -> np.ndarray:
    """The part's input rows in the order of its inputs (global rows of the input group)."""
    return np.concatenate([np.arange(h.start, h.stop) for h in part.input_handles.values()])


def substrate_structure(part) -> dict[str, np.ndarray]:
    """The structure of a substrate (or a part of a merged one) in its own indices: neuron
    constants of its rows, and of every synapse onto its rows its pre index (a liquid's own row,
    or the position among the part's input rows), post row, and constants."""
    a, b = part.span
    out = {f"neurons.{v}": _values(part.neurons, v)[a:b] for v in NEURON_CONSTANTS}
    for key, syn in (("dynamic", part.dynamic_synapses), ("input", part.input_synapses)):
        if syn is None or (key == "input" and not part.input_handles):
            continue
        j = np.asarray(syn.j[:])
        sel = (j >= a) & (j < b)
        pre = np.asarray(syn.i[:])[sel]
        out[f"{key}.i"] = np.searchsorted(_input_rows(part), pre) if key == "input" else pre - a
        out[f"{key}.j"] = j[sel] - a
        for v in SYNAPSE_CONSTANTS[key]:
            out[f"{key}.{v}"] = _values(syn, v)[sel]
    return out


def reaching_structure(circuit) -> dict[str, np.ndarray]:
    """A :class:`~circuits.reaching.ReachingCircuit`'s structure: the distance liquid
    (:func:`substrate_structure`), its analog input gains and readout connectivity, the fitted
    primitives and which actor synapses learn."""
    d = circuit.distance
    out = {f"distance.{k}": v for k, v in substrate_structure(d.substrate).items()}
    out["distance.input_gains"] = d.input_gains[1]
    out["distance.readout.i"] = np.asarray(d.readout_synapses.i[:])
    out["distance.readout.j"] = np.asarray(d.readout_synapses.j[:])
    out["primitives.alpha"] = np.asarray(circuit.primitives.alpha)
    out["primitives.directions"] = np.asarray(circuit.primitives.directions)
    out["actor.plastic"] = _values(circuit.actor_critic.actor_weights, "plastic")
    return out


def higher_order_structure(circuit) -> dict[str, np.ndarray]:
    """A :class:`~circuits.higher_order.HigherOrderCircuit`'s structure: both liquids and their
    inputs (:func:`substrate_structure`), the attractor's readout connectivity and the analog
    synapses (targets in the part's own rows, gains, push/pull halves, sources)."""
    out = {f"liquids.{k}": v for k, v in substrate_structure(circuit.substrate).items()}
    ro, an = circuit.readout_synapses, circuit.analog_synapses
    out["readout.i"], out["readout.j"] = np.asarray(ro.i[:]), np.asarray(ro.j[:])
    out["analog.j"] = np.asarray(an.j[:])
    for v in ("g_an", "inv", "from_out"):
        out[f"analog.{v}"] = _values(an, v)
    return out


def check_same_structure(who: str, got: dict, want: dict, hint: str = "") -> None:
    """A ConfigError ``who`` naming the first structure array (sorted by name) that differs
    between ``got`` (this build's) and ``want`` (the trained build's), with ``hint`` appended."""
    for name in sorted(set(got) | set(want)):
        g, w = got.get(name), want.get(name)
        if g is None or w is None:
            raise ConfigError(f"{who}: the trained circuit has {'no' if w is None else 'a'} "
                              f"{name!r} where this agent's has {'one' if w is None else 'none'}"
                              f"{hint}")
        if g.shape != w.shape:
            what = f"shape {w.shape}; accepted: {g.shape}"
        elif not np.array_equal(g, w):
            what = f"{int(np.sum(g != w))} of {g.size} values differ"
        else:
            continue
        raise ConfigError(f"{who}: the trained circuit's structure differs from this agent's "
                          f"at {name!r} ({what}){hint}")
