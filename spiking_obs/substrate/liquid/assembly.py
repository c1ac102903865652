"""Assembly: merge every declared part's drawn connections into one set of named Brian2 objects."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from brian2 import (
    NeuronGroup,
    Synapses,
    amp,
    mV,
    second,
)
from brian2.groups.subgroup import Subgroup

from spiking_obs.errors import ConfigError
from spiking_obs.runtime import connect, rng_for
from spiking_obs.substrate.encoders import (
    INPUT_EQUATIONS,
    INPUT_THRESHOLD,
    AnalogInput,
    GridInput,
    PoissonEventInput,
    PopulationCodeInput,
)
from spiking_obs.substrate.equations import (
    DYNAMIC_SYNAPSE_MODEL,
    DYNAMIC_SYNAPSE_ON_PRE,
    LIF_EQUATIONS,
    LIF_RESET,
    LIF_THRESHOLD,
    STATIC_SYNAPSE_MODEL,
    STATIC_SYNAPSE_ON_PRE,
    LIFConfig,
)
from spiking_obs.substrate.liquid.handles import Substrate

_DYNAMIC_KEYS = ("i", "j", "A", "U", "D", "F", "delay", "exc_syn")
_STATIC_KEYS = ("i", "j", "w", "delay", "exc_syn")


@dataclass
class _Plan:
    """One builder's drawn structure, local indices (neurons from 0, input rows from 0)."""

    prefix: str
    n: int
    n_inputs: int
    neuron_values: dict
    handles: dict
    dynamic: dict
    static: dict
    inputs: dict
    input_synapses: dict
    analog: dict
    rng: Any = None


def _shifted(spec: Mapping[str, list], di: int, dj: int) -> dict:
    out = {k: list(v) for k, v in spec.items()}
    out["i"] = [x + di for x in spec["i"]]
    out["j"] = [x + dj for x in spec["j"]]
    return out


def _merge_specs(specs: Sequence[Mapping[str, list]], keys) -> dict:
    return {k: [x for s in specs for x in s[k]] for k in keys}


def _assemble(prefix: str, cfg: LIFConfig, plans: Sequence[_Plan]) -> Substrate:
    """Create the merged Brian2 objects of the drawn ``plans``, laid out in order: one neuron
    group, one dynamic and one static ``Synapses`` among the neurons, one input group and its
    ``Synapses``; each plan's handles, inputs and analog inputs shifted to its place."""
    n_off = np.cumsum([0] + [p.n for p in plans])
    in_off = np.cumsum([0] + [p.n_inputs for p in plans])
    neurons = _neuron_group(prefix, cfg, plans, int(n_off[-1]))
    handles = [{name: replace(h, start=h.start + int(off), stop=h.stop + int(off),
                              group=Subgroup(neurons, h.start + int(off), h.stop + int(off),
                                             name=f"{p.prefix}_{name}"))
                for name, h in p.handles.items()} for p, off in zip(plans, n_off)]
    dynamic = _dynamic_synapses(neurons, plans, n_off, f"{prefix}_dynamic")
    st = _merge_specs([_shifted(p.static, o, o) for p, o in zip(plans, n_off)], _STATIC_KEYS)
    static = _static_synapses(neurons, neurons, st, f"{prefix}_static")
    inputs, in_handles = _input_group(prefix, plans, in_off)
    ins = _merge_specs([_shifted(p.input_synapses, io, o)
                        for p, o, io in zip(plans, n_off, in_off)], _STATIC_KEYS)
    input_syn = _static_synapses(inputs, neurons, ins, f"{prefix}_input") if inputs else None
    analog = [_analog_inputs(p, neurons, own) for p, own in zip(plans, handles)]

    def substrate(k: int, pfx: str, own: Any) -> Substrate:
        sub = Substrate(pfx, neurons, inputs, dynamic, static, input_syn,
                        handles[k] if k >= 0 else {}, in_handles[k] if k >= 0 else {},
                        analog[k] if k >= 0 else {})
        sub._lif = cfg
        sub._own = own
        sub._rng = plans[k].rng if k >= 0 else None
        return sub

    if len(plans) == 1:
        only = substrate(0, prefix, None)
        only._parts = {prefix: only}
        return only
    whole = substrate(-1, prefix, None)
    whole._parts = {}
    for k, p in enumerate(plans):
        a, b = int(n_off[k]), int(n_off[k + 1])
        own = Subgroup(neurons, a, b, name=f"{p.prefix}_neurons") if b > a else None
        view = whole._parts[p.prefix] = substrate(k, p.prefix, own)
        view._span = (a, b)
        view._input_rows = (int(in_off[k]), int(in_off[k + 1]))
    whole.liquids = {f"{p.prefix}/{n}": h for p, own in zip(plans, handles)
                     for n, h in own.items()}
    return whole


