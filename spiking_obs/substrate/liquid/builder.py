"""Declare liquids, columns and inputs, then build them into a few merged Brian2 objects."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from brian2 import (
    amp,
    defaultclock,
    ms,
    mV,
    nA,
    second,
)

from spiking_obs.config import (
    check_delay,
    check_instance,
    check_int,
    check_number,
    check_probability,
    check_quantity,
)
from spiking_obs.errors import ConfigError
from spiking_obs.runtime import rng_for
from spiking_obs.substrate.encoders import (
    GridInputConfig,
    PoissonEventConfig,
    PopulationCodeConfig,
)
from spiking_obs.substrate.equations import (
    INPUT_WEIGHT_EXC,
    LIFConfig,
    draw_amplitudes,
)
from spiking_obs.substrate.liquid.assembly import (
    _DYNAMIC_KEYS,
    _STATIC_KEYS,
    _assemble,
    _pick,
    _Plan,
)
from spiking_obs.substrate.liquid.config import (
    ColumnConfig,
    LiquidConfig,
)
from spiking_obs.substrate.liquid.connectivity import (
    draw_dynamic_synapses,
    grid_positions,
    lambda_connectivity,
)
from spiking_obs.substrate.liquid.handles import LiquidHandle, Substrate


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
        self.lif = check_instance("SubstrateBuilder", "lif", LIFConfig() if lif is None else lif,
                                  LIFConfig)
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
        check_instance(f"add_liquid({name!r})", "config", config, LiquidConfig)
        config.synapses.check_delays(self.dt)
        self._liquids[self._new_name(name)] = config
        return self

    def add_column(self, name: str, config: ColumnConfig | None = None) -> SubstrateBuilder:
        """Declare a liquid column (feedforward layers with delays)."""
        config = ColumnConfig() if config is None else config
        check_instance(f"add_column({name!r})", "config", config, ColumnConfig)
        check_delay("ColumnConfig", "layer_delay", config.layer_delay, self.dt)
        self._liquids[self._new_name(name)] = config
        return self

    def add_poisson_events(self, name: str, n: int, config: PoissonEventConfig | None = None
                           ) -> SubstrateBuilder:
        """Declare ``n`` Poisson event neurons (rate_on while an event window is open)."""
        n = check_int(f"add_poisson_events({name!r})", "n", n, minimum=1)
        config = PoissonEventConfig() if config is None else config
        check_instance(f"add_poisson_events({name!r})", "config", config, PoissonEventConfig)
        self._inputs[self._new_name(name)] = ("events", config, n)
        return self

    def add_population_code(self, name: str, config: PopulationCodeConfig) -> SubstrateBuilder:
        """Declare an eq-12 population-code input (``n_dims * n_per_dim`` neurons)."""
        check_instance(f"add_population_code({name!r})", "config", config, PopulationCodeConfig)
        self._inputs[self._new_name(name)] = ("population", config, config.size)
        return self

    def add_grid_input(self, name: str, config: GridInputConfig | None = None) -> SubstrateBuilder:
        """Declare a 2-D position grid input (raised rate in the cell holding a point)."""
        config = GridInputConfig() if config is None else config
        check_instance(f"add_grid_input({name!r})", "config", config, GridInputConfig)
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
        part of a :class:`MergedSubstrateBuilder` is drawn exactly as its own build would.

        The order: 1. the layout (which neurons are inhibitory), 2. the neurons' background
        currents and initial potentials, 3. each liquid's dynamic recurrent synapses, 4. the
        column layers' static synapses, 5. the inputs' generator seeds, 6. the connections, 7.
        the analog inputs' targets and gains. Each step is one method below."""
        self._check_declared()
        self._built = True
        rng = self.rng
        ranges, positions, is_exc = self._draw_layout(rng)
        values = self._draw_neuron_values(rng, ranges, is_exc)
        handles = self._handles(ranges, positions, is_exc)
        dyn = self._draw_recurrent(rng, ranges, handles)
        st = self._draw_column_layers(rng, ranges)
        in_ranges, inputs, n_inputs = self._draw_inputs(rng)
        ins = {k: [] for k in _STATIC_KEYS}
        for c in self._connections:
            self._draw_connection(c, rng, in_ranges, handles, ins, st)
        analog = self._draw_analog(rng, handles)
        values.update(is_exc=is_exc.astype(float), x=positions[:, 0], y=positions[:, 1],
                      z=positions[:, 2])
        return _Plan(self.prefix, len(is_exc), n_inputs, values, handles, dyn, st, inputs, ins,
                     analog, rng)

    def _check_declared(self) -> None:
        """Refuse a second build, an empty builder and an analog input onto an unknown liquid."""
        if self._built:
            raise ConfigError("SubstrateBuilder.build: already built")
        if not self._liquids and not (self._merged_into is not None and self._inputs):
            raise ConfigError("SubstrateBuilder.build: no liquid or column declared")
        for name, spec in self._analog.items():
            if spec["target"] not in self._liquids:
                raise ConfigError(f"add_analog_input({name!r}).target: unknown liquid/column "
                                  f"{spec['target']!r}; declared {sorted(self._liquids)}")

    def _draw_layout(self, rng) -> tuple[dict, np.ndarray, np.ndarray]:
        """Each liquid's or column's neuron range, positions (n, 3) and excitatory flags: a
        liquid's grid with a random ``inhibitory_fraction`` drawn inhibitory, a column's
        layers of ``width`` excitatory neurons."""
        ranges, pos_all, exc_all = {}, [], []
        start = 0
        for name, lc in self._liquids.items():
            n = lc.size
            if isinstance(lc, LiquidConfig):
                pos = grid_positions(lc.shape)
                exc = np.ones(n, dtype=bool)
                exc[rng.choice(n, size=int(round(lc.inhibitory_fraction * n)),
                               replace=False)] = False
            else:
                layer_idx = np.repeat(np.arange(lc.n_layers), lc.width)
                pos = np.stack([np.tile(np.arange(lc.width), lc.n_layers),
                                np.zeros(n), layer_idx], axis=1).astype(float)
                exc = np.ones(n, dtype=bool)
            ranges[name] = (start, start + n)
            pos_all.append(pos)
            exc_all.append(exc)
            start += n
        positions = np.concatenate(pos_all) if pos_all else np.zeros((0, 3))
        is_exc = np.concatenate(exc_all) if exc_all else np.zeros(0, dtype=bool)
        return ranges, positions, is_exc

    def _draw_neuron_values(self, rng, ranges: dict, is_exc: np.ndarray) -> dict:
        """Refractory periods (s), background currents (A, uniform in the liquid's range) and
        initial potentials (mV, uniform; a column's at rest, ``v_rest + R_in I_bg``: a random
        start would fire its delay line)."""
        cfg = self.lif
        n_total = len(is_exc)
        tau_refrac = np.where(is_exc, float(cfg.refractory_exc / second),
                              float(cfg.refractory_inh / second))
        i_bg = np.empty(n_total)
        for name, lc in self._liquids.items():
            a, b = ranges[name]
            lo, hi = ((cfg.i_background_low, cfg.i_background_high) if lc.i_background is None
                      else lc.i_background)
            i_bg[a:b] = rng.uniform(float(lo / amp), float(hi / amp), size=b - a)
        v0 = rng.uniform(float(cfg.v_init_low / mV), float(cfg.v_init_high / mV), size=n_total)
        for name, lc in self._liquids.items():
            if isinstance(lc, ColumnConfig):
                a, b = ranges[name]
                v0[a:b] = np.asarray((cfg.v_rest + cfg.r_in * i_bg[a:b] * amp) / mV, dtype=float)
        return dict(tau_refrac=tau_refrac, I_bg=i_bg, v=v0)

    def _handles(self, ranges: dict, positions: np.ndarray, is_exc: np.ndarray) -> dict:
        """A :class:`LiquidHandle` per liquid or column (local indices, no group yet)."""
        handles = {}
        for name, lc in self._liquids.items():
            a, b = ranges[name]
            is_col = isinstance(lc, ColumnConfig)
            handles[name] = LiquidHandle(
                name, "column" if is_col else "liquid", a, b, positions[a:b], is_exc[a:b], None,
                lc.n_layers if is_col else 0, lc.width if is_col else 0)
        return handles

    def _draw_recurrent(self, rng, ranges: dict, handles: dict) -> dict:
        """Every liquid's dynamic recurrent synapses: λ-connectivity and the Markram
        parameters of each synapse (:mod:`spiking_obs.substrate.liquid.connectivity`)."""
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
        return dyn

    def _draw_column_layers(self, rng, ranges: dict) -> dict:
        """Static synapses from each column layer to the next (probability ``p_connect``,
        amplitudes ``synapse_weight`` with ``weight_cv``, delay ``layer_delay``)."""
        st = {k: [] for k in _STATIC_KEYS}
        for name, lc in self._liquids.items():
            if not isinstance(lc, ColumnConfig) or lc.n_layers < 2:
                continue
            a, _ = ranges[name]
            w = lc.width
            for k in range(lc.n_layers - 1):
                pre, post = np.nonzero(rng.random((w, w)) < lc.p_connect)
                st["i"].append(a + k * w + pre)
                st["j"].append(a + (k + 1) * w + post)
                st["w"].append(draw_amplitudes(rng, float(lc.synapse_weight / amp), lc.weight_cv,
                                               len(pre)))
                st["delay"].append(np.full(len(pre), float(lc.layer_delay / second)))
                st["exc_syn"].append(np.ones(len(pre)))
        return st

    def _draw_inputs(self, rng) -> tuple[dict, dict, int]:
        """The inputs' rows of the one input group, each with its own generator's seed:
        ``(row ranges, {name: (kind, config, start, stop, seed)}, number of rows)``."""
        in_ranges, inputs, istart = {}, {}, 0
        for name, (_kind, _c, n) in self._inputs.items():
            in_ranges[name] = (istart, istart + n)
            istart += n
        for name, (kind, icfg, _n) in self._inputs.items():
            inputs[name] = (kind, icfg, *in_ranges[name], int(rng.integers(2**63)))
        return in_ranges, inputs, istart

    def _draw_analog(self, rng, handles: dict) -> dict:
        """Each analog input's target neurons (a random ``fraction`` of its liquid, sorted)
        and their gains (A, ``gain · U[1 − s, 1 + s]``)."""
        analog = {}
        for name, spec in self._analog.items():
            h = handles[spec["target"]]
            n_sel = int(round(spec["fraction"] * h.size))
            sel = np.sort(rng.choice(h.size, size=n_sel, replace=False))
            s = spec["gain_spread"]
            gains = float(spec["gain"] / amp) * rng.uniform(1 - s, 1 + s, size=n_sel)
            analog[name] = (spec["target"], sel, gains)
        return analog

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
        self.lif = check_instance("MergedSubstrateBuilder", "lif",
                                  LIFConfig() if lif is None else lif, LIFConfig)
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


