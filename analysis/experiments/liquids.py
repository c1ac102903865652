"""The liquid statistics experiment: every liquid of the agent driven alone (docs/model.md §3).

For each liquid (distance, attractor, planner, dorsal, ventral; each built by its circuit's
builder with its default config, in a ``Network`` of its own) a few trials with inputs ``p`` in
``[0, 1]^m`` (the liquid's own input code, :data:`LIQUIDS`):

* a reference input ``a`` and inputs ``b`` at growing distance ``d = ‖b − a‖ / √m``, each shown
  for ``t_on``; distance 0 is ``a`` again with its noise redrawn (the Poisson spikes and the
  initial potentials): the separation curve of Maass, Natschläger & Markram (2002);
* then both trials of a pair get the same input for ``t_after``: how long their states stay
  apart is the liquid's memory (:func:`analysis.metrics.liquids.memory_ms`).

Rates and ISI CVs are measured over the ``t_on`` windows of the distance-0 trials.
"""

from __future__ import annotations

from dataclasses import dataclass

import brian2
import numpy as np
from brian2 import Hz, Network, SpikeMonitor, second

from analysis.metrics.liquids import (active_fraction, isi_cv, liquid_regime, mean_rate_hz,
                                      memory_ms, separation_curve, state_distance)
from spiking_obs.runtime import rng_for
from spiking_obs.substrate.readouts import liquid_states_from_monitor

__all__ = ["LiquidSizes", "SIZES", "LIQUIDS", "probe_liquid", "liquid_statistics"]


@dataclass(frozen=True)
class LiquidSizes:
    """Trial lengths (s), input distances, pairs per distance."""

    t_on: float
    t_after: float
    distances: tuple
    n_pairs: int


SIZES = {"paper": LiquidSizes(t_on=0.4, t_after=0.25, distances=(0.0, 0.2, 0.4),
                              n_pairs=2),
         "quick": LiquidSizes(t_on=0.3, t_after=0.3, distances=(0.0, 0.1, 0.4), n_pairs=2)}


class _Probe:
    """One liquid in a Network of its own: ``set_input(p)`` writes an input code, ``reset(rng)``
    starts a fresh trial."""

    def __init__(self, name, objects, substrate, handle, set_input, n_dims):
        self.name, self.substrate, self.handle = name, substrate, handle
        self.set_input, self.n_dims = set_input, int(n_dims)
        self.monitor = SpikeMonitor(substrate.neurons, name=f"liquids_{name}_spikes")
        self.net = Network(*objects, self.monitor, name=f"liquids_{name}_net")

    def trial(self, rng, p_on, p_after, t_on, t_after):
        self.substrate.reset_state(rng)
        t0 = float(self.net.t / second)
        self.set_input(p_on)
        self.net.run(t_on * second, namespace={})
        self.set_input(p_after)
        self.net.run(t_after * second, namespace={})
        _, s = liquid_states_from_monitor(self.monitor, t_stop=self.net.t, neurons=self.handle,
                                          t_start=t0 * second)
        i, t = self.handle.spikes(self.monitor)
        t = np.asarray(t / second) - t0
        return s, np.asarray(i), t


def _distance(seed):
    from circuits.distance import DistanceConfig, build_distance_circuit

    c = build_distance_circuit(rng=rng_for(seed, "liquids", "distance"))
    (x0, x1), (y0, y1) = DistanceConfig().bounds

    def set_input(p):
        c.set_positions((x0 + p[0] * (x1 - x0), y0 + p[1] * (y1 - y0)),
                        (x0 + p[2] * (x1 - x0), y0 + p[3] * (y1 - y0)))
    return _Probe("distance", c.objects, c.substrate, c.substrate["liquid"], set_input, 4)


def _higher_order(seed, which):
    from circuits.higher_order import HigherOrderConfig, build_higher_order_circuit

    cfg = HigherOrderConfig()
    c = build_higher_order_circuit(cfg, rng=rng_for(seed, "liquids", "higher_order"),
                                   prefix=f"liquids_{which}")
    c.unit.closed = 0.0
    c.unit.decay_teach = 0 * Hz
    c.unit.onset = 0 * second
    c.set_object(0)
    lo, hi = cfg.decay_range

    def set_input(p):
        # attractor: analog drive u (held), start train ∝ u, decay train; planner: start train,
        # the SOM label's row and column (eq 12; its analog input, the untrained readout, is 0)
        c.set_start(p[0] * cfg.force_scale, lo + p[1] * (hi - lo))
        c.unit.f0_teach = float(p[0])
        if which == "planner":
            c.som_input.set_values([p[1], p[2]])
    objects = [o for o in c.objects if o is not c.readout_synapses]
    return _Probe(which, objects, c.substrate, c.substrate[which], set_input,
                  2 if which == "attractor" else 3)


