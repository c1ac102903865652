"""Liquids, liquid columns and their inputs, merged into a handful of Brian2 objects.

Brian2's cost is per object per time step (docs/performance.md §1), so every liquid and column that shares
the LIF model of :mod:`spiking_obs.models` lives in **one** ``NeuronGroup``, each as a named,
contiguous index range with its own 3-D grid positions; all dynamic recurrent synapses are **one**
``Synapses`` object, all static ("analog") synapses between substrate neurons (column layers,
liquid → liquid projections) another, all input neurons **one** Poisson ``NeuronGroup`` and all
input synapses **one** more. A full agent (six liquids, two columns, its inputs) is five objects.

Connectivity and parameters are drawn with a :class:`numpy.random.Generator` and passed to Brian2
as index/value arrays, so the network is identical on every codegen target.

Usage
-----
Declare, then build::

    from spiking_obs.liquid import SubstrateBuilder, LiquidConfig, ColumnConfig
    from spiking_obs.encoders import PoissonEventConfig

    b = SubstrateBuilder("agent", rng=rng_for(seed, "substrate"))
    b.add_liquid("attractor", LiquidConfig(shape=(5, 5, 5)))
    b.add_column("col_stim", ColumnConfig(n_layers=10, width=10))
    b.add_poisson_events("stim", 5, PoissonEventConfig(rate_on=100 * Hz))
    b.connect("stim", "col_stim", layer=0, p=1.0, weight=18 * nA)
    b.add_analog_input("drive", "attractor", gain=2 * nA, fraction=0.5)
    sub = b.build()
    net = Network(sub.objects, sub.spike_monitor())
    sub.input("stim").set_event(100 * ms, 150 * ms)
    sub["attractor"].group          # Subgroup view (monitor it, read .trace)
    sub["col_stim"].layer(3).slice  # indices of layer 4 in sub.neurons

Several pathways, each drawn as its own builder would draw it, in the same five objects::

    m = MergedSubstrateBuilder("agent")
    declare_pathway_a(m.part("a", rng_for(seed, "a")))      # add_liquid, connect, ... as above
    declare_pathway_b(m.part("b", rng_for(seed, "b")))
    sub = m.build()
    sub.part("a")["liquid"].group                               # Subgroup "a_liquid"

Ports (Brian2 objects of a :class:`Substrate`; every name is ``f"{prefix}_<part>"``)
-----------------------------------------------------------------------------------
``neurons`` (``_neurons``)
    Every liquid and column neuron. Variables to monitor/read: ``v``, ``I_exc``, ``I_inh``,
    ``I_ext`` (analog input current, written by :class:`~spiking_obs.encoders.AnalogInput`),
    ``trace`` (liquid state, exp(-t/30 ms)-filtered spikes), ``is_exc``, ``x``, ``y``, ``z``.
``inputs`` (``_inputs``)
    Every Poisson input neuron; ``rate_base``, ``rate_event``, ``event_start``, ``event_stop``.
``dynamic_synapses`` (``_dynamic``), ``static_synapses`` (``_static``), ``input_synapses``
(``_input``)
    ``None`` where nothing of that kind was declared.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from brian2 import (NeuronGroup, Quantity, SpikeMonitor, StateMonitor, Synapses, amp, defaultclock,
                    mV, ms, nA, second)
from brian2.groups.subgroup import Subgroup

from .config import (check_delay, check_int, check_number, check_probability, check_quantity,
                     quantity_field)
from .encoders import (AnalogInput, GridInput, GridInputConfig, PoissonEventConfig,
                       PoissonEventInput, PopulationCodeConfig, PopulationCodeInput,
                       INPUT_EQUATIONS, INPUT_THRESHOLD)
from .errors import ConfigError
from .ranges import IndexRange
from .models import (CONNECTION_TYPES, DYNAMIC_SYNAPSE_MODEL, DYNAMIC_SYNAPSE_ON_PRE,
                     INPUT_WEIGHT_EXC, LIF_EQUATIONS, LIF_RESET, LIF_THRESHOLD,
                     STATIC_SYNAPSE_MODEL, STATIC_SYNAPSE_ON_PRE, DynamicSynapseConfig, LIFConfig,
                     draw_amplitudes, draw_positive)
from .runtime import rng_for

__all__ = [
    "LiquidConfig",
    "ColumnConfig",
    "LiquidHandle",
    "Substrate",
    "SubstrateBuilder",
    "MergedSubstrateBuilder",
    "grid_positions",
    "lambda_connectivity",
    "draw_dynamic_synapses",
]



# --------------------------------------------------------------------------------------------
# Configurations
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class LiquidConfig:
    """A recurrent liquid on a 3-D grid with λ-connectivity and dynamic synapses.

    Attributes
    ----------
    shape : (int, int, int)
        Grid size; 5 × 5 × 5 = 125 neurons by default (the higher-order liquids).
    inhibitory_fraction : float
        Fraction of inhibitory neurons, drawn at random positions (0.2).
    synapses : DynamicSynapseConfig
        Per-type U, D, F, A, C, delays, λ (Maass 2002 defaults).
    i_background : (Quantity, Quantity) or None
        Range of the uniform background current of this liquid's neurons; ``None`` uses the
        substrate's :class:`~spiking_obs.models.LIFConfig` range ([13.5, 14.5] nA).
    """

    shape: tuple[int, int, int] = (5, 5, 5)
    inhibitory_fraction: float = 0.2
    synapses: DynamicSynapseConfig = field(default_factory=DynamicSynapseConfig)
    i_background: tuple | None = None

    def __post_init__(self):
        if not isinstance(self.shape, (tuple, list)) or len(self.shape) != 3:
            raise ConfigError(f"LiquidConfig.shape: expected three integers, got {self.shape!r}")
        for k, s in enumerate(self.shape):
            check_int(self, f"shape[{k}]", s, minimum=1)
        object.__setattr__(self, "shape", tuple(int(s) for s in self.shape))
        check_probability(self, "inhibitory_fraction", self.inhibitory_fraction)
        if not isinstance(self.synapses, DynamicSynapseConfig):
            raise ConfigError(f"LiquidConfig.synapses: expected a DynamicSynapseConfig, got "
                              f"{self.synapses!r}")
        _check_background(self, self.i_background)

    @property
    def size(self) -> int:
        """Number of neurons."""
        return int(np.prod(self.shape))


@dataclass(frozen=True)
class ColumnConfig:
    """A liquid column: feedforward layers of excitatory neurons joined by static synapses.

    Column neurons start at their resting potential ``R_in · I_bg`` (liquids start uniformly in
    [13.5, 15] mV, as in Maass 2002), so a column is silent until an input arrives.

    Layer ``k`` projects to layer ``k + 1`` with probability ``p_connect`` per pair, weight
    ``weight`` (s.d. ``weight_cv``·weight, gamma) and delay ``layer_delay``, so an event entering
    layer 1 travels up the column, one layer per ``layer_delay`` plus the membrane's latency.

    Attributes
    ----------
    n_layers : int
        Number of layers (10).
    width : int
        Neurons per layer (10).
    layer_delay : Quantity (time)
        Synaptic delay added by each layer (5 ms).
    p_connect : float
        Probability of a connection from a neuron to one of the next layer (1.0: all to all).
    weight : Quantity (current) or None
        Mean PSC amplitude of a column synapse. ``None`` (default) gives ``50 nA / width``
        (5 nA for width 10, 0.39 mV per spike): a full layer volley drives the next layer ~4 mV,
        well above the 1.5–2 mV it needs, while a stray packet of two or three spikes dies out.
        The column is then a synfire chain with a threshold, at any width.
    weight_cv : float
        s.d./mean of the weights (0.2).
    i_background : (Quantity, Quantity) or None
        Range of the uniform background current, default [13.0, 13.5] nA: 1.5–2 mV below
        threshold, so a column is silent, a lone baseline input spike (18 nA → 1.4 mV) dies out
        and only coincident input (an event, a volley from the layer below) propagates.
        ``None`` uses the substrate's LIF range.
    """

    n_layers: int = 10
    width: int = 10
    layer_delay: Any = quantity_field(5 * ms)
    p_connect: float = 1.0
    weight: Any = None
    weight_cv: float = 0.2
    i_background: tuple | None = quantity_field((13.0 * nA, 13.5 * nA))

    def __post_init__(self):
        check_int(self, "n_layers", self.n_layers, minimum=1)
        check_int(self, "width", self.width, minimum=1)
        check_quantity(self, "layer_delay", self.layer_delay, second, nonnegative=True)
        check_probability(self, "p_connect", self.p_connect)
        if self.weight is not None:
            check_quantity(self, "weight", self.weight, amp)
        check_number(self, "weight_cv", self.weight_cv, low=0.0)
        _check_background(self, self.i_background)

    @property
    def size(self) -> int:
        """Number of neurons."""
        return self.n_layers * self.width

    @property
    def synapse_weight(self):
        """The mean weight in force (``weight`` or ``50 nA / width``)."""
        return 50 * nA / self.width if self.weight is None else self.weight


def _check_background(owner, value) -> None:
    if value is None:
        return
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ConfigError(f"{type(owner).__name__}.i_background: expected (low, high) currents or "
                          f"None, got {value!r}")
    check_quantity(owner, "i_background[0]", value[0], amp)
    check_quantity(owner, "i_background[1]", value[1], amp)
    if value[1] < value[0]:
        raise ConfigError(f"{type(owner).__name__}.i_background: need low <= high, got {value!r}")


# --------------------------------------------------------------------------------------------
# Pure structure (numpy only)
# --------------------------------------------------------------------------------------------

def grid_positions(shape: Sequence[int]) -> np.ndarray:
    """Integer grid coordinates of a liquid, shape ``(prod(shape), 3)``, C order."""
    a, b, c = (int(s) for s in shape)
    g = np.indices((a, b, c)).reshape(3, -1).T
    return g.astype(float)


def lambda_connectivity(positions: np.ndarray, is_exc: np.ndarray, config: DynamicSynapseConfig,
                        rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw connections with probability ``C_type exp(-(d/λ)^2)``.

    Returns ``(pre, post, type_index)`` (local indices; ``type_index`` into
    :data:`~spiking_obs.models.CONNECTION_TYPES`), ordered by pre then post.
    """
    pos = np.asarray(positions, dtype=float)
    exc = np.asarray(is_exc, dtype=bool)
    d2 = np.sum((pos[:, None, :] - pos[None, :, :]) ** 2, axis=-1)
    # type index: 0 ee, 1 ei, 2 ie, 3 ii  (pre inhibitory → +2, post inhibitory → +1)
    tidx = 2 * (~exc)[:, None].astype(int) + (~exc)[None, :].astype(int)
    c = np.array([getattr(config, t).c for t in CONNECTION_TYPES])[tidx]
    p = c * np.exp(-d2 / config.lam ** 2)
    if not config.autapses:
        np.fill_diagonal(p, 0.0)
    draw = rng.random(p.shape) < p
    pre, post = np.nonzero(draw)
    return pre, post, tidx[pre, post]


