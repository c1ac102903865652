"""Handles to the parts of a built substrate: a liquid's index range, and the merged Brian2 objects."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from brian2 import (
    NeuronGroup,
    Quantity,
    SpikeMonitor,
    StateMonitor,
    Synapses,
    amp,
    mV,
    second,
)
from brian2.groups.subgroup import Subgroup

from spiking_obs.config import (
    check_int,
)
from spiking_obs.errors import ConfigError
from spiking_obs.ranges import IndexRange
from spiking_obs.runtime import rng_for
from spiking_obs.substrate.encoders import (
    AnalogInput,
)
from spiking_obs import recording
from spiking_obs.substrate.equations import (
    LIFConfig,
)


@dataclass(frozen=True)
class LiquidHandle(IndexRange):
    """One named liquid, column or column layer inside the merged neuron group.

    Attributes
    ----------
    name : str
        The declared name (layers: ``"<column>[k]"``).
    kind : str
        ``"liquid"``, ``"column"`` or ``"layer"``.
    start, stop : int
        Its index range ``[start, stop)`` in :attr:`Substrate.neurons`.
    positions : numpy.ndarray, shape (size, 3)
        Grid coordinates (columns: ``(index in layer, 0, layer)``).
    is_excitatory : numpy.ndarray of bool, shape (size,)
    group : brian2.Subgroup or None
        A view on the neurons (monitor it, read ``group.trace``, ``group.v``, ...).
    n_layers, width : int
        Columns only (0 otherwise).
    """

    name: str
    kind: str
    start: int
    stop: int
    positions: np.ndarray = field(repr=False)
    is_excitatory: np.ndarray = field(repr=False)
    group: Any = field(default=None, repr=False)
    n_layers: int = 0
    width: int = 0

    def layer(self, k: int) -> LiquidHandle:
        """Layer ``k`` (0-based) of a column, as its own handle (its ``group`` is ``None``:
        use ``slice``/``spikes``)."""
        if self.kind != "column":
            raise ConfigError(f"{self.name!r} is a {self.kind}, not a column: it has no layers")
        k = check_int(f"LiquidHandle({self.name})", "layer", k, minimum=0,
                      maximum=self.n_layers - 1)
        lo = self.start + k * self.width
        sl = slice(k * self.width, (k + 1) * self.width)
        return LiquidHandle(f"{self.name}[{k}]", "layer", lo, lo + self.width,
                            self.positions[sl], self.is_excitatory[sl], None, 0, self.width)

    def layers(self) -> list[LiquidHandle]:
        """Every layer of a column, bottom (layer 1, index 0) first."""
        return [self.layer(k) for k in range(self.n_layers)]

    def spikes(self, monitor) -> tuple[np.ndarray, Quantity]:
        """This range's spikes from a ``SpikeMonitor`` on the merged group (or a subgroup of it).

        Returns
        -------
        (i, t) : (numpy.ndarray of int, Quantity)
            Local indices (0 … size-1) and spike times.
        """
        offset = getattr(monitor.source, "start", 0) if isinstance(monitor.source, Subgroup) else 0
        gi = np.asarray(monitor.i[:]) + offset
        sel = (gi >= self.start) & (gi < self.stop)
        return gi[sel] - self.start, monitor.t[sel]


@dataclass
class Substrate:
    """The built substrate: merged Brian2 objects and per-name handles.

    Use ``substrate["name"]`` (or :meth:`liquid`) for a liquid/column handle and :meth:`input` for
    an input handle. Put :attr:`objects` in your ``Network``; the substrate never runs anything.
    """

    prefix: str
    neurons: NeuronGroup
    inputs: NeuronGroup | None
    dynamic_synapses: Synapses | None
    static_synapses: Synapses | None
    input_synapses: Synapses | None
    liquids: dict[str, LiquidHandle]
    input_handles: dict[str, Any]
    analog_inputs: dict[str, AnalogInput]

    @property
    def objects(self) -> list:
        """Every Brian2 object to add to a ``Network`` (``None`` parts left out).

        While a :func:`spiking_obs.recording.session` is open (``reproduce --export nwb``) a root
        substrate adds its export ``SpikeMonitor``, so the run's spikes can be written to NWB.
        """
        objects = [o for o in (self.neurons, self.inputs, self.dynamic_synapses,
                               self.static_synapses, self.input_synapses) if o is not None]
        rec = recording.active()
        if rec is not None and self._span is None:
            objects.append(rec.monitor_for(self))
        return objects

    @property
    def own_neurons(self):
        """This substrate's neurons: :attr:`neurons` itself, or for a :meth:`part` of a merged
        substrate the ``Subgroup`` of its rows (named ``f"{part}_neurons"``; ``None`` for a part
        of inputs only)."""
        return self.neurons if self._span is None else self._own

    @property
    def rng(self) -> np.random.Generator | None:
        """The generator that drew this substrate (its builder's, as the build left it): a
        pathway that draws more structure after its substrate continues from it, so its draws
        are the same whether the substrate was built alone or as a part of a merged one."""
        return self._rng

    @property
    def span(self) -> tuple[int, int]:
        """``(start, stop)`` of :attr:`own_neurons` in :attr:`neurons`."""
        return (0, len(self.neurons)) if self._span is None else self._span

    def part(self, prefix: str) -> Substrate:
        """The view of part ``prefix`` of a merged substrate (:class:`MergedSubstrateBuilder`):
        the same Brian2 objects, that part's handles (global indices). A substrate built by
        one :class:`SubstrateBuilder` is its own only part."""
        try:
            return self._parts[prefix]
        except KeyError:
            raise ConfigError(f"Substrate({self.prefix}).part: no part {prefix!r}; known: "
                              f"{sorted(self._parts)}") from None

    def __getitem__(self, name: str) -> LiquidHandle:
        return self.liquid(name)

    def liquid(self, name: str) -> LiquidHandle:
        """The handle of liquid or column ``name``."""
        try:
            return self.liquids[name]
        except KeyError:
            raise ConfigError(f"Substrate({self.prefix}): no liquid or column {name!r}; known: "
                              f"{sorted(self.liquids)}") from None

    def input(self, name: str):
        """The handle of input ``name`` (Poisson events, population code, grid or analog)."""
        if name in self.input_handles:
            return self.input_handles[name]
        if name in self.analog_inputs:
            return self.analog_inputs[name]
        raise ConfigError(f"Substrate({self.prefix}): no input {name!r}; known: "
                          f"{sorted(self.input_handles) + sorted(self.analog_inputs)}")

    def spike_monitor(self, name: str = "spikes", liquid: str | None = None) -> SpikeMonitor:
        """A ``SpikeMonitor`` named ``f"{prefix}_{name}"`` on every substrate neuron (or on one
        liquid's subgroup). Split it per liquid with :meth:`LiquidHandle.spikes`."""
        source = self.own_neurons if liquid is None else self.liquid(liquid).group
        return SpikeMonitor(source, name=f"{self.prefix}_{name}")

    def input_spike_monitor(self, name: str = "input_spikes") -> SpikeMonitor:
        """A ``SpikeMonitor`` named ``f"{prefix}_{name}"`` on the merged input group."""
        if self.inputs is None:
            raise ConfigError(f"Substrate({self.prefix}): no inputs were declared")
        return SpikeMonitor(self.inputs, name=f"{self.prefix}_{name}")

    def state_monitor(self, variables, liquid: str | None = None, name: str = "states",
                      dt=None) -> StateMonitor:
        """A ``StateMonitor`` named ``f"{prefix}_{name}"`` recording ``variables`` of one liquid
        (global indices ``liquid.indices``; row ``k`` is the liquid's neuron ``k``).

        A ``dt`` other than the default clock's adds a second clock (+3–5 µs per step).
        """
        if liquid is not None:
            record = self.liquid(liquid).indices
        else:
            record = True if self._span is None else np.arange(*self.span)
        kw = {} if dt is None else {"dt": dt}
        return StateMonitor(self.neurons, variables, record=record, name=f"{self.prefix}_{name}",
                            **kw)

    def reset_potentials(self, rng: np.random.Generator | int) -> np.ndarray:
        """The membrane potentials (mV floats, this substrate's own rows) that
        :meth:`reset_state` writes, drawn from ``rng`` exactly as it draws them: uniform in the
        LIF config's init range, columns at rest. Writes nothing (the standalone engine passes
        them to a run as ``run_args``)."""
        rng = rng_for(rng, "reset", name="Substrate.reset_state.rng")
        cfg = self._lif
        a, b = self.span
        lo, hi = float(cfg.v_init_low / mV), float(cfg.v_init_high / mV)
        v = rng.uniform(lo, hi, size=b - a)
        for h in self.liquids.values():
            if h.kind == "column":  # delay lines restart at rest, as when built
                rows = slice(h.start - a, h.stop - a)
                v[rows] = np.asarray((cfg.v_rest + cfg.r_in * self.neurons.I_bg[h.slice])
                                     / mV, dtype=float)
        return v

    def reset_state(self, rng: np.random.Generator | int) -> None:
        """Start a new trial without rebuilding: redraw liquid membrane potentials (uniform in the
        LIF config's init range; columns at rest), zero currents, traces and event windows, refill
        synaptic resources (u = 0, x = 1). Weights and analog input values are untouched (unlike
        ``Network.restore()``, which also rolls back learned weights).

        ``rng`` (a Generator or an int seed) draws the potentials; it is required so that every
        trial is reproducible.
        """
        v = self.reset_potentials(rng)
        a, b = self.span
        own = slice(a, b)
        if self._span is None:
            self.neurons.v = v * mV
            self.neurons.I_exc = 0 * amp
            self.neurons.I_inh = 0 * amp
            self.neurons.trace = 0
        else:
            self.neurons.v[own] = v * mV
            self.neurons.I_exc[own] = 0 * amp
            self.neurons.I_inh[own] = 0 * amp
            self.neurons.trace[own] = 0
        if self.dynamic_synapses is not None:
            if self._span is None:
                self.dynamic_synapses.u = 0
                self.dynamic_synapses.x_res = 1
            else:
                pre = np.asarray(self.dynamic_synapses.i[:])
                mine = np.flatnonzero((pre >= a) & (pre < b))
                self.dynamic_synapses.u[mine] = 0
                self.dynamic_synapses.x_res[mine] = 1
        if self.inputs is not None:
            rows = slice(None) if self._span is None else slice(*self._input_rows)
            self.inputs.event_start[rows] = 0 * second
            self.inputs.event_stop[rows] = 0 * second

    _lif: LIFConfig = field(default_factory=LIFConfig, repr=False)
    _own: Any = field(default=None, repr=False)
    _span: tuple | None = field(default=None, repr=False)
    _rng: Any = field(default=None, repr=False)
    _parts: dict = field(default_factory=dict, repr=False)
    _input_rows: tuple = field(default=(0, 0), repr=False)


