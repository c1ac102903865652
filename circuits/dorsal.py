"""Dorsal visual stream: where the demonstrator's hand is → the extra force it exerts (paper §4.3).

A 5 × 5 grid of Poisson neurons tiles the workspace (:class:`spiking_obs.substrate.encoders.GridInput`): the
cell holding the demonstrator's end effector fires at ``rate_in`` (100 Hz), the others at
``rate_out`` (2 Hz). The grid drives a recurrent liquid (125 LIF neurons, the substrate of
:mod:`spiking_obs.substrate.liquid`) whose state — spikes filtered by exp(−t/30 ms), sampled every 10 ms —
feeds a feed-forward readout (:class:`spiking_obs.substrate.readouts.NNReadout`) trained to output the
higher-order force ``F_h(t)`` (both components, normalised by ``force_scale``) of the demonstrated
movement. The liquid's fading memory carries the recent sequence of cells — the direction and
speed of the hand — which the instantaneous grid rates do not.

The hand position is written by a bridge or encoder every control period
(:meth:`DorsalStream.set_hand`, or :meth:`DorsalStream.output` as an
:class:`spiking_obs.motor.coupling.ArmBridge` output callback ``(t, y)``).

Ports (Brian2 objects, named ``f"{prefix}_<part>"``, default prefix ``"dorsal"``)
-------------------------------------------------------------------------------
``substrate.neurons`` (``_neurons``)
    the liquid (``substrate["liquid"]``): monitor ``v``, ``trace``.
``substrate.inputs`` (``_inputs``)
    the 25 grid cells (``rate_base``); cell ``(ix, iy)`` is row ``ix · 5 + iy``.
``substrate.dynamic_synapses`` (``_dynamic``), ``substrate.input_synapses`` (``_input``)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from brian2 import amp, nA

from spiking_obs.config import (check_instance, check_int, check_number, nested, number,
                                probability, quantity, validate_fields)
from spiking_obs.substrate.encoders import GridInputConfig, grid_rates
from spiking_obs.errors import ConfigError
from spiking_obs.substrate.liquid import LiquidConfig, MergedSubstrateBuilder, SubstrateBuilder
from spiking_obs.substrate.equations import DynamicSynapseConfig
from spiking_obs.substrate.readouts import NNReadout
from spiking_obs.runtime import rng_for

__all__ = ["DorsalConfig", "DorsalStream", "build_dorsal_stream", "declare_dorsal_stream",
           "fit_dorsal_readout", "DorsalBank", "build_dorsal_bank", "raw_grid_features"]


@dataclass(frozen=True)
class DorsalConfig:
    """The dorsal stream.

    Attributes
    ----------
    grid : GridInputConfig
        5 × 5 cells over ``((-1.2, 1.2), (0.3, 1.8))`` m (the region every reach of the task lies
        in, as :class:`circuits.distance.DistanceConfig`), 100 Hz in the occupied cell, 2 Hz
        elsewhere.
    liquid : LiquidConfig
        5 × 5 × 5 LIF neurons, Maass 2002 dynamic synapses at half strength (``weight_scale``
        0.5: the grid alone then drives the liquid without the recurrence saturating it).
    p_input : float
        Probability that a grid cell projects to a liquid neuron (0.3).
    input_weight : Quantity (current)
        PSC amplitude of a grid synapse onto an excitatory neuron (12 nA; half onto inhibitory).
    force_scale : float
        Force (N) mapped onto the readout's unit output (20 N).
    """

    grid: GridInputConfig = nested(GridInputConfig, lambda: GridInputConfig(  # noqa: RUF009
        bounds=((-1.2, 1.2), (0.3, 1.8))))
    liquid: LiquidConfig = nested(LiquidConfig, lambda: LiquidConfig(  # noqa: RUF009
        synapses=DynamicSynapseConfig(weight_scale=0.5)))
    p_input: float = probability(0.3)
    input_weight: Any = quantity(12 * nA, amp)
    force_scale: float = number(20.0, low=0.0, low_open=True)

    def __post_init__(self):
        validate_fields(self)


class DorsalStream:
    """The built dorsal stream (ports in the module docstring). Never runs anything.

    Attributes
    ----------
    config : DorsalConfig
    substrate : spiking_obs.substrate.liquid.Substrate
    liquid : spiking_obs.substrate.liquid.LiquidHandle
    grid : spiking_obs.substrate.encoders.GridInput
    """

    def __init__(self, config: DorsalConfig, substrate):
        self.config = config
        self.substrate = substrate
        self.liquid = substrate["liquid"]
        self.grid = substrate.input("grid")

    @property
    def objects(self) -> list:
        """Every Brian2 object of the stream, for a ``Network``."""
        return list(self.substrate.objects)

    def set_hand(self, xy) -> np.ndarray:
        """Raise the cell holding the demonstrator's hand ``xy`` (m; ``None``: no hand seen)."""
        return self.grid.set_point(None if xy is None else np.asarray(xy, float))

    def output(self, t, y, arm) -> None:
        """Bridge callback: the hand of arm state ``y`` (``arm.forward_kinematics``)."""
        self.set_hand(arm.forward_kinematics(np.asarray(y)[:2]))