def draw_dynamic_synapses(pre_exc: np.ndarray, type_index: np.ndarray,
                          config: DynamicSynapseConfig, rng: np.random.Generator
                          ) -> dict[str, np.ndarray]:
    """Per-synapse A (A), U, D (s), F (s), delay (s), exc_syn for the given connection types."""
    n = len(type_index)
    out = {k: np.zeros(n) for k in ("A", "U", "D", "F", "delay")}
    for t, name in enumerate(CONNECTION_TYPES):
        sel = np.flatnonzero(type_index == t)
        if not len(sel):
            continue
        tc = getattr(config, name)
        m = len(sel)
        out["U"][sel] = draw_positive(rng, tc.U, config.parameter_cv, m, upper=1.0)
        out["D"][sel] = draw_positive(rng, float(tc.D / second), config.parameter_cv, m)
        out["F"][sel] = draw_positive(rng, float(tc.F / second), config.parameter_cv, m)
        out["A"][sel] = config.weight_scale * draw_amplitudes(rng, float(tc.A / amp),
                                                              config.amplitude_cv, m)
        out["delay"][sel] = float(tc.delay / second)
    out["exc_syn"] = np.asarray(pre_exc, dtype=float)
    return out


# --------------------------------------------------------------------------------------------
# Handles
# --------------------------------------------------------------------------------------------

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

    def spike_counts(self, monitor) -> np.ndarray:
        """Spikes per neuron (local order) in a monitor."""
        i, _ = self.spikes(monitor)
        return np.bincount(i, minlength=self.size)

    def spike_trains(self, monitor) -> dict[int, Quantity]:
        """``{local index: spike times}`` for every neuron of this range."""
        i, t = self.spikes(monitor)
        return {k: t[i == k] for k in range(self.size)}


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
        """Every Brian2 object to add to a ``Network`` (``None`` parts left out)."""
        return [o for o in (self.neurons, self.inputs, self.dynamic_synapses,
                            self.static_synapses, self.input_synapses) if o is not None]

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

    def reset_state(self, rng: np.random.Generator | int) -> None:
        """Start a new trial without rebuilding: redraw liquid membrane potentials (uniform in the
        LIF config's init range; columns at rest), zero currents, traces and event windows, refill
        synaptic resources (u = 0, x = 1). Weights and analog input values are untouched (unlike
        ``Network.restore()``, which also rolls back learned weights).

        ``rng`` (a Generator or an int seed) draws the potentials; it is required so that every
        trial is reproducible.
        """
        rng = rng_for(rng, "reset", name="Substrate.reset_state.rng")
        cfg = self._lif
        a, b = self.span
        own = slice(a, b)
        lo, hi = float(cfg.v_init_low / mV), float(cfg.v_init_high / mV)
        v = rng.uniform(lo, hi, size=b - a)
        for h in self.liquids.values():
            if h.kind == "column":  # delay lines restart at rest, as when built
                rows = slice(h.start - a, h.stop - a)
                v[rows] = np.asarray((cfg.v_rest + cfg.r_in * self.neurons.I_bg[h.slice])
                                     / mV, dtype=float)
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


