"""Liquids, liquid columns and their inputs, merged into a handful of Brian2 objects.

Brian2's cost is per object per time step (docs/performance.md §1), so every liquid and column that shares
the LIF model of :mod:`spiking_obs.substrate.equations` lives in **one** ``NeuronGroup``, each as a named,
contiguous index range with its own 3-D grid positions; all dynamic recurrent synapses are **one**
``Synapses`` object, all static ("analog") synapses between substrate neurons (column layers,
liquid → liquid projections) another, all input neurons **one** Poisson ``NeuronGroup`` and all
input synapses **one** more. A full agent (six liquids, two columns, its inputs) is five objects.

Connectivity and parameters are drawn with a :class:`numpy.random.Generator` and passed to Brian2
as index/value arrays, so the network is identical on every codegen target.

Usage
-----
Declare, then build::

    from spiking_obs.substrate.liquid import SubstrateBuilder, LiquidConfig, ColumnConfig
    from spiking_obs.substrate.encoders import PoissonEventConfig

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
    ``I_ext`` (analog input current, written by :class:`~spiking_obs.substrate.encoders.AnalogInput`),
    ``trace`` (liquid state, exp(-t/30 ms)-filtered spikes), ``is_exc``, ``x``, ``y``, ``z``.
``inputs`` (``_inputs``)
    Every Poisson input neuron; ``rate_base``, ``rate_event``, ``event_start``, ``event_stop``.
``dynamic_synapses`` (``_dynamic``), ``static_synapses`` (``_static``), ``input_synapses``
(``_input``)
    ``None`` where nothing of that kind was declared.
"""


from spiking_obs.substrate.liquid.builder import (
    MergedSubstrateBuilder,
    SubstrateBuilder,
)
from spiking_obs.substrate.liquid.config import ColumnConfig, LiquidConfig
from spiking_obs.substrate.liquid.connectivity import (
    draw_dynamic_synapses,
    grid_positions,
    lambda_connectivity,
)
from spiking_obs.substrate.liquid.handles import LiquidHandle, Substrate

__all__ = ["LiquidConfig", "ColumnConfig", "LiquidHandle", "Substrate", "SubstrateBuilder",
           "MergedSubstrateBuilder", "grid_positions", "lambda_connectivity",
           "draw_dynamic_synapses"]