def _check_config(config, who: str) -> DorsalConfig:
    config = DorsalConfig() if config is None else config
    check_instance(who, "config", config, DorsalConfig)
    return config


def _rng(rng, who: str) -> np.random.Generator:
    return rng if isinstance(rng, np.random.Generator) else rng_for(rng, "dorsal", name=who)


def _declare(b: SubstrateBuilder, config: DorsalConfig, declare) -> SubstrateBuilder:
    """The grid, the liquid and their connection (then ``declare(b)``), into ``b``."""
    b.add_liquid("liquid", config.liquid)
    b.add_grid_input("grid", config.grid)
    b.connect("grid", "liquid", p=config.p_input, weight=config.input_weight)
    if declare is not None:
        declare(b)
    return b


def declare_dorsal_stream(merged: MergedSubstrateBuilder, config: DorsalConfig | None = None, *,
                          rng, prefix: str = "dorsal", declare=None) -> SubstrateBuilder:
    """Declare the stream's grid and liquid as part ``prefix`` of a merged substrate.

    Then ``build_dorsal_stream(config, prefix=prefix, substrate=merged.build())`` binds the
    stream to it: its structure is the one :func:`build_dorsal_stream` draws alone from the same
    ``rng`` (and ``declare``). Returns the part (further inputs may join it, after the stream's).
    """
    config = _check_config(config, "declare_dorsal_stream")
    return _declare(merged.part(prefix, _rng(rng, "declare_dorsal_stream.rng")), config, declare)


def build_dorsal_stream(config: DorsalConfig | None = None, *, rng=None, prefix: str = "dorsal",
                        declare=None, substrate=None) -> DorsalStream:
    """Build the dorsal stream (never runs anything).

    Parameters
    ----------
    config : DorsalConfig, optional
    rng : numpy.random.Generator or int
        Structure source (same seed → same liquid). Required unless ``substrate`` is given.
    prefix : str
        Prefix of every Brian2 object name.
    declare : callable, optional
        ``declare(builder)`` adds further inputs or liquids to the same
        :class:`~spiking_obs.substrate.liquid.SubstrateBuilder` before it is built, after the stream's own
        declarations: another pathway's objects then merge into the stream's Brian2 groups
        (default: nothing). The liquid does not depend on it; the grid's input synapses do (each
        input draws its generator's seed before the connections are drawn). A
        :class:`~spiking_obs.substrate.liquid.MergedSubstrateBuilder` part of its own keeps the stream
        exactly as built alone.
    substrate : spiking_obs.substrate.liquid.Substrate, optional
        A merged substrate holding the part ``prefix`` that :func:`declare_dorsal_stream`
        declared: the stream binds to it instead of building its own substrate.
    """
    config = _check_config(config, "build_dorsal_stream")
    if substrate is not None:
        return DorsalStream(config, substrate.part(prefix))
    b = SubstrateBuilder(prefix, rng=_rng(rng, "build_dorsal_stream.rng"))
    return DorsalStream(config, _declare(b, config, declare).build())