# --------------------------------------------------------------------------------------------
# Builder
# --------------------------------------------------------------------------------------------

@dataclass
class _Connection:
    source: str
    target: str
    layer: int | None
    p: float
    weight: Any
    weight_inh: Any
    weight_cv: float
    delay: Any
    source_index: np.ndarray | None
    target_index: np.ndarray | None


class SubstrateBuilder:
    """Declare liquids, columns and inputs by name, then :meth:`build` the merged Brian2 objects.

    Parameters
    ----------
    prefix : str
        Every Brian2 object is named ``f"{prefix}_<part>"`` (fixed names keep the compile cache
        valid across rebuilds).
    lif : LIFConfig, optional
        The neuron model shared by every liquid and column.
    rng : numpy.random.Generator or int
        Source of all structure (positions' types, connectivity, parameters, initial potentials).
        Same generator state → identical network. An int is a seed (:func:`rng_for`).
    dt : Quantity, optional
        The simulation step delays must be a multiple of (``defaultclock.dt`` by default).
    """

    def __init__(self, prefix: str = "substrate", lif: LIFConfig | None = None,
                 rng: np.random.Generator | int | None = None, dt=None):
        if not isinstance(prefix, str) or not prefix.isidentifier():
            raise ConfigError(f"SubstrateBuilder.prefix: expected an identifier, got {prefix!r}")
        self.prefix = prefix
        self.lif = lif if lif is not None else LIFConfig()
        if not isinstance(self.lif, LIFConfig):
            raise ConfigError(f"SubstrateBuilder.lif: expected a LIFConfig, got {lif!r}")
        # the seed alone fixes the structure (not the prefix): same seed → same network.
        # None is refused by rng_for (structure must be reproducible).
        self.rng = rng_for(rng, "substrate", name="SubstrateBuilder.rng")
        self.dt = defaultclock.dt if dt is None else dt
        check_quantity(self, "dt", self.dt, second, positive=True)
        self._liquids: dict[str, LiquidConfig | ColumnConfig] = {}
        self._inputs: dict[str, tuple[str, Any, int]] = {}
        self._analog: dict[str, dict] = {}
        self._connections: list[_Connection] = []
        self._built = False
        self._merged_into: str | None = None

    # -- declarations -------------------------------------------------------------------------
    def _new_name(self, name: str) -> str:
        if not isinstance(name, str) or not name:
            raise ConfigError(f"SubstrateBuilder: a name must be a non-empty string, got {name!r}")
        if name in self._liquids or name in self._inputs or name in self._analog:
            raise ConfigError(f"SubstrateBuilder: name {name!r} is already declared")
        if self._built:
            raise ConfigError("SubstrateBuilder: already built; declare everything before build()")
        return name

    def add_liquid(self, name: str, config: LiquidConfig | None = None) -> SubstrateBuilder:
        """Declare a recurrent liquid (3-D grid, λ-connectivity, dynamic synapses)."""
        config = LiquidConfig() if config is None else config
        if not isinstance(config, LiquidConfig):
            raise ConfigError(f"add_liquid({name!r}).config: expected a LiquidConfig, got "
                              f"{config!r}")
        config.synapses.check_delays(self.dt)
        self._liquids[self._new_name(name)] = config
        return self

    def add_column(self, name: str, config: ColumnConfig | None = None) -> SubstrateBuilder:
        """Declare a liquid column (feedforward layers with delays)."""
        config = ColumnConfig() if config is None else config
        if not isinstance(config, ColumnConfig):
            raise ConfigError(f"add_column({name!r}).config: expected a ColumnConfig, got "
                              f"{config!r}")
        check_delay("ColumnConfig", "layer_delay", config.layer_delay, self.dt)
        self._liquids[self._new_name(name)] = config
        return self

    def add_poisson_events(self, name: str, n: int, config: PoissonEventConfig | None = None
                           ) -> SubstrateBuilder:
        """Declare ``n`` Poisson event neurons (rate_on while an event window is open)."""
        n = check_int(f"add_poisson_events({name!r})", "n", n, minimum=1)
        config = PoissonEventConfig() if config is None else config
        if not isinstance(config, PoissonEventConfig):
            raise ConfigError(f"add_poisson_events({name!r}).config: expected a "
                              f"PoissonEventConfig, got {config!r}")
        self._inputs[self._new_name(name)] = ("events", config, n)
        return self

    def add_population_code(self, name: str, config: PopulationCodeConfig) -> SubstrateBuilder:
        """Declare an eq-12 population-code input (``n_dims * n_per_dim`` neurons)."""
        if not isinstance(config, PopulationCodeConfig):
            raise ConfigError(f"add_population_code({name!r}).config: expected a "
                              f"PopulationCodeConfig, got {config!r}")
        self._inputs[self._new_name(name)] = ("population", config, config.size)
        return self

    def add_grid_input(self, name: str, config: GridInputConfig | None = None) -> SubstrateBuilder:
        """Declare a 2-D position grid input (raised rate in the cell holding a point)."""
        config = GridInputConfig() if config is None else config
        if not isinstance(config, GridInputConfig):
            raise ConfigError(f"add_grid_input({name!r}).config: expected a GridInputConfig, got "
                              f"{config!r}")
        self._inputs[self._new_name(name)] = ("grid", config, config.size)
        return self

    def add_analog_input(self, name: str, target: str, gain=2 * nA, fraction: float = 1.0,
                         gain_spread: float = 0.0) -> SubstrateBuilder:
        """Declare an analog value injected as current ``gain_k · value`` into a random
        ``fraction`` of the neurons of ``target`` (a liquid or column).

        ``gain_spread`` s draws each neuron's gain uniformly from ``gain · [1 - s, 1 + s]``.
        """
        check_quantity(f"add_analog_input({name!r})", "gain", gain, amp)
        check_probability(f"add_analog_input({name!r})", "fraction", fraction)
        check_number(f"add_analog_input({name!r})", "gain_spread", gain_spread, low=0.0)
        self._analog[self._new_name(name)] = dict(target=target, gain=gain, fraction=fraction,
                                                  gain_spread=gain_spread)
        return self

    def connect(self, source: str, target: str, *, layer: int | None = None, p: float = 1.0,
                weight=None, weight_inh=None, weight_cv: float = 0.0, delay=0.8 * ms,
                source_index=None, target_index=None) -> SubstrateBuilder:
        """Connect an input (or a liquid's excitatory neurons) to a liquid, column or layer.

        Parameters
        ----------
        source : str
            An input name (Poisson events, population code, grid) or a liquid/column name (its
            excitatory neurons project; a liquid → liquid projection).
        target : str
            A liquid or column name.
        layer : int, optional
            Column layer (0-based) to target; default the whole target.
        p : float
            Connection probability per (source, target) pair.
        weight : Quantity (current), optional
            PSC amplitude onto excitatory targets (default 18 nA, Maass 2002 inputs); negative
            weights are inhibitory (routed to ``I_inh``).
        weight_inh : Quantity (current), optional
            Amplitude onto inhibitory targets (default: weight / 2, i.e. 9 nA as in Maass 2002).
        weight_cv : float
            s.d./mean of the weights (gamma distributed); 0 = all equal.
        delay : Quantity (time)
            Transmission delay (a multiple of dt; 0.8 ms default).
        source_index, target_index : array_like of int, optional
            Local indices selecting part of the source / target (after ``layer``).
        """
        who = f"connect({source!r} → {target!r})"
        if source not in self._inputs and source not in self._liquids:
            raise ConfigError(f"{who}.source: unknown {source!r}; declared inputs "
                              f"{sorted(self._inputs)}, liquids {sorted(self._liquids)}")
        if target not in self._liquids:
            raise ConfigError(f"{who}.target: unknown liquid/column {target!r}; declared "
                              f"{sorted(self._liquids)}")
        if layer is not None:
            tcfg = self._liquids[target]
            if not isinstance(tcfg, ColumnConfig):
                raise ConfigError(f"{who}.layer: {target!r} is a liquid, not a column")
            check_int(who, "layer", layer, minimum=0, maximum=tcfg.n_layers - 1)
        check_probability(who, "p", p)
        weight = INPUT_WEIGHT_EXC if weight is None else weight
        check_quantity(who, "weight", weight, amp)
        weight_inh = weight / 2 if weight_inh is None else weight_inh
        check_quantity(who, "weight_inh", weight_inh, amp)
        check_number(who, "weight_cv", weight_cv, low=0.0)
        check_delay(who, "delay", delay, self.dt)
        src_i = None if source_index is None else np.asarray(source_index, dtype=int).ravel()
        tgt_i = None if target_index is None else np.asarray(target_index, dtype=int).ravel()
        for nm, arr in (("source_index", src_i), ("target_index", tgt_i)):
            if arr is not None and (arr.size == 0 or np.any(arr < 0)):
                raise ConfigError(f"{who}.{nm}: expected non-negative indices, got {arr!r}")
        self._connections.append(_Connection(source, target, layer, p, weight, weight_inh,
                                             weight_cv, delay, src_i, tgt_i))
        return self

    # -- build ----------------------------------------------------------------------------------
    def build(self) -> Substrate:
        """Draw every structure and create the merged Brian2 objects (never runs anything)."""
        if self._merged_into is not None:
            raise ConfigError(f"SubstrateBuilder({self.prefix}).build: a part of the merged "
                              f"builder {self._merged_into!r}: build that one")
        return _assemble(self.prefix, self.lif, [self._draw()])

    def _draw(self) -> _Plan:
        """Draw the structure (NumPy only; local indices), in one fixed order of draws: so a
        part of a :class:`MergedSubstrateBuilder` is drawn exactly as its own build would."""
        if self._built:
            raise ConfigError("SubstrateBuilder.build: already built")
        if not self._liquids and not (self._merged_into is not None and self._inputs):
            raise ConfigError("SubstrateBuilder.build: no liquid or column declared")
        for name, spec in self._analog.items():
            if spec["target"] not in self._liquids:
                raise ConfigError(f"add_analog_input({name!r}).target: unknown liquid/column "
                                  f"{spec['target']!r}; declared {sorted(self._liquids)}")
        self._built = True
        rng, cfg = self.rng, self.lif

        # 1. layout of the neurons
        ranges, pos_all, exc_all = {}, [], []
        start = 0
        for name, lc in self._liquids.items():
            if isinstance(lc, LiquidConfig):
                pos = grid_positions(lc.shape)
                n = lc.size
                n_inh = int(round(lc.inhibitory_fraction * n))
                exc = np.ones(n, dtype=bool)
                exc[rng.choice(n, size=n_inh, replace=False)] = False
            else:
                n = lc.size
                layer_idx = np.repeat(np.arange(lc.n_layers), lc.width)
                pos = np.stack([np.tile(np.arange(lc.width), lc.n_layers),
                                np.zeros(n), layer_idx], axis=1).astype(float)
                exc = np.ones(n, dtype=bool)
            ranges[name] = (start, start + n)
            pos_all.append(pos)
            exc_all.append(exc)
            start += n
        n_total = start
        pos_all = np.concatenate(pos_all) if pos_all else np.zeros((0, 3))
        exc_all = np.concatenate(exc_all) if exc_all else np.zeros(0, dtype=bool)
        tau_refrac = np.where(exc_all, float(cfg.refractory_exc / second),
                              float(cfg.refractory_inh / second))
        i_bg = np.empty(n_total)
        for name, lc in self._liquids.items():
            a, b = ranges[name]
            lo, hi = ((cfg.i_background_low, cfg.i_background_high) if lc.i_background is None
                      else lc.i_background)
            i_bg[a:b] = rng.uniform(float(lo / amp), float(hi / amp), size=b - a)
        vlo, vhi = float(cfg.v_init_low / mV), float(cfg.v_init_high / mV)
        v0 = rng.uniform(vlo, vhi, size=n_total)
        for name, lc in self._liquids.items():
            if isinstance(lc, ColumnConfig):
                # a delay line starts at rest (R_in I_bg): a random start would fire it
                a, b = ranges[name]
                v0[a:b] = np.asarray((cfg.v_rest + cfg.r_in * i_bg[a:b] * amp) / mV, dtype=float)

        handles = {}
        for name, lc in self._liquids.items():
            a, b = ranges[name]
            is_col = isinstance(lc, ColumnConfig)
            handles[name] = LiquidHandle(
                name, "column" if is_col else "liquid", a, b, pos_all[a:b], exc_all[a:b], None,
                lc.n_layers if is_col else 0, lc.width if is_col else 0)

        # 2. dynamic recurrent synapses of every liquid
        dyn = {k: [] for k in _DYNAMIC_KEYS}
        for name, lc in self._liquids.items():
            if not isinstance(lc, LiquidConfig):
                continue
            a, _ = ranges[name]
            h = handles[name]
            pre, post, tidx = lambda_connectivity(h.positions, h.is_excitatory, lc.synapses, rng)
            params = draw_dynamic_synapses(h.is_excitatory[pre], tidx, lc.synapses, rng)
            dyn["i"].append(pre + a)
            dyn["j"].append(post + a)
            for k, v in params.items():
                dyn[k].append(v)

        # 3. static synapses between substrate neurons: column layers and liquid → liquid
        st = {k: [] for k in _STATIC_KEYS}
        for name, lc in self._liquids.items():
            if not isinstance(lc, ColumnConfig) or lc.n_layers < 2:
                continue
            a, _ = ranges[name]
            w = lc.width
            for k in range(lc.n_layers - 1):
                mask = rng.random((w, w)) < lc.p_connect
                pre, post = np.nonzero(mask)
                st["i"].append(a + k * w + pre)
                st["j"].append(a + (k + 1) * w + post)
                st["w"].append(draw_amplitudes(rng, float(lc.synapse_weight / amp), lc.weight_cv,
                                               len(pre)))
                st["delay"].append(np.full(len(pre), float(lc.layer_delay / second)))
                st["exc_syn"].append(np.ones(len(pre)))

        # 4. inputs: rows of the one input group, each with its own generator's seed
        in_ranges, inputs, istart = {}, {}, 0
        for name, (_kind, _c, n) in self._inputs.items():
            in_ranges[name] = (istart, istart + n)
            istart += n
        for name, (kind, icfg, _n) in self._inputs.items():
            inputs[name] = (kind, icfg, *in_ranges[name], int(rng.integers(2**63)))

        # 5. connections (inputs → input synapses, liquids → static synapses)
        ins = {k: [] for k in _STATIC_KEYS}
        for c in self._connections:
            self._draw_connection(c, rng, in_ranges, handles, ins, st)

        # 6. analog inputs (write I_ext)
        analog = {}
        for name, spec in self._analog.items():
            h = handles[spec["target"]]
            n_sel = int(round(spec["fraction"] * h.size))
            sel = np.sort(rng.choice(h.size, size=n_sel, replace=False))
            s = spec["gain_spread"]
            gains = float(spec["gain"] / amp) * rng.uniform(1 - s, 1 + s, size=n_sel)
            analog[name] = (spec["target"], sel, gains)

        return _Plan(self.prefix, n_total, istart, dict(
            tau_refrac=tau_refrac, I_bg=i_bg, v=v0, is_exc=exc_all.astype(float),
            x=pos_all[:, 0], y=pos_all[:, 1], z=pos_all[:, 2]), handles, dyn, st, inputs, ins,
            analog, rng)

    def _draw_connection(self, c: _Connection, rng, in_ranges, handles, ins, st) -> None:
        if c.source in self._inputs:
            a, b = in_ranges[c.source]
            bucket = ins
            src = np.arange(a, b)
            src_exc = np.ones(b - a, dtype=bool)
        else:
            h = handles[c.source]
            bucket = st
            src = h.indices
            src_exc = h.is_excitatory
        src, src_exc = _pick(src, src_exc, c.source_index, f"connect({c.source!r}).source_index")
        if c.source not in self._inputs:
            src = src[src_exc]  # only a liquid's excitatory neurons project out
        th = handles[c.target] if c.layer is None else handles[c.target].layer(c.layer)
        tgt = th.indices
        tgt_exc = th.is_excitatory
        tgt, tgt_exc = _pick(tgt, tgt_exc, c.target_index,
                             f"connect(→ {c.target!r}).target_index")
        mask = rng.random((len(src), len(tgt))) < c.p
        pi, pj = np.nonzero(mask)
        w_exc = float(c.weight / amp)
        w_inh = float(c.weight_inh / amp)
        wmean = np.where(tgt_exc[pj], w_exc, w_inh)
        mag = draw_amplitudes(rng, 1.0, c.weight_cv, len(pi)) if c.weight_cv else 1.0
        w = wmean * mag
        bucket["i"].append(src[pi])
        bucket["j"].append(tgt[pj])
        bucket["w"].append(w)
        bucket["delay"].append(np.full(len(pi), float(c.delay / second)))
        bucket["exc_syn"].append((w >= 0).astype(float))