def _dorsal(seed):
    from circuits.dorsal import DorsalConfig, build_dorsal_stream

    c = build_dorsal_stream(rng=rng_for(seed, "liquids", "dorsal"))
    (x0, x1), (y0, y1) = DorsalConfig().grid.bounds

    def set_input(p):
        c.set_hand((x0 + p[0] * (x1 - x0), y0 + p[1] * (y1 - y0)))
    return _Probe("dorsal", c.objects, c.substrate, c.liquid, set_input, 2)


def _ventral(seed):
    from circuits.visual import VentralNetworkConfig, build_ventral_stream

    cfg = VentralNetworkConfig()
    c = build_ventral_stream(cfg, rng=rng_for(seed, "liquids", "ventral"))
    lo, hi = cfg.front.rate_min, cfg.front.rate_max

    def set_input(p):
        c.gabor.set_rates(lo + np.asarray(p) * (hi - lo))
    return _Probe("ventral", list(c.substrate.objects), c.substrate, c.liquid, set_input,
                  c.gabor.size)


#: The agent's liquids: name → builder of its probe (seed).
LIQUIDS = {"distance": _distance,
           "attractor": lambda seed: _higher_order(seed, "attractor"),
           "planner": lambda seed: _higher_order(seed, "planner"),
           "dorsal": _dorsal,
           "ventral": _ventral}


def probe_liquid(probe: _Probe, sizes: LiquidSizes, seed: int) -> dict:
    """The separation curve, memory, rate and ISI CV of one liquid (module docstring)."""
    gen = rng_for(int(seed), "liquids", probe.name, "inputs")
    m, n = probe.n_dims, probe.handle.size
    pairs = {d: [] for d in sizes.distances}
    after = {d: [] for d in sizes.distances}
    rates, cvs, actives = [], [], []
    n_on = int(round(sizes.t_on / 0.01))
    for _ in range(sizes.n_pairs):
        a = gen.uniform(0.25, 0.75, size=m)
        direction = gen.normal(size=m)
        direction /= np.linalg.norm(direction)
        common = gen.uniform(0.25, 0.75, size=m)
        ref, i, t = probe.trial(gen, a, common, sizes.t_on, sizes.t_after)
        rates.append(mean_rate_hz(i, t, n, 0.05, sizes.t_on))
        actives.append(active_fraction(i, t, n, 0.05, sizes.t_on))
        cvs.append(isi_cv(i, t, n, 0.05, sizes.t_on))
        for d in sizes.distances:
            b = np.clip(a + d * np.sqrt(m) * direction, 0.0, 1.0)
            s, _, _ = probe.trial(gen, b, common, sizes.t_on, sizes.t_after)
            pairs[d].append((ref[5:n_on], s[5:n_on]))
            after[d].append(state_distance(ref[n_on:], s[n_on:]))
    curve = separation_curve(pairs)
    d_max = max(sizes.distances)
    memory = memory_ms(np.mean(after[d_max], axis=0), np.mean(after[0.0], axis=0))
    out = {"rate_hz": float(np.mean(rates)), "active_fraction": float(np.mean(actives)),
           "isi_cv": float(np.nanmedian(cvs)), **curve, "memory_ms": memory,
           "after_differ": np.mean(after[d_max], axis=0).tolist(),
           "after_same": np.mean(after[0.0], axis=0).tolist()}
    out["regime"] = liquid_regime(out["rate_hz"], out["isi_cv"], out["separation"], memory)
    return out


def liquid_statistics(seed: int = 0, quick: bool = False, names=None) -> dict:
    """:func:`probe_liquid` for each liquid of :data:`LIQUIDS` (or ``names``)."""
    sizes = SIZES["quick" if quick else "paper"]
    out = {}
    for name in (LIQUIDS if names is None else names):
        brian2.seed(int(seed))
        out[name] = probe_liquid(LIQUIDS[name](int(seed)), sizes, seed)
    return out