def _neuron_group(prefix: str, cfg: LIFConfig, plans: Sequence[_Plan], n: int) -> NeuronGroup:
    """The one LIF group of every plan's neurons: ``cfg``'s constants, the plans' drawn values."""
    neurons = NeuronGroup(n, LIF_EQUATIONS, threshold=LIF_THRESHOLD, reset=LIF_RESET,
                          refractory="tau_refrac", method="exponential_euler",
                          name=f"{prefix}_neurons", namespace={})
    neurons.tau_m = cfg.tau_m
    neurons.tau_exc = cfg.tau_exc
    neurons.tau_inh = cfg.tau_inh
    neurons.tau_state = cfg.tau_state
    neurons.v_rest = cfg.v_rest
    neurons.v_thresh = cfg.v_thresh
    neurons.v_reset = cfg.v_reset
    neurons.R_in = cfg.r_in
    values = {k: np.concatenate([p.neuron_values[k] for p in plans])
              for k in plans[0].neuron_values}
    neurons.tau_refrac = values["tau_refrac"] * second
    neurons.I_bg = values["I_bg"] * amp
    neurons.v = values["v"] * mV
    for k in ("is_exc", "x", "y", "z"):
        setattr(neurons, k, values[k])
    return neurons


def _dynamic_synapses(neurons: NeuronGroup, plans: Sequence[_Plan], n_off,
                      name: str) -> Synapses | None:
    """The plans' dynamic recurrent synapses as one ``Synapses`` (``None`` if there are none),
    starting with ``u = 0`` and every resource available (``x_res = 1``)."""
    dyn = _merge_specs([_shifted(p.dynamic, o, o) for p, o in zip(plans, n_off)], _DYNAMIC_KEYS)
    if not dyn["i"] or not sum(len(x) for x in dyn["i"]):
        return None
    arr = {k: np.concatenate(v) for k, v in dyn.items()}
    dynamic = Synapses(neurons, neurons, DYNAMIC_SYNAPSE_MODEL, on_pre=DYNAMIC_SYNAPSE_ON_PRE,
                       name=name, namespace={})
    _connect_arrays(dynamic, arr["i"], arr["j"])
    dynamic.A = arr["A"] * amp
    dynamic.U = arr["U"]
    dynamic.D = arr["D"] * second
    dynamic.F = arr["F"] * second
    dynamic.exc_syn = arr["exc_syn"]
    dynamic.delay = arr["delay"] * second
    dynamic.u = 0
    dynamic.x_res = 1
    return dynamic


_INPUT_KINDS = {"events": PoissonEventInput, "population": PopulationCodeInput,
                "grid": GridInput}


def _input_group(prefix: str, plans: Sequence[_Plan], in_off) -> tuple:
    """The one input group of every plan's input rows (``None`` if there are none) and, per
    plan, its input handles (each with its own generator, ``rng_for(seed, "input", name)``)."""
    in_handles: list[dict] = [{} for _ in plans]
    if not int(in_off[-1]):
        return None, in_handles
    inputs = NeuronGroup(int(in_off[-1]), INPUT_EQUATIONS, threshold=INPUT_THRESHOLD,
                         name=f"{prefix}_inputs", namespace={})
    for p, off, own in zip(plans, in_off, in_handles):
        for name, (kind, icfg, a, b, seed) in p.inputs.items():
            own[name] = _INPUT_KINDS[kind](name, inputs, a + int(off), b + int(off), icfg,
                                           rng_for(seed, "input", name))
    return inputs, in_handles


def _analog_inputs(plan: _Plan, neurons: NeuronGroup, handles: dict) -> dict:
    """One plan's analog inputs; each knows the others onto the same liquid (its siblings)."""
    mine = {name: AnalogInput(name, neurons, handles[target], sel, gains)
            for name, (target, sel, gains) in plan.analog.items()}
    for a_in in mine.values():
        a_in._siblings = [o for o in mine.values() if o.liquid.name == a_in.liquid.name]
    return mine


def _pick(indices: np.ndarray, is_exc: np.ndarray, index, what: str):
    """``indices`` and ``is_exc`` restricted to positions ``index`` (None: all), range-checked."""
    if index is None:
        return indices, is_exc
    if np.any(index >= len(indices)):
        raise ConfigError(f"{what}: out of range [0, {len(indices)})")
    return indices[index], is_exc[index]


def _connect_arrays(syn: Synapses, i: np.ndarray, j: np.ndarray) -> None:
    connect(syn, i=np.asarray(i, dtype=np.int32), j=np.asarray(j, dtype=np.int32))
    # the per-synapse arrays set next rely on Brian2 keeping the order of i, j
    if not (np.array_equal(syn.i[:], i) and np.array_equal(syn.j[:], j)):
        raise RuntimeError(f"{syn.name}: Brian2 reordered the synapses given as arrays")


def _static_synapses(source, target, spec: Mapping[str, list], name: str) -> Synapses | None:
    if not spec["i"] or not sum(len(x) for x in spec["i"]):
        return None
    arr = {k: np.concatenate(v) for k, v in spec.items()}
    syn = Synapses(source, target, STATIC_SYNAPSE_MODEL, on_pre=STATIC_SYNAPSE_ON_PRE, name=name,
                   namespace={})
    _connect_arrays(syn, arr["i"], arr["j"])
    syn.w = arr["w"] * amp
    syn.exc_syn = arr["exc_syn"]
    syn.delay = arr["delay"] * second
    return syn