def raw_grid_features(hand, config: DorsalConfig | None = None) -> np.ndarray:
    """The grid's noise-free rates (Hz) for each hand position ``(n, 2)`` (m): the baseline a
    readout without a liquid sees, shape ``(n, n_cells)``."""
    c = (DorsalConfig() if config is None else config).grid
    from brian2 import Hz

    return np.array([grid_rates(p, c.shape, c.bounds, float(c.rate_in / Hz),
                                float(c.rate_out / Hz)) for p in np.asarray(hand, float)])


def fit_dorsal_readout(features, forces, force_scale: float = 20.0, *, seed: int = 0
                       ) -> NNReadout:
    """Feed-forward readout ``features (n, k) → F_h / force_scale (n, 2)``."""
    y = np.asarray(forces, float) / check_number("fit_dorsal_readout", "force_scale",
                                                 force_scale, low=0.0, low_open=True)
    return NNReadout(hidden_layer_sizes=(30,), alpha=1e-2, max_iter=2000,
                     seed=seed).fit(np.asarray(features, float), y)


class DorsalBank:
    """``n_copies`` identical copies of the dorsal stream side by side in one merged substrate
    (one neuron group, one input group, one group per kind of synapse; no synapse between
    copies): many watched hand paths cost one ``run()``. Every copy has the structure
    :func:`build_dorsal_stream` draws alone from the bank's seed, so a readout fitted on some
    copies' states applies to the others. Never runs anything.

    Attributes
    ----------
    substrate : spiking_obs.substrate.liquid.Substrate
        The merged substrate (parts ``f"{prefix}_c<k>"``).
    streams : list of DorsalStream
        One view per copy (its grid and liquid).
    n_copies, size : int
        Copies and liquid neurons per copy (125).
    """

    def __init__(self, config: DorsalConfig, substrate, prefixes):
        self.config, self.substrate = config, substrate
        self.streams = [DorsalStream(config, substrate.part(p)) for p in prefixes]
        self.n_copies = len(self.streams)
        self.size = self.streams[0].liquid.size
        self._rows = np.concatenate([s.liquid.indices for s in self.streams])

    @property
    def objects(self) -> list:
        """Every Brian2 object of the bank, for a ``Network``."""
        return list(self.substrate.objects)

    @property
    def active(self) -> bool:
        return bool(self.substrate.neurons.active)

    @active.setter
    def active(self, value: bool) -> None:
        for o in self.objects:
            o.active = bool(value)

    def reset(self, rng) -> None:
        """Fresh liquids for a new trial (``rng``: the membrane potentials' draw)."""
        self.substrate.reset_state(rng)

    def set_hands(self, points) -> None:
        """One hand position per copy (``(n_copies, 2)`` m; a row of NaN: no hand seen)."""
        pts = np.asarray(points, float)
        if pts.shape != (self.n_copies, 2):
            raise ConfigError(f"DorsalBank.set_hands: expected shape ({self.n_copies}, 2) m, got "
                              f"{pts.shape}")
        for stream, p in zip(self.streams, pts):
            stream.set_hand(None if np.isnan(p).any() else p)

    def states(self) -> np.ndarray:
        """The liquid states now (filtered spikes, ``trace``), shape ``(n_copies, size)``."""
        trace = np.asarray(self.substrate.neurons.trace_[:])
        return trace[self._rows].reshape(self.n_copies, self.size)


def build_dorsal_bank(config: DorsalConfig | None = None, n_copies: int = 16, *, rng,
                      prefix: str = "dorsal_bank") -> DorsalBank:
    """``n_copies`` copies of the dorsal stream, merged into Brian2 objects named
    ``f"{prefix}_neurons"``, ``_inputs``, ``_dynamic``, ``_input`` (never runs anything).

    ``rng`` (a Generator or an int seed) gives the one structure every copy shares.
    """
    config = _check_config(config, "build_dorsal_bank")
    m = check_int("build_dorsal_bank", "n_copies", n_copies, minimum=1)
    gen = _rng(rng, "build_dorsal_bank.rng")
    seed = int(gen.integers(2**63))
    merged = MergedSubstrateBuilder(prefix)
    prefixes = [f"{prefix}_c{k:02d}" for k in range(m)]
    for p in prefixes:
        _declare(merged.part(p, rng_for(seed, "dorsal-copy")), config, None)
    return DorsalBank(config, merged.build(), prefixes)