class MergedSubstrateBuilder:
    """Several pathways' substrates declared apart, built as **one** set of Brian2 objects.

    Each pathway declares into its own :meth:`part` (a :class:`SubstrateBuilder` with the
    pathway's prefix and generator); :meth:`build` draws every part exactly as the part's own
    ``build()`` would (same generator, same order of draws: a pathway's connectivity and
    parameters do not depend on what else is merged), lays the parts out one after another and
    creates one neuron group, one input group and one ``Synapses`` object per kind for all of
    them. :meth:`Substrate.part` then gives each pathway its view (its handles, global indices,
    its rows as ``own_neurons``, its generator as ``rng``); the merged substrate's own
    ``liquids`` are keyed ``"<part>/<name>"``. A part may hold inputs only (rows of the input
    group, no neurons).

    Parameters
    ----------
    prefix : str
        The merged objects are named ``f"{prefix}_neurons"``, ``_inputs``, ``_dynamic``,
        ``_static``, ``_input``; each part's subgroups keep their own ``f"{part}_<name>"``.
    lif : LIFConfig, optional
        The neuron model of every part.
    dt : Quantity, optional
        As :class:`SubstrateBuilder`.
    """

    def __init__(self, prefix: str = "substrate", lif: LIFConfig | None = None, dt=None):
        if not isinstance(prefix, str) or not prefix.isidentifier():
            raise ConfigError(f"MergedSubstrateBuilder.prefix: expected an identifier, got "
                              f"{prefix!r}")
        self.prefix = prefix
        self.lif = lif if lif is not None else LIFConfig()
        if not isinstance(self.lif, LIFConfig):
            raise ConfigError(f"MergedSubstrateBuilder.lif: expected a LIFConfig, got {lif!r}")
        self.dt = dt
        self._parts: dict[str, SubstrateBuilder] = {}
        self._built = False

    def part(self, prefix: str, rng) -> SubstrateBuilder:
        """A new part named ``prefix`` drawing its structure from ``rng`` (a Generator or a seed,
        as :class:`SubstrateBuilder`)."""
        if self._built:
            raise ConfigError("MergedSubstrateBuilder.part: already built")
        if not isinstance(prefix, str) or prefix in self._parts:
            raise ConfigError(f"MergedSubstrateBuilder.part: prefix {prefix!r} is already a part "
                              f"(or not a string); parts {sorted(self._parts)}")
        part = SubstrateBuilder(prefix, lif=self.lif, rng=rng, dt=self.dt)
        part._merged_into = self.prefix
        self._parts[prefix] = part
        return part

    def build(self) -> Substrate:
        """Draw every part and create the merged objects; :meth:`Substrate.part` per pathway."""
        if self._built:
            raise ConfigError("MergedSubstrateBuilder.build: already built")
        if not self._parts:
            raise ConfigError("MergedSubstrateBuilder.build: no part declared")
        self._built = True
        return _assemble(self.prefix, self.lif, [p._draw() for p in self._parts.values()])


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
    """Create the merged Brian2 objects of the drawn ``plans``, laid out in order."""
    n_off = np.cumsum([0] + [p.n for p in plans])
    in_off = np.cumsum([0] + [p.n_inputs for p in plans])
    n_total, in_total = int(n_off[-1]), int(in_off[-1])
    neurons = NeuronGroup(n_total, LIF_EQUATIONS, threshold=LIF_THRESHOLD, reset=LIF_RESET,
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

    handles = []
    for p, off in zip(plans, n_off):
        pfx = p.prefix
        handles.append({name: replace(h, start=h.start + int(off), stop=h.stop + int(off),
                                      group=Subgroup(neurons, h.start + int(off),
                                                     h.stop + int(off), name=f"{pfx}_{name}"))
                        for name, h in p.handles.items()})

    dyn = _merge_specs([_shifted(p.dynamic, o, o) for p, o in zip(plans, n_off)], _DYNAMIC_KEYS)
    dynamic = None
    if dyn["i"] and sum(len(x) for x in dyn["i"]):
        arr = {k: np.concatenate(v) for k, v in dyn.items()}
        dynamic = Synapses(neurons, neurons, DYNAMIC_SYNAPSE_MODEL,
                           on_pre=DYNAMIC_SYNAPSE_ON_PRE, name=f"{prefix}_dynamic", namespace={})
        _connect_arrays(dynamic, arr["i"], arr["j"])
        dynamic.A = arr["A"] * amp
        dynamic.U = arr["U"]
        dynamic.D = arr["D"] * second
        dynamic.F = arr["F"] * second
        dynamic.exc_syn = arr["exc_syn"]
        dynamic.delay = arr["delay"] * second
        dynamic.u = 0
        dynamic.x_res = 1
    st = _merge_specs([_shifted(p.static, o, o) for p, o in zip(plans, n_off)], _STATIC_KEYS)
    static = _static_synapses(neurons, neurons, st, f"{prefix}_static")

    inputs = None
    in_handles: list[dict] = [{} for _ in plans]
    if in_total:
        inputs = NeuronGroup(in_total, INPUT_EQUATIONS, threshold=INPUT_THRESHOLD,
                             name=f"{prefix}_inputs", namespace={})
        for p, off, own in zip(plans, in_off, in_handles):
            for name, (kind, icfg, a, b, seed) in p.inputs.items():
                cls = {"events": PoissonEventInput, "population": PopulationCodeInput,
                       "grid": GridInput}[kind]
                own[name] = cls(name, inputs, a + int(off), b + int(off), icfg,
                                rng_for(seed, "input", name))
    ins = _merge_specs([_shifted(p.input_synapses, io, o)
                        for p, o, io in zip(plans, n_off, in_off)], _STATIC_KEYS)
    input_syn = _static_synapses(inputs, neurons, ins, f"{prefix}_input") if inputs else None

    analog = []
    for p, own in zip(plans, handles):
        mine = {name: AnalogInput(name, neurons, own[target], sel, gains)
                for name, (target, sel, gains) in p.analog.items()}
        for a_in in mine.values():
            a_in._siblings = [o for o in mine.values() if o.liquid.name == a_in.liquid.name]
        analog.append(mine)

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


def _pick(indices: np.ndarray, is_exc: np.ndarray, index, what: str):
    """``indices`` and ``is_exc`` restricted to positions ``index`` (None: all), range-checked."""
    if index is None:
        return indices, is_exc
    if np.any(index >= len(indices)):
        raise ConfigError(f"{what}: out of range [0, {len(indices)})")
    return indices[index], is_exc[index]


def _connect_arrays(syn: Synapses, i: np.ndarray, j: np.ndarray) -> None:
    syn.connect(i=np.asarray(i, dtype=np.int32), j=np.asarray(j, dtype=np.int32))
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
